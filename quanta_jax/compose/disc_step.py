"""The solid step: the scene's BPM effects -> one force evaluation -> velocity Verlet.

Only this module knows which solid effects a scene has.  Each runs under
``jax.named_scope(name)``.  Bond and contact laws are pure functions in
``quanta_jax.physics.bpm``; this module gathers their inputs, adds their per-pair terms and
scatters forces and torques once.

Velocity Verlet (kick-drift-kick) for discs with rotation:

    v^{n+1/2} = v^n + dt/2 F^n / m,      omega^{n+1/2} = omega^n + dt/2 T^n / I
    u^{n+1}   = u^n + dt v^{n+1/2},      theta^{n+1} = theta^n + dt omega^{n+1/2}
    F^{n+1}, T^{n+1} from (u, theta)^{n+1}, and (v, omega)^{n+1/2} for incremental shear,
              dashpots and damping
    v^{n+1}   = v^{n+1/2} + dt/2 F^{n+1} / m

Fixed discs never move; prescribed discs keep their velocity and spin; both record the
force the others exert on them (a platen's load).  Flat walls (effect 'wall_contacts')
advance by dt v_w in the drift and record the force the discs exert on them.
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.ops import segment_sum

from quanta_jax.compose.disc_effects import BOND_EFFECTS
from quanta_jax.core.compensated import compensated_add
from quanta_jax.core.discs import DiscKind
from quanta_jax.core.neighbours import NeighbourFns
from quanta_jax.core.space import Domain
from quanta_jax.physics.body_force import ramped_body_force
from quanta_jax.physics.bpm import breakage as brk
from quanta_jax.physics.bpm.damping import local_damping, viscous_damping
from quanta_jax.physics.bpm.flat_joint import (
    flat_joint_forces,
    flat_joint_stiffness,
    installed_elements,
    interface_elements,
)
from quanta_jax.physics.bpm.linear_contact import contact_stiffness, linear_contact_forces
from quanta_jax.physics.bpm.loads import load_ramp
from quanta_jax.physics.bpm.parallel_bond import (
    bond_deformation,
    bond_radii,
    parallel_bond_forces,
    parallel_bond_stiffness,
    parallel_bond_stresses,
)
from quanta_jax.physics.bpm.wall_contact import wall_contact_forces, wall_stiffness


@dataclasses.dataclass(frozen=True)
class WallModel:
    """Static geometry of the flat walls: ``point`` and unit inward ``normal`` per wall at
    t = 0 (tuples of pairs) and the solid ``material`` index of each."""

    point: tuple
    normal: tuple
    material: tuple


@dataclasses.dataclass(frozen=True)
class DiscModel:
    """Static description of the solid step."""

    domain: Domain
    dt: float
    effects: tuple
    thickness: float
    radius_rule: str  # 'quanta' or 'pfc', see physics.bpm.parallel_bond.bond_radii
    neighbours: Optional[NeighbourFns]  # None when the scene has no contacts
    walls: Optional[WallModel] = None  # with the effect 'wall_contacts'
    breakage: str = "hard"  # or 'smooth' (parallel bonds), see physics.bpm.breakage
    breakage_window: float = 0.0  # relative damage window w of smooth breakage
    breakage_time: float = 0.0  # shortest time [s] a smooth-breaking bond takes to break
    flat_joint_elements: int = 2  # N per interface, with the effect 'flat_joints'

    def has(self, name: str) -> bool:
        return name in self.effects

    @property
    def bond_effect(self):
        return next((e for e in BOND_EFFECTS if e in self.effects), None)


@dataclasses.dataclass
class Evaluation:
    """One force evaluation (trace-time container)."""

    force: jnp.ndarray  # (N, 2) total incl. damping
    torque: jnp.ndarray
    damping_force: jnp.ndarray  # the damping part of force / torque
    damping_torque: jnp.ndarray
    bonds: object
    contacts: object
    losses: dict  # per-step losses (friction, dashpot, breakage) and damping force
    strain: dict  # strain energy now, by source
    pair_stress: Optional[jnp.ndarray]  # (N, 2, 2) sum of (x_c - x_i) (x) f_c (with_stress)
    bond_loads: Optional[tuple]  # (F_n, F_s, M) per bond
    contact_force: Optional[jnp.ndarray]  # (P, 2) force on i per neighbour slot
    walls: object = None  # WallState with the new shear history and reactions


def _scatter(n, i, j, to_i, to_j):
    return segment_sum(jnp.concatenate([to_i, to_j]), jnp.concatenate([i, j]), num_segments=n)


def _dyad(a, b):
    return a[..., :, None] * b[..., None, :]


def _damage_increment(model: DiscModel) -> float:
    """dt / t_D, the cap on a smooth bond's damage increment per step (1: none)."""
    return min(1.0, model.dt / model.breakage_time) if model.breakage_time > 0 else 1.0


def _bond_terms(model: DiscModel, state, params, with_stress):
    b = state.bonds
    P = params
    m = b.material
    # one gather per side (many small gathers cost more than one wide one)
    packed = jnp.concatenate([state.u, state.u_lo, state.theta[:, None],
                              state.theta_lo[:, None], state.radius[:, None]], 1)
    pi, pj = packed[b.i], packed[b.j]
    du = (pj[:, 0:2] - pi[:, 0:2]) + (pj[:, 2:4] - pi[:, 2:4])  # compensated difference
    ri, rj = pi[:, 6], pj[:, 6]
    deform = bond_deformation(b.d0, du, ri, rj, pi[:, 4] + pi[:, 5], pj[:, 4] + pj[:, 5])
    if model.bond_effect == "flat_joints":
        return _flat_joint_terms(model, state, params, deform, ri, rj, with_stress)
    if model.bond_effect == "parallel_bonds":
        r_stiff, r_strength = bond_radii(ri, rj, P.bond_radius_multiplier[m], model.radius_rule)
        stiff = parallel_bond_stiffness(P.bond_modulus[m], P.bond_stiffness_ratio[m], ri, rj,
                                        r_stiff, model.thickness)
        force_i, ti, tj, loads, energy = parallel_bond_forces(stiff, deform, ri, rj)
        sigma, tau = parallel_bond_stresses(loads, r_strength, P.moment_contribution[m],
                                            model.thickness)
        t_str = brk.bond_strengths(P.tensile_strength[m], P.tensile_strength_std[m], b.z_tension)
        cohesion = brk.bond_strengths(P.shear_strength[m], P.shear_strength_std[m], b.z_shear)
        s_str = brk.frictional_shear_strength(
            cohesion, loads[0] / (2.0 * r_strength * model.thickness), P.bond_friction_angle[m])
    else:  # contact bond: the contact springs, carrying tension, no moment
        kn, ks = contact_stiffness(P.contact_modulus[m], P.contact_stiffness_ratio[m], ri, rj,
                                   model.thickness)
        force_i, ti, tj, loads, energy = parallel_bond_forces((kn, ks, 0.0 * kn), deform, ri, rj)
        sigma, tau = loads[0], jnp.abs(loads[1])  # forces [N], strengths in N
        t_str = P.contact_bond_normal_strength[m] + 0.0 * b.z_tension
        s_str = P.contact_bond_shear_strength[m] + 0.0 * b.z_shear
    if model.breakage == "smooth":
        with jax.named_scope("smooth_breakage"):
            damage, mode = brk.smooth_damage(
                sigma, tau, t_str, s_str, b.damage, model.breakage_window,
                _damage_increment(model))
            intact, keep = damage < 1.0, 1.0 - damage
            released = energy * (damage - b.damage)  # U_0 dD
    else:
        intact, mode = brk.breakage(sigma, tau, t_str, s_str, b.intact)
        damage, keep = None, intact.astype(force_i.dtype)
        released = energy * (b.intact & ~intact)
    breaking = b.intact & ~intact
    new_bonds = b.replace(intact=intact, damage=damage,
                          broken_mode=jnp.where(breaking, mode, b.broken_mode),
                          broken_step=jnp.where(breaking, state.step, b.broken_step))
    force_i = force_i * keep[:, None]
    ti, tj = ti * keep, tj * keep
    to_i, to_j = [force_i, ti[:, None]], [-force_i, tj[:, None]]
    if with_stress:
        n = deform[3]
        to_i.append(_dyad(ri[:, None] * n, force_i).reshape(-1, 4))
        to_j.append(_dyad(rj[:, None] * n, force_i).reshape(-1, 4))  # (-R_j n) (x) (-f_i)
    loads = tuple(x * keep for x in loads)
    terms = (jnp.concatenate(to_i, 1), jnp.concatenate(to_j, 1))
    return (terms, new_bonds, jnp.sum(energy * keep), jnp.sum(released), loads)


def _flat_joint_terms(model: DiscModel, state, params, deform, ri, rj, with_stress):
    """Flat-joint interfaces (``physics.bpm.flat_joint``): the same outputs as
    :func:`_bond_terms`, plus the friction loss of sliding elements."""
    b, P, m = state.bonds, params, state.bonds.material
    fj = b.flat_joint
    elements = interface_elements(ri, rj, P.flat_joint_radius_multiplier[m],
                                  model.flat_joint_elements, model.thickness)
    installed, gap0 = installed_elements(fj.draw, P.flat_joint_bonded_fraction[m],
                                         P.flat_joint_gapped_fraction[m], P.flat_joint_gap[m])
    strengths = (
        brk.bond_strengths(P.flat_joint_tensile_strength[m],
                           P.flat_joint_tensile_strength_std[m], b.z_tension),
        brk.bond_strengths(P.flat_joint_cohesion[m], P.flat_joint_cohesion_std[m], b.z_shear),
        P.flat_joint_friction_angle[m])
    stiff = flat_joint_stiffness(P.flat_joint_modulus[m], P.flat_joint_stiffness_ratio[m],
                                 ri, rj)
    smooth = model.breakage == "smooth"
    with jax.named_scope("smooth_breakage" if smooth else "hard_breakage"):
        force_i, ti, tj, loads, (bonded, mode, slip, damage), (energy, released, friction) = (
            flat_joint_forces(stiff, deform, elements, gap0,
                              installed & (fj.mode == brk.INTACT), fj.slip, fj.shear,
                              P.flat_joint_friction[m], strengths, ri, rj,
                              damage=fj.damage if smooth else None,
                              window=model.breakage_window,
                              max_increment=_damage_increment(model)))
    intact = jnp.any(bonded, 1)
    breaking = b.intact & ~intact
    # an interface losing its last bonded element: the mode of its elements breaking now
    last = jnp.max(jnp.where(bonded, brk.INTACT, mode), 1)
    new_bonds = b.replace(
        intact=intact, broken_mode=jnp.where(breaking, last, b.broken_mode),
        broken_step=jnp.where(breaking, state.step, b.broken_step),
        flat_joint=fj.replace(mode=jnp.where(fj.mode == brk.INTACT, mode, fj.mode), slip=slip,
                              shear=deform[1], damage=damage))
    to_i, to_j = [force_i, ti[:, None]], [-force_i, tj[:, None]]
    if with_stress:
        n = deform[3]
        to_i.append(_dyad(ri[:, None] * n, force_i).reshape(-1, 4))
        to_j.append(_dyad(rj[:, None] * n, force_i).reshape(-1, 4))  # (-R_j n) (x) (-f_i)
    terms = (jnp.concatenate(to_i, 1), jnp.concatenate(to_j, 1))
    return terms, new_bonds, jnp.sum(energy), jnp.sum(released), loads, jnp.sum(friction)


def bonded_slots(bonds, slot_key, n, intact_only: bool = True):
    """Which neighbour slots hold a pair joined by a bond (an intact one if
    ``intact_only``; bonds sorted by key)."""
    bkey = bonds.i * n + bonds.j
    pos = jnp.clip(jnp.searchsorted(bkey, slot_key), 0, bkey.shape[0] - 1)
    found = bkey[pos] == slot_key
    return found & bonds.intact[pos] if intact_only else found


def _contact_terms(model: DiscModel, state, nbrs, params, v, omega, v_now, omega_now,
                   with_stress):
    P, n = params, state.n
    i, j = nbrs.idx[0], nbrs.idx[1]
    valid = i < n
    ii, jj = jnp.minimum(i, n - 1), jnp.minimum(j, n - 1)
    dtype = state.u.dtype
    dashpots = model.has("contact_dashpots")
    # one gather per side of everything a contact needs (many small gathers cost more)
    cols = [state.r0, state.u, state.u_lo, v, omega[:, None], v_now, omega_now[:, None],
            state.radius[:, None], state.material[:, None].astype(dtype)]
    if dashpots:
        # a fixed or prescribed partner acts as infinitely heavy
        free = state.kind == DiscKind.FREE
        cols += [jnp.where(free, 1.0 / state.mass, 0.0)[:, None],
                 jnp.where(free, 1.0 / state.inertia, 0.0)[:, None]]
    cols.append(state.r0_lo)  # last: columns -2:
    packed = jnp.concatenate(cols, 1)
    a, b = packed[ii], packed[jj]
    du = (b[:, 2:4] - a[:, 2:4]) + (b[:, 4:6] - a[:, 4:6])  # compensated difference
    # reference separation, with the rounding residues of r0 (core.discs); the periodic
    # image goes into it, so that du keeps all its digits
    d0 = (b[:, 0:2] - a[:, 0:2]) + (b[:, -2:] - a[:, -2:])
    d0 = d0 + model.domain.image_shift(d0 + du)
    d0 = jnp.where(valid[:, None], d0, jnp.ones_like(d0))  # padding: far apart, no NaN
    du = jnp.where(valid[:, None], du, 0.0)
    ri, rj = a[:, 12], b[:, 12]
    mi = a[:, 13].astype(jnp.int32)
    stiff = contact_stiffness(P.contact_modulus[mi], P.contact_stiffness_ratio[mi], ri, rj,
                              model.thickness)
    dashpot = None
    if dashpots:
        with jax.named_scope("contact_dashpots"):
            sum_n = a[:, 14] + b[:, 14]
            sum_t = sum_n + ri**2 * a[:, 15] + rj**2 * b[:, 15]
            # two immovable discs: no dashpot (and no division by zero)
            m_n = jnp.where(sum_n > 0, 1.0 / jnp.where(sum_n > 0, sum_n, 1.0), 0.0)
            m_t = jnp.where(sum_t > 0, 1.0 / jnp.where(sum_t > 0, sum_t, 1.0), 0.0)
            dashpot = (2.0 * P.normal_damping[mi] * jnp.sqrt(m_n * stiff[0]),
                       2.0 * P.shear_damping[mi] * jnp.sqrt(m_t * stiff[1]))
    v_rel = b[:, 6:8] - a[:, 6:8]
    spin = a[:, 8] * ri + b[:, 8] * rj
    v_rel_now = b[:, 9:11] - a[:, 9:11]
    spin_now = a[:, 11] * ri + b[:, 11] * rj
    force_i, ti, tj, shear, touching, (strain, fric, power) = linear_contact_forces(
        d0, du, v_rel, spin, ri, rj, state.contacts.shear, stiff, P.friction[mi],
        jnp.asarray(model.dt, dtype), dashpot, v_rel_now, spin_now)
    active = valid & touching
    if model.has("contact_bonds"):
        # a contact-bonded pair is held by its bond's springs instead
        active = active & ~bonded_slots(state.bonds, state.contacts.key, n)
    if model.has("flat_joints"):
        # a flat-jointed pair touches through its interface, broken or not
        active = active & ~bonded_slots(state.bonds, state.contacts.key, n, intact_only=False)
    act = active.astype(dtype)
    force_i, ti, tj = force_i * act[:, None], ti * act, tj * act
    to_i = [force_i, ti[:, None]]
    to_j = [-force_i, tj[:, None]]
    if with_stress:
        d = d0 + du
        nrm = d / jnp.sqrt(jnp.sum(d * d, -1))[:, None]
        to_i.append(_dyad(ri[:, None] * nrm, force_i).reshape(-1, 4))
        to_j.append(_dyad(rj[:, None] * nrm, force_i).reshape(-1, 4))
    contacts = state.contacts.replace(shear=shear * act)
    return ((jnp.concatenate(to_i, 1), jnp.concatenate(to_j, 1)), contacts,
            jnp.sum(strain * act), jnp.sum(fric * valid), jnp.sum(power * act) * model.dt,
            force_i)


def _wall_terms(model: DiscModel, state, params, v, omega, with_stress):
    """Disc-wall contacts (free discs only): per-disc (N, width) terms, new WallState,
    strain energy and friction loss."""
    w, walls, dtype = model.walls, state.walls, state.u.dtype
    mat = jnp.asarray(w.material, jnp.int32)
    point = np.asarray(w.point, np.float64)
    p0, nrm = point.astype(dtype), jnp.asarray(w.normal, dtype)
    p0_lo = (point - p0).astype(dtype)  # the points' rounding residue, as r0_lo for discs
    # (r0 - p0) + (u - offset): differences of small numbers, accurate in float32
    rel = ((state.r0[:, None, :] - p0[None])
           + (state.r0_lo + state.u + state.u_lo)[:, None, :]
           - (p0_lo + walls.offset + walls.offset_lo)[None])
    stiff = wall_stiffness(params.contact_modulus[mat], params.contact_stiffness_ratio[mat],
                           model.thickness)
    force, torque, shear, touching, (strain, loss, _) = wall_contact_forces(
        rel, v, omega, state.radius, nrm, walls.velocity, walls.shear, stiff,
        params.friction[mat], jnp.asarray(model.dt, dtype))
    free = (state.kind == DiscKind.FREE)[:, None]
    act = (touching & free).astype(dtype)
    force, torque = force * act[..., None], torque * act
    cols = [jnp.sum(force, 1), jnp.sum(torque, 1)[:, None]]
    if with_stress:  # (x_c - x_i) (x) f = (-R n) (x) f
        arm = -state.radius[:, None, None] * nrm[None]
        cols.append(jnp.sum(_dyad(arm, force), 1).reshape(-1, 4))
    new = walls.replace(shear=shear * act, force=-jnp.sum(force, 0))
    return (jnp.concatenate(cols, 1), new, jnp.sum(strain * act),
            jnp.sum(jnp.where(free, loss, 0.0)))


def evaluate_forces(model: DiscModel, state, nbrs, params, v, omega, v_now=None,
                    omega_now=None, with_stress: bool = False) -> Evaluation:
    """Forces and torques on every disc at ``state``'s configuration.

    ``v``, ``omega``: the velocities over the last step (the half-step ones inside a step),
    which give the incremental shear displacement; ``v_now``, ``omega_now`` (default: the
    same): the velocities now, for dashpots and damping.  Inside a step these are predicted
    as v^n + dt a^n, which makes velocity-proportional forces second-order accurate (the
    half-step velocity lags by dt/2: measured, restitution at e = 0.1 off by 1.2 % at 400
    steps per contact with it, 0.0x % with the prediction)."""
    v_now = v if v_now is None else v_now
    omega_now = omega if omega_now is None else omega_now
    width = 7 if with_stress else 3  # fx, fy, torque (, stress sum 2 x 2 for output)
    n, dtype = state.n, state.u.dtype
    sp = params
    zero = jnp.zeros((), dtype)
    total = jnp.zeros((n, width), dtype)
    losses = {"friction": zero, "dashpot": zero, "breakage": zero}
    strain = {"bond": zero, "contact": zero, "wall": zero}
    bonds, contacts, bond_loads, contact_force = state.bonds, state.contacts, None, None
    walls = state.walls
    if model.bond_effect is not None:
        with jax.named_scope(model.bond_effect):
            # flat joints add the friction loss of their sliding elements
            (ti, tj), bonds, u_bond, released, bond_loads, *joint_friction = _bond_terms(
                model, state, sp, with_stress)
            total = total + _scatter(n, state.bonds.i, state.bonds.j, ti, tj)
            strain["bond"], losses["breakage"] = u_bond, released
            losses["friction"] = losses["friction"] + sum(joint_friction)
    if model.has("linear_contact"):
        with jax.named_scope("linear_contact"):
            (ti, tj), contacts, u_c, fric, dash, contact_force = _contact_terms(
                model, state, nbrs, sp, v, omega, v_now, omega_now, with_stress)
            # padding slots carry index n: segment_sum drops them
            total = total + _scatter(n, nbrs.idx[0], nbrs.idx[1], ti, tj)
            strain["contact"], losses["dashpot"] = u_c, dash
            losses["friction"] = losses["friction"] + fric
    if model.has("wall_contacts"):
        with jax.named_scope("wall_contacts"):
            terms, walls, strain["wall"], fric_w = _wall_terms(model, state, sp, v, omega,
                                                               with_stress)
            total = total + terms
            losses["friction"] = losses["friction"] + fric_w
    force, torque = total[:, :2], total[:, 2]
    pair_stress = total[:, 3:].reshape(n, 2, 2) if with_stress else None
    # loads act on free discs only, so a fixed or prescribed disc's force is its reaction
    free = state.kind == DiscKind.FREE
    if model.has("point_loads"):
        with jax.named_scope("point_loads"):
            s = load_ramp(state.t, sp.point_load_ramp)
            force = force + s * sp.load_force * free[:, None]
            torque = torque + s * sp.load_moment * free
    if model.has("body_force"):
        with jax.named_scope("body_force"):
            g = ramped_body_force(sp.body_force, state.t, sp.body_force_ramp)
            force = force + (state.mass * free)[:, None] * g.astype(dtype)
    if state.fluid_force is not None:
        with jax.named_scope("fluid_load"):
            # on every disc: a fixed disc's force is then its reaction to the fluid too
            force = force + state.fluid_force
            torque = torque + state.fluid_torque
    damp_f, damp_t = jnp.zeros_like(force), jnp.zeros_like(torque)
    if model.has("local_damping"):
        with jax.named_scope("local_damping"):
            damp_f = damp_f + local_damping(force, v_now, sp.local_damping)
            damp_t = damp_t + local_damping(torque, omega_now, sp.local_damping)
    if model.has("viscous_damping"):
        with jax.named_scope("viscous_damping"):
            damp_f = damp_f + viscous_damping(state.mass, v_now, sp.viscous_damping)
            damp_t = damp_t + viscous_damping(state.inertia, omega_now, sp.viscous_damping)
    # damping acts on free discs only: a prescribed disc's force is its reaction (platen load)
    damp_f, damp_t = jnp.where(free[:, None], damp_f, 0.0), jnp.where(free, damp_t, 0.0)
    return Evaluation(force=force + damp_f, torque=torque + damp_t, damping_force=damp_f,
                      damping_torque=damp_t, bonds=bonds,
                      contacts=contacts, losses=losses, strain=strain, pair_stress=pair_stress,
                      bond_loads=bond_loads, contact_force=contact_force, walls=walls)


def carry_contact_history(contacts, old_idx, new_idx, n):
    """Shear-spring history follows its pair into a rebuilt neighbour list."""
    new_key = new_idx[0] * n + new_idx[1]
    order = jnp.argsort(contacts.key)
    skey, sshear = contacts.key[order], contacts.shear[order]
    pos = jnp.clip(jnp.searchsorted(skey, new_key), 0, skey.shape[0] - 1)
    found = (skey[pos] == new_key) & (new_idx[0] < n)
    return contacts.replace(shear=jnp.where(found, sshear[pos], 0.0), key=new_key)


def external_power(model: DiscModel, state, params, v, omega, force_old, force_new):
    """Power of point loads, gravity, a coupled fluid and prescribed discs over a step
    (mid-step values)."""
    sp = params
    free = state.kind == DiscKind.FREE
    p = jnp.zeros((), state.u.dtype)
    t_mid = state.t - 0.5 * model.dt
    if model.has("point_loads"):
        s = load_ramp(t_mid, sp.point_load_ramp)
        p = p + s * (jnp.sum(jnp.where(free[:, None], sp.load_force * v, 0.0))
                     + jnp.sum(jnp.where(free, sp.load_moment * omega, 0.0)))
    if model.has("body_force"):
        g = ramped_body_force(sp.body_force, t_mid, sp.body_force_ramp).astype(v.dtype)
        p = p + jnp.sum(jnp.where(free[:, None], state.mass[:, None] * g * v, 0.0))
    if state.fluid_force is not None:  # held constant over the step
        p = p + jnp.sum(jnp.where(free[:, None], state.fluid_force * v, 0.0))
        p = p + jnp.sum(jnp.where(free, state.fluid_torque * omega, 0.0))
    moved = state.kind == DiscKind.PRESCRIBED
    f_mid = 0.5 * (force_old + force_new)
    return p - jnp.sum(jnp.where(moved[:, None], f_mid * v, 0.0))


def build_disc_step(model: DiscModel):
    """``(init, step)``: ``init(state, nbrs, params)`` evaluates the initial forces,
    ``step(state, nbrs, params) -> (state, nbrs)`` advances one time step."""
    dt = model.dt

    def init(state, nbrs, params):
        ev = evaluate_forces(model, state, nbrs, params, state.v, state.omega)
        return state.replace(force=ev.force, torque=ev.torque, damping_force=ev.damping_force,
                             damping_torque=ev.damping_torque, bonds=ev.bonds,
                             contacts=ev.contacts, walls=ev.walls)

    def step(state, nbrs, params):
        dtc = jnp.asarray(dt, state.u.dtype)
        free = state.kind == DiscKind.FREE
        inv_m = jnp.where(free, 1.0 / state.mass, 0.0)
        inv_i = jnp.where(free, 1.0 / state.inertia, 0.0)
        v_half = state.v + 0.5 * dtc * state.force * inv_m[:, None]
        w_half = state.omega + 0.5 * dtc * state.torque * inv_i
        still = (state.kind == DiscKind.FIXED)
        u, u_lo = compensated_add(state.u, state.u_lo,
                                  dtc * jnp.where(still[:, None], 0.0, v_half))
        theta, theta_lo = compensated_add(state.theta, state.theta_lo,
                                          dtc * jnp.where(still, 0.0, w_half))
        step_no = state.step + 1
        contacts = state.contacts
        if nbrs is not None:
            new_nbrs = model.neighbours.update(state.r0 + u, nbrs)
            changed = jnp.any(new_nbrs.idx != nbrs.idx)
            contacts = lax.cond(changed, lambda c: carry_contact_history(
                c, nbrs.idx, new_nbrs.idx, state.n), lambda c: c, contacts)
            nbrs = new_nbrs
        walls = state.walls
        if walls is not None:
            offset, offset_lo = compensated_add(walls.offset, walls.offset_lo,
                                                dtc * walls.velocity)
            walls = walls.replace(offset=offset, offset_lo=offset_lo)
        moved = state.replace(u=u, u_lo=u_lo, theta=theta, theta_lo=theta_lo,
                              contacts=contacts, walls=walls, step=step_no,
                              t=step_no.astype(dtc.dtype) * dtc)
        # predicted v^{n+1} = v^n + dt a^n for velocity-proportional forces
        v_pred = v_half + 0.5 * dtc * state.force * inv_m[:, None]
        w_pred = w_half + 0.5 * dtc * state.torque * inv_i
        ev = evaluate_forces(model, moved, nbrs, params, v_half, w_half, v_pred, w_pred)
        e = state.energy
        power = external_power(model, moved, params, v_half, w_half, state.force, ev.force)
        if walls is not None:  # work of the walls on the discs: -reaction . v_w
            power = power - jnp.sum(0.5 * (state.walls.force + ev.walls.force)
                                    * walls.velocity)
        v_new = v_half + 0.5 * dtc * ev.force * inv_m[:, None]
        w_new = w_half + 0.5 * dtc * ev.torque * inv_i
        # exact kinetic-energy share of the damping in each half kick: F_d . mean velocity
        damped = 0.25 * dtc * (
            jnp.sum(state.damping_force * (state.v + v_half))
            + jnp.sum(state.damping_torque * (state.omega + w_half))
            + jnp.sum(ev.damping_force * (v_half + v_new))
            + jnp.sum(ev.damping_torque * (w_half + w_new)))
        energy = e.replace(external_work=e.external_work + dtc * power,
                           damping=e.damping - damped,
                           friction=e.friction + ev.losses["friction"],
                           dashpot=e.dashpot + ev.losses["dashpot"],
                           breakage=e.breakage + ev.losses["breakage"])
        new = moved.replace(v=v_new, omega=w_new, force=ev.force, torque=ev.torque,
                            damping_force=ev.damping_force,
                            damping_torque=ev.damping_torque, bonds=ev.bonds,
                            contacts=ev.contacts, walls=ev.walls, energy=energy)
        return new, nbrs

    return init, step


def energy_budget(model: DiscModel, state, nbrs, params) -> dict:
    """Kinetic and strain energy now, the ledger, and the budget residual [J/m]."""
    ev = evaluate_forces(model, state, nbrs, params, state.v, state.omega)
    free = state.kind == DiscKind.FREE
    ke = 0.5 * jnp.sum(jnp.where(free, state.mass * jnp.sum(state.v**2, -1)
                                 + state.inertia * state.omega**2, 0.0))
    e = state.energy
    losses = e.damping + e.friction + e.dashpot + e.breakage
    strain = ev.strain["bond"] + ev.strain["contact"] + ev.strain["wall"]
    out = {"kinetic": ke, "bond_strain": ev.strain["bond"],
           "contact_strain": ev.strain["contact"], "external_work": e.external_work,
           "damping": e.damping, "friction": e.friction, "dashpot": e.dashpot,
           "breakage": e.breakage, "total": ke + strain + losses - e.external_work}
    if model.has("wall_contacts"):
        out["wall_strain"] = ev.strain["wall"]
    return out
