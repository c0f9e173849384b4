"""HDF5 run files.

Layout (all numpy-readable with h5py)::

    /                attrs: quanta_jax_version, scene_name, status, message
    /scene           attrs: toml (the scene as TOML text), and each numerics field
    /params/<leaf>   the parameter pytree
    /particles/      kind, material, mass, id (constant over the run)
    /frames/NNNNNN/  r, v, rho, p; attrs t, step
    /last_good/      the last state known to be good, written when a run goes unstable
    /log             attrs: dt, steps, wall_time_s, compile_time_s, reallocations, limits

Each frame is flushed as soon as it is written, so an interrupted run keeps every finished
frame.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Optional

import h5py
import numpy as np

from quanta_jax.io.xdmf import write_xdmf


def _np(x):
    return np.asarray(x)


class RunWriter:
    """Writes one run into ``path`` (truncating an existing file)."""

    def __init__(self, path, scene, params, state):
        from quanta_jax import __version__

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.f = h5py.File(self.path, "w")
        self.f.attrs["quanta_jax_version"] = __version__
        self.f.attrs["scene_name"] = scene.name
        self.f.attrs["status"] = "running"
        g = self.f.create_group("scene")
        g.attrs["toml"] = scene.to_toml()
        for k, v in dataclasses.asdict(scene.numerics).items():
            if v is not None:
                g.attrs[k] = v
        g.attrs["effects"] = list(scene.effects)
        pg = self.f.create_group("params")
        for field in dataclasses.fields(params):
            pg.create_dataset(field.name, data=_np(getattr(params, field.name)))
        part = self.f.create_group("particles")
        part.create_dataset("kind", data=_np(state.kind))
        part.create_dataset("material", data=_np(state.material))
        part.create_dataset("mass", data=_np(state.mass))
        part.create_dataset("id", data=np.arange(state.n, dtype=np.int64))
        self.f.create_group("frames")
        self.frames = []
        self.n = state.n
        self.prec = 8 if _np(state.r).dtype == np.float64 else 4
        self.f.flush()

    def write_frame(self, state, p):
        i = len(self.frames)
        g = self.f["frames"].create_group(f"{i:06d}")
        t = float(state.t)
        g.attrs["t"] = t
        g.attrs["step"] = int(state.step)
        for name, val in (("r", state.r), ("v", state.v), ("rho", state.rho), ("p", p)):
            g.create_dataset(name, data=_np(val))
        self.frames.append((i, t))
        self.f.flush()
        write_xdmf(self.path, self.frames, self.n, self.prec)

    def write_last_good(self, state):
        if "last_good" in self.f:
            del self.f["last_good"]
        g = self.f.create_group("last_good")
        g.attrs["t"] = float(state.t)
        g.attrs["step"] = int(state.step)
        for name in ("r", "v", "rho", "dv", "drho"):
            g.create_dataset(name, data=_np(getattr(state, name)))
        self.f.flush()

    def finish(self, status: str, log: dict, message: str = ""):
        self.f.attrs["status"] = status
        self.f.attrs["message"] = message
        lg = self.f.require_group("log")
        for k, v in log.items():
            lg.attrs[k] = json.dumps(v) if isinstance(v, (dict, list)) else v
        self.f.flush()
        self.f.close()


@dataclasses.dataclass
class RunData:
    """A run file read into numpy: frames stacked along axis 0."""

    path: Path
    scene_toml: str
    status: str
    message: str
    t: np.ndarray  # (F,)
    step: np.ndarray  # (F,)
    r: np.ndarray  # (F, N, 2)
    v: np.ndarray
    rho: np.ndarray  # (F, N)
    p: np.ndarray
    kind: np.ndarray  # (N,)
    material: np.ndarray
    mass: np.ndarray
    params: dict
    log: dict
    last_good: Optional[dict]

    @property
    def scene(self):
        from quanta_jax.scenes.model import Scene

        return Scene.from_toml(self.scene_toml)

    def frame(self, t: float) -> int:
        """Index of the frame closest to time ``t``."""
        return int(np.argmin(np.abs(self.t - t)))


def load(path) -> RunData:
    """Read a run file written by :class:`RunWriter`."""
    with h5py.File(path, "r") as f:
        keys = sorted(f["frames"].keys())
        fr = [f["frames"][k] for k in keys]
        stack = lambda name: np.stack([g[name][()] for g in fr]) if fr else np.empty(0)  # noqa
        log = {}
        for k, v in f["log"].attrs.items() if "log" in f else []:
            if isinstance(v, str) and v[:1] in "[{":
                v = json.loads(v)
            log[k] = v
        lg = None
        if "last_good" in f:
            g = f["last_good"]
            lg = {k: g[k][()] for k in g} | dict(g.attrs)
        return RunData(
            path=Path(path), scene_toml=f["scene"].attrs["toml"],
            status=f.attrs["status"], message=f.attrs.get("message", ""),
            t=np.array([g.attrs["t"] for g in fr]), step=np.array([g.attrs["step"] for g in fr]),
            r=stack("r"), v=stack("v"), rho=stack("rho"), p=stack("p"),
            kind=f["particles/kind"][()], material=f["particles/material"][()],
            mass=f["particles/mass"][()],
            params={k: f["params"][k][()] for k in f["params"]}, log=log, last_good=lg)
