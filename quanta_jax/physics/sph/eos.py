"""Equations of state for weakly compressible fluids.

Tait (Monaghan 1994, J. Comput. Phys. 110:399; Batchelor 1967):
    p = B ((rho / rho0)^gamma - 1) + p_b,   B = rho0 c0^2 / gamma
Linear (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214):
    p = c0^2 (rho - rho0) + p_b
Both have inverses, used by wall models that extrapolate pressure (Adami et al. 2012).
"""
from __future__ import annotations

import jax.numpy as jnp


def tait_pressure(rho, rho0, c0, gamma, p_b):
    B = rho0 * c0**2 / gamma
    return B * ((rho / rho0) ** gamma - 1.0) + p_b


def tait_density(p, rho0, c0, gamma, p_b):
    B = rho0 * c0**2 / gamma
    return rho0 * jnp.clip((p - p_b) / B + 1.0, 1e-6, None) ** (1.0 / gamma)


def linear_pressure(rho, rho0, c0, gamma, p_b):
    return c0**2 * (rho - rho0) + p_b


def linear_density(p, rho0, c0, gamma, p_b):
    return rho0 + (p - p_b) / c0**2


EQUATIONS_OF_STATE = {
    "tait": (tait_pressure, tait_density),
    "linear": (linear_pressure, linear_density),
}
