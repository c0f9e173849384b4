"""Smoothing-length evolution (Monaghan 1988, Comput. Phys. Commun. 48:89; Benz 1990).

Keeping the number of neighbours constant, h ~ (m / rho)^(1/d), so in d = 2 dimensions

    dh_i/dt = - h_i / (d rho_i) d rho_i/dt,

advanced with the density.  With a summation density there is no density rate; h then
follows the density itself, h_i = eta (m_i / rho_i)^(1/d) (Monaghan 2005, Rep. Prog. Phys.
68:1703, sec. 2.6), one step behind (explicitly, instead of iterating h and rho to a joint
solution as Springel & Hernquist 2002 do).  eta is the scene's h / dx, so both forms keep
h^d rho / m at its initial value.  Pairs use h_ij = (h_i + h_j) / 2 (symmetric, so momentum
is still conserved pair by pair).
"""
from __future__ import annotations

DIMENSIONS = 2


def smoothing_length_rate(h, rho, drho):
    return -h / (DIMENSIONS * rho) * drho


def smoothing_length_of_density(mass, rho, eta):
    return eta * (mass / rho) ** (1.0 / DIMENSIONS)
