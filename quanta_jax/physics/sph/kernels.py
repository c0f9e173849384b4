"""SPH smoothing kernels in 2D.

Each kernel gives ``w(r, h)`` and ``dw(r, h) = dW/dr`` (a radial derivative, so that
grad_i W_ij = dw * (r_i - r_j) / r) and its support radius in units of h.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable

import jax.numpy as jnp


@dataclasses.dataclass(frozen=True)
class Kernel:
    name: str
    support: float  # compact support radius / h
    w: Callable
    dw: Callable
    # h / dx at which the lattice sum of W is 1 to ~0.1 % (the usual choice)
    h_over_dx: float = 1.3


def _cubic_w(r, h):
    """W4 cubic spline (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543).

    W = sigma [(2 - q)^3 / 4 - (1 - q)^3 for q < 1], sigma = 10 / (7 pi h^2), support 2h.
    """
    q = r / h
    sigma = 10.0 / (7.0 * math.pi) / (h * h)
    a = jnp.clip(2.0 - q, 0.0, None)
    b = jnp.clip(1.0 - q, 0.0, None)
    return sigma * (0.25 * a**3 - b**3)


def _cubic_dw(r, h):
    q = r / h
    sigma = 10.0 / (7.0 * math.pi) / (h * h)
    a = jnp.clip(2.0 - q, 0.0, None)
    b = jnp.clip(1.0 - q, 0.0, None)
    return sigma * (-0.75 * a**2 + 3.0 * b**2) / h


CUBIC_SPLINE = Kernel("cubic_spline", 2.0, _cubic_w, _cubic_dw)

_GAUSS_TAIL = math.exp(-9.0)
_GAUSS_SIGMA = 1.0 / (math.pi * (1.0 - 10.0 * _GAUSS_TAIL))


def _gauss_w(r, h):
    """Gaussian (Gingold & Monaghan 1977/1982), truncated at 3h and shifted to vanish there:
    W = sigma (exp(-q^2) - exp(-9)), sigma = 1 / (pi h^2 (1 - 10 exp(-9))) so that it still
    integrates to one; the truncation drops 1.2e-4 of the untruncated kernel's mass, and
    dW/dr jumps by 6 exp(-9) sigma / h (7e-4 of its peak) at q = 3."""
    q = r / h
    return jnp.where(q < 3.0, _GAUSS_SIGMA / (h * h) * (jnp.exp(-q * q) - _GAUSS_TAIL), 0.0)


def _gauss_dw(r, h):
    q = r / h
    return jnp.where(q < 3.0, _GAUSS_SIGMA / (h * h) * (-2.0 * q * jnp.exp(-q * q)) / h, 0.0)


GAUSSIAN = Kernel("gaussian", 3.0, _gauss_w, _gauss_dw, h_over_dx=1.0)

_QUINTIC_SIGMA = 7.0 / (478.0 * math.pi)


def _quintic_w(r, h):
    """Piecewise quintic spline (Morris 1994; Morris, Fox & Zhu 1997 eq. 5):
    W = sigma [(3 - q)^5 - 6 (2 - q)^5 + 15 (1 - q)^5] (terms only while positive),
    sigma = 7 / (478 pi h^2), support 3h."""
    q = r / h
    a, b, c = (jnp.clip(k - q, 0.0, None) for k in (3.0, 2.0, 1.0))
    return _QUINTIC_SIGMA / (h * h) * (a**5 - 6.0 * b**5 + 15.0 * c**5)


def _quintic_dw(r, h):
    q = r / h
    a, b, c = (jnp.clip(k - q, 0.0, None) for k in (3.0, 2.0, 1.0))
    return _QUINTIC_SIGMA / (h * h) * (-5.0 * a**4 + 30.0 * b**4 - 75.0 * c**4) / h


QUINTIC = Kernel("quintic", 3.0, _quintic_w, _quintic_dw, h_over_dx=1.0)

_WENDLAND_SIGMA = 7.0 / (4.0 * math.pi)


def _wendland_w(r, h):
    """Wendland C2 in 2D (Wendland 1995; Dehnen & Aly 2012): W = sigma (1 - q/2)^4 (2q + 1),
    sigma = 7 / (4 pi h^2), support 2h.  Not in QUANTA; positive Fourier transform, so no
    pairing instability, often the most stable choice."""
    q = r / h
    a = jnp.clip(1.0 - 0.5 * q, 0.0, None)
    return _WENDLAND_SIGMA / (h * h) * a**4 * (2.0 * q + 1.0)


def _wendland_dw(r, h):
    q = r / h
    a = jnp.clip(1.0 - 0.5 * q, 0.0, None)
    return _WENDLAND_SIGMA / (h * h) * (-5.0 * q * a**3) / h


# its lattice sum is off by 1.0 % at h = 1.3 dx, 0.5 % at 1.5 dx, 0.12 % at 2 dx (measured)
WENDLAND_C2 = Kernel("wendland_c2", 2.0, _wendland_w, _wendland_dw, h_over_dx=2.0)

KERNELS = {k.name: k for k in (CUBIC_SPLINE, GAUSSIAN, QUINTIC, WENDLAND_C2)}


def get_kernel(name: str) -> Kernel:
    return KERNELS[name]
