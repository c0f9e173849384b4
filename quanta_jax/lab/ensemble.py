"""Ensembles of specimens: K prepared disc simulations of one test (different genesis seeds)
as one batch of states, so that a measurement compiles once and runs under ``jax.vmap``.

A batch needs one array shape per leaf and one static step.  So every member is padded to
the largest disc and bond count, and its neighbour list re-allocated to common sizes:

* ghost discs (``DiscKind.FIXED``, the smallest member's radius and mass) on a grid
  beside the specimen, at least 3 R_max apart and from it, and between the platens'
  lines (walls push free discs only, fixed ones are held): they touch nothing and nothing
  moves them;
* padding bonds join two ghosts and are broken from the start (``intact`` False, damage
  1), so they carry no force and never enter an energy sum;
* one neighbour search over the union of the members' domains, with the largest cutoff
  and skin, and every member's list allocated at the largest cell and pair sizes
  (``core.neighbours.NeighbourFns.allocate(sizes=...)``); shear-spring history follows
  its pair (``compose.disc_step.carry_contact_history``);
* the step is the first member's model with that search; the members must share the
  rest of it (effects, time step, breakage, thickness), which is checked.  A wall's scene
  point is static, so each member's wall points enter its wall offsets instead (the
  contact sees x - (p + offset), the same line).

The parameters (``SolidParams``, per material) are shared: the ensemble is one material
tested on K specimens.
"""
from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.disc_step import build_disc_step, carry_contact_history
from quanta_jax.core.discs import DiscKind
from quanta_jax.core.neighbours import neighbour_list
from quanta_jax.core.space import Domain

# DiscModel fields that may differ between members (the rest must agree)
_MEMBER_FIELDS = ("domain", "neighbours", "walls")


@dataclasses.dataclass(frozen=True)
class Ensemble:
    """K members as one batch: ``sim`` the template simulation (its model's step and init
    serve every member; its own ``state``/``nbrs`` are those of member 0, padded),
    ``state``/``nbrs`` the batched (leading axis K) padded states and neighbour lists,
    ``discs`` and ``bonds`` each member's real counts, ``params`` the shared parameters
    (per-disc load arrays padded)."""

    sim: object
    state: object
    nbrs: object
    params: object
    discs: tuple
    bonds: tuple

    @property
    def size(self) -> int:
        return len(self.discs)

    def member(self, k: int):
        """``(state, nbrs)`` of member ``k`` (padded), e.g. for a sequential reference."""
        return jax.tree.map(lambda x: x[k], (self.state, self.nbrs))


def _check_models(models, same_time_step: bool) -> None:
    first = models[0]
    free = _MEMBER_FIELDS + (() if same_time_step else ("dt",))
    for k, m in enumerate(models[1:], 1):
        for f in dataclasses.fields(first):
            if f.name in free:
                continue
            if getattr(m, f.name) != getattr(first, f.name):
                raise ValueError(f"ensemble member {k} differs from member 0 in its step's "
                                 f"{f.name} ({getattr(m, f.name)!r} against "
                                 f"{getattr(first, f.name)!r}): prepare every member with "
                                 "the same effects, numerics and time step (numerics.dt)")
        if (m.walls is None) != (first.walls is None) or (
                m.walls is not None and m.walls.normal != first.walls.normal):
            raise ValueError(f"ensemble member {k} has other walls than member 0")


def _ghost_sites(state, count: int, spacing: float, bottom: float, top: float,
                 outer: tuple) -> np.ndarray:
    """``count`` sites on a grid of ``spacing`` left and right of the discs of ``state``,
    between ``bottom`` and ``top``, within the domain's x range ``outer``."""
    r = np.asarray(state.r0)
    rad = np.asarray(state.radius)
    left, right = float((r[:, 0] - rad).min()), float((r[:, 0] + rad).max())
    ys = np.arange(bottom + spacing, top - 0.5 * spacing, spacing)
    xs_left = left - spacing * np.arange(1, 10_000)
    xs_left = xs_left[xs_left > outer[0] + spacing]
    xs_right = right + spacing * np.arange(1, 10_000)
    xs_right = xs_right[xs_right < outer[1] - spacing]
    sites = [(x, y) for x in np.concatenate([xs_left, xs_right]) for y in ys]
    if len(sites) < count:
        raise ValueError(f"no room for {count} padding discs beside the specimen (room for "
                         f"{len(sites)}): the members' disc counts differ too much, or the "
                         "scene domain leaves no margin beside the specimen")
    return np.asarray(sites[:count])


def _pad_discs(state, n_total: int, sites: np.ndarray):
    """``state`` with ghost discs appended at ``sites`` (see the module docstring)."""
    n, g = state.n, n_total - state.n
    dt = state.u.dtype
    small = int(np.argmin(np.asarray(state.radius)))

    def grow(x, fill):
        pad = jnp.broadcast_to(jnp.asarray(fill, x.dtype), (g,) + x.shape[1:])
        return jnp.concatenate([x, pad])

    per_disc = {name: grow(getattr(state, name), 0) for name in (
        "r0_lo", "u", "u_lo", "theta", "theta_lo", "v", "omega", "force", "torque",
        "damping_force", "damping_torque")}
    walls = state.walls
    if walls is not None:
        walls = walls.replace(shear=grow(walls.shear, 0))
    return state.replace(
        r0=jnp.concatenate([state.r0, jnp.asarray(sites, dt)]),
        radius=grow(state.radius, state.radius[small]), mass=grow(state.mass, state.mass[small]),
        inertia=grow(state.inertia, state.inertia[small]),
        kind=grow(state.kind, int(DiscKind.FIXED)), material=grow(state.material, 0),
        walls=walls, **per_disc), n


def _pad_bonds(bonds, b_total: int, ghost_i: int, ghost_j: int, d0):
    g = b_total - bonds.count
    if g == 0:
        return bonds
    if bonds.flat_joint is not None:
        raise ValueError("ensembles of flat-jointed specimens are not supported yet")

    def grow(x, fill):
        return jnp.concatenate([x, jnp.broadcast_to(jnp.asarray(fill, x.dtype),
                                                    (g,) + x.shape[1:])])

    return bonds.replace(
        i=grow(bonds.i, ghost_i), j=grow(bonds.j, ghost_j), d0=grow(bonds.d0, d0),
        material=grow(bonds.material, 0), z_tension=grow(bonds.z_tension, 0.0),
        z_shear=grow(bonds.z_shear, 0.0), intact=grow(bonds.intact, False),
        broken_mode=grow(bonds.broken_mode, 1), broken_step=grow(bonds.broken_step, 0),
        damage=None if bonds.damage is None else grow(bonds.damage, 1.0))


def _padded_params(params, n_total: int):
    def pad(x):
        x = jnp.asarray(x)
        if np.any(np.asarray(x) != 0):
            raise ValueError("ensembles share their parameters: point loads per disc are "
                             "not supported")
        return jnp.zeros((n_total,) + x.shape[1:], x.dtype)

    return params.replace(load_force=pad(params.load_force),
                          load_moment=pad(params.load_moment))


def _same_params(a, b) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return all(np.shape(x) == np.shape(y) and np.allclose(x, y, rtol=1e-12, atol=0)
               for x, y in zip(la, lb))


def stack_members(sims, states=None, nbrs=None, same_time_step: bool = True) -> Ensemble:
    """The :class:`Ensemble` of the prepared disc simulations ``sims`` (one per specimen;
    same effects, numerics and time step), at ``states``/``nbrs`` (default: each sim's
    initial state and list; e.g. seated states of ``lab.elastic``).  ``same_time_step =
    False`` lets the members' time steps differ (the template's serves all): only for
    measurements that do not step in time, such as ``lab.elastic``'s static response."""
    sims = list(sims)
    if len(sims) < 1:
        raise ValueError("an ensemble needs at least one member")
    states = [s.state for s in sims] if states is None else list(states)
    nbrs = [s.nbrs for s in sims] if nbrs is None else list(nbrs)
    models = [s.model for s in sims]
    _check_models(models, same_time_step)
    for k, s in enumerate(sims[1:], 1):
        if not _same_params(_padded_params(s.params, 1), _padded_params(sims[0].params, 1)):
            raise ValueError(f"ensemble member {k} has other solid parameters than member "
                             "0: an ensemble is one material on several specimens")
    template = models[0]
    if template.neighbours is None:
        raise ValueError("ensembles are built for specimens with contacts "
                         "('linear_contact')")
    lo = np.min([m.domain.lo for m in models], 0)
    hi = np.max([m.domain.hi for m in models], 0)
    domain = Domain(tuple(map(float, lo)), tuple(map(float, hi)), template.domain.periodic)
    r_max = max(float(np.max(np.asarray(s.radius))) for s in states)
    cutoff = max(m.neighbours.cutoff for m in models)
    skin = max(sim.scene.numerics.contact_skin * float(np.mean(np.asarray(s.radius)))
               for sim, s in zip(sims, states))
    num = sims[0].scene.numerics
    nfns = neighbour_list(domain, cutoff, skin, num.capacity_multiplier,
                          num.neighbour_search)
    model = dataclasses.replace(template, domain=domain, neighbours=nfns)

    n_total = max(s.n for s in states) + 2  # two ghosts at least: padding bonds join them
    b_total = max(s.bonds.count for s in states)
    spacing = 3.0 * r_max + skin
    padded = []
    for s, m in zip(states, models):
        walls = s.walls
        if walls is not None:
            bottom = min(p[1] + o for p, o in zip(m.walls.point, np.asarray(walls.offset)[:, 1]))
            top = max(p[1] + o for p, o in zip(m.walls.point, np.asarray(walls.offset)[:, 1]))
        else:
            r = np.asarray(s.r0)
            bottom, top = float(r[:, 1].min()), float(r[:, 1].max())
        sites = _ghost_sites(s, n_total - s.n, spacing, bottom, top, (lo[0], hi[0]))
        p, n = _pad_discs(s, n_total, sites)
        d0 = p.r0[n + 1] - p.r0[n]
        p = p.replace(bonds=_pad_bonds(s.bonds, b_total, n, n + 1, d0))
        if walls is not None:  # this member's wall lines, seen from the template's points
            shift = jnp.asarray(np.subtract(m.walls.point, template.walls.point), s.u.dtype)
            p = p.replace(walls=p.walls.replace(offset=p.walls.offset + shift))
        padded.append((p, n))
    first = [nfns.allocate(p.r0 + p.u) for p, _ in padded]
    sizes = (max(x.cell_list_capacity or 0 for x in first) or None,
             max(x.max_occupancy for x in first))
    states_out, nbrs_out = [], []
    carry = jax.jit(carry_contact_history, static_argnums=3)  # op by op: ~1 s of compiles
    for (p, n), old in zip(padded, nbrs):
        new = nfns.allocate(p.r0 + p.u, sizes=sizes)
        # the old list names "no pair" by n; in the padded layout that is n_total
        old_idx = jnp.where(old.idx >= n, n_total, old.idx)
        contacts = p.contacts.replace(key=old_idx[0] * n_total + old_idx[1])
        p = p.replace(contacts=carry(contacts, old_idx, new.idx, n_total))
        states_out.append(p)
        nbrs_out.append(new)
    init, step = build_disc_step(model)
    sim = dataclasses.replace(sims[0], model=model, init=jax.jit(init), step=step,
                              state=states_out[0], nbrs=nbrs_out[0],
                              params=_padded_params(sims[0].params, n_total))

    def stack(*xs):
        return jnp.stack(xs)

    return Ensemble(sim=sim, state=jax.tree.map(stack, *states_out),
                    nbrs=jax.tree.map(stack, *nbrs_out), params=sim.params,
                    discs=tuple(n for _, n in padded),
                    bonds=tuple(s.bonds.count for s in states))


def ensemble_statistics(values) -> dict:
    """``{"mean", "std", "min", "max"}`` of per-member values (std with K - 1)."""
    v = np.asarray(values, float)
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
            "min": float(v.min()), "max": float(v.max())}


def common_time_step(time_steps) -> float:
    """The largest time step every member's critical step allows."""
    dt = min(time_steps)
    if not math.isfinite(dt) or dt <= 0:
        raise ValueError(f"the members' time steps {list(time_steps)} give no common step")
    return dt
