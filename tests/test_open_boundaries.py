"""Inflow/outflow boundaries (Federico et al. 2012 buffers on a fixed-size particle set):
creation and parking rules, scene checks, a stream started from rest, and a pool that runs
dry stopping the run (float32)."""
import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.core.state import Kind, ParticleState
from quanta_jax.driver.guards import InstabilityError
from quanta_jax.driver.run import run
from quanta_jax.physics.sph.open_boundaries import OpenBoundaryZones, recycle
from quanta_jax.scenes.model import (
    Group,
    Material,
    Numerics,
    OpenBoundary,
    Scene,
    SceneDomain,
)
from quanta_jax.scenes.validate import SceneError, validate

ZONES = OpenBoundaryZones(
    x_in=0.0, x_out=1.0, buffer=0.3, y_lo=0.0, park_x=1.5, park_spacing=0.2, park_rows=2,
    park_slots=4, profile_y=(0.0, 1.0), profile_u=(1.0, 2.0), inflow_density=None,
    outflow_density=990.0, energy=0.0, material=0, cell_area=1e-3, max_spawn=4)


def _state(x, y, v=1.0, rho=1000.0):
    n = len(x)
    return ParticleState(
        r=jnp.stack([jnp.asarray(x, float), jnp.asarray(y, float)], 1),
        v=jnp.full((n, 2), v).at[:, 1].set(0.0), rho=jnp.full(n, rho).at[0].set(1010.0),
        mass=jnp.ones(n), kind=jnp.full(n, int(Kind.FLUID)), material=jnp.zeros(n, int),
        dv=jnp.ones((n, 2)), drho=jnp.ones(n), t=jnp.asarray(0.0), step=jnp.asarray(0),
        unplaced=jnp.asarray(0))


def test_crossing_particle_spawns_a_spare_one_buffer_length_upstream():
    # 0 crosses x_in; 1 is parked (the pool); 2 sits in the outflow buffer
    old = _state([-0.01, 1.6, 1.1], [0.5, 0.1, 0.5])
    new = old.replace(r=old.r.at[0, 0].set(0.01))
    out = recycle(ZONES, old.r, new)
    np.testing.assert_allclose(out.r[1], [0.01 - 0.3, 0.5], atol=1e-12)
    # it fills one lattice cell at the density it takes (the crossing particle's, 1010)
    np.testing.assert_allclose(out.mass[1], 1010.0 * ZONES.cell_area, rtol=1e-6)
    np.testing.assert_allclose(out.v[1], [1.5, 0.0])  # u(y) interpolated at y = 0.5
    assert float(out.rho[1]) == 1010.0  # density not imposed: the crossing particle's
    assert float(out.rho[2]) == 990.0  # the outflow buffer's imposed density
    np.testing.assert_array_equal(out.dv[1], [0.0, 0.0])
    assert int(out.unplaced) == 0


def test_outflow_particles_are_parked_one_per_slot():
    old = _state([1.29, 1.295, 0.5], [0.1, 0.1, 0.5])
    new = old.replace(r=old.r.at[:2, 0].add(0.02))  # both leave the outflow buffer
    out = recycle(ZONES, old.r, new)
    np.testing.assert_allclose(out.r[:2], [[1.6, 0.1], [1.6, 0.3]], atol=1e-12)
    np.testing.assert_array_equal(out.v[:2], 0.0)
    assert int(out.unplaced) == 0


def test_parking_waits_for_a_neighbour_list_rebuild():
    """A particle past the outflow buffer is parked only when the neighbour list is rebuilt
    anyway; until then it drifts on and the parked ones keep their slots (no jump, so no
    rebuild is forced)."""
    old = _state([1.29, 1.6, 0.5], [0.1, 0.1, 0.5])
    new = old.replace(r=old.r.at[0, 0].add(0.02))
    wait = recycle(ZONES, old.r, new, rebuild_due=False)
    np.testing.assert_allclose(wait.r, new.r, atol=1e-12)
    np.testing.assert_allclose(wait.v[0], [1.0, 0.0])
    due = recycle(ZONES, old.r, new, rebuild_due=True)
    np.testing.assert_allclose(due.r[:2], [[1.6, 0.1], [1.6, 0.3]], atol=1e-12)
    assert int(wait.unplaced) == int(due.unplaced) == 0


def test_ramped_inflow_buffer_takes_the_velocity_of_the_time():
    """u(y, t) = u(y) (1 - cos(pi t / T)) / 2 for t < T: at t = T / 3 a quarter of u(y), on
    the buffer particles, the one spawned and (during the ramp) the outflow buffer;
    interior particles keep theirs, and after the ramp the outflow buffer too."""
    zones = dataclasses.replace(ZONES, ramp=0.3)
    old = _state([-0.01, 1.6, -0.2, 0.5, 1.1], [0.5, 0.1, 1.0, 0.5, 0.0], v=0.7)
    new = old.replace(r=old.r.at[0, 0].set(0.01), t=jnp.asarray(0.1))
    out = recycle(zones, old.r, new)
    np.testing.assert_allclose(out.v[1], [0.25 * 1.5, 0.0], rtol=1e-6)  # spawned, y = 0.5
    np.testing.assert_allclose(out.v[2], [0.25 * 2.0, 0.0], rtol=1e-6)  # buffer, y = 1
    np.testing.assert_allclose(out.v[4], [0.25 * 1.0, 0.0], rtol=1e-6)  # outflow, y = 0
    np.testing.assert_allclose(np.asarray(out.v)[[0, 3]], [[0.7, 0.0]] * 2)
    late = recycle(zones, old.r, new.replace(t=jnp.asarray(0.5)))
    np.testing.assert_allclose(late.v[2], [2.0, 0.0], rtol=1e-6)
    np.testing.assert_allclose(late.v[4], [0.7, 0.0])


def test_stream_started_from_rest_by_a_ramp_reaches_the_inflow_speed():
    """Fluid at rest, inflow ramped to 1 m/s over 0.1 s.  Halfway through the ramp the
    interior moves at the inflow's 0.5 m/s within 0.1 m/s (it lags by the sound's transit
    time); over t = 0.3-0.6 s its mean speed is 1 m/s within 1 %.  The ramp leaves an
    acoustic oscillation between the velocity inlet and the pressure outlet that
    viscosity damps slowly (measured: +6.4 % at the ramp's end, then frames within 3.4 %;
    asserted: within 5 % from t = 0.15 s), and the interior keeps its particle count
    within one column."""
    sc = stream(velocity=0.0, t_end=0.6, ramp=0.1).with_numerics(output_every=0.05)
    res = run(sc, progress=False, log=None)
    speed = []
    for f in res.frames:
        inside = (f["r"][:, 0] >= 0.0) & (f["r"][:, 0] <= 0.3)
        speed.append(f["v"][inside, 0].mean())
    t = np.array([f["t"] for f in res.frames])
    assert abs(speed[int(np.argmin(np.abs(t - 0.05)))] - 0.5) < 0.1
    assert abs(np.mean(np.array(speed)[t > 0.299]) - 1.0) < 0.01
    assert np.all(np.abs(np.array(speed)[t > 0.149] - 1.0) < 0.05)
    assert abs(int(inside.sum()) - 30 * 10) <= 10
    assert int(res.state.unplaced) == 0


def test_empty_pool_and_full_parking_are_counted():
    old = _state([-0.01, 0.5], [0.5, 0.5])
    out = recycle(ZONES, old.r, old.replace(r=old.r.at[0, 0].set(0.01)))
    assert int(out.unplaced) == 1  # nobody to spawn
    x = [1.25] * 5
    old = _state(x, [0.1, 0.3, 0.5, 0.7, 0.9])
    out = recycle(ZONES, old.r, old.replace(r=old.r.at[:, 0].set(1.31)))
    assert int(out.unplaced) == 1  # five to park, four slots


def stream(velocity=1.0, t_end=0.5, dx=0.01, length=0.3, viscosity=1e-3, **ob):
    """A ``length`` x 0.1 m periodic-y channel of water moving at ``velocity``, inflow
    1 m/s (or ``ob``'s profile)."""
    inflow = {"velocity": 1.0} if "profile" not in ob else {}
    return Scene(
        name="stream", domain=SceneDomain(lo=(0.0, 0.0), hi=(length, 0.1),
                                          periodic=(False, True)),
        effects=("continuity", "pressure", "viscosity"),
        numerics=Numerics(t_end=t_end, dx=dx, output_every=t_end / 5, kernel="wendland_c2"),
        materials=(Material(name="water", density=1000.0, sound_speed=20.0,
                            viscosity=viscosity),),
        groups=(Group(name="water", kind="fluid", material="water",
                      box=((0.0, 0.0), (length, 0.1)), velocity=(velocity, 0.0)),),
        open_boundary=OpenBoundary(material="water", **inflow, **ob))


def test_inflow_shear_profile_decays_downstream_at_the_viscous_rate():
    """Inflow u(y) = U (1 + a sin k y), a = 0.1, k = 2 pi / 0.1 m, nu = 2e-3 m^2/s: in the
    steady state the sin mode decays downstream as exp(-lambda x) with U lambda =
    nu (k^2 - lambda^2) (linear theory; the a^2 terms feed other modes), lambda = 7.77 /m.
    Measured at 20 particles per wavelength: the rate within 10 % (SPH's viscous operator
    at this resolution decays the mode about 6 % too slowly), the mean speed within 1 %,
    and the interior keeps its particle count within one column."""
    k, nu, a = 2 * np.pi / 0.1, 2e-3, 0.1
    ys = np.linspace(0.0, 0.1, 41)
    prof = tuple((float(y), float(1 + a * np.sin(k * y))) for y in ys)
    res = run(stream(t_end=0.35, dx=0.005, length=0.2, viscosity=nu, profile=prof),
              progress=False, log=None)
    lam = np.roots([nu, 1.0, -nu * k * k]).max()
    f = res.frames[-1]
    r, u = f["r"], f["v"][:, 0]
    amp = []
    for x0 in (0.075, 0.175):
        sel = np.abs(r[:, 0] - x0) < 0.005
        basis = np.stack([np.ones(sel.sum()), np.sin(k * r[sel, 1]), np.cos(k * r[sel, 1])], 1)
        amp.append(np.linalg.lstsq(basis, u[sel], rcond=None)[0][1])
    rate = np.log(amp[0] / amp[1]) / 0.1
    assert rate == pytest.approx(lam, rel=0.10)
    inside = (r[:, 0] >= 0.0) & (r[:, 0] <= 0.2)
    assert abs(u[inside].mean() - 1.0) < 0.01
    assert abs(int(inside.sum()) - 40 * 20) <= 20
    assert int(res.state.unplaced) == 0


def test_pool_that_runs_dry_stops_the_run_naming_the_field():
    """With the outflow pressure far above the interior's, inflowing particles pile up: the
    one spare particle is used at once and the run stops, naming open_boundary.pool."""
    sc = stream(t_end=0.2, pool=1, outflow_pressure=2e4)
    with pytest.raises(InstabilityError, match="open_boundary.pool"):
        run(sc, progress=False, log=None)


@pytest.mark.parametrize("change, field", [
    (dict(domain=SceneDomain(lo=(0.0, 0.0), hi=(0.3, 0.1), periodic=(False, False))),
     "domain.periodic"),
    (dict(open_boundary=OpenBoundary(material="water", velocity=1.0, profile=((0.0, 1.0),))),
     "open_boundary.velocity"),
    (dict(open_boundary=OpenBoundary(material="water", profile=((0.0, 1.0), (0.1, -1.0)))),
     "open_boundary.profile"),
    (dict(open_boundary=OpenBoundary(material="oil", velocity=1.0)), "open_boundary.material"),
    (dict(open_boundary=OpenBoundary(material="water", velocity=1.0, pool=0)),
     "open_boundary.pool"),
    (dict(open_boundary=OpenBoundary(material="water", velocity=1.0, ramp=-1.0)),
     "open_boundary.ramp"),
    # a ramped inflow starts from rest, the stream's group moves at 1 m/s
    (dict(open_boundary=OpenBoundary(material="water", velocity=1.0, ramp=0.1)),
     "open_boundary.ramp"),
])
def test_bad_open_boundary_names_the_field(change, field):
    with pytest.raises(SceneError) as err:
        validate(dataclasses.replace(stream(), **change))
    assert field in [f for f, _ in err.value.problems]


def test_viscous_cylinder_coarse_tier_runs_stably_against_the_fe_reference():
    """QUANTA's Re = 30 viscous cylinder through the inflow/outflow buffers, D/dx = 20 (the
    coarsest spacing that divides the 0.77 x 0.57 m channel), 0.5 s (2.5 flow-through times
    of the cylinder, 3235 steps): the run stays finite, the interior keeps its particle
    count within 4 % (a pool running dry or a leak at a buffer loses more; measured 3.1 %,
    the known drift of uncorrected particle shifting, docs/validation.md), the lift over the
    second half is small (mean |C_l| below a tenth of C_d) and the mean drag there is within
    35 % of the finite-element C_d = 4.402 (the full tier, +1.7 %, is in docs/validation.md)."""
    from quanta_jax.validation.viscous_cylinder import drag_history, reference_cd

    h = drag_history(t_end=0.5)
    last = h["last"]
    assert np.isfinite(last["r"]).all() and np.isfinite(h["cd"]).all()
    inside = (last["r"][:, 0] >= 0.0) & (last["r"][:, 0] <= 0.77) & (last["active"] == 1)
    fluid = np.asarray(h["kind"]) == 0
    start = h["interior_start"]
    assert abs(int((inside & fluid).sum()) - start) <= 0.04 * start
    late = h["t"] >= 0.25
    assert np.abs(h["cl"][late]).mean() < 0.1 * reference_cd()
    assert abs(h["cd"][late].mean() / reference_cd() - 1) < 0.35


def test_wide_box_cylinder_coarse_tier():
    """The Re = 20 cylinder in a 20 D x 20 D periodic row (issue 5's large box), D/dx = 4,
    1 s = 5 D/U: finite, the interior keeps its particle count within 4 %, and the mean drag
    over the second half is within 25 % of the finite-element C_d of the same box (2.223;
    the full tier, D/dx = 5 to 20 D/U, is in docs/validation.md)."""
    from quanta_jax.validation.viscous_cylinder import (
        WIDE_TIERS,
        scene_drag_history,
        wide_box_reference_cd,
        wide_box_scene,
    )

    d_over_dx, t_end = WIDE_TIERS["coarse"]
    h = scene_drag_history(wide_box_scene(20, d_over_dx, t_end=t_end))
    last = h["last"]
    assert np.isfinite(last["r"]).all() and np.isfinite(h["cd"]).all()
    L = 20 * 0.2
    inside = (last["r"][:, 0] >= 0.0) & (last["r"][:, 0] <= L) & (last["active"] == 1)
    fluid = np.asarray(h["kind"]) == 0
    start = h["interior_start"]
    assert abs(int((inside & fluid).sum()) - start) <= 0.04 * start
    late = h["t"] >= 0.5 * t_end
    assert abs(h["cd"][late].mean() / wide_box_reference_cd(20) - 1) < 0.25
