"""XSPH velocity correction (Monaghan 1989, J. Comput. Phys. 82:1; Monaghan 1992):

    dr_i/dt = v_i + eps sum_j (m_j / rho_ij) (v_j - v_i) W_ij,   rho_ij = (rho_i + rho_j)/2.

Particles drift with a locally smoothed velocity (less interpenetration, more ordered
motion); momentum still evolves with v.  eps = 0.5 is usual.  Fluid-fluid pairs only.
"""
from __future__ import annotations

from quanta_jax.core.neighbours import Pairs, PairTerms


def xsph_correction(pairs: Pairs, w, v, rho, mass, eps, both_fluid):
    rho_ij = 0.5 * (rho[pairs.i] + rho[pairs.j])
    k = (eps * w * both_fluid / rho_ij)[:, None]
    v_ji = v[pairs.j] - v[pairs.i]
    return PairTerms(k * mass[pairs.j][:, None] * v_ji, -k * mass[pairs.i][:, None] * v_ji)
