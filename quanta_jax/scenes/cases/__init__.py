"""Bundled cases: TOML scene files shipped with the package (``quanta cases`` lists them)."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from quanta_jax.scenes.model import Scene


def case_names() -> list:
    return sorted(p.name[:-5] for p in resources.files(__name__).iterdir()
                  if p.name.endswith(".toml"))


def case_text(name: str) -> str:
    return resources.files(__name__).joinpath(f"{name}.toml").read_text()


def load_case(name: str) -> Scene:
    if name not in case_names():
        raise KeyError(f"no bundled case {name!r}; bundled cases: {', '.join(case_names())}")
    return Scene.from_toml(case_text(name))


def resolve_scene(spec) -> Scene:
    """A scene from a TOML path or a bundled case name."""
    p = Path(str(spec))
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise FileNotFoundError(f"scene file {p} does not exist")
        return Scene.load(p)
    return load_case(str(spec))
