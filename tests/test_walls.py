"""Flat walls (effect 'wall_contacts', ``physics.bpm.wall_contact``): the contact law against
its definition, a disc bouncing off a moving wall (rebound speed and a closed energy budget
including the wall's work), the effect traced only when listed, and bad [[walls]] refused
with the field and the fix."""
import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.compose.disc_step import energy_budget
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.physics.bpm.wall_contact import wall_contact_forces, wall_stiffness
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid, Wall
from quanta_jax.validation.cantilever import cantilever_scene
from tests.conftest import assert_refused
from tests.test_effect_pruning import traced_scopes

R, E_C, RHO = 0.01, 1e9, 2600.0


@pytest.fixture(autouse=True)
def float64():
    with jax.enable_x64(True):
        yield


def _law(rel, v, omega, shear, friction=0.5, dt=1e-6):
    stiff = wall_stiffness(jnp.array([E_C]), jnp.array([2.0]), 1.0)
    return wall_contact_forces(jnp.asarray(rel)[:, None, :], jnp.asarray(v),
                               jnp.asarray(omega), jnp.full(len(v), R),
                               jnp.array([[0.0, 1.0]]), jnp.zeros((1, 2)), shear, stiff,
                               jnp.array([friction]), dt)


def test_wall_law_stiffness_no_tension_coulomb_cap():
    kn, ks = wall_stiffness(E_C, 2.0, 1.0)
    assert kn == pytest.approx(2 * E_C)  # PFC ball-facet: k_n = A E / L = 2 R t E / R
    # overlapping by 1e-6 and sliding fast along +x; apart by 1e-6
    rel = [[0.0, R - 1e-6], [0.0, R + 1e-6]]
    f, torque, shear, touching, (strain, loss, overlap) = _law(
        rel, [[10.0, 0.0], [10.0, 0.0]], [0.0, 0.0], jnp.zeros((2, 1)))
    fn = kn * 1e-6
    assert touching[:, 0].tolist() == [True, False]
    # pushed out along +n, friction opposes the sliding (-x), capped at mu F_n
    np.testing.assert_allclose(f[0, 0], [-0.5 * fn, fn], rtol=1e-9)
    np.testing.assert_allclose(f[1, 0], [0.0, 0.0])
    # contact point below the centre: a -x force there spins the disc clockwise (it starts
    # to roll toward +x)
    np.testing.assert_allclose(torque[0, 0], -R * 0.5 * fn, rtol=1e-9)
    np.testing.assert_allclose(strain[0, 0], 0.5 * kn * 1e-12 + (0.5 * fn) ** 2 / (2 * ks),
                               rtol=1e-9)  # the overlap R - (R - 1e-6) is exact to ~1e-10
    assert float(loss[0, 0]) > 0 and float(overlap[0, 0]) == pytest.approx(1e-6)


def test_wall_normal_force_is_minus_energy_gradient_and_frictionless_has_no_shear():
    def energy(y):
        return _law([[0.0, y]], [[0.0, 0.0]], [0.0], jnp.zeros((1, 1)))[4][0][0, 0]

    y = R - 3e-6
    f = _law([[0.0, y]], [[0.0, 0.0]], [0.0], jnp.zeros((1, 1)))[0]
    assert float(f[0, 0, 1]) == pytest.approx(-float(jax.grad(energy)(y)), rel=1e-10)

    def shear_force(x, friction):
        return _law([[0.0, y]], [[x / 1e-6, 0.0]], [0.0], jnp.zeros((1, 1)), friction)[0][0, 0, 0]

    # sticking: tangent stiffness k_s; frictionless: exactly 0 (no spurious clip derivative)
    assert float(jax.grad(shear_force)(0.0, 0.5)) == pytest.approx(-E_C, rel=1e-12)
    assert float(jax.grad(shear_force)(0.0, 0.0)) == 0.0


def bounce_scene(wall_speed=1.0, slide=0.3, friction=0.5, gap=1e-4):
    mass = RHO * math.pi * R**2
    t_c = math.pi * math.sqrt(mass / (2 * E_C))
    t_end = gap / wall_speed + 3 * t_c
    return Scene(
        name="bounce", domain=SceneDomain((-0.1, -0.1), (0.1, 0.1)),
        effects=("wall_contacts",),
        solids=(Solid("rock", RHO, contact_modulus=E_C, contact_stiffness_ratio=2.5,
                      friction=friction),),
        discs=(DiscGroup("disc", "rock", positions=((0.0, R + gap),), radii=(R,),
                         velocity=(slide, 0.0)),),
        walls=(Wall("floor", (0.0, 0.0), (0.0, 1.0), "rock", (0.0, wall_speed)),),
        numerics=Numerics(t_end=t_end, output_times=(t_end,), dt=t_c / 200,  # 200 steps/contact
                          precision="float64"))


def test_disc_bounces_off_a_moving_wall_and_the_budget_closes():
    """An infinitely heavy wall at V hits a disc at rest: the disc leaves at 2 V (linear
    spring, no dashpot); with friction it picks up spin; kinetic + strain + friction loss =
    the wall's work, which is 2 m V^2 for the normal part."""
    sim = prepare(bounce_scene())
    mass = float(sim.state.mass[0])

    def observe(s, n, p):
        b = energy_budget(sim.model, s, n, p)
        return {"total": b["total"], "work": b["external_work"], "friction": b["friction"],
                "vy": s.v[0, 1], "omega": s.omega[0], "reaction": s.walls.force[0, 1],
                "force": s.force[0, 1]}

    _, _, obs = rollout(sim, sim.n_steps, observe)
    assert float(obs["vy"][-1]) == pytest.approx(2.0, rel=1e-3)
    assert abs(float(obs["omega"][-1])) > 0 and float(obs["friction"][-1]) > 0
    # the wall's reaction is minus the force on the disc at every step
    np.testing.assert_allclose(obs["reaction"], -obs["force"], rtol=1e-12, atol=1e-9)
    work = float(obs["work"][-1])
    assert work == pytest.approx(2 * mass * 1.0**2, rel=2e-3)
    drift = np.max(np.abs(obs["total"] - float(sim.budget(sim.state, sim.nbrs,
                                                          sim.params)["total"])))
    assert drift < 1e-3 * work, f"budget residual {drift / work:.2e} of the wall work"


def test_wall_contacts_traced_only_when_listed():
    assert "wall_contacts" in traced_scopes(prepare(bounce_scene()))
    assert "wall_contacts" not in traced_scopes(prepare(cantilever_scene(rows=2)))


BASE = bounce_scene()


def _wall(**kw):
    return BASE.replace(walls=(dataclasses.replace(BASE.walls[0], **kw),))


CASES = {
    "walls without the effect": (BASE.replace(effects=("linear_contact",)), "effects",
                                 "'wall_contacts' is not in effects"),
    "effect without walls": (BASE.replace(walls=()), "walls", "no [[walls]]"),
    "normal not unit": (_wall(normal=(0.0, 2.0)), "walls[0] (floor).normal",
                        "divide it by its length"),
    "unknown material": (_wall(material="rok"), "walls[0] (floor).material", "rock"),
    "disc deep in the wall": (_wall(point=(0.0, 0.0195)), "walls[0] (floor).point",
                              "move the wall"),
    "wall too fast": (_wall(velocity=(0.0, 1e5)), "walls[0] (floor).velocity",
                      "lower the speed"),
    "duplicate names": (BASE.replace(walls=BASE.walls * 2), "walls", "unique"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_invalid_walls_name_field_and_fix(name):
    assert_refused(*CASES[name])


def test_wall_scene_toml_round_trip():
    assert Scene.from_toml(BASE.to_toml()) == BASE
