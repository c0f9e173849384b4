"""Virtual laboratory tests on bonded-disc specimens (Potyondy & Cundall 2004, sec. 3.2-3.3).

Both tests squeeze a specimen between two platens: flat walls (``physics.bpm.wall_contact``)
touching its lowest and highest discs, moving toward each other at ``platen_speed`` each.
The specimen is bonded at t = 0 (touching discs, gap <= 1e-6 R) with parallel bonds or flat
joints (``Loading.bond_model``; cracks then count broken flat-joint elements); the platens push
through the linear wall contact of a ``platen`` solid (the specimen's E_c and k_n/k_s, so
k_n = 2 t E_c as PFC's ball-facet contact; friction ``platen_friction``, default 0: smooth
platens).  Loading is quasi-static with local damping alpha = 0.7 (P&C eq. 3), as in P&C's
tests; the rate independence is measured (``validation.compression``).  (Rows of prescribed
discs as platens are bumpy: they crushed the specimen's ends, so the UCS did not converge
with resolution; docs/validation.md.)

Uniaxial compression (rectangle W x H, P&C sec. 3.2):
  axial stress sigma_a = F / (W t), F = (F_top - F_bottom) / 2 the mean platen reaction,
  compression positive (the lab convention; elsewhere tension is positive);
  platen strain eps_p = 2 v t_load / H;
  gauge strains from a least-squares fit of the displacement field over the discs of the
  central half of the height (a strain-gauge region away from the platens' end effects):
  eps_a = -d u_y / d y, eps_l = d u_x / d x, so bedding-in at the platens does not count;
  E = secant modulus sigma_a / eps_a at 50 % of the peak, nu = eps_l / eps_a there;
  UCS = peak sigma_a; cracks = broken bonds by mode (tension, shear).
Brazilian (disc of diameter D, P&C sec. 3.3): sigma_t = 2 F_max / (pi D t) (Hondros;
ISRM), F the mean platen reaction.
Biaxial (rectangle, P&C sec. 3.2): two more flat walls at the sides; all four walls under
PFC's stress servo install a confinement sigma_3, then the platens close while the lateral
walls hold sigma_3 (:func:`biaxial_compression`); the peaks at several sigma_3 give the
Mohr-Coulomb friction angle and cohesion (:func:`strength_envelope`).

A test stops once bonds have broken and the load is below ``post_peak`` times its peak at
a platen strain 1.2 times that of the peak, or at ``max_strain``.  Platens faster than
``MAX_PLATEN_ADVANCE`` R_min per time step are refused: a platen that outruns the contact
response overloads the discs it meets (a flat wall cannot be passed, but the overlap and
the local crushing grow with the speed).
"""
from __future__ import annotations

import dataclasses
import math
import time

import jax.numpy as jnp
import numpy as np

from quanta_jax.core.discs import DiscKind
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.chunks import advance, make_chunk
from quanta_jax.physics.bpm.wall_contact import wall_stiffness
from quanta_jax.scenes.model import (
    Bonding,
    DiscGroup,
    Numerics,
    Scene,
    SceneDomain,
    Solid,
    Wall,
)

MAX_PLATEN_ADVANCE = 0.005  # platen travel per step, in units of the smallest disc radius


@dataclasses.dataclass(frozen=True)
class Loading:
    """How a test is driven.  ``platen_speed`` [m/s] of each platen; ``post_peak``: stop
    when the load falls below this fraction of its peak; ``max_strain``: stop at this
    platen strain anyway; ``record_every`` steps between records."""

    platen_speed: float = 0.05
    local_damping: float = 0.7
    platen_friction: float = 0.0
    post_peak: float = 0.7
    max_strain: float = 0.02
    record_every: int = 50
    records_per_chunk: int = 20
    precision: str = "float64"
    seed: int = 0
    radius_rule: str = "pfc"  # P&C: R_bar = lambda_bar min(R_A, R_B)
    bond_model: str = "parallel_bonds"  # or 'flat_joints' (cracks: broken elements)


@dataclasses.dataclass
class LabCurve:
    """Records of one test (numpy, one entry per record, the first at t = 0)."""

    t: np.ndarray
    platen_strain: np.ndarray  # 2 v t / H (compression positive)
    stress: np.ndarray  # platen load / (W t) [Pa] (compression positive)
    load: np.ndarray  # mean platen reaction [N per metre of depth]
    gauge_axial: np.ndarray  # -du_y/dy over the gauge region (compression positive)
    gauge_lateral: np.ndarray  # du_x/dx over the gauge region (extension positive)
    broken_tension: np.ndarray
    broken_shear: np.ndarray
    energy_residual: np.ndarray  # budget total - its initial value [J/m]
    external_work: np.ndarray  # [J/m]
    escaped: np.ndarray  # discs whose centre lies beyond a platen's line
    platen_overlap: np.ndarray  # deepest disc-platen overlap / that disc's radius


@dataclasses.dataclass
class CompressionResult:
    curve: LabCurve
    youngs_modulus: float  # secant at 50 % of peak, gauge strain [Pa]
    youngs_modulus_platen: float  # secant at 50 % of peak, platen strain [Pa]
    poisson_ratio: float
    ucs: float  # [Pa]
    peak_strain: float  # platen strain at the peak
    cracks_at_peak: tuple  # (tension, shear)
    cracks_final: tuple
    info: dict


@dataclasses.dataclass
class BrazilianResult:
    curve: LabCurve
    tensile_strength: float  # 2 F_max / (pi D t) [Pa]
    peak_load: float  # [N/m]
    cracks_at_peak: tuple
    cracks_final: tuple
    energy_closure: float  # |residual| / external work at the end
    info: dict


BOTTOM, TOP, LEFT, RIGHT = 0, 1, 2, 3  # wall order of platen_scene (LEFT, RIGHT: confined)


def platen_scene(positions, radii, solid: Solid, loading: Loading, name: str,
                 confined: bool = False) -> Scene:
    """The specimen between two flat platens (walls ``BOTTOM``, ``TOP``) touching its
    lowest and highest discs at t = 0 and closing at ``loading.platen_speed`` each.
    ``confined``: two lateral walls ``LEFT``, ``RIGHT`` touching its outermost discs too, and
    all four walls at rest (a servo sets their velocities each step: ``servo_prestep``)."""
    lo = positions.min(0) - radii.max()
    hi = positions.max(0) + radii.max()
    width = hi[0] - lo[0]
    bottom = float((positions[:, 1] - radii).min())
    top = float((positions[:, 1] + radii).max())
    x_mid = float(0.5 * (lo[0] + hi[0]))
    v = 0.0 if confined else loading.platen_speed
    platen = dataclasses.replace(solid, name="platen", friction=loading.platen_friction,
                                 tensile_strength=math.inf, shear_strength=math.inf)
    pad = 3 * float(radii.max()) + 0.75 * width
    return Scene(
        name=name,
        effects=(loading.bond_model, "linear_contact", "wall_contacts", "local_damping"),
        domain=SceneDomain((lo[0] - pad, bottom - pad), (hi[0] + pad, top + pad)),
        solids=(solid, platen),
        discs=(DiscGroup("specimen", solid.name, positions=positions, radii=radii),),
        walls=(Wall("platen_bottom", (x_mid, bottom), (0.0, 1.0), "platen", (0.0, v)),
               Wall("platen_top", (x_mid, top), (0.0, -1.0), "platen", (0.0, -v)))
        + (lateral_walls(positions, radii) if confined else ()),
        bonding=Bonding(groups=("specimen",)), local_damping=loading.local_damping,
        bond_radius_rule=loading.radius_rule, seed=loading.seed,
        numerics=Numerics(t_end=1e-3, output_times=(1e-3,), precision=loading.precision))


def lateral_walls(positions, radii) -> tuple:
    """Walls ``LEFT`` and ``RIGHT`` (at rest) touching the specimen's outermost discs; the
    walls are infinite lines (``physics.bpm.wall_contact``), so they confine the whole
    height however the platens move."""
    left = float((positions[:, 0] - radii).min())
    right = float((positions[:, 0] + radii).max())
    y_mid = 0.5 * float((positions[:, 1] - radii).min() + (positions[:, 1] + radii).max())
    return (Wall("lateral_left", (left, y_mid), (1.0, 0.0), "platen"),
            Wall("lateral_right", (right, y_mid), (-1.0, 0.0), "platen"))


def platen_load(walls):
    """Mean platen reaction (compression positive) from the walls' reactions."""
    return 0.5 * (walls.force[TOP, 1] - walls.force[BOTTOM, 1])


def max_platen_speed(sim) -> float:
    """The fastest platen allowed: MAX_PLATEN_ADVANCE smallest radii per time step."""
    return MAX_PLATEN_ADVANCE * float(np.min(np.asarray(sim.state.radius))) / sim.dt


def _prepare(scene: Scene, loading: Loading):
    sim = prepare(scene)
    v_max = max_platen_speed(sim)
    if loading.platen_speed > v_max:
        raise ValueError(
            f"platen_speed = {loading.platen_speed:g} m/s exceeds the limit {v_max:.4g} m/s "
            f"(a platen may advance at most {MAX_PLATEN_ADVANCE:g} R_min per time step "
            f"dt = {sim.dt:.3g} s, or it overloads the discs it meets): lower "
            "Loading.platen_speed")
    if not 0 < loading.platen_speed:
        raise ValueError(f"platen_speed must be > 0 m/s, got {loading.platen_speed}")
    return sim


def _gauge_strains(sim, gauge_half_height: float):
    """``strains(state) -> (eps_a, eps_l)``: least-squares slopes -d u_y / d y and
    d u_x / d x of the displacements over the gauge discs, |y0 - y_mid| < gauge_half_height
    (compression axial, extension lateral positive)."""
    s0 = sim.state
    r0 = np.asarray(s0.r0)
    y_mid = 0.5 * (r0[:, 1].min() + r0[:, 1].max())
    gauge = np.abs(r0[:, 1] - y_mid) < gauge_half_height
    w = jnp.asarray(gauge, s0.u.dtype)
    x0 = jnp.asarray(r0)

    def slope(x, u):  # least-squares d u / d x over the gauge discs
        xm = jnp.sum(w * x) / jnp.sum(w)
        um = jnp.sum(w * u) / jnp.sum(w)
        return jnp.sum(w * (x - xm) * (u - um)) / jnp.sum(w * (x - xm) ** 2)

    def strains(s):
        return -slope(x0[:, 1], s.u[:, 1]), slope(x0[:, 0], s.u[:, 0])

    return strains


def _observer(sim, specimen_height: float, gauge_half_height: float):
    """observe(state, nbrs, params) for the records: loads, gauge strains, cracks, energy,
    escapes, deepest platen overlap.  Gauge: discs with |y0 - y_mid| < gauge_half_height."""
    gauge_strains = _gauge_strains(sim, gauge_half_height)
    y_top0, y_bot0 = (p[1] for p in (sim.model.walls.point[TOP], sim.model.walls.point[BOTTOM]))

    def observe(s, nbrs, p):
        b = sim.budget(s, nbrs, p)
        off = s.walls.offset + s.walls.offset_lo
        # signed distance of each disc centre inside each platen (< 0: beyond its line)
        d_top = (y_top0 - s.r0[:, 1]) + (off[TOP, 1] - s.u[:, 1])
        d_bot = (s.r0[:, 1] - y_bot0) + (s.u[:, 1] - off[BOTTOM, 1])
        inside = jnp.minimum(d_top, d_bot)
        eps_a, eps_l = gauge_strains(s)
        return {"t": s.t, "load": platen_load(s.walls), "gauge_axial": eps_a,
                "gauge_lateral": eps_l,
                "broken_tension": s.bonds.crack_counts()[0],
                "broken_shear": s.bonds.crack_counts()[1],
                "energy_total": b["total"], "external_work": b["external_work"],
                "escaped": jnp.sum(inside < 0),
                "platen_overlap": jnp.max((s.radius - inside) / s.radius)}

    return observe


class PastPeak:
    """The stopping rule of a platen test, fed the records chunk by chunk: True once bonds
    have broken and the load is below ``loading.post_peak`` times its peak at a strain 1.2
    times that of the peak, or once the strain exceeds ``loading.max_strain``."""

    def __init__(self, loading: Loading):
        self.loading, self.peak, self.peak_strain = loading, -math.inf, 0.0

    def __call__(self, load, strain, cracked) -> bool:
        for k in range(len(load)):
            if load[k] > self.peak:
                self.peak, self.peak_strain = load[k], strain[k]
            # a drop without broken bonds is a bedding-in transient, and one that is not
            # held while the platens close 20 % further a local crush at a platen
            if (cracked[k] and load[k] < self.loading.post_peak * self.peak
                    and strain[k] > 1.2 * self.peak_strain) or strain[k] > self.loading.max_strain:
                return True
        return False


def load_specimen_test(positions, radii, solid: Solid, loading: Loading, name: str,
                       gauge_fraction: float, log=None):
    """Run a platen test to ``post_peak`` after the peak (or ``max_strain``); returns
    ``(LabCurve, info)``."""
    t0 = time.perf_counter()
    positions, radii = np.asarray(positions, float), np.asarray(radii, float)
    scene = platen_scene(positions, radii, solid, loading, name)
    sim = _prepare(scene, loading)
    height = float((positions[:, 1] + radii).max() - (positions[:, 1] - radii).min())
    width = float((positions[:, 0] + radii).max() - (positions[:, 0] - radii).min())
    observe = _observer(sim, height, 0.5 * gauge_fraction * height)
    chunk = make_chunk(sim, loading.records_per_chunk, loading.record_every, observe)
    state, nbrs = sim.state, sim.nbrs
    first = {k: np.asarray(v)[None] for k, v in observe(state, nbrs, sim.params).items()}
    recs = [first]
    past_peak = PastPeak(loading)
    done = False
    while not done:
        state, nbrs, obs = advance(sim, chunk, state, nbrs)
        recs.append(obs)
        load = obs["load"]
        done = past_peak(load, 2 * loading.platen_speed * obs["t"] / height,
                         obs["broken_tension"] + obs["broken_shear"] > 0)
        if not np.all(np.isfinite(load)):
            raise FloatingPointError(f"{name}: non-finite platen load at t = "
                                     f"{float(obs['t'][-1]):.4g} s")
    rec = {k: np.concatenate([r[k] for r in recs]) for k in recs[0]}
    curve = LabCurve(
        t=rec["t"], platen_strain=2 * loading.platen_speed * rec["t"] / height,
        stress=rec["load"] / (width * scene.thickness), load=rec["load"],
        gauge_axial=rec["gauge_axial"], gauge_lateral=rec["gauge_lateral"],
        broken_tension=rec["broken_tension"], broken_shear=rec["broken_shear"],
        energy_residual=rec["energy_total"] - rec["energy_total"][0],
        external_work=rec["external_work"], escaped=rec["escaped"],
        platen_overlap=rec["platen_overlap"])
    info = {"n_discs": int(sim.state.n), "n_bonds": int(sim.state.bonds.count), "dt": sim.dt,
            "steps": int(state.step), "wall_time_s": time.perf_counter() - t0,
            "precision": loading.precision, "platen_speed": loading.platen_speed,
            "max_platen_speed": max_platen_speed(sim), "width": width, "height": height,
            "thickness": scene.thickness}
    if log:
        log(f"{name}: {info['n_discs']} discs, {info['n_bonds']} bonds, {info['steps']} "
            f"steps, {info['wall_time_s']:.1f} s")
    return curve, info


def _at_fraction_of_peak(stress: np.ndarray, fraction: float, x: np.ndarray) -> float:
    """x interpolated where ``stress`` first reaches ``fraction`` of its peak."""
    k_peak = int(np.argmax(stress))
    level = fraction * stress[k_peak]
    k = int(np.argmax(stress[:k_peak + 1] >= level))
    if k == 0:
        return float(x[0])
    s0, s1 = stress[k - 1], stress[k]
    return float(x[k - 1] + (level - s0) / (s1 - s0) * (x[k] - x[k - 1]))


def uniaxial_compression(positions, radii, solid: Solid, loading: Loading = Loading(),
                         log=None) -> CompressionResult:
    """Uniaxial compression of a rectangular specimen (see the module docstring)."""
    curve, info = load_specimen_test(positions, radii, solid, loading, "uniaxial",
                                     gauge_fraction=0.5, log=log)
    k = int(np.argmax(curve.stress))
    ucs = float(curve.stress[k])
    eps_a = _at_fraction_of_peak(curve.stress, 0.5, curve.gauge_axial)
    eps_l = _at_fraction_of_peak(curve.stress, 0.5, curve.gauge_lateral)
    eps_p = _at_fraction_of_peak(curve.stress, 0.5, curve.platen_strain)
    return CompressionResult(
        curve=curve, youngs_modulus=0.5 * ucs / eps_a, youngs_modulus_platen=0.5 * ucs / eps_p,
        poisson_ratio=eps_l / eps_a, ucs=ucs, peak_strain=float(curve.platen_strain[k]),
        cracks_at_peak=(int(curve.broken_tension[k]), int(curve.broken_shear[k])),
        cracks_final=(int(curve.broken_tension[-1]), int(curve.broken_shear[-1])), info=info)


def brazilian(positions, radii, solid: Solid, loading: Loading = Loading(post_peak=0.5),
              log=None) -> BrazilianResult:
    """Brazilian test of a disc specimen: sigma_t = 2 F_max / (pi D t)."""
    curve, info = load_specimen_test(positions, radii, solid, loading, "brazilian",
                                     gauge_fraction=0.5, log=log)
    k = int(np.argmax(curve.load))
    diameter = info["width"]
    f_max = float(curve.load[k])
    work = float(curve.external_work[-1])
    return BrazilianResult(
        curve=curve, tensile_strength=2 * f_max / (math.pi * diameter * info["thickness"]),
        peak_load=f_max, cracks_at_peak=(int(curve.broken_tension[k]),
                                         int(curve.broken_shear[k])),
        cracks_final=(int(curve.broken_tension[-1]), int(curve.broken_shear[-1])),
        energy_closure=abs(float(curve.energy_residual[-1])) / work, info=info)


@dataclasses.dataclass(frozen=True)
class Servo:
    """The stress servo of the walls of a confined test (see :func:`servo_prestep`).

    ``gain_fraction`` alpha of the stiffness-limited gain; the confinement counts as
    installed once every wall's stress is within ``install_tolerance`` (relative) of its
    target for ``install_records`` records in a row, and the test fails if that takes more
    than ``max_install_records`` records."""

    gain_fraction: float = 0.5
    install_tolerance: float = 0.01
    install_records: int = 5
    max_install_records: int = 4000


_PLATENS = np.array([1.0, 1.0, 0.0, 0.0])  # 1 for BOTTOM, TOP


def _wall_lengths(width, height):
    """(..., 4) loaded length of each wall: W for the platens, H for the lateral walls
    (operators only, so numpy records stay on the host: no eager jax kernels)."""
    platens = _PLATENS.astype(width.dtype)
    return width * platens + height * (1 - platens)


def wall_stresses(offset, force, point, normal, thickness):
    """``(sigma (..., 4), width, height)`` of a confined test from the walls' offsets and
    reactions (leading record axes allowed): the compressive stress on each wall

      sigma_w = -F_w . n_w / (L_w t),  L = W (platens), H (lateral walls),

    with the specimen's current width W = x_right - x_left and height H = y_top - y_bottom
    from the wall positions p0 + offset (F_w the discs' force on wall w, n_w its inward
    normal, t the thickness)."""
    pos = point + offset
    width = pos[..., RIGHT, 0] - pos[..., LEFT, 0]
    height = pos[..., TOP, 1] - pos[..., BOTTOM, 1]
    length = _wall_lengths(width[..., None], height[..., None])
    return -(force * normal).sum(-1) / (length * thickness), width, height


def servo_prestep(sim, gain_fraction: float):
    """``prestep(state, k, n_total, target, driven, speed)`` for ``lab.chunks.make_chunk``:
    sets each wall's velocity along its inward normal n_w before every step.

    A driven wall (``driven[w]``) moves at ``speed[w]`` [m/s]; the others follow PFC's
    stress servo (Itasca, PFC manual, 'servo-control'; Potyondy & Cundall 2004 sec. 3.2):

      v_w = G_w (sigma_target - sigma_w) n_w,   G_w = alpha L_w t / (k_w dt),

    k_w = N_w K_n the summed normal stiffness of the N_w discs touching the wall (K_n = 2 t
    E_c, ``physics.bpm.wall_contact``; N_w >= 1 so a wall in the air approaches at a finite
    speed): a step of v_w dt changes the wall's stress by at most alpha times the error if
    the discs stood still, so the servo cannot overshoot by itself for alpha < 1 (the discs
    behind the contacts only soften the response).  |v_w| is capped at MAX_PLATEN_ADVANCE
    R_min per step, the platens' limit.  sigma_w from :func:`wall_stresses` of the reactions
    of the last force evaluation (the current configuration)."""
    w, s0 = sim.model.walls, sim.state
    dtype = s0.u.dtype
    point, normal = jnp.asarray(w.point, dtype), jnp.asarray(w.normal, dtype)
    mat = np.asarray(w.material)
    kn, _ = wall_stiffness(np.asarray(sim.params.contact_modulus)[mat],
                           np.asarray(sim.params.contact_stiffness_ratio)[mat],
                           sim.model.thickness)
    kn = jnp.asarray(kn, dtype)
    thickness, dt = sim.model.thickness, sim.dt
    v_max = max_platen_speed(sim)
    free = (s0.kind == DiscKind.FREE)[:, None]

    def prestep(state, k, n_total, target, driven, speed):
        walls = state.walls
        off = walls.offset + walls.offset_lo
        sigma, width, height = wall_stresses(off, walls.force, point, normal, thickness)
        rel = (state.r0[:, None, :] - point[None]) + (state.u + state.u_lo)[:, None, :] - off[None]
        touching = (state.radius[:, None] - jnp.sum(rel * normal[None], -1) > 0) & free
        stiffness = jnp.maximum(jnp.sum(touching, 0), 1) * kn
        gain = gain_fraction * _wall_lengths(width, height) * thickness / (stiffness * dt)
        servo = jnp.clip(gain * (target - sigma), -v_max, v_max)
        v = jnp.where(driven, speed, servo)
        return state.replace(walls=walls.replace(velocity=v[:, None] * normal))

    return prestep


@dataclasses.dataclass
class BiaxialCurve:
    """Records of a confined test (numpy, one entry per record, the first after
    ``Loading.record_every`` steps; the loading stage starts at record ``loading_start``, the
    end of the confinement's installation)."""

    t: np.ndarray
    axial_strain: np.ndarray  # (H0 - H) / H0, H0 the height when the loading starts
    lateral_strain: np.ndarray  # (W - W0) / W0 (extension positive)
    axial_stress: np.ndarray  # sigma_1: mean of the two platens' stresses [Pa]
    confining_stress: np.ndarray  # sigma_3: mean of the two lateral walls' stresses [Pa]
    wall_stress: np.ndarray  # (records, 4) per wall, order BOTTOM, TOP, LEFT, RIGHT [Pa]
    gauge_axial: np.ndarray  # -du_y/dy over the gauge region since t = 0
    gauge_lateral: np.ndarray  # du_x/dx over the gauge region since t = 0
    broken_tension: np.ndarray
    broken_shear: np.ndarray
    loading_start: int


@dataclasses.dataclass
class BiaxialResult:
    curve: BiaxialCurve
    confinement: float  # the target sigma_3 [Pa]
    peak_axial_stress: float  # sigma_1 at the peak of sigma_1 - sigma_3 [Pa]
    peak_confinement: float  # measured sigma_3 at that record [Pa]
    confinement_held: float  # mean measured sigma_3 over the loading to the peak [Pa]
    peak_strain: float  # axial strain there
    confinement_error_mean: float  # mean |sigma_3 / target - 1| over the loading to the peak
    confinement_error_max: float  # its maximum
    youngs_modulus: float  # d(sigma_1 - sigma_3) / d eps_a, secant at 50 % of the peak [Pa]
    poisson_ratio: float  # d eps_l / d eps_a there (gauge strains, eps_l extension positive)
    cracks_at_peak: tuple  # (tension, shear)
    cracks_final: tuple
    info: dict


def _confined_test(sim, chunk, observe, confinement: float, loading: Loading, servo: Servo,
                   log=None) -> BiaxialResult:
    """Install sigma_3 on all four walls, then drive the platens at ``loading.platen_speed``
    each while the lateral walls hold sigma_3; stop per :class:`PastPeak` on
    sigma_1 - sigma_3."""
    t0 = time.perf_counter()
    w = sim.model.walls
    point, normal = np.asarray(w.point), np.asarray(w.normal)
    thickness = sim.model.thickness

    def stresses(obs):
        return wall_stresses(obs["offset"], obs["wall_force"], point, normal, thickness)

    dtype = sim.state.u.dtype
    target = jnp.full(4, confinement, dtype)
    speed = jnp.zeros(4, dtype)
    servo_all = jnp.zeros(4, bool)
    state, nbrs = sim.state, sim.nbrs
    recs = []
    held = 0
    while held < servo.install_records:
        state, nbrs, obs = advance(sim, chunk, state, nbrs, target, servo_all, speed)
        recs.append(obs)
        for ok in np.all(np.abs(stresses(obs)[0] / confinement - 1)
                         <= servo.install_tolerance, -1):
            held = held + 1 if ok else 0
        if sum(len(r["t"]) for r in recs) > servo.max_install_records:
            # a wall stress is K_n U / (2 R t) per contact with U / R ~ sigma / E_c, so the
            # rounding of U resolves it to about eps E_c
            grain = float(jnp.finfo(dtype).eps) * float(np.max(sim.params.contact_modulus))
            raise RuntimeError(
                f"the confinement {confinement:g} Pa was not installed within "
                f"{servo.max_install_records} records: raise Servo.max_install_records or "
                f"Servo.install_tolerance ({jnp.dtype(dtype).name} resolves a wall stress "
                f"to about eps E_c = {grain:.3g} Pa per contact: use float64 for "
                "confinements near that)")
    start = sum(len(r["t"]) for r in recs) - 1
    install_steps, t_load = int(state.step), float(state.t)
    platens = jnp.asarray([True, True, False, False])
    speed = jnp.full(4, loading.platen_speed, dtype)
    _, width, height = stresses(obs)
    w0, h0 = float(width[-1]), float(height[-1])
    past_peak = PastPeak(loading)
    done = False
    while not done:
        state, nbrs, obs = advance(sim, chunk, state, nbrs, target, platens, speed)
        recs.append(obs)
        sigma, _, _ = stresses(obs)
        q = 0.5 * (sigma[:, BOTTOM] + sigma[:, TOP]) - 0.5 * (sigma[:, LEFT] + sigma[:, RIGHT])
        if not np.all(np.isfinite(q)):
            raise FloatingPointError(f"biaxial: non-finite wall stress at t = "
                                     f"{float(obs['t'][-1]):.4g} s")
        done = past_peak(q, 2 * loading.platen_speed * (obs["t"] - t_load) / h0,
                         obs["broken_tension"] + obs["broken_shear"] > 0)
    rec = {k: np.concatenate([r[k] for r in recs]) for k in recs[0]}
    sigma, width, height = stresses(rec)
    curve = BiaxialCurve(
        t=rec["t"], axial_strain=(h0 - height) / h0, lateral_strain=(width - w0) / w0,
        axial_stress=0.5 * (sigma[:, BOTTOM] + sigma[:, TOP]),
        confining_stress=0.5 * (sigma[:, LEFT] + sigma[:, RIGHT]), wall_stress=sigma,
        gauge_axial=rec["gauge_axial"], gauge_lateral=rec["gauge_lateral"],
        broken_tension=rec["broken_tension"], broken_shear=rec["broken_shear"],
        loading_start=start)
    ld = slice(start, None)
    q = curve.axial_stress[ld] - curve.confining_stress[ld]
    k = int(np.argmax(q))
    err = np.abs(curve.confining_stress[ld][:k + 1] / confinement - 1)
    dq = q - q[0]
    eps_a = _at_fraction_of_peak(dq, 0.5, curve.gauge_axial[ld] - curve.gauge_axial[start])
    eps_l = _at_fraction_of_peak(dq, 0.5, curve.gauge_lateral[ld] - curve.gauge_lateral[start])
    kp = start + k
    info = {"n_discs": int(sim.state.n), "n_bonds": int(sim.state.bonds.count), "dt": sim.dt,
            "steps": int(state.step), "install_steps": install_steps,
            "wall_time_s": time.perf_counter() - t0, "precision": loading.precision,
            "platen_speed": loading.platen_speed, "width": w0, "height": h0,
            "thickness": thickness}
    if log:
        log(f"biaxial at {confinement / 1e6:g} MPa: {info['steps']} steps "
            f"({install_steps} installing), {info['wall_time_s']:.1f} s")
    return BiaxialResult(
        curve=curve, confinement=confinement, peak_axial_stress=float(curve.axial_stress[kp]),
        peak_confinement=float(curve.confining_stress[kp]),
        confinement_held=float(curve.confining_stress[ld][:k + 1].mean()),
        peak_strain=float(curve.axial_strain[kp]), confinement_error_mean=float(err.mean()),
        confinement_error_max=float(err.max()), youngs_modulus=0.5 * float(dq[k]) / eps_a,
        poisson_ratio=eps_l / eps_a,
        cracks_at_peak=(int(curve.broken_tension[kp]), int(curve.broken_shear[kp])),
        cracks_final=(int(curve.broken_tension[-1]), int(curve.broken_shear[-1])), info=info)


def _confined_setup(positions, radii, solid: Solid, loading: Loading, servo: Servo,
                    confinements):
    """(sim, chunk, observe) of a confined test: one compile serves every confinement (the
    targets and wall speeds are arguments of the chunk)."""
    if not all(c > 0 for c in confinements):
        raise ValueError(f"confinements must be > 0 Pa (the servo's error is relative; P&C's "
                         f"lowest: 0.1 MPa), got {list(confinements)}")
    positions, radii = np.asarray(positions, float), np.asarray(radii, float)
    sim = _prepare(platen_scene(positions, radii, solid, loading, "biaxial", confined=True),
                   loading)
    height = float((positions[:, 1] + radii).max() - (positions[:, 1] - radii).min())
    gauge_strains = _gauge_strains(sim, 0.25 * height)

    def observe(s, nbrs, p):
        eps_a, eps_l = gauge_strains(s)
        tension, shear = s.bonds.crack_counts()
        return {"t": s.t, "offset": s.walls.offset + s.walls.offset_lo,
                "wall_force": s.walls.force, "gauge_axial": eps_a, "gauge_lateral": eps_l,
                "broken_tension": tension, "broken_shear": shear}

    chunk = make_chunk(sim, loading.records_per_chunk, loading.record_every, observe,
                       servo_prestep(sim, servo.gain_fraction))
    return sim, chunk, observe


def biaxial_compression(positions, radii, solid: Solid, confinement: float,
                        loading: Loading = Loading(), servo: Servo = Servo(),
                        log=None) -> BiaxialResult:
    """Confined (biaxial) compression of a rectangular specimen (P&C 2004 sec. 3.2): four
    flat walls, the platens (``BOTTOM``, ``TOP``) and two lateral walls (``LEFT``,
    ``RIGHT``), all under the stress servo of :func:`servo_prestep`.

    1. Installation: all four walls servo to sigma_3 = ``confinement`` [Pa] until each holds
       it within ``servo.install_tolerance`` (``Servo``).
    2. Loading: the platens close at ``loading.platen_speed`` each while the lateral walls
       hold sigma_3; axial stress sigma_1 = platen reaction / (W t), confining stress
       sigma_3 = lateral reaction / (H t), W, H the current width and height from the wall
       positions; axial strain (H0 - H) / H0 from the start of the loading.
    3. Strength: sigma_1 at the peak of sigma_1 - sigma_3; the test stops per
       :class:`PastPeak` on sigma_1 - sigma_3.
    E and nu: secant d(sigma_1 - sigma_3) / d eps_a and d eps_l / d eps_a at 50 % of the
    peak deviator, from the gauge strains (central half of the height) since the start of
    the loading.  Compression positive, as the other lab tests."""
    sim, chunk, observe = _confined_setup(positions, radii, solid, loading, servo,
                                          [confinement])
    return _confined_test(sim, chunk, observe, confinement, loading, servo, log)


@dataclasses.dataclass
class StrengthEnvelope:
    """Mohr-Coulomb fit of the peak axial stress against the confinement (least squares):

      sigma_1 = UCS_fit + N_phi sigma_3,   N_phi = (1 + sin phi) / (1 - sin phi),
      c = UCS_fit (1 - sin phi) / (2 cos phi)   (= UCS_fit / (2 sqrt(N_phi))),

    (Jaeger, Cook & Zimmerman 2007, Fundamentals of Rock Mechanics, sec. 4.5), with sigma_3
    the confinement held: its mean measured value over the loading to the peak (the value
    at the peak record alone carries the kick of the cracks that make the peak)."""

    results: list  # BiaxialResult per confinement
    sigma_3: np.ndarray  # held (mean measured over the loading to the peak) [Pa]
    sigma_1: np.ndarray  # peak axial stress [Pa]
    ucs_fit: float  # [Pa]
    n_phi: float
    friction_angle: float  # phi [deg]
    cohesion: float  # c [Pa]
    r_squared: float
    wall_time_s: float


def mohr_coulomb_fit(sigma_3, sigma_1) -> dict:
    """``{ucs_fit, n_phi, friction_angle [deg], cohesion, r_squared}`` of the least-squares
    line sigma_1 = UCS_fit + N_phi sigma_3 (see :class:`StrengthEnvelope`); needs N_phi >= 1
    for a real phi >= 0 (phi = asin((N_phi - 1) / (N_phi + 1)))."""
    s3, s1 = np.asarray(sigma_3, float), np.asarray(sigma_1, float)
    n_phi, ucs = np.polyfit(s3, s1, 1)
    resid = s1 - (ucs + n_phi * s3)
    r2 = 1 - np.sum(resid**2) / np.sum((s1 - s1.mean()) ** 2)
    sin_phi = (n_phi - 1) / (n_phi + 1)
    phi = math.asin(sin_phi) if n_phi >= 1 else math.nan
    return {"ucs_fit": float(ucs), "n_phi": float(n_phi), "friction_angle": math.degrees(phi),
            "cohesion": float(ucs * (1 - sin_phi) / (2 * math.cos(phi))), "r_squared": float(r2)}


def strength_envelope(positions, radii, solid: Solid, confinements, loading: Loading = Loading(),
                      servo: Servo = Servo(), log=None) -> StrengthEnvelope:
    """Biaxial tests at each of ``confinements`` [Pa] (>= 3) on the same specimen and the
    Mohr-Coulomb fit of their peaks.  The tests run one after another (the stopping rule
    decides on the host, per test, when a test is past its peak) through one compiled chunk."""
    if len(confinements) < 3:
        raise ValueError(f"a Mohr-Coulomb fit needs >= 3 confinements, got {len(confinements)}")
    t0 = time.perf_counter()
    sim, chunk, observe = _confined_setup(positions, radii, solid, loading, servo,
                                          confinements)
    results = [_confined_test(sim, chunk, observe, float(c), loading, servo, log)
               for c in confinements]
    s3 = np.array([r.confinement_held for r in results])
    s1 = np.array([r.peak_axial_stress for r in results])
    return StrengthEnvelope(results=results, sigma_3=s3, sigma_1=s1, **mohr_coulomb_fit(s3, s1),
                            wall_time_s=time.perf_counter() - t0)


def plot_stress_strain(results: dict, path, title: str = "") -> None:
    """Stress-strain figure (matplotlib, Agg) of ``{label: CompressionResult or
    BrazilianResult}``: axial stress against platen strain, and for compression the gauge
    axial and lateral strains."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for label, res in results.items():
        c = res.curve
        ax.plot(1e3 * c.platen_strain, c.stress / 1e6, label=f"{label}: platen strain")
        if isinstance(res, CompressionResult):
            ax.plot(1e3 * c.gauge_axial, c.stress / 1e6, "--", label=f"{label}: gauge axial")
            ax.plot(-1e3 * c.gauge_lateral, c.stress / 1e6, ":",
                    label=f"{label}: gauge lateral (-)")
    ax.set_xlabel("strain [1e-3] (compression positive)")
    ax.set_ylabel("platen stress F / (W t) [MPa]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)



def plot_envelope(envelope: StrengthEnvelope, path, title: str = "") -> None:
    """Strength-envelope figure (matplotlib, Agg): the deviator sigma_1 - sigma_3 against
    the axial strain of each test, the Mohr circles at the peaks with the fitted Coulomb
    line tau = c + sigma tan(phi), and sigma_1 against sigma_3 with the fitted line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_q, ax_m, ax_s) = plt.subplots(1, 3, figsize=(14, 4.5))
    for r in envelope.results:
        c, k = r.curve, r.curve.loading_start
        ax_q.plot(1e3 * c.axial_strain[k:], (c.axial_stress[k:] - c.confining_stress[k:]) / 1e6,
                  label=f"sigma_3 = {r.confinement / 1e6:g} MPa")
    ax_q.set_xlabel("axial strain [1e-3]")
    ax_q.set_ylabel("sigma_1 - sigma_3 [MPa]")
    ax_q.legend(fontsize=7)
    s3, s1 = envelope.sigma_3 / 1e6, envelope.sigma_1 / 1e6
    angle = np.linspace(0, np.pi, 100)
    for lo, hi in zip(s3, s1):
        centre, radius = 0.5 * (lo + hi), 0.5 * (hi - lo)
        ax_m.plot(centre + radius * np.cos(angle), radius * np.sin(angle), "C0")
    sigma = np.linspace(0, s1.max(), 10)
    phi = math.radians(envelope.friction_angle)
    ax_m.plot(sigma, envelope.cohesion / 1e6 + sigma * math.tan(phi), "C3--",
              label=f"phi = {envelope.friction_angle:.1f} deg, c = "
                    f"{envelope.cohesion / 1e6:.1f} MPa")
    ax_m.set_aspect("equal")
    ax_m.set_xlabel("normal stress sigma [MPa]")
    ax_m.set_ylabel("shear stress tau [MPa]")
    ax_m.legend(fontsize=7)
    line = np.linspace(0, 1.1 * s3.max(), 10)
    ax_s.plot(s3, s1, "o", label="peaks")
    ax_s.plot(line, envelope.ucs_fit / 1e6 + envelope.n_phi * line, "C3--",
              label=f"sigma_1 = {envelope.ucs_fit / 1e6:.1f} + {envelope.n_phi:.2f} sigma_3 "
                    f"(R^2 = {envelope.r_squared:.3f})")
    ax_s.set_xlabel("sigma_3 [MPa]")
    ax_s.set_ylabel("peak sigma_1 [MPa]")
    ax_s.legend(fontsize=7)
    for ax in (ax_q, ax_m, ax_s):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
