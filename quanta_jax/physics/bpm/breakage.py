"""Bond breakage (Potyondy & Cundall 2004, sec. 2.2): a bond breaks in tension when its
largest tensile stress reaches the tensile strength, in shear when its shear stress reaches
the shear strength.  Strengths are drawn per bond, ``mean + std * z`` with z ~ N(0, 1)
fixed at bonding, clipped at zero; optionally the shear strength grows with compression
(PFC 5).  A broken bond is gone for good.

Smooth damage (``[bonding] breakage = "smooth"``), a regularisation of that criterion whose
peak load is differentiable in the strengths: a bond carries ``(1 - D)`` times its
undamaged force and moment, with the damage

    D_new = max(D_old, h(x_t), h(x_s)),  x_t = (sigma - sigma_c) / (w sigma_c),
                                         x_s = (tau - tau_c) / (w tau_c),
    h(x) = 3 x^2 - 2 x^3 on [0, 1] (0 below, 1 above; C1 smoothstep),

sigma, tau the undamaged bond stresses (strain-driven damage, so D is a function of the
deformation history, not of the softened force).  Damage starts at the strength and is
complete (the bond broken: D = 1) once the stress of the undamaged bond exceeds it by the
relative window w; w -> 0 is the hard criterion.  The bond's force peaks inside the window,
at most (1 + w) times the strength.  D never decreases (unloading keeps the softened
stiffness; continuum damage mechanics, Lemaitre 1992, ch. 7), and the energy released is
the undamaged strain energy times the damage increment (the damage energy release rate
Y = U_0 times dD; for D 0 -> 1 in one step this is the hard model's release).

A softening bond inside a stiffer specimen snaps (its strain runs through the window in a
few time steps, whatever w), so the peak load sits at a corner of the load history and the
step on which the snap starts is discrete: the derivative of the peak then misses how the
snap moves in time.  ``t_D`` > 0 (``breakage_time``) rate-limits the damage,
D_new = max(D_old, min(h, D_old + dt / t_D)) (delay-damage regularisation, Allix & Deue
1997): a bond takes at least t_D to break, the snap spans t_D / dt steps and the peak
becomes a smooth maximum of the load history, where the timing term vanishes.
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


def damage_ramp(x):
    """h(x) = 3 x^2 - 2 x^3 clipped to [0, 1]: 0 for x <= 0, 1 for x >= 1, C1."""
    x = jnp.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def damage_excess(stress, strength, window):
    """(stress - strength) / (window * strength): where a stress sits in the damage window
    (+inf above a zero strength, which breaks at any positive stress as the hard model;
    -inf below an infinite one, which never breaks)."""
    finite = (strength > 0) & jnp.isfinite(strength)
    safe = jnp.where(finite, strength, 1.0)  # no inf / inf, nor its NaN in the gradient
    return jnp.where(finite, (stress - safe) / (window * safe),
                     jnp.where((strength <= 0) & (stress >= 0), jnp.inf, -jnp.inf))


def smooth_damage(sigma, tau, tensile_strength, shear_strength, damage, window,
                  max_increment=1.0):
    """``(new damage, mode)`` of the smooth damage law (module docstring): mode is TENSION
    or SHEAR for bonds whose damage reaches 1 now (by the larger of the two ramps; tension
    wins a tie), else INTACT.  ``sigma``/``tau``: the undamaged bond stresses;
    ``max_increment`` = dt / t_D caps the damage rate (1: none)."""
    d_t = damage_ramp(damage_excess(sigma, tensile_strength, window))
    d_s = damage_ramp(damage_excess(tau, shear_strength, window))
    target = jnp.maximum(d_t, d_s)
    if max_increment < 1.0:
        target = jnp.minimum(target, damage + max_increment)
    new = jnp.maximum(damage, target)
    breaking = (damage < 1.0) & (new >= 1.0)
    mode = jnp.where(breaking, jnp.where(d_t >= d_s, TENSION, SHEAR), INTACT)
    return new, mode
