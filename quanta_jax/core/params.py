"""The parameter pytree: every number a user may differentiate (``jax.grad``) or sweep
(``jax.vmap``).  Static choices (kernel, effect list, sizes) are not here: they live in the
scene and are fixed at trace time.

Per-material arrays have one entry per scene material, indexed by ``ParticleState.material``.
"""
from __future__ import annotations

from typing import Optional

import jax.numpy as jnp

from quanta_jax.core.pytree import pytree_dataclass


@pytree_dataclass
class Params:
    """Calibratable numbers.

    rest_density: (M,) rest density rho0 [kg/m^3]
    sound_speed: (M,) artificial sound speed c0 [m/s]
    kinematic_viscosity: (M,) nu [m^2/s]
    tait_gamma: (M,) Tait exponent (7 for water)
    background_pressure: (M,) added to the EOS pressure [Pa]
    body_force: (2,) acceleration g [m/s^2]
    body_force_ramp: () time over which g is ramped smoothly from 0 [s] (0 = no ramp)
    av_alpha, av_beta: () artificial viscosity coefficients (Monaghan & Gingold 1983)
    density_diffusion: () delta of the delta-SPH term (Molteni & Colagrossi 2009)
    xsph_epsilon: () eps of the XSPH correction (Monaghan 1989)
    shifting_coefficient: () A of particle shifting, D = A h U_max dt (Skillen et al. 2013)
    wall_repulsion, wall_repulsion_distance: () D [m^2/s^2] and r0 [m] of repulsive
    boundary particles (Monaghan 1994)
    morris_beta_max: () cap of the no-slip extrapolation factor (Morris et al. 1997)
    gas_gamma: (M,) ratio of specific heats of ideal-gas materials (1.4 for air)
    heat_g1, heat_g2: () artificial heat coefficients (Monaghan 1992; Fulk 1994; see
        ``physics.sph.energy``)
    wall_motion: {group: {parameter: ()}} the parameters of each moving wall group's motion
        law (``physics.sph.wall_motion``; units as the scene gives them); None without one
    """

    rest_density: jnp.ndarray
    sound_speed: jnp.ndarray
    kinematic_viscosity: jnp.ndarray
    tait_gamma: jnp.ndarray
    background_pressure: jnp.ndarray
    body_force: jnp.ndarray
    body_force_ramp: jnp.ndarray
    av_alpha: jnp.ndarray
    av_beta: jnp.ndarray
    density_diffusion: jnp.ndarray
    xsph_epsilon: jnp.ndarray
    shifting_coefficient: jnp.ndarray
    wall_repulsion: jnp.ndarray
    wall_repulsion_distance: jnp.ndarray
    morris_beta_max: jnp.ndarray
    gas_gamma: jnp.ndarray
    heat_g1: jnp.ndarray
    heat_g2: jnp.ndarray
    wall_motion: Optional[dict] = None


@pytree_dataclass
class SolidParams:
    """Calibratable numbers of the BPM discs, per solid material (S,) unless noted.

    Linear contact (Cundall & Strack 1979; PFC 5 deformability form):
      contact_modulus E_c [Pa], contact_stiffness_ratio k_n/k_s, friction mu,
      normal_damping / shear_damping: critical damping ratios of the contact dashpots.
    Parallel bond (Potyondy & Cundall 2004, their 8 parameters):
      bond_modulus E_bar [Pa], bond_stiffness_ratio k_bar_n/k_bar_s,
      bond_radius_multiplier lambda_bar, tensile_strength / tensile_strength_std
      sigma_bar_c [Pa], shear_strength / shear_strength_std tau_bar_c [Pa],
      moment_contribution beta_bar, bond_friction_angle phi_bar [rad] (PFC 5 shear strength
      c_bar - sigma_bar tan phi_bar with c_bar = shear_strength; 0 gives P&C 2004).
    Contact bond: contact_bond_normal_strength / contact_bond_shear_strength [N].
    Flat joint (Potyondy 2012; PFC fj_* properties): flat_joint_modulus E* [Pa],
      flat_joint_stiffness_ratio k_n/k_s, flat_joint_radius_multiplier lambda,
      flat_joint_tensile_strength / _std sigma_c [Pa], flat_joint_cohesion / _std c [Pa],
      flat_joint_friction_angle phi_b [rad], flat_joint_friction mu (unbonded elements),
      flat_joint_gap g0 [m] of gapped elements, flat_joint_bonded_fraction phi_B and
      flat_joint_gapped_fraction phi_G of the elements (the rest are slits).
    Damping (scalars): local_damping alpha (Cundall), viscous_damping c [1/s]
    (mass-proportional, force -c m v and torque -c I omega).
    body_force: (2,) acceleration on the discs [m/s^2], body_force_ramp: () [s].
    load_force: (N, 2) point force on each disc [N per metre of depth], load_moment: (N,)
    point moment [N m / m]; both reach full size over point_load_ramp [s].
    """

    contact_modulus: jnp.ndarray
    contact_stiffness_ratio: jnp.ndarray
    friction: jnp.ndarray
    normal_damping: jnp.ndarray
    shear_damping: jnp.ndarray
    bond_modulus: jnp.ndarray
    bond_stiffness_ratio: jnp.ndarray
    bond_radius_multiplier: jnp.ndarray
    tensile_strength: jnp.ndarray
    tensile_strength_std: jnp.ndarray
    shear_strength: jnp.ndarray
    shear_strength_std: jnp.ndarray
    moment_contribution: jnp.ndarray
    bond_friction_angle: jnp.ndarray
    contact_bond_normal_strength: jnp.ndarray
    contact_bond_shear_strength: jnp.ndarray
    flat_joint_modulus: jnp.ndarray
    flat_joint_stiffness_ratio: jnp.ndarray
    flat_joint_radius_multiplier: jnp.ndarray
    flat_joint_tensile_strength: jnp.ndarray
    flat_joint_tensile_strength_std: jnp.ndarray
    flat_joint_cohesion: jnp.ndarray
    flat_joint_cohesion_std: jnp.ndarray
    flat_joint_friction_angle: jnp.ndarray
    flat_joint_friction: jnp.ndarray
    flat_joint_gap: jnp.ndarray
    flat_joint_bonded_fraction: jnp.ndarray
    flat_joint_gapped_fraction: jnp.ndarray
    local_damping: jnp.ndarray
    viscous_damping: jnp.ndarray
    body_force: jnp.ndarray
    body_force_ramp: jnp.ndarray
    load_force: jnp.ndarray
    load_moment: jnp.ndarray
    point_load_ramp: jnp.ndarray
