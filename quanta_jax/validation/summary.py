"""Run several validations and write one summary table.

Each validation prints its own table, lines that state its goals (they contain "goal",
e.g. ``goal: ... met`` or ``MISSED``) and ``figure: PATH`` lines; :func:`run_validations`
runs the named ones in turn, echoes their output, keeps those lines, the result and the
wall time, and
:func:`summary_table` writes them as one Markdown table (case, tier, precision, goal,
result, wall time, figures).  A validation that raises is recorded as ``error`` with the
exception, and the others still run.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import sys
import time
import traceback
from pathlib import Path


@dataclasses.dataclass
class ValidationRecord:
    name: str
    tier: str
    precision: str
    result: str  # 'met', 'MISSED' or 'error'
    goals: list  # the validation's lines that state a goal
    figures: list  # the paths of its 'figure: ...' lines
    wall_time_s: float
    error: str = ""


class _Tee(io.TextIOBase):
    """Writes to the terminal and keeps a copy."""

    def __init__(self, stream):
        self.stream, self.copy = stream, io.StringIO()

    def write(self, text):
        self.stream.write(text)
        self.copy.write(text)
        return len(text)

    def flush(self):
        self.stream.flush()


def run_validation(name: str, fn, tier: str, precision: str | None) -> ValidationRecord:
    """Run one validation ``fn(tier=, precision=) -> bool``, echoing its output."""
    tee = _Tee(sys.stdout)
    t0 = time.perf_counter()
    kw = {"precision": precision} if precision else {}
    error = ""
    with contextlib.redirect_stdout(tee):
        try:
            ok = bool(fn(tier=tier, **kw))
        except Exception as err:  # noqa: BLE001 -- recorded, and the others still run
            ok, error = False, f"{type(err).__name__}: {err}"
            traceback.print_exc(file=sys.stdout)
    lines = tee.copy.getvalue().splitlines()
    return ValidationRecord(
        name=name, tier=tier, precision=precision or "its default",
        result="error" if error else ("met" if ok else "MISSED"),
        goals=[ln.strip() for ln in lines if "goal" in ln.lower()],
        figures=[ln.split("figure:", 1)[1].strip() for ln in lines if "figure:" in ln],
        wall_time_s=time.perf_counter() - t0, error=error)


def summary_table(records: list) -> str:
    """The records as a Markdown table."""
    rows = ["| case | tier | precision | goal | result | wall [s] | figures |",
            "|---|---|---|---|---|---|---|"]
    for r in records:
        goal = "; ".join(r.goals) if r.goals else "(no goal line)"
        if r.error:
            goal += f" -- {r.error}"
        figures = ", ".join(f"[{Path(f).name}]({f})" for f in r.figures) or ""
        rows.append(f"| {r.name} | {r.tier} | {r.precision} | {goal.replace('|', '/')} | "
                    f"{r.result} | {r.wall_time_s:.0f} | {figures} |")
    met = sum(r.result == "met" for r in records)
    rows.append("")
    rows.append(f"{met} of {len(records)} met.")
    return "\n".join(rows) + "\n"


def run_validations(validations: dict, names: list, tier: str, precision: str | None,
                    summary: str | None = None) -> list:
    """Run ``names`` (keys of ``validations``) in turn; write the summary table to the
    ``summary`` path after each (a long run that is stopped keeps what it finished)."""
    records = []
    for name in names:
        print(f"=== {name} (tier {tier}) ===", flush=True)
        records.append(run_validation(name, validations[name], tier, precision))
        if summary:
            Path(summary).parent.mkdir(parents=True, exist_ok=True)
            Path(summary).write_text(summary_table(records))
    return records
