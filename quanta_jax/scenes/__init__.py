"""Scenes: a case is data.  Data model, TOML loading, validation, particle generation."""
from quanta_jax.scenes.model import Group, Material, Numerics, Scene, SceneDomain
from quanta_jax.scenes.validate import SceneError, validate

__all__ = ["Group", "Material", "Numerics", "Scene", "SceneDomain", "SceneError", "validate"]
