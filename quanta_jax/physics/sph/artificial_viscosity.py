"""Artificial viscosity (Monaghan & Gingold 1983, J. Comput. Phys. 52:374; Monaghan 1992):

    dv_i/dt = - sum_j m_j Pi_ij grad_i W_ij,
    Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij  if v_ij . r_ij < 0, else 0,
    mu_ij = h v_ij . r_ij / (r_ij^2 + 0.01 h^2),

with c_ij, rho_ij pair means.  Damps particle-scale noise; alpha ~ 0.01-0.1 for liquids,
alpha = 1, beta = 2 for shocks in gases (Monaghan 1992).  Its work heats the gas: see
``quanta_jax.physics.sph.energy``.
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.core.neighbours import Pairs, PairTerms


def artificial_viscous_pressure(pairs: Pairs, h, v, rho, c, alpha, beta):
    """Pi_ij per pair (zero for receding pairs)."""
    vij = v[pairs.i] - v[pairs.j]
    vr = (vij * pairs.dr).sum(-1)
    mu = h * vr / (pairs.dist**2 + 0.01 * h * h)
    c_ij = 0.5 * (c[pairs.i] + c[pairs.j])
    rho_ij = 0.5 * (rho[pairs.i] + rho[pairs.j])
    return jnp.where(vr < 0, (-alpha * c_ij * mu + beta * mu * mu) / rho_ij, 0.0)


def artificial_viscous_acceleration(pairs: Pairs, dw, h, v, rho, mass, c, alpha, beta):
    pi = artificial_viscous_pressure(pairs, h, v, rho, c, alpha, beta)
    f = (pi * dw / pairs.dist)[:, None] * pairs.dr
    return PairTerms(-mass[pairs.j][:, None] * f, mass[pairs.i][:, None] * f)
