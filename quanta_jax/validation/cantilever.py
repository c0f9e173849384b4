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

import numpy as np

from quanta_jax.driver.run import run
from quanta_jax.scenes.cases import load_case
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
    import jax

    from quanta_jax.driver.simulation import prepare
    from quanta_jax.lab.static import static_equilibrium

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
    if tier == "study":
        fig = error_vs_time(points, f"out/cantilever_study_{precision}.png",
                            f"cantilever tip deflection vs Euler-Bernoulli, {precision}",
                            "|error| [%]")
        print(f"figure: {fig}")
    print("goal: within 1 % of Euler-Bernoulli:", "met" if ok else "MISSED")
    return ok
