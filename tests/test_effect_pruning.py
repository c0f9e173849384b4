"""The step is composed at trace time from exactly the scene's effects: an effect the scene
does not list must not appear in the traced program (checked on the jaxpr's name stacks)."""
import jax
import jax.extend  # noqa: F401  (jaxprs_in_params)

from quanta_jax.driver.prepare import prepare


def traced_scopes(sim) -> set:
    jaxpr = jax.make_jaxpr(sim.step)(sim.state, sim.nbrs, sim.params)
    names = set()

    def walk(jx):
        for eqn in jx.eqns:
            names.update(str(eqn.source_info.name_stack).split("/"))
            for sub in jax.extend.core.jaxprs_in_params(eqn.params):
                walk(sub)

    walk(jaxpr.jaxpr)
    return names


def test_viscosity_and_gravity_traced_only_when_listed(tank_scene):
    full = traced_scopes(prepare(tank_scene))
    assert {"viscosity", "body_force", "pressure", "continuity", "adami_walls"} <= full

    lean = tank_scene.replace(effects=("continuity", "pressure", "adami_walls"),
                              body_force=(0.0, 0.0))
    scopes = traced_scopes(prepare(lean))
    assert "viscosity" not in scopes
    assert "body_force" not in scopes
    assert {"pressure", "continuity", "adami_walls"} <= scopes


def test_pruned_program_is_smaller(tank_scene):
    def n_eqns(scene):
        sim = prepare(scene)
        return len(jax.make_jaxpr(sim.step)(sim.state, sim.nbrs, sim.params).jaxpr.eqns)

    lean = tank_scene.replace(effects=("continuity", "pressure", "adami_walls"),
                              body_force=(0.0, 0.0))
    assert n_eqns(lean) < n_eqns(tank_scene)


def test_energy_equation_traced_only_in_gas_scenes(tank_scene):
    """A liquid scene with artificial viscosity carries no internal energy and traces no
    energy stage (its heating terms run under the 'energy_equation' scope); the Sod gas
    scene traces it, with the chosen artificial heat form only."""
    from quanta_jax.validation.sod import sod_scene

    liquid = prepare(tank_scene.replace(
        effects=tank_scene.effects + ("artificial_viscosity",), artificial_viscosity=(0.1, 0.0)))
    assert liquid.state.e is None and liquid.state.de is None
    scopes = traced_scopes(liquid)
    assert "artificial_viscosity" in scopes
    assert not {"energy_equation", "artificial_heat_monaghan1992",
                "artificial_heat_fulk1994"} & scopes

    gas = traced_scopes(prepare(sod_scene(0.02)))
    assert {"energy_equation", "artificial_heat_monaghan1992", "multiphase_pressure"} <= gas
    assert "artificial_heat_fulk1994" not in gas
