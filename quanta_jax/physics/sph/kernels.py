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

KERNELS = {k.name: k for k in (CUBIC_SPLINE,)}


def get_kernel(name: str) -> Kernel:
    return KERNELS[name]
