"""Material genesis: dense, isotropically stressed, poly-disperse disc specimens.

Potyondy & Cundall 2004 (Int. J. Rock Mech. Min. Sci. 41:1329), sec. 3.1, in 2D (unit
thickness), with static equilibria in place of their damped cycling:

1. Compact initial assembly.  N discs with nominal radii uniform in [R_min, R_max], N chosen
   so that at full size they cover (1 - n) of the vessel (n the target porosity, 0.16); the
   radius scale s0 is set so that sum(pi (s0 R_i)^2) = (1 - n) A exactly.  The discs are
   placed at random, without overlap, at half size inside a vessel of four fixed flat
   frictionless walls (``physics.bpm.wall_contact``, as P&C's PFC walls), grown at once to
   full size and relaxed: too dense, the packing is jammed at ~0.5 GPa.  (In a small
   vessel the looser wall layer can leave n unjammed; the radii then grow on in steps of
   ``GROWTH`` until the packing carries the target stress, and the specimen's porosity,
   recorded in its meta, is lower than n.)
2. Isotropic stress.  All radii are scaled by one factor s until the mean stress of the
   relaxed assembly, sigma_0 = tr(sigma) / 2 with sigma = (1/A) sum_c (x_c - x_i) (x) f_c
   (P&C eq. 15), is within ``stress_tolerance`` of -``isotropic_stress`` (compression; P&C
   use 0.1 MPa, about 0.05 % of the UCS, so the locked-in stress hardly matters):
   :func:`jam_to_stress`, released from the too-dense packing.
3. Floater elimination (n_f = 3).  A disc with fewer than 3 contacts (wall contacts count)
   is a floater (a rattler of the frictionless packing, 5-7 % of the discs); P&C enlarge
   floaters until they touch: :func:`grow_floaters` (each to the largest disc its cage
   holds, at most R_max), then step 2 again, for up to ``floater_rounds`` rounds until none
   can grow.  The few left (cage larger than R_max) are removed from the specimen
   (repeatedly, see :func:`without_floaters`).
4. Specimen.  The discs inside the outline: the whole vessel for a rectangle; for a disc
   (Brazilian test) the discs lying wholly inside a circle of diameter D carved from a D x D
   vessel, without the discs left with fewer than 2 contacts inside it (a disc hanging by
   one contact is loose once bonded).  A rectangle keeps its discs that touch one other
   disc and two walls: pressed into a corner, they carry load.

Each relaxation (:func:`quanta_jax.lab.jamming.relax`) minimises the energy of the
frictionless linear contacts (normal stiffness from ``contact_modulus``, the specimen's E_c,
so the locked-in overlaps are the ones the test material sees) by FIRE until the
unbalanced-force ratio mean |F_i| / mean |f_c| (PFC's criterion) is below
``equilibrium_ratio``: the state P&C's damped cycling converges to, reached without the
slow creep of damped dynamics near jamming.  float64: at 0.1 MPa an overlap is ~1e-9 m,
below the float32 spacing of absolute positions.  The porosity is that of the whole vessel,
as P&C's: the layer along the flat walls is looser than the bulk (``meta['bulk_porosity']``
excludes 2 R_max along the walls), which matters in small specimens.

Reproducible from ``seed`` (numpy generator for radii and placement; the relaxations are
deterministic).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import time
from pathlib import Path

import h5py
import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree

from quanta_jax.lab.jamming import packing_stress, relax
from quanta_jax.scenes.discs import read_specimen, touching_pairs
from quanta_jax.scenes.geometry import hex_packing, square_packing

SHAPES = ("rectangle", "disc")
CONTACT_GAP = 1e-6  # contact = gap <= CONTACT_GAP * min radius, the bonding rule's default
# part of the cache key: specimens made in another vessel or by another procedure differ
VESSEL = "flat walls"
PROCEDURE = "FIRE relaxations, floaters grown, rectangle uncarved"
# growth of the radius scale past the target porosity while the packing is unjammed
GROWTH, GROWTH_STEPS = 0.005, 20
JAMMED_FRACTION = 0.01  # a packing below 1 % of the target stress is unjammed for the search


@dataclasses.dataclass(frozen=True)
class GenesisSpec:
    """What to generate.  ``shape`` 'rectangle' (``width`` x ``height``) or 'disc'
    (diameter ``width``); lengths [m], stresses [Pa] (``isotropic_stress`` is the
    compressive magnitude); ``stress_tolerance`` relative; ``equilibrium_ratio`` the
    unbalanced-force ratio each relaxation reaches; ``floater_rounds`` the most rounds of
    floater growth.  ``density`` is kept for the record (the relaxations are static)."""

    shape: str
    width: float
    height: float = 0.0
    r_min: float = 0.5e-3
    r_max: float = 0.83e-3
    porosity: float = 0.16
    isotropic_stress: float = 0.1e6
    stress_tolerance: float = 0.05
    contact_modulus: float = 62e9
    density: float = 2630.0
    seed: int = 0
    equilibrium_ratio: float = 1e-4
    floater_rounds: int = 8


@dataclasses.dataclass
class Specimen:
    """Disc centres (n, 2) [m] and radii (n,) [m]; ``meta`` the genesis parameters and
    results (porosity, mean contact count, scale, stress, timings); ``outline`` the box
    [[x0, y0], [x1, y1]] (rectangle) or the bounding box of the disc outline."""

    positions: np.ndarray
    radii: np.ndarray
    meta: dict

    @property
    def n(self) -> int:
        return len(self.radii)


def check_spec(spec: GenesisSpec) -> None:
    """Raise ValueError naming the first bad field of ``spec`` and the fix."""
    if spec.shape not in SHAPES:
        raise ValueError(f"shape must be one of {SHAPES}, got {spec.shape!r}")
    if not spec.width > 0 or (spec.shape == "rectangle" and not spec.height > 0):
        raise ValueError(f"width (and height, for a rectangle) must be > 0 m, got "
                         f"{spec.width}, {spec.height}")
    if not 0 < spec.r_min <= spec.r_max:
        raise ValueError(f"need 0 < r_min <= r_max, got r_min = {spec.r_min}, "
                         f"r_max = {spec.r_max}")
    if not 0.1 <= spec.porosity < 0.5:
        raise ValueError(f"porosity = {spec.porosity}: a dense 2D disc packing has about "
                         "0.16; choose a value in [0.1, 0.5)")
    if not spec.isotropic_stress > 0 or not 0 < spec.stress_tolerance < 1:
        raise ValueError("isotropic_stress must be > 0 Pa and stress_tolerance in (0, 1), got "
                         f"{spec.isotropic_stress}, {spec.stress_tolerance}")
    side = min(spec.width, spec.height if spec.shape == "rectangle" else spec.width)
    if side < 8 * spec.r_max:
        raise ValueError(f"the specimen ({side:g} m across) is under 8 r_max: lower r_max or "
                         "enlarge the specimen")


def vessel_box(spec: GenesisSpec) -> tuple:
    h = spec.height if spec.shape == "rectangle" else spec.width
    return (0.0, 0.0), (spec.width, h)


def nominal_radii(spec: GenesisSpec, rng) -> np.ndarray:
    """N radii uniform in [r_min, r_max], N from the target porosity: N pi E[R^2] =
    (1 - n) A with E[R^2] = (a^2 + a b + b^2) / 3."""
    (x0, y0), (x1, y1) = vessel_box(spec)
    a, b = spec.r_min, spec.r_max
    mean_sq = (a * a + a * b + b * b) / 3.0
    n = int(round((1.0 - spec.porosity) * (x1 - x0) * (y1 - y0) / (math.pi * mean_sq)))
    return rng.uniform(a, b, n)


def random_placement(radii, lo, hi, rng, tries: int = 400) -> np.ndarray:
    """Centres of non-overlapping discs inside [lo, hi], placed largest first at random."""
    order = np.argsort(-radii)
    pos = np.zeros((len(radii), 2))
    placed_p, placed_r = np.zeros((0, 2)), np.zeros(0)
    for k in order:
        r = radii[k]
        for _ in range(tries):
            cand = rng.uniform(np.asarray(lo) + r, np.asarray(hi) - r, (32, 2))
            dist = np.linalg.norm(cand[:, None, :] - placed_p[None], axis=-1)
            free = np.all(dist >= r + placed_r[None], axis=1)
            if free.any():
                pos[k] = cand[np.argmax(free)]
                placed_p = np.vstack([placed_p, pos[k]])
                placed_r = np.append(placed_r, r)
                break
        else:
            raise RuntimeError("random placement found no room: the starting radii cover too "
                               "much of the vessel (raise the target porosity)")
    return pos


def vessel_walls(lo, hi) -> tuple:
    """The four fixed flat walls lining the box [lo, hi] (points, inward normals)."""
    (x0, y0), (x1, y1) = lo, hi
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return (("bottom", (xm, y0), (0.0, 1.0)), ("top", (xm, y1), (0.0, -1.0)),
            ("left", (x0, ym), (1.0, 0.0)), ("right", (x1, ym), (-1.0, 0.0)))


def wall_gaps(positions, radii, lo, hi) -> np.ndarray:
    """(n, 4) gap of each disc to each vessel wall (negative: overlap)."""
    return np.stack([(positions - np.asarray(p)) @ np.asarray(nv) - radii
                     for _, p, nv in vessel_walls(lo, hi)], 1)


def contact_counts(positions, radii, lo=None, hi=None) -> np.ndarray:
    """Contacts of each disc with the others and, given the box [lo, hi], with its walls."""
    pairs = touching_pairs(positions, radii, CONTACT_GAP)
    count = np.bincount(pairs.ravel(), minlength=len(radii)) if len(pairs) else np.zeros(
        len(radii), int)
    if lo is not None:
        count = count + np.sum(wall_gaps(positions, radii, lo, hi)
                               <= CONTACT_GAP * radii[:, None], 1)
    return count


def _strain(positions, radii, lo, hi) -> float:
    """Force-weighted mean relative overlap sum f_c d_c / sum f_c L_c (L_c = R_i + R_j, or
    R_i at a wall): the uniform radius change that, deforming every contact affinely, would
    release the stress (d sigma_0 / d s = sigma_0 / (s strain) if affine; the packing is
    softer, so an affine Newton step undershoots and the packing stays jammed)."""
    pairs = touching_pairs(positions, radii, 0.0)
    i, j = pairs.T
    length = radii[i] + radii[j]
    d = np.maximum(length - np.linalg.norm(positions[j] - positions[i], axis=1), 0.0)
    kn = 2 * np.minimum(radii[i], radii[j]) / length
    dw = np.maximum(-wall_gaps(positions, radii, lo, hi), 0.0)
    weight = np.sum(kn * d * length) + np.sum(2 * dw * radii[:, None])
    return float((np.sum(kn * d * d) + np.sum(2 * dw * dw)) / max(weight, 1e-300))


def jam_to_stress(spec: GenesisSpec, positions, r_hat, scale, log=None) -> tuple:
    """Radius scale s at which the relaxed packing of radii s R_hat has mean stress within
    ``stress_tolerance`` of -``isotropic_stress``: ``(s, Packing, relaxations)``.

    p(s) = -sigma_0(s) is about linear above the jamming scale and 0 below it, so: an affine
    Newton step from the first jammed point (undershoots, see :func:`_strain`), then secant
    steps through the last two points above the target, false position once a point below
    it is known, bisection where that point is unjammed (p below ``JAMMED_FRACTION`` of
    the target).  Every
    relaxation starts from the last packing above the target, so the structure is the one
    jammed from the top (P&C: grown too dense, then released to sigma_0)."""
    lo, hi = vessel_box(spec)
    target, tol = spec.isotropic_stress, spec.stress_tolerance

    def relaxed(s, start):
        return relax(start, s * r_hat, lo, hi, spec.contact_modulus, spec.equilibrium_ratio)

    above, below, previous = (scale, relaxed(scale, positions)), None, None
    # a small vessel's looser wall layer can leave the target porosity unjammed: grow on
    for _ in range(GROWTH_STEPS):
        if -above[1].mean_stress >= target:
            break
        if log:
            log(f"  genesis: unjammed at scale {above[0]:.6f} (mean stress "
                f"{above[1].mean_stress:.4g} Pa): growing by {100 * GROWTH:g} %")
        above = (above[0] * (1 + GROWTH), relaxed(above[0] * (1 + GROWTH),
                                                   above[1].positions))
    else:
        raise RuntimeError(f"genesis: grown {GROWTH_STEPS} times by {100 * GROWTH:g} % past "
                           f"the target porosity {spec.porosity}, the packing's mean stress "
                           f"{above[1].mean_stress:.4g} Pa is still under the target "
                           f"{-target:.4g} Pa: lower the porosity or enlarge the vessel")
    for k in range(60):
        s, pk = above if below is None or abs(-above[1].mean_stress - target) <= abs(
            -below[1].mean_stress - target) else below
        if log:
            log(f"  genesis: scale {s:.9f}, mean stress {pk.mean_stress:.5g} Pa, "
                f"unbalanced-force ratio {pk.ratio:.2g}, {pk.iterations} FIRE iterations")
        if abs(-pk.mean_stress - target) <= tol * target:
            return s, pk, k + 1
        (sa, pa) = above[0], -above[1].mean_stress
        if previous is None:
            new = sa * (1 - _strain(above[1].positions, sa * r_hat, lo, hi) * (1 - target / pa))
        else:
            new = sa + (target - pa) * (sa - previous[0]) / (pa - previous[1])
        if below is not None:
            (sb, pb) = below[0], -below[1].mean_stress
            # jammed on both sides: false position; a point barely jammed (a stress far
            # below the target, at the jamming point's kink of p(s)) counts as unjammed,
            # or false position from the far side stagnates there (measured: 60 trials
            # at 26 Pa against 0.1 MPa)
            if pb > JAMMED_FRACTION * target:
                new = sa + (target - pa) * (sb - sa) / (pb - pa)
            elif not sb < new < sa:
                new = 0.5 * (sa + sb)
        trial = (new, relaxed(new, above[1].positions))
        if -trial[1].mean_stress >= target:
            previous, above = (sa, pa), trial
        else:
            below = trial
    raise RuntimeError(f"genesis: the mean stress did not come within {100 * tol:g} % of "
                       f"{-target:.4g} Pa in 60 relaxations: raise stress_tolerance")


def largest_clear_disc(start, radius, centres, radii, lo, hi) -> tuple:
    """The largest disc clear of the discs (``centres``, ``radii``) and of the walls of the
    box [lo, hi] near ``start`` (a local maximum: SLSQP from the disc of ``radius`` there,
    in units of ``radius``); it touches 3 of them.  Returns (centre, radius, found)."""
    unit = radius
    p, rj = centres / unit, radii / unit
    box = np.asarray(lo) / unit, np.asarray(hi) / unit

    def clearance(z):  # >= 0: the disc (centre z[:2], radius z[2]) clear of all
        c, rho = z[:2], z[2]
        return np.concatenate([np.linalg.norm(p - c, axis=1) - rj - rho,
                               c - box[0] - rho, box[1] - c - rho])

    res = minimize(lambda z: -z[2], np.r_[np.asarray(start) / unit, 1.0], method="SLSQP",
                   constraints=[{"type": "ineq", "fun": clearance}],
                   options={"ftol": 1e-14, "maxiter": 200})
    return res.x[:2] * unit, res.x[2] * unit, bool(res.success and clearance(res.x).min()
                                                   > -1e-9)


def grow_floaters(spec: GenesisSpec, positions, r_hat, scale, strain) -> tuple:
    """P&C's floater elimination (n_f = 3): each disc with fewer than 3 contacts (walls
    counting) is enlarged to the largest disc its cage holds and moved there
    (:func:`largest_clear_disc`), times (1 + ``strain``) so that it presses on its 3
    neighbours as they press on theirs.  A floater whose cage holds more than R_max stays
    as it is.  Returns (positions, r_hat, number grown, number left)."""
    lo, hi = vessel_box(spec)
    pos, r_hat = positions.copy(), r_hat.copy()
    r = scale * r_hat
    floaters = np.nonzero(contact_counts(pos, r, lo, hi) < 3)[0]
    r_cap = scale * spec.r_max
    grown = 0
    for i in floaters:
        near = np.nonzero(np.linalg.norm(pos - pos[i], axis=1) < r[i] + 3 * r_cap)[0]
        near = near[near != i]
        centre, rho, found = largest_clear_disc(pos[i], r[i], pos[near], r[near], lo, hi)
        if found and r[i] < rho <= r_cap:
            pos[i], r_hat[i] = centre, min(rho * (1 + strain) / scale, spec.r_max)
            grown += 1
    return pos, r_hat, grown, len(floaters) - grown


def without_floaters(positions, radii, lo, hi) -> np.ndarray:
    """Mask of the discs to keep: floaters (< 3 contacts, the walls of the box [lo, hi]
    counting as partners) dropped repeatedly, since a removal can leave a neighbour with
    < 3 contacts."""
    keep = np.ones(len(radii), bool)
    while True:
        floaters = contact_counts(positions[keep], radii[keep], lo, hi) < 3
        if not floaters.any():
            return keep
        keep[np.nonzero(keep)[0][floaters]] = False


def genesis(spec: GenesisSpec, log=None) -> Specimen:
    """Generate a specimen (see the module docstring for the procedure)."""
    check_spec(spec)
    t0 = time.perf_counter()
    rng = np.random.default_rng(spec.seed)
    r_hat = nominal_radii(spec, rng)
    placed = len(r_hat)
    lo, hi = vessel_box(spec)
    area = (hi[0] - lo[0]) * (hi[1] - lo[1])
    scale0 = math.sqrt((1 - spec.porosity) * area / np.sum(math.pi * r_hat**2))
    start = random_placement(0.5 * scale0 * r_hat, lo, hi, rng)
    t_setup = time.perf_counter() - t0
    # grown at once to the target porosity (too dense: stress ~0.5 GPa), relaxed, released
    scale, packing, relaxations = jam_to_stress(spec, start, r_hat, scale0, log)
    grown = left = 0
    for _ in range(spec.floater_rounds):
        pos, r_new, found, left = grow_floaters(spec, packing.positions, r_hat, scale,
                                                _strain(packing.positions, scale * r_hat,
                                                        lo, hi))
        if log:
            log(f"  genesis: {found + left} floaters, {found} grown")
        if not found:
            break
        grown, r_hat = grown + found, r_new
        scale, packing, k = jam_to_stress(spec, pos, r_hat, scale, log)
        relaxations += k
    jammed_porosity = 1 - np.sum(math.pi * (scale * r_hat) ** 2) / area
    # the floaters left carry no load: dropped, the packing stays in equilibrium
    keep = specimen_mask(spec, packing.positions, scale * r_hat)
    pos, rad = packing.positions[keep], scale * r_hat[keep]
    # dropped from the specimen (for a disc: inside its circle)
    removed = int(np.sum(~keep & inside_outline(spec, packing.positions, scale * r_hat)))
    count = contact_counts(pos, rad, lo, hi)
    # the disc's stress and ratio are those of the vessel (the carved disc is free)
    sigma, ratio = (packing.mean_stress, packing.ratio) if spec.shape == "disc" else (
        packing_stress(pos, rad, lo, hi, spec.contact_modulus))
    meta = dataclasses.asdict(spec) | {
        "n_discs": len(rad), "discs_placed": placed, "radius_scale": float(scale),
        "mean_stress": float(sigma),
        "jammed_porosity": jammed_porosity,
        "porosity": specimen_porosity(spec, rad),
        "bulk_porosity": bulk_porosity(packing.positions, scale * r_hat, lo, hi,
                                       2 * spec.r_max),
        "vessel_mean_contacts": float(count.mean()),
        "mean_contacts": float(contact_counts(pos, rad).mean()),
        "floaters_grown": grown, "floaters_left": left, "floaters_removed": removed,
        "relaxations": relaxations, "unbalanced_ratio": ratio, "setup_s": t_setup,
        "wall_time_s": time.perf_counter() - t0,
        "precision": "float64", "method": "Potyondy & Cundall 2004 sec. 3.1"}
    if log:
        log(f"genesis {spec.shape}: {len(rad)} discs, porosity {meta['porosity']:.4f}, "
            f"mean stress {sigma / 1e6:.4g} MPa, {meta['mean_contacts']:.2f} contacts per "
            f"disc, {grown} floaters grown, {removed} removed, unbalanced-force ratio "
            f"{ratio:.2g}, {meta['wall_time_s']:.1f} s")
    return Specimen(pos, rad, meta)


def bulk_porosity(positions, radii, lo, hi, margin, samples: int = 400) -> float:
    """Porosity of the window [lo + margin, hi - margin] (the bulk, without the looser layer
    along the walls), by sampling a ``samples``-per-side grid of points."""
    (x0, y0), (x1, y1) = np.asarray(lo) + margin, np.asarray(hi) - margin
    grid = np.stack(np.meshgrid(np.linspace(x0, x1, samples), np.linspace(y0, y1, samples)),
                    -1).reshape(-1, 2)
    dist, idx = cKDTree(positions).query(grid, k=4)
    covered = np.any(dist <= radii[idx], axis=1)
    return float(1 - covered.mean())


def specimen_area(spec: GenesisSpec) -> float:
    if spec.shape == "disc":
        return math.pi * spec.width**2 / 4
    return spec.width * spec.height


def specimen_porosity(spec: GenesisSpec, radii) -> float:
    return float(1 - np.sum(math.pi * radii**2) / specimen_area(spec))


def inside_outline(spec: GenesisSpec, positions, radii) -> np.ndarray:
    """Mask of the discs wholly inside the specimen outline (all, for a rectangle)."""
    if spec.shape == "disc":
        c = 0.5 * spec.width
        return np.linalg.norm(positions - c, axis=1) + radii <= c
    return np.ones(len(radii), bool)


def carve(spec: GenesisSpec, positions, radii) -> np.ndarray:
    """Mask of the specimen inside the outline (the whole vessel for a rectangle; the discs
    wholly inside the circle of diameter ``width`` for a disc), without discs that have
    fewer than 2 contacts inside it."""
    keep = inside_outline(spec, positions, radii)
    while True:
        loose = contact_counts(positions[keep], radii[keep]) < 2
        if not loose.any():
            return keep
        keep[np.nonzero(keep)[0][loose]] = False


def specimen_mask(spec: GenesisSpec, positions, radii) -> np.ndarray:
    """Mask of the specimen's discs in the jammed vessel: without floaters (< 3 contacts,
    walls counting, :func:`without_floaters`); for a disc then :func:`carve`d (a rectangle
    keeps the discs that touch one other disc and walls: pressed into a corner, they carry
    load, and dropping them would unbalance their neighbours)."""
    lo, hi = vessel_box(spec)
    keep = without_floaters(positions, radii, lo, hi)
    if spec.shape == "disc":
        idx = np.nonzero(keep)[0]
        keep[idx[~carve(spec, positions[idx], radii[idx])]] = False
    return keep


def regular_specimen(shape: str, width: float, height: float, radius: float,
                     packing: str = "hex") -> Specimen:
    """A mono-disperse square or hex packing filling a rectangle, or carved to a disc of
    diameter ``width`` (touching discs: bonds form at every contact)."""
    fill = {"square": square_packing, "hex": hex_packing}[packing]
    h = height if shape == "rectangle" else width
    pos = fill((0.0, 0.0), (width, h), radius)
    rad = np.full(len(pos), float(radius))
    spec = GenesisSpec(shape, width, height, radius, radius)
    if shape == "disc":
        keep = carve(spec, pos, rad)
        pos, rad = pos[keep], rad[keep]
    meta = {"shape": shape, "width": width, "height": height, "packing": packing,
            "r_min": radius, "r_max": radius, "n_discs": len(rad),
            "porosity": specimen_porosity(spec, rad),
            "mean_contacts": float(contact_counts(pos, rad).mean())}
    return Specimen(pos, rad, meta)


def write_specimen(path, positions, radii, meta: dict) -> Path:
    """HDF5 with datasets ``positions`` (n, 2) and ``radii`` (n,) [m] and the genesis
    parameters and results as attributes; read back with
    ``quanta_jax.scenes.discs.read_specimen``."""
    path = Path(path)
    with h5py.File(path, "w") as f:
        f.create_dataset("positions", data=np.asarray(positions, float))
        f.create_dataset("radii", data=np.asarray(radii, float))
        for k, v in meta.items():
            f.attrs[k] = v
    return path


def load_specimen(path) -> Specimen:
    """A specimen file back as a :class:`Specimen` (with its attributes as ``meta``)."""
    pos, rad = read_specimen(path)
    with h5py.File(Path(path), "r") as f:
        meta = {k: (v.item() if hasattr(v, "item") else v) for k, v in f.attrs.items()}
    return Specimen(pos, rad, meta)


def cache_dir() -> Path:
    """Where generated specimens are kept: $QUANTA_SPECIMEN_CACHE or
    ~/.cache/quanta_jax/specimens."""
    return Path(os.environ.get("QUANTA_SPECIMEN_CACHE",
                               Path.home() / ".cache" / "quanta_jax" / "specimens"))


def cached_genesis(spec: GenesisSpec, log=None) -> Specimen:
    """:func:`genesis`, reusing a specimen generated earlier from the same spec (the file
    name is a hash of every spec field; genesis is deterministic given the spec)."""
    key = hashlib.sha1(json.dumps(dataclasses.asdict(spec) | {"vessel": VESSEL,
                                                                "procedure": PROCEDURE},
                                  sort_keys=True).encode())
    path = cache_dir() / f"{spec.shape}-{key.hexdigest()[:16]}.h5"
    if path.exists():
        sp = load_specimen(path)
        sp.meta["cached"] = True
        return sp
    sp = genesis(spec, log)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_specimen(path, sp.positions, sp.radii, sp.meta)
    sp.meta["cached"] = False
    return sp
