"""Disc contacts on a neighbour list: a falling pile outgrows its pair buffer; the run loop
reallocates, carries the contacts' shear history into the new list and redoes the chunk,
and the result equals a run whose buffer was big enough from the start."""
import jax
import numpy as np

from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.run import run
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid


def pile_scene(capacity_multiplier):
    rng = np.random.default_rng(0)
    pts = [(0.012 + 0.021 * (k % 10) + 0.002 * rng.random(), 0.015 + 0.021 * (k // 10))
           for k in range(60)]
    radii = tuple(0.008 + 0.002 * rng.random(60))
    return Scene(
        name="pile", domain=SceneDomain((-0.05, -0.05), (0.3, 0.3)),
        effects=("linear_contact", "contact_dashpots", "body_force"),
        solids=(Solid("sand", 2650.0, contact_modulus=1e7, contact_stiffness_ratio=2.5,
                      friction=0.5, normal_damping=0.3, shear_damping=0.3),),
        discs=(DiscGroup("grains", "sand", positions=tuple(pts), radii=radii),
               DiscGroup("floor", "sand", kind="fixed", packing="square",
                         box=((-0.02, -0.02), (0.24, 0.0)), radius=0.01)),
        body_force=(0.0, -9.81),
        numerics=Numerics(t_end=0.12, output_every=0.02, precision="float64",
                          capacity_multiplier=capacity_multiplier))


def test_pile_overflows_reallocates_and_matches_a_big_buffer():
    with jax.enable_x64(True):
        tight = run(pile_scene(1.0), progress=False, log=None)
        assert tight.log["reallocations"] >= 1
        ref_sim = prepare(pile_scene(4.0))
        ref = run(ref_sim, progress=False, log=None)
        assert ref.log["reallocations"] == 0
        free = np.asarray(tight.state.kind) == 0
        # the grains have landed: friction history matters from here on
        assert np.asarray(tight.state.contacts.shear).any()
        np.testing.assert_allclose(np.asarray(tight.state.r)[free],
                                   np.asarray(ref.state.r)[free], rtol=0, atol=1e-9)
