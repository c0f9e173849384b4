"""The scene data model.  A scene is plain data: it can be written as TOML, built in
Python, and is checked by :func:`quanta_jax.scenes.validate.validate` before any compute.

Units are SI throughout; the 2D model has unit out-of-plane thickness (masses per metre).
"""
from __future__ import annotations

import dataclasses
import difflib
from pathlib import Path
from typing import Optional

import tomli_w
import tomllib


class SceneFormatError(ValueError):
    """A scene file that cannot be read into the data model (unknown key, wrong type)."""


@dataclasses.dataclass(frozen=True)
class SceneDomain:
    """Box ``lo``..``hi`` [m]; ``periodic`` per axis (x, y)."""

    lo: tuple
    hi: tuple
    periodic: tuple = (False, False)


@dataclasses.dataclass(frozen=True)
class Material:
    """A fluid.  ``viscosity`` is kinematic (nu, m^2/s); ``eos`` is 'tait' or 'linear'."""

    name: str
    density: float
    sound_speed: float
    viscosity: float = 0.0
    eos: str = "tait"
    tait_gamma: float = 7.0
    background_pressure: float = 0.0


@dataclasses.dataclass(frozen=True)
class Group:
    """Particles filling ``box`` = [[x0, y0], [x1, y1]] on the scene lattice (spacing dx).

    ``kind`` is 'fluid' or 'wall'.  With ``frame`` (a list of sides from 'bottom', 'top',
    'left', 'right') the group is instead ``layers`` rows of wall particles around ``box``
    on those sides (``layers`` defaults to enough rows to fill one kernel support).
    ``velocity`` is the initial velocity (fluid) or prescribed velocity (wall).
    """

    name: str
    kind: str
    material: str
    box: tuple
    velocity: tuple = (0.0, 0.0)
    frame: Optional[tuple] = None
    layers: Optional[int] = None


@dataclasses.dataclass(frozen=True)
class Numerics:
    """Discretisation and run control.

    dx: particle spacing [m]; h = h_over_dx * dx; kernel name; dt: fixed step [s] or None
    for the automatic stable step (cfl scales the acoustic limit); t_end [s]; frames every
    ``output_every`` [s] or at the listed ``output_times``; precision 'float32'/'float64';
    skin: neighbour-list skin in units of h; capacity_multiplier: spare room in the pair
    buffer; max_density_variation: |rho/rho0 - 1| above which a run is stopped as unstable.
    """

    dx: float
    t_end: float
    output_every: Optional[float] = None
    output_times: Optional[tuple] = None
    kernel: str = "cubic_spline"
    h_over_dx: float = 1.3
    dt: Optional[float] = None
    cfl: float = 0.25
    precision: str = "float32"
    skin: float = 0.3
    capacity_multiplier: float = 1.25
    max_chunk_steps: int = 1000
    max_density_variation: float = 0.3


@dataclasses.dataclass(frozen=True)
class Scene:
    """A complete case: domain, materials, particle groups, effects, forces, numerics."""

    name: str
    domain: SceneDomain
    materials: tuple
    groups: tuple
    effects: tuple
    numerics: Numerics
    description: str = ""
    body_force: tuple = (0.0, 0.0)
    body_force_ramp: float = 0.0
    artificial_viscosity: tuple = (0.0, 0.0)  # (alpha, beta), with the effect of that name

    def replace(self, **changes) -> "Scene":
        return dataclasses.replace(self, **changes)

    def with_numerics(self, **changes) -> "Scene":
        return dataclasses.replace(self, numerics=dataclasses.replace(self.numerics, **changes))

    def material_index(self, name: str) -> int:
        return [m.name for m in self.materials].index(name)

    # -- TOML ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return _strip_none(dataclasses.asdict(self))

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    @classmethod
    def from_dict(cls, data: dict) -> "Scene":
        return _build(cls, data, "")

    @classmethod
    def from_toml(cls, text: str) -> "Scene":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SceneFormatError(f"scene is not valid TOML: {err}") from err
        return cls.from_dict(data)

    @classmethod
    def load(cls, path) -> "Scene":
        return cls.from_toml(Path(path).read_text())


_NESTED = {"domain": SceneDomain, "numerics": Numerics}
_LISTS = {"materials": Material, "groups": Group}


def _strip_none(x):
    if isinstance(x, dict):
        return {k: _strip_none(v) for k, v in x.items() if v is not None}
    if isinstance(x, (list, tuple)):
        return [_strip_none(v) for v in x]
    return x


def _tuplify(x):
    return tuple(_tuplify(v) for v in x) if isinstance(x, list) else x


def _build(cls, data, where):
    if not isinstance(data, dict):
        raise SceneFormatError(f"{where or 'scene'} must be a table, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        k = unknown[0]
        close = difflib.get_close_matches(k, fields, n=1)
        hint = f" Did you mean '{close[0]}'?" if close else ""
        raise SceneFormatError(
            f"{where + '.' if where else ''}{k}: unknown key.{hint} "
            f"Allowed keys: {', '.join(fields)}.")
    required = [n for n, f in fields.items()
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    missing = [n for n in required if n not in data]
    if missing:
        raise SceneFormatError(
            f"{where + '.' if where else ''}{missing[0]}: required key is missing.")
    kw = {}
    for k, v in data.items():
        path = f"{where}.{k}" if where else k
        if cls is Scene and k in _NESTED:
            kw[k] = _build(_NESTED[k], v, path)
        elif cls is Scene and k in _LISTS:
            if not isinstance(v, list):
                raise SceneFormatError(f"{path} must be an array of tables ([[{k}]]).")
            kw[k] = tuple(_build(_LISTS[k], item, f"{path}[{i}]") for i, item in enumerate(v))
        else:
            kw[k] = _tuplify(v)
    return cls(**kw)
