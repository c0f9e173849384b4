"""Pair terms conserve momentum pair by pair; artificial viscosity acts only on approaching
pairs and opposes the approach (Monaghan & Gingold 1983)."""
import jax.numpy as jnp
import numpy as np

from quanta_jax.core.neighbours import Pairs, scatter_terms
from quanta_jax.physics.sph.artificial_viscosity import artificial_viscous_acceleration
from quanta_jax.physics.sph.kernels import CUBIC_SPLINE


def _two(v_rel):
    r = jnp.array([[0.0, 0.0], [1.0, 0.0]])
    v = jnp.array([[0.5 * v_rel, 0.0], [-0.5 * v_rel, 0.0]])
    dr = (r[0] - r[1])[None]
    pairs = Pairs(i=jnp.array([0]), j=jnp.array([1]), mask=jnp.array([True]), dr=dr,
                  dist=jnp.array([1.0]), n=2)
    return pairs, v


def _av(v_rel, alpha=0.1):
    pairs, v = _two(v_rel)
    h = 1.3
    dw = CUBIC_SPLINE.dw(pairs.dist, h)
    terms = artificial_viscous_acceleration(pairs, dw, h, v, jnp.ones(2), jnp.ones(2),
                                            jnp.full(2, 10.0), alpha, 0.0)
    return np.asarray(scatter_terms(pairs, terms))


def test_artificial_viscosity_opposes_approach_and_conserves_momentum():
    a = _av(v_rel=1.0)  # particle 0 moves towards +x, particle 1 towards -x: approaching
    assert a[0, 0] < 0 < a[1, 0]
    np.testing.assert_allclose(a.sum(0), 0.0, atol=1e-7)
    np.testing.assert_allclose(_av(1.0, alpha=0.2), 2 * a, rtol=1e-6)  # linear in alpha


def test_artificial_viscosity_off_for_separating_pairs():
    np.testing.assert_array_equal(_av(v_rel=-1.0), 0.0)
