"""Ensembles under vmap against sequential runs, side by side in one process (float64):

A. one joint evaluation (E and nu from the equilibrium test, the UCS from the smooth
   uniaxial test, and the Jacobian in the free variables by forward mode) of K specimens:
   one vmapped program against K programs one after another, after compile;
B. K-specimen calibration of E, nu and UCS by Levenberg-Marquardt for a fixed number of
   solver steps: one ensemble calibration (the ensemble means) against K calibrations of
   one specimen each, wall time with set-up and compile.

    python benchmarks/ensemble_calibration.py [--seeds 1 2 3 4 5 6 7 8] [--r-min 2e-3]
        [--lm-steps 3] [--skip-calibration]

Disc-updates/s counts the strength test's steps times the real discs times the forward-mode
passes (1 + V tangents); the equilibrium solve is in the time but not in the count.
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from quanta_jax.lab.calibration import (  # noqa: E402
    FreeVariable,
    calibrate_least_squares,
    joint_measure,
)
from quanta_jax.lab.elastic import elastic_test, ensemble_elastic_test  # noqa: E402
from quanta_jax.lab.genesis import GenesisSpec, cached_genesis  # noqa: E402
from quanta_jax.scenes.model import Solid  # noqa: E402

START = Solid("granite", 2630.0, contact_modulus=30e9, contact_stiffness_ratio=1.5,
              friction=0.5, bond_modulus=30e9, bond_stiffness_ratio=1.5,
              tensile_strength=120e6, tensile_strength_std=27.5e6, shear_strength=120e6,
              shear_strength_std=27.5e6)
FREE = {"modulus": FreeVariable(("bond_modulus", "contact_modulus"), (1e9, 1e12)),
        "stiffness_ratio": FreeVariable(("bond_stiffness_ratio", "contact_stiffness_ratio"),
                                        (1.0, 8.0)),
        "strength": FreeVariable(("tensile_strength", "tensile_strength_std",
                                  "shear_strength", "shear_strength_std"), (1e6, 1e10),
                                 ratios=(1.0, 0.2293, 1.0, 0.2293))}
TARGETS = {"youngs_modulus": 69e9, "poisson_ratio": 0.26, "ucs": 200e6}
TOLERANCES = {"youngs_modulus": 0.005, "poisson_ratio": 0.005, "ucs": 0.02}
STRENGTH = dict(n_steps=2000, strain_per_step=3e-6, viscous_damping=2e5, temperature=2e6)


def jacobian_of(measure, params):
    """Jitted (properties, d properties / d log free variables) at ``params``."""
    from quanta_jax.lab.calibration import apply, variable_value

    names = list(FREE)
    z0 = jnp.log(jnp.stack([variable_value(params, FREE[k]) for k in names]))

    def props(z):
        return measure(apply(params, FREE, {k: jnp.exp(z[i]) for i, k in enumerate(names)}))

    return jax.jit(lambda z: (props(z), jax.jacfwd(props)(z))), z0


def timed(fn, *args, repeats=2):
    jax.block_until_ready(fn(*args))  # compile
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6, 7, 8])
    ap.add_argument("--r-min", type=float, default=2.0e-3)
    ap.add_argument("--lm-steps", type=int, default=3)
    ap.add_argument("--skip-calibration", action="store_true")
    a = ap.parse_args()
    base = GenesisSpec("rectangle", 0.0317, 0.0634, r_min=a.r_min, r_max=1.66 * a.r_min)
    specimens = [cached_genesis(dataclasses.replace(base, seed=k)) for k in a.seeds]
    discs = [sp.n for sp in specimens]
    k = len(specimens)
    passes = 1 + len(FREE)
    print(f"{k} specimens, {discs} discs; strength test {STRENGTH['n_steps']} steps; "
          f"{jax.device_count()} device(s), {jax.devices()[0].platform}")

    t0 = time.perf_counter()
    ens_test = ensemble_elastic_test(specimens, START)
    ens_measure = joint_measure(ens_test, specimens, START, FREE, STRENGTH)
    ens_setup = time.perf_counter() - t0
    ens_eval, z0 = jacobian_of(ens_measure, ens_test.ensemble.params)
    t0 = time.perf_counter()
    jax.block_until_ready(ens_eval(z0))
    ens_compile = time.perf_counter() - t0
    ens_time = timed(ens_eval, z0)

    seq_setup = seq_compile = seq_time = 0.0
    for sp in specimens:
        t0 = time.perf_counter()
        test = elastic_test(sp.positions, sp.radii, START)
        measure = joint_measure(test, sp, START, FREE, STRENGTH)
        seq_setup += time.perf_counter() - t0
        fn, z = jacobian_of(measure, test.sim.params)
        t0 = time.perf_counter()
        jax.block_until_ready(fn(z))
        seq_compile += time.perf_counter() - t0
        seq_time += timed(fn, z)
    updates = sum(discs) * STRENGTH["n_steps"] * passes
    print("\nA. one joint evaluation (E, nu, UCS and the Jacobian in 3 variables)")
    print("| run | set-up [s] | first call (compile) [s] | evaluation [s] | "
          "disc-updates/s |")
    print("|---|---|---|---|---|")
    print(f"| ensemble of {k}, one vmapped program | {ens_setup:.1f} | {ens_compile:.1f} | "
          f"{ens_time:.2f} | {updates / ens_time:.3g} |")
    print(f"| {k} sequential programs | {seq_setup:.1f} | {seq_compile:.1f} | "
          f"{seq_time:.2f} | {updates / seq_time:.3g} |")
    total_seq = seq_setup + seq_compile + seq_time
    total_ens = ens_setup + ens_compile + ens_time
    print(f"evaluation: sequential / vmapped = {seq_time / ens_time:.2f}; with set-up and "
          f"compile: {total_seq / total_ens:.2f}")

    if a.skip_calibration:
        return
    print(f"\nB. calibration of E, nu, UCS, {a.lm_steps} Levenberg-Marquardt steps")
    t0 = time.perf_counter()
    ens_test = ensemble_elastic_test(specimens, START)
    res = calibrate_least_squares(joint_measure(ens_test, specimens, START, FREE, STRENGTH),
                                  ens_test.ensemble.params, TARGETS, FREE, TOLERANCES,
                                  steps=a.lm_steps, log=None)
    ens_wall = time.perf_counter() - t0
    print(f"ensemble: {ens_wall:.1f} s, {res.evaluations} evaluations, final means " +
          ", ".join(f"{key} {res.measured[key]:.4g}" for key in TARGETS))
    t0 = time.perf_counter()
    evaluations = 0
    for sp in specimens:
        test = elastic_test(sp.positions, sp.radii, START)
        r = calibrate_least_squares(joint_measure(test, sp, START, FREE, STRENGTH),
                                    test.sim.params, TARGETS, FREE, TOLERANCES,
                                    steps=a.lm_steps, log=None)
        evaluations += r.evaluations
    seq_wall = time.perf_counter() - t0
    print("| run | wall time [s] | evaluations | disc-updates/s |")
    print("|---|---|---|---|")
    print(f"| ensemble of {k} (one vmapped program) | {ens_wall:.1f} | {res.evaluations} x {k} | "
          f"{res.evaluations * updates / ens_wall:.3g} |")
    print(f"| {k} sequential calibrations | {seq_wall:.1f} | {evaluations} | "
          f"{evaluations * updates / k / seq_wall:.3g} |")
    print(f"sequential / ensemble wall time = {seq_wall / ens_wall:.2f}")


if __name__ == "__main__":
    main()
