"""Particle placement on the scene lattice (cell centres of spacing dx)."""
from __future__ import annotations

import numpy as np

SIDES = ("bottom", "top", "left", "right")


def cells(lo: float, hi: float, dx: float) -> int:
    """Number of lattice cells between lo and hi (hi - lo must be a multiple of dx)."""
    return int(round((hi - lo) / dx))


def lattice_box(lo, hi, dx) -> np.ndarray:
    """Cell centres filling [lo, hi] (an (n, 2) array, x fastest)."""
    nx, ny = cells(lo[0], hi[0], dx), cells(lo[1], hi[1], dx)
    x = lo[0] + (np.arange(nx) + 0.5) * dx
    y = lo[1] + (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(x, y)
    return np.stack([X.ravel(), Y.ravel()], axis=1)


def wall_frame(lo, hi, dx, layers: int, sides) -> np.ndarray:
    """``layers`` rows of cell centres outside [lo, hi] on the given sides, with corners
    where two listed sides meet: the lattice of the box grown by the layers, without the
    cells inside [lo, hi] (in lattice order, x fastest), built row by row so that memory
    follows the frame, not the box."""
    ext = layers * dx
    elo = (lo[0] - ext * ("left" in sides), lo[1] - ext * ("bottom" in sides))
    ehi = (hi[0] + ext * ("right" in sides), hi[1] + ext * ("top" in sides))
    nx, ny = cells(elo[0], ehi[0], dx), cells(elo[1], ehi[1], dx)
    x = elo[0] + (np.arange(nx) + 0.5) * dx
    edge_x = x[(x <= lo[0]) | (x >= hi[0])]
    first = np.arange(min(ny, layers + 1), dtype=float)  # row counts can exceed int64
    below = int(np.sum(elo[1] + (first + 0.5) * dx <= lo[1]))
    above = min(int(np.sum(elo[1] + (ny - 0.5 - first) * dx >= hi[1])), ny - below)
    inner = ny - below - above

    def rows(start, count, xs):
        X, Y = np.meshgrid(xs, elo[1] + (float(start) + np.arange(count) + 0.5) * dx)
        return np.stack([X.ravel(), Y.ravel()], axis=1)

    parts = [rows(0, below, x)]
    if len(edge_x) and inner > 0:
        parts.append(rows(below, inner, edge_x))
    parts.append(rows(ny - above, above, x))
    return np.concatenate(parts)


def square_packing(lo, hi, radius: float) -> np.ndarray:
    """Touching discs of ``radius`` on a square lattice filling [lo, hi] (x fastest)."""
    return lattice_box(lo, hi, 2.0 * radius)


def hex_packing(lo, hi, radius: float) -> np.ndarray:
    """Touching discs on a hexagonal lattice (rows 2R apart in x, sqrt(3) R in y, every
    other row shifted by R) whose discs lie inside [lo, hi]."""
    d, dy = 2.0 * radius, np.sqrt(3.0) * radius
    ny = int(np.floor((hi[1] - lo[1] - d) / dy + 1e-9)) + 1
    rows = []
    for k in range(ny):
        x0 = lo[0] + radius + (radius if k % 2 else 0.0)
        nx = int(np.floor((hi[0] - radius - x0) / d + 1e-9)) + 1
        x = x0 + d * np.arange(nx)
        rows.append(np.stack([x, np.full(nx, lo[1] + radius + k * dy)], 1))
    return np.concatenate(rows) if rows else np.zeros((0, 2))
