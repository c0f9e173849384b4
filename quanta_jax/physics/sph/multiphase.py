"""Multi-fluid WCSPH in the volume form (Colagrossi & Landrini 2003, J. Comput. Phys.
191:448-475, sec. 2).

With particle volumes V_j = m_j / rho_j and v_ij = v_i - v_j,

    d rho_i / dt = rho_i sum_j V_j v_ij . grad_i W_ij,
    dv_i / dt    = - (1 / rho_i) sum_j V_j (p_i + p_j) grad_i W_ij,

and each fluid's own equation of state (its rest density rho0 in Tait).  Both sums see a
neighbour only through its volume, so a density jump between two fluids does not enter the
rates: the pressure, continuous across the interface, drives the flow.  The single-fluid
forms (sum_j m_j v_ij . grad W; sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W) weight a
heavy neighbour by m_j, i.e. as rho_j / rho_i times its volume, which gives a spurious
density rate and pressure force at the interface.  The pressure force on a pair,
m_i dv_i/dt = - V_i V_j (p_i + p_j) grad_i W_ij, is antisymmetric: momentum is conserved.

Walls (Adami, Hu & Adams 2012): a wall particle's extrapolated pressure p_w already mixes all
fluids around it (each contributes p_f and its own rho_f to the hydrostatic term).  A fluid
particle i then sees the wall as a mirror of its own fluid: the wall's volume in the pair is
V_w = (m_w / rho0_w) * rho0_i / rho_i(p_w), with rho_i(p) fluid i's inverse equation of
state, so the wall is compressed as fluid i would be at p_w (with one fluid this is the
wall's own density; with two it removes a wall-volume error of order p_w / B between fluids
with different Tait stiffness B = rho0 c0^2 / gamma).
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.core.neighbours import Pairs, PairTerms


def wall_seen_by_fluid(pairs: Pairs, is_fluid):
    """Per pair: ``(wall, partner)`` where ``wall`` is the index of the wall particle of a
    fluid-wall pair (-1 otherwise) and ``partner`` the index of its fluid particle."""
    fi, fj = is_fluid[pairs.i], is_fluid[pairs.j]
    wall = jnp.where(fi & ~fj, pairs.j, jnp.where(fj & ~fi, pairs.i, -1))
    partner = jnp.where(fi, pairs.i, pairs.j)
    return wall, partner


def pair_volumes(pairs: Pairs, mass, rho, wall, wall_volume):
    """Volumes ``(V_i, V_j)`` per pair: m / rho, except a wall particle of a fluid-wall pair,
    which takes ``wall_volume`` (its volume seen through the fluid partner's material)."""
    vol = mass / rho
    vi = jnp.where(wall == pairs.i, wall_volume, vol[pairs.i])
    vj = jnp.where(wall == pairs.j, wall_volume, vol[pairs.j])
    return vi, vj


def volume_continuity_density_rate(pairs: Pairs, dw, v, rho, vol_i, vol_j):
    """Pair terms of d rho/dt = rho_i sum_j V_j v_ij . grad_i W_ij (``dw`` = dW/dr)."""
    vij = v[pairs.i] - v[pairs.j]
    # v_ij . grad_i W_ij, identical seen from j (both factors change sign)
    vdw = (vij * pairs.dr).sum(-1) * dw / pairs.dist
    return PairTerms(rho[pairs.i] * vol_j * vdw, rho[pairs.j] * vol_i * vdw)


def volume_pressure_acceleration(pairs: Pairs, dw, p, rho, vol_i, vol_j):
    """Pair terms of dv_i/dt = -(1 / rho_i) sum_j V_j (p_i + p_j) grad_i W_ij."""
    coef = (p[pairs.i] + p[pairs.j]) * dw / pairs.dist
    f = coef[:, None] * pairs.dr  # (p_i + p_j) grad_i W_ij
    return PairTerms(-(vol_j / rho[pairs.i])[:, None] * f, (vol_i / rho[pairs.j])[:, None] * f)
