"""Float32 / float64 switch.

JAX keeps float64 off unless ``jax_enable_x64`` is set.  A float64 run switches it on for the
process; float32 runs stay float32 afterwards because every array here is created with an
explicit dtype.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

PRECISIONS = ("float32", "float64")


def real_dtype(precision: str):
    """The floating dtype for ``precision`` ('float32' or 'float64'), enabling x64 if needed."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision == "float64" and not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
    return jnp.float64 if precision == "float64" else jnp.float32
