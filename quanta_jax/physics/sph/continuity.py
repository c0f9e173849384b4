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


def volume_continuity_density_rate(pairs: Pairs, dw, v, mass, rho):
    """Multiphase form (Colagrossi & Landrini 2003, J. Comput. Phys. 191:448, eq. 2.5):

        d rho_i / dt = rho_i sum_j (m_j / rho_j) (v_i - v_j) . grad_i W_ij

    approximates -rho div v without the v . grad rho error that the standard form makes
    across a density jump between particles of different mass."""
    vdw = (v[pairs.i] - v[pairs.j]) * pairs.dr
    vdw = vdw.sum(-1) * dw / pairs.dist
    return PairTerms(rho[pairs.i] * mass[pairs.j] / rho[pairs.j] * vdw,
                     rho[pairs.j] * mass[pairs.i] / rho[pairs.i] * vdw)
