"""Strength against the loading rate: the UCS and Brazilian strength of Lac du Bonnet's
parallel-bond (P&C 2004) and flat-joint materials at platen speeds halving from 0.2 m/s
(local damping 0.7, the quasi-static tests of ``lab.virtual_tests``).

A quasi-static test's strength does not depend on the platen speed once the speed is low
enough.  Goal, per material and property: the two slowest speeds agree within
``RATE_TOLERANCE``; the table shows where each property settles and how much each faster
speed over-estimates it.  Specimens: the coarse Lac du Bonnet rectangle and disc
(``validation.lac_du_bonnet.ldb_specimen``).
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from quanta_jax.lab.virtual_tests import Loading, brazilian, uniaxial_compression  # noqa: E402
from quanta_jax.validation.lac_du_bonnet import (  # noqa: E402
    LAC_DU_BONNET,
    LAC_DU_BONNET_FLAT_JOINTS,
    genesis_line,
    ldb_specimen,
)

RATE_TOLERANCE = 0.03  # relative difference of UCS / BTS between the two slowest speeds
# m/s per platen; coarse: the goal's two speeds only, full: the whole table
SPEEDS = {"coarse": (0.025, 0.0125), "full": (0.2, 0.1, 0.05, 0.025, 0.0125)}
MATERIALS = {"parallel_bonds": LAC_DU_BONNET, "flat_joints": LAC_DU_BONNET_FLAT_JOINTS}


def validate_loading_rate(tier: str = "full", precision: str = "float64") -> bool:
    """Goal: UCS and Brazilian strength at the two slowest speeds of ``SPEEDS[tier]``
    within ``RATE_TOLERANCE`` of each other, for both materials."""
    t0 = time.perf_counter()
    rect, disc = ldb_specimen("rectangle", "coarse"), ldb_specimen("disc", "coarse")
    print(f"strength vs platen speed, Lac du Bonnet, tier {tier}, {precision}, local damping "
          f"{Loading().local_damping}")
    print(genesis_line(rect))
    print(genesis_line(disc))
    ok, panels = True, {}
    for model, solid in MATERIALS.items():
        rows = []
        for v in SPEEDS[tier]:
            loading = Loading(platen_speed=v, precision=precision, bond_model=model)
            uc = uniaxial_compression(rect.positions, rect.radii, solid, loading)
            bz = brazilian(disc.positions, disc.radii, solid,
                           dataclasses.replace(loading, post_peak=0.5))
            rows.append((v, uc, bz))
        print(f"{model}: {'v [m/s]':>8} {'E GPa':>7} {'nu':>6} {'UCS MPa':>8} {'BTS MPa':>8} "
              f"{'BTS/UCS':>8} {'cracks at UCS':>14} {'steps':>7} {'wall s':>7}")
        slowest = rows[-1]
        for v, uc, bz in rows:
            print(f"{'':>{len(model) + 1}} {v:8.4g} {uc.youngs_modulus / 1e9:7.2f} "
                  f"{uc.poisson_ratio:6.3f} {uc.ucs / 1e6:8.1f} "
                  f"{bz.tensile_strength / 1e6:8.2f} {bz.tensile_strength / uc.ucs:8.4f} "
                  f"{'%d/%d' % uc.cracks_at_peak:>14} {uc.info['steps'] + bz.info['steps']:7d} "
                  f"{uc.info['wall_time_s'] + bz.info['wall_time_s']:7.1f}")
        for name, value in (("UCS", lambda uc, bz: uc.ucs),
                            ("BTS", lambda uc, bz: bz.tensile_strength)):
            a, b = value(*rows[-2][1:]), value(*slowest[1:])
            met = abs(a / b - 1) <= RATE_TOLERANCE
            ok &= met
            over = ", ".join(f"{v:g} m/s {100 * (value(uc, bz) / b - 1):+.1f} %"
                             for v, uc, bz in rows[:-1])
            print(f"  {model} {name}: {rows[-2][0]:g} vs {slowest[0]:g} m/s differ by "
                  f"{100 * abs(a / b - 1):.1f} % ({'met' if met else 'MISSED'}); against the "
                  f"slowest: {over}")
            panels.setdefault(name, {})[model] = [(v, value(uc, bz) / b - 1)
                                                  for v, uc, bz in rows]
    figure = _figure(panels, f"out/loading_rate_{tier}_{precision}.png")
    print("figure:", figure)
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    print(f"goal: UCS and BTS at the two slowest speeds within {100 * RATE_TOLERANCE:g} %, "
          "both materials:", "met" if ok else "MISSED")
    return ok


def _figure(panels: dict, path) -> Path:
    """Each property against the platen speed, relative to its value at the slowest."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 3.6), dpi=120)
    for ax, (name, by_model) in zip(axes, panels.items()):
        for model, points in by_model.items():
            ax.semilogx([v for v, _ in points], [100 * e for _, e in points], "o-",
                        label=model.replace("_", " "))
        ax.axhspan(-100 * RATE_TOLERANCE, 100 * RATE_TOLERANCE, color="0.9")
        ax.set_xlabel("platen speed [m/s]")
        ax.set_ylabel(f"{name} / {name} at the slowest - 1 [%]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("quasi-static platen tests: strength against loading rate (Lac du Bonnet, "
                 "local damping 0.7)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
