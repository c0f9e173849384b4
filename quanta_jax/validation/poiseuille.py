"""Start-up plane Poiseuille flow against the series solution (Morris, Fox & Zhu 1997).

Error measures per output time, over all fluid particles:
  rel_L2  = ||u - u_exact||_2 / ||u_exact||_2
  max_err = max |u - u_exact| / u_max   (u_max = F L^2 / (8 nu))
"""
from __future__ import annotations

import time

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.scenes.cases import load_case
from quanta_jax.validation.analytic import poiseuille_startup

L = 1.0e-3
NU = 1.0e-6
STEADY_GOAL = 0.02  # relative L2 at the steady state (issue 2)
QUANTA_F = 0.0002 * 9.81


def poiseuille_scene(n_across: int = 40, precision: str = "float32", setup: str = "morris"):
    """The bundled case at ``n_across`` particles between the plates.

    setup 'morris': F = 1e-4 m/s^2, frames at the Morris 1997 times up to t = 1 s.
    setup 'quanta': QUANTA's F = 0.0002 g and periodic length 0.5 mm, run to t = 1.5 s.
    """
    sc = load_case("poiseuille").with_numerics(dx=L / n_across, precision=precision)
    if setup == "quanta":
        sc = sc.replace(name="poiseuille_quanta", body_force=(QUANTA_F, 0.0),
                        materials=(sc.materials[0].__class__(
                            **{**sc.materials[0].__dict__, "sound_speed": 2.5e-2}),))
        sc = sc.with_numerics(t_end=1.5, output_times=(0.1, 0.2, 0.5, 1.0, 1.5))
    return sc


def poiseuille_errors(result) -> list:
    sc = result.simulation.scene
    F = sc.body_force[0]
    u_max = F * L**2 / (8 * NU)
    fluid = np.asarray(result.simulation.state.kind) == Kind.FLUID
    rows = []
    for fr in result.frames[1:]:
        y = fr["r"][fluid, 1]
        u = fr["v"][fluid, 0].astype(np.float64)
        ue = poiseuille_startup(y, fr["t"], F, NU, L)
        rows.append({"t": fr["t"], "rel_L2": float(np.linalg.norm(u - ue) / np.linalg.norm(ue)),
                     "max_err": float(np.abs(u - ue).max() / u_max),
                     "u_centre": float(u[np.abs(y - L / 2) < 0.6 * sc.numerics.dx].mean())})
    return rows


def run_poiseuille(n_across=40, precision="float32", setup="morris", log=None):
    from quanta_jax.driver.run import run

    t0 = time.perf_counter()
    res = run(poiseuille_scene(n_across, precision, setup), progress=False, log=log)
    wall = time.perf_counter() - t0
    return res, poiseuille_errors(res), wall


def _report(res, rows, wall, goal=True):
    sim = res.simulation
    print(f"{sim.scene.name}: {int(np.sum(np.asarray(sim.state.kind) == 0))} fluid + "
          f"{int(np.sum(np.asarray(sim.state.kind) == 1))} wall particles, "
          f"dx = {sim.scene.numerics.dx:.3g} m, dt = {sim.dt:.3g} s, {sim.n_steps} steps, "
          f"{sim.scene.numerics.precision}, wall {wall:.1f} s")
    print(f"{'t [s]':>8} {'rel L2':>9} {'max|err|/u_max':>15} {'u(L/2) [m/s]':>13}")
    for r in rows:
        print(f"{r['t']:8.4f} {r['rel_L2']:9.4%} {r['max_err']:15.4%} {r['u_centre']:13.5g}")
    steady = rows[-1]["rel_L2"]
    ok = steady <= STEADY_GOAL
    if goal:
        print(f"steady relative L2 error {steady:.3%} (goal <= {STEADY_GOAL:.0%}): "
              f"{'PASS' if ok else 'FAIL'}")
    return ok


def validate_poiseuille(tier="full", precision="float32") -> bool:
    if tier == "study":
        return poiseuille_study()
    n = {"coarse": 20, "full": 40}[tier]
    return _report(*run_poiseuille(n, precision))


def validate_poiseuille_quanta(tier="full", precision="float32") -> bool:
    n = {"coarse": 20, "full": 40, "study": 40}[tier]
    return _report(*run_poiseuille(n, precision, setup="quanta"))


def poiseuille_study(resolutions=(20, 40, 80), precisions=("float32", "float64")) -> bool:
    """Cost table: particles, steps, wall time and steady error per resolution/precision."""
    print(f"{'across':>6} {'particles':>9} {'steps':>7} {'precision':>9} {'wall [s]':>9} "
          f"{'steady rel L2':>13} {'max|err|/u_max':>14}")
    rows = []
    for prec in precisions:
        for n in resolutions:
            res, errs, wall = run_poiseuille(n, prec)
            row = dict(across=n, particles=res.simulation.state.n,
                       steps=res.simulation.n_steps, precision=prec, wall=wall,
                       rel_L2=errs[-1]["rel_L2"], max_err=errs[-1]["max_err"])
            rows.append(row)
            print(f"{n:6d} {row['particles']:9d} {row['steps']:7d} {prec:>9} {wall:9.2f} "
                  f"{row['rel_L2']:13.4%} {row['max_err']:14.4%}", flush=True)
    return True
