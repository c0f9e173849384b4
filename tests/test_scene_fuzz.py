"""Property-based fuzzing of the scene input (hypothesis): random mutations of every bundled
scene (types, signs, zero, NaN, inf, list lengths, missing and unknown keys) either are
refused with a SceneError / SceneFormatError that names a field, or the scene prepares and
runs one chunk.  Nothing else may escape.  The default suite runs a bounded number of
examples (``FUZZ_VALIDATE``, ``FUZZ_RUN``); ``-m slow`` runs more.  Every one of the
validate property's mutations was checked exhaustively (docs/runs.md)."""
import copy
import math

import jax.numpy as jnp
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from quanta_jax.driver.prepare import prepare
from quanta_jax.driver.run import make_chunk
from quanta_jax.scenes.cases import case_names, load_case
from quanta_jax.scenes.model import Scene, SceneFormatError
from quanta_jax.scenes.validate import SceneError, validate

FUZZ_VALIDATE, FUZZ_RUN = 1000, 2
CASES = {name: load_case(name).to_dict() for name in case_names()}
# the cheapest scenes to prepare and run (the others cost 10-40 s of compiling each)
RUNNABLE = ["two_disc_impact", "poiseuille", "sod_shock_tube"]


def _leaves(x, path=()):
    """Every path into the scene dict: tables' keys, list entries, and the lists."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield path + (k,)
            yield from _leaves(v, path + (k,))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield path + (i,)
            yield from _leaves(v, path + (i,))


def _mutations(value):
    out = ["0.04", True, math.nan, math.inf, -math.inf, 0, -1, 1e30, [], {"x": 1}, "delete",
           "unknown key"]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        out += [-value, 2 * value, 0.5 * value, str(value)]
    if isinstance(value, list):
        out += ["drop last", "append", [value]]
    if isinstance(value, str):
        out += [value + "x", value.upper(), ""]
    return out


def _mutate(data, path, how):
    data = copy.deepcopy(data)
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    key, value = path[-1], parent[path[-1]]
    if how == "delete":
        del parent[key]
    elif how == "unknown key":
        if isinstance(value, dict):
            value["colour"] = "red"
        else:
            parent[key] = value
    elif how == "drop last":
        parent[key] = value[:-1]
    elif how == "append":
        parent[key] = value + [value[-1] if value else 0.0]
    else:
        parent[key] = how
    return data


@st.composite
def mutated_scene(draw, names):
    name = draw(st.sampled_from(names))
    data = CASES[name]
    path = draw(st.sampled_from(list(_leaves(data))))
    how = draw(st.sampled_from(_mutations(_at(data, path))))
    return name, path, how, _mutate(data, path, how)


def _load_and_validate(data):
    """The scene, or None where it was refused with a message that names a field."""
    try:
        scene = Scene.from_dict(data)
        validate(scene)
    except SceneError as err:
        assert err.problems and all(f and m for f, m in err.problems), err
        return None
    except SceneFormatError as err:
        assert ":" in str(err), err
        return None
    return scene


@settings(max_examples=FUZZ_VALIDATE, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.filter_too_much])
@given(mutated_scene(list(CASES)))
def test_every_mutation_is_refused_by_name_or_validates(case):
    _load_and_validate(case[3])


def _prepare_and_run_one_chunk(data):
    scene = _load_and_validate(data)
    assume(scene is not None)  # this tier is for the mutations that validate
    _run_one_chunk(scene)


def _run_one_chunk(scene):
    sim = prepare(scene.with_numerics(max_chunk_steps=2))
    chunk = make_chunk(sim)
    steps = None if sim.chunk_counts is None else jnp.int32(sim.chunk_counts[0])
    state, _ = chunk(sim.state, sim.nbrs, sim.params, steps)
    assert int(state.step) == sim.steps_in_chunk(1)


# derandomized: the default suite runs the same few examples every time (a random draw of
# this costly tier would make CI a lottery); the slow tier below draws afresh
@settings(max_examples=FUZZ_RUN, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.filter_too_much])
@given(mutated_scene(RUNNABLE))
def test_mutations_that_validate_prepare_and_run_a_chunk(case):
    _prepare_and_run_one_chunk(case[3])


@pytest.mark.slow
@settings(max_examples=60, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.filter_too_much])
@given(mutated_scene(list(CASES)))
def test_mutations_of_every_scene_prepare_and_run_a_chunk(case):
    _prepare_and_run_one_chunk(case[3])


def sweep(run_sample: int = 0, seed: int = 0) -> int:
    """Every mutation of every bundled scene through load and validate; with ``run_sample``,
    that many random ones that validate are also prepared and run a chunk.  Prints each
    escape (exception type, where, which mutation) and returns their number."""
    import random
    import time
    import traceback

    jobs = [(name, path, how) for name, data in CASES.items() for path in _leaves(data)
            for how in _mutations(_at(data, path))]
    escapes, valid, t0 = 0, [], time.perf_counter()
    for name, path, how in jobs:
        data = _mutate(CASES[name], path, how)
        try:
            scene = _load_and_validate(data)
            if scene is not None:
                valid.append(scene)
        except Exception as err:  # noqa: BLE001 (the point is to see anything escape)
            escapes += 1
            where = traceback.extract_tb(err.__traceback__)[-1]
            print(f"escape: {type(err).__name__} at {where.filename}:{where.lineno} from "
                  f"{name} {path} -> {how!r}: {err}")
    print(f"{len(jobs)} mutations validated in {time.perf_counter() - t0:.0f} s, "
          f"{len(valid)} valid, {escapes} escapes")
    sample = random.Random(seed).sample(valid, min(run_sample, len(valid)))
    for scene in sample:
        try:
            _run_one_chunk(scene)
        except Exception as err:  # noqa: BLE001
            escapes += 1
            print(f"escape on running {scene.name}: {type(err).__name__}: {err}")
    if sample:
        print(f"{len(sample)} valid mutations prepared and run a chunk; {escapes} escapes in all")
    return escapes


def _at(data, path):
    for k in path:
        data = data[k]
    return data


if __name__ == "__main__":  # python -m tests.test_scene_fuzz [RUN_SAMPLE]
    import sys

    sys.exit(1 if sweep(int(sys.argv[1]) if len(sys.argv) > 1 else 0) else 0)
