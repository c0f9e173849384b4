import os
import tempfile

import pytest

from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain
from quanta_jax.scenes.validate import SceneError, validate

# `quanta run` keeps JAX's compilation cache in the user's cache folder: the tests keep
# theirs in a temporary one (inherited by the subprocesses they start)
os.environ.setdefault("QUANTA_JAX_CACHE", tempfile.mkdtemp(prefix="quanta_jax_test_cache_"))


def small_tank(**numerics):
    """A small still tank (1 x 0.5 m water, dx 0.05): cheap to build and run."""
    num = dict(dx=0.05, t_end=0.2, output_every=0.1)
    num.update(numerics)
    return Scene(
        name="small_tank",
        domain=SceneDomain(lo=(-0.2, -0.2), hi=(1.2, 1.0), periodic=(False, False)),
        materials=(Material("water", density=1000.0, sound_speed=20.0, viscosity=1e-3),),
        groups=(Group("water", "fluid", "water", ((0.0, 0.0), (1.0, 0.5))),
                Group("tank", "wall", "water", ((0.0, 0.0), (1.0, 0.7)),
                      frame=("left", "right", "bottom"))),
        effects=("continuity", "pressure", "viscosity", "body_force", "adami_walls"),
        body_force=(0.0, -9.81), numerics=Numerics(**num))


@pytest.fixture
def tank_scene():
    return small_tank()


def assert_refused(scene, field, hint):
    """``scene`` is refused before compute with an error naming ``field`` and ``hint``."""
    with pytest.raises(SceneError) as err:
        validate(scene)
    text = str(err.value)
    assert field in text, text
    assert hint in text, text
