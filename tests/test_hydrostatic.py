"""Hydrostatic tank (Adami, Hu & Adams 2012): pressure vs depth within 2 % of rho g (H - y)
away from the free surface, and no particle through a wall over > 10 sound-crossing times."""
import pytest

from quanta_jax.driver.run import run
from quanta_jax.validation.hydrostatic import GOAL, hydrostatic_errors, hydrostatic_scene


def _check(dx):
    e = hydrostatic_errors(run(hydrostatic_scene(dx), progress=False, log=None))
    assert e["sound_crossings"] >= 10
    assert e["penetrations"] == 0
    assert e["time_averaged_bin_error"] <= GOAL, e


def test_hydrostatic_coarse():
    _check(0.05)


@pytest.mark.slow
def test_hydrostatic_full():
    _check(0.02)
