"""Piston wavemaker in a flat-bottomed tank against linear wavemaker theory.

A vertical paddle (a wall group with ``[groups.motion]``, ``physics.sph.wall_motion``) moves
x(t) = S/2 sin(omega t) tanh^2(t / T) in water of depth h.  Linear theory (Dean & Dalrymple
1991, Water Wave Mechanics, sec. 6.2, eq. 6.24) gives the far-field wave height

    H / S = 2 (cosh 2kh - 1) / (sinh 2kh + 2kh),      omega^2 = g k tanh kh,

beyond the evanescent modes (they decay as exp(-k_1 x), k_1 h > pi / 2).  The surface
elevation is read at a gauge 3 h from the paddle as the fluid area per unit length under a
Gaussian window (sigma = 2 dx), whose attenuation exp(-(k sigma)^2 / 2) of a sinusoid is
divided out; a sinusoid of frequency omega is fitted to it over two periods after the front
has passed and before the reflection from the far wall returns (group velocity c_g), and
H = 2 x its amplitude.  No particle may pass through the paddle or the floor.
"""
from __future__ import annotations

import math
import time

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.model import Scene

G, DEPTH = 9.81, 0.4
STROKE_OVER_DEPTH = 0.05  # linear: H / L <= 0.03 at kh = 2
GAUGE = 3.0  # gauge distance from the paddle [depths]
GOAL = 0.10  # |H/S - theory| / theory, at h / dx = 20
# the coarse tier (h / dx = 10) loses more on the way to the gauge (kh = 1: -15 %, kh = 2:
# -14 %): its own bound, so that the default suite sees a regression
TIERS = {"coarse": {"kh": (2.0,), "cells": 10, "goal": 0.20},
         "full": {"kh": (0.5, 1.0, 2.0), "cells": 20, "goal": GOAL}}


def piston_height_over_stroke(kh: float) -> float:
    """Linear piston wavemaker theory: H / S = 2 (cosh 2kh - 1) / (sinh 2kh + 2kh)."""
    return 2 * (math.cosh(2 * kh) - 1) / (math.sinh(2 * kh) + 2 * kh)


def wave(kh: float, depth: float = DEPTH) -> dict:
    """Period, wavelength and group velocity of the linear wave of relative depth kh."""
    k = kh / depth
    omega = math.sqrt(G * k * math.tanh(kh))
    c = omega / k
    return {"k": k, "omega": omega, "period": 2 * math.pi / omega,
            "wavelength": 2 * math.pi / k,
            "group_velocity": 0.5 * c * (1 + 2 * kh / math.sinh(2 * kh))}


def window(kh: float, depth: float = DEPTH) -> tuple:
    """(start, end) of the fit [s]: two periods from ~2.5 periods after the front reaches
    the gauge (ramp, dispersion of the front), ending before the far wall's reflection."""
    w = wave(kh, depth)
    start = GAUGE * depth / w["group_velocity"] + 2.5 * w["period"]
    return start, start + 2 * w["period"]


def tank_length(kh: float, depth: float = DEPTH) -> float:
    """Tank length [m] such that the reflection reaches the gauge after the fit window,
    rounded up to 0.4 m (a multiple of both tiers' spacings)."""
    w = wave(kh, depth)
    need = 0.5 * (w["group_velocity"] * window(kh, depth)[1] + GAUGE * depth) * 1.1
    return 0.4 * math.ceil(need / 0.4)


def wavemaker_scene(kh: float = 1.0, cells: int = 20, precision: str = "float32",
                    stroke: float | None = None, length: float | None = None) -> Scene:
    """The bundled ``piston_wavemaker`` case set to relative depth ``kh`` (the period),
    ``cells`` particles over the depth and a tank long enough for the fit window (or
    ``length`` [m], a multiple of 0.4)."""
    data = load_case("piston_wavemaker").to_dict()
    w = wave(kh)
    length = tank_length(kh) if length is None else length
    dx = DEPTH / cells
    data["numerics"] |= {"dx": dx, "precision": precision, "t_end": window(kh)[1],
                         "output_every": w["period"] / 16}
    data["domain"]["hi"][0] = length + 0.3
    groups = {g["name"]: g for g in data["groups"]}
    for g in groups.values():
        g["box"][1][0] = length
    groups["paddle"]["motion"]["parameters"] |= {
        "period": w["period"], "stroke": STROKE_OVER_DEPTH * DEPTH if stroke is None else stroke}
    return Scene.from_dict(data)


def gauge_elevation(frames, fluid, mass, x_gauge: float, sigma: float) -> np.ndarray:
    """Surface elevation at ``x_gauge`` per frame, less its first frame's: the fluid area
    sum_i (m_i / rho_i) phi(x_i - x_gauge) per unit length, phi a unit Gaussian of width
    ``sigma``."""
    out = []
    for fr in frames:
        x = fr["r"][fluid, 0].astype(np.float64)
        area = mass / fr["rho"][fluid].astype(np.float64)
        phi = np.exp(-0.5 * ((x - x_gauge) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi))
        out.append(np.sum(area * phi))
    out = np.asarray(out)
    return out - out[0]


def fitted_height(t, eta, omega: float, t0: float, t1: float) -> float:
    """2 x the amplitude of a cos(omega t) + b sin(omega t) + c least-squares fitted to
    ``eta`` over [t0, t1]."""
    sel = (t >= t0) & (t <= t1)
    basis = np.stack([np.cos(omega * t[sel]), np.sin(omega * t[sel]), np.ones(sel.sum())], 1)
    (a, b, _), *_ = np.linalg.lstsq(basis, eta[sel], rcond=None)
    return 2 * math.hypot(a, b)


def wavemaker_result(result, kh: float) -> dict:
    sim = result.simulation
    scene = sim.scene
    dx = scene.numerics.dx
    kind = np.asarray(sim.state.kind)
    fluid = kind == Kind.FLUID
    mass = np.asarray(sim.state.mass)[fluid].astype(np.float64)
    w = wave(kh)
    sigma = 2 * dx
    t = np.array([fr["t"] for fr in result.frames])
    eta = gauge_elevation(result.frames, fluid, mass, GAUGE * DEPTH, sigma)
    eta /= math.exp(-0.5 * (w["k"] * sigma) ** 2)
    t0, t1 = window(kh)
    height = fitted_height(t, eta, w["omega"], t0, t1)
    motion = {g.name: g for g in scene.groups}["paddle"].motion
    stroke = motion.parameters["stroke"]
    theory = piston_height_over_stroke(kh)
    # a fluid particle behind the paddle's face or below the floor
    paddle = np.zeros(len(kind), bool)
    paddle[next(m.index for m in sim.model.wall_motion if m.name == "paddle")] = True
    through = 0
    for fr in result.frames:
        face = fr["r"][paddle, 0].max() - 0.5 * dx
        r = fr["r"][fluid]
        through += int(np.sum((r[:, 0] < face) | (r[:, 1] < 0)))
    return {"kh": kh, "height_over_stroke": height / stroke, "theory": theory,
            "error": height / stroke / theory - 1, "wave_height": height,
            "steepness": height / w["wavelength"], "through_walls": through,
            "period": w["period"], "particles": int(len(kind)), "steps": sim.n_steps,
            "t": t, "eta": eta, "window": (t0, t1)}


def validate_wavemaker(tier="full", precision="float32", figure=True) -> bool:
    from quanta_jax.driver.run import run

    if tier not in TIERS:
        tier = "full"
    spec, rows, ok = TIERS[tier], [], True
    for kh in spec["kh"]:
        t0 = time.perf_counter()
        res = run(wavemaker_scene(kh, spec["cells"], precision), progress=None, log=None)
        row = wavemaker_result(res, kh) | {"wall_s": time.perf_counter() - t0}
        rows.append(row)
        good = abs(row["error"]) <= spec["goal"] and row["through_walls"] == 0
        ok &= good
        print(f"piston wavemaker kh = {kh:g}: h / dx = {spec['cells']}, {row['particles']} "
              f"particles, {row['steps']} steps, {precision}, wall {row['wall_s']:.0f} s")
        print(f"  H / S = {row['height_over_stroke']:.4f} vs linear theory {row['theory']:.4f}"
              f" ({row['error']:+.2%}, goal within {spec['goal']:.0%}); H / L = "
              f"{row['steepness']:.4f}; fluid through the paddle or floor: "
              f"{row['through_walls']} -> {'PASS' if good else 'FAIL'}")
    if figure:
        print("  figure:", _figure(rows, tier, f"out/wavemaker_{tier}_{precision}.png"))
    return ok


def _figure(rows, tier, path):
    from quanta_jax.validation.figures import plt, save_figure

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    for r in rows:
        ax.plot(r["t"] / r["period"], r["eta"] / (STROKE_OVER_DEPTH * DEPTH),
                label=f"kh = {r['kh']:g}")
        ax.axvspan(*(np.array(r["window"]) / r["period"]), alpha=0.08)
    ax.set(xlabel="t / T", ylabel="eta / S at the gauge (x = 3 h)",
           title="surface elevation (fit windows shaded)")
    ax.legend()
    kh = np.linspace(0.2, 3.0, 200)
    bx.plot(kh, [piston_height_over_stroke(k) for k in kh], "k-", label="linear theory")
    bx.plot([r["kh"] for r in rows], [r["height_over_stroke"] for r in rows], "o",
            label=f"quanta_jax ({tier} tier)")
    bx.set(xlabel="kh", ylabel="H / S", title="piston wavemaker")
    bx.legend()
    return save_figure(fig, path, dpi=110)
