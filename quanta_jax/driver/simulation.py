"""What every prepared scene is (:class:`Simulation`), its output :func:`schedule`, and the
preparation of a fluid scene (:func:`prepare_fluid`).  ``driver.prepare.prepare`` picks the
family; the disc and coupled families build on the pieces here and nothing here imports
them."""
from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.compose.effects import EFFECTS
from quanta_jax.compose.step import StepModel, build_step, pressure_field
from quanta_jax.core.neighbours import neighbour_list
from quanta_jax.core.params import Params
from quanta_jax.core.precision import real_dtype
from quanta_jax.core.space import Domain
from quanta_jax.core.state import Kind, ParticleState
from quanta_jax.driver.guards import fluid_health
from quanta_jax.physics.sph.eos import EQUATIONS_OF_STATE, GASES, ideal_gas_internal_energy
from quanta_jax.physics.sph.kernels import get_kernel
from quanta_jax.physics.sph.morris_walls import wall_normals
from quanta_jax.physics.sph.open_boundaries import parked
from quanta_jax.physics.sph.wall_motion import RigidMotion
from quanta_jax.scenes.coupled import potential_flow_velocity
from quanta_jax.scenes.derived import (
    cutoff,
    group_positions,
    group_spacing,
    scene_time_step_limits,
    smoothing_length,
    wall_layers_needed,
)
from quanta_jax.scenes.model import Scene
from quanta_jax.scenes.motion_law import compile_law
from quanta_jax.scenes.open_boundary import (
    boundary_particles,
    channel_walls,
    open_boundary_zones,
    run_domain_x,
)

_KINDS = {"fluid": Kind.FLUID, "wall": Kind.WALL}


@dataclasses.dataclass
class Simulation:
    """Everything a run needs, for either particle family ('fluid' or 'discs').

    ``state`` already carries the initial rates.  ``frame_fields(state, nbrs, params)``
    gives the arrays of an output frame; ``health(state)`` per-particle (finite, variation,
    escaped) for the guards, with ``variation`` compared against ``max_variation``;
    ``budget(state, nbrs, params)`` (discs) the energy budget; ``adapt`` moves per-pair
    history into a reallocated neighbour list.
    """

    scene: Scene
    model: object
    state: object
    params: object
    nbrs: object
    init: object
    step: object
    dt: float
    chunk_steps: int
    n_chunks: int
    frame_chunks: dict  # chunk index (1-based, after which a frame is written) -> time
    limits: dict
    chunk_counts: tuple = None  # steps each chunk takes (None: all take chunk_steps)
    family: str = "fluid"
    frame_fields: object = None
    health: object = None
    max_variation: float = math.inf
    budget: object = None
    adapt: object = None  # adapt(state, old_nbrs, new_nbrs) after a reallocation
    # reallocate(sim, start, end, nbrs, nbrs_end) -> (start, nbrs): several neighbour lists
    reallocate: object = None
    substeps: int = 1  # coupled scenes: solid steps per fluid step
    body_groups: tuple = ()  # coupled scenes: disc groups, in the order of body loads

    @property
    def n_steps(self) -> int:
        if self.chunk_counts is not None:
            return sum(self.chunk_counts)
        return self.chunk_steps * self.n_chunks

    def steps_in_chunk(self, c: int) -> int:
        """The steps chunk ``c`` (1-based) takes."""
        return self.chunk_steps if self.chunk_counts is None else self.chunk_counts[c - 1]


def scene_params(scene: Scene, dtype) -> Params:
    """The parameter pytree of a scene (per-material arrays, body force)."""
    m = scene.materials
    arr = lambda xs: jnp.asarray(np.array(xs, dtype=np.float64), dtype)  # noqa: E731
    return Params(
        rest_density=arr([x.density for x in m]),
        sound_speed=arr([0.0 if x.eos in GASES else x.sound_speed for x in m]),
        kinematic_viscosity=arr([x.viscosity for x in m]),
        tait_gamma=arr([x.tait_gamma for x in m]),
        background_pressure=arr([x.background_pressure for x in m]),
        body_force=arr(scene.body_force),
        body_force_ramp=jnp.asarray(scene.body_force_ramp, dtype),
        av_alpha=jnp.asarray(scene.artificial_viscosity[0], dtype),
        av_beta=jnp.asarray(scene.artificial_viscosity[1], dtype),
        density_diffusion=jnp.asarray(scene.density_diffusion, dtype),
        xsph_epsilon=jnp.asarray(scene.xsph_epsilon, dtype),
        shifting_coefficient=jnp.asarray(scene.shifting_coefficient, dtype),
        wall_repulsion=jnp.asarray(scene.wall_repulsion, dtype),
        wall_repulsion_distance=jnp.asarray(scene.wall_repulsion_range * scene.numerics.dx,
                                            dtype),
        morris_beta_max=jnp.asarray(scene.morris_beta_max, dtype),
        gas_gamma=arr([x.gas_gamma for x in m]),
        heat_g1=jnp.asarray(scene.artificial_heat[0], dtype),
        heat_g2=jnp.asarray(scene.artificial_heat[1], dtype),
        wall_motion={g.name: {k: jnp.asarray(v, dtype) for k, v in
                              (g.motion.parameters or {}).items()}
                     for g in scene.groups if g.motion is not None} or None,
    )


def wall_motions(scene: Scene) -> tuple:
    """The :class:`~quanta_jax.physics.sph.wall_motion.RigidMotion` of each wall group with
    a ``motion`` (its particles' indices follow the group order of :func:`initial_state`)."""
    out, start = [], 0
    for g in scene.groups:
        pts = group_positions(scene, g)
        if g.motion is not None:
            names = list(g.motion.parameters or {})
            x, y, th = (compile_law(getattr(g.motion, a), names) for a in ("x", "y", "theta"))
            out.append(RigidMotion(
                name=g.name, index=np.arange(start, start + len(pts)), reference=pts,
                centre=tuple(map(float, g.motion.centre)),
                law=lambda t, p, x=x, y=y, th=th: (x(t, p), y(t, p), th(t, p))))
        start += len(pts)
    return tuple(out)


def hydrostatic_density(scene: Scene, group, pts) -> np.ndarray:
    """Density of a liquid at rest under the vertical body force g_y: p = p_b - rho0 g_y
    (y_top - y), the surface at the top edge of the group's box, through the inverse EOS."""
    mt = scene.materials[scene.material_index(group.material)]
    depth = float(group.box[1][1]) - pts[:, 1]
    p = mt.background_pressure - mt.density * float(scene.body_force[1]) * depth
    inverse = EQUATIONS_OF_STATE[mt.eos][1]
    return np.asarray(inverse(p, mt.density, mt.sound_speed, mt.tait_gamma,
                              mt.background_pressure), float)


def has_gas(scene: Scene) -> bool:
    return any(m.eos in GASES for m in scene.materials)


def initial_state(scene: Scene, dtype, discs=None) -> ParticleState:
    """Particles of every group, in group order (``discs``: the ``(centres, radii,
    velocities)`` of the discs a group with ``flow_past_discs`` starts flowing past).  In a
    scene with a gas every particle carries a specific internal energy e (gas groups:
    pressure / ((gamma - 1) density); liquid particles: 0, unused); its rate ``de`` is set
    by the step's ``init`` when the scene has the energy equation.  Optional fields only
    where the effects need them."""
    r, v, kind, mat, rho, e, normal, depth, spacing = [], [], [], [], [], [], [], [], []
    for g in scene.groups:
        pts = group_positions(scene, g)
        if g.kind == "wall":
            nrm, dep = wall_normals(pts, *(np.asarray(c, np.float64) for c in g.box))
        else:
            nrm, dep = np.zeros_like(pts), np.zeros(len(pts))
        normal.append(nrm)
        depth.append(dep)
        n = len(pts)
        m = scene.material_index(g.material)
        r.append(pts)
        if g.flow_past_discs:
            v.append(potential_flow_velocity(pts, g.velocity, *discs))
        else:
            v.append(np.tile(np.array(g.velocity, dtype=np.float64), (n, 1)))
        kind.append(np.full(n, int(_KINDS[g.kind]), np.int32))
        mat.append(np.full(n, m, np.int32))
        mt = scene.materials[m]
        rho.append(hydrostatic_density(scene, g, pts) if g.hydrostatic
                   else np.full(n, mt.density))
        spacing.append(np.full(n, group_spacing(scene, g)))
        e.append(np.full(n, ideal_gas_internal_energy(g.pressure, mt.density, mt.gas_gamma)
                         if mt.eos in GASES else 0.0))
    if scene.open_boundary is not None:
        zones = open_boundary_zones(scene)
        # buffers and spare particles, then a walled channel's walls: lattice particles of
        # the boundary's material at its rest density
        parts = [(*boundary_particles(scene, zones), Kind.FLUID)]
        if scene.open_boundary.walls:
            pts = channel_walls(scene, zones)
            parts.append((pts, np.zeros_like(pts), Kind.WALL))
        for pts, vel, k in parts:
            n = len(pts)
            r.append(pts)
            v.append(vel)
            kind.append(np.full(n, int(k), np.int32))
            mat.append(np.full(n, zones.material, np.int32))
            rho.append(np.full(n, scene.materials[zones.material].density))
            spacing.append(np.full(n, scene.numerics.dx))
            e.append(np.full(n, zones.energy))
            normal.append(np.zeros_like(pts))
            depth.append(np.zeros(n))
    rho, spacing = np.concatenate(rho), np.concatenate(spacing)
    n = len(rho)
    state = ParticleState(
        r=jnp.asarray(np.concatenate(r), dtype), v=jnp.asarray(np.concatenate(v), dtype),
        rho=jnp.asarray(rho, dtype), mass=jnp.asarray(rho * spacing**2, dtype),
        kind=jnp.asarray(np.concatenate(kind)), material=jnp.asarray(np.concatenate(mat)),
        dv=jnp.zeros((n, 2), dtype), drho=jnp.zeros(n, dtype),
        t=jnp.asarray(0.0, dtype), step=jnp.asarray(0, jnp.int32))
    if "smoothing_length_evolution" in scene.effects:
        h = jnp.asarray(scene.numerics.h_over_dx * spacing, dtype)
        state = state.replace(h=h, dh=jnp.zeros_like(h))
    if "morris_walls" in scene.effects:
        state = state.replace(wall_normal=jnp.asarray(np.concatenate(normal), dtype),
                              wall_depth=jnp.asarray(np.concatenate(depth), dtype))
    if any(EFFECTS[e].drift is not None for e in scene.effects if e in EFFECTS):
        state = state.replace(drift=jnp.zeros((n, 2), dtype))
    if has_gas(scene):
        state = state.replace(e=jnp.asarray(np.concatenate(e), dtype))
    if scene.open_boundary is not None:
        state = state.replace(unplaced=jnp.asarray(0, jnp.int32))
    if any(g.motion is not None for g in scene.groups):
        state = state.replace(wall_acceleration=jnp.zeros((n, 2), dtype))
    return state


def output_times(scene: Scene) -> list:
    num = scene.numerics
    if num.output_times is not None:
        ts = list(num.output_times)
    else:
        k = int(math.floor(num.t_end / num.output_every * (1 + 1e-9)))
        ts = [num.output_every * (i + 1) for i in range(k)]
    if abs(ts[-1] - num.t_end) > 1e-9 * num.t_end:
        ts.append(num.t_end)
    return ts


@dataclasses.dataclass(frozen=True)
class Schedule:
    """How a run covers its output times: ``dt`` [s]; the scan length ``chunk_steps``;
    ``counts``: the steps each chunk takes (``None``: all take ``chunk_steps``);
    ``frames``: chunk index (1-based, after which a frame is written) -> output time [s]."""

    dt: float
    chunk_steps: int
    n_chunks: int
    frames: dict
    counts: tuple = None


def schedule(times: list, dt_max: float, max_chunk: int) -> Schedule:
    """Choose dt <= dt_max and chunks so that every output time ends a chunk.

    Exact times first: dt divides the greatest common divisor q of the output times (to
    1e-5 of the last time), so every frame lands on its time.  Where that would cut dt below
    ``0.9 dt_max`` (an end time that is not a multiple of ``output_every``, irregular
    ``output_times``), dt stays at ``dt_max`` instead and each frame is the state at the
    step nearest its time (within dt / 2, the first step at the earliest; the frame's ``t``
    is the state's time): output times never shrink the step, unless the whole run is
    shorter than one.  Each stretch between frames is cut into near-equal chunks
    of at most ``max_chunk`` steps, so frames close in time do not make every chunk short;
    where all chunks come out equal they share one scan length.
    """
    t_ref = times[-1]
    fr = [Fraction(t / t_ref).limit_denominator(100000) for t in times]
    den = math.lcm(*[f.denominator for f in fr])
    q = float(Fraction(math.gcd(*[int(f * den) for f in fr]), den) * t_ref)
    steps_q = max(1, math.ceil(q / dt_max * (1 - 1e-12)))
    # steps per quantum: a multiple of its chunks, which stay within max_chunk
    n_sub = max(1, math.ceil(steps_q / max_chunk))
    steps_q = math.ceil(steps_q / n_sub) * n_sub
    if q / steps_q >= 0.9 * dt_max or t_ref < dt_max:  # (a run shorter than one step)
        dt, ends = q / steps_q, [int(round(t / q)) * steps_q for t in times]
    else:  # output times closer than a step share one frame
        dt, ends = dt_max, [max(1, round(t / dt_max)) for t in times]
    counts, frames, done = [], {}, 0
    for end, t in zip(ends, times):
        if end > done:
            pieces = math.ceil((end - done) / max_chunk)
            counts += [(end - done) // pieces + (i < (end - done) % pieces)
                       for i in range(pieces)]
            done = end
        frames[len(counts)] = t
    length = max(counts)
    uniform = all(n == length for n in counts)
    return Schedule(dt, length, len(counts), frames, None if uniform else tuple(counts))


def scene_domain(scene: Scene) -> Domain:
    """The run's domain: the scene's, extended in x by the open boundaries' buffers and
    parking lattice, and in y by a walled channel's walls."""
    lo, hi = list(map(float, scene.domain.lo)), list(map(float, scene.domain.hi))
    if scene.open_boundary is not None:
        lo[0], hi[0] = run_domain_x(open_boundary_zones(scene))
        if scene.open_boundary.walls:  # room for the channel walls
            ext = wall_layers_needed(scene) * scene.numerics.dx
            lo[1], hi[1] = lo[1] - ext, hi[1] + ext
    return Domain(tuple(lo), tuple(hi), tuple(scene.domain.periodic))


def step_model(scene: Scene, dt: float, wall_reactions: bool = False,
               kind=None) -> StepModel:
    """The static SPH step description of a fluid scene, with its neighbour list.
    ``kind``: the particles' kinds; where a wall-only sum runs (Adami's walls, the wall
    reactions) the list then keeps the fluid-wall pairs first, for it to sum over."""
    num = scene.numerics
    domain = scene_domain(scene)
    h = smoothing_length(scene)
    wall_sums = wall_reactions or "adami_walls" in scene.effects
    walls = np.asarray(kind) == Kind.WALL if kind is not None and wall_sums else None
    nfns = neighbour_list(domain, cutoff(scene), num.skin * h, num.capacity_multiplier,
                          num.neighbour_search, walls)
    zones = None if scene.open_boundary is None else open_boundary_zones(scene)
    return StepModel(domain=domain, kernel=get_kernel(num.kernel), h=h, dt=dt,
                     effects=tuple(scene.effects), eos=tuple(m.eos for m in scene.materials),
                     neighbours=nfns, wall_reactions=wall_reactions, open_boundary=zones,
                     h_over_dx=num.h_over_dx, walls_weigh_density=has_gas(scene),
                     wall_motion=wall_motions(scene))


def prepare_fluid(scene: Scene) -> Simulation:
    """Build a fluid scene (already validated): initial state, parameters, step, schedule."""
    num = scene.numerics
    dtype = real_dtype(num.precision)
    state = initial_state(scene, dtype)
    params = scene_params(scene, dtype)
    limits = scene_time_step_limits(scene)
    dt_max = num.dt if num.dt is not None else min(limits.values())
    plan = schedule(output_times(scene), dt_max, num.max_chunk_steps)
    dt = plan.dt
    model = step_model(scene, dt, kind=state.kind)
    domain, nfns, h = model.domain, model.neighbours, model.h
    init, step = build_step(model)
    init = jax.jit(init)  # op by op it compiles hundreds of small kernels
    nbrs = nfns.allocate(state.r)
    state = init(state, nbrs, params)
    rest = params.rest_density

    def frame_fields(s, n, prm):
        out = {"r": s.r, "v": s.v, "rho": s.rho, "p": pressure_field(model, s, n, prm)}
        if s.unplaced is not None:
            out["active"] = (~parked(model.open_boundary, s.r)).astype(jnp.int8)  # spares: 0
        return out | ({"e": s.e} if s.e is not None else {})

    gas = None
    if has_gas(scene):
        gas = (jnp.asarray([m.eos in GASES for m in scene.materials]), params.gas_gamma,
               dt, h, cutoff(scene) / model.kernel.support)

    return Simulation(scene=scene, model=model, state=state, params=params, nbrs=nbrs,
                      init=init, step=step, dt=dt, chunk_steps=plan.chunk_steps,
                      n_chunks=plan.n_chunks, frame_chunks=plan.frames,
                      chunk_counts=plan.counts, limits=limits, family="fluid",
                      frame_fields=frame_fields,
                      health=lambda s: fluid_health(s, rest, domain, gas),
                      max_variation=num.max_density_variation)
