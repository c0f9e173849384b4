"""Differentiable elastic moduli of a bonded specimen by the equilibrium route: E and nu
from the static linear response of the seated specimen to a small platen increment.

1. Seat (``elastic_test``, host side, not differentiated): the specimen of
   ``lab.virtual_tests.platen_scene`` is squeezed until the platen stress reaches
   ``seat_stress``, then the platens (flat walls) stop and the assembly relaxes under local
   damping.  A poly-disperse specimen's ends are not flat, so the platens first bed in;
   seating keeps that out of the modulus.
2. Measure (``elastic_response(test, params)``, jit/grad/vmap-able): the platens advance
   by +-delta (a strain of 1e-6) and one specimen disc near the centre is pinned laterally
   (smooth platens leave a rigid sideways drift); ``lab.static.linear_response`` solves
   K x = 0 for the other discs, K from the bonds and every contact (disc and wall)
   touching at the seated state.  Then

       E  = d sigma / d eps_a,   nu = d eps_l / d eps_a,

   sigma the mean platen reaction over W t, eps_a = -du_y/dy and eps_l = du_x/dx the
   least-squares displacement gradients over the central half of the specimen (gauges
   away from the platens).  It is the tangent modulus at the seat stress, which for a
   bonded specimen below its crack-initiation stress equals the secant modulus the dynamic
   test reports at 50 % of the peak (compared in tests/test_elastic.py).

The gradient is implicit (``lax.custom_linear_solve``) and exact; no rollout is
differentiated, so local damping in the seating does not matter.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.chunks import advance, make_chunk
from quanta_jax.lab.ensemble import stack_members
from quanta_jax.lab.static import linear_response
from quanta_jax.lab.virtual_tests import BOTTOM, TOP, Loading, platen_load, platen_scene
from quanta_jax.scenes.model import Solid

INCREMENT = 1e-6  # platen strain of the linear increment
SEATING = Loading(platen_speed=0.1)


@dataclasses.dataclass
class ElasticTest:
    """A seated specimen; ``measure(params)`` gives E and nu (jit/grad/vmap-able)."""

    sim: object
    state: object
    nbrs: object
    width: float
    height: float
    seat_stress: float
    gauge: np.ndarray  # weights of the gauge discs (central half of the specimen)
    constrained: np.ndarray  # (N, 3) degrees of freedom held (a disc pinned laterally)
    moved: np.ndarray  # (W, 2) the platens' increment

    def measure(self, params) -> dict:
        return elastic_response(self, params)


def elastic_test(positions, radii, solid: Solid, seat_stress: float = 5e6,
                 loading: Loading = SEATING, relax_records: int = 20):
    """Seat the specimen (see the module docstring) and return the :class:`ElasticTest`."""
    positions, radii = np.asarray(positions, float), np.asarray(radii, float)
    height = float((positions[:, 1] + radii).max() - (positions[:, 1] - radii).min())
    width = float((positions[:, 0] + radii).max() - (positions[:, 0] - radii).min())
    sim = prepare(platen_scene(positions, radii, solid, loading, "elastic"))

    def observe(s, n, p):
        return {"stress": platen_load(s.walls) / (width * sim.scene.thickness),
                "kinetic": jnp.sum(s.mass * jnp.sum(s.v**2, -1))}

    chunk = make_chunk(sim, 10, 50, observe)
    state, nbrs = sim.state, sim.nbrs
    for _ in range(2000):
        state, nbrs, obs = advance(sim, chunk, state, nbrs)
        if obs["stress"][-1] >= seat_stress:
            break
    else:
        raise RuntimeError(f"the platens did not reach the seat stress {seat_stress:g} Pa")
    state = state.replace(walls=state.walls.replace(velocity=jnp.zeros_like(
        state.walls.velocity)))
    relax = make_chunk(sim, relax_records, 50, observe)
    state, nbrs, _ = advance(sim, relax, state, nbrs)
    r = np.asarray(state.r)
    y_mid = 0.5 * (r[:, 1].min() + r[:, 1].max())
    x_mid = 0.5 * (r[:, 0].min() + r[:, 0].max())
    gauge = (np.abs(r[:, 1] - y_mid) < 0.25 * height).astype(float)
    centre = int(np.argmin(np.hypot(r[:, 0] - x_mid, r[:, 1] - y_mid)))
    constrained = np.zeros((state.n, 3), bool)
    constrained[centre, 0] = True
    delta = 0.5 * INCREMENT * height
    moved = np.zeros((2, 2))
    moved[BOTTOM, 1] = delta
    moved[TOP, 1] = -delta
    return ElasticTest(sim=sim, state=state, nbrs=nbrs, width=width,
                       height=height, seat_stress=seat_stress, gauge=gauge,
                       constrained=constrained, moved=moved)


def _slope(w, x, u):
    """Least-squares du/dx over the discs weighted by ``w``."""
    xm, um = jnp.sum(w * x) / jnp.sum(w), jnp.sum(w * u) / jnp.sum(w)
    return jnp.sum(w * (x - xm) * (u - um)) / jnp.sum(w * (x - xm) ** 2)


def elastic_response(test: ElasticTest, params) -> dict:
    """``{"youngs_modulus", "poisson_ratio"}`` of the seated specimen (see the module)."""
    return _response(test.sim, params, test.state, test.nbrs, test.gauge, test.constrained,
                     test.moved, test.width)


def _response(sim, params, s, nbrs, gauge, constrained, moved, width) -> dict:
    gauge = jnp.asarray(gauge, s.u.dtype)
    x, _, d_reaction = linear_response(sim, s, nbrs, params, constrained,
                                       jnp.zeros(jnp.shape(constrained)), moved)
    d_load = 0.5 * (d_reaction[TOP, 1] - d_reaction[BOTTOM, 1])
    d_sigma = d_load / (width * sim.scene.thickness)
    rr = s.r0 + s.u
    eps_a = -_slope(gauge, rr[:, 1], x[:, 1])
    eps_l = _slope(gauge, rr[:, 0], x[:, 0])
    return {"youngs_modulus": d_sigma / eps_a, "poisson_ratio": eps_l / eps_a}


@dataclasses.dataclass
class EnsembleElasticTest:
    """K seated specimens as one batch (``lab.ensemble``); ``measure(params)`` gives each
    member's E and nu, shape (K,), in one vmapped program (jit/grad-able)."""

    ensemble: object
    tests: list  # the members' own ElasticTest (sequential references, seating record)
    gauge: np.ndarray  # (K, N)
    constrained: np.ndarray  # (K, N, 3)
    moved: np.ndarray  # (K, W, 2)
    width: np.ndarray  # (K,)

    def measure(self, params) -> dict:
        ens = self.ensemble
        return jax.vmap(lambda *a: _response(ens.sim, params, *a))(
            ens.state, ens.nbrs, self.gauge, self.constrained, self.moved, self.width)


def ensemble_elastic_test(specimens, solid: Solid, **options) -> EnsembleElasticTest:
    """:func:`elastic_test` (``options`` its keywords) on every specimen (objects with
    ``positions`` and ``radii``), stacked; padding discs are held and gauge nothing."""
    tests = [elastic_test(sp.positions, sp.radii, solid, **options) for sp in specimens]
    ens = stack_members([t.sim for t in tests], [t.state for t in tests],
                        [t.nbrs for t in tests], same_time_step=False)
    n_total = ens.state.r0.shape[1]

    def padded(a, fill):
        pad = np.full((n_total - a.shape[0],) + a.shape[1:], fill, a.dtype)
        return np.concatenate([a, pad])

    return EnsembleElasticTest(
        ensemble=ens, tests=tests,
        gauge=np.stack([padded(t.gauge, 0.0) for t in tests]),
        constrained=np.stack([padded(t.constrained, True) for t in tests]),
        moved=np.stack([t.moved for t in tests]),
        width=np.array([t.width for t in tests]))
