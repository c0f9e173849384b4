"""Point forces and moments on chosen discs, brought to full size smoothly.

Ramp: s(t) = (1 - cos(pi t / T)) / 2 for t < T, 1 afterwards.  Starting a static load
smoothly excites little vibration, so a damped quasi-static run settles sooner.
"""
from __future__ import annotations

import jax.numpy as jnp


def load_ramp(t, ramp_time):
    tr = jnp.maximum(ramp_time, 1e-30)
    return jnp.where(t < ramp_time, 0.5 * (1.0 - jnp.cos(jnp.pi * t / tr)), 1.0)
