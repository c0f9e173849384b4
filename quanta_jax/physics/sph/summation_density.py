"""Summation density with Shepard normalisation (Monaghan 1982 / Randles & Libersky 1996;
QUANTA's "summation with normalisation"):

    rho_i = sum_j m_j W_ij / sum_j (m_j / rho_j) W_ij,     self term j = i included.

The denominator (the Shepard sum with the previous step's volumes) corrects the missing
support at free surfaces and walls, where the plain sum sum_j m_j W_ij underestimates rho.
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.core.neighbours import Pairs, scatter_pairs


def shepard_summation_density(pairs: Pairs, w, w_self, rho, mass):
    """Density of every particle; ``w_self`` = W(0, h_i) per particle."""
    to_i = w[:, None] * jnp.stack([mass[pairs.j], mass[pairs.j] / rho[pairs.j]], axis=1)
    to_j = w[:, None] * jnp.stack([mass[pairs.i], mass[pairs.i] / rho[pairs.i]], axis=1)
    sums = scatter_pairs(pairs, to_i, to_j)
    num = sums[:, 0] + mass * w_self
    den = sums[:, 1] + mass / rho * w_self
    return num / den
