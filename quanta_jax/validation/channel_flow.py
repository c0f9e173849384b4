"""Developed flow in a walled channel from a uniform inflow (``open_boundary.walls``).

Case ``channel_flow``: H = 1 m between no-slip walls, L = 6 H, uniform inflow of mean speed
U at x = 0, outflow at x = L, Re = U H / nu = 20; the entrance length is ~1.6 H (0.6 + 0.05
Re). Downstream the exact solution is plane Poiseuille flow,

    u(y) = 1.5 U (1 - (2 y / H - 1)^2),      -dp/dx = 12 mu U / H^2,

measured over the last third of the channel (x in [4, 6] H) and the last third of the run
(time-averaged frames): the profile in 20 bins across the channel against the bin means of
the parabola (max error over the bins / 1.5 U, mean beside it), and the pressure gradient
between the strips at x = 4 H and 5.5 H. No fluid particle may pass a wall's first particle
row or get behind the inflow buffer in any frame.
"""
from __future__ import annotations

import time

import numpy as np

from quanta_jax.core.state import Kind
from quanta_jax.scenes.cases import load_case

H, U, BINS = 1.0, 1.0, 20
PROFILE_GOAL, PRESSURE_GOAL = 0.01, 0.02
TIERS = {"coarse": {"dx": 0.1, "t_end": 12.0}, "full": {"dx": 0.05, "t_end": 18.0}}


def channel_result(result) -> dict:
    sim = result.simulation
    scene = sim.scene
    mt = scene.materials[0]
    kind = np.asarray(sim.state.kind)
    fluid = kind == Kind.FLUID
    t_last = result.frames[-1]["t"]
    late = [f for f in result.frames if f["t"] >= 2 * t_last / 3 - 1e-9]
    edges = np.linspace(0.0, H, BINS + 1)
    # the parabola's mean over each bin (its midpoint value less 1.5 U (4/H^2) w^2 / 12)
    mid = 0.5 * (edges[1:] + edges[:-1])
    exact = 1.5 * U * (1 - (2 * mid / H - 1) ** 2) - 1.5 * U * 4 * (H / BINS) ** 2 / (12 * H**2)
    profiles, gradients = [], []
    for f in late:
        r, v = f["r"], f["v"]
        down = fluid & (r[:, 0] > 4 * H) & (r[:, 0] < 6 * H)
        which = np.digitize(r[down, 1], edges) - 1
        profiles.append([v[down, 0][which == k].mean() for k in range(BINS)])
        inside = fluid & (r[:, 1] > 0) & (r[:, 1] < H)
        p = [f["p"][inside & (np.abs(r[:, 0] - x) < 0.1 * H)].mean() for x in (4 * H, 5.5 * H)]
        gradients.append((p[0] - p[1]) / (1.5 * H))
    err = (np.mean(profiles, axis=0) - exact) / (1.5 * U)
    grad = float(np.mean(gradients))
    grad_exact = 12 * mt.density * mt.viscosity * U / H**2
    # through a wall: beyond its first row of particles (dx / 2 past the face); at the face:
    # past the face itself, inside the first half cell of the wall (no-slip creep)
    dx = scene.numerics.dx
    y = [f["r"][fluid, 1] for f in result.frames]
    crossed = sum(int(np.sum((yy < -dx / 2) | (yy > H + dx / 2))) for yy in y)
    at_face = sum(int(np.sum((yy < 0) | (yy > H))) for yy in y)
    zones = sim.model.open_boundary
    upstream = sum(int(np.sum(f["r"][fluid, 0] < zones.x_in - zones.buffer - 1e-9))
                   for f in result.frames)
    return {"y": mid, "profile": np.mean(profiles, axis=0), "exact": exact,
            "profile_max_error": float(np.abs(err).max()),
            "profile_mean_error": float(np.abs(err).mean()),
            "mean_speed_over_U": float(np.mean(profiles) / U),
            "pressure_gradient": grad, "pressure_gradient_exact": grad_exact,
            "pressure_error": grad / grad_exact - 1, "crossed_walls": crossed,
            "past_wall_face": at_face, "behind_inflow": upstream,
            "particles": int(len(kind)), "steps": sim.n_steps, "dx": scene.numerics.dx}


def validate_channel_flow(tier="full", precision="float32") -> bool:
    from quanta_jax.driver.run import run

    spec = TIERS.get(tier, TIERS["full"])
    scene = load_case("channel_flow").with_numerics(precision=precision, **spec)
    t0 = time.perf_counter()
    res = channel_result(run(scene, progress=None, log=None))
    wall = time.perf_counter() - t0
    ok = (res["profile_max_error"] <= PROFILE_GOAL and abs(res["pressure_error"])
          <= PRESSURE_GOAL and res["crossed_walls"] == 0 and res["behind_inflow"] == 0)
    print(f"walled channel, Re = 20: H / dx = {H / res['dx']:g}, {res['particles']} particles, "
          f"{res['steps']} steps, {precision}, wall {wall:.0f} s")
    print(f"  profile over x in [4, 6] H vs the parabola: max error {res['profile_max_error']:.2%}"
          f" of 1.5 U (mean {res['profile_mean_error']:.2%}; goal {PROFILE_GOAL:.0%}); mean "
          f"speed {res['mean_speed_over_U']:.4f} U")
    print(f"  -dp/dx {res['pressure_gradient']:.1f} Pa/m vs 12 mu U / H^2 = "
          f"{res['pressure_gradient_exact']:.1f} ({res['pressure_error']:+.2%}, goal "
          f"{PRESSURE_GOAL:.0%})")
    print("  figure:", _figure(res, f"out/channel_flow_{tier}_{precision}.png"))
    print(f"  fluid through a wall (past its first row) in any frame: {res['crossed_walls']}, "
          f"behind the inflow buffer: {res['behind_inflow']} (past the wall face, inside its "
          f"first half cell: {res['past_wall_face']} particle-frames) -> "
          f"{'PASS' if ok else 'FAIL'}")
    return ok


def _figure(res, path):
    from quanta_jax.validation.figures import plt, save_figure

    fig, ax = plt.subplots(figsize=(5, 3.8))
    ax.plot(res["exact"] / U, res["y"] / H, "k-", label="1.5 U (1 - (2y/H - 1)^2), bin means")
    ax.plot(res["profile"] / U, res["y"] / H, "o", ms=4,
            label=f"quanta_jax, H / dx = {H / res['dx']:g}")
    ax.set(xlabel="u / U (x in [4, 6] H, last third of the run)", ylabel="y / H",
           title=f"walled channel, Re = 20: max error {res['profile_max_error']:.1%} of 1.5 U")
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=110)
