"""Virtual boundary particles with extrapolated no-slip velocity (Morris, Fox & Zhu 1997,
J. Comput. Phys. 136:214, sec. 3.1).

Wall particles take part in every sum; their density evolves by continuity like the fluid's
(so they carry a pressure from the equation of state) but they do not move.  In the viscous
term only, a wall particle B seen from fluid particle A carries the velocity extrapolated
across the wall surface, so that the relative velocity is

    v_AB = beta (v_A - v_wall),   beta = min(beta_max, 1 + d_B / d_A),

with d_A, d_B the normal distances of A and B from the wall surface.  Morris et al. cap
beta at beta_max = 1.5 to keep the viscous force finite as d_A -> 0; on a flat wall that cap
also weakens the wall shear (measured, Poiseuille at 20 across: 5.6 % steady L2 error with
1.5, 0.50 % without a cap), so beta_max is a scene parameter.  Each wall particle
stores its inward unit normal n_B and depth d_B below the surface (set from the scene
geometry), so d_A = n_B . (r_A - r_B) - d_B.
"""
from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from quanta_jax.core.neighbours import Pairs


def morris_velocity_scale(pairs: Pairs, is_fluid, normal, depth, beta_max):
    """Per-pair factor beta on v_ij (1 for fluid-fluid and wall-wall pairs)."""
    fi, fj = is_fluid[pairs.i], is_fluid[pairs.j]
    # seen from the wall particle b of a fluid-wall pair, r_a - r_b = +dr if a = i else -dr
    a_is_i = fi & ~fj
    b = jnp.where(a_is_i, pairs.j, pairs.i)
    r_ab = jnp.where(a_is_i[:, None], pairs.dr, -pairs.dr)
    d_b = depth[b]
    d_a = (normal[b] * r_ab).sum(-1) - d_b
    beta = jnp.where(d_a > 0, jnp.minimum(beta_max, 1.0 + d_b / jnp.maximum(d_a, 1e-30)),
                     beta_max)
    return jnp.where(fi != fj, beta, 1.0)


def wall_normals(points, box_lo, box_hi):
    """Inward unit normal and depth of wall particles at ``points`` (numpy) outside the fluid
    box [box_lo, box_hi]: from each point to its nearest point on the box."""
    q = np.clip(points, box_lo, box_hi)
    d = q - points
    depth = np.linalg.norm(d, axis=1)
    return d / np.maximum(depth, 1e-300)[:, None], depth
