"""The step builder: scene effects -> one pure rate function -> an integrator step.

This is the only place that knows which effects a scene has.  Each effect runs inside
``jax.named_scope(name)``, so the traced program names what it contains and an effect that
is not listed leaves no trace (tested by inspecting the jaxpr).
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import jax
import jax.numpy as jnp

from quanta_jax.compose.effects import EFFECTS, SUMMATION_EFFECTS, Context
from quanta_jax.compose.integrators import kick_drift_kick
from quanta_jax.core.neighbours import NeighbourFns, PairTerms, pair_geometry, scatter_terms
from quanta_jax.core.space import Domain
from quanta_jax.core.state import Kind
from quanta_jax.physics.body_force import ramped_body_force
from quanta_jax.physics.sph.kernels import Kernel
from quanta_jax.physics.sph.open_boundaries import OpenBoundaryZones, density_evolves, interior
from quanta_jax.physics.sph.smoothing_length import (
    smoothing_length_of_density,
    smoothing_length_rate,
)


@dataclasses.dataclass(frozen=True)
class StepModel:
    """Static description of a step: everything fixed at trace time."""

    domain: Domain
    kernel: Kernel
    h: float
    dt: float
    effects: tuple
    eos: tuple  # EOS name per material
    neighbours: NeighbourFns
    h_over_dx: float  # eta of h = eta (m / rho)^(1/2), smoothing-length evolution
    wall_reactions: bool = False  # report the fluid's force on each wall particle
    open_boundary: Optional[OpenBoundaryZones] = None  # inflow/outflow buffers
    walls_weigh_density: bool = False  # a gas: walls weigh their area at their density
    wall_motion: tuple = ()  # physics.sph.wall_motion.RigidMotion of each moving wall group

    @property
    def chosen(self):
        return [EFFECTS[name] for name in EFFECTS if name in self.effects]

    def with_stage(self, stage: str) -> list:
        """Names of the chosen effects that contribute to ``stage``."""
        return [e.name for e in self.chosen if getattr(e, stage) is not None]


def evaluate_fields(model: StepModel, state, nbrs, params) -> Context:
    """Pair geometry, kernel values and the fields stage of every chosen effect.

    In a gas (``model.walls_weigh_density``) every wall particle (tank walls and body
    dummies) weighs its area at the
    density it took in the last evaluation (the wall pressure's inverse EOS), not its rest
    mass.  A rest-mass wall counts for 1 / rho_w of its area in every pair sum: in the
    gas-cylinder box the reflected bow shock (rho_w up to 3.5) then looked rarefied next
    to the walls, and 120 gas particles were drawn through them by 0.4 ms; on the
    cylinder's nose (rho_w = 3.1) the drag swung by +-0.4 per frame.  Liquids keep rest
    masses: there rho_w / rho_0 - 1 is about 1 %, except at an impact, where the spike
    made the light discs of the surge's plate unstable (docs/validation.md)."""
    if model.walls_weigh_density:
        # a wall's area is its rest mass over its material's rest density
        area = state.mass / params.rest_density[state.material]
        state = state.replace(mass=jnp.where(state.kind == Kind.FLUID, state.mass,
                                             state.rho * area))
    pairs = pair_geometry(model.domain, nbrs, state.r)
    with jax.named_scope("kernel"):
        # per-pair h_ij = (h_i + h_j) / 2 with smoothing-length evolution, else the scene's h
        h = model.h if state.h is None else 0.5 * (state.h[pairs.i] + state.h[pairs.j])
        w = jnp.where(pairs.mask, model.kernel.w(pairs.dist, h), 0.0)
        dw = jnp.where(pairs.mask, model.kernel.dw(pairs.dist, h), 0.0)
    if "body_force" in model.effects:
        with jax.named_scope("body_force"):
            g = ramped_body_force(params.body_force, state.t, params.body_force_ramp)
    else:
        g = jnp.zeros(2, state.r.dtype)
    ctx = Context(state=state, params=params, pairs=pairs, w=w, dw=dw, h=h, kernel=model.kernel,
                  is_fluid=state.kind == Kind.FLUID, g=g.astype(state.r.dtype),
                  eos=model.eos, fields={"p": jnp.zeros_like(state.rho), "rho": state.rho,
                                         "v_visc": state.v}
                  | ({} if state.e is None else {"e": state.e}))
    for e in model.chosen:
        if e.fields is not None:
            with jax.named_scope(e.name):
                ctx.fields.update(e.fields(ctx))
    return ctx


def build_rates(model: StepModel):
    """``rates(state, nbrs, params, lookahead) -> dict`` of exactly ``model.effects``.

    Accelerations use the state as given; density rates use the velocity predicted
    ``lookahead`` seconds ahead with the new acceleration (v + lookahead * dv), so that the
    density is advanced with a time-centred velocity (see the integrator).  The dict holds
    ``dv`` and ``drho``, plus ``wall_force`` with ``model.wall_reactions`` (the force of
    the fluid on each wall particle: minus the acceleration pair terms its fluid partners
    receive from it, times their masses; Newton's third law pair by pair), ``rho`` with a
    summation density, ``drift`` with XSPH (from
    the end-of-step velocity v + lookahead/2 dv), ``dh`` with smoothing-length evolution
    and ``de`` with the energy equation (with the same time-centred velocity as drho).
    """
    names = model.with_stage
    # a wall model may let wall densities evolve (Morris 1997); otherwise walls keep theirs
    walls_evolve = any(e.evolves_wall_density for e in model.chosen)
    summation = any(e in model.effects for e in SUMMATION_EFFECTS)

    def rates(state, nbrs, params, lookahead):
        ctx = evaluate_fields(model, state, nbrs, params)
        fluid = dense = ctx.is_fluid
        if model.open_boundary is not None:
            # buffer particles carry imposed or frozen values: their rates are discarded
            fluid = fluid & interior(model.open_boundary, state.r)
            dense = dense & density_evolves(model.open_boundary, state.r)
        dv, terms = _sum_stage(ctx, names("acceleration"), lambda e: e.acceleration(ctx),
                               jnp.zeros_like(state.v), keep_terms=True)
        # only fluid particles move freely; walls keep their prescribed velocity
        dv = dv * fluid[:, None]
        v_ahead = state.v + lookahead * dv
        if model.wall_motion:  # moving walls look ahead with their own acceleration
            v_ahead = v_ahead + lookahead * state.wall_acceleration
        drho = _sum_stage(ctx, names("density_rate"), lambda e: e.density_rate(ctx, v_ahead),
                          jnp.zeros_like(state.rho))
        out = {"dv": dv, "drho": drho * ((dense | ~ctx.is_fluid) if walls_evolve else dense)}
        if model.wall_reactions:
            with jax.named_scope("wall_reactions"):
                out["wall_force"] = wall_reactions(ctx, terms)
        if "energy_equation" in model.effects:
            with jax.named_scope("energy_equation"):
                out["de"] = _sum_stage(ctx, names("energy_rate"),
                                       lambda e: e.energy_rate(ctx, v_ahead),
                                       jnp.zeros_like(state.rho)) * fluid
        if summation:
            out["rho"] = ctx.fields["rho"]
            if model.open_boundary is not None:
                out["rho"] = jnp.where(dense | ~ctx.is_fluid, out["rho"], state.rho)
        if names("drift"):
            v_end = state.v + 0.5 * lookahead * dv
            out["drift"] = _sum_stage(ctx, names("drift"), lambda e: e.drift(ctx, v_end),
                                      jnp.zeros_like(state.v)) * fluid[:, None]
        if state.h is not None:
            with jax.named_scope("smoothing_length_evolution"):
                if summation:  # no density rate: h follows the density, a step behind
                    h_new = smoothing_length_of_density(state.mass, out["rho"], model.h_over_dx)
                    out["dh"] = (h_new - state.h) / model.dt * fluid
                else:
                    out["dh"] = smoothing_length_rate(state.h, ctx.fields["rho"], drho) * fluid
        return out

    return rates


def wall_reactions(ctx, terms):
    """Force [N/m] the fluid exerts on each wall particle, from the pair terms of the
    acceleration: a wall's share of a fluid-wall pair times the wall's mass (the pair forms
    are symmetric, so this is minus the force on the fluid partner).  Wall-wall pairs and
    per-particle terms (gravity) do not count."""
    n = ctx.state.n
    zero = jnp.zeros((n, 2), ctx.state.v.dtype)
    if terms is None:
        return zero
    p, to_i, to_j = ctx.pairs.fluid_wall(terms.to_i, terms.to_j)
    fluid = ctx.is_fluid
    fj, fi = fluid[p.j][:, None], fluid[p.i][:, None]
    acc = scatter_terms(p, PairTerms(jnp.where(fj, to_i, 0.0), jnp.where(fi, to_j, 0.0)))
    return jnp.where(fluid[:, None], zero, ctx.state.mass[:, None] * acc)


def wall_reactions_by_effect(model: StepModel, state, nbrs, params) -> dict:
    """:func:`wall_reactions` split by the acceleration effect that exerts them (pressure,
    viscosity, ...): ``{effect name: (N, 2) force}``, for output (one extra evaluation)."""
    ctx = evaluate_fields(model, state, nbrs, params)
    out = {}
    for name in model.with_stage("acceleration"):
        if not EFFECTS[name].loads_walls:
            continue
        with jax.named_scope(name):
            terms = EFFECTS[name].acceleration(ctx)
        if isinstance(terms, PairTerms):
            out[name] = wall_reactions(ctx, terms)
    return out


def _sum_stage(ctx, names, contribution, zero, keep_terms=False):
    """Add each effect's contribution: pair terms pair by pair (one scatter), arrays as is.
    With ``keep_terms`` also return the summed pair terms (None if there are none)."""
    terms, total = None, zero
    for name in names:
        with jax.named_scope(name):
            out = contribution(EFFECTS[name])
        if isinstance(out, PairTerms):
            terms = out if terms is None else terms + out
        else:
            total = total + out
    if terms is not None:
        total = total + scatter_terms(ctx.pairs, terms)
    return (total, terms) if keep_terms else total


def build_step(model: StepModel):
    """``(init, step)`` for the scene's effects on the kick-drift-kick integrator."""
    return kick_drift_kick(build_rates(model), model.domain, model.neighbours, model.dt,
                           model.open_boundary, model.wall_motion)


def pressure_field(model: StepModel, state, nbrs, params):
    """Pressure of every particle as the step sees it (walls: extrapolated), for output."""
    return evaluate_fields(model, state, nbrs, params).fields["p"]
