"""vmap sweeps over parameter leaves equal one-by-one evaluation; the sharded sweep (4 CPU
devices) equals the unsharded one."""
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from quanta_jax.core.discs import DiscKind
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.sweep import grid, set_leaf, sweeper
from quanta_jax.validation.energy import bar_scene

SWEEP_SCRIPT = textwrap.dedent('''
    import os, sys
    os.environ["XLA_FLAGS"] = "--xla_force_host_platform_device_count=4"
    import jax, numpy as np
    sys.path.insert(0, {root!r})
    from tests.test_sweep import tip_measure
    from quanta_jax.lab.sweep import sweep
    measure, params = tip_measure()
    values = {{"bond_modulus": np.linspace(50e9, 90e9, 8)}}
    assert jax.device_count() == 4
    a = np.asarray(sweep(measure, params, values))
    b = sweep(measure, params, values, devices=jax.devices())
    assert len(b.sharding.device_set) == 4
    np.testing.assert_allclose(a, np.asarray(b), rtol=1e-6)
    print("SHARDED_OK", a.tolist())
''')


def tip_measure(steps=300):
    """A clamped bonded bar pushed sideways at its end by a point load: tip displacement
    after ``steps`` steps (a rollout measurement, no neighbour list)."""
    from quanta_jax.scenes.model import DiscGroup, PointLoad

    sc = bar_scene()
    clamp = DiscGroup("clamp", "rock", kind="fixed", packing="square",
                      box=((-2e-3, 0.0), (0.0, 4e-3)), radius=1e-3)
    sc = sc.replace(discs=sc.discs + (clamp,), effects=("parallel_bonds", "point_loads"),
                    loads=(PointLoad("tip", "bar", force=(0.0, -100.0),
                                     region=((0.038, 0.0), (0.04, 0.004))),))
    sim = prepare(sc)
    tip = jnp.asarray((np.asarray(sim.state.r0[:, 0]) > 0.038)
                      & (np.asarray(sim.state.kind) == DiscKind.FREE))

    def measure(p):
        s = sim.init(sim.state, None, p)
        s, _ = jax.lax.scan(lambda c, _: (sim.step(c, None, p)[0], None), s, None,
                            length=steps)
        return jnp.sum(jnp.where(tip, s.u[:, 1], 0.0))

    return measure, sim.params


def test_vmap_sweep_equals_one_by_one():
    measure, params = tip_measure()
    run = sweeper(measure, params, ["bond_modulus"])
    one = jax.jit(measure)
    for values in (np.linspace(50e9, 90e9, 4), np.linspace(20e9, 40e9, 4)):
        swept = np.asarray(run({"bond_modulus": values}))
        singles = [float(one(set_leaf(params, "bond_modulus", v))) for v in values]
        np.testing.assert_allclose(swept, singles, rtol=1e-5)
        assert np.all(np.diff(swept) > 0)  # stiffer bar, smaller (less negative) deflection
    with pytest.raises(KeyError, match="sweeps \\['bond_modulus'\\]"):
        run({"bond_stiffness_ratio": values})


def test_grid_and_leaf_names():
    g = grid(bond_modulus=[1.0, 2.0], bond_stiffness_ratio=[1.0, 2.0, 3.0])
    assert len(g["bond_modulus"]) == 6 and g["bond_stiffness_ratio"].tolist()[:3] == [1, 2, 3]
    _, params = tip_measure()
    assert float(set_leaf(params, "bond_modulus[0]", 5.0).bond_modulus[0]) == 5.0
    with pytest.raises(KeyError, match="no parameter 'bond_modulu'"):
        set_leaf(params, "bond_modulu", 1.0)


def test_sharded_sweep_on_four_cpu_devices_equals_unsharded():
    import pathlib

    root = str(pathlib.Path(__file__).resolve().parents[1])
    r = subprocess.run([sys.executable, "-c", SWEEP_SCRIPT.format(root=root)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "SHARDED_OK" in r.stdout
