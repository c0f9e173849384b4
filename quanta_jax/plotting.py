"""Matplotlib figures of run files."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

_FIELDS = {
    "speed": ("speed [m/s]", lambda d, k: np.linalg.norm(d.v[k], axis=-1)),
    "vx": ("v_x [m/s]", lambda d, k: d.v[k][:, 0]),
    "vy": ("v_y [m/s]", lambda d, k: d.v[k][:, 1]),
    "pressure": ("pressure [Pa]", lambda d, k: d.p[k]),
    "density": ("density [kg/m^3]", lambda d, k: d.rho[k]),
    "kind": ("kind", lambda d, k: d.kind.astype(float)),
    "uy": ("displacement u_y [m]", lambda d, k: d.fields["u"][k][:, 1]),
    "ux": ("displacement u_x [m]", lambda d, k: d.fields["u"][k][:, 0]),
    "stress_xx": ("disc stress sigma_xx [Pa]", lambda d, k: d.fields["stress"][k][:, 0]),
    "stress_yy": ("disc stress sigma_yy [Pa]", lambda d, k: d.fields["stress"][k][:, 1]),
}
FIELD_NAMES = list(_FIELDS)


def _draw(ax, data, frame: int, field: str, scale=None):
    """Particles (discs drawn at their radius) coloured by ``field`` at ``frame``; coupled
    runs add their discs as outlines.  ``scale`` (vmin, vmax) fixes the colours."""
    label, get = _FIELDS[field]
    needs = {"pressure": data.p, "density": data.rho}.get(field, 0)
    if needs is None or (field in ("ux", "uy", "stress_xx", "stress_yy")
                         and "u" not in data.fields):
        raise ValueError(f"field {field!r} is not in this run (a "
                         f"{'disc' if data.rho is None else 'fluid'} run)")
    r = data.r[frame]
    vals = get(data, frame)
    if "active" in data.fields:  # open boundaries: leave out the parked spare particles
        keep = data.fields["active"][frame].astype(bool)
        r, vals = r[keep], np.broadcast_to(vals, keep.shape)[keep]
    vmin, vmax = scale if scale is not None else (None, None)
    span = np.ptp(r, axis=0).max()
    if data.radius is not None:
        d = 2 * data.radius
        sc = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=r,
                               offset_transform=ax.transData, cmap="viridis")
        sc.set_array(vals)
        sc.set_clim(vmin, vmax)
        ax.add_collection(sc)
        ax.autoscale_view()
    else:
        size = max(1.0, 4e4 / max(len(r), 1) * 0.05)
        sc = ax.scatter(r[:, 0], r[:, 1], c=vals, s=size, cmap="viridis", linewidths=0,
                        vmin=vmin, vmax=vmax)
    if data.disc_radius is not None:  # a coupled run: the discs as outlines
        d = 2 * data.disc_radius
        ax.add_collection(EllipseCollection(
            d, d, np.zeros_like(d), units="xy", offsets=data.fields["disc_r"][frame],
            offset_transform=ax.transData, facecolors="none", edgecolors="0.2",
            linewidths=1.0))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{data.scene.name}  t = {data.t[frame]:.4g} s  (frame {frame})")
    ax.margins(0.02 * span)
    return sc, label


def plot_frame(data, frame: int, field: str, out):
    """A figure of ``field`` at ``frame`` (see :func:`_draw`), written to ``out``."""
    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    sc, label = _draw(ax, data, frame, field)
    fig.colorbar(sc, ax=ax, label=label)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def animate(data, field: str, out, fps: int = 10):
    """Every frame of ``field`` as an animated GIF (Pillow) at ``out``, one colour scale."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    vals = np.concatenate([_FIELDS[field][1](data, k) for k in range(len(data.t))])
    scale = (float(np.nanmin(vals)), float(np.nanmax(vals)))
    fig, ax = plt.subplots(figsize=(7, 5), dpi=90)
    sc, label = _draw(ax, data, 0, field, scale)
    fig.colorbar(sc, ax=ax, label=label)
    fig.tight_layout()

    def show(k):
        ax.clear()
        _draw(ax, data, k, field, scale)

    FuncAnimation(fig, show, frames=len(data.t)).save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
