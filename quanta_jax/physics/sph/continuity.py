"""Continuity density (Libersky & Petschek 1991; Monaghan 1992):

    d rho_i / dt = sum_j m_j (v_i - v_j) . grad_i W_ij
"""
from __future__ import annotations

from quanta_jax.core.neighbours import Pairs, PairTerms


def continuity_density_rate(pairs: Pairs, dw, v, mass):
    """Pair terms of the density rate.  ``dw`` is dW/dr per pair."""
    vij = v[pairs.i] - v[pairs.j]
    # v_ij . grad_i W_ij, identical seen from j (both factors change sign)
    vdw = (vij * pairs.dr).sum(-1) * dw / pairs.dist
    return PairTerms(mass[pairs.j] * vdw, mass[pairs.i] * vdw)
