"""State pytrees of the solid (BPM) family: rigid discs, their bonds and their contacts.

Positions are stored as reference position + displacement (``r0 + u``).  Stiff solids move
by tiny amounts (a steel beam's bond stretches by ~1e-8 m); in float32 an absolute position
of 0.2 m resolves only ~1.5e-8 m, but a displacement of 1e-4 m resolves ~1e-11 m.  Bond and
contact kinematics therefore use ``(r0_j - r0_i) + (u_j - u_i)``, which keeps float32 runs
accurate (the cantilever reaches its beam-theory deflection in float32).  Contacts also add
``r0_lo_j - r0_lo_i``, the rounding residues of r0: a lattice rounded to float32 is off by
up to half its spacing of r0 (4.7e-10 m at 1 cm), which leaves touching discs overlapping
or apart by ~1e-9 m, as much as their elastic motion at small amplitudes.
"""
from __future__ import annotations

import enum
from typing import Optional

import jax.numpy as jnp

from quanta_jax.core.pytree import pytree_dataclass


class DiscKind(enum.IntEnum):
    """How a disc moves: integrated, held in place, or moved at a prescribed velocity."""

    FREE = 0
    FIXED = 1
    PRESCRIBED = 2


@pytree_dataclass
class FlatJointState:
    """Per-element state of flat-joint interfaces (B interfaces x N elements;
    ``physics.bpm.flat_joint``).

    ``draw`` uniform draws in [0, 1) fixed at installation that decide each element's type
    against the material's bonded and gapped fractions (so those stay parameters);
    ``mode`` (B, N) why an element broke (0 not broken, 1 tension, 2 shear), ``slip``
    (B, N) the slip offset s_e of unbonded elements [m], ``shear`` (B,) the interface's
    shear displacement u_s at the last update [m] (for the friction loss); ``damage``
    (B, N) in [0, 1] with smooth breakage (None with the hard criterion).
    """

    draw: jnp.ndarray
    mode: jnp.ndarray
    slip: jnp.ndarray
    shear: jnp.ndarray
    damage: Optional[jnp.ndarray] = None


@pytree_dataclass
class BondState:
    """Bonds (B of them; i < j) formed at the reference configuration.

    ``d0`` is r0_j - r0_i at bonding (so the bond's rest length is |d0|); ``intact`` drops to
    False for good when the bond breaks, and ``broken_mode`` records why (0 intact,
    1 tension, 2 shear) and ``broken_step`` when.  ``z_tension``/``z_shear`` are standard
    normal draws: a bond's strength is ``mean + std * z`` so that the strength mean and std
    stay differentiable parameters.  ``material`` is the bond material (that of disc i).
    ``flat_joint`` the elements of flat-joint interfaces (:class:`FlatJointState`, None
    without the effect 'flat_joints'): there ``intact`` means some element is still bonded
    and ``broken_mode``/``broken_step`` record the last element's break.
    ``damage`` (B,) in [0, 1] with smooth breakage (``physics.bpm.breakage.smooth_damage``;
    None with the hard criterion): the bond carries (1 - damage) of its force, and
    ``intact`` is damage < 1.
    """

    i: jnp.ndarray
    j: jnp.ndarray
    d0: jnp.ndarray
    material: jnp.ndarray
    z_tension: jnp.ndarray
    z_shear: jnp.ndarray
    intact: jnp.ndarray
    broken_mode: jnp.ndarray
    broken_step: jnp.ndarray
    damage: Optional[jnp.ndarray] = None
    flat_joint: Optional[FlatJointState] = None

    @property
    def count(self) -> int:
        return self.i.shape[0]

    def crack_counts(self):
        """``(tension, shear)`` breaks so far: of bonds, or of flat-joint elements."""
        modes = self.broken_mode if self.flat_joint is None else self.flat_joint.mode
        return jnp.sum(modes == 1), jnp.sum(modes == 2)


@pytree_dataclass
class ContactState:
    """Shear-spring history of the linear contact model, one entry per neighbour-list slot.

    ``shear`` is the elastic shear displacement of the contact spring (its force on disc i
    along the contact tangent is K_s * shear; incremental law, Cundall & Strack 1979);
    ``key`` = i * N + j names the pair the slot held when it was stored, so history follows
    its pair when the neighbour list is rebuilt.
    """

    shear: jnp.ndarray
    key: jnp.ndarray


@pytree_dataclass
class EnergyLedger:
    """Energy flowing in and out since t = 0 [J per metre of depth], accumulated each step.

    ``external_work`` is done on the discs by point loads, gravity, prescribed-velocity
    discs and moving walls; the losses are positive numbers (``friction`` includes that of
    wall contacts).  With kinetic and strain energy this closes the budget:
    KE + U_bond + U_contact + U_wall + losses - external_work = initial energy.
    """

    external_work: jnp.ndarray
    damping: jnp.ndarray
    friction: jnp.ndarray
    dashpot: jnp.ndarray
    breakage: jnp.ndarray


@pytree_dataclass
class WallState:
    """Flat walls (W of them, ``physics.bpm.wall_contact``): where they are, how they move,
    what they carry.

    ``offset`` (W, 2) the wall's displacement from its scene ``point`` [m] (``offset_lo``
    its rounding residue, ``quanta_jax.core.compensated``); ``velocity``
    (W, 2) [m/s] (prescribed; a lab procedure may stop a wall by setting it to 0);
    ``force`` (W, 2) the reaction: the force the discs exert on the wall (a platen's load)
    [N per metre of depth]; ``shear`` (N, W) the elastic shear displacement of each
    disc-wall contact spring (the friction history; 0 while apart).
    """

    offset: jnp.ndarray
    offset_lo: jnp.ndarray
    velocity: jnp.ndarray
    force: jnp.ndarray
    shear: jnp.ndarray


@pytree_dataclass
class DiscState:
    """All discs at one instant (N discs, 2D, thickness per the scene).

    ``r0`` reference positions and ``u`` displacements [m] (position = r0 + u); ``theta``
    rotation [rad, counter-clockwise]; ``u_lo``/``theta_lo`` the rounding residues of the
    accumulated displacement and rotation (``quanta_jax.core.compensated``); ``r0_lo`` the
    rounding residue of r0 (the scene's position minus r0; zero in float64), which contacts
    add to r0_j - r0_i (see the module docstring); ``v`` [m/s];
    ``omega`` spin [rad/s]; ``radius`` [m];
    ``mass`` [kg]; ``inertia`` [kg m^2]; ``kind`` (:class:`DiscKind`); ``material`` index;
    ``force``/``torque`` the last evaluated totals (contacts, bonds, loads, damping; on fixed
    and prescribed discs these are the reactions), ``damping_force``/``damping_torque`` the
    damping part of them (for exact energy accounting), ``t`` [s], ``step``.
    ``fluid_force`` (N, 2) / ``fluid_torque`` (N,): the load of a coupled fluid on each disc,
    held over the solid sub-steps of one fluid step (None without a fluid);
    ``fluid_impulse`` (N, 2) its time integral since t = 0 [N s per metre of depth], so a
    frame can report the mean force since the previous frame (the force of one step on a
    body from SPH particles is noisy).
    ``walls`` the scene's flat walls (:class:`WallState`), None without the effect
    'wall_contacts'.
    """

    r0: jnp.ndarray
    r0_lo: jnp.ndarray
    u: jnp.ndarray
    u_lo: jnp.ndarray
    theta: jnp.ndarray
    theta_lo: jnp.ndarray
    v: jnp.ndarray
    omega: jnp.ndarray
    radius: jnp.ndarray
    mass: jnp.ndarray
    inertia: jnp.ndarray
    kind: jnp.ndarray
    material: jnp.ndarray
    force: jnp.ndarray
    torque: jnp.ndarray
    damping_force: jnp.ndarray
    damping_torque: jnp.ndarray
    bonds: BondState
    contacts: ContactState
    energy: EnergyLedger
    t: jnp.ndarray
    step: jnp.ndarray
    fluid_force: Optional[jnp.ndarray] = None
    fluid_torque: Optional[jnp.ndarray] = None
    fluid_impulse: Optional[jnp.ndarray] = None
    walls: Optional[WallState] = None

    @property
    def n(self) -> int:
        return self.r0.shape[0]

    @property
    def r(self):
        return self.r0 + self.u
