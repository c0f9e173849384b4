"""Material genesis: dense, isotropically stressed, poly-disperse disc specimens.

The multi-level dynamic technique of Potyondy & Cundall 2004 (Int. J. Rock Mech. Min. Sci.
41:1329), sec. 3.1, in 2D (unit thickness):

1. Compact initial assembly.  N discs with nominal radii uniform in [R_min, R_max], N chosen
   so that at full size they cover (1 - n) of the vessel (n the target porosity); the radius
   scale s0 is set so that sum(pi (s0 R_i)^2) = (1 - n) A exactly.  The discs are placed at
   random, without overlap, at half size inside a vessel (four fixed flat walls lining the
   box, ``physics.bpm.wall_contact``, as P&C's PFC walls), then grown smoothly to full size
   and allowed to rearrange.  (A vessel of fixed discs, used before, left bumpy specimen
   ends that flat platens met at a few discs only, which crushed there.)
2. Isotropic stress.  All radii are scaled by one factor s until the mean stress of the
   assembly, sigma_0 = tr(sigma) / 2 with sigma = (1/A) sum_c (x_c - x_i) (x) f_c (P&C
   eq. 15, summed over the discs' contacts), is within ``stress_tolerance`` of
   -``isotropic_stress`` (compression; P&C use 0.1 MPa, about 0.05 % of the UCS, so the
   locked-in stress hardly matters).  s is found by bracketing and secant steps on
   sigma_0(s), each followed by re-equilibration.
3. Floater elimination.  A disc with fewer than 3 contacts (wall contacts count) is a
   floater.  Optionally (``floater_rounds`` > 0) its nominal radius is first grown to close
   the gap to its third-nearest neighbour (never above R_max), the assembly re-equilibrated
   and step 2 repeated; measured on a 450-disc rectangle this left as many floaters (32
   grown, 31 left) at twice the cost, so by default floaters are removed from the specimen
   (repeatedly, see :func:`without_floaters`).  A frictionless jammed packing has ~5-7 %
   of such rattlers; removing them raises the porosity by about as much.
4. Specimen.  The discs inside the outline: the whole vessel for a rectangle; for a disc
   (Brazilian test) the discs lying wholly inside a circle of diameter D carved from a D x D
   vessel.  Discs left with fewer than 2 contacts inside the specimen are dropped (a disc
   hanging by one contact is loose once bonded).

Genesis contacts are frictionless linear springs (normal stiffness from ``contact_modulus``,
the specimen's E_c, so the locked-in overlaps are the ones the test material sees) with
local damping alpha = 0.7 (P&C eq. 3); masses stay at their final-size values throughout
(density scaling: the procedure is quasi-static, only the end state matters).  float64:
at 0.1 MPa an overlap is ~1e-9 m, below the float32 spacing of absolute positions.
Equilibrium is declared when the mean unbalanced force on the discs is below
``equilibrium_ratio`` times the mean contact force (the PFC criterion); the stress servo
also ends after ``_Genesis.hold_chunks`` chunks in a row on the target stress at a held
radius scale (a frictionless packing in a flat frictionless vessel creeps near jamming), and
the ratio reached is recorded (``meta['unbalanced_ratio']``).

Reproducible from ``seed`` (numpy generator for radii and placement; the dynamics are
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
import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.disc_step import evaluate_forces
from quanta_jax.core.discs import DiscKind
from quanta_jax.driver.disc_simulation import prepare_discs
from quanta_jax.lab.chunks import advance, make_chunk
from quanta_jax.scenes.discs import read_specimen, touching_pairs
from quanta_jax.scenes.geometry import hex_packing, square_packing
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid, Wall

SHAPES = ("rectangle", "disc")
CONTACT_GAP = 1e-6  # contact = gap <= CONTACT_GAP * min radius, the bonding rule's default
VESSEL = "flat walls"  # part of the cache key: specimens made in another vessel differ


@dataclasses.dataclass(frozen=True)
class GenesisSpec:
    """What to generate.  ``shape`` 'rectangle' (``width`` x ``height``) or 'disc'
    (diameter ``width``); lengths [m], stresses [Pa] (``isotropic_stress`` is the
    compressive magnitude); ``stress_tolerance`` relative."""

    shape: str
    width: float
    height: float = 0.0
    r_min: float = 0.5e-3
    r_max: float = 0.83e-3
    porosity: float = 0.16
    isotropic_stress: float = 0.1e6
    stress_tolerance: float = 0.2
    contact_modulus: float = 62e9
    density: float = 2630.0
    seed: int = 0
    local_damping: float = 0.7
    equilibrium_ratio: float = 1e-2
    floater_rounds: int = 0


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


def _genesis_sim(spec, positions, radii, dt):
    """A prepared disc simulation of the grains in the walled vessel.  ``radii`` are the
    largest the grains will reach: they set the contact neighbour cutoff."""
    lo, hi = vessel_box(spec)
    margin = 4 * spec.r_max
    solid = Solid("genesis", spec.density, contact_modulus=spec.contact_modulus,
                  contact_stiffness_ratio=1.0, friction=0.0)
    scene = Scene(
        name="genesis", domain=SceneDomain((lo[0] - margin, lo[1] - margin),
                                           (hi[0] + margin, hi[1] + margin)),
        effects=("linear_contact", "wall_contacts", "local_damping"), solids=(solid,),
        discs=(DiscGroup("grains", "genesis", positions=positions, radii=radii),),
        walls=tuple(Wall(name, p, nv, "genesis") for name, p, nv in vessel_walls(lo, hi)),
        local_damping=spec.local_damping,
        numerics=Numerics(t_end=dt, output_times=(dt,), dt=dt, precision="float64",
                          capacity_multiplier=1.5))
    # no scene validation: the full radii overlap at the half-size start by construction
    return prepare_discs(scene)


class _Genesis:
    """The dynamic part: radii s * R_hat ramped inside jitted chunks, equilibrium and mean
    stress measured between chunks."""

    chunk_steps = 400
    hold_chunks = 3  # chunks on the target stress, held, that end the servo unsettled
    max_scale = 1.03  # relative to the porosity scale s0: sets the neighbour cutoff

    def __init__(self, spec, r_hat, scale0, positions, log=None):
        self.spec, self.n, self.log = spec, len(r_hat), log
        self.r_hat = r_hat.copy()
        self.scale_limit = self.max_scale * scale0
        # masses stay those of the porosity-scale radii (density scaling, see module doc);
        # dt: the smallest grain against 8 equal-disc contacts (frictionless: no rotation;
        # a wall contact, 2 E_c, counts as two)
        mass = spec.density * math.pi * (scale0 * r_hat) ** 2
        dt = 0.8 * math.sqrt(mass.min() / (8.0 * spec.contact_modulus))
        sim = _genesis_sim(spec, positions, np.full(len(r_hat), self.scale_limit * spec.r_max),
                           dt)
        n = self.n
        dtype = sim.state.u.dtype
        full_mass = jnp.asarray(mass, dtype)
        sim.state = sim.state.replace(mass=full_mass, inertia=0.5 * full_mass * jnp.asarray(
            scale0 * r_hat, dtype) ** 2)
        self.sim = sim
        self.lo, self.hi = vessel_box(spec)
        (x0, y0), (x1, y1) = self.lo, self.hi
        self.area = (x1 - x0) * (y1 - y0)
        undamped = dataclasses.replace(sim.model, effects=("linear_contact", "wall_contacts"))

        def observe(s, nbrs, p):
            ev = evaluate_forces(undamped, s, nbrs, p, s.v, s.omega, with_stress=True)
            grain = s.kind[:n] == DiscKind.FREE
            ps = ev.pair_stress[:n]
            sigma = jnp.sum(jnp.where(grain, ps[:, 0, 0] + ps[:, 1, 1], 0.0)) / (2 * self.area)
            unbalanced = jnp.sum(jnp.where(grain, jnp.linalg.norm(ev.force[:n], axis=1), 0.0))
            fc = jnp.linalg.norm(ev.contact_force, axis=1)
            mean_fc = jnp.sum(fc) / jnp.maximum(jnp.sum(fc > 0), 1)
            return {"mean_stress": sigma,
                    "ratio": unbalanced / jnp.maximum(jnp.sum(grain), 1) / jnp.maximum(
                        mean_fc, 1e-300)}

        def ramp(s, k, total, r_from, r_to):
            f = (k + 1).astype(r_from.dtype) / total
            return s.replace(radius=r_from + f * (r_to - r_from))

        self.chunk = make_chunk(sim, 1, self.chunk_steps, observe, ramp)
        self.state, self.nbrs = sim.state, sim.nbrs
        self.steps = 0

    def radii(self, scale):
        return scale * self.r_hat

    def ramp_to(self, r_from, r_to):
        dtype = self.state.u.dtype
        self.state, self.nbrs, obs = advance(self.sim, self.chunk, self.state, self.nbrs,
                                             jnp.asarray(r_from, dtype), jnp.asarray(r_to, dtype))
        self.steps += self.chunk_steps
        return float(obs["mean_stress"][-1]), float(obs["ratio"][-1])

    def settle(self, radii, max_chunks=10):
        """Chunks at fixed radii until the unbalanced-force ratio is below the target (or
        ``max_chunks``: near jamming the ratio hovers about 1e-2)."""
        for _ in range(max_chunks):
            sigma, ratio = self.ramp_to(radii, radii)
            if ratio < self.spec.equilibrium_ratio:
                break
        return sigma, ratio

    def grow(self, scale_from, scale_to, chunks):
        a, b = self.radii(scale_from), self.radii(scale_to)
        for k in range(chunks):
            self.ramp_to(a + (b - a) * k / chunks, a + (b - a) * (k + 1) / chunks)
        return self.settle(b)

    def affine_slope(self, scale):
        """d sigma_0 / d s if every contact deformed affinely: a uniform radius change ds
        closes each contact by (R_i + R_j) ds / s, so d sigma_0 / d s = -sum_c K_n L_c^2 /
        (2 A s), L_c = R_i + R_j (a wall contact: K_n = 2 E_c, L_c^2 -> R_i^2).  The packing
        relaxes (is softer), so a Newton step with
        it undershoots, which keeps the assembly jammed while stress is released."""
        r = self.radii(scale)
        pairs = touching_pairs(self.positions(), r, CONTACT_GAP)
        i, j = pairs.T
        kn = 2 * np.minimum(r[i], r[j]) / (r[i] + r[j]) * self.spec.contact_modulus
        on_wall = wall_gaps(self.positions(), r, self.lo, self.hi) <= CONTACT_GAP * r[:, None]
        k_wall = 2 * self.spec.contact_modulus * np.sum(on_wall * r[:, None] ** 2)
        return -(np.sum(kn * (r[i] + r[j]) ** 2) + k_wall) / (2 * self.area * scale)

    def match_stress(self, scale, max_chunks=120):
        """Servo the radius scale s until the mean stress stays within tolerance of
        -isotropic_stress, in equilibrium, for two chunks in a row; returns (s, sigma).

        Near jamming the stress at fixed s drifts as the packing rearranges, so s is
        corrected after every chunk (like PFC's servo-controlled walls) by a Newton step
        with the affine slope, which overestimates the stiffness, times a gain that, once
        the stress is within 3x the target, doubles (to 64) while the error does not halve
        and halves after an overshoot; on target, s is held (``hold_chunks`` on target in
        a row also end it, see below).  Steps are
        at most 1e-3 s down and 2e-4 s up (an unjammed packing has few contacts, hence a
        small slope; unlimited release steps left 100 of 450 discs as rattlers, porosity
        0.35; 2e-4 s down needs over 100 chunks to release a small vessel from 0.9 GPa)."""
        target, tol = -self.spec.isotropic_stress, self.spec.stress_tolerance
        sigma, ratio = self.settle(self.radii(scale))
        hits, held, gain, last_error = 0, 0, 1.0, None
        for k in range(max_chunks):
            error = sigma - target
            # in equilibrium only: a rattling, unjammed packing has a kinetic "pressure"
            # too (measured: unbalanced-force ratio 0.15, porosity 0.35)
            settled = ratio <= self.spec.equilibrium_ratio
            on_target = abs(error) <= tol * abs(target)
            hits = hits + 1 if on_target and settled else 0
            held = held + 1 if on_target else 0
            if self.log and k % 5 == 0:
                self.log(f"  genesis: scale {scale:.9f}, mean stress {sigma:.5g} Pa, "
                         f"unbalanced-force ratio {ratio:.3g}, {self.steps} steps")
            self.ratio = ratio
            if hits == 2 or held == self.hold_chunks:
                return scale, sigma
            if on_target:
                # on target but still rearranging: hold s.  A frictionless packing in a
                # flat frictionless vessel creeps near jamming (978 discs: ratio ~0.02 for
                # 120 chunks, the stress within tolerance), so hold_chunks chunks on target
                # in a row also end the servo; the ratio reached goes into the meta.
                sigma, ratio = self.ramp_to(self.radii(scale), self.radii(scale))
                continue
            if last_error is not None and abs(sigma) < 3 * abs(target):
                # the packing softens toward jamming: raise the gain while the error keeps
                # its sign without halving, lower it after an overshoot
                if error * last_error < 0:
                    gain = max(gain / 2, 1.0)
                elif abs(error) > 0.5 * abs(last_error):
                    gain = min(2 * gain, 64.0)
            last_error = error
            slope = self.affine_slope(scale)
            step = gain * (target - sigma) / slope if slope < 0 else 2e-4 * scale
            new = scale + float(np.clip(step, -1e-3 * scale, 2e-4 * scale))
            if new > self.scale_limit:
                raise RuntimeError(f"genesis: the radius scale needed {new:.4g} exceeds the "
                                   f"prepared limit {self.scale_limit:.4g}: the packing is far "
                                   "from jammed at the target porosity (lower porosity)")
            sigma, ratio = self.ramp_to(self.radii(scale), self.radii(new))
            scale = new
        raise RuntimeError(f"genesis: mean stress {sigma:.4g} Pa did not stay within "
                           f"{100 * tol:g} % of {target:.4g} Pa in {max_chunks} chunks: raise "
                           "stress_tolerance")

    def positions(self):
        return np.asarray(self.state.r, float)

    def grow_floaters(self, scale):
        """Nominal radius of each floater grown to reach its third-nearest neighbour (at
        most r_max); returns the number of floaters found."""
        pos, r = self.positions(), self.radii(scale)
        floaters = np.nonzero(contact_counts(pos, r, self.lo, self.hi) < 3)[0]
        to_walls = wall_gaps(pos, r, self.lo, self.hi)
        for i in floaters:
            gaps = np.linalg.norm(pos - pos[i], axis=1) - r - r[i]
            gaps[i] = np.inf
            gaps = np.concatenate([gaps, to_walls[i]])
            third = np.sort(gaps)[2]
            grown = (r[i] + max(third, 0.0) * (1 + 1e-4)) / scale
            self.r_hat[i] = min(grown, self.spec.r_max)
        return len(floaters)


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
    lo, hi = vessel_box(spec)
    area = (hi[0] - lo[0]) * (hi[1] - lo[1])
    scale0 = math.sqrt((1 - spec.porosity) * area / np.sum(math.pi * r_hat**2))
    start = random_placement(0.5 * scale0 * r_hat, lo, hi, rng)
    g = _Genesis(spec, r_hat, scale0, start, log)
    g.state = g.sim.init(g.state.replace(radius=jnp.asarray(g.radii(0.5 * scale0),
                                                             g.state.u.dtype)), g.nbrs,
                         g.sim.params)
    t_setup = time.perf_counter() - t0
    g.grow(0.5 * scale0, scale0, chunks=8)
    scale, sigma = g.match_stress(scale0)
    grown = 0
    for _ in range(spec.floater_rounds):
        found = g.grow_floaters(scale)
        grown += found
        if not found:
            break
        scale, sigma = g.match_stress(scale)
    # the floaters left go from the specimen only: removing them from the dynamics breaks
    # force chains and unjams a packing this close to jamming (measured: -0.1 MPa -> 0)
    keep = without_floaters(g.positions(), g.radii(scale), lo, hi)
    removed = int((~keep).sum())
    pos, rad = g.positions()[keep], scale * g.r_hat[keep]
    count = contact_counts(pos, rad, lo, hi)
    vessel_porosity = 1 - np.sum(math.pi * rad**2) / area
    jammed_porosity = 1 - np.sum(math.pi * g.radii(scale) ** 2) / area
    while True:  # dropping loose discs can leave a neighbour a floater, and back
        pos, rad = carve(spec, pos, rad)
        if spec.shape == "disc":
            break
        kept = without_floaters(pos, rad, lo, hi)
        if kept.all():
            break
        removed += int((~kept).sum())
        pos, rad = pos[kept], rad[kept]
    meta = dataclasses.asdict(spec) | {
        "n_discs": len(rad), "radius_scale": float(scale), "mean_stress": float(sigma),
        "jammed_porosity": jammed_porosity, "vessel_porosity": vessel_porosity,
        "porosity": specimen_porosity(spec, rad),
        "vessel_mean_contacts": float(count.mean()),
        "mean_contacts": float(contact_counts(pos, rad).mean()),
        "floaters_grown": grown, "floaters_removed": removed, "steps": g.steps,
        "unbalanced_ratio": float(g.ratio),
        "dt": g.sim.dt, "setup_s": t_setup, "wall_time_s": time.perf_counter() - t0,
        "precision": "float64", "method": "Potyondy & Cundall 2004 sec. 3.1"}
    if log:
        log(f"genesis {spec.shape}: {len(rad)} discs, porosity {meta['porosity']:.4f}, "
            f"mean stress {sigma / 1e6:.4g} MPa, {meta['mean_contacts']:.2f} contacts per "
            f"disc, {g.steps} steps, {meta['wall_time_s']:.1f} s")
    return Specimen(pos, rad, meta)


def specimen_area(spec: GenesisSpec) -> float:
    if spec.shape == "disc":
        return math.pi * spec.width**2 / 4
    return spec.width * spec.height


def specimen_porosity(spec: GenesisSpec, radii) -> float:
    return float(1 - np.sum(math.pi * radii**2) / specimen_area(spec))


def carve(spec: GenesisSpec, positions, radii) -> tuple:
    """The specimen inside the outline (the whole vessel for a rectangle; the discs wholly
    inside the circle of diameter ``width`` for a disc), without discs that have fewer than
    2 contacts inside it."""
    keep = np.ones(len(radii), bool)
    if spec.shape == "disc":
        c = 0.5 * spec.width
        keep = np.linalg.norm(positions - c, axis=1) + radii <= c
    while True:
        loose = contact_counts(positions[keep], radii[keep]) < 2
        if not loose.any():
            return positions[keep], radii[keep]
        keep[np.nonzero(keep)[0][loose]] = False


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
        pos, rad = carve(spec, pos, rad)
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
    key = hashlib.sha1(json.dumps(dataclasses.asdict(spec) | {"vessel": VESSEL},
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
