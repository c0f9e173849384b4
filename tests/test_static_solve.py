"""The static linear solve of a bonded assembly: the cantilever's discrete deflection, and
exact implicit gradients (deflection scales as 1 / E_bar, so d delta / d E_bar = -delta / E)."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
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


def test_linear_response_of_a_stretched_bar_is_ea_over_l():
    from quanta_jax.lab.static import linear_response
    from quanta_jax.validation.energy import E_BAR, NX, NY, R, bar_scene

    with jax.enable_x64(True):
        sim = prepare(bar_scene(precision="float64"))
        x0 = np.asarray(sim.state.r0)[:, 0]
        left, right = x0 < 2 * R * 0.99, x0 > (NX - 1) * 2 * R
        constrained = np.zeros((sim.state.n, 3), bool)
        constrained[left | right] = True
        moved = np.zeros((sim.state.n, 3))
        moved[right, 0] = 1e-7
        _, df, _ = jax.jit(lambda p: linear_response(sim, sim.state, None, p, constrained,
                                                  moved))(sim.params)
        reaction = -float(np.sum(np.asarray(df)[right, 0]))
        length, area = (NX - 1) * 2 * R, NY * 2 * R
        assert reaction == pytest.approx(E_BAR * area * 1e-7 / length, rel=1e-8)
