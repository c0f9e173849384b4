"""Ensembles of specimens under vmap (``lab.ensemble``): one vmapped program gives every
member exactly what its own sequential test gives (padding discs and bonds change
nothing), and an ensemble calibration study fits the ensemble means (float64)."""
import dataclasses

import jax
import numpy as np
import pytest

from quanta_jax.lab import strength as S
from quanta_jax.lab.calibration import load_study, residuals
from quanta_jax.lab.elastic import ensemble_elastic_test
from quanta_jax.lab.genesis import cached_genesis
from quanta_jax.validation.lac_du_bonnet import LAC_DU_BONNET

SOLID = dataclasses.replace(LAC_DU_BONNET, shear_strength=100e6)
# seeds 1 and 5 of the small uniaxial specimen: 52 and 51 discs
SPECIMENS = [dataclasses.replace(S.SMALL_SPECIMENS["uniaxial"], seed=k) for k in (1, 5)]


def test_vmapped_strength_test_equals_sequential_tests():
    """The peak stress of a platen test (600 steps, past the first bond damage): each
    member of the batch within 1e-10 of its own test on the same specimen and time step;
    the padding discs never move."""
    with jax.enable_x64(True):
        specimens = [cached_genesis(s) for s in SPECIMENS]
        assert len({sp.n for sp in specimens}) == 2  # different disc counts: padding
        et = S.ensemble_strength_test(specimens, SOLID, "uniaxial", n_steps=600,
                                      strain_per_step=2e-5, viscous_damping=2e6)
        ens = et.ensemble
        peaks = np.asarray(jax.jit(S.ensemble_peak_stress(et))(ens.params))
        for k, t in enumerate(et.tests):
            assert t.dt == et.dt
            alone = float(jax.jit(S.differentiable_peak_stress(t))(t.sim.params))
            assert peaks[k] == pytest.approx(alone, rel=1e-10)
            assert alone > 50e6  # loaded well into the bonds' range, not a trivial peak

        def run(state, nbrs):  # the ghosts stay where they were put
            state = ens.sim.init(state, nbrs, ens.params)
            for _ in range(5):
                state, nbrs = ens.sim.step(state, nbrs, ens.params)
            return state

        end = jax.jit(jax.vmap(run))(ens.state, ens.nbrs)
        for k, n in enumerate(ens.discs):
            assert np.all(np.asarray(end.u[k, n:]) == 0.0)


@pytest.mark.slow
def test_vmapped_elastic_test_equals_sequential_tests():
    """E and nu of the equilibrium test: each member of the batch within 1e-8 of its own
    test (seated state, gauge and time step its own)."""
    with jax.enable_x64(True):
        specimens = [cached_genesis(s) for s in SPECIMENS]
        el = ensemble_elastic_test(specimens, SOLID)
        moduli = jax.jit(el.measure)(el.ensemble.params)
        for k, t in enumerate(el.tests):
            alone = jax.jit(t.measure)(t.sim.params)
            for key in ("youngs_modulus", "poisson_ratio"):
                assert float(moduli[key][k]) == pytest.approx(float(alone[key]), rel=1e-8)


def test_ensemble_residuals_are_those_of_the_means():
    m = {"youngs_modulus": np.array([60e9, 80e9]), "poisson_ratio": np.array([0.2, 0.3])}
    r = residuals(m, {"youngs_modulus": 70e9, "poisson_ratio": 0.25},
                  {"youngs_modulus": 0.01, "poisson_ratio": 0.01})
    assert np.allclose(r, [0.0, 0.0])


@pytest.mark.parametrize("ensemble, message", [
    ("seeds = [1]", "two or more different integer"),
    ("seeds = [1, 1]", "two or more different integer"),
    ("seed = [1, 2]", "takes one key"),
])
def test_ensemble_study_errors(tmp_path, ensemble, message):
    text = ('[specimen]\nshape = "rectangle"\nwidth = 0.01\nheight = 0.02\nr_min = 1e-3\n'
            'r_max = 1.6e-3\n[solid]\nname = "r"\ndensity = 2600.0\n[targets]\n'
            'youngs_modulus = 5e10\n[free.m]\nleaves = ["bond_modulus"]\nbounds = [1e9, 1e12]\n'
            f'[ensemble]\n{ensemble}\n')
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(ValueError, match=message):
        load_study(tmp_path / "s.toml")
    (tmp_path / "t.toml").write_text(text.replace(ensemble, "seeds = [1, 2]").replace(
        'r_max = 1.6e-3\n', 'r_max = 1.6e-3\nseed = 4\n'))
    with pytest.raises(ValueError, match="remove specimen.seed"):
        load_study(tmp_path / "t.toml")
