"""Open-boundary layout of a scene: buffer and spare particles, zones, the extended domain.

The scene's domain is the interior; the run's domain adds the inflow buffer on the left and
the outflow buffer and the parking lattice of spare particles on the right
(``physics.sph.open_boundaries``).
"""
from __future__ import annotations

import math

import numpy as np

from quanta_jax.physics.sph.eos import EQUATIONS_OF_STATE, GASES, ideal_gas_internal_energy
from quanta_jax.physics.sph.open_boundaries import OpenBoundaryZones
from quanta_jax.scenes.derived import cutoff, smoothing_length, wall_layers_needed
from quanta_jax.scenes.geometry import cells
from quanta_jax.scenes.model import Scene

PARKING_MARGIN = 1.1  # parking slots this many neighbour ranges apart: no pairs
# default spare particles: four lattice columns, and at least 6 % of the domain's lattice.
# The start-up of the viscous cylinder (Re 30, c0 = 20 U, D/dx = 20) took in 0.7 columns
# more than it let out at a background pressure of 1e4 Pa, more than 2 at 500 Pa; that is a
# share of the fluid, so at D/dx = 40 four columns ran dry at t = 0.44 s.
POOL_COLUMNS = 4
POOL_SHARE = 0.06


def lattice_rows(scene: Scene) -> np.ndarray:
    """y of the lattice rows across the (periodic) domain."""
    dx, (lo, hi) = scene.numerics.dx, (scene.domain.lo[1], scene.domain.hi[1])
    return lo + (np.arange(cells(lo, hi, dx)) + 0.5) * dx


def boundary_states(scene: Scene) -> tuple:
    """(inflow density, outflow density, specific internal energy) of the open
    boundaries; a density is None where it is not imposed (see ``OpenBoundary``)."""
    ob = scene.open_boundary
    m = scene.materials[scene.material_index(ob.material)]
    if m.eos in GASES:
        e = ideal_gas_internal_energy(ob.pressure, m.density, m.gas_gamma)
        out = None if ob.outflow_pressure is None else ob.outflow_pressure / (
            (m.gas_gamma - 1.0) * e)
        return m.density, out, e
    inverse = EQUATIONS_OF_STATE[m.eos][1]

    def density(p):
        return float(inverse(p, m.density, m.sound_speed, m.tait_gamma, m.background_pressure))

    p_out = m.background_pressure if ob.outflow_pressure is None else ob.outflow_pressure
    return (None if ob.pressure is None else density(ob.pressure)), density(p_out), 0.0


PROFILE_POINTS = 201  # a parabolic inflow tabulated for linear interpolation (error 6e-5)


def inflow_profile(scene: Scene) -> tuple:
    """(y, u) table of the inflow velocity."""
    ob = scene.open_boundary
    if ob.profile is not None:
        ys, us = zip(*ob.profile)
        return tuple(map(float, ys)), tuple(map(float, us))
    if ob.parabolic:
        lo, hi = map(float, (scene.domain.lo[1], scene.domain.hi[1]))
        y = np.linspace(lo, hi, PROFILE_POINTS)
        u = 1.5 * ob.velocity * (1 - ((2 * y - lo - hi) / (hi - lo)) ** 2)
        return tuple(map(float, y)), tuple(map(float, u))
    return (float(scene.domain.lo[1]),), (float(ob.velocity),)


def channel_walls(scene: Scene, zones: OpenBoundaryZones) -> np.ndarray:
    """Positions of the walls of a walled channel (``open_boundary.walls``): one kernel
    support of rows below y = lo and above y = hi, on the lattice columns from the inflow
    buffer's start to the outflow buffer's end (not beyond: the parking lattice must stay
    out of their reach)."""
    dx = scene.numerics.dx
    layers = wall_layers_needed(scene)
    xs = zones.x_in - zones.buffer + (np.arange(cells(zones.x_in - zones.buffer, zones.x_end,
                                                      dx)) + 0.5) * dx
    k = np.arange(layers) + 0.5
    ys = np.concatenate([scene.domain.lo[1] - k * dx, scene.domain.hi[1] + k * dx])
    X, Y = np.meshgrid(xs, ys)
    return np.stack([X.ravel(), Y.ravel()], axis=1)


def open_boundary_zones(scene: Scene) -> OpenBoundaryZones:
    num = scene.numerics
    dx = num.dx
    rows = lattice_rows(scene)
    buffer = math.ceil(cutoff(scene) / dx - 1e-9) * dx
    reach = cutoff(scene) + num.skin * smoothing_length(scene)
    spacing = PARKING_MARGIN * reach
    height = scene.domain.hi[1] - scene.domain.lo[1]
    park_rows = max(1, int(height // spacing))
    pool = pool_size(scene)
    rho_in, rho_out, e = boundary_states(scene)
    m = scene.materials[scene.material_index(scene.open_boundary.material)]
    ys, us = inflow_profile(scene)
    x_out = float(scene.domain.hi[0])
    return OpenBoundaryZones(
        x_in=float(scene.domain.lo[0]), x_out=x_out, buffer=buffer,
        y_lo=float(scene.domain.lo[1]), park_x=x_out + buffer + reach,
        park_spacing=spacing, park_rows=park_rows,
        # room for the pool and as many particles again that the outflow may release first
        park_slots=park_rows * math.ceil(2 * pool / park_rows),
        profile_y=ys, profile_u=us, inflow_density=rho_in, outflow_density=rho_out, energy=e,
        material=scene.material_index(m.name), cell_area=dx * dx,
        max_spawn=2 * len(rows), ramp=float(scene.open_boundary.ramp),
        walls=bool(scene.open_boundary.walls))


def pool_size(scene: Scene) -> int:
    ob = scene.open_boundary
    if ob.pool is not None:
        return ob.pool
    lo, hi = scene.domain.lo, scene.domain.hi
    lattice = (hi[0] - lo[0]) * (hi[1] - lo[1]) / scene.numerics.dx ** 2
    return max(POOL_COLUMNS * len(lattice_rows(scene)), math.ceil(POOL_SHARE * lattice))


def run_domain_x(zones: OpenBoundaryZones) -> tuple:
    """x extent of the run's domain: inflow buffer to the end of the parking lattice."""
    cols = zones.park_slots // zones.park_rows
    return zones.x_in - zones.buffer, zones.park_x + cols * zones.park_spacing


def boundary_particles(scene: Scene, zones: OpenBoundaryZones) -> tuple:
    """Initial (positions, velocities) of the inflow and outflow buffers and the spare
    particles in their parking slots.  The buffers hold the inflow's velocity at t = 0."""
    dx, rows = scene.numerics.dx, lattice_rows(scene)
    cols = np.arange(round(zones.buffer / dx)) + 0.5
    xs = np.concatenate([zones.x_in - cols * dx, zones.x_out + cols * dx])
    X, Y = np.meshgrid(xs, rows)
    buf = np.stack([X.ravel(), Y.ravel()], axis=1)
    u = np.interp(buf[:, 1], zones.profile_y, zones.profile_u)
    park = np.stack(zones.slot_xy(np.arange(pool_size(scene))), axis=1)
    r = np.concatenate([buf, park])
    v = np.zeros_like(r)
    if zones.ramp == 0:
        v[: len(buf), 0] = u
    return r, v
