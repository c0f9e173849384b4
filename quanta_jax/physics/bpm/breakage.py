"""Bond breakage (Potyondy & Cundall 2004, sec. 2.2): a bond breaks in tension when its
largest tensile stress reaches the tensile strength, in shear when its shear stress reaches
the shear strength.  Strengths are drawn per bond, ``mean + std * z`` with z ~ N(0, 1)
fixed at bonding, clipped at zero; optionally the shear strength grows with compression
(PFC 5).  A broken bond is gone for good.
"""
from __future__ import annotations

import jax.numpy as jnp

INTACT, TENSION, SHEAR = 0, 1, 2


def bond_strengths(mean, std, z):
    return jnp.maximum(mean + std * z, 0.0)


def frictional_shear_strength(cohesion, normal_stress, friction_angle):
    """PFC 5 parallel-bond shear strength c_bar - sigma_bar tan(phi_bar), with sigma_bar =
    F_n / A (tension positive: compression strengthens the bond); phi_bar = 0 is P&C 2004."""
    return jnp.maximum(cohesion - normal_stress * jnp.tan(friction_angle), 0.0)


def breakage(sigma, tau, tensile_strength, shear_strength, intact):
    """``(still_intact, mode)``: mode is TENSION or SHEAR for bonds breaking now, else
    INTACT.  Tension wins when both criteria are met in the same step."""
    tension = intact & (sigma >= tensile_strength)
    shear = intact & ~tension & (tau >= shear_strength)
    mode = jnp.where(tension, TENSION, jnp.where(shear, SHEAR, INTACT))
    return intact & ~tension & ~shear, mode
