"""Disc validations, coarse tier (the full tier: ``quanta validate NAME``), and the
effect pruning of disc scenes."""
import dataclasses

import jax

from quanta_jax.driver.prepare import prepare
from quanta_jax.validation.cantilever import cantilever_scene, measure_cantilever
from quanta_jax.validation.impact import measure_impact
from tests.test_effect_pruning import traced_scopes


def test_cantilever_coarse_within_1_percent_of_beam_theory():
    """67 x 2 discs of 3 mm, float32 (full tier 201 x 6: +0.14 %)."""
    m = measure_cantilever(rows=2, precision="float32")
    assert abs(m["error"]) < 0.01, f"tip deflection error {100 * m['error']:.3f} %"


def test_two_disc_impact_restitution_and_duration():
    """Linear spring-dashpot, 400 steps per contact, float32: within 1 % of the analytical
    restitution coefficient and contact time for e = 0.9, 0.5, 0.1."""
    for e in (0.9, 0.5, 0.1):
        m = measure_impact(e, 400, "float32")
        assert abs(m["restitution"] / e - 1) < 0.01, m
        assert abs(m["duration"] / m["duration_exact"] - 1) < 0.01, m


def test_bond_only_scene_traces_no_contact_or_fluid_code():
    sim = prepare(cantilever_scene(rows=2))
    assert sim.nbrs is None  # no contacts: no neighbour list at all
    scopes = traced_scopes(sim)
    assert {"parallel_bonds", "point_loads", "viscous_damping"} <= scopes
    for absent in ("linear_contact", "contact_dashpots", "local_damping", "pressure",
                   "continuity", "kernel", "body_force"):
        assert absent not in scopes


def test_fluid_scene_traces_no_disc_code(tank_scene):
    scopes = traced_scopes(prepare(tank_scene))
    for absent in ("parallel_bonds", "contact_bonds", "linear_contact", "local_damping"):
        assert absent not in scopes


def test_contact_scene_pays_for_dashpots_only_when_listed():
    from quanta_jax.validation.impact import impact_scene

    with jax.enable_x64(True):
        sc = impact_scene(0.5)
        assert "contact_dashpots" in traced_scopes(prepare(sc))
        lean = sc.replace(effects=("linear_contact",), solids=(
            dataclasses.replace(sc.solids[0], normal_damping=0.0),))
        assert "contact_dashpots" not in traced_scopes(prepare(lean))
