"""Rollouts that record observables every step, for measurements finer than output frames
(contact durations, energy histories).  ``jit(lax.scan)``; no neighbour reallocation, so
use it for small, known scenes (it raises if the neighbour buffer overflowed)."""
from __future__ import annotations

import equinox as eqx
import jax
import numpy as np

from quanta_jax.core.neighbours import overflow_flag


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


CHECKPOINTING = ("none", "step", "nested")


def differentiable_rollout(step, state, params, n_steps: int, checkpoint: str = "nested",
                           nbrs=None):
    """``(state, nbrs)`` after ``n_steps`` of ``step(state, nbrs, params)``, written for
    reverse-mode differentiation with bounded memory.

    checkpoint: 'none' stores every step's intermediates (memory ~ n_steps x step size);
    'step' (``jax.checkpoint`` on each step) stores only the carried state per step and
    recomputes the rest; 'nested' splits the rollout into ~sqrt(n_steps) checkpointed blocks
    of checkpointed steps, storing ~2 sqrt(n_steps) states.  The result is the same; see
    ``benchmarks/gradient_memory.py`` for what each costs.

    The neighbour list is the one given (no reallocation inside a differentiated program):
    if it overflows, the call raises when the result is computed (``equinox.error_if``,
    also under ``grad``, ``jvp`` and ``vmap``) instead of returning a rollout, and its
    gradient, on a truncated list.
    """
    if checkpoint not in CHECKPOINTING:
        raise ValueError(f"checkpoint must be one of {CHECKPOINTING}, got {checkpoint!r}")
    state, nbrs = _rollout(step, state, params, n_steps, checkpoint, nbrs)
    if nbrs is None:
        return state, nbrs
    return eqx.error_if(state, overflow_flag(nbrs), OVERFLOW_MESSAGE), nbrs


OVERFLOW_MESSAGE = ("the neighbour list overflowed during a differentiable rollout, so its "
                    "result would come from a truncated list: allocate a larger one (e.g. "
                    "a larger numerics.capacity_multiplier, or the list after a quanta_jax.run "
                    "of the same motion) and call it again")


def _rollout(step, state, params, n_steps: int, checkpoint: str, nbrs):
    def body(carry, _):
        return step(*carry, params), None

    if checkpoint == "none":
        return jax.lax.scan(body, (state, nbrs), None, length=n_steps)[0]
    body = jax.checkpoint(body)
    if checkpoint == "step":
        return jax.lax.scan(body, (state, nbrs), None, length=n_steps)[0]
    block = max(1, int(round(n_steps ** 0.5)))
    blocks, rest = divmod(n_steps, block)

    @jax.checkpoint
    def run_block(carry, _):
        return jax.lax.scan(body, carry, None, length=block)[0], None

    carry = jax.lax.scan(run_block, (state, nbrs), None, length=blocks)[0]
    if rest:
        carry = jax.lax.scan(body, carry, None, length=rest)[0]
    return carry
