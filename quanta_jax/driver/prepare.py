"""``prepare(scene)``: validate a scene and build its :class:`Simulation` with the builder of
its family: fluid (``driver.simulation``), discs (``driver.disc_simulation``) or both
(``driver.coupled_simulation``).  The one module that knows all three; none imports it."""
from __future__ import annotations

from quanta_jax.driver.coupled_simulation import prepare_coupled
from quanta_jax.driver.disc_simulation import prepare_discs
from quanta_jax.driver.simulation import Simulation, prepare_fluid
from quanta_jax.scenes.coupled import coupling_effect
from quanta_jax.scenes.model import Scene
from quanta_jax.scenes.validate import validate


def prepare(scene: Scene, max_memory: float | None = None) -> Simulation:
    """Validate ``scene`` (``max_memory`` [bytes]: the limit of its memory estimate, default
    80 % of the machine's) and build its initial state, parameters, step and schedule."""
    validate(scene, max_memory)
    return build(scene)


def build(scene: Scene) -> Simulation:
    """:func:`prepare` of a scene already validated."""
    if scene.has_discs and not scene.has_fluid:
        return prepare_discs(scene)
    if scene.has_fluid and coupling_effect(scene) is not None:
        return prepare_coupled(scene)
    return prepare_fluid(scene)
