"""Lac du Bonnet granite with the 2D bonded-particle micro-parameters of Potyondy & Cundall
2004 (Int. J. Rock Mech. Min. Sci. 41:1329; the reference summary in
shared/reference/bpm-reference-data.md sec. 5, after their Tables 1, 3 and 4):

  density 2630 kg/m^3, R_max / R_min = 1.66, E_c = E_bar_c = 62 GPa,
  k_n / k_s = k_bar_n / k_bar_s = 2.5, mu = 0.5, lambda_bar = 1,
  sigma_bar_c = tau_bar_c = 157 +- 36 MPa (normal distributions), beta_bar = 1.

Their PFC2D material gave E ~ 69-70 GPa, nu ~ 0.25, UCS ~ 199 MPa and a Brazilian strength
about 3x the laboratory 9.3 MPa; the laboratory granite (Martin & Chandler 1994): E = 69 +-
5.8 GPa, nu = 0.26 +- 0.04, UCS = 200 +- 22 MPa, Brazilian 9.3 +- 1.3 MPa.

Specimens: 31.7 mm x 63.4 mm (2:1) for compression, a 31.7 mm disc for the Brazilian test,
from :mod:`quanta_jax.lab.genesis` (cached); R_min sets the resolution per tier.
"""
from __future__ import annotations

import dataclasses
import time

from quanta_jax.lab.genesis import GenesisSpec, cached_genesis
from quanta_jax.lab.virtual_tests import Loading, brazilian, uniaxial_compression
from quanta_jax.scenes.model import Solid

LAC_DU_BONNET = Solid(
    "lac_du_bonnet", density=2630.0, contact_modulus=62e9, contact_stiffness_ratio=2.5,
    friction=0.5, bond_modulus=62e9, bond_stiffness_ratio=2.5, bond_radius_multiplier=1.0,
    tensile_strength=157e6, tensile_strength_std=36e6, shear_strength=157e6,
    shear_strength_std=36e6, moment_contribution=1.0)
RADIUS_RATIO = 1.66
WIDTH, HEIGHT = 0.0317, 0.0634
R_MIN = {"coarse": 0.81e-3, "full": 0.45e-3}  # 454 and 1463 discs in the rectangle
# the Brazilian disc is finer: at 0.81 mm (~140 discs) the first cracks crush the disc under
# a platen instead of splitting it
R_MIN_DISC = {"coarse": 0.55e-3, "full": 0.4e-3}
PLATEN_SPEED = {"coarse": 0.2, "full": 0.1}  # m/s per platen (rate check: validation.compression)

PFC2D = {"E": 69.5e9, "nu": 0.25, "UCS": 199e6, "brazilian": 3 * 9.3e6}
LAB = {"E": 69e9, "nu": 0.26, "UCS": 200e6, "brazilian": 9.3e6}


# genesis study: ~450, ~1470, ~4000 discs in the rectangle (P&C's 2D specimen: R_min 0.27 mm)
STUDY_R_MIN = (0.81e-3, 0.45e-3, 0.27e-3)
PC_POROSITY = 0.16  # P&C 2004's 2D target porosity
POROSITY_GOAL, STRESS_GOAL, RATIO_GOAL = 0.17, 0.05, 1e-3


def ldb_genesis_spec(shape: str, r_min: float, seed: int = 1) -> GenesisSpec:
    return GenesisSpec(shape, WIDTH, HEIGHT if shape == "rectangle" else 0.0, r_min=r_min,
                       r_max=RADIUS_RATIO * r_min, contact_modulus=LAC_DU_BONNET.contact_modulus,
                       density=LAC_DU_BONNET.density, seed=seed)


def ldb_specimen(shape: str, tier: str, seed: int = 1, log=None):
    r_min = (R_MIN if shape == "rectangle" else R_MIN_DISC)[tier]
    return cached_genesis(ldb_genesis_spec(shape, r_min, seed), log)


def genesis_line(sp) -> str:
    m = sp.meta
    how = "cached" if m.get("cached") else "generated"
    return (f"  genesis ({how}, float64): {m['n_discs']} discs, porosity {m['porosity']:.3f}, "
            f"{m['mean_contacts']:.2f} contacts/disc, {m['floaters_grown']} floaters grown, "
            f"{m['floaters_removed']} removed, mean stress {m['mean_stress'] / 1e6:.4f} MPa, "
            f"unbalanced-force ratio {m['unbalanced_ratio']:.2g}, {m['wall_time_s']:.1f} s")


def genesis_study(log=None) -> bool:
    """Genesis accuracy vs cost: the Lac du Bonnet rectangle at each R_min of STUDY_R_MIN
    (seed 1, float64; cached specimens report the wall time of their generation).  Goals:
    porosity <= 0.17 (P&C: 0.16), mean stress within 5 % of -0.1 MPa, unbalanced-force
    ratio <= 1e-3."""
    print("genesis study, Lac du Bonnet rectangle 31.7 x 63.4 mm, R_max/R_min = 1.66, float64")
    print(f"{'R_min mm':>8} {'discs':>6} {'porosity':>8} {'bulk':>6} {'|dsigma0| %':>11} "
          f"{'ratio':>8} {'grown':>6} {'removed':>7} {'relax':>5} {'wall s':>7}")
    ok = True
    for r_min in STUDY_R_MIN:
        m = cached_genesis(ldb_genesis_spec("rectangle", r_min), log).meta
        error = abs(m["mean_stress"] / -m["isotropic_stress"] - 1)
        print(f"{1e3 * r_min:8.2f} {m['n_discs']:6d} {m['porosity']:8.4f} "
              f"{m['bulk_porosity']:6.3f} {100 * error:11.2f} {m['unbalanced_ratio']:8.1e} "
              f"{m['floaters_grown']:6d} {m['floaters_removed']:7d} {m['relaxations']:5d} "
              f"{m['wall_time_s']:7.1f}")
        ok &= error <= STRESS_GOAL and m["unbalanced_ratio"] <= RATIO_GOAL
        last = m
    ok &= last["porosity"] <= POROSITY_GOAL
    print(f"bulk: porosity without 2 R_max along the walls; P&C's target {PC_POROSITY}")
    print(f"goal: stress within {100 * STRESS_GOAL:g} %, ratio <= {RATIO_GOAL:g} at every "
          f"resolution, porosity <= {POROSITY_GOAL} at the finest:", "met" if ok else "MISSED")
    return ok


def specimen_properties(solid: Solid, tier: str, precision: str,
                        bond_model: str = "parallel_bonds", platen_speed: float | None = None):
    """Uniaxial compression of the rectangle and the Brazilian test of the disc of ``tier``:
    ``(rect, disc, loading, compression result, Brazilian result, {E, nu, UCS, brazilian})``
    (E secant at 50 % of the peak from the gauge strain); platens at ``platen_speed``
    (default ``PLATEN_SPEED[tier]``)."""
    rect = ldb_specimen("rectangle", tier)
    disc = ldb_specimen("disc", tier)
    loading = Loading(platen_speed=platen_speed or PLATEN_SPEED[tier], precision=precision,
                      bond_model=bond_model)
    uc = uniaxial_compression(rect.positions, rect.radii, solid, loading)
    bz = brazilian(disc.positions, disc.radii, solid,
                   dataclasses.replace(loading, post_peak=0.5))
    ours = {"E": uc.youngs_modulus, "nu": uc.poisson_ratio, "UCS": uc.ucs,
            "brazilian": bz.tensile_strength}
    return rect, disc, loading, uc, bz, ours


def validate_lac_du_bonnet(tier: str = "coarse", precision: str = "float64") -> bool:
    """Goal: E and UCS within 20 % of P&C's PFC2D values, nu within 0.05 of theirs, and a
    Brazilian strength 2-4x the laboratory value (P&C: ~3x).  ``tier='study'``:
    :func:`genesis_study`."""
    if tier == "study":
        return genesis_study()
    t0 = time.perf_counter()
    rect, disc, loading, uc, bz, ours = specimen_properties(LAC_DU_BONNET, tier, precision)
    print(f"Lac du Bonnet (P&C 2004 2D micro-parameters), tier {tier}, {precision}, platens "
          f"{PLATEN_SPEED[tier]} m/s, local damping {loading.local_damping}")
    print(genesis_line(rect))
    print(genesis_line(disc))
    print(f"  compression: {uc.info['n_discs']} discs, {uc.info['n_bonds']} bonds, "
          f"{uc.info['steps']} steps, {uc.info['wall_time_s']:.1f} s; Brazilian: "
          f"{bz.info['n_discs']} discs, {bz.info['steps']} steps, {bz.info['wall_time_s']:.1f} s")
    print(f"{'':>10} {'ours':>9} {'P&C 2D':>9} {'lab':>9}")
    scale = {"E": (1e9, "GPa"), "nu": (1.0, ""), "UCS": (1e6, "MPa"), "brazilian": (1e6, "MPa")}
    for k, (s, unit) in scale.items():
        print(f"{k:>10} {ours[k] / s:9.3f} {PFC2D[k] / s:9.3f} {LAB[k] / s:9.3f} {unit}")
    print(f"  E from platen strain (incl. bedding): {uc.youngs_modulus_platen / 1e9:.2f} GPa; "
          f"cracks at peak (tension, shear): UCS {uc.cracks_at_peak}, Brazilian "
          f"{bz.cracks_at_peak}; Brazilian / lab = {ours['brazilian'] / LAB['brazilian']:.2f}")
    ok = (abs(ours["E"] / PFC2D["E"] - 1) <= 0.2 and abs(ours["UCS"] / PFC2D["UCS"] - 1) <= 0.2
          and abs(ours["nu"] - PFC2D["nu"]) <= 0.05
          and 2 <= ours["brazilian"] / LAB["brazilian"] <= 4)
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    print("goal: E, UCS within 20 %, nu within 0.05 of PFC2D, Brazilian 2-4x lab:",
          "met" if ok else "MISSED")
    return ok


# Flat-jointed Lac du Bonnet (``Loading(bond_model="flat_joints")``), calibrated by hand on
# the coarse specimens (float64) at the quasi-static FLAT_JOINT_PLATEN_SPEED to LAB within
# FLAT_JOINT_TOLERANCE: 8 elements per interface, 60 % bonded, a cohesion far above the
# tensile strength and a radius multiplier lambda = 1.3 set BTS/UCS (~0.048), then
# E ~ E* (at fixed strengths), nu ~ kappa, and UCS and BTS ~ the strengths together (at
# fixed stiffness: quasi-static homogeneity); strengths normal, std 20 % of the mean
# (docs/rock-materials.md#flat-joints)
def _flat_joints(name: str, modulus: float, radius_multiplier: float, tensile: float,
                 cohesion: float, friction: float) -> Solid:
    """Lac du Bonnet with flat joints of 8 elements, kappa* = 1.65, phi_b = 0, 60 % bonded
    and 40 % slits; E* = E_c = ``modulus``; strengths normal, std 20 % of the mean."""
    return dataclasses.replace(
        LAC_DU_BONNET, name=name, contact_modulus=modulus, flat_joint_elements=8,
        flat_joint_modulus=modulus, flat_joint_stiffness_ratio=1.65,
        flat_joint_radius_multiplier=radius_multiplier, flat_joint_tensile_strength=tensile,
        flat_joint_tensile_strength_std=0.2 * tensile, flat_joint_cohesion=cohesion,
        flat_joint_cohesion_std=0.2 * cohesion, flat_joint_friction_angle=0.0,
        flat_joint_friction=friction, flat_joint_bonded_fraction=0.6,
        flat_joint_gapped_fraction=0.0)


LAC_DU_BONNET_FLAT_JOINTS = _flat_joints("lac_du_bonnet_flat_joints", 72e9, 1.3, 37.5e6,
                                         653e6, 0.9)
# m/s per platen: flat-jointed strengths settle only at or below it (UCS at 0.2 m/s is 71 %
# above its quasi-static value; `quanta validate loading_rate`)
FLAT_JOINT_PLATEN_SPEED = 0.025
# the materials of the strength-gradient checks on lab.strength's small specimens
# (tests/test_differentiable_strength.py, benchmarks/strength_gradients.py): parallel bonds
# with a lower shear strength, and flat joints (8 elements, lambda = 1, sigma_t 46 +- 9.2
# MPa) with a low cohesion and element friction, so that both failure modes occur before
# the peak; the flat-jointed small rectangle peaks near step 1700 (run 4000), its disc
# near 1250 (run 3000)
GRADIENT_CHECK_PARALLEL_BONDS = dataclasses.replace(LAC_DU_BONNET, shear_strength=100e6)
GRADIENT_CHECK_FLAT_JOINTS = _flat_joints("gradient_check_flat_joints", 92.6e9, 1.0, 46e6,
                                          150e6, 0.4)
GRADIENT_CHECK_FLAT_JOINT_STEPS = {"uniaxial": 4000, "brazilian": 3000}
# relative (nu: absolute) tolerance of each property against LAB
FLAT_JOINT_TOLERANCE = {"E": 0.02, "nu": 0.02, "UCS": 0.05, "brazilian": 0.10}


def validate_lac_du_bonnet_flat_joints(tier: str = "coarse", precision: str = "float64") -> bool:
    """Goal: the flat-jointed material meets the laboratory E, nu, UCS and Brazilian strength
    within ``FLAT_JOINT_TOLERANCE`` (calibrated at ``tier='coarse'``; other tiers show the
    resolution dependence), both tests at the quasi-static ``FLAT_JOINT_PLATEN_SPEED``.
    The parallel-bond material runs beside it at the same speed for its BTS/UCS."""
    t0 = time.perf_counter()
    rect, disc, loading, uc, bz, fj = specimen_properties(
        LAC_DU_BONNET_FLAT_JOINTS, tier, precision, "flat_joints", FLAT_JOINT_PLATEN_SPEED)
    *_, pb = specimen_properties(LAC_DU_BONNET, tier, precision,
                                 platen_speed=FLAT_JOINT_PLATEN_SPEED)
    print(f"Lac du Bonnet, flat joints vs parallel bonds, tier {tier}, {precision}, platens "
          f"{loading.platen_speed} m/s, local damping {loading.local_damping}")
    print(genesis_line(rect))
    print(genesis_line(disc))
    print(f"  flat joints: compression {uc.info['steps']} steps {uc.info['wall_time_s']:.1f} s, "
          f"Brazilian {bz.info['steps']} steps {bz.info['wall_time_s']:.1f} s; broken elements "
          f"(tension, shear) at the peaks: UCS {uc.cracks_at_peak}, Brazilian "
          f"{bz.cracks_at_peak}")
    print(f"{'':>10} {'flat j.':>9} {'lab':>9} {'tolerance':>10} {'':>6} {'par. b.':>9}")
    scale = {"E": (1e9, "GPa"), "nu": (1.0, ""), "UCS": (1e6, "MPa"), "brazilian": (1e6, "MPa")}
    ok = True
    for k, (s, unit) in scale.items():
        tol = FLAT_JOINT_TOLERANCE[k]
        error = fj[k] - LAB[k] if k == "nu" else fj[k] / LAB[k] - 1
        met = abs(error) <= tol
        ok &= met
        band = f"+-{tol:g}" if k == "nu" else f"+-{100 * tol:g} %"
        print(f"{k:>10} {fj[k] / s:9.3f} {LAB[k] / s:9.3f} {band:>10} "
              f"{'met' if met else 'MISSED':>6} {pb[k] / s:9.3f} {unit}")
    print(f"  BTS/UCS: flat joints {fj['brazilian'] / fj['UCS']:.4f}, parallel bonds "
          f"{pb['brazilian'] / pb['UCS']:.4f}, lab {LAB['brazilian'] / LAB['UCS']:.4f}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    print("goal: E, nu, UCS, Brazilian of the flat joints within tolerance of the lab:",
          "met" if ok else "MISSED")
    return ok
