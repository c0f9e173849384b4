"""quanta_jax: a 2D differentiable simulator of multi-phase solid-fluid media in JAX.

The names below are imported on first use (PEP 562), so that ``import quanta_jax`` and
``quanta --help`` do not pay for JAX until something needs it."""
import importlib

from quanta_jax._version import __version__  # noqa: F401

_EXPORTS = {
    "DiscKind": "quanta_jax.core.discs", "Kind": "quanta_jax.core.state",
    "OutputError": "quanta_jax.io.hdf5", "load": "quanta_jax.io.hdf5",
    "RunResult": "quanta_jax.driver.run", "run": "quanta_jax.driver.run",
    "Scene": "quanta_jax.scenes.model", "SceneError": "quanta_jax.scenes.field_types",
    "validate": "quanta_jax.scenes.validate", "Simulation": "quanta_jax.driver.simulation",
    "prepare": "quanta_jax.driver.prepare", "case_names": "quanta_jax.scenes.cases",
    "load_case": "quanta_jax.scenes.cases",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'quanta_jax' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
