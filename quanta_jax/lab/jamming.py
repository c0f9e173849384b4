"""Mechanically stable frictionless disc packings in a box of flat walls, by energy
minimisation (for :mod:`quanta_jax.lab.genesis`).

The end state of P&C's damped cycling of a frictionless assembly (Potyondy & Cundall 2004,
sec. 3.1) is a local minimum of the contact energy at fixed radii,

  U(x) = sum_pairs K_n(R_i, R_j) d_ij^2 / 2 + sum_(disc, wall) K_w d_iw^2 / 2,
  d_ij = R_i + R_j - |x_j - x_i| > 0,   d_iw = R_i - (x_i - p_w).n_w > 0,

with the genesis contact law (``physics.bpm.linear_contact`` and ``wall_contact``, friction
0: K_n = 2 t min(R_i, R_j) E_c / (R_i + R_j), K_w = 2 t E_c, t = 1).  It is found here by
FIRE (Bitzek et al. 2006, Phys. Rev. Lett. 97:170201): unit-mass dynamics whose velocity is
mixed toward the force, stopped when the power F.v turns negative, with an adaptive step.
Near jamming (mean stress / E_c ~ 1e-6) the packing has very soft modes, which plain damped
dynamics relaxes slowly; FIRE brings the unbalanced-force ratio (PFC's criterion)

  mean_i |F_i| / mean_c |f_c|      (F_i the net force on disc i, f_c the contact forces)

below 1e-4 in 10^2-10^4 iterations per relaxation (rectangles of 100-4000 discs).
Inside, lengths are in units of R_min and stiffnesses in units of E_c (float64; an overlap
at 0.1 MPa is ~1e-9 m).  The contact list
is built on the host (k-d tree, cutoff 2 R_max + skin) and rebuilt when a disc has moved
half the skin.
"""
from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial import cKDTree

from quanta_jax.core.precision import real_dtype
from quanta_jax.physics.bpm.linear_contact import contact_stiffness
from quanta_jax.physics.bpm.wall_contact import wall_stiffness

# FIRE constants (Bitzek et al. 2006: N_min, f_inc, f_dec, alpha_start, f_alpha theirs);
# steps in units of 1 / sqrt(K / m) for a unit mass on a unit spring: explicit steps are
# stable below ~2 / sqrt(sum of a disc's stiffnesses) ~ 0.6 with ~6 contacts per disc
DT_START, DT_MAX, N_MIN, F_INC, F_DEC, ALPHA_START, F_ALPHA = 0.05, 0.25, 5, 1.1, 0.5, 0.1, 0.99
SKIN = 0.5  # neighbour-list skin, in units of R_max
FORCE_FLOOR = 1e5  # in units of the positions' rounding: below it a packing is unjammed


@dataclasses.dataclass
class Packing:
    """Relaxed centres (n, 2) [m], mean stress sigma_0 = tr(sigma) / 2 [Pa] (negative in
    compression; sigma = (1/A) sum_c (x_c - x_i) (x) f_c, P&C eq. 15), unbalanced-force
    ratio and FIRE iterations used."""

    positions: np.ndarray
    mean_stress: float
    ratio: float
    iterations: int


def packing_forces(x, radius, pairs, lo, hi):
    """Net forces (n, 2), pair normal forces (P,), wall normal forces (n, 4), pair
    distances (P,) and wall overlaps (n, 4, clipped at 0) of discs at
    ``x`` (n, 2) with ``radius`` (n,) in the box [lo, hi] (dimensionless: E_c = 1).
    ``pairs`` (P, 2) candidate pairs, padded with (0, 0) rows (ignored)."""
    i, j = pairs[:, 0], pairs[:, 1]
    valid = i != j
    d = x[j] - x[i]
    dist = jnp.where(valid, jnp.linalg.norm(jnp.where(valid[:, None], d, 1.0), axis=1), 1.0)
    kn, _ = contact_stiffness(1.0, 1.0, radius[i], radius[j], 1.0)
    f = jnp.where(valid, kn * jnp.maximum(radius[i] + radius[j] - dist, 0.0), 0.0)
    fij = (f / dist)[:, None] * d  # on j, away from i
    force = jnp.zeros_like(x).at[j].add(fij).at[i].add(-fij)
    kw, _ = wall_stiffness(1.0, 1.0, 1.0)
    # walls left, right, bottom, top: overlaps and inward normals
    over = jnp.stack([radius - (x[:, 0] - lo[0]), radius - (hi[0] - x[:, 0]),
                      radius - (x[:, 1] - lo[1]), radius - (hi[1] - x[:, 1])], 1)
    fw = kw * jnp.maximum(over, 0.0)
    force = force + jnp.stack([fw[:, 0] - fw[:, 1], fw[:, 2] - fw[:, 3]], 1)
    return force, f, fw, dist, jnp.maximum(over, 0.0)


_packing_forces = jax.jit(packing_forces)  # one compilation, not one per primitive


def mean_contact_force(f, fw):
    """mean_c |f_c| over the touching disc and wall contacts (0 with none)."""
    fc = jnp.concatenate([f, fw.ravel()])
    return jnp.sum(fc) / jnp.maximum(jnp.sum(fc > 0), 1)


def unbalanced_ratio(force, f, fw):
    """mean_i |F_i| / mean_c |f_c| over the touching contacts (0 with no contact)."""
    mean_fc = mean_contact_force(f, fw)
    mean_f = jnp.mean(jnp.linalg.norm(force, axis=1))
    return jnp.where(mean_fc > 0, mean_f / jnp.maximum(mean_fc, 1e-300), 0.0)


_unbalanced_ratio = jax.jit(unbalanced_ratio)


@jax.jit
def _fire(x, v, dt, alpha, n_pos, radius, pairs, lo, hi, tol, max_moved, max_iterations,
          force_floor):
    """FIRE iterations until the ratio is below ``tol``, the mean contact force below
    ``force_floor`` (unjammed to rounding: see :func:`relax`), a disc has moved
    ``max_moved`` from the start (the contact list is stale) or ``max_iterations``."""
    x_start = x

    def cond(c):
        x, _, _, _, _, it, ratio, fc = c
        moved = jnp.max(jnp.abs(x - x_start))
        return (ratio > tol) & (fc > force_floor) & (moved < max_moved) & (it < max_iterations)

    def body(c):
        x, v, dt, alpha, n_pos, it, _, _ = c
        force, f, fw, _, _ = packing_forces(x, radius, pairs, lo, hi)
        ratio = unbalanced_ratio(force, f, fw)
        fc = mean_contact_force(f, fw)
        power = jnp.sum(force * v)
        f_norm = jnp.linalg.norm(force)
        mixed = (1 - alpha) * v + alpha * jnp.linalg.norm(v) * force / jnp.maximum(f_norm,
                                                                                   1e-300)
        downhill = power > 0
        grow = downhill & (n_pos > N_MIN)
        # uphill: step back half a step, stop, shorten the step, reset the mixing
        x = jnp.where(downhill, x, x - 0.5 * dt * v)
        v = jnp.where(downhill, mixed, 0.0)
        dt = jnp.where(grow, jnp.minimum(dt * F_INC, DT_MAX), jnp.where(downhill, dt,
                                                                        dt * F_DEC))
        alpha = jnp.where(grow, alpha * F_ALPHA, jnp.where(downhill, alpha, ALPHA_START))
        n_pos = jnp.where(downhill, n_pos + 1, 0)
        v = v + dt * force
        return x + dt * v, v, dt, alpha, n_pos, it + 1, ratio, fc

    init = (x, v, dt, alpha, n_pos, jnp.int32(0), jnp.asarray(jnp.inf, x.dtype),
            jnp.asarray(jnp.inf, x.dtype))
    return jax.lax.while_loop(cond, body, init)


def _pairs(x, cutoff, capacity: int = 0):
    """Candidate pairs within ``cutoff``, padded with (0, 0) rows to ``capacity`` or to the
    next power of two (one shape per specimen size, so one compilation)."""
    pairs = cKDTree(x).query_pairs(cutoff, output_type="ndarray").reshape(-1, 2)
    size = max(capacity, _pow2(max(len(pairs), 64)))
    padded = np.zeros((size, 2), int)
    padded[:len(pairs)] = pairs
    return padded


def _pow2(n: int) -> int:
    return 1 << int(math.ceil(math.log2(max(n, 1))))


def relax(positions, radii, lo, hi, modulus: float, tol: float = 1e-4,
          max_iterations: int = 2_000_000) -> Packing:
    """Minimise the contact energy of discs ``radii`` [m] from ``positions`` [m] in the box
    [lo, hi] [m] (contact modulus E_c [Pa]) until the unbalanced-force ratio is below
    ``tol``; see the module docstring.  Just above the jamming point the overlaps shrink
    to the rounding of the positions (eps |x|), which then sets a floor under the ratio
    (measured: overlaps ~1e-13 R_min, ratio stuck at 0.013-0.04); a packing whose mean
    contact force falls below ``FORCE_FLOOR`` eps |x|_max E_c R_min t (a mean stress of
    ~1e-9 E_c, ~1e-3 of P&C's 0.1 MPa) is returned as it is: unjammed for the stress
    search, which never keeps it."""
    dtype = real_dtype("float64")
    unit = float(np.min(radii))
    r = np.asarray(radii, float) / unit
    x = np.asarray(positions, float) / unit
    lo_, hi_ = np.asarray(lo, float) / unit, np.asarray(hi, float) / unit
    skin = SKIN * r.max()
    v = jnp.zeros(x.shape, dtype)
    dt, alpha = jnp.asarray(DT_START, dtype), jnp.asarray(ALPHA_START, dtype)
    n_pos = jnp.int32(0)
    used, ratio, fc = 0, math.inf, math.inf
    args = [jnp.asarray(a, dtype) for a in (r, lo_, hi_)]
    floor = FORCE_FLOOR * float(np.finfo(np.float64).eps) * float(
        np.max(np.abs(np.concatenate([lo_, hi_]))))
    while ratio > tol and fc > floor:
        if used >= max_iterations:
            raise RuntimeError(f"jamming: unbalanced-force ratio {ratio:.3g} after {used} FIRE "
                               f"iterations (goal {tol:g})")
        # ~4 candidate pairs per disc at porosity 0.16 within 2.5 R_max
        pairs = jnp.asarray(_pairs(x, 2 * r.max() + skin, _pow2(6 * len(r))))
        xj, v, dt, alpha, n_pos, it, ratio, fc = _fire(
            jnp.asarray(x, dtype), v, dt, alpha, n_pos, args[0], pairs, args[1], args[2],
            tol, skin / 2, max_iterations - used, floor)
        x, used, ratio, fc = np.asarray(xj), used + int(it), float(ratio), float(fc)
    sigma, ratio = packing_stress(x * unit, radii, lo, hi, modulus)
    return Packing(x * unit, sigma, ratio, used)


def packing_stress(positions, radii, lo, hi, modulus: float) -> tuple:
    """(mean stress sigma_0 [Pa], unbalanced-force ratio) of a packing in the box [lo, hi]:
    sigma_0 = -(1/2A) sum_c |branch| f_c, the branch the centre distance of a pair and
    R - d of a wall contact."""
    dtype = real_dtype("float64")
    unit = float(np.min(radii))
    x, r = np.asarray(positions) / unit, np.asarray(radii) / unit
    lo_, hi_ = np.asarray(lo, float) / unit, np.asarray(hi, float) / unit
    pairs = jnp.asarray(_pairs(x, 2 * r.max() * (1 + 1e-9)))
    force, f, fw, dist, over = _packing_forces(*(jnp.asarray(a, dtype) for a in (x, r)), pairs,
                                               *(jnp.asarray(a, dtype) for a in (lo_, hi_)))
    ratio = float(_unbalanced_ratio(force, f, fw))
    f, fw, dist, over = (np.asarray(a) for a in (f, fw, dist, over))
    trace = -(np.sum(f * dist) + np.sum(fw * (r[:, None] - over)))
    area = float(np.prod(hi_ - lo_))
    # dimensionless forces (units E_c R_min t) and lengths (R_min): the stress in units E_c
    return float(modulus * trace / (2 * area)), ratio
