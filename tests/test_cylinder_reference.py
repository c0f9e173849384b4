"""The finite-element reference of the viscous-cylinder case (optional scikit-fem stack)."""
import importlib
import json
import sys

import pytest

from quanta_jax.validation import cylinder_reference as ref


def test_missing_optional_stack_names_the_extra(monkeypatch):
    # the package imports without scikit-fem; the solver then says how to install it
    monkeypatch.setitem(sys.modules, "skfem", None)
    module = importlib.reload(ref)
    with pytest.raises(ImportError, match=r"pip install -e \.\[reference\]"):
        module.steady_cylinder_drag(n_circle=8)


def test_coarse_channel_drag_matches_stored_reference():
    pytest.importorskip("skfem")
    pytest.importorskip("triangle")
    stored = json.loads(ref.DATA_FILE.read_text())["channel"]
    res = ref.steady_cylinder_drag(**ref.CHANNEL, nu=stored["settings"]["nu"], n_circle=32)
    # the coarsest mesh is already within 1e-3 of the converged value: 1 % catches a wrong
    # condition or form, not discretisation noise
    assert res["cd"] == pytest.approx(stored["cd_converged"], rel=1e-2)
    assert abs(res["cl"]) < 1e-2
    assert res["wake_length_over_d"] == pytest.approx(stored["wake_length_over_d"], abs=0.05)
