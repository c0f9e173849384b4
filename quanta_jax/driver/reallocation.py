"""Growing a neighbour list that overflowed during a chunk (outside jit): the run loop then
redoes the chunk with the bigger list (``driver.run``)."""
from __future__ import annotations

import numpy as np

from quanta_jax.core.neighbours import cell_list_overflowed, pair_buffer_overflowed
from quanta_jax.driver.simulation import Simulation

MAX_REALLOCATIONS = 8


def reallocate_list(fns, r_start, r_end, overflowed=None):
    """A bigger neighbour buffer, sized from the end-of-chunk positions so a compressing
    flow gets room for where it is going, and grown until the chunk's start fits too.
    ``overflowed`` is the list at the chunk's end.  The redone chunk must get further, so
    whichever buffer overflowed grows by at least 25 %: the pair buffer (a flow whose pair
    count peaks inside the chunk needs more than either end), or only jax-md's cell slots
    (a compressing gas packs more particles into a cell; growing the pair buffer by 25 %
    per chunk for that compounded it to 12 times the pairs a Mach 2.5 bow shock needs)."""
    old_capacity, old_cells = 0, 0
    if overflowed is not None:
        if pair_buffer_overflowed(overflowed):
            old_capacity = overflowed.idx.shape[1]
        if cell_list_overflowed(overflowed):
            old_cells = overflowed.cell_list_capacity
    finite = bool(np.isfinite(np.asarray(r_end)).all())
    r_size = r_end if finite else r_start
    n = r_size.shape[0]
    for _ in range(MAX_REALLOCATIONS):
        nbrs = fns.allocate(r_size)
        # jax-md's extra_capacity adds cell slots, and as many pairs per particle
        extra = max(int(np.ceil(1.25 * old_cells)) - (nbrs.cell_list_capacity or 0),
                    -(-(int(np.ceil(1.25 * old_capacity)) - nbrs.idx.shape[1]) // n), 0)
        if extra:
            nbrs = fns.allocate(r_size, extra_capacity=extra)
        if not bool(fns.update(r_start, nbrs).did_buffer_overflow):
            return nbrs
        old_capacity = nbrs.idx.shape[1]
    raise RuntimeError("neighbour list could not be reallocated to fit the particles")


def reallocate(sim: Simulation, start_state, end_state, overflowed=None):
    """:func:`reallocate_list` for a scene with one neighbour list."""
    return reallocate_list(sim.model.neighbours, start_state.r, end_state.r, overflowed)
