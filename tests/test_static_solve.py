"""The static linear solve of a bonded assembly: the cantilever's discrete deflection, and
exact implicit gradients (deflection scales as 1 / E_bar, so d delta / d E_bar = -delta / E)."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.simulation import prepare
from quanta_jax.lab.static import static_equilibrium
from quanta_jax.validation.cantilever import cantilever_scene, euler_bernoulli_tip


def test_static_cantilever_and_its_gradient():
    with jax.enable_x64(True):
        sim = prepare(cantilever_scene(2, "float64"))
        tip = jnp.asarray(np.asarray(sim.state.r0[:, 0]) > 0.201 - 0.003)

        def deflection(e_bar):
            p = sim.params.replace(bond_modulus=jnp.full_like(sim.params.bond_modulus, e_bar))
            u, _, _ = static_equilibrium(sim, p, tol=1e-12)
            return -jnp.sum(jnp.where(tip, u[:, 1], 0.0)) / jnp.sum(tip)

        d, g = jax.jit(jax.value_and_grad(deflection))(210e9)
        assert float(d) == pytest.approx(euler_bernoulli_tip(), rel=0.01)
        np.testing.assert_allclose(float(g), -float(d) / 210e9, rtol=1e-6)
