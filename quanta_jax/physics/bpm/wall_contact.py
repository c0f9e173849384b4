"""Disc contact with a flat wall: an infinite straight line with a prescribed velocity (a
rigid platen), through the linear contact law with Coulomb friction (Cundall & Strack 1979;
PFC 5 linear model, ball-facet contact).

A wall is a point p (moving at the wall velocity v_w) and a unit normal n pointing into the
half-plane where the discs live.  For a disc of radius R at x, moving at v with spin omega:

  overlap    U = R - (x - p).n   (> 0: touching; a disc past the wall line has U > R and
             is pushed back all the same: an infinite wall cannot be tunnelled through)
  tangent    s = n rotated +90 deg; contact point x - R n, whose sliding speed relative to
             the wall is v_s = (v - v_w).s - omega R
  stiffness  K_n = 2 t E_c (PFC 5 deformability method, k_n = A E* / L with A = 2 R t in 2D
             and L = R for a ball-facet contact, so the wall counts as a disc of infinite
             radius; E_c and kappa = K_n / K_s of the wall's solid material), K_s = K_n / kappa
  normal     F_n = K_n U along +n on the disc, no tension
  shear      xi <- xi + v_s dt (the elastic shear displacement of the spring, one per
             disc-wall pair), spring force on the disc F_s = -K_s xi along s, capped at
             |F_s| <= mu F_n (Coulomb slip; xi is reset to the capped spring, the excess
             spring energy is friction loss); torque on the disc -R F_s
  reaction   the force on the wall is minus the sum of the forces on its discs (the platen
             load).

No dashpot: 'contact_dashpots' damp disc-disc contacts only.  Walls act on free discs only
(fixed and prescribed discs are boundaries themselves).

Energies: strain 0.5 K_n U^2 + F_s^2 / (2 K_s); friction loss per step = work done on the
shear spring minus the change of its stored energy (as ``linear_contact``); a contact that
opens releases its shear spring into the friction loss.
"""
from __future__ import annotations

import jax.numpy as jnp


def wall_stiffness(modulus, stiffness_ratio, thickness):
    """``(K_n, K_s)`` of a disc-wall contact: K_n = 2 t E_c (independent of the radius)."""
    kn = 2.0 * thickness * modulus
    return kn, kn / stiffness_ratio


def wall_contact_forces(rel, v, omega, radius, normal, wall_velocity, shear_old,
                        stiffness, friction, dt):
    """Contacts of N discs with W walls (broadcast as (N, W)).

    ``rel`` (N, W, 2) = x - p, each disc centre relative to each wall's current point (pass
    differences of small numbers for float32: ``(r0 - p0) + (u - offset)``), ``normal``
    (W, 2) unit inward normals,
    ``wall_velocity`` (W, 2); ``v`` (N, 2) and ``omega`` (N,) the disc velocities over the
    step (shear increment); ``shear_old`` (N, W) spring displacements; ``stiffness`` =
    (K_n, K_s) and ``friction`` of shape (W,).  Returns ``(force (N, W, 2), torque (N, W),
    shear (N, W), touching (N, W), (strain (N, W), friction_loss (N, W), overlap (N, W)))``.
    """
    kn, ks = stiffness
    n = normal[None, :, :]
    s = jnp.stack([-normal[:, 1], normal[:, 0]], -1)[None, :, :]
    overlap = radius[:, None] - jnp.sum(rel * n, -1)
    touching = overlap > 0.0
    v_s = (jnp.sum((v[:, None, :] - wall_velocity[None, :, :]) * s, -1)
           - omega[:, None] * radius[:, None])
    f_n = jnp.where(touching, kn * overlap, 0.0)
    spring_old = ks * shear_old  # spring tension along s (its force on the disc is -spring)
    trial = jnp.where(touching, spring_old + ks * v_s * dt, 0.0)
    cap = friction * f_n
    # = clip(trial, -cap, cap), written so that a frictionless wall (cap = 0) has zero
    # shear stiffness under jvp/grad too (clip splits the derivative at the tie)
    spring = jnp.where(jnp.abs(trial) < cap, trial, jnp.sign(trial) * cap)
    slide = v_s * dt
    loss = jnp.where(touching,
                     0.5 * (spring_old + spring) * slide - (spring**2 - spring_old**2) / (2 * ks),
                     spring_old**2 / (2.0 * ks))
    f_s = -spring
    force = f_n[..., None] * n + f_s[..., None] * s
    torque = -radius[:, None] * f_s
    strain = jnp.where(touching, 0.5 * kn * overlap**2 + spring**2 / (2.0 * ks), 0.0)
    return force, torque, spring / ks, touching, (strain, loss, overlap)
