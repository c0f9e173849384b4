"""Small predicates shared by the scene validators."""
from __future__ import annotations

import difflib


def _did_you_mean(word, options):
    close = difflib.get_close_matches(str(word), list(options), n=1)
    return f" Did you mean '{close[0]}'?" if close else ""


def _is_pair(x):
    return isinstance(x, tuple) and len(x) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in x)


def _is_box(b):
    return isinstance(b, tuple) and len(b) == 2 and all(_is_pair(c) for c in b)
