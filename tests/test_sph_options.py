"""The SPH options of QUANTA's Table 2 beyond the basic set: summation density, delta-SPH
density diffusion, XSPH, smoothing-length evolution and the Morris / Monaghan wall models.

Each physics function is checked against what its equation implies on a lattice; each
effect is traced only when listed; the wall models run the Poiseuille case.
"""
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.core.neighbours import pair_geometry, scatter_terms
from quanta_jax.core.space import Domain
from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.run import run
from quanta_jax.physics.sph import (
    artificial_viscosity,
    density_diffusion,
    morris_walls,
    particle_shifting,
    repulsive_walls,
    xsph,
)
from quanta_jax.physics.sph.kernels import CUBIC_SPLINE
from quanta_jax.physics.sph.summation_density import (
    normalised_summation_density,
    plain_summation_density,
)
from quanta_jax.scenes.geometry import lattice_box
from quanta_jax.validation.poiseuille import BEST_WALL_GOAL, run_poiseuille
from tests.conftest import assert_refused, small_tank
from tests.test_effect_pruning import traced_scopes

DX, H = 0.1, 0.13


def lattice_pairs(pts, periodic, box):
    """All pairs within 2h by brute force, in the neighbour-list index format."""
    dom = Domain((0.0, 0.0), box, periodic)
    r = jnp.asarray(pts)
    d = dom.displacement(r[:, None], r[None])
    dist = np.sqrt((np.asarray(d) ** 2).sum(-1))
    i, j = np.nonzero(np.triu(dist < 2 * H, 1))

    class Nbrs:
        idx = jnp.asarray(np.stack([i, j]))

    pairs = pair_geometry(dom, Nbrs, r)
    w = CUBIC_SPLINE.w(pairs.dist, H)
    dw = CUBIC_SPLINE.dw(pairs.dist, H)
    return pairs, w, dw


def test_summation_densities_under_uniform_compression():
    # a periodic lattice compressed by s in each direction has density rho0 / s^2: the
    # plain sum sees it, the normalised form (previous density rho0) is blind to it
    s = 0.97
    pts = lattice_box((0, 0), (1, 1), DX) * s
    pairs, w, _ = lattice_pairs(pts, (True, True), (s, s))
    m = jnp.full(len(pts), 1000.0 * DX**2)
    w0 = CUBIC_SPLINE.w(jnp.zeros(len(pts)), H)
    # the cubic spline's lattice sum at h = 1.3 dx is 1 to ~1e-3
    np.testing.assert_allclose(np.asarray(plain_summation_density(pairs, w, w0, m)),
                               1000.0 / s**2, rtol=2e-3)
    norm = normalised_summation_density(pairs, w, w0, m, jnp.full(len(pts), 1000.0))
    np.testing.assert_allclose(np.asarray(norm), 1000.0, rtol=1e-5)


def test_normalisation_restores_density_at_free_surface():
    pts = lattice_box((0, 0), (1, 1), DX)
    pairs, w, _ = lattice_pairs(pts, (False, False), (1.0, 1.0))
    m = jnp.full(len(pts), 1000.0 * DX**2)
    w0 = CUBIC_SPLINE.w(jnp.zeros(len(pts)), H)
    plain = np.asarray(plain_summation_density(pairs, w, w0, m))
    norm = np.asarray(normalised_summation_density(pairs, w, w0, m, jnp.full(len(pts), 1e3)))
    corner = np.argmin(pts.sum(1))
    assert plain[corner] < 700.0  # a corner sees about a third of its support
    np.testing.assert_allclose(norm, 1000.0, rtol=1e-5)
    centre = np.argmin(((pts - 0.5) ** 2).sum(1))
    assert abs(plain[centre] / 1000 - 1) < 2e-3


def test_delta_sph_diffuses_density_and_conserves_volume_weighted_mass():
    pts = lattice_box((0, 0), (1, 1), DX)
    pairs, _, dw = lattice_pairs(pts, (True, True), (1.0, 1.0))
    rng = np.random.default_rng(0)
    rho = jnp.asarray(1000.0 * (1 + 0.01 * rng.standard_normal(len(pts))))
    m = jnp.full(len(pts), 1000.0 * DX**2)
    c0 = jnp.full(len(pts), 10.0)
    rate = scatter_terms(pairs, density_diffusion.density_diffusion_rate(
        pairs, dw, H, rho, m, c0, 0.1, jnp.ones_like(pairs.dist)))
    dev = rho - rho.mean()
    # a diffusion: the rate opposes the perturbation (d/dt of its variance < 0) ...
    assert float((dev * rate).sum()) < 0
    # ... and moves no mass: sum_i V_i drho_i = 0 pair by pair (to float32 rounding)
    flux = m / rho * rate
    assert abs(float(flux.sum())) < 1e-6 * float(jnp.abs(flux).sum())


def test_xsph_drift_smooths_velocity_and_vanishes_for_uniform_flow():
    pts = lattice_box((0, 0), (1, 1), DX)
    pairs, w, _ = lattice_pairs(pts, (True, True), (1.0, 1.0))
    m = jnp.full(len(pts), 1000.0 * DX**2)
    rho = jnp.full(len(pts), 1000.0)
    ones = jnp.ones_like(pairs.dist)
    uniform = jnp.tile(jnp.array([[0.3, -0.2]]), (len(pts), 1))
    drift = scatter_terms(pairs, xsph.xsph_correction(pairs, w, uniform, rho, m, 0.5, ones))
    assert float(jnp.abs(drift).max()) < 1e-12
    rng = np.random.default_rng(1)
    noisy = jnp.asarray(rng.standard_normal((len(pts), 2)))
    drift = scatter_terms(pairs, xsph.xsph_correction(pairs, w, noisy, rho, m, 0.5, ones))
    # the correction points against each particle's deviation from its neighbours
    assert float((drift * (noisy - noisy.mean(0))).sum()) < 0
    # and conserves momentum (pair-antisymmetric)
    np.testing.assert_allclose(np.asarray(drift.sum(0)), 0.0,
                               atol=1e-6 * float(jnp.abs(drift).sum()))


def test_particle_shifting_restores_a_displaced_particle_and_carries_fields_along():
    pts = np.asarray(lattice_box((0, 0), (1, 1), DX))
    m = jnp.full(len(pts), 1000.0 * DX**2)
    rho = jnp.full(len(pts), 1000.0)
    fluid = jnp.ones(len(pts), bool)
    v = jnp.tile(jnp.array([[1.0, 0.0]]), (len(pts), 1))  # U_max = 1 m/s

    def shift(p, v=v):
        pairs, _, dw = lattice_pairs(p, (True, True), (1.0, 1.0))
        return pairs, dw, particle_shifting.shifting_velocity(pairs, dw, H, v, rho, m, fluid,
                                                              2.0)

    k = 45
    moved = pts.copy()
    moved[k] += (0.3 * DX, 0.1 * DX)  # crowds its right-hand neighbours
    pairs, dw, d = shift(moved)
    d = np.asarray(d)
    # grad C = 0 on the lattice with full support (to float32 rounding)
    assert np.abs(np.asarray(shift(pts)[2])).max() < 1e-4 * np.linalg.norm(d[k])
    # the displaced particle drifts back towards its lattice site, D = A h U_max dt
    assert float(d[k] @ (pts[k] - moved[k])) > 0
    assert np.linalg.norm(d[k]) < 2.0 * H * 1.0 / DX  # |grad C| ~ 1/dx at most
    # zero flow, zero shift (the coefficient scales with U_max)
    assert float(jnp.abs(shift(moved, jnp.zeros_like(v))[2]).max()) == 0.0
    # a linear field f = 3 x is carried along at its gradient: (shift . grad) f = 3 shift_x
    pairs, dw, _ = shift(pts)
    f = jnp.asarray(3.0 * pts[:, 0])
    s = jnp.tile(jnp.array([[0.2, -0.1]]), (len(pts), 1))
    ones = jnp.ones_like(pairs.dist)
    rate = np.asarray(scatter_terms(pairs, particle_shifting.carried_along(
        pairs, dw, s, f, rho, m, ones)))
    inner = (pts[:, 0] > 0.3) & (pts[:, 0] < 0.7)  # away from the periodic seam of f
    np.testing.assert_allclose(rate[inner], 3.0 * 0.2, rtol=2e-2)


class TwoWallPairs:
    """Two fluid-wall pairs: fluid 0 at 0.05 above wall 1, fluid 2 at 0.08 above wall 3."""

    idx = jnp.array([[0, 2], [1, 3]])
    fluid = jnp.array([True, False, True, False])
    mass = jnp.array([1.0, 3.0, 2.0, 0.5])

    r = jnp.array([[0.0, 0.05], [0.0, 0.0], [0.5, 0.5], [0.5, 0.42]])

    @classmethod
    def pairs(cls, r=None):
        r = cls.r if r is None else r
        return pair_geometry(Domain((0, 0), (1, 1), (False, False)), cls, r)


def test_repulsive_wall_force_pushes_fluid_away_only_inside_r0():
    fluid, mass = TwoWallPairs.fluid, TwoWallPairs.mass
    pairs = TwoWallPairs.pairs()
    acc = scatter_terms(pairs, repulsive_walls.repulsive_wall_acceleration(
        pairs, fluid, 1.0, 0.1, mass))
    assert float(acc[0, 1]) > 0 and float(acc[0, 0]) == 0  # pushed up, off the wall
    # at r = 0.08 < r0 the force is repulsive too; beyond r0 there is none
    assert float(acc[2, 1]) > 0
    # the wall particles take the reaction (what a coupled body feels): forces cancel
    np.testing.assert_allclose(np.asarray(mass[:, None] * acc).sum(0), 0.0, atol=1e-6)
    far = TwoWallPairs.pairs(TwoWallPairs.r.at[0, 1].set(0.15))
    acc = scatter_terms(far, repulsive_walls.repulsive_wall_acceleration(
        far, fluid, 1.0, 0.1, mass))
    assert float(acc[0, 1]) == 0


def test_repulsive_barrier_only_at_walls_that_hold_it():
    """A wall particle with ``repels`` False (a dummy at its disc's centre) holds no barrier
    and takes no reaction; the other wall particle still pushes its fluid partner off."""
    pairs = TwoWallPairs.pairs()
    acc = scatter_terms(pairs, repulsive_walls.repulsive_wall_acceleration(
        pairs, TwoWallPairs.fluid, 1.0, 0.1, TwoWallPairs.mass,
        repels=jnp.array([True, False, True, True])))
    assert np.all(np.asarray(acc[:2]) == 0)
    assert float(acc[2, 1]) > 0 and float(acc[3, 1]) < 0


def test_repulsive_barrier_along_a_body_normal_has_no_pocket():
    """Between two surface dummies (normals +y) the central forces push a fluid particle
    sideways into the pocket midway; along the normals they push it straight off."""
    r = jnp.array([[0.03, 0.06], [0.0, 0.0], [0.1, 0.0]])
    fluid = jnp.array([True, False, False])
    normal = jnp.array([[0.0, 0.0], [0.0, 1.0], [0.0, 1.0]])

    class Nbrs:
        idx = jnp.array([[0, 0], [1, 2]])

    mass = jnp.array([1.0, 2.0, 2.0])
    pairs = pair_geometry(Domain((-1, -1), (1, 1), (False, False)), Nbrs, r)
    central = scatter_terms(pairs, repulsive_walls.repulsive_wall_acceleration(
        pairs, fluid, 1.0, 0.1, mass))
    along = scatter_terms(pairs, repulsive_walls.repulsive_wall_acceleration(
        pairs, fluid, 1.0, 0.1, mass, normal))
    assert float(central[0, 0]) > 0  # towards the midpoint x = 0.05
    assert float(along[0, 0]) == 0 and float(along[0, 1]) > 0
    force = np.asarray(mass[:, None] * along)
    np.testing.assert_allclose(force.sum(0), 0.0, atol=1e-6 * np.abs(force).max())


def test_morris_velocity_scale_from_wall_geometry():
    # a bottom wall at y = 0: wall particle B at depth d_B = 0.05, fluid A at d_A = 0.1
    r = jnp.array([[0.0, 0.1], [0.0, -0.05]])
    normal, depth = morris_walls.wall_normals(np.asarray(r), (-1.0, 0.0), (1.0, 1.0))
    assert np.allclose(normal[1], [0, 1]) and np.isclose(depth[1], 0.05)

    class Nbrs:
        idx = jnp.array([[0], [1]])

    pairs = pair_geometry(Domain((-1, -1), (1, 1), (False, False)), Nbrs, r)
    beta = morris_walls.morris_velocity_scale(pairs, jnp.array([True, False]),
                                              jnp.asarray(normal), jnp.asarray(depth), 10.0)
    np.testing.assert_allclose(float(beta[0]), 1 + 0.05 / 0.1)
    capped = morris_walls.morris_velocity_scale(pairs, jnp.array([True, False]),
                                                jnp.asarray(normal), jnp.asarray(depth), 1.2)
    np.testing.assert_allclose(float(capped[0]), 1.2)


@pytest.mark.parametrize("effect", ["delta_sph", "xsph", "particle_shifting"])
def test_options_traced_only_when_listed(effect):
    base = small_tank()
    assert effect not in traced_scopes(prepare(base))
    assert effect in traced_scopes(prepare(base.replace(effects=base.effects + (effect,))))


def test_smoothing_length_evolution_keeps_h2_rho_and_is_pruned():
    base = small_tank(t_end=0.2, output_every=0.1)
    assert "smoothing_length_evolution" not in traced_scopes(prepare(base))
    sc = base.replace(effects=base.effects + ("smoothing_length_evolution",))
    sim = prepare(sc)
    assert "smoothing_length_evolution" in traced_scopes(sim)
    res = run(sc, progress=False)
    s = res.state
    fluid = np.asarray(s.kind) == 0
    h, rho = np.asarray(s.h)[fluid], np.asarray(s.rho)[fluid]
    h0 = sc.numerics.h_over_dx * sc.numerics.dx
    # d(h^2 rho)/dt = 0 exactly; the explicit update keeps it to second order in drho dt
    np.testing.assert_allclose(h**2 * rho, h0**2 * 1000.0, rtol=1e-4)
    assert np.ptp(h) > 0  # h did evolve (the hydrostatic column compressed)


def closed_tank():
    """The small tank filled to a lid: no free surface (where a plain sum is too low)."""
    base = small_tank(t_end=0.4, output_every=0.2)
    water, tank = base.groups
    return base.replace(groups=(
        water.__class__(**{**water.__dict__, "box": ((0.0, 0.0), (1.0, 0.7))}),
        tank.__class__(**{**tank.__dict__, "frame": ("left", "right", "bottom", "top")})))


def final_fluid(scene):
    res = run(scene, progress=False)
    fluid = np.asarray(res.state.kind) == 0
    return np.asarray(res.state.rho)[fluid], np.asarray(res.state.r)[fluid]


def test_summation_density_matches_continuity_in_a_closed_tank():
    # gravity switched on at t = 0 sloshes the tank; after 0.4 s the summation density
    # agrees with the continuity run on the mean (measured: 0.8 %).  (The normalised form
    # is not run here: blind to uniform compression, it lets the column sink into the
    # tank's corners at t = 0.29 s in the free-surface tank, measured.)
    base = closed_tank()
    rho_c, _ = final_fluid(base)
    rho, r = final_fluid(base.replace(effects=("summation_density",) + base.effects[1:]))
    assert np.isfinite(rho).all() and (r[:, 1] > 0).all()
    assert abs(rho.mean() / rho_c.mean() - 1) < 0.015


def test_smoothing_length_follows_a_summation_density():
    """With a summation density there is no density rate: h_i = eta (m_i / rho_i)^(1/2)
    instead, one step behind the density (eta = h / dx).  Two steps of the closed tank
    (gravity on at t = 0) from an h 10 % too large: h after the second is eta (m /
    rho)^(1/2) of the density after the first (a constant h would stay 10 % off)."""
    base = closed_tank()
    sc = base.replace(effects=("summation_density",) + base.effects[1:]
                      + ("smoothing_length_evolution",))
    sim = prepare(sc)
    s1, n1 = sim.step(sim.state.replace(h=1.1 * sim.state.h), sim.nbrs, sim.params)
    s2, _ = sim.step(s1, n1, sim.params)
    fluid = np.asarray(s1.kind) == 0
    rho1, m, h2 = (np.asarray(a)[fluid] for a in (s1.rho, s1.mass, s2.h))
    np.testing.assert_allclose(h2, sc.numerics.h_over_dx * np.sqrt(m / rho1), rtol=1e-5)


def test_option_conflicts_are_refused():
    tank = small_tank()
    assert_refused(tank.replace(effects=("summation_density",) + tank.effects),
                   "effects", "choose one way")
    assert_refused(tank.replace(effects=("summation_density", "normalised_summation_density")
                                + tank.effects[1:]), "effects", "choose one way")
    assert_refused(tank.replace(effects=tank.effects + ("morris_walls",)),
                   "effects", "several wall models")
    assert_refused(tank.replace(effects=tank.effects[:-1] + ("repulsive_walls",)),
                   "wall_repulsion", "Monaghan 1994")
    assert_refused(tank.replace(effects=tank.effects + ("xsph",), xsph_epsilon=2.0),
                   "xsph_epsilon", "0.5 is usual")
    assert_refused(tank.replace(effects=tank.effects + ("particle_shifting",),
                                shifting_coefficient=0.0), "shifting_coefficient", "2 is usual")
    # Adami walls with a repulsive first row (Liu, Shao & Chang 2012) is one model
    assert "adami_walls" in tank.effects
    prepare(tank.replace(effects=tank.effects + ("repulsive_walls",), wall_repulsion=5.0))
    assert_refused(tank.replace(effects=("pressure", "adami_walls")), "effects",
                   "no density equation")


@pytest.mark.parametrize("walls,bound", [
    # measured at 20 across, float32: 0.50 % (Morris uncapped), 5.6 % (beta_max 1.5),
    # 15.8 % (Monaghan 1994 repulsive, D = (10 u_max)^2)
    ("morris_uncapped", BEST_WALL_GOAL), ("morris", 0.07), ("monaghan", 0.20)])
def test_poiseuille_wall_models_coarse(walls, bound):
    res, rows, _ = run_poiseuille(20, "float32", walls=walls)
    assert rows[-1]["rel_L2"] <= bound
    r = np.asarray(res.state.r)[np.asarray(res.state.kind) == 0]
    assert (r[:, 1] > 0).all() and (r[:, 1] < 1e-3).all()  # no particle through a plate


def test_free_slip_body_artificial_viscosity_ignores_sliding():
    """A gas particle sliding past a body's dummy (normal +y) at rest gets no artificial
    viscosity from it on a free-slip body; one approaching along the normal gets the same
    as on a no-slip body; the forces stay equal and opposite."""
    r = jnp.array([[0.0, 0.06], [0.03, 0.0]])  # a fluid particle, then the dummy

    class Nbrs:
        idx = jnp.array([[0], [1]])

    pairs = pair_geometry(Domain((-1, -1), (1, 1), (False, False)), Nbrs, r)
    slip = jnp.array([[0.0, 1.0]])  # per pair: the dummy's normal
    rho, c, mass = jnp.ones(2), jnp.full(2, 300.0), jnp.array([1.0, 2.0])

    def pi(v, normal):
        return float(artificial_viscosity.artificial_viscous_pressure(
            pairs, 0.1, jnp.asarray(v), rho, c, 1.0, 2.0, normal)[0])

    sliding = [[100.0, 0.0], [0.0, 0.0]]  # towards the dummy along r_ij, but tangential
    assert pi(sliding, None) > 0
    assert pi(sliding, slip) == 0.0
    approaching = [[0.0, -100.0], [0.0, 0.0]]
    assert pi(approaching, slip) == pytest.approx(pi(approaching, None), rel=1e-6)
    assert pi(approaching, slip) > 0
    acc = scatter_terms(pairs, artificial_viscosity.artificial_viscous_acceleration(
        pairs, -jnp.ones(1), 0.1, jnp.asarray(approaching), rho, mass, c, 1.0, 2.0, slip))
    force = np.asarray(mass[:, None] * acc)
    np.testing.assert_allclose(force.sum(0), 0.0, atol=1e-6 * np.abs(force).max())
