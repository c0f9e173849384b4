"""Inflow/outflow boundaries on a fixed-size particle set (Federico et al. 2012).

Federico, Marrone, Colagrossi, Aristodemo & Antuono 2012, Eur. J. Mech. B/Fluids 34:35-46.
The flow enters at x = x_in and leaves at x = x_out, along +x; the other axis is periodic, or
closed by walls running through both buffers (a walled channel).
Each particle's zone follows from its x alone:

* inflow buffer, x_in - L <= x < x_in (L >= one kernel support): the particles move at the
  imposed velocity u(y), optionally ramped up from rest as u(y) (1 - cos(pi t / T)) / 2
  for t < T (a smooth start from rest; an impulsive one sends a pressure wave through the
  domain); their density is either imposed too or (the incompressible
  choice: velocity in, pressure out) follows the continuity equation, so the inflow
  pressure adjusts to the flow;
* interior, x_in <= x <= x_out: ordinary fluid;
* outflow buffer, x_out < x <= x_out + L: the particles keep the velocity they had on
  entering (zero gradient; between walls only its x component; during a ramp they move
  at the ramped inflow u(y, t), which is the section's mean speed for a uniform inflow,
  so the fluid that starts at rest in the buffer does not block the outlet) and either
  take the imposed outflow density (pressure), which anchors the pressure level, or keep
  their own (frozen; a supersonic outflow);
* parked, x >= x_park: the pool of spare particles, one per slot of a lattice whose spacing
  exceeds the neighbour range, so a parked particle has no neighbours and costs only its
  share of the cell list.

When an inflow particle crosses x_in it becomes fluid and a spare particle takes its place
at x - L (same y), so the buffer lattice is continued exactly (Federico's creation rule).
An outflow particle that passes x_out + L is parked at the next neighbour-list rebuild (or
spawn): a parking jump forces a rebuild, and outflow particles leave one by one, so parking
each at once rebuilt the list at about every other step (measured: 56 rebuilds in 130 steps of
the viscous cylinder, against about 13 that the skin needs).  Until then it drifts on beyond
the buffer, out of reach of the interior, and at most half a skin, since its own move
triggers the rebuild.  The particle count never changes, so
the step compiles once; a pool that runs dry (or a parking lattice that fills) is counted in
``ParticleState.unplaced`` and stops the run (``driver.guards``), never silently.
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import jax.numpy as jnp

from quanta_jax.core.state import Kind


@dataclasses.dataclass(frozen=True)
class OpenBoundaryZones:
    """Static geometry of the open boundaries (trace-time constants).

    ``x_in``/``x_out`` the inflow/outflow sections [m], ``buffer`` their thickness L [m];
    parking: slots from (``park_x``, ``y_lo``) on a lattice of ``park_spacing`` [m] with
    ``park_rows`` slots per column and ``park_slots`` in all; inflow: ``profile_y`` and
    ``profile_u`` [m/s] tabulate u(y) (piecewise linear; one entry for a uniform stream);
    ``inflow_density`` [kg/m^3] is imposed, or None (continuity), ``energy`` [J/kg] (gases)
    is imposed, on particles of ``material`` (index) of lattice area ``cell_area`` [m^2]
    (a spawned particle's mass is its density times it);
    ``outflow_density`` is imposed, or None (frozen); ``max_spawn`` bounds how many
    particles may cross x_in in one step (static array size); ``ramp`` [s] the start-up
    time T of the inflow velocity (0: impulsive); ``walls``: the channel has walls along
    y = lo and hi (the outflow buffer then moves along x only).
    """

    x_in: float
    x_out: float
    buffer: float
    y_lo: float
    park_x: float
    park_spacing: float
    park_rows: int
    park_slots: int
    profile_y: tuple
    profile_u: tuple
    inflow_density: Optional[float]
    outflow_density: Optional[float]
    energy: float
    material: int
    cell_area: float
    max_spawn: int
    ramp: float = 0.0
    walls: bool = False

    @property
    def x_end(self) -> float:
        return self.x_out + self.buffer

    def inflow_velocity(self, y, t):
        """u(y) of the inflow at time t, (n, 2)."""
        ys, us = (jnp.asarray(a, y.dtype) for a in (self.profile_y, self.profile_u))
        u = jnp.interp(y, ys, us)
        if self.ramp > 0:
            u = u * 0.5 * (1.0 - jnp.cos(jnp.pi * jnp.minimum(t / self.ramp, 1.0)))
        return jnp.stack([u, jnp.zeros_like(u)], axis=-1)

    def slot_xy(self, rank):
        """Parking (x, y) of the spare particle of ``rank`` (0, 1, ...); numpy or jax."""
        col, row = rank // self.park_rows, rank % self.park_rows
        s = self.park_spacing
        return self.park_x + (col + 0.5) * s, self.y_lo + (row + 0.5) * s


def interior(zones: OpenBoundaryZones, r):
    """Particles whose rates are integrated: x_in <= x <= x_out."""
    return (r[:, 0] >= zones.x_in) & (r[:, 0] <= zones.x_out)


def density_evolves(zones: OpenBoundaryZones, r):
    """Particles whose density follows the continuity equation: the interior, and the
    inflow buffer unless its density is imposed."""
    if zones.inflow_density is not None:
        return interior(zones, r)
    return (r[:, 0] >= zones.x_in - zones.buffer) & (r[:, 0] <= zones.x_out)


def parked(zones: OpenBoundaryZones, r):
    return r[:, 0] >= zones.park_x


def recycle(zones: OpenBoundaryZones, r_old, state, rebuild_due=True):
    """Create and remove particles after a drift from ``r_old`` to ``state.r``.

    Each particle that crossed x_in is followed by a spare one spawned at x - L with the
    inflow velocity and the imposed inflow density (or the crossing particle's); those that
    left the outflow buffer are parked when the neighbour list is rebuilt anyway
    (``rebuild_due``, or a spawn this step); particles in the outflow buffer take the imposed
    outflow density.  During a ramp, the inflow buffer (and until its end the outflow
    buffer) takes the inflow velocity of the time.  Spawned and parked particles get zero
    rates.  ``state.unplaced``
    grows by the particles that found no spare particle or no parking slot.
    """
    n = state.n
    fluid = state.kind == Kind.FLUID
    x_old, x = r_old[:, 0], state.r[:, 0]
    was_parked = fluid & (x_old >= zones.park_x)
    pool = was_parked | (fluid & (x > zones.x_end))
    crossed = fluid & (x_old < zones.x_in) & (x >= zones.x_in)

    # the k-th crossing particle is followed by the k-th spare one, in index order
    src = jnp.nonzero(crossed, size=zones.max_spawn, fill_value=n)[0]
    dst = jnp.nonzero(pool, size=zones.max_spawn, fill_value=n)[0]
    pair = (src < n) & (dst < n)
    dst = jnp.where(pair, dst, n)  # index n: dropped by the scatters below
    at = jnp.clip(src, 0, n - 1)
    spawn_r = state.r[at] - jnp.asarray([zones.buffer, 0.0], state.r.dtype)
    spawned = jnp.zeros(n, bool).at[dst].set(True, mode="drop")

    # the rest of the pool fills the parking lattice in index order
    park_now = rebuild_due | jnp.any(pair)
    stay = pool & ~spawned & (park_now | was_parked)
    rank = jnp.cumsum(stay) - 1
    fits = stay & (rank < zones.park_slots)
    slots = jnp.stack(zones.slot_xy(rank), axis=-1).astype(state.r.dtype)
    r = jnp.where(fits[:, None], slots, state.r)
    r = r.at[dst].set(spawn_r, mode="drop")
    v = jnp.where(fits[:, None], 0.0, state.v)
    if zones.ramp > 0:
        outflow = (r[:, 0] > zones.x_out) & (r[:, 0] <= zones.x_end) & (state.t < zones.ramp)
        buffers = fluid & ((r[:, 0] < zones.x_in) | outflow)
        v = jnp.where(buffers[:, None], zones.inflow_velocity(r[:, 1], state.t), v)
    if zones.walls:
        # between walls the outflow buffer moves along x only: a frozen wall-normal
        # velocity carried particles through a wall there (a channel at Re = 20)
        out_buffer = fluid & (r[:, 0] > zones.x_out) & (r[:, 0] <= zones.x_end)
        v = v.at[:, 1].set(jnp.where(out_buffer, 0.0, v[:, 1]))
    v = v.at[dst].set(zones.inflow_velocity(spawn_r[:, 1], state.t), mode="drop")
    reset = spawned | fits
    rho = state.rho.at[dst].set(state.rho[at] if zones.inflow_density is None
                                else zones.inflow_density, mode="drop")
    if zones.outflow_density is not None:
        out_zone = fluid & ~reset & (r[:, 0] > zones.x_out) & (r[:, 0] <= zones.x_end)
        rho = jnp.where(out_zone, zones.outflow_density, rho)
    out = dict(r=r, v=v, rho=rho,
               # a spawned particle fills one lattice cell at its density: with the rest
               # mass instead, the buffer's compressed particles entered the channel at a
               # density their spacing did not have, and spread 1-3 % beyond the lattice
               mass=jnp.where(spawned, rho * zones.cell_area, state.mass),
               material=jnp.where(spawned, zones.material, state.material),
               dv=jnp.where(reset[:, None], 0.0, state.dv),
               drho=jnp.where(reset, 0.0, state.drho),
               unplaced=(state.unplaced + jnp.sum(crossed) - jnp.sum(pair)
                         + jnp.sum(stay & ~fits)).astype(state.unplaced.dtype))
    if state.e is not None:
        out["e"] = jnp.where(spawned, zones.energy, state.e)
    if state.de is not None:
        out["de"] = jnp.where(reset, 0.0, state.de)
    if state.drift is not None:
        out["drift"] = jnp.where(reset[:, None], 0.0, state.drift)
    return state.replace(**out)
