"""Dam break stability (Colagrossi & Landrini 2003, J. Comput. Phys. 191:448, geometry):
a column H x 2H collapses in a tank 5.4 H long and splashes against the far wall; run to
t* = t sqrt(g / H) = 8.

Measured over every output frame (80 frames, every t* = 0.1): non-finite values, fluid
particles outside the tank interior (through a wall), total fluid mass inside the tank
against the initial mass, max |rho - rho0| / rho0 (goal < 3 %) and the largest speed, to
check c0 >= 10 u_max (u_max ~ 2 sqrt(g H), the dam-break front speed of Ritter's solution).
"""
from __future__ import annotations

import math
import time

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.scenes.cases import load_case

H, G, RHO0 = 0.6, 9.81, 1000.0
TANK = (3.24, 1.8)
DENSITY_GOAL = 0.03
T_STAR_END = 8.0


def dam_break_scene(dx=0.015, precision="float32"):
    return load_case("dam_break").with_numerics(dx=dx, precision=precision)


def dam_break_measures(result) -> dict:
    sim = result.simulation
    fluid = np.asarray(sim.state.kind) == Kind.FLUID
    mass = np.asarray(sim.state.mass)[fluid].astype(np.float64)
    finite, through, worst_rho, u_max, mass_err = True, 0, 0.0, 0.0, 0.0
    for fr in result.frames:
        r, v, rho = fr["r"][fluid], fr["v"][fluid], fr["rho"][fluid].astype(np.float64)
        finite &= bool(np.isfinite(r).all() and np.isfinite(v).all() and np.isfinite(rho).all())
        out = (r[:, 0] < 0) | (r[:, 0] > TANK[0]) | (r[:, 1] < 0)
        through += int(out.sum())
        mass_err = max(mass_err, abs(mass[~out].sum() - mass.sum()) / mass.sum())
        worst_rho = max(worst_rho, float(np.max(np.abs(rho / RHO0 - 1.0))))
        u_max = max(u_max, float(np.max(np.linalg.norm(v, axis=1))))
    c0 = sim.scene.materials[0].sound_speed
    return {"finite": finite, "through_wall": through, "mass_error": mass_err,
            "max_density_error": worst_rho, "u_max": u_max, "c0_over_u_max": c0 / u_max,
            "t_star_end": result.frames[-1]["t"] * math.sqrt(G / H)}


def validate_dam_break(tier="full", precision="float32") -> bool:
    from quanta_jax.driver.run import run

    dx = {"coarse": 0.04, "full": 0.015, "study": 0.015}[tier]
    t0 = time.perf_counter()
    res = run(dam_break_scene(dx, precision), progress=False, log=None)
    wall = time.perf_counter() - t0
    m = dam_break_measures(res)
    ok = (m["finite"] and m["through_wall"] == 0 and m["mass_error"] == 0
          and m["max_density_error"] < DENSITY_GOAL)
    print(f"dam break: dx = H / {H / dx:.0f}, {res.simulation.state.n} particles, "
          f"{res.simulation.n_steps} steps, {precision}, wall {wall:.1f} s, to t* = "
          f"{m['t_star_end']:.2f}")
    print(f"  max |rho - rho0| / rho0 = {m['max_density_error']:.2%} (goal < "
          f"{DENSITY_GOAL:.0%}); u_max = {m['u_max']:.3g} m/s = "
          f"{m['u_max'] / math.sqrt(G * H):.2f} sqrt(g H), c0 / u_max = "
          f"{m['c0_over_u_max']:.1f}")
    print(f"  through a wall: {m['through_wall']}, mass error {m['mass_error']:.1e}, finite "
          f"{m['finite']}  -> {'PASS' if ok else 'FAIL'}")
    return ok
