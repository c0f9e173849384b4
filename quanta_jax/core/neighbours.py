"""Neighbour lists: a thin wrapper around jax-md cell lists in ``OrderedSparse`` format.

Each pair (i < j) is stored once, so a pair sum evaluates every interaction once and
scatters it to both particles (``segment_sum``).  jax-md only knows fully periodic boxes;
a non-periodic axis is padded by more than a cutoff so nothing interacts across it.

Overflow: jax-md sets a sticky error flag when a rebuild finds more pairs than the buffer
holds.  The run loop reads it after every chunk, reallocates from the end-of-chunk positions
(outside jit) and re-runs the chunk (see ``quanta_jax.driver.run``).
"""
from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
from jax.ops import segment_sum
from jax_md import partition, space

from quanta_jax.core.pytree import pytree_dataclass, static_field
from quanta_jax.core.space import Domain


@dataclasses.dataclass(frozen=True)
class NeighbourFns:
    """``allocate(r, extra_capacity=0)`` (outside jit), ``update(r, nbrs)`` (inside jit) and
    ``rebuild_due(r, nbrs)``: will ``update`` rebuild the list at positions ``r``?"""

    allocate: Callable
    update: Callable
    cutoff: float
    rebuild_due: Callable


def neighbour_list(domain: Domain, cutoff: float, skin: float,
                   capacity_multiplier: float = 1.25) -> NeighbourFns:
    """Cell-list neighbour search with a Verlet skin ``skin`` [m] over ``domain``."""
    pad = tuple(0.0 if p else 2.0 * (cutoff + skin) for p in domain.periodic)
    origin = jnp.array([lo - p for lo, p in zip(domain.lo, pad)])
    box = jnp.array([L + 2 * p for L, p in zip(domain.length, pad)])
    disp, _ = space.periodic(box)
    # jax-md lists pairs within r_cutoff + dr_threshold and rebuilds once a particle has
    # moved dr_threshold / 2: the Verlet skin is dr_threshold, not part of r_cutoff
    fn = partition.neighbor_list(
        disp, box, cutoff, dr_threshold=skin,
        capacity_multiplier=capacity_multiplier,
        format=partition.NeighborListFormat.OrderedSparse,
    )

    def to_box(r):
        # keep escaped particles inside jax-md's box so its cell list stays valid
        return jnp.mod(r - origin.astype(r.dtype), box.astype(r.dtype))

    def allocate(r, extra_capacity: int = 0):
        return fn.allocate(to_box(r), extra_capacity=extra_capacity)

    def update(r, nbrs):
        return fn.update(to_box(r), nbrs)

    def rebuild_due(r, nbrs):
        # jax-md's own test: some particle moved more than half the skin since the last build
        d = jax.vmap(disp)(to_box(r), nbrs.reference_position)
        return jnp.any(jnp.sum(d * d, axis=-1) > (0.5 * skin) ** 2)

    return NeighbourFns(allocate, update, cutoff, rebuild_due)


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
    """

    i: jnp.ndarray
    j: jnp.ndarray
    mask: jnp.ndarray
    dr: jnp.ndarray
    dist: jnp.ndarray
    n: int = static_field()


def pair_geometry(domain: Domain, nbrs, r) -> Pairs:
    n = r.shape[0]
    i, j = nbrs.idx[0], nbrs.idx[1]
    mask = i < n
    dr = domain.displacement(r[i], r[j])
    dist = jnp.sqrt(jnp.sum(dr * dr, axis=-1))
    dist = jnp.where(mask, dist, jnp.ones_like(dist))
    dr = jnp.where(mask[:, None], dr, jnp.zeros_like(dr))
    return Pairs(i=i, j=j, mask=mask, dr=dr, dist=dist, n=n)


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
