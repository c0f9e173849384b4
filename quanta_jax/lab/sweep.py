"""Parameter sweeps: one compiled call over many values of parameter-pytree leaves, with
``jax.vmap``, optionally sharded over devices with ``jax.sharding``.

A measurement is any jit-able ``measure(params) -> pytree of arrays`` (a static solve, a
rollout, a virtual laboratory test).  ``sweep`` replaces the named leaves by the swept
values and vmaps the measurement over them.  Leaves are named by their field in the
parameter pytree; per-material leaves are set for every material (``"bond_modulus"``) or
one (``"bond_modulus[0]"``).

Neighbour lists under vmap: jax-md's skin check becomes a select that runs the rebuild in
every step, so sweeps of contact scenes cost a rebuild per step; bond-only measurements and
the static solve have no neighbour list at all.

Beyond one device: ``sweep(..., devices=jax.devices())`` puts the swept values on a 1-D
mesh ('sweep' axis) with ``NamedSharding``; XLA partitions the vmapped computation along it
(no communication: every value is independent).  The same code runs multi-host after
``jax.distributed.initialize()`` on each host, with ``jax.devices()`` then listing every
host's devices.  The sweep length must be a multiple of the device count.
"""
from __future__ import annotations

import dataclasses
import re

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

_LEAF = re.compile(r"^(\w+)(?:\[(\d+)\])?$")


def set_leaf(params, name: str, value):
    """``params`` with the leaf ``name`` (``field`` or ``field[k]``) set to ``value``."""
    m = _LEAF.match(name)
    if m is None or m.group(1) not in {f.name for f in dataclasses.fields(params)}:
        fields = ", ".join(f.name for f in dataclasses.fields(params))
        raise KeyError(f"no parameter {name!r}; parameters: {fields}")
    field, index = m.group(1), m.group(2)
    leaf = getattr(params, field)
    value = jnp.asarray(value, leaf.dtype)
    new = leaf.at[int(index)].set(value) if index is not None else jnp.broadcast_to(
        value, leaf.shape)
    return params.replace(**{field: new})


def sweep(measure, params, values: dict, devices=None):
    """Evaluate ``measure`` for every row of ``values`` ({leaf name: (S,) array}, all the
    same length S) in one compiled, vmapped call; results are stacked along axis 0.

    ``devices``: shard the S values over these devices (S must be a multiple)."""
    names = list(values)
    table = jnp.stack([jnp.asarray(values[k]) for k in names], 1)

    def one(row):
        p = params
        for k, name in enumerate(names):
            p = set_leaf(p, name, row[k])
        return measure(p)

    batched = jax.jit(jax.vmap(one))
    if devices is None:
        return batched(table)
    devices = list(devices)
    if table.shape[0] % len(devices):
        raise ValueError(f"sweep of {table.shape[0]} values over {len(devices)} devices: "
                         "make the number of values a multiple of the device count")
    mesh = Mesh(np.array(devices), ("sweep",))
    table = jax.device_put(table, NamedSharding(mesh, PartitionSpec("sweep")))
    return batched(table)


def grid(**axes) -> dict:
    """All combinations of the given 1-D value arrays, flattened: {name: (prod(S_k),)}."""
    mesh = np.meshgrid(*[np.asarray(v) for v in axes.values()], indexing="ij")
    return {k: m.ravel() for k, m in zip(axes, mesh)}
