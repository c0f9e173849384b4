"""Multi-fluid volume form (Colagrossi & Landrini 2003): reduces to the single-fluid forms
for one density, and keeps a resting two-fluid interface at uniform pressure force-free
where the single-fluid form pushes it."""
import jax.numpy as jnp
import numpy as np

from quanta_jax.core.neighbours import Pairs, scatter_terms
from quanta_jax.physics.sph.continuity import continuity_density_rate
from quanta_jax.physics.sph.kernels import CUBIC_SPLINE
from quanta_jax.physics.sph.multiphase import (
    volume_continuity_density_rate,
    volume_pressure_acceleration,
)
from quanta_jax.physics.sph.pressure import pressure_acceleration

DX = 0.01
H = 1.3 * DX


def _lattice(n=12):
    x = (np.arange(n) + 0.5) * DX
    X, Y = np.meshgrid(x, x)
    r = np.stack([X.ravel(), Y.ravel()], 1)
    i, j = np.triu_indices(len(r), 1)
    dr = r[i] - r[j]
    dist = np.linalg.norm(dr, axis=1)
    keep = dist < 2 * H
    i, j, dr, dist = i[keep], j[keep], dr[keep], dist[keep]
    pairs = Pairs(i=jnp.asarray(i), j=jnp.asarray(j), mask=jnp.ones(len(i), bool),
                  dr=jnp.asarray(dr), dist=jnp.asarray(dist), n=len(r))
    return r, pairs, jnp.asarray(CUBIC_SPLINE.dw(dist, H))


def _interior(r, margin=3):
    lo, hi = margin * DX, r.max() - margin * DX + 0.5 * DX
    return np.all((r > lo) & (r < hi), axis=1)


def test_one_density_reduces_to_single_fluid_forms():
    r, pairs, dw = _lattice()
    n = len(r)
    rng = np.random.default_rng(0)
    rho = jnp.asarray(1000.0 * (1 + 0.01 * rng.standard_normal(n)))
    mass = jnp.full(n, 1000.0 * DX * DX)
    v = jnp.asarray(rng.standard_normal((n, 2)))
    p = jnp.asarray(rng.standard_normal(n) * 100.0)
    vol = mass / rho
    # same density everywhere: rho_i V_j = m_j and V_j / rho_i = m_j / (rho_i rho_j)
    rho_u = jnp.full(n, 1000.0)
    vol_u = mass / rho_u
    a = scatter_terms(pairs, volume_continuity_density_rate(pairs, dw, v, rho_u,
                                                            vol_u[pairs.i], vol_u[pairs.j]))
    b = scatter_terms(pairs, continuity_density_rate(pairs, dw, v, mass))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-5 * float(jnp.abs(b).max()))
    # pressure: -(V_j / rho_i)(p_i + p_j) equals -m_j (p_i / rho_i^2 + p_j / rho_j^2) when
    # rho_i = rho_j; with varying rho the two differ (the forms are not the same equation)
    a = scatter_terms(pairs, volume_pressure_acceleration(pairs, dw, p, rho_u, vol_u[pairs.i],
                                                          vol_u[pairs.j]))
    b = scatter_terms(pairs, pressure_acceleration(pairs, dw, p, rho_u, mass))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-5 * float(jnp.abs(b).max()))
    c = scatter_terms(pairs, volume_pressure_acceleration(pairs, dw, p, rho, vol[pairs.i],
                                                          vol[pairs.j]))
    assert float(jnp.abs(c - b).max()) > 1e-3 * float(jnp.abs(b).max())


def test_two_fluid_interface_at_uniform_pressure_is_force_free():
    """Light (1000) left, heavy (1466) right, both at rest density on one lattice (equal
    volumes dx^2) and one pressure: the exact force is zero.  The volume form gives zero to
    round-off in the interior; the single-fluid form pushes the interface particles."""
    r, pairs, dw = _lattice()
    n = len(r)
    rho = jnp.asarray(np.where(r[:, 0] < 0.06, 1000.0, 1466.0))
    mass = rho * DX * DX
    vol = mass / rho
    p = jnp.full(n, 5000.0)
    inner = _interior(r)
    scale = 5000.0 / (1000.0 * DX)  # p / (rho dx), the size of one neighbour's push
    multi = np.asarray(scatter_terms(pairs, volume_pressure_acceleration(
        pairs, dw, p, rho, vol[pairs.i], vol[pairs.j])))[inner]
    single = np.asarray(scatter_terms(pairs, pressure_acceleration(pairs, dw, p, rho,
                                                                   mass)))[inner]
    assert np.abs(multi).max() < 1e-5 * scale  # float32 round-off
    assert np.abs(single).max() > 0.05 * scale
