"""Pressure gradient, symmetric form (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543):

    dv_i/dt = - sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad_i W_ij

Momentum-conserving pair by pair.
"""
from __future__ import annotations

from quanta_jax.core.neighbours import Pairs, PairTerms


def pressure_acceleration(pairs: Pairs, dw, p, rho, mass):
    pr = p / rho**2
    coef = (pr[pairs.i] + pr[pairs.j]) * dw / pairs.dist  # times dr gives the kernel gradient
    f = coef[:, None] * pairs.dr
    return PairTerms(-mass[pairs.j][:, None] * f, mass[pairs.i][:, None] * f)


def multiphase_pressure_acceleration(pairs: Pairs, dw, p, rho, mass):
    """Multiphase form (Colagrossi & Landrini 2003, J. Comput. Phys. 191:448, eq. 2.6):

        dv_i/dt = - sum_j m_j (p_i + p_j) / (rho_i rho_j) grad_i W_ij

    = -(1 / rho_i) sum_j V_j (p_i + p_j) grad_i W_ij, V_j = m_j / rho_j: no spurious force
    at a contact between particles of different mass (constant p, jumping rho), where the
    p / rho^2 form above pushes the light side.  Momentum-conserving pair by pair."""
    coef = (p[pairs.i] + p[pairs.j]) / (rho[pairs.i] * rho[pairs.j]) * dw / pairs.dist
    f = coef[:, None] * pairs.dr
    return PairTerms(-mass[pairs.j][:, None] * f, mass[pairs.i][:, None] * f)
