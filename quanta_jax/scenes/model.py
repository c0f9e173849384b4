"""The scene data model.  A scene is plain data: it can be written as TOML, built in
Python, and is checked by :func:`quanta_jax.scenes.validate.validate` before any compute.

Units are SI throughout; the 2D model has unit out-of-plane thickness (masses per metre).
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from pathlib import Path
from typing import Optional

import tomli_w
import tomllib


class SceneFormatError(ValueError):
    """A scene file that cannot be read into the data model (unknown key, wrong type)."""


@dataclasses.dataclass(frozen=True)
class SceneDomain:
    """Box ``lo``..``hi`` [m]; ``periodic`` per axis (x, y)."""

    lo: tuple
    hi: tuple
    periodic: tuple = (False, False)


@dataclasses.dataclass(frozen=True)
class Material:
    """A fluid.  ``viscosity`` is kinematic (nu, m^2/s); ``eos`` is 'tait', 'linear' or
    'ideal_gas'.

    Liquids ('tait', 'linear'): ``density`` is the rest density rho0 and ``sound_speed`` the
    artificial sound speed c0 (required).  Gases ('ideal_gas', p = (gamma - 1) rho e):
    ``density`` is the initial density of the material's particles, ``gas_gamma`` the ratio
    of specific heats, and ``sound_speed`` is left out (it is local, sqrt(gamma p / rho));
    each gas group gives its initial ``pressure``.
    """

    name: str
    density: float
    sound_speed: Optional[float] = None
    viscosity: float = 0.0
    eos: str = "tait"
    tait_gamma: float = 7.0
    background_pressure: float = 0.0
    gas_gamma: float = 1.4


@dataclasses.dataclass(frozen=True)
class WallMotion:
    """Prescribed rigid motion of a wall group (``[groups.motion]``;
    ``physics.sph.wall_motion``): the group's particles, placed by ``box``/``frame`` at
    t = 0, move by the displacement (``x``, ``y``) [m] and turn by ``theta`` [rad]
    (counter-clockwise) about ``centre`` [m], each an expression of the time ``t`` [s] such
    as ``"0.5 * stroke * sin(2 * pi * t / period) * tanh(t / ramp)**2"``; all three must be
    0 at t = 0.  Expressions may use numbers, + - * / **, comparisons, pi, the functions
    sin cos tan sinh cosh tanh exp log sqrt abs min max where, and the names of
    ``parameters`` (a table of numbers), which become arrays of the parameter pytree
    (``Params.wall_motion[group][name]``) that ``jax.grad`` and sweeps reach.  Velocity
    and acceleration are the law's time derivatives.  Needs the 'adami_walls' wall model
    (the wall pressure then includes the wall's acceleration)."""

    x: str = "0"  # displacement along x [m], an expression of t
    y: str = "0"  # displacement along y [m], an expression of t
    theta: str = "0"  # rotation about centre [rad], an expression of t
    centre: tuple = (0.0, 0.0)  # rotation centre at t = 0 [m]
    parameters: Optional[dict] = None  # names used in the expressions -> numbers


@dataclasses.dataclass(frozen=True)
class Group:
    """Particles filling ``box`` = [[x0, y0], [x1, y1]] on the scene lattice (spacing dx).

    ``kind`` is 'fluid' or 'wall'.  With ``frame`` (a list of sides from 'bottom', 'top',
    'left', 'right') the group is instead ``layers`` rows of wall particles around ``box``
    on those sides (``layers`` defaults to enough rows to fill one kernel support).
    ``velocity`` is the initial velocity (fluid) or prescribed velocity (wall).
    ``pressure`` [Pa]: initial pressure of a group of an ideal-gas material (required there,
    not allowed for liquids); the specific internal energy starts at
    e = pressure / ((gas_gamma - 1) density).
    ``spacing`` [m] replaces numerics.dx for this group (its particles then have mass
    density * spacing^2 and h = h_over_dx * spacing; needs 'smoothing_length_evolution'), e.g.
    equal-mass particles on both sides of a density jump.
    ``hydrostatic``: a liquid group starts at rest in hydrostatic balance with the scene's
    body force, p = rho0 g . (r_top - r) with r_top on the top edge of ``box`` (its density
    from the inverse EOS), so a tank needs no gravity ramp to settle.
    ``flow_past_discs``: the fluid group starts in the potential flow past the scene's
    discs (each at its initial velocity) with ``velocity`` as its far field
    (:func:`quanta_jax.scenes.coupled.potential_flow_velocity`) instead of uniformly, so
    no particle starts moving into a disc: a supersonic impulsive start drives the first
    gas layer into the body faster than a step resolves.
    ``motion`` (a wall group's ``[groups.motion]`` table, :class:`WallMotion`): the group
    moves as a rigid body by a prescribed law of time (a piston or flap wavemaker, a gate).
    """

    name: str
    kind: str
    material: str
    box: tuple
    velocity: tuple = (0.0, 0.0)
    frame: Optional[tuple] = None
    layers: Optional[int] = None
    pressure: Optional[float] = None
    spacing: Optional[float] = None
    hydrostatic: bool = False
    flow_past_discs: bool = False
    motion: Optional[WallMotion] = None


@dataclasses.dataclass(frozen=True)
class Solid:
    """A BPM solid material (Potyondy & Cundall 2004 micro-parameters; SI units).

    Contact: ``contact_modulus`` E_c [Pa], ``contact_stiffness_ratio`` k_n/k_s,
    ``friction`` mu, ``normal_damping``/``shear_damping`` dashpot critical-damping ratios.
    Parallel bond: ``bond_modulus`` E_bar [Pa], ``bond_stiffness_ratio`` k_bar_n/k_bar_s,
    ``bond_radius_multiplier`` lambda_bar, ``tensile_strength`` (+ ``_std``) sigma_bar_c
    [Pa], ``shear_strength`` (+ ``_std``) tau_bar_c [Pa], ``moment_contribution`` beta_bar;
    with ``bond_friction_angle`` phi_bar [deg] > 0 the shear strength is PFC 5's
    c_bar - sigma_bar tan(phi_bar), ``shear_strength`` then being the cohesion c_bar.
    Contact bond: ``contact_bond_normal_strength``/``contact_bond_shear_strength`` [N].
    Flat joint (effect 'flat_joints', ``physics.bpm.flat_joint``): ``flat_joint_elements`` N
    per interface (static; the same for every solid), ``flat_joint_modulus`` E* [Pa],
    ``flat_joint_stiffness_ratio`` k_n/k_s, ``flat_joint_radius_multiplier`` lambda,
    ``flat_joint_tensile_strength`` (+ ``_std``) sigma_c [Pa], ``flat_joint_cohesion``
    (+ ``_std``) c [Pa], ``flat_joint_friction_angle`` phi_b [deg], ``flat_joint_friction``
    mu of unbonded elements, ``flat_joint_gap`` g0 [m] of gapped elements,
    ``flat_joint_bonded_fraction`` phi_B and ``flat_joint_gapped_fraction`` phi_G of the
    elements (drawn per element with the scene seed; the rest are slits: unbonded, no gap).
    """

    name: str
    density: float
    contact_modulus: float = 0.0
    contact_stiffness_ratio: float = 1.0
    friction: float = 0.0
    normal_damping: float = 0.0
    shear_damping: float = 0.0
    bond_modulus: float = 0.0
    bond_stiffness_ratio: float = 1.0
    bond_radius_multiplier: float = 1.0
    tensile_strength: float = math.inf
    tensile_strength_std: float = 0.0
    shear_strength: float = math.inf
    shear_strength_std: float = 0.0
    moment_contribution: float = 1.0
    bond_friction_angle: float = 0.0
    contact_bond_normal_strength: float = math.inf
    contact_bond_shear_strength: float = math.inf
    flat_joint_elements: int = 2
    flat_joint_modulus: float = 0.0
    flat_joint_stiffness_ratio: float = 1.0
    flat_joint_radius_multiplier: float = 1.0
    flat_joint_tensile_strength: float = math.inf
    flat_joint_tensile_strength_std: float = 0.0
    flat_joint_cohesion: float = math.inf
    flat_joint_cohesion_std: float = 0.0
    flat_joint_friction_angle: float = 0.0
    flat_joint_friction: float = 0.0
    flat_joint_gap: float = 0.0
    flat_joint_bonded_fraction: float = 1.0
    flat_joint_gapped_fraction: float = 0.0


@dataclasses.dataclass(frozen=True)
class DiscGroup:
    """Rigid discs of one solid material.

    Placement, one of: ``packing`` ('square' or 'hex') filling ``box`` with discs of
    ``radius``; explicit ``positions`` [[x, y], ...] with ``radii``; or a specimen ``file``
    (HDF5 with datasets ``positions`` and ``radii``, as written by material genesis).
    ``kind``: 'free' (integrated), 'fixed' (never moves) or 'prescribed' (moves at
    ``velocity``/``spin`` throughout, e.g. a platen).  ``velocity``/``spin`` are the initial
    values of free discs.
    """

    name: str
    material: str
    kind: str = "free"
    packing: Optional[str] = None
    box: Optional[tuple] = None
    radius: Optional[float] = None
    positions: Optional[tuple] = None
    radii: Optional[tuple] = None
    file: Optional[str] = None
    velocity: tuple = (0.0, 0.0)
    spin: float = 0.0


SMOOTH_BREAKAGE_WINDOW = 0.05  # lab.strength measures this against the hard criterion


@dataclasses.dataclass(frozen=True)
class Bonding:
    """Which touching discs are bonded at t = 0: pairs from ``groups`` (all disc groups if
    omitted) whose gap is at most ``gap`` times the smaller radius; how they break:
    ``breakage`` 'hard' (a bond is deleted when a stress reaches its strength) or 'smooth'
    (parallel bonds and flat-joint elements soften over the relative stress window
    ``breakage_window`` above the strength, so the peak load is differentiable in the
    strengths; ``physics.bpm.breakage``, ``physics.bpm.flat_joint``); ``breakage_time``
    [s] > 0 rate-limits smooth damage (a bond takes at least that long to break; 0: no
    limit)."""

    groups: Optional[tuple] = None
    gap: float = 1e-6
    breakage: str = "hard"
    breakage_window: float = SMOOTH_BREAKAGE_WINDOW
    breakage_time: float = 0.0


@dataclasses.dataclass(frozen=True)
class PointLoad:
    """A force [N per metre of depth] and moment on the discs of ``group`` inside
    ``region`` [[x0, y0], [x1, y1]] (all of the group if omitted), shared equally; it
    reaches full size over the scene's ``load_ramp``."""

    name: str
    group: str
    force: tuple = (0.0, 0.0)
    moment: float = 0.0
    region: Optional[tuple] = None


@dataclasses.dataclass(frozen=True)
class Wall:
    """A flat wall for discs (effect 'wall_contacts'; ``physics.bpm.wall_contact``): the
    infinite line through ``point`` [m] with unit ``normal`` pointing toward the discs,
    moving at ``velocity`` [m/s] throughout (a platen); its contacts use the linear law of
    the solid ``material`` (k_n = 2 t E_c, k_s = k_n / kappa, friction mu)."""

    name: str
    point: tuple
    normal: tuple
    material: str
    velocity: tuple = (0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class OpenBoundary:
    """Inflow at x = domain.lo[0] and outflow at x = domain.hi[0], the flow along +x, the
    y axis periodic, or between walls (Federico et al. 2012; ``physics.sph.open_boundaries``).

    The inflow buffer (one kernel support thick, left of the domain) imposes the velocity
    ``velocity`` [m/s] (uniform) or, with ``profile`` [[y, u], ...], u(y) interpolated
    linearly, on particles of ``material``.  With ``pressure`` [Pa] it imposes their
    density too (liquids: through the inverse EOS; gases: required, e = p / ((gamma - 1)
    rho)); without it (liquids) their density follows the continuity equation.  The outflow
    buffer (right of the domain) keeps the velocity of what enters it and imposes the
    density at ``outflow_pressure`` [Pa] (liquids: default the background pressure; gases:
    without it the density is frozen, as a supersonic outflow needs).  ``pool`` spare
    particles (default: four lattice columns, and at least 6 % of the domain's lattice)
    wait in a parking lattice beyond the outflow to be spawned at the inflow.  The fluid
    groups fill the domain itself.  ``ramp`` [s]: the inflow velocity rises smoothly from 0
    over this time (the fluid then starts at rest); 0 starts it impulsively, with the fluid
    groups already moving.
    ``walls = true``: no-slip walls on y = domain.lo[1] and y = domain.hi[1] (a walled
    channel; the y axis then not periodic, Adami's walls), one kernel support thick, running
    through both buffers; with ``parabolic = true`` the inflow is the developed profile
    u(y) = 1.5 U (1 - (2 (y - y_c) / H)^2) of mean speed U = ``velocity``.
    """

    material: str
    velocity: Optional[float] = None
    profile: Optional[tuple] = None
    pressure: Optional[float] = None
    outflow_pressure: Optional[float] = None
    pool: Optional[int] = None
    ramp: float = 0.0
    walls: bool = False  # no-slip walls along y = lo and y = hi, buffers included
    parabolic: bool = False  # velocity is the mean speed of a parabolic inflow (walls only)


@dataclasses.dataclass(frozen=True)
class Numerics:
    """Discretisation and run control.

    dx: particle spacing [m]; h = h_over_dx * dx; kernel name; dt: fixed step [s] or None
    for the automatic stable step (cfl scales the acoustic limit); t_end [s]; frames every
    ``output_every`` [s] or at the listed ``output_times``; precision 'float32'/'float64';
    skin: neighbour-list skin in units of h; capacity_multiplier: spare room in the pair
    buffer; neighbour_search: 'half_stencil' (default) or 'jax_md' (jax-md's own cell-list
    search, 2-3x slower to rebuild; ``core.neighbours``); max_density_variation:
    |rho/rho0 - 1| above which a run is stopped as unstable.
    Discs: dt_safety multiplies the critical disc time step; contact_skin is the contact
    neighbour-list skin in units of the mean radius; stop_kinetic_ratio ends a quasi-static
    run once all loads are at full size and kinetic / strain energy falls below it.
    checkpoint_every: the run file takes a checkpoint (``io.checkpoint``: all a run needs to
    resume, ``quanta run --resume``) after every this many frames; 0: none.
    dx is needed only by fluid scenes.
    """

    t_end: float
    dx: Optional[float] = None
    output_every: Optional[float] = None
    output_times: Optional[tuple] = None
    kernel: str = "cubic_spline"
    h_over_dx: float = 1.3
    dt: Optional[float] = None
    cfl: float = 0.25
    precision: str = "float32"
    skin: float = 0.3
    capacity_multiplier: float = 1.25
    neighbour_search: str = "half_stencil"
    max_chunk_steps: int = 1000
    max_density_variation: float = 0.3
    dt_safety: float = 0.8
    contact_skin: float = 0.5
    stop_kinetic_ratio: Optional[float] = None
    checkpoint_every: int = 1


@dataclasses.dataclass(frozen=True)
class Scene:
    """A complete case: domain, materials, particle groups, effects, forces, numerics."""

    name: str
    domain: SceneDomain
    effects: tuple
    numerics: Numerics
    materials: tuple = ()
    groups: tuple = ()
    solids: tuple = ()
    discs: tuple = ()
    bonding: Bonding = Bonding()
    loads: tuple = ()
    walls: tuple = ()
    description: str = ""
    body_force: tuple = (0.0, 0.0)
    body_force_ramp: float = 0.0
    artificial_viscosity: tuple = (0.0, 0.0)  # (alpha, beta), with the effect of that name
    density_diffusion: float = 0.1  # delta, with the effect 'delta_sph'
    xsph_epsilon: float = 0.5  # eps, with the effect 'xsph'
    shifting_coefficient: float = 2.0  # A, with the effect 'particle_shifting'
    wall_repulsion: float = 0.0  # D [m^2/s^2], with the effect 'repulsive_walls'
    wall_repulsion_range: float = 1.0  # r0 / dx of 'repulsive_walls' (Monaghan: 1)
    morris_beta_max: float = 1.5  # no-slip extrapolation cap, with 'morris_walls'
    artificial_heat: tuple = (0.0, 0.0)  # (g1, g2), with an artificial_heat_* effect
    thickness: float = 1.0  # out-of-plane thickness of discs [m]
    local_damping: float = 0.0  # alpha, with the effect 'local_damping'
    viscous_damping: float = 0.0  # c [1/s], with the effect 'viscous_damping'
    load_ramp: float = 0.0  # ramp time of point loads [s]
    bond_radius_rule: str = "quanta"  # 'quanta' or 'pfc' (physics.bpm.parallel_bond)
    seed: int = 0  # random draws (bond strengths)
    # k_n [N/m per metre] of 'momentum_exchange_coupling'; None: rho c^2 of the stiffest fluid
    coupling_stiffness: Optional[float] = None
    open_boundary: Optional[OpenBoundary] = None  # inflow/outflow along x

    def replace(self, **changes) -> "Scene":
        return dataclasses.replace(self, **changes)

    def with_numerics(self, **changes) -> "Scene":
        return dataclasses.replace(self, numerics=dataclasses.replace(self.numerics, **changes))

    def material_index(self, name: str) -> int:
        return [m.name for m in self.materials].index(name)

    def solid_index(self, name: str) -> int:
        return [m.name for m in self.solids].index(name)

    @property
    def has_fluid(self) -> bool:
        return bool(self.groups)

    @property
    def has_discs(self) -> bool:
        return bool(self.discs)

    # -- TOML ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return _strip_none(dataclasses.asdict(self))

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    @classmethod
    def from_dict(cls, data: dict) -> "Scene":
        """Build a scene from plain data; raises :class:`SceneFormatError` (unknown or
        missing key) or ``SceneError`` (a value of the wrong type or shape)."""
        from quanta_jax.scenes.field_types import SceneError, field_type_problems

        scene = _build(cls, data, "")
        problems = field_type_problems(scene)
        if problems:
            raise SceneError(data.get("name", "?"), problems)
        return scene

    @classmethod
    def from_toml(cls, text: str) -> "Scene":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SceneFormatError(f"scene is not valid TOML: {err}") from err
        return cls.from_dict(data)

    @classmethod
    def load(cls, path) -> "Scene":
        return cls.from_toml(Path(path).read_text())


_NESTED = {"domain": SceneDomain, "numerics": Numerics, "bonding": Bonding,
           "open_boundary": OpenBoundary}
_NESTED_IN = {(Group, "motion"): WallMotion}  # tables inside a table of a list
_LISTS = {"materials": Material, "groups": Group, "solids": Solid, "discs": DiscGroup,
          "loads": PointLoad, "walls": Wall}


def _strip_none(x):
    if isinstance(x, dict):
        return {k: _strip_none(v) for k, v in x.items() if v is not None}
    if isinstance(x, (list, tuple)):
        return [_strip_none(v) for v in x]
    return x


def _tuplify(x):
    return tuple(_tuplify(v) for v in x) if isinstance(x, list) else x


def _build(cls, data, where):
    if not isinstance(data, dict):
        raise SceneFormatError(f"{where or 'scene'}: must be a table, got "
                               f"{type(data).__name__}.")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        k = unknown[0]
        close = difflib.get_close_matches(k, fields, n=1)
        hint = f" Did you mean '{close[0]}'?" if close else ""
        raise SceneFormatError(
            f"{where + '.' if where else ''}{k}: unknown key.{hint} "
            f"Allowed keys: {', '.join(fields)}.")
    required = [n for n, f in fields.items()
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    missing = [n for n in required if n not in data]
    if missing:
        raise SceneFormatError(
            f"{where + '.' if where else ''}{missing[0]}: required key is missing.")
    kw = {}
    for k, v in data.items():
        path = f"{where}.{k}" if where else k
        if cls is Scene and k in _NESTED:
            kw[k] = _build(_NESTED[k], v, path)
        elif (cls, k) in _NESTED_IN:
            kw[k] = _build(_NESTED_IN[(cls, k)], v, path)
        elif cls is Scene and k in _LISTS:
            if not isinstance(v, list):
                raise SceneFormatError(f"{path}: must be an array of tables ([[{k}]]).")
            kw[k] = tuple(_build(_LISTS[k], item, f"{path}[{i}]") for i, item in enumerate(v))
        else:
            kw[k] = _tuplify(v)
    return cls(**kw)
