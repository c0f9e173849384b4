"""Prepare a disc (BPM) scene: discs, bonds, parameters, contact neighbour list, step."""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.disc_step import (
    DiscModel,
    WallModel,
    build_disc_step,
    carry_contact_history,
    energy_budget,
    evaluate_forces,
)
from quanta_jax.core.discs import (
    BondState,
    ContactState,
    DiscKind,
    DiscState,
    EnergyLedger,
    FlatJointState,
    WallState,
)
from quanta_jax.core.neighbours import neighbour_list
from quanta_jax.core.params import SolidParams
from quanta_jax.core.precision import real_dtype
from quanta_jax.core.space import Domain
from quanta_jax.driver.guards import disc_health
from quanta_jax.driver.simulation import Simulation, output_times, scene_domain, schedule
from quanta_jax.physics.bpm.flat_joint import installed_elements
from quanta_jax.scenes.discs import (
    critical_time_step,
    disc_masses,
    point_loads,
    scene_bonds,
    scene_discs,
)
from quanta_jax.scenes.model import Scene

_KINDS = {"free": DiscKind.FREE, "fixed": DiscKind.FIXED, "prescribed": DiscKind.PRESCRIBED}


def solid_params(scene: Scene, discs: dict, dtype) -> SolidParams:
    """The solid parameter pytree of a scene (per-solid arrays, loads per disc)."""
    arr = lambda xs: jnp.asarray(np.array(xs, dtype=np.float64), dtype)  # noqa: E731
    per = lambda name: arr([getattr(m, name) for m in scene.solids])  # noqa: E731
    force, moment = point_loads(scene, discs)
    return SolidParams(
        **{name: per(name) for name in (
            "contact_modulus", "contact_stiffness_ratio", "friction", "normal_damping",
            "shear_damping", "bond_modulus", "bond_stiffness_ratio", "bond_radius_multiplier",
            "tensile_strength", "tensile_strength_std", "shear_strength", "shear_strength_std",
            "moment_contribution", "contact_bond_normal_strength",
            "contact_bond_shear_strength", "flat_joint_modulus", "flat_joint_stiffness_ratio",
            "flat_joint_radius_multiplier", "flat_joint_tensile_strength",
            "flat_joint_tensile_strength_std", "flat_joint_cohesion", "flat_joint_cohesion_std",
            "flat_joint_friction", "flat_joint_gap", "flat_joint_bonded_fraction",
            "flat_joint_gapped_fraction")},
        bond_friction_angle=arr([math.radians(m.bond_friction_angle) for m in scene.solids]),
        flat_joint_friction_angle=arr([math.radians(m.flat_joint_friction_angle)
                                       for m in scene.solids]),
        local_damping=arr(scene.local_damping), viscous_damping=arr(scene.viscous_damping),
        body_force=arr(scene.body_force), body_force_ramp=arr(scene.body_force_ramp),
        load_force=arr(force), load_moment=arr(moment), point_load_ramp=arr(scene.load_ramp))


def initial_disc_state(scene: Scene, discs: dict, bonds: np.ndarray, dtype) -> DiscState:
    n = len(discs["radii"])
    groups = [scene.discs[g] for g in discs["group"]]
    mass, inertia = disc_masses(scene, discs)
    mat = np.array([scene.solid_index(g.material) for g in groups], np.int32)
    pos = discs["positions"]
    rng = np.random.default_rng(scene.seed)
    i, j = bonds[:, 0], bonds[:, 1]
    nb = len(bonds)
    bond_state = BondState(
        i=jnp.asarray(i, jnp.int32), j=jnp.asarray(j, jnp.int32),
        d0=jnp.asarray(pos[j] - pos[i], dtype) if nb else jnp.zeros((0, 2), dtype),
        material=jnp.asarray(mat[i], jnp.int32),
        z_tension=jnp.asarray(rng.standard_normal(nb), dtype),
        z_shear=jnp.asarray(rng.standard_normal(nb), dtype),
        intact=jnp.ones(nb, bool), broken_mode=jnp.zeros(nb, jnp.int32),
        broken_step=jnp.full(nb, -1, jnp.int32),
        damage=(jnp.zeros(nb, dtype) if scene.bonding.breakage == "smooth"
                and "flat_joints" not in scene.effects else None))
    if "flat_joints" in scene.effects:  # drawn after the strengths: those stay as they were
        n_el = flat_joint_elements(scene)
        bond_state = bond_state.replace(flat_joint=FlatJointState(
            draw=jnp.asarray(rng.random((nb, n_el)), dtype),
            mode=jnp.zeros((nb, n_el), jnp.int32), slip=jnp.zeros((nb, n_el), dtype),
            shear=jnp.zeros(nb, dtype),
            damage=(jnp.zeros((nb, n_el), dtype) if scene.bonding.breakage == "smooth"
                    else None)))
    zero = jnp.zeros((), dtype)
    # r0 in the run dtype first, so that bond rest vectors d0 = r0_j - r0_i are exact in it
    r0 = jnp.asarray(pos, dtype)
    if nb:
        bond_state = bond_state.replace(d0=r0[bond_state.j] - r0[bond_state.i])
    return DiscState(
        r0=r0, r0_lo=jnp.asarray(pos - np.asarray(r0, np.float64), dtype),
        u=jnp.zeros((n, 2), dtype), u_lo=jnp.zeros((n, 2), dtype),
        theta=jnp.zeros(n, dtype), theta_lo=jnp.zeros(n, dtype),
        v=jnp.asarray(np.array([g.velocity for g in groups], float).reshape(n, 2), dtype),
        omega=jnp.asarray(np.array([g.spin for g in groups], float), dtype),
        radius=jnp.asarray(discs["radii"], dtype), mass=jnp.asarray(mass, dtype),
        inertia=jnp.asarray(inertia, dtype),
        kind=jnp.asarray(np.array([int(_KINDS[g.kind]) for g in groups], np.int32)),
        material=jnp.asarray(mat), force=jnp.zeros((n, 2), dtype), torque=jnp.zeros(n, dtype),
        damping_force=jnp.zeros((n, 2), dtype), damping_torque=jnp.zeros(n, dtype),
        bonds=bond_state, contacts=ContactState(shear=jnp.zeros(0, dtype),
                                                key=jnp.zeros(0, jnp.int32)),
        energy=EnergyLedger(zero, zero, zero, zero, zero),
        t=zero, step=jnp.asarray(0, jnp.int32), walls=initial_walls(scene, n, dtype))


def flat_joint_elements(scene: Scene) -> int:
    """N elements per flat-joint interface (validated equal for every solid)."""
    return int(scene.solids[0].flat_joint_elements)


def initial_walls(scene: Scene, n: int, dtype):
    """The :class:`WallState` of a scene with 'wall_contacts' (None without)."""
    if "wall_contacts" not in scene.effects:
        return None
    w = len(scene.walls)
    zeros = jnp.zeros((w, 2), dtype)
    return WallState(offset=zeros, offset_lo=zeros, force=zeros,
                     velocity=jnp.asarray(np.array([x.velocity for x in scene.walls], float),
                                          dtype),
                     shear=jnp.zeros((n, w), dtype))


def wall_model(scene: Scene):
    """Static wall geometry (unit normals) for the step, None without 'wall_contacts'."""
    if "wall_contacts" not in scene.effects:
        return None
    normals = [np.asarray(x.normal, float) / np.hypot(*x.normal) for x in scene.walls]
    return WallModel(point=tuple(tuple(map(float, x.point)) for x in scene.walls),
                     normal=tuple(tuple(map(float, nv)) for nv in normals),
                     material=tuple(scene.solid_index(x.material) for x in scene.walls))


def disc_frame_fields(model: DiscModel, state, nbrs, params) -> dict:
    """Arrays of one output frame: kinematics, forces, per-disc stress, bond state,
    contact forces (per neighbour slot, with the pair), energy budget terms."""
    ev = evaluate_forces(model, state, nbrs, params, state.v, state.omega, with_stress=True)
    area = math.pi * state.radius**2 * model.thickness
    sig = ev.pair_stress / area[:, None, None]
    sym = 0.5 * (sig[:, 0, 1] + sig[:, 1, 0])
    out = {"r": state.r, "u": state.u, "theta": state.theta, "v": state.v,
           "omega": state.omega, "force": state.force, "torque": state.torque,
           "stress": jnp.stack([sig[:, 0, 0], sig[:, 1, 1], sym], -1)}
    if model.bond_effect is not None:
        b = state.bonds
        out |= {"bond_intact": b.intact, "bond_mode": b.broken_mode,
                "bond_force_n": ev.bond_loads[0], "bond_force_s": ev.bond_loads[1],
                "bond_moment": ev.bond_loads[2],
                "broken_tension": b.crack_counts()[0], "broken_shear": b.crack_counts()[1]}
        if b.flat_joint is not None:  # per interface, the fraction of its elements bonded
            installed = installed_elements(b.flat_joint.draw, params.flat_joint_bonded_fraction[
                b.material], params.flat_joint_gapped_fraction[b.material],
                params.flat_joint_gap[b.material])[0]
            out["bond_bonded_fraction"] = jnp.mean(installed & (b.flat_joint.mode == 0), 1)
            if b.flat_joint.damage is not None:  # the mean damage of its installed bonds
                out["bond_damage"] = (jnp.sum(b.flat_joint.damage, 1)
                                      / jnp.maximum(jnp.sum(installed, 1), 1))
        if b.damage is not None:
            out["bond_damage"] = b.damage
    if state.walls is not None:
        out |= {"wall_force": state.walls.force,
                "wall_offset": state.walls.offset + state.walls.offset_lo}
    if nbrs is not None:
        out |= {"contact_i": nbrs.idx[0], "contact_j": nbrs.idx[1],
                "contact_force": ev.contact_force}
    out |= {f"energy_{k}": v for k, v in energy_budget(model, state, nbrs, params).items()}
    return out


def contact_neighbours(scene: Scene, discs: dict, state: DiscState, domain: Domain):
    """``(state, neighbour fns, neighbour list)`` for a scene with contacts (the state gets
    one shear-history slot per neighbour slot), or ``(state, None, None)`` without."""
    if "linear_contact" not in scene.effects:
        return state, None, None
    num = scene.numerics
    r_max, r_mean = float(discs["radii"].max()), float(discs["radii"].mean())
    nfns = neighbour_list(domain, 2.0 * r_max, num.contact_skin * r_mean,
                          num.capacity_multiplier, num.neighbour_search)
    nbrs = nfns.allocate(state.r)
    key = nbrs.idx[0] * state.n + nbrs.idx[1]
    state = state.replace(contacts=ContactState(
        shear=jnp.zeros(key.shape[0], state.u.dtype), key=key))
    return state, nfns, nbrs


def disc_model(scene: Scene, dt: float, domain: Domain, nfns) -> DiscModel:
    return DiscModel(domain=domain, dt=dt, effects=tuple(scene.effects),
                     thickness=float(scene.thickness), radius_rule=scene.bond_radius_rule,
                     neighbours=nfns, walls=wall_model(scene),
                     breakage=scene.bonding.breakage,
                     flat_joint_elements=flat_joint_elements(scene),
                     breakage_window=float(scene.bonding.breakage_window),
                     breakage_time=float(scene.bonding.breakage_time))


def _disc_schedule(scene: Scene, discs: dict, bonds):
    """``(limits, Schedule)``: the stability limits and the output schedule of a disc
    scene."""
    num = scene.numerics
    limits = critical_time_step(scene, discs, bonds)
    dt_max = num.dt if num.dt is not None else min(limits.values())
    return limits, schedule(output_times(scene), dt_max, num.max_chunk_steps)


def disc_time_step(scene: Scene) -> float:
    """The time step :func:`prepare_discs` takes for ``scene`` [s], without building the
    simulation (no neighbour search, no compilation)."""
    discs = scene_discs(scene)
    return _disc_schedule(scene, discs, scene_bonds(scene, discs))[1].dt


def prepare_discs(scene: Scene) -> Simulation:
    """Build a disc scene (already validated)."""
    num = scene.numerics
    dtype = real_dtype(num.precision)
    discs = scene_discs(scene)
    bonds = scene_bonds(scene, discs)
    state = initial_disc_state(scene, discs, bonds, dtype)
    params = solid_params(scene, discs, dtype)
    domain = scene_domain(scene)
    limits, plan = _disc_schedule(scene, discs, bonds)
    dt = plan.dt
    state, nfns, nbrs = contact_neighbours(scene, discs, state, domain)
    model = disc_model(scene, dt, domain, nfns)
    init, step = build_disc_step(model)
    init = jax.jit(init)  # op by op it compiles hundreds of small kernels
    state = init(state, nbrs, params)
    # a disc crossing a fifth of its radius in one step has outrun any contact
    max_speed = 0.2 * jnp.asarray(discs["radii"].min(), dtype) / dt
    return Simulation(
        scene=scene, model=model, state=state, params=params, nbrs=nbrs, init=init,
        step=step, dt=dt, chunk_steps=plan.chunk_steps, n_chunks=plan.n_chunks,
        frame_chunks=plan.frames, chunk_counts=plan.counts, limits=limits, family="discs",
        frame_fields=lambda s, n, p: disc_frame_fields(model, s, n, p),
        health=lambda s: disc_health(s, domain, max_speed), max_variation=1.0,
        budget=lambda s, n, p: energy_budget(model, s, n, p),
        adapt=lambda s, old, new: s.replace(contacts=carry_contact_history(
            s.contacts, old.idx, new.idx, s.n)))
