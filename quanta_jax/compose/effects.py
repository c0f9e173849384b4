"""The effect registry: what each effect name in a scene means.

An effect contributes in up to three stages of one rate evaluation (one pair geometry):

* ``fields``: derived per-particle fields, in registry order (the equation of state sets
  ``p``; a wall model then overwrites wall entries of ``p``, ``rho`` and ``v_visc``);
* ``acceleration``: an addition to dv/dt, as pair terms (:class:`PairTerms`) or a
  per-particle array;
* ``density_rate``: pair terms of d rho/dt, evaluated with the velocity predicted half a
  step ahead (see ``quanta_jax.compose.integrators``).

Pair terms of all effects are added pair by pair and scattered once per stage.

The step builder (``quanta_jax.compose.step``) calls exactly the effects a scene lists, each
inside ``jax.named_scope(effect name)``, so an effect a scene does not list is never traced.
Physics modules never look at the scene; only this file binds them to scene data.
"""
from __future__ import annotations

import dataclasses
from typing import Callable, Optional

import jax.numpy as jnp

from quanta_jax.physics.sph import (
    artificial_viscosity,
    continuity,
    multiphase,
    pressure,
    viscosity,
    walls,
)
from quanta_jax.physics.sph.eos import EQUATIONS_OF_STATE


@dataclasses.dataclass
class Context:
    """What an effect sees during one rate evaluation (a trace-time object, not a pytree)."""

    state: object
    params: object
    pairs: object
    w: jnp.ndarray  # kernel value per pair
    dw: jnp.ndarray  # dW/dr per pair
    h: float
    is_fluid: jnp.ndarray
    g: jnp.ndarray  # body acceleration now (zeros without the body_force effect)
    eos: tuple  # EOS name per material
    fields: dict


@dataclasses.dataclass(frozen=True)
class Effect:
    name: str
    summary: str
    fields: Optional[Callable] = None
    acceleration: Optional[Callable] = None
    density_rate: Optional[Callable] = None
    requires: tuple = ()
    wall_model: bool = False
    provides: tuple = ()  # effect names whose requirement this one also satisfies


def material_values(ctx: Context, leaf):
    """Per-particle value of a per-material parameter array."""
    return leaf[ctx.state.material]


def _per_material_eos(ctx: Context, x, direction: int):
    """Apply each material's own EOS (a static choice per material) to ``x``:
    direction 0 maps density to pressure, 1 pressure to density."""
    P, mat = ctx.params, ctx.state.material
    args = (P.rest_density[mat], P.sound_speed[mat], P.tait_gamma[mat],
            P.background_pressure[mat])
    names = sorted(set(ctx.eos))
    if len(names) == 1:
        return EQUATIONS_OF_STATE[names[0]][direction](x, *args)
    eos_id = jnp.array([names.index(e) for e in ctx.eos])[mat]
    out = jnp.zeros_like(x)
    for k, name in enumerate(names):
        out = jnp.where(eos_id == k, EQUATIONS_OF_STATE[name][direction](x, *args), out)
    return out


def equation_of_state(ctx: Context, rho):
    """Pressure from density, per material."""
    return _per_material_eos(ctx, rho, 0)


def inverse_equation_of_state(ctx: Context, p):
    """Density from pressure, per material (wall models that extrapolate pressure)."""
    return _per_material_eos(ctx, p, 1)


def _pressure_fields(ctx):
    return {"p": equation_of_state(ctx, ctx.state.rho)}


def _pressure_acceleration(ctx):
    f = ctx.fields
    return pressure.pressure_acceleration(ctx.pairs, ctx.dw, f["p"], f["rho"], ctx.state.mass)


def _continuity_density_rate(ctx, v):
    return continuity.continuity_density_rate(ctx.pairs, ctx.dw, v, ctx.state.mass)


def _viscous_acceleration(ctx):
    f, s = ctx.fields, ctx.state
    nu = material_values(ctx, ctx.params.kinematic_viscosity)
    return viscosity.laminar_viscous_acceleration(ctx.pairs, ctx.dw, ctx.h, f["v_visc"],
                                                  f["rho"], s.mass, nu)


def _artificial_viscous_acceleration(ctx):
    f, s, P = ctx.fields, ctx.state, ctx.params
    c = material_values(ctx, P.sound_speed)
    return artificial_viscosity.artificial_viscous_acceleration(
        ctx.pairs, ctx.dw, ctx.h, s.v, f["rho"], s.mass, c, P.av_alpha, P.av_beta)


def _body_force_acceleration(ctx):
    return jnp.broadcast_to(ctx.g, ctx.state.v.shape)


def _adami_fields(ctx):
    f, s = ctx.fields, ctx.state
    p_wall, v_noslip, _ = walls.adami_wall_fields(ctx.pairs, ctx.w, ctx.is_fluid, f["p"],
                                                  s.rho, s.v, ctx.g)
    fluid = ctx.is_fluid
    return {
        "p": jnp.where(fluid, f["p"], p_wall),
        "rho": jnp.where(fluid, f["rho"], inverse_equation_of_state(ctx, p_wall)),
        "v_visc": jnp.where(fluid[:, None], f["v_visc"], v_noslip),
    }


# -- multi-fluid (Colagrossi & Landrini 2003 volume form; physics.sph.multiphase) --------
# The single-fluid effect each multi-fluid effect replaces (scene validation uses this).
MULTIPHASE_FORMS = {"pressure": "multiphase_pressure", "continuity": "multiphase_continuity"}


def _multiphase_pair_volumes(ctx):
    """(V_i, V_j) per pair, a wall seen through its fluid partner's material; computed once
    per rate evaluation and shared by both multi-fluid effects."""
    if "pair_volumes" not in ctx.fields:
        s, f, rho0 = ctx.state, ctx.fields, ctx.params.rest_density
        # volume of every particle at its pressure as each material k would have it
        by_material = jnp.stack([
            s.mass / rho0[s.material] * rho0[k] / inverse_equation_of_state(
                dataclasses.replace(ctx, state=s.replace(material=jnp.full_like(s.material, k))),
                f["p"])
            for k in range(len(ctx.eos))], axis=1)
        wall, partner = multiphase.wall_seen_by_fluid(ctx.pairs, ctx.is_fluid)
        wall_volume = by_material[jnp.maximum(wall, 0), s.material[partner]]
        ctx.fields["pair_volumes"] = multiphase.pair_volumes(ctx.pairs, s.mass, f["rho"], wall,
                                                             wall_volume)
    return ctx.fields["pair_volumes"]


def _multiphase_continuity_density_rate(ctx, v):
    return multiphase.volume_continuity_density_rate(ctx.pairs, ctx.dw, v, ctx.fields["rho"],
                                                     *_multiphase_pair_volumes(ctx))


def _multiphase_pressure_acceleration(ctx):
    f = ctx.fields
    return multiphase.volume_pressure_acceleration(ctx.pairs, ctx.dw, f["p"], f["rho"],
                                                   *_multiphase_pair_volumes(ctx))


# Registry order is the order of the fields stage.
EFFECTS: dict[str, Effect] = {e.name: e for e in (
    Effect("continuity", "continuity density rate (Libersky & Petschek 1991)",
           density_rate=_continuity_density_rate),
    Effect("pressure", "equation of state and symmetric pressure gradient (Monaghan 1992)",
           fields=_pressure_fields, acceleration=_pressure_acceleration),
    Effect("multiphase_continuity", "continuity in the volume form, for several fluids "
           "(Colagrossi & Landrini 2003)", density_rate=_multiphase_continuity_density_rate),
    Effect("multiphase_pressure", "per-material EOS and volume-form pressure gradient, for "
           "several fluids (Colagrossi & Landrini 2003)", fields=_pressure_fields,
           acceleration=_multiphase_pressure_acceleration, provides=("pressure",)),
    Effect("viscosity", "laminar viscosity (Morris, Fox & Zhu 1997)",
           acceleration=_viscous_acceleration),
    Effect("artificial_viscosity", "artificial viscosity, alpha/beta in the parameters "
           "(Monaghan & Gingold 1983)", acceleration=_artificial_viscous_acceleration),
    Effect("body_force", "uniform body acceleration, optionally ramped (gravity, driving force)",
           acceleration=_body_force_acceleration),
    Effect("adami_walls", "generalized wall: extrapolated pressure, no-slip velocity "
           "(Adami, Hu & Adams 2012)", fields=_adami_fields, requires=("pressure",),
           wall_model=True),
)}
