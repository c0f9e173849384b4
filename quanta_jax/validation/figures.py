"""Figures of validation studies (matplotlib, Agg): accuracy against cost."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save_figure(fig, path, dpi=None) -> Path:
    """Lay ``fig`` out, write it to ``path`` (its folder made if missing), close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def error_vs_time(points, path, title: str, error_label: str = "error [%]"):
    """Log-log error vs wall time.  ``points``: (label, wall seconds, error in %)."""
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
    return save_figure(fig, path)


def values_vs_time(panels: dict, path, title: str):
    """Where no converged value is known: each quantity against wall time (log x), one
    panel per quantity.  ``panels``: {y label: [(point label, wall seconds, value)]}."""
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6), dpi=120,
                             squeeze=False)
    for ax, (ylabel, points) in zip(axes[0], panels.items()):
        ax.semilogx([p[1] for p in points], [p[2] for p in points], "o-")
        for label, w, v in points:
            ax.annotate(label, (w, v), textcoords="offset points", xytext=(4, 4), fontsize=8)
        ax.set_xlabel("wall time [s] (2-core CPU, incl. compile)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, path)
