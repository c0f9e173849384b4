"""Start-up plane Poiseuille flow against the series solution (Morris, Fox & Zhu 1997).

Error measures per output time, over all fluid particles:
  rel_L2  = ||u - u_exact||_2 / ||u_exact||_2
  max_err = max |u - u_exact| / u_max   (u_max = F L^2 / (8 nu))
"""
from __future__ import annotations

import time

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.physics.sph.kernels import KERNELS, get_kernel
from quanta_jax.scenes.cases import load_case
from quanta_jax.validation.analytic import poiseuille_startup
from quanta_jax.validation.figures import error_vs_time

L = 1.0e-3
NU = 1.0e-6
STEADY_GOAL = 0.02  # relative L2 at the steady state (issue 2)
BEST_WALL_GOAL = 0.01  # issue 3: best wall model, 20-40 across
QUANTA_F = 0.0002 * 9.81
U_MAX = 1.0e-4 * L**2 / (8 * NU)

# wall model label -> (effect, scene changes)
WALL_MODELS = {
    "adami": ("adami_walls", {}),
    "morris": ("morris_walls", {}),  # beta_max = 1.5 (Morris et al. 1997)
    "morris_uncapped": ("morris_walls", {"morris_beta_max": 1.0e3}),
    # D = (10 u_max)^2 (the squared sound speed scale of this Mach-0.01 flow is far too stiff)
    "monaghan": ("repulsive_walls", {"wall_repulsion": (10 * U_MAX) ** 2}),
}
# density variants: label -> (effects removed, effects added)
DENSITY_VARIANTS = {
    "continuity": ((), ()),
    "continuity + delta-SPH": ((), ("delta_sph",)),
    "summation": (("continuity",), ("summation_density",)),
}


def poiseuille_scene(n_across: int = 40, precision: str = "float32", setup: str = "morris",
                     walls: str = "adami", kernel: str = "cubic_spline",
                     density: str = "continuity"):
    """The bundled case at ``n_across`` particles between the plates.

    setup 'morris': F = 1e-4 m/s^2, frames at the Morris 1997 times up to t = 1 s.
    setup 'quanta': QUANTA's F = 0.0002 g and periodic length 0.5 mm, run to t = 1.5 s.
    ``walls`` is a key of WALL_MODELS, ``density`` of DENSITY_VARIANTS; the kernel brings
    its own h / dx.
    """
    sc = load_case("poiseuille").with_numerics(dx=L / n_across, precision=precision,
                                               kernel=kernel,
                                               h_over_dx=get_kernel(kernel).h_over_dx)
    wall_effect, changes = WALL_MODELS[walls]
    drop, add = DENSITY_VARIANTS[density]
    effects = [wall_effect if e == "adami_walls" else e for e in sc.effects if e not in drop]
    sc = sc.replace(effects=tuple(effects) + add, **changes)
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


def run_poiseuille(n_across=40, precision="float32", setup="morris", log=None, **variant):
    """Run and score; ``variant``: walls, kernel, density (see :func:`poiseuille_scene`)."""
    from quanta_jax.driver.run import run

    t0 = time.perf_counter()
    res = run(poiseuille_scene(n_across, precision, setup, **variant), progress=False, log=log)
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


def poiseuille_study(resolutions=(20, 40, 80), precisions=("float32", "float64"),
                     variant_across=40, figure="docs/figures/poiseuille_study_float32.png"):
    """Cost table: particles, steps, wall time and steady error per resolution/precision,
    then at ``variant_across`` each wall model, kernel and density option (float32); a
    log-log figure of error vs wall time.  True when the best wall model meets 1 %."""
    print(f"{'case':>34} {'particles':>9} {'steps':>7} {'dt [s]':>9} {'precision':>9} "
          f"{'wall [s]':>9} {'steady rel L2':>13} {'max|err|/u_max':>14}")
    cases = [(f"{n} across", dict(n_across=n, precision=p)) for p in precisions
             for n in resolutions]
    for n in (20, variant_across):
        cases += [(f"walls {w}, {n} across", dict(n_across=n, walls=w))
                  for w in WALL_MODELS if w != "adami"]
    cases += [(f"kernel {k}", dict(n_across=variant_across, kernel=k))
              for k in KERNELS if k != "cubic_spline"]
    cases += [(f"density {d}", dict(n_across=variant_across, density=d))
              for d in DENSITY_VARIANTS if d != "continuity"]
    points, best = [], {}
    for label, kw in cases:
        res, errs, wall = run_poiseuille(**kw)
        sim = res.simulation
        e = errs[-1]
        print(f"{label:>34} {sim.state.n:9d} {sim.n_steps:7d} {sim.dt:9.3g} "
              f"{sim.scene.numerics.precision:>9} {wall:9.2f} {e['rel_L2']:13.4%} "
              f"{e['max_err']:14.4%}", flush=True)
        if sim.scene.numerics.precision == "float32":
            points.append((label, wall, 100 * e["rel_L2"]))
        walls = kw.get("walls", "adami")
        if 20 <= kw["n_across"] <= 40 and "kernel" not in kw and "density" not in kw:
            best[walls] = min(best.get(walls, 1.0), e["rel_L2"])
    if figure:
        print("figure:", error_vs_time(points, figure, "Poiseuille steady error vs cost "
                                       "(float32)", "steady rel. L2 [%]"))
    model, err = min(best.items(), key=lambda kv: kv[1])
    ok = err <= BEST_WALL_GOAL
    print(f"best wall model at 20-40 across: {model} {err:.3%} (goal <= 1 %): "
          f"{'PASS' if ok else 'FAIL'}")
    return ok
