"""Differentiable elastic moduli of a bonded specimen by the equilibrium route: E and nu
from the static linear response of the seated specimen to a small platen increment.

1. Seat (``elastic_test``, host side, not differentiated): the specimen of
   ``lab.virtual_tests.platen_scene`` is squeezed until the platen stress reaches
   ``seat_stress``, then the platens stop and the assembly relaxes under local damping.
   Disc platens are rows of discs, so a poly-disperse specimen first closes gaps of up to
   ~R_min; seating keeps that bedding-in out of the modulus.
2. Measure (``elastic_response(test, params)``, jit/grad/vmap-able): the platens advance
   by +-delta (a strain of 1e-6) and one specimen disc near the centre is pinned laterally
   (smooth platens leave a rigid sideways drift); ``lab.static.linear_response`` solves
   K x = 0 for the other discs, K from the bonds and every contact touching at the seated
   state.  Then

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

import jax.numpy as jnp
import numpy as np

from quanta_jax.driver.simulation import prepare
from quanta_jax.lab.chunks import advance, make_chunk
from quanta_jax.lab.static import linear_response
from quanta_jax.lab.virtual_tests import Loading, platen_scene
from quanta_jax.scenes.model import Solid

INCREMENT = 1e-6  # platen strain of the linear increment
SEATING = Loading(platen_speed=0.1)


@dataclasses.dataclass
class ElasticTest:
    """A seated specimen; ``measure(params)`` gives E and nu (jit/grad/vmap-able)."""

    sim: object
    state: object
    nbrs: object
    group: np.ndarray  # 0 bottom platen, 1 top platen, 2 specimen
    width: float
    height: float
    seat_stress: float
    gauge: np.ndarray  # weights of the gauge discs (central half of the specimen)
    constrained: np.ndarray  # (N, 3) degrees of freedom held or moved
    moved: np.ndarray  # (N, 3) their increment

    def measure(self, params) -> dict:
        return elastic_response(self, params)


def _groups(scene):
    sizes = [len(g.positions) for g in scene.discs]
    return np.repeat(np.arange(len(sizes)), sizes)


def elastic_test(positions, radii, solid: Solid, seat_stress: float = 5e6,
                 loading: Loading = SEATING, relax_records: int = 20):
    """Seat the specimen (see the module docstring) and return the :class:`ElasticTest`."""
    positions, radii = np.asarray(positions, float), np.asarray(radii, float)
    height = float((positions[:, 1] + radii).max() - (positions[:, 1] - radii).min())
    width = float((positions[:, 0] + radii).max() - (positions[:, 0] - radii).min())
    sim = prepare(platen_scene(positions, radii, solid, loading, "elastic"))
    group = _groups(sim.scene)
    top, bottom = jnp.asarray(group == 1), jnp.asarray(group == 0)
    platen = jnp.asarray(group < 2)

    def observe(s, n, p):
        load = 0.5 * (jnp.sum(jnp.where(top, s.force[:, 1], 0.0))
                      - jnp.sum(jnp.where(bottom, s.force[:, 1], 0.0)))
        ke = jnp.sum(jnp.where(platen, 0.0, s.mass * jnp.sum(s.v**2, -1)))
        return {"stress": load / (width * sim.scene.thickness), "kinetic": ke}

    chunk = make_chunk(sim, 10, 50, observe)
    state, nbrs = sim.state, sim.nbrs
    for _ in range(2000):
        state, nbrs, obs = advance(sim, chunk, state, nbrs)
        if obs["stress"][-1] >= seat_stress:
            break
    else:
        raise RuntimeError(f"the platens did not reach the seat stress {seat_stress:g} Pa")
    state = state.replace(v=jnp.where(platen[:, None], 0.0, state.v))
    relax = make_chunk(sim, relax_records, 50, observe)
    state, nbrs, _ = advance(sim, relax, state, nbrs)
    r = np.asarray(state.r)
    spec = group == 2
    y_mid = 0.5 * (r[spec, 1].min() + r[spec, 1].max())
    x_mid = 0.5 * (r[spec, 0].min() + r[spec, 0].max())
    gauge = (spec & (np.abs(r[:, 1] - y_mid) < 0.25 * height)).astype(float)
    centre = int(np.argmin(np.where(spec, np.hypot(r[:, 0] - x_mid, r[:, 1] - y_mid),
                                    np.inf)))
    constrained = np.zeros((state.n, 3), bool)
    constrained[group < 2] = True
    constrained[centre, 0] = True
    delta = 0.5 * INCREMENT * height
    moved = np.zeros((state.n, 3))
    moved[group == 0, 1] = delta
    moved[group == 1, 1] = -delta
    return ElasticTest(sim=sim, state=state, nbrs=nbrs, group=group, width=width,
                       height=height, seat_stress=seat_stress, gauge=gauge,
                       constrained=constrained, moved=moved)


def _slope(w, x, u):
    """Least-squares du/dx over the discs weighted by ``w``."""
    xm, um = jnp.sum(w * x) / jnp.sum(w), jnp.sum(w * u) / jnp.sum(w)
    return jnp.sum(w * (x - xm) * (u - um)) / jnp.sum(w * (x - xm) ** 2)


def elastic_response(test: ElasticTest, params) -> dict:
    """``{"youngs_modulus", "poisson_ratio"}`` of the seated specimen (see the module)."""
    s = test.state
    gauge = jnp.asarray(test.gauge, s.u.dtype)
    x, df = linear_response(test.sim, s, test.nbrs, params, test.constrained, test.moved)
    top, bottom = jnp.asarray(test.group == 1), jnp.asarray(test.group == 0)
    d_load = 0.5 * (jnp.sum(jnp.where(top, df[:, 1], 0.0))
                    - jnp.sum(jnp.where(bottom, df[:, 1], 0.0)))
    d_sigma = d_load / (test.width * test.sim.scene.thickness)
    rr = s.r0 + s.u
    eps_a = -_slope(gauge, rr[:, 1], x[:, 1])
    eps_l = _slope(gauge, rr[:, 0], x[:, 0])
    return {"youngs_modulus": d_sigma / eps_a, "poisson_ratio": eps_l / eps_a}
