"""How big a scene is before anything is allocated: particle and disc counts from the
geometry alone, and the memory a run of that size takes.

The memory model is measured, not derived: peak resident memory of ``quanta run dam_break``
on CPU at dx = 0.02, 0.01, 0.005 m (2 844, 9 270, 32 922 particles, float32) was 800, 854
and 960 MiB: about 0.8 GiB of fixed cost (the Python process, JAX, compiled programs) and 4.5
to 8.4 KiB per particle; :data:`BYTES_PER_PARTICLE` takes the upper figure, and a float64
scene twice that.  Discs are counted like particles.  The neighbour search holds arrays over
its cells (half a reach wide, over the domain padded by two reaches on a non-periodic axis),
so a domain far larger than its particles needs (``core.neighbours``) costs memory too:
:data:`BYTES_PER_CELL` per cell.
"""
from __future__ import annotations

import math
import os

import h5py

from quanta_jax.physics.sph.kernels import KERNELS
from quanta_jax.scenes.derived import cutoff, wall_layers_needed
from quanta_jax.scenes.model import Scene

FIXED_BYTES = 0.8 * 2**30
BYTES_PER_CELL = 48  # a cell of the neighbour search: its start, count and slot table
BYTES_PER_PARTICLE = 8.5 * 2**10
MEMORY_FRACTION = 0.8  # of the machine's memory, the default limit of a scene's estimate


def machine_memory() -> float:
    """Physical memory of this machine [bytes] (16 GiB where the OS does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 16.0 * 2**30


def _lattice(extent: float, spacing: float) -> int:
    return max(0, round(extent / spacing))


def _fluid_count(scene: Scene, g) -> int:
    sp = g.spacing if g.spacing is not None else scene.numerics.dx
    (x0, y0), (x1, y1) = g.box
    nx, ny = _lattice(x1 - x0, sp), _lattice(y1 - y0, sp)
    if g.frame is None:
        return nx * ny
    if g.layers is not None:
        layers = g.layers
    elif scene.numerics.kernel in KERNELS:
        layers = wall_layers_needed(scene)
    else:  # the validator names the kernel
        layers = 3
    sides = {"bottom": nx, "top": nx, "left": ny, "right": ny}
    return sum((sides.get(s, 0) + 2 * layers) * layers for s in g.frame)


def _disc_count(g) -> int:
    if g.positions is not None:
        return len(g.positions)
    if g.file is not None:
        try:
            with h5py.File(g.file, "r") as f:
                return int(f["radii"].shape[0])
        except (OSError, KeyError):
            return 0  # validate_solid names the file problem
    if g.box is not None and g.radius:
        (x0, y0), (x1, y1) = g.box
        cell = (2 * g.radius) ** 2 * (math.sqrt(3) / 2 if g.packing == "hex" else 1.0)
        return int(abs((x1 - x0) * (y1 - y0)) / cell)
    return 0


def scene_size(scene: Scene) -> dict:
    """``{"particles": fluid and wall particles, "discs": discs, "bytes": estimate}``
    from the geometry (no positions built).  Call on a scene whose fields have their types
    (``scenes.field_types``); a spacing <= 0 counts as nothing (the validator names it)."""
    num = scene.numerics
    n = 0
    if scene.has_fluid and num.dx is not None and num.dx > 0:
        for g in scene.groups:
            sp = g.spacing if g.spacing is not None else num.dx
            if sp > 0:
                n += _fluid_count(scene, g)
        ob = scene.open_boundary
        if ob is not None:
            lo, hi = scene.domain.lo, scene.domain.hi
            lattice = _lattice(hi[0] - lo[0], num.dx) * _lattice(hi[1] - lo[1], num.dx)
            n += ob.pool if ob.pool is not None else max(int(0.06 * lattice), 0)
    discs = sum(_disc_count(g) for g in scene.discs)
    per = BYTES_PER_PARTICLE * (2 if num.precision == "float64" else 1)
    # (a reach <= 0 comes from a field the rules refuse next)
    cells = sum(_search_cells(scene, reach) for reach in _reaches(scene) if reach > 0)
    return {"particles": n, "discs": discs, "cells": cells,
            "bytes": FIXED_BYTES + per * (n + discs) + BYTES_PER_CELL * cells}


def _reaches(scene: Scene) -> list:
    """The reach (cutoff + skin) [m] of each neighbour list the scene's run builds."""
    num, out = scene.numerics, []
    if scene.has_fluid and num.dx is not None and num.dx > 0 and num.kernel in KERNELS:
        out.append(cutoff(scene) + num.skin * num.h_over_dx * num.dx)
    radii = [float(r) for g in scene.discs
             for r in ([g.radius] if g.radius else (g.radii if g.radii is not None else ()))]
    if "linear_contact" in scene.effects and radii and min(radii) > 0:
        out.append(2.0 * max(radii) + num.contact_skin * sum(radii) / len(radii))
    return out


def _search_cells(scene: Scene, reach: float) -> float:
    d = scene.domain
    cells = 1.0
    for lo, hi, periodic in zip(d.lo, d.hi, d.periodic):
        cells *= max(1.0, (hi - lo + (0.0 if periodic else 4.0 * reach)) / (0.5 * reach))
    return cells


def size_problems(scene: Scene, max_memory: float | None = None) -> list:
    """``[(field, message)]`` if the scene's memory estimate exceeds ``max_memory`` [bytes]
    (default :data:`MEMORY_FRACTION` of the machine's memory)."""
    limit = max_memory if max_memory is not None else MEMORY_FRACTION * machine_memory()
    size = scene_size(scene)
    if size["bytes"] <= limit:
        return []
    counted = size["bytes"] - BYTES_PER_CELL * size["cells"]
    if BYTES_PER_CELL * size["cells"] > counted:  # the domain, not the particles
        field, what = "domain", (f"its domain is {size['cells']:,.0f} cells of the neighbour "
                                 "search")
        fix = "shrink the domain to what the particles can reach"
    else:
        field = "numerics.dx" if size["particles"] >= size["discs"] else "discs"
        what = f"the scene would hold {size['particles']:,} particles and {size['discs']:,} discs"
        fix = "coarsen the resolution (a larger dx or disc radius) or shrink the geometry"
    return [(field, f"{what}, about {size['bytes'] / 2**30:,.1f} GiB of memory, above the "
             f"limit of {limit / 2**30:.1f} GiB: {fix}; to run it anyway raise the limit "
             "(quanta run --max-memory GIB, run(..., max_memory=bytes)).")]
