"""Virtual laboratory tests on bonded-disc specimens (Potyondy & Cundall 2004, sec. 3.2-3.3).

Both tests squeeze a specimen between two platens: flat walls (``physics.bpm.wall_contact``)
touching its lowest and highest discs, moving toward each other at ``platen_speed`` each.
The specimen is parallel-bonded at t = 0 (touching discs, gap <= 1e-6 R); the platens push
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

from quanta_jax.driver.simulation import prepare
from quanta_jax.lab.chunks import advance, make_chunk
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


BOTTOM, TOP = 0, 1  # wall order of platen_scene


def platen_scene(positions, radii, solid: Solid, loading: Loading, name: str) -> Scene:
    """The specimen between two flat platens (walls ``BOTTOM``, ``TOP``) touching its
    lowest and highest discs at t = 0 and closing at ``loading.platen_speed`` each."""
    lo = positions.min(0) - radii.max()
    hi = positions.max(0) + radii.max()
    width = hi[0] - lo[0]
    bottom = float((positions[:, 1] - radii).min())
    top = float((positions[:, 1] + radii).max())
    x_mid = float(0.5 * (lo[0] + hi[0]))
    v = loading.platen_speed
    platen = dataclasses.replace(solid, name="platen", friction=loading.platen_friction,
                                 tensile_strength=math.inf, shear_strength=math.inf)
    pad = 3 * float(radii.max()) + 0.75 * width
    return Scene(
        name=name,
        effects=("parallel_bonds", "linear_contact", "wall_contacts", "local_damping"),
        domain=SceneDomain((lo[0] - pad, bottom - pad), (hi[0] + pad, top + pad)),
        solids=(solid, platen),
        discs=(DiscGroup("specimen", solid.name, positions=positions, radii=radii),),
        walls=(Wall("platen_bottom", (x_mid, bottom), (0.0, 1.0), "platen", (0.0, v)),
               Wall("platen_top", (x_mid, top), (0.0, -1.0), "platen", (0.0, -v))),
        bonding=Bonding(groups=("specimen",)), local_damping=loading.local_damping,
        bond_radius_rule=loading.radius_rule, seed=loading.seed,
        numerics=Numerics(t_end=1e-3, output_times=(1e-3,), precision=loading.precision))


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


def _observer(sim, specimen_height: float, gauge_half_height: float):
    """observe(state, nbrs, params) for the records: loads, gauge strains, cracks, energy,
    escapes, deepest platen overlap.  Gauge: discs with |y0 - y_mid| < gauge_half_height."""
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

    y_top0, y_bot0 = (p[1] for p in (sim.model.walls.point[TOP], sim.model.walls.point[BOTTOM]))

    def observe(s, nbrs, p):
        b = sim.budget(s, nbrs, p)
        off = s.walls.offset + s.walls.offset_lo
        # signed distance of each disc centre inside each platen (< 0: beyond its line)
        d_top = (y_top0 - s.r0[:, 1]) + (off[TOP, 1] - s.u[:, 1])
        d_bot = (s.r0[:, 1] - y_bot0) + (s.u[:, 1] - off[BOTTOM, 1])
        inside = jnp.minimum(d_top, d_bot)
        return {"t": s.t, "load": platen_load(s.walls),
                "gauge_axial": -slope(x0[:, 1], s.u[:, 1]),
                "gauge_lateral": slope(x0[:, 0], s.u[:, 0]),
                "broken_tension": jnp.sum(s.bonds.broken_mode == 1),
                "broken_shear": jnp.sum(s.bonds.broken_mode == 2),
                "energy_total": b["total"], "external_work": b["external_work"],
                "escaped": jnp.sum(inside < 0),
                "platen_overlap": jnp.max((s.radius - inside) / s.radius)}

    return observe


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
    peak, peak_strain, done = 0.0, 0.0, False
    while not done:
        state, nbrs, obs = advance(sim, chunk, state, nbrs)
        recs.append(obs)
        load = obs["load"]
        strain = 2 * loading.platen_speed * obs["t"] / height
        cracked = obs["broken_tension"] + obs["broken_shear"] > 0
        for k in range(len(load)):
            if load[k] > peak:
                peak, peak_strain = load[k], strain[k]
            # a drop without broken bonds is a bedding-in transient, and one that is not
            # held while the platens close 20 % further a local crush at a platen
            if (cracked[k] and load[k] < loading.post_peak * peak
                    and strain[k] > 1.2 * peak_strain) or strain[k] > loading.max_strain:
                done = True
                break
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


def _at_fraction_of_peak(curve: LabCurve, fraction: float, x: np.ndarray) -> float:
    """x interpolated where the stress first reaches ``fraction`` of its peak."""
    k_peak = int(np.argmax(curve.stress))
    level = fraction * curve.stress[k_peak]
    k = int(np.argmax(curve.stress[:k_peak + 1] >= level))
    if k == 0:
        return float(x[0])
    s0, s1 = curve.stress[k - 1], curve.stress[k]
    return float(x[k - 1] + (level - s0) / (s1 - s0) * (x[k] - x[k - 1]))


def uniaxial_compression(positions, radii, solid: Solid, loading: Loading = Loading(),
                         log=None) -> CompressionResult:
    """Uniaxial compression of a rectangular specimen (see the module docstring)."""
    curve, info = load_specimen_test(positions, radii, solid, loading, "uniaxial",
                                     gauge_fraction=0.5, log=log)
    k = int(np.argmax(curve.stress))
    ucs = float(curve.stress[k])
    eps_a = _at_fraction_of_peak(curve, 0.5, curve.gauge_axial)
    eps_l = _at_fraction_of_peak(curve, 0.5, curve.gauge_lateral)
    eps_p = _at_fraction_of_peak(curve, 0.5, curve.platen_strain)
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

