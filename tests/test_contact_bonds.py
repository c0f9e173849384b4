"""Contact bonds: the contact springs carry tension until the normal strength is reached,
then the pair falls back to the no-tension contact law; a bonded pair in compression is
not counted twice (bond springs replace the contact springs)."""
import jax
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.scenes.model import DiscGroup, Numerics, PointLoad, Scene, SceneDomain, Solid

R, E_C, STRENGTH = 1e-3, 1e8, 50.0  # K_n = E_c t = 1e8 N/m for equal discs


def pair_scene(force, ramp):
    return Scene(
        name="bonded_pair", domain=SceneDomain((-0.01, -0.01), (0.01, 0.01)),
        effects=("linear_contact", "contact_bonds", "point_loads", "viscous_damping"),
        solids=(Solid("rock", 2650.0, contact_modulus=E_C, contact_stiffness_ratio=2.5,
                      contact_bond_normal_strength=STRENGTH,
                      contact_bond_shear_strength=STRENGTH),),
        discs=(DiscGroup("a", "rock", positions=((-R, 0.0),), radii=(R,)),
               DiscGroup("b", "rock", positions=((R, 0.0),), radii=(R,))),
        loads=(PointLoad("pull_a", "a", force=(-force, 0.0)),
               PointLoad("pull_b", "b", force=(force, 0.0))),
        load_ramp=ramp, viscous_damping=2e4,
        numerics=Numerics(t_end=1.0, output_every=1.0, precision="float64"))


@pytest.fixture(autouse=True)
def float64():
    with jax.enable_x64(True):
        yield


def separation(sim, steps):
    end, _, obs = rollout(sim, steps, lambda s, n, p: {
        "gap": s.r[1, 0] - s.r[0, 0] - 2 * R, "intact": s.bonds.intact[0],
        "t": s.t})
    return end, obs


def test_bond_carries_tension_then_breaks_in_tension():
    sim = prepare(pair_scene(force=2 * STRENGTH, ramp=2e-3))
    end, obs = separation(sim, int(3e-3 / sim.dt))
    broke = np.argmin(obs["intact"])
    assert not obs["intact"][-1] and int(end.bonds.broken_mode[0]) == 1  # tension
    # just before breaking the bond stretch carries the strength: K_n * gap ~ strength
    assert E_C * obs["gap"][broke - 1] == pytest.approx(STRENGTH, rel=0.05)
    assert obs["gap"][-1] > 10 * STRENGTH / E_C  # afterwards nothing holds them


def test_bonded_pair_in_compression_has_single_stiffness():
    sim = prepare(pair_scene(force=-20.0, ramp=1e-3))
    _, obs = separation(sim, int(4e-3 / sim.dt))
    assert obs["intact"][-1]
    np.testing.assert_allclose(-obs["gap"][-1], 20.0 / E_C, rtol=0.01)
