"""Checkpoints inside a run file: what a run needs to continue exactly where it was.

``/checkpoint`` holds two slots, ``A`` and ``B``, written in turn; the group's attribute
``current`` names the last slot written to the end, and is set only after that slot is
flushed, so a run killed while writing one (SIGKILL, power loss) still has the other.  A
slot holds every array of the state pytree (kinematics, densities, bond and contact states,
the open-boundary pool, time and step) and of the neighbour lists (pairs, reference
positions, error flags) with their buffer sizes, and the chunk and frame counts reached.
Restored onto a freshly prepared simulation of the same scene (the step, schedule and
parameters are rebuilt from the scene, deterministically), the run continues bit for bit
as if it had never stopped: the lists are not rebuilt, so their pair order, and with it
every floating-point sum, is the one the interrupted run had.
"""
from __future__ import annotations

import dataclasses

import h5py
import jax
import jax.numpy as jnp
import numpy as np

_SIZES = ("cell_list_capacity", "max_occupancy", "wall_pairs")  # a list's static sizes


def _name(path) -> str:
    """'fluid/r' for the leaf at pytree path (fluid, r), '0/idx' for (0, idx)."""
    parts = []
    for k in path:
        for attr in ("name", "idx", "key"):
            if hasattr(k, attr):
                parts.append(str(getattr(k, attr)))
                break
        else:
            parts.append(str(k))
    return "/".join(parts) or "leaf"


def _lists(nbrs) -> tuple:
    return nbrs if isinstance(nbrs, tuple) else (nbrs,)


def _put(group, name, value):
    """Write ``value`` into ``group[name]``, in place where shape and type allow."""
    value = np.asarray(value)
    if name in group and group[name].shape == value.shape and group[name].dtype == value.dtype:
        group[name][...] = value
    else:
        if name in group:
            del group[name]
        group.create_dataset(name, data=value)


def write_checkpoint(f: h5py.File, state, nbrs, chunk: int, frames: int) -> None:
    """Write the run's state after ``chunk`` chunks and ``frames`` frames into the slot not
    named current, then make it current."""
    root = f.require_group("checkpoint")
    slot = "B" if root.attrs.get("current") == "A" else "A"
    g = root.require_group(slot)
    g.attrs["complete"] = False
    f.flush()
    st = g.require_group("state")
    for path, leaf in jax.tree_util.tree_flatten_with_path(state)[0]:
        _put(st, _name(path), leaf)
    for k, lst in enumerate(_lists(nbrs)):
        gl = g.require_group(f"nbrs/{k}")
        gl.attrs["present"] = lst is not None
        if lst is None:
            continue
        for path, leaf in jax.tree_util.tree_flatten_with_path(lst)[0]:
            _put(gl, _name(path), leaf)
        for size in _SIZES:
            value = getattr(lst, size, None)
            gl.attrs[size] = -1 if value is None else int(value)
    g.attrs.update(chunk=chunk, frames=frames, t=float(state.t), step=int(state.step),
                   complete=True)
    f.flush()
    root.attrs["current"] = slot
    f.flush()


def _arrays(group) -> dict:
    out = {}
    group.visititems(lambda n, o: out.__setitem__(n, o[()])
                     if isinstance(o, h5py.Dataset) else None)
    return out


def read_checkpoint(f: h5py.File) -> dict:
    """The current slot: ``{"chunk", "frames", "t", "step", "state": {name: array},
    "nbrs": [({name: array}, {size: value}) or None]}``; KeyError if there is none."""
    root = f["checkpoint"]
    g = root[root.attrs["current"]]
    if not g.attrs["complete"]:
        raise KeyError("the current checkpoint slot is incomplete")
    lists = []
    for k in sorted(g["nbrs"], key=int):
        gl = g[f"nbrs/{k}"]
        if not gl.attrs["present"]:
            lists.append(None)
            continue
        arrays = _arrays(gl)
        sizes = {s: (None if int(gl.attrs[s]) < 0 else int(gl.attrs[s])) for s in _SIZES}
        lists.append((arrays, sizes))
    state = _arrays(g["state"])
    return {"chunk": int(g.attrs["chunk"]), "frames": int(g.attrs["frames"]),
            "t": float(g.attrs["t"]), "step": int(g.attrs["step"]), "state": state,
            "nbrs": lists}


def _filled(template, arrays: dict):
    """``template`` (a pytree) with each leaf replaced by ``arrays[its path name]``."""
    leaves, treedef = jax.tree_util.tree_flatten_with_path(template)
    missing = [_name(p) for p, _ in leaves if _name(p) not in arrays]
    if missing:
        raise KeyError(f"the checkpoint lacks {missing[:3]}: it was written by another "
                       "scene or version")
    return jax.tree_util.tree_unflatten(
        treedef, [jnp.asarray(arrays[_name(p)], dtype=jnp.asarray(leaf).dtype)
                  for p, leaf in leaves])


def restore(state, nbrs, ckpt: dict):
    """``(state, nbrs)`` of a freshly prepared simulation, filled from ``ckpt``
    (:func:`read_checkpoint`): the neighbour lists keep the buffer sizes and pairs they had,
    with the update functions of the fresh ones."""
    state = _filled(state, ckpt["state"])
    lists = []
    for fresh, saved in zip(_lists(nbrs), ckpt["nbrs"]):
        if fresh is None or saved is None:
            lists.append(fresh)
            continue
        arrays, sizes = saved
        sized = dataclasses.replace(fresh, **{k: v for k, v in sizes.items()
                                              if hasattr(fresh, k)})
        lists.append(_filled(sized, arrays))
    return state, (tuple(lists) if isinstance(nbrs, tuple) else lists[0])
