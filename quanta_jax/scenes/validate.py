"""Scene validation: every check runs before any compute, and each problem names the field
and the fix.  All problems are reported at once."""
from __future__ import annotations

import math

import numpy as np

from quanta_jax.compose.disc_effects import DISC_EFFECTS
from quanta_jax.compose.effects import DENSITY_EFFECTS, EFFECTS, MULTIPHASE_FORMS
from quanta_jax.core.neighbours import SEARCHES
from quanta_jax.core.precision import PRECISIONS
from quanta_jax.physics.sph.eos import EQUATIONS_OF_STATE, GASES
from quanta_jax.physics.sph.kernels import KERNELS
from quanta_jax.scenes.derived import (
    cutoff,
    group_positions,
    scene_time_step_limits,
    wall_layers_needed,
)
from quanta_jax.scenes.field_checks import _did_you_mean, _is_box, _is_pair, add_run_length
from quanta_jax.scenes.field_types import SceneError, field_type_problems
from quanta_jax.scenes.geometry import SIDES
from quanta_jax.scenes.model import Scene
from quanta_jax.scenes.size import size_problems
from quanta_jax.scenes.validate_solid import validate_solid

MAX_SKIN = 2.0  # neighbour skin [h]
MAX_FRAMES = 1e6
MAX_CAPACITY_MULTIPLIER = 10.0


def _multiple(length, dx):
    n = length / dx
    return abs(n - round(n)) < 1e-6 * max(1.0, n)


def validate(scene: Scene, max_memory: float | None = None) -> None:
    """Raise :class:`SceneError` listing every problem with ``scene``; return None if valid.
    A scene whose memory estimate exceeds ``max_memory`` [bytes] (default: 80 % of this
    machine's memory; ``scenes.size``) is refused before any particle is placed."""
    P = field_type_problems(scene)
    if P:  # the rules below compare and compute with the fields' values
        raise SceneError(scene.name, P)
    P = size_problems(scene, max_memory)
    if P:
        raise SceneError(scene.name, P)
    add = lambda field, msg: P.append((field, msg))  # noqa: E731
    _validate_run_control(scene.numerics, add)
    if scene.has_discs and scene.has_fluid:
        _validate_coupled(scene, add, P)
    elif scene.has_discs:
        validate_solid(scene, add)
    else:
        _validate_fluid(scene, add, P)
    if P:
        raise SceneError(scene.name, P)


def _validate_run_control(num, add) -> None:
    if not num.t_end > 0:
        add("numerics.t_end", f"end time must be > 0 s, got {num.t_end}.")
    if (num.output_every is None) == (num.output_times is None):
        add("numerics.output_every", "give exactly one of output_every or output_times.")
    elif num.output_every is not None and not (0 < num.output_every <= num.t_end):
        add("numerics.output_every", f"= {num.output_every} must lie in (0, t_end = {num.t_end}].")
    elif num.output_every is not None and num.t_end / num.output_every > MAX_FRAMES:
        add("numerics.output_every", f"t_end / output_every = {num.t_end / num.output_every:.3g}"
            f" frames, more than {MAX_FRAMES:.0e}: write frames less often.")
    elif num.output_times is not None:
        ts = list(num.output_times)
        if not ts or any(b <= a for a, b in zip(ts, ts[1:])) or ts[0] <= 0 or ts[-1] > num.t_end:
            add("numerics.output_times", f"must be increasing times in (0, t_end = {num.t_end}],"
                f" got {ts}.")
    if num.precision not in PRECISIONS:
        add("numerics.precision", f"must be one of {PRECISIONS}, got {num.precision!r}.")
    if not 1.0 <= num.capacity_multiplier <= MAX_CAPACITY_MULTIPLIER:
        add("numerics.capacity_multiplier", f"must lie in [1, {MAX_CAPACITY_MULTIPLIER:g}] "
            f"(spare room in the pair buffer; 1.25 is usual, and an overflow reallocates), "
            f"got {num.capacity_multiplier}.")
    if not num.checkpoint_every >= 0:
        add("numerics.checkpoint_every", f"must be >= 0 (frames between checkpoints; 0: "
            f"none), got {num.checkpoint_every}.")
    if not num.max_chunk_steps >= 1:
        add("numerics.max_chunk_steps", f"must be >= 1 (steps per compiled chunk), got "
            f"{num.max_chunk_steps}.")


def _validate_sph_options(scene: Scene, add) -> None:
    """Density, drift, smoothing-length and wall-model choices and their coefficients."""
    eff = scene.effects
    density = [e for e in eff if e in DENSITY_EFFECTS]
    if len(density) > 1:
        add("effects", f"lists {density}: choose one way to get the density.")
    if not density:
        add("effects", f"has no density equation: add one of {list(DENSITY_EFFECTS)} "
            "('continuity' is usual).")
    if not 0 < scene.density_diffusion <= 1:
        add("density_diffusion", f"delta must lie in (0, 1], got {scene.density_diffusion}; "
            "0.1 is usual.")
    if not 0 < scene.xsph_epsilon <= 1:
        add("xsph_epsilon", f"must lie in (0, 1], got {scene.xsph_epsilon}; 0.5 is usual.")
    if not 0 < scene.shifting_coefficient <= 10:
        add("shifting_coefficient", f"A must lie in (0, 10], got {scene.shifting_coefficient}; "
            "2 is usual (Skillen et al. 2013).")
    models = [e for e in eff if e in EFFECTS and EFFECTS[e].wall_model]
    # Adami walls with a repulsive first row is one model: the coupled dynamic solid
    # boundary of Liu, Shao & Chang 2012 (the repulsion stops what the pressure misses)
    if len(models) > 1 and set(models) != {"adami_walls", "repulsive_walls"}:
        add("effects", f"lists several wall models {models}: keep one (or 'adami_walls' "
            "with 'repulsive_walls').")
    if "repulsive_walls" in eff and not scene.wall_repulsion > 0:
        add("wall_repulsion", "effects lists 'repulsive_walls' but D = wall_repulsion is "
            f"{scene.wall_repulsion}: set it to about the largest squared speed [m^2/s^2] "
            "(Monaghan 1994 uses 5 g H).")
    if not scene.morris_beta_max >= 1:
        add("morris_beta_max", f"must be >= 1, got {scene.morris_beta_max}; Morris et al. "
            "1997 use 1.5.")
    r0 = scene.wall_repulsion_range
    if not r0 > 0:
        add("wall_repulsion_range", f"r0 / dx must be > 0, got {r0}; Monaghan 1994 uses 1.")
    if "smoothing_length_evolution" in eff and not 0 < scene.numerics.max_density_variation < 0.9:
        add("numerics.max_density_variation", "must lie in (0, 0.9) with "
            "'smoothing_length_evolution': it bounds how far h may grow (the neighbour cutoff).")
def _validate_multiphase(scene: Scene, add) -> None:
    """Fluids of different rest density on one spacing (so of different particle mass) need
    the multi-fluid (volume) forms; equal-mass particles (group spacings scaled by
    1 / sqrt(density)) may use the single-fluid forms.  A scene lists either form of each
    equation, not both."""
    dens = {m.name: m.density for m in scene.materials}
    fluid = [g for g in scene.groups if g.kind == "fluid" and g.material in dens]
    densities = sorted({dens[g.material] for g in fluid})
    masses = [dens[g.material] * (g.spacing or scene.numerics.dx or 0.0) ** 2 for g in fluid]
    equal_mass = bool(masses) and max(masses) <= 1.01 * min(masses)
    for single, multi in MULTIPHASE_FORMS.items():
        if single not in scene.effects:
            continue
        i = scene.effects.index(single)
        if multi in scene.effects:
            add(f"effects[{i}]", f"lists both {single!r} and {multi!r}: keep one ({multi!r} "
                "when the fluids differ in density).")
        elif len(densities) > 1 and not equal_mass:
            add(f"effects[{i}]", f"{single!r} is the single-fluid form but the fluids have "
                f"different rest densities {densities} kg/m^3: replace it by {multi!r} "
                "(Colagrossi & Landrini 2003 volume form).")


def _validate_open_boundary(scene: Scene, add) -> None:
    """Inflow/outflow along x with a periodic y axis or between walls
    (``scenes.model.OpenBoundary``)."""
    ob, d, f = scene.open_boundary, scene.domain, "open_boundary"
    names = [m.name for m in scene.materials]
    if ob.material not in names:
        add(f"{f}.material",
            f"{ob.material!r} is not a material.{_did_you_mean(ob.material, names)}")
        return
    m = scene.materials[names.index(ob.material)]
    periodic = (False, False) if ob.walls else (False, True)
    if d.periodic != periodic:
        how = ("a walled channel (open_boundary.walls) has no periodic axis" if ob.walls else
               "open boundaries take the flow along x with a periodic y axis (or set "
               "open_boundary.walls = true for a walled channel)")
        add("domain.periodic", f"{how}: set periodic = {str(list(periodic)).lower()}, got "
            f"{list(d.periodic)}.")
    if ob.walls and ("adami_walls" not in scene.effects or "morris_walls" in scene.effects):
        add("effects", "the channel walls of open_boundary.walls are Adami walls: add "
            "'adami_walls' (Morris walls are not supported there).")
    if ob.parabolic and not (ob.walls and ob.velocity is not None):
        add(f"{f}.parabolic", "a parabolic inflow needs the channel walls (walls = true) and "
            "its mean speed as velocity (not a profile).")
    if (ob.velocity is None) == (ob.profile is None):
        add(f"{f}.velocity", "give exactly one of velocity (a uniform inflow speed, m/s) or "
            "profile ([[y, u], ...]).")
    elif ob.velocity is not None and not ob.velocity > 0:
        add(f"{f}.velocity", f"inflow speed must be > 0 m/s (the flow goes along +x), got "
            f"{ob.velocity}.")
    elif ob.profile is not None:
        rows = ob.profile
        ok = isinstance(rows, tuple) and rows and all(_is_pair(r) for r in rows)
        ys = [r[0] for r in rows] if ok else []
        if not ok or any(b <= a for a, b in zip(ys, ys[1:])):
            add(f"{f}.profile", f"must be [[y, u], ...] with increasing y, got {rows!r}.")
        elif min(r[1] for r in rows) <= 0:
            add(f"{f}.profile", "every inflow speed u must be > 0 m/s (the flow goes along "
                "+x): a particle with u <= 0 would never leave the inflow buffer.")
    if m.eos in GASES and not (ob.pressure is not None and ob.pressure > 0):
        add(f"{f}.pressure", f"a gas inflow ({ob.material}) needs its pressure > 0 Pa, got "
            f"{ob.pressure}.")
    if ob.pool is not None and not (isinstance(ob.pool, int) and ob.pool >= 1):
        add(f"{f}.pool", f"spare particles must be an integer >= 1, got {ob.pool!r}; omit it "
            "for four lattice columns.")
    if not (isinstance(ob.ramp, (int, float)) and ob.ramp >= 0):
        add(f"{f}.ramp", f"the inflow start-up time must be >= 0 s (0: impulsive start), got "
            f"{ob.ramp!r}.")
    elif ob.ramp > 0:
        moving = [g.name for g in scene.groups if g.kind == "fluid" and any(g.velocity)]
        if moving:
            add(f"{f}.ramp", f"the inflow starts from rest over {ob.ramp} s, but fluid group(s)"
                f" {moving} start moving: set their velocity to [0, 0], or ramp = 0 for an "
                "impulsive start.")
    if "smoothing_length_evolution" in scene.effects:
        add("effects", "'smoothing_length_evolution' cannot be combined with open boundaries "
            "(spawned particles would need their own h): drop one of them.")


def _validate_fluid(scene: Scene, add, P, dummy_walls: bool = False,
                    discs: bool = False) -> None:
    """The fluid half; ``discs``: the scene it came from has discs (a coupled scene).  Each
    part reports what later parts need (geometry checks need a valid dx and domain)."""
    dx_ok = _validate_fluid_numerics(scene, add, dummy_walls)
    dom_ok = _validate_domain(scene, add)
    _validate_materials(scene, add)
    _validate_fluid_effects(scene, add, dom_ok)
    positions = _validate_groups(scene, add, dx_ok, dom_ok, dummy_walls, discs)
    _validate_group_overlaps(scene, add, positions)
    if dom_ok and dx_ok and scene.numerics.kernel in KERNELS:
        _validate_periodic_lattice(scene, add)
        _validate_wall_motion(scene, add, discs)
    if not P:
        _validate_fluid_time_step(scene, add)


def _validate_fluid_numerics(scene: Scene, add, dummy_walls: bool) -> bool:
    """Kernel, h/dx, CFL, skin, search and dx; whether dx is usable."""
    num = scene.numerics
    dx_ok = isinstance(num.dx, (int, float)) and num.dx > 0
    if not dx_ok:
        add("numerics.dx", f"particle spacing must be a positive length in metres, got {num.dx!r}.")
    if "free_slip_bodies" in scene.effects and not dummy_walls:
        add("effects", "'free_slip_bodies' makes coupled bodies free-slip through their dummy "
            "particles: it needs [[discs]] and 'dummy_particle_coupling'; drop it otherwise.")
    if num.kernel not in KERNELS:
        add("numerics.kernel", f"unknown kernel {num.kernel!r}.{_did_you_mean(num.kernel, KERNELS)}"
            f" Known kernels: {', '.join(KERNELS)}.")
    if not (0.9 <= num.h_over_dx <= 2.5):
        add("numerics.h_over_dx", f"= {num.h_over_dx} is outside [0.9, 2.5]; 1.3 is usual for "
            "the cubic spline.")
    if not (0 < num.cfl <= 1.0):
        add("numerics.cfl", f"= {num.cfl} must lie in (0, 1]; 0.25 is the usual acoustic limit.")
    if not 0 <= num.skin <= MAX_SKIN:
        add("numerics.skin", f"neighbour skin must lie in [0, {MAX_SKIN:g}] (in units of h; "
            f"0.3 is usual), got {num.skin}: a wider skin lists pairs that never interact.")
    if num.neighbour_search not in SEARCHES:
        add("numerics.neighbour_search", f"unknown search {num.neighbour_search!r}: use "
            f"{' or '.join(map(repr, SEARCHES))}.")

    return dx_ok


def _validate_domain(scene: Scene, add) -> bool:
    """The domain's corners and periodic flags; whether they are usable."""
    d = scene.domain
    dom_ok = _is_pair(d.lo) and _is_pair(d.hi)
    if not dom_ok:
        add("domain.lo/hi", "must be two [x, y] pairs in metres.")
    elif not all(h > lo for lo, h in zip(d.lo, d.hi)):
        add("domain.hi", f"= {list(d.hi)} must exceed domain.lo = {list(d.lo)} on both axes.")
        dom_ok = False
    if not (isinstance(d.periodic, tuple) and len(d.periodic) == 2
            and all(isinstance(p, bool) for p in d.periodic)):
        add("domain.periodic", f"must be two booleans [x, y], got {d.periodic!r}.")
        dom_ok = False

    return dom_ok


def _validate_materials(scene: Scene, add) -> None:
    """Unique names, densities, sound speeds or gas constants, viscosities, EOS."""
    names = [m.name for m in scene.materials]
    if not scene.materials:
        add("materials", "a scene needs at least one material ([[materials]]).")
    if len(set(names)) != len(names):
        add("materials", f"material names must be unique, got {names}.")
    for i, m in enumerate(scene.materials):
        f = f"materials[{i}] ({m.name})"
        if not m.density > 0:
            add(f"{f}.density", f"rest density must be > 0 kg/m^3, got {m.density}.")
        if m.eos in GASES:
            if m.sound_speed is not None:
                add(f"{f}.sound_speed", f"a gas ({m.eos!r}) has a local sound speed "
                    "sqrt(gamma p / rho): drop sound_speed, set gas_gamma and the groups' "
                    "pressure.")
            if not m.gas_gamma > 1:
                add(f"{f}.gas_gamma", f"ratio of specific heats must be > 1, got "
                    f"{m.gas_gamma} (1.4 for air, 5/3 for a monatomic gas).")
        elif not (isinstance(m.sound_speed, (int, float)) and m.sound_speed > 0):
            add(f"{f}.sound_speed", f"must be > 0 m/s, got {m.sound_speed}; WCSPH uses about "
                "10x the largest flow speed.")
        if m.viscosity < 0:
            add(f"{f}.viscosity", f"kinematic viscosity must be >= 0 m^2/s, got {m.viscosity}.")
        if m.eos not in EQUATIONS_OF_STATE:
            add(f"{f}.eos", f"unknown equation of state {m.eos!r}."
                f"{_did_you_mean(m.eos, EQUATIONS_OF_STATE)} Known: "
                f"{', '.join(EQUATIONS_OF_STATE)}.")
        if not m.tait_gamma > 0:
            add(f"{f}.tait_gamma", f"must be > 0, got {m.tait_gamma}.")


def _validate_fluid_effects(scene: Scene, add, dom_ok: bool) -> None:
    """Effects known, listed once, with what they need; the numbers they read."""
    seen = set()
    provided = {p for x in scene.effects if x in EFFECTS for p in EFFECTS[x].provides}
    for i, e in enumerate(scene.effects):
        if e in DISC_EFFECTS and e not in EFFECTS:
            add(f"effects[{i}]", f"{e!r} acts on discs, but the scene has no [[discs]].")
        elif e not in EFFECTS:
            add(f"effects[{i}]", f"{e!r} is not a known effect.{_did_you_mean(e, EFFECTS)} "
                f"Known effects: {', '.join(EFFECTS)}.")
        elif e in seen:
            add(f"effects[{i}]", f"{e!r} is listed twice.")
        else:
            for req in EFFECTS[e].requires:
                if req not in scene.effects and req not in provided:
                    add(f"effects[{i}]", f"{e!r} needs {req!r}: add it to effects.")
        seen.add(e)
    _validate_multiphase(scene, add)
    has_g = any(v != 0 for v in scene.body_force)
    if "body_force" in scene.effects and not has_g:
        add("body_force", "effects lists 'body_force' but body_force is [0, 0]: set the "
            "acceleration or drop the effect.")
    if has_g and "body_force" not in scene.effects:
        add("effects", f"body_force = {list(scene.body_force)} is set but 'body_force' is not "
            "in effects: add it, or the force is ignored.")
    av = scene.artificial_viscosity
    if not (_is_pair(av) and min(av) >= 0):
        add("artificial_viscosity", f"must be [alpha, beta] >= 0, got {av!r}.")
    elif "artificial_viscosity" in scene.effects and av[0] == 0 and av[1] == 0:
        add("artificial_viscosity", "effects lists 'artificial_viscosity' but alpha = beta = 0:"
            " set artificial_viscosity = [alpha, beta] (e.g. [0.02, 0]) or drop the effect.")
    gases = [m.name for m in scene.materials if m.eos in GASES]
    if "energy_equation" in scene.effects and not gases:
        add("effects", "lists 'energy_equation' but no material has eos = 'ideal_gas': the "
            "energy equation is for gases; drop it or make a material a gas.")
    for group in (("continuity", "multiphase_continuity"), ("pressure", "multiphase_pressure")):
        if all(e in scene.effects for e in group):
            add("effects", f"lists both {group[0]!r} and {group[1]!r}: choose one form.")
    if "energy_equation" in scene.effects and not any(
            e in scene.effects for e in ("pressure", "multiphase_pressure")):
        add("effects", "'energy_equation' needs a pressure force: add 'pressure' or "
            "'multiphase_pressure'.")
    heat = [e for e in scene.effects if e.startswith("artificial_heat")]
    if len(heat) > 1:
        add("effects", f"lists {heat}: choose one artificial heat form.")
    g12 = scene.artificial_heat
    if not (_is_pair(g12) and min(g12) >= 0):
        add("artificial_heat", f"must be [g1, g2] >= 0, got {g12!r}.")
    elif heat and g12[0] == 0 and g12[1] == 0:
        add("artificial_heat", f"effects lists {heat[0]!r} but g1 = g2 = 0: set "
            "artificial_heat = [g1, g2] (e.g. [0.1, 1.0]) or drop the effect.")
    if scene.body_force_ramp < 0:
        add("body_force_ramp", f"must be >= 0 s, got {scene.body_force_ramp}.")
    if "viscosity" in scene.effects and scene.materials and all(
            m.viscosity == 0 for m in scene.materials):
        add("effects", "lists 'viscosity' but every material has viscosity = 0: set "
            "materials[].viscosity or drop the effect.")
    _validate_sph_options(scene, add)
    if scene.open_boundary is not None and dom_ok:
        _validate_open_boundary(scene, add)


def _validate_groups(scene: Scene, add, dx_ok: bool, dom_ok: bool, dummy_walls: bool,
                     discs: bool) -> list:
    """Particle groups: kinds, materials, start conditions, boxes on the lattice, inside
    the domain; ``[(field, positions)]`` of the groups that could be placed."""
    num, d = scene.numerics, scene.domain
    names = [m.name for m in scene.materials]
    gases = [m.name for m in scene.materials if m.eos in GASES]
    gnames = [g.name for g in scene.groups]
    if not scene.groups:
        add("groups", "a scene needs at least one particle group ([[groups]] of fluid/wall "
            "particles or [[discs]]).")
    if len(set(gnames)) != len(gnames):
        add("groups", f"group names must be unique, got {gnames}.")
    wall_models = [e for e in scene.effects if e in EFFECTS and EFFECTS[e].wall_model]
    kinds = [g.kind for g in scene.groups]
    if scene.groups and "fluid" not in kinds:
        add("groups", "no group has kind = 'fluid': nothing would move.")
    if "wall" in kinds and not wall_models:
        known = [n for n, e in EFFECTS.items() if e.wall_model]
        add("effects", f"the scene has wall groups but no wall model: add one of {known}.")
    # a body's dummy particles are wall particles too (coupled scenes)
    channel = scene.open_boundary is not None and scene.open_boundary.walls
    if wall_models and "wall" not in kinds and not dummy_walls and not channel:
        add("effects", f"lists {wall_models[0]!r} but no group has kind = 'wall'.")
    positions = []
    for i, g in enumerate(scene.groups):
        f = f"groups[{i}] ({g.name})"
        ok = True
        if g.kind not in ("fluid", "wall"):
            add(f"{f}.kind", f"must be 'fluid' or 'wall', got {g.kind!r}.")
            ok = False
        if g.material not in names:
            add(f"{f}.material", f"{g.material!r} is not a scene material."
                f"{_did_you_mean(g.material, names)} Materials: {', '.join(names)}.")
        if not _is_pair(g.velocity):
            add(f"{f}.velocity", f"must be [vx, vy] in m/s, got {g.velocity!r}.")
        if g.material in gases:
            if not (isinstance(g.pressure, (int, float)) and g.pressure > 0):
                add(f"{f}.pressure", f"a group of the gas {g.material!r} needs its initial "
                    f"pressure > 0 Pa, got {g.pressure!r}.")
        elif g.pressure is not None:
            add(f"{f}.pressure", f"an initial pressure is only for groups of an ideal gas; "
                f"{g.material!r} is a liquid (its pressure follows from its density): drop "
                "it.")
        if g.hydrostatic and (g.kind != "fluid" or g.material in gases):
            add(f"{f}.hydrostatic", "a hydrostatic start is for fluid groups of a liquid: "
                "drop it.")
        elif g.hydrostatic and "body_force" not in scene.effects:
            add(f"{f}.hydrostatic", "a hydrostatic start needs gravity: add 'body_force' to "
                "effects and set body_force.")
        if g.flow_past_discs and (g.kind != "fluid" or not discs):
            add(f"{f}.flow_past_discs", "a potential-flow start is for a fluid group of a "
                "scene with discs: drop it, or add the discs the flow goes past.")
        elif g.hydrostatic and g.flow_past_discs:
            add(f"{f}.flow_past_discs", "a group starts either hydrostatic (at rest) or in "
                "the flow past the discs: drop one.")
        if not _is_box(g.box):
            add(f"{f}.box", f"must be [[x0, y0], [x1, y1]] in metres, got {g.box!r}.")
            continue
        (x0, y0), (x1, y1) = g.box
        if not (x1 > x0 and y1 > y0):
            add(f"{f}.box", f"upper corner {[x1, y1]} must exceed lower corner {[x0, y0]}.")
            continue
        if g.frame is not None:
            bad = [s for s in g.frame if s not in SIDES]
            if g.kind != "wall":
                add(f"{f}.frame", "only wall groups can be frames.")
            if bad or not g.frame:
                add(f"{f}.frame", f"sides must be from {SIDES}, got {list(g.frame)}.")
                ok = False
            if g.layers is not None and g.layers < 1:
                add(f"{f}.layers", f"must be >= 1, got {g.layers}.")
                ok = False
            elif dx_ok and num.kernel in KERNELS and g.layers is not None \
                    and g.layers < wall_layers_needed(scene) \
                    and set(scene.effects) & {"adami_walls", "morris_walls"}:
                # one row is Monaghan's repulsive wall; the others need the kernel support
                add(f"{f}.layers", f"= {g.layers} rows are fewer than the kernel support needs "
                    f"({wall_layers_needed(scene)}): fluid at the wall would lack support.")
        if not dx_ok:
            continue
        sp = g.spacing if g.spacing is not None else num.dx
        if g.spacing is not None:
            if not g.spacing > 0:
                add(f"{f}.spacing", f"must be a positive length in metres, got {g.spacing}.")
                continue
            if "smoothing_length_evolution" not in scene.effects:
                add(f"{f}.spacing", "a group spacing other than numerics.dx needs per-particle "
                    "smoothing lengths: add 'smoothing_length_evolution' to effects.")
        for k, (a, b) in enumerate(((x0, x1), (y0, y1))):
            if not _multiple(b - a, sp):
                what = "dx" if g.spacing is None else "the group spacing"
                add(f"{f}.box", f"{'xy'[k]}-extent {b - a:g} m is not a multiple of {what} = "
                    f"{sp:g} m ({(b - a) / sp:.3f} cells): adjust the box or the spacing.")
                ok = False
        if not ok or num.kernel not in KERNELS:
            continue
        pts = group_positions(scene, g)
        if len(pts) == 0:
            add(f"{f}.box", f"the box holds no lattice cell of size dx = {num.dx:g} m: the "
                "group is empty.")
            continue
        if dom_ok:
            lo, hi = np.array(d.lo), np.array(d.hi)
            outside = np.any((pts < lo - 1e-12) | (pts > hi + 1e-12), axis=1)
            if outside.any():
                p = pts[outside][0]
                add(f"{f}", f"{outside.sum()} particles lie outside the domain (e.g. at "
                    f"({p[0]:.4g}, {p[1]:.4g})): enlarge domain.lo/hi or move the group.")
        positions.append((f, pts))

    return positions


MOTION_SAMPLES = 2001  # times at which a wall's motion is checked over the run


def _validate_wall_motion(scene: Scene, add, discs: bool) -> None:
    """Each ``[groups.motion]``: on a wall group of a fluid scene with Adami's walls, its
    expressions in the grammar of ``scenes.motion_law``, zero at t = 0, finite and inside the
    domain over the whole run (sampled at :data:`MOTION_SAMPLES` times)."""
    for i, g in enumerate(scene.groups):
        if g.motion is None:
            continue
        f = f"groups[{i}] ({g.name}).motion"
        if g.kind != "wall":
            add(f, "only wall groups move by a prescribed law (fluid moves by the physics): "
                "drop it, or make the group kind = 'wall'.")
            continue
        if discs:
            add(f, "moving wall groups are not supported in scenes with discs yet: move a "
                "disc group (velocity, spin) instead, or drop the motion.")
            continue
        if "adami_walls" not in scene.effects or "morris_walls" in scene.effects:
            add(f, "a moving wall needs the 'adami_walls' wall model (its pressure includes "
                "the wall's acceleration; Morris walls keep fixed normals): use 'adami_walls'.")
            continue
        _check_motion_law(scene, g, f, add)


def _check_motion_law(scene: Scene, g, f: str, add) -> None:
    import jax

    from quanta_jax.scenes.motion_law import CONSTANTS, FUNCTIONS, MotionLawError, compile_law

    m, num = g.motion, scene.numerics
    params = dict(m.parameters or {})
    reserved = [k for k in params if k in ("t",) or k in CONSTANTS or k in FUNCTIONS
                or not k.isidentifier()]
    if reserved:
        add(f"{f}.parameters", f"{reserved} cannot name parameters (t, pi, the functions and "
            "non-identifiers are taken): rename them.")
        return
    laws = {}
    for axis in ("x", "y", "theta"):
        try:
            laws[axis] = compile_law(getattr(m, axis), list(params))
        except MotionLawError as err:
            add(f"{f}.{axis}", f"{err}.")
    if len(laws) < 3:
        return
    with jax.enable_x64(True):  # the check in double precision, whatever the run's
        t = np.linspace(0.0, num.t_end, MOTION_SAMPLES)
        try:
            x, y, th = (np.broadcast_to(np.asarray(laws[a](t, params), float), t.shape)
                        for a in ("x", "y", "theta"))
        except (TypeError, ValueError, ZeroDivisionError) as err:
            add(f, f"could not evaluate the motion law: {err}.")
            return
    for axis, val in (("x", x), ("y", y), ("theta", th)):
        bad = ~np.isfinite(val)
        if bad.any():
            add(f"{f}.{axis}", f"is not finite at t = {t[bad][0]:.4g} s: check the "
                "expression for a division by zero or an overflow.")
            return
        if abs(val[0]) > 1e-9 * max(1.0, np.abs(val).max()):
            add(f"{f}.{axis}", f"= {val[0]:.4g} at t = 0: a motion starts at 0 (the group's "
                "box is where it is at t = 0); subtract the value at t = 0.")
            return
    pts = group_positions(scene, g)
    rel = pts - np.asarray(m.centre, float)
    c, s_ = np.cos(th)[:, None], np.sin(th)[:, None]
    xs = m.centre[0] + x[:, None] + c * rel[:, 0] - s_ * rel[:, 1]
    ys = m.centre[1] + y[:, None] + s_ * rel[:, 0] + c * rel[:, 1]
    lo, hi = scene.domain.lo, scene.domain.hi
    out = (xs < lo[0]) | (xs > hi[0]) | (ys < lo[1]) | (ys > hi[1])
    if out.any():
        k = int(np.argmax(out.any(axis=1)))
        add(f, f"takes the group outside the domain at t = {t[k]:.4g} s (a particle at "
            f"({xs[k][out[k]][0]:.4g}, {ys[k][out[k]][0]:.4g})): enlarge domain.lo/hi.")
        return


def _validate_group_overlaps(scene: Scene, add, positions: list) -> None:
    """No two placed groups share a lattice cell."""
    dx = scene.numerics.dx
    for a in range(len(positions)):
        for b in range(a + 1, len(positions)):
            (fa, pa), (fb, pb) = positions[a], positions[b]
            key = lambda p: set(map(tuple, np.floor(p / dx).astype(np.int64)))  # noqa: E731
            common = key(pa) & key(pb)
            if common:
                add(f"{fb}", f"{len(common)} particles coincide with particles of {fa}: "
                    "groups must not overlap.")


def _validate_periodic_lattice(scene: Scene, add) -> None:
    """A periodic axis at least 3 cutoffs long, on which every lattice closes."""
    d, num = scene.domain, scene.numerics
    rc = cutoff(scene)
    for k in (0, 1):
        if d.periodic[k]:
            L = d.hi[k] - d.lo[k]
            if L < 3 * rc:
                add("domain.periodic", f"periodic {'xy'[k]}-length {L:g} m is shorter than "
                    f"3 kernel cutoffs ({3 * rc:g} m): lengthen the domain.")
            # one spacing: the lattice must close across the boundary; several: each
            # group that spans the periodic axis must close its own lattice
            mixed = any(g.spacing is not None for g in scene.groups)
            for i, g in enumerate(scene.groups):
                sp = g.spacing if g.spacing is not None else num.dx
                spans = _is_box(g.box) and g.box[1][k] - g.box[0][k] >= L * (1 - 1e-9)
                if (spans or not mixed) and not _multiple(L, sp):
                    add("domain.hi", f"periodic {'xy'[k]}-length {L:g} m is not a multiple "
                        f"of the spacing {sp:g} m of groups[{i}] ({g.name}): the lattice "
                        "would not close across the boundary.")
                    break


def _validate_fluid_time_step(scene: Scene, add) -> None:
    """A given dt within the stable limit, and a run length the loop can take."""
    num = scene.numerics
    limits = scene_time_step_limits(scene)
    dt_max = min(limits.values())
    if num.dt is not None:
        if not num.dt > 0:
            add("numerics.dt", f"must be > 0 s, got {num.dt}.")
        elif num.dt > dt_max * (1 + 1e-9):
            which = min(limits, key=limits.get)
            add("numerics.dt", f"= {num.dt:g} s exceeds the stable limit {dt_max:.4g} s "
                f"({which}): lower dt, or omit it to use the automatic step.")
    if not math.isfinite(dt_max):
        add("numerics", "could not determine a stable time step.")
    else:
        add_run_length(num, num.dt if num.dt and num.dt > 0 else dt_max, add)


def _validate_coupled(scene: Scene, add, P) -> None:
    """A scene with fluid groups and discs: each half on its own, plus the coupling."""
    from quanta_jax.compose.coupling_effects import COUPLING_EFFECTS
    from quanta_jax.scenes.coupled import fluid_part, solid_part

    known = set(EFFECTS) | set(DISC_EFFECTS) | set(COUPLING_EFFECTS)
    for i, e in enumerate(scene.effects):
        if e not in known:
            add(f"effects[{i}]", f"{e!r} is not a known effect.{_did_you_mean(e, known)}")
    chosen = [e for e in scene.effects if e in COUPLING_EFFECTS]
    if len(chosen) != 1:
        add("effects", f"a scene with fluid groups and discs needs exactly one coupling "
            f"effect, got {chosen or 'none'}: add 'dummy_particle_coupling' (pressure and "
            "shear on the body; needs 'adami_walls') or 'momentum_exchange_coupling' "
            "(QUANTA's contact impulse).")
    if "dummy_particle_coupling" in chosen and "adami_walls" not in scene.effects:
        add("effects", "'dummy_particle_coupling' extrapolates the fluid pressure into the "
            "discs' dummy particles with the Adami wall model: add 'adami_walls'.")
    if scene.coupling_stiffness is not None and not scene.coupling_stiffness > 0:
        add("coupling_stiffness", f"must be > 0 N/m per metre, got "
            f"{scene.coupling_stiffness}; omit it for rho c^2 of the stiffest fluid.")
    _validate_fluid(fluid_part(scene), add, P,
                    dummy_walls="dummy_particle_coupling" in chosen, discs=True)
    validate_solid(solid_part(scene), add, coupled=True)
    if not P:
        _validate_discs_in_fluid(scene, add)


def _validate_discs_in_fluid(scene: Scene, add) -> None:
    """No disc may cut into a wall group, and the discs must leave each fluid group some
    particles (they displace the fluid lattice points inside them and within the clearance
    of their surface: ``scenes.coupled.displaced_fluid``)."""
    from scipy.spatial import cKDTree

    from quanta_jax.scenes.coupled import (
        displaced_fluid,
        fluid_clearance,
        fluid_part,
        solid_part,
    )
    from quanta_jax.scenes.discs import scene_discs

    discs = scene_discs(solid_part(scene))
    centres, radii = discs["positions"], discs["radii"]
    fs = fluid_part(scene)
    for i, g in enumerate(scene.groups):
        f = f"groups[{i}] ({g.name})"
        pts = group_positions(fs, g)
        if g.kind == "fluid":
            gone = displaced_fluid(pts, centres, radii, scene.numerics.dx, fluid_clearance(scene))
            if len(pts) and gone.all():
                add(f, f"the discs displace all {len(pts)} of its particles (each takes the "
                    "lattice points inside it and near its surface): make the group larger "
                    "or the discs smaller, or move them apart.")
            continue
        dist, k = cKDTree(centres).query(pts)
        cut = dist < radii[k] * (1 - 1e-9)
        if cut.any():
            d = int(np.bincount(k[cut]).argmax())
            gd = int(discs["group"][d])
            add(f"discs[{gd}] ({scene.discs[gd].name})", f"disc {d} at ({centres[d][0]:.4g}, "
                f"{centres[d][1]:.4g}), radius {radii[d]:.4g} m, cuts into the wall group {f}: "
                f"{int(cut.sum())} wall particles lie inside the discs; move the discs "
                "into the fluid, clear of the walls.")
