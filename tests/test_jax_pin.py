"""Regression for jax 0.10.2 on CPU (upstream jax issue 39103): jit(vmap(...)) over 16 385+
rows returned a wrong sum.  We pin jax==0.10.1; losing the pin must fail here loudly."""
import jax
import jax.numpy as jnp
import numpy as np


def test_jax_is_pinned():
    assert jax.__version__ == "0.10.1", f"jax {jax.__version__}: pyproject pins 0.10.1"


def test_jit_vmap_reduction_over_many_rows():
    rng = np.random.default_rng(0)
    M = rng.standard_normal((2, 2)).astype(np.float32)
    R = rng.standard_normal((16_385, 2)).astype(np.float32)
    got = np.asarray(jax.jit(jax.vmap(lambda r: jnp.sum((M @ r) ** 2)))(R))
    want = np.sum((R @ M.T).astype(np.float64) ** 2, axis=1)
    np.testing.assert_allclose(got, want, rtol=1e-4)
