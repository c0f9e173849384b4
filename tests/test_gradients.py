"""Gradients through disc rollouts against central finite differences (float64):
viscous damping, 2000 checkpointed scan steps, every checkpointing mode; and the reason
local damping is not offered for gradients."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import CHECKPOINTING, differentiable_rollout
from quanta_jax.validation.cantilever import cantilever_scene


def tip_after(steps, checkpoint, damping="viscous_damping"):
    sc = cantilever_scene(2, "float64")
    if damping == "local_damping":
        sc = sc.replace(effects=("parallel_bonds", "point_loads", "local_damping"),
                        viscous_damping=0.0, local_damping=0.7)
    sim = prepare(sc)
    tip = jnp.asarray(np.asarray(sim.state.r0[:, 0]) > 0.201 - 0.003)

    def f(e_bar):
        p = sim.params.replace(bond_modulus=jnp.full_like(sim.params.bond_modulus, e_bar))
        s, _ = differentiable_rollout(sim.step, sim.init(sim.state, None, p), p, steps,
                                      checkpoint)
        return jnp.sum(jnp.where(tip, s.u[:, 1], 0.0))

    return f


def central_difference(f, x, rel=1e-4):
    h = x * rel
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.parametrize("checkpoint", CHECKPOINTING)
def test_rollout_gradient_matches_finite_difference_through_2000_steps(checkpoint):
    with jax.enable_x64(True):
        f = jax.jit(tip_after(2000, checkpoint))
        g = float(jax.jit(jax.grad(tip_after(2000, checkpoint)))(210e9))
        fd = float(central_difference(f, 210e9))
        assert abs(g / fd - 1) < 1e-6, (g, fd)  # measured 4e-9


def test_local_damping_gradient_is_wrong():
    """sign(v) in Cundall damping is piecewise constant: reverse mode misses how the
    damping force switches, so the gradient disagrees with the finite difference."""
    with jax.enable_x64(True):
        f = jax.jit(tip_after(2000, "step", "local_damping"))
        g = float(jax.jit(jax.grad(tip_after(2000, "step", "local_damping")))(210e9))
        fd = float(central_difference(f, 210e9))
        assert abs(g / fd - 1) > 1e-2, (g, fd)


def test_an_overflow_inside_a_gradient_rollout_raises():
    """A neighbour list too small for the motion: the gradient of the rollout raises, naming
    the overflow, instead of a truncated answer; a list large enough gives a finite one."""
    from tests.conftest import small_tank

    sim = prepare(small_tank())
    r = sim.state.r
    squeezed = sim.state.replace(r=r.mean(0) + 0.5 * (r - r.mean(0)))  # 4x the pairs

    def kinetic(nu, state, nbrs):
        p = sim.params.replace(kinematic_viscosity=jnp.full_like(sim.params.kinematic_viscosity,
                                                                 nu))
        s, _ = differentiable_rollout(sim.step, sim.init(state, nbrs, p), p, 2, "none",
                                      nbrs=nbrs)
        return jnp.sum(s.v**2)

    nu = sim.params.kinematic_viscosity[0]
    with pytest.raises(Exception, match="overflowed during a differentiable rollout"):
        jax.block_until_ready(jax.jit(jax.grad(kinetic))(nu, squeezed, sim.nbrs))
    big = prepare(small_tank(capacity_multiplier=10.0)).nbrs  # room for 4x the pairs
    assert np.isfinite(float(jax.jit(jax.grad(kinetic))(nu, squeezed, big)))
