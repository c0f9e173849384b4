"""QUANTA's gas cylinder: a rigid disc driven at Mach 2.48 through still air
(``quanta_jax/scenes/cases/gas_cylinder.toml``; reference numbers from gas dynamics in
``docs/reference-data.md``).

Measured per frame, from the disc's frame of reference:

* drag coefficient C_d = D / (0.5 rho_inf V^2 2R), D the fluid's force on the disc;
* nose pressure: the largest pressure of the fluid particles within one spacing of the
  stagnation line (|y - y_c| < 1.5 dx) and within 3 dx ahead of the nose;
* shock standoff: distance from the nose to where the density along the stagnation line
  first falls below (1 + 3.309) / 2 rho_inf going upstream (mid-jump);
* density behind the shock: the median density on the stagnation line between the nose
  (+ 1.5 dx) and half the standoff;
* penetration: fluid particles closer to the disc centre than R.
"""
from __future__ import annotations

import time

import numpy as np

from quanta_jax.scenes.cases import load_case

V, R, RHO_INF, P_INF = 927.9, 0.1, 1.0, 1.0e5
PITOT = 8.40e5  # stagnation pressure (Rayleigh Pitot formula, M = 2.48)
STANDOFF = 0.0825  # Billig 0.386 exp(4.67 / M^2) R
DENSITY_JUMP = 3.309  # normal shock
CD_QUANTA = 1.28
GOALS = {"cd": 0.05, "pitot": 0.05, "standoff": 0.15}  # issue 5


def gas_cylinder_scene(coupling="dummy_particle_coupling", dx=1 / 150, precision="float32"):
    sc = load_case("gas_cylinder")
    effects = tuple(e for e in sc.effects if not e.endswith("_coupling")) + (coupling,)
    return sc.replace(effects=effects).with_numerics(dx=dx, precision=precision)


def frame_measures(frame, kind, dx) -> dict:
    fluid = kind == 0
    r, rho, p = frame["r"][fluid], frame["rho"][fluid], frame["p"][fluid]
    c = frame["disc_r"][0]
    rel = r - c
    dist = np.linalg.norm(rel, axis=1)
    ahead = (np.abs(rel[:, 1]) < 1.5 * dx) & (rel[:, 0] > R)
    x = rel[ahead, 0] - R
    order = np.argsort(x)
    x, rho_l, p_l = x[order], rho[ahead][order], p[ahead][order]
    below = np.flatnonzero(rho_l < 0.5 * (1.0 + DENSITY_JUMP) * RHO_INF)
    standoff = float(x[below[0]]) if len(below) else float("nan")
    behind = (x > 1.5 * dx) & (x < 0.5 * standoff)
    q = 0.5 * RHO_INF * V * V * 2 * R
    return {"t": float(frame["t"]), "cd": float(-frame["body_fluid_force"][0, 0] / q),
            "nose_pressure": float(p_l[x < 3 * dx].max()) if np.any(x < 3 * dx) else np.nan,
            "standoff": standoff,
            "density_behind": float(np.median(rho_l[behind])) if behind.any() else np.nan,
            "inside": int(np.sum(dist < R))}


def gas_cylinder(coupling="dummy_particle_coupling", dx=1 / 150, precision="float32"):
    from quanta_jax.driver.run import run

    t0 = time.perf_counter()
    res = run(gas_cylinder_scene(coupling, dx, precision), progress=False, log=None)
    wall = time.perf_counter() - t0
    kind = np.asarray(res.simulation.state.fluid.kind)
    rows = [frame_measures(f, kind, dx) for f in res.frames[1:]]
    return {"rows": rows, "particles": int(np.sum(kind == 0)), "steps": res.log["steps"],
            "wall_s": wall}


def validate_gas_cylinder(tier="coarse", precision="float32") -> bool:
    dx = {"coarse": 1 / 150, "full": 1 / 300, "study": 1 / 300}[tier]
    ok = True
    for coupling in ("dummy_particle_coupling", "momentum_exchange_coupling"):
        out = gas_cylinder(coupling, dx, precision)
        last = out["rows"][-1]
        print(f"gas cylinder, {coupling}: D/dx = {2 * R / dx:.0f}, {out['particles']} gas "
              f"particles, {out['steps']} steps, {precision}, wall {out['wall_s']:.0f} s")
        print("| t [ms] | C_d | nose p [Pa] | standoff [mm] | rho behind shock | inside |")
        print("|---|---|---|---|---|---|")
        for m in out["rows"][::2] + ([last] if len(out["rows"]) % 2 == 0 else []):
            print(f"| {1e3 * m['t']:.2f} | {m['cd']:.3f} | {m['nose_pressure']:.3e} | "
                  f"{1e3 * m['standoff']:.1f} | {m['density_behind']:.2f} | {m['inside']} |")
        met = (abs(last["cd"] / CD_QUANTA - 1) < GOALS["cd"]
               and abs(last["nose_pressure"] / PITOT - 1) < GOALS["pitot"]
               and abs(last["standoff"] / STANDOFF - 1) < GOALS["standoff"]
               and max(m["inside"] for m in out["rows"]) == 0)
        print(f"  at t = {1e3 * last['t']:.2f} ms vs C_d {CD_QUANTA}, Pitot {PITOT:.3g} Pa, "
              f"standoff {1e3 * STANDOFF:.0f} mm, jump {DENSITY_JUMP}, no particle inside "
              f"-> {'PASS' if met else 'FAIL'}")
        if coupling == "dummy_particle_coupling":
            ok &= met
    return ok
