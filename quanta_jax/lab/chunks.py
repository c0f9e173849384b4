"""Jitted chunks of disc steps with observables, for lab procedures (genesis, virtual tests)
that decide on the host, between chunks, what to do next (stop at a peak, change radii).

A chunk is ``records`` x ``every`` steps with ``observe`` evaluated after each ``every``
steps; it compiles once per (sim, records, every).  Unlike ``lab.rollout`` it survives
neighbour-buffer overflow: the chunk is redone with a bigger list, as ``driver.run`` does.
"""
from __future__ import annotations

import jax
import numpy as np

from quanta_jax.driver.run import MAX_REALLOCATIONS, reallocate


def make_chunk(sim, records: int, every: int, observe, prestep=None):
    """``chunk(state, nbrs, params, *args) -> (state, nbrs, {name: (records, ...)})``.

    ``prestep(state, k, n_total, *args) -> state`` runs before step k (0-based) of the chunk
    (genesis uses it to ramp radii); ``observe(state, nbrs, params) -> dict``.
    """
    total = records * every

    def chunk(state, nbrs, params, *args):
        def one(carry, k):
            s, n = carry
            if prestep is not None:
                s = prestep(s, k, total, *args)
            return sim.step(s, n, params), None

        def record(carry, r):
            carry, _ = jax.lax.scan(one, carry, r * every + jax.numpy.arange(every))
            return carry, observe(*carry, params)

        (state, nbrs), obs = jax.lax.scan(record, (state, nbrs), jax.numpy.arange(records))
        return state, nbrs, obs

    return jax.jit(chunk)


def advance(sim, chunk, state, nbrs, *args):
    """Run one chunk; on neighbour overflow reallocate from the end positions and redo it.
    Returns ``(state, nbrs, observables as numpy)``."""
    for _ in range(MAX_REALLOCATIONS):
        new_state, new_nbrs, obs = chunk(state, nbrs, sim.params, *args)
        if new_nbrs is None or not bool(new_nbrs.did_buffer_overflow):
            return new_state, new_nbrs, {k: np.asarray(v) for k, v in obs.items()}
        bigger = reallocate(sim, state, new_state, new_nbrs)
        state, nbrs = sim.adapt(state, nbrs, bigger), bigger
    raise RuntimeError("neighbour buffer keeps overflowing: raise numerics.capacity_multiplier")
