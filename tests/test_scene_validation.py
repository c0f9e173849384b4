"""Bad input: every invalid scene is refused before compute with an error naming the field."""
import dataclasses
import math
from pathlib import Path

import pytest

from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.model import Scene, SceneFormatError
from quanta_jax.scenes.validate import SceneError, validate
from tests.conftest import assert_refused, small_tank


def _mat(scene, **kw):
    return scene.replace(materials=(dataclasses.replace(scene.materials[0], **kw),))


def _group(scene, i, **kw):
    gs = list(scene.groups)
    gs[i] = dataclasses.replace(gs[i], **kw)
    return scene.replace(groups=tuple(gs))


BASE = small_tank()
LOCK = load_case("lock_exchange").with_numerics(dx=0.0125)
CASES = {
    "two fluids with the single-fluid pressure": (
        LOCK.replace(effects=("multiphase_continuity", "pressure", "body_force", "adami_walls")),
        "effects[1]", "replace it by 'multiphase_pressure'"),
    "two fluids with the single-fluid continuity": (
        LOCK.replace(effects=("continuity", "multiphase_pressure", "body_force", "adami_walls")),
        "effects[0]", "replace it by 'multiphase_continuity'"),
    "both pressure forms": (BASE.replace(effects=BASE.effects + ("multiphase_pressure",)),
                            "effects[1]", "keep one"),
    "unknown effect": (BASE.replace(effects=BASE.effects[:-1] + ("viscocity", "adami_walls")),
                       "effects[4]", "viscosity"),
    "negative density": (_mat(BASE, density=-1000.0), "density", "> 0"),
    "zero sound speed": (_mat(BASE, sound_speed=0.0), "sound_speed", "> 0"),
    "negative viscosity": (_mat(BASE, viscosity=-1.0), "viscosity", ">= 0"),
    "unknown eos": (_mat(BASE, eos="taitt"), "eos", "tait"),
    "dt above stable limit": (BASE.with_numerics(dt=0.01), "numerics.dt", "stable limit"),
    "particles outside domain": (BASE.replace(domain=dataclasses.replace(
        BASE.domain, hi=(0.9, 1.0))), "groups[0] (water)", "outside the domain"),
    "empty group": (_group(BASE, 0, box=((0.0, 0.0), (1.0, 0.0))), "groups[0] (water).box",
                    "must exceed"),
    "box not a multiple of dx": (_group(BASE, 0, box=((0.0, 0.0), (1.0, 0.52))),
                                 "groups[0] (water).box", "multiple of dx"),
    "group spacing without per-particle h": (_group(BASE, 0, spacing=0.1),
                                             "groups[0] (water).spacing",
                                             "smoothing_length_evolution"),
    "periodic axis too short": (BASE.replace(domain=dataclasses.replace(
        BASE.domain, lo=(0.0, -0.2), hi=(0.25, 1.0), periodic=(True, False)),
        groups=(dataclasses.replace(BASE.groups[0], box=((0.0, 0.0), (0.25, 0.5))),
                dataclasses.replace(BASE.groups[1], box=((0.0, 0.0), (0.25, 0.7)),
                                    frame=("bottom",)))), "domain.periodic", "3 kernel cutoffs"),
    "unknown kernel": (BASE.with_numerics(kernel="cubic"), "numerics.kernel", "cubic_spline"),
    "unknown material": (_group(BASE, 0, material="watr"), "material", "water"),
    "walls without wall model": (BASE.replace(effects=("continuity", "pressure", "viscosity",
                                                       "body_force")), "effects", "wall model"),
    "body force set but not listed": (BASE.replace(effects=("continuity", "pressure",
                                                            "viscosity", "adami_walls")),
                                      "effects", "body_force"),
    "viscosity listed but zero": (_mat(BASE, viscosity=0.0), "effects", "viscosity = 0"),
    "overlapping groups": (_group(BASE, 1, frame=None), "groups[1] (tank)", "coincide"),
    "too few wall layers": (_group(BASE, 1, layers=1), "layers", "fewer"),
    "bad precision": (BASE.with_numerics(precision="float16"), "numerics.precision", "float32"),
    "unknown neighbour search": (BASE.with_numerics(neighbour_search="verlet"),
                                 "numerics.neighbour_search", "half_stencil"),
    "output interval beyond end": (BASE.with_numerics(output_every=5.0),
                                   "numerics.output_every", "t_end"),
    "missing effect dependency": (BASE.replace(effects=("continuity", "viscosity", "body_force",
                                                        "adami_walls")), "effects[3]",
                                  "needs 'pressure'"),
    # types and shapes (scenes.field_types), before any rule that computes with them
    "infinite end time": (BASE.with_numerics(t_end=math.inf), "numerics.t_end", "finite"),
    "spacing as a string": (BASE.with_numerics(dx="0.04"), "numerics.dx", "without quotes"),
    "boolean for a number": (BASE.with_numerics(output_every=True), "numerics.output_every",
                             "boolean"),
    "body force of three components": (BASE.replace(body_force=(0.0, -9.81, 0.0)),
                                       "body_force", "[x, y]"),
    "NaN in the body force": (BASE.replace(body_force=(0.0, math.nan)), "body_force", "NaN"),
    "NaN density": (_mat(BASE, density=math.nan), "materials[0] (water).density", "NaN"),
    "wall layers as a float": (_group(BASE, 1, layers=3.0), "groups[1] (tank).layers",
                               "whole number"),
    "box of one corner": (_group(BASE, 0, box=((0.0, 0.0),)), "groups[0] (water).box",
                          "[[x0, y0], [x1, y1]]"),
    "effects as one string": (BASE.replace(effects="continuity"), "effects", "list of names"),
    # bounds the fuzzer found missing (tests/test_scene_fuzz.py)
    "an end time of 1e30 s": (BASE.with_numerics(t_end=1e30, output_every=1e29),
                              "numerics.t_end", "steps of dt"),
    "a frame every nanosecond": (BASE.with_numerics(output_every=1e-9),
                                 "numerics.output_every", "write frames less often"),
    "a pair buffer 1e30 times too big": (BASE.with_numerics(capacity_multiplier=1e30),
                                         "numerics.capacity_multiplier", "[1, 10]"),
    "a skin of five smoothing lengths": (BASE.with_numerics(skin=5.0), "numerics.skin",
                                         "never interact"),
    # size (scenes.size): refused before any particle is placed
    "a trillion particles": (BASE.with_numerics(dx=1e-6), "numerics.dx", "GiB of memory"),
    "a domain of 1e30 m": (BASE.replace(domain=dataclasses.replace(BASE.domain,
                                                                   hi=(1.2, 1e30))),
                           "domain", "cells of the neighbour search"),
}

SOD = Scene.load(Path(__file__).parents[1] / "quanta_jax/scenes/cases/sod_shock_tube.toml")
GAS_CASES = {
    "gas with a sound speed": (_mat(SOD, sound_speed=1.0), "sound_speed", "drop sound_speed"),
    "gas gamma <= 1": (_mat(SOD, gas_gamma=1.0), "gas_gamma", "> 1"),
    "gas group without pressure": (_group(SOD, 0, pressure=None), "groups[0] (left).pressure",
                                   "initial pressure > 0"),
    "liquid group with pressure": (_group(BASE, 0, pressure=1e5), "groups[0] (water).pressure",
                                   "only for groups of an ideal gas"),
    "energy equation without gas": (BASE.replace(effects=BASE.effects + ("energy_equation",)),
                                    "effects", "for gases"),
    "energy equation without pressure force": (SOD.replace(effects=(
        "multiphase_continuity", "energy_equation")), "effects", "needs a pressure force"),
    "artificial heat without energy equation": (SOD.replace(effects=(
        "multiphase_continuity", "multiphase_pressure", "artificial_heat_fulk1994")),
        "effects[2]", "needs 'energy_equation'"),
    "artificial heat coefficients zero": (SOD.replace(artificial_heat=(0.0, 0.0)),
                                          "artificial_heat", "g1 = g2 = 0"),
    "two artificial heat forms": (SOD.replace(effects=SOD.effects + (
        "artificial_heat_fulk1994",)), "effects", "one artificial heat form"),
    "two pressure forms": (SOD.replace(effects=SOD.effects + ("pressure",)), "effects",
                           "choose one form"),
}
CASES.update(GAS_CASES)


def test_sod_case_is_valid():
    validate(SOD)


@pytest.mark.parametrize("name", list(CASES))
def test_invalid_scene_names_field_and_fix(name):
    assert_refused(*CASES[name])


def test_valid_scene_passes():
    validate(BASE)


def test_toml_round_trip_and_unknown_key():
    text = BASE.to_toml()
    assert Scene.from_toml(text) == BASE
    with pytest.raises(SceneFormatError, match="numerics.dxx: unknown key. Did you mean 'dx'"):
        Scene.from_toml(text.replace("dx = 0.05", "dxx = 0.05"))
    with pytest.raises(SceneFormatError, match="required key is missing"):
        Scene.from_toml(text.replace('name = "small_tank"', ""))


def test_all_problems_reported_at_once():
    bad = _mat(BASE, density=-1.0, sound_speed=-1.0)
    with pytest.raises(SceneError) as err:
        validate(bad)
    assert len(err.value.problems) >= 2


def test_bundled_cases_are_valid():
    from quanta_jax.scenes.cases import case_names, load_case

    for name in case_names():
        validate(load_case(name))


FLOAT = load_case("floating_cylinder")


def test_a_disc_may_not_cut_into_a_wall_nor_displace_all_the_fluid():
    disc = FLOAT.discs[0]
    in_wall = FLOAT.replace(discs=(dataclasses.replace(disc, positions=((0.0, 0.2),)),))
    assert_refused(in_wall, "discs[0] (float)", "cuts into the wall group groups[1] (tank)")
    small = _group(FLOAT, 0, box=((0.32, 0.22), (0.48, 0.38)))
    assert_refused(small, "groups[0] (water)", "the discs displace all 64 of its particles")


def test_types_are_checked_when_a_scene_file_is_read():
    text = BASE.to_toml().replace("dx = 0.05", 'dx = "0.05"')
    with pytest.raises(SceneError, match=r"numerics.dx: must be a number, got the string"):
        Scene.from_toml(text)


def test_a_huge_scene_is_refused_at_once_and_a_limit_can_be_raised():
    # counted from the geometry: placing the particles would ask for 5 TiB
    with pytest.raises(SceneError, match="720,020,520,054 particles"):
        validate(load_case("dam_break").with_numerics(dx=1e-6))
    with pytest.raises(SceneError, match="above the limit of 0.5 GiB"):
        validate(BASE, max_memory=0.5 * 2**30)
    validate(BASE, max_memory=2 * 2**30)
