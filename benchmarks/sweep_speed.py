"""A sweep of 64 parameter values as one vmapped call vs 64 sequential calls of the same
compiled function, side by side in one process.

    python -m benchmarks.sweep_speed [--values 64] [--steps 300]

The measurement is the tip displacement of a clamped, end-loaded bonded bar (42 discs)
after ``steps`` velocity-Verlet steps, swept over E_bar (tests/test_sweep.tip_measure).
Both timings exclude compilation (each function is called once first).
"""
from __future__ import annotations

import argparse
import time

import jax
import numpy as np

from quanta_jax.lab.sweep import set_leaf, sweep
from tests.test_sweep import tip_measure


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--values", type=int, default=64)
    ap.add_argument("--steps", type=int, default=300)
    a = ap.parse_args()
    measure, params = tip_measure(a.steps)
    values = np.linspace(50e9, 90e9, a.values)
    jax.block_until_ready(sweep(measure, params, {"bond_modulus": values}))
    t0 = time.perf_counter()
    swept = jax.block_until_ready(sweep(measure, params, {"bond_modulus": values}))
    t_vmap = time.perf_counter() - t0
    one = jax.jit(measure)
    jax.block_until_ready(one(params))
    t0 = time.perf_counter()
    seq = [jax.block_until_ready(one(set_leaf(params, "bond_modulus", v))) for v in values]
    t_seq = time.perf_counter() - t0
    err = float(np.max(np.abs(np.asarray(swept) - np.asarray(seq)) / np.abs(np.asarray(seq))))
    print(f"{a.values} values x {a.steps} steps, {jax.device_count()} device(s), float32")
    print(f"vmapped sweep : {t_vmap:.3f} s")
    print(f"sequential    : {t_seq:.3f} s")
    print(f"ratio sequential / vmapped: {t_seq / t_vmap:.2f}x; max relative difference "
          f"{err:.1e}")


if __name__ == "__main__":
    main()
