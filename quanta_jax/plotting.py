"""Matplotlib figures of run files."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_FIELDS = {
    "speed": ("speed [m/s]", lambda d, k: np.linalg.norm(d.v[k], axis=-1)),
    "vx": ("v_x [m/s]", lambda d, k: d.v[k][:, 0]),
    "vy": ("v_y [m/s]", lambda d, k: d.v[k][:, 1]),
    "pressure": ("pressure [Pa]", lambda d, k: d.p[k]),
    "density": ("density [kg/m^3]", lambda d, k: d.rho[k]),
    "kind": ("kind (0 fluid, 1 wall)", lambda d, k: d.kind.astype(float)),
}


def plot_frame(data, frame: int, field: str, out):
    label, get = _FIELDS[field]
    r = data.r[frame]
    vals = get(data, frame)
    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    span = np.ptp(r, axis=0).max()
    size = max(1.0, 4e4 / max(len(r), 1) * 0.05)
    sc = ax.scatter(r[:, 0], r[:, 1], c=vals, s=size, cmap="viridis", linewidths=0)
    fig.colorbar(sc, ax=ax, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{data.scene.name}  t = {data.t[frame]:.4g} s  (frame {frame})")
    ax.margins(0.02 * span)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
