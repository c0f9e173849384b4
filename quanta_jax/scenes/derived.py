"""Quantities derived from a scene: smoothing length, cutoff, particle positions, dt limits."""
from __future__ import annotations

import math

import numpy as np

from quanta_jax.compose.timestep import time_step_limits
from quanta_jax.physics.sph.eos import GASES
from quanta_jax.physics.sph.kernels import KERNELS
from quanta_jax.scenes.geometry import lattice_box, wall_frame
from quanta_jax.scenes.model import Group, Scene


def smoothing_length(scene: Scene) -> float:
    return scene.numerics.h_over_dx * scene.numerics.dx


def smoothing_length_growth(scene: Scene) -> float:
    """Largest h / h0 a run can reach.  With smoothing-length evolution h^2 rho is invariant
    (d(h^2 rho)/dt = 0), and the density guard keeps rho >= (1 - max_density_variation)
    rho0, so h <= h0 / sqrt(1 - max_density_variation) (2 % margin for the time stepping)."""
    if "smoothing_length_evolution" not in scene.effects:
        return 1.0
    return 1.02 / math.sqrt(1.0 - scene.numerics.max_density_variation)


def group_spacing(scene: Scene, group: Group) -> float:
    return group.spacing if group.spacing is not None else scene.numerics.dx


def cutoff(scene: Scene) -> float:
    """Neighbour cutoff: the kernel support at the largest h the run can reach."""
    widest = max([scene.numerics.dx] + [group_spacing(scene, g) for g in scene.groups])
    return (KERNELS[scene.numerics.kernel].support * scene.numerics.h_over_dx * widest
            * smoothing_length_growth(scene))


def wall_layers_needed(scene: Scene) -> int:
    """Rows of wall particles that give a fluid particle on the wall full kernel support."""
    return math.ceil(cutoff(scene) / scene.numerics.dx - 1e-9)


def group_positions(scene: Scene, group: Group) -> np.ndarray:
    dx = group_spacing(scene, group)
    lo, hi = group.box
    if group.frame is None:
        return lattice_box(lo, hi, dx)
    layers = group.layers if group.layers is not None else wall_layers_needed(scene)
    return wall_frame(lo, hi, dx, layers, group.frame)


def initial_sound_speeds(scene: Scene) -> list:
    """Sound speed of each group at t = 0: c0 of a liquid, sqrt(gamma p / rho) of a gas."""
    out = []
    for g in scene.groups:
        m = scene.materials[scene.material_index(g.material)]
        if m.eos in GASES:
            out.append(math.sqrt(m.gas_gamma * g.pressure / m.density))
        else:
            out.append(m.sound_speed)
    return out


def scene_time_step_limits(scene: Scene) -> dict:
    """Stable-step limits from the scene's initial state.  For a gas the sound speed changes
    as the flow evolves (a shock heats it): dt stays fixed at the value from the initial
    c_max, and the run's health check stops a gas run whose local Courant number
    dt (c_i + |v_i|) / h exceeds ``driver.guards.GAS_COURANT_LIMIT``; a scene that expects
    hotter gas lowers numerics.cfl accordingly."""
    mats = scene.materials
    speeds = [math.hypot(*g.velocity) for g in scene.groups]
    ob = scene.open_boundary
    if ob is not None:
        speeds += [ob.velocity] if ob.velocity is not None else [u for _, u in ob.profile]
    return time_step_limits(
        h=smoothing_length(scene),
        sound_speed=max(initial_sound_speeds(scene)),
        max_speed=max(speeds, default=0.0),
        nu=max(m.viscosity for m in mats),
        g=math.hypot(*scene.body_force),
        cfl=scene.numerics.cfl,
        has_viscosity="viscosity" in scene.effects,
        has_body_force="body_force" in scene.effects,
    )
