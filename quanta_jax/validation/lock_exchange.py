"""Lock exchange (QUANTA's set-up) against Lowe, Rottman & Linden 2005 (J. Fluid Mech.
537:101-124) two-layer theory.

Closed tank L x H = 1.0 x 0.2 m, light fluid (1000 kg/m^3) left of the gate at x = 0.5 m,
heavy (1466 kg/m^3) right, r = rho_light / rho_heavy = 0.682.  Time is scaled as
t* = t sqrt(g (1 - r) / H) and front speeds as Fr = U / sqrt(g (1 - r) H).  Theory (the
two-layer theory without an internal bore, which the paper finds fits best; values from
our re-derivation, rigid lid, copied into docs/reference-data.md): Fr_light = 0.500,
Fr_heavy = 0.635 at r = 0.682, i.e. U_light = 0.395 m/s and U_heavy = 0.502 m/s.

Fronts (per frame): the light front is the furthest light particle to the right within the
top band y > H - 0.2 H, the heavy front the furthest heavy particle to the left within the
bottom band y < 0.2 H.  Band particles are walked outward from their own reservoir and the
walk stops at the first gap wider than 3 dx, so a few particles torn off the head do not
count.  Speeds are least-squares slopes of front distance from the gate over the frames
where that distance lies in [0.5 H, 1.75 H] (past the start-up acceleration, before the end
wall at 2.5 H).  Gravity is ramped in over t_d = 0.1 s (a smooth ramp whose integral lags a
sudden start by t_d / 2), so the theory lines start at t = t_d / 2.
Penetrations: fluid particles outside the tank interior, counted over all frames; of those,
``past_wall_row`` counts the ones more than dx / 2 outside, beyond the first row of wall
particles (through the wall rather than into the half-spacing in front of it).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.scenes.cases import load_case

H, L, X_GATE, G = 0.2, 1.0, 0.5, 9.81
RHO_LIGHT, RHO_HEAVY = 1000.0, 1466.0
R = RHO_LIGHT / RHO_HEAVY
FR_LIGHT_THEORY, FR_HEAVY_THEORY = 0.500, 0.635  # Lowe, Rottman & Linden 2005, r = 0.682
FIT_WINDOW = (0.5 * H, 1.75 * H)
BAND = 0.2 * H
U_SCALE = math.sqrt(G * (1.0 - R) * H)  # 0.790 m/s
T_SCALE = math.sqrt(H / (G * (1.0 - R)))  # t* = t / T_SCALE
TIERS = {"coarse": 0.0125, "medium": 0.005, "full": 0.0025}


def lock_exchange_scene(dx=0.0025, precision="float32", t_end=1.25):
    return load_case("lock_exchange").with_numerics(dx=dx, precision=precision, t_end=t_end)


def _front(x, dx, outward):
    """Furthest of ``x`` in direction ``outward`` (+1 / -1) before a gap wider than 3 dx."""
    xs = np.sort(outward * x)
    gaps = np.nonzero(np.diff(xs) > 3 * dx)[0]
    return outward * (xs[gaps[0]] if len(gaps) else xs[-1])


def front_history(result) -> dict:
    """Front distances from the gate [m] per frame, penetrations, and whether all is finite."""
    sim = result.simulation
    kind, mat = np.asarray(sim.state.kind), np.asarray(sim.state.material)
    light = (kind == Kind.FLUID) & (mat == sim.scene.material_index("light"))
    heavy = (kind == Kind.FLUID) & (mat == sim.scene.material_index("heavy"))
    fluid = kind == Kind.FLUID
    dx = sim.scene.numerics.dx
    t, d_light, d_heavy, penetrations, past_row, finite = [], [], [], 0, 0, True
    for fr in result.frames:
        r = fr["r"]
        finite &= bool(np.isfinite(r).all() and np.isfinite(fr["rho"]).all())
        rf = r[fluid]
        # distance outside the tank interior (0 inside)
        out = np.maximum(np.maximum(-rf, rf - np.array([L, H])), 0.0).max(axis=1)
        penetrations += int(np.sum(out > 0))
        past_row += int(np.sum(out > 0.5 * dx))
        top = light & (r[:, 1] > H - BAND)
        bottom = heavy & (r[:, 1] < BAND)
        t.append(fr["t"])
        d_light.append(_front(r[top, 0], dx, +1) - X_GATE)
        d_heavy.append(X_GATE - _front(r[bottom, 0], dx, -1))
    return {"t": np.array(t), "light": np.array(d_light), "heavy": np.array(d_heavy),
            "penetrations": penetrations, "past_wall_row": past_row, "finite": finite}


def front_speed(t, d):
    """Least-squares dd/dt over the frames with d in FIT_WINDOW; (speed, frames used)."""
    use = (d >= FIT_WINDOW[0]) & (d <= FIT_WINDOW[1])
    if use.sum() < 3:
        return float("nan"), int(use.sum())
    return float(np.polyfit(t[use], d[use], 1)[0]), int(use.sum())


def lock_exchange_errors(result) -> dict:
    h = front_history(result)
    u_light, n_light = front_speed(h["t"], h["light"])
    u_heavy, n_heavy = front_speed(h["t"], h["heavy"])
    return h | {"fr_light": u_light / U_SCALE, "fr_heavy": u_heavy / U_SCALE,
                "fit_frames": (n_light, n_heavy)}


def front_figure(curves, path, ramp=0.1):
    """Front distance / H vs t* for each (label, history); theory lines Fr (t* - t*_d / 2)."""
    from quanta_jax.validation.figures import plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    t_max = max(c["t"][-1] for _, c in curves) / T_SCALE
    ts = np.linspace(0.5 * ramp / T_SCALE, t_max, 50)
    for fr, name, ls in ((FR_LIGHT_THEORY, "light", "-"), (FR_HEAVY_THEORY, "heavy", "--")):
        ax.plot(ts, fr * (ts - ts[0]), "k" + ls, lw=1,
                label=f"theory {name}, Fr = {fr} (Lowe et al. 2005)")
    for label, c in curves:
        ax.plot(c["t"] / T_SCALE, c["light"] / H, "o-", ms=3, label=f"light front, {label}")
        ax.plot(c["t"] / T_SCALE, c["heavy"] / H, "s--", ms=3, label=f"heavy front, {label}")
    ax.axhspan(*(np.array(FIT_WINDOW) / H), color="0.9", zorder=0, label="speed fit window")
    ax.set_xlabel("t* = t sqrt(g (1 - r) / H)")
    ax.set_ylabel("front distance from gate / H")
    ax.set_ylim(0, 2.6)
    ax.legend(fontsize=7)
    ax.set_title("Lock exchange, r = 0.682 (1000 / 1466 kg/m^3), H = 0.2 m", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def run_lock_exchange(dx, precision="float32", t_end=1.25):
    from quanta_jax.driver.run import run

    t0 = time.perf_counter()
    res = run(lock_exchange_scene(dx, precision, t_end), progress=False, log=None)
    return res, lock_exchange_errors(res), time.perf_counter() - t0


def validate_lock_exchange(tier="full", precision="float32") -> bool:
    tiers = {"coarse": ["coarse"], "full": ["full"], "study": ["coarse", "medium", "full"]}[tier]
    curves, ok = [], True
    for name in tiers:
        dx = TIERS[name]
        res, e, wall = run_lock_exchange(dx, precision)
        sim = res.simulation
        print(f"lock exchange ({name}): dx = {dx} m (H / dx = {H / dx:.0f}), {sim.state.n} "
              f"particles, {sim.n_steps} steps, dt = {sim.dt:.3g} s, {precision}, wall "
              f"{wall:.1f} s")
        for f in ("light", "heavy"):
            theory = FR_LIGHT_THEORY if f == "light" else FR_HEAVY_THEORY
            fr = e[f"fr_{f}"]
            print(f"  {f} front: Fr = {fr:.3f} (theory {theory}, {fr / theory - 1:+.1%}), "
                  f"U = {fr * U_SCALE:.3f} m/s")
        print(f"  penetrations {e['penetrations']} (past the first wall row "
              f"{e['past_wall_row']}), finite {e['finite']}")
        ok &= e["finite"] and e["penetrations"] == 0 and e["fr_heavy"] > e["fr_light"]
        curves.append((f"dx = {dx * 1e3:g} mm", e))
    out = front_figure(curves, Path("docs/figures") / f"lock_exchange_fronts_{tier}.png")
    print(f"  figure {out}")
    return ok
