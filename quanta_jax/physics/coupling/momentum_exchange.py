"""Momentum-exchange coupling (Fakhimi & Lanari 2014; Lanari & Fakhimi 2015; QUANTA eqs. 4-6).

A fluid particle (radius r_s, mass m_s) that overlaps a disc (radius R, mass m_b) is pushed
out along the line of centres n (from the disc to the particle) by

    f_n = max( dv_n / (dt (1/m_b + 1/m_s)),  k_n * overlap ),   overlap = R + r_s - d > 0,

where dv_n = -(v_s - v_b) . n is the approach speed: the first term is the impulse that
cancels the approach in one step (a perfectly plastic collision), the second a penalty
spring that holds a particle at rest against its pressure.  The disc gets -f_n n.  The force
passes through the disc centre, so it carries no torque, and there is no shear traction.
Fixed and prescribed discs act as infinitely heavy (1/m_b = 0).

Every fluid particle is tested against every disc (an N_fluid x N_discs array): meant for
scenes with a few bodies; many-disc bodies want the dummy-particle coupling.
"""
from __future__ import annotations

import jax.numpy as jnp


def momentum_exchange_forces(r_s, v_s, m_s, fluid, r_b, v_b, inv_m_b, radius_b, r_particle,
                             stiffness, dt, displacement):
    """Coupling forces ``(on_fluid (N_s, 2), on_discs (N_b, 2))`` [N/m].

    ``fluid`` (N_s,) masks the SPH particles that take part (walls do not); ``inv_m_b``
    (N_b,) is 1 / m_b for free discs and 0 for fixed or prescribed ones; ``r_particle`` the
    SPH particle radius (dx / 2); ``stiffness`` k_n [N/m per metre of depth];
    ``displacement(a, b)`` the domain's a - b (periodic axes wrap).
    """
    d = displacement(r_s[:, None, :], r_b[None, :, :])  # (N_s, N_b, 2), disc -> particle
    dist = jnp.sqrt(jnp.sum(d * d, -1))
    overlap = radius_b[None, :] + r_particle - dist
    touching = (overlap > 0) & fluid[:, None]
    safe = jnp.where(touching, dist, 1.0)
    n = d / safe[..., None]
    approach = -jnp.sum((v_s[:, None, :] - v_b[None, :, :]) * n, -1)
    reduced = 1.0 / (inv_m_b[None, :] + 1.0 / m_s[:, None])
    f = jnp.maximum(jnp.maximum(approach, 0.0) * reduced / dt, stiffness * overlap)
    f = jnp.where(touching, f, 0.0)[..., None] * n
    return jnp.sum(f, 1), -jnp.sum(f, 0)
