"""Rollouts that record observables every step, for measurements finer than output frames
(contact durations, energy histories).  ``jit(lax.scan)``; no neighbour reallocation, so
use it for small, known scenes (it raises if the neighbour buffer overflowed)."""
from __future__ import annotations

import jax
import numpy as np


def rollout(sim, n_steps: int, observe, state=None, nbrs=None):
    """Advance ``sim`` by ``n_steps`` from ``state`` (default: the initial state) and return
    ``(final state, final nbrs, {name: (n_steps, ...) numpy array})`` of ``observe(state,
    nbrs, params) -> dict`` evaluated after every step."""
    state = sim.state if state is None else state
    nbrs = sim.nbrs if nbrs is None else nbrs

    @jax.jit
    def go(state, nbrs, params):
        def body(carry, _):
            s, n = sim.step(*carry, params)
            return (s, n), observe(s, n, params)

        return jax.lax.scan(body, (state, nbrs), None, length=n_steps)

    (state, nbrs), obs = go(state, nbrs, sim.params)
    if nbrs is not None and bool(nbrs.did_buffer_overflow):
        raise RuntimeError("neighbour buffer overflowed during the rollout: use "
                           "quanta_jax.run for scenes whose contacts change this much")
    return state, nbrs, {k: np.asarray(v) for k, v in obs.items()}
