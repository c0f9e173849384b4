"""Output times never shrink the time step: frames land on their times where dt can divide
them at >= 0.9 of the stable limit, and otherwise on the step nearest each time, dt staying
at the limit (``driver.simulation.schedule``)."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from quanta_jax import run
from quanta_jax.driver.simulation import schedule
from tests.conftest import small_tank


def _check(times, dt_max, max_chunk):
    s = schedule(times, dt_max, max_chunk)
    assert s.dt <= dt_max * (1 + 1e-12)
    assert s.dt >= 0.9 * dt_max or times[-1] < dt_max  # (a run shorter than one step)
    counts = s.counts or (s.chunk_steps,) * s.n_chunks
    assert len(counts) == s.n_chunks and max(counts) == s.chunk_steps <= max_chunk
    assert min(counts) >= 1
    ends = np.cumsum(counts)
    for c, t in s.frames.items():  # each frame's state is within half a step of its time
        off = abs(ends[c - 1] * s.dt - t)
        assert off <= 0.5 * s.dt * (1 + 1e-9) + 1e-9 * t or ends[c - 1] == 1, (c, t)
    assert s.n_chunks in s.frames and s.frames[s.n_chunks] == times[-1]
    # no output interval is split into chunks shorter than it needs
    starts = [0] + sorted(s.frames)[:-1]
    for a, b in zip(starts, sorted(s.frames)):
        if b > a:
            assert b - a == math.ceil(sum(counts[a:b]) / max_chunk)
    return s


def test_the_dam_break_end_time_off_the_output_grid_keeps_the_stable_step():
    # t_end 0.1 with output_every 0.024731: the common divisor of the times is 1e-6 s,
    # which cut dt from the 6.96e-5 s limit to 1e-6 s in 100 000 chunks of one step
    times = [0.024731 * k for k in range(1, 5)] + [0.1]
    s = _check(times, 6.964e-5, 1000)
    assert s.dt == 6.964e-5 and s.n_chunks == 5


def test_regular_output_times_are_hit_exactly_in_equal_chunks():
    s = _check([0.05 * k for k in range(1, 41)], 1.86e-4, 1000)
    assert s.counts is None and s.chunk_steps == 269
    assert math.isclose(s.dt * 269, 0.05)
    s = _check([1.0, 2.0], 1e-4, 1000)  # long intervals: 10 equal chunks per frame
    assert s.counts is None and s.n_chunks == 20 and s.chunk_steps == 1000


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(1e-4, 10.0), min_size=1, max_size=12, unique=True),
       st.floats(1e-6, 1e-2), st.integers(1, 2000))
def test_any_output_times_keep_dt_within_0_9_of_the_limit(times, dt_max, max_chunk):
    times = sorted(times)
    if times[-1] / dt_max > 2e6:  # keep the step count of one example bounded
        dt_max = times[-1] / 2e6
    _check(times, dt_max, max_chunk)


def test_a_run_off_the_output_grid_writes_every_frame_at_the_stable_step():
    scene = small_tank(t_end=0.013, output_every=0.005)
    res = run(scene, progress=False, log=None)
    dt = res.simulation.dt
    assert dt == min(res.simulation.limits.values())
    ts = [f["t"] for f in res.frames]
    assert len(ts) == 4 and ts[0] == 0.0
    for t, want in zip(ts[1:], [0.005, 0.01, 0.013]):
        assert abs(t - want) <= 0.5 * dt * 1.01, (t, want, dt)
    assert res.log["steps"] == round(0.013 / dt)
