"""Planning speed: cold plans over the 54 verification cases, and warm starts from a neighbour;
and what the motors' torque–speed envelopes cost (issue 10).

The 54 cases are the two typical batters of the shipped roster (``typical_r``, ``typical_l``)
× zones 1–9 × 80/90/100 mph. "Cold" is a plan with no warm start (the transcribed problem for
the arm is built once per arm and process: that build, and the first plan with its JIT, are
timed apart); "warm" starts IPOPT from the plan of the neighbouring zone at the same speed.
The targets are absolute (issue 15: warm median < 50 ms; cold p90 < 0.5 s and nothing over 1.5 s).

The envelope's cost is measured in the same run: every case is planned for the default design
and for the same design with its catalogue parts dropped (each motor the rectangle of its
standstill peak torque up to its maximum speed: no envelope rows in the problem, no bus or
thermal report), alternating which goes first case by case (``common.alternate``'s rule), and
the total time over the same cases compared (issue 10: the envelope may not make cold or warm
plans more than 20 % slower; judged on process CPU time, since on the shared machine the wall
clock of a plan varies several-fold between spells; both are reported). One case can take either
side 2–5× longer than another (IPOPT's path, the release poses tried), so a median over the few
cases of ``--quick`` says little: the totals and the median of the per-case ratios are given.

Run: ``python benchmarks/bench_plan.py`` (``--quick``: one batter, zones 1, 5, 9 at 90 mph;
``--rounds N``: every plan timed N times, the order alternated, the median kept).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from common import TARGETS, Row, first_call, report

from pitchbot.arm.design import Arm
from pitchbot.field.batter import load_roster
from pitchbot.planning import motion
from pitchbot.planning.planner import PlanOptions, ocp_for, plan

#: Issue 10's planning-speed condition, as a target string for the rows that compare.
ENVELOPE_TARGET = "issue 10: with the envelope <= 1.2x the same plans without it"


def rectangles(arm: Arm) -> Arm:
    """``arm`` with its catalogue parts dropped: each motor the rectangle of the ratings its parts give."""
    for j, m in enumerate(arm.motors, start=1):
        arm = arm.with_motor(j, torque_peak=m.torque_peak)  # a rating change makes the motor hand-given
    return arm


def _timed(fn) -> tuple[object, float, float]:
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rounds", type=int, default=1,
                    help="time every plan this many times, alternating the order (median counts)")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds {args.rounds}: time every plan at least once")
    roster = load_roster()
    arms = {"envelope": Arm.default()}
    arms["rectangle"] = rectangles(arms["envelope"])
    assert all(m.drive_train is None for m in arms["rectangle"].motors)
    build = {k: first_call(lambda a=a: ocp_for(a, PlanOptions())) for k, a in arms.items()}
    first = {k: first_call(lambda a=a: plan(a, batter=roster["typical_r"], target=5, speed_mph=90))  # JIT
             for k, a in arms.items()}
    batters = ("typical_r",) if args.quick else ("typical_r", "typical_l")
    speeds = (90,) if args.quick else (80, 90, 100)
    zones = (1, 5, 9) if args.quick else range(1, 10)
    names = list(arms)
    cold: dict[str, list[float]] = {k: [] for k in names}
    warm: dict[str, list[float]] = {k: [] for k in names}
    cpu_cold: dict[str, list[float]] = {k: [] for k in names}
    cpu_warm: dict[str, list[float]] = {k: [] for k in names}
    i = 0
    for who in batters:
        for mph in speeds:
            prev: dict[str, object] = {}
            for zone in zones:
                kw = {"batter": roster[who], "target": zone, "speed_mph": mph}
                got: dict[str, object] = {}
                times: dict[tuple[str, str], list[tuple[float, float]]] = {}
                for _ in range(args.rounds):  # each round alternates who goes first; the median round counts
                    for k in (names if i % 2 == 0 else names[::-1]):
                        got[k], w, c = _timed(lambda k=k, kw=kw: plan(arms[k], **kw))
                        times.setdefault((k, "cold"), []).append((w, c))
                        if k in prev:
                            _, w, c = _timed(lambda k=k, kw=kw, start=prev[k]: plan(arms[k], **kw, warm_start=start))
                            times.setdefault((k, "warm"), []).append((w, c))
                    i += 1
                for (k, kind), tw in times.items():
                    w, c = (statistics.median(x) for x in zip(*tw))
                    {"cold": cold, "warm": warm}[kind][k].append(w)
                    {"cold": cpu_cold, "warm": cpu_warm}[kind][k].append(c)
                prev = got
    env_cold, env_warm = cold["envelope"], warm["envelope"]
    p90, worst, w_med = float(np.percentile(env_cold, 90)), max(env_cold), statistics.median(env_warm)
    cases = f"{len(env_cold)} cases" + ("" if len(env_cold) == 54 else " (the target asks all 54)")
    rows = [Row("warm_plan", "s (median)", w_med, target=TARGETS["warm_plan"], met=w_med < 0.05,
                note=f"{len(env_warm)} warm starts from the neighbouring zone, max {max(env_warm):.3f} s"),
            Row("cold_plan_p90", "s (p90)", p90, target=TARGETS["cold_plan_p90"],
                met=p90 < 0.5 and len(env_cold) == 54, note=f"{cases}, median {statistics.median(env_cold):.3f} s"),
            Row("cold_plan_max", "s (max)", worst, target=TARGETS["cold_plan_max"],
                met=worst <= 1.5 and len(env_cold) == 54, note=cases),
            Row("plan_build", "s", build["envelope"], baseline=build["rectangle"],
                note="transcribed problem, once per arm and process (baseline: without the envelope)"),
            Row("plan_first_call", "s", first["envelope"], baseline=first["rectangle"],
                note="first plan after the build: JIT of the kernels, first aim (baseline: without the envelope)")]
    for kind, wall, cpu in (("cold", cold, cpu_cold), ("warm", warm, cpu_warm)):
        # the same cases on both sides: their totals compare the work; a median over a few cases
        # compares whichever case falls in the middle (IPOPT's path differs case by case)
        e, r = sum(wall["envelope"]), sum(wall["rectangle"])
        ce, cr = sum(cpu["envelope"]), sum(cpu["rectangle"])
        paired = statistics.median(a / b for a, b in zip(cpu["envelope"], cpu["rectangle"]))
        rows.append(Row(f"{kind}_plan_envelope_cost", "s (total)", e, baseline=r, ratio=r / e,
                        target=ENVELOPE_TARGET, met=ce <= 1.2 * cr,
                        note=f"{len(wall['envelope'])} cases × {args.rounds} alternated rounds; with/without {e / r:.2f}x wall, "
                             f"{ce / cr:.2f}x CPU ({ce:.2f} / {cr:.2f} s; met on CPU); median of the "
                             f"per-case CPU ratios {paired:.2f}x; medians {statistics.median(wall['envelope']):.3f}"
                             f" / {statistics.median(wall['rectangle']):.3f} s wall"))
    rows += solver_rows(arms["envelope"], [(roster[who], mph, zones) for who in batters for mph in speeds])
    report("plan", "planning speed", rows, quick=args.quick)


def solver_rows(arm: Arm, sweeps: list[tuple[object, int, object]]) -> list[Row]:
    """What bounds a plan's time: each IPOPT solve's iterations and wall time, recorded around
    ``motion.interruptible`` (every solve goes through it), for the cold and warm plans of the
    same cases once more (one round, the default design)."""
    calls: list[tuple[int, float]] = []
    real = motion.interruptible

    def recorded(solver, **kw):  # type: ignore[no-untyped-def]
        t = time.perf_counter()
        out = real(solver, **kw)
        calls.append((int(solver.stats()["iter_count"]), time.perf_counter() - t))
        return out

    per: dict[str, list[tuple[float, int, int, float]]] = {"cold": [], "warm": []}
    motion.interruptible = recorded
    try:
        for batter, mph, zones in sweeps:
            prev = None
            for zone in zones:  # type: ignore[attr-defined]
                for kind in ("cold", "warm") if prev is not None else ("cold",):
                    calls.clear()
                    t = time.perf_counter()
                    got = plan(arm, batter=batter, target=zone, speed_mph=mph,
                               **({"warm_start": prev} if kind == "warm" else {}))
                    wall = time.perf_counter() - t
                    per[kind].append((wall, len(calls), sum(c[0] for c in calls), sum(c[1] for c in calls)))
                    if kind == "cold":
                        cold_plan = got
                prev = cold_plan
    finally:
        motion.interruptible = real
    rows = []
    for kind, r in per.items():
        wall, solves, iters, ipopt = (np.array(x, dtype=float) for x in zip(*r))
        rows.append(Row(f"{kind}_plan_iterations", "iterations (median)", float(np.median(iters)),
                        note=f"{len(r)} plans; 10th-90th percentile {np.percentile(iters, 10):.0f}-"
                             f"{np.percentile(iters, 90):.0f}; solves a plan at most {solves.max():.0f}; "
                             f"{1000 * ipopt.sum() / iters.sum():.2f} ms an iteration; IPOPT "
                             f"{100 * np.median(ipopt / wall):.0f} % of a plan (median), the rest "
                             f"{1000 * np.median(wall - ipopt):.0f} ms"))
    return rows


if __name__ == "__main__":
    main()
