"""Laminar viscosity (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214, eq. 8):

    dv_i/dt = sum_j m_j (mu_i + mu_j) / (rho_i rho_j) * (r_ij . grad_i W_ij) / (r_ij^2 + eta^2) v_ij

with mu = rho nu and eta^2 = 0.01 h^2 guarding r -> 0.  ``v`` is the velocity seen by the
viscous term: wall models replace a wall particle's velocity by its no-slip mirror (Adami
2012) or scale v_ij of fluid-wall pairs by ``pair_scale`` (Morris 1997).
"""
from __future__ import annotations

from quanta_jax.core.neighbours import Pairs, PairTerms


def laminar_viscous_acceleration(pairs: Pairs, dw, h, v, rho, mass, nu, pair_scale=None):
    mu = rho * nu
    # r_ij . grad W_ij = dw * r
    f = dw * pairs.dist / (pairs.dist**2 + 0.01 * h * h)
    coef = (mu[pairs.i] + mu[pairs.j]) / (rho[pairs.i] * rho[pairs.j]) * f
    vij = v[pairs.i] - v[pairs.j]
    if pair_scale is not None:
        vij = pair_scale[:, None] * vij
    g = coef[:, None] * vij
    return PairTerms(mass[pairs.j][:, None] * g, -mass[pairs.i][:, None] * g)
