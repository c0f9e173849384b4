"""Neighbour lists: jax-md ``NeighborList`` pytrees in ``OrderedSparse`` format.

Each pair (i < j) is stored once, so a pair sum evaluates every interaction once and
scatters it to both particles (``segment_sum``).  The box is periodic (jax-md's convention);
a non-periodic axis is padded by more than a cutoff so nothing interacts across it.  The
list holds every pair closer than ``cutoff + skin`` (Verlet 1967) and is rebuilt once a
particle has moved half the skin.

Two searches build it (``numerics.neighbour_search``):

* ``"half_stencil"`` (default): cells half a reach wide, particles sorted by cell, and each
  particle tests only the 13 cells of the 5 x 5 stencil that hold partners after it (its
  own cell: later slots only), so every pair is found once and the pairs come out in
  spatial order.  In the 50 x 50 cavity: 245 000 candidates for 40 000 pairs, a rebuild in
  3.3-4.9 ms.
* ``"jax_md"``: jax-md's own ``partition.neighbor_list``: cells one reach wide, all 9
  around each particle, padded to the fullest cell: 564 000 candidates and 7.0-9.7 ms
  there, about half of the cavity step (docs/validation.md, Speed).

Given which particles are walls, the half-stencil list keeps every fluid-wall pair in its
first ``wall_pairs`` slots (:class:`WallFirstNeighborList`), so the wall-only sums (Adami's
extrapolation, the fluid's force on walls) run over those slots instead of the whole list:
in the 50 x 50 cavity 8 % of the pairs are fluid-wall.

Overflow, both searches: a sticky error flag is set when a rebuild finds more pairs than the
buffer holds, or a cell more particles than its slots (also for a non-finite position).
The run loop reads it after every chunk, reallocates from the end-of-chunk positions
(outside jit) and re-runs the chunk (see ``quanta_jax.driver.run``).
"""
from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple, Optional

import jax
import jax.numpy as jnp
import numpy as np
from jax.ops import segment_sum

from quanta_jax.core.jax_md_parts import dataclasses as jax_md_dataclasses
from quanta_jax.core.jax_md_parts import partition, space
from quanta_jax.core.pytree import pytree_dataclass, static_field
from quanta_jax.core.space import Domain

PEC = partition.PartitionErrorCode
SEARCHES = ("half_stencil", "jax_md")
# the cells (dx, dy) of the 5 x 5 stencil whose particles pair with a later one: the cell
# itself first (only later slots), then the half plane dy > 0 or dy = 0, dx > 0
HALF_STENCIL = np.array([(0, 0)] + [(dx, dy) for dy in range(3) for dx in range(-2, 3)
                                    if dy > 0 or (dy == 0 and dx > 0)], np.int32)


@jax_md_dataclasses.dataclass
class WallFirstNeighborList(partition.NeighborList):
    """A jax-md ``OrderedSparse`` list whose first ``wall_pairs`` slots hold every pair of
    a fluid and a wall particle (padded with index n), and the other pairs after them.
    Overflowing either part sets jax-md's pair-buffer overflow flag."""

    wall_pairs: int = jax_md_dataclasses.static_field()


@dataclasses.dataclass(frozen=True)
class NeighbourFns:
    """``allocate(r, extra_capacity=0, sizes=None)`` (outside jit), ``update(r, nbrs)``
    (inside jit) and ``rebuild_due(r, nbrs)``: will ``update`` rebuild the list at positions
    ``r``?  ``sizes = (cell slots, pair capacity)`` (half-stencil search, no wall mask)
    allocates a list of exactly those sizes, so that lists of several states stack into one
    batch (``lab.ensemble``); it raises if they do not hold the pairs."""

    allocate: Callable
    update: Callable
    cutoff: float
    rebuild_due: Callable


def neighbour_list(domain: Domain, cutoff: float, skin: float,
                   capacity_multiplier: float = 1.25,
                   search: str = "half_stencil", walls=None) -> NeighbourFns:
    """Cell-list neighbour search with a Verlet skin ``skin`` [m] over ``domain``.
    ``extra_capacity`` in ``allocate`` means, as in jax-md, that many more cell slots and
    that many more pairs per particle.  ``walls``: a boolean mask of the wall particles
    (fixed for the run), or None; with it the half-stencil search lists the fluid-wall
    pairs first (:class:`WallFirstNeighborList`)."""
    if search not in SEARCHES:
        raise ValueError(f"neighbour search {search!r} unknown: use one of {SEARCHES}")
    if walls is not None:
        walls = np.asarray(walls, bool)
        if not walls.any() or walls.all():
            walls = None  # no fluid-wall pairs can exist
    pad = [0.0 if p else 2.0 * (cutoff + skin) for p in domain.periodic]
    origin = np.array([lo - p for lo, p in zip(domain.lo, pad)])
    box = np.array([L + 2 * p for L, p in zip(domain.length, pad)])

    def to_box(r):
        # keep escaped particles inside the box so the cell search stays valid
        return jnp.mod(r - origin.astype(r.dtype), box.astype(r.dtype))

    def moved_half_skin(rb, nbrs):
        # some particle moved more than half the skin since the last build
        d = rb - nbrs.reference_position
        side = box.astype(d.dtype)
        d = jnp.mod(d + 0.5 * side, side) - 0.5 * side
        return jnp.any(jnp.sum(d * d, axis=-1) > (0.5 * skin) ** 2)

    def rebuild_due(r, nbrs):
        return moved_half_skin(to_box(r), nbrs)

    if search == "jax_md":
        # jax-md lists pairs within r_cutoff + dr_threshold and rebuilds once a particle has
        # moved dr_threshold / 2: the Verlet skin is dr_threshold, not part of r_cutoff
        fn = partition.neighbor_list(
            space.periodic(jnp.asarray(box))[0], jnp.asarray(box), cutoff, dr_threshold=skin,
            capacity_multiplier=capacity_multiplier,
            format=partition.NeighborListFormat.OrderedSparse)
        def allocate_jax_md(r, extra_capacity=0, sizes=None):
            if sizes is not None:
                raise ValueError("neighbour lists of given sizes need numerics."
                                 "neighbour_search = 'half_stencil'")
            return fn.allocate(to_box(r), extra_capacity=extra_capacity)

        return NeighbourFns(
            allocate_jax_md,
            lambda r, nbrs: fn.update(to_box(r), nbrs), cutoff, rebuild_due)
    allocate, listed = _half_stencil_search(domain, box, cutoff + skin, capacity_multiplier,
                                            walls)

    def update(r, nbrs):
        rb = to_box(r)
        return jax.lax.cond(
            moved_half_skin(rb, nbrs),
            # the list keeps the update it was made with (as in jax-md): a list may come
            # from another instance of the same search
            lambda: listed(rb, nbrs.cell_list_capacity, nbrs.max_occupancy,
                           getattr(nbrs, "wall_pairs", None), nbrs.error, nbrs.update_fn)[0],
            lambda: nbrs)

    return NeighbourFns(lambda r, extra_capacity=0, sizes=None: allocate(
                            to_box(jnp.asarray(r)), extra_capacity, update, sizes),
                        update, cutoff, rebuild_due)


def _half_stencil_search(domain: Domain, box, reach: float, capacity_multiplier: float,
                         walls=None):
    """``allocate(rb, extra_capacity, update_fn)`` and ``listed(rb, slots, capacity,
    wall_pairs, error, update_fn)`` -> (list, pairs found), at box positions ``rb``; with a
    ``walls`` mask the fluid-wall pairs fill the first ``wall_pairs`` of the ``capacity``
    slots."""
    n_cells = np.floor(box / (0.5 * reach)).astype(np.int32)
    # with fewer than 5 cells along an axis the stencil would meet a cell twice: all pairs
    use_cells = bool(np.all(n_cells >= 5))
    cell = box / n_cells
    n_all = int(np.prod(n_cells))

    def cell_index(r):
        """Each particle's cell (column, row) and its row-major number."""
        c = jnp.floor(jnp.where(jnp.isfinite(r), r, 0.0) / cell.astype(r.dtype))
        c = jnp.clip(c.astype(jnp.int32), 0, n_cells - 1)
        return c, c[:, 0] + n_cells[0] * c[:, 1]

    def cell_order(cid, n):
        # sorting one packed key is 8x faster than argsort on CPU; the pack must fit int32
        if n_all * n < 2**31:
            return jnp.sort(cid * n + jnp.arange(n, dtype=jnp.int32)) % n
        return jnp.argsort(cid)

    def candidates(r, slots):
        """Sorted order, for each sorted particle the sorted positions of its possible
        later partners (n where none), and how full the fullest cell is."""
        n = r.shape[0]
        if not use_cells:
            later = jnp.arange(n)[None, :] > jnp.arange(n)[:, None]
            return jnp.arange(n), jnp.where(later, jnp.arange(n)[None, :], n), 0
        c, cid = cell_index(r)
        order = cell_order(cid, n)
        scid = cid[order]
        all_cells = jnp.arange(n_all, dtype=jnp.int32)
        start = jnp.searchsorted(scid, all_cells, side="left")
        count = jnp.searchsorted(scid, all_cells, side="right") - start
        k = jnp.arange(slots)
        table = jnp.where(k[None, :] < count[:, None], start[:, None] + k[None, :], n)
        near = (c[order][:, None, :] + HALF_STENCIL[None]) % n_cells
        cand = table[near[..., 0] + n_cells[0] * near[..., 1]]          # (n, 13, slots)
        own = jnp.arange(n)[:, None]
        cand = cand.at[:, 0].set(jnp.where(cand[:, 0] > own, cand[:, 0], n))
        return order, cand.reshape(n, -1), jnp.max(count)

    def listed(rb, slots, capacity, wall_pairs, error, update_fn):
        n = rb.shape[0]
        order, cand, fullest = candidates(rb, slots)
        rs = rb[order]
        dist2 = 0.0
        for axis, periodic in enumerate(domain.periodic):
            # one coordinate at a time: gathering scalars is faster than 2-vectors on CPU;
            # a padded axis needs no wrap (a stencil wrapped across it finds nothing)
            x = jnp.concatenate([rs[:, axis], rs[:1, axis]])
            d = x[cand] - rs[:, axis, None]
            if periodic:
                side = float(box[axis])
                d = jnp.mod(d + 0.5 * side, side) - 0.5 * side
            dist2 = dist2 + d * d
        close = (cand < n) & (dist2 < reach * reach)
        if walls is None:
            # associative_scan: half the time of cumsum's reduce-window on CPU
            slot = jax.lax.associative_scan(jnp.add, close.reshape(-1).astype(jnp.int32)) - 1
            over = jnp.sum(close) > capacity
        else:
            wall_sorted = jnp.concatenate([jnp.asarray(walls)[order], jnp.zeros(1, bool)])
            mixed = close & (wall_sorted[cand] != wall_sorted[:-1, None])
            rest = close & ~mixed
            # both parts numbered in one scan of two channels
            first, after = jax.lax.associative_scan(
                jnp.add, jnp.stack([mixed.reshape(-1), rest.reshape(-1)]).astype(jnp.int32),
                axis=1)
            slot = jnp.where(mixed.reshape(-1), first - 1, wall_pairs + after - 1)
            over = (first[-1] > wall_pairs) | (after[-1] > capacity - wall_pairs)
        close = close.reshape(-1)
        ia = jnp.broadcast_to(order[:, None], cand.shape).reshape(-1)
        ib = jnp.concatenate([order, jnp.array([n], order.dtype)])[cand].reshape(-1)
        pairs = jnp.stack([jnp.minimum(ia, ib), jnp.maximum(ia, ib)]).astype(jnp.int32)
        # a fluid-wall pair past the head must not land in the other pairs' part
        keep = close if walls is None else close & ((slot < wall_pairs) | ~mixed.reshape(-1))
        idx = jnp.full((2, capacity), n, jnp.int32).at[:, jnp.where(keep, slot, capacity)].set(
            pairs, mode="drop")
        found = (jnp.sum(close) if walls is None
                 else jnp.stack([jnp.sum(mixed), jnp.sum(rest)]))
        error = error.update(PEC.NEIGHBOR_LIST_OVERFLOW, over)
        error = error.update(PEC.CELL_LIST_OVERFLOW,
                             (fullest > (slots or 0)) | ~jnp.all(jnp.isfinite(rb)))
        args = (idx, rb, error, slots, capacity, partition.NeighborListFormat.OrderedSparse,
                float(np.min(cell)), None, update_fn)
        if walls is None:
            return partition.NeighborList(*args), found
        return WallFirstNeighborList(*args, wall_pairs), found

    # allocate runs outside jit: jitting its two passes (sizes static) spares it compiling
    # every primitive of the search on its own, which took 10 s
    fullest_cell = jax.jit(lambda rb: jnp.max(
        jnp.zeros(n_all, jnp.int32).at[cell_index(rb)[1]].add(1)))
    listed_in = jax.jit(listed, static_argnums=(1, 2, 3, 5))

    def allocate(rb, extra_capacity, update_fn, sizes=None):
        n = rb.shape[0]
        if walls is not None and walls.shape != (n,):
            raise ValueError(f"the wall mask has shape {walls.shape} but there are {n} "
                             "particles: build the neighbour list for this state")
        # a cell holds a few particles, so the multiplier alone would leave no room to move
        fullest = int(fullest_cell(rb)) if use_cells else 0
        error = partition.PartitionError(jnp.zeros((), jnp.uint8))
        if sizes is not None:
            if walls is not None:
                raise ValueError("neighbour lists of given sizes are for lists without a "
                                 "wall mask (solid scenes)")
            slots, capacity = sizes
            nbrs, found = listed_in(rb, slots if use_cells else None, capacity, None, error,
                                    update_fn)
            if (use_cells and fullest > slots) or int(found) > capacity:
                raise ValueError(f"a neighbour list of {slots} cell slots and {capacity} "
                                 f"pairs cannot hold this state ({fullest} in the fullest "
                                 f"cell, {int(found)} pairs): allocate larger sizes")
            return nbrs
        slots = (max(int(np.ceil(fullest * capacity_multiplier)), fullest + 2) + extra_capacity
                 if use_cells else None)
        # listed with room for every candidate, then cut to size: the pairs fill the front
        # (of each part)
        bound = max(n * len(HALF_STENCIL) * slots if use_cells else n * (n - 1) // 2, 1)
        if walls is None:
            full, found = listed_in(rb, slots, bound, None, error, update_fn)
            capacity = max(min(int(int(found) * capacity_multiplier) + n * extra_capacity,
                               n * (n - 1) // 2, bound), 1)
            return dataclasses.replace(full, idx=full.idx[:, :capacity],
                                       max_occupancy=capacity)
        full, found = listed_in(rb, slots, 2 * bound, bound, error, update_fn)
        n_mixed, n_rest = (int(k) for k in found)
        head = max(min(int(n_mixed * capacity_multiplier) + int(walls.sum()) * extra_capacity,
                       bound), 1)
        tail = max(min(int(n_rest * capacity_multiplier) + n * extra_capacity, bound), 1)
        return dataclasses.replace(
            full, idx=jnp.concatenate([full.idx[:, :head], full.idx[:, bound:bound + tail]], 1),
            max_occupancy=head + tail, wall_pairs=head)

    return allocate, listed


def pair_buffer_overflowed(nbrs) -> bool:
    """Did the pair buffer overflow?"""
    return bool(int(nbrs.error.code) & int(partition.PartitionErrorCode.NEIGHBOR_LIST_OVERFLOW))


def cell_list_overflowed(nbrs) -> bool:
    """Did jax-md's cell list overflow (more particles in a cell than it has slots)?"""
    return bool(int(nbrs.error.code) & int(partition.PartitionErrorCode.CELL_LIST_OVERFLOW))


@pytree_dataclass
class Pairs:
    """Geometry of the candidate pairs (i < j): ``dr = r_i - r_j``, ``dist = |dr|``.

    Padding slots of the list have ``mask`` False; their ``dist`` is set to 1 so no
    division by zero reaches gradients.  Scatter with :func:`scatter_pairs`.
    ``wall_pairs``: every fluid-wall pair is among the first ``wall_pairs`` (None: anywhere).
    """

    i: jnp.ndarray
    j: jnp.ndarray
    mask: jnp.ndarray
    dr: jnp.ndarray
    dist: jnp.ndarray
    n: int = static_field()
    wall_pairs: Optional[int] = static_field(default=None)

    def fluid_wall(self, *per_pair):
        """These pairs, and arrays with one row per pair, cut to the slots that hold the
        fluid-wall pairs (all slots if the list does not keep them first).  Sums that only
        a fluid-wall pair adds to run over these."""
        k = self.wall_pairs
        if k is None:
            return (self, *per_pair)
        head = Pairs(i=self.i[:k], j=self.j[:k], mask=self.mask[:k], dr=self.dr[:k],
                     dist=self.dist[:k], n=self.n, wall_pairs=k)
        return (head, *(a[:k] for a in per_pair))


def pair_geometry(domain: Domain, nbrs, r) -> Pairs:
    n = r.shape[0]
    i, j = nbrs.idx[0], nbrs.idx[1]
    mask = i < n
    dr = domain.displacement(r[i], r[j])
    dist = jnp.sqrt(jnp.sum(dr * dr, axis=-1))
    dist = jnp.where(mask, dist, jnp.ones_like(dist))
    dr = jnp.where(mask[:, None], dr, jnp.zeros_like(dr))
    return Pairs(i=i, j=j, mask=mask, dr=dr, dist=dist, n=n,
                 wall_pairs=getattr(nbrs, "wall_pairs", None))


class PairTerms(NamedTuple):
    """Per-pair contributions of one pair sum: ``to_i`` goes to particle i, ``to_j`` to j.

    Physics functions return these instead of scattering, so the step builder can add the
    terms of several effects pair by pair and scatter once (scatters dominate on CPU).
    """

    to_i: jnp.ndarray
    to_j: jnp.ndarray

    def __add__(self, other):
        return PairTerms(self.to_i + other.to_i, self.to_j + other.to_j)


def scatter_pairs(pairs: Pairs, to_i, to_j):
    """Sum per-pair values onto particles: ``out[i] += to_i``, ``out[j] += to_j``, as one
    segment sum.  Padding pairs carry index n and are dropped."""
    idx = jnp.concatenate([pairs.i, pairs.j])
    return segment_sum(jnp.concatenate([to_i, to_j]), idx, num_segments=pairs.n)


def scatter_terms(pairs: Pairs, terms: PairTerms):
    return scatter_pairs(pairs, terms.to_i, terms.to_j)


def count_pairs(domain: Domain, r, cutoff: float) -> int:
    """Brute-force count of pairs closer than ``cutoff`` (testing and diagnostics)."""
    d = domain.displacement(r[:, None, :], r[None, :, :])
    dist = jnp.sqrt(jnp.sum(d * d, axis=-1))
    close = (dist < cutoff) & ~jnp.eye(r.shape[0], dtype=bool)
    return int(jnp.sum(close) // 2)


def overflow_flag(nbrs):
    """Traced: has any neighbour list in ``nbrs`` (one list, a tuple of lists or None)
    overflowed?"""
    lists = nbrs if isinstance(nbrs, tuple) else (nbrs,)
    flags = [n.did_buffer_overflow for n in lists if n is not None]
    return jnp.any(jnp.stack(flags)) if flags else jnp.asarray(False)
