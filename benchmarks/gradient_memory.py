"""Peak memory of a reverse-mode gradient through N disc steps, by checkpointing mode.

    python benchmarks/gradient_memory.py [--steps 1000 8000]

The measurement is d(tip deflection)/d(E_bar) of the coarse cantilever (136 discs, float64,
viscous damping).  Memory is XLA's own account of the compiled gradient program
(``compiled.memory_analysis()``: temporaries + outputs), so it is exact and independent of
what else runs; wall time is one evaluation after compilation.  Also prints the finite-
difference check of each gradient and, for contrast, of local (Cundall) damping.
"""
from __future__ import annotations

import argparse
import time

import jax

jax.config.update("jax_enable_x64", True)

from quanta_jax.lab.rollout import CHECKPOINTING  # noqa: E402
from tests.test_gradients import central_difference, tip_after  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, nargs="+", default=[1000, 8000])
    a = ap.parse_args()
    print(f"{'steps':>6} {'checkpoint':>10} {'peak MiB':>9} {'grad s':>7} {'|g/fd - 1|':>11}")
    for n in a.steps:
        for mode in CHECKPOINTING:
            grad = jax.jit(jax.grad(tip_after(n, mode)))
            compiled = grad.lower(210e9).compile()
            mem = compiled.memory_analysis()
            peak = (mem.temp_size_in_bytes + mem.output_size_in_bytes
                    + mem.argument_size_in_bytes) / 2**20
            g = compiled(210e9)
            t0 = time.perf_counter()
            g = float(jax.block_until_ready(compiled(210e9)))
            wall = time.perf_counter() - t0
            fd = float(central_difference(jax.jit(tip_after(n, mode)), 210e9))
            print(f"{n:6d} {mode:>10} {peak:9.1f} {wall:7.2f} {abs(g / fd - 1):11.2e}")
    for n in a.steps:
        g = float(jax.jit(jax.grad(tip_after(n, "step", "local_damping")))(210e9))
        fd = float(central_difference(jax.jit(tip_after(n, "step", "local_damping")), 210e9))
        print(f"local damping, {n} steps: grad {g:.4e}, finite difference {fd:.4e}, "
              f"|g/fd - 1| = {abs(g / fd - 1):.2e}")


if __name__ == "__main__":
    main()
