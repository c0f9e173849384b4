"""Lid-driven cavity against Ghia, Ghia & Shin 1982 (Re = 100) and a 257^2 stream-function
solve (Re = 1, QUANTA's case).  Errors are mean / max |u - u_ref| / U over the interior
reference points of both centrelines (``quanta_jax.validation.cavity``).

Coarse tiers (20 x 20, float32) in the default suite; full tiers behind ``-m slow`` and
``quanta validate cavity`` / ``cavity_re1``.  Bounds are the measured value plus a margin, so
a regression in the walls, the viscosity or the interpolation fails them.
"""
import numpy as np
import pytest

from quanta_jax.driver.simulation import initial_state
from quanta_jax.physics.sph.kernels import CUBIC_SPLINE
from quanta_jax.scenes.derived import wall_layers_needed
from quanta_jax.scenes.validate import validate
from quanta_jax.validation import cavity_reference as ref
from quanta_jax.validation.cavity import GOALS, cavity_scene, run_cavity, shepard_interpolate


def test_reference_tables_hold_the_boundary_values():
    for re in (1, 100, 400, 1000):
        assert ref.U_CENTRELINE[re][0] == 1.0 and ref.U_CENTRELINE[re][-1] == 0.0
        assert ref.V_CENTRELINE[re][0] == 0.0 and ref.V_CENTRELINE[re][-1] == 0.0
    # Ghia's printed Re = 400 misprint is left out
    assert np.isnan(ref.V_CENTRELINE[400]).sum() == 1


@pytest.mark.parametrize("kernel", ["cubic_spline", "wendland_c2"])
def test_walls_and_lid_tile_the_frame_without_doubles(kernel):
    sc = cavity_scene(100, 20, kernel=kernel)
    validate(sc)  # includes the group-overlap check
    layers = wall_layers_needed(sc)
    r = np.asarray(initial_state(sc, np.float64).r)
    assert len(r) == (20 + 2 * layers) ** 2  # fluid + walls + lid fill the framed square
    assert len(np.unique(np.round(r / sc.numerics.dx, 6), axis=0)) == len(r)
    lid = [g for g in sc.groups if g.name == "lid"][0]
    assert lid.velocity == (1.0, 0.0)


def test_shepard_interpolation_is_exact_for_a_constant_field():
    g = (np.arange(10) + 0.5) * 0.1
    X, Y = np.meshgrid(g, g)
    r = np.stack([X.ravel(), Y.ravel()], 1)
    pts = np.array([[0.5, 0.5], [0.02, 0.97], [0.33, 0.1]])
    got = shepard_interpolate(pts, r, np.full(len(r), 0.7), np.ones(len(r)), CUBIC_SPLINE,
                              0.13)
    np.testing.assert_allclose(got, 0.7, rtol=1e-12)


def test_cavity_re100_coarse():
    # 20 x 20 is noisy: in float32 the last frame's mean error was 0.027 U or 0.041 U
    # depending only on the order of the pair sums (float64: 0.0319 U with either order).
    # So: float64, profiles averaged over t = 8, 9, 10 L/U; measured mean 0.0309 U, max
    # 0.149 U (delta-SPH; the goal, 0.02 U, is for 30 x 30 and up, docs/validation.md)
    row = run_cavity(100, 20, t_end=10.0, precision="float64", average=3)
    assert row["fluid"] == 400
    assert row["mean"] <= 0.032, row["mean"]
    assert row["max"] <= 0.18, row["max"]


def test_cavity_re1_coarse():
    # measured (float32, 20 x 20, t = 0.125 s): mean 0.0186 U, max 0.106 U
    row = run_cavity(1, 20)
    assert row["fluid"] == 400
    assert row["mean"] <= 0.022, row["mean"]
    assert row["max"] <= 0.12, row["max"]


@pytest.mark.slow
def test_cavity_re1_quanta_resolution():
    # measured (float32, 40 x 40, t = 0.125 s): mean 0.0045 U, max 0.020 U
    row = run_cavity(1, 40)
    assert row["fluid"] == 1600
    assert row["mean"] <= 0.006, row["mean"]
    assert row["max"] <= 0.025, row["max"]


@pytest.mark.slow
def test_cavity_re100_goal():
    # the issue-3 goal at 50 x 50 (measured with delta-SPH: 0.0131 U; 30 x 30: 0.0195 U)
    row = run_cavity(100, 50, t_end=10.0)
    assert row["mean"] <= GOALS[100], row["mean"]
