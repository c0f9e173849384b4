"""Analytical checks of the BPM-SPH coupling (``../docs/validation.md``, "Coupling").

* Submerged cylinder at rest (Archimedes): a fixed disc of radius R in water at rest under
  g feels the vertical force rho g pi R^2 per metre of depth, exactly.  The fluid is brought
  to rest by ramping g in over ``body_force_ramp`` (many acoustic periods 4 H / c0, so
  little sloshing is left); the force is averaged over the last ``AVERAGE_WINDOW`` seconds
  (two acoustic periods) to remove what is.
* Released cylinder (added mass): the same disc with s = rho_s / rho_f, held until the fluid
  has settled and then released, starts to move with a0 = g (s - 1) / (s + 1) (2D added
  mass = displaced mass).  a0 is the slope of a straight-line fit of the disc's velocity
  over t in [3 R / c0, RELEASE_WINDOW] after release: the added mass builds up as the
  pressure wave crosses the body (R / c0), and the disc has moved only ~1 % of R by the end.
"""
from __future__ import annotations

import dataclasses
import math
import time

import jax.numpy as jnp
import numpy as np

from quanta_jax.core.discs import DiscKind
from quanta_jax.scenes.cases import load_case
from quanta_jax.validation.figures import error_vs_time

BUOYANCY_GOAL = 0.02  # issue 5: within 2 % with the dummy-particle coupling
RELEASE_GOAL = 0.05  # issue 5: a0 within 5 % with the dummy-particle coupling
AVERAGE_WINDOW = 0.6  # [s], two acoustic periods of the 0.6 m tank (scaled with sqrt(H))
RELEASE_WINDOW = 0.12  # [s] after release
RELEASE_VISCOSITY = 1e-6  # [m^2/s] water, after release
COUPLINGS = ("dummy_particle_coupling", "momentum_exchange_coupling")


def submerged_scene(coupling="dummy_particle_coupling", dx=0.02, precision="float32",
                    density=2000.0, tank=0.6):
    """The bundled case with a tank ``tank`` metres wide and deep (the disc in its centre;
    c0 = 10 sqrt(g H), the gravity ramp and the run scaled with the acoustic period)."""
    sc = load_case("submerged_cylinder")
    effects = tuple(e for e in sc.effects if e not in COUPLINGS) + (coupling,)
    solids = (dataclasses.replace(sc.solids[0], density=density),)
    k = math.sqrt(tank / 0.6)
    water = dataclasses.replace(sc.materials[0], sound_speed=10 * math.sqrt(tank))
    fluid, walls = sc.groups
    groups = (dataclasses.replace(fluid, box=((0.0, 0.0), (tank, tank))),
              dataclasses.replace(walls, box=((0.0, 0.0), (tank, tank + 0.1))))
    disc = dataclasses.replace(sc.discs[0], positions=((tank / 2, tank / 2),))
    domain = dataclasses.replace(sc.domain, hi=(tank + 0.2, tank + 0.3))
    return sc.replace(effects=effects, solids=solids, materials=(water,), groups=groups,
                      discs=(disc,), domain=domain, body_force_ramp=1.5 * k).with_numerics(
        dx=dx, precision=precision, t_end=2.5 * k, output_every=0.05 * k)


def _geometry(scene):
    sc = scene
    rho = sc.materials[0].density
    g = -sc.body_force[1]
    R = sc.discs[0].radii[0]
    return rho, g, R


def buoyancy(coupling="dummy_particle_coupling", dx=0.02, precision="float32",
             tank=0.6) -> dict:
    """Run the fixed submerged disc; the time-averaged vertical fluid force / rho g pi R^2."""
    from quanta_jax.driver.run import run

    scene = submerged_scene(coupling, dx, precision, tank=tank)
    t0 = time.perf_counter()
    res = run(scene, progress=False, log=None)
    wall = time.perf_counter() - t0
    rho, g, R = _geometry(scene)
    exact = rho * g * math.pi * R * R
    t = np.array([f["t"] for f in res.frames])
    fy = np.array([f["body_fluid_force"][0, 1] for f in res.frames])
    late = t >= t[-1] - AVERAGE_WINDOW * math.sqrt(tank / 0.6) - 1e-9
    ratio = float(fy[late].mean() / exact)
    return {"coupling": coupling, "dx": dx, "R_over_dx": R / dx, "ratio": ratio,
            "error": abs(ratio - 1.0), "wobble": float(fy[late].std() / exact),
            "fx_over_exact": float(np.abs([f["body_fluid_force"][0, 0]
                                           for f in res.frames]).max() / exact),
            "particles": res.simulation.state.n, "steps": res.log["steps"], "wall_s": wall,
            "result": res}


def released_acceleration(coupling="dummy_particle_coupling", dx=0.02, s=2.0,
                          precision="float32", settled=None, tank=0.6) -> dict:
    """Settle the fluid around the held disc, release it, fit its initial acceleration.
    ``settled``: a :func:`buoyancy` result of the same set-up to start from."""
    from quanta_jax.driver.prepare import prepare
    from quanta_jax.driver.run import run

    scene = submerged_scene(coupling, dx, precision, density=s * 1000.0, tank=tank)
    rho, g, R = _geometry(scene)
    t0 = time.perf_counter()
    if settled is None:
        settled = buoyancy(coupling, dx, precision, tank)
    held = settled["result"].state
    window = RELEASE_WINDOW
    # water's viscosity from release on: the tank's nu = 0.01 m^2/s (it damps the sloshing
    # while the fluid settles) would add a viscous drag of the size of the added mass
    water = dataclasses.replace(scene.materials[0], viscosity=RELEASE_VISCOSITY)
    free = scene.replace(discs=(dataclasses.replace(scene.discs[0], kind="free"),),
                         materials=(water,))
    free = free.with_numerics(t_end=window, output_every=window / 24)
    sim = prepare(free)
    # the held disc's state, with the released disc's mass, now free
    discs = held.discs.replace(kind=jnp.full_like(held.discs.kind, int(DiscKind.FREE)),
                               mass=sim.state.discs.mass, inertia=sim.state.discs.inertia)
    start = held.replace(discs=discs)
    sim = dataclasses.replace(sim, state=sim.init(start, settled["result"].nbrs, sim.params),
                              nbrs=settled["result"].nbrs)
    res = run(sim, progress=False, log=None)
    wall = time.perf_counter() - t0
    step0 = int(held.step)
    t = np.array([(f["step"] - step0) * sim.dt for f in res.frames])
    vy = np.array([f["disc_v"][0, 1] for f in res.frames])
    c0 = scene.materials[0].sound_speed
    fit = t >= 3 * R / c0
    a0 = float(np.polyfit(t[fit], vy[fit], 1)[0])
    exact = -g * (s - 1) / (s + 1)
    return {"coupling": coupling, "dx": dx, "s": s, "a0": a0, "exact": exact,
            "error": abs(a0 / exact - 1.0), "moved_over_R": float(
                abs(res.frames[-1]["disc_u"][0, 1] - held.discs.u[0, 1]) / R),
            "wall_s": wall}


def validate_coupling(tier="full", precision="float32",
                      figure="docs/figures/submerged_cylinder_{tier}_{precision}.png") -> bool:
    """Buoyancy and added mass, both couplings; the goals hold for the dummy coupling.
    Also writes the buoyancy error against wall time of every run (``figure``)."""
    runs = {"coarse": [(0.6, 0.02)], "full": [(1.2, 0.02), (1.2, 0.01)],
            "study": [(0.6, 0.04), (0.6, 0.02), (1.2, 0.02), (1.2, 0.01)]}[tier]
    ok = True
    print(f"coupling checks, {precision}: fixed disc R = 0.1 m in a square tank; released "
          "at s = 2")
    print("| coupling | tank [m] | R/dx | particles | F_y / (rho g pi R^2) | wobble | "
          "a0 / (g (s-1)/(s+1)) | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    points = []
    for coupling in COUPLINGS:
        for tank, dx in runs:
            b = buoyancy(coupling, dx, precision, tank)
            r = released_acceleration(coupling, dx, 2.0, precision, settled=b, tank=tank)
            points.append((f"{coupling.split('_')[0]} {tank} m R/dx {b['R_over_dx']:.0f}",
                           b["wall_s"], 100 * (b["ratio"] - 1)))
            print(f"| {coupling} | {tank} | {b['R_over_dx']:.0f} | {b['particles']} | "
                  f"{b['ratio']:.4f} | {b['wobble']:.4f} | {r['a0'] / r['exact']:.4f} | "
                  f"{b['wall_s'] + r['wall_s']:.0f} |")
            if coupling == "dummy_particle_coupling" and (tank, dx) == runs[-1]:
                ok &= b["error"] < BUOYANCY_GOAL and r["error"] < RELEASE_GOAL
    print(f"goals (dummy coupling, finest): buoyancy within {BUOYANCY_GOAL:.0%}, a0 within "
          f"{RELEASE_GOAL:.0%} -> {'PASS' if ok else 'FAIL'}")
    if figure:
        path = error_vs_time(points, figure.format(tier=tier, precision=precision),
                             f"submerged cylinder, buoyancy error vs cost ({precision})",
                             "|F_y / (rho g pi R^2) - 1| [%]")
        print(f"figure: {path}")
    if tier != "coarse":
        b = breaking_plate(precision)
        fine = (b["finite"] and b["min_mass_in_tank"] == 1.0 and b["broken_tension"]
                + b["broken_shear"] > 0 and b["max_travel"] > 0.1)
        print(f"surge on a bonded plate: {b['steps']} steps x {b['substeps']} solid "
              f"sub-steps, wall {b['wall_s']:.0f} s; finite {b['finite']}, fluid mass in the "
              f"tank >= {b['min_mass_in_tank']:.4f}, bonds broken {b['broken_tension']} "
              f"tension + {b['broken_shear']} shear of {b['bonds']}, fragments carried up to "
              f"{b['max_travel']:.2f} m -> {'PASS' if fine else 'FAIL'}")
        ok &= fine
    return ok


def breaking_plate(precision="float32", t_end=None) -> dict:
    """The bundled ``surge_on_plate`` case: a dam-break surge breaks a bonded plate.
    Measures stability (finite, no particle or disc leaves the domain), the fluid mass kept
    inside the tank, bonds broken by mode, and how far the fragments travel."""
    from quanta_jax.driver.run import run

    sc = load_case("surge_on_plate").with_numerics(precision=precision)
    if t_end is not None:
        sc = sc.with_numerics(t_end=t_end)
    t0 = time.perf_counter()
    res = run(sc, progress=False, log=None)
    wall = time.perf_counter() - t0
    fluid = np.asarray(res.simulation.state.fluid.kind) == 0
    mass = np.asarray(res.simulation.state.fluid.mass)[fluid]
    inside = [mass[(f["r"][fluid, 0] >= 0) & (f["r"][fluid, 0] <= 1.0)
                   & (f["r"][fluid, 1] >= 0)].sum() / mass.sum() for f in res.frames]
    last = res.frames[-1]
    travel = np.linalg.norm(last["disc_r"] - res.frames[0]["disc_r"], axis=1)
    return {"finite": all(np.isfinite(f["r"]).all() and np.isfinite(f["disc_r"]).all()
                          for f in res.frames),
            "min_mass_in_tank": float(min(inside)),
            "broken_tension": int(last["disc_broken_tension"]),
            "broken_shear": int(last["disc_broken_shear"]),
            "bonds": int(res.simulation.state.discs.bonds.count),
            "max_travel": float(travel.max()), "steps": res.log["steps"],
            "substeps": res.simulation.substeps, "wall_s": wall}
