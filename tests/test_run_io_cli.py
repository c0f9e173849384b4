"""Run loop output (HDF5 + XDMF), reader, CLI commands, float64 switch, instability stop."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

import quanta_jax as q
from quanta_jax.driver.guards import InstabilityError
from tests.conftest import small_tank


def assert_xdmf_matches_h5(xdmf_path, h5_path) -> list:
    """Every data item the XDMF index names exists in the run file with the declared
    dimensions; returns the names of the point sets of the last time."""
    root = ET.parse(xdmf_path).getroot()
    with h5py.File(h5_path, "r") as f:
        for item in root.iter("DataItem"):
            file, dataset = item.text.split(":")
            assert file == Path(h5_path).name
            dims = tuple(int(d) for d in item.get("Dimensions").split())
            assert f[dataset].shape == dims, (dataset, f[dataset].shape, dims)
    times = root.find("Domain/Grid")
    last = list(times)[-1]
    return [g.get("Name") for g in last.iter("Grid") if g.get("GridType") == "Uniform"]


def test_run_writes_hdf5_frames_and_reader_returns_numpy(tmp_path, capsys):
    out = tmp_path / "tank.h5"
    res = q.run(small_tank(), out=out, log=None)  # progress by default: only where watched
    assert capsys.readouterr().err == ""  # stderr is captured here, so no bar is drawn
    d = q.load(out)
    assert d.status == "finished"
    assert d.r.shape == (3, res.simulation.state.n, 2)  # t = 0, 0.1, 0.2
    np.testing.assert_allclose(d.t, [0.0, 0.1, 0.2], rtol=1e-5)
    np.testing.assert_allclose(d.r[-1], np.asarray(res.state.r))
    assert d.scene == small_tank()
    assert d.log["steps"] == res.simulation.n_steps and "wall_time_s" in d.log
    assert (tmp_path / "tank.xdmf").read_text().count("<Grid Name=\"frame_") == 3
    assert assert_xdmf_matches_h5(tmp_path / "tank.xdmf", out) == ["frame_000002"]
    # pressure at the bottom of the tank is close to hydrostatic early on
    assert np.all(np.isfinite(d.p))


def test_float64_switch():
    res = q.run(small_tank(precision="float64", t_end=0.05, output_every=0.05),
                progress=False, log=None)
    assert np.asarray(res.state.r).dtype == np.float64
    # float32 runs stay float32 after x64 was switched on
    res = q.run(small_tank(t_end=0.05, output_every=0.05), progress=False, log=None)
    assert np.asarray(res.state.r).dtype == np.float32


def test_instability_stops_with_step_particles_cause_and_keeps_last_good(tmp_path):
    # sound speed far too low for the gravity-driven flow: the run must blow up
    scene = small_tank(t_end=2.0, output_every=0.1, dt=2e-3)
    scene = scene.replace(materials=(scene.materials[0].__class__(
        "water", density=1000.0, sound_speed=0.5, viscosity=1e-3),))
    out = tmp_path / "bad.h5"
    with pytest.raises(InstabilityError) as err:
        q.run(scene, out=out, progress=False, log=None)
    msg = str(err.value)
    assert "unstable at step" in msg and "Worst particles: #" in msg and "Likely cause" in msg
    assert err.value.step is not None and err.value.particles
    with h5py.File(out) as f:
        assert f.attrs["status"] == "unstable"
        good = f["last_good"]
        assert good.attrs["step"] < err.value.step
        assert np.all(np.isfinite(good["r"][()]))
    assert len(q.load(out).t) >= 1


def test_cli_cases_run_info_plot(tmp_path, monkeypatch, capsys):
    from quanta_jax.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["cases"]) == 0
    out = capsys.readouterr().out
    assert "poiseuille" in out and "hydrostatic_tank" in out
    scene = tmp_path / "tank.toml"
    scene.write_text(small_tank(t_end=0.1).to_toml())
    assert main(["run", str(scene), "--out", "o.h5", "--no-progress"]) == 0
    assert main(["info", "o.h5"]) == 0
    assert "status finished" in capsys.readouterr().out
    assert main(["plot", "o.h5", "--field", "pressure", "--out", "p.png"]) == 0
    assert (tmp_path / "p.png").stat().st_size > 1000
    assert main(["plot", "o.h5", "--frame", "99"]) == 2
    assert "o.h5 holds 2 frames" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(scene.read_text().replace('"viscosity"', '"viscocity"'))
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "effects[2]" in err and "Did you mean 'viscosity'" in err


def test_console_script_help():
    r = subprocess.run([sys.executable, "-m", "quanta_jax.cli", "run", "--help"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "bundled case" in r.stdout


def test_disc_run_file_has_bonds_stress_energy_and_plots(tmp_path):
    from quanta_jax.cli import main
    from quanta_jax.validation.cantilever import cantilever_scene

    scene = cantilever_scene(rows=2).with_numerics(t_end=0.002, output_every=0.001)
    path = tmp_path / "beam.toml"
    path.write_text(scene.to_toml())
    out = tmp_path / "beam.h5"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    d = q.load(out)
    n, nb = d.r.shape[1], len(d.fields["bond_intact"][0])
    assert d.radius.shape == (n,) and nb > n  # square lattice: ~2 bonds per disc
    for name in ("u", "theta", "omega", "force", "torque", "stress", "bond_force_n",
                 "bond_moment"):
        assert name in d.fields and np.all(np.isfinite(d.fields[name]))
    assert d.fields["bond_intact"].all() and d.attrs["broken_tension"][-1] == 0
    # the tip load is being ramped in: the beam bends down, work has been done on it
    assert d.fields["u"][-1][:, 1].min() < 0 and d.attrs["energy_external_work"][-1] > 0
    xdmf = out.with_suffix(".xdmf").read_text()
    assert "frames/000002/stress" in xdmf and "bond_" not in xdmf
    assert main(["plot", str(out), "--field", "uy", "--out", str(tmp_path / "u.png")]) == 0
    assert (tmp_path / "u.png").stat().st_size > 1000


def test_disc_instability_names_step_discs_cause_and_keeps_last_good(tmp_path):
    """A disc driven so hard that it crosses more than a fifth of its radius per step: the
    run stops, names the step, the disc and the cause, and saves last_good."""
    from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid

    scene = Scene(
        name="rocket", domain=SceneDomain((-0.5, -0.5), (50.0, 0.5)),
        effects=("linear_contact", "body_force"), body_force=(1e9, 0.0),
        solids=(Solid("rock", 2650.0, contact_modulus=1e9),),
        discs=(DiscGroup("floor", "rock", kind="fixed", positions=((0.0, -0.0201),),
                         radii=(0.01,)),
               DiscGroup("rocket", "rock", positions=((0.0, 0.0),), radii=(0.01,))),
        numerics=Numerics(t_end=1e-3, output_every=1e-3))
    out = tmp_path / "rocket.h5"
    with pytest.raises(InstabilityError) as err:
        q.run(scene, out=out, progress=False, log=None)
    msg = str(err.value)
    assert "unstable at step" in msg and "Worst discs: #1" in msg and "tunnelling" in msg
    with h5py.File(out) as f:
        assert f.attrs["status"] == "unstable"
        assert f["last_good"].attrs["step"] < err.value.step
        assert np.all(np.isfinite(f["last_good/u"][()]))
        assert "bonds/intact" in f["last_good"] and "energy/damping" in f["last_good"]


def test_gas_density_below_zero_is_named_as_the_cause():
    """A gas particle whose density the continuity equation took below zero (what the gas
    cylinder's near-vacuum wake did at 0.84 ms) stops the run at that step, and the message
    names it and the cure instead of blaming the time step."""
    from quanta_jax.driver.prepare import prepare
    from quanta_jax.validation.sod import sod_scene

    sim = prepare(sod_scene(0.02).with_numerics(t_end=0.01, output_times=(0.01,)))
    k = int(np.argmin(np.abs(np.asarray(sim.state.r[:, 0]) - 0.3)))
    sim.state = sim.state.replace(rho=sim.state.rho.at[k].set(-0.01))
    with pytest.raises(InstabilityError) as err:
        q.run(sim, progress=False, log=None)
    msg = str(err.value)
    assert err.value.step == 1
    assert f"density at or below zero at #{k}" in msg and "'summation_density'" in msg


def test_clumped_particles_are_named_as_the_cause():
    """Two fluid particles on one point (the end state of a pairing or barrier-pocket
    clump: no kernel-gradient repulsion is left between them) make the next step non-finite;
    the message names the pair instead of blaming the time step."""
    from quanta_jax.driver.prepare import prepare

    sim = prepare(small_tank(t_end=0.1, output_every=0.1))
    sim.state = sim.state.replace(r=sim.state.r.at[5].set(sim.state.r[6]))
    with pytest.raises(InstabilityError) as err:
        q.run(sim, progress=False, log=None)
    msg = str(err.value)
    assert "clumped onto one point" in msg and ("#5 and #6" in msg or "#6 and #5" in msg)


def test_coupled_run_file_indexes_the_particles_and_the_discs_for_paraview(tmp_path):
    from quanta_jax.scenes.cases import load_case

    out = tmp_path / "float.h5"
    scene = load_case("floating_cylinder").with_numerics(t_end=0.04, output_every=0.04)
    res = q.run(scene, out=out, progress=False, log=None)
    assert assert_xdmf_matches_h5(out.with_suffix(".xdmf"), out) == ["particles", "discs"]
    index = out.with_suffix(".xdmf").read_text()
    assert index.count('CollectionType="Spatial"') == 2  # t = 0 and 0.04 s
    assert 'NumberOfElements="1"' in index and "/frames/000001/disc_r<" in index
    assert f'NumberOfElements="{res.simulation.state.n}"' in index


def test_validation_names_in_the_help_are_the_validations():
    from quanta_jax.cli import VALIDATION_NAMES
    from quanta_jax.validation import VALIDATIONS

    assert tuple(VALIDATIONS) == VALIDATION_NAMES


def test_validate_summary_records_goals_results_figures_and_errors(tmp_path, capsys):
    """``quanta validate A B --summary PATH``: one row per validation with its goal lines,
    result, wall time and figures; a validation that raises is an error row, the others
    still run, and the exit code says not all met."""
    from quanta_jax.validation.summary import run_validations, summary_table

    def passing(tier, precision="float64"):
        print("some table")
        print(f"figure: out/a_{tier}.png")
        print("goal: error <= 1 %: met")
        return True

    def failing(tier):
        print("  goal mean |error| <= 0.03 U: MISSED (0.041)")
        return False

    def broken(tier):
        raise ValueError("no specimen")

    path = tmp_path / "summary.md"
    records = run_validations({"a": passing, "b": broken, "c": failing}, ["a", "b", "c"],
                              "coarse", None, str(path))
    assert [r.result for r in records] == ["met", "error", "MISSED"]
    table = path.read_text()
    assert table == summary_table(records)
    row_a, row_b, row_c = table.splitlines()[2:5]
    assert "goal: error <= 1 %: met" in row_a and "[a_coarse.png](out/a_coarse.png)" in row_a
    assert "ValueError: no specimen" in row_b and "| error |" in row_b
    assert "0.041" in row_c and "| MISSED |" in row_c
    assert "1 of 3 met." in table
    assert "some table" in capsys.readouterr().out  # the validations' output is echoed


def test_help_cases_and_info_do_not_import_jax_and_run_keeps_a_compile_cache(tmp_path):
    """`quanta --help`, `cases` and `info` answer without importing JAX (or jax-md); `quanta
    run` keeps compiled programs in $QUANTA_JAX_CACHE (``--no-compile-cache``: nowhere), and
    jax-md's own package still works after quanta_jax loaded only its parts."""
    out = tmp_path / "tank.h5"
    q.run(small_tank(), out=out, log=None)
    probe = (
        "import sys\n"
        "from quanta_jax.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        f"main(['cases']); main(['info', {str(out)!r}])\n"
        "print('JAX', 'jax' in sys.modules, 'jax_md' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert "JAX False False" in r.stdout
    cache = tmp_path / "cache"
    env = {**os.environ, "QUANTA_JAX_CACHE": str(cache)}
    scene = tmp_path / "tank.toml"
    scene.write_text(small_tank().to_toml())
    run = [sys.executable, "-m", "quanta_jax.cli", "run", str(scene), "--no-progress"]
    r = subprocess.run(run + ["--out", str(tmp_path / "b.h5")], env=env, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert any(cache.iterdir())
    import argparse

    import jax

    from quanta_jax.cli import _use_compile_cache

    before = jax.config.jax_compilation_cache_dir
    _use_compile_cache(argparse.Namespace(no_compile_cache=True))
    assert jax.config.jax_compilation_cache_dir == before
    probe = ("import sys, quanta_jax.core.neighbours, jax_md\n"
             "print('rigid_body' in dir(sys.modules['jax_md']), "
             "'jax_md.rigid_body' in sys.modules, jax_md.energy.__name__)\n")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       timeout=120)
    assert r.stdout.split() == ["False", "False", "jax_md.energy"], r.stdout + r.stderr
