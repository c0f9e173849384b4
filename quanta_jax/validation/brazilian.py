"""Brazilian test of a genesis disc (Lac du Bonnet micro-parameters):
sigma_t = 2 F_max / (pi D t), run past the peak; the energy budget (kinetic + bond and
contact strain + damping, friction and breakage losses - platen work) must close.
"""
from __future__ import annotations

import math
import time

import numpy as np

from quanta_jax.lab.virtual_tests import Loading, brazilian
from quanta_jax.validation.lac_du_bonnet import (
    LAB,
    LAC_DU_BONNET,
    PLATEN_SPEED,
    genesis_line,
    ldb_specimen,
)

ENERGY_TOLERANCE = 0.02  # |budget residual| / platen work at the end of the test
POST_PEAK = 0.5


def validate_brazilian(tier: str = "coarse", precision: str = "float64") -> bool:
    """Goal: the load falls below 50 % of its peak with every record finite, and the energy
    budget closes within 2 % of the platen work."""
    t0 = time.perf_counter()
    sp = ldb_specimen("disc", tier)
    r = brazilian(sp.positions, sp.radii, LAC_DU_BONNET,
                  Loading(platen_speed=PLATEN_SPEED[tier], precision=precision,
                          post_peak=POST_PEAK))
    c = r.curve
    finite = all(np.all(np.isfinite(x)) for x in (c.load, c.energy_residual))
    past_peak = c.load[np.argmax(c.load):].min() < POST_PEAK * r.peak_load
    ok = finite and past_peak and r.energy_closure <= ENERGY_TOLERANCE
    print(f"Brazilian test, Lac du Bonnet micro-parameters, tier {tier}, {precision}")
    print(genesis_line(sp))
    print(f"  {r.info['n_discs']} discs, {r.info['n_bonds']} bonds, D = "
          f"{1e3 * r.info['width']:.2f} mm, platens {PLATEN_SPEED[tier]} m/s, "
          f"{r.info['steps']} steps, {r.info['wall_time_s']:.1f} s")
    print(f"  sigma_t = 2 F_max / (pi D t) = {r.tensile_strength / 1e6:.2f} MPa "
          f"({r.tensile_strength / LAB['brazilian']:.2f}x the lab 9.3 MPa); cracks at peak "
          f"(tension, shear) {r.cracks_at_peak}, at the end {r.cracks_final}")
    low = c.load[np.argmax(c.load):].min() / r.peak_load
    print(f"  lowest post-peak load / peak {low:.3f}; energy residual / platen work "
          f"{100 * r.energy_closure:.3f} % (work {c.external_work[-1]:.4g} J/m); wall time "
          f"{time.perf_counter() - t0:.1f} s")
    print(f"goal: past {100 * POST_PEAK:g} % post-peak, finite, budget within "
          f"{100 * ENERGY_TOLERANCE:g} %:", "met" if ok else "MISSED")
    return ok and math.isfinite(r.tensile_strength)
