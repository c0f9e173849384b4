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
