"""Smoothing-length evolution (Monaghan 1988, Comput. Phys. Commun. 48:89; Benz 1990).

Keeping the number of neighbours constant, h ~ (m / rho)^(1/d), so in d = 2 dimensions

    dh_i/dt = - h_i / (d rho_i) d rho_i/dt,

advanced with the density.  Pairs use h_ij = (h_i + h_j) / 2 (symmetric, so momentum is
still conserved pair by pair).
"""
from __future__ import annotations

DIMENSIONS = 2


def smoothing_length_rate(h, rho, drho):
    return -h / (DIMENSIONS * rho) * drho
