"""Plan a pitch: from batter, target and speed to a whole arm motion within the motors' limits.

The plan has three parts, each computed from the verified models:

1. **Release state.** The ball leaves the tip (origin of DH frame 3) with the tip's velocity
   v = J_P(q_r)·q̇_r and, with no spin device, the end effector's angular velocity
   ω = J_O(q_r)·q̇_r as its spin. For a release configuration q_r the aiming problem
   (:func:`pitchbot.ball.aim.solve_aim`) gives the release velocity that puts the ball on the
   target at the requested speed with that spin; since the spin is itself linear in the
   release velocity (ω = R·J_O·J_P⁻¹·Rᵀ·v), the aiming solver takes it as a function of v and
   meets both at once. The feasible family is the set of reachable release configurations;
   the design's ``[release] q`` is tried first, then the others ranked by worst-joint
   utilisation (speed and velocity-product torque at release), then distance to singularity.
2. **Whole motion**, as an optimal-control problem (:mod:`pitchbot.planning.motion`: direct
   transcription with CasADi + IPOPT): wind-up (rest → release, ball on the tip) and
   follow-through (release → rest, ball gone), jerk-controlled so the kinematics integrate
   exactly, torques at every knot from the same generated closed-form dynamics, minimising
   ∫(τ/τ_limit)² dt plus the squared timing sensitivity, subject to joint position, speed and
   acceleration limits, motor peak torque through gear ratio and efficiency
   (``Arm.motor_torque``), the motor + drive torque–speed envelope where the design names
   its parts (:func:`pitchbot.arm.drives.voltage_usage`), and ground clearance of the elbow
   and the tip.
3. **Check.** The optimised motion is re-sampled at 1 kHz and every limit checked again (the
   envelope exactly, in each sample's quadrant); an infeasible plan raises
   :class:`PlanInfeasible`, which names the limit, the joint, by how much, and what would fix it.
4. **Drives.** The plan carries what it asks of the drives and the DC bus and its sustained
   pitch rate (:mod:`pitchbot.planning.drive_report`, ``Plan.drive`` and ``Plan.duty``).

Release timing matters most for accuracy (REFERENCE.md: release-timing error is amplified
by the release-to-target Jacobian; human throwers have a window of about 1 ms). The plate
moves by S_p·v + S_v·a per unit of release delay, where S_p, S_v are the plate location's
sensitivities to release position and velocity and a is the tip acceleration: a release
with a ≈ 0 (the tip at its peak speed, moving on a straight line) is the least sensitive.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import math
import warnings
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import drive_train
from pitchbot.arm.design import Arm
from pitchbot.arm.spin_device import SpinDeviceLimit, SpinSetting
from pitchbot.ball.ball import Ball
from pitchbot.ball.environment import Environment
from pitchbot.field.batter import Batter, find_batter
from pitchbot.planning.trajectory import PiecewiseQuintic
from pitchbot.units import IN, MPH, RPM, mps_to_mph

if TYPE_CHECKING:
    from pitchbot.ball.flight import Flight
    from pitchbot.planning.motion import MotionSolution, ThrowOCP

FloatArray = NDArray[np.float64]

#: The plan file format: 4 records the ball's spin (:attr:`Plan.spin`: source, spin-device
#: setting), 3 the drive and duty reports, 2 the batter, ball and air (1 did not; older files
#: still load: :meth:`Plan.from_json`).
PLAN_FORMAT = "pitchbot-plan/4"
_OLD_FORMATS = ("pitchbot-plan/1", "pitchbot-plan/2", "pitchbot-plan/3")

#: The arrays of :attr:`Plan.drive` (top level and per joint), restored as arrays from JSON.
_DRIVE_ARRAYS = ("motor_speed", "motor_torque", "torque_available", "torque_available_quadrant", "power_w",
                 "bus_power_w")

#: The robot's speed requirement (design notes, requirement 3): 80–100 mph out of the hand.
SPEED_REQUIREMENT_MPH = (80.0, 100.0)


class PlanError(ValueError):
    """A request the planner refuses (outside the requirements, unreachable, bad input)."""


class PlanContextAssumed(UserWarning):
    """A plan file from before plans recorded their batter, ball and air: defaults were assumed."""


class PlanInfeasible(PlanError):
    """No motion within the arm's limits throws this pitch.

    Attributes
    ----------
    limit : str
        Which limit fails ("motor torque", "motor speed", "gearbox input speed", "joint speed",
        "joint position", ...).
    joint : int
        Which joint (1-based).
    required, available : float
        What the best motion found needs and what the design has (SI).
    fix : str
        What would make it feasible.
    others : tuple of str
        What stopped the other release poses tried (the message lists them too).
    """

    def __init__(self, limit: str, joint: int, required: float, available: float, unit: str, fix: str,
                 others: tuple[str, ...] = ()):
        self.limit, self.joint, self.required, self.available, self.unit, self.fix = (
            limit, joint, required, available, unit, fix)
        self.others = others
        if available > 0:
            need = (f"needs {abs(required):.4g} {unit}, the limit is {available:.4g} {unit} "
                    f"({(abs(required) / available - 1.0) * 100.0:.1f} % over)")
        else:
            need = f"misses by {abs(required):.4g} {unit}"
        also = f" Other release poses fail on: {'; '.join(others)}." if others else ""
        super().__init__(f"infeasible: joint {joint} {limit} {need}. Fix: {fix}.{also}")


#: IPOPT's return statuses for a solve ended by a cap (``ipopt.max_iter`` in
#: :class:`pitchbot.planning.motion.ThrowOCP`; the time caps for a caller's own options), not by
#: a limit of the design.
SOLVER_CAPS = frozenset({"Maximum_CpuTime_Exceeded", "Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded"})


class SolverStopped(PlanInfeasible):
    """The motion solver stopped on its own time or iteration cap at every release pose tried,
    with no limit of the design exceeded: no plan, but no verdict on the design either.

    A :class:`PlanInfeasible` (CLI exit code 1: no plan was made), with ``limit`` "solver",
    ``joint`` 0 and ``required``/``available`` NaN; ``status`` is IPOPT's return status.
    """

    def __init__(self, status: str, others: tuple[str, ...] = ()):
        self.limit, self.joint, self.required, self.available, self.unit = "solver", 0, math.nan, math.nan, ""
        self.status, self.others = status, others
        self.fix = ("plan again (a loaded machine slows IPOPT), start from a neighbouring plan "
                    "(warm_start=), or give release_q= of a pose that planned before")
        PlanError.__init__(self, f"no plan: the motion solver stopped on its cap ({status}) before it converged, "
                           f"with no limit of the design exceeded; this is not a verdict on the design. "
                           f"Fix: {self.fix}.")


class SpinInfeasible(PlanInfeasible):
    """The requested spin is beyond the design's spin device (or the design has none).

    The message is the device's (:class:`pitchbot.arm.spin_device.SpinDeviceLimit`): the
    limit, the ``[spin_device]`` key, and what to change (``fix``). Like any
    :class:`PlanInfeasible` it means "this design cannot throw it" (CLI exit code 1); ``limit``
    is "spin device", ``joint`` 0 (not a joint), ``required``/``available`` NaN.
    """

    def __init__(self, message: str):
        self.limit, self.joint, self.required, self.available, self.unit = "spin device", 0, math.nan, math.nan, ""
        self.fix = message.split("Fix: ", 1)[-1].rstrip(".")
        self.others = ()
        PlanError.__init__(self, message)


@dataclass(frozen=True)
class PlanOptions:
    """How the planner searches (all SI).

    Attributes
    ----------
    margin : float
        Fraction of every torque, speed and acceleration limit kept in reserve (0.10 = plan to
        90 % of the limit), so the closed loop has room to correct. 10 %: the Monte Carlo of
        the default uncertainty (±3 % torque constant, ±3 % masses, model error) needed more than
        a 5 % reserve in about a fifth of the throws.
    position_margin : float
        Distance kept from each joint position limit [rad].
    intervals : (int, int)
        Intervals of the wind-up and the follow-through in the transcription.
    sample_rate : float
        Rate at which the final plan is sampled and re-checked [Hz].
    timing_weight : float
        Weight of the squared timing sensitivity (in/ms)² against the effort ∫(τ/τ_limit)² dt [s].
    min_duration, max_duration : float
        Bounds on each segment's duration [s].
    candidates : int
        How many release configurations to try, best first, before declaring infeasible.
    ground_clearance : float
        Least height of the elbow and the tip above the mound surface under the base [m].
    """

    margin: float = 0.10
    position_margin: float = 0.02
    intervals: tuple[int, int] = (30, 24)
    sample_rate: float = 1000.0
    timing_weight: float = 0.02
    min_duration: float = 0.1
    max_duration: float = 1.5
    candidates: int = 6
    ground_clearance: float = 0.1


@dataclass(frozen=True)
class ReleaseState:
    """The state of arm and ball at the instant of release.

    Attributes
    ----------
    t : float
        Release time from the start of the motion [s].
    q, dq, ddq : ndarray, shape (3,)
        Joint state at release [rad, rad/s, rad/s²].
    position, velocity, spin : ndarray, shape (3,)
        Ball centre [m], velocity [m/s] and spin [rad/s] in the Statcast frame.
    """

    t: float
    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    position: FloatArray
    velocity: FloatArray
    spin: FloatArray

    @property
    def speed_mph(self) -> float:
        return float(mps_to_mph(np.linalg.norm(self.velocity)))


@dataclass(frozen=True)
class Plan:
    """A planned pitch: release state, whole joint trajectory, predicted pitch, margins.

    Attributes
    ----------
    request : dict
        What was asked: batter, target, speed [mph], spin source, options.
    release : ReleaseState
    t, q, dq, ddq, tau, tau_motor : ndarray
        The motion sampled at ``PlanOptions.sample_rate``: times (n,) [s]; joint position,
        velocity, acceleration (n, 3); joint torque (n, 3) [N·m] from the verified inverse
        dynamics (ball on the tip for t < t_release); motor-shaft torque (n, 3) [N·m]
        including gear ratio and efficiency.
    breaks, coefficients : ndarray, shapes (k + 1,) and (k, 6, 3)
        The exact motion as a piecewise polynomial (:class:`PiecewiseQuintic`); the samples
        are taken from it.
    durations : ndarray, shape (2,)
        Wind-up-to-release and follow-through durations [s].
    summary : dict
        The predicted pitch in Statcast columns (Savant's units).
    margins : dict
        Per joint, the fraction of each limit left unused (1 − peak/limit) and the distance
        to the joint position limits [rad].
    requirements : dict
        Per joint motor and drive requirements (peak/RMS torque at motor and joint, peak
        speed, peak power, energy per pitch).
    sensitivities : dict
        Plate-location sensitivity to release timing [in/ms] and to joint-speed errors
        [in per rad/s], and how far the ball's spin moves it at the plate against the same
        release without spin [in] (``spin_effect_in``, plate_x and plate_z).
    design_toml : str
        The arm design the plan was made for (:attr:`arm` parses it).
    batter : Batter
        Whose zone the pitch was planned into (``summary``'s ``zone`` and ``type`` are for them).
    ball : Ball
        The ball it was planned with.
    env : Environment
        The air it was planned in (e.g. :meth:`Environment.park` ``("coors_field")``).
    assumed : tuple of str
        Which of ``batter``, ``ball``, ``env`` a plan file older than :data:`PLAN_FORMAT`
        did not record and were filled in with defaults (empty for a plan that records them).
    drive : dict
        What the plan asks of the drives and the DC bus
        (:func:`pitchbot.planning.drive_report.drive_report`): per joint motor speed, motor
        torque and available torque at the samples, peak and regenerated power, the bus's
        peak power, capacitor bank and brake resistor. Non-finite figures (no bus for
        hand-given motors) are ``None`` in JSON and NaN / inf again when loaded.
    duty : dict
        The sustained pitch rate of the plan repeated
        (:func:`pitchbot.planning.drive_report.duty_report`).
    spin : dict
        Where the ball's spin comes from: ``source`` ("hand": J_O·q̇
        alone; "device": the hand plus the spin device's ``setting`` (rate [rad/s], tilt,
        gyro [rad]); "given": a fixed vector), ``hand`` and ``device`` parts at release
        [rad/s, Statcast frame], the spin reached in Savant's terms, and for a device the
        spin-up and gimbal time before the motion, the peak joint torque of its gyroscopic
        reaction during the wind-up, and a preset's typical figures (``typical``).
    """

    request: dict[str, Any]
    release: ReleaseState
    t: FloatArray
    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    tau: FloatArray
    tau_motor: FloatArray
    breaks: FloatArray
    coefficients: FloatArray
    durations: FloatArray
    summary: dict[str, Any]
    margins: dict[str, Any]
    requirements: dict[str, Any]
    sensitivities: dict[str, Any]
    design_toml: str = ""
    extras: dict[str, Any] = field(default_factory=dict)
    batter: Batter = field(default_factory=Batter.default)
    ball: Ball = field(default_factory=Ball.default)
    env: Environment = field(default_factory=Environment.standard)
    assumed: tuple[str, ...] = ()
    drive: dict[str, Any] = field(default_factory=dict)
    duty: dict[str, Any] = field(default_factory=dict)
    spin: dict[str, Any] = field(default_factory=lambda: {"source": "hand"})

    @property
    def t_release(self) -> float:
        return self.release.t

    @property
    def spin_setting(self) -> SpinSetting | None:
        """The spin device's setting for this pitch, or ``None`` (no device spin)."""
        s = self.spin.get("setting")
        return None if not s else SpinSetting(float(s["rate"]), float(s["tilt"]), float(s["gyro"]))

    def spin_arguments(self) -> dict[str, Any]:
        """The spin keywords of :func:`plan` that ask for this plan's spin again (e.g. to re-aim it)."""
        r = self.request
        if r.get("spin_rpm") is not None:
            return {k: r[k] for k in ("spin_rpm", "spin_axis_deg", "spin_efficiency")}
        if isinstance(r.get("spin"), list):
            return {"spin": np.asarray(r["spin"], dtype=float)}
        return {}

    def ball_spin(self, q: ArrayLike, dq: ArrayLike, setting: SpinSetting | None = None) -> FloatArray:
        """The spin [rad/s, Statcast frame] the ball leaves with if released at (q, q̇), shape (..., 3).

        The hand's angular velocity J_O(q)·q̇ plus, for a device plan, the device's spin
        R₃(q)·s·â of ``setting`` (default: the plan's own; a perturbed one for a Monte Carlo,
        its fields arrays of the batch's shape); a plan given a fixed spin vector returns it.
        """
        from pitchbot.arm.spin_device import ball_spin

        q = np.asarray(q, dtype=float)
        if self.spin.get("source") == "given":
            return np.broadcast_to(np.asarray(self.release.spin, dtype=float), q.shape).copy()
        s = setting if setting is not None else self.spin_setting
        return np.asarray(ball_spin(self.arm, q, dq, s), dtype=float)

    @property
    def arm(self) -> Arm:
        """The design the plan was made for, from :attr:`design_toml` (parsed once per design).

        Raises
        ------
        PlanError
            The plan carries no design.
        """
        if not self.design_toml:
            raise PlanError("the plan carries no design (design_toml is empty): make it with pitchbot.plan, "
                            "or give the design it was made for")
        return _arm_from_toml(self.design_toml)

    @functools.cached_property
    def gearbox(self) -> dict[str, Any]:
        """Each joint's gearbox against its catalogue limits at every sample, at the design's required
        pace (:func:`pitchbot.planning.gearbox_report.gearbox_report`; derived from the motion, so
        computed on first use and not stored in the plan file). Needs :attr:`design_toml`."""
        from pitchbot.planning.gearbox_report import gearbox_report

        arm = self.arm
        return gearbox_report(arm, self, pitches_per_minute=arm.requirements.pitches_per_minute)

    @property
    def trajectory(self) -> PiecewiseQuintic:
        """The exact planned motion (the samples are taken from it)."""
        return PiecewiseQuintic(self.breaks, self.coefficients)

    def flight(self) -> Flight:
        """The planned ball's flight from the release, with the plan's own ball and air."""
        from pitchbot.ball.flight import fly

        r = self.release
        return fly(r.position, r.velocity, r.spin, ball=self.ball, env=self.env)

    def to_dataframe(self) -> Any:
        """The planned pitch as one Statcast-style row (pandas; ``pip install pitchbot[pandas]``).

        Columns: :attr:`summary` (Statcast's names in Savant's units: mph, ft, rpm, deg), plus
        ``stand`` (the batter's side, Savant's column) and ``t_release_s``.
        """
        from pitchbot.io import dataframe, flat_record

        return dataframe([flat_record({**self.summary, "stand": self.batter.hand, "t_release_s": self.release.t})])

    # -- JSON ----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data: arrays as lists, the batter, ball and air by their ``to_dict``."""
        def plain(x: Any) -> Any:
            if isinstance(x, np.ndarray):
                return x.tolist()
            if isinstance(x, np.generic):
                return x.item()
            if isinstance(x, dict):
                return {k: plain(v) for k, v in x.items()}
            if isinstance(x, (list, tuple)):
                return [plain(v) for v in x]
            return x

        context = ("release", "batter", "ball", "env")
        out = {f.name: plain(getattr(self, f.name)) for f in dataclasses.fields(self) if f.name not in context}
        out["drive"], out["duty"] = _finite_or_tagged(out["drive"]), _finite_or_tagged(out["duty"])
        out["spin"] = _finite_or_tagged(out["spin"])
        out["release"] = {k: plain(v) for k, v in asdict(self.release).items()}
        out["batter"] = self.batter.to_dict()
        out["ball"] = self.ball.to_dict()
        out["env"] = self.env.to_dict()
        out["format"] = PLAN_FORMAT
        return out

    def to_json(self, path: str | Path | None = None) -> str:
        """The plan as JSON (SI units; ``summary`` in Savant's units). Written atomically if a path is given."""
        text = json.dumps(self.to_dict(), indent=1, allow_nan=False)
        if path is not None:
            from pitchbot.io import write_text_atomic

            write_text_atomic(path, text)
        return text

    @classmethod
    def from_json(cls, text: str, *, source: str = "<plan>") -> Plan:
        """Rebuild a plan from :meth:`to_json` output, with its batter, ball and air.

        A plan file of the older format ``pitchbot-plan/1`` did not record them: it still
        loads, with the batter its request names (:func:`pitchbot.field.batter.find_batter`,
        else the default batter), the official ball and standard air, listed in
        :attr:`assumed` and announced by a :class:`PlanContextAssumed` warning.
        """
        d = json.loads(text)
        fmt = d.pop("format", None) if isinstance(d, dict) else None
        if fmt != PLAN_FORMAT and fmt not in _OLD_FORMATS:
            raise PlanError(f"{source}: not a pitchbot plan (format {fmt!r}, expected {PLAN_FORMAT!r}); "
                            "give a plan.json written by 'pitchbot plan'")
        rel = d.pop("release")
        arrays = ("t", "q", "dq", "ddq", "tau", "tau_motor", "breaks", "coefficients", "durations")
        release = ReleaseState(t=float(rel["t"]), **{k: np.asarray(rel[k], dtype=float)
                                                     for k in ("q", "dq", "ddq", "position", "velocity", "spin")})
        recorded = [str(k) for k in d.pop("assumed", [])]  # assumed when an older file was loaded
        context: dict[str, Any] = {}
        missing: list[str] = []
        for key, kind in (("batter", Batter), ("ball", Ball), ("env", Environment)):
            if key in d:
                context[key] = kind.from_dict(d.pop(key), source=f"{source} ({key})")
            else:
                missing.append(key)
        if "batter" not in context:
            name = d.get("request", {}).get("batter", "default")
            try:
                context["batter"] = find_batter(name)
            except KeyError:
                context["batter"] = Batter.default()
        context.setdefault("ball", Ball.default())
        context.setdefault("env", Environment.standard())
        if missing:
            old = f"an older plan ({fmt})" if fmt in _OLD_FORMATS else "a plan"
            warnings.warn(f"{source} is {old} that does not record its {', '.join(missing)}: assuming "
                          f"{_describe_context(context, missing)}; re-plan it to record them, or pass "
                          "them explicitly", PlanContextAssumed, stacklevel=2)
        assumed = tuple(dict.fromkeys(recorded + missing))
        rest: dict[str, Any] = {k: (np.asarray(v, dtype=float) if k in arrays else v) for k, v in d.items()}
        if "drive" in rest:
            rest["drive"] = _drive_from_json(_untagged(rest["drive"]))
            rest["duty"] = _untagged(rest.get("duty", {}))
        # before /4 the spin's source was only in the request: the hand's, or a given vector
        rest["spin"] = (_untagged(rest["spin"]) if "spin" in rest else
                        {"source": "hand" if d.get("request", {}).get("spin", "end effector") == "end effector"
                         else "given"})
        plan = cls(release=release, **context, assumed=assumed, **rest)
        if "drive" not in rest and plan.design_toml:  # older files: the reports are derived, recompute them
            drive, duty = _drive_reports(plan.arm, plan)
            plan = dataclasses.replace(plan, drive=drive, duty=duty)
        return plan


def _finite_or_tagged(x: Any) -> Any:
    """JSON has no NaN or inf: write them as the strings "nan", "inf", "-inf" (:func:`_untagged` reads them)."""
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _finite_or_tagged(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite_or_tagged(v) for v in x]
    return x


def _untagged(x: Any) -> Any:
    if isinstance(x, str) and x in ("nan", "inf", "-inf"):
        return float(x)
    if isinstance(x, dict):
        return {k: _untagged(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_untagged(v) for v in x]
    return x


def _drive_from_json(d: dict[str, Any]) -> dict[str, Any]:
    def arrays(x: dict[str, Any]) -> dict[str, Any]:
        return {k: (np.asarray(v, dtype=float) if k in _DRIVE_ARRAYS else v) for k, v in x.items()}

    out = arrays(d)
    if "joints" in out:
        out["joints"] = [arrays(j) for j in out["joints"]]
    return out


def _drive_reports(arm: Arm, samples: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """``drive`` and ``duty`` of a sampled motion (anything with ``t``, ``dq``, ``tau``)."""
    from pitchbot.planning.drive_report import drive_report, duty_report

    return drive_report(arm, samples), duty_report(arm, samples)


def _describe_context(context: dict[str, Any], keys: list[str]) -> str:
    words = {"batter": lambda b: f"batter {b.name!r}", "ball": lambda b: f"ball {b.name!r}",
             "env": lambda e: f"air {e.name!r}"}
    return ", ".join(words[k](context[k]) for k in keys)


@functools.lru_cache(maxsize=16)
def _arm_from_toml(text: str) -> Arm:
    """One parsed design per design text (plans of one design share it; Monte Carlo asks often)."""
    return Arm.from_toml_string(text, source="<plan design_toml>")


# ---------------------------------------------------------------------------------------
# Release state
# ---------------------------------------------------------------------------------------
def _vacuum_direction(p0: FloatArray, target: FloatArray, speed: float, gravity: float) -> FloatArray:
    """Unit release direction of the flatter vacuum parabola from ``p0`` to ``target`` (batched).

    Only used to rank release configurations; the real release velocity comes from
    :func:`pitchbot.ball.aim.aim` with drag and lift.
    """
    d = target[..., :2] - p0[..., :2]
    horiz = np.linalg.norm(d, axis=-1)
    dz = target[..., 2] - p0[..., 2]
    disc = speed**4 - gravity * (gravity * horiz**2 + 2 * dz * speed**2)
    tan_el = (speed**2 - np.sqrt(np.maximum(disc, 0.0))) / (gravity * horiz)
    cos_el = 1.0 / np.sqrt(1.0 + tan_el**2)
    u = np.concatenate([d / horiz[..., None] * cos_el[..., None], (tan_el * cos_el)[..., None]], axis=-1)
    return u


def _solve3(a: FloatArray, b: FloatArray) -> FloatArray:
    x: FloatArray = np.linalg.solve(a, b[..., None])[..., 0].astype(float, copy=False)
    return x


@dataclass(frozen=True)
class _Release:
    q: FloatArray
    dq: FloatArray
    position: FloatArray  # Statcast
    velocity: FloatArray  # Statcast
    spin: FloatArray  # Statcast
    s_pos: FloatArray  # ∂(plate_x, plate_z)/∂p0, (2, 3)
    s_vel: FloatArray  # ∂(plate_x, plate_z)/∂v0, (2, 3)
    setting: SpinSetting | None = None  # the spin device's, if it spins the ball


def _release_for(arm: Arm, q_r: FloatArray, target: FloatArray, speed: float, spin: FloatArray | None,
                 ball: Ball, env: Environment, request: SpinRequest | None = None) -> _Release:
    """Release velocity, joint speeds and spin for the release configuration ``q_r``.

    With ``spin=None`` the ball's spin is the tip's angular velocity R·J_O·J_P⁻¹·Rᵀ·v, a
    linear function of the release velocity v itself; the aiming solver takes it as a
    callable and meets both at once. With a spin ``request`` and a spin device the callable
    is the hand's spin plus the device setting that completes it to the request at v
    (:func:`pitchbot.planning.release_spin.device_setting`), so the ball is aimed with the
    spin it will leave with.

    Raises
    ------
    SpinDeviceLimit
        The request is beyond the device at this release (or the design has no device and
        the hand's spin is not the request).
    """
    from pitchbot.arm.spin_device import ball_spin, setting_for
    from pitchbot.ball.aim import solve_aim
    from pitchbot.ball.statcast import spin_vector
    from pitchbot.planning.release_spin import device_setting, spin_at_release

    rot = arm.base_transform[:3, :3]
    jac = arm.jacobian(q_r)
    p = arm.to_statcast(arm.forward_kinematics(q_r))
    spin_of_v = rot @ jac[3:] @ np.linalg.solve(jac[:3], rot.T)  # ω = spin_of_v · v

    def hand_spin(v0: FloatArray) -> FloatArray:
        return np.asarray(v0) @ spin_of_v.T

    # Savant gives only the active fraction: the gyro part may point along the flight or against
    # it, and the two fly differently (the path bends, so a gyro part along v0 turns partly
    # transverse). device_setting picks the one the device reaches with less gyro angle; the aim
    # keeps one sign fixed (the aimed spin must be continuous in v) and is redone once if, at
    # the aimed release, the device prefers the other.
    def with_device(v0: FloatArray, sign: float | None = None) -> tuple[FloatArray, SpinSetting, float]:
        """(ball spin, device setting, gyro sign) giving the request at release velocity v0."""
        assert request is not None
        v0 = np.asarray(v0, dtype=float)
        dq0 = _solve3(jac[:3], rot.T @ v0)
        if sign is None:
            setting = device_setting(arm, q_r, dq0, spin_rpm=request.spin_rpm,
                                     spin_axis_deg=request.spin_axis_deg, spin_efficiency=request.spin_efficiency)
            w = np.asarray(ball_spin(arm, q_r, dq0, setting), dtype=float)
            plus = spin_vector(request.spin_rpm, request.spin_axis_deg, v0, request.gyro_deg)
            sign = 1.0 if np.linalg.norm(w - plus) <= 1e-6 * max(1.0, float(np.linalg.norm(w))) else -1.0
            return w, setting, sign
        setting = setting_for(arm, q_r, dq0, spin_vector(request.spin_rpm, request.spin_axis_deg, v0,
                                                         sign * request.gyro_deg))
        return np.asarray(ball_spin(arm, q_r, dq0, setting), dtype=float), setting, sign

    fixed: list[float | None] = [None]

    def requested_spin(v0: FloatArray) -> FloatArray:
        assert request is not None
        try:
            w, _, fixed[0] = with_device(v0, fixed[0])   # the first trial fixes the sign
            return w
        except SpinDeviceLimit:  # a trial direction beyond the device: aim it with the request; checked below
            return np.asarray(spin_vector(request.spin_rpm, request.spin_axis_deg, v0,
                                          (fixed[0] or 1.0) * request.gyro_deg))

    device = request is not None and arm.spin_device is not None
    spin_fn: Any = spin if spin is not None else (requested_spin if device else hand_spin)
    for attempt in range(2):
        sol = solve_aim(p, target[[0, 2]], speed, spin_fn, ball=ball, env=env)
        v = np.asarray(sol.v0, dtype=float)
        if not device:
            break
        best = with_device(v)[2]   # raises the device's limit at the aimed release
        if best == fixed[0] or attempt == 1:   # agreed, or flipping back and forth: keep the aimed sign
            break
        fixed[0] = best
    dq = _solve3(jac[:3], rot.T @ v)
    setting = None
    w = np.asarray(sol.spin, dtype=float)
    if device:
        w, setting, _ = with_device(v, fixed[0])
    elif request is not None:
        got = spin_at_release(arm, q_r, dq)
        if not _spin_matches(got.release_spin_rate, got.spin_axis, got.spin_efficiency, request):
            raise SpinDeviceLimit(
                f"the design has no spin device: the ball leaves with the hand's {got.release_spin_rate:.0f} rpm at "
                f"{got.spin_axis:.0f}° ({got.spin_efficiency:.2f} active), not the {request.spin_rpm:.0f} rpm at "
                f"{request.spin_axis_deg:.0f}° ({request.spin_efficiency:.2f} active) asked for. Fix: add a "
                "[spin_device] section to the design (the default design's, pitchbot/data/default_arm.toml; "
                "CLI: --spin-device), or plan without a spin request")
    return _Release(q_r, dq, p, v, w, np.asarray(sol.jac_p), np.asarray(sol.jac_v), setting)


#: How close the hand's own spin must be to a request for a design without a device:
#: the acceptance tolerances of the spin reached (1 % in rate, 1° in axis, 0.01 of efficiency).
_SPIN_TOLERANCE = (0.01, 1.0, 0.01)


def _spin_matches(rpm: float, axis: float, eff: float, request: SpinRequest) -> bool:
    rate_tol, axis_tol, eff_tol = _SPIN_TOLERANCE
    d_axis = abs((axis - request.spin_axis_deg + 180.0) % 360.0 - 180.0)
    return (abs(rpm - request.spin_rpm) <= rate_tol * max(request.spin_rpm, 1.0)
            and (request.spin_rpm == 0 or d_axis <= axis_tol) and abs(eff - request.spin_efficiency) <= eff_tol)


def _release_candidates(arm: Arm, target: FloatArray, speed: float, options: PlanOptions) -> FloatArray:
    """Release configurations ranked by the stated criterion, best first, shape (k, 3).

    Criterion: the smallest worst-joint utilisation max_i(|q̇_i|/q̇max_i, |τ_m,i|/τ_peak,i) at
    release — speed from q̇ = J_P⁻¹·v, torque = C(q, q̇)·q̇ + g(q), the velocity-product and
    gravity torques that the release speed itself demands — with ties broken toward the larger
    smallest singular value of J_P (further from singularity). The release direction here is the vacuum one:
    close enough to rank.
    """
    lo = np.asarray(arm.q_min) + options.position_margin
    hi = np.asarray(arm.q_max) - options.position_margin
    axes = [np.linspace(lo[i], hi[i], 15) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    p_base = arm.forward_kinematics(grid)
    p = arm.to_statcast(p_base)
    rot = arm.base_transform[:3, :3]
    u = _vacuum_direction(p, np.broadcast_to(target, p.shape), speed, float(arm.params().gravity))
    v_base = (u * speed) @ rot  # rows: Rᵀ·v
    jac = arm.jacobian(grid)
    jp = jac[:, :3, :]
    sv = np.linalg.svd(jp, compute_uv=False)
    ok = sv[:, -1] > 1e-3 * (arm.a2 + arm.a3)
    # the ball must leave above the mound and in front of the base, toward the plate
    ok &= p[:, 2] > 0.5
    ok &= p[:, 1] < arm.base_transform[1, 3]
    dq = np.full_like(grid, np.inf)
    dq[ok] = _solve3(jp[ok], v_base[ok])
    util = np.full(len(grid), np.inf)
    speed_util = np.max(np.abs(dq[ok]) / np.asarray(arm.dq_max), axis=-1)
    # the velocity-product and gravity torques at release (q̈ = 0): what no choice of q̈_r removes cheaply
    tau = arm.inverse_dynamics(grid[ok], dq[ok], np.zeros_like(dq[ok]), with_ball=True)
    torque_util = np.max(np.abs(arm.motor_torque(tau, dq[ok])) / np.asarray(arm.torque_peak_motor), axis=-1)
    util[ok] = np.maximum(speed_util, torque_util)
    score = util - 1e-3 * sv[:, -1] / (arm.a2 + arm.a3)
    order = np.argsort(score)
    order = order[np.isfinite(score[order])]
    if len(order) == 0:
        raise PlanError("no release configuration of this arm can throw toward the plate "
                        "(every candidate is singular, below 0.5 m or behind the base); "
                        "check the base placement and joint limits in the design")
    # keep candidates that differ: at least 0.3 rad apart in some joint
    chosen: list[int] = []
    for i in order:
        if all(np.max(np.abs(grid[i] - grid[j])) > 0.3 for j in chosen):
            chosen.append(int(i))
        if len(chosen) == options.candidates:
            break
    return grid[chosen]


# ---------------------------------------------------------------------------------------
# Whole motion
# ---------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=8)
def ocp_for(arm: Arm, options: PlanOptions) -> ThrowOCP:
    """The transcribed optimal-control problem for this design and options (built once: ~0.5 s).

    A memo of a pure function of the design's *values* (``Arm`` and ``PlanOptions`` are frozen
    and compare by value), not of an object's identity: two equal designs share one problem, a
    changed design gets its own, and nothing depends on ``id()`` (which Python reuses).
    """
    from pitchbot.planning.motion import ThrowOCP

    return ThrowOCP(arm, margin=options.margin, position_margin=options.position_margin,
                    timing_weight=options.timing_weight, min_duration=options.min_duration,
                    max_duration=options.max_duration, intervals=options.intervals,
                    ground_clearance=options.ground_clearance)


def _timing_rows(arm: Arm, release: _Release) -> tuple[FloatArray, FloatArray]:
    """Plate movement per second of release delay as A·q̈_r + b [m/s].

    Released dt late, the ball leaves from p + v·dt with velocity v + a·dt, so the plate
    moves by S_p·v + S_v·a per second, with a = R·(J_P·q̈ + J̇_P·q̇) the tip acceleration.
    """
    rot = arm.base_transform[:3, :3]
    jp = arm.jacobian(release.q)[:3]
    jpdot = arm.jacobian_dot(release.q, release.dq)[:3]
    A = release.s_vel @ rot @ jp
    b = release.s_pos @ release.velocity + release.s_vel @ rot @ (jpdot @ release.dq)
    return A, b


# ---------------------------------------------------------------------------------------
# Checking a motion, and what it asks of the drives
# ---------------------------------------------------------------------------------------
def _sample(arm: Arm, traj: PiecewiseQuintic, t_release: float, rate: float, setting: SpinSetting | None = None
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Sample the motion at ``rate`` (plus the release instant and the end) with the verified dynamics.

    With a spin ``setting`` the joint torques carry the spinning device's gyroscopic reaction
    J_Oᵀ·(ω_hand × H) (:func:`pitchbot.arm.spin_device.reaction_joint_torque`: ball and wheel up
    to release, the wheel alone after), so every check and report of the plan sees it.
    """
    t = np.unique(np.concatenate([np.arange(0.0, traj.duration, 1.0 / rate), [t_release, traj.duration]]))
    q, dq, ddq = traj(t)
    held = t <= t_release  # the ball is on the tip up to and including the release instant
    tau = np.empty_like(q)
    tau[held] = arm.inverse_dynamics(q[held], dq[held], ddq[held], with_ball=True)
    tau[~held] = arm.inverse_dynamics(q[~held], dq[~held], ddq[~held], with_ball=False)
    if setting is not None:
        from pitchbot.arm import spin_device as sd

        tau += sd.reaction_joint_torque(arm, q, dq, setting, with_ball=held)
    return t, q, dq, ddq, tau, arm.motor_torque(tau, dq)


def drive_requirements(arm: Arm, t: FloatArray, dq: FloatArray, tau: FloatArray, tau_motor: FloatArray
                       ) -> dict[str, list[float]]:
    """Per-joint motor and drive requirements of a sampled motion.

    Returns peak and RMS torque at the joint and at the motor shaft [N·m], peak joint speed
    [rad/s] and motor speed [rpm], peak mechanical power at the joint [W] and the positive
    work per pitch at the joint and drawn by the motor through the gearbox [J]. RMS is over
    the whole motion (trapezoidal rule).
    """
    kr = np.asarray(arm.gear_ratio)
    power = tau * dq
    def trap(y: FloatArray) -> FloatArray:
        return np.asarray(np.trapezoid(y, t, axis=0), dtype=float)
    duration = t[-1] - t[0]
    motor_power = tau_motor * dq * kr
    return {
        "torque_peak_joint": np.max(np.abs(tau), axis=0).tolist(),
        "torque_rms_joint": np.sqrt(trap(tau**2) / duration).tolist(),
        "torque_peak_motor": np.max(np.abs(tau_motor), axis=0).tolist(),
        "torque_rms_motor": np.sqrt(trap(tau_motor**2) / duration).tolist(),
        "speed_peak_joint": np.max(np.abs(dq), axis=0).tolist(),
        "speed_peak_motor_rpm": (np.max(np.abs(dq), axis=0) * kr / RPM).tolist(),
        "power_peak_joint": np.max(power, axis=0).tolist(),
        "power_peak_motor": np.max(motor_power, axis=0).tolist(),
        "energy_positive_joint": trap(np.maximum(power, 0.0)).tolist(),
        "energy_positive_motor": trap(np.maximum(motor_power, 0.0)).tolist(),
    }


_FIXES = {
    "motor torque": "more gear ratio (if the motor speed allows it), a stronger motor, lighter links, "
                    "or a slower pitch",
    "motor speed": "less gear ratio (if the torque allows it), a faster motor, longer links (tip speed = "
                   "joint speed × reach), or a slower pitch",
    "gearbox input speed": "less gear ratio (if the torque allows it), a gearbox with a higher maximum input "
                           "speed n1Max, longer links, or a slower pitch",
    "joint speed": "a higher joint speed limit (dq_max in the design file), longer links, or a slower pitch",
    "joint acceleration": "a higher acceleration limit, longer links, or a slower pitch",
    "joint position": "a wider joint range, or a slower pitch (shorter wind-up)",
}


def _worst_violation(arm: Arm, q: FloatArray, dq: FloatArray, ddq: FloatArray, tau_motor: FloatArray,
                     options: PlanOptions) -> tuple[str, int, float, float, str, str] | None:
    """The most-exceeded hard limit of a sampled motion, or None if every limit holds."""
    checks: list[tuple[str, FloatArray, FloatArray, str]] = [
        ("motor torque", np.abs(tau_motor), np.asarray(arm.torque_peak_motor), "N·m at the motor"),
        ("motor speed", np.abs(dq), np.asarray(arm.dq_max), "rad/s at the joint"),
    ]
    if getattr(arm, "ddq_max", None) is not None:
        checks.append(("joint acceleration", np.abs(ddq), np.asarray(arm.ddq_max), "rad/s²"))
    worst: tuple[float, tuple[str, int, float, float, str, str]] | None = None
    for name, value, limit, unit in checks:
        ratio = np.max(value, axis=0) / limit
        j = int(np.argmax(ratio))
        if ratio[j] > 1.0 + 1e-9 and (worst is None or ratio[j] > worst[0]):
            if name == "motor speed":  # the bound that sets dq_max: motor, gearbox input or joint
                name = arm.dq_max_limit[j]
            fix = _FIXES[name]
            if name == "motor torque":
                fix = (f"a gear ratio of about {arm.gear_ratio[j] * ratio[j]:.3g} instead of "
                       f"{arm.gear_ratio[j]:.3g} (if the motor speed allows), a motor with "
                       f"≥ {np.max(value[:, j]):.3g} N·m peak, lighter links, or a slower pitch")
            worst = (float(ratio[j]), (name, j + 1, float(np.max(value[:, j])), float(limit[j]), unit, fix))
    # the torque–speed envelope of the named parts; where it is the current limit its ratio
    # equals the rectangle's, and "motor torque" (found first) keeps the name
    ratio_env, avail = _envelope_ratio(arm, dq, tau_motor)
    for j in range(3):
        k = int(np.argmax(ratio_env[:, j]))
        r = float(ratio_env[k, j])
        if r > 1.0 + 1e-9 and (worst is None or r > worst[0] * (1.0 + 1e-9)):
            worst = (r, _envelope_failure(arm, j, float(dq[k, j] * arm.gear_ratio[j]), float(tau_motor[k, j]),
                                          float(avail[k, j]), ""))
    # ground: the elbow and the tip above the mound surface under the base (no margin here)
    frames = arm.link_frames(q)
    height = frames[..., 2:4, 2, 3].min(axis=0) + arm.base.height
    if worst is None and np.min(height) < 0.0:
        k = int(np.argmin(height))
        worst = (1.0, ("ground clearance", k + 2, float(-np.min(height)), 0.0,
                       "m below the mound surface", ("a higher base, shorter links, or a wider joint range "
                       "so the follow-through can stop higher")))
    lo, hi = np.asarray(arm.q_min), np.asarray(arm.q_max)
    over = np.maximum(np.max(q, axis=0) - hi, lo - np.min(q, axis=0))
    j = int(np.argmax(over))
    if over[j] > 1e-9 and worst is None:
        worst = (1.0, ("joint position", j + 1, float(over[j]), 0.0, "rad beyond the limit",
                       _FIXES["joint position"]))
    return None if worst is None else worst[1]


def _envelope_ratio(arm: Arm, dq: FloatArray, tau_motor: FloatArray) -> tuple[FloatArray, FloatArray]:
    """|motor torque| / peak torque available in its quadrant at its speed, and that torque (n, 3).

    Zero for the joints without catalogue parts (their rectangle is the "motor torque" and
    "motor speed" checks); infinite where torque is asked at a speed with none available.
    """
    speed = dq * arm.gear_ratio
    avail = drive_train.torque_available_quadrant(arm.motors, speed, tau_motor)
    need = np.abs(tau_motor)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(avail > 0, need / avail, np.where(need > 0, np.inf, 0.0))
    ratio[:, [m.drive_train is None for m in arm.motors]] = 0.0
    return ratio, avail


def _envelope_failure(arm: Arm, j: int, speed: float, torque: float, available: float, margin_note: str
                      ) -> tuple[str, int, float, float, str, str]:
    """The "motor envelope" failure of joint index ``j`` at motor ``speed`` [rad/s] needing ``torque`` [N·m]."""
    train = arm.motors[j].drive_train
    assert train is not None
    quadrant = "braking" if torque * speed < 0 else "motoring"
    rpm = abs(speed) / RPM
    fix = (f"at {rpm:,.0f} rpm the {train.motor_id or train.motor.name} on the {train.drive_id or train.drive.name} "
           f"gives {available:.4g} N·m "
           f"({quadrant}): the back-EMF leaves too little of the {train.drive.bus_voltage:g} V bus. A faster "
           "winding of the motor (lower ke) or a higher bus voltage, a larger motor, a gear ratio that "
           "puts the motor where its curve is higher, or a slower pitch")
    return ("motor envelope", j + 1, abs(torque), available,
            f"N·m at the motor at {rpm:,.0f} rpm{margin_note}", fix)


def _margins(arm: Arm, q: FloatArray, dq: FloatArray, ddq: FloatArray, tau_motor: FloatArray) -> dict[str, Any]:
    out: dict[str, Any] = {
        "motor_torque": (1.0 - np.max(np.abs(tau_motor), axis=0) / np.asarray(arm.torque_peak_motor)).tolist(),
        "joint_speed": (1.0 - np.max(np.abs(dq), axis=0) / np.asarray(arm.dq_max)).tolist(),
        "joint_position_rad": np.minimum(np.min(q, axis=0) - np.asarray(arm.q_min),
                                         np.asarray(arm.q_max) - np.max(q, axis=0)).tolist(),
    }
    if getattr(arm, "ddq_max", None) is not None:
        out["joint_acceleration"] = (1.0 - np.max(np.abs(ddq), axis=0) / np.asarray(arm.ddq_max)).tolist()
    return out


# ---------------------------------------------------------------------------------------
# The public entry point
# ---------------------------------------------------------------------------------------
def check_speed(speed_mph: float, *, allow_outside_requirements: bool = False) -> float:
    """Validate a requested release speed [mph] against requirement 3 (80–100 mph)."""
    if not isinstance(speed_mph, (int, float)) or not math.isfinite(speed_mph) or speed_mph <= 0:
        raise PlanError(f"speed_mph must be a positive finite number of mph, got {speed_mph!r}")
    lo, hi = SPEED_REQUIREMENT_MPH
    if not lo <= speed_mph <= hi and not allow_outside_requirements:
        raise PlanError(f"speed {speed_mph:g} mph is outside the requirement {lo:g}–{hi:g} mph "
                        "(design notes, requirement 3); ask for a speed in range, or pass "
                        "allow_outside_requirements=True (CLI: --outside-requirements) to plan it anyway")
    return float(speed_mph) * MPH


@dataclass(frozen=True)
class SpinRequest:
    """A spin asked for in Savant's terms (what :func:`plan` records in ``request``).

    Attributes
    ----------
    spin_rpm : float
        Total spin rate ``release_spin_rate`` [rpm], ≥ 0.
    spin_axis_deg : float
        Savant ``spin_axis`` [deg] (180 = pure backspin), judged against the release velocity.
    spin_efficiency : float
        Active-spin fraction |ω⊥|/|ω| in [0, 1]; the rest is gyro spin.
    pitch, hand : str or None
        The preset it came from (Statcast ``pitch_type``) and the pitcher's hand ("R"/"L").
    """

    spin_rpm: float
    spin_axis_deg: float
    spin_efficiency: float = 1.0
    pitch: str | None = None
    hand: str | None = None

    @property
    def gyro_deg(self) -> float:
        """Gyro angle acos(efficiency) [deg]."""
        return math.degrees(math.acos(self.spin_efficiency))


def resolve_spin_request(*, speed_mph: float | None, spin: ArrayLike | None, spin_rpm: float | None,
                         spin_axis_deg: float | None, spin_efficiency: float | None, pitch: str | None,
                         hand: str = "R") -> tuple[float, SpinRequest | None]:
    """(speed [mph], spin request) from :func:`plan`'s arguments: a preset's figures, overridden by explicit ones.

    ``pitch="FF"`` fills the speed, spin rate, axis (for ``hand``) and active spin of the
    preset (:func:`pitchbot.ball.pitch_types.pitch_type`); any of ``speed_mph``, ``spin_rpm``,
    ``spin_axis_deg``, ``spin_efficiency`` given explicitly wins.

    Raises
    ------
    PlanError
        No speed and no preset; an unknown preset or hand; a spin rate without an axis; a
        spin vector together with Savant figures; a value out of range.
    """
    from pitchbot.ball.pitch_types import HANDS, pitch_type
    from pitchbot.config import ConfigError

    savant = (spin_rpm, spin_axis_deg, spin_efficiency)
    if spin is not None and (pitch is not None or any(x is not None for x in savant)):
        raise PlanError("give the spin either as a vector (spin=) or in Savant's terms (spin_rpm=, spin_axis_deg=, "
                        "spin_efficiency=, pitch=), not both")
    if hand not in HANDS:
        raise PlanError(f"hand (the pitcher's, Savant's p_throws) must be 'R' or 'L', got {hand!r}")
    if pitch is not None:
        try:
            preset = pitch_type(pitch).savant(hand)
        except ConfigError as exc:
            raise PlanError(str(exc)) from None
        speed_mph = preset["release_speed"] if speed_mph is None else speed_mph
        spin_rpm = preset["release_spin_rate"] if spin_rpm is None else spin_rpm
        spin_axis_deg = preset["spin_axis"] if spin_axis_deg is None else spin_axis_deg
        spin_efficiency = preset["spin_efficiency"] if spin_efficiency is None else spin_efficiency
    if speed_mph is None:
        raise PlanError("no speed: give speed_mph (80-100 mph), or a pitch type (pitch='FF') whose typical speed "
                        "is used")
    if spin_rpm is None:
        if spin_axis_deg is not None or spin_efficiency is not None:
            raise PlanError("spin_axis_deg / spin_efficiency need spin_rpm too (the total spin rate [rpm])")
        return float(speed_mph), None
    if spin_axis_deg is None:
        raise PlanError(f"spin_rpm={spin_rpm!r} needs spin_axis_deg too (Savant's spin axis: 180 = pure backspin, "
                        "about 210 for a right-hander's four-seamer)")
    for name, value in (("spin_rpm", spin_rpm), ("spin_axis_deg", spin_axis_deg)):
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise PlanError(f"{name} must be a finite number, got {value!r}")
    if spin_rpm < 0:
        raise PlanError(f"spin_rpm must be >= 0, got {spin_rpm!r}; reverse the spin by adding 180 to spin_axis_deg")
    eff = 1.0 if spin_efficiency is None else spin_efficiency
    if not isinstance(eff, (int, float)) or not 0.0 <= eff <= 1.0:
        raise PlanError(f"spin_efficiency (the active-spin fraction) must be in [0, 1], got {spin_efficiency!r}")
    return float(speed_mph), SpinRequest(float(spin_rpm), float(spin_axis_deg) % 360.0, float(eff), pitch,
                                         hand if pitch is not None else None)


def plan(arm: Arm, *, batter: Batter, target: int | str | tuple[float, float], speed_mph: float | None = None,
         spin: ArrayLike | None = None, spin_rpm: float | None = None, spin_axis_deg: float | None = None,
         spin_efficiency: float | None = None, pitch: str | None = None, hand: str = "R",
         env: Environment | None = None, ball: Ball | None = None,
         allow_outside_requirements: bool = False, options: PlanOptions | None = None,
         warm_start: Plan | None = None, release_q: ArrayLike | None = None) -> Plan:
    """Plan a pitch: a whole arm motion that releases the ball at ``speed_mph`` onto ``target``.

    Parameters
    ----------
    arm : pitchbot.Arm
        The design.
    batter : pitchbot.Batter
        Whose zone the target is in.
    target : int, str or (float, float)
        A zone number (1–9, 11–14), a named location ("low and away"), or
        (plate_x, plate_z) [m] at the front of the plate.
    speed_mph : float, optional
        Release speed [mph] (Statcast ``release_speed``); 80–100 mph unless
        ``allow_outside_requirements``. Default: the ``pitch`` preset's typical speed.
    spin : array_like, shape (3,), optional
        A fixed ball spin [rad/s, Statcast frame], flown as given. By default the ball leaves
        with the end effector's angular velocity J_O(q_r)·q̇_r.
    spin_rpm, spin_axis_deg, spin_efficiency : float, optional
        The spin to leave with, in Savant's terms: total rate [rpm], spin axis [deg, Savant]
        and active-spin fraction (default 1). The ball's spin is the hand's angular velocity
        plus the design's spin device's (``[spin_device]``,
        :func:`pitchbot.planning.release_spin.device_setting`), set so that their sum is the
        request at the release velocity; the aim flies that spin.
    pitch : str, optional
        A pitch-type preset (Statcast code "FF", "SI", "FC", "SL", "ST", "CU", "CH", "FS";
        :func:`pitchbot.pitch_types`): its typical speed, spin rate, axis and active spin,
        each overridden by the argument given explicitly.
    hand : {"R", "L"}
        The pitcher's hand whose preset axis is used (default "R").
    env, ball : pitchbot.Environment, pitchbot.Ball, optional
        Air and ball (defaults: standard conditions, an official ball).
    allow_outside_requirements : bool
        Plan speeds or targets outside the requirements instead of refusing them.
    options : PlanOptions, optional
    warm_start : Plan, optional
        A neighbouring plan to start from (much faster for sweeps over targets or speeds).
    release_q : array_like, shape (3,), optional
        Release from exactly this joint configuration [rad] (e.g. to reproduce a pitch's
        release point) instead of choosing among the feasible family.

    Returns
    -------
    Plan
        It records ``arm`` (as ``design_toml``), ``batter``, ``ball`` and ``env``, so a saved
        plan is viewed, thrown and Monte-Carlo'd in the same setting.

    Raises
    ------
    PlanError
        Speed or target outside the requirements, unreachable target, bad input.
    PlanInfeasible
        No motion found within the limits: names the limit, joint and excess, and a fix.
    SpinInfeasible
        The spin is beyond the design's spin device at every release tried, or the design
        has no device and the hand's own spin is not the one asked for.
    """
    from pitchbot.field.geometry import PLATE_FRONT_Y
    from pitchbot.field.targets import check_target, target_point

    options = options or PlanOptions()
    ball = ball if ball is not None else Ball.default()
    env = env if env is not None else Environment()
    asked_speed = speed_mph
    speed_mph, spin_request = resolve_spin_request(speed_mph=speed_mph, spin=spin, spin_rpm=spin_rpm,
                                                   spin_axis_deg=spin_axis_deg, spin_efficiency=spin_efficiency,
                                                   pitch=pitch, hand=hand)
    try:
        speed = check_speed(speed_mph, allow_outside_requirements=allow_outside_requirements)
    except PlanError as exc:
        if asked_speed is not None or pitch is None:
            raise
        lo, hi = SPEED_REQUIREMENT_MPH
        near = min(max(speed_mph, lo), hi)
        raise PlanError(f"the {pitch} preset's typical {speed_mph:.1f} mph is outside the requirement {lo:g}–{hi:g} "
                        f"mph; give speed_mph={near:g} (CLI: --speed {near:g}), or allow_outside_requirements=True "
                        "(CLI: --outside-requirements) to plan it at its own speed") from exc
    plate_x, plate_z = target_point(batter, target)
    if not allow_outside_requirements:
        check_target(batter, (plate_x, plate_z))
    target3 = np.array([plate_x, PLATE_FRONT_Y, plate_z])
    spin_arr = None if spin is None else np.asarray(spin, dtype=float)

    if release_q is not None:
        q_fixed = np.asarray(release_q, dtype=float)
        if q_fixed.shape != (3,) or not np.all(np.isfinite(q_fixed)):
            raise PlanError(f"release_q must be 3 finite joint angles [rad], got {release_q!r}")
        if np.any(q_fixed < np.asarray(arm.q_min)) or np.any(q_fixed > np.asarray(arm.q_max)):
            raise PlanError(f"release_q {q_fixed.round(4).tolist()} rad is outside the joint limits "
                            f"{np.asarray(arm.q_min).round(4).tolist()}..{np.asarray(arm.q_max).round(4).tolist()}")
        first: list[FloatArray] = [q_fixed]
    else:
        first = [np.asarray(arm.release_q, dtype=float)]
    guess = None
    if warm_start is not None and release_q is None:
        first.insert(0, warm_start.release.q)
        guess = warm_start.extras.get("guess")

    def more() -> Iterator[FloatArray]:
        # the ranked grid only when the first poses fail (most plans need none of it)
        if release_q is None:
            yield from _release_candidates(arm, target3, speed, options)

    candidates = itertools.islice(itertools.chain(first, more()), options.candidates)
    ocp = ocp_for(arm, options)
    # Report the limit closest to being met among the releases that the motors' speed allows
    # (the most actionable fix); only if no release is fast enough, the speed limit of the
    # closest one.
    speed_failure: tuple[float, tuple[str, int, float, float, str, str]] | None = None
    motion_failure: tuple[float, tuple[str, int, float, float, str, str]] | None = None
    tried: list[str] = []
    spin_failure: SpinDeviceLimit | None = None
    solver_stop: str | None = None  # IPOPT's status when its cap, not a limit, ended every try
    for k, q_r in enumerate(candidates):
        try:
            release = _release_for(arm, np.asarray(q_r, dtype=float), target3, speed, spin_arr, ball, env,
                                   spin_request)
        except SpinDeviceLimit as exc:  # this release's hand spin leaves the device too much to do
            spin_failure = spin_failure or exc
            tried.append(f"the spin device ({exc})")
            continue
        speed_ratio = np.abs(release.dq) / np.asarray(arm.dq_max)
        if np.any(speed_ratio > 1.0 - options.margin):
            j = int(np.argmax(speed_ratio))
            failure = (arm.dq_max_limit[j], j + 1, float(abs(release.dq[j])),
                       float((1.0 - options.margin) * arm.dq_max[j]), "rad/s at the joint (with the planning margin)",
                       _FIXES[arm.dq_max_limit[j]])
            if speed_failure is None or speed_ratio[j] < speed_failure[0]:
                speed_failure = (float(speed_ratio[j]), failure)
            continue
        timing = _timing_rows(arm, release)
        sol = ocp.solve(release.q, release.dq, timing, guess=guess if k == 0 else None)
        if sol.status in SOLVER_CAPS:
            # IPOPT ran out of time or iterations, not into a limit: go on from where it stopped, once
            sol = ocp.solve(release.q, release.dq, timing, guess=sol.guess)
        traj = PiecewiseQuintic(sol.breaks, sol.coefficients)
        samples = _sample(arm, traj, float(sol.durations[0]), options.sample_rate, release.setting)
        found = _worst_violation(arm, *samples[1:4], samples[5], options)
        if found is None and sol.success and release.setting is not None:
            try:  # the device motor through the pitch: its peak envelope (the heat is reported)
                _device_duty(arm, samples, float(sol.durations[0]), release.setting, heat=False)
            except SpinDeviceLimit as exc:
                spin_failure = spin_failure or exc
                tried.append(f"the spin device ({exc})")
                continue
        if found is None and sol.success:
            return _build_plan(arm, batter, target, speed_mph, spin_arr, ball, env, options, release, timing,
                               sol, samples, spin_request)
        # None here: IPOPT stopped short of a feasible point on its own grid
        failure = found if found is not None else _worst_knot_violation(arm, ocp, sol, options)
        ratio = failure[2] / failure[3] if failure[3] > 0 else math.inf
        if found is None and ratio <= 1.0 and sol.status in SOLVER_CAPS:
            # no limit is exceeded: the solver's cap stopped it, which says nothing about the design
            solver_stop = solver_stop or sol.status
            tried.append(f"the motion solver stopped short ({sol.status})")
            continue
        tried.append(f"joint {failure[1]} {failure[0]} ({ratio:.2f}× the limit)" if math.isfinite(ratio)
                     else f"joint {failure[1]} {failure[0]}")
        if motion_failure is None or ratio < motion_failure[0]:
            motion_failure = (ratio, failure)
    if motion_failure is not None:
        primary = f"joint {motion_failure[1][1]} {motion_failure[1][0]}"
        others = tuple(dict.fromkeys(t for t in tried if not t.startswith(primary + " (")))
        raise PlanInfeasible(*motion_failure[1], others=others)
    if speed_failure is not None:
        raise PlanInfeasible(*speed_failure[1])
    if solver_stop is not None:
        raise SolverStopped(solver_stop, others=tuple(dict.fromkeys(tried)))
    assert spin_failure is not None
    raise SpinInfeasible(f"infeasible spin: {spin_failure}")


def _worst_knot_violation(arm: Arm, ocp: ThrowOCP, sol: MotionSolution, options: PlanOptions
                          ) -> tuple[str, int, float, float, str, str]:
    """Name the limit IPOPT could not meet, from its (infeasible) solution's knots."""
    traj = PiecewiseQuintic(sol.breaks, sol.coefficients)
    t = sol.breaks
    q, dq, ddq = traj(t)
    held = t <= sol.durations[0]
    tau = np.where(held[:, None], arm.inverse_dynamics(q, dq, ddq, with_ball=True),
                   arm.inverse_dynamics(q, dq, ddq, with_ball=False))
    ratio = np.max(np.abs(tau) / ocp.tau_limit, axis=0)
    j = int(np.argmax(ratio))
    # the envelope as the knots were planned: torque τ/(k_r·η) against (1 − margin)·the curve
    tau_m = tau / (arm.gear_ratio * arm.efficiency)
    ratio_env, avail = _envelope_ratio(arm, dq, tau_m)
    ratio_env = ratio_env / (1.0 - options.margin)
    k, je = np.unravel_index(int(np.argmax(ratio_env)), ratio_env.shape)
    if ratio_env[k, je] > ratio[j] * (1.0 + 1e-9):
        return _envelope_failure(arm, int(je), float(dq[k, je] * arm.gear_ratio[je]), float(tau_m[k, je]),
                                 float((1 - options.margin) * avail[k, je]), " with the planning margin")
    need = float(np.max(np.abs(tau[:, j])) / (arm.gear_ratio[j] * arm.efficiency[j]))
    return ("motor torque", j + 1, need, float((1 - options.margin) * arm.torque_peak_motor[j]),
            "N·m at the motor (with the planning margin)",
            (f"a motor with ≥ {need:.3g} N·m peak, a gear ratio of about "
            f"{arm.gear_ratio[j] * ratio[j]:.3g} instead of {arm.gear_ratio[j]:.3g} (if the motor speed "
            "allows), lighter links, or a slower pitch"))


@dataclass(frozen=True)
class _Samples:
    """The sampled arrays the drive reports read (a plan before it is built)."""

    t: FloatArray
    dq: FloatArray
    tau: FloatArray


def _build_plan(arm: Arm, batter: Batter, target: int | str | tuple[float, float], speed_mph: float,
                spin: FloatArray | None, ball: Ball, env: Environment, options: PlanOptions, release: _Release,
                timing_rows: tuple[FloatArray, FloatArray], sol: MotionSolution, samples: tuple[FloatArray, ...],
                spin_request: SpinRequest | None = None) -> Plan:
    from pitchbot.ball.flight import fly

    t, q, dq, ddq, tau, tau_m = samples
    ddq_r = np.asarray(sol.ddq_release)
    flight = fly(release.position, release.velocity, release.spin, ball=ball, env=env)
    summary = flight.summary(batter=batter)
    # what the hand's spin does: the same release without spin, compared at the plate
    spinless = fly(release.position, release.velocity, np.zeros(3), ball=ball, env=env)
    spin_effect = [(flight.plate_x - spinless.plate_x) / IN, (flight.plate_z - spinless.plate_z) / IN]
    A, b = timing_rows
    timing = (A @ ddq_r + b) / (IN * 1000.0)
    rot = arm.base_transform[:3, :3]
    joint_speed = release.s_vel @ rot @ arm.jacobian(release.q)[:3] / IN  # in per rad/s, (2, 3)
    rel = ReleaseState(t=float(sol.durations[0]), q=release.q, dq=release.dq, ddq=ddq_r,
                       position=release.position, velocity=release.velocity, spin=release.spin)
    request = {
        "batter": batter.name,
        "target": target if isinstance(target, (int, str)) else [float(x) for x in target],
        "speed_mph": float(speed_mph),
        "spin": "end effector" if spin is None else spin.tolist(),
        "options": asdict(options),
    }
    if spin_request is not None:  # what was asked, in Savant's terms (a preset's figures filled in)
        request.update({"spin": "device" if release.setting is not None else "end effector",
                        **asdict(spin_request)})
    drive, duty = _drive_reports(arm, _Samples(t, dq, tau))
    return Plan(
        drive=drive, duty=duty, request=request, release=rel, t=t, q=q, dq=dq, ddq=ddq, tau=tau, tau_motor=tau_m,
        breaks=sol.breaks, coefficients=sol.coefficients, durations=np.asarray(sol.durations),
        summary=summary, margins=_margins(arm, q, dq, ddq, tau_m),
        requirements=drive_requirements(arm, t, dq, tau, tau_m),
        sensitivities={
            "timing_in_per_ms": timing.tolist(),
            "timing_in_per_ms_total": float(np.linalg.norm(timing)),
            "joint_speed_in_per_radps": joint_speed.tolist(),
            "spin_effect_in": spin_effect,
        },
        design_toml=arm.to_toml(),
        extras={"guess": sol.guess.tolist(), "solver_status": sol.status},
        batter=batter, ball=ball, env=env,
        spin=_spin_record(arm, release, spin, spin_request, samples, rel.t, duty.get("sustained_pitches_per_minute")),
    )


def _device_duty(arm: Arm, samples: tuple[FloatArray, ...], t_release: float, setting: SpinSetting,
                 pitches_per_minute: float | None = None, *, heat: bool = True) -> dict[str, Any]:
    """The device motor over the sampled motion (:func:`pitchbot.arm.spin_device.duty`; raises SpinDeviceLimit)."""
    from pitchbot.arm import spin_device as sd

    t, q, dq, ddq = samples[:4]
    return sd.duty(arm, t, q, dq, ddq, t <= t_release, setting, pitches_per_minute, heat=heat)


def _spin_record(arm: Arm, release: _Release, spin: FloatArray | None, request: SpinRequest | None,
                 samples: tuple[FloatArray, ...], t_release: float, pitches_per_minute: float | None
                 ) -> dict[str, Any]:
    """:attr:`Plan.spin`: the spin's source, its parts at release, and what the device must do.

    The device's setup before the motion (from rest): spin-up at the motor's peak envelope
    (:func:`pitchbot.arm.spin_device.spin_up`) and the gimbal from zero, |θ|/tilt_rate and
    |γ|/gyro_rate at once. Its reaction on the arm, the gyroscopic J_Oᵀ·(ω_hand × H) of
    :func:`pitchbot.arm.spin_device.reaction_joint_torque`, is in the planned torques
    (``_sample``); its peak per joint over the samples with the ball in the hand is reported.
    ``motor``: the device motor's duty (:func:`pitchbot.arm.spin_device.duty`) at the
    joints' sustained pitch rate ``pitches_per_minute``.
    """
    t, q, dq = samples[:3]
    held = t <= t_release
    from pitchbot.arm import spin_device as sd
    from pitchbot.ball.statcast import savant_spin

    rpm, axis, eff = (float(x) for x in savant_spin(release.spin, release.velocity))
    hand = sd.hand_angular_velocity(arm, release.q, release.dq)
    out: dict[str, Any] = {
        "source": "given" if spin is not None else ("device" if release.setting is not None else "hand"),
        "hand": hand.tolist(), "device": (release.spin - hand).tolist() if spin is None else [0.0, 0.0, 0.0],
        "release_spin_rate": rpm, "spin_axis": axis if rpm > 0 else math.nan,
        "spin_efficiency": eff if rpm > 0 else math.nan, "setting": None, "typical": None,
    }
    s = release.setting
    if s is not None:
        dev = arm.spin_device
        assert dev is not None
        tau = sd.reaction_joint_torque(arm, q[held], dq[held], s)
        out.update({
            "setting": {"rate": s.rate, "tilt": s.tilt, "gyro": s.gyro},
            "device_rpm": s.rpm, "device_limit_rpm": dev.spin_limit / RPM,
            "spin_up_s": sd.spin_up(dev, abs(s.rate)).time,
            "gimbal_s": max(abs(s.tilt) / dev.tilt_rate, abs(s.gyro) / dev.gyro_rate),
            "reaction_joint_torque_nm": np.max(np.abs(tau), axis=0).tolist(),
            "motor": _device_duty(arm, samples, t_release, s, pitches_per_minute),
        })
    if request is not None and request.pitch is not None:
        from pitchbot.ball.pitch_types import pitch_type

        out["typical"] = {"pitch": request.pitch, "hand": request.hand,
                          **pitch_type(request.pitch).savant(request.hand or "R")}
    return out
