"""Progress bar for long runs (tqdm): steps, simulated time, steps/s and ETA."""
from __future__ import annotations

import sys

from tqdm.auto import tqdm


def watched() -> bool:
    """Whether a person sees stderr: a terminal, or a Jupyter kernel (tqdm.auto draws a
    widget there)."""
    return sys.stderr.isatty() or "ipykernel" in sys.modules


class Progress:
    def __init__(self, total_steps: int, dt: float, enabled: bool | None = True):
        """``enabled`` None: :func:`watched`."""
        enabled = watched() if enabled is None else enabled
        self.bar = tqdm(total=total_steps, unit="step", disable=not enabled, file=sys.stderr,
                        dynamic_ncols=True, smoothing=0.1) if enabled else None

    def update(self, steps: int, t: float):
        if self.bar is not None:
            self.bar.update(steps)
            self.bar.set_postfix_str(f"t={t:.4g} s", refresh=False)

    def close(self):
        if self.bar is not None:
            self.bar.close()
