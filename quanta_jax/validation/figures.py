"""Figures of validation studies (matplotlib, Agg): accuracy against cost."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def error_vs_time(points, path, title: str, error_label: str = "error [%]"):
    """Log-log error vs wall time.  ``points``: (label, wall seconds, error in %)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=120)
    walls = [p[1] for p in points]
    errs = [abs(p[2]) for p in points]
    ax.loglog(walls, errs, "o-")
    for label, w, e in points:
        ax.annotate(label, (w, abs(e)), textcoords="offset points", xytext=(5, 5), fontsize=8)
    ax.set_xlabel("wall time [s] (2-core CPU, incl. compile)")
    ax.set_ylabel(error_label)
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
