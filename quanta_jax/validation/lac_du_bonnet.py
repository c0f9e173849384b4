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
R_MIN = {"coarse": 0.81e-3, "full": 0.45e-3}  # ~420 and ~1400 discs in the rectangle
# the Brazilian disc is finer: at 0.81 mm (~140 discs) the first cracks crush the disc under
# a platen instead of splitting it
R_MIN_DISC = {"coarse": 0.55e-3, "full": 0.4e-3}
PLATEN_SPEED = {"coarse": 0.2, "full": 0.1}  # m/s per platen (rate check: validation.compression)

PFC2D = {"E": 69.5e9, "nu": 0.25, "UCS": 199e6, "brazilian": 3 * 9.3e6}
LAB = {"E": 69e9, "nu": 0.26, "UCS": 200e6, "brazilian": 9.3e6}


def ldb_specimen(shape: str, tier: str, seed: int = 1, log=None):
    r_min = (R_MIN if shape == "rectangle" else R_MIN_DISC)[tier]
    spec = GenesisSpec(shape, WIDTH, HEIGHT if shape == "rectangle" else 0.0, r_min=r_min,
                       r_max=RADIUS_RATIO * r_min, contact_modulus=LAC_DU_BONNET.contact_modulus,
                       density=LAC_DU_BONNET.density, seed=seed)
    return cached_genesis(spec, log)


def genesis_line(sp) -> str:
    m = sp.meta
    how = "cached" if m.get("cached") else "generated"
    return (f"  genesis ({how}, float64): {m['n_discs']} discs, porosity {m['porosity']:.3f}, "
            f"{m['mean_contacts']:.2f} contacts/disc, {m['floaters_removed']} floaters removed, "
            f"mean stress {m['mean_stress'] / 1e6:.3f} MPa, {m['steps']} steps, "
            f"{m['wall_time_s']:.1f} s")


def validate_lac_du_bonnet(tier: str = "coarse", precision: str = "float64") -> bool:
    """Goal: E and UCS within 20 % of P&C's PFC2D values, nu within 0.05 of theirs, and a
    Brazilian strength 2-4x the laboratory value (P&C: ~3x)."""
    t0 = time.perf_counter()
    rect = ldb_specimen("rectangle", tier)
    disc = ldb_specimen("disc", tier)
    loading = Loading(platen_speed=PLATEN_SPEED[tier], precision=precision)
    uc = uniaxial_compression(rect.positions, rect.radii, LAC_DU_BONNET, loading)
    bz = brazilian(disc.positions, disc.radii, LAC_DU_BONNET,
                   Loading(platen_speed=PLATEN_SPEED[tier], precision=precision, post_peak=0.5))
    ours = {"E": uc.youngs_modulus, "nu": uc.poisson_ratio, "UCS": uc.ucs,
            "brazilian": bz.tensile_strength}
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
