"""Hard case: a light solid (s = rho_s / rho_f = 0.5) floating at a free surface stays at its
equilibrium draft without its heave jitter growing (``quanta validate floating``; the
bundled ``floating_cylinder``, R / dx = 5, float32)."""
import pytest

from quanta_jax.validation.floating import DRAFT_GOAL, GROWTH_GOAL, TIERS, WINDOW, heave


@pytest.fixture(scope="module")
def coarse():
    """Four heave periods from rest at equilibrium, amplitudes over the first and last two."""
    return heave(TIERS["coarse"], 0.0, window=2)


def test_floating_disc_keeps_its_draft(coarse):
    """The mean centre height within 0.05 R of the still-water level h0 (measured +0.022 R;
    the run takes 32 s)."""
    assert coarse["finite"]
    assert abs(coarse["draft_error"]) < DRAFT_GOAL


def test_floating_disc_heave_does_not_grow(coarse):
    """The oscillation the start excites (the fluid force builds up over a few acoustic
    periods) rings down: last two periods <= first two (measured 0.40).  No period check:
    with nu = 0.003 the heave is damped within a few periods (module docstring)."""
    assert coarse["amp_last"] <= GROWTH_GOAL * coarse["amp_first"]


@pytest.mark.slow
def test_floating_disc_no_growth_over_50_periods():
    """Full tier (390 s): 50 periods from rest at equilibrium; the amplitude over the last 5
    periods <= that over the first 5 (measured 0.0006 R vs 0.0142 R, ratio 0.044), draft
    within 0.05 R (measured +0.014 R)."""
    h = heave(TIERS["full"], 0.0, window=WINDOW)
    assert h["finite"]
    assert abs(h["draft_error"]) < DRAFT_GOAL
    assert h["amp_last"] <= GROWTH_GOAL * h["amp_first"]
