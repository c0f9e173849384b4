"""Energy conservation of undamped bonded discs (velocity Verlet, total-form bonds).

A free-free bonded bar (20 x 2 discs of 1 mm, E_bar = 70 GPa) is set vibrating axially and
in bending and left alone for 1000 periods of its first axial mode (c / 2L with the square
lattice's E = E_bar and density rho pi / 4).  The total energy (kinetic + bond strain) is
recorded every step.  Goal: within 0.5 % of the initial value throughout, no drift.
"""
from __future__ import annotations

import time

import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.disc_step import energy_budget
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid

R, NX, NY, E_BAR, RHO = 1e-3, 20, 2, 70e9, 2650.0


def bar_scene(**numerics) -> Scene:
    num = dict(t_end=1.0, output_every=1.0) | numerics
    return Scene(
        name="free_bar", domain=SceneDomain((-0.01, -0.01), (0.05, 0.02)),
        effects=("parallel_bonds",),
        solids=(Solid("rock", RHO, bond_modulus=E_BAR, bond_stiffness_ratio=2.5),),
        discs=(DiscGroup("bar", "rock", packing="square",
                         box=((0.0, 0.0), (NX * 2 * R, NY * 2 * R)), radius=R),),
        numerics=Numerics(**num))


def total_energy(sim):
    return lambda s, n, p: {"E": energy_budget(sim.model, s, n, p)["total"]}


def measure_energy(precision: str = "float32", periods: int = 1000) -> dict:
    sim = prepare(bar_scene(precision=precision))
    length = NX * 2 * R
    x = np.asarray(sim.state.r0)
    v = np.zeros_like(x)
    v[:, 0] = 0.2 * (x[:, 0] - length / 2) / length
    v[:, 1] = 0.05 * np.sin(np.pi * x[:, 0] / length)
    start = sim.state.replace(v=jnp.asarray(v, sim.state.v.dtype))
    period = 2 * length / np.sqrt(E_BAR / (RHO * np.pi / 4))
    n = int(periods * period / sim.dt)
    t0 = time.perf_counter()
    _, _, obs = rollout(sim, n, total_energy(sim), state=start)
    e0 = float(total_energy(sim)(start, None, sim.params)["E"])
    k = min(1000, n // 10)
    return {"steps": n, "dt": sim.dt, "dt_limit": min(sim.limits.values()),
            "deviation": float(np.max(np.abs(obs["E"] - e0)) / e0),
            "drift": float(abs(obs["E"][-k:].mean() - obs["E"][:k].mean()) / e0),
            "wall": time.perf_counter() - t0, "discs": sim.state.n}


def validate_energy(tier: str = "full", precision: str = "float32") -> bool:
    m = measure_energy(precision, 100 if tier == "coarse" else 1000)
    periods = 100 if tier == "coarse" else 1000
    print(f"undamped bonded bar, {m['discs']} discs, default dt {m['dt']:.3e} s, {periods} "
          f"periods ({m['steps']} steps), {precision}: max |E/E0 - 1| = "
          f"{100 * m['deviation']:.3f} %, drift {100 * m['drift']:.4f} %, {m['wall']:.1f} s")
    ok = m["deviation"] < 0.005
    print("goal: within 0.5 %:", "met" if ok else "MISSED")
    return ok
