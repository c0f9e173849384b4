"""Smooth (differentiable) bond breakage: the damage law, its hard limit, irreversibility,
that a hard-breakage scene traces no damage code, and the peak stress of a virtual test
(``lab.strength``) against the hard model and against finite differences (float64)."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.strength import (
    KINDS,
    STRENGTH_LEAVES,
    differentiable_peak_stress,
    small_strength_test,
    stress_history,
    with_strengths,
)
from quanta_jax.physics.bpm import breakage as brk
from quanta_jax.validation.cantilever import cantilever_scene
from quanta_jax.validation.lac_du_bonnet import GRADIENT_CHECK_FLAT_JOINT_STEPS as FLAT_JOINT_STEPS
from quanta_jax.validation.lac_du_bonnet import GRADIENT_CHECK_FLAT_JOINTS as FLAT_JOINTS
from quanta_jax.validation.lac_du_bonnet import GRADIENT_CHECK_PARALLEL_BONDS as SOLID
from tests.test_effect_pruning import traced_scopes

SIGMA_C, TAU_C = 100e6, 80e6
smooth_damage = jax.jit(brk.smooth_damage, static_argnums=(5, 6))  # one compile, not op by op


def test_smooth_damage_tends_to_the_hard_criterion():
    """w -> 0: the damage is 1 exactly where the hard criterion breaks the bond, and the
    mode is the same."""
    rng = np.random.default_rng(0)
    sigma = rng.uniform(-1.5, 1.5, 200) * SIGMA_C
    tau = rng.uniform(0.0, 1.5, 200) * TAU_C
    intact, mode = jax.jit(brk.breakage)(sigma, tau, SIGMA_C, TAU_C, jnp.ones(200, bool))
    d, smooth_mode = smooth_damage(sigma, tau, SIGMA_C, TAU_C, jnp.zeros(200), 1e-9)
    assert np.array_equal(np.asarray(d >= 1), ~np.asarray(intact))
    assert np.array_equal(np.asarray(smooth_mode), np.asarray(mode))


def test_bond_force_peaks_within_the_window():
    """(1 - h(x)) sigma over x in [0, 1]: the bond's largest stress is sigma_c (1 + w^2/12)
    to first order (h'(0) = 0), and it carries nothing past the window."""
    w = 0.05
    sigma = SIGMA_C * (1 + w * jnp.linspace(0.0, 1.2, 2001))
    d, _ = smooth_damage(sigma, 0.0 * sigma, SIGMA_C, TAU_C, jnp.zeros_like(sigma), w)
    carried = (1 - d) * sigma
    assert float(carried.max()) / SIGMA_C - 1 == pytest.approx(w**2 / 12, rel=0.05)
    assert float(carried[-1]) == 0.0


def test_damage_is_irreversible_and_unloading_keeps_the_softened_stiffness():
    """Load to the middle of the window, unload, reload to below it: the damage stays at
    its largest value, so the bond's secant stiffness stays (1 - D) of the intact one."""
    w = 0.25
    path = SIGMA_C * jnp.array([0.5, 1.0 + 0.5 * w, 0.6, 0.0, -0.8, 1.0 + 0.25 * w])
    d, ds = jnp.zeros(1), []
    for s in path:
        d, _ = smooth_damage(s[None], jnp.zeros(1), SIGMA_C, TAU_C, d, w)
        ds.append(float(d[0]))
    assert ds[0] == 0.0 and ds[1] == 0.5
    assert ds[2:] == [0.5] * 4  # unloading, compression, reloading inside the old damage
    # the rate-limited form: at most dt / t_D per step, and never back
    d = jnp.zeros(1)
    for _ in range(3):
        d, _ = smooth_damage(jnp.array([2 * SIGMA_C]), jnp.zeros(1), SIGMA_C, TAU_C, d, w,
                             0.3)
    assert float(d[0]) == pytest.approx(0.9)


def test_hard_breakage_traces_no_damage_code():
    sc = cantilever_scene(2, "float64")
    smooth = sc.replace(bonding=dataclasses.replace(sc.bonding, breakage="smooth"))
    with jax.enable_x64(True):
        hard_sim, smooth_sim = prepare(sc), prepare(smooth)
        assert "smooth_breakage" not in traced_scopes(hard_sim)
        assert "smooth_breakage" in traced_scopes(smooth_sim)
        assert hard_sim.state.bonds.damage is None
        assert smooth_sim.state.bonds.damage.shape == (smooth_sim.state.bonds.count,)


# SOLID, FLAT_JOINTS: both failure modes occur before the peak, so the peak depends on
# both strengths; SOLID with a lower tensile strength, so that the Brazilian disc fails in tension
TENSILE_BRAZILIAN = dataclasses.replace(SOLID, tensile_strength=60e6)
# relative central-difference steps: converged (the two agree within 2e-3), and the
# meso-scale one of a calibration step
FD_STEPS = (1e-6, 2e-6)
MESO_STEP = 3e-3




def _small_test(kind, solid, breakage="smooth"):
    if solid is FLAT_JOINTS:
        return small_strength_test(kind, solid, breakage, FLAT_JOINT_STEPS[kind],
                                   bond_model="flat_joints")
    return small_strength_test(kind, solid, breakage)


def _derivatives(kind, solid, strength, temperature, steps):
    test = _small_test(kind, solid)
    p0 = test.sim.params
    peak = differentiable_peak_stress(test, temperature=temperature)
    model = "flat_joints" if solid is FLAT_JOINTS else "parallel_bonds"
    x0 = getattr(p0, STRENGTH_LEAVES[model][0 if strength == "tensile" else 1])[0]

    def f(x):
        return peak(with_strengths(p0, **{strength: x}, bond_model=model))

    g = float(jax.jit(jax.grad(f))(x0))
    fj = jax.jit(f)
    return g, [float((fj(x0 * (1 + r)) - fj(x0 * (1 - r))) / (2 * r * x0)) for r in steps]


@pytest.mark.slow
@pytest.mark.parametrize("kind, solid, strength, temperature", [
    ("uniaxial", SOLID, "tensile", 0.0), ("uniaxial", SOLID, "shear", 0.0),
    ("brazilian", TENSILE_BRAZILIAN, "tensile", 2e6),
    ("uniaxial", FLAT_JOINTS, "tensile", 2e6), ("uniaxial", FLAT_JOINTS, "shear", 0.0),
    ("brazilian", FLAT_JOINTS, "tensile", 0.0)],
    ids=["parallel_bonds-uniaxial-tensile", "parallel_bonds-uniaxial-shear",
         "parallel_bonds-brazilian-tensile", "flat_joints-uniaxial-tensile",
         "flat_joints-uniaxial-cohesion", "flat_joints-brazilian-tensile"])
def test_peak_stress_gradient_matches_finite_difference(kind, solid, strength, temperature):
    """d(UCS)/d(sigma_c), d(UCS)/d(tau_c), d(BTS)/d(sigma_c) by reverse mode through the
    whole test (nested checkpointing) within 5 % of central differences of the same model
    at converged steps (measured: within 1e-4; the Brazilian with the softmax peak at
    T = 2 MPa, whose hard maximum sits on a platen-seating peak that no bond controls);
    the same for flat joints' sigma_c and c (measured: within 1e-4)."""
    with jax.enable_x64(True):
        g, (fd, fd2) = _derivatives(kind, solid, strength, temperature, FD_STEPS)
        assert abs(fd2 / fd - 1) < 2e-3, (fd, fd2)  # the differences have converged
        assert abs(fd) > 0.04 and abs(g / fd - 1) < 0.05, (g, fd)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured: the peak is rough in sigma_c on the 1e-4 to "
                   "1e-3 scale (the argmax step and the damage snaps move; local slope "
                   "1.066, central differences 0.852 / 0.833 / 0.787 at 5e-4 / 1e-3 / 3e-3)")
def test_peak_stress_gradient_predicts_a_calibration_step():
    """The derivative predicts the change of the UCS over a 0.3 % change of sigma_c within
    5 % (what a Gauss-Newton step relies on)."""
    with jax.enable_x64(True):
        g, (fd,) = _derivatives("uniaxial", SOLID, "tensile", 0.0, (MESO_STEP,))
        assert abs(g / fd - 1) < 0.05, (g, fd)


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("solid", [SOLID, FLAT_JOINTS], ids=["parallel_bonds", "flat_joints"])
def test_smooth_peak_within_3_percent_of_hard(kind, solid):
    """UCS / BTS with smooth breakage at the shipped window within 3 % of the hard model's
    (same specimen, loading and damping), both peaks before the end of the run."""
    with jax.enable_x64(True):
        peaks = {}
        for breakage in ("hard", "smooth"):
            test = _small_test(kind, solid, breakage)
            stress = stress_history(test)["stress"]
            assert int(np.argmax(stress)) < test.n_steps - 30  # a peak, not the last step
            peaks[breakage] = stress.max()
        assert abs(peaks["smooth"] / peaks["hard"] - 1) < 0.03, peaks
