"""The scene reference (``docs/scene-reference.md``), generated from the data model: every
key of every table with its type, default and allowed values, each table's description, and
every effect a scene may list.  ``python -m quanta_jax.scenes.reference --write`` rewrites
the page; ``tests/test_scene_reference.py`` fails when the checked-in page is stale."""
from __future__ import annotations

import dataclasses
import inspect
import math
import re
import sys
from pathlib import Path

from quanta_jax.compose.coupling_effects import COUPLING_EFFECTS
from quanta_jax.compose.disc_effects import DISC_EFFECTS
from quanta_jax.compose.effects import EFFECTS
from quanta_jax.core.neighbours import SEARCHES
from quanta_jax.core.precision import PRECISIONS
from quanta_jax.physics.bpm.parallel_bond import RADIUS_RULES
from quanta_jax.physics.sph.eos import EQUATIONS_OF_STATE
from quanta_jax.physics.sph.kernels import KERNELS
from quanta_jax.scenes import model as m
from quanta_jax.scenes.discs import KINDS as DISC_KINDS
from quanta_jax.scenes.field_types import SHAPES
from quanta_jax.scenes.geometry import SIDES
from quanta_jax.scenes.validate_solid import BREAKAGE

PAGE = Path(__file__).parents[2] / "docs" / "scene-reference.md"
TABLES = [  # (TOML header, class)
    ("top level", m.Scene), ("[domain]", m.SceneDomain), ("[numerics]", m.Numerics),
    ("[[materials]]", m.Material), ("[[groups]]", m.Group), ("[groups.motion]", m.WallMotion),
    ("[[solids]]", m.Solid),
    ("[[discs]]", m.DiscGroup), ("[bonding]", m.Bonding), ("[[loads]]", m.PointLoad),
    ("[[walls]]", m.Wall), ("[open_boundary]", m.OpenBoundary),
]
ALLOWED = {
    ("Numerics", "kernel"): tuple(KERNELS), ("Numerics", "precision"): PRECISIONS,
    ("Numerics", "neighbour_search"): SEARCHES,
    ("Material", "eos"): tuple(EQUATIONS_OF_STATE), ("Group", "kind"): ("fluid", "wall"),
    ("Group", "frame"): SIDES, ("DiscGroup", "kind"): DISC_KINDS,
    ("DiscGroup", "packing"): ("square", "hex"), ("Bonding", "breakage"): BREAKAGE,
    ("Scene", "bond_radius_rule"): RADIUS_RULES,
}
_SHAPE_TYPES = {"vector": "[x, y]", "box": "[[x0, y0], [x1, y1]]", "names": "list of names",
                "numbers": "list of numbers", "points": "list of [x, y]",
                "flags": "[bool, bool] (x, y)"}
_NESTED = {"domain": "table [domain]", "numerics": "table [numerics]",
           "bonding": "table [bonding]", "open_boundary": "table [open_boundary]"}


def _comments(cls) -> dict:
    """The comment beside each field in the class source, after it on its line or on the
    lines just above it: its unit or meaning."""
    out, above = {}, []
    for line in inspect.getsource(cls).splitlines():
        if re.match(r"\s+#", line):
            above.append(line.strip()[1:].strip())
            continue
        hit = re.match(r"\s+(\w+): [^#]*?(?:#\s*(.+))?$", line)
        if hit and (hit.group(2) or above):
            out[hit.group(1)] = hit.group(2).strip() if hit.group(2) else " ".join(above)
        above = []
    return out


def _type(cls, f) -> str:
    if f.name in _NESTED and cls is m.Scene:
        return _NESTED[f.name]
    kind = f.type[len("Optional["):-1] if f.type.startswith("Optional[") else f.type
    if kind == "tuple":
        shape = SHAPES.get((cls.__name__, f.name))
        return _SHAPE_TYPES[shape] if shape else f"array of [[{f.name}]] tables"
    return {"float": "number", "int": "integer", "str": "string", "bool": "true / false",
            "dict": "table of numbers", "WallMotion": "table [groups.motion]"}.get(kind, kind)


def _default(f) -> str:
    if f.default is dataclasses.MISSING:
        return "**required**"
    d = f.default
    if d is None:
        return "(omitted)"
    if isinstance(d, float) and math.isinf(d):
        return "inf"
    if isinstance(d, bool):
        return str(d).lower()
    if isinstance(d, str):
        return f'"{d}"' if d else '""'
    if isinstance(d, tuple):
        return "[]" if not d else "[" + ", ".join(str(v).lower() if isinstance(v, bool)
                                                  else f"{v:g}" for v in d) + "]"
    if dataclasses.is_dataclass(d):
        return "(defaults below)"
    return f"{d:g}" if isinstance(d, float) else str(d)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def reference_text() -> str:
    lines = ["# Scene reference", "",
             "Every key a scene file (TOML) may hold, generated from the data model "
             "(`quanta_jax/scenes/model.py`) by `python -m quanta_jax.scenes.reference "
             "--write`; `tests/test_scene_reference.py` fails when this page is stale. "
             "Units are SI. A value of the wrong type or shape is refused when the file "
             "is read (`scenes/field_types.py`); the rules each value must meet are "
             "checked before any compute (`quanta run` names the field and the fix).", ""]
    for header, cls in TABLES:
        lines += [f"## {header}", ""]
        doc = inspect.cleandoc(cls.__doc__ or "")
        lines += [doc, ""] if doc else []
        notes = _comments(cls)
        lines += ["| key | type | default | allowed / notes |", "|---|---|---|---|"]
        for f in dataclasses.fields(cls):
            allowed = ALLOWED.get((cls.__name__, f.name))
            note = ", ".join(f"`{a}`" for a in allowed) if allowed else ""
            if (cls, f.name) == (m.Scene, "effects"):
                note = "the names in [Effects](#effects)"
            if f.name in notes:
                note = f"{note}; {notes[f.name]}" if note else notes[f.name]
            lines.append(f"| `{f.name}` | {_type(cls, f)} | {_default(f)} | {_cell(note)} |")
        lines.append("")
    lines += ["## Effects", "",
              "The `effects` list names the physics a scene simulates; the step is composed "
              "of exactly those (a scene pays nothing for an effect it does not list).", "",
              "| effect | family | what it is | needs |", "|---|---|---|---|"]
    for name, e in EFFECTS.items():
        needs = ", ".join(f"`{r}`" for r in e.requires)
        family = "fluid (SPH) and discs" if name in DISC_EFFECTS else "fluid (SPH)"
        lines.append(f"| `{name}` | {family} | {_cell(e.summary)} | {needs} |")
    for name, summary in DISC_EFFECTS.items():
        if name not in EFFECTS:
            lines.append(f"| `{name}` | discs (BPM) | {_cell(summary)} | |")
    for name, summary in COUPLING_EFFECTS.items():
        lines.append(f"| `{name}` | coupling (one per scene with fluid and discs) | "
                     f"{_cell(summary)} | |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = reference_text()
    if "--write" in argv:
        PAGE.write_text(text)
        print(f"wrote {PAGE}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
