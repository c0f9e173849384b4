"""Equations of state: weakly compressible liquids and the ideal gas.

Tait (Monaghan 1994, J. Comput. Phys. 110:399; Batchelor 1967):
    p = B ((rho / rho0)^gamma - 1) + p_b,   B = rho0 c0^2 / gamma
Linear (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214):
    p = c0^2 (rho - rho0) + p_b
Ideal gas (e.g. Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543, sec. 4):
    p = (gamma - 1) rho e,   c = sqrt(gamma p / rho) = sqrt(gamma (gamma - 1) e)
with e the specific internal energy [J/kg], advanced by the energy equation
(``quanta_jax.physics.sph.energy``); its sound speed is local, not a material constant.
Each has an inverse (density from pressure), used by wall models that extrapolate pressure
(Adami et al. 2012).

Signatures: the liquid laws take ``(x, rho0, c0, gamma, p_b)`` (``gamma`` the Tait exponent),
the gas laws ``(x, e, gamma)`` (``gamma`` the ratio of specific heats); ``GASES`` names the
laws of the second kind.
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


def ideal_gas_pressure(rho, e, gamma):
    """p = (gamma - 1) rho e."""
    return (gamma - 1.0) * rho * e


def ideal_gas_density(p, e, gamma):
    """rho = p / ((gamma - 1) e), the inverse of :func:`ideal_gas_pressure`."""
    return p / ((gamma - 1.0) * e)


def ideal_gas_internal_energy(p, rho, gamma):
    """e = p / ((gamma - 1) rho): the specific internal energy of a gas at (p, rho)."""
    return p / ((gamma - 1.0) * rho)


def ideal_gas_sound_speed(e, gamma):
    """c = sqrt(gamma p / rho) = sqrt(gamma (gamma - 1) e) (clipped at e >= 0)."""
    return jnp.sqrt(gamma * (gamma - 1.0) * jnp.clip(e, 0.0, None))


EQUATIONS_OF_STATE = {
    "tait": (tait_pressure, tait_density),
    "linear": (linear_pressure, linear_density),
    "ideal_gas": (ideal_gas_pressure, ideal_gas_density),
}
GASES = ("ideal_gas",)
