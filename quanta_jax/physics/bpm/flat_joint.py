"""Flat-joint bond in 2D (Potyondy 2012, Proc. 46th US Rock Mech. Symp., ARMA 12-501; PFC 5/6
manual, "Flat-Joint Model"): a bonded or frictional interface of finite length between two
notional flat faces, split into N elements that break one by one.

Geometry (thickness t): with d = r_j - r_i, n = d/|d| and s = n rotated +90 deg, the
interface is a segment of half-length R = lambda min(R_i, R_j) (PFC fj_rmul) normal to n, cut
into N elements of length L_e = 2R/N and area A_e = L_e t, with centroids
x_e = -R + (e + 1/2) L_e along s (e = 0..N-1).

Kinematics since installation (``parallel_bond.bond_deformation``, total and objective):
delta_n, delta_s, delta_theta = theta_j - theta_i.  A relative rotation tilts the faces: the
point at x on the face of j moves by -x theta_j n (and on i by -x theta_i n), so the opening
varies linearly along the interface while the shear displacement is common to all elements:

    g_e  = g0_e + delta_n - x_e delta_theta      (opening at the centroid, > 0 open)
    u_s  = delta_s

Stiffness per area (PFC deformability): k_n = E* / (R_i + R_j), k_s = k_n / kappa*.

Element stresses at the centroid (tension positive), each acting over A_e (midpoint rule:
the element's own bending stiffness k_n L_e^3 t / 12 is not kept, so the intact interface's
rotational stiffness is k_n sum A_e x_e^2 = k_n (2/3) R^3 t (1 - 1/N^2)):

    bonded     sigma_e = k_n g_e,            tau_e = k_s u_s
    unbonded   sigma_e = k_n min(g_e, 0),    tau_e = k_s (u_s - s_e),  |tau_e| <= mu (-sigma_e)

Unbonded elements carry compression only (none while gapped open) and Coulomb friction with
the residual coefficient mu.  s_e is the element's slip: a stored offset of the total shear
displacement, so the elastic shear u_s - s_e is clipped to the Coulomb limit each evaluation
(s_e <- u_s - clip(u_s - s_e, -mu |sigma_e| / k_s, mu |sigma_e| / k_s)).  Friction loss over
a step is the trapezoid 1/2 (tau_old + tau_new) A_e (s_new - s_old) = work on the element
minus the change of its stored energy (as ``linear_contact``), so an element that opens
releases its shear spring into the friction loss.

Breakage (PFC, per element, tension positive): tension if sigma_e >= sigma_c; else shear if
|tau_e| >= c - sigma_e tan(phi_b) (cohesion c, local friction angle phi_b); strengths
mean + std * z with z drawn per interface.  A broken element is unbonded for good; its
bonded strain energy minus its unbonded one is the breakage release.

Loads on the discs, from the energy U = sum_e A_e (sigma_e g_e + tau_e (u_s - s_e)) / 2:

    F_n = sum sigma_e A_e,   F_s = sum tau_e A_e,   M = dU/d delta_theta = -sum x_e sigma_e A_e

applied as a parallel bond's (``parallel_bond.bond_load_forces``).  A fully broken interface
under compression still resists rotation: its elements in compression sit at levers x_e.

Smooth breakage (``[bonding] breakage = "smooth"``, ``physics.bpm.breakage``'s damage law
applied per element): an element with damage D carries

    sigma_e = (1 - D) k_n g_e + D k_n min(g_e, 0),
    tau_e   = (1 - D) k_s u_s + D tau_f,   tau_f = k_s (u_s - s_e) clipped to the Coulomb limit,

its bonded part softening into its frictional part; D = max(D_old, h(x_t), h(x_s)) from the
bonded part's stresses against sigma_c and c - sigma_e tan(phi_b) (window w, damage-rate
limit dt / t_D), and the element is broken once D = 1.  Its energy is
(1 - D) U_bonded + D U_unbonded, the breakage release (U_bonded - U_unbonded) dD, the
friction loss D times the frictional part's.  w -> 0 is the hard criterion.

Installation (PFC's bonded / gapped / slit types): element e is bonded when its uniform draw
is below the bonded fraction phi_B, gapped (unbonded, g0_e = g0) when below phi_B + phi_G,
else a slit (unbonded, g0_e = 0).  Differences from PFC: PFC assigns the type per contact
(fj_mtype), here per element; PFC integrates partly open unbonded elements exactly, here
the centroid value stands for the element; the interface stays for good (no hand-over to
the linear contact once fully broken and separated), which holds while relative rotations
stay small.
"""
from __future__ import annotations

import jax.numpy as jnp

from quanta_jax.physics.bpm.breakage import breakage, frictional_shear_strength, smooth_damage
from quanta_jax.physics.bpm.parallel_bond import bond_load_forces


def interface_elements(radius_i, radius_j, multiplier, n_elements: int, thickness):
    """``(x_e (B, N), A_e (B, 1))``: element centroids along s [m] and areas [m^2]."""
    half = multiplier * jnp.minimum(radius_i, radius_j)
    frac = (jnp.arange(n_elements, dtype=half.dtype) + 0.5) / n_elements
    return half[:, None] * (2.0 * frac - 1.0), (2.0 * half * thickness / n_elements)[:, None]


def flat_joint_stiffness(modulus, stiffness_ratio, radius_i, radius_j):
    """``(k_n, k_s)`` per area [Pa/m]."""
    kn = modulus / (radius_i + radius_j)
    return kn, kn / stiffness_ratio


def installed_elements(draw, bonded_fraction, gapped_fraction, gap):
    """``(bonded at installation (B, N), installation gap g0_e (B, N))`` from uniform draws;
    the fractions and the gap (B,) are per interface (its material's)."""
    bonded = draw < bonded_fraction[:, None]
    gapped = ~bonded & (draw < (bonded_fraction + gapped_fraction)[:, None])
    return bonded, jnp.where(gapped, gap[:, None], 0.0)


def flat_joint_forces(stiffness, deformation, elements, gap0, bonded, slip, shear_old,
                      friction, strengths, radius_i, radius_j, damage=None,
                      window: float = 0.0, max_increment: float = 1.0):
    """One interface update.

    ``stiffness`` (k_n, k_s) (B,); ``deformation`` from ``bond_deformation``; ``elements``
    (x_e, A_e) from :func:`interface_elements`; ``gap0`` (B, N) installation gaps; ``bonded``
    (B, N) elements still bonded; ``slip`` (B, N) slip offsets s_e; ``shear_old`` (B,) u_s of
    the last update; ``friction`` mu (B,); ``strengths`` (sigma_c, c, phi_b) (B,).
    ``damage`` (B, N): smooth breakage (module docstring) with relative ``window`` w and
    damage-rate cap ``max_increment`` = dt / t_D; None: the hard criterion.
    Returns ``(force_i, torque_i, torque_j, (F_n, F_s, M), (bonded, mode, slip, damage),
    (strain energy, breakage release, friction loss))``: per-element state after the update
    (mode TENSION/SHEAR for elements breaking now, else INTACT; damage None when hard,
    unchanged for elements not bonded) and per-interface energies.
    """
    kn, ks = (k[:, None] for k in stiffness)
    delta_n, delta_s, delta_theta, n, lever = deformation
    x, area = elements
    gap = gap0 + delta_n[:, None] - x * delta_theta[:, None]
    u_s = delta_s[:, None]
    # a bonded element never slips (its s_e stays 0): its shear is k_s u_s
    sigma_bonded = kn * gap
    tau_bonded = ks * u_s
    tensile, cohesion, friction_angle = (v[:, None] for v in strengths)
    shear_strength = frictional_shear_strength(cohesion, sigma_bonded, friction_angle)
    # unbonded: contact in compression, Coulomb friction on the elastic shear u_s - s_e
    closed = jnp.minimum(gap, 0.0)
    limit = friction[:, None] * (-kn * closed) / ks
    elastic = jnp.clip(u_s - slip, -limit, limit)
    u_bonded = 0.5 * area * (kn * gap**2 + ks * u_s**2)
    u_unbonded = 0.5 * area * (kn * closed**2 + ks * elastic**2)
    elastic_old = shear_old[:, None] - slip
    if damage is None:
        still, mode = breakage(sigma_bonded, jnp.abs(tau_bonded), tensile, shear_strength,
                               bonded)
        new_damage, keep, frictional = None, still.astype(gap.dtype), (~bonded).astype(gap.dtype)
        released = jnp.where(bonded & ~still, u_bonded - u_unbonded, 0.0)
    else:
        old = jnp.where(bonded, damage, 1.0)
        new_damage, mode = smooth_damage(sigma_bonded, jnp.abs(tau_bonded), tensile,
                                         shear_strength, old, window, max_increment)
        still = new_damage < 1.0
        keep, frictional = 1.0 - new_damage, new_damage
        released = (u_bonded - u_unbonded) * (new_damage - old)
        new_damage = jnp.where(bonded, new_damage, damage)  # only bonds carry damage
    new_slip = jnp.where(keep == 1.0, slip, u_s - elastic)
    sigma = keep * sigma_bonded + (1.0 - keep) * kn * closed
    tau = keep * tau_bonded + (1.0 - keep) * ks * elastic
    friction_loss = frictional * 0.5 * area * ks * (elastic_old + elastic) * (new_slip - slip)
    loads = (jnp.sum(sigma * area, 1), jnp.sum(tau * area, 1), -jnp.sum(x * sigma * area, 1))
    force_i, torque_i, torque_j = bond_load_forces(loads, n, lever, radius_i, radius_j)
    energy = keep * u_bonded + (1.0 - keep) * u_unbonded
    return (force_i, torque_i, torque_j, loads, (still, mode, new_slip, new_damage),
            (jnp.sum(energy, 1), jnp.sum(released, 1), jnp.sum(friction_loss, 1)))
