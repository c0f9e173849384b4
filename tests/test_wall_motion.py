"""Prescribed-motion walls (``physics.sph.wall_motion``, ``[groups.motion]``): the motion-law
grammar, the scene checks, and a tank accelerating upward whose pressure is hydrostatic with
g - a (Adami, Hu & Adams 2012, eq. 27 with the wall acceleration)."""
import jax
import numpy as np
import pytest

from quanta_jax.compose.step import pressure_field
from quanta_jax.core.state import Kind
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.scenes.field_types import SceneError
from quanta_jax.scenes.model import Scene
from quanta_jax.scenes.motion_law import MotionLawError, compile_law
from quanta_jax.scenes.validate import validate

A, TAU, H, G, DX = 0.5, 0.3, 0.4, 1.0, 0.02
# a(t) = A tanh^2(t / tau): zero displacement, velocity and acceleration at t = 0
LIFT = "a * (t**2 / 2 - tau**2 * log(cosh(t / tau)))"


def tank(motion=None, t_end=2.0, **numerics):
    return Scene.from_dict({
        "name": "accelerating_tank",
        "effects": ["continuity", "pressure", "viscosity", "body_force", "adami_walls"],
        "body_force": [0.0, -G],
        "domain": {"lo": [-0.2, -0.2], "hi": [0.6, 2.4], "periodic": [False, False]},
        "numerics": {"dx": DX, "t_end": t_end, "output_every": t_end} | numerics,
        "materials": [{"name": "water", "density": 1000.0,
                       "sound_speed": float(10 * np.sqrt((G + A) * H)), "viscosity": 0.005}],
        "groups": [
            {"name": "water", "kind": "fluid", "material": "water", "box": [[0, 0], [0.4, H]],
             "hydrostatic": True},
            {"name": "tank", "kind": "wall", "material": "water", "box": [[0, 0], [0.4, 0.6]],
             "frame": ["left", "right", "bottom"]}
            | ({} if motion is None else {"motion": motion})]})


def test_motion_law_grammar():
    law = compile_law("0.5 * s * sin(2 * pi * t / T) * where(t < 1, t, 1)", ["s", "T"])
    assert float(law(0.5, {"s": 0.2, "T": 2.0})) == pytest.approx(0.05 * np.sin(np.pi / 2))
    # d/dt of the law by autodiff, as the walls' velocity is taken
    d = jax.grad(lambda t: law(t, {"s": 0.2, "T": 2.0}))(2.0)
    assert float(d) == pytest.approx(0.5 * 0.2 * np.pi)
    for bad, says in (("__import__('os')", "calls"), ("stroke * t", "stroke"),
                      ("t if t else 1", "not allowed"), ("t +", "not an expression"),
                      ("min(t)", "2 argument")):
        with pytest.raises(MotionLawError, match=says):
            compile_law(bad, [])


def test_rotation_and_translation_kinematics():
    """theta = W t about c, x = U t: r = c + (U t, 0) + R(W t)(r0 - c), v = (U, 0) + W e_z x
    (r - c - d), a = -W^2 (r - c - d) (float64)."""
    from quanta_jax.physics.sph.wall_motion import RigidMotion, wall_kinematics

    th, x = compile_law("w * t", ["w"]), compile_law("u * t", ["u"])
    motion = RigidMotion("flap", np.arange(2), np.array([[1.0, 0.0], [1.0, 2.0]]), (1.0, 1.0),
                         lambda t, p: (x(t, p), 0.0 * t, th(t, p)))
    with jax.enable_x64(True):
        t, w, u = 0.3, 2.0, 0.5
        r, v, a = map(np.asarray, wall_kinematics(motion, jax.numpy.asarray(t),
                                                  {"w": w, "u": u}))
    rel = np.array([[0.0, -1.0], [0.0, 1.0]])
    c, s_ = np.cos(w * t), np.sin(w * t)
    turned = rel @ np.array([[c, s_], [-s_, c]])
    np.testing.assert_allclose(r, np.array([1.0 + u * t, 1.0]) + turned, atol=1e-14)
    np.testing.assert_allclose(v, np.array([u, 0.0]) + w * turned[:, ::-1] * [-1, 1],
                               atol=1e-14)
    np.testing.assert_allclose(a, -w**2 * turned, atol=1e-13)


@pytest.mark.parametrize("motion, field, says", [
    ({"x": "0.1 + 0.05 * t"}, "motion.x", "at t = 0"),
    ({"y": "speed * t"}, "motion.y", "speed"),
    ({"y": "10 * t**2"}, "motion", "outside the domain"),
    ({"x": "t", "parameters": {"pi": 3.0}}, "motion.parameters", "cannot name"),
])
def test_bad_motion_names_field_and_fix(motion, field, says):
    with pytest.raises(SceneError) as err:
        validate(tank(motion))
    assert any(f.endswith(field) and says in msg for f, msg in err.value.problems), \
        err.value.problems


def test_motion_needs_a_wall_group_and_adami_walls():
    scene = tank({"y": LIFT, "parameters": {"a": A, "tau": TAU}})
    data = scene.to_dict()
    data["effects"] = [e for e in data["effects"] if e != "adami_walls"] + ["morris_walls"]
    with pytest.raises(SceneError, match="needs the 'adami_walls'"):
        validate(Scene.from_dict(data))
    data = scene.to_dict()
    data["groups"][0]["motion"] = {"x": "0.1 * t"}
    with pytest.raises(SceneError, match="only wall groups"):
        validate(Scene.from_dict(data))


def test_accelerating_tank_pressure_is_hydrostatic_with_g_minus_a():
    """A tank lifted with a(t) = A tanh^2(t / tau) (A = g / 2): at rest relative to it, the
    fluid's pressure is hydrostatic under g - a.  Over t in [1, 2] s (a = A within 0.3 %),
    time-averaged over the acoustic ringing: the bottom fluid row's pressure against the
    weight of the column above it times |g - a| (exact for a compressible column), the
    floor's first wall row against that extended by rho |g - a| to its depth, and the step
    between the two against rho |g - a| dy.  float64, dx = H / 20.  Measured: 0.9966,
    0.9960, step 0.986; without the wall acceleration in Adami's extrapolation: 1.0068,
    0.988, step 0.624."""
    with jax.enable_x64(True):
        sim = prepare(tank({"y": LIFT, "parameters": {"a": A, "tau": TAU}},
                           precision="float64"))
        s0 = sim.state
        r0, m = np.asarray(s0.r), np.asarray(s0.mass)
        fluid = np.asarray(s0.kind) == Kind.FLUID
        bottom = fluid & (r0[:, 1] < DX)
        floor = ~fluid & (r0[:, 1] < 0) & (r0[:, 1] > -DX) & (r0[:, 0] > 0) & (r0[:, 0] < 0.4)
        # the weight of fluid above each bottom particle, per unit g (its own cell half)
        above = np.mean([m[fluid & (np.abs(r0[:, 0] - r0[i, 0]) < DX / 4)
                           & (r0[:, 1] > r0[i, 1])].sum() + m[i] / 2
                         for i in np.where(bottom)[0]]) / DX
        depth = r0[bottom, 1].mean() - r0[floor, 1].mean()
        rho_b = float(np.asarray(s0.rho)[bottom].mean())

        def observe(s, n, p):
            pf = pressure_field(sim.model, s, n, p)
            return {"t": s.t, "fluid": pf[bottom].mean(), "wall": pf[floor].mean(),
                    "lag": s.v[bottom, 1].mean() - s.v[floor, 1].mean()}

        _, _, o = rollout(sim, sim.n_steps, observe)
    g_eff = G + A * np.tanh(o["t"] / TAU) ** 2
    late = o["t"] > 1.0
    fluid_ratio = np.mean(o["fluid"][late] / (g_eff[late] * above))
    wall_ratio = np.mean(o["wall"][late] / (g_eff[late] * (above + rho_b * depth)))
    step = np.mean((o["wall"] - o["fluid"])[late] / (g_eff[late] * rho_b * depth))
    assert abs(fluid_ratio - 1) < 0.01, fluid_ratio
    assert abs(wall_ratio - 1) < 0.01, wall_ratio
    assert abs(step - 1) < 0.05, step
    # the fluid rides with the tank: relative speed against the tank's ~0.85 m/s
    assert np.abs(o["lag"][late]).max() < 1e-3


def test_wave_elevation_gradient_in_stroke_matches_central_differences():
    """d(elevation at a gauge 0.2 m from the paddle after 300 steps) / d(stroke) through the
    whole rollout (``differentiable_rollout``) against central differences (+-5 % of the
    stroke), float64, a 0.8 m tank at h / 10.  Measured: AD 0.029664, FD 0.029579 (0.28 %);
    central differences spread by 0.2 % over steps of 0.1-20 % of the stroke (in a 1.2 m
    tank: 0.028847-0.028901; the artificial viscosity's approach switch and the repulsive
    wall's range are not smooth), hence 0.5 %."""
    from quanta_jax.lab.rollout import differentiable_rollout
    from quanta_jax.validation.wavemaker import DEPTH, STROKE_OVER_DEPTH, wavemaker_scene

    with jax.enable_x64(True):
        sim = prepare(wavemaker_scene(2.0, 10, "float64", length=0.8))
        fluid = (sim.state.kind == Kind.FLUID).astype(float)
        sigma = 2 * sim.scene.numerics.dx
        motion = sim.params.wall_motion["paddle"]

        def elevation(stroke):
            p = sim.params.replace(wall_motion={"paddle": motion | {"stroke": stroke}})
            s, _ = differentiable_rollout(sim.step, sim.state, p, 300, "none", sim.nbrs)
            phi = jax.numpy.exp(-0.5 * ((s.r[:, 0] - 0.2) / sigma) ** 2)
            return jax.numpy.sum(fluid * s.mass / s.rho * phi) / (sigma * np.sqrt(2 * np.pi))

        stroke = STROKE_OVER_DEPTH * DEPTH
        grad = float(jax.jit(jax.grad(elevation))(stroke))
        f = jax.jit(elevation)
        fd = float(f(1.05 * stroke) - f(0.95 * stroke)) / (0.1 * stroke)
        moved = float(f(stroke) - f(0.0))
    assert abs(moved) > 1e-4, moved  # the wave is there: elevation [m]
    assert grad == pytest.approx(fd, rel=5e-3), (grad, fd)


@pytest.fixture(scope="module")
def coarse_wavemaker():
    """The wavemaker validation's coarse tier: kh = 2 at h / 10, float32 (~15 s)."""
    from quanta_jax.driver.run import run
    from quanta_jax.validation.wavemaker import TIERS, wavemaker_result, wavemaker_scene

    kh, cells = TIERS["coarse"]["kh"][0], TIERS["coarse"]["cells"]
    return wavemaker_result(run(wavemaker_scene(kh, cells), progress=False, log=None), kh)


def test_wavemaker_keeps_the_fluid_in_front_of_the_paddle(coarse_wavemaker):
    r = coarse_wavemaker
    assert r["through_walls"] == 0
    assert r["wave_height"] > 0.3 * r["theory"] * 0.02  # a wave of the stroke's order


def test_wavemaker_height_meets_linear_theory_at_the_coarse_tier(coarse_wavemaker):
    """kh = 2 at h / 10: H / S within the coarse tier's 20 % of linear theory (measured
    -14 %; the full tier, h / 20, is held to 10 %: ``quanta validate wavemaker``)."""
    from quanta_jax.validation.wavemaker import TIERS

    assert abs(coarse_wavemaker["error"]) <= TIERS["coarse"]["goal"], coarse_wavemaker["error"]
