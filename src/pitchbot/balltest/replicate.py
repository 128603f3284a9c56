"""Replicate a pitch seen in a game: from a Statcast row to the robot's throw, and what it cannot copy.

A Savant row gives the release point (``release_pos_x``, ``release_pos_z`` and
``release_extension``: y = 60.5 ft − extension), the release speed, the 9-parameter fit
(``vx0 … az`` at y = 50 ft), the plate location and the spin (rate and 2-D axis).
:func:`replication_target` turns it into SI targets; :func:`replicate` finds the closest
throw this arm can make and, when :mod:`pitchbot.planning.planner` is available, plans the whole
motion for it.

What a 3-DOF arm reproduces, and what it cannot
------------------------------------------------
- **Release speed and plate location: yes.** The release velocity's direction is aimed
  (:func:`pitchbot.ball.aim.aim`) from the release point actually used so that the ball crosses
  the front of the plate at the row's (plate_x, plate_z) at the row's release speed, with the
  spin the robot actually gives the ball.
- **Release point and extension: only inside the workspace.** The tip (where the ball
  leaves) reaches the shell |a2 − a3| ≤ |p − p_shoulder| ≤ a2 + a3 around joint 2, within the
  joint limits. A release outside it is replaced by the closest reachable point (radial
  projection onto the shell, then pulled toward the shoulder until inverse kinematics finds a
  solution inside the joint limits); the offset is reported, and with it the change in flight
  time (what a batter perceives as "extension").
- **Spin: no.** Without a spin device the ball leaves with the end effector's angular
  velocity ω = J_O(q)·q̇ (Siciliano et al. §3.1: J_O's columns are z0, z1, z1 for this arm),
  so ω = q̇1·z0 + (q̇2 + q̇3)·z1: its axis lies in the plane of z0 (vertical) and z1
  (horizontal, across the arm's plane), and its rate is tied to the throwing speed (tens of
  rad/s, a few hundred rpm, against 2000+ rpm for a fastball). The movement (pfx) therefore
  differs; the report gives both. **With a spin device** (a design's ``[spin_device]``) the
  default ``spin="auto"`` copies the row's spin rate and axis: the planner sets the device so
  that the hand's spin plus the device's is the row's ``release_spin_rate`` and ``spin_axis``
  at the aimed release (``plan(..., spin_rpm=, spin_axis_deg=, spin_efficiency=)``). The
  movement (pfx) and the approach angles still differ from the row's, because the release
  height and extension do (the report says by how much): the same spin over a different
  flight moves the ball differently. ``spin="statcast"`` on a design without a device flies
  the row's spin vector as given (a hypothetical device).
- **Spin axis in 3-D: not in the data.** Savant's ``spin_axis`` is 2-D (in the plane
  perpendicular to the release velocity); the gyro component is unknown, and taken as 0
  (100 % spin efficiency) unless ``gyro_angle`` is given.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pitchbot.ball.ball import Ball
from pitchbot.ball.environment import Environment
from pitchbot.ball.statcast import NineParameterFit, savant_spin, spin_vector, statcast_columns
from pitchbot.balltest.tracking import StatcastPitch, ValidationReport, read_statcast
from pitchbot.field.geometry import PLATE_FRONT_Y, RUBBER_Y, STATCAST_FIT_Y
from pitchbot.units import DEG, FT, IN, MPH, RPM

__all__ = ["Replication", "ReplicationError", "ReplicationSet", "ReplicationTarget", "approach_angles",
           "closest_feasible_release",
           "parse_row", "read_statcast_row", "replicate", "replicate_rows", "replication_target", "robot_spin"]

Array = NDArray[np.float64]
#: Savant columns that say which pitch a row is (echoed by the report when present).
CONTEXT_COLUMNS = ("pitch_type", "pitcher", "player_name", "game_date")


class ReplicationError(ValueError):
    """The pitch cannot be replicated by this arm (names why and what would help)."""


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class ReplicationTarget:
    """What a Statcast row asks for, in SI (Statcast frame).

    Attributes
    ----------
    row : int
        The row's line number in its file.
    release_point : ndarray, shape (3,)
        [m]: (release_pos_x, 60.5 ft − release_extension, release_pos_z).
    release_speed : float
        [m/s].
    release_velocity : ndarray, shape (3,)
        The 9-parameter fit extrapolated to the release plane [m/s] (its direction is a guess
        that :func:`replicate` replaces by aiming).
    plate_x, plate_z : float
        [m] at the front of the plate.
    spin : ndarray, shape (3,)
        Spin vector [rad/s] from rate and Savant axis judged against ``release_velocity``.
    spin_rate, spin_axis : float
        [rad/s], [rad].
    pfx_x, pfx_z : float
        Movement [m] (NaN if the row has none).
    index : int
        The row's 1-based position among the data rows (what ``--index`` counts).
    context : dict
        Which pitch it was, when the row says: ``pitch_type``, ``pitcher``, ``player_name``,
        ``game_date`` (Savant's values).
    """

    row: int
    release_point: Array
    release_speed: float
    release_velocity: Array
    plate_x: float
    plate_z: float
    spin: Array
    spin_rate: float
    spin_axis: float
    pfx_x: float
    pfx_z: float
    index: int = 0
    context: dict[str, Any] = field(default_factory=dict)
    v50: Array = field(default_factory=lambda: np.full(3, np.nan))
    a50: Array = field(default_factory=lambda: np.full(3, np.nan))

    @property
    def extension(self) -> float:
        """Release extension in front of the rubber [m]."""
        return float(RUBBER_Y - self.release_point[1])


def replication_target(pitch: StatcastPitch | Mapping[str, Any], *, gyro_angle: float = 0.0) -> ReplicationTarget:
    """The robot's targets from one Statcast row (a :class:`~pitchbot.balltest.tracking.StatcastPitch` or a Savant dict).

    Parameters
    ----------
    pitch : StatcastPitch or mapping
        A validated row, or a dict with Savant's column names and units (validated here).
    gyro_angle : float
        Gyro angle [rad] assumed for the spin (Savant's axis is 2-D); 0 = 100 % efficiency.

    Raises
    ------
    ReplicationError
        The dict fails validation (the message is the validation report's).

    Examples
    --------
    >>> row = dict(release_speed=93.0, release_pos_x=-1.9, release_pos_z=5.8, release_extension=6.4,
    ...            vx0=6.1, vy0=-135.2, vz0=-5.9, ax=-9.8, ay=29.5, az=-14.2, plate_x=0.1, plate_z=2.6,
    ...            release_spin_rate=2300, spin_axis=210)
    >>> t = replication_target(row)
    >>> round(float(t.release_point[1]) / 0.3048, 2), round(t.release_speed / 0.44704, 1), round(t.extension / 0.3048, 2)
    (54.1, 93.0, 6.4)
    """
    if not isinstance(pitch, StatcastPitch):
        pitch = read_statcast_row(pitch)
    v_rel = pitch.release_velocity
    v_rel = v_rel / np.linalg.norm(v_rel) * pitch.release_speed
    w = spin_vector(pitch.spin_rate / RPM, pitch.spin_axis / DEG, v_rel, gyro_angle / DEG)
    return ReplicationTarget(row=pitch.row, release_point=pitch.release_pos.copy(), release_speed=pitch.release_speed,
                             release_velocity=v_rel, plate_x=pitch.plate_x, plate_z=pitch.plate_z, spin=w,
                             spin_rate=pitch.spin_rate, spin_axis=pitch.spin_axis, pfx_x=pitch.pfx_x,
                             pfx_z=pitch.pfx_z, index=pitch.index,
                             context={k: pitch.extra[k] for k in CONTEXT_COLUMNS if pitch.extra.get(k) is not None},
                             v50=np.asarray(pitch.v50, dtype=float), a50=np.asarray(pitch.a50, dtype=float))


def approach_angles(v50: Array, a50: Array) -> tuple[float, float]:
    """(VAA, HAA) [deg] at the front of the plate from a 9-parameter fit's velocity and acceleration at y = 50 ft.

    The usual definitions: VAA = −atan(v_z/v_y), HAA = −atan(v_x/v_y) with v = v50 + a50·τ at the
    τ where the fit reaches the plate (negative VAA: descending).
    """
    fit = NineParameterFit(0.0, np.array([0.0, STATCAST_FIT_Y, 0.0]), np.asarray(v50, dtype=float),
                           np.asarray(a50, dtype=float), 0.0)
    v = fit.v + fit.a * fit.tau_at_y(PLATE_FRONT_Y)
    return float(np.degrees(-np.arctan(v[2] / v[1]))), float(np.degrees(-np.arctan(v[0] / v[1])))


def read_statcast_row(row: Mapping[str, Any]) -> StatcastPitch:
    """Validate one Savant row — a dict or a pandas Series such as ``df.iloc[0]`` — raising with its report.

    See :func:`pitchbot.balltest.tracking.read_statcast`.
    """
    from pitchbot.balltest.tracking import TrackingError

    try:
        return read_statcast(rows=[row]).pitches[0]
    except TrackingError as exc:
        raise ReplicationError(str(exc)) from None


# ----------------------------------------------------------------------------------------------
# The arm side
# ----------------------------------------------------------------------------------------------
def _ik_best(arm: Any, p_base: Array) -> Array | None:
    try:
        q = arm.inverse_kinematics(p_base)
    except ValueError:
        return None
    return np.atleast_2d(q)


def _utilisation(arm: Any, q: Array, v: Array) -> Array:
    """Worst joint utilisation at release for Statcast-frame tip velocity v at configurations q (..., 3).

    max_i over |q̇_i|/q̇_max,i and |τ_m,i|/τ_peak,i, with q̇ = J_P⁻¹·v and τ the joint torque that
    the release state itself demands with q̈ = 0 (velocity-product and gravity terms, ball in hand;
    :meth:`pitchbot.Arm.inverse_dynamics`) taken to the motor shaft (:meth:`pitchbot.Arm.motor_torque`):
    the release criterion the planner ranks by. inf near singularities (σ_min(J_P) < 1e-3·reach).
    """
    q = np.asarray(q, dtype=float)
    jp = arm.jacobian(q)[..., :3, :]
    sigma = np.linalg.svd(jp, compute_uv=False)[..., -1]
    ok = sigma > 1e-3 * arm.reach
    v_base = np.broadcast_to(arm.vector_from_statcast(v), q.shape)
    jp_safe = np.where(ok[..., None, None], jp, np.eye(3))
    dq = np.linalg.solve(jp_safe, v_base[..., None])[..., 0]
    speed = np.max(np.abs(dq) / np.asarray(arm.dq_max, dtype=float), axis=-1)
    tau = arm.inverse_dynamics(q, dq, np.zeros_like(dq), with_ball=True)
    torque = np.max(np.abs(arm.motor_torque(tau, dq)) / np.asarray(arm.torque_peak_motor, dtype=float), axis=-1)
    return np.where(ok, np.maximum(speed, torque), np.inf)


def closest_feasible_release(arm: Any, p: Array, v: Array, *, margin: float = 0.97) -> tuple[Array, Array]:
    """The release point nearest ``p`` from which the arm can throw velocity ``v`` within its limits.

    A grid over the joint ranges (25³ poses) picks the best start; SLSQP then minimises
    |p(q) − p|² subject to joint speeds and release motor torques within ``margin`` of their
    limits (:func:`_utilisation`; the velocity direction held fixed over the few centimetres
    this moves) and the joint limits.

    Parameters
    ----------
    arm : pitchbot.Arm
    p : ndarray, shape (3,)
        Requested release point [m], Statcast frame.
    v : ndarray, shape (3,)
        Release velocity [m/s], Statcast frame.
    margin : float
        Largest allowed fraction of each joint-speed and motor-torque limit.

    Returns
    -------
    point : ndarray, shape (3,)
        The release point [m], Statcast frame.
    q : ndarray, shape (3,)
        The arm's joint angles there [rad].

    Raises
    ------
    ReplicationError
        No pose within the joint limits can throw ``v``.
    """
    from scipy.optimize import minimize

    lo, hi = np.asarray(arm.q_min, dtype=float), np.asarray(arm.q_max, dtype=float)
    grid = np.stack(np.meshgrid(*(np.linspace(lo[i], hi[i], 25) for i in range(3)), indexing="ij"), -1).reshape(-1, 3)
    tips = arm.to_statcast(arm.forward_kinematics(grid))
    util = _utilisation(arm, grid, v)
    good = (util <= margin) & (tips[:, 2] > 0.5) & (tips[:, 1] < arm.base_transform[1, 3])
    if not good.any():
        raise ReplicationError(f"this arm cannot throw {np.linalg.norm(v) / MPH:.1f} mph in that direction from any "
                               "pose within its joint limits: its joint speed or torque limits are too low")
    d2 = np.sum((tips - p) ** 2, axis=1)
    q0 = grid[np.argmin(np.where(good, d2, np.inf))]
    res = minimize(lambda q: float(np.sum((arm.to_statcast(arm.forward_kinematics(q)) - p) ** 2)), q0,
                   method="SLSQP", bounds=list(zip(lo, hi)),
                   constraints=[{"type": "ineq", "fun": lambda q: margin - float(_utilisation(arm, q, v))}],
                   options={"maxiter": 200, "ftol": 1e-12})
    q = res.x if (res.success and float(_utilisation(arm, res.x, v)) <= margin * (1 + 1e-6)) else q0
    return arm.to_statcast(arm.forward_kinematics(q)), q


def robot_spin(arm: Any, q: Array, v: Array) -> tuple[Array, Array]:
    """The spin an arm without a spin device gives the ball: ω = J_O(q)·q̇ for tip velocity ``v``.

    Parameters
    ----------
    arm : pitchbot.Arm
    q : ndarray, shape (3,)
        Joint angles at release [rad].
    v : ndarray, shape (3,)
        Release velocity [m/s], Statcast frame.

    Returns
    -------
    spin : ndarray, shape (3,)
        [rad/s], Statcast frame (Siciliano et al. §3.1: the angular rows of the geometric Jacobian).
    dq : ndarray, shape (3,)
        The joint rates q̇ = J_P⁻¹·v [rad/s].
    """
    v_base = arm.vector_from_statcast(v)
    dq = arm.joint_velocity(q, v_base)
    w_base = arm.jacobian(q)[3:] @ dq
    return arm.vector_to_statcast(w_base), dq


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class Replication:
    """The robot's closest replication of a Statcast pitch (:func:`replicate`).

    Attributes
    ----------
    target : ReplicationTarget
    reachable : bool
        The requested release point is inside the workspace and joint limits.
    release_point : ndarray, shape (3,)
        Release point used [m] (the requested one if reachable).
    q, dq : ndarray, shape (3,)
        Joint angles [rad] and rates [rad/s] at release (the IK branch with the most joint-speed margin).
    v0 : ndarray, shape (3,)
        Aimed release velocity [m/s], |v0| = the row's release speed.
    spin : ndarray, shape (3,)
        The ball's spin [rad/s]: J_O·q̇ (``spin_source == "robot"``) or the row's (``"statcast"``).
    spin_source : str
    predicted : dict
        Statcast columns of the throw (:func:`pitchbot.ball.statcast.statcast_columns`, Savant units),
        flown by the scalar DOP853 path.
    joint_speed_ok : bool
        Joint speeds and the release motor torques (velocity-product and gravity terms) within
        the design's limits at release (:func:`_utilisation` ≤ 1); the planner checks the whole motion.
    plan : Any
        The :class:`pitchbot.planning.planner.Plan` (None if not planned).
    plan_error : str or None
        Why planning failed or was skipped.
    notes : tuple of str
        What the arm cannot reproduce and the closest it does.
    """

    target: ReplicationTarget
    reachable: bool
    release_point: Array
    q: Array
    dq: Array
    v0: Array
    spin: Array
    spin_source: str
    predicted: dict[str, Any]
    joint_speed_ok: bool
    plan: Any = None
    plan_error: str | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def plate_error(self) -> Array:
        """Predicted minus requested (plate_x, plate_z) [m] of the aimed throw."""
        return np.array([self.predicted["plate_x"] * FT - self.target.plate_x,
                         self.predicted["plate_z"] * FT - self.target.plate_z])

    @property
    def plan_plate_error(self) -> Array | None:
        """The planned motion's predicted minus requested (plate_x, plate_z) [m] (None without a plan)."""
        if self.plan is None:
            return None
        s = self.plan.summary
        return np.array([s["plate_x"] * FT - self.target.plate_x, s["plate_z"] * FT - self.target.plate_z])

    @property
    def release_offset(self) -> Array:
        """Release point used minus requested [m]."""
        return self.release_point - self.target.release_point

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON): ``requested`` and ``predicted`` in Statcast's columns and Savant's units
        (mph, ft, rpm, deg; ``plate_speed`` mph, ``flight_time`` s); every other key ends in its unit.

        ``row`` is the 1-based data row (what ``--index`` counts), ``line`` its line in the file.
        """
        t = self.target
        out: dict[str, Any] = {
            "row": t.index, "line": t.row, **t.context,
            "requested": {"release_pos_x": t.release_point[0] / FT, "release_extension": t.extension / FT,
                          "release_pos_z": t.release_point[2] / FT, "release_speed": t.release_speed / MPH,
                          "plate_x": t.plate_x / FT, "plate_z": t.plate_z / FT,
                          "release_spin_rate": t.spin_rate / RPM, "spin_axis": t.spin_axis / DEG,
                          "pfx_x": t.pfx_x / FT, "pfx_z": t.pfx_z / FT},
            "reachable": self.reachable, "release_offset_in": (self.release_offset / IN).tolist(),
            "q_rad": self.q.tolist(), "dq_rad_s": self.dq.tolist(), "v0_m_s": self.v0.tolist(),
            "spin_rad_s": self.spin.tolist(),
            "spin_source": self.spin_source, "joint_speed_ok": self.joint_speed_ok,
            "predicted": self.predicted, "plate_error_in": (self.plate_error / IN).tolist(),
            "notes": list(self.notes), "planned": self.plan is not None, "plan_error": self.plan_error,
        }
        if np.all(np.isfinite(t.v50)):
            p = self.predicted
            robot = approach_angles(np.array([p["vx0"], p["vy0"], p["vz0"]]) * FT,
                                    np.array([p["ax"], p["ay"], p["az"]]) * FT)
            out["approach_deg"] = {"robot": {"vaa": robot[0], "haa": robot[1]},
                                   "row": dict(zip(("vaa", "haa"), approach_angles(t.v50, t.a50), strict=True))}
        e = self.plan_plate_error
        if self.plan is not None and e is not None:
            out["plan_plate_error_in"] = (e / IN).tolist()
            out["plan_release_point_m"] = np.asarray(self.plan.release.position).tolist()
            out["planned_pitch"] = {k: self.plan.summary[k] for k in (
                "release_speed", "release_spin_rate", "spin_axis", "spin_efficiency", "pfx_x", "pfx_z")}
        return out


def replicate(pitch: StatcastPitch | Mapping[str, Any], arm: Any = None, *, ball: Ball | None = None,
              env: Environment | None = None, batter: Any = None, spin: str = "auto", gyro_angle: float = 0.0,
              use_planner: bool = True, allow_outside_requirements: bool = False,
              planner_options: Any = None) -> Replication:
    """The robot's closest replication of a Statcast pitch (module docstring for what is reproduced).

    Parameters
    ----------
    pitch : StatcastPitch or mapping
        One Savant row.
    arm : pitchbot.Arm, optional
        The design (default :meth:`pitchbot.Arm.default`).
    ball, env : optional
        Default: official ball, standard conditions.
    batter : pitchbot.Batter, optional
        For the planner's zone checks (default :meth:`pitchbot.Batter.default`).
    spin : {"auto", "robot", "statcast"}
        "robot": the ball leaves with J_O·q̇ (no spin device). "statcast": the row's spin —
        the design's spin device sets it (the planner refuses what it cannot reach), or, on a
        design without one, the row's spin vector flown as given. "auto" (default):
        "statcast" if the design has a spin device, else "robot".
    gyro_angle : float
        Assumed gyro angle of the row's spin [rad].
    use_planner : bool
        Also plan the whole motion with :func:`pitchbot.planning.planner.plan` when that module exists.
    allow_outside_requirements : bool
        Passed to the planner (the robot's requirement is 80–100 mph; game pitches go outside it).
    planner_options : pitchbot.planning.planner.PlanOptions, optional

    Returns
    -------
    Replication

    Raises
    ------
    ReplicationError
        Bad row, no reachable release point, or the pitch cannot reach the plate at that speed.
    """
    from pitchbot.ball.aim import AimError, aim

    if spin not in ("auto", "robot", "statcast"):
        raise ReplicationError(f"spin must be 'auto', 'robot' (J_O·q̇) or 'statcast' (a spin device), got {spin!r}")
    if arm is None:
        from pitchbot.arm.design import Arm

        arm = Arm.default()
    device = getattr(arm, "spin_device", None) is not None
    if spin == "auto":
        spin = "statcast" if device else "robot"
    ball = ball or Ball.default()
    env = env or Environment.standard()
    target = replication_target(pitch, gyro_angle=gyro_angle)
    plate = (target.plate_x, target.plate_z)

    def aimed(point: Array, q_all: Array) -> tuple[float, Array, Array, Array, Array]:
        best = None
        for q in q_all:
            def spin_of(v: Array, q: Array = q) -> Array:
                if spin == "robot":
                    return robot_spin(arm, q, v)[0]
                if device:   # the device completes the hand's spin to the row's rate and axis at v
                    return np.asarray(spin_vector(target.spin_rate / RPM, target.spin_axis / DEG, v,
                                                  gyro_angle / DEG), dtype=float)
                return target.spin
            try:
                v0 = aim(point, plate, target.release_speed, spin_of, ball=ball, env=env)
            except AimError as exc:
                raise ReplicationError(f"row {target.row}: {exc}") from None
            ratio = float(_utilisation(arm, q, v0))
            w, dq = robot_spin(arm, q, v0) if np.isfinite(ratio) else (np.full(3, np.nan), np.full(3, np.nan))
            if best is None or ratio < best[0]:
                best = (ratio, q, dq, v0, w if spin == "robot" else spin_of(v0))
        assert best is not None
        return best

    q_req = _ik_best(arm, arm.from_statcast(target.release_point))
    reachable = q_req is not None
    candidate = aimed(target.release_point, q_req) if q_req is not None else None
    if candidate is not None and candidate[0] <= 1.0:
        release, (ratio, q, dq, v0, w) = target.release_point.copy(), candidate
    else:
        # the aimed direction from the new point differs a little from the row's: re-solve with it
        v_dir = target.release_velocity
        for _ in range(4):
            release, q_new = closest_feasible_release(arm, target.release_point, v_dir)
            ratio, q, dq, v0, w = aimed(release, q_new[None, :])
            if ratio <= 1.0:
                break
            v_dir = v0
    from pitchbot.ball.flight import fly

    flight = fly(release, v0, w, ball=ball, env=env)
    predicted = statcast_columns(flight)
    notes = []
    off = release - target.release_point
    if np.linalg.norm(off) > 0:
        why = ("out of reach" if candidate is None else
               f"reachable, but throwing from it needs {candidate[0]:.2f}× a joint speed or torque limit")
        notes.append(f"release point {why}: moved {np.linalg.norm(off) / IN:.1f} in to the closest point this "
                     f"arm can throw from "
                     f"(Δx {off[0] / IN:+.1f}, Δy {off[1] / IN:+.1f}, Δz {off[2] / IN:+.1f} in); extension "
                     f"{(RUBBER_Y - release[1]) / FT:.2f} ft instead of {target.extension / FT:.2f} ft")
    if spin == "robot":
        rpm, axis, eff = savant_spin(w, v0)
        notes.append(f"spin: the arm gives J_O·q̇ = {float(rpm):.0f} rpm @ {float(axis):.0f}° "
                     f"(efficiency {float(eff):.2f}) instead of {target.spin_rate / RPM:.0f} rpm @ "
                     f"{target.spin_axis / DEG:.0f}°; a spin device is needed to copy the movement")
    if spin == "statcast" and not device:
        notes.append("spin: the row's spin vector is flown as given; the design has no spin device to give it "
                     "(add a [spin_device] section: the default design's, pitchbot/data/default_arm.toml)")
    if np.isfinite(target.pfx_x):
        why = ""
        if spin == "statcast":
            dz = (release[2] - target.release_point[2]) / IN
            dext = (target.release_point[1] - release[1]) / IN
            why = (f": the spin is the row's, but the release is {dz:+.1f} in higher and its extension "
                   f"{dext:+.1f} in longer, so the flight and its movement differ")
        notes.append(f"movement differs by ({12 * (predicted['pfx_x'] - target.pfx_x / FT):+.1f}, "
                     f"{12 * (predicted['pfx_z'] - target.pfx_z / FT):+.1f}) in (pfx_x, pfx_z){why}")
    if np.all(np.isfinite(target.v50)):
        vaa, haa = approach_angles(np.array([predicted["vx0"], predicted["vy0"], predicted["vz0"]]) * FT,
                                   np.array([predicted["ax"], predicted["ay"], predicted["az"]]) * FT)
        row_vaa, row_haa = approach_angles(target.v50, target.a50)
        notes.append(f"approach angles differ by VAA {vaa - row_vaa:+.2f}°, HAA {haa - row_haa:+.2f}° "
                     f"(robot {vaa:.2f}°, {haa:.2f}°; row {row_vaa:.2f}°, {row_haa:.2f}°)")
    ok = ratio <= 1.0
    if not ok:
        notes.append(f"joint speed or torque at release is {ratio:.2f}× the limit even at the closest feasible point "
                     "(the aimed direction differs from the row's): the planner will have to move the release")
    plan_obj, plan_error = None, None
    if use_planner:
        spin_ask: Any = (None if spin == "robot" else
                         {"spin_rpm": target.spin_rate / RPM, "spin_axis_deg": target.spin_axis / DEG,
                          "spin_efficiency": float(np.cos(gyro_angle))} if device else w)
        plan_obj, plan_error = _plan(arm, target, batter, ball, env, spin_ask,
                                     allow_outside_requirements, planner_options, release_q=q)
        if plan_obj is None and plan_error is not None and "infeasible" in plan_error:
            # no whole motion reaches this release within the limits: let the planner choose the release
            first = plan_error
            plan_obj, plan_error = _plan(arm, target, batter, ball, env, spin_ask,
                                         allow_outside_requirements, planner_options)
            if plan_obj is not None:
                notes.append(f"no motion reaches the release point within the limits ({first}); the planner "
                             "released from its own choice instead")
    else:
        plan_error = "planning not requested"
    return Replication(target=target, reachable=reachable, release_point=release, q=q, dq=dq, v0=v0, spin=w,
                       spin_source=spin, predicted=predicted, joint_speed_ok=ok, plan=plan_obj,
                       plan_error=plan_error, notes=tuple(notes))


def _plan(arm: Any, target: ReplicationTarget, batter: Any, ball: Ball, env: Environment,
          spin: Array | dict[str, float] | None, allow: bool, options: Any, release_q: Array | None = None
          ) -> tuple[Any, str | None]:
    """Call the planner; (plan, None) or (None, why not). ``spin``: a vector, Savant keywords (a device), or None."""
    try:
        from pitchbot.planning import planner as planning
    except ImportError:
        return None, "pitchbot.planning.planner is not available in this installation"
    if batter is None:
        from pitchbot.field.batter import Batter

        batter = Batter.default()
    try:
        p = planning.plan(arm, batter=batter, target=(target.plate_x, target.plate_z),
                          speed_mph=target.release_speed / MPH, env=env, ball=ball,
                          **(spin if isinstance(spin, dict) else {"spin": spin}),
                          allow_outside_requirements=allow, options=options, release_q=release_q)
    except ValueError as exc:   # PlanError / PlanInfeasible are ValueErrors with the reason and the fix
        return None, str(exc)
    return p, None


def parse_row(text: str) -> dict[str, Any]:
    """``key=value,key=value`` (Savant column names and units) → a row dict for ``--row``.

    Examples
    --------
    >>> parse_row("release_speed=93.1, spin_axis=210, pitch_type=FF")
    {'release_speed': 93.1, 'spin_axis': 210.0, 'pitch_type': 'FF'}
    """
    out: dict[str, Any] = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise ReplicationError(f"--row: {item!r} is not key=value; write e.g. release_speed=93.1,plate_x=0.2")
        key, value = (s.strip() for s in item.split("=", 1))
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out


@dataclass(frozen=True, eq=False)
class ReplicationSet:
    """Replications of the rows of one Savant CSV (or of one typed row): :func:`replicate_rows`.

    Attributes
    ----------
    replications : tuple of Replication
        In the file's order.
    report : ValidationReport or None
        What the reader kept and skipped (None for a row given as ``key=value`` pairs).
    """

    replications: tuple[Replication, ...]
    report: ValidationReport | None = None

    def to_dataframe(self) -> Any:
        """One row per replication (pandas): ``row``, ``line``, the row's pitch type, pitcher and
        date when it has them, the predicted throw in Statcast's columns (Savant's units), the
        requested ones as ``requested_<column>``, then ``reachable``, ``plate_error_in_1/2``, ``notes``."""
        from pitchbot.io import dataframe, flat_record

        out = []
        for r in self.replications:
            d = r.to_dict()
            predicted, requested = d.pop("predicted"), d.pop("requested")
            for k in ("q_rad", "dq_rad_s", "v0_m_s", "spin_rad_s", "plan_release_point_m"):
                d.pop(k, None)
            out.append(flat_record({**{k: d.pop(k) for k in ("row", "line", *r.target.context)}, **predicted,
                                    **{f"requested_{k}": v for k, v in requested.items()}, **d}))
        return dataframe(out)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON): ``validation`` (the reader's report, or None) and ``replications``."""
        return {"validation": None if self.report is None else self.report.to_dict(),
                "replications": [r.to_dict() for r in self.replications]}


def replicate_rows(rows: Any = None, *, row: Mapping[str, Any] | None = None, index: int | None = None,
                   arm: Any = None, env: Environment | None = None, spin: str = "auto", use_planner: bool = True,
                   allow_outside_requirements: bool = False) -> ReplicationSet:
    """:func:`replicate` every valid row of a Savant CSV, only its data row ``index``, or one ``row``.

    Parameters
    ----------
    rows : path, file object, pandas DataFrame or list of mappings, optional
        Savant rows (anything :func:`pitchbot.balltest.tracking.read_statcast` reads).
    row : mapping, optional
        One row in Savant's columns and units (e.g. from :func:`parse_row`); give ``rows`` or ``row``.
    index : int, optional
        Only this data row of ``rows`` (1-based, counting every data row, as reports say "row N").
    arm, env, spin, use_planner, allow_outside_requirements
        As :func:`replicate`.

    Returns
    -------
    ReplicationSet

    Raises
    ------
    ReplicationError
        Neither or both of ``rows`` and ``row``, ``index`` out of range, or a bad ``row``.
    """
    if (rows is None) == (row is None):
        raise ReplicationError("give either a Savant CSV file or one row (CLI: --row key=value,...)")
    report = None
    if row is not None:
        pitches = [read_statcast_row(row)]
    else:
        s = read_statcast(rows)
        report = s.report
        pitches = list(s.pitches)
        if index is not None:
            n = s.report.n_items
            if not 1 <= index <= n:
                raise ReplicationError(f"--index {index}: the input has {n} data rows (give 1–{n})")
            pitches = [p for p in pitches if p.index == index]
            if not pitches:
                valid = ", ".join(str(p.index) for p in s.pitches)
                raise ReplicationError(f"--index {index}: row {index} did not pass validation; valid rows: {valid}.\n"
                                       + s.report.summary())
    reps = tuple(replicate(p, arm, env=env, spin=spin, use_planner=use_planner,
                           allow_outside_requirements=allow_outside_requirements) for p in pitches)
    return ReplicationSet(reps, report)
