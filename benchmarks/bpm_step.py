"""Speed of the BPM (disc) step, side by side with a lean bond-only step, in one process.

    python benchmarks/bpm_step.py [--steps 5000]

Prints us/step and particle-updates per second (discs x steps / s) for
  * lean: a hand-written jitted velocity-Verlet step of the same parallel-bond law on the
    same bond list (no energy ledger, no breakage, no loads) -- the floor;
  * cantilever: the bundled case's full step (parallel bonds with breakage check, point
    load, viscous damping, energy ledger, compensated float32 accumulation), 201 x 6 discs;
  * granular: a dense square packing of 40 x 40 discs with linear contacts, friction and
    dashpots on a neighbour list with skin, shortened by prescribed platens.
Peers on this 2-core machine (from the project brief): LAMMPS bpm/rotational ~2.8e6
particle-updates/s per core on the cantilever; a lean bond-only step reaches ~1.5e7.
"""
from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
from jax.ops import segment_sum

from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.run import make_chunk
from quanta_jax.physics.bpm.parallel_bond import (
    bond_deformation,
    parallel_bond_forces,
    parallel_bond_stiffness,
)
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid
from quanta_jax.validation.cantilever import cantilever_scene


def granular_scene(n=40, r=1e-3):
    side = 2 * r * n
    return Scene(
        name="granular_bench", domain=SceneDomain((-0.01, -0.01), (side + 0.01, side + 0.01)),
        effects=("linear_contact", "contact_dashpots"),
        solids=(Solid("sand", 2650.0, contact_modulus=1e8, contact_stiffness_ratio=2.5,
                      friction=0.5, normal_damping=0.1, shear_damping=0.1),),
        discs=(DiscGroup("grains", "sand", packing="square", box=((0, 0), (side, side)),
                         radius=r),
               DiscGroup("bottom", "sand", kind="prescribed", packing="square",
                         box=((0, -2 * r), (side, 0)), radius=r, velocity=(0.0, 0.01)),
               DiscGroup("top", "sand", kind="prescribed", packing="square",
                         box=((0, side), (side, side + 2 * r)), radius=r,
                         velocity=(0.0, -0.01))),
        numerics=Numerics(t_end=1.0, output_every=1.0))


def lean_bond_step(sim):
    """The same bond law, nothing else: forces, torques, velocity Verlet."""
    s, p, m = sim.state, sim.params, sim.model
    b = s.bonds
    ri, rj = s.radius[b.i], s.radius[b.j]
    stiff = parallel_bond_stiffness(p.bond_modulus[b.material], p.bond_stiffness_ratio[b.material],
                                    ri, rj, 0.5 * (ri + rj), m.thickness)
    dt = jnp.asarray(m.dt, s.u.dtype)
    n = s.n
    free = (s.kind == 0)

    def forces(u, th):
        deform = bond_deformation(b.d0, u[b.j] - u[b.i], ri, rj, th[b.i], th[b.j])
        f, ti, tj, _, _ = parallel_bond_forces(stiff, deform, ri, rj)
        out = segment_sum(jnp.concatenate([jnp.concatenate([f, ti[:, None]], 1),
                                           jnp.concatenate([-f, tj[:, None]], 1)]),
                          jnp.concatenate([b.i, b.j]), num_segments=n)
        return out[:, :2] + p.load_force, out[:, 2]

    def step(carry, _):
        u, th, v, w, f, t = carry
        v = v + 0.5 * dt * f / s.mass[:, None] * free[:, None]
        w = w + 0.5 * dt * t / s.inertia * free
        u, th = u + dt * v, th + dt * w
        f, t = forces(u, th)
        v = v + 0.5 * dt * f / s.mass[:, None] * free[:, None]
        w = w + 0.5 * dt * t / s.inertia * free
        return (u, th, v, w, f, t), None

    f0, t0 = forces(s.u, s.theta)

    @jax.jit
    def run(carry):
        return jax.lax.scan(step, carry, None, length=sim.chunk_steps)[0]

    return run, (s.u, s.theta, s.v, s.omega, f0, t0)


def time_it(fn, arg, repeats):
    out = fn(arg)
    jax.block_until_ready(out)
    t0 = time.perf_counter()
    for _ in range(repeats):
        out = fn(out)
    jax.block_until_ready(out)
    return (time.perf_counter() - t0) / repeats


def bench_sim(sim, repeats):
    chunk = make_chunk(sim)
    fn = lambda c: chunk(c[0], c[1], sim.params)  # noqa: E731
    return time_it(fn, (sim.state, sim.nbrs), repeats)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=5000, help="steps per timed chunk")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print(f"backend {jax.default_backend()}, {jax.device_count()} device(s), float32")
    rows = []
    cant = prepare(cantilever_scene(rows=6).with_numerics(max_chunk_steps=a.steps))
    lean, carry = lean_bond_step(cant)
    t_lean = time_it(lean, carry, a.repeats) / cant.chunk_steps
    rows.append(("lean bond-only (cantilever bonds)", cant.state.n, t_lean))
    t_cant = bench_sim(cant, a.repeats) / cant.chunk_steps
    rows.append(("cantilever full step", cant.state.n, t_cant))
    gran = prepare(granular_scene().with_numerics(max_chunk_steps=a.steps))
    t_gran = bench_sim(gran, a.repeats) / gran.chunk_steps
    rows.append(("granular contacts (40 x 40)", gran.state.n, t_gran))
    print(f"{'case':38s} {'discs':>6s} {'us/step':>9s} {'p-upd/s':>10s}")
    for name, n, t in rows:
        print(f"{name:38s} {n:6d} {1e6 * t:9.1f} {n / t:10.3e}")
    print(f"cantilever full / lean: {t_cant / t_lean:.2f}x the time; "
          f"vs LAMMPS 2.8e6 p-upd/s/core: {cant.state.n / t_cant / 2.8e6:.1f}x")


if __name__ == "__main__":
    main()
