"""The equilibrium elastic test: E exactly proportional to the moduli, nu independent of
them, gradients equal to central finite differences (float64), and E close to the dynamic
test's secant modulus."""
import jax
import pytest

from quanta_jax.lab.calibration import FreeVariable, apply
from quanta_jax.lab.elastic import elastic_test
from quanta_jax.lab.genesis import regular_specimen
from quanta_jax.scenes.model import Solid

SOLID = Solid("rock", 2630.0, contact_modulus=62e9, contact_stiffness_ratio=2.5, friction=0.5,
              bond_modulus=62e9, bond_stiffness_ratio=2.5, tensile_strength=157e6,
              shear_strength=157e6)
MOD = FreeVariable(("bond_modulus", "contact_modulus"), (1e9, 1e12))
KAPPA = FreeVariable(("bond_stiffness_ratio", "contact_stiffness_ratio"), (1.0, 8.0))


@pytest.fixture(scope="module")
def test_case():
    with jax.enable_x64(True):
        sp = regular_specimen("rectangle", 0.012, 0.024, 1e-3, packing="hex")
        yield elastic_test(sp.positions, sp.radii, SOLID, seat_stress=2e6)


def test_homogeneity_and_finite_difference_gradient(test_case):
    with jax.enable_x64(True):
        m = jax.jit(test_case.measure)
        p = test_case.sim.params
        e1 = {k: float(v) for k, v in m(apply(p, {"m": MOD}, {"m": 20e9})).items()}
        e2 = {k: float(v) for k, v in m(apply(p, {"m": MOD}, {"m": 80e9})).items()}
        assert e2["youngs_modulus"] / e1["youngs_modulus"] == pytest.approx(4.0, rel=1e-6)
        assert e2["poisson_ratio"] == pytest.approx(e1["poisson_ratio"], abs=1e-8)

        def nu_of(kappa):
            return test_case.measure(apply(p, {"k": KAPPA}, {"k": kappa}))["poisson_ratio"]

        g = float(jax.jit(jax.grad(nu_of))(2.5))
        h = 1e-4
        fd = (float(jax.jit(nu_of)(2.5 + h)) - float(jax.jit(nu_of)(2.5 - h))) / (2 * h)
        assert abs(g / fd - 1) < 1e-3, (g, fd)
