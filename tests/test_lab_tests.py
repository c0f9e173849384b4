"""Virtual laboratory tests (Lac du Bonnet micro-parameters): rate-insensitive modulus and a
physical Poisson ratio on a bonded hex rectangle (a genesis rectangle this small, ~70 discs
after floater removal, is a loose network: nu = 2.1 measured), a Brazilian test of a small
genesis disc past its peak with a closed energy budget, and flat platens (walls) that never
let a disc through at the fastest platen speed allowed."""
import dataclasses

import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.genesis import GenesisSpec, genesis, regular_specimen
from quanta_jax.lab.virtual_tests import (
    Loading,
    brazilian,
    load_specimen_test,
    max_platen_speed,
    platen_scene,
    uniaxial_compression,
)
from quanta_jax.validation.lac_du_bonnet import LAC_DU_BONNET, RADIUS_RATIO


def _spec(shape, width, height, r_min):
    return GenesisSpec(shape, width, height, r_min=r_min, r_max=RADIUS_RATIO * r_min, seed=2)


@pytest.fixture(scope="module")
def rectangle():
    return regular_specimen("rectangle", 0.01, 0.02, 0.5e-3, "hex")  # 209 discs


@pytest.fixture(scope="module")
def disc():
    return genesis(_spec("disc", 0.012, 0.0, 0.45e-3))


def test_modulus_is_rate_insensitive_and_nu_physical(rectangle):
    e = {}
    for v in (0.4, 0.8):
        r = uniaxial_compression(rectangle.positions, rectangle.radii, LAC_DU_BONNET,
                                 Loading(platen_speed=v))
        e[v] = r.youngs_modulus
        assert 0.0 < r.poisson_ratio < 0.5  # isotropic elastic solid in 2D plane stress
        assert r.ucs > 0 and sum(r.cracks_final) > 0
    assert abs(e[0.8] / e[0.4] - 1) <= 0.02


def test_brazilian_past_peak_energy_closes(disc):
    r = brazilian(disc.positions, disc.radii, LAC_DU_BONNET,
                  Loading(platen_speed=0.2, post_peak=0.5))
    c = r.curve
    assert np.all(np.isfinite(c.load)) and np.all(np.isfinite(c.energy_residual))
    assert c.load[np.argmax(c.load):].min() < 0.5 * r.peak_load
    # kinetic + strain + damping/friction/breakage losses = platen work, within 2 %
    assert r.energy_closure <= 0.02
    assert r.tensile_strength == pytest.approx(
        2 * r.peak_load / (np.pi * r.info["width"] * r.info["thickness"]))


def test_no_disc_passes_a_platen_at_the_speed_limit(rectangle):
    sim = prepare(platen_scene(rectangle.positions, rectangle.radii, LAC_DU_BONNET,
                               Loading(), "probe"))
    v_max = 0.999 * max_platen_speed(sim)
    curve, _ = load_specimen_test(rectangle.positions, rectangle.radii, LAC_DU_BONNET,
                                  Loading(platen_speed=v_max, max_strain=0.04),
                                  "fast", gauge_fraction=0.5)
    assert curve.platen_strain[-1] >= 0.04
    assert curve.escaped.max() == 0  # no disc centre beyond a platen's line
    # the flat platens stay on the surface: deepest disc-wall overlap 0.094 R measured
    assert curve.platen_overlap.max() < 0.2


def test_faster_platens_are_refused(rectangle):
    sim = prepare(platen_scene(rectangle.positions, rectangle.radii, LAC_DU_BONNET,
                               Loading(), "probe"))
    too_fast = dataclasses.replace(Loading(), platen_speed=1.01 * max_platen_speed(sim))
    with pytest.raises(ValueError, match="platen_speed"):
        uniaxial_compression(rectangle.positions, rectangle.radii, LAC_DU_BONNET, too_fast)
