"""Checkpoint and resume: a run killed with SIGKILL (a subprocess that kills itself just
after writing a frame, before that frame's checkpoint) and resumed with
``run(..., resume=True)`` ends bit for bit as the same run uninterrupted (CPU, float32):
every frame's every array, the time and the step.  Fluid (default suite); discs through a
neighbour reallocation, with contact history, and a coupled scene (``-m slow``)."""
import dataclasses
import subprocess
import sys

import h5py
import numpy as np
import pytest

import quanta_jax as q
from quanta_jax.io.hdf5 import OutputError
from quanta_jax.scenes.cases import load_case
from quanta_jax.scenes.model import Scene
from tests.conftest import small_tank
from tests.test_disc_neighbour_overflow import pile_scene

KILLER = """
import os, signal, sys
from quanta_jax.io.hdf5 import RunWriter
write = RunWriter.write_frame
def write_then_die(self, frame):
    write(self, frame)
    if len(self.frames) == {frame} + 1:  # frame {frame} is on disk, its checkpoint is not
        os.kill(os.getpid(), signal.SIGKILL)
RunWriter.write_frame = write_then_die
from quanta_jax.cli import main
sys.exit(main(["run", {toml!r}, "--out", {out!r}, "--no-progress"]))
"""


def _frames(path) -> dict:
    with h5py.File(path, "r") as f:
        return {k: ({n: g[n][()] for n in g}, dict(g.attrs))
                for k, g in ((k, f["frames"][k]) for k in sorted(f["frames"]))}


def _killed_then_resumed(tmp_path, scene, kill_at_frame):
    toml = tmp_path / "scene.toml"
    toml.write_text(scene.to_toml())
    scene = Scene.load(toml)
    ref = tmp_path / "uninterrupted.h5"
    q.run(scene, out=ref, progress=False, log=None)
    out = tmp_path / "killed.h5"
    proc = subprocess.run([sys.executable, "-c", KILLER.format(
        frame=kill_at_frame, toml=str(toml), out=str(out))],
        capture_output=True, text=True, timeout=900)
    assert proc.returncode == -9, proc.stderr
    killed = q.load(out)
    assert killed.status == "running" and len(killed.t) == kill_at_frame + 1
    logs = []
    res = q.run(scene, out=out, resume=True, progress=False, log=logs.append)
    assert any("resumed at" in line for line in logs), logs
    assert res.log["steps"] == q.load(ref).log["steps"]
    a, b = _frames(ref), _frames(out)
    assert list(a) == list(b)
    for k in a:
        assert a[k][1] == b[k][1], k  # t, step, energy terms
        assert a[k][0].keys() == b[k][0].keys()
        for name in a[k][0]:
            assert np.array_equal(a[k][0][name], b[k][0][name], equal_nan=True), (k, name)
    assert q.load(out).status == "finished"
    return res


def test_a_killed_fluid_run_resumes_bit_identical(tmp_path):
    tank = small_tank(t_end=0.2, output_every=0.05)  # a collapsing column: lists rebuild
    column = dataclasses.replace(tank.groups[0], box=((0.0, 0.0), (0.4, 0.5)))
    _killed_then_resumed(tmp_path, tank.replace(groups=(column, tank.groups[1])),
                         kill_at_frame=2)


@pytest.mark.slow
def test_a_killed_disc_run_resumes_bit_identical_after_a_reallocation(tmp_path):
    res = _killed_then_resumed(tmp_path, pile_scene(1.0).with_numerics(precision="float32"),
                               kill_at_frame=4)
    assert np.asarray(res.state.contacts.shear).any()  # friction history carried over


@pytest.mark.slow
def test_a_killed_coupled_run_resumes_bit_identical(tmp_path):
    scene = load_case("floating_cylinder").with_numerics(t_end=0.2, output_every=0.04)
    _killed_then_resumed(tmp_path, scene, kill_at_frame=2)


def test_resume_refuses_a_finished_run_and_another_scene(tmp_path):
    out = tmp_path / "done.h5"
    scene = small_tank(t_end=0.05, output_every=0.05)
    q.run(scene, out=out, progress=False, log=None)
    with pytest.raises(OutputError, match="that run finished; nothing to resume"):
        q.run(scene, out=out, resume=True, progress=False, log=None)
    with h5py.File(out, "a") as f:
        f.attrs["status"] = "running"
    with pytest.raises(OutputError, match=r"another scene .* differing in numerics"):
        q.run(scene.with_numerics(t_end=0.1), out=out, resume=True, progress=False, log=None)
    assert q.load(out).t.size == 2  # untouched
