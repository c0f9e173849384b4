"""Start-up Poiseuille flow (Morris, Fox & Zhu 1997) against the series solution.

Coarse tier (20 particles across, float32) in the default suite; full tier (40 across, both
precisions, QUANTA's set-up) behind ``-m slow`` and ``quanta validate poiseuille``.
"""
import numpy as np
import pytest

from quanta_jax.validation.analytic import poiseuille_startup
from quanta_jax.validation.poiseuille import STEADY_GOAL, run_poiseuille


def test_series_solution_matches_published_table():
    # Morris 1997 set-up, centreline values from the reference table
    want = {0.0225: 2.2327e-6, 0.045: 4.2346e-6, 0.1125: 8.2499e-6, 0.225: 1.1100e-5}
    for t, u in want.items():
        got = poiseuille_startup(0.5e-3, t, 1e-4, 1e-6, 1e-3)
        assert abs(got - u) / u < 2e-4


def _check(rows, start_tol):
    assert rows[-1]["rel_L2"] <= STEADY_GOAL
    for r in rows[:-1]:
        assert r["rel_L2"] <= start_tol, r


def test_poiseuille_coarse_float32():
    _, rows, _ = run_poiseuille(20, "float32")
    assert [round(r["t"], 4) for r in rows] == [0.0225, 0.045, 0.1125, 0.225, 0.5, 1.0]
    _check(rows, start_tol=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_poiseuille_full(precision):
    res, rows, _ = run_poiseuille(40, precision)
    assert np.asarray(res.state.v).dtype == np.dtype(precision)
    _check(rows, start_tol=0.02)


@pytest.mark.slow
def test_poiseuille_quanta_setup():
    res, rows, _ = run_poiseuille(40, "float32", setup="quanta")
    assert int(np.sum(np.asarray(res.simulation.state.kind) == 0)) == 800
    assert rows[-1]["rel_L2"] <= STEADY_GOAL
