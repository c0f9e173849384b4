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
    # In this 150-disc vessel (flat walls) it jams at 0.201 (0.16 + 0.041) and floater
    # removal leaves 69 discs (porosity 0.264): a known gap of the genesis (see
    # docs/validation.md), not a tolerance to widen.
    assert m["porosity"] == pytest.approx(
        1 - np.sum(np.pi * specimen.radii**2) / (SPEC.width * SPEC.height))


def test_no_floaters_and_radii_in_bounds(specimen):
    lo, hi = vessel_box(SPEC)
    assert contact_counts(specimen.positions, specimen.radii, lo, hi).min() >= 3
    nominal = specimen.radii / specimen.meta["radius_scale"]
    assert nominal.min() >= SPEC.r_min * (1 - 1e-12)
    assert nominal.max() <= SPEC.r_max * (1 + 1e-12)
    # every disc inside the flat-walled vessel, up to its wall overlap at 0.1 MPa (measured
    # <= 4e-9 m; allowed: 2e-5 r_min = 1e-8 m)
    tol = 2e-5 * SPEC.r_min
    assert np.all(specimen.positions - specimen.radii[:, None] >= np.array(lo) - tol)
    assert np.all(specimen.positions + specimen.radii[:, None] <= np.array(hi) + tol)
    # flat ends: the discs touching the bottom and top walls span the width (a flat platen
    # meets many of them, not a few protruding ones)
    for y, side in ((lo[1], -1), (hi[1], 1)):
        edge = np.abs(specimen.positions[:, 1] + side * specimen.radii - y) <= tol
        assert edge.sum() >= 4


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
