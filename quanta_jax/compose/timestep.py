"""Stable time-step limits for explicit WCSPH.

* acoustic CFL (Monaghan 1992; Morris, Fox & Zhu 1997 eq. 16): dt <= C h / (c0 + |v|max), C = 0.25
* viscous diffusion (Morris, Fox & Zhu 1997 eq. 17): dt <= 0.125 h^2 / nu
* body force (Monaghan 1992): dt <= 0.25 sqrt(h / |g|)
"""
from __future__ import annotations

import math


def time_step_limits(h: float, sound_speed: float, max_speed: float, nu: float,
                     g: float, cfl: float = 0.25, has_viscosity: bool = True,
                     has_body_force: bool = True) -> dict:
    """Each applicable limit [s] by name; the step is their minimum."""
    limits = {"acoustic CFL": cfl * h / (sound_speed + max_speed)}
    if has_viscosity and nu > 0:
        limits["viscous"] = 0.125 * h * h / nu
    if has_body_force and g > 0:
        limits["body force"] = 0.25 * math.sqrt(h / g)
    return limits


def disc_time_step_limits(mass, inertia, k_translation, k_rotation, safety: float = 0.8):
    """Critical step of explicit disc dynamics (PFC-style estimate; Potyondy & Cundall 2004):
    dt = safety * min_i min(sqrt(m_i / k_i^tran), sqrt(I_i / k_i^rot)), with k^tran the sum
    of normal (or shear, if larger) stiffnesses on disc i and k^rot the sum of bond bending
    stiffnesses plus shear-spring levers K_s R^2.  A chain of equal springs is stable up to
    sqrt(m / K) (2 / omega_max), which this bounds from below.  On a bonded lattice the
    rotational limit is usually the binding one."""
    limits = {}
    for name, m, k in (("disc translation", mass, k_translation),
                       ("disc rotation", inertia, k_rotation)):
        stiff = k > 0
        if stiff.any():
            limits[name] = safety * float(math.sqrt(min(m[stiff] / k[stiff])))
    return limits
