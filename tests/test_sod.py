"""Sod shock tube (2D strip) against the exact Riemann solution at t = 0.2.

Coarse tier (dx = 0.01, 200 particles along x, 8 rows, float32) in the default suite; the
full tier (dx = 0.005 and 0.0025) behind ``-m slow`` and ``quanta validate sod``.
"""
import numpy as np
import pytest

from quanta_jax.validation.sod import run_sod, validate_sod


def test_sod_coarse_float32():
    row, res = run_sod(0.01, precision="float32")
    assert row["finite"]
    assert np.asarray(res.state.v).dtype == np.float32
    # measured (float32, cubic spline, multiphase forms, Monaghan 1992 heat):
    # L1 rho 3.95e-2, u 1.00e-1, p 4.52e-2; bounds about 20 % above
    assert row["rho"] < 4.8e-2
    assert row["u"] < 1.2e-1
    assert row["p"] < 5.5e-2
    # total (kinetic + internal) energy of the periodic strip: measured -5.4e-3 after 73
    # steps (the rates conserve it exactly, tests/test_gas_physics.py; this is the
    # time-integration error)
    assert abs(row["energy_drift"]) < 1e-2
    # the strip stays one-dimensional: |v_y| measured 0.18 at most, u* = 0.93
    assert row["max_vy"] < 0.3


@pytest.mark.slow
def test_sod_full_errors_decrease_with_resolution():
    assert validate_sod("full", "float32")
