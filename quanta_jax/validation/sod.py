"""Sod (1978) shock tube against the exact Riemann solution, as a 2D strip.

Ideal gas gamma = 1.4; left (x < 0) rho = 1, p = 1; right rho = 0.125, p = 0.1; u = 0.
Reference values (copied from the project's reference data, section 4, which cites the
exact solution; star values also in Toro 2009, table 4.2/4.3 test 1): p* = 0.30313,
u* = 0.92745, rho*_L = 0.42632, rho*_R = 0.26557, shock speed 1.75216, rarefaction head
speed -1.18322.  A minimal 1D SPH (Monaghan alpha = 1, beta = 2, cubic spline) gives L1
errors of about 7e-3 (rho), 1.5e-2 (u), 8e-3 (p) with 200 particles in the left half and
4.6e-3 / 1.1e-2 / 5.4e-3 with 400 (same source; orientation, not a gate).

Set-up: equal spacing dx on both sides, masses m = rho dx^2 per material, domain
x in [-1, 1] periodic in x and across (y, a few rows).  Periodic x makes a second, mirrored
interface at x = +-1: its shock runs into the right gas to x = 1 - 1.752 t = 0.650 and its
rarefaction head into the left gas to x = -1 + 1.183 t = -0.763 at t = 0.2, so neither
reaches the measurement window [-0.5, 0.5] (plus a kernel support of at most 0.03).

L1 error of a field f at t = 0.2 over the window: sum_i V_i |f_i - f(x_i)| / sum_i V_i,
V_i = m_i / rho_i (an approximation of (1 / |window|) integral |f - f_exact| dx).
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from quanta_jax.physics.sph.kernels import KERNELS
from quanta_jax.scenes.cases import load_case
from quanta_jax.validation.analytic import riemann_solution
from quanta_jax.validation.figures import error_vs_time

GAMMA = 1.4
LEFT, RIGHT = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)  # (rho, u, p)
T_END = 0.2
WINDOW = (-0.5, 0.5)
PUBLISHED_STAR = {"p": 0.30313, "u": 0.92745, "rho_L": 0.42632, "rho_R": 0.26557}
REFERENCE_1D_L1 = {200: (7e-3, 1.5e-2, 8e-3), 400: (4.6e-3, 1.1e-2, 5.4e-3)}
# The multiphase (volume) forms of continuity and pressure: with particles of different
# mass across the contact, the standard forms ('continuity', 'pressure') blow up within two
# steps (measured at dx = 0.01: the light interface particle's density falls from 0.125 to
# 0.002 and it reaches |v| = 53).
SOD_EFFECTS = ("multiphase_continuity", "multiphase_pressure", "artificial_viscosity",
               "energy_equation", "artificial_heat_monaghan1992")
# (label, effects) variants of the heat options compared by the study on the equal-spacing
# set-up (the summation density is the equal-mass set-up's: with unequal masses the
# standard forms blow up at the contact, above).
VARIANTS = (
    ("heat Monaghan 1992", SOD_EFFECTS),
    ("heat Fulk 1994", SOD_EFFECTS[:-1] + ("artificial_heat_fulk1994",)),
    ("no artificial heat", SOD_EFFECTS[:-1]),
)


# Equal-mass set-up (the usual SPH Sod): the light side on a coarser lattice, spacing ratio
# 34 / 12 = 2.833 ~ sqrt(8) (masses equal to 0.35 %), per-particle h (h_over_dx x spacing,
# then following the summation density), summation density and the single-fluid forms.
# Measured (float32, cubic spline, load ~2): L1 rho 2.07e-2 / 1.40e-2 / 1.05e-2 at dense
# dx = 0.02 / 0.01 / 0.005.
EQUAL_MASS_EFFECTS = ("summation_density", "pressure", "artificial_viscosity", "energy_equation",
                      "artificial_heat_monaghan1992", "smoothing_length_evolution")
EQUAL_MASS_ROWS = (34, 12)  # rows across on the dense / light side


def equal_mass_sod_scene(n_dense: int = 100, precision: str = "float32",
                         effects=EQUAL_MASS_EFFECTS):
    """Sod with equal particle masses: ``n_dense`` columns per unit length on the left."""
    sc = load_case("sod_shock_tube")
    dx = 1.0 / n_dense
    width = EQUAL_MASS_ROWS[0] * dx
    coarse = width / EQUAL_MASS_ROWS[1]
    x_right = round(1.0 / coarse) * coarse  # the light side ends on its own lattice
    left, right = sc.groups
    return sc.replace(
        name=f"sod_equal_mass_{n_dense}", effects=tuple(effects),
        domain=dataclasses.replace(sc.domain, hi=(x_right, width)),
        groups=(dataclasses.replace(left, box=((-1.0, 0.0), (0.0, width))),
                dataclasses.replace(right, box=((0.0, 0.0), (x_right, width)),
                                    spacing=coarse)),
    ).with_numerics(dx=dx, precision=precision, output_times=(T_END,), t_end=T_END,
                    # bounds h growth (the cutoff); the light side's h only shrinks here
                    max_density_variation=0.1)


def rows_across(kernel: str, h_over_dx: float) -> int:
    """Rows across the periodic strip: the least even number >= 3 kernel cutoffs / dx
    (scene validation asks a periodic length of at least 3 cutoffs)."""
    n = math.ceil(3 * KERNELS[kernel].support * h_over_dx - 1e-9)
    return n + n % 2


def sod_scene(dx: float = 0.005, kernel: str = "cubic_spline", precision: str = "float32",
              effects=SOD_EFFECTS, h_over_dx=None):
    """The bundled case at spacing ``dx`` (2 / dx particles along x) with ``kernel``."""
    sc = load_case("sod_shock_tube")
    h_over_dx = h_over_dx or KERNELS[kernel].h_over_dx
    width = rows_across(kernel, h_over_dx) * dx
    left, right = sc.groups
    return sc.replace(
        name=f"sod_dx{dx:g}_{kernel}", effects=tuple(effects),
        domain=dataclasses.replace(sc.domain, hi=(1.0, width)),
        groups=(dataclasses.replace(left, box=((-1.0, 0.0), (0.0, width))),
                dataclasses.replace(right, box=((0.0, 0.0), (1.0, width)))),
    ).with_numerics(dx=dx, kernel=kernel, h_over_dx=h_over_dx, precision=precision,
                    output_times=(T_END,), t_end=T_END)


def sod_errors(frame, mass) -> dict:
    """L1 errors of rho, u, p over the window at the frame's time, NaN count, and the
    largest |v_y| (the strip must stay one-dimensional)."""
    x = frame["r"][:, 0].astype(np.float64)
    rho = frame["rho"].astype(np.float64)
    u = frame["v"][:, 0].astype(np.float64)
    p = frame["p"].astype(np.float64)
    inside = (x >= WINDOW[0]) & (x <= WINDOW[1])
    vol = (mass / rho)[inside]
    exact = riemann_solution(x[inside], frame["t"], LEFT, RIGHT, GAMMA)
    l1 = [float(np.sum(vol * np.abs(f[inside] - fe)) / np.sum(vol))
          for f, fe in zip((rho, u, p), exact)]
    finite = all(np.isfinite(frame[k]).all() for k in ("r", "v", "rho", "p", "e"))
    return {"rho": l1[0], "u": l1[1], "p": l1[2], "finite": finite,
            "max_vy": float(np.abs(frame["v"][:, 1]).max())}


def energy_totals(frame, mass) -> float:
    """Total energy sum_i m_i (|v_i|^2 / 2 + e_i) of a frame (float64 sum)."""
    v = frame["v"].astype(np.float64)
    return float(np.sum(mass * (0.5 * np.sum(v * v, -1) + frame["e"].astype(np.float64))))


def run_sod(dx=0.005, kernel="cubic_spline", precision="float32", effects=SOD_EFFECTS,
            output_times=(T_END,), equal_mass=False):
    """Run one Sod case; returns a row with the measured numbers and the result.
    ``equal_mass``: :func:`equal_mass_sod_scene` with 1 / dx dense columns per unit length."""
    from quanta_jax.driver.run import run

    sc = (equal_mass_sod_scene(round(1 / dx), precision) if equal_mass
          else sod_scene(dx, kernel, precision, effects)).with_numerics(output_times=output_times)
    t0 = time.perf_counter()
    res = run(sc, progress=False, log=None)
    wall = time.perf_counter() - t0
    mass = np.asarray(res.simulation.state.mass, dtype=np.float64)
    err = sod_errors(res.frames[-1], mass)
    e0, e1 = energy_totals(res.frames[0], mass), energy_totals(res.frames[-1], mass)
    row = dict(dx=dx, nx=round(2 / dx), particles=res.simulation.state.n,
               steps=res.simulation.n_steps, dt=res.simulation.dt, precision=precision,
               kernel=kernel, wall=wall, energy_drift=(e1 - e0) / e0, **err)
    return row, res


_HEAD = (f"{'dx':>8} {'along x':>7} {'particles':>9} {'steps':>6} {'dt':>9} {'kernel':>13} "
         f"{'prec':>7} {'wall s':>7} {'L1 rho':>8} {'L1 u':>8} {'L1 p':>8} {'dE/E':>9}")


def _line(r, label=""):
    return (f"{r['dx']:8.4g} {r['nx']:7d} {r['particles']:9d} {r['steps']:6d} {r['dt']:9.3e} "
            f"{r['kernel']:>13} {r['precision']:>7} {r['wall']:7.1f} {r['rho']:8.2e} "
            f"{r['u']:8.2e} {r['p']:8.2e} {r['energy_drift']:9.1e}  {label}")


def validate_sod(tier="full", precision="float32", variants=VARIANTS) -> bool:
    """The equal-mass set-up (:func:`equal_mass_sod_scene`) at dense spacing dx: coarse
    0.01; full 0.01 and 0.005, L1 errors must decrease with resolution and stay finite;
    study: 0.02, 0.01, 0.005, then the equal-spacing multi-fluid set-up (:func:`sod_scene`)
    with every kernel at dx = 0.01 and each (label, effects) variant of ``variants``, a
    table and figures in docs/figures/."""
    dxs = {"coarse": [0.01], "full": [0.01, 0.005], "study": [0.02, 0.01, 0.005]}[tier]
    print(f"Sod shock tube (2D strip), t = {T_END}, window {WINDOW}; exact p* = "
          f"{PUBLISHED_STAR['p']}, u* = {PUBLISHED_STAR['u']}")
    print(_HEAD)
    rows, points = [], []
    for dx in dxs:
        r, equal_mass_res = run_sod(dx, precision=precision, equal_mass=True)
        rows.append(r)
        points.append((f"equal mass, dx {dx:g}", r["wall"], r["rho"]))
        print(_line(r, "equal mass, summation"), flush=True)
    ok = all(r["finite"] for r in rows)
    ok &= all(a[k] > b[k] for a, b in zip(rows, rows[1:]) for k in ("rho", "u", "p"))
    if tier == "study":
        for name in KERNELS:
            r, _ = run_sod(0.01, name, precision)
            points.append((f"equal spacing, {name}", r["wall"], r["rho"]))
            print(_line(r, variants[0][0]), flush=True)
        for label, effects in variants[1:]:
            r, _ = run_sod(0.01, precision=precision, effects=effects)
            points.append((label, r["wall"], r["rho"]))
            print(_line(r, label), flush=True)
        fig = error_vs_time(points, f"docs/figures/sod_study_{precision}.png",
                            f"Sod shock tube, L1(rho) at t = 0.2, {precision}", "L1 error of rho")
        print(f"figure: {fig}")
        print(f"figure: {sod_profiles(equal_mass_res, 'docs/figures/sod_profiles.png')}")
    print("goal: finite, L1 errors decreasing with resolution:", "met" if ok else "MISSED")
    return ok


def sod_profiles(res, path):
    """rho, u, p against x at t = 0.2: particles and the exact solution."""
    from pathlib import Path

    import matplotlib.pyplot as plt

    fr = res.frames[-1]
    x = fr["r"][:, 0]
    xe = np.linspace(-1.0, 1.0, 2001)
    exact = riemann_solution(xe, fr["t"], LEFT, RIGHT, GAMMA)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(6, 7), dpi=120, sharex=True)
    for ax, f, fe, name in zip(axes, (fr["rho"], fr["v"][:, 0], fr["p"]), exact,
                               ("rho", "u", "p")):
        ax.plot(x, f, ".", ms=2, label=f"SPH ({res.simulation.scene.name})")
        ax.plot(xe, fe, "k-", lw=1, label="exact")
        ax.axvspan(-1.0, WINDOW[0], color="0.9")
        ax.axvspan(WINDOW[1], 1.0, color="0.9")
        ax.set_ylabel(name)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("x (grey: outside the measurement window)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
