"""QUANTA's BPM cantilever (201 mm x 6 mm steel, 500 N at the free end) against beam theory.

The clamp is a column of fixed discs bonded to the beam; the span runs from the clamp
column's centres to the tip column's centres, L = 201 mm for every disc size (QUANTA's
length).  Euler-Bernoulli: delta = P L^3 / (3 E I), I = h^3 t / 12, t = 1 m: 0.35805 mm.
Timoshenko adds P L / (k G A) (k = 5/6, G = E / 2.66): +0.071 %.  A square packing with
lambda_bar = 1 carries exactly E I (each row's bond bending stiffness is its own second
moment), so the error measures span, load and clamp discretisation and the quasi-static
settling; the static linear solve of the same discrete model (``lab.static``) separates
the two.
"""
from __future__ import annotations

import dataclasses
import time

import jax
import numpy as np

from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.run import run
from quanta_jax.lab.static import linear_response, static_equilibrium
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.geometry import square_packing
from quanta_jax.scenes.model import Bonding
from quanta_jax.validation.figures import error_vs_time

LENGTH, HEIGHT, LOAD, MODULUS = 0.201, 0.006, 500.0, 210e9


def euler_bernoulli_tip() -> float:
    return LOAD * LENGTH**3 / (3 * MODULUS * HEIGHT**3 / 12)


def timoshenko_tip() -> float:
    shear = LOAD * LENGTH / (5 / 6 * MODULUS / 2.66 * HEIGHT)
    return euler_bernoulli_tip() + shear


def cantilever_scene(rows: int = 6, precision: str = "float32"):
    """The bundled case with ``rows`` discs across the height (67 x 2, 134 x 4, 201 x 6 ...)."""
    sc = load_case("cantilever")
    d = HEIGHT / rows
    r = d / 2
    beam, clamp = sc.discs
    load = sc.loads[0]
    return sc.replace(
        name=f"cantilever_{rows}rows",
        discs=(dataclasses.replace(beam, radius=r),
               dataclasses.replace(clamp, radius=r, box=((-d, 0.0), (0.0, HEIGHT)))),
        loads=(dataclasses.replace(load, region=((LENGTH - d, 0.0), (LENGTH, HEIGHT))),),
    ).with_numerics(precision=precision)


def static_tip(rows: int = 6) -> float:
    """Tip deflection of the same discrete model by a static linear solve (float64)."""
    with jax.enable_x64(True):
        sim = prepare(cantilever_scene(rows, "float64"))
        u, _, _ = jax.jit(lambda p: static_equilibrium(sim, p))(sim.params)
        tip = np.asarray(sim.state.r0[:, 0]) > LENGTH - HEIGHT / rows
        return -float(np.mean(np.asarray(u)[tip, 1]))


def measure_cantilever(rows: int = 6, precision: str = "float32") -> dict:
    scene = cantilever_scene(rows, precision)
    t0 = time.perf_counter()
    res = run(scene, progress=False, log=None)
    wall = time.perf_counter() - t0
    s = res.state
    d = HEIGHT / rows
    tip = np.asarray(s.r0[:, 0]) > LENGTH - d
    deflection = -float(np.mean(np.asarray(s.u)[tip, 1]))
    last = res.frames[-1]
    ratio = last["energy_kinetic"] / max(last["energy_bond_strain"], 1e-300)
    return {"rows": rows, "discs": s.n, "steps": int(s.step), "dt": res.simulation.dt,
            "deflection": deflection, "error": deflection / euler_bernoulli_tip() - 1,
            "kinetic_ratio": float(ratio), "wall": wall, "precision": precision,
            "stopped": float(s.t)}


def validate_cantilever(tier: str = "full", precision: str = "float32") -> bool:
    """Tip deflection within 1 % of Euler-Bernoulli on the square packing."""
    rows = {"coarse": [2], "full": [6], "study": [2, 4, 6, 12]}[tier]
    eb = euler_bernoulli_tip()
    print(f"cantilever 201 x 6 mm, P = 500 N, E = 210 GPa: Euler-Bernoulli {eb * 1e3:.5f} mm, "
          f"Timoshenko {timoshenko_tip() * 1e3:.5f} mm; QUANTA 0.336 mm (-6.2 %)")
    print(f"{'rows':>4} {'discs':>6} {'steps':>7} {'dt [s]':>9} {'tip [mm]':>9} {'err %':>7} "
          f"{'KE/U':>8} {'wall s':>7} {'static [mm]':>11} {'dyn-static %':>12}  precision")
    ok, points = True, []
    for n in rows:
        m = measure_cantilever(n, precision)
        st = static_tip(n)
        ok &= abs(m["error"]) <= 0.01
        points.append((f"{n} rows", m["wall"], 100 * m["error"]))
        print(f"{n:4d} {m['discs']:6d} {m['steps']:7d} {m['dt']:9.3e} "
              f"{m['deflection'] * 1e3:9.5f} {100 * m['error']:7.3f} {m['kinetic_ratio']:8.1e} "
              f"{m['wall']:7.1f} {st * 1e3:11.5f} {100 * (m['deflection'] / st - 1):12.3f}"
              f"  {m['precision']}")
    if tier in ("full", "study"):
        m = polydisperse_cantilever()
        print(f"poly-disperse (radii 0.4-0.5 mm on the 1 mm lattice, static, float64, E_bar "
              f"set for a 210 GPa axial modulus): tip {m['deflection'] * 1e3:.5f} mm vs "
              f"Euler-Bernoulli {m['euler_bernoulli'] * 1e3:.5f} mm: "
              f"{100 * m['error']:+.3f} %")
    if tier == "study":
        fig = error_vs_time(points, f"out/cantilever_study_{precision}.png",
                            f"cantilever tip deflection vs Euler-Bernoulli, {precision}",
                            "|error| [%]")
        print(f"figure: {fig}")
    print("goal: within 1 % of Euler-Bernoulli:", "met" if ok else "MISSED")
    return ok


def polydisperse_cantilever(seed: int = 1) -> dict:
    """The cantilever with poly-disperse discs, solved statically (float64): the 201 x 6
    square lattice of 1 mm spacing with radii uniform in [0.4, 0.5] mm, bonded to its
    lattice neighbours (bonding.gap = 0.6 R_min reaches every lattice gap, <= 0.2 mm, and
    no diagonal one, >= 0.41 mm).  (Genesis does not yet pack a 6 mm-thin vessel: it leaves
    ~100 discs.)  Discs with x < 1 mm are the clamp (fixed); the tip column shares the load.
    A packing's modulus is not E_bar, so E_bar is first set (exact one-step rescaling, E is
    linear in it) to give the beam an axial modulus of 210 GPa, measured on the same beam by
    a static axial pull (``lab.static.linear_response``); then the tip deflection is
    compared with Euler-Bernoulli for the span between the clamp and tip columns."""
    with jax.enable_x64(True):
        d = 1e-3
        rng = np.random.default_rng(seed)
        pos = square_packing((-d, 0.0), (LENGTH, HEIGHT), d / 2)
        rad = rng.uniform(0.4e-3, 0.5e-3, len(pos))
        clamp, tip = pos[:, 0] < 0.0, pos[:, 0] > LENGTH - d
        base = load_case("cantilever")
        beam = dataclasses.replace(base.discs[0], packing=None, box=None, radius=None)
        scene = base.replace(
            name="cantilever_polydisperse",
            discs=(dataclasses.replace(beam, name="beam", positions=pos[~clamp],
                                       radii=rad[~clamp]),
                   dataclasses.replace(beam, name="clamp", kind="fixed", positions=pos[clamp],
                                       radii=rad[clamp])),
            bonding=Bonding(gap=0.6),
            loads=(dataclasses.replace(base.loads[0], region=(
                (float(pos[tip, 0].min() - 1e-9), -1.0), (1.0, 1.0))),)).with_numerics(
            precision="float64")
        sim = prepare(scene)
        s = sim.state
        r0 = np.asarray(s.r0)
        fixed = np.asarray(s.kind) == 1
        at_tip = (~fixed) & (r0[:, 0] >= pos[tip, 0].min() - 1e-9)
        span = float(r0[at_tip, 0].mean() - r0[fixed, 0].mean())
        # axial modulus of the packing: pull the tip group by delta, clamp held
        constrained = np.zeros((s.n, 3), bool)
        constrained[fixed] = True
        constrained[at_tip, 0] = True
        moved = np.zeros((s.n, 3))
        delta = 1e-7
        moved[at_tip, 0] = delta
        _, df, _ = jax.jit(lambda p: linear_response(sim, s, None, p, constrained, moved))(
            sim.params)
        pull = -float(np.sum(np.asarray(df)[at_tip, 0]))
        e_packing = pull * span / (HEIGHT * scene.thickness * delta)
        params = sim.params.replace(bond_modulus=sim.params.bond_modulus * MODULUS / e_packing)
        u, _, info = jax.jit(lambda p: static_equilibrium(sim, p, tol=1e-12))(params)
        deflection = -float(np.mean(np.asarray(u)[at_tip, 1]))
        eb = LOAD * span**3 / (3 * MODULUS * HEIGHT**3 / 12)
        return {"discs": s.n, "bonds": s.bonds.count, "span": span,
                "packing_modulus_at_e_bar_210": e_packing,
                "deflection": deflection, "euler_bernoulli": eb, "error": deflection / eb - 1,
                "residual": float(info["relative_residual"])}
