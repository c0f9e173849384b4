"""The run file is checked and held before any compute (``io.hdf5.claim_output``): a folder
or an unwritable place is refused with the fix, a file another process is writing is refused
and left untouched, an earlier run's file is moved aside, never lost; SIGINT and SIGTERM end
a run cleanly."""
import os
import signal
import subprocess
import sys

import h5py
import pytest

import quanta_jax as q
from quanta_jax.io.checkpoint import read_checkpoint
from quanta_jax.io.hdf5 import OutputError, claim_output
from tests.conftest import small_tank


def test_a_folder_or_an_unwritable_place_is_refused_before_compute(tmp_path, capsys,
                                                                    monkeypatch):
    from quanta_jax.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["run", "poiseuille", "--t-end", "0", "--no-progress"]) == 2
    assert "numerics.t_end" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # a bad scene never touches the output

    with pytest.raises(OutputError, match="is a folder: name a file"):
        claim_output(tmp_path)
    with pytest.raises(OutputError, match="cannot create or write it"):
        claim_output("/proc/quanta_run.h5")
    assert main(["run", "poiseuille", "--out", str(tmp_path), "--no-progress"]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_a_file_in_use_by_another_process_is_refused_and_not_truncated(tmp_path):
    out = tmp_path / "busy.h5"
    claim = claim_output(out)  # this process is "the first run"
    os.write(claim.lock, b"frames of the first run")
    second = subprocess.run([sys.executable, "-m", "quanta_jax.cli", "run", "poiseuille",
                             "--out", str(out), "--no-progress"],
                            capture_output=True, text=True, timeout=300)
    assert second.returncode == 2
    assert "being written by another run" in second.stderr
    assert "Traceback" not in second.stderr
    assert out.read_bytes() == b"frames of the first run"
    assert not (tmp_path / "busy.1.h5").exists()
    claim.release()


def test_an_earlier_run_is_moved_aside_with_its_index(tmp_path):
    out = tmp_path / "tank.h5"
    q.run(small_tank(t_end=0.05, output_every=0.05), out=out, progress=False, log=None)
    first = q.load(out).log["wall_time_s"]
    claim = claim_output(out)  # what the next run on the same --out does first
    aside = tmp_path / "tank.1.h5"
    assert claim.moved == aside and out.stat().st_size == 0
    assert q.load(aside).log["wall_time_s"] == first  # the first run, intact
    index = (tmp_path / "tank.1.xdmf").read_text()
    assert ">tank.1.h5:/frames/" in index and ">tank.h5:/" not in index
    claim.release(remove_if_empty=True)
    assert not out.exists()
    os.rename(aside, out)
    claim = claim_output(out, overwrite=True)
    assert claim.moved is None and not aside.exists()
    claim.release()


def _signalled_run(tmp_path, signum, wait_for):
    """``quanta run`` in a subprocess, sent ``signum`` once its output shows ``wait_for``;
    returns (return code, stderr, the run file read back)."""
    out = tmp_path / "stopped.h5"
    proc = subprocess.Popen([sys.executable, "-X", "faulthandler", "-m", "quanta_jax.cli",
                             "run", "poiseuille", "--t-end", "1000", "--out", str(out),
                             "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=os.environ | {"PYTHONUNBUFFERED": "1"})
    while wait_for not in (line := proc.stdout.readline()):
        assert line, proc.communicate(timeout=60)[1]
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=300)
    return proc.returncode, err, q.load(out)


@pytest.mark.parametrize("signum, code", [
    (signal.SIGTERM, 143), pytest.param(signal.SIGINT, 130, marks=pytest.mark.slow)])
def test_a_signal_ends_the_run_cleanly_with_its_frames_on_disk(tmp_path, signum, code):
    rc, err, d = _signalled_run(tmp_path, signum, "steps in")  # set up: compiling or running
    assert rc == code, err
    assert "Traceback" not in err and "keeps the frames written so far" in err
    assert d.status == "interrupted" and signal.Signals(signum).name in d.message
    assert len(d.t) >= 1 and d.log["steps"] >= 0
    assert "--resume" in err  # how to continue, from the checkpoint taken at the stop
    with h5py.File(d.path, "r") as f:
        assert read_checkpoint(f)["step"] == d.log["steps"]


def test_a_signal_during_set_up_leaves_a_valid_file_that_says_so(tmp_path):
    rc, err, d = _signalled_run(tmp_path, signal.SIGTERM, "setting up and compiling")
    assert rc == 143 and "Traceback" not in err, err
    assert d.status == "interrupted" and "before the first frame" in d.message
    assert len(d.t) == 0 and d.scene.name == "poiseuille"
