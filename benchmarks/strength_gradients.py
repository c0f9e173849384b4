"""Differentiable strength (``lab.strength``, smooth breakage): smooth vs hard peak stress,
reverse-mode gradients of UCS and BTS in the mean bond strengths against central finite
differences of the same smoothed model, and the peak memory of the gradient at two step
counts (nested checkpointing).  float64.

    python benchmarks/strength_gradients.py [--rel 1e-6 2e-6 5e-4 1e-3 3e-3]
        [--memory-steps 750 3000] [--only compare|gradients|memory]
    python benchmarks/strength_gradients.py --scan uniaxial tensile 2e-5 [--temperature T]

Specimens: ``lab.strength.SMALL_SPECIMENS`` (genesis, ~50 discs); materials
``validation.lac_du_bonnet.GRADIENT_CHECK_*`` (Lac du Bonnet's parallel bonds with
tau_c = 100 MPa, its flat joints with c = 150 +- 30 MPa and element friction 0.4: both
failure modes before the peak).
Memory is XLA's account of the compiled gradient program
(temporaries + outputs + arguments), as ``benchmarks/gradient_memory.py``.
"""
from __future__ import annotations

import argparse
import dataclasses

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

from quanta_jax.lab import strength as S  # noqa: E402
from quanta_jax.validation.lac_du_bonnet import (  # noqa: E402
    GRADIENT_CHECK_FLAT_JOINT_STEPS as FLAT_JOINT_STEPS,
)
from quanta_jax.validation.lac_du_bonnet import (  # noqa: E402
    GRADIENT_CHECK_FLAT_JOINTS as FLAT_JOINTS,
)
from quanta_jax.validation.lac_du_bonnet import (  # noqa: E402
    GRADIENT_CHECK_PARALLEL_BONDS as SOLID,
)


def specimen_test(kind, breakage="smooth", n_steps=3000, solid=SOLID):
    if solid is FLAT_JOINTS:
        return S.small_strength_test(kind, solid, breakage, FLAT_JOINT_STEPS[kind],
                                     bond_model="flat_joints")
    return S.small_strength_test(kind, solid, breakage, n_steps)


def compare(kind, solid=SOLID):
    out = {}
    for brk in ("hard", "smooth"):
        t = specimen_test(kind, brk, solid=solid)
        s = S.stress_history(t)["stress"]
        k = int(np.argmax(s))
        out[brk] = float(s[k])
        print(f"{t.sim.model.bond_effect:14s} {kind:9s} {brk:6s}: {t.sim.state.n} discs, "
              f"{t.sim.state.bonds.count} bonds, "
              f"peak {s[k] / 1e6:.3f} MPa at step {k} of {t.n_steps} (dt {t.dt:.3g} s)")
    print(f"{kind:9s} smooth / hard - 1 = {out['smooth'] / out['hard'] - 1:+.4f}")


# the derivatives of the docs table: (kind, solid, strength, softmax temperature)
CASES = (("uniaxial", SOLID, "tensile", 0.0), ("uniaxial", SOLID, "tensile", 2e6),
         ("uniaxial", SOLID, "shear", 0.0),
         ("brazilian", dataclasses.replace(SOLID, tensile_strength=60e6), "tensile", 2e6),
         ("uniaxial", FLAT_JOINTS, "tensile", 2e6), ("uniaxial", FLAT_JOINTS, "shear", 0.0),
         ("brazilian", FLAT_JOINTS, "tensile", 0.0))


def peak_scan(kind, solid, strength, temperature, rels):
    """AD d(peak)/d(strength) at the specimen's value x0 and the peak at x0 (1 + rels), one
    vmapped call (the peak recomputed from each member's stress history)."""
    from quanta_jax.lab.virtual_tests import platen_load

    t = specimen_test(kind, solid=solid)
    sim, p0 = t.sim, t.sim.params
    model = sim.model.bond_effect
    x0 = float(getattr(p0, S.STRENGTH_LEAVES[model][0 if strength == "tensile" else 1])[0])
    peak = S.differentiable_peak_stress(t, temperature=temperature)
    ad = float(jax.jit(jax.grad(lambda x: peak(S.with_strengths(p0, **{strength: x},
                                                                bond_model=model))))(x0))

    def history(x):
        p = S.with_strengths(p0, **{strength: x}, bond_model=model)
        state = sim.init(sim.state, sim.nbrs, p)

        def body(c, _):
            st, nb = sim.step(*c, p)
            return (st, nb), t.scale * platen_load(st.walls)

        return jax.lax.scan(body, (state, sim.nbrs), None, length=t.n_steps)[1]

    h = np.asarray(jax.jit(jax.vmap(history))(x0 * (1 + np.asarray(rels))))
    if temperature > 0:
        w = np.exp((h - h.max(1, keepdims=True)) / temperature)
        peaks = (w * h).sum(1) / w.sum(1)
    else:
        peaks = h.max(1)
    return x0, ad, peaks, h.argmax(1)


def gradients(rels):
    """AD against central differences at each relative step of ``rels``."""
    for kind, solid, strength, temperature in CASES:
        steps = np.concatenate([-np.asarray(rels)[::-1], np.asarray(rels)])
        x0, ad, peaks, _ = peak_scan(kind, solid, strength, temperature, steps)
        m = len(rels)
        fd = [(peaks[m + k] - peaks[m - 1 - k]) / (2 * rels[k] * x0) for k in range(m)]
        how = "max" if temperature <= 0 else f"softmax {temperature:g} Pa"
        print(f"{solid.name}: d{kind}/d({strength}) [{how}]: AD {ad:.5g}; FD "
              + ", ".join(f"{r:g}: {v:.4g}" for r, v in zip(rels, fd)))


def scan(kind, strength, span, temperature):
    """The peak over x0 (1 + [-span, span]) at 41 points: values, arg-max step, slopes."""
    solid = SOLID if kind == "uniaxial" else dataclasses.replace(SOLID, tensile_strength=60e6)
    rels = np.linspace(-span, span, 41)
    x0, ad, peaks, arg = peak_scan(kind, solid, strength, temperature, rels)
    print(f"{kind}, d/d({strength}), x0 = {x0:.4g} Pa, AD {ad:.5g}")
    slopes = np.diff(peaks) / np.diff(x0 * rels)
    for k in range(41):
        print(f"  rel {rels[k]:+.2e}: peak {peaks[k] / 1e6:.6f} MPa, arg-max step {arg[k]}"
              + (f", slope to next {slopes[k]:.4f}" if k < 40 else ""))


def memory(steps):
    for n in steps:
        t = specimen_test("uniaxial", n_steps=n)
        p0 = t.sim.params
        peak = S.differentiable_peak_stress(t, "nested")
        grad = jax.jit(jax.grad(lambda x, peak=peak, p0=p0: peak(S.with_strengths(p0, x))))
        mem = grad.lower(p0.tensile_strength[0]).compile().memory_analysis()
        total = (mem.temp_size_in_bytes + mem.output_size_in_bytes
                 + mem.argument_size_in_bytes) / 2**20
        print(f"gradient memory, nested checkpointing, {n} steps: {total:.2f} MiB")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rel", type=float, nargs="+", default=[1e-6, 2e-6, 5e-4, 1e-3, 3e-3])
    ap.add_argument("--memory-steps", type=int, nargs="+", default=[750, 3000])
    ap.add_argument("--only", choices=("compare", "gradients", "memory"), default=None)
    ap.add_argument("--scan", nargs=3, metavar=("KIND", "STRENGTH", "SPAN"), default=None,
                    help="only scan the peak of KIND (uniaxial|brazilian) over STRENGTH "
                    "(tensile|shear) within +-SPAN (relative), 41 points")
    ap.add_argument("--temperature", type=float, default=0.0,
                    help="softmax temperature of --scan's peak [Pa]")
    a = ap.parse_args()
    if a.scan:
        scan(a.scan[0], a.scan[1], float(a.scan[2]), a.temperature)
        return
    if a.only in (None, "memory"):
        memory(a.memory_steps)
    if a.only in (None, "compare"):
        for solid in (SOLID, FLAT_JOINTS):
            for kind in S.KINDS:
                compare(kind, solid)
    if a.only in (None, "gradients"):
        gradients(a.rel)


if __name__ == "__main__":
    main()
