"""Prescribed rigid motion of wall groups (wavemaker paddles, moving gates, sloshing tanks).

Each moving group keeps its reference positions r0 (its lattice at t = 0) and follows

    r(t) = c + d(t) + R(theta(t)) (r0 - c),      d = (x(t), y(t)),

a translation d and a rotation theta about the centre c (both zero at t = 0).  Velocity and
acceleration are the first and second time derivatives of r(t), taken by forward-mode
autodiff of the law, so a wall's velocity is exactly its motion's: the no-slip mirror
velocity and the continuity equation see it, and Adami's pressure extrapolation sees the
wall acceleration a_w (Adami, Hu & Adams 2012, J. Comput. Phys. 231:7057, eq. 27,
p_w = [sum_f p_f W + (g - a_w) . sum_f rho_f r_wf W] / sum_f W; ``physics.sph.walls``).
The law's parameters are arrays of the parameter pytree, so the rollout is differentiable
in them.
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np


@dataclasses.dataclass(frozen=True)
class RigidMotion:
    """One wall group's motion (static): ``index`` its particles in the state, ``reference``
    their (n, 2) positions at t = 0 [m], ``centre`` c [m], ``law(t, parameters) -> (x, y,
    theta)`` [m, m, rad], ``name`` the group (its key in ``Params.wall_motion``)."""

    name: str
    index: np.ndarray
    reference: np.ndarray
    centre: tuple
    law: Callable


def rigid_positions(motion: RigidMotion, t, parameters):
    """r(t) of the group's particles, (n, 2)."""
    x, y, theta = motion.law(t, parameters)
    c = jnp.asarray(motion.centre, t.dtype)
    rel = jnp.asarray(motion.reference, t.dtype) - c
    cos, sin = jnp.cos(theta), jnp.sin(theta)
    turned = jnp.stack([cos * rel[:, 0] - sin * rel[:, 1], sin * rel[:, 0] + cos * rel[:, 1]],
                       axis=1)
    return c + jnp.stack([x, y]) + turned


def wall_velocity(motion: RigidMotion, t, parameters):
    """v(t) = dr/dt of the group's particles (forward mode)."""
    return jax.jvp(lambda s: rigid_positions(motion, s, parameters), (t,),
                   (jnp.ones_like(t),))[1]


def wall_kinematics(motion: RigidMotion, t, parameters):
    """``(r, v, a)`` of the group's particles at time ``t``: positions and their first and
    second time derivatives (nested forward mode)."""
    def velocity(s):
        return jax.jvp(lambda u: rigid_positions(motion, u, parameters), (s,),
                       (jnp.ones_like(s),))

    (r, v), (_, a) = jax.jvp(velocity, (t,), (jnp.ones_like(t),))
    return r, v, a


def move_walls(motions: tuple, state, parameters: dict, velocity_lag):
    """``state`` with every moving group's positions and wall accelerations set to their
    values at ``state.t`` and velocities to theirs at ``state.t - velocity_lag`` (the
    integrator's half step) (``parameters``: ``Params.wall_motion``)."""
    r, v, acc = state.r, state.v, state.wall_acceleration
    for m in motions:
        rm, _, am = wall_kinematics(m, state.t, parameters[m.name])
        vm = wall_velocity(m, state.t - velocity_lag, parameters[m.name])
        r, v, acc = r.at[m.index].set(rm), v.at[m.index].set(vm), acc.at[m.index].set(am)
    return state.replace(r=r, v=v, wall_acceleration=acc)


def set_wall_velocities(motions: tuple, state, parameters: dict):
    """``state`` with every moving group's velocities at ``state.t`` (positions and
    accelerations, already there, are left as they are)."""
    v = state.v
    for m in motions:
        v = v.at[m.index].set(wall_velocity(m, state.t, parameters[m.name]))
    return state.replace(v=v)
