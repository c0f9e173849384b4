"""Validation of disc (BPM) scenes: every problem names the field and the fix, and the time
step is checked against the critical step before anything is compiled."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from quanta_jax.compose.disc_effects import BOND_EFFECTS, DISC_EFFECTS
from quanta_jax.compose.effects import EFFECTS
from quanta_jax.physics.bpm.parallel_bond import RADIUS_RULES
from quanta_jax.scenes.discs import (
    KINDS,
    PACKINGS,
    critical_time_step,
    scene_bonds,
    scene_discs,
    select_in_region,
    touching_pairs,
)
from quanta_jax.scenes.field_checks import _did_you_mean, _is_box, _is_pair, add_run_length
from quanta_jax.scenes.model import Scene

MAX_DISCS = 46340  # contact keys i * N + j must fit in int32
MAX_CONTACT_SKIN = 5.0
MAX_PRESCRIBED_STEP = 0.02  # radii a prescribed disc (platen) may move per step


def _solid_materials(scene, add):
    names = [m.name for m in scene.solids]
    if not scene.solids:
        add("solids", "a scene with discs needs at least one solid material ([[solids]]).")
    if len(set(names)) != len(names):
        add("solids", f"solid names must be unique, got {names}.")
    for k, m in enumerate(scene.solids):
        f = f"solids[{k}] ({m.name})"
        if not m.density > 0:
            add(f"{f}.density", f"must be > 0 kg/m^3, got {m.density}.")
        for name in ("contact_modulus", "bond_modulus", "friction", "tensile_strength_std",
                     "shear_strength_std"):
            if not getattr(m, name) >= 0:
                add(f"{f}.{name}", f"must be >= 0, got {getattr(m, name)}.")
        for name in ("contact_stiffness_ratio", "bond_stiffness_ratio", "bond_radius_multiplier",
                     "tensile_strength", "shear_strength", "contact_bond_normal_strength",
                     "contact_bond_shear_strength"):
            if not getattr(m, name) > 0:
                add(f"{f}.{name}", f"must be > 0, got {getattr(m, name)}.")
        for name in ("normal_damping", "shear_damping"):
            if not 0 <= getattr(m, name) < 1:
                add(f"{f}.{name}", f"is a critical-damping ratio and must lie in [0, 1), got "
                    f"{getattr(m, name)}.")
            if getattr(m, name) > 0 and "contact_dashpots" not in scene.effects:
                add(f"{f}.{name}", f"= {getattr(m, name)} is set but 'contact_dashpots' is not "
                    "in effects: add it, or the dashpot is ignored.")
        if not 0 <= m.bond_friction_angle < 90:
            add(f"{f}.bond_friction_angle", f"phi_bar must lie in [0, 90) degrees, got "
                f"{m.bond_friction_angle}.")
        if not 0 <= m.moment_contribution <= 1:
            add(f"{f}.moment_contribution", f"beta_bar must lie in [0, 1], got "
                f"{m.moment_contribution}.")
        _flat_joint_fields(m, f, add)
    if "flat_joints" in scene.effects and len({m.flat_joint_elements for m in scene.solids}) > 1:
        add("solids", "flat_joint_elements differs between solids "
            f"({[m.flat_joint_elements for m in scene.solids]}): every flat-joint interface "
            "has the same N; give every solid the same value.")
    return names


MAX_FLAT_JOINT_ELEMENTS = 64


def _flat_joint_fields(m, f, add):
    for name in ("flat_joint_modulus", "flat_joint_tensile_strength_std",
                 "flat_joint_cohesion_std", "flat_joint_friction", "flat_joint_gap"):
        if not getattr(m, name) >= 0:
            add(f"{f}.{name}", f"must be >= 0, got {getattr(m, name)}.")
    for name in ("flat_joint_stiffness_ratio", "flat_joint_radius_multiplier",
                 "flat_joint_tensile_strength", "flat_joint_cohesion"):
        if not getattr(m, name) > 0:
            add(f"{f}.{name}", f"must be > 0, got {getattr(m, name)}.")
    n_el = m.flat_joint_elements
    if not (isinstance(n_el, int) and 1 <= n_el <= MAX_FLAT_JOINT_ELEMENTS):
        add(f"{f}.flat_joint_elements", f"must be an integer in [1, {MAX_FLAT_JOINT_ELEMENTS}] "
            f"(elements per interface), got {n_el!r}.")
    if not 0 <= m.flat_joint_friction_angle < 90:
        add(f"{f}.flat_joint_friction_angle", f"phi_b must lie in [0, 90) degrees, got "
            f"{m.flat_joint_friction_angle}.")
    phi_b, phi_g = m.flat_joint_bonded_fraction, m.flat_joint_gapped_fraction
    if not (0 <= phi_b <= 1 and 0 <= phi_g <= 1 and phi_b + phi_g <= 1):
        add(f"{f}.flat_joint_bonded_fraction", f"the bonded ({phi_b}) and gapped ({phi_g}) "
            "element fractions must lie in [0, 1] with a sum <= 1 (the rest are slits).")
    elif phi_g > 0 and not m.flat_joint_gap > 0:
        add(f"{f}.flat_joint_gap", f"flat_joint_gapped_fraction = {phi_g} but flat_joint_gap "
            "= 0: gapped elements need a gap g0 > 0 [m] (or set the gapped fraction to 0).")


def _effects(scene, add):
    seen = set()
    for k, e in enumerate(scene.effects):
        if e in EFFECTS and e not in DISC_EFFECTS:
            add(f"effects[{k}]", f"{e!r} acts on fluid particles, but the scene has no fluid "
                "[[groups]].")
        elif e not in DISC_EFFECTS:
            add(f"effects[{k}]", f"{e!r} is not a known effect.{_did_you_mean(e, DISC_EFFECTS)}"
                f" Disc effects: {', '.join(DISC_EFFECTS)}.")
        elif e in seen:
            add(f"effects[{k}]", f"{e!r} is listed twice.")
        seen.add(e)
    fx = scene.effects
    listed = [b for b in BOND_EFFECTS if b in fx]
    if len(listed) > 1:
        add("effects", f"lists {listed}: choose one bond model of {BOND_EFFECTS}.")
    if "contact_dashpots" in fx and "linear_contact" not in fx:
        add("effects", "'contact_dashpots' damps contacts: add 'linear_contact'.")
    if "contact_bonds" in fx and "linear_contact" not in fx:
        add("effects", "'contact_bonds' hand over to the contact law when they break: add "
            "'linear_contact'.")
    for name in ("local_damping", "viscous_damping"):
        val = getattr(scene, name)
        if name in fx and not val > 0:
            add(name, f"effects lists {name!r} but {name} = {val}: set it (e.g. "
                f"{'0.7' if name == 'local_damping' else 'c = 2 zeta omega_1 [1/s]'}) or drop "
                "the effect.")
        elif val and name not in fx:
            add("effects", f"{name} = {val} is set but {name!r} is not in effects: add it.")
    if "local_damping" in fx and not scene.local_damping < 1:
        add("local_damping", f"alpha must be < 1, got {scene.local_damping}.")
    has_g = any(v != 0 for v in scene.body_force)
    if "body_force" in fx and not has_g:
        add("body_force", "effects lists 'body_force' but body_force is [0, 0]: set it or drop "
            "the effect.")
    if has_g and "body_force" not in fx:
        add("effects", "body_force is set but 'body_force' is not in effects: add it.")
    if scene.loads and "point_loads" not in fx:
        add("effects", "the scene has [[loads]] but 'point_loads' is not in effects: add it.")
    if "point_loads" in fx and not scene.loads:
        add("loads", "effects lists 'point_loads' but there are no [[loads]].")


def _groups(scene, add, solid_names):
    gnames = [g.name for g in scene.discs]
    if len(set(gnames)) != len(gnames):
        add("discs", f"disc group names must be unique, got {gnames}.")
    ok = True
    for k, g in enumerate(scene.discs):
        f = f"discs[{k}] ({g.name})"
        if g.material not in solid_names:
            add(f"{f}.material", f"{g.material!r} is not a solid material."
                f"{_did_you_mean(g.material, solid_names)} Solids: {', '.join(solid_names)}.")
            ok = False
        if g.kind not in KINDS:
            add(f"{f}.kind", f"must be one of {KINDS}, got {g.kind!r}.")
        if not _is_pair(g.velocity):
            add(f"{f}.velocity", f"must be [vx, vy] in m/s, got {g.velocity!r}.")
        ways = [w for w in ("packing", "positions", "file") if getattr(g, w) is not None]
        if len(ways) != 1:
            add(f, "give exactly one placement: packing (+ box, radius), positions (+ radii) "
                f"or file; got {ways or 'none'}.")
            ok = False
            continue
        if g.packing is not None:
            if g.packing not in PACKINGS:
                add(f"{f}.packing", f"unknown packing {g.packing!r}; known: {list(PACKINGS)}.")
                ok = False
            if g.box is None or not _is_box(g.box) or not (
                    g.box[1][0] > g.box[0][0] and g.box[1][1] > g.box[0][1]):
                add(f"{f}.box", f"must be [[x0, y0], [x1, y1]] with x1 > x0, y1 > y0, got "
                    f"{g.box!r}.")
                ok = False
            if not (isinstance(g.radius, (int, float)) and g.radius > 0):
                add(f"{f}.radius", f"disc radius must be > 0 m, got {g.radius!r}.")
                ok = False
        elif g.positions is not None:
            pts = np.asarray(g.positions, float)
            if pts.ndim != 2 or pts.shape[1] != 2:
                add(f"{f}.positions", "must be a list of [x, y] pairs.")
                ok = False
            elif g.radii is None or len(g.radii) != len(pts) or min(g.radii) <= 0:
                add(f"{f}.radii", f"need one radius > 0 per position ({len(pts)}).")
                ok = False
        elif not Path(g.file).exists():
            add(f"{f}.file", f"specimen file {g.file} does not exist (write one with "
                "quanta_jax.lab.genesis).")
            ok = False
    return ok


def _loads(scene, add, discs):
    names = [g.name for g in scene.discs]
    for k, load in enumerate(scene.loads):
        f = f"loads[{k}] ({load.name})"
        if load.group not in names:
            add(f"{f}.group",
                f"{load.group!r} is not a disc group.{_did_you_mean(load.group, names)}")
            continue
        if not _is_pair(load.force):
            add(f"{f}.force", f"must be [fx, fy] in N, got {load.force!r}.")
        if load.region is not None and not _is_box(load.region):
            add(f"{f}.region", f"must be [[x0, y0], [x1, y1]], got {load.region!r}.")
            continue
        if discs is not None:
            sel = (discs["group"] == names.index(load.group)) & select_in_region(
                discs["positions"], load.region)
            if not sel.any():
                add(f"{f}.region", "selects no disc of the group: widen the region.")
    if scene.load_ramp < 0:
        add("load_ramp", f"must be >= 0 s, got {scene.load_ramp}.")


def _walls(scene, add, solid_names):
    """Fields of [[walls]]; True when the geometry can be used for the disc checks."""
    fx = scene.effects
    if scene.walls and "wall_contacts" not in fx:
        add("effects", "the scene has [[walls]] but 'wall_contacts' is not in effects: add it, "
            "or the walls are ignored.")
    if "wall_contacts" in fx and not scene.walls:
        add("walls", "effects lists 'wall_contacts' but there are no [[walls]]: add one "
            "(name, point, normal, material) or drop the effect.")
    names = [w.name for w in scene.walls]
    if len(set(names)) != len(names):
        add("walls", f"wall names must be unique, got {names}.")
    ok = True
    mats = {m.name: m for m in scene.solids}
    for k, w in enumerate(scene.walls):
        f = f"walls[{k}] ({w.name})"
        if not _is_pair(w.point) or not all(map(math.isfinite, w.point)):
            add(f"{f}.point", f"must be [x, y] in m, got {w.point!r}.")
            ok = False
        if not _is_pair(w.normal) or not all(map(math.isfinite, w.normal)):
            add(f"{f}.normal", f"must be [nx, ny], got {w.normal!r}.")
            ok = False
        elif abs(math.hypot(*w.normal) - 1) > 1e-6:
            add(f"{f}.normal", f"must be a unit vector pointing toward the discs, got "
                f"{w.normal!r} (length {math.hypot(*w.normal):.6g}): divide it by its length.")
            ok = False
        if not _is_pair(w.velocity) or not all(map(math.isfinite, w.velocity)):
            add(f"{f}.velocity", f"must be [vx, vy] in m/s, got {w.velocity!r}.")
            ok = False
        if w.material not in solid_names:
            add(f"{f}.material", f"{w.material!r} is not a solid material."
                f"{_did_you_mean(w.material, solid_names)} Solids: {', '.join(solid_names)}.")
            ok = False
        elif not mats[w.material].contact_modulus > 0:
            add(f"{f}.material", f"solid {w.material!r} has contact_modulus = 0: a wall needs "
                "its contact stiffness (k_n = 2 t E_c): set solids[].contact_modulus.")
    return ok


def _walls_and_discs(scene, add, discs, dt):
    """Discs overlapping a wall at t = 0, and walls that move too far per step."""
    free = np.array([scene.discs[g].kind == "free" for g in discs["group"]])
    if not free.any():
        return
    pos, r = discs["positions"][free], discs["radii"][free]
    r_min = float(r.min())
    for k, w in enumerate(scene.walls):
        f = f"walls[{k}] ({w.name})"
        n = np.asarray(w.normal, float)
        overlap = r - (pos - np.asarray(w.point, float)) @ n
        deep = overlap > 0.5 * r
        if deep.any():
            p = pos[deep][0]
            add(f"{f}.point", f"{int(deep.sum())} discs overlap the wall by more than half "
                f"their radius at t = 0 (e.g. at ({p[0]:.4g}, {p[1]:.4g})): they would be "
                "shot off; move the wall (point) back or the discs away from it.")
        speed = math.hypot(*w.velocity)
        if dt and speed * dt > MAX_PRESCRIBED_STEP * r_min:
            add(f"{f}.velocity", f"a wall at {speed:.4g} m/s moves {speed * dt / r_min:.3g} "
                f"radii per step (dt = {dt:.3g} s); the limit is {MAX_PRESCRIBED_STEP} radii "
                f"of the smallest free disc: lower the speed below "
                f"{MAX_PRESCRIBED_STEP * r_min / dt:.4g} m/s or lower numerics.dt.")


BREAKAGE = ("hard", "smooth")
MAX_BREAKAGE_WINDOW = 0.5


def _breakage(scene: Scene, add) -> None:
    b = scene.bonding
    if b.breakage not in BREAKAGE:
        add("bonding.breakage", f"must be one of {BREAKAGE}, got {b.breakage!r}.")
        return
    if b.breakage != "smooth":
        return
    if not {"parallel_bonds", "flat_joints"} & set(scene.effects):
        add("bonding.breakage", "'smooth' softens parallel bonds and flat joints: list the "
            "effect 'parallel_bonds' or 'flat_joints', or use breakage = 'hard'.")
    if not 0 < b.breakage_window <= MAX_BREAKAGE_WINDOW:
        add("bonding.breakage_window", f"must lie in (0, {MAX_BREAKAGE_WINDOW}] (damage "
            f"window width relative to the strength), got {b.breakage_window}.")
    if not b.breakage_time >= 0:
        add("bonding.breakage_time", f"must be >= 0 s (0: no damage-rate limit), got "
            f"{b.breakage_time}.")


def validate_solid(scene: Scene, add, coupled: bool = False) -> None:
    """Add every problem of a disc scene to ``add(field, message)``.  ``coupled``: the
    scene's solid half, whose time step the fluid sets when the discs have no stiffness."""
    found = []

    def add(field, msg, _add=add):  # counts what this scene adds
        found.append(field)
        _add(field, msg)

    num = scene.numerics
    solid_names = _solid_materials(scene, add)
    _effects(scene, add)
    if scene.bond_radius_rule not in RADIUS_RULES:
        add("bond_radius_rule", f"must be one of {RADIUS_RULES}, got {scene.bond_radius_rule!r}.")
    if not scene.thickness > 0:
        add("thickness", f"out-of-plane thickness must be > 0 m, got {scene.thickness}.")
    if not num.dt_safety > 0 or num.dt_safety > 1:
        add("numerics.dt_safety", f"must lie in (0, 1], got {num.dt_safety}.")
    if num.stop_kinetic_ratio is not None and not num.stop_kinetic_ratio > 0:
        add("numerics.stop_kinetic_ratio", f"must be > 0, got {num.stop_kinetic_ratio}.")
    if not 0 <= num.contact_skin <= MAX_CONTACT_SKIN:
        add("numerics.contact_skin", f"must lie in [0, {MAX_CONTACT_SKIN:g}] (in mean radii; "
            f"0.5 is usual), got {num.contact_skin}: a wider skin lists pairs that never "
            "touch.")
    gnames = [g.name for g in scene.discs]
    if scene.bonding.groups is not None:
        for g in scene.bonding.groups:
            if g not in gnames:
                add("bonding.groups", f"{g!r} is not a disc group.{_did_you_mean(g, gnames)}")
    if not scene.bonding.gap >= 0:
        add("bonding.gap", f"must be >= 0 (fraction of the smaller radius), got "
            f"{scene.bonding.gap}.")
    _breakage(scene, add)
    walls_ok = _walls(scene, add, solid_names)
    discs = scene_discs(scene) if _groups(scene, add, solid_names) else None
    _loads(scene, add, discs)
    if discs is None:
        return
    n = len(discs["radii"])
    if n > MAX_DISCS:
        add("discs", f"{n} discs exceed the supported {MAX_DISCS}.")
    lo, hi = np.array(scene.domain.lo), np.array(scene.domain.hi)
    r = discs["radii"][:, None]
    out = np.any((discs["positions"] - r < lo) | (discs["positions"] + r > hi), axis=1)
    if out.any():
        p = discs["positions"][out][0]
        add("domain", f"{out.sum()} discs reach outside the domain (e.g. at ({p[0]:.4g}, "
            f"{p[1]:.4g})): enlarge domain.lo/hi.")
    close = touching_pairs(discs["positions"], discs["radii"], -0.5)
    if len(close):
        a, b = close[0]
        p = discs["positions"][a]
        add("discs", f"{len(close)} disc pairs overlap by more than half the smaller radius at "
            f"t = 0 (e.g. discs {a} and {b} near ({p[0]:.4g}, {p[1]:.4g})): they would fly "
            "apart; space them out (genesis equilibrates packings).")
    mats = {m.name: m for m in scene.solids}
    used = [mats[g.material] for g in scene.discs if g.material in mats]
    if "parallel_bonds" in scene.effects and not any(m.bond_modulus > 0 for m in used):
        add("effects", "lists 'parallel_bonds' but every solid has bond_modulus = 0: set "
            "solids[].bond_modulus (E_bar).")
    if "flat_joints" in scene.effects:
        bonded = scene.bonding.groups if scene.bonding.groups is not None else [
            g.name for g in scene.discs]
        soft = sorted({g.material for g in scene.discs if g.name in bonded
                       and g.material in mats and not mats[g.material].flat_joint_modulus > 0})
        if soft:
            add("effects", f"lists 'flat_joints' but the bonded solids {soft} have "
                "flat_joint_modulus = 0: set solids[].flat_joint_modulus (E*).")
    if "linear_contact" in scene.effects and not any(m.contact_modulus > 0 for m in used):
        add("effects", "lists 'linear_contact' but every solid has contact_modulus = 0: set "
            "solids[].contact_modulus (E_c).")
    if found:  # bonds and time steps compute with the fields named above
        return
    bonds = scene_bonds(scene, discs)
    if any(e in scene.effects for e in BOND_EFFECTS) and len(bonds) == 0:
        add("bonding", "a bond effect is listed but no two discs touch within bonding.gap: "
            "check the packing or raise bonding.gap.")
    limits = critical_time_step(scene, discs, bonds)
    if not limits and num.dt is None and not coupled:
        add("effects", "nothing sets a time scale (no bonds or contacts): give numerics.dt.")
        return
    if num.dt is not None:
        if not num.dt > 0:
            add("numerics.dt", f"must be > 0 s, got {num.dt}.")
        elif limits and num.dt > min(limits.values()) * (1 + 1e-9):
            which = min(limits, key=limits.get)
            add("numerics.dt", f"= {num.dt:g} s exceeds the critical disc time step "
                f"{min(limits.values()):.4g} s ({which}, with dt_safety = {num.dt_safety}): "
                "lower dt, or omit it to use the automatic step.")
    dt = num.dt if num.dt is not None else (min(limits.values()) if limits else None)
    if dt and dt > 0 and math.isfinite(dt):
        add_run_length(num, dt, add)
    if dt:
        for k, g in enumerate(scene.discs):
            if g.kind != "prescribed":
                continue
            r_min = float(discs["radii"][discs["group"] == k].min())
            speed = math.hypot(*g.velocity) + abs(g.spin) * r_min
            if speed * dt > MAX_PRESCRIBED_STEP * r_min:
                add(f"discs[{k}] ({g.name}).velocity", f"a prescribed disc at {speed:.4g} m/s "
                    f"moves {speed * dt / r_min:.3g} radii per step (dt = {dt:.3g} s); the "
                    f"limit is {MAX_PRESCRIBED_STEP} radii, beyond which discs it meets can "
                    f"tunnel through it: lower the speed below "
                    f"{MAX_PRESCRIBED_STEP * r_min / dt:.4g} m/s or lower numerics.dt.")
    if walls_ok and scene.walls and "wall_contacts" in scene.effects:
        _walls_and_discs(scene, add, discs, dt)
    if limits and not math.isfinite(min(limits.values())):
        add("numerics", "could not determine a stable time step.")
