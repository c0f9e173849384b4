"""Gas physics: ideal-gas EOS, the exact Riemann solver, and the energy equation's
conservation properties (pair by pair, on the rates) and artificial heat."""
import dataclasses

import jax
import numpy as np
import pytest

from quanta_jax.compose.step import build_rates
from quanta_jax.driver.prepare import prepare
from quanta_jax.physics.sph.eos import (
    ideal_gas_density,
    ideal_gas_internal_energy,
    ideal_gas_pressure,
    ideal_gas_sound_speed,
)
from quanta_jax.validation.analytic import riemann_solution, riemann_star
from quanta_jax.validation.sod import GAMMA, LEFT, PUBLISHED_STAR, RIGHT, SOD_EFFECTS, sod_scene


def test_ideal_gas_round_trip():
    rho, p, g = np.array([1.0, 0.125, 0.42632]), np.array([1.0, 0.1, 0.30313]), 1.4
    e = ideal_gas_internal_energy(p, rho, g)
    np.testing.assert_allclose(e, [2.5, 2.0, 0.30313 / (0.4 * 0.42632)], rtol=1e-12)
    np.testing.assert_allclose(ideal_gas_pressure(rho, e, g), p, rtol=1e-12)
    np.testing.assert_allclose(ideal_gas_density(p, e, g), rho, rtol=1e-12)
    # c = sqrt(gamma p / rho); left Sod state sqrt(1.4) = 1.18322 (the rarefaction head speed)
    np.testing.assert_allclose(ideal_gas_sound_speed(e, g), np.sqrt(g * p / rho), rtol=1e-6)
    assert abs(float(ideal_gas_sound_speed(2.5, 1.4)) - 1.18322) < 1e-5


def test_riemann_solver_matches_published_star_state():
    ps, us = riemann_star(LEFT, RIGHT, GAMMA)
    assert abs(ps - PUBLISHED_STAR["p"]) < 1e-5
    assert abs(us - PUBLISHED_STAR["u"]) < 1e-5
    x = np.array([0.1, 0.3])  # left and right of the contact (u* t = 0.185) at t = 0.2
    rho, u, p = riemann_solution(x, 0.2, LEFT, RIGHT, GAMMA)
    np.testing.assert_allclose(rho, [PUBLISHED_STAR["rho_L"], PUBLISHED_STAR["rho_R"]],
                               atol=1e-5)
    np.testing.assert_allclose(p, PUBLISHED_STAR["p"], atol=1e-5)
    # wave speeds of the reference: rarefaction head -1.18322, shock 1.75216
    t = 0.2
    _, uu, _ = riemann_solution([-1.18322 * t - 1e-4, -1.18322 * t + 1e-3], t, LEFT, RIGHT,
                                 GAMMA)
    assert uu[0] == 0.0 and uu[1] > 0.0
    rs, _, _ = riemann_solution([1.75216 * t - 1e-4, 1.75216 * t + 1e-4], t, LEFT, RIGHT, GAMMA)
    np.testing.assert_allclose(rs, [PUBLISHED_STAR["rho_R"], RIGHT[0]], atol=1e-5)


def _random_gas_state(effects, seed=0):
    sc = sod_scene(0.02, precision="float64", effects=effects)
    if "pressure" in effects:
        # the single-fluid forms are refused for two densities: one gas, two pressures
        left, right = sc.groups
        sc = sc.replace(groups=(left, dataclasses.replace(right, material=left.material)))
    with jax.enable_x64(True):
        sim = prepare(sc)
        s = sim.state
        rng = np.random.default_rng(seed)
        s = s.replace(v=s.v + 0.3 * rng.standard_normal(s.v.shape),
                      r=s.r + 0.002 * rng.standard_normal(s.r.shape),
                      e=s.e * (1 + 0.2 * rng.random(s.n)))
        nbrs = sim.model.neighbours.allocate(s.r)
        rates = build_rates(sim.model)(s, nbrs, sim.params, 0.0)
        return sim, s, np.asarray(rates["dv"]), np.asarray(rates["de"])


@pytest.mark.parametrize("effects", [
    SOD_EFFECTS, SOD_EFFECTS[:-1] + ("artificial_heat_fulk1994",),
    ("continuity", "pressure", "artificial_viscosity", "energy_equation")],
    ids=["multiphase+heat_monaghan", "multiphase+heat_fulk", "standard"])
def test_energy_rates_conserve_total_energy(effects):
    """sum_i m_i (v_i . dv_i/dt + de_i/dt) = 0 for a disordered, moving gas: every force's
    work reappears as internal energy (and artificial heat only moves e)."""
    _, s, dv, de = _random_gas_state(effects)
    m, v = np.asarray(s.mass), np.asarray(s.v)
    kinetic, internal = np.sum(m * np.sum(v * dv, -1)), np.sum(m * de)
    assert abs(internal) > 1e-3 * np.sum(m * np.abs(de))  # a real exchange is measured
    assert abs(kinetic + internal) < 1e-10 * np.sum(m * np.abs(de))


def test_artificial_heat_moves_heat_from_hot_to_cold():
    """At rest, only artificial heat changes e: it conserves sum m e and cools the hot side
    of the e jump at the Sod interface (e = 2.5 left, 2.0 right)."""
    with jax.enable_x64(True):
        sim = prepare(sod_scene(0.02, precision="float64"))
        s = sim.state
        de = build_rates(sim.model)(s, sim.nbrs, sim.params, 0.0)["de"]
        de, x, m = np.asarray(de), np.asarray(s.r[:, 0]), np.asarray(s.mass)
    assert abs(np.sum(m * de)) < 1e-12 * np.sum(m * np.abs(de))
    near = np.abs(x) < 0.03
    assert (de[near & (x < 0)] < 0).all() and (de[near & (x > 0)] > 0).all()
    assert np.abs(de[np.abs(x - 0.5) < 0.1]).max() == 0.0  # uniform e: no heat flow


def test_gas_health_check_uses_each_particles_smoothing_length():
    """A rarefied gas with smoothing-length evolution could grow h past the kernel support
    the neighbour cutoff covers, and lose pairs silently: the health check fails such a
    particle (a liquid's h is bounded by the density guard instead)."""
    from quanta_jax.validation.sod import equal_mass_sod_scene

    sim = prepare(equal_mass_sod_scene(50))
    ok, _, _ = sim.health(sim.state)
    assert bool(np.all(ok))
    # the cutoff covers 1.22 x the widest initial h; 10 x is beyond it
    ok, _, _ = sim.health(sim.state.replace(h=sim.state.h.at[0].multiply(10.0)))
    assert not bool(ok[0]) and bool(np.all(ok[1:]))
    # and the local Courant number uses each particle's own h: 100 x smaller is over 1
    ok, _, _ = sim.health(sim.state.replace(h=sim.state.h.at[1].multiply(0.01)))
    assert not bool(ok[1]) and bool(ok[0]) and bool(np.all(ok[2:]))


def _gas_at_rest_by_walls(rule: bool, ratio=3.0, dx=0.01):
    """A closed box of gas at rest, compressed ``ratio`` times above the walls' rest density
    (as behind a reflected shock); the rates after the walls have taken the density they
    extrapolate (ten evaluations).  ``rule``: walls weigh their area at that density."""
    from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain

    box = ((0.0, 0.0), (0.2, 0.2))
    sc = Scene(name="gas_by_walls",
               effects=("summation_density", "pressure", "energy_equation", "adami_walls"),
               domain=SceneDomain(lo=(-0.05, -0.05), hi=(0.25, 0.25)),
               materials=(Material("air", eos="ideal_gas", gas_gamma=1.4, density=1.0),),
               groups=(Group("air", "fluid", "air", box, pressure=1e5),
                       Group("box", "wall", "air", box, pressure=1e5,
                             frame=("left", "right", "bottom", "top"))),
               numerics=Numerics(dx=dx, t_end=1e-5, output_every=1e-5, precision="float64"))
    with jax.enable_x64(True):
        sim = prepare(sc)
        s = sim.state
        fluid = np.asarray(s.kind) == 0
        s = s.replace(mass=np.where(fluid, ratio, 1.0) * s.mass)
        model = dataclasses.replace(sim.model, walls_weigh_density=rule)
        rates = jax.jit(build_rates(model))
        for _ in range(10):
            out = rates(s, sim.nbrs, sim.params, 0.0)
            s = s.replace(rho=out["rho"])
        r, rho = np.asarray(s.r), np.asarray(out["rho"])
        first_row = fluid & (r[:, 1] < dx) & (np.abs(r[:, 0] - 0.1) < 0.05)
        inner = fluid & (np.abs(r - 0.1) < 0.03).all(1)
        p = ratio * 1e5
        return (np.asarray(out["dv"])[first_row, 1].mean() / (p / (ratio * dx)),
                rho[first_row].mean() / rho[inner].mean())


def test_compressed_gas_at_rest_by_a_wall_stays_at_rest():
    """In a gas a wall particle weighs its area at the density it extrapolates.  Gas at rest,
    three times denser than the walls' rest density: the first row by the wall has the
    interior's density and no acceleration (relative to the scale p / (rho dx): below
    1e-3).  With rest-mass walls the row looks rarefied (the wall counts for a third of its
    area) and is drawn into the wall at 0.6 of that scale; that drew 120 gas particles
    through the walls of the gas-cylinder box by 0.4 ms (docs/validation.md)."""
    accel, density = _gas_at_rest_by_walls(rule=True)
    assert abs(accel) < 1e-3 and abs(density - 1) < 1e-3
    accel, density = _gas_at_rest_by_walls(rule=False)
    assert accel < -0.3 and density < 0.9  # the rest-mass wall, for contrast
