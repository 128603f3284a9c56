"""Shared benchmark machinery: alternated timing, result rows against the issue-15 targets, JSON output.

Every benchmark times both sides in the same run, alternating them round by round (the order
reversed every other round) so a slow spell of the shared machine falls on all contenders alike,
reports the median, keeps compile/first-call cost apart from the steady state, and writes its rows
to ``benchmarks/results/<name>.json`` (gitignored) for :mod:`table` to collect.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"

#: The goals of issue 15 (each a benchmark on the project's 2-core machine), by figure key.
TARGETS: dict[str, str] = {
    "batched_id": "batched inverse dynamics, 1e5 states: >= 100x Pinocchio's per-state loop",
    "batched_mm": "batched mass matrix, 1e5 states: >= 100x Pinocchio's per-state loop",
    "single_id": "single-state arm.inverse_dynamics: <= 1x Pinocchio's rnea",
    "single_mm": "single-state arm.mass_matrix: <= 1x Pinocchio's crba",
    "flight": "batched flight at 0.01 in plate accuracy: >= 300x a lean solve_ivp",
    "warm_plan": "warm plan: < 50 ms median",
    "cold_plan_p90": "cold plan: < 0.5 s at the 90th percentile over all 54 cases",
    "cold_plan_max": "cold plan: nothing over 1.5 s over all 54 cases",
    "throw": "one throw(): < 5 ms",
    "throw_vs_mujoco": "one throw(): faster than MuJoCo stepping the same throw with the same controller",
    "throw_batch": "throw_batch with every imperfection on: >= 1e4 throws/s",
    "throw_batch_compliant": "throw_batch with the compliant drive train on: >= 1e3 throws/s (issue 11)",
    "montecarlo": "Monte Carlo on 2 processes: >= 1.8x one process",
    "montecarlo_scaling": "Monte Carlo per-pitch cost flat from 1e4 to 1e6 pitches (at most 10 % more a pitch)",
    "first_throw": "first pitchbot throw on a fresh clone: < 10 s",
}


@dataclass
class Row:
    """One figure of a benchmark: pitchbot's value, the baseline's, their ratio and the target.

    ``ratio`` is "how many times better pitchbot is" (baseline time / pitchbot time, or pitchbot
    rate / baseline rate); ``met`` is None when the figure has no target or was not measurable.
    """

    figure: str
    unit: str
    pitchbot: float
    baseline: float | None = None
    ratio: float | None = None
    target: str = ""
    met: bool | None = None
    note: str = ""


def alternate(contenders: dict[str, Callable[[], object]], n_rounds: int, *,
              clock: Callable[[], float] = time.perf_counter) -> dict[str, float]:
    """Median seconds of each contender over ``n_rounds`` rounds, the order reversed every other round.

    ``clock``: wall time by default; ``time.thread_time`` (this thread's CPU time, which leaves
    out the time the OS gives other processes) suits single-threaded contenders on a loaded machine.
    """
    if n_rounds < 1:
        raise ValueError(f"n_rounds = {n_rounds}: time at least one round")
    times: dict[str, list[float]] = {k: [] for k in contenders}
    names = list(contenders)
    for r in range(n_rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            t0 = clock()
            contenders[name]()
            times[name].append(clock() - t0)
    return {k: float(np.median(v)) for k, v in times.items()}


def repeat(fn: Callable[[], object], n: int) -> Callable[[], None]:
    """``fn`` called ``n`` times in a row, as one contender (for calls too short to time alone)."""
    def run() -> None:
        for _ in range(n):
            fn()
    return run


def first_call(fn: Callable[[], object]) -> float:
    """Seconds of one call: the compile (or cache load) and first-call cost, kept out of the medians."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def print_rows(title: str, rows: list[Row]) -> None:
    """The rows as a table: figure, pitchbot, baseline, ratio, target, met or not."""
    print(f"\n{title}")
    print(format_table([asdict(r) for r in rows]))


def format_table(rows: list[dict]) -> str:
    """Plain-text table of row dicts (as saved in the JSON files)."""
    def num(x: float | None) -> str:
        return "" if x is None else f"{x:.4g}"

    head = ("figure", "unit", "pitchbot", "baseline", "ratio", "met", "target")
    body = [(r["figure"], r["unit"], num(r["pitchbot"]), num(r["baseline"]),
             "" if r["ratio"] is None else f"{r['ratio']:.3g}x",
             {True: "met", False: "NOT met", None: ""}[r["met"]], r["target"]) for r in rows]
    widths = [max(len(str(c)) for c in col) for col in zip(head, *body)]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(line, widths)).rstrip() for line in (head, *body)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def save(name: str, rows: list[Row], *, quick: bool, **meta: object) -> Path:
    """Write the run to ``benchmarks/results/<name>.json`` (rows, machine, quick flag, extra facts)."""
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    doc = {"benchmark": name, "quick": quick, "time": time.strftime("%Y-%m-%dT%H:%M:%S"),
           "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                       "python": platform.python_version(), "processor": platform.processor()},
           "meta": meta, "rows": [asdict(r) for r in rows]}
    path.write_text(json.dumps(doc, indent=1, default=float))
    return path


def report(name: str, title: str, rows: list[Row], *, quick: bool, **meta: object) -> None:
    """Print the rows and save them (the last thing every benchmark does)."""
    print_rows(title + (" (quick run: not a measurement)" if quick else ""), rows)
    print(f"saved {save(name, rows, quick=quick, **meta)}")
