"""pitchbot's command line: parses, calls the library, prints. No physics here.

Exit codes: 0 success, 1 the request cannot be met (an infeasible plan, a failed
requirement), 2 bad input (a malformed file, an unknown option, a value out of range, an
output that cannot be written, an unreachable cluster), 130 interrupted (Ctrl-C). Bad input
never gives a traceback, and outputs are checked before any work starts.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pitchbot import __version__
from pitchbot.analysis.cluster import ClusterError
from pitchbot.ball.pitch_types import HANDS, PITCH_CODES
from pitchbot.config import ConfigError

EXAMPLES = """\
examples:
  pitchbot design                      report on the shipped default design
  pitchbot design my_arm.toml --json   the same for your design, as JSON
  pitchbot design --template > my_arm.toml
  pitchbot urdf -o arm.urdf            export for Pinocchio, ROS, Drake, MuJoCo
  pitchbot batters                     the shipped roster with zones
  pitchbot pitch-types --hand L        typical speed, spin, axis and movement per pitch type, with sources
  pitchbot zone-chart --batter typical_r -o zone.png
  pitchbot plan                        the main job: a 90 mph pitch down the middle, saved to out/
  pitchbot plan --speed 95 --target "low and away" --batter tall_l --json
  pitchbot view out/plan.json -o out/view.html --camera side
  pitchbot export out/plan.json -o out/robot   ROS 2 trajectory + controllers, 2 kHz setpoints, release trigger
  pitchbot throw --speed 95 --target 9 -o out/      closed loop, with plots; --batch 1000, --mujoco
  pitchbot verify --n 200 --html out/report.html    the verification matrix (exit 1 if a requirement fails)
  pitchbot safety --speed 100 --targets "1;5;9" -o out/   faults, stopping data, keep-out zone (exit 1 on a failed criterion)
  pitchbot montecarlo --speed 100 --target 1 --n 10000 --workers 2
  pitchbot size --motors akm8x:akm5x,akm7x:akm5x --png out/pareto.png
  pitchbot campaign --delta-cd 0.005 --simulate 200
  pitchbot characterize examples/ball_test/tracks.csv --reference official
  pitchbot replicate examples/ball_test/statcast_rows.csv --index 1
  pitchbot identify examples/identification/log.csv --design my_arm.toml -o identified.toml
  pitchbot correct examples/identification/pitches.csv    the repeating miss per pitch and the next aim
  pitchbot precompile                  compile and cache the kernels once (./dev.sh does it after install)
"""

# -- parsing the edges: argparse types that refuse bad values with a message (exit 2) ------------
#: Statcast's zone numbers: 1-9 inside the zone, 11-14 the four quadrants outside it (no 10).
ZONES = (*range(1, 10), *range(11, 15))


def zone_list(text: str) -> list[int]:
    """``--zones``: numbers and ranges, e.g. ``1-9`` or ``1,3,7-9`` (Statcast zones 1-9, 11-14)."""
    out: list[int] = []
    for item in text.split(","):
        lo, sep, hi = item.strip().partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise argparse.ArgumentTypeError(f"cannot read {item.strip()!r} of {text!r} as a zone or a range; "
                                             "write e.g. --zones 1-9 or --zones 1,3,7-9") from None
        if a > b:
            raise argparse.ArgumentTypeError(f"the range {item.strip()!r} runs backwards; write {b}-{a}")
        bad = [z for z in range(a, b + 1) if z not in ZONES]
        if bad:
            raise argparse.ArgumentTypeError(f"zone {bad[0]} in {item.strip()!r} does not exist; Statcast's zones "
                                             "are 1-9 (the strike zone) and 11-14 (outside it)")
        out += [z for z in range(a, b + 1) if z not in out]
    return out


def group_keys(text: str) -> tuple[str, ...]:
    """``--group-by``: Savant columns to split a Statcast fit by (pitcher, pitch_type, game_date)."""
    from pitchbot.balltest.statcast_fit import GROUP_KEYS

    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in keys if k not in GROUP_KEYS]
    if bad or not keys:
        raise argparse.ArgumentTypeError(f"cannot group by {', '.join(bad) or repr(text)}; use any of "
                                         + ",".join(GROUP_KEYS))
    return keys


def finite_list(text: str) -> list[float]:
    """A comma-separated list of finite numbers (``--speeds 80,90,100``)."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"cannot read {text!r} as comma-separated numbers; write e.g. 80,90,100"
                                         ) from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} has a value that is not a finite number; give finite numbers")
    return values


def _number(kind: Callable[[str], Any], what: str, ok: Callable[[Any], bool]) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"cannot read {text!r} as {what}") from None
        if not (math.isfinite(value) and ok(value)):
            raise argparse.ArgumentTypeError(f"{text} is not {what}")
        return value

    parse.__name__ = what  # argparse names the type in its messages
    return parse


finite = _number(float, "a finite number", lambda v: True)
positive = _number(float, "a positive number", lambda v: v > 0)
non_negative = _number(float, "a number ≥ 0", lambda v: v >= 0)
count = _number(int, "a whole number ≥ 1", lambda v: v >= 1)
count0 = _number(int, "a whole number ≥ 0", lambda v: v >= 0)


def _pairs(kind: Callable[[str], Any], what: str, example: str) -> Callable[[str], list[tuple[Any, Any]]]:
    """``A:B,C:D`` (joint-2:joint-3 pairs) for ``size --gear`` and ``--motors``."""
    def parse(text: str) -> list[tuple[Any, Any]]:
        out = []
        for item in text.split(","):
            parts = item.split(":")
            if len(parts) != 2 or not all(p.strip() for p in parts):
                raise argparse.ArgumentTypeError(f"{item!r} is not a joint-2:joint-3 pair of {what}; "
                                                 f"write e.g. {example}")
            try:
                out.append((kind(parts[0].strip()), kind(parts[1].strip())))
            except (ValueError, argparse.ArgumentTypeError):
                raise argparse.ArgumentTypeError(f"cannot read {item!r} as a pair of {what}; write e.g. {example}"
                                                 ) from None
        return out

    return parse


def _say(text: str, *, file: Any = None) -> None:
    """Print text for a person: without control characters (names from files can carry escapes)."""
    from pitchbot.io import printable

    print(printable(text), file=file or sys.stdout)


def _dumps(data: Any) -> str:
    """JSON for stdout: strict (no NaN or Infinity), numpy values as numbers."""
    from pitchbot.io import dumps_json

    return dumps_json(data)


def _read_plan(path: str) -> Any:
    """A plan.json written by ``pitchbot plan`` (bounded read; any other file is a ConfigError)."""
    from pitchbot.config import read_text_bounded
    from pitchbot.planning.planner import Plan

    fix = "give a plan.json written by 'pitchbot plan'"
    try:
        text = read_text_bounded(path)
    except (OSError, ValueError) as exc:
        raise ConfigError(path, "", f"cannot read the plan ({exc})", fix) from None
    try:
        return Plan.from_json(text, source=path)
    except ConfigError:
        raise
    except (ValueError, KeyError, TypeError, AttributeError, IndexError) as exc:
        raise ConfigError(path, "", f"not a pitchbot plan ({type(exc).__name__}: {exc})", fix) from None


#: The outputs each command writes: its options naming a file, and those naming a folder.
_FILE_OUTPUTS = ("html", "png", "plot")
_FOLDER_OUTPUT = {"plan", "throw", "export", "safety"}


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, an output that cannot be written (:func:`pitchbot.io.check_writable`)."""
    from pitchbot.io import check_writable

    for name in _FILE_OUTPUTS:
        if getattr(args, name, None):
            check_writable(getattr(args, name))
    out = getattr(args, "output", None)
    if out:
        check_writable(out, folder=args.command in _FOLDER_OUTPUT)


def _load_arm(path: str | None) -> Any:
    from pitchbot.arm.design import Arm

    return Arm.from_toml(path) if path else Arm.default()


def _write_or_print(text: str, out: str | None) -> None:
    if out:
        from pitchbot.io import write_text_atomic

        write_text_atomic(out, text)
        print(f"wrote {out}", file=sys.stderr)
    else:
        _say(text.removesuffix("\n"))


def cmd_design(args: argparse.Namespace) -> int:
    from pitchbot.report.text import design_report, design_summary

    if args.template:
        from pitchbot.arm.design import Arm

        _write_or_print(Arm.default().to_toml(), args.output)
        return 0
    arm = _load_arm(args.design)
    text = _dumps(design_summary(arm)) if args.json else design_report(arm)
    _write_or_print(text, args.output)
    return 0


def cmd_urdf(args: argparse.Namespace) -> int:
    from pitchbot.arm.urdf import arm_to_urdf

    _write_or_print(arm_to_urdf(_load_arm(args.design), with_ball=not args.no_ball), args.output)
    return 0


def cmd_batters(args: argparse.Namespace) -> int:
    from pitchbot.field.batter import load_roster

    roster = load_roster(args.roster)
    if args.json:
        print(_dumps({k: {"name": b.name, "hand": b.hand, "sz_top": b.sz_top, "sz_bot": b.sz_bot,
                              "height": b.height} for k, b in roster.items()}))
    else:
        for key, b in roster.items():
            _say(f"{key:>16}  {b.describe()}")
    return 0


def cmd_pitch_types(args: argparse.Namespace) -> int:
    from pitchbot.ball.pitch_types import pitch_types

    if args.plan:
        return _planned_pitch_types(args)
    presets = pitch_types()
    refs = next(iter(presets.values())).references
    if args.json:
        _say(_dumps({"hand": args.hand, "references": dict(refs),
                     "pitch_types": {code: {"name": p.name, **p.savant(args.hand), "sources": p.source_keys(args.hand)}
                                     for code, p in presets.items()}}))
        return 0
    print(f"{'':4}{'pitch type':<20}{'mph':>6}{'rpm':>6}{'axis°':>7}{'active':>7}{'pfx_x in':>9}{'pfx_z in':>9}"
          f"   ({'RHP' if args.hand == 'R' else 'LHP'}, catcher's view)")
    for code, p in presets.items():
        s = p.savant(args.hand)
        print(f"{code:<4}{p.name:<20}{s['release_speed']:>6.1f}{s['release_spin_rate']:>6.0f}{s['spin_axis']:>7.0f}"
              f"{s['spin_efficiency']:>7.2f}{s['pfx_x']:>9.1f}{s['pfx_z']:>9.1f}")
    cited = sorted({key for p in presets.values() for key in p.source_keys(args.hand).values()})
    print("\nsources (which figure comes from which: pitchbot pitch-types --json):")
    for key in cited:
        print(f"  {key}: {refs[key]}")
    return 0


def _planned_pitch_types(args: argparse.Namespace) -> int:
    """``pitch-types --plan``: every preset planned on the design, as a Markdown table (the README's)."""
    from pitchbot.analysis.pitch_matrix import plan_pitch_types
    from pitchbot.report.pitch_types import pitch_type_table

    rows = plan_pitch_types(_design(args), batter=_batter(args), hand=args.hand, targets=(_target(args.target),),
                            progress=Progress("pitch types", unit="plan"))
    if args.json:
        _say(_dumps({"rows": [r.to_dict() for r in rows]}))
    else:
        _say(pitch_type_table(rows))
        print(f"\n(planned for {_batter(args).name}, target {args.target}, pitcher's hand {args.hand}; "
              "* outside the 80-100 mph requirement: the preset's own speed)")
    return 0 if all(r.measured is not None for r in rows) else 1


def _batter(args: argparse.Namespace) -> Any:
    from pitchbot.field.batter import Batter, load_roster

    if args.batter is None:
        return Batter.default()
    roster = load_roster(args.roster)
    if args.batter not in roster:
        raise ConfigError(args.roster or "roster", args.batter, "no such batter",
                          "use one of: " + ", ".join(roster))
    return roster[args.batter]


def cmd_zone_chart(args: argparse.Namespace) -> int:
    from pitchbot.report.plotting.zone import save_zone_chart

    path = save_zone_chart(args.output, _batter(args))
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _target(text: str) -> Any:
    """A zone number, a named location, or 'plate_x,plate_z' in ft."""
    text = text.strip()
    if text.isdigit():
        return int(text)
    if "," in text:
        from pitchbot.units import FT

        try:
            x, z = (float(v) for v in text.split(","))
        except ValueError:
            raise ConfigError("--target", "", f"cannot read {text!r} as 'plate_x,plate_z' in ft",
                              "write e.g. --target 0.5,2.2") from None
        return (x * FT, z * FT)
    return text


def _ball_env(args: argparse.Namespace) -> tuple[Any, Any]:
    from pitchbot.ball.environment import Environment

    ball = _ball_spec(args.ball) if args.ball else None
    env = None
    if args.env and args.park:
        raise ConfigError("--env", "", f"both --env {args.env} and --park {args.park} given", "give one of them")
    if args.env:
        env = Environment.from_toml(args.env)
    elif args.park:
        env = Environment.park(args.park)
    return ball, env


def _plan_pictures(p: Any, arm: Any, batter: Any, out: Path, ball: Any, env: Any) -> list[Path]:
    """The plan's plots (joint motion against limits, operating points on the drives' curves, ball path) and its 3D view."""
    from pitchbot.planning.drive_report import envelope_curves
    from pitchbot.report.plotting.conventions import pitch_title
    from pitchbot.report.plotting.drives import save_operating_point_figure
    from pitchbot.report.plotting.flight import save_flight_figure
    from pitchbot.report.plotting.plan import JointLimits, save_plan_figure
    from pitchbot.report.view import write_view

    flight = p.flight()  # with the plan's own ball and air
    return [
        save_plan_figure(out / "plan.png", p.t, p.q, p.dq, p.tau, p.tau_motor, limits=JointLimits.from_arm(arm),
                         t_release=p.t_release, title=pitch_title(p)),
        save_operating_point_figure(out / "drives.png", p.drive["motor_speed"], p.drive["motor_torque"],
                                    envelope_curves(arm)),
        save_flight_figure(out / "flight.png", flight, batter=batter, title=f"Ball path: {pitch_title(p)}"),
        write_view(out / "view.html", arm=arm, trajectory=(p.t, p.q), release=p.release, flight=flight, batter=batter,
                   title=f"pitchbot: {p.request['speed_mph']:g} mph to {p.request['target']}"),
    ]


def cmd_export(args: argparse.Namespace) -> int:
    from pitchbot.throwing.configs import ControllerConfig, ReleaseConfig, SensorConfig
    from pitchbot.throwing.export import write_export

    p = _read_plan(args.plan)
    paths = write_export(p, args.output, controller=ControllerConfig(rate_hz=args.rate),
                         sensors=SensorConfig(counts_per_rev=args.counts),
                         release=ReleaseConfig(latency=args.latency_ms * 1e-3, jitter=0.0))
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    import dataclasses

    from pitchbot.report.view import write_view

    p = _read_plan(args.plan)
    # the plan's own batter, ball and air, unless the command line names others
    ball, env = _ball_env(args)
    p = dataclasses.replace(p, batter=_batter(args) if args.batter else p.batter,
                            ball=ball if ball is not None else p.ball, env=env if env is not None else p.env)
    path = write_view(args.output, arm=p.arm, trajectory=(p.t, p.q), release=p.release, flight=p.flight(),
                      batter=p.batter, camera=args.camera, speed=args.speed)
    _say(f"wrote {path} (batter: {p.batter.name}; ball: {p.ball.name}; air: {p.env.name})", file=sys.stderr)
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    from pitchbot.planning.planner import PlanInfeasible
    from pitchbot.report.text import plan_report

    try:
        arm, batter, p, ball, env = _plan_from_args(args)
    except PlanInfeasible as exc:
        _say(f"error: {exc}", file=sys.stderr)
        return 1
    out = Path(args.output)
    p.to_json(out / "plan.json")
    written = [out / "plan.json"]
    if not args.no_plots:
        written += _plan_pictures(p, arm, batter, out, ball, env)
    if args.json:
        from pitchbot.planning.drive_report import drive_figures

        print(_dumps({"summary": p.summary, "margins": p.margins, "requirements": p.requirements,
                      "sensitivities": p.sensitivities, "drive": drive_figures(p.drive, p.duty),
                      "gearbox": p.gearbox, "files": [str(f) for f in written]}))
    else:
        _say(plan_report(p, arm).removesuffix("\n"))
        print("\nwrote " + ", ".join(str(f) for f in written))
    return 0


class Progress:
    """Progress of one stage on stderr (tqdm): a live bar with rate and ETA on a terminal; off a
    terminal (a log, CI), one line when the stage ends, with its count, time and rate.

    Called as ``progress(done, total)`` by the analyses; ``unit`` names what is counted.
    """

    def __init__(self, label: str, *, unit: str = "pitch", enabled: bool | None = None) -> None:
        self.label, self.unit = label, unit
        self.live = sys.stderr.isatty() if enabled is None else enabled
        self._bar: Any = None
        self._start = time.monotonic()

    def __call__(self, done: int, total: int) -> None:
        from tqdm import tqdm

        if total <= 0:
            return
        if not self.live:
            if done >= total:
                print(tqdm.format_meter(done, total, time.monotonic() - self._start, prefix=self.label,
                                        unit=self.unit, ncols=80, ascii=True), file=sys.stderr, flush=True)
            return
        if self._bar is None:
            self._bar = tqdm(total=total, desc=self.label, unit=self.unit, file=sys.stderr, dynamic_ncols=True)
        self._bar.update(done - self._bar.n)
        if done >= total:
            self._bar.close()


def _plan_from_args(args: argparse.Namespace) -> tuple[Any, Any, Any, Any, Any]:
    """Plan the pitch the throw/montecarlo options describe: (arm, batter, plan, ball, env)."""
    from pitchbot.planning.planner import plan

    arm = _design(args)
    ball, env = _ball_env(args)
    batter = _batter(args)
    speed = args.speed if args.speed is not None or args.pitch else 90.0
    p = plan(arm, batter=batter, target=_target(args.target), speed_mph=speed, ball=ball, env=env,
             allow_outside_requirements=args.outside_requirements, **_spin_args(args))
    return arm, batter, p, ball, env


def cmd_precompile(args: argparse.Namespace) -> int:
    """Run the main job's computations once, without output, so that Numba compiles and caches
    every kernel they use; a fresh install then starts its first real run from the cache."""
    import os

    import pitchbot
    from pitchbot.field.batter import load_roster

    t0 = time.perf_counter()
    arm = _load_arm(args.design)
    p = pitchbot.plan(arm, batter=load_roster()["typical_r"], target="middle", speed_mph=90.0)
    pitchbot.throw(p)
    pitchbot.throw_batch(p, 2, rng=0)
    p.flight()
    where = os.environ.get("NUMBA_CACHE_DIR") or "beside each module, in __pycache__"
    _say(f"compiled and cached the plan, throw and flight kernels in {time.perf_counter() - t0:.0f} s ({where})",
         file=sys.stderr)
    return 0


def cmd_throw(args: argparse.Namespace) -> int:
    import pitchbot.throwing.throw as th
    from pitchbot.planning.planner import PlanInfeasible

    try:
        arm, batter, p, ball, env = _plan_from_args(args)
    except PlanInfeasible as exc:
        _say(f"error: {exc}", file=sys.stderr)
        return 1
    if args.perfect:
        cfg: dict[str, Any] = {"controller": th.ControllerConfig.perfect(), "sensors": th.SensorConfig.perfect(),
               "release": th.ReleaseConfig.perfect(), "plant": th.PlantConfig.perfect()}
    else:
        cfg = {"controller": th.ControllerConfig(law=args.law, bandwidth_hz=args.bandwidth, rate_hz=args.rate),
               "sensors": th.SensorConfig(counts_per_rev=args.counts),
               "release": th.ReleaseConfig(
                   **({} if args.trigger is None else {"trigger": args.trigger}),
                   latency=None if args.latency_ms is None else args.latency_ms / 1000,
                   jitter=None if args.jitter_ms is None else args.jitter_ms / 1000),
               "plant": th.PlantConfig(mass_error=args.model_error)}
    out: dict[str, Any] = {}
    result = th.throw(p, **cfg, rng=args.seed, batter=batter, ball=ball, env=env)
    out["throw"] = result.summary()
    if args.batch:
        out["batch"] = th.throw_batch(p, args.batch, **cfg, rng=args.seed, batter=batter, ball=ball, env=env).summary()
    if args.mujoco:
        from pitchbot.throwing import mujoco_check as mjcf
        out["mujoco"] = {k: v for k, v in mjcf.compare(p, ball=ball, env=env).items() if not hasattr(v, "plate_x")}
    files: list[Path] = []
    if args.output:
        from pitchbot.report.plotting.throw import save_throw_plots

        out_dir = Path(args.output)
        p.to_json(out_dir / "plan.json")
        files = [out_dir / "plan.json", *_plan_pictures(p, arm, batter, out_dir, ball, env),
                 *save_throw_plots(result, out_dir)]
    if args.json:
        out["files"] = [str(f) for f in files]
        print(_dumps(out))
    else:
        from pitchbot.report.text import plan_report, throw_report

        _say(plan_report(p, arm))
        _say(throw_report(out["throw"]).removesuffix("\n"))
        for section in ("batch", "mujoco"):
            if section in out:
                print(f"\n{section}:")
                for key, value in out[section].items():
                    print(f"  {key}: {_short(value)}")
        if files:
            print("\nwrote " + ", ".join(str(f) for f in files))
    return 0 if not result.violations else 1


def _short(value: Any) -> str:
    import numpy as np

    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple, np.ndarray)) and len(value) and isinstance(np.asarray(value).flat[0], float):
        return "[" + ", ".join(f"{float(v):.4g}" for v in np.ravel(value)) + "]"
    return str(value)


def cmd_montecarlo(args: argparse.Namespace) -> int:
    from pitchbot.analysis.montecarlo import run_monte_carlo
    from pitchbot.analysis.uncertainty import Uncertainty
    from pitchbot.planning.planner import PlanInfeasible
    from pitchbot.report.analysis import monte_carlo_text

    try:
        _, batter, p, ball, env = _plan_from_args(args)
    except PlanInfeasible as exc:
        _say(f"error: {exc}", file=sys.stderr)
        return 1
    unc = Uncertainty.from_toml(args.uncertainty) if args.uncertainty else Uncertainty.default()
    r = run_monte_carlo(p, unc, args.n, seed=args.seed, engine=args.engine, batter=batter, ball=ball, env=env,
                        workers=args.workers, cluster=args.cluster, progress=Progress("monte carlo"))
    if args.html:
        from pitchbot.report.html import montecarlo_html, write_report

        write_report(args.html, montecarlo_html(r, batter, plan=p, design_file=args.design))
    _say(_dumps(r.summary()) if args.json else monte_carlo_text(r))
    return 0


def _nearest_envelope_plan(m: Any, args: argparse.Namespace, ball: Any, env: Any) -> Any:
    """Re-plan the verified pitch nearest its drives' envelope (for the report's operating-point plot)."""
    from pitchbot.field.batter import load_roster
    from pitchbot.planning.planner import PlanError, plan

    rows = [r for r in m.rows if r.drive is not None]
    if not rows:
        return None
    worst = max(rows, key=lambda r: max(r.drive["envelope_ratio"]))
    try:
        return plan(_load_arm(args.design), batter=load_roster(args.roster)[worst.batter], target=worst.zone,
                    speed_mph=worst.speed_mph, ball=ball, env=env)
    except (PlanError, KeyError):
        return None


def cmd_verify(args: argparse.Namespace) -> int:
    from pitchbot.analysis.uncertainty import Uncertainty
    from pitchbot.analysis.verify import VerifyOptions, verify
    from pitchbot.report.analysis import format_matrix

    if args.pitch_types:
        return _verify_pitch_types(args)
    unc = Uncertainty.from_toml(args.uncertainty) if args.uncertainty else None
    ball, env = _ball_env(args)
    m = verify(_load_arm(args.design), roster=args.roster, zones=args.zones,
               speeds=args.speeds, uncertainty=unc, ball=ball, env=env,
               options=VerifyOptions(n=args.n, seed=args.seed, release_sigma_in=args.release_sigma_in or None,
                                     safety=args.safety),
               workers=args.workers, cluster=args.cluster,
               progress=Progress("verify"))
    if args.html:
        from pitchbot.report.html import verification_html, write_report

        write_report(args.html, verification_html(m, drive_plan=_nearest_envelope_plan(m, args, ball, env),
                                                  arm=_load_arm(args.design), design_file=args.design))
    _say(_dumps(m.to_dict()) if args.json else format_matrix(m))
    return 0 if m.passed else 1


def _verify_pitch_types(args: argparse.Namespace) -> int:
    """``verify --pitch-types``: every preset near its typical speed into zone 5 and the corners (no Monte Carlo)."""
    from pitchbot.analysis.pitch_matrix import CORNER_ZONES, plan_pitch_types, verification_speeds
    from pitchbot.report.pitch_types import pitch_type_matrix

    ball, env = _ball_env(args)
    rows = plan_pitch_types(_design(args), batter=_batter(args), targets=CORNER_ZONES, speeds=verification_speeds,
                            ball=ball, env=env, progress=Progress("pitch types", unit="plan"))
    _say(_dumps({"rows": [r.to_dict() for r in rows]}) if args.json else pitch_type_matrix(rows))
    return 0 if all(r.passed for r in rows) else 1
def cmd_safety(args: argparse.Namespace) -> int:
    from pitchbot.analysis.safety import assess
    from pitchbot.report.plotting.safety import save_safety_plots
    from pitchbot.report.safety import format_safety

    if args.plan:
        if args.brake_scale != 1.0:
            _say("error: --brake-scale changes the design before planning: give the pitch options instead of "
                 "--plan", file=sys.stderr)
            return 2
        plans = [_read_plan(f) for f in args.plan]
    else:
        plans = []
        for target in args.targets or [args.target]:
            args.target = target
            plans.append(_plan_from_args(args)[2])
    a = assess(plans, step=args.step, margin=args.margin)
    files = save_safety_plots(a, args.output, plan=plans[0])
    if args.json:
        _say(_dumps({**a.to_dict(), "files": [str(f) for f in files]}))
    else:
        _say(format_safety(a) + "\n\nwrote " + ", ".join(str(f) for f in files))
    return 0 if a.passed else 1


def cmd_size(args: argparse.Namespace) -> int:
    from pitchbot.analysis.sizing import load_motor_catalog, size_parts, sweep
    from pitchbot.report.sizing import parts_table, sizing_table

    if args.parts:
        if args.html or any(getattr(args, k) for k in ("a2", "a3", "mass_scale", "gear", "motors", "catalog")):
            raise SystemExit("pitchbot size --parts ranks drive-catalogue parts on the base design: it takes "
                             "--design, --top, --workers, --png and --json, not the sweep's options or --html")
        parts = size_parts(_load_arm(args.design), top=args.top, workers=args.workers, cluster=args.cluster,
                           progress=Progress("size"))
        if args.png:
            from pitchbot.report.plotting.plan import save_figure
            from pitchbot.report.plotting.sizing import plot_parts

            save_figure(plot_parts(parts), args.png)
        _say(_dumps(parts.to_dict()) if args.json else parts_table(parts))
        return 0

    res = sweep(_load_arm(args.design), a2=args.a2, a3=args.a3,
                link_mass_scale=args.mass_scale or (1.0,), gear_ratio=args.gear, motors=args.motors, catalog=load_motor_catalog(args.catalog) if args.catalog else None,
                workers=args.workers, cluster=args.cluster, progress=Progress("size", unit="design"))
    if args.png:
        from pitchbot.report.plotting.plan import save_figure
        from pitchbot.report.plotting.sizing import plot_sizing

        save_figure(plot_sizing(res), args.png)
    if args.html:
        from pitchbot.report.html import sizing_html, write_report

        write_report(args.html, sizing_html(res, arm=_load_arm(args.design), design_file=args.design))
    _say(_dumps(res.to_dict()) if args.json else sizing_table(res))
    return 0


def _ball_spec(spec: str) -> Any:
    """A shipped ball by name (``official``, ``lab_lyu2022``, …) or a ball TOML file."""
    from pitchbot.ball.ball import Ball

    return Ball.from_toml(spec) if spec.endswith(".toml") or Path(spec).exists() else Ball.shipped(spec)


def _env_spec(spec: str | None) -> Any:
    """Standard conditions (None), a park preset by name, or an environment TOML file."""
    from pitchbot.ball.environment import Environment

    if spec is None:
        return Environment.standard()
    return Environment.from_toml(spec) if spec.endswith(".toml") or Path(spec).exists() else Environment.park(spec)


def cmd_characterize(args: argparse.Namespace) -> int:
    from pitchbot.balltest.tracking import read_statcast, read_tracks
    from pitchbot.report.balltest import ball_fit_report, statcast_fit_report
    from pitchbot.units import DEG, IN, RPM

    reference, env = _ball_spec(args.reference), _env_spec(args.env)
    if args.group_by and not args.statcast:
        raise ConfigError("--group-by", "", "groups need Savant rows (pitcher, pitch_type, game_date columns)",
                          "add --statcast, or drop --group-by")
    fit: Any
    if args.statcast:
        from pitchbot.balltest.statcast_fit import fit_ball_statcast

        fit = fit_ball_statcast(read_statcast(args.tracks), reference=reference, env=env)
        text = statcast_fit_report(fit, group_by=args.group_by)
        data = fit.to_dict(group_by=args.group_by)
    else:
        from pitchbot.balltest.characterize import fit_ball

        fit = fit_ball(read_tracks(args.tracks, units=args.units), reference=reference,
                       ball=_ball_spec(args.ball) if args.ball else None, env=env,
                       spin_rate=_preset_or(args, "spin_rate", args.spin_rpm, RPM),
                       spin_axis=_preset_or(args, "spin_axis", args.spin_axis, DEG),
                       sigma=None if args.sigma is None else args.sigma * IN, bootstrap=args.bootstrap, seed=args.seed)
        text = ball_fit_report(fit)
        data = fit.to_dict()
        if args.plot:
            from pitchbot.report.plotting.balltest import save_ball_test_figure

            print(f"wrote {save_ball_test_figure(args.plot, fit)}", file=sys.stderr)
    _say(_dumps(data) if args.json else text)
    return 0


def _preset_or(args: argparse.Namespace, figure: str, value: float | None, unit: float) -> float | None:
    """An explicit option's value in SI, else the ``--pitch`` preset's figure (SI), else None."""
    if value is not None:
        return value * unit
    if getattr(args, "pitch", None) is None:
        return None
    from pitchbot.ball.pitch_types import pitch_type

    p = pitch_type(args.pitch)
    return float(p.spin_rate if figure == "spin_rate" else p.hand(args.hand).spin_axis)


def _commanded_pitch(text: str) -> Any:
    """``MPH:RPM:DEG`` (or ``MPH:RPM``, Savant axis 210°), or a pitch-type preset ``FF`` / ``CU:L``, for ``--pitch``."""
    from pitchbot.balltest.campaign import CommandedPitch

    code, _, hand = text.partition(":")
    if code.upper() in PITCH_CODES and (hand or "R").upper() in HANDS:
        return CommandedPitch.from_pitch_type(code.upper(), (hand or "R").upper())
    try:
        values = [float(v) for v in text.split(":")]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise ConfigError("--pitch", "", f"cannot read {text!r} as MPH:RPM:DEG or a pitch type",
                          f"write e.g. --pitch 90:2200:210, or a preset: {', '.join(PITCH_CODES)} (CU:L for a LHP's)")
    return CommandedPitch.from_analyst(*values)


def cmd_campaign(args: argparse.Namespace) -> int:
    from pitchbot.balltest.campaign import CommandedPitch, ThrowVariation, TrackingSystem, study_campaign
    from pitchbot.report.balltest import campaign_report
    from pitchbot.units import DEG, FT, IN, MPH, RPM

    pitch = ([_commanded_pitch(t) for t in args.pitch] if args.pitch
             else CommandedPitch.from_analyst(args.speed, args.spin, args.axis))
    tracking = TrackingSystem(sigma=args.sigma * IN, frame_rate=args.rate, start_y=args.start_y * FT)
    lib = ThrowVariation()   # unset options keep the library's SI defaults exactly
    variation = ThrowVariation(
        release_sd=lib.release_sd if args.release_sd is None else args.release_sd * IN,
        velocity_sd=lib.velocity_sd if args.velocity_sd is None else args.velocity_sd * MPH,
        spin_rate_sd=args.spin_rate_sd * RPM, spin_axis_sd=args.spin_axis_sd * DEG)
    study = study_campaign(pitch, tracking, variation, delta_cd=args.delta_cd, alpha=args.alpha, power=args.power,
                           reference=args.reference, env=_env_spec(args.env), simulate=args.simulate, rank=args.rank,
                           seed=args.seed, arm=None if args.no_pace else _load_arm(args.design), pace=args.pace)
    if args.plot_winding:
        if study.pace is None:
            raise SystemExit("--plot-winding needs the robot's pace: drop --no-pace")
        from pitchbot.report.plotting.drives import campaign_temperature_figure
        from pitchbot.report.plotting.plan import save_figure

        pc = study.pace
        save_figure(campaign_temperature_figure(
            pc.pitch_times, pc.winding_start_c, pc.winding_peak_c, winding_max_c=pc.winding_max_c,
            ambient_c=pc.ambient_c, title=f"Joint {pc.limiting_joint} winding over {pc.n_pitches} pitches at "
                                          f"{pc.pitches_per_minute:.3g}/min"), args.plot_winding)
    _say(_dumps(study.to_dict()) if args.json else campaign_report(study))
    return 0


def cmd_replicate(args: argparse.Namespace) -> int:
    from pitchbot.balltest.replicate import parse_row, replicate_rows
    from pitchbot.report.balltest import replication_set_report

    result = replicate_rows(args.rows, row=None if args.row is None else parse_row(args.row), index=args.index,
                            arm=_design(args), env=_env_spec(args.env), spin=args.spin,
                            use_planner=not args.no_plan, allow_outside_requirements=args.outside_requirements)
    _say(_dumps(result.to_dict()) if args.json else replication_set_report(result))
    return 0


#: --spin-device's help: the default design carries the device, the flag is for designs without one.
SPIN_DEVICE_HELP = ("add the default design's spin device ([spin_device] of pitchbot/data/default_arm.toml) to a "
                    "--design without one (the default design has it: not needed)")


def _spin_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--pitch", choices=PITCH_CODES, help="a pitch-type preset: its typical speed, spin rate, axis and "
                   "active spin (explicit --speed/--spin-* win; needs a spin device: the default design has one)")
    p.add_argument("--hand", default="R", choices=["R", "L"], help="pitcher's hand of the --pitch preset (default R)")
    p.add_argument("--spin-rpm", type=non_negative, help="spin rate at release [rpm] (with --spin-axis)")
    p.add_argument("--spin-axis", type=finite, help="Savant spin axis [deg] (180 = backspin, 0 = topspin)")
    p.add_argument("--spin-efficiency", type=_number(float, "an active-spin fraction in [0, 1]",
                                                     lambda x: 0.0 <= x <= 1.0),
                   help="active-spin fraction, the rest gyro (default 1, or the preset's)")
    p.add_argument("--spin-device", action="store_true", help=SPIN_DEVICE_HELP)


def _design(args: argparse.Namespace) -> Any:
    """The design of ``--design``, with the shipped spin device if ``--spin-device`` and the brakes
    scaled by ``--brake-scale`` (safety)."""
    arm = _load_arm(args.design)
    if getattr(args, "spin_device", False):
        from pitchbot.arm.spin_device import with_shipped_device

        had = arm.spin_device is not None
        arm = with_shipped_device(arm)   # refuses a design with a device of its own
        if had:
            _say("note: --spin-device is not needed: the design has the shipped spin device already",
                 file=sys.stderr)
    if getattr(args, "brake_scale", 1.0) != 1.0:
        from pitchbot.analysis.safety import with_brakes_scaled

        arm = with_brakes_scaled(arm, args.brake_scale)
    return arm


def _spin_args(args: argparse.Namespace) -> dict[str, Any]:
    """plan()'s spin keywords from the --pitch/--hand/--spin-* options."""
    return {"pitch": getattr(args, "pitch", None), "hand": getattr(args, "hand", "R"),
            "spin_rpm": getattr(args, "spin_rpm", None), "spin_axis_deg": getattr(args, "spin_axis", None),
            "spin_efficiency": getattr(args, "spin_efficiency", None)}


def _pitch_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--design", help="design TOML file (default: the shipped design)")
    p.add_argument("--batter", help="batter id in the roster (default: a typical right-handed batter)")
    p.add_argument("--roster", help="roster TOML file (default: the shipped roster)")
    p.add_argument("--target", default="5", help="zone 1-9/11-14, a name ('low and away'), or 'plate_x,plate_z' "
                                                  "in ft (default: 5, the middle)")
    p.add_argument("--speed", type=finite, default=None,
                   help="release speed [mph], 80-100 (default: 90, or the --pitch preset's typical speed)")
    _spin_options(p)
    _air_options(p)
    p.add_argument("--outside-requirements", action="store_true",
                   help="plan a speed or target outside the requirements instead of refusing it")


def _air_options(p: argparse.ArgumentParser, *, default: str = "the official ball, standard air") -> None:
    p.add_argument("--ball", help="a shipped ball name (official, lab_lyu2022, heavy_test) or a ball TOML file "
                                  f"(default: {default})")
    p.add_argument("--park", help="a park preset for the air (sea_level, coors_field)")
    p.add_argument("--env", help="an environment TOML file (instead of --park)")


def _cluster_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=count, default=1, help="local processes (default 1)")
    p.add_argument("--cluster", help="address of a running Dask scheduler, e.g. tcp://host:8786")


# ----------------------------------------------------------------------------- identify, correct (issue 17)
def cmd_identify(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pitchbot.learning.identify import identified_toml, identify
    from pitchbot.learning.log import read_log
    from pitchbot.report.learning import identification_dict, identification_report

    arm = _load_arm(args.design)
    kt = None if args.torque_constant is None else [float(x) for x in args.torque_constant.split(",")]
    log = read_log(args.log, arm=arm, torque_constant=kt)
    result = identify(log, arm, cutoff=args.cutoff, level=args.level)
    name = Path(args.log).name
    if args.output:
        _write_or_print(identified_toml(result, log_name=name), args.output)
        _say(_dumps(identification_dict(result)) if args.json
             else identification_report(result, log_name=name))
    else:
        _write_or_print(identified_toml(result, log_name=name), None)
    return 0


def cmd_correct(args: argparse.Namespace) -> int:
    from pitchbot.learning.correction import correct, read_pitches
    from pitchbot.report.learning import correction_dict, correction_report
    from pitchbot.units import IN

    result = correct(read_pitches(args.pitches), drift=args.drift * IN, floor=args.floor * IN)
    _say(_dumps(correction_dict(result)) if args.json
         else correction_report(result, tolerance=args.tolerance * IN))
    return 0


def _learning_parsers(add: Callable[[str, Callable[[argparse.Namespace], int], str], argparse.ArgumentParser]
                      ) -> None:
    p = add("identify", cmd_identify, "identify the built arm's dynamics from an excitation log; write the design back")
    p.add_argument("log", help="CSV: time,q1..q3,tau1..tau3 (or tau_m1..3, or i1..3 with --torque-constant), "
                               "optional q1_link..q3_link; SI (see pitchbot.learning.log)")
    p.add_argument("--design", help="the design the log's arm was built to (default: the shipped design)")
    p.add_argument("--torque-constant", help="motor torque constants k_t [N·m/A] as k1,k2,k3 (logs of currents)")
    p.add_argument("--cutoff", type=float, default=2.0, help="low-pass cut-off [Hz] (default 2)")
    p.add_argument("--level", type=float, default=0.95, help="coverage of the intervals (default 0.95)")
    p.add_argument("-o", "--output", help="write the identified design TOML here (and print the report); "
                                          "without it, print the TOML")
    p.add_argument("--json", action="store_true", help="with -o: print the report as JSON")

    p = add("correct", cmd_correct, "learn each commanded pitch's repeating plate miss and where to aim it next")
    p.add_argument("pitches", help="CSV: pitch,target_x,target_z,[aim_x,aim_z,]plate_x,plate_z [ft], in throwing order")
    p.add_argument("--drift", type=float, default=0.0, help="drift of the miss per pitch [in] (default 0: constant)")
    p.add_argument("--floor", type=float, default=0.25, help="the tracker's accuracy [in] (default 0.25)")
    p.add_argument("--tolerance", type=float, default=0.1, help="how well to know the miss [in] (default 0.1)")
    p.add_argument("--json", action="store_true", help="print JSON")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pitchbot",
        description="Design, plan, control and verify a robotic baseball pitcher.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"pitchbot {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, func: Callable[[argparse.Namespace], int], help: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help, description=help)
        p.set_defaults(func=func)
        return p

    for name, help_text in (("design", "report on an arm design (default: the shipped design)"),):
        p = add(name, cmd_design, help_text)
        p.add_argument("design", nargs="?", help="design TOML file (default: the shipped design)")
        p.add_argument("--json", action="store_true", help="print JSON instead of a table")
        p.add_argument("--template", action="store_true", help="print the default design as a TOML template")
        p.add_argument("-o", "--output", help="write to this file instead of stdout")

    p = add("urdf", cmd_urdf, "export the design as URDF (Pinocchio, ROS, Drake, MuJoCo)")
    p.add_argument("design", nargs="?", help="design TOML file (default: the shipped design)")
    p.add_argument("--no-ball", action="store_true", help="leave the ball off the tip")
    p.add_argument("-o", "--output", help="write to this file instead of stdout")

    p = add("batters", cmd_batters, "list the batters of a roster and their strike zones")
    p.add_argument("--roster", help="roster TOML file (default: the shipped roster)")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = add("pitch-types", cmd_pitch_types, "list the pitch-type presets (FF, SI, FC, SL, ST, CU, CH, FS) and their sources")
    p.add_argument("--hand", default="R", choices=["R", "L"], help="pitcher's throwing hand (default R)")
    p.add_argument("--json", action="store_true", help="print JSON with every figure's source")
    p.add_argument("--plan", action="store_true", help="plan every preset on the design at its typical speed and "
                   "print what it throws (speed, spin, axis, pfx) as a Markdown table")
    p.add_argument("--design", help="with --plan: design TOML file (default: the shipped design)")
    p.add_argument("--spin-device", action="store_true",
                   help="with --plan: " + SPIN_DEVICE_HELP)
    p.add_argument("--batter", help="with --plan: batter id in the roster (default: a typical right-handed batter)")
    p.add_argument("--roster", help="with --plan: roster TOML file (default: the shipped roster)")
    p.add_argument("--target", default="5", help="with --plan: zone or 'plate_x,plate_z' in ft (default: 5)")

    p = add("plan", cmd_plan, "plan a pitch: release state and whole arm motion within the motors' limits")
    _pitch_options(p)
    p.add_argument("-o", "--output", default="out", help="folder for plan.json and the plots (default: out)")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")
    p.add_argument("--no-plots", action="store_true", help="only plan.json: skip the plots and the 3D view")

    p = add("safety", cmd_safety, "faults during a throw: stopping data, hard-stop impacts, where the ball can go, "
                                  "the keep-out zone, the design's safety criteria")
    _pitch_options(p)
    p.set_defaults(speed=100.0)
    p.add_argument("--plan", action="append", help="a saved plan.json to assess instead of planning (repeatable)")
    p.add_argument("--targets", type=lambda t: [x.strip() for x in t.split(";") if x.strip()],
                   help="several targets separated by ';' (e.g. '1;3;7;9': the base turns to aim), pooled")
    p.add_argument("--step", type=positive, default=0.02, help="time between fault instants [s] (default 0.02)")
    p.add_argument("--margin", type=non_negative, default=0.3, help="keep-out zone margin [m] (default 0.3)")
    p.add_argument("--brake-scale", type=positive, default=1.0,
                   help="what-if: every holding brake's torque times this (default 1: the design's)")
    p.add_argument("-o", "--output", default="out", help="folder for the plots (default: out)")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")

    p = add("precompile", cmd_precompile, "compile and cache the kernels the main jobs use (plan, throw, flight), "
                                          "so that the first real run does not wait for the compiler")
    p.add_argument("--design", help="design TOML file (default: the shipped design)")

    p = add("throw", cmd_throw, "plan a pitch and throw it in closed loop (controller, sensors, drives, gripper)")
    _pitch_options(p)
    p.add_argument("--law", default="computed_torque", choices=["computed_torque", "pd_gravity"],
                   help="control law: computed torque (inverse dynamics + PD) or PD with gravity compensation "
                        "(default computed_torque)")
    p.add_argument("--bandwidth", type=positive, default=20.0, help="closed-loop bandwidth [Hz] (default 20)")
    p.add_argument("--rate", type=positive, default=2000.0, help="controller rate [Hz] (default 2000)")
    p.add_argument("--counts", type=count, default=2**17, help="encoder counts per motor revolution (default 2^17)")
    p.add_argument("--trigger", default=None, choices=["time", "position", "predict"],
                   help="what fires the release (default predict: the best in the closed-loop Monte Carlo)")
    p.add_argument("--latency-ms", type=non_negative, default=None,
                   help="release dead time [ms] (default: the design's [release_mechanism])")
    p.add_argument("--jitter-ms", type=non_negative, default=None,
                   help="release jitter: half-width of a uniform spread [ms] (default: the design's mechanism)")
    p.add_argument("--model-error", type=non_negative, default=0.05, help="true/nominal mass error (default 0.05)")
    p.add_argument("--perfect", action="store_true", help="perfect model, sensors and gripper")
    p.add_argument("--seed", type=int, default=0, help="random seed of the noise and jitter (default 0)")
    p.add_argument("--batch", type=count0, default=0, help="also throw N times with per-throw variation")
    p.add_argument("--mujoco", action="store_true", help="also replay the torques in MuJoCo and compare")
    p.add_argument("-o", "--output", help="folder for plan.json and the throw plots")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")

    p = add("montecarlo", cmd_montecarlo, "Monte Carlo of one planned pitch under the uncertainty file")
    _pitch_options(p)
    p.add_argument("--uncertainty", help="uncertainty TOML (default: the shipped one)")
    p.add_argument("--n", type=count, default=10000, help="pitches (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="random seed: the same seed gives the same results (default 0)")
    p.add_argument("--engine", default="open_loop", choices=["open_loop", "closed_loop"],
                   help="open_loop: the planned torques on perturbed arms (fast); closed_loop: the controller, "
                        "sensors and gripper simulated per pitch (default open_loop)")
    p.add_argument("--html", help="write a self-contained HTML report here")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")
    _cluster_options(p)

    p = add("verify", cmd_verify, "the verification matrix: every batter, zone and speed, with Monte Carlo")
    p.add_argument("--design", help="design TOML file (default: the shipped design)")
    p.add_argument("--roster", help="roster TOML file (default: the shipped roster)")
    p.add_argument("--uncertainty", help="uncertainty TOML (default: the shipped one)")
    p.add_argument("--zones", type=zone_list, default="1-9",
                   help="Statcast zones and ranges, e.g. 1-9 or 1,3,7-9 (default 1-9)")
    p.add_argument("--speeds", type=finite_list, default="80,90,100",
                   help="release speeds [mph], comma-separated (default 80,90,100)")
    _air_options(p)
    p.add_argument("--n", type=count, default=200, help="Monte Carlo pitches per cell (default 200)")
    p.add_argument("--release-sigma-in", type=non_negative, default=0.5,
                   help="state the release-jitter budget for this plate scatter [in] (default 0.5; 0: skip)")
    p.add_argument("--seed", type=int, default=0, help="random seed: the same seed gives the same results (default 0)")
    p.add_argument("--html", help="write a self-contained HTML report here")
    p.add_argument("--safety", action="store_true", help="also judge the design's [safety] criteria: every fault "
                                                         "during the fastest pitch (see 'pitchbot safety')")
    p.add_argument("--json", action="store_true", help="print JSON instead of the matrix")
    p.add_argument("--pitch-types", action="store_true",
                   help="instead: the pitch-type matrix, each preset at 80/90/100 mph within 10 mph of its typical "
                        "speed into zones 5, 1, 3, 7, 9 of --batter, with the spin reached (needs a spin device)")
    p.add_argument("--spin-device", action="store_true", help=SPIN_DEVICE_HELP)
    p.add_argument("--batter", help="with --pitch-types: batter id in the roster (default: typical right-handed)")
    _cluster_options(p)

    p = add("size", cmd_size, "sweep link lengths, masses, gear ratios and catalog motors; Pareto front")
    p.add_argument("--design", help="the base design (default: the shipped design)")
    p.add_argument("--a2", type=finite_list, help="comma-separated upper-arm lengths [m]")
    p.add_argument("--a3", type=finite_list, help="comma-separated forearm lengths [m]")
    p.add_argument("--mass-scale", type=finite_list, help="comma-separated link mass factors")
    p.add_argument("--gear", type=_pairs(positive, "gear ratios", "--gear 10:12,12:10"), help="joint-2:joint-3 gear ratios, e.g. 10:10,12:10")
    p.add_argument("--motors", type=_pairs(str, "catalog motors", "--motors akm8x:akm5x"), help="joint-2:joint-3 catalog motors, e.g. akm8x:akm5x,akm7x:akm5x")
    p.add_argument("--catalog", help="motor catalog TOML (default: the shipped one)")
    p.add_argument("--parts", action="store_true",
                   help="rank drive-catalogue motor + drive + gearbox combinations for joints 2 and 3 instead "
                        "(pruned by the envelope, T2B and input speed on the base motion, then planned)")
    p.add_argument("--top", type=int, default=4, help="with --parts: combinations to plan, lightest first (default 4)")
    p.add_argument("--png", help="save the Pareto plot here")
    p.add_argument("--html", help="write a self-contained HTML report here")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    _cluster_options(p)

    p = add("characterize", cmd_characterize, "fit a ball's drag and lift to tracked throws, against a reference")
    p.add_argument("tracks", help="CSV of throw_id,t,x,y,z (or a Savant CSV with --statcast)")
    p.add_argument("--reference", default="official", help="reference ball name or TOML (default: official)")
    p.add_argument("--ball", help="the tested ball's nominal TOML (mass, size)")
    p.add_argument("--env", help="park preset or environment TOML")
    p.add_argument("--units", choices=["ft", "m"], help="position units (default: the file's header, else ft)")
    p.add_argument("--spin-rpm", type=non_negative, help="spin rate of every throw [rpm] (default: the file's column)")
    p.add_argument("--spin-axis", type=finite, help="Savant spin axis [deg] (default: the file's column)")
    p.add_argument("--pitch", choices=PITCH_CODES, help="the throws' pitch type: its preset spin rate and axis "
                   "where --spin-rpm/--spin-axis are not given")
    p.add_argument("--hand", default="R", choices=["R", "L"], help="pitcher's hand of the --pitch preset (default R)")
    p.add_argument("--sigma", type=positive, help="tracking noise per coordinate [in] (default: estimated)")
    p.add_argument("--bootstrap", type=count0, default=200,
                   help="bootstrap resamples over throws for the intervals, 0 for none (default 200)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the bootstrap (default 0)")
    p.add_argument("--statcast", action="store_true", help="the file is Savant rows (9-parameter fits)")
    p.add_argument("--group-by", type=group_keys, default=(),
                   help="with --statcast: also fit each group of these Savant columns, e.g. "
                        "pitcher,pitch_type,game_date (pooled pitch types are warned of)")
    p.add_argument("--plot", help="save the residual/fit figure here")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")

    p = add("campaign", cmd_campaign, "how many throws detect a drag change of a given size")
    p.add_argument("--speed", type=finite, default=90.0, help="commanded release speed [mph] (default 90)")
    p.add_argument("--spin", type=finite, default=2200.0, help="commanded spin [rpm] (default 2200)")
    p.add_argument("--axis", type=finite, default=210.0, help="Savant spin axis [deg] (default 210)")
    p.add_argument("--pitch", action="append", metavar="MPH:RPM:DEG|CODE",
                   help="a pitch of a mix thrown in equal shares (repeat it; replaces --speed/--spin/--axis): "
                        "MPH:RPM:DEG, or a pitch-type preset FF, SI, FC, SL, ST, CU, CH, FS (CU:L: a LHP's)")
    p.add_argument("--sigma", type=positive, default=0.25, help="tracking noise per coordinate [in] (default 0.25)")
    p.add_argument("--rate", type=positive, default=300.0, help="tracking frame rate [Hz] (default 300)")
    p.add_argument("--start-y", type=finite, default=50.0, help="where tracking starts, from the plate [ft] (default 50)")
    p.add_argument("--release-sd", type=finite, help="throw-to-throw release scatter per coordinate [in] (default 2 cm)")
    p.add_argument("--velocity-sd", type=finite, help="release velocity scatter per coordinate [mph] (default 0.3 m/s)")
    p.add_argument("--spin-rate-sd", type=finite, default=0.0, help="spin not delivered, 1σ [rpm] (default 0)")
    p.add_argument("--spin-axis-sd", type=finite, default=0.0, help="spin axis not delivered, 1σ [deg] (default 0)")
    p.add_argument("--delta-cd", type=finite, default=0.005, help="drag difference to detect (default 0.005)")
    p.add_argument("--alpha", type=finite, default=0.05, help="two-sided test level (default 0.05)")
    p.add_argument("--power", type=finite, default=0.8, help="probability of detecting it (default 0.8)")
    p.add_argument("--reference", default="model", choices=["model", "measured"],
                   help="the reference ball is its model, or is thrown too (default model)")
    p.add_argument("--env", help="park preset or environment TOML (default standard conditions)")
    p.add_argument("--simulate", type=count0, default=0, help="check the sample size with N simulated campaigns")
    p.add_argument("--design", help="the robot's design TOML, for the pace (default: the shipped design)")
    p.add_argument("--pace", type=positive, help="requested pitches per minute (lowered to what the robot keeps)")
    p.add_argument("--no-pace", action="store_true", help="skip planning the throws at the robot's pace")
    p.add_argument("--plot-winding", metavar="PNG", help="save the winding temperature over the campaign here")
    p.add_argument("--rank", action="store_true", help="rank pitches by how informative they are")
    p.add_argument("--seed", type=int, default=1, help="random seed of the simulated campaigns (default 1)")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")

    p = add("replicate", cmd_replicate, "plan the robot's throw that reproduces a Statcast pitch")
    p.add_argument("rows", nargs="?", help="a Savant CSV")
    p.add_argument("--row", help="one row as key=value,... in Savant's columns")
    p.add_argument("--index", type=count, help="only this data row (1-based)")
    p.add_argument("--design", help="design TOML file (default: the shipped design)")
    p.add_argument("--spin", default="auto", choices=["auto", "robot", "statcast"],
                   help="robot: the spin the arm gives the ball; statcast: the row's spin rate and axis, from the "
                        "design's spin device; auto: statcast if the design has one (default auto)")
    p.add_argument("--spin-device", action="store_true", help=SPIN_DEVICE_HELP)
    p.add_argument("--no-plan", action="store_true", help="only the target and what cannot be copied")
    p.add_argument("--env", help="park preset or environment TOML (default standard conditions)")
    p.add_argument("--outside-requirements", action="store_true",
                   help="plan a speed or target outside the requirements instead of refusing it")
    p.add_argument("--json", action="store_true", help="print JSON instead of the report")

    p = add("view", cmd_view, "write the 3D view of a plan: one self-contained HTML page (works offline)")
    p.add_argument("plan", help="plan.json written by 'pitchbot plan'")
    p.add_argument("--batter", help="batter id in the roster, for the zone (default: the plan's batter)")
    p.add_argument("--roster", help="roster TOML file (default: the shipped roster)")
    _air_options(p, default="the plan's own")
    p.add_argument("--camera", default="pitcher", choices=["pitcher", "catcher", "side", "top", "arm"],
                   help="the starting camera (default pitcher); orbit with the mouse")
    p.add_argument("--speed", type=positive, default=0.1, help="playback speed (default 0.1: slow motion)")
    p.add_argument("-o", "--output", default="out/view.html", help="HTML file (default: out/view.html)")

    p = add("export", cmd_export, "write a plan for a robot controller: ROS 2 JointTrajectory + ros2_control "
            "configuration (YAML), a setpoint stream at the drive's cycle (CSV, SI and encoder counts), "
            "the release trigger (JSON)")
    p.add_argument("plan", help="plan.json written by 'pitchbot plan'")
    p.add_argument("--rate", type=positive, default=2000.0, help="drive cycle [Hz] (default 2000)")
    p.add_argument("--counts", type=count, default=2**17, help="encoder counts per motor revolution (default 2^17)")
    p.add_argument("--latency-ms", type=non_negative, default=1.0,
                   help="gripper latency from the open command to separation [ms] (default 1)")
    p.add_argument("-o", "--output", default="out/robot", help="folder for the files (default: out/robot)")
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = ("example:\n  pitchbot plan --no-plots -o out && pitchbot export out/plan.json -o out/robot\n"
                "  files: joint_trajectory.yaml, controllers.yaml, setpoints.csv, release_trigger.json")

    p = add("zone-chart", cmd_zone_chart, "draw a batter's strike zone (catcher's view) to a PNG")
    p.add_argument("--batter", help="batter id in the roster (default: a typical right-handed batter)")
    p.add_argument("--roster", help="roster TOML file (default: the shipped roster)")
    p.add_argument("-o", "--output", default="out/zone.png", help="PNG file (default: out/zone.png)")

    _learning_parsers(add)
    return parser


def _show_warning(message: Any, category: Any, filename: str, lineno: int, file: Any = None,
                  line: str | None = None) -> None:
    """A library warning (an unusual value, an assumed context) as one line for a person, not a source line."""
    _say(f"warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        check_outputs(args)
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(args.func(args))
    except (ValueError, ClusterError) as exc:   # ConfigError, InputError and the library's own checks
        _say(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:   # a file that cannot be read or written: say which, no traceback
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        _say(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["build_parser", "main"]
