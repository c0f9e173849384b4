"""Type and shape of every scene field, checked before any other rule.

The data model's annotations say what each field holds (``float``, ``Optional[int]``, a
nested table ...); :data:`SHAPES` says what each tuple field holds (an [x, y] vector, a box,
a list of names ...).  A number must be a real number (not a boolean, not a string, not
NaN) and finite unless its default is infinite (the strengths: ``inf`` means unbreakable).
The semantic checks of ``scenes.validate`` run only on a scene that passes these, so a
string where a number belongs is named as such, not met later as a TypeError.
"""
from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

VECTOR, BOX, NAMES, NUMBERS, POINTS, FLAGS = "vector", "box", "names", "numbers", "points", "flags"
# what each tuple field holds; tuples of tables (materials, groups ...) are checked per table
SHAPES = {
    ("SceneDomain", "lo"): VECTOR, ("SceneDomain", "hi"): VECTOR,
    ("SceneDomain", "periodic"): FLAGS,
    ("Group", "box"): BOX, ("Group", "velocity"): VECTOR, ("Group", "frame"): NAMES,
    ("DiscGroup", "box"): BOX, ("DiscGroup", "positions"): POINTS,
    ("DiscGroup", "radii"): NUMBERS, ("DiscGroup", "velocity"): VECTOR,
    ("Bonding", "groups"): NAMES,
    ("PointLoad", "force"): VECTOR, ("PointLoad", "region"): BOX,
    ("Wall", "point"): VECTOR, ("Wall", "normal"): VECTOR, ("Wall", "velocity"): VECTOR,
    ("OpenBoundary", "profile"): POINTS, ("WallMotion", "centre"): VECTOR,
    ("Numerics", "output_times"): NUMBERS,
    ("Scene", "effects"): NAMES, ("Scene", "body_force"): VECTOR,
    ("Scene", "artificial_viscosity"): VECTOR, ("Scene", "artificial_heat"): VECTOR,
}
# the tables of a scene, by the name of their data-model class (``scenes.model``, which
# imports this module when it reads a file)
_TABLES = {"domain": "SceneDomain", "numerics": "Numerics", "bonding": "Bonding",
           "open_boundary": "OpenBoundary"}
_SUBTABLES = {("Group", "motion"): "WallMotion"}  # tables inside a listed table
_TABLE_LISTS = {"materials": "Material", "groups": "Group", "solids": "Solid",
                "discs": "DiscGroup", "loads": "PointLoad", "walls": "Wall"}
_EXAMPLES = {VECTOR: "[x, y], e.g. [0.0, -9.81]", BOX: "[[x0, y0], [x1, y1]]",
             NAMES: 'a list of names, e.g. ["bottom", "left"]', NUMBERS: "a list of numbers",
             POINTS: "a list of [x, y] pairs", FLAGS: "[true, false] (x, y)"}


class SceneError(ValueError):
    """One or more invalid scene fields.  ``problems`` is a list of (field, message)."""

    def __init__(self, scene_name: str, problems: list):
        self.problems = problems
        lines = [f"scene '{scene_name}' is invalid ({len(problems)} problem"
                 f"{'s' if len(problems) > 1 else ''}):"]
        lines += [f"  - {field}: {msg}" for field, msg in problems]
        super().__init__("\n".join(lines))


_DIMS = {VECTOR: (2,), BOX: (2, 2), NUMBERS: (None,), POINTS: (None, 2)}


def _real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def _shown(x) -> str:
    if isinstance(x, str):
        return f"the string {x!r} (numbers are written without quotes)"
    if isinstance(x, (bool, np.bool_)):
        return f"the boolean {str(x).lower()}"
    return f"{x!r} ({type(x).__name__})"


def _number_problem(x, infinite_ok: bool):
    if not _real(x):
        return f"must be a number, got {_shown(x)}."
    if math.isnan(x):
        return "is NaN: give a number."
    if math.isinf(x) and not infinite_ok:
        return f"must be finite, got {x}."
    return None


def _reals(x, dims) -> bool:
    """``x`` is an array of real numbers of shape ``dims`` (None: any length)."""
    if isinstance(x, np.ndarray):
        return (x.ndim == len(dims) and x.dtype.kind in "iuf"
                and all(d is None or d == n for d, n in zip(dims, x.shape)))
    if not dims:
        return _real(x)
    return (isinstance(x, (tuple, list)) and (dims[0] is None or len(x) == dims[0])
            and all(_reals(v, dims[1:]) for v in x))


def _shape_problem(x, shape: str):
    if shape == NAMES:
        ok = isinstance(x, (tuple, list)) and all(isinstance(v, str) for v in x)
    elif shape == FLAGS:
        ok = (isinstance(x, (tuple, list)) and len(x) == 2
              and all(isinstance(v, (bool, np.bool_)) for v in x))
    else:
        ok = _reals(x, _DIMS[shape])
    if not ok:
        got = (f"{len(x)} entries {list(x)!r}" if isinstance(x, (tuple, list))
               else f"an array of shape {x.shape}" if isinstance(x, np.ndarray) else _shown(x))
        return f"must be {_EXAMPLES[shape]}, got {got}."
    if shape in _DIMS and len(x) and not np.isfinite(np.asarray(x, float)).all():
        return f"holds a NaN or infinite value: {np.asarray(x).tolist()!r}."
    return None


def _label(path: str, obj) -> str:
    name = getattr(obj, "name", None)
    return f"{path} ({name})" if isinstance(name, str) and path.endswith("]") else path


def field_type_problems(obj, path: str = "") -> list:
    """``[(field, message)]`` for every field of the scene (or table) ``obj`` whose value
    is not of its declared type and shape."""
    problems = []
    cls = type(obj).__name__
    for f in dataclasses.fields(obj):
        x = getattr(obj, f.name)
        where = f"{path}.{f.name}" if path else f.name
        optional = f.type.startswith("Optional[")
        kind = f.type[len("Optional["):-1] if optional else f.type
        if x is None:
            if not optional:
                problems.append((where, "is required: give a value."))
            continue
        if cls == "Scene" and f.name in _TABLE_LISTS:
            if not isinstance(x, (tuple, list)):
                problems.append((where, f"must be a list of tables ([[{f.name}]]), got "
                                 f"{_shown(x)}."))
                continue
            for i, item in enumerate(x):
                at = f"{where}[{i}]"
                if type(item).__name__ != _TABLE_LISTS[f.name]:
                    problems.append((at, f"must be a table, got {_shown(item)}."))
                else:
                    problems += field_type_problems(item, _label(at, item))
        elif cls == "Scene" and f.name in _TABLES:
            if type(x).__name__ != _TABLES[f.name]:
                problems.append((where, f"must be a table ([{f.name}]), got {_shown(x)}."))
            else:
                problems += field_type_problems(x, where)
        elif (cls, f.name) in _SUBTABLES:
            if type(x).__name__ != _SUBTABLES[(cls, f.name)]:
                problems.append((where, f"must be a table, got {_shown(x)}."))
            else:
                problems += field_type_problems(x, where)
        elif kind == "dict":
            if not isinstance(x, dict):
                problems.append((where, f"must be a table of numbers, e.g. {{stroke = 0.1}}, "
                                 f"got {_shown(x)}."))
            for k, v in (x.items() if isinstance(x, dict) else ()):
                msg = _number_problem(v, infinite_ok=False)
                if msg:
                    problems.append((f"{where}.{k}", msg))
        elif kind == "float":
            msg = _number_problem(x, infinite_ok=f.default == math.inf)
            if msg:
                problems.append((where, msg))
        elif kind == "int":
            if not (isinstance(x, numbers.Integral) and not isinstance(x, (bool, np.bool_))):
                problems.append((where, f"must be a whole number, got {_shown(x)}."))
        elif kind == "bool":
            if not isinstance(x, (bool, np.bool_)):
                problems.append((where, f"must be true or false, got {_shown(x)}."))
        elif kind == "str":
            if not isinstance(x, str):
                problems.append((where, f"must be a string (in quotes), got {_shown(x)}."))
        elif kind == "tuple":
            msg = _shape_problem(x, SHAPES[(cls, f.name)])
            if msg:
                problems.append((where, msg))
    return problems
