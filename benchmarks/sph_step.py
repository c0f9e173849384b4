"""Speed of the WCSPH step, side by side with a lean edge-list pair sum, in one process.

    python benchmarks/sph_step.py [--steps 200]

Prints ms/step and particle-updates per second for
  * lean: a jitted pair sum of pressure + continuity over a fixed edge list (no neighbour
    update, no walls), 10 000 particles, float32 -- the floor any full step is measured against;
  * cavity: the full step (continuity, Tait pressure, laminar viscosity, Adami walls with a
    moving lid, neighbour list with skin) on a 50 x 50 lid-driven cavity (Re = 100 set-up),
    timed after one L/U of flow (from rest the particles barely move and the neighbour list
    is almost never rebuilt, which flatters the step);
  * poiseuille: the bundled case (40 across), timed from its start.

Every timed chunk is checked for neighbour-list overflow: an overflowed chunk holds its
state (the run loop would redo it), so timing it would measure nothing.
"""
from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.driver.run import _overflowed, make_chunk, reallocate
from quanta_jax.driver.simulation import prepare
from quanta_jax.physics.sph.kernels import CUBIC_SPLINE
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain


def cavity_scene(n=50):
    L, dx = 1.0, 1.0 / n
    lay = 3 * dx
    return Scene(
        name="cavity_bench", effects=("continuity", "pressure", "viscosity", "adami_walls"),
        domain=SceneDomain(lo=(-0.2, -0.2), hi=(1.2, 1.2)),
        materials=(Material("fluid", density=1.0, sound_speed=10.0, viscosity=0.01),),
        groups=(Group("fluid", "fluid", "fluid", ((0.0, 0.0), (L, L))),
                Group("walls", "wall", "fluid", ((0.0, 0.0), (L, L)),
                      frame=("bottom", "left", "right")),
                Group("lid", "wall", "fluid", ((-lay, L), (L + lay, L + lay)),
                      velocity=(1.0, 0.0))),
        numerics=Numerics(dx=dx, t_end=1.0, output_every=1.0))


def develop(sim, t_flow):
    """Advance ``sim`` by ``t_flow`` seconds (outside the timing) so the flow is developed;
    an overflowing list is reallocated and the stretch redone, as the run loop does."""
    sim.chunk_steps = max(1, round(t_flow / sim.dt))
    chunk = make_chunk(sim)
    state, nbrs = chunk(sim.state, sim.nbrs, sim.params)
    while _overflowed(nbrs):
        sim.nbrs = reallocate(sim, sim.state, state, nbrs)
        state, nbrs = chunk(sim.state, sim.nbrs, sim.params)
    sim.state, sim.nbrs = state, nbrs


def time_chunk(sim, steps, repeats=5):
    """Best wall time per step over ``repeats`` chunks of ``steps`` steps."""
    sim.chunk_steps = steps
    chunk = make_chunk(sim)
    s, nb = chunk(sim.state, sim.nbrs, sim.params)
    jax.block_until_ready(s.r)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        s, nb = chunk(s, nb, sim.params)
        jax.block_until_ready(s.r)
        best = min(best, (time.perf_counter() - t) / steps)
        if _overflowed(nb):
            raise RuntimeError(f"{sim.scene.name}: neighbour list overflowed in a timed chunk")
    return best


def lean_pair_sum(n_side=100, steps=200):
    dx, h = 1.0, 1.3
    g = (np.arange(n_side) + 0.5) * dx
    X, Y = np.meshgrid(g, g)
    r = np.stack([X.ravel(), Y.ravel()], 1).astype(np.float32)
    r += np.random.default_rng(0).normal(0, 0.05, r.shape).astype(np.float32)
    n = len(r)
    from scipy.spatial import cKDTree  # only for building the fixed edge list

    pairs = np.array(sorted(cKDTree(r).query_pairs(2 * h)), dtype=np.int32).T
    i, j = jnp.asarray(pairs[0]), jnp.asarray(pairs[1])
    r = jnp.asarray(r)
    v = jnp.zeros_like(r)
    rho = jnp.ones(n, jnp.float32)
    m = jnp.ones(n, jnp.float32)

    def step(carry, _):
        v, rho = carry
        dr = r[i] - r[j]
        d = jnp.sqrt((dr * dr).sum(-1))
        dw = CUBIC_SPLINE.dw(d, h) / d
        p = 100.0 * (rho - 1.0)
        pr = p / rho**2
        f = ((pr[i] + pr[j]) * dw)[:, None] * dr
        vdw = ((v[i] - v[j]) * dr).sum(-1) * dw
        acc = jax.ops.segment_sum(-m[j][:, None] * f, i, n) + jax.ops.segment_sum(
            m[i][:, None] * f, j, n)
        drho = jax.ops.segment_sum(m[j] * vdw, i, n) + jax.ops.segment_sum(m[i] * vdw, j, n)
        return (v + 1e-4 * acc, rho + 1e-4 * drho), None

    run = jax.jit(lambda c: jax.lax.scan(step, c, None, length=steps)[0])
    c = run((v, rho))
    jax.block_until_ready(c)
    t = time.perf_counter()
    c = run(c)
    jax.block_until_ready(c)
    return (time.perf_counter() - t) / steps, n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200)
    a = ap.parse_args()
    print(f"backend {jax.default_backend()}, {jax.device_count()} device(s), jax {jax.__version__}")
    rows = []
    try:
        dt, n = lean_pair_sum(steps=a.steps)
        rows.append(("lean pair sum (p + continuity)", n, dt))
    except ImportError:
        print("(scipy not installed: lean baseline skipped)")
    for name, scene, t_flow in (("cavity 50x50 full step", cavity_scene(), 1.0),
                                ("poiseuille 40 across full step", load_case("poiseuille"), 0)):
        sim = prepare(scene)
        if t_flow:
            develop(sim, t_flow)
        rows.append((name, sim.state.n, time_chunk(sim, a.steps)))
    print(f"{'case':34s} {'particles':>9} {'ms/step':>9} {'particle-updates/s':>19}")
    for name, n, dt in rows:
        print(f"{name:34s} {n:9d} {dt * 1e3:9.3f} {n / dt:19.3g}")
    if rows and rows[0][0].startswith("lean"):
        base = rows[0][1] / rows[0][2]
        for name, n, dt in rows[1:]:
            print(f"  {name}: {n / dt / base:.2f} x the lean pair-sum rate")


if __name__ == "__main__":
    main()
