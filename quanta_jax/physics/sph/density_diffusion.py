"""Density diffusion, the delta-SPH term (Molteni & Colagrossi 2009, Comput. Phys. Commun.
180:861; cf. Antuono et al. 2010, Comput. Phys. Commun. 181:532):

    d rho_i/dt += delta h c0 sum_j psi_ij . grad_i W_ij V_j,
    psi_ij = 2 (rho_j - rho_i) (r_j - r_i) / |r_ij|^2,   V_j = m_j / rho_j.

With grad_i W_ij = W'(r) r_ij / r this is 2 delta h c0 sum_j V_j (rho_j - rho_i) (-W') / r:
a Laplacian of rho that damps the particle-scale density (pressure) noise of continuity
WCSPH.  delta = 0.1 is usual.  Only fluid-fluid pairs take part (walls carry boundary
values, not a diffusing density).  This is the original form: in a hydrostatic column it
diffuses the hydrostatic density gradient slowly (a small drift, ~delta h / H per sound
crossing); Antuono's renormalised gradient would remove it at the cost of another pass.
"""
from __future__ import annotations

from quanta_jax.core.neighbours import Pairs, PairTerms


def density_diffusion_rate(pairs: Pairs, dw, h, rho, mass, c0, delta, both_fluid):
    """Pair terms of the delta-SPH density rate; ``c0`` per particle, ``both_fluid`` per pair."""
    c_ij = 0.5 * (c0[pairs.i] + c0[pairs.j])
    k = 2.0 * delta * h * c_ij * (-dw) / pairs.dist * both_fluid
    d_rho = rho[pairs.j] - rho[pairs.i]
    return PairTerms(k * d_rho * mass[pairs.j] / rho[pairs.j],
                     -k * d_rho * mass[pairs.i] / rho[pairs.i])
