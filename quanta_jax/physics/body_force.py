"""Body force (gravity or a driving pressure gradient) with an optional smooth start.

Ramp (Adami, Hu & Adams 2012, J. Comput. Phys. 231:7057, sec. 6):
    g(t) = g * 0.5 (sin((t / t_d - 0.5) pi) + 1)  for t < t_d,  g afterwards.
A sudden g in a resting fluid starts pressure waves; the ramp lets it settle quietly.
"""
from __future__ import annotations

import jax.numpy as jnp


def ramped_body_force(g, t, ramp_time):
    td = jnp.maximum(ramp_time, 1e-30)
    s = jnp.where(t < ramp_time, 0.5 * (jnp.sin((t / td - 0.5) * jnp.pi) + 1.0), 1.0)
    return g * s
