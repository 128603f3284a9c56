"""Faults during a throw: what the arm and the ball do when a drive, the supply, a brake, an
encoder or the gripper fails (SI units).

A fault (:class:`Fault`) strikes at an instant of a simulated throw. The nominal closed loop
(:func:`pitchbot.throwing.throw.throw`) is run up to it — its recorded state is the post-fault
initial condition — and from there :func:`post_fault` integrates the arm's rigid-body dynamics
(:mod:`pitchbot.arm.dynamics`, Siciliano et al. 2009 §7.2–7.3, friction §8.3) with classical
RK4 at a fixed step (0.1 ms by default) and the torque law the fault leaves:

``sto`` — safe torque off (IEC 61800-5-2 §4.2.2.2, STO; IEC 60204-1 §9.2.2 stop category 0)
    The drives stop producing torque at once; friction, gravity, the hard stops and the ground
    act. With ``brake=True`` (the default, IEC 61800-5-2 SBC, safe brake control) every holding
    brake is de-energised at the same instant and acts after its engage time.
``ss1`` — safe stop 1 (IEC 61800-5-2 §4.2.2.3, SS1; IEC 60204-1 stop category 1)
    Each drive brakes its joint at its peak motor torque (the current limit and the bus
    voltage, as in the closed loop), proportional below the stop speed; when every joint is
    below ``ss1_stop_speed`` (or the stop's time monitor ``ss1_time_max`` runs out) the brakes
    are de-energised and the torque is removed once they act (STO after the brakes hold).
``supply_loss`` — the mains fail
    The drives keep tracking the throw from the DC link alone: its voltage V obeys
    C·V·dV/dt = −Σ_j (τ_m,j·ω_m,j + 3·R_j·I_j²) (no rectifier, no brake chopper: regenerated
    energy stays in the capacitors), the voltage limit of each drive scales with V, and the
    drives trip to STO (with SBC) when V leaves [undervoltage, overvoltage].
``brake`` — a holding brake engages at speed (its supply cut by a fault)
    The named joint's brake (every joint's with ``joint=None``) acts after its engage time;
    the drives keep tracking until the following-error monitor (``following_error``) trips them
    to STO with SBC.
``encoder`` — an encoder fails (its count freezes)
    The controller sees the frozen position and zero speed on the named joint and keeps
    tracking with it; the drive detects the fault after ``encoder_detection`` (a serial
    encoder's CRC / signal-loss monitor) and trips to STO with SBC — a drive without position
    feedback cannot run a controlled stop, so an encoder fault is a category 0 stop. The
    following-error monitor trips it earlier if it sees the error first.
``release_early``, ``release_late``, ``release_never`` — the gripper
    The ball separates ``shift`` seconds early or late, or never (it stays in the hand through
    the follow-through). The closed loop is re-run with that separation (the controller still
    switches its model at the planned release), and the drives keep tracking from the fault
    instant with the hard stops and the ground in the plant.

The tracking law the drives run after a fault (supply loss, brake, encoder, gripper) is the
throw's own recorded motor-torque reference plus PD feedback on the deviation from the
recorded motion, with the closed loop's gains: without a fault it follows the recorded throw
within 15 mrad on every joint (``tests/test_safety.py``; the current loop's lag, 0.16 ms, is left
out here).

Hard stops (:mod:`pitchbot.arm.hard_stops`) are penalty spring-dampers, τ = −k·δ − c·δ̇
while joint j is δ past its stop (never pulling). The mound is a plane fitted to the
rulebook surface (:func:`pitchbot.field.geometry.mound_height`) over the arm's reach; the elbow
and the tip meet it with a vertical penalty force F = k_g·d + c_g·ḋ ≥ 0 (d the depth),
τ = F·∂z/∂q. Coulomb friction and the brakes are torques −T·sign(q̇); a joint whose speed
changes sign within a step is stopped there (stiction, Karnopp's model), so a braked arm comes
to rest rather than chattering. The energy an impact puts into an absorber is the work done on
it from first contact to the deepest compression (spring energy plus damper losses), the
figure an absorber's rating is stated in.

Left out (``docs/safety.md``): the back-EMF of a coasting motor rectified into the DC link
through the inverter's diodes after STO, the current loop's lag after the fault, the
elasticity of the gearboxes, brake wear and fading, the base and upper arm as obstacles (the
joint-3 stops stand for the housing), the separation residual of a released ball.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from pitchbot.arm import closed_form, transmission
from pitchbot.arm import drive_kernels as dk
from pitchbot.arm import dynamics as dyn

FloatArray = NDArray[np.float64]

__all__ = [
    "DRIVE_FAULTS", "FAULT_KINDS", "RELEASE_FAULTS", "TRIPS", "BallPath", "Fault", "FaultError", "FaultResult",
    "Impact", "Motion", "PostFaultPlant", "RawPostFault", "fly_to_ground", "ground_plane", "post_fault",
    "post_fault_from_state", "post_fault_plant", "run_fault",
]

#: Faults the drives, supply, brakes or encoders cause.
DRIVE_FAULTS: Final = ("sto", "ss1", "supply_loss", "brake", "encoder")
#: Faults of the gripper.
RELEASE_FAULTS: Final = ("release_early", "release_late", "release_never")
FAULT_KINDS: Final = DRIVE_FAULTS + RELEASE_FAULTS
#: Why the drives' torque went off (index = the kernel's code).
TRIPS: Final = ("not tripped", "safe torque off", "following error", "undervoltage", "overvoltage",
                "encoder fault detected", "SS1 time monitor", "SS1 complete (brakes applied)")
#: A joint is at rest below this speed [rad/s].
REST_SPEED: Final = 0.02


class FaultError(ValueError):
    """A fault description that cannot be simulated (says what to change)."""


@dataclass(frozen=True)
class Fault:
    """One fault: what, when, and the plant options of its simulation.

    Attributes
    ----------
    kind : str
        One of :data:`FAULT_KINDS` (module docstring).
    t : float
        When the fault strikes [s from the start of the throw]. For ``release_early`` and
        ``release_late`` it is ignored (the fault is the separation instant itself); for
        ``release_never`` the drives' post-fault integration starts here (default: the planned
        release).
    shift : float
        ``release_early`` / ``release_late``: how much earlier or later the ball separates [s], > 0.
    joint : int or None
        ``brake``: the joint whose brake engages (None: all); ``encoder``: the joint (required).
    brake : bool
        ``sto``: de-energise the holding brakes with the torque (SBC).
    friction, hard_stops, ground : bool
        Joint friction, hard stops and mound contact in the plant (False for checks of
        identities, e.g. energy conservation).
    horizon : float
        How long after the fault to simulate [s].
    dt : float
        RK4 step [s].
    """

    kind: str
    t: float = math.nan
    shift: float = 0.0
    joint: int | None = None
    brake: bool = True
    friction: bool = True
    hard_stops: bool = True
    ground: bool = True
    horizon: float = 2.5
    dt: float = 1e-4

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise FaultError(f"unknown fault kind {self.kind!r}: choose one of {', '.join(FAULT_KINDS)}")
        if self.kind in ("release_early", "release_late") and not (math.isfinite(self.shift) and self.shift > 0):
            raise FaultError(f"a {self.kind} fault needs shift > 0 s (how much {self.kind[8:]}), got {self.shift!r}")
        if self.kind in DRIVE_FAULTS and not (math.isfinite(self.t) and self.t >= 0):
            raise FaultError(f"a {self.kind} fault needs its instant t ≥ 0 s, got {self.t!r}")
        if self.kind == "encoder" and self.joint not in (1, 2, 3):
            raise FaultError(f"an encoder fault names its joint: joint = 1, 2 or 3 (got {self.joint!r})")
        if self.joint is not None and self.joint not in (1, 2, 3):
            raise FaultError(f"joint must be 1, 2, 3 or None, got {self.joint!r}")
        if not (math.isfinite(self.horizon) and self.horizon > 0):
            raise FaultError(f"horizon must be a positive time [s], got {self.horizon!r}")
        if not (math.isfinite(self.dt) and 0 < self.dt <= 1e-3):
            raise FaultError(f"dt must be in (0, 1 ms] (the hard stops are stiff), got {self.dt!r}")

    def label(self) -> str:
        """A short human description, e.g. ``"sto at 0.180 s"``."""
        if self.kind in ("release_early", "release_late"):
            return f"{self.kind} by {self.shift * 1e3:.0f} ms"
        where = f" (joint {self.joint})" if self.joint is not None else ""
        at = f" at {self.t:.3f} s" if math.isfinite(self.t) else ""
        return f"{self.kind}{where}{at}"


@dataclass(frozen=True)
class Impact:
    """The worst impact on one absorber (or the mound) during a fault.

    ``what`` is ``"joint 1 lower stop"`` … or ``"mound (elbow)"``, ``"mound (tip)"``; ``energy``
    [J] the work done on it up to the deepest compression; ``peak`` its peak torque [N·m] or
    force [N]; ``depth`` the deepest penetration [rad or m]; ``t`` when the peak happened [s];
    ``rating`` the absorber's rated energy [J] (∞ for the mound).
    """

    what: str
    energy: float
    peak: float
    depth: float
    t: float
    rating: float

    @property
    def ok(self) -> bool:
        return self.energy <= self.rating


@dataclass(frozen=True, eq=False)
class BallPath:
    """The ball after a fault's separation (Statcast frame, SI); ``None`` fields if it never left.

    ``q``, ``dq`` the joint state it left from; ``path`` (n, 3) positions to the landing; ``landing`` (3,) and ``landing_speed`` [m/s] where
    it reaches the ground (z = r); ``net_speed`` the speed where it first reaches the netted
    box's boundary [m/s] (NaN if it lands inside), ``net_point`` there.
    """

    t_separation: float
    position: FloatArray
    velocity: FloatArray
    spin: FloatArray
    path: FloatArray
    landing: FloatArray
    landing_speed: float
    flight_time: float
    q: FloatArray
    dq: FloatArray
    net_speed: float = math.nan
    net_point: FloatArray | None = None


@dataclass(frozen=True, eq=False)
class FaultResult:
    """What a fault did (SI; times from the start of the throw).

    Attributes
    ----------
    fault : Fault
    t : ndarray, shape (M,)
        Post-fault sample times [s], from the fault instant, every 1 ms (the integration step is finer).
    q, dq : ndarray, shape (M, 3)
        True joint state.
    tau_drive, tau_brake, tau_stop, tau_ground : ndarray, shape (M, 3)
        Joint torques [N·m] from the drives, the brakes, the hard stops and the mound.
    bus_voltage : ndarray, shape (M,)
        DC-link voltage [V] (the nominal one unless the supply failed).
    t_torque_off : float
        When the drives' torque went off [s] (NaN: never).
    trip : str
        Why (:data:`TRIPS`).
    travel_past_limit : ndarray, shape (3,)
        Peak travel past each joint's software limits (q_min, q_max) [rad], 0 if inside.
    travel_past_stop : ndarray, shape (3,)
        Peak penetration of each joint's hard stop [rad].
    impacts : list of Impact
        The worst impact on each absorber that was hit, and on the mound.
    time_to_rest : float
        From the fault to the last instant any joint moved faster than :data:`REST_SPEED` [s];
        NaN if still moving at the end of the horizon.
    ball : BallPath or None
        The ball's flight if it separated (None: it stayed in the hand).
    sweep : ndarray, shape (S, 3, 3)
        Joint 2, elbow and tip positions along the motion (Statcast frame) [m], the throw
        before the fault included.
    brake_work, stop_work : ndarray, shape (3,)
        ∫ τ·q̇ dt of the brakes and the stops over the post-fault motion [J] (≤ 0: absorbed).
    """

    fault: Fault
    t: FloatArray
    q: FloatArray
    dq: FloatArray
    tau_drive: FloatArray
    tau_brake: FloatArray
    tau_stop: FloatArray
    tau_ground: FloatArray
    bus_voltage: FloatArray
    t_torque_off: float
    trip: str
    travel_past_limit: FloatArray
    travel_past_stop: FloatArray
    impacts: list[Impact]
    time_to_rest: float
    ball: BallPath | None
    sweep: FloatArray
    brake_work: FloatArray
    stop_work: FloatArray
    messages: list[str] = field(default_factory=list)

    @property
    def at_rest(self) -> bool:
        return bool(np.isfinite(self.time_to_rest))

    @property
    def absorbers_ok(self) -> bool:
        return all(i.ok for i in self.impacts)

    def summary(self) -> dict[str, Any]:
        """Plain figures for printing and JSON."""
        out: dict[str, Any] = {
            "fault": self.fault.label(), "trip": self.trip, "t_torque_off_s": self.t_torque_off,
            "time_to_rest_s": self.time_to_rest,
            "travel_past_limit_rad": [float(x) for x in self.travel_past_limit],
            "travel_past_stop_rad": [float(x) for x in self.travel_past_stop],
            "impacts": [{"what": i.what, "energy_J": i.energy, "peak": i.peak, "rating_J": i.rating, "ok": i.ok}
                        for i in self.impacts],
        }
        if self.ball is not None:
            out["ball_landing_m"] = [float(x) for x in self.ball.landing]
            out["ball_landing_speed_mps"] = self.ball.landing_speed
            out["ball_speed_at_net_mps"] = self.ball.net_speed
        return out


# ----------------------------------------------------------------------------- the plant
@dataclass(frozen=True, eq=False)
class PostFaultPlant:
    """Everything :func:`post_fault` integrates, prepared once per arm (SI; joint side unless stated).

    Built by :func:`post_fault_plant`. ``volt`` (3, 7): the drives' voltage-limit constants at the
    nominal bus voltage ``bus_nominal`` [V] (:func:`pitchbot.arm.drives.voltage_row`).
    """

    held: dyn.DynamicsModel
    free: dyn.DynamicsModel
    a2: float
    a3: float
    gear_ratio: FloatArray
    efficiency: FloatArray
    torque_peak: FloatArray
    speed_max: FloatArray
    volt: FloatArray
    bus_nominal: float
    stop_min: FloatArray
    stop_max: FloatArray
    stop_stiffness: FloatArray
    stop_damping: FloatArray
    absorber_energy: FloatArray
    brake_torque: FloatArray
    brake_delay: FloatArray
    ground: FloatArray
    ground_stiffness: float
    ground_damping: float
    bus_capacitance: float
    undervoltage: float
    overvoltage: float
    ss1_stop_speed: float
    ss1_time_max: float
    following_error: float
    encoder_detection: float
    kp: float
    kd: float


def ground_plane(arm: Any) -> FloatArray:
    """The mound under the arm as a plane in the base frame: (h0, g_x, g_y), z = h0 + g_x·x + g_y·y [m].

    Least squares over a grid of the rulebook surface (:func:`pitchbot.field.geometry.mound_height`)
    within the arm's reach of the base axis (a plane: the mound's slope is uniform in front of
    the rubber, OBR 2.01).
    """
    from pitchbot.field.geometry import mound_height

    r = arm.reach
    g = np.linspace(-r, r, 15)
    x, y = np.meshgrid(g, g)
    keep = x ** 2 + y ** 2 <= r * r
    pb = np.stack([x[keep], y[keep], np.zeros(keep.sum())], axis=-1)
    w = arm.to_statcast(pb)
    zb = np.asarray(mound_height(w[:, 0], w[:, 1])) - arm.base_transform[2, 3]  # surface height in the base frame
    a = np.stack([np.ones(len(zb)), pb[:, 0], pb[:, 1]], axis=-1)
    coef, *_ = np.linalg.lstsq(a, zb, rcond=None)
    return np.asarray(coef, dtype=float)


def post_fault_plant(arm: Any, *, plant_factors: dict[str, FloatArray] | None = None, kp: float, kd: float,
                     voltage_rows: FloatArray) -> PostFaultPlant:
    """The post-fault plant of ``arm`` (its ``[safety]`` hardware) with the throw's true parameters.

    ``plant_factors`` are the closed loop's (:func:`pitchbot.throwing.throw.plant_factors`, rows of 1);
    ``kp``, ``kd`` its acceleration gains [1/s², 1/s]; ``voltage_rows`` its drives' constants (3, 7).
    """
    from pitchbot.throwing import sim as core

    s = arm.safety
    if s is None:
        raise FaultError("the design has no [safety] table: add its hard stops, brakes and bus "
                         "(see pitchbot/data/default_arm.toml) to simulate faults")
    f = {k: v[0] for k, v in (plant_factors or {}).items()}
    free_p = core.scale_params(arm.params(with_ball=False), **f) if f else arm.params(with_ball=False)
    held_p = core.add_point_mass(free_p, arm.payload.ball_mass)
    buses = [m.drive_train.drive.bus_voltage for m in arm.motors if m.drive_train is not None]
    return PostFaultPlant(
        held=dyn.prepare(held_p), free=dyn.prepare(free_p), a2=float(arm.a2), a3=float(arm.a3),
        gear_ratio=np.array(arm.gear_ratio, dtype=float), efficiency=np.array(arm.efficiency, dtype=float),
        torque_peak=np.array([m.torque_peak for m in arm.motors]), speed_max=np.array([m.speed_max for m in arm.motors]),
        volt=np.array(voltage_rows, dtype=float), bus_nominal=float(max(buses)) if buses else math.inf,
        stop_min=s.array("stop_min"), stop_max=s.array("stop_max"), stop_stiffness=s.array("stop_stiffness"),
        stop_damping=s.array("stop_damping"), absorber_energy=s.array("absorber_energy"),
        brake_torque=s.array("brake_torque"), brake_delay=s.array("brake_delay"), ground=ground_plane(arm),
        ground_stiffness=s.ground_stiffness, ground_damping=s.ground_damping, bus_capacitance=s.bus_capacitance,
        undervoltage=s.undervoltage, overvoltage=s.overvoltage, ss1_stop_speed=s.ss1_stop_speed,
        ss1_time_max=s.ss1_time_max, following_error=s.following_error, encoder_detection=s.encoder_detection,
        kp=float(kp), kd=float(kd))


# ----------------------------------------------------------------------------- the kernel
# One compiled loop (numba, as pitchbot.throwing.sim's): the post-fault plant is three joints and
# a few thousand steps per fault, so per-call overhead would dominate a vectorised numpy loop.
# Without numba the same functions run as plain Python (slowly).
_MODE = {"sto": 0, "ss1": 1, "supply_loss": 2, "brake": 3, "encoder": 4, "track": 5}
_sincos, _sign, _ldl = closed_form.sincos, closed_form.sign, closed_form.ldl_solve
_terms = getattr(closed_form, "forward_terms_jit", closed_form.forward_terms)
_vcur: Any = dk.voltage_current
_vsat: Any = dk.saturated_torque
_jt: Any = transmission.joint_torque
if dyn.HAVE_NUMBA:
    import numba as _nb

    _jit = _nb.njit(cache=True)
    _vcur, _vsat, _jt = _jit(_vcur), _jit(_vsat), _jit(_jt)
else:  # pragma: no cover - numba is a dependency
    def _jit(f: Any) -> Any:
        return f


@_jit
def _vlim(tm, w, volt, j, vscale):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The voltage limit of :func:`pitchbot.throwing.sim.voltage_limit`, bus scaled by ``vscale``."""
    if math.isinf(volt[j, 3]):
        return tm
    sgn = 1.0 if tm * w > 0.0 else -1.0
    i = _vcur(volt[j, 0], volt[j, 1], volt[j, 2], volt[j, 3] * vscale, w, sgn)
    lim = _vsat(volt[j, 4], volt[j, 5], volt[j, 6], i)
    return min(max(tm, -lim), lim)


@_jit
def _accel(pn, visc, coul, q, w, fs, tm, brk, kr, eta, smax, volt, vscale, lo, hi, ks, cs,  # type: ignore[no-untyped-def]
           use_stops, gp, kg, cg, use_ground, a2, a3, lock, out_tau, out_a):  # pragma: no cover - compiled
    """q̈ at (q, w) into out_a; torques into out_tau rows 0 drive, 1 brake, 2 stop, 3 ground, 4 motor
    (motor side) and 5 the torque the brake and friction must hold at rest (all but them, minus h).
    ``fs``: the direction of the brake and Coulomb friction torques, −fs (held over the step).
    ``lock`` (3,) bool: joints held at rest by their brake and friction (stiction), q̈ = 0 there."""
    for j in range(3):
        wm = w[j] * kr[j]
        tmj = _vlim(tm[j], wm, volt, j, vscale)
        if tmj * wm > 0.0:  # beyond the motor's speed the driving torque fades (sim.joint_torque)
            tmj = tmj * min(max(1.0 - (abs(wm) / smax[j] - 1.0) / 0.05, 0.0), 1.0)
        out_tau[4, j] = tmj
        out_tau[0, j] = _jt(tmj, w[j], kr[j], eta[j])
        # the brake acts on the motor shaft: the load back-drives the gearbox through it
        out_tau[1, j] = _jt(-brk[j] * fs[j], fs[j], kr[j], eta[j]) if brk[j] > 0.0 else 0.0
        ts = 0.0
        if use_stops:
            if q[j] > hi[j]:
                ts = min(-ks[j] * (q[j] - hi[j]) - cs[j] * w[j], 0.0)
            elif q[j] < lo[j]:
                ts = max(ks[j] * (lo[j] - q[j]) - cs[j] * w[j], 0.0)
        out_tau[2, j] = ts
        out_tau[3, j] = 0.0
    s2, c2 = _sincos(q[1])
    s3, c3 = _sincos(q[2])
    if use_ground:
        s1, c1 = math.sin(q[0]), math.cos(q[0])
        s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
        # the elbow and the tip in the base frame (DH frames, Siciliano §2.9.7) and their rates
        r = a2 * c2 + a3 * c23
        rd = -a2 * s2 * w[1] - a3 * s23 * (w[1] + w[2])
        for pt in range(2):
            if pt == 0:
                x, y, z = a2 * c2 * c1, a2 * c2 * s1, a2 * s2
                xd = -a2 * s2 * c1 * w[1] - a2 * c2 * s1 * w[0]
                yd = -a2 * s2 * s1 * w[1] + a2 * c2 * c1 * w[0]
                zd = a2 * c2 * w[1]
                j2, j3 = a2 * c2, 0.0
            else:
                x, y, z = c1 * r, s1 * r, a2 * s2 + a3 * s23
                xd = -s1 * r * w[0] + c1 * rd
                yd = c1 * r * w[0] + s1 * rd
                zd = a2 * c2 * w[1] + a3 * c23 * (w[1] + w[2])
                j2, j3 = a2 * c2 + a3 * c23, a3 * c23
            depth = gp[0] + gp[1] * x + gp[2] * y - z
            if depth > 0.0:
                f = max(kg * depth + cg * (gp[1] * xd + gp[2] * yd - zd), 0.0)
                out_tau[3, 1] += f * j2
                out_tau[3, 2] += f * j3
    b11, b12, b13, b22, b23, b33, h1, h2, h3 = _terms(pn, c2, s2, c3, s3, w[0], w[1], w[2])
    r1 = out_tau[0, 0] + out_tau[1, 0] + out_tau[2, 0] + out_tau[3, 0] - h1 - visc[0] * w[0] - coul[0] * fs[0]
    r2 = out_tau[0, 1] + out_tau[1, 1] + out_tau[2, 1] + out_tau[3, 1] - h2 - visc[1] * w[1] - coul[1] * fs[1]
    r3 = out_tau[0, 2] + out_tau[1, 2] + out_tau[2, 2] + out_tau[3, 2] - h3 - visc[2] * w[2] - coul[2] * fs[2]
    out_tau[5, 0] = out_tau[0, 0] + out_tau[2, 0] + out_tau[3, 0] - h1
    out_tau[5, 1] = out_tau[0, 1] + out_tau[2, 1] + out_tau[3, 1] - h2
    out_tau[5, 2] = out_tau[0, 2] + out_tau[2, 2] + out_tau[3, 2] - h3
    # a joint held by stiction is a constraint (q̈_j = 0): the moving joints' accelerations come from
    # the reduced system, B's rows and columns of the held joints removed. Solving the full system and
    # then zeroing the held joint lets the others feel a fictitious q̈_j through B's coupling, which
    # does work on them every step (−2.7 J of a 277 J brake stop with the spin device on link 3)
    b12o, b13o, b23o = b12, b13, b23
    if lock[0]:
        b11, b12, b13, r1 = 1.0, 0.0, 0.0, 0.0
    if lock[1]:
        b22, b12, b23, r2 = 1.0, 0.0, 0.0, 0.0
    if lock[2]:
        b33, b13, b23, r3 = 1.0, 0.0, 0.0, 0.0
    x1, x2, x3 = _ldl(b11, b12, b13, b22, b23, b33, r1, r2, r3)
    out_a[0], out_a[1], out_a[2] = x1, x2, x3
    # what a held joint's brake and friction must then hold: row 5 less the coupling B_jk·q̈_k of the
    # moving joints (q̈_j = 0); the caller releases a joint whose brake cannot hold it
    if lock[0] or lock[1] or lock[2]:
        bb12, bb13, bb23 = b12o, b13o, b23o
        if lock[0]:
            out_tau[5, 0] -= bb12 * x2 + bb13 * x3
        if lock[1]:
            out_tau[5, 1] -= bb12 * x1 + bb23 * x3
        if lock[2]:
            out_tau[5, 2] -= bb13 * x1 + bb23 * x2


@_jit
def _loop(ph, pf, visc, coul, kr, eta, tpk, smax, volt, t0, dt, n, t_sep, mode, t_fault,  # type: ignore[no-untyped-def]
          rec_t0, rec_T, rec_tau, rec_q, rec_dq, kp, kd, dinv, bdiag, q0, dq0,
          brake_t, brake_tq, brake_delay, sbc, enc_joint, enc_detect, fe_limit, ss1_speed, ss1_tmax,
          supply, bus0, cap, v_uv, v_ov, lo, hi, ks, cs, use_stops, gp, kg, cg, use_ground, a2, a3,
          out_q, out_dq, out_tau, out_v, out_sep, out_stop):  # pragma: no cover - compiled
    """Integrate n RK4 steps from (q0, dq0) at t0; returns (t_torque_off, trip code)."""
    q = q0.copy()
    w = dq0.copy()
    bt = brake_t.copy()
    vbus = bus0
    t_off = np.inf
    trip = 0
    if mode == 0:
        t_off = t_fault
        trip = 1
        if sbc:
            for j in range(3):
                bt[j] = min(bt[j], t_fault + brake_delay[j])
    ss1_done = np.inf
    enc_q = q0[enc_joint] if enc_joint >= 0 else 0.0
    sep_done = t_sep < t0
    tau = np.empty((6, 3))
    stuck = np.zeros(3, dtype=np.bool_)
    free = np.zeros(3, dtype=np.bool_)
    fs = np.zeros(3)
    tm = np.zeros(3)
    brk = np.zeros(3)
    a1, a2v, a3v, a4v = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    work = np.zeros(3)
    hs = 0.5 * dt
    for i in range(n):
        t = t0 + i * dt
        vscale = vbus / bus0 if supply and bus0 > 0.0 else 1.0
        tracking = t < t_off and mode >= 2
        for j in range(3):
            tm[j] = 0.0
            brk[j] = brake_tq[j] if t >= bt[j] else 0.0
        if tracking:  # the throw's recorded reference plus PD on the deviation from its motion
            k = min(max(int((t - rec_t0) / rec_T), 0), rec_tau.shape[0] - 1)
            for j in range(3):
                qm, wm_ = q[j], w[j]
                if j == enc_joint and t >= t_fault:
                    qm, wm_ = enc_q, 0.0
                fb = kp * (rec_q[k, j] - qm) + kd * (rec_dq[k, j] - wm_)
                tm[j] = min(max(rec_tau[k, j] + fb * dinv[j], -tpk[j]), tpk[j])
                if abs(rec_q[k, j] - qm) > fe_limit and trip == 0 and t >= t_fault:
                    t_off, trip = t, 2
            if enc_joint >= 0 and t >= t_fault + enc_detect and trip == 0:
                t_off, trip = t, 5
            if supply and trip == 0 and (vbus < v_uv or vbus > v_ov):
                t_off, trip = t, (3 if vbus < v_uv else 4)
            if trip != 0:
                tracking = False
                for j in range(3):
                    bt[j] = min(bt[j], t + brake_delay[j])
                    tm[j] = 0.0
        elif mode == 1 and t < t_off:  # SS1: brake on the drives, then the brakes, then STO
            slow = True
            for j in range(3):
                tm[j] = -tpk[j] * min(max(w[j] / ss1_speed, -1.0), 1.0)
                if abs(w[j]) >= ss1_speed:
                    slow = False
            if (slow or t - t_fault >= ss1_tmax) and ss1_done == np.inf:
                ss1_done = t
                for j in range(3):
                    bt[j] = min(bt[j], t + brake_delay[j])
                trip = 7 if slow else 6
            if ss1_done < np.inf:
                last = max(bt[0], max(bt[1], bt[2]))
                if t >= last:
                    t_off = t
                    for j in range(3):
                        tm[j] = 0.0
        pn = ph if (not sep_done and t < t_sep) else pf
        # the brakes' and Coulomb friction's direction is held over the step (a sign that flips
        # between RK4 stages averages to nothing and leaves a braked joint creeping)
        for j in range(3):
            fs[j] = _sign(w[j])
        for j in range(3):
            free[j] = False
        _accel(pn, visc, coul, q, w, fs, tm, brk, kr, eta, smax, volt, vscale, lo, hi, ks, cs, use_stops,
               gp, kg, cg, use_ground, a2, a3, free, tau, a1)
        for j in range(3):
            # stiction (Karnopp 1985): an undriven joint at rest stays there while its brake and Coulomb
            # friction can hold what the other torques ask: first without the moving joints' reaction
            # through B's coupling, then (below) with it, the held joints constrained to q̈ = 0
            hold = coul[j] + (brk[j] * kr[j] / eta[j] if brk[j] > 0.0 else 0.0)
            # "at rest": slower than one step of the holding torque could change (bdiag: B's diagonal)
            stuck[j] = tm[j] == 0.0 and abs(w[j]) <= hold * dt / bdiag[j] and abs(tau[5, j]) <= hold
        if stuck[0] or stuck[1] or stuck[2]:  # the moving joints' q̈ with the held ones constrained
            _accel(pn, visc, coul, q, w, fs, tm, brk, kr, eta, smax, volt, vscale, lo, hi, ks, cs, use_stops,
                   gp, kg, cg, use_ground, a2, a3, stuck, tau, a1)
            slip = False
            for j in range(3):  # the moving joints' reaction through B is more than the brake holds
                hold = coul[j] + (brk[j] * kr[j] / eta[j] if brk[j] > 0.0 else 0.0)
                if stuck[j] and abs(tau[5, j]) > hold:
                    stuck[j] = False
                    slip = True
            if slip:
                _accel(pn, visc, coul, q, w, fs, tm, brk, kr, eta, smax, volt, vscale, lo, hi, ks, cs, use_stops,
                       gp, kg, cg, use_ground, a2, a3, stuck, tau, a1)
        for j in range(3):
            out_q[i, j] = q[j]
            out_dq[i, j] = w[j]
        for r in range(6):
            for j in range(3):
                out_tau[i, r, j] = tau[r, j]
        out_v[i] = vbus
        for j in range(3):  # absorber work from first contact: its peak is the impact's energy
            if tau[2, j] != 0.0:
                work[j] += -tau[2, j] * w[j] * dt
                pen = q[j] - hi[j] if q[j] > hi[j] else lo[j] - q[j]
                if work[j] > out_stop[j, 0]:
                    out_stop[j, 0] = work[j]
                    out_stop[j, 3] = t
                out_stop[j, 1] = max(out_stop[j, 1], abs(tau[2, j]))
                out_stop[j, 2] = max(out_stop[j, 2], pen)
            else:
                work[j] = 0.0
        if supply and tracking:  # C·V·dV/dt = −P: the drives draw on (or regenerate into) the link
            p = 0.0
            for j in range(3):
                cur = abs(tau[4, j]) / volt[j, 4] if volt[j, 4] > 0 else 0.0
                p += tau[4, j] * w[j] * kr[j] + 3.0 * volt[j, 0] * cur * cur
            vbus = math.sqrt(max(vbus * vbus - 2.0 * p * dt / cap, 0.0))
        q1 = q.copy()
        w1 = w.copy()
        _accel(pn, visc, coul, q1 + hs * w1, w1 + hs * a1, fs, tm, brk, kr, eta, smax, volt, vscale, lo, hi, ks, cs,
               use_stops, gp, kg, cg, use_ground, a2, a3, stuck, tau, a2v)
        _accel(pn, visc, coul, q1 + hs * (w1 + hs * a1), w1 + hs * a2v, fs, tm, brk, kr, eta, smax, volt, vscale, lo,
               hi, ks, cs, use_stops, gp, kg, cg, use_ground, a2, a3, stuck, tau, a3v)
        _accel(pn, visc, coul, q1 + dt * (w1 + hs * a2v), w1 + dt * a3v, fs, tm, brk, kr, eta, smax, volt, vscale, lo,
               hi, ks, cs, use_stops, gp, kg, cg, use_ground, a2, a3, stuck, tau, a4v)
        q = q1 + dt / 6.0 * (w1 + 2.0 * (w1 + hs * a1) + 2.0 * (w1 + hs * a2v) + (w1 + dt * a3v))
        w = w1 + dt / 6.0 * (a1 + 2.0 * a2v + 2.0 * a3v + a4v)
        for j in range(3):
            # an undriven joint held by friction or a brake whose speed reverses in a step stops there
            # (a driven joint reverses because its drive says so)
            if stuck[j]:
                w[j] = 0.0
                q[j] = q1[j]
            elif tm[j] == 0.0 and (brk[j] > 0.0 or coul[j] > 0.0) and w[j] * w1[j] < 0.0:
                w[j] = 0.0
        if not sep_done and t + dt >= t_sep:
            sep_done = True
            for j in range(3):
                out_sep[0, j] = q[j]
                out_sep[1, j] = w[j]
    return t_off, trip


# ----------------------------------------------------------------------------- driving the kernel
@dataclass(frozen=True, eq=False)
class Motion:
    """The motion the drives track after a fault: a recorded throw (K samples at period ``T`` from ``t0``).

    ``tau_motor`` (K, 3) the applied motor-shaft torque reference [N·m]; ``q``, ``dq`` (K, 3) the
    true motion [rad, rad/s]; ``t_separation`` when its ball left [s] (∞: never).
    """

    t0: float
    T: float
    tau_motor: FloatArray
    q: FloatArray
    dq: FloatArray
    t_separation: float


@dataclass(frozen=True, eq=False)
class RawPostFault:
    """The kernel's output at every step (``post_fault``)."""

    t: FloatArray
    q: FloatArray
    dq: FloatArray
    tau: FloatArray  # (M, 6, 3): drive, brake, stop, ground (joint side), motor (motor side), to hold
    bus_voltage: FloatArray
    q_separation: FloatArray | None
    dq_separation: FloatArray | None
    stop: FloatArray  # (3, 4): energy, peak torque, depth, t of the energy peak
    t_torque_off: float
    trip: int


def post_fault(plant: PostFaultPlant, fault: Fault, motion: Motion, k0: int) -> RawPostFault:
    """Integrate the arm from sample ``k0`` of ``motion`` under ``fault`` (module docstring).

    Parameters
    ----------
    plant : PostFaultPlant
    fault : Fault
        Its ``kind`` picks the torque law (release faults: the tracking law).
    motion : Motion
        The recorded throw the drives track; its state at sample ``k0`` starts the integration.
    k0 : int
        The sample the fault strikes at.
    """
    n = round(fault.horizon / fault.dt)
    mode = _MODE.get(fault.kind, _MODE["track"])
    t0 = motion.t0 + k0 * motion.T
    inf3 = np.full(3, np.inf)
    brake_t = inf3.copy()
    if fault.kind == "brake":
        for j in ([fault.joint - 1] if fault.joint is not None else range(3)):
            brake_t[j] = t0 + plant.brake_delay[j]
    model = plant.held
    bdiag = np.diagonal(dyn.mass_matrix(model, motion.q[k0])).copy()
    dinv = 1.0 / (bdiag * plant.gear_ratio * plant.efficiency)
    visc = model.viscous if fault.friction else np.zeros(3)
    coul = model.coulomb if fault.friction else np.zeros(3)
    out_q, out_dq = np.empty((n, 3)), np.empty((n, 3))
    out_tau, out_v = np.empty((n, 6, 3)), np.empty(n)
    out_sep = np.full((2, 3), np.nan)
    out_stop = np.zeros((3, 4))
    bus = plant.bus_nominal if math.isfinite(plant.bus_nominal) else 1.0
    t_off, trip = _loop(
        plant.held.lumped, plant.free.lumped, np.asarray(visc, float), np.asarray(coul, float), plant.gear_ratio,
        plant.efficiency, plant.torque_peak, plant.speed_max, plant.volt, t0, fault.dt, n,
        float(motion.t_separation), mode, t0, motion.t0, motion.T, motion.tau_motor, motion.q, motion.dq,
        plant.kp, plant.kd, dinv, bdiag, np.array(motion.q[k0], float), np.array(motion.dq[k0], float),
        brake_t, plant.brake_torque, plant.brake_delay, fault.kind != "sto" or fault.brake,
        (fault.joint - 1) if fault.kind == "encoder" and fault.joint is not None else -1,
        plant.encoder_detection, plant.following_error, plant.ss1_stop_speed, plant.ss1_time_max,
        fault.kind == "supply_loss", bus, plant.bus_capacitance, plant.undervoltage, plant.overvoltage,
        plant.stop_min, plant.stop_max, plant.stop_stiffness, plant.stop_damping, fault.hard_stops,
        plant.ground, plant.ground_stiffness, plant.ground_damping, fault.ground, plant.a2, plant.a3,
        out_q, out_dq, out_tau, out_v, out_sep, out_stop)
    sep = bool(np.all(np.isfinite(out_sep)))
    return RawPostFault(t=t0 + np.arange(n, dtype=float) * fault.dt, q=out_q, dq=out_dq, tau=out_tau, bus_voltage=out_v,
                        q_separation=out_sep[0].copy() if sep else None, dq_separation=out_sep[1].copy() if sep else None,
                        stop=out_stop, t_torque_off=float(t_off) if math.isfinite(t_off) else math.nan, trip=int(trip))


def post_fault_from_state(plant: PostFaultPlant, fault: Fault, q0: Any, dq0: Any, *,
                          ball_held: bool = True) -> RawPostFault:
    """:func:`post_fault` from one joint state (q0, dq0) [rad, rad/s] at t = 0, drives idle before it.

    For stopping data and checks of the plant: no recorded throw (a tracking law holds a zero
    reference torque), the ball in the hand (``ball_held``) for the whole horizon or not at all.
    """
    q, dq = np.array([q0], dtype=float), np.array([dq0], dtype=float)
    if q.shape != (1, 3) or dq.shape != (1, 3):
        raise FaultError(f"q0 and dq0 must be 3 joint values each, got shapes {np.shape(q0)} and {np.shape(dq0)}")
    motion = Motion(t0=0.0, T=1e-3, tau_motor=np.zeros((1, 3)), q=q, dq=dq,
                    t_separation=math.inf if ball_held else -1.0)
    return post_fault(plant, fault, motion, 0)


def fly_to_ground(p0: FloatArray, v0: FloatArray, spin: FloatArray, *, ball: Any, env: Any,
                  net: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
                  t_max: float = 15.0, samples: int = 200) -> tuple[FloatArray, FloatArray, float, float,
                                                                   float, FloatArray | None]:
    """Fly a ball from any release (forward, sideways, backwards) to the ground, Statcast frame, SI.

    The flight model of :func:`pitchbot.ball.flight.fly` (:func:`pitchbot.ball.flight_kernels.acceleration`:
    drag, Magnus lift, spin decay, wind), DOP853 (rtol 1e-9) to z = r; unlike :func:`~pitchbot.ball.flight.fly`
    it does not stop where the ball turns away from the plate.

    Returns
    -------
    path : ndarray, shape (samples, 3)
    landing : ndarray, shape (3,)
    landing_speed, flight_time : float
    net_speed : float
        Speed where the ball first leaves the box ``net`` (lower corner, upper corner; Statcast)
        [m/s]; NaN if it lands inside (or no box).
    net_point : ndarray, shape (3,), or None
    """
    from scipy.integrate import solve_ivp

    from pitchbot.ball import flight_kernels as fk
    from pitchbot.ball.flight import flight_params

    prm = flight_params(ball, env)
    r = float(prm.radius)
    omega = np.asarray(spin, dtype=float)
    if p0[2] <= r:
        raise FaultError(f"the ball leaves the hand {p0[2]:.3f} m above the field, not above its radius: "
                         "it starts on the ground")

    v0 = np.array(v0, dtype=float)
    if np.linalg.norm(v0) < 1e-3:
        # a ball let go by an arm at rest: the drag model needs a direction of motion (it divides
        # by the speed), and a ball starting to fall has it; 1 mm/s down moves the landing by < 1 mm
        v0 = v0 + np.array([0.0, 0.0, -1e-3])

    def rhs(t: float, s: FloatArray) -> FloatArray:
        return np.concatenate([s[3:], fk.acceleration(t, s[3:], omega, prm)])

    def ground(t: float, s: FloatArray) -> float:
        return float(s[2] - r)
    ground.terminal = True  # type: ignore[attr-defined]
    ground.direction = -1  # type: ignore[attr-defined]
    events: list[Any] = [ground]
    if net is not None:
        lo, hi = net
        for idx, bound, sgn in ((0, lo[0], -1.0), (0, hi[0], 1.0), (1, lo[1], -1.0), (1, hi[1], 1.0), (2, hi[2], 1.0)):
            def ev(t: float, s: FloatArray, idx: int = idx, bound: float = bound, sgn: float = sgn) -> float:
                return float(sgn * (s[idx] - bound))
            ev.direction = 1  # type: ignore[attr-defined]
            events.append(ev)
    res = solve_ivp(rhs, (0.0, t_max), np.concatenate([p0, v0]), method="DOP853", rtol=1e-9, atol=1e-9,
                    events=events, dense_output=True)
    if len(res.t_events[0]) == 0:
        raise FaultError(f"the ball is still flying after {t_max} s")
    tl = float(res.t_events[0][0])
    land = res.y_events[0][0]
    path = res.sol(np.linspace(0.0, tl, samples)).T[:, :3]
    net_speed, net_point = math.nan, None
    if net is not None:
        lo, hi = net
        inside = all(lo[i] <= p0[i] <= hi[i] for i in range(3))
        if not inside:
            net_speed, net_point = float(np.linalg.norm(v0)), np.array(p0, dtype=float)
        else:
            hits = [(float(te[0]), ye[0]) for te, ye in zip(res.t_events[1:], res.y_events[1:]) if len(te)]
            if hits:
                _te, ye = min(hits, key=lambda x: x[0])
                net_speed, net_point = float(np.linalg.norm(ye[3:])), ye[:3].copy()
    return path, land[:3].copy(), float(np.linalg.norm(land[3:])), tl, net_speed, net_point


def _impacts(plant: PostFaultPlant, raw: RawPostFault, arm: Any, dt: float) -> list[Impact]:
    out = []
    for j in range(3):
        e, peak, depth, t_pk = raw.stop[j]
        if peak > 0.0:
            k = min(round((t_pk - raw.t[0]) / dt), len(raw.t) - 1)
            side = "upper" if raw.q[k, j] > 0.5 * (plant.stop_min[j] + plant.stop_max[j]) else "lower"
            out.append(Impact(f"joint {j + 1} {side} stop", float(e), float(peak), float(depth), float(t_pk),
                              float(plant.absorber_energy[j])))
    # the mound: work into it per contact (−τ_ground·q̇), its peak; force from the depth of the deeper point
    p = -np.einsum("ij,ij->i", raw.tau[:, 3], raw.dq) * dt
    touching = np.any(raw.tau[:, 3] != 0.0, axis=1)
    if touching.any():
        w = np.where(touching, p, 0.0)
        run = np.zeros_like(w)
        acc = 0.0
        for i in range(len(w)):
            acc = acc + w[i] if touching[i] else 0.0
            run[i] = acc
        i_pk = int(np.argmax(run))
        frames = arm.link_frames(raw.q[touching])
        pts = frames[:, 2:4, :3, 3]  # elbow and tip, base frame
        gz = plant.ground[0] + plant.ground[1] * pts[..., 0] + plant.ground[2] * pts[..., 1] - pts[..., 2]
        depth = float(np.max(gz))
        out.append(Impact("mound", float(run[i_pk]), plant.ground_stiffness * max(depth, 0.0), depth,
                          float(raw.t[i_pk]), math.inf))
    return out


def run_fault(throw_result: Any, fault: Fault, *, plant: PostFaultPlant,
              rerun: Callable[[float], Any], ball_state: Callable[[FloatArray, FloatArray], tuple[FloatArray, ...]]
              ) -> FaultResult:
    """Simulate ``fault`` in the throw ``throw_result`` (:func:`pitchbot.throwing.throw.throw` delegates here).

    ``rerun(t_separation)`` re-runs the closed loop with the ball separating at that instant and
    returns its recorded :class:`pitchbot.throwing.sim.SimResult`; ``ball_state(q, dq)`` gives the
    ball's position, velocity and spin (Statcast frame) from the joint state.
    """
    r = throw_result
    arm = r.arm
    T = float(r.t[1] - r.t[0])
    t_sep = float(r.release.t)
    K = len(r.t)
    q_rec, dq_rec, tau_rec = r.q, r.dq, r.tau_motor
    sep_q = sep_dq = None
    if fault.kind in RELEASE_FAULTS:
        end = (K - 1) * T
        if fault.kind == "release_never":
            t_new, t_start = end - 1e-9, (fault.t if math.isfinite(fault.t) else t_sep)
        else:
            t_new = t_sep - fault.shift if fault.kind == "release_early" else t_sep + fault.shift
            if not 0.0 < t_new < end:
                raise FaultError(f"a {fault.label()} separates the ball at {t_new:.3f} s, outside the simulated "
                                 f"throw (0, {end:.3f}) s: choose a smaller shift")
            t_start = min(t_new, t_sep)
        s = rerun(t_new)
        rec = s.record
        q_rec, dq_rec, tau_rec = rec["q"][:, 0], rec["dq"][:, 0], rec["tau_ref"][:, 0]
        if fault.kind != "release_never":
            sep_q, sep_dq = s.q_release[0].copy(), s.dq_release[0].copy()
        t_sep_run = math.inf if fault.kind == "release_never" else t_new
    else:
        t_start, t_sep_run = fault.t, t_sep
        if fault.t > (K - 1) * T:
            raise FaultError(f"the fault at {fault.t:.3f} s is after the simulated throw (0–{(K - 1) * T:.3f} s)")
    k0 = min(math.floor(t_start / T + 1e-9), K - 1)
    motion = Motion(t0=float(r.t[0]), T=T, tau_motor=np.ascontiguousarray(tau_rec, dtype=float),
                    q=np.ascontiguousarray(q_rec, dtype=float), dq=np.ascontiguousarray(dq_rec, dtype=float),
                    t_separation=t_sep_run)
    raw = post_fault(plant, fault, motion, k0)
    if sep_q is None and raw.q_separation is not None:
        sep_q, sep_dq = raw.q_separation, raw.dq_separation
    if fault.kind in DRIVE_FAULTS and k0 * T >= t_sep:  # the ball left before the fault: as thrown
        sep_q, sep_dq = r.release.q, r.release.dq
    s_ = arm.safety
    ball = None
    if sep_q is not None and sep_dq is not None:
        p, v, w = ball_state(sep_q, sep_dq)
        net = (s_.net_min, s_.net_max)
        path, land, speed, tf, ns, npnt = fly_to_ground(p, v, w, ball=r.ball, env=r.env, net=net)
        ball = BallPath(t_separation=t_sep_run if fault.kind in RELEASE_FAULTS else t_sep, position=p, velocity=v,
                        spin=w, q=np.array(sep_q), dq=np.array(sep_dq), path=path, landing=land, landing_speed=speed, flight_time=tf, net_speed=ns,
                        net_point=npnt)
    moving = np.any(np.abs(raw.dq) > REST_SPEED, axis=1)
    last = int(np.nonzero(moving)[0][-1]) if moving.any() else -1
    t_fault = float(raw.t[0])
    rest = math.nan if last == len(raw.t) - 1 else float(raw.t[last + 1] - t_fault) if last >= 0 else 0.0
    q_all = np.concatenate([q_rec[:k0 + 1], raw.q])
    past = np.maximum(np.maximum(q_all.max(0) - arm.q_max, arm.q_min - q_all.min(0)), 0.0)
    stop_pen = raw.stop[:, 2].copy()
    impacts = _impacts(plant, raw, arm, fault.dt)
    # the sweep: the throw up to the fault, then the post-fault motion every 2 ms
    stride = max(1, round(2e-3 / fault.dt))
    qs = np.concatenate([q_rec[:k0 + 1:4], raw.q[::stride]])
    fr = arm.link_frames(qs)
    sweep = arm.to_statcast(fr[:, 1:4, :3, 3])
    dec = slice(None, None, max(1, round(1e-3 / fault.dt)))
    t_k = raw.tau
    brake_work = np.einsum("ij,ij->j", t_k[:, 1], raw.dq) * fault.dt
    stop_work = np.einsum("ij,ij->j", t_k[:, 2], raw.dq) * fault.dt
    msgs = []
    for i in impacts:
        if not i.ok:
            msgs.append(f"{i.what}: {i.energy:.0f} J into an absorber rated {i.rating:.0f} J "
                        f"({i.energy - i.rating:.0f} J over) at t = {i.t:.3f} s")
    if not math.isfinite(rest):
        msgs.append(f"still moving {fault.horizon:.1f} s after the fault")
    if ball is not None and math.isfinite(ball.net_speed) and ball.net_speed > s_.max_ball_speed_at_net:
        msgs.append(f"the ball reaches the nets at {ball.net_speed:.1f} m/s (rated {s_.max_ball_speed_at_net:.1f} m/s)")
    return FaultResult(
        fault=fault, t=raw.t[dec], q=raw.q[dec], dq=raw.dq[dec], tau_drive=t_k[dec, 0], tau_brake=t_k[dec, 1],
        tau_stop=t_k[dec, 2], tau_ground=t_k[dec, 3], bus_voltage=raw.bus_voltage[dec], t_torque_off=raw.t_torque_off,
        trip=TRIPS[raw.trip], travel_past_limit=past, travel_past_stop=stop_pen, impacts=impacts, time_to_rest=rest,
        ball=ball, sweep=sweep, brake_work=brake_work, stop_work=stop_work, messages=msgs)
