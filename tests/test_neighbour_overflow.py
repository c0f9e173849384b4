"""Neighbour-list overflow is never silent: a compressing scene overflows the pair buffer,
the run loop reallocates from the end-of-chunk positions and redoes the chunk, and the
result equals a run that had a big enough buffer from the start; a particle that goes
non-finite (it overflows any cell list) stops the run naming it, instead of reallocating
for ever."""
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.core.neighbours import count_pairs
from quanta_jax.driver.guards import InstabilityError
from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.run import run
from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain

T, SHRINK = 1.0, 0.6  # positions shrink to 40 % of their size over T


def compressing_simulation():
    scene = Scene(
        name="compression", effects=("continuity",),
        domain=SceneDomain(lo=(-1.0, -1.0), hi=(2.0, 2.0)),
        materials=(Material("fluid", density=1000.0, sound_speed=10.0),),
        groups=(Group("block", "fluid", "fluid", ((0.0, 0.0), (1.0, 1.0))),),
        numerics=Numerics(dx=0.05, t_end=0.5 * T, output_every=0.1 * T,
                          max_density_variation=100.0, capacity_multiplier=1.1))
    sim = prepare(scene)
    centre = jnp.array([0.5, 0.5], sim.state.r.dtype)
    v = -(SHRINK / T) * (sim.state.r - centre)  # uniform compression, div v = -2 SHRINK / T
    # r(t) = c + (r0 - c)(1 - SHRINK t / T): constant velocity, so no force is needed
    sim.state = sim.init(sim.state.replace(v=v), sim.nbrs, sim.params)
    return sim


def test_overflow_is_detected_reallocated_and_redone():
    sim = compressing_simulation()
    start_capacity = sim.nbrs.idx.shape[1]
    res = run(sim, progress=False, log=None)
    assert res.log["reallocations"] >= 1
    assert res.nbrs.idx.shape[1] > start_capacity
    assert not bool(res.nbrs.did_buffer_overflow)

    # the same run with a buffer big enough from the start, sized at the final positions
    ref = compressing_simulation()
    ref.nbrs = ref.model.neighbours.allocate(res.state.r, extra_capacity=2)
    ref.nbrs = ref.model.neighbours.update(ref.state.r, ref.nbrs)
    out = run(ref, progress=False, log=None)
    assert out.log["reallocations"] == 0
    np.testing.assert_allclose(np.asarray(res.state.rho), np.asarray(out.state.rho), rtol=1e-6)

    # every pair inside the cutoff is in the final list (no pair dropped)
    r = res.state.r
    idx = np.asarray(res.nbrs.idx)
    listed = idx[:, idx[0] < r.shape[0]]
    d = np.linalg.norm(np.asarray(sim.model.domain.displacement(r[listed[0]], r[listed[1]])),
                       axis=-1)
    assert np.sum(d < sim.model.neighbours.cutoff) == count_pairs(
        sim.model.domain, r, sim.model.neighbours.cutoff)

    # and the redone chunks compute the right physics: the density follows continuity
    t = float(res.state.t)
    exact = 1000.0 / (1 - SHRINK * t / T) ** 2  # rho (area)^-1 with area ~ (1 - SHRINK t/T)^2
    r0 = np.asarray(sim.state.r)
    interior = np.all(np.abs(r0 - 0.5) < 0.3, axis=1)
    rho = np.asarray(res.state.rho)[interior]
    assert np.max(np.abs(rho / exact - 1)) < 0.02


def test_non_finite_particle_stops_the_run_instead_of_reallocating(tmp_path):
    sim = compressing_simulation()
    sim.state = sim.state.replace(v=sim.state.v.at[7].set(jnp.nan))
    with pytest.raises(InstabilityError) as err:
        run(sim, out=tmp_path / "nan.h5", progress=False, log=None)
    assert "unstable at step 1 " in str(err.value) and "#7 at" in str(err.value)
    assert err.value.particles[0] == 7
