"""Prepare a coupled scene: SPH particles (minus those the discs displace, plus the discs'
dummy particles), discs, the coupled step and its schedule."""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.coupled_step import CoupledModel, build_coupled_step
from quanta_jax.compose.disc_step import carry_contact_history
from quanta_jax.compose.step import pressure_field, wall_reactions_by_effect
from quanta_jax.compose.timestep import time_step_limits
from quanta_jax.core.coupled import BodyDummies, CoupledParams, CoupledState
from quanta_jax.core.discs import DiscKind
from quanta_jax.core.precision import real_dtype
from quanta_jax.core.state import Kind
from quanta_jax.driver.disc_simulation import (
    contact_neighbours,
    disc_frame_fields,
    disc_model,
    initial_disc_state,
    solid_params,
)
from quanta_jax.driver.guards import disc_health, fluid_health
from quanta_jax.driver.reallocation import reallocate_list
from quanta_jax.driver.simulation import (
    Simulation,
    has_gas,
    initial_state,
    output_times,
    scene_params,
    schedule,
    step_model,
)
from quanta_jax.physics.sph.eos import GASES
from quanta_jax.physics.sph.open_boundaries import parked
from quanta_jax.scenes.coupled import (
    coupling_effect,
    displaced_fluid,
    dummy_layout,
    fluid_clearance,
    fluid_part,
    solid_part,
)
from quanta_jax.scenes.derived import cutoff, initial_sound_speeds, smoothing_length
from quanta_jax.scenes.discs import critical_time_step, scene_bonds, scene_discs
from quanta_jax.scenes.model import Scene


def _select(state, keep):
    """The particles of ``state`` where ``keep`` (per-particle arrays only)."""
    n = state.n
    idx = jnp.asarray(np.flatnonzero(keep))
    return jax.tree_util.tree_map(lambda x: x[idx] if x.ndim and x.shape[0] == n else x,
                                  state)


def _append(state, extra):
    """``state`` with the particles of ``extra`` (same fields) appended."""
    n = state.n
    return jax.tree_util.tree_map(
        lambda a, b: jnp.concatenate([a, b]) if a.ndim and a.shape[0] == n else a,
        state, extra)


def _dummy_particles(scene, fstate, discs, dtype):
    """SPH wall particles on the discs (body frame at t = 0) and their map to the discs."""
    dx = scene.numerics.dx
    owner, offset = dummy_layout(discs["radii"], dx, cutoff(fluid_part(scene)))
    d = len(owner)
    group = scene.groups[0]  # dummies take the material of the first fluid group
    m = scene.material_index(group.material)
    mat = scene.materials[m]
    kind = np.asarray(fstate.kind)
    template = _select(fstate, np.arange(fstate.n) == int(np.flatnonzero(
        (kind == Kind.FLUID) & (np.asarray(fstate.material) == m))[0]))
    extra = jax.tree_util.tree_map(
        lambda x: jnp.repeat(x, d, axis=0) if x.ndim and x.shape[0] == 1 else x, template)
    pos = discs["positions"][owner] + offset
    extra = extra.replace(
        r=jnp.asarray(pos, dtype), v=jnp.zeros((d, 2), dtype),
        rho=jnp.full(d, mat.density, dtype), mass=jnp.full(d, mat.density * dx * dx, dtype),
        kind=jnp.full(d, int(Kind.WALL), jnp.int32), material=jnp.full(d, m, jnp.int32),
        dv=jnp.zeros((d, 2), dtype), drho=jnp.zeros(d, dtype))
    index = np.arange(fstate.n, fstate.n + d)
    return extra, BodyDummies(index=jnp.asarray(index, jnp.int32),
                              owner=jnp.asarray(owner, jnp.int32),
                              offset=jnp.asarray(offset, dtype))


def fluid_time_step_limits(scene: Scene, discs: dict, coupling: str, stiffness: float,
                           min_mass: float) -> dict:
    """SPH limits with the bodies' speeds in the acoustic CFL, plus the stability of the
    momentum-exchange penalty spring (dt < 0.5 sqrt(m / k_n))."""
    fs = fluid_part(scene)
    body_speed = max((math.hypot(*g.velocity) + abs(g.spin) * float(
        discs["radii"][discs["group"] == k].max()) for k, g in enumerate(scene.discs)),
        default=0.0)
    speeds = [math.hypot(*g.velocity) for g in fs.groups] + [body_speed]
    limits = time_step_limits(
        h=smoothing_length(fs), sound_speed=max(initial_sound_speeds(fs)),
        max_speed=max(speeds), nu=max(m.viscosity for m in fs.materials),
        g=math.hypot(*scene.body_force), cfl=scene.numerics.cfl,
        has_viscosity="viscosity" in fs.effects, has_body_force="body_force" in fs.effects)
    if coupling == "momentum_exchange_coupling":
        limits["coupling spring"] = 0.5 * math.sqrt(min_mass / stiffness)
    return limits


def default_coupling_stiffness(scene: Scene) -> float:
    """k_n = rho c^2 of the stiffest fluid (its bulk modulus; per metre of depth a spring
    in N/m/m is a pressure): a particle at rest then overlaps the disc by p / (rho c^2) of a
    spacing, about 1 % at the pressures of WCSPH."""
    fs = fluid_part(scene)
    return max(m.density * c * c for m, c in zip(
        [fs.materials[fs.material_index(g.material)] for g in fs.groups],
        initial_sound_speeds(fs)))


def prepare_coupled(scene: Scene) -> Simulation:
    """Build a coupled scene (already validated)."""
    num = scene.numerics
    dtype = real_dtype(num.precision)
    coupling = coupling_effect(scene)
    dummies = coupling == "dummy_particle_coupling"
    fs, ss = fluid_part(scene), solid_part(scene)
    # solid half
    discs = scene_discs(ss)
    bonds = scene_bonds(ss, discs)
    dstate = initial_disc_state(ss, discs, bonds, dtype)
    n_d = dstate.n
    dstate = dstate.replace(fluid_force=jnp.zeros((n_d, 2), dtype),
                            fluid_torque=jnp.zeros(n_d, dtype),
                            fluid_impulse=jnp.zeros((n_d, 2), dtype))
    sparams = solid_params(ss, discs, dtype)
    # fluid half, without the particles the discs displace
    speeds = np.array([scene.discs[k].velocity for k in discs["group"]], float)
    fstate = initial_state(fs, dtype, (discs["positions"], discs["radii"], speeds))
    keep = ~displaced_fluid(np.asarray(fstate.r, float), discs["positions"], discs["radii"],
                            num.dx, fluid_clearance(scene))
    fstate = _select(fstate, keep)
    body = None
    if dummies:
        extra, body = _dummy_particles(scene, fstate, discs, dtype)
        fstate = _append(fstate, extra)
        fstate = fstate.replace(wall_acceleration=jnp.zeros_like(fstate.r),
                                wall_force=jnp.zeros_like(fstate.r))
        if {"repulsive_walls", "free_slip_bodies"} & set(scene.effects):
            # the dummies' rows are filled by place_dummies, in init and every step
            fstate = fstate.replace(dummy_normal=jnp.zeros_like(fstate.r))
        if "repulsive_walls" in scene.effects:
            # the barrier's reaction on a free disc too small to have a surface (its one
            # dummy at its centre) kicked light fragments apart (docs/validation.md)
            surface = np.linalg.norm(np.asarray(body.offset), axis=1) > 0
            held = np.asarray(dstate.kind)[np.asarray(body.owner)] != DiscKind.FREE
            fstate = fstate.replace(repels=jnp.ones(fstate.n, bool).at[body.index].set(
                jnp.asarray(surface | held)))
    fparams = scene_params(fs, dtype)
    stiffness = (scene.coupling_stiffness if scene.coupling_stiffness is not None
                 else default_coupling_stiffness(scene))
    params = CoupledParams(fluid=fparams, solid=sparams,
                           coupling_stiffness=jnp.asarray(stiffness, dtype))
    # time steps: the fluid's, with the solid sub-cycling inside it
    limits = fluid_time_step_limits(scene, discs, coupling, stiffness,
                                    float(np.min(np.asarray(fstate.mass))))
    disc_limits = critical_time_step(ss, discs, bonds)
    dt_max = num.dt if num.dt is not None else min(limits.values())
    plan = schedule(output_times(scene), dt_max, num.max_chunk_steps)
    dt = plan.dt
    substeps = max(1, math.ceil(dt / min(disc_limits.values()) * (1 - 1e-12))) \
        if disc_limits else 1
    limits |= {f"{k} (x {substeps} sub-steps)": v for k, v in disc_limits.items()}
    model_f = step_model(fs, dt, wall_reactions=dummies, kind=fstate.kind)
    domain = model_f.domain
    dstate, dfns, dnbrs = contact_neighbours(ss, discs, dstate, domain)
    model = CoupledModel(fluid=model_f, discs=disc_model(ss, dt / substeps, domain, dfns),
                         coupling=coupling, substeps=substeps, particle_radius=0.5 * num.dx)
    init, step = build_coupled_step(model)
    init = jax.jit(init)  # op by op it compiles hundreds of small kernels
    state = CoupledState(fluid=fstate, discs=dstate, dummies=body)
    nbrs = (model_f.neighbours.allocate(fstate.r), dnbrs)
    state = init(state, nbrs, params)

    groups = [g.name for g in scene.discs]
    group_of = jnp.asarray(discs["group"], jnp.int32)

    def frame_fields(s, n, prm):
        f = s.fluid
        out = {"r": f.r, "v": f.v, "rho": f.rho,
               "p": pressure_field(model_f, f, n[0], prm.fluid)}
        if f.e is not None:
            out["e"] = f.e
        d_out = disc_frame_fields(model.discs, s.discs, n[1], prm.solid)
        out |= {f"disc_{k}": v for k, v in d_out.items()}
        load = jax.ops.segment_sum(s.discs.fluid_force, group_of, num_segments=len(groups))
        impulse = jax.ops.segment_sum(s.discs.fluid_impulse, group_of,
                                      num_segments=len(groups))
        out |= {"disc_fluid_force": s.discs.fluid_force, "body_fluid_force": load,
                "body_fluid_impulse": impulse}
        if dummies:
            # the share of each fluid force (pressure, viscosity, ...) in the body load
            owner_group = group_of[s.dummies.owner]
            for name, f_w in wall_reactions_by_effect(model_f, f, n[0], prm.fluid).items():
                out[f"body_force_{name}"] = jax.ops.segment_sum(
                    f_w[s.dummies.index], owner_group, num_segments=len(groups))
        if f.unplaced is not None:
            out["active"] = (~parked(model_f.open_boundary, f.r)).astype(jnp.int8)
        return out

    rest = fparams.rest_density
    gas = None
    if has_gas(fs):
        gas = (jnp.asarray([m.eos in GASES for m in fs.materials]), fparams.gas_gamma,
               dt, model_f.h, cutoff(fs) / model_f.kernel.support)
    max_speed = 0.2 * jnp.asarray(discs["radii"].min(), dtype) / (dt / substeps)

    def health(s):
        f_ok, f_var, f_out = fluid_health(s.fluid, rest, domain, gas)
        d_ok, d_var, d_out = disc_health(s.discs, domain, max_speed)
        # both as fractions of their limits
        return (jnp.concatenate([f_ok, d_ok]),
                jnp.concatenate([f_var / num.max_density_variation, d_var]),
                jnp.concatenate([f_out, d_out]))

    sim = Simulation(scene=scene, model=model, state=state, params=params, nbrs=nbrs,
                     init=init, step=step, dt=dt, chunk_steps=plan.chunk_steps,
                     n_chunks=plan.n_chunks, frame_chunks=plan.frames,
                     chunk_counts=plan.counts, limits=limits, family="coupled",
                     frame_fields=frame_fields, health=health, max_variation=1.0,
                     substeps=substeps, body_groups=tuple(groups), reallocate=_reallocate)
    return sim


def _reallocate(sim, start_state, end_state, nbrs, overflowed):
    """Reallocate whichever of the fluid and contact lists overflowed during the chunk
    (``overflowed``: the lists at its end); the others stay as they were at its start."""

    fl, dn = nbrs
    if overflowed[0].did_buffer_overflow:
        fl = reallocate_list(sim.model.fluid.neighbours, start_state.fluid.r,
                             end_state.fluid.r, overflowed[0])
    if dn is not None and overflowed[1].did_buffer_overflow:
        new = reallocate_list(sim.model.discs.neighbours, start_state.discs.r,
                              end_state.discs.r, overflowed[1])
        start_state = start_state.replace(discs=start_state.discs.replace(
            contacts=carry_contact_history(start_state.discs.contacts, dn.idx, new.idx,
                                           start_state.discs.n)))
        dn = new
    return start_state, (fl, dn)
