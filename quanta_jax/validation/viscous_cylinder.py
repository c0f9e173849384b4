"""QUANTA's viscous cylinder at Re = 30 (``quanta_jax/scenes/cases/viscous_cylinder.toml``).

A fixed disc of radius R = 0.1 m in a 0.77 x 0.57 m channel, uniform inflow U = 1 m/s,
outflow on the right, periodic top and bottom.  Measured per frame: the drag coefficient
C_d = F_x / (0.5 rho U^2 D) and lift coefficient from the fluid's force on the disc, and the
share of the drag from each fluid force (pressure, viscosity; dummy coupling only).  The
steady C_d is the mean over the last quarter of the run.

Reference: the converged steady C_d of a Taylor-Hood finite-element solve of the same
domain (``quanta_jax/validation/cylinder_reference.py``; the periodic row is symmetric, so
free-slip walls at y = 0 and 0.57 are exact there), stored with its mesh study in
``quanta_jax/validation/data/viscous_cylinder_reference.json``.
"""
from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from quanta_jax.driver.guards import InstabilityError
from quanta_jax.scenes.cases import load_case

U, R, RHO = 1.0, 0.1, 1000.0
GOAL = 0.05  # issue 5: the dummy coupling within 5 % of the reference
COUPLINGS = ("dummy_particle_coupling", "momentum_exchange_coupling")
REFERENCE = Path(__file__).parent / "data" / "viscous_cylinder_reference.json"
STEADY_WINDOW = 0.25  # last fraction of the run averaged for the steady C_d

# wide box: (D/dx, t_end [s]); the full tier runs 20 D/U
WIDE_TIERS = {"coarse": (4.0, 1.0), "full": (5.0, 4.0), "study": (8.0, 4.0)}


def reference_cd() -> float:
    """The converged finite-element C_d of the same domain."""
    return float(json.loads(REFERENCE.read_text())["channel"]["cd_converged"])


def cylinder_scene(coupling="dummy_particle_coupling", dx=0.01, precision="float32",
                   t_end=None):
    """The bundled case with ``coupling`` (momentum exchange needs no wall model, so
    'adami_walls' goes with the dummies) at spacing ``dx``."""
    sc = load_case("viscous_cylinder")
    effects = tuple(e for e in sc.effects if not e.endswith("_coupling")
                    and (coupling == "dummy_particle_coupling" or e != "adami_walls"))
    sc = sc.replace(effects=effects + (coupling,)).with_numerics(dx=dx, precision=precision)
    return sc if t_end is None else sc.with_numerics(t_end=t_end)


def wide_box_scene(re: float, d_over_dx: float, width_d: float = 20.0,
                   length_d: float = 20.0, upstream_d: float = 7.0, t_end: float = 4.0,
                   precision="float32"):
    """The same cylinder (D = 0.2 m, U = 1 m/s) at Reynolds number ``re`` in a periodic
    row of pitch ``width_d`` D: a channel ``length_d`` D long with the centre ``upstream_d``
    D behind the inflow, for comparison with the unbounded cylinder (Dennis & Chang 1970;
    issue 5 asks for a lateral size of at least 20 D).  Everything else as the bundled
    case: dummy coupling, delta-SPH, particle shifting, c0 = 20 U."""
    sc = cylinder_scene(precision=precision, t_end=t_end)
    D, (L, W) = 2 * R, (length_d * 2 * R, width_d * 2 * R)
    mat = dataclasses.replace(sc.materials[0], viscosity=U * D / re)
    fluid = dataclasses.replace(sc.groups[0], box=((0.0, 0.0), (L, W)))
    disc = dataclasses.replace(sc.discs[0], positions=((upstream_d * D, W / 2),))
    return sc.replace(name=f"wide_cylinder_re{re:g}_{d_over_dx:g}", materials=(mat,),
                      groups=(fluid,), discs=(disc,),
                      domain=dataclasses.replace(sc.domain, hi=(L, W))).with_numerics(
        dx=D / d_over_dx, output_every=0.1)


def wide_box_reference_cd(re: int) -> float:
    """Finite-element C_d of :func:`wide_box_scene`'s domain at ``re`` (20 or 40)."""
    return float(json.loads(REFERENCE.read_text())["wide_box"]["runs"][f"re{re}"]["cd"])


def unbounded_cd(re: int) -> float:
    """The unbounded cylinder's C_d at ``re`` (20 or 40; Dennis & Chang 1970)."""
    data = json.loads(REFERENCE.read_text())["unbounded_checks"]["literature"]
    return float(data[f"re{re}"]["cd"])


def drag_history(coupling="dummy_particle_coupling", dx=0.01, precision="float32",
                 t_end=None) -> dict:
    """Run the case; C_d, C_l and the drag shares per frame, the steady C_d, wall time."""
    return scene_drag_history(cylinder_scene(coupling, dx, precision, t_end))


def scene_drag_history(sc) -> dict:
    """:func:`drag_history` of any cylinder scene (one fixed disc of radius R, inflow U)."""
    from quanta_jax.driver.run import run

    dx = sc.numerics.dx
    t0 = time.perf_counter()
    res = run(sc, progress=False, log=None)
    wall = time.perf_counter() - t0
    q = 0.5 * RHO * U * U * 2 * R
    frames = res.frames[1:]
    t = np.array([f["t"] for f in frames])
    force = np.array([f["body_fluid_force"][0] for f in frames])
    shares = {k[len("body_force_"):]: np.array([f[k][0, 0] for f in frames]) / q
              for k in frames[0] if k.startswith("body_force_")}
    late = t >= (1 - STEADY_WINDOW) * t[-1]
    cd = force[:, 0] / q
    kind = np.asarray(res.simulation.state.fluid.kind)
    r0, (x_in, _), (x_out, _) = res.frames[0]["r"], sc.domain.lo, sc.domain.hi
    interior = int(np.sum((kind == 0) & (r0[:, 0] >= x_in) & (r0[:, 0] <= x_out)))
    return {"t": t, "cd": cd, "kind": kind, "interior_start": interior,
            "cl": force[:, 1] / q, "shares": shares,
            "cd_steady": float(cd[late].mean()), "cd_std": float(np.std(cd[late])),
            "shares_steady": {k: float(v[late].mean()) for k, v in shares.items()},
            "particles": int(np.sum(kind == 0)), "steps": res.log["steps"], "wall_s": wall,
            "D_over_dx": 2 * R / dx, "last": res.frames[-1]}


def plot_drag(runs: dict, reference: float, out) -> None:
    """C_d vs time of each run against the reference, and the accuracy-vs-time panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for (coupling, _), h in runs.items():
        label = f"{coupling.split('_')[0]}, D/dx = {h['D_over_dx']:.0f}"
        a.plot(h["t"], h["cd"], label=label)
        b.loglog(h["wall_s"], abs(h["cd_steady"] / reference - 1), "o" if
                 coupling.startswith("dummy") else "s", label=label)
    a.axhline(reference, color="k", ls="--", label=f"finite elements {reference:.3f}")
    a.set_xlabel("t [s]")
    a.set_ylabel("C_d")
    a.set_ylim(0, 3 * reference)
    a.legend(fontsize=8)
    b.set_xlabel("wall time [s]")
    b.set_ylabel("|C_d / C_d,ref - 1|")
    b.axhline(GOAL, color="k", ls=":", label="goal 5 %")
    b.legend(fontsize=8)
    fig.suptitle("viscous cylinder, Re = 30, 0.77 x 0.57 m channel")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def validate_viscous_cylinder(tier="coarse", precision="float32",
                              figure="docs/figures/viscous_cylinder_{tier}.png") -> bool:
    """Both couplings against the finite-element C_d; the goal holds for the dummy coupling
    at the finest spacing of the tier."""
    # C_d is steady after ~1 s (5 D / U); 0.01 is the coarsest spacing dividing the channel
    dxs, t_end = {"coarse": ([0.01], 1.0), "full": ([0.01], 2.0),
                  "study": ([0.01, 0.005], 2.0)}[tier]
    ref = reference_cd()
    print(f"viscous cylinder, Re = 30, {precision}, steady C_d = mean over the last "
          f"{STEADY_WINDOW:.0%} of t = {t_end} s; finite-element reference {ref:.4f}")
    print("| coupling | D/dx | particles | steps | C_d | std | error | pressure share | "
          "viscous share | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    runs, ok = {}, True
    for coupling in COUPLINGS:
        for dx in dxs:
            try:
                h = drag_history(coupling, dx, precision, t_end)
            except InstabilityError as err:
                print(f"| {coupling} | {2 * R / dx:.0f} | | | unstable | | | | | |\n  {err}")
                ok &= coupling != COUPLINGS[0]
                continue
            runs[coupling, dx] = h
            sh = h["shares_steady"]
            err = h["cd_steady"] / ref - 1
            print(f"| {coupling} | {h['D_over_dx']:.0f} | {h['particles']} | {h['steps']} | "
                  f"{h['cd_steady']:.4f} | {h['cd_std']:.3f} | {100 * err:+.1f} % | "
                  f"{sh.get('pressure', float('nan')):.3f} | "
                  f"{sh.get('viscosity', float('nan')):.3f} | {h['wall_s']:.0f} |")
            if coupling == COUPLINGS[0] and dx == dxs[-1]:
                ok &= abs(err) < GOAL
    print(f"goal (dummy coupling, D/dx = {2 * R / dxs[-1]:.0f}): within {GOAL:.0%} -> "
          f"{'PASS' if ok else 'FAIL'}")
    if figure:
        path = Path(figure.format(tier=tier))
        path.parent.mkdir(parents=True, exist_ok=True)
        plot_drag(runs, ref, path)
        print(f"figure: {path}")
    return ok


def validate_wide_cylinder(tier="full", precision="float32") -> bool:
    """Re = 20 and 40 in a periodic row of pitch 20 D (:func:`wide_box_scene`), dummy
    coupling, against the finite-element C_d of the same box and the unbounded values of
    Dennis & Chang 1970.  Pass: finite, C_d(20) > C_d(40), each within 10 % of the
    finite-element value (no goal is set by the issue; this is the band we measured in)."""
    d_over_dx, t_end = WIDE_TIERS[tier]
    print(f"cylinder in a 20 D x 20 D periodic row, D/dx = {d_over_dx:g}, t = {t_end} s "
          f"({t_end * U / (2 * R):g} D/U), {precision}; steady C_d = mean over the last "
          f"{STEADY_WINDOW:.0%}")
    print("| Re | particles | steps | C_d | std | FE, same box | error | Dennis & Chang 1970 "
          "(unbounded) | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    cds, ok = {}, True
    for re in (20, 40):
        h = scene_drag_history(wide_box_scene(re, d_over_dx, t_end=t_end, precision=precision))
        fe, cd = wide_box_reference_cd(re), h["cd_steady"]
        cds[re] = cd
        ok &= bool(np.isfinite(h["cd"]).all()) and abs(cd / fe - 1) < 0.10
        print(f"| {re} | {h['particles']} | {h['steps']} | {cd:.3f} | {h['cd_std']:.3f} | "
              f"{fe:.3f} | {100 * (cd / fe - 1):+.1f} % | {unbounded_cd(re)} "
              f"({100 * (cd / unbounded_cd(re) - 1):+.1f} %) | {h['wall_s']:.0f} |")
    ok &= cds[20] > cds[40]
    print(f"finite, C_d(20) > C_d(40), within 10 % of the FE values: {'PASS' if ok else 'FAIL'}")
    return ok
