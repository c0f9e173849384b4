"""Hydrostatic tank (Adami, Hu & Adams 2012, sec. 6) against p = rho0 g (H - y0).

The exact pressure of a particle is the weight of the water above it; with the initial
height y0 of the particle this holds exactly after the column compresses slightly, so
``depth = H - y0``.  Pressure is compared depth-bin by depth-bin (bins 2 dx thick, deeper
than 0.1 H, i.e. away from the free surface where kernel truncation lowers p), at every
frame after settling (t >= ramp + 1 s).  Penetration: fluid particles outside the tank
interior, counted at every frame.
"""
from __future__ import annotations

import time

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.scenes.cases import load_case

H, WIDTH, RHO0, G = 0.9, 2.0, 1000.0, 1.0
GOAL = 0.02


def hydrostatic_scene(dx=0.02, precision="float32", t_end=4.0):
    return load_case("hydrostatic_tank").with_numerics(dx=dx, precision=precision, t_end=t_end)


def hydrostatic_errors(result) -> dict:
    sim = result.simulation
    fluid = np.asarray(sim.state.kind) == Kind.FLUID
    y0 = np.asarray(sim.state.r)[fluid, 1].astype(np.float64)
    depth = H - y0
    exact = RHO0 * G * depth
    dx = sim.scene.numerics.dx
    edges = np.arange(0.1 * H, H + 2 * dx, 2 * dx)
    which = np.digitize(depth, edges) - 1
    bins = [b for b in range(len(edges) - 1) if np.any(which == b)]
    settle = sim.scene.body_force_ramp + 1.0
    penetrations, per_frame, settled = 0, [], []
    for fr in result.frames:
        r = fr["r"][fluid]
        penetrations += int(np.sum((r[:, 0] < 0) | (r[:, 0] > WIDTH) | (r[:, 1] < 0)))
        if fr["t"] >= settle - 1e-9:
            p = fr["p"][fluid].astype(np.float64)
            settled.append(p)
            per_frame.append(_worst_bin(p, exact, which, bins))
    p_mean = np.mean(settled, axis=0)
    deep = depth >= 0.1 * H
    return {"time_averaged_bin_error": _worst_bin(p_mean, exact, which, bins),
            "worst_frame_bin_error": max(per_frame),
            "worst_particle_error_over_rho_g_H":
                float(np.max(np.abs(p_mean[deep] - exact[deep])) / (RHO0 * G * H)),
            "penetrations": penetrations, "settled_from": settle,
            "sound_crossings": (result.frames[-1]["t"] * sim.scene.materials[0].sound_speed / H)}


def _worst_bin(p, exact, which, bins):
    return max(abs(p[which == b].mean() - exact[which == b].mean()) / exact[which == b].mean()
               for b in bins)


def validate_hydrostatic(tier="full", precision="float32") -> bool:
    from quanta_jax.driver.run import run

    dx = {"coarse": 0.05, "full": 0.02, "study": 0.02}[tier]
    t0 = time.perf_counter()
    res = run(hydrostatic_scene(dx, precision), progress=False, log=None)
    wall = time.perf_counter() - t0
    e = hydrostatic_errors(res)
    ok = e["time_averaged_bin_error"] <= GOAL and e["penetrations"] == 0
    print(f"hydrostatic tank: dx = {dx} m, {res.simulation.state.n} particles, "
          f"{res.simulation.n_steps} steps, {precision}, wall {wall:.1f} s")
    print(f"  pressure vs depth, 2 dx bins deeper than 0.1 H, averaged over t >= "
          f"{e['settled_from']:g} s: max error {e['time_averaged_bin_error']:.3%} "
          f"(goal <= {GOAL:.0%}); worst single frame {e['worst_frame_bin_error']:.3%}")
    print(f"  worst single particle (time-averaged) |p - rho g (H - y0)| / (rho g H): "
          f"{e['worst_particle_error_over_rho_g_H']:.3%}")
    print(f"  wall penetrations over {e['sound_crossings']:.0f} sound-crossing times: "
          f"{e['penetrations']}  -> {'PASS' if ok else 'FAIL'}")
    return ok


def kinetic_energy_and_drift(result, settled_from=2.0) -> dict:
    """Long-run measures of a resting tank, over the frames at t >= ``settled_from``:
    kinetic energy over M g H (max over the first and the last third of the frames, to see
    growth), and the drift of the fluid's centre of mass height between the first and the
    last settled frame, in units of dx."""
    sim = result.simulation
    fluid = np.asarray(sim.state.kind) == Kind.FLUID
    m = np.asarray(sim.state.mass)[fluid].astype(np.float64)
    frames = [fr for fr in result.frames if fr["t"] >= settled_from - 1e-9]
    ke = np.array([0.5 * np.sum(m * np.sum(fr["v"][fluid].astype(np.float64) ** 2, 1))
                   for fr in frames]) / (m.sum() * G * H)
    y_cm = [np.sum(m * fr["r"][fluid, 1]) / m.sum() for fr in frames]
    third = max(1, len(frames) // 3)
    return {"ke_first_third": float(ke[:third].max()), "ke_last_third": float(ke[-third:].max()),
            "ke_max": float(ke.max()),
            "com_drift_over_dx": float(abs(y_cm[-1] - y_cm[0]) / sim.scene.numerics.dx)}
