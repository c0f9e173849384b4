"""Strength tests as one differentiable rollout: the peak platen stress of a uniaxial or
Brazilian test as a function of the solid parameters, for gradients and calibration.

The specimen sits between the two flat platens of ``lab.virtual_tests.platen_scene``,
closing by a fixed platen strain per step, for a fixed number of steps (no host-side stopping rule,
so the test is one ``lab.rollout.differentiable_rollout``).  The peak is the maximum over
every step of the platen stress (a subgradient at the arg-max step):

    uniaxial:   UCS = max_n F_n / (W t)              (P&C 2004 sec. 3.2)
    Brazilian:  BTS = max_n 2 F_n / (pi D t)         (Hondros; ISRM)

F_n the mean platen reaction after step n [N per metre of depth], W the specimen width,
D the disc diameter, t the thickness.  For derivatives in the bond strengths the scene
needs ``bonding.breakage = 'smooth'`` (hard breakage has d(peak)/d(strength) = 0 almost
everywhere), and mass-proportional viscous damping instead of P&C's local damping (sign(v)
in Cundall damping is piecewise constant: reverse mode misses its switching;
``tests/test_gradients.py``).  ``n_steps`` must carry the test past its peak: check with
:func:`stress_history` that the peak is not the last step.
"""
from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.driver.disc_simulation import disc_time_step
from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.ensemble import common_time_step, stack_members
from quanta_jax.lab.genesis import GenesisSpec, cached_genesis
from quanta_jax.lab.rollout import differentiable_rollout, rollout
from quanta_jax.lab.virtual_tests import MAX_PLATEN_ADVANCE, Loading, platen_load, platen_scene
from quanta_jax.scenes.model import SMOOTH_BREAKAGE_WINDOW, Solid

KINDS = ("uniaxial", "brazilian")
# the damage-rate limit t_D in steps, measured (benchmarks/strength_gradients.py): parallel
# bonds with contact dashpots and t_D = 20 give AD within a few per cent of FD (without
# dashpots the disc-scale vibrations put them up to 40 % apart); flat-joint elements break
# in cascades, and 20 steps held each back long enough to lift the small specimen's smooth
# UCS 5 % above the hard one (5 steps: 1.7 %)
BREAKAGE_STEPS = {"parallel_bonds": 20.0, "flat_joints": 5.0}
CONTACT_DAMPING = 0.5
# tiny genesis specimens (~50 discs, R 0.6-1 mm) and a loading that carries them past the
# peak (uniaxial near step 1900, Brazilian near 2900 of 3000 with Lac du Bonnet
# strengths, tau_c = 100 MPa), for gradient checks
SMALL_SPECIMENS = {
    "uniaxial": GenesisSpec("rectangle", 0.008, 0.016, r_min=0.6e-3, r_max=1.0e-3, seed=1),
    "brazilian": GenesisSpec("disc", 0.012, 0.0, r_min=0.6e-3, r_max=1.0e-3, seed=1)}
SMALL_LOADING = dict(n_steps=3000, strain_per_step=1.9e-6, viscous_damping=2e6)


@dataclasses.dataclass(frozen=True)
class StrengthTest:
    """A prepared platen test: ``sim`` (its ``params`` the starting point), ``n_steps`` and
    ``scale`` = peak stress / peak mean platen reaction [1/m]."""

    sim: object
    kind: str
    n_steps: int
    scale: float

    @property
    def dt(self) -> float:
        return self.sim.dt


def _strength_scene(positions, radii, solid: Solid, kind: str, viscous_damping: float,
                    breakage: str, breakage_window: float, contact_damping: float,
                    precision: str, bond_model: str, speed: float = 0.0,
                    breakage_time: float = 0.0, dt: float | None = None):
    solid = dataclasses.replace(solid, normal_damping=contact_damping,
                                shear_damping=contact_damping)
    dashpots = ("contact_dashpots",) if contact_damping > 0 else ()
    loading = Loading(platen_speed=speed, local_damping=0.0, precision=precision,
                      bond_model=bond_model)
    scene = platen_scene(positions, radii, solid, loading, f"{kind}_strength")
    return scene.replace(
        effects=(bond_model, "linear_contact", "wall_contacts", "viscous_damping")
        + dashpots,
        local_damping=0.0, viscous_damping=viscous_damping,
        bonding=dataclasses.replace(scene.bonding, breakage=breakage,
                                    breakage_window=breakage_window,
                                    breakage_time=breakage_time),
        numerics=dataclasses.replace(scene.numerics, dt=dt))


def _extent(positions, radii, axis: int) -> float:
    return float((positions[:, axis] + radii).max() - (positions[:, axis] - radii).min())


def _stress_scale(kind: str, width: float, thickness: float) -> float:
    return (1.0 / (width * thickness) if kind == "uniaxial"
            else 2.0 / (math.pi * width * thickness))


def _platen_speed(radii, dt: float, strain_per_step: float, height: float) -> float:
    speed = strain_per_step * height / (2.0 * dt)
    v_max = MAX_PLATEN_ADVANCE * float(np.min(radii)) / dt  # as max_platen_speed
    if speed > v_max:
        raise ValueError(f"strain_per_step = {strain_per_step:g} moves the platens faster "
                         f"than {v_max:.4g} m/s: lower it")
    return speed


def strength_test(positions, radii, solid: Solid, kind: str, n_steps: int,
                  strain_per_step: float, viscous_damping: float, breakage: str = "smooth",
                  breakage_window: float = SMOOTH_BREAKAGE_WINDOW,
                  breakage_steps: float | None = None,
                  contact_damping: float = CONTACT_DAMPING,
                  precision: str = "float64", dt: float | None = None,
                  bond_model: str = "parallel_bonds") -> StrengthTest:
    """The platen test of ``kind`` ('uniaxial': rectangle; 'brazilian': disc) on the given
    specimen: the platens close by ``strain_per_step`` (= 2 v dt / H) each time step (so
    the resolution of the loading in steps does not depend on dt), viscous damping
    c = ``viscous_damping`` [1/s], the given breakage (``breakage_steps``: the damage-rate
    limit t_D in time steps, 0 for none; default ``BREAKAGE_STEPS[bond_model]``);
    ``contact_damping`` > 0 adds contact dashpots of
    that critical-damping ratio (normal and shear), which damp the disc-scale vibrations
    that mass-proportional damping leaves.  ``dt``: a time step below the critical one
    (default: the scene's own).  ``bond_model``: 'parallel_bonds' or 'flat_joints' (the
    strengths then are the flat joints' sigma_c and c)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    positions, radii = np.asarray(positions, float), np.asarray(radii, float)
    if breakage_steps is None:
        breakage_steps = BREAKAGE_STEPS[bond_model]
    common = (solid, kind, viscous_damping, breakage, breakage_window, contact_damping,
              precision, bond_model)
    scene_dt = dt
    if dt is None:  # the time step does not depend on the platen speed
        dt = disc_time_step(_strength_scene(positions, radii, *common))
    speed = _platen_speed(radii, dt, strain_per_step, _extent(positions, radii, 1))
    sim = prepare(_strength_scene(positions, radii, *common, speed=speed,
                                  breakage_time=breakage_steps * dt, dt=scene_dt))
    scale = _stress_scale(kind, _extent(positions, radii, 0), sim.scene.thickness)
    return StrengthTest(sim=sim, kind=kind, n_steps=n_steps, scale=scale)


@dataclasses.dataclass(frozen=True)
class EnsembleStrengthTest:
    """A platen test on K specimens as one batch (``lab.ensemble``): ``ensemble`` (its
    ``sim`` the template), ``scales`` (K,) each member's peak stress / platen reaction."""

    ensemble: object
    kind: str
    n_steps: int
    scales: np.ndarray
    tests: list  # the members' own StrengthTest (sequential references)

    @property
    def dt(self) -> float:
        return self.ensemble.sim.dt


def ensemble_strength_test(specimens, solid: Solid, kind: str, n_steps: int,
                           strain_per_step: float, viscous_damping: float, **options
                           ) -> EnsembleStrengthTest:
    """:func:`strength_test` (same keywords in ``options``) on every specimen of
    ``specimens`` (objects with ``positions`` and ``radii``), at the common time step,
    stacked into one :class:`EnsembleStrengthTest` (each member's platens close at its own
    speed, the same strain per step)."""
    common = (solid, kind, viscous_damping, options.get("breakage", "smooth"),
              options.get("breakage_window", SMOOTH_BREAKAGE_WINDOW),
              options.get("contact_damping", CONTACT_DAMPING),
              options.get("precision", "float64"),
              options.get("bond_model", "parallel_bonds"))
    dt = common_time_step([disc_time_step(_strength_scene(np.asarray(sp.positions, float),
                                                          np.asarray(sp.radii, float),
                                                          *common)) for sp in specimens])
    tests = [strength_test(sp.positions, sp.radii, solid, kind, n_steps, strain_per_step,
                           viscous_damping, dt=dt, **options) for sp in specimens]
    ensemble = stack_members([t.sim for t in tests])
    return EnsembleStrengthTest(ensemble=ensemble, kind=kind, n_steps=n_steps,
                                scales=np.array([t.scale for t in tests]), tests=tests)


def small_strength_test(kind: str, solid: Solid, breakage: str = "smooth",
                        n_steps: int = 3000, **options) -> StrengthTest:
    """:func:`strength_test` on the cached ``SMALL_SPECIMENS[kind]`` with
    ``SMALL_LOADING`` (``n_steps`` overridable; ``options``: its other keywords)."""
    sp = cached_genesis(SMALL_SPECIMENS[kind])
    load = SMALL_LOADING | {"n_steps": n_steps}
    return strength_test(sp.positions, sp.radii, solid, kind, breakage=breakage,
                         **load, **options)


def _peak_rollout(sim, n_steps: int, checkpoint: str, temperature: float):
    """``peak(params, state, nbrs, scale)``: the (softmax) peak platen stress of ``n_steps``
    of ``sim.step`` from ``state`` (see :func:`differentiable_peak_stress`)."""
    def peak(params, state, nbrs, scale):
        t_load = temperature / scale  # in platen-load units

        def step(carry, nbrs, params):
            state, acc = carry
            state, nbrs = sim.step(state, nbrs, params)
            load = platen_load(state.walls)
            if temperature <= 0:
                return (state, jnp.maximum(acc, load)), nbrs
            # online softmax: the running max m only keeps exp() in range (peak_T does not
            # depend on it)
            m, z, zs = acc
            m_new = jnp.maximum(m, load)
            old, now = jnp.exp((m - m_new) / t_load), jnp.exp((load - m_new) / t_load)
            return (state, (m_new, z * old + now, zs * old + load * now)), nbrs

        state = sim.init(state, nbrs, params)
        zero = jnp.zeros((), state.u.dtype)
        start = zero if temperature <= 0 else (zero, zero, zero)
        (_, acc), _ = differentiable_rollout(step, (state, start), params, n_steps,
                                             checkpoint, nbrs=nbrs)
        return scale * (acc if temperature <= 0 else acc[2] / acc[1])

    return peak


def differentiable_peak_stress(test: StrengthTest, checkpoint: str = "nested",
                               temperature: float = 0.0):
    """``peak(params) -> ()`` the test's peak platen stress [Pa] (UCS or BTS) after
    ``test.n_steps`` steps from the initial state, differentiable in ``params`` (a
    ``SolidParams``; reverse mode with ``checkpoint`` as in ``differentiable_rollout``).
    ``temperature`` T [Pa] > 0 replaces the maximum by the softmax-weighted mean of the
    stress history s_n (n = 1 .. n_steps),

        peak_T = sum_n s_n exp(s_n / T) / sum_n exp(s_n / T),

    smooth in ``params`` also where the arg-max step jumps (the max is only a subgradient
    there); at a smooth peak s = s_max - a t^2 it lies T / 2 below s_max.  T is a fixed
    number (not a fraction of this run's peak), so that finite differences see the same
    function.  The neighbour list is the one allocated at t = 0: check
    :func:`stress_history`'s overflow guard once for a new specimen and speed."""
    sim = test.sim
    rollout_peak = _peak_rollout(sim, test.n_steps, checkpoint, temperature)
    return lambda params: rollout_peak(params, sim.state, sim.nbrs, test.scale)


def ensemble_peak_stress(test: EnsembleStrengthTest, checkpoint: str = "nested",
                         temperature: float = 0.0):
    """``peaks(params) -> (K,)`` :func:`differentiable_peak_stress` of every member of an
    :class:`EnsembleStrengthTest`, one program vmapped over the members (shared params)."""
    ens = test.ensemble
    rollout_peak = _peak_rollout(ens.sim, test.n_steps, checkpoint, temperature)
    batched = jax.vmap(rollout_peak, in_axes=(None, 0, 0, 0))
    scales = jnp.asarray(test.scales, ens.state.u.dtype)
    return lambda params: batched(params, ens.state, ens.nbrs, scales)


def forward_jacobian_peak(peak_of_values):
    """``peak_of_values(values) -> ()`` or ``(K,)`` (``values`` a (V,) array; K peaks of an
    ensemble) with a custom JVP: the
    Jacobian by forward mode along every direction at once (one vmapped ``jax.jvp``, which
    carries the tangents step by step and stores no trajectory), the tangent J @ t.  So a
    solver that linearises and transposes (optimistix's least squares) keeps only J, not the
    rollout's residuals: a long test costs ~(V + 1) rollouts of memory-free forward mode."""
    @jax.custom_jvp
    def peak(values):
        return peak_of_values(values)

    @peak.defjvp
    def _(primals, tangents):
        (x,), (t,) = primals, tangents
        basis = jnp.eye(x.shape[0], dtype=x.dtype)
        y, jac = jax.vmap(lambda e: jax.jvp(peak_of_values, (x,), (e,)),
                          out_axes=(None, 0))(basis)
        return y, jnp.tensordot(t, jac, 1)

    return peak


def stress_history(test: StrengthTest, params=None) -> dict:
    """The test's record after every step (numpy): ``stress`` [Pa] (as the peak is
    computed), ``broken`` bonds, ``damage`` (sum of bond damage; broken count with hard
    breakage); raises if the neighbour buffer overflowed."""
    sim = test.sim
    params = sim.params if params is None else params
    state = sim.init(sim.state, sim.nbrs, params)

    def observe(s, nbrs, p):
        b = s.bonds
        fj = b.flat_joint
        damage = (b.damage if b.damage is not None
                  else fj.damage if fj is not None and fj.damage is not None else ~b.intact)
        return {"stress": test.scale * platen_load(s.walls), "broken": jnp.sum(~b.intact),
                "damage": jnp.sum(damage)}

    _, _, rec = rollout(dataclasses.replace(sim, params=params), test.n_steps, observe,
                        state, sim.nbrs)
    return rec


STRENGTH_LEAVES = {"parallel_bonds": ("tensile_strength", "shear_strength"),
                   "flat_joints": ("flat_joint_tensile_strength", "flat_joint_cohesion")}


def with_strengths(params, tensile=None, shear=None, material: int = 0,
                   bond_model: str = "parallel_bonds"):
    """``params`` with the mean tensile / shear (cohesion) strength of ``material``'s
    bonds (``bond_model``'s: parallel bonds or flat joints) replaced (arrays or tracers:
    the arguments one differentiates in)."""
    for name, value in zip(STRENGTH_LEAVES[bond_model], (tensile, shear)):
        if value is not None:
            params = params.replace(**{name: getattr(params, name).at[material].set(value)})
    return params
