"""Closed-loop simulation of the throwing arm: plant, drives, sensors, controller (batched, SI).

Everything here is plain arrays and :class:`~pitchbot.arm.params.ArmParams`; the public
API (:mod:`pitchbot.throwing.throw`) builds these from an :class:`~pitchbot.arm.design.Arm` and a plan.
N throws run at once: states are (N, 3), and the true parameters may carry the batch axis
(one perturbed design per throw).

Plant
    q̈ = B(q)⁻¹ (τ − C(q, q̇) q̇ − F(q̇) − g(q)) from :func:`pitchbot.arm.dynamics.forward_dynamics`
    (Siciliano et al. 2009, §7.2–7.3, friction §8.3) with the TRUE parameters: ``held``
    (ball on the tip) until each throw's separation instant, ``free`` after it. An optional
    constant correction ΔB of the mass matrix removes the rotor's off-diagonal terms
    (I_m3 in B22, k_r3·I_m3 in B23) for the comparison with MuJoCo, whose armature is
    diagonal; ΔB is constant, so C and g are unchanged.
Drive (per joint, motor side; the convention of :mod:`pitchbot.arm.transmission`)
    the current reference r (motor-shaft torque) is saturated at ±τ_peak; the current loop
    is a first-order lag of time constant T_c = 1/(2π f_c), integrated in closed form within
    a control period, τ_m(s) = r + (τ_m(0) − r)·exp(−s/T_c); the voltage then caps what the
    current loop can force: |τ_m| ≤ T_v(ω_m), the torque of the largest current the bus
    voltage drives against back-EMF and resistance at the motor speed ω_m (the phasor
    equations of :mod:`pitchbot.arm.drives`, shared through :mod:`pitchbot.arm.drive_kernels`;
    motoring or braking by the sign of τ_m·ω_m; a drive without data has no voltage limit,
    today's rectangle); beyond the motor's maximum
    speed the voltage limit leaves no headroom, so the torque that would drive the motor
    faster fades linearly to zero over the next ``speed_band`` (5 %) of speed, while
    braking torque stays available; the joint receives τ = k_r·η·τ_m when the motor
    drives the load (τ_m·q̇ ≥ 0) and k_r·τ_m/η when the load back-drives it.
Compliant drive train (optional, ``Drive.spring``)
    the elastic-joint model of :mod:`pitchbot.arm.compliance` (Spong 1987): the state gains
    the motor angles θ (joint side, θ_m/k_r) and speeds; the drive's torque acts on the
    motors, J_m θ̈ = τ_gear(τ_m, θ̇) − F(θ̇) − τ_e, with the friction F and the drive rules above
    at the motor speed θ̇; the link sees only the gearbox torque, B_l(q) q̈ + C q̇ + g = τ_e,
    τ_e = spring, damper and backlash of δ = θ − q. B_l is the mass matrix without the rotors'
    spin inertia, so in the stiff limit the plant is the rigid one with the armature-only rotor
    model (``PlantConfig.armature_only``): the rotors' gyroscopic coupling (k_r3·I_m3 in B23) is
    neglected, as in Spong's reduced model. The encoders read θ (they are on the motors); the
    position trigger compares θ; the ball leaves with the link's (q, q̇). A throw starts at
    rest with each gearbox deflected by the static load g(q₀) (:func:`static_motor_angle`). With
    the links' first bending modes (:mod:`pitchbot.arm.compliance`) the spring k is the gearbox in
    series with the link tube's root hinge, k_g·k_h/(k_g + k_h): the same plant, softer springs.
Integration
    classical RK4 with a fixed step ``dt`` that divides the control period; the step that
    contains a throw's separation instant is split there, so the release state is the
    RK4 state at that exact instant.
Sensors
    encoder counts at the motor (resolution 2π/(counts·k_r) at the joint), floor
    quantisation after optional Gaussian noise in counts; velocity by filtered
    differentiation of the *tracking error* (backward difference at the control rate, then
    a first-order low-pass of cut-off f_v): q̇_est = q̇_d − LPF[Δe/T]. The desired velocity
    is known exactly, so the filter's lag acts only on the small error, not on the 40 rad/s
    of the throw (filtering q itself would lag by ~q̈/(2π f_v) ≈ 0.5 rad/s at release).
Controller (sampled at 1/T, one-sample computation delay by default)
    computed torque (Siciliano §8.5.2, eq. 8.57): u = B̂(q)(q̈_d + K_D ė + K_P e) + n̂(q, q̇)
    with the NOMINAL model (n̂ = Ĉq̇ + F̂ + ĝ, i.e. u is the nominal inverse dynamics at the
    measured state with the commanded acceleration); or the baseline PD + gravity
    compensation + plan feed-forward: u = τ_ff(t) − ĝ(q_d) + ĝ(q) + D(q_d)(K_P e + K_D ė),
    D = diag B̂(q_d) (decentralised gains scaled by the nominal joint inertia, Siciliano
    §8.3). K_P = ω_n², K_D = 2ζω_n (acceleration gains).
"""

from __future__ import annotations

import math
from contextlib import nullcontext
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from pitchbot.arm import drive_kernels as dk
from pitchbot.arm import dynamics as dyn
from pitchbot.arm import transmission
from pitchbot.arm.params import ArmParams
from pitchbot.ball.flight_kernels import threads_at_most

FloatArray = NDArray[np.float64]

__all__ = [
    "ControlLaw",
    "Drive",
    "JointSpring",
    "Reference",
    "SensorModel",
    "SimResult",
    "Trigger",
    "add_point_mass",
    "compliant",
    "joint_torque",
    "notch_coefficients",
    "rk4_open_loop",
    "scale_params",
    "simulate",
    "spring_torque",
    "static_motor_angle",
    "unlimited_voltage",
    "voltage_floor",
    "voltage_limit",
    "voltage_limit_torque",
]


# ----------------------------------------------------------------------------- parameter helpers
def add_point_mass(params: ArmParams, mass: float | FloatArray, point: FloatArray | None = None,
                   body: int = 2) -> ArmParams:
    """Parameters with a point mass rigidly added to one body (parallel-axis theorem).

    Parameters
    ----------
    params : ArmParams
        May carry a batch axis.
    mass : float or ndarray, shape (...)
        Point mass [kg].
    point : ndarray, shape (3,), optional
        Where, in DH frame ``body + 1`` [m]; default the frame's origin (the ball at the tip).
    body : int
        0-based body index (2 = link 3).

    Returns
    -------
    ArmParams
        Combined mass M = m + m_p, centre c' = (m c + m_p p)/M, inertia about c'
        I' = I + m(|d|²1 − d dᵀ) + m_p(|d_p|²1 − d_p d_pᵀ), d = c − c', d_p = p − c'
        (Siciliano §7.2.1).

    Examples
    --------
    >>> from pitchbot.arm.design import Arm
    >>> arm = Arm.default()
    >>> p = add_point_mass(arm.params(with_ball=False), arm.payload.ball_mass)
    >>> bool(np.allclose(p.inertia, arm.params(with_ball=True).inertia))
    True
    """
    point = np.zeros(3) if point is None else np.asarray(point, dtype=float)
    mp = np.asarray(mass, dtype=float)
    m = np.array(params.mass, dtype=float)
    com = np.array(params.com, dtype=float)
    inertia = np.array(params.inertia, dtype=float)
    shape = np.broadcast_shapes(m.shape[:-1], mp.shape)
    m = np.broadcast_to(m, shape + (3,)).copy()
    com = np.broadcast_to(com, shape + (3, 3)).copy()
    inertia = np.broadcast_to(inertia, shape + (3, 3, 3)).copy()
    mb, cb, ib = m[..., body], com[..., body, :], inertia[..., body, :, :]
    total = mb + mp
    c_new = (mb[..., None] * cb + mp[..., None] * point) / total[..., None]
    eye = np.eye(3)

    def shift(mass_: FloatArray, d: FloatArray) -> FloatArray:
        return mass_[..., None, None] * (np.einsum("...i,...i->...", d, d)[..., None, None] * eye
                                         - d[..., :, None] * d[..., None, :])

    i_new = ib + shift(mb, cb - c_new) + shift(np.broadcast_to(mp, mb.shape), point - c_new)
    m[..., body], com[..., body, :], inertia[..., body, :, :] = total, c_new, i_new
    return ArmParams.make(a2=params.a2, a3=params.a3, mass=m, com=com, inertia=inertia,
                          rotor_inertia=params.rotor_inertia, gear_ratio=params.gear_ratio,
                          viscous=params.viscous, coulomb=params.coulomb, gravity=params.gravity)


def scale_params(params: ArmParams, *, mass: FloatArray | float = 1.0, inertia: FloatArray | float = 1.0,
                 rotor: FloatArray | float = 1.0, viscous: FloatArray | float = 1.0,
                 coulomb: FloatArray | float = 1.0) -> ArmParams:
    """Parameters with body masses, body inertias, rotor inertias and friction scaled.

    Each factor broadcasts against its field's per-body/per-joint shape: a scalar, (3,), or
    (N, 3) for one perturbed design per throw. Centres of mass and geometry are unchanged.
    Scaling a body's mass and inertia by the same factor is the same as scaling its density.
    """
    def fac(x: FloatArray | float, zero_ok: bool = False) -> FloatArray:
        a = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(a)) or np.any(a < 0) or (not zero_ok and np.any(a == 0)):
            raise ValueError("scale factors must be finite and > 0 (≥ 0 for rotor inertia and friction), "
                             f"got {a.min():g}–{a.max():g}")
        return a

    # ArmParams fields broadcast against each other's batch shapes in the dynamics
    return ArmParams.make(
        a2=params.a2, a3=params.a3, mass=params.mass * fac(mass), com=params.com,
        inertia=params.inertia * fac(inertia)[..., None, None],
        rotor_inertia=params.rotor_inertia * fac(rotor, True), gear_ratio=params.gear_ratio,
        viscous=params.viscous * fac(viscous, True), coulomb=params.coulomb * fac(coulomb, True),
        gravity=params.gravity)


# ----------------------------------------------------------------------------- drive: voltage limit
def voltage_limit_torque(voltage: FloatArray, motor_speed: FloatArray, tau_m: FloatArray) -> FloatArray:
    """Motor torque magnitude [N·m] the bus voltage allows for ``tau_m`` at ``motor_speed`` [rad/s].

    :func:`pitchbot.arm.drive_kernels.voltage_torque` per joint, motoring where τ_m·ω_m > 0,
    braking otherwise; ``voltage`` is (3, 7) rows of :func:`pitchbot.arm.drives.voltage_row`.
    ∞ on a joint whose phase-voltage limit (column 3) is ∞ (no drive data).
    """
    v = np.asarray(voltage, dtype=float)
    sign = np.where(tau_m * motor_speed > 0.0, 1.0, -1.0)
    with np.errstate(invalid="ignore"):  # 0·∞ on the unlimited joints, replaced below
        lim = dk.voltage_torque(v[..., 0], v[..., 1], v[..., 2], v[..., 3], v[..., 4], v[..., 5], v[..., 6],
                                motor_speed, sign)
    return np.where(np.isinf(v[..., 3]), np.inf, lim)


def unlimited_voltage() -> FloatArray:
    """Voltage-limit rows (3, 7) of three joints without drive data: no limit (infinite phase voltage)."""
    row = np.array([1.0, 0.0, 0.0, np.inf, 1.0, 1.0, 0.0])
    return np.tile(row, (3, 1))


def voltage_limit(tau_m: FloatArray, motor_speed: FloatArray, voltage: FloatArray | None) -> FloatArray:
    """The motor torque the current loop delivers when it asks for ``tau_m`` [N·m]: clipped to ±T_v(ω_m)."""
    if voltage is None:
        return tau_m
    lim = voltage_limit_torque(voltage, motor_speed, tau_m)
    return np.where(np.isinf(lim), tau_m, np.clip(tau_m, -lim, lim))


#: Cells of :func:`voltage_floor`'s table, over motor speeds 0 to the motor's maximum.
VOLTAGE_FLOOR_CELLS = 256


def voltage_floor(voltage: FloatArray, speed_max: FloatArray) -> FloatArray:
    """The voltage-limit rows (3, 7) extended by a lower bound of the limit per speed cell (3, 8 + cells).

    Column 7 is cells / ω_max (a motor speed times it is its cell; faster ones take the full formula),
    columns 8… the bound in each cell: the motoring limit at the cell's top speed (+1e-9 for the
    rounding of the cell index), less 1e-6 of it. The limit never rises with speed and braking allows at least as much as motoring (the
    voltage a current needs, (s·R·i + λω)² + (ωL·i)², grows with ω and is smaller for s = −1; the
    saturation curve rises with current), so below the bound the limit cannot act and the compiled
    loop skips its square root and divisions; the 1e-6 covers its round-off, and a cell whose limit
    is below 1e-3 of the stall limit (near the no-load speed, where the root cancels) has bound 0.
    A joint without drive data (∞ voltage) or with a falling saturation curve has bound 0 (its rows
    are handled as before). The result is bit for bit that of the full formula.

    It depends on nothing but its two inputs and costs about 0.14 ms, which every closed-loop run
    paid: it is kept per input (their bytes the key, :data:`VOLTAGE_FLOOR_MEMO` entries at most) and a
    fresh copy returned.
    """
    v = np.ascontiguousarray(voltage, dtype=float)
    w_top = np.ascontiguousarray(speed_max, dtype=float)
    key = (VOLTAGE_FLOOR_CELLS, v.shape, v.tobytes(), w_top.shape, w_top.tobytes())
    hit = _FLOOR_MEMO.get(key)
    if hit is None:
        if len(_FLOOR_MEMO) >= VOLTAGE_FLOOR_MEMO:
            _FLOOR_MEMO.clear()
        hit = _FLOOR_MEMO[key] = _voltage_floor(v, w_top)
    return hit.copy()


#: Inputs :func:`voltage_floor` keeps its result for (one per drive: a few in any run).
VOLTAGE_FLOOR_MEMO = 64
_FLOOR_MEMO: dict[tuple[object, ...], FloatArray] = {}


def _voltage_floor(v: FloatArray, w_top: FloatArray) -> FloatArray:
    """:func:`voltage_floor`'s table, computed."""
    cells = VOLTAGE_FLOOR_CELLS
    top = w_top[:, None] * np.arange(1, cells + 1) / cells * (1.0 + 1e-9)
    floor = np.zeros((3, cells))
    ok = np.isfinite(v[:, 3]) & (v[:, 4] >= 0.0) & (v[:, 6] >= 0.0) & (w_top > 0.0)
    for j in np.flatnonzero(ok):
        res, flux, ind, v_max, kt, knee, slope = v[j]
        lim = dk.voltage_torque(res, flux, ind, v_max, kt, knee, slope, top[j], 1.0)
        stall = dk.voltage_torque(res, flux, ind, v_max, kt, knee, slope, 0.0, 1.0)
        floor[j] = np.where(lim >= 1e-3 * stall, lim * (1.0 - 1e-6), 0.0)
    scale = np.where(w_top > 0.0, cells / np.where(w_top > 0.0, w_top, 1.0), 0.0)
    return np.concatenate([v, scale[:, None], floor], axis=1)


# ----------------------------------------------------------------------------- drive
def joint_torque(tau_m: FloatArray, dq: FloatArray, gear_ratio: FloatArray, efficiency: FloatArray,
                 speed_max: FloatArray | None = None, speed_band: float = 0.05,
                 voltage: FloatArray | None = None) -> FloatArray:
    """Joint torque [N·m] delivered by motor-shaft torque ``tau_m`` at joint speed ``dq``.

    :func:`pitchbot.arm.transmission.joint_torque` (k_r·η·τ_m driving, k_r·τ_m/η back-driven,
    the inverse of :func:`pitchbot.arm.transmission.motor_torque`), after the speed envelope: with ω_m = k_r·q̇ beyond ``speed_max`` [rad/s, motor side] a torque that
    drives the motor faster (τ_m·ω_m > 0) is multiplied by max(0, 1 − (|ω_m|/ω_max − 1)/band).
    With ``voltage`` (3, 7), the voltage limit :func:`voltage_limit` comes first.
    """
    tau_m = voltage_limit(tau_m, dq * gear_ratio, voltage)
    if speed_max is not None:
        w = dq * gear_ratio
        fade = np.clip(1.0 - (np.abs(w) / speed_max - 1.0) / speed_band, 0.0, 1.0)
        tau_m = np.where(tau_m * w > 0.0, tau_m * fade, tau_m)
    return transmission.joint_torque(tau_m, dq, gear_ratio, efficiency)


@dataclass(frozen=True, eq=False)
class Drive:
    """The true drives and plant-side constants of a simulation (SI, motor side where stated).

    Attributes
    ----------
    held, free : ArmParams or DynamicsModel
        True parameters with and without the ball (may carry a batch axis N); prepared
        (:func:`pitchbot.arm.dynamics.prepare`) once per simulation if given as parameters.
    gear_ratio, efficiency : ndarray, shape (3,) or (N, 3)
        True k_r and η.
    torque_peak : ndarray, shape (3,) or (N, 3)
        Motor-shaft peak torque [N·m]: the current reference is saturated here.
    speed_max : ndarray, shape (3,) or (N, 3)
        Motor-shaft maximum speed [rad/s] (speed envelope, see :func:`joint_torque`).
    current_time_constant : float
        T_c [s] of the current (torque) loop; 0 = ideal.
    speed_band : float
        Fraction of ``speed_max`` over which driving torque fades to zero.
    delta_b : ndarray, shape (3, 3), optional
        Constant mass-matrix correction (armature-only variant), see module docstring.
    voltage : ndarray, shape (3, 7), optional
        Per joint the constants of the voltage limit (:func:`pitchbot.arm.drives.voltage_row`;
        a row with an infinite phase voltage, column 3, is unlimited); None = no voltage limit.
    joint_torque_input : bool
        If True the input is joint torque applied directly (open-loop replay): no saturation,
        lag, speed envelope or efficiency.
    spring : JointSpring, optional
        A compliant drive train (:func:`compliant` builds it); ``held`` and ``free`` are then
        the link side alone (no rotor inertia, no friction: both are the motors').
    """

    held: dyn.Model
    free: dyn.Model
    gear_ratio: FloatArray
    efficiency: FloatArray
    torque_peak: FloatArray
    speed_max: FloatArray
    current_time_constant: float = 0.0
    speed_band: float = 0.05
    delta_b: FloatArray | None = None
    joint_torque_input: bool = False
    voltage: FloatArray | None = None
    spring: JointSpring | None = None


@dataclass(frozen=True, eq=False)
class JointSpring:
    """The gearboxes between motors and links, and the motors as their own bodies (SI, joint side).

    Attributes
    ----------
    stiffness, damping : ndarray, shape (3,) or (N, 3)
        k [N·m/rad] and c [N·m·s/rad] of each gearbox, or of the gearbox in series with its link's
        bending hinge (:mod:`pitchbot.arm.compliance`).
    backlash : ndarray, shape (3,)
        Total play β [rad].
    motor_inertia : ndarray, shape (3,) or (N, 3)
        J_m = k_r²·I_m [kg·m²]: rotor plus gearbox input, reflected to the joint.
    viscous, coulomb : ndarray, shape (3,) or (N, 3)
        The motors' friction reflected to the joint side [N·m·s/rad], [N·m] (the rigid
        model's joint friction, which is the motor shaft's, :meth:`pitchbot.arm.design.Arm.params`).
    """

    stiffness: FloatArray
    damping: FloatArray
    backlash: FloatArray
    motor_inertia: FloatArray
    viscous: FloatArray
    coulomb: FloatArray


def spring_torque(delta: FloatArray, ddelta: FloatArray, stiffness: FloatArray, damping: FloatArray,
                  backlash: FloatArray) -> FloatArray:
    """Gearbox torque on the link τ_e [N·m] at deflection δ = θ − q [rad] and its rate [rad/s].

    The dead zone of :mod:`pitchbot.arm.compliance`: zero inside |δ| ≤ β/2, beyond it
    k(δ ∓ β/2) + cδ̇, clipped so that a contact pushes and never pulls (no clip for β = 0).
    """
    half = 0.5 * np.asarray(backlash, dtype=float)
    lin = stiffness * (delta - np.sign(delta) * half) + damping * ddelta
    out = np.where(delta > half, np.maximum(lin, 0.0), np.where(delta < -half, np.minimum(lin, 0.0), 0.0))
    return np.where(half > 0.0, out, stiffness * delta + damping * ddelta)


def static_motor_angle(spring: JointSpring, q: FloatArray, load: FloatArray) -> FloatArray:
    """Motor angles θ [rad] (N, 3) holding the link at rest at ``q`` against the joint torque ``load``
    [N·m]: θ = q + load/k + sign(load)·β/2 (the teeth on the side that carries it)."""
    return np.asarray(q + load / spring.stiffness + np.sign(load) * 0.5 * spring.backlash, dtype=float)


def compliant(drive: Drive, stiffness: FloatArray, damping: FloatArray, backlash: FloatArray) -> Drive:
    """The rigid ``drive`` with its gearboxes made compliant (:class:`JointSpring`).

    ``drive.held`` and ``drive.free`` must be :class:`~pitchbot.arm.params.ArmParams`: their rotor
    inertia and friction move to the motors (J_m = k_r²·I_m), the links keep the rest. The
    armature-only correction ``delta_b`` is dropped (the compliant links have no rotor terms).
    """
    from dataclasses import replace

    if not (isinstance(drive.held, ArmParams) and isinstance(drive.free, ArmParams)):
        raise ValueError("compliant() needs the drive's held and free models as ArmParams (not prepared models)")
    free = drive.free

    def link(p: ArmParams) -> ArmParams:
        z = np.zeros_like(p.rotor_inertia)
        return ArmParams.make(a2=p.a2, a3=p.a3, mass=p.mass, com=p.com, inertia=p.inertia, rotor_inertia=z,
                              gear_ratio=p.gear_ratio, viscous=z, coulomb=z, gravity=p.gravity)

    k = np.asarray(stiffness, dtype=float)
    if np.any(~np.isfinite(k)) or np.any(k <= 0):
        raise ValueError(f"gearbox stiffness must be finite and > 0 N·m/rad, got {k}")
    jm = np.asarray(free.gear_ratio ** 2 * free.rotor_inertia, dtype=float)
    if np.any(jm <= 0):
        raise ValueError("a compliant joint needs its motor's inertia: rotor_inertia must be > 0 on every joint")
    spring = JointSpring(stiffness=k, damping=np.asarray(damping, dtype=float),
                         backlash=np.asarray(backlash, dtype=float), motor_inertia=jm,
                         viscous=np.asarray(free.viscous, dtype=float), coulomb=np.asarray(free.coulomb, dtype=float))
    if spring.backlash.shape != (3,) or np.any(spring.backlash < 0):
        raise ValueError(f"backlash must be 3 numbers ≥ 0 rad, got {spring.backlash}")
    return replace(drive, held=link(drive.held), free=link(free), delta_b=None, spring=spring)


def _accel(drive: Drive, params: dyn.DynamicsModel, q: FloatArray, dq: FloatArray, tau_in: FloatArray
           ) -> FloatArray:
    sp = drive.spring
    if sp is not None:  # state (link q, motor θ): the drive acts on the motor, the gearbox on the link
        ql, th, wl, wm = q[..., :3], q[..., 3:], dq[..., :3], dq[..., 3:]
        tau_e = spring_torque(th - ql, wm - wl, sp.stiffness, sp.damping, sp.backlash)
        tau_g = tau_in if drive.joint_torque_input else joint_torque(
            tau_in, wm, drive.gear_ratio, drive.efficiency, drive.speed_max, drive.speed_band, drive.voltage)
        ddm = (tau_g - sp.viscous * wm - sp.coulomb * np.sign(wm) - tau_e) / sp.motor_inertia
        return np.concatenate([dyn.forward_dynamics(params, ql, wl, tau_e), ddm], axis=-1)
    if drive.joint_torque_input:
        tau = tau_in
    else:
        tau = joint_torque(tau_in, dq, drive.gear_ratio, drive.efficiency, drive.speed_max, drive.speed_band,
                           drive.voltage)
    if drive.delta_b is None:
        return dyn.forward_dynamics(params, q, dq, tau)
    b = dyn.mass_matrix(params, q) + drive.delta_b
    h = dyn.inverse_dynamics(params, q, dq, np.zeros_like(q))
    out: FloatArray = np.linalg.solve(b, (tau - h)[..., None])[..., 0].astype(float, copy=False)
    return out


def _input(drive: Drive, r: FloatArray, a0: FloatArray, s: FloatArray | float) -> FloatArray:
    """Motor torque s seconds into a control period (closed-form first-order lag)."""
    if drive.joint_torque_input or drive.current_time_constant <= 0.0:
        return r
    return r + (a0 - r) * np.exp(-np.asarray(s) / drive.current_time_constant)


def _rk4(drive: Drive, params: dyn.DynamicsModel, q: FloatArray, dq: FloatArray, r: FloatArray, a0: FloatArray,
         s0: FloatArray | float, h: FloatArray | float) -> tuple[FloatArray, FloatArray]:
    """One classical RK4 step of (q, q̇) with the drive input known in time (Hairer et al. I, §II.1)."""
    hh = 0.5 * h
    k1v = _accel(drive, params, q, dq, _input(drive, r, a0, s0))
    k1q = dq
    tin = _input(drive, r, a0, s0 + hh)
    k2q = dq + hh * k1v
    k2v = _accel(drive, params, q + hh * k1q, k2q, tin)
    k3q = dq + hh * k2v
    k3v = _accel(drive, params, q + hh * k2q, k3q, tin)
    k4q = dq + h * k3v
    k4v = _accel(drive, params, q + h * k3q, k4q, _input(drive, r, a0, s0 + h))
    h6 = h / 6.0
    return q + h6 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q), dq + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)


# ----------------------------------------------------------------------------- controller and sensors
@dataclass(frozen=True, eq=False)
class Reference:
    """The desired motion at the control samples t_k = k·T (same for every throw).

    Attributes
    ----------
    q, dq, ddq : ndarray, shape (K, 3)
        Desired joint state [rad, rad/s, rad/s²].
    tau_ff : ndarray, shape (K, 3)
        Feed-forward joint torque [N·m] (nominal inverse dynamics along the plan).
    g_d : ndarray, shape (K, 3)
        Nominal gravity torque at q_d [N·m] (PD baseline).
    inertia_d : ndarray, shape (K, 3)
        diag B̂(q_d) [kg·m²] (PD baseline gains).
    held : ndarray of bool, shape (K,)
        Whether the nominal model has the ball on the tip at t_k.
    """

    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    tau_ff: FloatArray
    g_d: FloatArray
    inertia_d: FloatArray
    held: NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class ControlLaw:
    """Controller constants (nominal model and gains).

    Attributes
    ----------
    law : {"computed_torque", "pd_gravity"}
    kp, kd : ndarray, shape (3,)
        Acceleration gains K_P = ω_n² [1/s²], K_D = 2ζω_n [1/s].
    nominal_held, nominal_free : ArmParams or DynamicsModel
        The controller's model with and without the ball (single design).
    gear_ratio, efficiency : ndarray, shape (3,)
        Nominal drive constants used to turn joint torque into a current reference.
    period : float
        Control period T [s].
    delay : int
        Computation delay in samples (0 or 1): the command from the measurement at t_k is
        applied from t_{k+delay}.
    notch : ndarray, shape (3, 3), optional
        A notch on each joint's motor-torque command at its gearbox mode, before the current
        limit; rows (k [N·m/rad], J_m [kg·m²], Q) per joint. Each sample the mode is the
        two-inertia frequency f₀ = √(k(1/J_m + 1/J_l))/2π with J_l = B̂_jj(q_m) − J_m at the
        measured pose (the link's inertia moves the mode: joint 1's from ~210 Hz reaching out to
        ~400 Hz hanging down), capped at 0.45 of the control rate, and the filter is the biquad of
        :func:`notch_coefficients`; None = no notch.
    """

    law: Literal["computed_torque", "pd_gravity"]
    kp: FloatArray
    kd: FloatArray
    nominal_held: dyn.Model
    nominal_free: dyn.Model
    gear_ratio: FloatArray
    efficiency: FloatArray
    period: float
    delay: int = 1
    notch: FloatArray | None = None


def notch_coefficients(freq_hz: FloatArray, quality: FloatArray | float, rate_hz: float) -> FloatArray:
    """Biquad notch filters (..., 5) = (b0, b1, b2, a1, a2), a0 = 1.

    H(z) = (1 − 2cos ω₀ z⁻¹ + z⁻²)/((1 + α) − 2cos ω₀ z⁻¹ + (1 − α) z⁻²), ω₀ = 2π f₀/f_s,
    α = sin ω₀/(2Q) (R. Bristow-Johnson, "Cookbook formulae for audio EQ biquad filter
    coefficients", notch): unit gain at DC and Nyquist, zero at f₀, −3 dB bandwidth f₀/Q.
    """
    w0 = 2.0 * np.pi * np.asarray(freq_hz, dtype=float) / rate_hz
    qual = np.asarray(quality, dtype=float)
    if np.any(~np.isfinite(w0)) or np.any(w0 <= 0) or np.any(w0 >= np.pi) or np.any(~(qual > 0)):
        raise ValueError(f"notch frequencies must lie in (0, {rate_hz / 2:g}) Hz and Q > 0, got {freq_hz} Hz, Q = {quality}")
    alpha = np.sin(w0) / (2.0 * qual)
    a0 = 1.0 + alpha
    c = -2.0 * np.cos(w0)
    return np.stack([1.0 / a0, c / a0, 1.0 / a0, c / a0, (1.0 - alpha) / a0], axis=-1)


#: The notch's highest centre frequency, as a fraction of the control rate (below Nyquist).
NOTCH_CAP = 0.45


def notch_frequency(notch: FloatArray, b_diag: FloatArray, rate_hz: float) -> FloatArray:
    """The scheduled notch frequency [Hz] (..., 3) from ``notch`` rows (k, J_m, Q) and diag B̂(q_m)."""
    k, jm = notch[:, 0], notch[:, 1]
    jl = np.maximum(b_diag - jm, 1e-6 * jm)  # the link's own inertia; floored: a notch needs a finite mode
    return np.asarray(np.minimum(np.sqrt(k * (1.0 / jm + 1.0 / jl)) / (2.0 * np.pi), NOTCH_CAP * rate_hz), dtype=float)


def _notch_step(coef: FloatArray, x: FloatArray, state: FloatArray) -> FloatArray:
    """One sample of the notch on x (N, 3) with coefficients (N, 3, 5); ``state`` (4, N, 3) =
    x[k−1], x[k−2], y[k−1], y[k−2], updated."""
    y = (coef[..., 0] * x + coef[..., 1] * state[0] + coef[..., 2] * state[1] - coef[..., 3] * state[2]
         - coef[..., 4] * state[3])
    state[1], state[0], state[3], state[2] = state[0], x, state[2], y
    return np.asarray(y, dtype=float)


@dataclass(frozen=True, eq=False)
class SensorModel:
    """Encoders and velocity estimation.

    Attributes
    ----------
    resolution : ndarray, shape (3,), or None
        Joint-side encoder step 2π/(counts·k_r) [rad]; None = exact positions.
    noise_counts : float
        Standard deviation of Gaussian position noise [counts] before quantisation.
    velocity_alpha : float or None
        Low-pass coefficient α = 1 − exp(−2π f_v T) of the error-derivative filter; None =
        the true velocity is measured (ideal sensor).
    """

    resolution: FloatArray | None
    noise_counts: float = 0.0
    velocity_alpha: float | None = None


@dataclass(frozen=True, eq=False)
class SimResult:
    """What a batched simulation returns (true states unless stated).

    Attributes
    ----------
    q_release, dq_release : ndarray, shape (N, 3)
        True joint state at each throw's separation instant.
    t : ndarray, shape (K,)
        Control sample times [s].
    sq_error_sum, max_abs_error : ndarray, shape (N, 3)
        Σ_k e_k² and max_k |e_k| of the true tracking error e = q_d − q [rad²], [rad].
    error_release : ndarray, shape (N, 3)
        q_d − q at the sample just before separation [rad].
    saturated_samples, overspeed_samples, joint_speed_samples : ndarray of int, shape (N, 3)
        Samples with the current reference saturated at ±τ_peak (the current limit); with
        |k_r·q̇| above the motor's maximum speed; with |q̇| above the joint speed limit ``dq_limit``.
    voltage_saturated_samples : ndarray of int, shape (N, 3)
        Samples whose applied reference exceeds what the bus voltage allows at the true motor
        speed at t_k (the voltage limit, :func:`voltage_limit`): that torque is not delivered.
    q_min_reached, q_max_reached : ndarray, shape (N, 3)
        Extremes of the true q over the samples [rad].
    peak_motor_torque : ndarray, shape (N, 3)
        max |current reference| [N·m, motor side].
    q_end, dq_end : ndarray, shape (N, 3)
        True state at the last sample.
    record : dict of ndarray or None
        Per-sample arrays (K, N, 3) when ``record=True``: ``q``, ``dq``, ``q_meas``, ``dq_est``,
        ``u`` (joint torque command), ``tau_ref`` (saturated motor-shaft reference, the one
        applied), ``tau_joint`` (joint torque delivered at t_k), ``q_motor``, ``dq_motor``
        (the motors' state, joint side; the links' on a rigid plant).
    t_fire, t_separation : ndarray, shape (N,), or None
        When each release fired and when its ball separated [s] (NaN if it never fired).
    q_motor_release, dq_motor_release : ndarray, shape (N, 3), or None
        The motors' state θ, θ̇ (joint side) at separation: what the encoders see; equal to the
        links' on a rigid plant. The elastic part of the release is dq_release − dq_motor_release.
    """

    q_release: FloatArray
    dq_release: FloatArray
    t: FloatArray
    sq_error_sum: FloatArray
    max_abs_error: FloatArray
    error_release: FloatArray
    saturated_samples: NDArray[np.int64]
    overspeed_samples: NDArray[np.int64]
    joint_speed_samples: NDArray[np.int64]
    q_min_reached: FloatArray
    q_max_reached: FloatArray
    peak_motor_torque: FloatArray
    q_end: FloatArray
    dq_end: FloatArray
    voltage_saturated_samples: NDArray[np.int64]
    record: dict[str, FloatArray] | None = field(default=None)
    t_fire: FloatArray | None = field(default=None)
    t_separation: FloatArray | None = field(default=None)
    q_motor_release: FloatArray | None = field(default=None)
    dq_motor_release: FloatArray | None = field(default=None)


#: The per-sample arrays of ``SimResult.record``: true link state, measured state, joint torque
#: command, applied motor reference, delivered joint torque, true motor state (= the link's if rigid).
RECORD_KEYS = ("q", "dq", "q_meas", "dq_est", "u", "tau_ref", "tau_joint", "q_motor", "dq_motor")


# ----------------------------------------------------------------------------- release triggers
@dataclass(frozen=True, eq=False)
class Trigger:
    """When each throw's release fires; the ball separates ``delay`` after it (SI).

    Attributes
    ----------
    mode : {"time", "position", "predict"}
        "time": at ``t_fire``. "position": hardware position-compare, the instant the TRUE
        angle of ``joint`` crosses ``threshold`` moving in ``direction`` (±1) after ``arm_time``
        (an encoder comparator runs at the count rate; the crossing is found inside the RK4
        step by cubic Hermite interpolation of (q, q̇), and the step is redone split at the
        separation if it falls inside it). "predict": at each control sample from
        ``arm_time`` on, the measured deviation from the reference, carried to the planned
        release ``t_target`` (δq + δq̇·(t_target − t_k), δq̇), gives the release-time
        correction s = −gain·δx that brings the predicted plate crossing back to the target
        (gain = Jᵀd/|d|², J = ∂plate/∂(q, q̇), d = ∂plate/∂t along the plan: the least-squares
        time shift); the release fires at t_target + s − ``compensate``, or as soon as the
        computation allows (``ready`` samples after the measurement) if that is already past.
    delay : ndarray, shape (N,)
        Fire-to-separation time of each throw [s] (the mechanism's random dead time plus its
        opening to the separation force, :mod:`pitchbot.arm.release`).
    """

    mode: Literal["time", "position", "predict"]
    delay: FloatArray
    t_fire: float = math.nan
    joint: int = 0
    threshold: float = 0.0
    direction: float = 1.0
    arm_time: float = 0.0
    gain: FloatArray = field(default_factory=lambda: np.zeros(6))
    t_target: float = 0.0
    compensate: float = 0.0
    ready: int = 1

    @property
    def code(self) -> int:
        return {"time": 0, "position": 1, "predict": 2}[self.mode]


def _predict_fire(trig: Trigger, ref: Reference, k: int, T: float, q_m: FloatArray, dq_m: FloatArray
                  ) -> tuple[NDArray[np.bool_], FloatArray]:
    """Numpy twin of the compiled predicting trigger at sample k: (fire now?, fire time)."""
    t_k = k * T
    dq_e = dq_m - ref.dq[k]
    dx = np.concatenate([q_m - ref.q[k] + dq_e * (trig.t_target - t_k), dq_e], axis=-1)
    t_cmd = trig.t_target - dx @ trig.gain - trig.compensate
    ready = t_k + trig.ready * T
    return (t_cmd < ready + T) & (t_k >= trig.arm_time), np.maximum(t_cmd, ready)


def _hermite_crossing(x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float) -> FloatArray:
    """u ∈ [0, 1] where the cubic Hermite x(u) through (x0, h·v0), (x1, h·v1) crosses 0 upward
    (x0 < 0 ≤ x1; bisection, 40 halvings: h·1e-12)."""
    lo, hi = np.zeros_like(x0), np.ones_like(x0)
    for _ in range(40):
        u = 0.5 * (lo + hi)
        u2, u3 = u * u, u * u * u
        x = (2 * u3 - 3 * u2 + 1) * x0 + (u3 - 2 * u2 + u) * h * v0 + (-2 * u3 + 3 * u2) * x1 + (u3 - u2) * h * v1
        up = x >= 0.0
        hi, lo = np.where(up, u, hi), np.where(up, lo, u)
    return 0.5 * (lo + hi)


def _command(ctrl: ControlLaw, nominal_models: tuple[dyn.DynamicsModel, dyn.DynamicsModel], ref: Reference,
             k: int, q_m: FloatArray, dq_m: FloatArray) -> FloatArray:
    e = ref.q[k] - q_m
    de = ref.dq[k] - dq_m
    fb = ctrl.kp * e + ctrl.kd * de
    nominal = nominal_models[0] if ref.held[k] else nominal_models[1]
    if ctrl.law == "computed_torque":
        return dyn.inverse_dynamics(nominal, q_m, dq_m, ref.ddq[k] + fb)
    return ref.tau_ff[k] - ref.g_d[k] + dyn.gravity_torque(nominal, q_m) + ref.inertia_d[k] * fb


def simulate(drive: Drive, ctrl: ControlLaw, sensors: SensorModel, ref: Reference, q0: FloatArray,
             dq0: FloatArray, t_separation: FloatArray | None, *, substeps: int, dq_limit: FloatArray,
             rng: np.random.Generator | None = None, record: bool = False,
             engine: Literal["auto", "numba", "numpy"] = "auto", trigger: Trigger | None = None) -> SimResult:
    """Run N closed-loop throws for the K samples of ``ref``.

    Parameters
    ----------
    drive : Drive
    ctrl : ControlLaw
    sensors : SensorModel
    ref : Reference
        K samples at the control period ``ctrl.period``.
    q0, dq0 : ndarray, shape (N, 3)
        True initial state (of the links; with a compliant drive the motors start at
        :func:`static_motor_angle` of the gravity load, moving with the links).
    t_separation : ndarray, shape (N,) or None
        When each ball actually leaves the tip [s]; within (0, (K − 1)·T). None with a
        ``trigger`` (the loop finds the separation).
    substeps : int
        RK4 steps per control period (dt = T / substeps).
    dq_limit : ndarray, shape (3,)
        Joint speed limits to count violations against [rad/s].
    rng : numpy.random.Generator, optional
        Needed if ``sensors.noise_counts > 0``.
    record : bool
        Keep per-sample arrays (memory K·N·3 per array: for single throws and plots).
    engine : {"auto", "numba", "numpy"}
        "auto" runs the compiled loop (numba, parallel over throws) when numba is installed and
        the case allows it (no ΔB, drive input), else the vectorised numpy loop; both compute
        the same thing, sensor noise included: both draw it from ``rng`` in the same order
        (sample by sample, each an (N, 3) draw), so one seed gives both the same noise. The
        compiled loop draws a run's noise before it starts: K·N·3 doubles (137 MB for 1,400
        samples × 4,096 throws).
    trigger : Trigger, optional
        Fire the release in the loop (position or predicting trigger); a "time" trigger is the
        same as ``t_separation = t_fire + delay``.

    Returns
    -------
    SimResult
    """
    if engine not in ("auto", "numba", "numpy"):
        raise ValueError(f"engine must be 'auto', 'numba' or 'numpy', got {engine!r}")
    compiled_ok = drive.delta_b is None and not drive.joint_torque_input
    if engine == "numba" and not (HAVE_NUMBA and compiled_ok):
        raise ValueError("engine='numba' needs numba, and supports neither a mass-matrix correction nor "
                         "joint-torque input: use engine='numpy' or 'auto'")
    q = np.array(q0, dtype=float)
    dq = np.array(dq0, dtype=float)
    n = q.shape[0]
    K = ref.q.shape[0]
    T = float(ctrl.period)
    if not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer (RK4 steps per control period), got {substeps!r}")
    dt = T / substeps
    trig_code = 0
    if trigger is not None:
        trig_code = trigger.code
        delay = np.asarray(trigger.delay, dtype=float)
        if delay.shape != (n,) or np.any(delay < 0) or not np.all(np.isfinite(delay)):
            raise ValueError(f"trigger delays must be finite, ≥ 0 and of shape ({n},), got {delay.shape}")
        t_separation = (trigger.t_fire + delay) if trig_code == 0 else np.full(n, np.inf)
    if t_separation is None:
        raise ValueError("give t_separation or a trigger")
    ts = np.array(t_separation, dtype=float)
    if ts.shape != (n,):
        raise ValueError(f"t_separation must have shape ({n},), got {ts.shape}")
    if trig_code == 0 and (np.any(ts <= 0.0) or np.any(ts >= (K - 1) * T)):
        raise ValueError(f"separation times must be inside the simulated span (0, {(K - 1) * T:.4f}) s; got "
                         f"{ts.min():.4f}–{ts.max():.4f} s")
    if sensors.noise_counts > 0 and rng is None:
        raise ValueError("sensor noise needs a random generator: pass rng")
    if ctrl.delay not in (0, 1):
        raise ValueError(f"computation delay must be 0 or 1 sample, got {ctrl.delay!r}")
    sp = drive.spring
    # the motors start where they hold the link still against gravity, ball on the tip
    th0 = None if sp is None else static_motor_angle(sp, q, dyn.gravity_torque(drive.held, q))

    if engine != "numpy" and HAVE_NUMBA and compiled_ok:
        return _simulate_compiled(drive, ctrl, sensors, ref, q, dq, ts, substeps, dq_limit, record, trigger, th0,
                                  rng)
    if th0 is not None:  # the state becomes (link, motor): q[:, :3] the links, q[:, 3:] the motors
        q = np.concatenate([q, th0], axis=1)
        dq = np.concatenate([dq, dq], axis=1)
    enc = 3 if sp is not None else 0  # where the encoders (on the motors) read the state
    t_fire = np.full(n, np.nan) if trigger is None or trig_code != 0 else np.full(n, trigger.t_fire)

    q_rel = np.full((n, 3), np.nan)
    dq_rel = np.full((n, 3), np.nan)
    err_rel = np.full((n, 3), np.nan)
    sq = np.zeros((n, 3))
    emax = np.zeros((n, 3))
    sat = np.zeros((n, 3), dtype=np.int64)
    over = np.zeros((n, 3), dtype=np.int64)
    jspeed = np.zeros((n, 3), dtype=np.int64)
    vsat = np.zeros((n, 3), dtype=np.int64)
    qlo = q[:, :3].copy()
    qhi = q[:, :3].copy()
    peak = np.zeros((n, 3))
    q_mrel = np.full((n, 3), np.nan)
    dq_mrel = np.full((n, 3), np.nan)
    rec = {k: np.empty((K, n, 3)) for k in RECORD_KEYS} if record else None

    kr_nom, eta_nom = ctrl.gear_ratio, ctrl.efficiency
    held, free = dyn.prepare(drive.held), dyn.prepare(drive.free)  # once: the loop below evaluates them K·4·substeps times
    nominal = (dyn.prepare(ctrl.nominal_held), dyn.prepare(ctrl.nominal_free))
    kr_true = np.broadcast_to(drive.gear_ratio, (n, 3))
    tpk = np.broadcast_to(drive.torque_peak, (n, 3))
    smax = np.broadcast_to(drive.speed_max, (n, 3))
    res = sensors.resolution
    e_prev: FloatArray | None = None
    de_f = np.zeros((n, 3))
    r_prev: FloatArray | None = None
    a = np.zeros((n, 3))  # current-loop output at the start of the period (motor side)

    for k in range(K):
        t_k = k * T
        ql, wl = q[:, :3], dq[:, :3]  # the links
        qe, we = q[:, enc:enc + 3], dq[:, enc:enc + 3]  # what the encoders are on (the motors)
        # -- measure
        if res is None:
            q_m = qe
        else:
            noisy = qe if sensors.noise_counts <= 0 else qe + sensors.noise_counts * res * rng.standard_normal(qe.shape)  # type: ignore[union-attr]  # checked above
            q_m = np.floor(noisy / res) * res
        if sensors.velocity_alpha is None:
            dq_m = we
        else:
            e_m = ref.q[k] - q_m
            if e_prev is not None:
                de_f = de_f + sensors.velocity_alpha * ((e_m - e_prev) / T - de_f)
            e_prev = e_m
            dq_m = ref.dq[k] - de_f
        if trig_code == 2:  # -- the predicting release trigger (software, at the control samples)
            assert trigger is not None
            now, tf = _predict_fire(trigger, ref, k, T, q_m, dq_m)
            now &= np.isnan(t_fire)
            t_fire[now] = tf[now]
            ts[now] = tf[now] + trigger.delay[now]
        # -- control
        u = _command(ctrl, nominal, ref, k, q_m, dq_m)
        if drive.joint_torque_input:
            r_new = u
        else:
            cmd = transmission.motor_torque(u, dq_m, kr_nom, eta_nom)
            if ctrl.notch is not None:
                if k == 0:  # at rest before t = 0: the filter holds the first command
                    notch_state = np.broadcast_to(cmd, (4,) + cmd.shape).copy()
                b_diag = np.diagonal(dyn.mass_matrix(nominal[0] if ref.held[k] else nominal[1], q_m), axis1=-2, axis2=-1)
                f0 = notch_frequency(ctrl.notch, b_diag, 1.0 / T)
                cmd = _notch_step(notch_coefficients(f0, ctrl.notch[:, 2], 1.0 / T), cmd, notch_state)
            r_new = np.clip(cmd, -tpk, tpk)
            sat += np.abs(cmd) > tpk
        if r_prev is None:  # the arm was holding this pose before t = 0
            r_prev = r_new
            a = r_new.copy()
        r = r_new if ctrl.delay == 0 else r_prev
        r_prev = r_new
        # -- bookkeeping on the true state at t_k (the drive limits at the motor's speed)
        e = ref.q[k] - ql
        sq += e * e
        np.maximum(emax, np.abs(e), out=emax)
        over += np.abs(we * kr_true) > smax
        jspeed += np.abs(wl) > dq_limit
        if drive.voltage is not None and not drive.joint_torque_input:
            vsat += np.abs(r) > voltage_limit_torque(drive.voltage, we * kr_true, r)
        np.minimum(qlo, ql, out=qlo)
        np.maximum(qhi, ql, out=qhi)
        np.maximum(peak, np.abs(r), out=peak)
        if rec is not None:
            rec["q"][k], rec["dq"][k], rec["q_meas"][k], rec["dq_est"][k] = ql, wl, q_m, dq_m
            rec["u"][k], rec["tau_ref"][k] = u, r
            rec["q_motor"][k], rec["dq_motor"][k] = q[:, enc:enc + 3], dq[:, enc:enc + 3]
            rec["tau_joint"][k] = r if drive.joint_torque_input else joint_torque(
                _input(drive, r, a, 0.0), we, drive.gear_ratio, drive.efficiency, drive.speed_max, drive.speed_band,
                drive.voltage)
        if k == K - 1:
            break
        # -- integrate the plant over [t_k, t_k+1)
        for j in range(substeps):
            t = t_k + j * dt
            s0 = j * dt
            q_start, dq_start = q, dq
            for _attempt in range(2):  # a position trigger can put the separation inside this step: redo it
                if np.all(ts >= t + dt):
                    q, dq = _rk4(drive, held, q_start, dq_start, r, a, s0, dt)
                elif np.all(ts < t):
                    q, dq = _rk4(drive, free, q_start, dq_start, r, a, s0, dt)
                else:
                    h1 = np.clip(ts - t, 0.0, dt)[:, None]
                    q, dq = _rk4(drive, held, q_start, dq_start, r, a, s0, h1)
                    now = (ts >= t) & (ts < t + dt)
                    q_rel[now], dq_rel[now] = q[now, :3], dq[now, :3]
                    q_mrel[now], dq_mrel[now] = q[now, enc:enc + 3], dq[now, enc:enc + 3]
                    err_rel[now] = e[now]
                    q, dq = _rk4(drive, free, q, dq, r, a, s0 + h1, dt - h1)
                if trig_code != 1 or t + dt <= trigger.arm_time:  # type: ignore[union-attr]
                    break
                assert trigger is not None
                jj, sg = trigger.joint + enc, trigger.direction  # the comparator is on the motor encoder
                x0 = sg * (q_start[:, jj] - trigger.threshold)
                x1 = sg * (q[:, jj] - trigger.threshold)
                cross = np.isnan(t_fire) & (x0 < 0.0) & (x1 >= 0.0)
                if not cross.any():
                    break
                u_c = _hermite_crossing(x0, sg * dq_start[:, jj], x1, sg * dq[:, jj], dt)
                t_fire[cross] = t + u_c[cross] * dt
                ts[cross] = t_fire[cross] + trigger.delay[cross]
                if not np.any(ts[cross] < t + dt):
                    break
        a = _input(drive, r, a, T)

    ts[np.isnan(q_rel[:, 0])] = np.nan
    return SimResult(q_release=q_rel, dq_release=dq_rel, t=(np.arange(K) * T).astype(float), sq_error_sum=sq, max_abs_error=emax,
                     t_fire=t_fire, t_separation=ts,
                     error_release=err_rel, saturated_samples=sat, overspeed_samples=over,
                     joint_speed_samples=jspeed, q_min_reached=qlo, q_max_reached=qhi, peak_motor_torque=peak,
                     q_end=q[:, :3], dq_end=dq[:, :3], voltage_saturated_samples=vsat, record=rec,
                     q_motor_release=q_mrel, dq_motor_release=dq_mrel)


def rk4_open_loop(drive: Drive, q0: FloatArray, dq0: FloatArray, tau: FloatArray, period: float,
                  t_separation: float, *, substeps: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Replay a joint-torque sequence open loop (zero-order hold at ``period``), one throw.

    The reference for the MuJoCo comparison: same input, same RK4, same step, and the step
    containing ``t_separation`` split there.

    Parameters
    ----------
    drive : Drive
        With ``joint_torque_input=True``.
    q0, dq0 : ndarray, shape (3,), or (6,) with a compliant drive (links, then motors)
    tau : ndarray, shape (K, 3)
        Joint torque held over [k·T, (k+1)·T) [N·m] (on the motors with a compliant drive).
    period : float
        T [s].
    t_separation : float
        [s], inside (0, K·T).
    substeps : int
        RK4 steps per period.

    Returns
    -------
    q_sep, dq_sep : ndarray, shape (3,) or (6,)
        State at separation.
    q, dq : ndarray, shape (K + 1, 3) or (K + 1, 6)
        State at the period boundaries.
    """
    if not drive.joint_torque_input:
        raise ValueError("rk4_open_loop replays joint torques: build the Drive with joint_torque_input=True")
    width = 3 if drive.spring is None else 6
    if np.shape(q0) != (width,) or np.shape(dq0) != (width,):
        raise ValueError(f"rk4_open_loop takes q0 and dq0 of shape ({width},) for this drive"
                         + (" (links, then motors)" if width == 6 else "") + f", got {np.shape(q0)}")
    K = tau.shape[0]
    dt = period / substeps
    q = np.array(q0, dtype=float)[None]
    dq = np.array(dq0, dtype=float)[None]
    qs, dqs = [q[0]], [dq[0]]
    q_sep = dq_sep = None
    zero = np.zeros((1, 3))
    held, free = dyn.prepare(drive.held), dyn.prepare(drive.free)
    for k in range(K):
        r = tau[k][None]
        for j in range(substeps):
            t = k * period + j * dt
            if t_separation >= t + dt:
                q, dq = _rk4(drive, held, q, dq, r, zero, 0.0, dt)
            elif t_separation < t:
                q, dq = _rk4(drive, free, q, dq, r, zero, 0.0, dt)
            else:
                h1 = t_separation - t
                q, dq = _rk4(drive, held, q, dq, r, zero, 0.0, h1)
                q_sep, dq_sep = q[0].copy(), dq[0].copy()
                q, dq = _rk4(drive, free, q, dq, r, zero, 0.0, dt - h1)
        qs.append(q[0])
        dqs.append(dq[0])
    if q_sep is None or dq_sep is None:
        raise ValueError(f"t_separation = {t_separation} s is outside the replayed span 0–{K * period} s")
    return q_sep, dq_sep, np.array(qs), np.array(dqs)


# ----------------------------------------------------------------------------- compiled path
# The same closed loop, one throw per thread, compiled with numba: the arithmetic per step is
# tiny (3 joints), so numpy's per-call overhead dominates the vectorised path above; here every
# operation is a scalar and the closed-form dynamics are called per state
# (pitchbot.arm.dynamics' one-state kernels). Held against `simulate(..., engine="numpy")`
# in tests/test_sim.py.
HAVE_NUMBA: bool = dyn.HAVE_NUMBA

if HAVE_NUMBA:
    import math as _math

    import numba as _nb

    from pitchbot.arm import closed_form

    # the one gearbox rule of pitchbot.arm.transmission, compiled for scalars
    # Speed (issue 11: the compliant batch at ≥ 1,000 throws/s). The plant's scalar helpers are inlined in
    # numba's IR: numba does not inline one compiled function into another, so each was a real call with its
    # arrays passed as structs and reference-counted. error_model="numpy": a float division by zero gives
    # inf/NaN as in the numpy loop instead of raising, which takes an exception path off every division (the
    # compliant RK4 stage measured 5x faster without them). Every divisor here is a validated positive
    # constant or guarded, so the results are bit for bit those of the python error model.
    _hot = _nb.njit(cache=True, error_model="numpy", inline="always")
    _motor_torque_one = _hot(transmission.motor_torque)
    _joint_torque_one = _hot(transmission.joint_torque)

    @_hot
    def _tau_joint_one(tm, dqj, kr, eta, smax, band):  # pragma: no cover - compiled
        w = dqj * kr
        # at or below the maximum speed the fade is 1 exactly (|w|/smax ≤ 1 in floating point too): skip its
        # two divisions
        if tm * w > 0.0 and abs(w) > smax:
            fade = 1.0 - (abs(w) / smax - 1.0) / band
            if fade < 0.0:
                fade = 0.0
            elif fade > 1.0:
                fade = 1.0
            tm = tm * fade
        return _joint_torque_one(tm, dqj, kr, eta)

    # -- the voltage limit (sim.voltage_limit), one joint; row j of volt as in drives.voltage_row
    _voltage_current_one = _hot(dk.voltage_current)
    _saturated_torque_one = _hot(dk.saturated_torque)

    @_hot
    def _voltage_limited_one(tm, w, volt, j):  # pragma: no cover - compiled
        """volt: the rows of :func:`voltage_floor` (the limit's constants, then its lower bound per speed cell)."""
        x = abs(w) * volt[j, 7]
        if x < VOLTAGE_FLOOR_CELLS and abs(tm) <= volt[j, 8 + int(x)]:  # below the bound: the limit cannot act
            return tm
        if _math.isinf(volt[j, 3]):  # no drive data: today's rectangle
            return tm
        sign = 1.0 if tm * w > 0.0 else -1.0
        # dk.voltage_torque, composed here (numba calls only compiled functions)
        i = _voltage_current_one(volt[j, 0], volt[j, 1], volt[j, 2], volt[j, 3], w, sign)
        lim = _saturated_torque_one(volt[j, 4], volt[j, 5], volt[j, 6], i)
        return min(max(tm, -lim), lim)

    @_hot
    def _lags(s0, h, tc):  # pragma: no cover - compiled
        """The current loop's lag factors exp(−s/T_c) at an RK4 step's stage times s0, s0 + h/2, s0 + h."""
        if tc <= 0.0:
            return 0.0, 0.0, 0.0
        return _math.exp(-s0 / tc), _math.exp(-(s0 + 0.5 * h) / tc), _math.exp(-(s0 + h) / tc)

    @_hot
    def _gear_torques(w1, w2, w3, r, a0, lag, kr, eta, smax, band, volt):  # pragma: no cover - compiled
        """Joint torques the drives deliver at lag factor ``lag`` = exp(−s/T_c) (s into the period), the
        motors at joint speeds w."""
        t1 = _tau_joint_one(_voltage_limited_one(r[0] + (a0[0] - r[0]) * lag, w1 * kr[0], volt, 0),
                            w1, kr[0], eta[0], smax[0], band)
        t2 = _tau_joint_one(_voltage_limited_one(r[1] + (a0[1] - r[1]) * lag, w2 * kr[1], volt, 1),
                            w2, kr[1], eta[1], smax[1], band)
        t3 = _tau_joint_one(_voltage_limited_one(r[2] + (a0[2] - r[2]) * lag, w3 * kr[2], volt, 2),
                            w3, kr[2], eta[2], smax[2], band)
        return t1, t2, t3

    @_hot
    def _stage(pn, visc, coul, q1, q2, q3, w1, w2, w3, r, a0, lag, kr, eta, smax, band, volt):  # pragma: no cover
        """q̈ (3 scalars) at one RK4 stage: drive input at lag factor ``lag``, then B⁻¹(τ − h)."""
        t1, t2, t3 = _gear_torques(w1, w2, w3, r, a0, lag, kr, eta, smax, band, volt)
        s2, c2 = closed_form.sincos(q2)
        s3, c3 = closed_form.sincos(q3)
        b11, b12, b13, b22, b23, b33, h1, h2, h3 = closed_form.forward_terms_jit(pn, c2, s2, c3, s3,
                                                                                 w1, w2, w3)
        return closed_form.ldl_solve(b11, b12, b13, b22, b23, b33,
                                     t1 - h1 - visc[0] * w1 - coul[0] * closed_form.sign(w1),
                                     t2 - h2 - visc[1] * w2 - coul[1] * closed_form.sign(w2),
                                     t3 - h3 - visc[2] * w3 - coul[2] * closed_form.sign(w3))

    @_hot
    def _rk4_one(pn, visc, coul, q, dq, r, a0, l0, lh, l1, h, kr, eta, smax, band, volt):  # pragma: no cover
        """One RK4 step of (q, q̇) in place, in scalars (no allocation: this is the inner loop); l0, lh, l1
        the lag factors at its stage times (:func:`_lags`)."""
        hh = 0.5 * h
        q1, q2, q3, w1, w2, w3 = q[0], q[1], q[2], dq[0], dq[1], dq[2]
        a1, a2, a3 = _stage(pn, visc, coul, q1, q2, q3, w1, w2, w3, r, a0, l0, kr, eta, smax, band, volt)
        v1, v2, v3 = w1 + hh * a1, w2 + hh * a2, w3 + hh * a3
        b1, b2, b3 = _stage(pn, visc, coul, q1 + hh * w1, q2 + hh * w2, q3 + hh * w3, v1, v2, v3, r, a0,
                            lh, kr, eta, smax, band, volt)
        u1, u2, u3 = w1 + hh * b1, w2 + hh * b2, w3 + hh * b3
        c1, c2, c3 = _stage(pn, visc, coul, q1 + hh * v1, q2 + hh * v2, q3 + hh * v3, u1, u2, u3, r, a0,
                            lh, kr, eta, smax, band, volt)
        x1, x2, x3 = w1 + h * c1, w2 + h * c2, w3 + h * c3
        d1, d2, d3 = _stage(pn, visc, coul, q1 + h * u1, q2 + h * u2, q3 + h * u3, x1, x2, x3, r, a0,
                            l1, kr, eta, smax, band, volt)
        h6 = h / 6.0
        q[0] = q1 + h6 * (w1 + 2.0 * v1 + 2.0 * u1 + x1)
        q[1] = q2 + h6 * (w2 + 2.0 * v2 + 2.0 * u2 + x2)
        q[2] = q3 + h6 * (w3 + 2.0 * v3 + 2.0 * u3 + x3)
        dq[0] = w1 + h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        dq[1] = w2 + h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
        dq[2] = w3 + h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)

    @_hot
    def _spring_one(d, dd, k, c, b):  # pragma: no cover - compiled
        """spring_torque for one joint."""
        half = 0.5 * b
        if half <= 0.0:
            return k * d + c * dd
        if d > half:
            return max(k * (d - half) + c * dd, 0.0)
        if d < -half:
            return min(k * (d + half) + c * dd, 0.0)
        return 0.0

    @_hot
    def _stage_spring(pn, sp, q1, q2, q3, w1, w2, w3, p1, p2, p3, u1, u2, u3, r, a0, lag, kr, eta, smax, band,
                      volt):  # pragma: no cover - compiled
        """(q̈, θ̈) (6 scalars) of the compliant plant at one RK4 stage; ``sp`` rows: k, c, β, J_m,
        motor viscous, motor Coulomb (one column per joint)."""
        e1 = _spring_one(p1 - q1, u1 - w1, sp[0, 0], sp[1, 0], sp[2, 0])
        e2 = _spring_one(p2 - q2, u2 - w2, sp[0, 1], sp[1, 1], sp[2, 1])
        e3 = _spring_one(p3 - q3, u3 - w3, sp[0, 2], sp[1, 2], sp[2, 2])
        t1, t2, t3 = _gear_torques(u1, u2, u3, r, a0, lag, kr, eta, smax, band, volt)
        s2, c2 = closed_form.sincos(q2)
        s3, c3 = closed_form.sincos(q3)
        b11, b12, b13, b22, b23, b33, h1, h2, h3 = closed_form.forward_terms_jit(pn, c2, s2, c3, s3, w1, w2, w3)
        a1, a2, a3 = closed_form.ldl_solve(b11, b12, b13, b22, b23, b33, e1 - h1, e2 - h2, e3 - h3)
        m1 = (t1 - sp[4, 0] * u1 - sp[5, 0] * closed_form.sign(u1) - e1) / sp[3, 0]
        m2 = (t2 - sp[4, 1] * u2 - sp[5, 1] * closed_form.sign(u2) - e2) / sp[3, 1]
        m3 = (t3 - sp[4, 2] * u3 - sp[5, 2] * closed_form.sign(u3) - e3) / sp[3, 2]
        return a1, a2, a3, m1, m2, m3

    @_hot
    def _rk4_spring_one(pn, sp, x, v, r, a0, l0, lh, l1, h, kr, eta, smax, band, volt):  # pragma: no cover
        """One RK4 step of the compliant state in place: x = (q, θ), v = (q̇, θ̇), 6 each.

        In scalars, as :func:`_rk4_one` (no array allocated: this is the inner loop; the version
        with stage arrays allocated 8 per step, more than the step's own arithmetic)."""
        hh = 0.5 * h
        x1, x2, x3, x4, x5, x6 = x[0], x[1], x[2], x[3], x[4], x[5]
        v1, v2, v3, v4, v5, v6 = v[0], v[1], v[2], v[3], v[4], v[5]
        a1, a2, a3, a4, a5, a6 = _stage_spring(pn, sp, x1, x2, x3, v1, v2, v3, x4, x5, x6, v4, v5, v6,
                                               r, a0, l0, kr, eta, smax, band, volt)
        # stage 2 at x + h/2·v, v + h/2·k1
        b1, b2, b3, b4, b5, b6 = v1 + hh * a1, v2 + hh * a2, v3 + hh * a3, v4 + hh * a4, v5 + hh * a5, v6 + hh * a6
        c1, c2, c3, c4, c5, c6 = _stage_spring(pn, sp, x1 + hh * v1, x2 + hh * v2, x3 + hh * v3, b1, b2, b3,
                                               x4 + hh * v4, x5 + hh * v5, x6 + hh * v6, b4, b5, b6,
                                               r, a0, lh, kr, eta, smax, band, volt)
        # stage 3 at x + h/2·(v + h/2·k1), v + h/2·k2
        d1, d2, d3, d4, d5, d6 = v1 + hh * c1, v2 + hh * c2, v3 + hh * c3, v4 + hh * c4, v5 + hh * c5, v6 + hh * c6
        e1, e2, e3, e4, e5, e6 = _stage_spring(pn, sp, x1 + hh * b1, x2 + hh * b2, x3 + hh * b3, d1, d2, d3,
                                               x4 + hh * b4, x5 + hh * b5, x6 + hh * b6, d4, d5, d6,
                                               r, a0, lh, kr, eta, smax, band, volt)
        # stage 4 at x + h·(v + h/2·k2), v + h·k3
        f1, f2, f3, f4, f5, f6 = v1 + h * e1, v2 + h * e2, v3 + h * e3, v4 + h * e4, v5 + h * e5, v6 + h * e6
        g1, g2, g3, g4, g5, g6 = _stage_spring(pn, sp, x1 + h * d1, x2 + h * d2, x3 + h * d3, f1, f2, f3,
                                               x4 + h * d4, x5 + h * d5, x6 + h * d6, f4, f5, f6,
                                               r, a0, l1, kr, eta, smax, band, volt)
        h6 = h / 6.0
        x[0] = x1 + h6 * (v1 + 2.0 * b1 + 2.0 * d1 + f1)
        x[1] = x2 + h6 * (v2 + 2.0 * b2 + 2.0 * d2 + f2)
        x[2] = x3 + h6 * (v3 + 2.0 * b3 + 2.0 * d3 + f3)
        x[3] = x4 + h6 * (v4 + 2.0 * b4 + 2.0 * d4 + f4)
        x[4] = x5 + h6 * (v5 + 2.0 * b5 + 2.0 * d5 + f5)
        x[5] = x6 + h6 * (v6 + 2.0 * b6 + 2.0 * d6 + f6)
        v[0] = v1 + h6 * (a1 + 2.0 * c1 + 2.0 * e1 + g1)
        v[1] = v2 + h6 * (a2 + 2.0 * c2 + 2.0 * e2 + g2)
        v[2] = v3 + h6 * (a3 + 2.0 * c3 + 2.0 * e3 + g3)
        v[3] = v4 + h6 * (a4 + 2.0 * c4 + 2.0 * e4 + g4)
        v[4] = v5 + h6 * (a5 + 2.0 * c5 + 2.0 * e5 + g5)
        v[5] = v6 + h6 * (a6 + 2.0 * c6 + 2.0 * e6 + g6)

    # no NRT (numba's reference-counting runtime) in the step: it allocates nothing, and without NRT numba emits
    # no count up and down of its eleven array arguments, atomic operations on counters the threads share (they
    # were ~130 calls a step); _nrt is numba's own switch for this, not in its type stubs
    @_nb.njit(cache=True, error_model="numpy", _nrt=False)  # type: ignore[call-overload]
    def _step(pn, visc, coul, sp, comp, x, v, r, a0, lags, h, kr, eta, smax, band, volt):  # pragma: no cover
        """One RK4 step of the rigid (x, v the first 3 entries) or compliant (all 6) plant; ``lags`` the
        current loop's lag factors at its stage times (:func:`_lags`)."""
        l0, lh, l1 = lags
        if comp:
            _rk4_spring_one(pn, sp, x, v, r, a0, l0, lh, l1, h, kr, eta, smax, band, volt)
        else:
            _rk4_one(pn, visc, coul, x, v, r, a0, l0, lh, l1, h, kr, eta, smax, band, volt)

    # -- release triggers, compiled (the numpy twins: Trigger, _predict_fire, _hermite_crossing)
    @_nb.njit(cache=True, error_model="numpy")
    def _predict_fire_one(gain, t_tgt, comp, ready, t_k, T, q_m, dq_m, rq_k, rdq_k):  # pragma: no cover
        """(fire now?, fire time) of the predicting trigger from one throw's measurement at t_k."""
        corr = 0.0
        for j in range(3):
            dqe = dq_m[j] - rdq_k[j]
            corr += gain[j] * (q_m[j] - rq_k[j] + dqe * (t_tgt - t_k)) + gain[3 + j] * dqe
        t_cmd = t_tgt - corr - comp
        t_ready = t_k + ready * T
        return t_cmd < t_ready + T, max(t_cmd, t_ready)

    @_nb.njit(cache=True, error_model="numpy")
    def _hermite_crossing_one(x0, v0, x1, v1, h):  # pragma: no cover
        lo, hi = 0.0, 1.0
        for _ in range(40):
            u = 0.5 * (lo + hi)
            u2, u3 = u * u, u * u * u
            x = (2 * u3 - 3 * u2 + 1) * x0 + (u3 - 2 * u2 + u) * h * v0 + (-2 * u3 + 3 * u2) * x1 + (u3 - u2) * h * v1
            if x >= 0.0:
                hi = u
            else:
                lo = u
        return 0.5 * (lo + hi)

    @_nb.njit(cache=True, error_model="numpy", parallel=True)
    def _simulate_kernel(ph, pf, vh, ch, vf, cf, nh, nf, kr, eta, tpk, smax, tc, band, volt,
                         law, kp, kd, kr_n, eta_n, T, delay, res, noise, alpha, rq, rdq, rddq, rff, rgd, rin, rheld,
                         q0, dq0, ts, substeps, dq_limit, record,
                         trig, tdelay, pos_j, pos_thr, pos_dir, arm_t, gain, t_tgt, comp, ready, t_fire,
                         spring, sp, th0, use_notch, notch,
                         q_rel, dq_rel, err_rel, sq, emax, sat, over, jspeed, qlo, qhi, peak, q_end, dq_end, vsat,
                         qm_rel, dqm_rel,
                         rec_q, rec_dq, rec_qm, rec_dqm, rec_u, rec_r, rec_tj, rec_qmo, rec_dqmo):  # pragma: no cover
        n = q0.shape[0]
        K = rq.shape[0]
        dt = T / substeps
        enc = 3 if spring else 0  # the encoders are on the motors: state entries 3-5 when compliant
        noisy = noise.shape[0] > 0  # (K, n, 3) position noise [rad], or (0, 0, 3) for none
        lag_full = np.empty((substeps, 3))  # a whole step's lag factors, the same in every period
        decay = _math.exp(-T / tc) if tc > 0.0 else 0.0  # the current loop's lag over one period
        for s in range(substeps):
            lag_full[s, 0], lag_full[s, 1], lag_full[s, 2] = _lags(s * dt, dt, tc)
        for i in _nb.prange(n):
            # this throw's rows, taken once: a view made in the loop is reference-counted each time, an atomic
            # operation on the whole array's counter that the other thread's views contend for
            ph_i, pf_i, vh_i, ch_i, vf_i, cf_i, sp_i = ph[i], pf[i], vh[i], ch[i], vf[i], cf[i], sp[i]
            q = np.empty(6)  # links (0-2) and, when compliant, motors (3-5)
            dq = np.empty(6)
            for j in range(3):
                q[j] = q0[i, j]
                dq[j] = dq0[i, j]
                q[3 + j] = th0[i, j]
                dq[3 + j] = dq0[i, j]
            e_prev = np.zeros(3)
            de_f = np.zeros(3)
            r_prev = np.zeros(3)
            a = np.zeros(3)
            q_m = np.empty(3)
            dq_m = np.empty(3)
            acc = np.empty(3)
            r_new = np.empty(3)
            r = np.empty(3)
            e_k = np.empty(3)
            q_s = np.empty(6)
            dq_s = np.empty(6)
            nz = np.zeros((4, 3))  # the notch's past inputs and outputs
            u = np.empty(3)  # the command, the nominal g and B at the measured state: written in place each
            g = np.empty(3)  # sample (an array returned by a kernel is allocated each time)
            bm = np.empty((3, 3))
            for j in range(3):
                qlo[i, j] = q[j]
                qhi[i, j] = q[j]
            for k in range(K):
                t_k = k * T
                for j in range(3):
                    qe = q[enc + j]
                    if res[j] <= 0.0:
                        q_m[j] = qe
                    else:  # the noise (if any) before the quantiser, as the numpy loop adds it
                        if noisy:
                            qe = qe + noise[k, i, j]
                        q_m[j] = np.floor(qe / res[j]) * res[j]
                    if alpha < 0.0:
                        dq_m[j] = dq[enc + j]
                    else:
                        e_m = rq[k, j] - q_m[j]
                        if k > 0:
                            de_f[j] = de_f[j] + alpha * ((e_m - e_prev[j]) / T - de_f[j])
                        e_prev[j] = e_m
                        dq_m[j] = rdq[k, j] - de_f[j]
                if trig == 2 and np.isnan(t_fire[i]) and t_k >= arm_t:
                    now, tf = _predict_fire_one(gain, t_tgt, comp, ready, t_k, T, q_m, dq_m, rq[k], rdq[k])
                    if now:
                        t_fire[i] = tf
                        ts[i] = tf + tdelay[i]
                for j in range(3):
                    acc[j] = kp[j] * (rq[k, j] - q_m[j]) + kd[j] * (rdq[k, j] - dq_m[j])
                if law == 0:
                    for j in range(3):
                        acc[j] += rddq[k, j]
                    # if/else, not `nh if held else nf`: an array chosen in an expression is a new reference
                    # to it, counted up and down (atomically, on a counter both threads share) each sample
                    if rheld[k]:
                        closed_form.inverse_dynamics_into(nh, q_m, dq_m, acc, u)
                    else:
                        closed_form.inverse_dynamics_into(nf, q_m, dq_m, acc, u)
                else:
                    if rheld[k]:
                        closed_form.gravity_into(nh, q_m, g)
                    else:
                        closed_form.gravity_into(nf, q_m, g)
                    for j in range(3):
                        u[j] = rff[k, j] - rgd[k, j] + g[j] + rin[k, j] * acc[j]
                if use_notch:  # the scheduled notch (notch_frequency, notch_coefficients) at the measured pose
                    if rheld[k]:
                        closed_form.mass_matrix_into(nh, q_m, bm)
                    else:
                        closed_form.mass_matrix_into(nf, q_m, bm)
                for j in range(3):
                    cmd = _motor_torque_one(u[j], dq_m[j], kr_n[j], eta_n[j])
                    if use_notch:  # _notch_step, one joint; at rest before t = 0 it holds the first command
                        if k == 0:
                            for m_ in range(4):
                                nz[m_, j] = cmd
                        jl = max(bm[j, j] - notch[j, 1], 1e-6 * notch[j, 1])
                        f0 = min(_math.sqrt(notch[j, 0] * (1.0 / notch[j, 1] + 1.0 / jl)) / (2.0 * _math.pi),
                                 NOTCH_CAP / T)
                        w0 = 2.0 * _math.pi * f0 * T
                        al = _math.sin(w0) / (2.0 * notch[j, 2])
                        cw = -2.0 * _math.cos(w0)
                        y = (cmd + cw * nz[0, j] + nz[1, j] - cw * nz[2, j] - (1.0 - al) * nz[3, j]) / (1.0 + al)
                        nz[1, j] = nz[0, j]
                        nz[0, j] = cmd
                        nz[3, j] = nz[2, j]
                        nz[2, j] = y
                        cmd = y
                    if abs(cmd) > tpk[j]:
                        sat[i, j] += 1
                    r_new[j] = min(max(cmd, -tpk[j]), tpk[j])
                if k == 0:
                    for j in range(3):
                        r_prev[j] = r_new[j]
                        a[j] = r_new[j]
                for j in range(3):
                    r[j] = r_new[j] if delay == 0 else r_prev[j]
                    r_prev[j] = r_new[j]
                for j in range(3):
                    e = rq[k, j] - q[j]
                    e_k[j] = e
                    sq[i, j] += e * e
                    emax[i, j] = max(emax[i, j], abs(e))
                    if abs(dq[enc + j] * kr[j]) > smax[j]:
                        over[i, j] += 1
                    if abs(dq[j]) > dq_limit[j]:
                        jspeed[i, j] += 1
                    if _voltage_limited_one(r[j], dq[enc + j] * kr[j], volt, j) != r[j]:
                        vsat[i, j] += 1
                    qlo[i, j] = min(qlo[i, j], q[j])
                    qhi[i, j] = max(qhi[i, j], q[j])
                    peak[i, j] = max(peak[i, j], abs(r[j]))
                if record:
                    for j in range(3):
                        rec_q[k, i, j] = q[j]
                        rec_dq[k, i, j] = dq[j]
                        rec_qm[k, i, j] = q_m[j]
                        rec_dqm[k, i, j] = dq_m[j]
                        rec_u[k, i, j] = u[j]
                        rec_r[k, i, j] = r[j]
                        rec_qmo[k, i, j] = q[enc + j]
                        rec_dqmo[k, i, j] = dq[enc + j]
                        rec_tj[k, i, j] = _tau_joint_one(
                            _voltage_limited_one(a[j] if tc > 0.0 else r[j], dq[enc + j] * kr[j], volt, j),
                            dq[enc + j], kr[j], eta[j], smax[j], band)
                if k == K - 1:
                    break
                for s in range(substeps):
                    t = t_k + s * dt
                    s0 = s * dt
                    full = (lag_full[s, 0], lag_full[s, 1], lag_full[s, 2])
                    for j in range(6):
                        q_s[j] = q[j]
                        dq_s[j] = dq[j]
                    for _attempt in range(2):  # a position trigger may put the separation in this step: redo
                        for j in range(6):
                            q[j] = q_s[j]
                            dq[j] = dq_s[j]
                        if ts[i] >= t + dt:
                            _step(ph_i, vh_i, ch_i, sp_i, spring, q, dq, r, a, full, dt, kr, eta, smax, band, volt)
                        elif ts[i] < t:
                            _step(pf_i, vf_i, cf_i, sp_i, spring, q, dq, r, a, full, dt, kr, eta, smax, band, volt)
                        else:
                            h1 = ts[i] - t
                            _step(ph_i, vh_i, ch_i, sp_i, spring, q, dq, r, a, _lags(s0, h1, tc), h1, kr, eta, smax,
                                  band, volt)
                            for j in range(3):
                                q_rel[i, j] = q[j]
                                dq_rel[i, j] = dq[j]
                                qm_rel[i, j] = q[enc + j]
                                dqm_rel[i, j] = dq[enc + j]
                                err_rel[i, j] = e_k[j]
                            _step(pf_i, vf_i, cf_i, sp_i, spring, q, dq, r, a, _lags(s0 + h1, dt - h1, tc), dt - h1, kr, eta,
                                  smax, band, volt)
                        if trig != 1 or t + dt <= arm_t or not np.isnan(t_fire[i]):
                            break
                        pj = enc + pos_j  # the comparator is on the motor encoder
                        x0 = pos_dir * (q_s[pj] - pos_thr)
                        x1 = pos_dir * (q[pj] - pos_thr)
                        if not (x0 < 0.0 <= x1):
                            break
                        u_c = _hermite_crossing_one(x0, pos_dir * dq_s[pj], x1, pos_dir * dq[pj], dt)
                        t_fire[i] = t + u_c * dt
                        ts[i] = t_fire[i] + tdelay[i]
                        if ts[i] >= t + dt:
                            break
                if tc > 0.0:
                    for j in range(3):
                        a[j] = r[j] + (a[j] - r[j]) * decay
                else:
                    for j in range(3):
                        a[j] = r[j]
            for j in range(3):
                q_end[i, j] = q[j]
                dq_end[i, j] = dq[j]


def _simulate_compiled(drive: Drive, ctrl: ControlLaw, sensors: SensorModel, ref: Reference, q0: FloatArray,
                       dq0: FloatArray, ts: FloatArray, substeps: int, dq_limit: FloatArray,
                       record: bool, trigger: Trigger | None = None, th0: FloatArray | None = None,
                       rng: np.random.Generator | None = None) -> SimResult:
    n, K = q0.shape[0], ref.q.shape[0]
    ph, pf = dyn.prepare(drive.held), dyn.prepare(drive.free)
    nh, nf = dyn.prepare(ctrl.nominal_held), dyn.prepare(ctrl.nominal_free)
    if nh.batch_shape or nf.batch_shape:
        raise ValueError("the controller's nominal model must be a single design (no batch axis)")
    m = max(ph.lumped_rows.shape[0], pf.lumped_rows.shape[0])
    if m not in (1, n):
        raise ValueError(f"true parameters carry a batch of {m} designs for {n} throws: give one or {n}")

    def rows(a: FloatArray, width: int) -> FloatArray:
        return np.ascontiguousarray(np.broadcast_to(a.reshape(-1, width), (n, width)))

    def vec(x: FloatArray) -> FloatArray:
        a = np.asarray(x, dtype=float)
        if a.shape != (3,):
            raise ValueError(f"the compiled loop takes per-joint drive constants of shape (3,), got {a.shape}")
        return np.ascontiguousarray(a)

    def nominal(m: dyn.DynamicsModel) -> FloatArray:  # lumped ‖ viscous ‖ coulomb, closed_form's *_into layout
        return np.concatenate([m.lumped_rows[0], m.viscous_rows[0], m.coulomb_rows[0]])

    def f3():
        return np.zeros((n, 3))
    q_rel, dq_rel, err_rel = np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    sq, emax, qlo, qhi, peak, q_end, dq_end = (f3() for _ in range(7))
    sat, over, jspeed, vsat = (np.zeros((n, 3), dtype=np.int64) for _ in range(4))
    qm_rel, dqm_rel = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    kr_ = K if record else 1
    recs = [np.zeros((kr_, n, 3)) for _ in RECORD_KEYS]
    sp_ = drive.spring
    # per throw the spring's rows k, c, β, J_m, motor viscous, motor Coulomb (n, 6, 3)
    sp = np.zeros((n, 6, 3)) if sp_ is None else np.ascontiguousarray(np.stack(
        [np.broadcast_to(np.asarray(x, dtype=float), (n, 3)) for x in
         (sp_.stiffness, sp_.damping, sp_.backlash, sp_.motor_inertia, sp_.viscous, sp_.coulomb)], axis=1))
    th = np.ascontiguousarray(q0 if th0 is None else th0, dtype=float)
    res = np.full(3, -1.0) if sensors.resolution is None else vec(sensors.resolution)
    alpha = -1.0 if sensors.velocity_alpha is None else float(sensors.velocity_alpha)
    noise = np.empty((0, 0, 3))  # one kernel signature with and without noise
    if sensors.noise_counts > 0 and sensors.resolution is not None:
        assert rng is not None  # simulate refused noise without one
        # the numpy loop's draws, all at once: sample k's (n, 3) draw is noise[k] (a Generator fills an array in
        # C order from one stream, so one (K, n, 3) draw equals K successive (n, 3) draws), scaled as that loop
        # scales them (noise_counts · resolution first), so both loops quantise the same noisy positions
        noise = rng.standard_normal((K, n, 3))
        noise *= sensors.noise_counts * np.asarray(sensors.resolution, dtype=float)
    c = np.ascontiguousarray
    tr = trigger if trigger is not None else Trigger(mode="time", delay=np.zeros(n))
    t_fire = np.full(n, tr.t_fire if tr.mode == "time" else np.nan)
    volt = unlimited_voltage() if drive.voltage is None else np.asarray(drive.voltage, dtype=float)
    if volt.shape != (3, len(dk.VOLTAGE_COLUMNS)):
        raise ValueError(f"the compiled loop takes drive.voltage of shape (3, {len(dk.VOLTAGE_COLUMNS)}), got {volt.shape}")
    vfl = c(voltage_floor(volt, vec(drive.speed_max)))
    # one throw runs on one thread: the parallel loop's second thread has nothing to do, and waking it on the busy
    # cores cost more than the throw (load 4: 16 ms a throw on two threads, 1.8–5.9 ms on one)
    with threads_at_most(1) if n == 1 else nullcontext():
        _simulate_kernel(
            rows(ph.lumped_rows, ph.lumped_rows.shape[1]), rows(pf.lumped_rows, pf.lumped_rows.shape[1]),
            rows(ph.viscous_rows, 3), rows(ph.coulomb_rows, 3), rows(pf.viscous_rows, 3), rows(pf.coulomb_rows, 3),
            nominal(nh), nominal(nf), vec(drive.gear_ratio), vec(drive.efficiency), vec(drive.torque_peak),
            vec(drive.speed_max), float(drive.current_time_constant), float(drive.speed_band), vfl,
            0 if ctrl.law == "computed_torque" else 1, vec(ctrl.kp), vec(ctrl.kd), vec(ctrl.gear_ratio),
            vec(ctrl.efficiency), float(ctrl.period), int(ctrl.delay), res, noise, alpha,
            c(ref.q), c(ref.dq), c(ref.ddq), c(ref.tau_ff), c(ref.g_d), c(ref.inertia_d), c(ref.held),
            c(q0), c(dq0), ts, int(substeps), vec(dq_limit), bool(record),
            tr.code, c(np.asarray(tr.delay, dtype=float)), int(tr.joint), float(tr.threshold), float(tr.direction),
            float(tr.arm_time), c(np.asarray(tr.gain, dtype=float)), float(tr.t_target), float(tr.compensate),
            int(tr.ready), t_fire, sp_ is not None, sp, th, ctrl.notch is not None,
            np.ones((3, 3)) if ctrl.notch is None else c(np.asarray(ctrl.notch, dtype=float)),
            q_rel, dq_rel, err_rel, sq, emax, sat, over, jspeed, qlo, qhi, peak, q_end, dq_end, vsat, qm_rel, dqm_rel,
            *recs)
    rec = None
    if record:
        rec = dict(zip(RECORD_KEYS, recs))
    ts[np.isnan(q_rel[:, 0])] = np.nan
    return SimResult(q_release=q_rel, dq_release=dq_rel, t=(np.arange(K) * ctrl.period).astype(float), sq_error_sum=sq,
                     t_fire=t_fire, t_separation=ts, max_abs_error=emax, error_release=err_rel, saturated_samples=sat, overspeed_samples=over,
                     joint_speed_samples=jspeed, q_min_reached=qlo, q_max_reached=qhi, peak_motor_torque=peak,
                     q_end=q_end, dq_end=dq_end, voltage_saturated_samples=vsat, record=rec,
                     q_motor_release=qm_rel, dq_motor_release=dqm_rel)
