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
