"""Uniaxial compression of a genesis specimen (Lac du Bonnet micro-parameters) at two
platen speeds: a quasi-static test gives the same Young's modulus at both.

E is the secant modulus at 50 % of the peak from the gauge strain (least-squares fit of
u_y(y) over the central half of the specimen; ``lab.virtual_tests``); nu from the lateral
fit at the same instant; UCS the peak platen stress.
"""
from __future__ import annotations

import time

from quanta_jax.lab.virtual_tests import Loading, uniaxial_compression
from quanta_jax.validation.lac_du_bonnet import (
    LAC_DU_BONNET,
    PLATEN_SPEED,
    genesis_line,
    ldb_specimen,
)

RATE_TOLERANCE = 0.02  # relative difference of E between the two platen speeds


def validate_compression(tier: str = "coarse", precision: str = "float64") -> bool:
    """Goal: E at platen speeds v and 2 v differs by at most 2 %; 0 < nu < 0.5."""
    t0 = time.perf_counter()
    sp = ldb_specimen("rectangle", tier)
    v = PLATEN_SPEED[tier]
    print(f"uniaxial compression, Lac du Bonnet micro-parameters, tier {tier}, {precision}")
    print(genesis_line(sp))
    print(f"{'v [m/s]':>8} {'E [GPa]':>8} {'E_platen':>9} {'nu':>6} {'UCS [MPa]':>10} "
          f"{'cracks t/s':>11} {'steps':>7} {'wall [s]':>9}")
    res = {}
    for speed in (v, 2 * v):
        r = uniaxial_compression(sp.positions, sp.radii, LAC_DU_BONNET,
                                 Loading(platen_speed=speed, precision=precision))
        res[speed] = r
        print(f"{speed:8.3g} {r.youngs_modulus / 1e9:8.3f} {r.youngs_modulus_platen / 1e9:9.3f} "
              f"{r.poisson_ratio:6.3f} {r.ucs / 1e6:10.2f} "
              f"{'%d/%d' % r.cracks_at_peak:>11} {r.info['steps']:7d} "
              f"{r.info['wall_time_s']:9.1f}")
    e1, e2 = res[v].youngs_modulus, res[2 * v].youngs_modulus
    diff = abs(e2 / e1 - 1)
    nu_ok = all(0 < r.poisson_ratio < 0.5 for r in res.values())
    ok = diff <= RATE_TOLERANCE and nu_ok
    print(f"E difference between the rates: {100 * diff:.2f} %; {res[v].info['n_discs']} "
          f"discs; wall time {time.perf_counter() - t0:.1f} s")
    print(f"goal: E within {100 * RATE_TOLERANCE:g} % at both rates, 0 < nu < 0.5:",
          "met" if ok else "MISSED")
    return ok
