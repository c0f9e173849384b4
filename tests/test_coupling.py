"""BPM-SPH coupling: the pair laws, the rigid dummy kinematics, scene checks, what the
coupled step traces, and the coarse tier of the buoyancy / added-mass validation
(``quanta validate coupling``; float32)."""
import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.physics.coupling.dummy_particles import body_loads, dummy_kinematics
from quanta_jax.physics.coupling.momentum_exchange import momentum_exchange_forces
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.coupled import potential_flow_velocity
from quanta_jax.scenes.validate import SceneError, validate
from quanta_jax.validation.coupling import buoyancy, released_acceleration, submerged_scene
from tests.test_effect_pruning import traced_scopes

DISP = lambda a, b: a - b  # noqa: E731


def _me(v_s, inv_m_b, dist=0.105, k=1e5, dt=1e-3):
    r_s = jnp.array([[dist, 0.0]])
    return momentum_exchange_forces(
        r_s, jnp.asarray(v_s, float).reshape(1, 2), jnp.array([0.4]), jnp.array([True]),
        jnp.zeros((1, 2)), jnp.zeros((1, 2)), jnp.array([inv_m_b]), jnp.array([0.1]), 0.01,
        k, dt, DISP)


@pytest.fixture(autouse=True)
def _float64_for_the_pair_laws(request):
    """The unit tests of the pair laws compare to 1e-12: float64 for them only."""
    if not request.node.name.startswith(("test_momentum_exchange", "test_dummies")):
        yield
        return
    with jax.enable_x64(True):
        yield


def test_momentum_exchange_stops_the_approach_in_one_step():
    """Against a fixed disc the impulse dt f_n / m_s cancels the approach speed exactly."""
    on_fluid, on_disc = _me([-2.0, 0.3], 0.0)
    dv = 1e-3 * on_fluid[0] / 0.4
    np.testing.assert_allclose(dv, [2.0, 0.0], rtol=1e-12)
    np.testing.assert_allclose(on_disc[0], -on_fluid[0], rtol=1e-12)


def test_momentum_exchange_is_a_plastic_collision_between_free_bodies():
    """Equal and opposite; both end with the same normal velocity (m_b = 2 m_s)."""
    on_fluid, on_disc = _me([-2.0, 0.0], 1.0 / 0.8)
    v_s = float(-2.0 + 1e-3 * on_fluid[0, 0] / 0.4)
    v_b = float(1e-3 * on_disc[0, 0] / 0.8)
    assert v_s == pytest.approx(v_b, rel=1e-12)
    assert 0.4 * v_s + 0.8 * v_b == pytest.approx(0.4 * -2.0, rel=1e-12)


def test_momentum_exchange_penalty_spring_at_rest_and_no_force_apart():
    on_fluid, _ = _me([0.0, 0.0], 0.0, dist=0.105, k=1e5)
    assert float(on_fluid[0, 0]) == pytest.approx(1e5 * 0.005, rel=1e-9)
    on_fluid, _ = _me([0.0, 0.0], 0.0, dist=0.111)
    assert float(jnp.abs(on_fluid).sum()) == 0.0
    on_fluid, _ = _me([5.0, 0.0], 0.0, dist=0.105, k=0.0)  # separating: no pull
    assert float(jnp.abs(on_fluid).sum()) == 0.0


def test_dummies_move_rigidly_and_loads_give_force_and_torque():
    offset = jnp.array([[0.1, 0.0], [0.0, 0.2]])
    owner = jnp.array([0, 0])
    theta, omega, alpha = 0.3, 2.0, 5.0
    r, v, a = dummy_kinematics(owner, offset, jnp.array([[1.0, 2.0]]), jnp.array([theta]),
                               jnp.array([[0.5, 0.0]]), jnp.array([omega]),
                               jnp.array([[0.0, -1.0]]), jnp.array([alpha]))
    arm0 = 0.1 * np.array([math.cos(theta), math.sin(theta)])
    np.testing.assert_allclose(r[0], [1.0 + arm0[0], 2.0 + arm0[1]], rtol=1e-12)
    # v = v_b + omega x arm, a = a_b + alpha x arm - omega^2 arm
    np.testing.assert_allclose(v[0], [0.5 - omega * arm0[1], omega * arm0[0]], rtol=1e-12)
    np.testing.assert_allclose(a[0], [-alpha * arm0[1] - omega**2 * arm0[0],
                                      -1.0 + alpha * arm0[0] - omega**2 * arm0[1]],
                               rtol=1e-12)
    f, t = body_loads(owner, r - jnp.array([1.0, 2.0]), jnp.array([[0.0, 1.0], [1.0, 0.0]]), 1)
    np.testing.assert_allclose(f[0], [1.0, 1.0])
    arm1 = 0.2 * np.array([-math.sin(theta), math.cos(theta)])
    assert float(t[0]) == pytest.approx(arm0[0] * 1.0 - arm1[1] * 1.0, rel=1e-12)


def test_coupled_scene_errors_name_the_field_and_fix():
    sc = load_case("submerged_cylinder")
    with pytest.raises(SceneError, match="coupling effect.*dummy_particle_coupling"):
        validate(sc.replace(effects=tuple(e for e in sc.effects
                                          if e != "dummy_particle_coupling")))
    with pytest.raises(SceneError, match="add 'adami_walls'"):
        validate(sc.replace(effects=("continuity", "pressure", "body_force",
                                     "repulsive_walls", "dummy_particle_coupling"),
                            wall_repulsion=1.0))
    with pytest.raises(SceneError, match="coupling_stiffness"):
        validate(sc.replace(effects=sc.effects[:-1] + ("momentum_exchange_coupling",),
                            coupling_stiffness=-1.0))
    tank = load_case("hydrostatic_tank")
    flowing = dataclasses.replace(tank.groups[0], flow_past_discs=True, hydrostatic=False)
    with pytest.raises(SceneError, match=r"groups\[0\].*flow_past_discs.*add the discs"):
        validate(tank.replace(groups=(flowing,) + tank.groups[1:]))
    # free slip acts through the dummies: refused with momentum exchange or without discs
    gas = load_case("gas_cylinder")
    with pytest.raises(SceneError, match="'free_slip_bodies'.*'dummy_particle_coupling'"):
        validate(gas.replace(effects=tuple(
            "momentum_exchange_coupling" if e == "dummy_particle_coupling" else e
            for e in gas.effects)))
    with pytest.raises(SceneError, match="'free_slip_bodies'.*needs \\[\\[discs\\]\\]"):
        validate(tank.replace(effects=tank.effects + ("artificial_viscosity",
                                                      "free_slip_bodies")))


def test_potential_flow_start_has_no_normal_velocity_on_the_disc():
    """The flow_past_discs start (circle theorem): zero normal velocity on a fixed disc's
    surface, 2 U sin(theta) along it, and the far field U; a moving disc's surface moves
    the fluid with it."""
    c, a, u = np.array([0.35, 0.5]), 0.1, np.array([927.9, 100.0])
    theta = np.linspace(0.0, 2 * np.pi, 13)
    normal = np.stack([np.cos(theta), np.sin(theta)], 1)
    v = potential_flow_velocity(c + a * normal, u, [c], [a])
    np.testing.assert_allclose((v * normal).sum(1), 0.0, atol=1e-9)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], 1)
    np.testing.assert_allclose((v * tangent).sum(1), 2 * (u[1] * np.cos(theta)
                                                          - u[0] * np.sin(theta)), rtol=1e-9)
    far = potential_flow_velocity(np.array([[1e4, 3e4]]), u, [c], [a])
    np.testing.assert_allclose(far[0], u, rtol=1e-6)
    # a disc moving at V through still fluid: the surface moves the fluid at V . n, the
    # far field stays at rest, and the slip along the surface is that of the stream -V
    vd = np.array([927.9, 0.0])
    v = potential_flow_velocity(c + a * normal, (0.0, 0.0), [c], [a], [vd])
    np.testing.assert_allclose((v * normal).sum(1), normal @ vd, atol=1e-9)
    np.testing.assert_allclose(((v - vd) * tangent).sum(1), 2 * vd[0] * np.sin(theta),
                               atol=1e-9)
    far = potential_flow_velocity(np.array([[1e4, 3e4]]), (0.0, 0.0), [c], [a], [vd])
    assert np.abs(far).max() < 1e-3


def test_no_gas_particle_starts_within_the_repulsive_barrier():
    """With a repulsive barrier a fluid particle must not start within its range r0 of a
    dummy (fluid_clearance): at D / dx = 30 the lattice put one at 0.75 r0 of the gas
    cylinder's surface row, where the force is 28 D / r, and the run blew up in two steps."""
    from quanta_jax.validation.gas_cylinder import steady_gas_cylinder_scene

    sc = steady_gas_cylinder_scene(1 / 150)
    s = prepare(sc).state.fluid
    kind, r = np.asarray(s.kind), np.asarray(s.r, float)
    gas = kind == 0  # (spare particles are parked far outside the domain)
    gas &= np.linalg.norm(r - np.asarray(sc.discs[0].positions[0]), axis=1) < 0.2
    dummies = r[kind != 0]
    gap = np.linalg.norm(r[gas][:, None] - dummies[None], axis=-1).min()
    assert gap >= 0.999 * sc.wall_repulsion_range * sc.numerics.dx


def test_barrier_held_by_walls_and_fixed_discs_not_by_free_one_dummy_discs():
    """``repels`` in the surge case: every tank wall particle and the fixed footing's
    dummies hold the repulsive barrier; the free plate discs' dummies (one at each disc's
    centre, the discs being smaller than dx) do not."""
    from quanta_jax.core.discs import DiscKind
    from quanta_jax.core.state import Kind

    st = prepare(load_case("surge_on_plate")).state
    fl, dm = st.fluid, st.dummies
    repels, index = np.asarray(fl.repels), np.asarray(dm.index)
    body = np.zeros(fl.n, bool)
    body[index] = True
    assert repels[(np.asarray(fl.kind) == Kind.WALL) & ~body].all()
    free = np.asarray(st.discs.kind)[np.asarray(dm.owner)] == DiscKind.FREE
    assert free.any() and (~free).any()
    assert not repels[index[free]].any() and repels[index[~free]].all()


def test_each_coupling_traces_only_itself():
    dummy = traced_scopes(prepare(submerged_scene("dummy_particle_coupling", dx=0.05)))
    assert {"dummy_particle_coupling", "wall_reactions", "fluid_load"} <= dummy
    assert "momentum_exchange_coupling" not in dummy
    me = traced_scopes(prepare(submerged_scene("momentum_exchange_coupling", dx=0.05)))
    assert "momentum_exchange_coupling" in me
    assert not {"dummy_particle_coupling", "wall_reactions"} & me
    # a plain fluid scene has neither, nor the solid's load
    fluid = traced_scopes(prepare(load_case("hydrostatic_tank").with_numerics(dx=0.05)))
    assert not {"dummy_particle_coupling", "momentum_exchange_coupling", "wall_reactions",
                "fluid_load", "solid_substeps"} & fluid


def test_dummy_coupling_buoyancy_and_added_mass_coarse():
    """Coarse tier (R / dx = 5, 0.6 m tank, float32).  Buoyancy: the time-averaged vertical
    force within 4 % of rho g pi R^2 (measured 3.3 %; 2.5 % in the 1.2 m tank, the issue's
    2 % is the full tier's goal).  Added mass: released at s = 2 the disc starts at
    a0 = g (s - 1) / (s + 1) in open water; the tank's walls, two radii away, add about 5 %
    more added mass (measured a0 9 % low here, 3.9 % in the 1.2 m tank), so this asserts
    10 %, and that the acceleration is far below the 0.5 g a disc without added mass gets."""
    b = buoyancy("dummy_particle_coupling", dx=0.02)
    assert b["error"] < 0.04, b["ratio"]
    assert b["fx_over_exact"] < 0.01
    r = released_acceleration("dummy_particle_coupling", dx=0.02, settled=b)
    assert r["error"] < 0.10, r["a0"]
    assert abs(r["a0"]) < 0.75 * 0.5


def test_gas_and_driven_body_conserve_momentum():
    """Hard case: a disc driven at Mach 2.5 through gas in a periodic box (no walls, so gas
    + body is closed).  The gas momentum must change by exactly the impulse of the force
    that drives the body (minus the fluid's load on it), step by step: within 1 % of the
    gas momentum gained, no NaN.  Coarse: D / dx = 10, 0.15 ms, float32; the bundled case's
    effects (summation density, the disc free-slip for the artificial viscosity)."""
    from quanta_jax.validation.gas_cylinder import gas_cylinder_scene

    sc = gas_cylinder_scene(dx=0.02)
    sc = sc.replace(domain=sc.domain.__class__((0.0, 0.0), (0.7, 0.5), (True, True)),
                    groups=sc.groups[:1]).with_numerics(t_end=1.5e-4, output_every=1.5e-4,
                                                        capacity_multiplier=3.0)
    sim = prepare(sc)
    step = jax.jit(sim.step)
    s, n = sim.state, sim.nbrs
    fluid = np.asarray(s.fluid.kind) == 0
    mass = np.asarray(s.fluid.mass)[fluid, None]

    def gas_momentum(st):
        return (mass * np.asarray(st.fluid.v, np.float64)[fluid]).sum(0)

    p0, impulse = gas_momentum(s), np.zeros(2)
    for _ in range(sim.n_steps):
        f_old = np.asarray(s.discs.fluid_force[0], np.float64)
        s, n = step(s, n, sim.params)
        assert not bool(n[0].did_buffer_overflow)
        # the fluid gets -F in two half kicks: half of the old load, half of the new
        impulse -= 0.5 * sim.dt * (f_old + np.asarray(s.discs.fluid_force[0], np.float64))
    gained = gas_momentum(s) - p0
    assert np.all(np.isfinite(gained))
    assert np.linalg.norm(gained) > 0.1 * np.linalg.norm(impulse)  # the body did push
    assert np.linalg.norm(gained - impulse) < 0.01 * np.linalg.norm(gained)


def test_gas_cylinder_in_its_own_frame_keeps_the_gas_out_coarse():
    """Hard case (issue 5): gas at Mach 2.48 against the disc, in the disc's frame (the
    bundled ``gas_cylinder_steady``) at D / dx = 10 to 0.9 ms, float32, about 65 s.  No gas
    particle inside the disc in any frame (without the case's repulsive barrier 42 were
    inside by 0.05 ms at D / dx = 20), finite drag, and a detached bow shock.  Judged on
    the means over 0.7-0.9 ms (the per-frame force at this resolution swings by +-0.15).
    Measured here: standoff 75 mm (Billig 82.5), nose pressure 7.47e5 Pa (Pitot 8.40e5:
    -11 %; -4.7 % at D/dx = 20 and -2.8 % at 30 once settled), C_d 1.494 from the mean
    force, +7.9 % on the finite-volume Euler reference 1.384 (+3.6 % at D/dx = 20, +2.5 %
    at 30; QUANTA's 1.28 is missed at every resolution, docs/validation.md)."""
    from quanta_jax.validation.gas_cylinder import (
        PITOT,
        STANDOFF,
        euler_cd,
        gas_cylinder,
        settled_means,
        steady_gas_cylinder_scene,
    )

    rows = gas_cylinder(scene=steady_gas_cylinder_scene(0.02, t_end=9e-4))["rows"]
    assert max(m["inside"] for m in rows) == 0
    assert all(np.isfinite(m["cd_mean"]) for m in rows)
    late = settled_means(rows, 0.7e-3)
    assert abs(late["standoff"] / STANDOFF - 1) < 0.15
    assert abs(late["nose_pressure"] / PITOT - 1) < 0.15
    assert abs(late["cd_mean"] / euler_cd() - 1) < 0.15


@pytest.fixture(scope="module")
def surge_on_plate():
    from quanta_jax.validation.coupling import breaking_plate

    return breaking_plate()


@pytest.mark.slow
def test_surge_breaks_a_bonded_plate_and_carries_its_fragments(surge_on_plate):
    """Issue 5, validation 5 (float32, about 100 s): stable, bonds break, fragments move
    more than 0.1 m (measured with the shipped D = g H: 27 tension + 13 shear of 49 bonds,
    0.42 m; the case is marginal, docs/validation.md)."""
    b = surge_on_plate
    assert b["finite"]
    assert b["broken_tension"] + b["broken_shear"] > 0
    assert b["max_travel"] > 0.1


@pytest.mark.slow
def test_surge_keeps_every_fluid_particle_inside_the_tank(surge_on_plate):
    """No fluid particle in the tank walls in any frame: the case's repulsive first row (at
    the tank walls and the fixed footing, not at the plate's free one-dummy discs).  Without
    it two to four particles sat up to 0.45 dx inside the side walls from t = 0.52 s (mass
    in the tank 99.6 %); with it also at the free discs, a fragment was kicked faster than
    a fifth of its radius per step at t = 0.41 s."""
    assert surge_on_plate["min_mass_in_tank"] == 1.0
