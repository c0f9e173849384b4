"""Every notebook runs, cell by cell, in its small smoke setting (QUANTA_SMOKE=1)."""
import pathlib

import nbformat
import pytest

NOTEBOOKS = sorted((pathlib.Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_in_smoke_setting(path, monkeypatch, tmp_path):
    monkeypatch.setenv("QUANTA_SMOKE", "1")
    monkeypatch.chdir(tmp_path)
    nb = nbformat.read(path, as_version=4)
    scope = {}
    for cell in nb.cells:
        if cell.cell_type == "code":
            exec(compile(cell.source, f"{path.name}", "exec"), scope)  # noqa: S102
    if "result" in scope:  # the calibration notebook: the loss went down
        hist = scope["result"].history
        assert hist[-1]["loss"] < hist[0]["loss"]
