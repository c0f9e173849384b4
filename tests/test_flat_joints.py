"""Flat-joint interfaces (Potyondy 2012; ``physics.bpm.flat_joint``), float64: the normal
stiffness of the formula and forces that derive from the element energy, elements that break
one by one under growing bending at the displacement the formula gives, the moment a fully
broken interface still carries in compression (a broken parallel bond leaves a point contact
that carries none), a closed energy ledger over a load-unload cycle with slips and breaks,
and a step that traces only the listed bond model."""
import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.physics.bpm.flat_joint import (
    flat_joint_forces,
    flat_joint_stiffness,
    interface_elements,
)
from quanta_jax.physics.bpm.linear_contact import linear_contact_forces
from quanta_jax.physics.bpm.parallel_bond import bond_deformation
from quanta_jax.scenes.model import Bonding, DiscGroup, Numerics, Scene, SceneDomain, Solid
from tests.test_effect_pruning import traced_scopes

R, T = 1e-3, 1.0  # disc radius [m], thickness [m]
E_STAR, KAPPA = 1e9, 2.0
INF = jnp.array([jnp.inf])
UNBREAKABLE = (INF, INF, jnp.array([0.0]))  # (sigma_c, c, phi_b)


@pytest.fixture(autouse=True)
def _float64():
    with jax.enable_x64(True):
        yield


@functools.partial(jax.jit, static_argnums=0, static_argnames="window")
def _interface(n_el, du, theta_i=0.0, theta_j=0.0, bonded=None, slip=None, shear_old=0.0,
               strengths=UNBREAKABLE, friction=0.5, damage=None, window=0.0):
    """One interface between two equal discs along x, from their displacement du (smooth
    breakage with ``damage`` and ``window``)."""
    r = jnp.array([R])
    d0 = jnp.array([[2 * R, 0.0]])
    deform = bond_deformation(d0, jnp.asarray(du, float).reshape(1, 2), r, r,
                              jnp.array([theta_i]), jnp.array([theta_j]))
    elements = interface_elements(r, r, jnp.array([1.0]), n_el, T)
    stiff = flat_joint_stiffness(jnp.array([E_STAR]), jnp.array([KAPPA]), r, r)
    bonded = jnp.ones((1, n_el), bool) if bonded is None else bonded
    slip = jnp.zeros((1, n_el)) if slip is None else slip
    return flat_joint_forces(stiff, deform, elements, jnp.zeros((1, n_el)), bonded, slip,
                             jnp.array([shear_old]), jnp.array([friction]), strengths, r, r,
                             damage=damage, window=window)


def test_normal_stiffness_and_forces_from_energy():
    # K_n = k_n 2 R_fj t with k_n = E* / (R_i + R_j): PFC's flat-joint deformability
    delta = 1e-7
    force_i, _, _, (fn, fs, m), _, _ = _interface(4, (delta, 0.0))
    k_n = E_STAR / (2 * R) * 2 * R * T
    assert float(fn[0]) == pytest.approx(k_n * delta, rel=1e-9)
    assert float(force_i[0, 0]) == pytest.approx(k_n * delta, rel=1e-9)  # pulls i toward j
    # bonded: force on i = dU/d(du), torques = -dU/d(theta) for a general small motion
    def energy(du, ti, tj):
        return _interface(4, du, ti, tj)[5][0][0]
    du, ti, tj = jnp.array([1e-7, 3e-8]), 1e-5, -2e-5
    g_du, g_ti, g_tj = jax.grad(energy, (0, 1, 2))(du, ti, tj)
    force_i, torque_i, torque_j, *_ = _interface(4, du, ti, tj)
    np.testing.assert_allclose(force_i[0], g_du, rtol=1e-9)
    assert float(torque_i[0]) == pytest.approx(-float(g_ti), rel=1e-9)
    assert float(torque_j[0]) == pytest.approx(-float(g_tj), rel=1e-9)


def test_elements_break_one_by_one_under_growing_bending():
    """Rotation theta_j - theta_i opens element e by -x_e delta_theta: with the displacement
    imposed, element e breaks in tension at delta_theta = sigma_c / (k_n |x_e|), outermost
    first, and only on the opening side."""
    n_el, sigma_c = 8, 1e6
    k_n = E_STAR / (2 * R)
    x = np.asarray(interface_elements(jnp.array([R]), jnp.array([R]), jnp.array([1.0]),
                                      n_el, T)[0][0])
    strengths = (jnp.array([sigma_c]), INF, jnp.array([0.0]))
    bonded = jnp.ones((1, n_el), bool)
    angles = np.linspace(0.0, 1.2 * sigma_c / (k_n * np.abs(x).min()), 400)
    counts, first_break = [], {}
    for a in angles:
        _, _, _, _, (bonded, mode, _, _), _ = _interface(n_el, (0.0, 0.0), 0.0, a, bonded,
                                                      strengths=strengths)
        assert not np.any(np.asarray(mode) == 2)  # no shear: the shear displacement is 0
        for e in np.flatnonzero(np.asarray(mode)[0] == 1):
            first_break[e] = a
        counts.append(int(n_el - bonded.sum()))
    assert counts == sorted(counts) and set(counts) == set(range(n_el // 2 + 1))
    assert sorted(first_break) == list(range(n_el // 2))  # the side with x < 0 opens
    step = angles[1] - angles[0]
    for e, a in first_break.items():
        assert sigma_c / (k_n * abs(x[e])) <= a < sigma_c / (k_n * abs(x[e])) + step


def test_broken_interface_in_compression_resists_rotation():
    """All elements unbonded, the interface closed by delta_0: a rolling motion (no shear
    displacement) meets the bonded rotational stiffness while every element stays closed,
    then a moment that tends to F_n times the outer centroid's lever once only that element
    is closed.  A broken parallel bond leaves the linear contact, whose torques are R F_s:
    none for rolling."""
    n_el, delta0 = 4, 1e-7
    k_n = E_STAR / (2 * R)
    x, area = (np.asarray(v) for v in interface_elements(
        jnp.array([R]), jnp.array([R]), jnp.array([1.0]), n_el, T))
    broken = jnp.zeros((1, n_el), bool)

    def loads(opening, theta):  # rolling: theta_i = -theta_j, so delta_s = 0
        return [float(v[0]) for v in _interface(n_el, (opening, 0.0), -theta / 2, theta / 2,
                                                broken)[3]]
    small = 0.5 * delta0 / x.max()  # every element still closed
    fn, fs, m = loads(-delta0, small)
    assert fn == pytest.approx(-k_n * delta0 * 2 * R * T, rel=1e-9)
    assert abs(fs) < 1e-12 * abs(fn)
    assert m == pytest.approx(k_n * small * np.sum(area * x**2), rel=1e-9)
    # rocking on its edge: opened by delta0 and tilted until only the outer element (x_min)
    # is closed, the interface carries its compression F_n at the lever |x_min|
    tilt = 2 * delta0 / (abs(x[0, 0]) + abs(x[0, 1]))  # between their closing tilts
    fn, _, m = loads(delta0, -tilt)
    assert fn < 0 and m == pytest.approx(-abs(fn) * x.max(), rel=1e-9)
    # the point contact of a broken parallel bond: no torque difference under rolling
    _, ti, tj, *_ = linear_contact_forces(jnp.array([[2 * R, 0.0]]),
                                          jnp.array([[-delta0, 0.0]]), jnp.zeros((1, 2)),
                                          jnp.zeros(1), jnp.array([R]),
                                          jnp.array([R]), jnp.zeros(1), (k_n * 2 * R, k_n),
                                          0.5, 1e-7)
    assert float(ti[0]) == 0.0 and float(tj[0]) == 0.0


def test_smooth_elements_tend_to_the_hard_ones():
    """Smooth breakage with w -> 0 (1e-9) breaks the same elements at the same bending
    angles as the hard criterion, with the same moments."""
    n_el, sigma_c = 8, 1e6
    strengths = (jnp.array([sigma_c]), INF, jnp.array([0.0]))
    hard = smooth = jnp.ones((1, n_el), bool)
    damage = jnp.zeros((1, n_el))
    for a in np.linspace(0.0, 9.6 * sigma_c / (E_STAR / (2 * R) * R), 200):
        _, _, _, (_, _, m_hard), (hard, mode_hard, _, _), _ = _interface(
            n_el, (0.0, 0.0), 0.0, a, hard, strengths=strengths)
        _, _, _, (_, _, m_smooth), (smooth, mode_smooth, _, damage), _ = _interface(
            n_el, (0.0, 0.0), 0.0, a, smooth, strengths=strengths, damage=damage,
            window=1e-9)
        assert np.array_equal(hard, smooth) and np.array_equal(mode_hard, mode_smooth)
        assert float(m_smooth[0]) == pytest.approx(float(m_hard[0]), rel=1e-6, abs=1e-12)
    assert int(hard.sum()) == n_el // 2  # the opening side broke


def test_smooth_element_softens_within_the_window_and_keeps_its_damage():
    """One element pulled open: it carries at most sigma_c A (1 + w^2 / 12) and nothing
    once the bonded stress passes sigma_c (1 + w); its damage never falls, and broken it
    carries compression only (k_n delta A) and releases its bonded energy."""
    w, sigma_c = 0.05, 1e6
    k_n = E_STAR / (2 * R)
    area = 2 * R * T
    strengths = (jnp.array([sigma_c]), INF, jnp.array([0.0]))
    bonded, damage = jnp.ones((1, 1), bool), jnp.zeros((1, 1))
    openings = sigma_c / k_n * np.linspace(0.0, 1.2 * (1 + w), 1201)
    forces, damages, released = [], [], 0.0
    for g in np.concatenate([openings, openings[::-1][:600]]):
        _, _, _, (fn, _, _), (bonded, mode, _, damage), (_, rel, _) = _interface(
            1, (g, 0.0), bonded=bonded, strengths=strengths, damage=damage, window=w)
        forces.append(float(fn[0]) / area)
        damages.append(float(damage[0, 0]))
        released += float(rel[0])
    forces, damages = np.array(forces), np.array(damages)
    assert np.all(np.diff(damages) >= 0) and damages[-1] == 1.0 and not bool(bonded[0, 0])
    assert sigma_c < forces.max() <= sigma_c * (1 + w**2 / 12) * (1 + 1e-9)
    loading = slice(0, len(openings))
    assert np.all(forces[loading][openings > (1 + w) * sigma_c / k_n] == 0.0)
    # the released energy: the bonded energy lost as D rose, sum (1/2 k_n g^2 A) dD
    expected = np.sum(0.5 * k_n * openings[1:]**2 * area * np.diff(damages[loading]))
    assert released == pytest.approx(expected, rel=1e-9)
    _, _, _, (fn, _, _), _, _ = _interface(1, (-1e-8, 0.0), bonded=bonded,
                                           strengths=strengths, damage=damage, window=w)
    assert float(fn[0]) == pytest.approx(-k_n * 1e-8 * area, rel=1e-9)


def _three_disc_scene(effect="flat_joints", **solid):
    """Fixed - free - prescribed discs in a row; the prescribed one moves in and sideways."""
    fj = dict(flat_joint_elements=4, flat_joint_modulus=E_STAR,
              flat_joint_stiffness_ratio=KAPPA, flat_joint_tensile_strength=3e5,
              flat_joint_cohesion=3e5, flat_joint_friction_angle=20.0,
              flat_joint_friction=0.5, flat_joint_bonded_fraction=0.75,
              flat_joint_gapped_fraction=0.25, flat_joint_gap=1e-7)
    rock = Solid("rock", 2630.0, contact_modulus=E_STAR, contact_stiffness_ratio=KAPPA,
                 friction=0.5, bond_modulus=E_STAR, bond_stiffness_ratio=KAPPA,
                 **(fj | solid))
    group = lambda name, x, kind, v=(0.0, 0.0): DiscGroup(  # noqa: E731
        name, "rock", kind, positions=((x, 0.0),), radii=(R,), velocity=v)
    return Scene(
        name="three_discs", effects=(effect, "linear_contact"),
        domain=SceneDomain((-4 * R, -4 * R), (10 * R, 4 * R)), solids=(rock,),
        discs=(group("left", 0.0, "fixed"), group("middle", 2 * R, "free"),
               group("right", 4 * R, "prescribed", (-0.002, 0.02))),
        bonding=Bonding(), seed=3, thickness=T,
        numerics=Numerics(t_end=1e-3, output_times=(1e-3,), precision="float64"))


@pytest.fixture(scope="module")
def jointed():
    with jax.enable_x64(True):
        return prepare(_three_disc_scene())


def test_energy_ledger_closes_over_load_and_unload(jointed):
    """Push and shear the middle disc until elements break and slide, then back off: kinetic
    + element strain + friction + breakage release = work of the prescribed disc."""
    sim = jointed
    steps = jax.jit(lambda s, nb, p: jax.lax.fori_loop(
        0, 400, lambda _, c: sim.step(c[0], c[1], p), (s, nb)))
    budget = jax.jit(sim.budget)
    state, nbrs = sim.state, sim.nbrs
    e0 = float(budget(state, nbrs, sim.params)["total"])
    state, nbrs = steps(state, nbrs, sim.params)
    loaded = budget(state, nbrs, sim.params)
    state = state.replace(v=-state.v)  # the prescribed disc backs off
    state, nbrs = steps(state, nbrs, sim.params)
    end = budget(state, nbrs, sim.params)
    modes = np.asarray(state.bonds.flat_joint.mode)
    assert (modes == 1).sum() >= 1 and (modes == 2).sum() >= 2  # tension and shear breaks
    assert float(end["friction"]) > 1.5 * float(loaded["friction"]) > 0  # slides both ways
    work = float(loaded["external_work"])
    # the prescribed disc's work is a trapezoid over each step, so a break within a step
    # leaves 1/2 dF v dt (measured: 0.4 % of the work over 7 breaks)
    assert abs(float(end["total"]) - e0) <= 1e-2 * work
    # unloading, with sliding but no break: closes to round-off of the trapezoid
    assert abs(float(end["total"]) - float(loaded["total"])) <= 1e-4 * work


def test_only_the_listed_bond_model_is_traced(jointed):
    scopes = traced_scopes(jointed)
    assert "flat_joints" in scopes and "parallel_bonds" not in scopes
    assert "smooth_breakage" not in scopes and jointed.state.bonds.flat_joint.damage is None
    sc = _three_disc_scene()
    smooth = prepare(sc.replace(bonding=dataclasses.replace(sc.bonding, breakage="smooth")))
    assert "smooth_breakage" in traced_scopes(smooth)
    fj = smooth.state.bonds.flat_joint
    assert fj.damage.shape == fj.draw.shape and smooth.state.bonds.damage is None
    bonded = prepare(_three_disc_scene("parallel_bonds"))
    assert bonded.state.bonds.flat_joint is None
    scopes = traced_scopes(bonded)
    assert "parallel_bonds" in scopes and "flat_joints" not in scopes


@pytest.mark.slow
def test_flat_joints_lower_the_tensile_to_compressive_strength_ratio():
    """The point of flat joints (Potyondy 2012): on the same small genesis specimens
    (rectangle 10 x 20 mm, ~120 discs; disc 12 mm, ~80 discs), flat joints whose elements are
    weak in tension but cohesive, with interfaces that keep resisting rotation once broken,
    give a lower BTS/UCS than parallel bonds (P&C's Lac du Bonnet bonds, about 0.2)."""
    from quanta_jax.lab.genesis import GenesisSpec, genesis
    from quanta_jax.lab.virtual_tests import Loading, brazilian, uniaxial_compression
    from quanta_jax.validation.lac_du_bonnet import LAC_DU_BONNET, RADIUS_RATIO

    def spec(shape, width, height, r_min, **kw):
        return GenesisSpec(shape, width, height, r_min=r_min, r_max=RADIUS_RATIO * r_min,
                           seed=2, **kw)
    # a rectangle this small reaches the genesis stress only below the default porosity
    rect = genesis(spec("rectangle", 0.01, 0.02, 0.5e-3, porosity=0.15))
    disc = genesis(spec("disc", 0.012, 0.0, 0.40e-3))
    # E* = E_c, kappa* = kappa of P&C's granite; 4 elements, 20 % of them gapped by 0.1 um
    flat_jointed = dataclasses.replace(
        LAC_DU_BONNET, flat_joint_elements=4, flat_joint_modulus=62e9,
        flat_joint_stiffness_ratio=2.5, flat_joint_tensile_strength=40e6,
        flat_joint_tensile_strength_std=8e6, flat_joint_cohesion=200e6,
        flat_joint_cohesion_std=40e6, flat_joint_friction_angle=40.0, flat_joint_friction=0.6,
        flat_joint_bonded_fraction=0.8, flat_joint_gapped_fraction=0.2, flat_joint_gap=1e-7)
    ratio = {}
    for model, solid in (("parallel_bonds", LAC_DU_BONNET), ("flat_joints", flat_jointed)):
        ucs = uniaxial_compression(rect.positions, rect.radii, solid,
                                   Loading(platen_speed=0.4, bond_model=model))
        bts = brazilian(disc.positions, disc.radii, solid,
                        Loading(platen_speed=0.2, post_peak=0.5, bond_model=model))
        assert sum(ucs.cracks_at_peak) > 0 and bts.energy_closure <= 0.02
        ratio[model] = bts.tensile_strength / ucs.ucs
    # measured (float64): 0.194 with parallel bonds, 0.087 with these flat joints
    assert ratio["flat_joints"] < 0.7 * ratio["parallel_bonds"], ratio


@pytest.mark.slow
def test_lac_du_bonnet_flat_joints_meet_the_laboratory_granite():
    """The calibrated flat-jointed Lac du Bonnet (``LAC_DU_BONNET_FLAT_JOINTS``) on the
    coarse specimens, float64: E within 2 %, nu within 0.02, UCS within 5 % and Brazilian
    strength within 10 % of Martin & Chandler's granite, at the quasi-static platen speed
    (~140 s)."""
    from quanta_jax.validation.lac_du_bonnet import validate_lac_du_bonnet_flat_joints

    with jax.enable_x64(True):
        assert validate_lac_du_bonnet_flat_joints("coarse", "float64")
