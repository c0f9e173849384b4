"""Small predicates shared by the scene validators."""
from __future__ import annotations

import difflib

MAX_STEPS = 1e9  # a billion steps of a thousand particles: days on a CPU


def _did_you_mean(word, options):
    close = difflib.get_close_matches(str(word), list(options), n=1)
    return f" Did you mean '{close[0]}'?" if close else ""


def _is_pair(x):
    return isinstance(x, tuple) and len(x) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in x)


def _is_box(b):
    return isinstance(b, tuple) and len(b) == 2 and all(_is_pair(c) for c in b)


def add_run_length(num, dt: float, add) -> None:
    """Refuse a run of more than :data:`MAX_STEPS` steps of ``dt`` (an end time far beyond
    what the scene can reach)."""
    if num.t_end / dt > MAX_STEPS:
        add("numerics.t_end", f"= {num.t_end:g} s is {num.t_end / dt:.3g} steps of dt = "
            f"{dt:.3g} s, more than {MAX_STEPS:.0e}: shorten t_end or coarsen the scene.")
