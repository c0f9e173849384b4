"""Lid-driven cavity against Ghia, Ghia & Shin 1982 (Re = 100, 400, 1000) and a Stokes-regime
stream-function solve (Re = 1, QUANTA's case).

Profiles: u(x = L/2, y) on the vertical centreline and v(x, y = L/2) on the horizontal
centreline, at the reference points, from a Shepard-normalised SPH interpolation over the
fluid particles (Shepard 1968; Monaghan 2005, Rep. Prog. Phys. 68:1703, sec. 3),

    u(x) = sum_f V_f u_f W(x - r_f, h) / sum_f V_f W(x - r_f, h),   V_f = m_f / rho_f,

with the scene's kernel and h.  Wall particles are left out (their velocity is a boundary
value, not the flow at their position).  The boundary points of the tables (y = 0, 1 and
x = 0, 1) are imposed values, not results, and are left out of the errors:

    mean error = mean_k |u_k - u_ref,k| / U   over the 15 + 15 interior points,
    max error  = max_k  |u_k - u_ref,k| / U.

Steady state: the change of the profiles between the last two frames (one L/U apart for
Re >= 100) is reported with the error.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

import quanta_jax.validation.cavity_reference as ref
from quanta_jax.core.state import Kind
from quanta_jax.physics.sph.kernels import KERNELS
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.derived import smoothing_length, wall_layers_needed
from quanta_jax.scenes.model import Group, SceneDomain
from quanta_jax.validation.figures import error_vs_time

# mean absolute error goals in units of U (issue 3)
GOALS = {100: 0.02, 1000: 0.03}
INTERIOR = slice(1, -1)  # reference points without the two boundary values
BASE_EFFECTS = ("continuity", "delta_sph", "pressure", "viscosity", "adami_walls")
# density options of the study (the first is the bundled case's)
DENSITY_VARIANTS = (
    ("delta-SPH", BASE_EFFECTS),
    ("continuity", tuple(e for e in BASE_EFFECTS if e != "delta_sph")),
    ("summation", ("summation_density",) + BASE_EFFECTS[2:]),
)


def cavity_groups(L: float, dx: float, layers: int, lid_speed: float, material: str):
    """Fluid filling [0, L]^2; fixed walls on the left, right and bottom up to y = L
    (``layers`` rows, bottom corners included); the lid: ``layers`` rows above y = L over the
    whole width including the top corners, at velocity (lid_speed, 0).  The three groups
    tile the lattice without a doubled particle."""
    ext = layers * dx
    return (Group("fluid", "fluid", material, ((0.0, 0.0), (L, L))),
            Group("walls", "wall", material, ((0.0, 0.0), (L, L)),
                  frame=("left", "right", "bottom"), layers=layers),
            Group("lid", "wall", material, ((-ext, L), (L + ext, L + ext)),
                  velocity=(lid_speed, 0.0)))


def cavity_scene(re: int = 100, n_across: int = 50, kernel: str = "cubic_spline",
                 precision: str = "float32", t_end: float | None = None,
                 effects: tuple | None = None):
    """The bundled cavity ('cavity_re1' for re = 1, else 'cavity' with nu = U L / re) at
    ``n_across`` fluid particles across, with ``kernel`` at its own h / dx, and walls as
    deep as the kernel support needs.  ``t_end`` in seconds (the Re >= 100 case has
    L/U = 1 s); frames as in the bundled case (every L/U; Re = 1: every 0.025 s)."""
    sc = load_case("cavity_re1" if re == 1 else "cavity")
    fluid = next(g for g in sc.groups if g.kind == "fluid")
    lid = next(g for g in sc.groups if g.name == "lid")
    L, U = fluid.box[1][0], lid.velocity[0]
    mat = sc.materials[0]
    if re != 1:
        mat = dataclasses.replace(mat, viscosity=U * L / re)
    dx = L / n_across
    sc = sc.replace(name=f"{sc.name}_re{re}_{n_across}", materials=(mat,),
                    effects=tuple(effects) if effects is not None else sc.effects)
    sc = sc.with_numerics(dx=dx, kernel=kernel, h_over_dx=KERNELS[kernel].h_over_dx,
                          precision=precision)
    if t_end is not None:
        sc = sc.with_numerics(t_end=t_end)
    layers = wall_layers_needed(sc)
    margin = (layers + 2) * dx
    return sc.replace(groups=cavity_groups(L, dx, layers, U, mat.name),
                      domain=SceneDomain(lo=(-margin, -margin), hi=(L + margin, L + margin)))


def shepard_interpolate(points, r, values, volume, kernel, h):
    """Shepard-normalised SPH interpolation of ``values`` (n,) or (n, k) at ``points`` (m, 2)
    from particles at ``r`` with volumes ``volume`` (float64, dense: for post-processing)."""
    d = np.linalg.norm(points[:, None, :] - r[None, :, :], axis=-1)
    w = np.asarray(kernel.w(d, h), dtype=np.float64) * volume[None, :]
    return (w @ values) / w.sum(axis=1)[:, None if values.ndim > 1 else Ellipsis]


def centreline_profiles(frame, scene, kind):
    """(u / U at x = L/2, y = Y L; v / U at x = X L, y = L/2) of one frame."""
    fluid_group = next(g for g in scene.groups if g.kind == "fluid")
    L = fluid_group.box[1][0]
    U = next(g for g in scene.groups if g.name == "lid").velocity[0]
    fluid = kind == Kind.FLUID
    r = frame["r"][fluid].astype(np.float64) / L
    v = frame["v"][fluid].astype(np.float64) / U
    volume = 1.0 / frame["rho"][fluid].astype(np.float64)  # m_f is the same for all
    kern, h = KERNELS[scene.numerics.kernel], smoothing_length(scene) / L
    on_vertical = np.stack([np.full_like(ref.Y, 0.5), ref.Y], 1)
    on_horizontal = np.stack([ref.X, np.full_like(ref.X, 0.5)], 1)
    u = shepard_interpolate(on_vertical, r, v[:, 0], volume, kern, h)
    w = shepard_interpolate(on_horizontal, r, v[:, 1], volume, kern, h)
    return u, w


def profile_errors(u, v, re):
    """Mean and max |error| / U over the interior reference points (misprints skipped)."""
    du = np.abs(u - ref.U_CENTRELINE[re])[INTERIOR]
    dv = np.abs(v - ref.V_CENTRELINE[re])[INTERIOR]
    err = np.concatenate([du, dv])
    err = err[np.isfinite(err)]
    return {"mean": float(err.mean()), "max": float(err.max()),
            "mean_u": float(np.nanmean(du)), "mean_v": float(np.nanmean(dv))}


def run_cavity(re=100, n_across=50, kernel="cubic_spline", precision="float32", t_end=None,
               effects=None, log=None, average=1):
    """Run one cavity; returns a row: errors of the profiles averaged over the last
    ``average`` frames (1: the last frame), the change between the last two frames
    (steady-state check), particles, steps, dt, wall time."""
    from quanta_jax.driver.run import run

    sc = cavity_scene(re, n_across, kernel, precision, t_end, effects)
    t0 = time.perf_counter()
    res = run(sc, progress=False, log=log)
    wall = time.perf_counter() - t0
    kind = np.asarray(res.simulation.state.kind)
    u, v = centreline_profiles(res.frames[-1], sc, kind)
    u_prev, v_prev = centreline_profiles(res.frames[-2], sc, kind)
    change = float(max(np.abs(u - u_prev).max(), np.abs(v - v_prev).max()))
    if average > 1:
        u, v = np.mean([centreline_profiles(f, sc, kind) for f in res.frames[-average:]], 0)
    return dict(re=re, across=n_across, kernel=kernel, precision=precision,
                particles=res.simulation.state.n, fluid=int(np.sum(kind == Kind.FLUID)),
                steps=res.simulation.n_steps, dt=res.simulation.dt, wall=wall,
                t=res.frames[-1]["t"], t_prev=res.frames[-2]["t"], change=change,
                u=u, v=v, **profile_errors(u, v, re))


def _print_row(row):
    print(f"Re = {row['re']}: {row['across']} x {row['across']} fluid ({row['particles']} "
          f"particles with walls), {row['kernel']}, dt = {row['dt']:.3g} s, {row['steps']} "
          f"steps, {row['precision']}, wall {row['wall']:.1f} s")
    print(f"  at t = {row['t']:.4g} s: mean |error| = {row['mean']:.4f} U (u {row['mean_u']:.4f},"
          f" v {row['mean_v']:.4f}), max |error| = {row['max']:.4f} U; max change since "
          f"t = {row['t_prev']:.4g} s: {row['change']:.2e} U")


def _print_profiles(row):
    re = row["re"]
    print(f"  {'y':>7} {'u':>9} {'u ref':>9}   {'x':>7} {'v':>9} {'v ref':>9}")
    for k in range(len(ref.Y)):
        print(f"  {ref.Y[k]:7.4f} {row['u'][k]:9.5f} {ref.U_CENTRELINE[re][k]:9.5f}   "
              f"{ref.X[k]:7.4f} {row['v'][k]:9.5f} {ref.V_CENTRELINE[re][k]:9.5f}")


def _goal(row):
    goal = GOALS.get(row["re"])
    if goal is None:
        return True
    ok = row["mean"] <= goal
    print(f"  goal mean |error| <= {goal} U at Re = {row['re']}: {'met' if ok else 'MISSED'} "
          f"({row['mean']:.4f} U at {row['across']} x {row['across']})")
    return ok


def validate_cavity(tier="full", precision="float32") -> bool:
    """coarse: Re = 100 at 20 x 20 to t = 10 L/U; full: Re = 100 and 400 at 50 x 50 to
    t = 10 and 20 L/U, Re = 1000 at 100 x 100 to t = 40 L/U (3873 s on 2 cores, partly
    shared; 50 x 50 misses the goal by 2x); study: the cost table of :func:`cavity_study`."""
    if tier == "study":
        return cavity_study(precision=precision)
    cases = {"coarse": [(100, 20, 10.0)],
             "full": [(100, 50, 10.0), (400, 50, 20.0), (1000, 100, 40.0)]}[tier]
    ok = True
    for re, n, t_end in cases:
        row = run_cavity(re, n, precision=precision, t_end=t_end)
        _print_row(row)
        _print_profiles(row)
        ok &= _goal(row)
    return ok


def validate_cavity_re1(tier="full", precision="float32") -> bool:
    """QUANTA's Re = 1 cavity (40 x 40; coarse 20 x 20) at t = 0.125 s."""
    n = {"coarse": 20, "full": 40, "study": 40}[tier]
    row = run_cavity(1, n, precision=precision)
    _print_row(row)
    _print_profiles(row)
    return True


def cavity_study(resolutions=(20, 30, 50), kernels=tuple(KERNELS), kernel_across=20,
                 variants=DENSITY_VARIANTS, precision="float32",
                 re=100, t_end=10.0, figure="docs/figures/cavity_study_{precision}.png"):
    """Accuracy against cost at Re = 100: each resolution with the cubic spline, each kernel
    at ``kernel_across``, each effect variant ``(label, effects)`` at ``kernel_across`` with
    the cubic spline.  Prints the table and writes the log-log error-vs-wall-time figure."""
    runs = [(n, "cubic_spline", variants[0]) for n in resolutions]
    runs += [(kernel_across, k, variants[0]) for k in kernels]
    runs += [(kernel_across, "cubic_spline", v) for v in variants[1:]]
    seen, rows = set(), []
    print(f"{'across':>6} {'kernel':>12} {'variant':>11} {'particles':>9} {'steps':>6} "
          f"{'dt [s]':>9} {'precision':>9} {'wall [s]':>8} {'mean err/U':>10} "
          f"{'max err/U':>9} {'change/U':>9}")
    for n, kernel, (label, effects) in runs:
        if (n, kernel, label) in seen:
            continue
        seen.add((n, kernel, label))
        row = run_cavity(re, n, kernel, precision, t_end, effects) | {"variant": label}
        rows.append(row)
        print(f"{n:6d} {kernel:>12} {label:>11} {row['particles']:9d} {row['steps']:6d} "
              f"{row['dt']:9.3g} {precision:>9} {row['wall']:8.1f} {row['mean']:10.4f} "
              f"{row['max']:9.4f} {row['change']:9.2e}", flush=True)
    if figure:
        points = [(f"{r['across']} {r['kernel']}"
                   + ("" if r["variant"] == variants[0][0] else f" {r['variant']}"),
                   r["wall"], 100 * r["mean"]) for r in rows]
        path = error_vs_time(points, figure.format(precision=precision),
                             f"cavity Re = {re}, t = {t_end:g} L/U: mean |error| vs Ghia 1982, "
                             f"{precision}", "mean |error| [% of U]")
        print(f"figure: {path}")
    return True
