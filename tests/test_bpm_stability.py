"""Hard cases of the disc integrator: energy conservation of an undamped bonded bar over
1000 periods, stiff bonds at 0.9 x the critical step for 1e5 steps, refusal above it."""
import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.scenes.model import DiscGroup
from quanta_jax.scenes.validate import SceneError
from quanta_jax.validation.energy import NY, R, bar_scene, measure_energy, total_energy


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_undamped_bar_conserves_energy_over_1000_periods(precision):
    """Free-free bar vibrating at the default time step (validation.energy): total energy
    within 0.5 % for 1000 periods of the axial mode, no drift (measured: 0.084 % swing,
    0.0002 % drift in both precisions)."""
    m = measure_energy(precision, periods=1000)
    assert m["deviation"] < 0.005, f"energy deviation {100 * m['deviation']:.3f} %"
    assert m["drift"] < 0.001, f"energy drift {100 * m['drift']:.4f} %"


def test_stiff_bonds_stable_at_0_9_critical_step():
    """Random velocities excite every mode; at 0.9 x the critical step (dt_safety 1) the
    bar stays bounded for 1e5 steps.  (Near the limit velocity Verlet's energy oscillates by
    several per cent for the highest modes; an instability would grow without bound.)"""
    probe = prepare(bar_scene(dt_safety=1.0))
    dt_crit = min(probe.limits.values())
    sim = prepare(bar_scene(dt_safety=1.0, dt=0.9 * dt_crit))
    rng = np.random.default_rng(1)
    start = sim.state.replace(
        v=jnp.asarray(rng.normal(0, 0.01, (sim.state.n, 2)), sim.state.v.dtype),
        omega=jnp.asarray(rng.normal(0, 10.0, sim.state.n), sim.state.v.dtype))
    e0 = float(total_energy(sim)(start, None, sim.params)["E"])
    _, _, obs = rollout(sim, 100_000, total_energy(sim), state=start)
    assert np.all(np.isfinite(obs["E"]))
    swing = np.max(np.abs(obs["E"] / e0 - 1))
    assert swing < 0.2, f"energy swung by {100 * swing:.1f} %"
    drift = abs(obs["E"][-5000:].mean() - obs["E"][:5000].mean()) / e0
    assert drift < 0.01, f"energy drifted by {100 * drift:.2f} %"


def test_time_step_above_critical_is_refused():
    probe = prepare(bar_scene(dt_safety=1.0))
    dt_crit = min(probe.limits.values())
    with pytest.raises(SceneError) as err:
        prepare(bar_scene(dt_safety=1.0, dt=1.1 * dt_crit))
    msg = str(err.value)
    assert "numerics.dt" in msg and "critical disc time step" in msg and "disc rotation" in msg


def test_clamp_never_moves_and_carries_the_weight():
    """A short cantilever under gravity, damped critically in mode 1 (f_1 ~ 2.2 kHz): the
    fixed column does not move and its reaction equals the weight once settled."""
    sc = bar_scene()
    clamp = DiscGroup("clamp", "rock", kind="fixed", packing="square",
                      box=((-2 * R, 0.0), (0.0, NY * 2 * R)), radius=R)
    sc = dataclasses.replace(sc, discs=sc.discs + (clamp,), body_force=(0.0, -9.81),
                             effects=("parallel_bonds", "body_force", "viscous_damping"),
                             viscous_damping=2.8e4)
    sim = prepare(sc)
    end, _, _ = rollout(sim, 6000, lambda s, n, p: {})
    fixed = np.asarray(end.kind) == 1
    assert np.all(np.asarray(end.u)[fixed] == 0.0)
    weight = float(np.sum(np.asarray(end.mass)[~fixed])) * 9.81
    reaction = -float(np.sum(np.asarray(end.force)[fixed, 1]))  # bar pulls the clamp down
    assert reaction == pytest.approx(weight, rel=5e-3)
