"""HDF5 run files.

Layout (all numpy-readable with h5py)::

    /                attrs: quanta_jax_version, scene_name, status, message
    /scene           attrs: toml (the scene as TOML text), and each numerics field
    /params/<leaf>   the parameter pytree (coupled: params/fluid/..., params/solid/...)
    /particles/      kind, material, mass, id (constant over the run); discs also radius and
                     the bond list bond_i, bond_j (frames hold bond_intact etc. per bond);
                     coupled runs: the SPH particles, plus disc_kind, disc_radius, bond_*
    /frames/NNNNNN/  r, v and the family's fields (fluid: rho, p; discs: u, theta, omega,
                     force, torque, stress, bond state); attrs t, step, energy terms
    /checkpoint/     what the run needs to continue (``io.checkpoint``): two slots, A and
                     B, the one named by the attr ``current`` complete; written after every
                     ``numerics.checkpoint_every`` frames
    /last_good/      the last state known to be good, written when a run goes unstable
    /log             attrs: dt, steps, wall_time_s, compile_time_s, reallocations, limits

Each frame is flushed as soon as it is written, so an interrupted run keeps every finished
frame.  A run holds its file for its whole duration (:func:`claim_output`, before any
compute): a second run on the same file is refused and never truncates it, and a file left
by an earlier run is moved aside (``NAME.1.h5``, ``NAME.2.h5``, ...) unless the caller asks
to overwrite it.
"""
from __future__ import annotations

import dataclasses
import fcntl
import json
import os
from pathlib import Path
from typing import Optional

import h5py
import numpy as np

from quanta_jax._version import __version__
from quanta_jax.io.xdmf import write_xdmf


def _np(x):
    return np.asarray(x)


def _leaf_name(path) -> str:
    """'fluid/r' for the leaf at pytree path (fluid, r); nested pytrees become groups."""
    return "/".join(str(getattr(k, "name", k)) for k in path)


class OutputError(ValueError):
    """An output path that cannot take a run; the message names it and the fix."""


@dataclasses.dataclass
class OutputClaim:
    """A run file held for one run: ``lock`` is an open descriptor of ``path`` holding an
    exclusive ``flock``; ``moved`` where the earlier file at ``path`` went (or None)."""

    path: Path
    lock: int
    moved: Optional[Path] = None

    def release(self, remove_if_empty: bool = False):
        """Unlock; with ``remove_if_empty`` drop the file if nothing was written (a run
        that stopped before its writer opened)."""
        if remove_if_empty and os.fstat(self.lock).st_size == 0:
            self.path.unlink(missing_ok=True)
        os.close(self.lock)


def claim_output(path, overwrite: bool = False) -> OutputClaim:
    """Check the run file ``path`` before any compute and hold it for this run.

    Refused with :class:`OutputError`: a folder, a file whose folder cannot be made or
    written, a file another run holds (an exclusive ``flock`` on the file itself, released
    by the kernel when that process ends, however it ends).  A file left by an earlier run
    is renamed ``NAME.K.h5`` (the first free K; its ``.xdmf`` with it, pointing at the new
    name) unless ``overwrite``, so no finished run is lost silently."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"--out {path} is a folder: name a file, e.g. {path / 'run.h5'}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise OutputError(f"--out {path}: cannot create or write it ({err.strerror}): "
                          "choose a file in a writable folder") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise OutputError(f"--out {path} is being written by another run: wait for it to "
                          "end or choose another --out (the file was not touched)") from None
    if overwrite or os.fstat(fd).st_size == 0:
        return OutputClaim(path, fd)
    # an earlier run's file: move it aside and hold a new, empty file in its place
    k = 1
    while (aside := path.with_name(f"{path.stem}.{k}{path.suffix}")).exists():
        k += 1
    os.rename(path, aside)
    xdmf = path.with_suffix(".xdmf")
    if xdmf.exists():
        text = xdmf.read_text().replace(f">{path.name}:/", f">{aside.name}:/")
        aside.with_suffix(".xdmf").write_text(text)
        xdmf.unlink()
    try:
        claim = claim_output(path, overwrite=True)
    finally:
        os.close(fd)
    claim.moved = aside
    return claim


def write_unstarted(claim: OutputClaim, scene, status: str, message: str) -> None:
    """A valid run file for a run that ended before its first frame (interrupted during
    set-up or compile): the scene, ``status`` and ``message``, no frames; releases
    ``claim``."""
    with h5py.File(claim.path, "w", locking=False) as f:
        f.attrs["quanta_jax_version"] = __version__
        f.attrs["scene_name"] = scene.name
        f.attrs["status"] = status
        f.attrs["message"] = message
        f.create_group("scene").attrs["toml"] = scene.to_toml()
        f.create_group("frames")
    claim.release()


class RunWriter:
    """Writes one run into the file of ``claim`` (:func:`claim_output`; a path is claimed
    here, overwriting), which it releases when the run finishes."""

    def __init__(self, claim, scene, params, state):
        self.claim = claim if isinstance(claim, OutputClaim) else claim_output(claim, True)
        self.path = self.claim.path
        # the claim's flock is the lock: HDF5's own would collide with it
        self.f = h5py.File(self.path, "w", locking=False)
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
        import jax  # here, not at the top: reading a run file (quanta info) needs no JAX

        for path, leaf in jax.tree_util.tree_flatten_with_path(params)[0]:
            pg.create_dataset(_leaf_name(path), data=_np(leaf))
        part = self.f.create_group("particles")
        part.create_dataset("kind", data=_np(state.kind))
        part.create_dataset("material", data=_np(state.material))
        part.create_dataset("mass", data=_np(state.mass))
        discs = state.discs if hasattr(state, "discs") else state
        prefix = "disc_" if discs is not state else ""
        if hasattr(discs, "radius"):
            if prefix:
                part.create_dataset("disc_kind", data=_np(discs.kind))
            part.create_dataset(prefix + "radius", data=_np(discs.radius))
            part.create_dataset("bond_i", data=_np(discs.bonds.i))
            part.create_dataset("bond_j", data=_np(discs.bonds.j))
        part.create_dataset("id", data=np.arange(state.n, dtype=np.int64))
        self.f.create_group("frames")
        self.frames = []
        self.n = state.n
        self.n_discs = discs.n if prefix else None
        self.prec = 8 if _np(state.r).dtype == np.float64 else 4
        self.f.flush()

    @classmethod
    def reopen(cls, claim, state, frames: int) -> "RunWriter":
        """Continue the run file of ``claim`` from its checkpoint: the first ``frames``
        frames are kept, any written after the checkpoint dropped (they are computed
        again), and the status is "running" again."""
        self = cls.__new__(cls)
        self.claim, self.path = claim, claim.path
        self.f = h5py.File(self.path, "a", locking=False)
        for k in sorted(self.f["frames"])[frames:]:
            del self.f["frames"][k]
        self.frames = [(i, float(self.f["frames"][k].attrs["t"]))
                       for i, k in enumerate(sorted(self.f["frames"]))]
        self.f.attrs["status"] = "running"
        self.f.attrs["message"] = ""
        discs = state.discs if hasattr(state, "discs") else state
        self.n = state.n
        self.n_discs = discs.n if discs is not state else None
        self.prec = 8 if _np(state.r).dtype == np.float64 else 4
        self.f.flush()
        return self

    def write_checkpoint(self, state, nbrs, chunk: int):
        """The run's state after ``chunk`` chunks (``io.checkpoint``)."""
        from quanta_jax.io.checkpoint import write_checkpoint  # JAX: only while running

        write_checkpoint(self.f, state, nbrs, chunk, len(self.frames))

    def write_frame(self, frame: dict):
        """``frame``: t, step, and arrays; scalars become attributes."""
        i = len(self.frames)
        g = self.f["frames"].create_group(f"{i:06d}")
        t = float(frame["t"])
        for name, val in frame.items():
            val = _np(val)
            if val.ndim == 0:
                g.attrs[name] = val
            else:
                g.create_dataset(name, data=val)
        self.frames.append((i, t))
        self.f.flush()
        write_xdmf(self.path, self.frames, self.n, self.prec, self.node_fields(g),
                   self.disc_fields(g))

    def node_fields(self, g) -> dict:
        """Per-particle datasets of a frame (first axis N): name -> trailing shape."""
        return {k: g[k].shape[1:] for k in g if k != "r" and g[k].shape[:1] == (self.n,)
                and not k.startswith(("bond_", "contact_", "wall_", "disc_", "body_"))}

    def disc_fields(self, g):
        """A coupled run's disc datasets of a frame, ``(discs, {name: trailing shape})``
        (None in other runs)."""
        if self.n_discs is None or "disc_r" not in g:
            return None
        return self.n_discs, {k: g[k].shape[1:] for k in g if k.startswith("disc_")
                              and k != "disc_r" and g[k].shape[:1] == (self.n_discs,)}

    def write_last_good(self, state):
        """Every array of the state pytree, so a run can be inspected or restarted."""
        if "last_good" in self.f:
            del self.f["last_good"]
        g = self.f.create_group("last_good")
        g.attrs["t"] = float(state.t)
        g.attrs["step"] = int(state.step)
        import jax

        for path, leaf in jax.tree_util.tree_flatten_with_path(state)[0]:
            name = _leaf_name(path)
            if name not in ("t", "step", "fluid/t", "fluid/step"):
                g.create_dataset(name, data=_np(leaf))
        self.f.flush()

    def finish(self, status: str, log: dict, message: str = ""):
        self.f.attrs["status"] = status
        self.f.attrs["message"] = message
        lg = self.f.require_group("log")
        for k, v in log.items():
            lg.attrs[k] = json.dumps(v) if isinstance(v, (dict, list)) else v
        self.f.flush()
        self.f.close()
        self.claim.release()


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
    rho: Optional[np.ndarray]  # (F, N), fluid runs
    p: Optional[np.ndarray]
    fields: dict  # every frame dataset of equal shape across frames, stacked (F, ...)
    attrs: dict  # per-frame scalar attributes, stacked (F,)
    kind: Optional[np.ndarray]  # (N,); None where the run ended before its first frame
    material: np.ndarray
    mass: np.ndarray
    radius: Optional[np.ndarray]  # discs
    params: dict
    log: dict
    last_good: Optional[dict]
    disc_radius: Optional[np.ndarray] = None  # coupled runs: the discs beside the particles

    @property
    def scene(self):
        from quanta_jax.scenes.model import Scene

        return Scene.from_toml(self.scene_toml)

    def frame(self, t: float) -> int:
        """Index of the frame closest to time ``t``."""
        return int(np.argmin(np.abs(self.t - t)))


def _datasets(group) -> dict:
    """Every dataset under ``group`` by its path ('fluid/r' in a coupled run's groups)."""
    out = {}
    group.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    return out


def _dataset(f, name):
    return f[name][()] if name in f else None


def load(path) -> RunData:
    """Read a run file written by :class:`RunWriter`."""
    with h5py.File(path, "r") as f:
        keys = sorted(f["frames"].keys())
        fr = [f["frames"][k] for k in keys]
        fields, attrs = {}, {}
        if fr:
            for name in fr[0]:
                arrs = [g[name][()] for g in fr if name in g]
                if len(arrs) == len(fr) and len({a.shape for a in arrs}) == 1:
                    fields[name] = np.stack(arrs)
            for name in fr[0].attrs:
                attrs[name] = np.array([g.attrs[name] for g in fr])
        log = {}
        for k, v in f["log"].attrs.items() if "log" in f else []:
            if isinstance(v, str) and v[:1] in "[{":
                v = json.loads(v)
            log[k] = v
        lg = None
        if "last_good" in f:
            g = f["last_good"]
            lg = _datasets(g) | dict(g.attrs)
        return RunData(
            path=Path(path), scene_toml=f["scene"].attrs["toml"],
            status=f.attrs["status"], message=f.attrs.get("message", ""),
            t=np.array([g.attrs["t"] for g in fr]), step=np.array([g.attrs["step"] for g in fr]),
            r=fields.get("r"), v=fields.get("v"), rho=fields.get("rho"), p=fields.get("p"),
            fields=fields, attrs=attrs,
            kind=_dataset(f, "particles/kind"), material=_dataset(f, "particles/material"),
            mass=_dataset(f, "particles/mass"),
            radius=f["particles/radius"][()] if "particles/radius" in f else None,
            disc_radius=(f["particles/disc_radius"][()] if "particles/disc_radius" in f
                         else None),
            params=_datasets(f["params"]) if "params" in f else {}, log=log, last_good=lg)
