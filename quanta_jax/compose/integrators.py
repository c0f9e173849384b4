"""Kick-drift-kick (velocity Verlet) for WCSPH with the density on the drift.

Treating (r, rho) as coordinates and v as momentum, the acoustic pair p(rho) <-> v is
advanced as a leapfrog (Stormer-Verlet; Monaghan 2005, Rep. Prog. Phys. 68:1703, sec. 10;
cf. Adami, Hu & Adams 2013, J. Comput. Phys. 241:292, eq. 13-15):

    v^{n+1/2} = v^n + dt/2 a^n
    r^{n+1}   = r^n + dt v^{n+1/2}
    rho^{n+1} = rho^n + dt D^n,              D^n = D(r^n, v^{n+1/2})
    a^{n+1}   = a(r^{n+1}, rho^{n+1}, v^{n+1/2})
    v^{n+1}   = v^{n+1/2} + dt/2 a^{n+1}
    D^{n+1}   = D(r^{n+1}, v^{n+1} + dt/2 a^{n+1})

so the density moves with the time-centred velocity, and a and D share one pair geometry
(one neighbour pass per step).  Optional parts, present only when the scene's effects ask
for them: the XSPH correction (Monaghan 1992) is added to the drift velocity, r^{n+1} =
r^n + dt (v^{n+1/2} + dv_xsph^n); a summation density replaces rho^{n+1} by its value at
r^{n+1}; the smoothing length advances as h^{n+1} = h^n + dt dh^n alongside rho, and so
does the specific internal energy of a gas, e^{n+1} = e^n + dt E^n, with an energy equation.

Using the previous step's velocity in D instead lags the acoustic feedback and makes a
resting tank blow up (measured: hydrostatic tank, t ~ 0.8).
Walls are fixed in space, their velocity a boundary value (e.g. a sliding lid), except the
groups with a prescribed motion (``physics.sph.wall_motion``): right after the drift, before
the neighbour update, those are placed at r(t^{n+1}) with their acceleration there and the
half-step velocity v(t^{n+1/2}) (what the fluid carries into the rates), and their density
rate sees v(t^{n+1/2}) + dt a_w like the fluid's; the step ends with v(t^{n+1}).  (With
v(t^{n+1}) in the rates instead, the fluid in a tank accelerating at a saw a wall
a dt / 2 ahead of it and sank into the floor: -2 % floor pressure after 2 s.)
With open boundaries, particles are created and parked right after the drift, before the
neighbour update (``physics.sph.open_boundaries.recycle``), so the rates see the new set.
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.core.state import Kind
from quanta_jax.physics.sph.open_boundaries import recycle
from quanta_jax.physics.sph.wall_motion import move_walls, set_wall_velocities


def kick_drift_kick(rates_fn, domain, neighbours, dt: float, open_boundary=None,
                    wall_motion: tuple = ()):
    """Returns ``init(state, nbrs, params)`` and ``step(state, nbrs, params)``.

    ``rates_fn(state, nbrs, params, lookahead) -> dict`` with ``dv`` and ``drho`` and,
    where the effects produce them, ``rho`` (summation density), ``drift`` (XSPH), ``dh``
    (smoothing-length rate) and ``de`` (energy equation; without it ``e`` stays constant).
    ``neighbours``: the :class:`~quanta_jax.core.neighbours.NeighbourFns` of the fluid list;
    ``open_boundary``: None or the :class:`~quanta_jax.physics.sph.open_boundaries.
    OpenBoundaryZones` of the scene; ``wall_motion``: the
    :class:`~quanta_jax.physics.sph.wall_motion.RigidMotion` of each moving wall group.
    """

    def store(state, rates):
        # rates become state fields of the same name; a summation density is a new rho
        return state.replace(**rates)

    def init(state, nbrs, params):
        dtc = jnp.asarray(dt, state.r.dtype)
        if wall_motion:
            state = move_walls(wall_motion, state, params.wall_motion, 0.0)
        return store(state, rates_fn(state, nbrs, params, 0.5 * dtc))

    def step(state, nbrs, params):
        dtc = jnp.asarray(dt, state.r.dtype)
        v_half = state.v + 0.5 * dtc * state.dv
        v_drift = v_half if state.drift is None else v_half + state.drift
        # wall particles stay put: their velocity is the wall's surface velocity (a lid)
        moves = (state.kind == Kind.FLUID)[:, None]
        r_old = state.r
        r = domain.wrap(jnp.where(moves, state.r + dtc * v_drift, state.r))
        step_no = state.step + 1
        # time from the step count: accumulating t += dt drifts in float32
        state = state.replace(r=r, v=v_half, rho=state.rho + dtc * state.drho,
                              t=step_no.astype(dtc.dtype) * dtc, step=step_no)
        if open_boundary is not None:
            # park only when the list is rebuilt anyway (jax-md's update repeats this test:
            # N distances, little beside the pair sums)
            state = recycle(open_boundary, r_old, state, neighbours.rebuild_due(r, nbrs))
            v_half = state.v
        if wall_motion:
            # walls at r(t^{n+1}) with the half-step velocity v(t^{n+1/2}), as the fluid's
            state = move_walls(wall_motion, state, params.wall_motion, 0.5 * dtc)
            v_half = state.v
        nbrs = neighbours.update(state.r, nbrs)
        if state.h is not None:
            state = state.replace(h=state.h + dtc * state.dh)
        if state.de is not None:
            state = state.replace(e=state.e + dtc * state.de)
        # v_half + dt a^{n+1} = v^{n+1} + dt/2 a^{n+1}
        rates = rates_fn(state, nbrs, params, dtc)
        state = store(state, rates).replace(v=v_half + 0.5 * dtc * rates["dv"])
        if wall_motion:  # positions and accelerations are at t^{n+1} already
            state = set_wall_velocities(wall_motion, state, params.wall_motion)
        return state, nbrs

    return init, step
