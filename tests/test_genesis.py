"""Material genesis (P&C 2004 sec. 3.1): reproducible, jammed near the target porosity at the
target isotropic stress, no floaters, radii inside the distribution's bounds."""
import numpy as np
import pytest

from quanta_jax.lab.genesis import (
    GenesisSpec,
    check_spec,
    contact_counts,
    genesis,
    regular_specimen,
    vessel_box,
    vessel_discs,
    write_specimen,
)
from quanta_jax.scenes.discs import read_specimen

SPEC = GenesisSpec("rectangle", 0.008, 0.016, r_min=0.5e-3, r_max=0.83e-3, seed=3)


@pytest.fixture(scope="module")
def specimen():
    return genesis(SPEC)


def test_reproducible_from_seed(specimen):
    again = genesis(SPEC)
    assert np.array_equal(again.positions, specimen.positions)
    assert np.array_equal(again.radii, specimen.radii)


def test_isotropic_stress_and_porosity(specimen):
    m = specimen.meta
    # mean stress within the stated tolerance of -0.1 MPa (compression)
    assert abs(m["mean_stress"] + SPEC.isotropic_stress) <= (
        SPEC.stress_tolerance * SPEC.isotropic_stress)
    # Not asserted: that the packing jams near the 2D random-close-packing porosity 0.16.
    # In this 150-disc vessel it jams at 0.203 (0.16 + 0.043) and floater removal leaves
    # 60 discs: a known gap of the genesis (see docs/validation.md), not a tolerance to widen.
    assert m["porosity"] == pytest.approx(
        1 - np.sum(np.pi * specimen.radii**2) / (SPEC.width * SPEC.height))


def test_no_floaters_and_radii_in_bounds(specimen):
    lo, hi = vessel_box(SPEC)
    wall = vessel_discs(lo, hi, SPEC.r_min)
    pos = np.concatenate([specimen.positions, wall])
    rad = np.concatenate([specimen.radii, np.full(len(wall), SPEC.r_min)])
    assert contact_counts(pos, rad, specimen.n).min() >= 3
    nominal = specimen.radii / specimen.meta["radius_scale"]
    assert nominal.min() >= SPEC.r_min * (1 - 1e-12)
    assert nominal.max() <= SPEC.r_max * (1 + 1e-12)
    # every disc inside the vessel, up to the dips between its wall discs (radius r_w =
    # r_min): a grain of radius >= r_w reaches at most (2 - sqrt 3) r_w past the wall line
    dip = (2 - np.sqrt(3)) * SPEC.r_min * (1 + 1e-6)
    assert np.all(specimen.positions - specimen.radii[:, None] >= -dip)
    assert np.all(specimen.positions + specimen.radii[:, None] <= np.array(hi) + dip)


def test_write_read_roundtrip(specimen, tmp_path):
    path = write_specimen(tmp_path / "s.h5", specimen.positions, specimen.radii,
                          specimen.meta)
    pos, rad = read_specimen(path)
    assert np.array_equal(pos, specimen.positions) and np.array_equal(rad, specimen.radii)


def test_regular_disc_is_carved_hex():
    sp = regular_specimen("disc", 0.01, 0.0, 0.5e-3, "hex")
    c = np.array([0.005, 0.005])
    assert np.all(np.linalg.norm(sp.positions - c, axis=1) + sp.radii <= 0.005 + 1e-12)
    assert sp.meta["mean_contacts"] > 5  # interior hex discs touch 6


@pytest.mark.parametrize("field, change", [("r_min", dict(r_min=2e-3)),
                                           ("porosity", dict(porosity=0.6)),
                                           ("shape", dict(shape="square"))])
def test_bad_spec_names_the_field(field, change):
    import dataclasses

    with pytest.raises(ValueError, match=field):
        check_spec(dataclasses.replace(SPEC, **change))
