"""Walled channels (``open_boundary.walls``): inflow and outflow between no-slip walls that
run through both buffers, validated against plane Poiseuille flow
(``validation.channel_flow``)."""
import pytest

from quanta_jax.driver.run import run
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.field_types import SceneError
from quanta_jax.scenes.validate import validate
from quanta_jax.validation.channel_flow import (
    PRESSURE_GOAL,
    TIERS,
    channel_result,
)


def _run(tier):
    return channel_result(run(load_case("channel_flow").with_numerics(**TIERS[tier]),
                              progress=False, log=None))


def test_walled_channel_needs_closed_y_and_adami_walls():
    data = load_case("channel_flow").to_dict()
    data["domain"]["periodic"] = [False, True]
    with pytest.raises(SceneError, match="no periodic axis"):
        validate(type(load_case("channel_flow")).from_dict(data))
    data = load_case("channel_flow").to_dict()
    data["open_boundary"] |= {"walls": False, "parabolic": True}
    data["domain"]["periodic"] = [False, True]
    with pytest.raises(SceneError, match="parabolic inflow needs the channel walls"):
        validate(type(load_case("channel_flow")).from_dict(data))


def test_coarse_channel_keeps_its_fluid_and_approaches_poiseuille():
    """H / 10, to t = 12 s (~20 s): no fluid particle past a wall's first row or behind the
    inflow buffer in any frame; the coarse tier's own bounds (measured: mean speed 1.042 U,
    -dp/dx -7.6 % of 12 mu U / H^2; the full tier is held to the goals)."""
    r = _run("coarse")
    assert r["crossed_walls"] == 0 and r["behind_inflow"] == 0
    assert abs(r["mean_speed_over_U"] - 1) < 0.05, r["mean_speed_over_U"]
    assert abs(r["pressure_error"]) < 0.10, r["pressure_error"]


@pytest.mark.slow
def test_full_channel_pressure_drop_and_no_leak():
    """H / 20 to t = 18 s (~60 s): -dp/dx within 2 % of 12 mu U / H^2 (measured +1.55 %);
    the profile's 1 % goal is missed (2.5 %, docs/validation.md#walled-channel)."""
    r = _run("full")
    assert r["crossed_walls"] == 0 and r["behind_inflow"] == 0
    assert abs(r["pressure_error"]) <= PRESSURE_GOAL, r["pressure_error"]
