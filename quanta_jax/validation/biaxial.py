"""Confined (biaxial) compression of the Lac du Bonnet specimen with Potyondy & Cundall's
(2004, sec. 3.2) parallel-bond micro-parameters, and its Mohr-Coulomb strength envelope.

At each confinement sigma_3 of ``CONFINEMENTS`` (P&C's range, 0.1-30 MPa) the four walls
install sigma_3, then the platens close at ``PLATEN_SPEED[tier]`` each (flat joints: at the
quasi-static ``FLAT_JOINT_PLATEN_SPEED``) while the lateral walls hold sigma_3 by PFC's
stress servo (``lab.virtual_tests.servo_prestep``); the peak sigma_1 is the strength.
Least squares sigma_1 = UCS_fit + N_phi sigma_3 gives
phi = asin((N_phi - 1) / (N_phi + 1)) and c = UCS_fit (1 - sin phi) / (2 cos phi)
(``lab.virtual_tests.StrengthEnvelope``).

Goals, physics only:
- the servo holds sigma_3: mean |sigma_3 / target - 1| over the loading up to the peak
  <= ``SERVO_TOLERANCE`` at every confinement >= ``SERVO_MIN_CONFINEMENT``.  A proportional
  servo trails a moving wall by a stress error v_w / G, independent of the target, and a
  burst of cracks kicks the walls for a record or two; so at 0.1 MPa the relative error is
  large and the table gives it in MPa too (the fit uses the sigma_3 held, the mean measured
  value, so the error does not bias phi);
- the peak sigma_1 rises strictly with sigma_3 (a frictional material).
phi and c are reported, not asserted: P&C found the parallel-bond material's friction angle
too low against the granite's (the parallel-bond defect that flat joints address), and the
envelope depends on the packing (``lab.genesis``).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from quanta_jax.lab.virtual_tests import Loading, plot_envelope, strength_envelope
from quanta_jax.validation.lac_du_bonnet import (
    FLAT_JOINT_PLATEN_SPEED,
    LAC_DU_BONNET,
    LAC_DU_BONNET_FLAT_JOINTS,
    PLATEN_SPEED,
    genesis_line,
    ldb_specimen,
)

CONFINEMENTS = (0.1e6, 10e6, 20e6, 30e6)  # sigma_3 [Pa], P&C's biaxial range
SERVO_TOLERANCE = 0.05  # mean relative confinement error over the loading to the peak
SERVO_MIN_CONFINEMENT = 10e6  # [Pa] the servo goal applies from here up


MATERIALS = {"parallel_bonds": (LAC_DU_BONNET, "P&C 2004 2D parallel-bond micro-parameters"),
             "flat_joints": (LAC_DU_BONNET_FLAT_JOINTS, "calibrated flat joints")}


def validate_biaxial(tier: str = "coarse", precision: str = "float64",
                     bond_model: str = "parallel_bonds") -> bool:
    """Goal: the servo holds sigma_3 within 5 % (mean, to the peak) at sigma_3 >= 10 MPa,
    and the peak sigma_1 rises strictly with sigma_3; reports phi, c, R^2 and a figure.
    ``bond_model``: the Lac du Bonnet material of ``MATERIALS``."""
    t0 = time.perf_counter()
    solid, label = MATERIALS[bond_model]
    sp = ldb_specimen("rectangle", tier)
    # flat-jointed strengths are quasi-static only at FLAT_JOINT_PLATEN_SPEED
    speed = FLAT_JOINT_PLATEN_SPEED if bond_model == "flat_joints" else PLATEN_SPEED[tier]
    loading = Loading(platen_speed=speed, precision=precision, bond_model=bond_model)
    env = strength_envelope(sp.positions, sp.radii, solid, CONFINEMENTS, loading)
    r0 = env.results[0]
    print(f"biaxial compression, Lac du Bonnet ({label}), tier {tier}, "
          f"{precision}, platens {loading.platen_speed} m/s, servo alpha 0.5")
    print(genesis_line(sp))
    print(f"  {r0.info['n_discs']} discs, {r0.info['n_bonds']} bonds, W x H = "
          f"{1e3 * r0.info['width']:.2f} x {1e3 * r0.info['height']:.2f} mm, dt = "
          f"{r0.info['dt']:.3g} s")
    print(f"{'s3 [MPa]':>8} {'s3 held':>8} {'err mean':>9} {'err max':>8} {'abs max':>8} "
          f"{'s1 peak':>8} {'eps_a pk':>9} {'E [GPa]':>8} {'nu':>6} {'cracks t/s':>11} "
          f"{'steps':>7} {'wall [s]':>9}")
    for r in env.results:
        print(f"{r.confinement / 1e6:8.1f} {r.confinement_held / 1e6:8.3f} "
              f"{100 * r.confinement_error_mean:8.2f}% {100 * r.confinement_error_max:7.2f}% "
              f"{r.confinement_error_max * r.confinement / 1e6:8.3f} "
              f"{r.peak_axial_stress / 1e6:8.1f} {1e3 * r.peak_strain:9.3f} "
              f"{r.youngs_modulus / 1e9:8.2f} {r.poisson_ratio:6.3f} "
              f"{'%d/%d' % r.cracks_at_peak:>11} {r.info['steps']:7d} "
              f"{r.info['wall_time_s']:9.1f}")
    print(f"  Mohr-Coulomb: sigma_1 = {env.ucs_fit / 1e6:.1f} MPa + {env.n_phi:.3f} sigma_3 "
          f"(R^2 = {env.r_squared:.4f}): phi = {env.friction_angle:.1f} deg, c = "
          f"{env.cohesion / 1e6:.1f} MPa")
    path = Path("out") / f"biaxial_{bond_model}_{tier}_{precision}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    plot_envelope(env, path, f"biaxial tests, Lac du Bonnet {bond_model}, {tier}, "
                             f"{r0.info['n_discs']} discs, {precision}")
    print("figure:", path)
    servo_ok = all(r.confinement_error_mean <= SERVO_TOLERANCE for r in env.results
                   if r.confinement >= SERVO_MIN_CONFINEMENT)
    rising = bool(np.all(np.diff(env.sigma_1) > 0))
    ok = servo_ok and rising
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    print(f"goal: servo within {100 * SERVO_TOLERANCE:g} % (mean to the peak) at sigma_3 >= "
          f"{SERVO_MIN_CONFINEMENT / 1e6:g} MPa, sigma_1 rising with sigma_3:",
          "met" if ok else "MISSED")
    return ok


def validate_biaxial_flat_joints(tier: str = "coarse", precision: str = "float64") -> bool:
    """:func:`validate_biaxial` of the calibrated flat-jointed Lac du Bonnet."""
    return validate_biaxial(tier, precision, "flat_joints")
