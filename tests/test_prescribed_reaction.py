"""A prescribed disc's force is the reaction of the discs it pushes: damping must not act
on it (it did: local damping added -alpha |F| sign(v) to a moving platen's load, so platen
loads read 1 + alpha too high and the energy budget missed alpha / (1 + alpha) of the work)."""
import numpy as np

from quanta_jax.driver.prepare import prepare
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid


def test_prescribed_disc_force_is_the_contact_reaction():
    scene = Scene(
        name="push", domain=SceneDomain((-0.1, -0.1), (0.1, 0.1)),
        effects=("linear_contact", "local_damping"), local_damping=0.7,
        solids=(Solid("rock", 2600.0, contact_modulus=1e9),),
        discs=(DiscGroup("platen", "rock", kind="prescribed", positions=((0.0, 0.0),),
                         radii=(0.01,), velocity=(0.1, 0.0)),
               DiscGroup("grain", "rock", positions=((0.0199, 0.0),),
                         radii=(0.01,))),
        numerics=Numerics(t_end=1e-6, output_times=(1e-6,), precision="float64"))
    f = np.asarray(prepare(scene).state.force)
    assert f[0, 0] < 0  # the grain pushes back
    # the grain is at rest, so it is not damped yet: forces equal and opposite
    np.testing.assert_allclose(f[0], -f[1], rtol=1e-12)
