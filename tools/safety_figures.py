"""Every figure docs/safety.md quotes, re-measured on the shipped design in one run.

The docs' figures come from ``pitchbot safety`` (the 100 mph pitches to zones 1, 5 and 9; the
90 mph pitch to zone 5; ``--brake-scale 2`` and ``3`` on the 100 mph pitch to zone 5). This
script plans the same pitches (``plan(Arm.default(), batter=Batter.default(), target=…,
speed_mph=…)``, what the command plans with its defaults), runs the same fault sweep
(:func:`pitchbot.analysis.safety.sweep_faults`, 20 ms) and prints each figure under the docs
section that quotes it, so a re-sized design can be re-measured with one command::

    PYTHONPATH=src python tools/safety_figures.py                 # everything (about 3 min on 2 loaded cores)
    PYTHONPATH=src python tools/safety_figures.py --only stops,90  # the stopping table and the 90 mph pins
    PYTHONPATH=src python tools/safety_figures.py --design my_arm.toml

Sections: ``stops`` (the stopping table), ``100`` (the 100 mph verdict, worst faults, mound,
ball paths, keep-out zone), ``90`` (the 90 mph pins and the 20 ms late ball), ``brakes`` (the
brake-scale table). tests/test_safety.py pins the figures the docs single out.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from pitchbot.analysis import safety as sa
from pitchbot.arm.design import Arm
from pitchbot.field.batter import Batter
from pitchbot.planning.planner import plan
from pitchbot.throwing import faults as fl
from pitchbot.throwing.throw import throw

SECTIONS = ("stops", "100", "90", "brakes")
J2_LOWER = "joint 2 lower stop"


def _plan(arm: Arm, target: int, speed_mph: float):  # type: ignore[no-untyped-def]
    return plan(arm, batter=Batter.default(), target=target, speed_mph=speed_mph)


def _impact(r: fl.FaultResult, what: str) -> fl.Impact | None:
    return next((i for i in r.impacts if i.what == what), None)


def _worst(results: list[fl.FaultResult], what: str, kind: str | None = None
           ) -> tuple[fl.FaultResult, fl.Impact] | None:
    hits = [(r, i) for r in results if kind is None or r.fault.kind == kind
            for i in [_impact(r, what)] if i is not None]
    return max(hits, key=lambda x: x[1].energy) if hits else None


def _rest(r: fl.FaultResult) -> float:
    return r.time_to_rest if math.isfinite(r.time_to_rest) else math.inf


def stops(arm: Arm) -> None:
    print("== Stopping data (analysis.safety.stopping_data, as 'pitchbot safety' takes it)")
    rows = sa.stopping_data(arm)
    for j in (1, 2, 3):
        rs = {c: sorted((r for r in rows if r.joint == j and r.category == c), key=lambda r: r.speed) for c in (0, 1)}
        fmt = " / ".join
        print(f"| {j} | {fmt(f'{r.speed:.1f}' for r in rs[0])} | {fmt(f'{r.time:.3f}' for r in rs[0])} | "
              f"{fmt(f'{r.angle:.2f}' for r in rs[0])} | {fmt(f'{r.time:.3f}' for r in rs[1])} | "
              f"{fmt(f'{r.angle:.2f}' for r in rs[1])} |")
        ratio = [a.angle / b.angle for a, b in zip(rs[0], rs[1])]
        print(f"   joint {j}: cat. 0 / cat. 1 angle {min(ratio):.1f} to {max(ratio):.1f}")
    print(f"   joint 1 gearbox input inertia reflected: {arm.params().rotor_inertia[0] * arm.gear_ratio[0] ** 2:.2f} kg·m²")


def pitch_100(arm: Arm) -> list[fl.FaultResult]:
    print("== 100 mph, zones 1, 5 and 9 ('pitchbot safety --speed 100 --targets \"1;5;9\"')")
    plans = [_plan(arm, t, 100.0) for t in (1, 5, 9)]
    per: dict[int, list[fl.FaultResult]] = {}
    for t, p in zip((1, 5, 9), plans):
        per[t] = throw(p, fault=sa.sweep_faults(p))
    results = [r for t in (1, 5, 9) for r in per[t]]
    a = sa.SafetyAssessment(arm=arm, results=results, zone=sa.keep_out_zone(results, margin=0.3), stops=[],
                            plan_summary=dict(plans[0].summary))
    print(f"faults: {len(results)}; verdict: {'PASSED' if a.passed else 'FAILED'}")
    for c in a.checks():
        print(f"   check {c.name}: {'pass' if c.passed else 'FAIL'} worst {c.worst:.4g} {c.unit} "
              f"(limit {c.limit:.4g}); {c.note}")
    for t, p in zip((1, 5, 9), plans):
        rs = per[t]
        over = [r for r in rs if (i := _impact(r, J2_LOWER)) is not None and not i.ok]
        print(f"zone {t}: {len(rs)} faults, {len(over)} overload {J2_LOWER}; release planned at "
              f"{p.durations[0]:.3f} s, motion ends {p.trajectory.duration:.3f} s")
        for kind in ("supply_loss", "encoder", "sto", "brake", "ss1"):
            w = _worst(rs, J2_LOWER, kind)
            if w is None:
                print(f"   {kind}: no impact on {J2_LOWER}")
                continue
            r, i = w
            print(f"   worst {kind}: {r.fault.label()}: {i.energy:.0f} J ({i.energy - i.rating:+.0f} J on the "
                  f"{i.rating:.0f} J rating), peak {i.peak / 1e3:.1f} kN·m, trip {r.trip} at {r.t_torque_off:.3f} s")
        ss1 = [r for r in rs if r.fault.kind == "ss1"]
        print(f"   SS1: stop impacts {sum(1 for r in ss1 for i in r.impacts if 'stop' in i.what)}, "
              f"longest to rest {max(_rest(r) for r in ss1):.3f} s")
        slow = max(rs, key=_rest)
        print(f"   longest to rest: {slow.fault.label()} {_rest(slow):.2f} s")
        w = _worst(rs, "mound")
        if w is not None:
            r, i = w
            pk = max((x for x in rs for x in [_impact(x, "mound")] if x is not None), key=lambda x: x.peak)
            print(f"   mound: most energy {i.energy:.0f} J ({r.fault.label()}, {i.peak / 1e3:.1f} kN); "
                  f"highest force {pk.peak / 1e3:.1f} kN")
        for r in ss1:
            for i in r.impacts:
                if "stop" in i.what:
                    print(f"   SS1 impact: {r.fault.label()}: {i.what} {i.energy:.0f} J (rated {i.rating:.0f} J)")
        late = next(r for r in rs if r.fault.kind == "release_late" and abs(r.fault.shift - 0.08) < 1e-9)
        if late.ball is not None:
            print(f"   release_late by 80 ms: net speed {late.ball.net_speed:.1f} m/s, lands at "
                  f"y = {late.ball.landing[1]:.1f} m")
        drive = [r.ball.landing[1] for r in rs if r.fault.kind in fl.DRIVE_FAULTS and r.ball is not None]
        print(f"   drive faults' balls: farthest behind the plate y = {max(drive):.1f} m")
    print(f"base at y = {arm.to_statcast(np.zeros(3))[1]:.1f} m")
    z = a.zone.extent()
    print("keep-out zone: " + ", ".join(f"{k} {v:.1f}" for k, v in z.items()))
    return per[5]


def pitch_90(arm: Arm) -> None:
    print("== 90 mph, zone 5 ('pitchbot safety --speed 90')")
    p = _plan(arm, 5, 90.0)
    faults = [fl.Fault("encoder", t=0.2, joint=2), fl.Fault("sto", t=0.2), fl.Fault("supply_loss", t=0.2)]
    for f, r in zip(faults, throw(p, fault=faults)):
        i = _impact(r, J2_LOWER)
        print(f"   {f.label()}: {J2_LOWER} " + ("no impact" if i is None else f"{i.energy:.1f} J"))
    ss1 = throw(p, fault=sa.sweep_faults(p, kinds=("ss1",)))
    print(f"   SS1 every 20 ms: stop impacts {sum(1 for r in ss1 for i in r.impacts if 'stop' in i.what)}")
    late = throw(p, fault=fl.Fault("release_late", shift=0.02))
    b = late.ball
    if b is not None:
        base_y = arm.to_statcast(np.zeros(3))[1]
        print(f"   release_late by 20 ms: leaves at {np.linalg.norm(b.velocity):.1f} m/s, lands at "
              f"y = {b.landing[1]:.1f} m ({base_y - b.landing[1]:.1f} m in front of the base)")


def brakes(arm: Arm, zone5: list[fl.FaultResult] | None) -> None:
    print("== 100 mph, zone 5, brakes scaled ('pitchbot safety --speed 100 --target 5 --brake-scale K')")
    for k in (1.0, 2.0, 3.0):
        if k == 1.0 and zone5 is not None:
            rs = zone5
        else:
            p = _plan(arm if k == 1.0 else sa.with_brakes_scaled(arm, k), 5, 100.0)
            rs = throw(p, fault=sa.sweep_faults(p))
        w = _worst(rs, J2_LOWER)
        stops_hit = sum(1 for r in rs for i in r.impacts if "stop" in i.what)
        slow = max(rs, key=_rest)
        imp = "no hard-stop impact" if w is None else \
            f"{w[1].energy:.0f} J ({w[0].fault.label()}, {w[1].energy - w[1].rating:+.0f} J on the rating)"
        print(f"   x {k:g}: worst {J2_LOWER}: {imp}; stop impacts {stops_hit}; longest to rest "
              f"{_rest(slow):.2f} s ({slow.fault.label()})")
        a = sa.SafetyAssessment(arm=arm, results=rs,
                                zone=sa.keep_out_zone(rs, margin=0.3), stops=[])
        for c in a.checks()[:2]:
            print(f"      {c.name}: {'pass' if c.passed else 'FAIL'}; {c.note}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", help="design TOML file (default: the shipped design)")
    ap.add_argument("--only", default=",".join(SECTIONS),
                    help=f"comma-separated sections among {', '.join(SECTIONS)} (default: all)")
    args = ap.parse_args()
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    bad = [s for s in only if s not in SECTIONS]
    if bad:
        ap.error(f"unknown section(s) {', '.join(bad)}: choose among {', '.join(SECTIONS)}")
    arm = Arm.from_toml(args.design) if args.design else Arm.default()
    if "stops" in only:
        stops(arm)
    zone5 = pitch_100(arm) if "100" in only else None
    if "90" in only:
        pitch_90(arm)
    if "brakes" in only:
        brakes(arm, zone5)


if __name__ == "__main__":
    main()
