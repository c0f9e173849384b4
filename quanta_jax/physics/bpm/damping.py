"""Damping of disc motion.

* Local non-viscous damping (Cundall 1987; Potyondy & Cundall 2004 eq. 3): per degree of
  freedom F_d = -alpha |F| sign(v), alpha ~ 0.7 for quasi-static loading and genesis.  It
  removes energy at every vibration frequency alike but also slows free fall to (1 - alpha) g,
  and reverse-mode gradients through it explode: use viscous damping when differentiating.
* Mass-proportional viscous damping: F_d = -c m v, M_d = -c I omega; c = 2 zeta omega_1 damps
  mode 1 at ratio zeta.  Smooth, so gradients through long rollouts stay exact.
"""
from __future__ import annotations

import jax.numpy as jnp


def local_damping(force, velocity, alpha):
    """Damping force (same shape as ``force``) from the undamped force and the velocity."""
    return -alpha * jnp.abs(force) * jnp.sign(velocity)


def viscous_damping(mass, velocity, c):
    """-c m v (broadcasts a per-disc mass or inertia over the velocity's last axis)."""
    m = mass[..., None] if velocity.ndim > mass.ndim else mass
    return -c * m * velocity
