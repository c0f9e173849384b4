"""Kernel normalisation (integral of W = 1), lattice consistency, compact support."""
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.physics.sph.kernels import KERNELS


@pytest.mark.parametrize("name", list(KERNELS))
def test_kernel_integrates_to_one(name):
    k = KERNELS[name]
    h = 0.7
    r = np.linspace(0, k.support * h, 20001)
    w = np.asarray(k.w(jnp.asarray(r), h), dtype=np.float64)
    integral = np.trapezoid(2 * np.pi * r * w, r)
    assert abs(integral - 1.0) < 1e-6


@pytest.mark.parametrize("name", list(KERNELS))
def test_kernel_derivative_matches_finite_difference_and_support(name):
    k = KERNELS[name]
    h = 1.3
    r = np.linspace(0.05, k.support * h * 1.2, 400)
    w = np.asarray(k.w(jnp.asarray(r, jnp.float32), h), dtype=np.float64)
    dw = np.asarray(k.dw(jnp.asarray(r, jnp.float32), h), dtype=np.float64)
    fd = np.gradient(w, r)
    np.testing.assert_allclose(dw[2:-2], fd[2:-2], atol=2e-3 * np.abs(dw).max())
    outside = r > k.support * h
    assert np.all(w[outside] == 0) and np.all(dw[outside] == 0)


@pytest.mark.parametrize("name", list(KERNELS))
def test_lattice_partition_of_unity_and_zero_gradient(name):
    k = KERNELS[name]
    dx = 1.0
    h = k.h_over_dx * dx  # each kernel at its usual resolution
    g = np.arange(-8, 9) * dx
    X, Y = np.meshgrid(g, g)
    d = np.stack([X.ravel(), Y.ravel()], 1)
    r = np.linalg.norm(d, axis=1)
    w = np.asarray(k.w(jnp.asarray(r), h))
    dw = np.asarray(k.dw(jnp.asarray(r), h))
    assert abs(np.sum(dx * dx * w) - 1.0) < 0.01
    grad = np.sum(dx * dx * (dw / np.where(r > 0, r, 1))[:, None] * d, axis=0)
    assert np.all(np.abs(grad) < 1e-6)
