"""Speed of the WCSPH step, side by side with a lean edge-list pair sum, in one process.

    python benchmarks/sph_step.py [--steps 200]

Prints ms/step and particle-updates per second for
  * lean: a jitted pair sum of pressure + continuity over a fixed edge list (no neighbour
    update, no walls), 10 000 particles, float32 -- the floor any full step is measured against;
  * lean rows: the same sum with every particle's neighbours in a row of fixed length, each
    pair twice, the row's own values broadcast and the sum a row sum: no scatter, and no
    gather on the row side.  3-4x the edge list here, but a full step built this way was
    slower than the shipped one: real rows are padded to the fullest row, and the wall
    extrapolation sums six channels (docs/validation.md, Speed);
  * cavity: the full step (continuity, Tait pressure, laminar viscosity, Adami walls with a
    moving lid, neighbour list with skin) on a 50 x 50 lid-driven cavity (Re = 100 set-up),
    timed after one L/U of flow (from rest the particles barely move and the neighbour list
    is almost never rebuilt, which flatters the step), with the default half-stencil
    neighbour search (fluid-wall pairs first, so the wall extrapolation sums over those
    only), again without that split, and with jax-md's own search
    (``numerics.neighbour_search``);
  * poiseuille: the bundled case (40 across), timed from its start.

``--rounds N`` times the three cavity rows N times, interleaved, and reports medians.

Every timed chunk is checked for neighbour-list overflow: an overflowed chunk holds its
state (the run loop would redo it), so timing it would measure nothing.
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.step import build_step
from quanta_jax.core.neighbours import neighbour_list
from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.reallocation import reallocate
from quanta_jax.driver.run import _overflowed, make_chunk
from quanta_jax.physics.sph.kernels import CUBIC_SPLINE
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain


def cavity_scene(n=50, search="half_stencil"):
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
        numerics=Numerics(dx=dx, t_end=1.0, output_every=1.0, neighbour_search=search))


def without_wall_split(sim):
    """``sim`` with a list that does not keep the fluid-wall pairs first: the wall
    extrapolation then sums over every pair, as before the split."""
    num, model = sim.scene.numerics, sim.model
    fns = neighbour_list(model.domain, model.neighbours.cutoff, num.skin * model.h,
                         num.capacity_multiplier, num.neighbour_search)
    sim.model = dataclasses.replace(model, neighbours=fns)
    sim.step = build_step(sim.model)[1]
    sim.nbrs = fns.allocate(sim.state.r)
    return sim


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


def _lean_particles(n_side):
    """A jittered n_side^2 lattice (dx = 1, h = 1.3) and its neighbours within 2 h, as an
    edge list (i < j) and as rows padded with n."""
    from scipy.spatial import cKDTree  # only for building the fixed lists

    h = 1.3
    g = np.arange(n_side) + 0.5
    X, Y = np.meshgrid(g, g)
    r = np.stack([X.ravel(), Y.ravel()], 1).astype(np.float32)
    r += np.random.default_rng(0).normal(0, 0.05, r.shape).astype(np.float32)
    tree = cKDTree(r)
    pairs = np.array(sorted(tree.query_pairs(2 * h)), dtype=np.int32).T
    near = [[b for b in row if b != a] for a, row in enumerate(tree.query_ball_point(r, 2 * h))]
    rows = np.full((len(r), max(map(len, near))), len(r), np.int32)
    for a, row in enumerate(near):
        rows[a, :len(row)] = row
    return jnp.asarray(r), h, pairs, rows


def _lean_start(n):
    """Velocity zero, density 1 % off rest at random: the flow moves, so the two layouts'
    end states can be compared."""
    rho = 1.0 + 0.01 * np.random.default_rng(1).standard_normal(n)
    return jnp.zeros((n, 2), jnp.float32), jnp.asarray(rho, jnp.float32)


def _time_scan(step, carry, steps):
    run = jax.jit(lambda c: jax.lax.scan(step, c, None, length=steps)[0])
    c = run(carry)
    jax.block_until_ready(c)
    t = time.perf_counter()
    c = run(c)
    jax.block_until_ready(c)
    return (time.perf_counter() - t) / steps, c


def lean_pair_sum(n_side=100, steps=200):
    r, h, pairs, _ = _lean_particles(n_side)
    n = r.shape[0]
    i, j = jnp.asarray(pairs[0]), jnp.asarray(pairs[1])
    v, rho = _lean_start(n)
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

    return _time_scan(step, (v, rho), steps), n


def lean_row_sum(n_side=100, steps=200):
    r, h, _, rows = _lean_particles(n_side)
    n = r.shape[0]
    valid = jnp.asarray(rows < n)
    j = jnp.asarray(np.minimum(rows, n - 1))
    v, rho = _lean_start(n)
    m = jnp.ones(n, jnp.float32)

    def step(carry, _):
        v, rho = carry
        dr = r[:, None, :] - r[j]
        d = jnp.sqrt(jnp.where(valid, (dr * dr).sum(-1), 1.0))
        dw = jnp.where(valid, CUBIC_SPLINE.dw(d, h) / d, 0.0)
        pr = 100.0 * (rho - 1.0) / rho**2
        f = ((pr[:, None] + pr[j]) * dw)[..., None] * dr
        vdw = ((v[:, None] - v[j]) * dr).sum(-1) * dw
        acc = -(m[j][..., None] * f).sum(1)
        drho = (m[j] * vdw).sum(1)
        return (v + 1e-4 * acc, rho + 1e-4 * drho), None

    return _time_scan(step, (v, rho), steps), n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=1,
                    help="time the cavity with each neighbour search this many times, "
                         "interleaved, and print medians (this machine's timings swing 2x)")
    a = ap.parse_args()
    print(f"backend {jax.default_backend()}, {jax.device_count()} device(s), jax {jax.__version__}")
    rows = []
    try:
        (dt, edge_end), n = lean_pair_sum(steps=a.steps)
        rows.append(("lean pair sum (p + continuity)", n, dt))
        (dt, row_end), n = lean_row_sum(steps=a.steps)
        rows.append(("lean rows (same sum, row layout)", n, dt))
        # same physics in both layouts: the end densities agree to float32 rounding
        print(f"lean rows vs edge list, max |rho difference|: "
              f"{float(jnp.max(jnp.abs(row_end[1] - edge_end[1]))):.2e}")
    except ImportError:
        print("(scipy not installed: lean baseline skipped)")
    cavities = (("cavity 50x50 full step", cavity_scene(), 1.0, None),
                ("  same, fluid-wall pairs not first", cavity_scene(), 1.0, without_wall_split),
                ("  same, jax-md's neighbour search", cavity_scene(search="jax_md"), 1.0, None))
    cases = cavities + (("poiseuille 40 across full step", load_case("poiseuille"), 0, None),)
    rounds = {name: [] for name, *_ in cases}
    for k in range(a.rounds):
        for name, scene, t_flow, variant in cavities if k else cases:
            sim = prepare(scene) if variant is None else variant(prepare(scene))
            if t_flow:
                develop(sim, t_flow)
            rounds[name].append((sim.state.n, time_chunk(sim, a.steps)))
    if a.rounds > 1:
        for name, *_ in cavities:
            print(f"{name.strip()}, {a.rounds} rounds [ms/step]: "
                  + " ".join(f"{dt * 1e3:.2f}" for _, dt in rounds[name]))
    rows += [(name, got[0][0], float(np.median([dt for _, dt in got])))
             for name, got in rounds.items()]
    print(f"{'case':34s} {'particles':>9} {'ms/step':>9} {'particle-updates/s':>19}")
    for name, n, dt in rows:
        print(f"{name:34s} {n:9d} {dt * 1e3:9.3f} {n / dt:19.3g}")
    if rows and rows[0][0].startswith("lean"):
        base = rows[0][1] / rows[0][2]
        for name, n, dt in rows[1:]:
            print(f"  {name}: {n / dt / base:.2f} x the lean pair-sum rate")


if __name__ == "__main__":
    main()
