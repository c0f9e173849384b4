"""Scenes: a case is data.  Data model, TOML loading, validation (``scenes.validate``,
which needs JAX for the time-step limits, so it is not imported here), particle
generation."""
from quanta_jax.scenes.field_types import SceneError
from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain

__all__ = ["Group", "Material", "Numerics", "Scene", "SceneDomain", "SceneError"]
