"""Summation density, plain and normalised.

Plain (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543, eq. 2.8):

    rho_i = sum_j m_j W_ij                                   (self term j = i included)

exact in the bulk (to the kernel's lattice-sum error) but too low where the support is cut,
e.g. by a third at a free-surface corner.

Normalised (QUANTA's "summation density with normalisation"; Liu & Liu 2003, Smoothed
Particle Hydrodynamics, eq. 4.28; Randles & Libersky 1996):

    rho_i = sum_j m_j W_ij / sum_j (m_j / rho_j^old) W_ij

with the previous step's densities in the Shepard denominator.  It restores the density at
free surfaces, but it is blind to the uniform part of a compression: with a uniform
rho^old the two sums scale alike and rho_i = rho^old whatever the spacing (tested).
Pressure then comes only from non-uniform deformation, so use it for free-surface flows
of small compression and the plain form (or continuity) elsewhere.
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.core.neighbours import Pairs, scatter_pairs


def plain_summation_density(pairs: Pairs, w, w_self, mass):
    """sum_j m_j W_ij with the self term; ``w_self`` = W(0, h_i) per particle."""
    return scatter_pairs(pairs, (w * mass[pairs.j])[:, None],
                         (w * mass[pairs.i])[:, None])[:, 0] + mass * w_self


def normalised_summation_density(pairs: Pairs, w, w_self, mass, rho_old):
    """One scatter of two channels: sum_j m_j W_ij and sum_j m_j / rho_j W_ij."""
    vol = mass / rho_old
    to_i = w[:, None] * jnp.stack([mass[pairs.j], vol[pairs.j]], axis=1)
    to_j = w[:, None] * jnp.stack([mass[pairs.i], vol[pairs.i]], axis=1)
    sums = scatter_pairs(pairs, to_i, to_j)
    return (sums[:, 0] + mass * w_self) / (sums[:, 1] + vol * w_self)
