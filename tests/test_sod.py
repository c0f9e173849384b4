"""Sod shock tube (2D strip) against the exact Riemann solution at t = 0.2.

Coarse tier (equal-mass set-up, 100 dense columns per unit length, float32) and the
equal-spacing set-up at dx = 0.01 in the default suite; the full tier (100 and 200 columns)
behind ``-m slow`` and ``quanta validate sod``.
"""
import numpy as np
import pytest

from quanta_jax.validation.sod import run_sod, validate_sod


def test_sod_equal_mass_coarse_float32():
    row, _ = run_sod(0.01, equal_mass=True)
    assert row["finite"]
    # measured (float32, cubic spline, summation density, h following it, Monaghan 1992
    # heat): L1 rho 1.40e-2, u 3.51e-2, p 1.30e-2; bounds about 15 % above.  (With h held
    # at its initial value: 3.27e-2, 8.91e-2, 3.91e-2.)
    assert row["rho"] < 1.6e-2
    assert row["u"] < 4.0e-2
    assert row["p"] < 1.5e-2
    assert abs(row["energy_drift"]) < 5e-3  # measured -2.4e-3
    assert row["max_vy"] < 0.05  # measured 0.032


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
