"""Float32-safe bond and contact kinematics: a free hex block of 400 bonded discs (parallel
bonds in parallel with linear contacts, as a BPM rock has), undamped, set moving with random
velocities of 1e-2 m/s (displacements ~1e-9 m, the size of float32's rounding of a 1 mm
separation's length and of a 1 cm position), keeps its total energy (kinetic + strain +
friction loss, ``disc_step.energy_budget``) over 1e5 steps at the default step.

Measured, E(1e5 steps) / E0 - 1: float32 -0.085 %, float64 -0.069 % (the error of the first
1000 steps, in which contact friction dissipates ~99 % of the kinetic energy; flat after).
Computed from absolute separations, float32 instead gains +18 % in 1e4 steps, the default
suite's case.
"""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.compose.disc_step import energy_budget
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid

R, ROWS = 0.5e-3, 20  # 20 rows of 20 discs


def hex_block(precision):
    width, height = (2 * ROWS + 1) * R, (2 + (ROWS - 1) * np.sqrt(3)) * R * (1 + 1e-9)
    rock = Solid("rock", 2630.0, contact_modulus=62e9, contact_stiffness_ratio=2.5,
                 friction=0.5, bond_modulus=62e9, bond_stiffness_ratio=2.5)
    return Scene(
        name="hex_block", domain=SceneDomain((-0.01, -0.01), (0.03, 0.03)),
        effects=("parallel_bonds", "linear_contact"), solids=(rock,),
        discs=(DiscGroup("block", "rock", packing="hex", box=((0.0, 0.0), (width, height)),
                         radius=R),),
        numerics=Numerics(t_end=1.0, output_every=1.0, precision=precision))


@pytest.mark.parametrize("precision, steps, tolerance", [
    ("float32", 10_000, 0.005),
    pytest.param("float32", 100_000, 0.005, marks=pytest.mark.slow),
    pytest.param("float64", 100_000, 0.001, marks=pytest.mark.slow)])
def test_free_bonded_hex_block_keeps_its_energy(precision, steps, tolerance):
    with jax.enable_x64(precision == "float64"):
        sim = prepare(hex_block(precision))
        assert sim.state.n == ROWS * ROWS
        v = np.random.default_rng(0).normal(0.0, 1e-2, (sim.state.n, 2))
        start = sim.init(sim.state.replace(v=jnp.asarray(v, sim.state.v.dtype)), sim.nbrs,
                         sim.params)
        end, nbrs, _ = rollout(sim, steps, lambda s, n, p: {}, state=start)
        total = jax.jit(lambda s, n: energy_budget(sim.model, s, n, sim.params)["total"])
        e0, e1 = float(total(start, sim.nbrs)), float(total(end, nbrs))
        drift = e1 / e0 - 1
        assert abs(drift) < tolerance, f"energy drifted by {100 * drift:+.3f} % in {precision}"
