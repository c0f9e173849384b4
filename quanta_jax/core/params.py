"""The parameter pytree: every number a user may differentiate (``jax.grad``) or sweep
(``jax.vmap``).  Static choices (kernel, effect list, sizes) are not here: they live in the
scene and are fixed at trace time.

Per-material arrays have one entry per scene material, indexed by ``ParticleState.material``.
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.core.pytree import pytree_dataclass


@pytree_dataclass
class Params:
    """Calibratable numbers.

    rest_density: (M,) rest density rho0 [kg/m^3]
    sound_speed: (M,) artificial sound speed c0 [m/s]
    kinematic_viscosity: (M,) nu [m^2/s]
    tait_gamma: (M,) Tait exponent (7 for water)
    background_pressure: (M,) added to the EOS pressure [Pa]
    body_force: (2,) acceleration g [m/s^2]
    body_force_ramp: () time over which g is ramped smoothly from 0 [s] (0 = no ramp)
    av_alpha, av_beta: () artificial viscosity coefficients (Monaghan & Gingold 1983)
    """

    rest_density: jnp.ndarray
    sound_speed: jnp.ndarray
    kinematic_viscosity: jnp.ndarray
    tait_gamma: jnp.ndarray
    background_pressure: jnp.ndarray
    body_force: jnp.ndarray
    body_force_ramp: jnp.ndarray
    av_alpha: jnp.ndarray
    av_beta: jnp.ndarray
