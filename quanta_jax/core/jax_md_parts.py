"""jax-md's ``partition``, ``space`` and ``dataclasses`` without its package ``__init__``.

``import jax_md`` imports every jax-md module (energy, nn with e3nn, rigid_body, ...): about
5 s on the development machine, most of a short run's fixed cost, for the three small
modules quanta_jax uses.  Where jax-md has not been imported yet, ``jax_md`` is registered
as a bare package whose attributes import its submodules on first use, so
``import jax_md; jax_md.energy`` still works afterwards; where it has, it is used as is.
"""
from __future__ import annotations

import importlib
import importlib.util
import sys
import types

if "jax_md" not in sys.modules:
    _spec = importlib.util.find_spec("jax_md")
    _package = types.ModuleType("jax_md", "jax-md, its submodules imported on first use")
    _package.__path__ = list(_spec.submodule_search_locations)
    _package.__spec__ = _spec
    _package.__file__ = _spec.origin

    def _submodule(name):
        if name.startswith("__"):
            raise AttributeError(f"module 'jax_md' has no attribute {name!r}")
        return importlib.import_module(f"jax_md.{name}")

    _package.__getattr__ = _submodule
    sys.modules["jax_md"] = _package

from jax_md import dataclasses, partition, space  # noqa: E402

__all__ = ["dataclasses", "partition", "space"]
