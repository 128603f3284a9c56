"""Requirements verification: does a design throw every pitch the requirements ask for?

The design notes' three requirements (the seed's SRR; REFERENCE.md):

R1 — from the mound to the plate
    The ball is released over the mound (horizontal distance from the mound's centre
    within its 9 ft radius, above its surface by more than a ball radius) and reaches the
    front of the plate — nominally and in every Monte Carlo throw. Margin: distance to the
    mound's edge [m].
R2 — in the batter's zone
    The planned pitch lands in the requested zone (Statcast ``zone`` 1–9, rulebook strike),
    and the Monte Carlo strike rate is at least :attr:`VerifyOptions.strike_rate`
    (its lower confidence bound with ``strict``). Margin: strike rate − required.
R3 — at 80–100 mph
    The planned release speed is within ``speed_tolerance_mph`` of the requested speed
    (80, 90 and 100 mph are verified) and the Monte Carlo mean speed too. Margin: tolerance
    − worst |error| [mph].

R4 — at a sustained pitch rate (issue 10)
    Each plan repeated with rest between pitches keeps every motor winding under its limit at
    the design's ``[requirements] pitches_per_minute`` (default 2 per minute):
    ``plan.duty["sustained_pitches_per_minute"]`` ≥ it. Margin: rate − required [1/min]. The
    bus figures (peak power, regenerated energy, capacitor bank or brake resistor) are reported
    as the worst over the matrix (:meth:`VerificationMatrix.drive_figures`), not judged.

R5 — within the gearboxes' ratings (issue 10)
    Every catalogue gearbox within every limit its datasheet gives, at every sample of the plan
    (acceleration torque with the cycle rate at the design's pace, rated and emergency-stop torque,
    input speed, output-bearing axial force, radial force and tilting moment):
    ``plan.gearbox`` (:func:`pitchbot.planning.gearbox_report.gearbox_report`). A failure names
    the joint, the limit, demand against rating and the fix. Margin: smallest allowed/demanded − 1.

Plus the motor limits: per joint, the margin left on peak motor torque and joint speed
(1 − peak/limit; :attr:`pitchbot.planning.planner.Plan.margins`), worst over the matrix, and the
Monte Carlo limit-violation rate of each pitch.

A pitch the planner cannot throw (:class:`pitchbot.planning.planner.PlanInfeasible`) is a FAIL
row of all three requirements (the ball is not thrown); the failure is charged to R3 when
a drive limit stops it (motor torque, motor speed, joint acceleration: the speed cannot be
reached) and to R2 when a joint range does (the target cannot be reached), with the
planner's message naming the limit, the joint and the fix. A request the planner refuses
(:class:`pitchbot.planning.planner.PlanError`) is charged to R2.

The matrix is planned batter by batter; within a batter the pitches are planned in a
snake order over the zone grid (1 2 3 6 5 4 7 8 9), speed by speed, each warm-started
from the previous plan (``plan(..., warm_start=prev)``). Batters are independent tasks
for :func:`pitchbot.analysis.cluster.map_tasks` (local processes or a Dask cluster).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from pitchbot.analysis.uncertainty import Uncertainty

if TYPE_CHECKING:
    from pitchbot.arm.design import Arm
    from pitchbot.ball.ball import Ball
    from pitchbot.ball.environment import Environment
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import Plan, PlanOptions

__all__ = ["REQUIREMENTS", "VerificationMatrix", "VerificationRow", "VerifyOptions",
           "verify", "verify_pitch"]

#: Requirement ids and their wording in the design notes.
REQUIREMENTS: dict[str, str] = {
    "R1": "from the mound to the plate",
    "R2": "in the batter's zone",
    "R3": "at 80–100 mph",
}
#: Limits that stop a pitch's speed rather than its aim.
_SPEED_LIMITS = ("motor torque", "motor speed", "gearbox input speed", "joint speed", "joint acceleration",
                 "motor envelope")

# -- issue 10, the drives: the pitch rate the motors' heat allows, and the DC bus ---------------
#: R4's threshold is the design's own ``[requirements] pitches_per_minute``
#: (:class:`pitchbot.arm.design.Requirements`); the bus figures are reported, not judged.
REQUIREMENTS["R4"] = "at a sustained pitch rate"


def pitch_rate_check(rate: float | None, required: float) -> Check:
    """R4 on one plan: its sustained pitch rate [1/min] (``plan.duty``) against the design's requirement.

    A design without catalogue parts has no winding data: R4 passes as not verifiable, and says so.
    """
    if rate is None:
        return Check(True, math.nan, "pitches/min",
                     "not verified: hand-given motor figures carry no thermal data (name catalogue parts)")
    return Check(rate >= required, float(rate - required), "pitches/min",
                 f"sustained {rate:.1f} pitches/min, required {required:g}")


REQUIREMENTS["R5"] = "within the gearboxes' catalogue ratings"


def gearbox_check(report: dict[str, Any]) -> Check:
    """R5 on one plan: every catalogue gearbox within every limit its datasheet gives, at every sample
    (``plan.gearbox``, :func:`pitchbot.planning.gearbox_report.gearbox_report`). Margin: the smallest
    allowed / demanded over the checked limits, less 1. No catalogue gearbox: passes as not verifiable."""
    from pitchbot.planning.gearbox_report import failure_messages

    checked = [g for g in report["joints"] if g["checked"]]
    unchecked = [str(j + 1) for j, g in enumerate(report["joints"]) if not g["checked"]]
    if not checked:
        return Check(True, math.nan, "allowed/demand − 1",
                     "not verified: no catalogue gearbox named (ratio and efficiency only)")
    ratios = [m for g in checked for m in g["margins"].values() if math.isfinite(m)]
    worst = min(ratios) if ratios else math.inf
    skipped = f"; joint {', '.join(unchecked)} not checked (no catalogue gearbox)" if unchecked else ""
    if report["failures"]:
        return Check(False, worst - 1.0, "allowed/demand − 1", "; ".join(failure_messages(report)) + skipped)
    return Check(True, worst - 1.0, "allowed/demand − 1", f"worst gearbox margin {worst:.2f}× its rating{skipped}")


def gearbox_figures(report: dict[str, Any]) -> list[dict[str, Any]]:
    """Per joint of a plan's gearbox report, what the verification matrix keeps: the gearbox, whether it
    was checked, its margins (allowed / demanded) and the limits it breaks."""
    return [{"gearbox": g["gearbox"], "checked": g["checked"], "margins": dict(g["margins"]),
             "failures": list(g["failures"])} for g in report["joints"]]
# -- end of issue 10's block ---------------------------------------------------------------------
#: Zones 1–9 in a snake order, so that each plan warm-starts from a neighbouring cell.
SNAKE = (1, 2, 3, 6, 5, 4, 7, 8, 9)


@dataclass(frozen=True)
class VerifyOptions:
    """What the verification demands and how hard it looks (SI unless the name says otherwise).

    Attributes
    ----------
    n : int
        Monte Carlo throws per pitch (0: no Monte Carlo; R2 and R1 then rest on the plan).
    seed : int
        Monte Carlo seed (each pitch uses ``seed`` + its row index).
    strike_rate : float
        Required Monte Carlo strike rate for R2.
    strict : bool
        Demand the lower confidence bound (not the estimate) to reach ``strike_rate``.
    speed_tolerance_mph : float
        Allowed |release speed − requested| for R3 [mph].
    engine : str
        Monte Carlo simulator (:data:`pitchbot.analysis.montecarlo.ENGINES`).
    confidence : float
        Of the strike-rate interval.
    release_sigma_in : float or None
        If given (and n > 0), also state the release-jitter budget for this radial plate
        scatter [in] at each speed (zone 5, or the first zone asked; the first batter) and
        whether the design's mechanism meets it (:mod:`pitchbot.analysis.release_budget`).
    safety : bool
        Also judge the design's ``[safety]`` criteria (issue 13, :mod:`pitchbot.analysis.safety`):
        every fault during the fastest pitch to the first zone asked, first batter.
    """

    n: int = 200
    seed: int = 0
    strike_rate: float = 0.9
    strict: bool = False
    speed_tolerance_mph: float = 0.5
    engine: str = "open_loop"
    confidence: float = 0.95
    release_sigma_in: float | None = None
    safety: bool = False

    def __post_init__(self) -> None:
        if self.release_sigma_in is not None and not self.release_sigma_in > 0:
            raise ValueError(f"release_sigma_in must be a plate scatter > 0 [in] or None, got {self.release_sigma_in!r}")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 0 or self.n == 1:
            raise ValueError(f"n must be 0 (no Monte Carlo) or an integer ≥ 2, got {self.n!r}")
        if not 0.0 < self.strike_rate <= 1.0:
            raise ValueError(f"strike_rate must be in (0, 1], got {self.strike_rate!r}")
        if not self.speed_tolerance_mph > 0:
            raise ValueError(f"speed_tolerance_mph must be > 0, got {self.speed_tolerance_mph!r}")


@dataclass(frozen=True)
class Check:
    """One requirement's verdict on one pitch: pass/fail, margin (unit) and a note."""

    passed: bool
    margin: float
    unit: str
    note: str = ""


@dataclass(frozen=True)
class VerificationRow:
    """One pitch of the matrix.

    Attributes
    ----------
    batter, batter_name, hand : str
    zone : int
    speed_mph : float
    checks : dict[str, Check]
        By requirement id (``R1``, ``R2``, ``R3``).
    failure : str or None
        Why the pitch could not be planned (the planner's message), else None.
    limit : str or None
        The limit that made it infeasible ("motor torque", …), with ``joint`` (1-based).
    joint : int or None
    torque_margin, speed_margin : list of float or None
        Per joint, 1 − peak/limit of motor torque and joint speed (None if not planned).
    release_speed_mph, strike_rate : float or None
    strike_interval : (float, float) or None
    violation_rate : float or None
        Monte Carlo limit-violation rate.
    timing_in_per_ms : float or None
        Plate movement per ms of release delay [in/ms].
    plate : list of (float, float)
        Monte Carlo plate locations [m] (for the charts).
    predicted : (float, float) or None
        Planned plate location [m].
    drive : dict or None
        The plan's drive and bus figures and sustained pitch rate
        (:func:`pitchbot.planning.drive_report.drive_figures`; None if not planned).
    """

    batter: str
    batter_name: str
    hand: str
    zone: int
    speed_mph: float
    checks: dict[str, Check]
    failure: str | None = None
    limit: str | None = None
    joint: int | None = None
    torque_margin: list[float] | None = None
    speed_margin: list[float] | None = None
    release_speed_mph: float | None = None
    strike_rate: float | None = None
    strike_interval: tuple[float, float] | None = None
    violation_rate: float | None = None
    timing_in_per_ms: float | None = None
    plate: list[tuple[float, float]] = field(default_factory=list, repr=False)
    predicted: tuple[float, float] | None = None
    # issue 10: the plan's drive figures (pitchbot.planning.drive_report.drive_figures), None if not planned
    drive: dict[str, Any] | None = None
    # issue 10: per joint the gearbox margins and failures (gearbox_figures), None if not planned
    gearbox: list[dict[str, Any]] | None = None

    @property
    def passed(self) -> bool:
        """Every requirement met."""
        return all(c.passed for c in self.checks.values())

    @property
    def failed_requirements(self) -> list[str]:
        """Ids of the requirements this pitch fails."""
        return [k for k, c in self.checks.items() if not c.passed]

    def to_dict(self, *, with_plate: bool = False) -> dict[str, Any]:
        d = asdict(self)
        d["passed"] = self.passed
        if not with_plate:
            d.pop("plate")
        return d


@dataclass(frozen=True)
class VerificationMatrix:
    """The verification matrix: rows, per-requirement verdicts and the motor limits' margins.

    Attributes
    ----------
    rows : list of VerificationRow
    design : str
        The design's name.
    options : VerifyOptions
    uncertainty : str
        The uncertainty file's name.
    batters : dict[str, dict]
        Per batter id: name, hand, sz_top, sz_bot [m].
    ball, env : dict
        The ball and air the pitches were planned and thrown with (their ``to_dict``; empty
        when not recorded).
    release_budget : list of dict
        Per speed (with ``VerifyOptions.release_sigma_in``): ``speed_mph``, ``zone``, ``batter``,
        ``trigger``, ``mechanism``, ``sigma_in``, ``budget_s``, ``mechanism_jitter_s``,
        ``meets``, ``sigma_other_in``, ``scatter_in`` (the design's mechanism), or ``error``.
    """

    rows: list[VerificationRow]
    design: str
    options: VerifyOptions
    uncertainty: str
    batters: dict[str, dict[str, Any]] = field(default_factory=dict)
    ball: dict[str, Any] = field(default_factory=dict)
    env: dict[str, Any] = field(default_factory=dict)
    release_budget: list[dict[str, Any]] = field(default_factory=list)
    pitches_per_minute_required: float = 2.0  # issue 10: the design's [requirements] (R4)
    # issue 13: the safety verdict (checks, worst case per fault class, keep-out zone), empty if not asked
    safety: dict[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Every pitch meets every requirement (and the safety criteria, when judged)."""
        return all(r.passed for r in self.rows) and self.safety.get("passed", True)

    def requirement(self, rid: str) -> dict[str, Any]:
        """Verdict of one requirement over the matrix: passed, worst margin, failing rows."""
        if rid not in REQUIREMENTS:
            raise KeyError(f"unknown requirement {rid!r}; use one of {', '.join(REQUIREMENTS)}")
        checks = [(r, r.checks[rid]) for r in self.rows]
        fails = [r for r, c in checks if not c.passed]
        finite = [c.margin for _, c in checks if math.isfinite(c.margin)]
        return {"id": rid, "text": REQUIREMENTS[rid], "passed": not fails, "n": len(checks),
                "failed": len(fails), "worst_margin": min(finite) if finite else math.nan,
                "unit": checks[0][1].unit if checks else "",
                "failures": [f"{r.batter} zone {r.zone} at {r.speed_mph:g} mph: {r.checks[rid].note}"
                             for r in fails]}

    def limit_margins(self) -> dict[str, Any]:
        """Worst (smallest) motor-torque and joint-speed margin per joint over the planned pitches."""
        planned = [r for r in self.rows if r.torque_margin is not None]
        if not planned:
            return {"torque": [math.nan] * 3, "speed": [math.nan] * 3, "limits_hit": self.limits_hit()}
        tm = np.min([r.torque_margin or [math.nan] * 3 for r in planned], axis=0)
        sm = np.min([r.speed_margin or [math.nan] * 3 for r in planned], axis=0)
        vr = [r.violation_rate for r in planned if r.violation_rate is not None]
        return {"torque": tm.tolist(), "speed": sm.tolist(),
                "worst_violation_rate": max(vr) if vr else None, "limits_hit": self.limits_hit()}

    def drive_figures(self) -> dict[str, Any]:
        """Worst drive figures over the planned pitches (issue 10): the largest envelope ratio per
        joint, bus peak power and current, regenerated energy per pitch, capacitor bank, brake
        resistor (peak power, its largest allowed resistance), and the slowest sustained pitch rate."""
        figs = [r.drive for r in self.rows if r.drive is not None]
        if not figs:
            return {}
        rates = [f["sustained_pitches_per_minute"] for f in figs if f["sustained_pitches_per_minute"] is not None]
        return {
            "envelope_ratio": np.max([f["envelope_ratio"] for f in figs], axis=0).tolist(),
            **{k: max(f[k] for f in figs) for k in ("bus_peak_power_w", "bus_peak_current_a", "bus_regen_energy_j",
                                                    "capacitor_f", "brake_peak_power_w")},
            "brake_resistance_max_ohm": min(f["brake_resistance_max_ohm"] for f in figs),
            "sustained_pitches_per_minute": min(rates) if rates else None,
            "pitches_per_minute_required": self.pitches_per_minute_required,
        }

    def gearbox_margins(self) -> list[dict[str, Any]]:
        """Per joint, the gearbox and its worst (smallest) margin per catalogue limit over the planned
        pitches (allowed / demanded; NaN where the datasheet gives no figure), and how many pitches
        broke each limit (issue 10, R5)."""
        figs = [r.gearbox for r in self.rows if r.gearbox is not None]
        out: list[dict[str, Any]] = []
        for j in range(len(figs[0]) if figs else 0):
            names = dict.fromkeys(k for f in figs for k in f[j]["margins"])
            worst = {k: min((f[j]["margins"].get(k, math.inf) for f in figs), key=lambda x: (math.isnan(x), x))
                     for k in names}
            broken = {k: sum(k in f[j]["failures"] for f in figs) for k in names}
            out.append({"joint": j + 1, "gearbox": figs[0][j]["gearbox"], "checked": figs[0][j]["checked"],
                        "margins": worst, "failed_pitches": {k: n for k, n in broken.items() if n}})
        return out

    def limits_hit(self) -> dict[str, int]:
        """How many pitches each limit made infeasible, e.g. ``{"joint 2 motor torque": 9}``."""
        out: dict[str, int] = {}
        for r in self.rows:
            if r.limit is not None:
                key = f"joint {r.joint} {r.limit}"
                out[key] = out.get(key, 0) + 1
        return out

    def to_dataframe(self) -> Any:
        """One row per (batter, zone, speed) cell (pandas): :meth:`VerificationRow.to_dict` flattened,
        ``zone`` Statcast's zone number, speeds in mph, per-joint margins ``_1`` … ``_3``."""
        from pitchbot.io import dataframe, flat_record

        return dataframe([flat_record(r.to_dict()) for r in self.rows], design=self.design, passed=self.passed)

    def to_dict(self, *, with_plate: bool = False) -> dict[str, Any]:
        """Plain JSON-ready data (NaN margins of unplanned pitches become None)."""
        return _plain({"format": "pitchbot-verification/1", "design": self.design, "passed": self.passed,
                "uncertainty": self.uncertainty, "options": asdict(self.options), "batters": self.batters,
                "ball": self.ball, "env": self.env, "requirements": [self.requirement(k) for k in REQUIREMENTS],
                "limit_margins": self.limit_margins(), "drive": self.drive_figures(),
                "gearbox": self.gearbox_margins(), "safety": self.safety,
                "rows": [r.to_dict(with_plate=with_plate) for r in self.rows]})


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


# ---------------------------------------------------------------------------------------
def mound_check(release_position: Any, ball_radius: float, reached_rate: float | None) -> Check:
    from pitchbot.field.geometry import MOUND_CENTRE_Y, MOUND_RADIUS, mound_height

    p = np.asarray(release_position, dtype=float)
    edge = MOUND_RADIUS - math.hypot(p[0], p[1] - MOUND_CENTRE_Y)
    above = p[2] - float(mound_height(p[0], p[1])) - ball_radius
    ok = edge >= 0 and above > 0
    note = (f"release {edge:.2f} m inside the mound's edge, {above:.2f} m above its surface" if ok else
            f"release {'outside the mound by %.2f m' % -edge if edge < 0 else 'below the mound surface'}")
    if reached_rate is not None and reached_rate < 1.0:
        ok = False
        note = f"{100 * (1 - reached_rate):.1f} % of Monte Carlo throws never reach the plate"
    return Check(ok, float(min(edge, above)), "m", note)


def verify_pitch(arm: Arm, batter_id: str, batter: Batter, zone: int, speed_mph: float, *,
                 uncertainty: Uncertainty, options: VerifyOptions, warm_start: Plan | None = None,
                 plan_options: PlanOptions | None = None, row_seed: int = 0, ball: Ball | None = None,
                 env: Environment | None = None) -> tuple[VerificationRow, Plan | None]:
    """Plan one pitch, Monte Carlo it and judge R1–R3; returns the row and the plan (or None).

    The pitch is planned with ``ball`` and ``env`` (default the official ball, standard air)
    and the Monte Carlo throws it in the plan's own batter, ball and air.
    """
    from pitchbot.analysis.montecarlo import run_monte_carlo
    from pitchbot.planning.planner import PlanError, PlanInfeasible, plan
    from pitchbot.units import FT, MPH

    base: dict[str, Any] = {"batter": batter_id, "batter_name": batter.name, "hand": batter.hand,
                            "zone": int(zone), "speed_mph": float(speed_mph)}
    try:
        p = plan(arm, batter=batter, target=int(zone), speed_mph=float(speed_mph), warm_start=warm_start,
                 options=plan_options, ball=ball, env=env)
    except PlanInfeasible as exc:
        # a drive limit stops the speed (R3); a joint range stops the aim (R2)
        primary = "R3" if exc.limit in _SPEED_LIMITS else "R2"
        checks = {k: Check(False, math.nan, "", f"not thrown: joint {exc.joint} {exc.limit} ({exc})" if k == primary
                           else f"not thrown (see {primary})") for k in REQUIREMENTS}
        return VerificationRow(**base, checks=checks, failure=str(exc), limit=exc.limit, joint=exc.joint), None
    except PlanError as exc:
        checks = {k: Check(False, math.nan, "", f"not planned: {exc}" if k == "R2" else "not planned (see R2)")
                  for k in REQUIREMENTS}
        return VerificationRow(**base, checks=checks, failure=str(exc)), None

    mc = None
    if options.n:
        mc = run_monte_carlo(p, uncertainty, options.n, seed=options.seed + row_seed, engine=options.engine,
                             confidence=options.confidence)
    s = p.summary
    radius = p.ball.radius
    r1 = mound_check(p.release.position, radius, None if mc is None else mc.reached_rate)

    zone_ok = int(s["zone"]) == int(zone) and s.get("type") == "S"
    if mc is None:
        rate, interval = None, None
        r2 = Check(zone_ok, math.nan, "", f"predicted zone {s['zone']}" + ("" if zone_ok else f", asked {zone}"))
    else:
        rate, interval = mc.strike_probability, mc.strike_interval
        judged = interval[0] if options.strict else rate
        ok = zone_ok and judged >= options.strike_rate
        note = (f"predicted zone {s['zone']} ({'strike' if s.get('type') == 'S' else 'ball'}); Monte Carlo "
                f"strike rate {rate:.3f} ({interval[0]:.3f}–{interval[1]:.3f}), required {options.strike_rate:g}")
        r2 = Check(ok, float(judged - options.strike_rate), "strike rate", note)

    speed = float(s["release_speed"])
    errs = [abs(speed - speed_mph)]
    if mc is not None:
        errs.append(abs(mc.release_speed["mean"] / MPH - speed_mph))
    tol = options.speed_tolerance_mph
    r3 = Check(max(errs) <= tol, float(tol - max(errs)), "mph",
               f"release {speed:.2f} mph" + (f", Monte Carlo mean {mc.release_speed['mean'] / MPH:.2f} ± "
                                             f"{mc.release_speed['std'] / MPH:.2f} mph" if mc else ""))
    plate = [] if mc is None else [(float(x), float(z)) for x, z in
                                   zip(mc.outputs["plate_x"], mc.outputs["plate_z"]) if math.isfinite(x)]
    # issue 10: R4, the sustained pitch rate, and the bus figures
    from pitchbot.planning.drive_report import drive_figures

    drive = drive_figures(p.drive, p.duty)
    r4 = pitch_rate_check(drive["sustained_pitches_per_minute"], arm.requirements.pitches_per_minute)
    r5 = gearbox_check(p.gearbox)
    row = VerificationRow(
        **base, checks={"R1": r1, "R2": r2, "R3": r3, "R4": r4, "R5": r5}, drive=drive,
        gearbox=gearbox_figures(p.gearbox),
        torque_margin=[float(x) for x in p.margins["motor_torque"]],
        speed_margin=[float(x) for x in p.margins["joint_speed"]], release_speed_mph=speed,
        strike_rate=rate, strike_interval=interval,
        violation_rate=None if mc is None else mc.violation_rate,
        timing_in_per_ms=float(p.sensitivities["timing_in_per_ms_total"]), plate=plate,
        predicted=(float(s["plate_x"]) * FT, float(s["plate_z"]) * FT))
    return row, p


def _batter_task(task: tuple[Any, ...], on_pitch: Callable[[], None] | None = None) -> list[VerificationRow]:
    """Every pitch of one batter (module-level: a task for :func:`pitchbot.analysis.cluster.map_tasks`)."""
    arm_toml, batter_id, batter, zones, speeds, uncertainty, options, plan_options, first_index, ball, env = task
    from pitchbot.arm.design import Arm

    arm = Arm.from_toml_string(arm_toml, source="<verify design>")
    rows: list[VerificationRow] = []
    prev = None
    order = [z for z in SNAKE if z in zones] + [z for z in zones if z not in SNAKE]
    index = {(s, z): first_index + i for i, (s, z) in enumerate((s, z) for s in speeds for z in zones)}
    for s in speeds:
        for z in (order if len(rows) // max(1, len(order)) % 2 == 0 else order[::-1]):
            row, p = verify_pitch(arm, batter_id, batter, z, s, uncertainty=uncertainty, options=options,
                                  warm_start=prev, plan_options=plan_options, row_seed=index[(s, z)],
                                  ball=ball, env=env)
            rows.append(row)
            prev = p if p is not None else prev
            if on_pitch is not None:
                on_pitch()
    rows.sort(key=lambda r: (speeds.index(r.speed_mph), zones.index(r.zone)))
    return rows


def verify(arm: Arm, *, roster: dict[str, Batter] | str | None = None, zones: Sequence[int] = tuple(range(1, 10)),
           speeds: Sequence[float] = (80.0, 90.0, 100.0), uncertainty: Uncertainty | None = None,
           options: VerifyOptions | None = None, plan_options: PlanOptions | None = None,
           ball: Ball | None = None, env: Environment | None = None, workers: int | None = 1,
           cluster: Any = None, progress: Callable[[int, int], None] | None = None) -> VerificationMatrix:
    """Build the verification matrix of ``arm`` (module docstring).

    Parameters
    ----------
    arm : pitchbot.Arm
    roster : dict of Batter, path, or None
        Default: the shipped roster (short, typical and tall; left and right).
    zones : sequence of int
        Zones 1–9 to verify (default all).
    speeds : sequence of float
        Release speeds [mph] (default 80, 90, 100).
    uncertainty : Uncertainty, optional
        Default :meth:`Uncertainty.default`.
    options : VerifyOptions, optional
    plan_options : pitchbot.PlanOptions, optional
    ball, env : pitchbot.Ball, pitchbot.Environment, optional
        The ball and air every pitch is planned and thrown with (default the official ball,
        standard air).
    workers, cluster
        Run batters on local processes or a Dask cluster (:func:`pitchbot.analysis.cluster.map_tasks`).
    progress : callable(done, total), optional
        Called after every pitch (in this process) or every batter (on workers or a cluster).

    Returns
    -------
    VerificationMatrix
    """
    from pitchbot.analysis.cluster import map_tasks
    from pitchbot.field.batter import load_roster

    options = options or VerifyOptions()
    uncertainty = uncertainty if uncertainty is not None else Uncertainty.default()
    if roster is None or isinstance(roster, str):
        roster = load_roster(roster)
    zones = [int(z) for z in zones]
    bad = [z for z in zones if not 1 <= z <= 9]
    if bad or not zones:
        raise ValueError(f"zones must be Statcast zones 1–9 (inside the strike zone), got {zones}")
    speeds = [float(s) for s in speeds]
    if not speeds:
        raise ValueError("give at least one speed [mph]")
    per = len(zones) * len(speeds)
    tasks = [(arm.to_toml(), bid, b, zones, speeds, uncertainty, options, plan_options, i * per, ball, env)
             for i, (bid, b) in enumerate(roster.items())]
    if cluster is None and workers == 1:
        # in this process: report every pitch, not every batter
        done = [0]
        total = len(tasks) * per

        def tick() -> None:
            done[0] += 1
            if progress is not None:
                progress(done[0], total)

        parts = [_batter_task(t, tick) for t in tasks]
    else:
        parts = map_tasks(_batter_task, tasks, workers=workers, address=cluster, progress=progress,
                          sizes=[per] * len(tasks))  # progress in pitches, as in this process
    rows = [r for part in parts for r in part]
    batters = {bid: {"name": b.name, "hand": b.hand, "sz_top": b.sz_top, "sz_bot": b.sz_bot, "height": b.height}
               for bid, b in roster.items()}
    from pitchbot.ball.ball import Ball
    from pitchbot.ball.environment import Environment

    budget = [] if not (options.release_sigma_in and options.n) else _release_budgets(
        arm, next(iter(roster.values())), 5 if 5 in zones else zones[0], speeds, options, ball, env)
    safety = _safety(arm, next(iter(roster.values())), zones[0], max(speeds), ball, env) if options.safety else {}
    return VerificationMatrix(rows=rows, design=arm.name, options=options, uncertainty=uncertainty.name, safety=safety,
                              batters=batters, ball=(ball or Ball.default()).to_dict(),
                              env=(env or Environment.standard()).to_dict(), release_budget=budget,
                              pitches_per_minute_required=arm.requirements.pitches_per_minute)


def _safety(arm: Arm, batter: Batter, zone: int, speed: float, ball: Ball | None, env: Environment | None
            ) -> dict[str, Any]:
    """Issue 13: the safety assessment's verdict on one pitch (:func:`pitchbot.analysis.safety.assess`)."""
    from pitchbot.analysis.safety import assess
    from pitchbot.planning.planner import PlanError, plan

    if arm.safety is None:
        return {"passed": False, "error": "the design has no [safety] table (hard stops, brakes, nets, criteria)"}
    try:
        p = plan(arm, batter=batter, target=zone, speed_mph=speed, ball=ball, env=env)
    except PlanError as exc:
        return {"passed": False, "error": f"the {speed:g} mph pitch to zone {zone} could not be planned: {exc}"}
    d = assess(p, with_stops=False).to_dict()
    return {k: d[k] for k in ("passed", "checks", "worst_by_kind", "keep_out_zone")} | {"speed_mph": speed, "zone": zone}


def _release_budgets(arm: Arm, batter: Batter, zone: int, speeds: Sequence[float], options: VerifyOptions,
                     ball: Ball | None, env: Environment | None) -> list[dict[str, Any]]:
    """The release-jitter budget per speed (see :attr:`VerifyOptions.release_sigma_in`)."""
    from pitchbot.analysis.release_budget import jitter_budget
    from pitchbot.planning.planner import PlanError, plan

    out: list[dict[str, Any]] = []
    for v in speeds:
        row: dict[str, Any] = {"speed_mph": v, "zone": zone, "batter": batter.name,
                               "mechanism": arm.release_mechanism.kind, "sigma_in": options.release_sigma_in}
        try:
            p = plan(arm, batter=batter, target=zone, speed_mph=v, ball=ball, env=env)
        except PlanError as exc:
            out.append({**row, "error": str(exc)})
            continue
        b = jitter_budget(p, float(options.release_sigma_in or 0.0), n=options.n, seed=options.seed)
        out.append({**row, "trigger": b.trigger, "budget_s": b.jitter, "mechanism_jitter_s": b.mechanism_jitter,
                    "meets": b.meets, "sigma_other_in": b.sigma_other_in,
                    "scatter_in": b.scatter_in(b.mechanism_jitter)})
    return out
