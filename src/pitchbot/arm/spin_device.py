"""The spin device in the hand: a friction wheel on a two-axis gimbal that spins the ball.

The mechanism (``[spin_device]`` of a design file; the figures and their sources are in
``docs/spin.md``): a servo motor drives a friction wheel pressed on the ball; the ball
turns about an axis â fixed in the hand, set by two small actuators before the throw:

* the **tilt** θ turns â about the throwing direction d̂ (fixed in frame 3, ``throw_axis``):
  it sets the 2-D spin axis (Savant's ``spin_axis``, about 180° + θ for a pitch toward the
  plate);
* the **gyro** angle γ tips â toward d̂: it sets the gyro part (active spin ≈ cos γ).

With ê₀ (``axis_zero``, ⊥ d̂) and ê₁ = d̂ × ê₀, both in DH frame 3,

    â(θ, γ) = cos γ·(cos θ·ê₀ + sin θ·ê₁) + sin γ·d̂,

and the device's spin relative to the hand is ω_dev = s·â with s the signed spin rate
(the motor turns either way, so (s, θ, γ) and (−s, θ ± π, −γ) are the same setting).

Kinematics (Siciliano et al. 2009, §3.1: the hand's angular velocity is the angular part of
the geometric Jacobian, ω_hand = J_O(q)·q̇): the ball leaves with

    ω_ball = ω_hand + R₃(q)·s·â      (all in the Statcast frame),

the gyro part of ω_hand counting as gyro spin like any other.

Drive: the wheel (radius r_w) rolls on the ball (radius r_b) without slip, so the motor
turns at k·|s| with k = r_b/r_w (``gear_ratio``), the other way round from the ball. The
motor + drive are drive-catalogue parts read exactly as a joint's (:mod:`pitchbot.arm.drive_train`):
the peak envelope sets the spin-up time, the thermal model its heat. :func:`duty` holds the
motor's cycle per pitch (:func:`spin_up`, :func:`hold_torque` through the motion,
:func:`spin_down`) against its peak curve and gives its winding temperature at a pitch rate.

Reactions on the arm: the spinning parts carry H = I_s·s·â with the signed net inertia
I_s = I_ball − k·(J_rotor + J_wheel) (the wheel counter-rotates), so the hand must supply
dH/dt = I_s·ṡ·â + ω_hand × H (Euler's equation for a rotor whose axis turns with the
hand; e.g. Greenwood, *Principles of Dynamics*, 2nd ed., 1988, §8.4): the first term
during spin-up, the gyroscopic second during the throw (after release the wheel's alone,
:func:`momentum_inertia`). The planner adds the gyroscopic joint torques to its inverse
dynamics. The device's rigid mass and inertia join link 3 in
:meth:`pitchbot.arm.design.Arm.params`.

Pure maths on the design's frozen dataclasses; errors name the design key and the fix.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import drive_train as _train
from pitchbot.arm.drive_train import DriveTrain
from pitchbot.config import Table
from pitchbot.units import DEG, RPM

if TYPE_CHECKING:
    from pitchbot.arm.design import Arm

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]

__all__ = [
    "SpinDevice",
    "SpinDeviceLimit",
    "SpinSetting",
    "SpinUp",
    "ball_spin",
    "device_axis",
    "device_spin",
    "dump_lines",
    "duty",
    "hand_angular_velocity",
    "hold_torque",
    "momentum_inertia",
    "reaction_joint_torque",
    "reaction_torque",
    "read",
    "setting_for",
    "shipped_device",
    "spin_down",
    "spin_up",
    "with_shipped_device",
]


class SpinDeviceLimit(ValueError):
    """A spin the device cannot give: the message names the limit and what to change."""


@dataclass(frozen=True)
class SpinDevice:
    """The spin device's description (SI; module docstring for the mechanism).

    Attributes
    ----------
    model, source : str
        The product classes and where the figures come from.
    drive_train : DriveTrain
        The wheel motor and its drive (catalogue parts or inline datasheet tables).
    gear_ratio : float
        k = motor speed / ball spin rate = r_ball / r_wheel.
    efficiency : float
        Wheel-to-ball transmission efficiency (rolling and slip losses), 0 < η ≤ 1.
    stator_mass : float
        The wheel motor's mass [kg].
    rotor_inertia : float
        The motor's rotor inertia [kg·m²].
    wheel_inertia : float
        The friction wheel's inertia about its axle [kg·m²].
    ball_inertia : float
        The ball's moment of inertia about a diameter [kg·m²].
    mass : float
        Everything else of the device (frame, wheel, gimbal actuators) [kg].
    com : tuple of 3 float
        Centre of mass of the whole device (motor included) in DH frame 3 [m].
    inertia : tuple of 3 float
        Principal moments of the whole device about ``com``, axes of frame 3 [kg·m²]
        (the rigid, non-spinning body; the spin is in :meth:`spinning_inertia`).
    throw_axis, axis_zero : tuple of 3 float
        d̂ and ê₀ in frame 3, unit and perpendicular.
    spin_max : float
        Design limit on the device's spin rate relative to the hand [rad/s] (wheel and
        bearings); the motor's own limit is applied too (:attr:`spin_limit`).
    tilt_min, tilt_max : float
        Tilt range [rad].
    tilt_rate : float
        Tilt actuator speed [rad/s].
    gyro_max : float
        |γ| limit [rad].
    gyro_rate : float
        Gyro actuator speed [rad/s].
    spin_rate_sd : float
        1σ relative error of the delivered spin rate (datasheet-class tolerance).
    axis_sd : float
        1σ error of each gimbal angle [rad].
    """

    model: str
    source: str
    drive_train: DriveTrain
    gear_ratio: float
    efficiency: float
    stator_mass: float
    rotor_inertia: float
    wheel_inertia: float
    ball_inertia: float
    mass: float
    com: Vec3
    inertia: Vec3
    throw_axis: Vec3
    axis_zero: Vec3
    spin_max: float
    tilt_min: float
    tilt_max: float
    tilt_rate: float
    gyro_max: float
    gyro_rate: float
    spin_rate_sd: float = 0.0
    axis_sd: float = 0.0

    # -- figures that follow from the parts --------------------------------------------------
    @property
    def torque_peak(self) -> float:
        """Peak motor torque at standstill with the drive's current limit [N·m]."""
        return self.drive_train.torque_peak

    @property
    def torque_continuous(self) -> float:
        """Continuous motor torque at standstill [N·m]."""
        return self.drive_train.torque_continuous

    @property
    def speed_max(self) -> float:
        """The motor's maximum speed [rad/s]."""
        return self.drive_train.motor.speed_max

    @property
    def spin_limit(self) -> float:
        """Fastest device spin [rad/s]: min(``spin_max``, motor speed_max / k)."""
        return min(self.spin_max, self.speed_max / self.gear_ratio)

    @property
    def total_mass(self) -> float:
        """Motor + the rest [kg]: what the device adds to link 3."""
        return self.mass + self.stator_mass

    @property
    def spinning_inertia(self) -> float:
        """I_s = I_ball − k·(J_rotor + J_wheel) [kg·m²]: net angular momentum per unit spin s."""
        return self.ball_inertia - self.gear_ratio * (self.rotor_inertia + self.wheel_inertia)

    @property
    def motor_side_inertia(self) -> float:
        """J = J_rotor + J_wheel + I_ball/(k²·η) [kg·m²]: what the motor accelerates (load through the lossy contact)."""
        return self.rotor_inertia + self.wheel_inertia + self.ball_inertia / (self.gear_ratio ** 2 * self.efficiency)

    def basis(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(ê₀, ê₁, d̂) in frame 3."""
        d = np.asarray(self.throw_axis, dtype=float)
        d = d / np.linalg.norm(d)
        e0 = np.asarray(self.axis_zero, dtype=float)
        e0 = e0 - (e0 @ d) * d  # the file's figures are unit and perpendicular to 1e-4
        e0 = e0 / np.linalg.norm(e0)
        return e0, np.cross(d, e0), d


@dataclass(frozen=True)
class SpinSetting:
    """A device setting: signed spin rate s [rad/s] relative to the hand, tilt θ and gyro γ [rad]."""

    rate: float
    tilt: float
    gyro: float

    @property
    def rpm(self) -> float:
        """|s| [rpm]."""
        return abs(self.rate) / RPM


# ----------------------------------------------------------------------------- kinematics
def device_axis(device: SpinDevice, tilt: ArrayLike, gyro: ArrayLike) -> FloatArray:
    """â(θ, γ) in frame 3, shape (..., 3) (module docstring)."""
    e0, e1, d = device.basis()
    t = np.asarray(tilt, dtype=float)[..., None]
    g = np.asarray(gyro, dtype=float)[..., None]
    return np.cos(g) * (np.cos(t) * e0 + np.sin(t) * e1) + np.sin(g) * d


def _hand_rotation(arm: Arm, q: ArrayLike) -> FloatArray:
    """Frame 3 → Statcast rotation, shape (..., 3, 3)."""
    R3 = arm.link_frames(q)[..., 3, :3, :3]
    return arm.base_transform[:3, :3] @ R3


def hand_angular_velocity(arm: Arm, q: ArrayLike, dq: ArrayLike) -> FloatArray:
    """ω_hand = J_O(q)·q̇, Statcast frame, shape (..., 3) [rad/s]."""
    J = arm.jacobian(q)
    w = np.einsum("...ij,...j->...i", J[..., 3:, :], np.asarray(dq, dtype=float))
    return arm.vector_to_statcast(w)


def device_spin(arm: Arm, q: ArrayLike, setting: SpinSetting) -> FloatArray:
    """ω_dev = R₃(q)·s·â, Statcast frame, shape (..., 3) [rad/s]."""
    dev = _device(arm)
    a = device_axis(dev, setting.tilt, setting.gyro) * np.asarray(setting.rate, dtype=float)[..., None]
    return np.einsum("...ij,...j->...i", _hand_rotation(arm, q), a)


def ball_spin(arm: Arm, q: ArrayLike, dq: ArrayLike, setting: SpinSetting | None) -> FloatArray:
    """The ball's spin at release, ω_hand + ω_dev [rad/s, Statcast frame], shape (..., 3).

    ``setting=None`` (or a design without a device) is the hand's angular velocity alone.
    """
    w = hand_angular_velocity(arm, q, dq)
    if setting is None:
        return w
    return w + device_spin(arm, q, setting)


def setting_for(arm: Arm, q: ArrayLike, dq: ArrayLike, omega_ball: ArrayLike) -> SpinSetting:
    """The device setting that makes the ball leave with ``omega_ball`` at release state (q, q̇).

    Solves R₃ᵀ·(ω_ball − ω_hand) = s·â(θ, γ) exactly (â covers the sphere), then picks
    the one of (s, θ, γ), (−s, θ ± π, −γ) inside the tilt range.

    Parameters
    ----------
    arm : Arm
        A design with a spin device.
    q, dq : array_like, shape (3,)
        Release state [rad], [rad/s].
    omega_ball : array_like, shape (3,)
        Requested spin [rad/s, Statcast frame]
        (:func:`pitchbot.ball.statcast.spin_vector` builds it from Savant's numbers).

    Raises
    ------
    SpinDeviceLimit
        The spin rate, tilt or gyro angle is beyond the device; the message names the
        ``[spin_device]`` key and a fix.
    """
    dev = _device(arm)
    need = np.asarray(omega_ball, dtype=float) - hand_angular_velocity(arm, q, dq)
    w = _hand_rotation(arm, q).T @ need
    e0, e1, d = dev.basis()
    rate = float(np.linalg.norm(w))
    hand_rpm = float(np.linalg.norm(hand_angular_velocity(arm, q, dq))) / RPM
    if rate > dev.spin_limit * (1 + 1e-12):
        which = "spin_max" if dev.spin_max <= dev.speed_max / dev.gear_ratio else "the motor's speed_max / gear_ratio"
        raise SpinDeviceLimit(
            f"the ball needs {rate / RPM:.0f} rpm from the spin device (its requested spin minus the hand's "
            f"{hand_rpm:.0f} rpm), beyond the device's {dev.spin_limit / RPM:.0f} rpm ([spin_device] {which}). "
            "Fix: ask for less spin, or fit a faster device (raise spin_max, or a smaller gear_ratio / faster motor)")
    if rate == 0.0:
        return SpinSetting(0.0, 0.0, 0.0)
    gyro = math.asin(max(-1.0, min(1.0, float(w @ d) / rate)))
    tilt = math.atan2(float(w @ e1), float(w @ e0))
    options = [(rate, tilt, gyro), (-rate, tilt - math.pi, -gyro), (-rate, tilt + math.pi, -gyro)]
    inside = [o for o in options if dev.tilt_min <= o[1] <= dev.tilt_max]
    if not inside:
        raise SpinDeviceLimit(
            f"the spin needs a tilt of {tilt / DEG:.1f}° (or {(tilt - math.copysign(math.pi, tilt)) / DEG:.1f}° "
            f"with the wheel reversed), outside [spin_device] tilt_min, tilt_max = [{dev.tilt_min / DEG:.1f}°, "
            f"{dev.tilt_max / DEG:.1f}°]. Fix: widen the tilt range or change the requested spin axis")
    s, t, g = min(inside, key=lambda o: abs(o[1]))
    if abs(g) > dev.gyro_max * (1 + 1e-12):
        raise SpinDeviceLimit(
            f"the spin needs a gyro angle of {abs(g) / DEG:.1f}° (an active spin of about {math.cos(g):.2f} from "
            f"the device), beyond [spin_device] gyro_max = {dev.gyro_max / DEG:.1f}°. Fix: ask for more "
            "spin efficiency, or widen gyro_max")
    return SpinSetting(s, t, g)


# ----------------------------------------------------------------------------- drive
@dataclass(frozen=True)
class SpinUp:
    """Spinning the ball up from rest (or the wheel down to rest) at the motor's peak envelope.

    Attributes
    ----------
    time : float
        Time to reach the spin [s].
    t, motor_speed, motor_torque : ndarray, shape (n,)
        Samples every ``dt`` [s], [rad/s], [N·m]: feed them to
        :func:`pitchbot.arm.drives.sustained_pitch_rate` for the heat.
    dt : float
    """

    time: float
    t: FloatArray
    motor_speed: FloatArray
    motor_torque: FloatArray
    dt: float


def spin_up(device: SpinDevice, spin_rate: float, *, dt: float = 1e-4) -> SpinUp:
    """Spin-up from rest to ``spin_rate`` [rad/s, ball] at the motor's peak torque curve.

    J·dω_m/dt = T_peak(ω_m), J = :attr:`SpinDevice.motor_side_inertia`, ω_m = k·s; so
    t = ∫₀^{k·s} J / T_peak(ω) dω, integrated with forward Euler at step ``dt`` (the
    envelope is flat up to its knee; the step's error is below dt).

    Raises
    ------
    SpinDeviceLimit
        Beyond the device's spin limit, or where the envelope gives no torque.
    """
    s = abs(float(spin_rate))
    if s > device.spin_limit * (1 + 1e-12):
        raise SpinDeviceLimit(f"{s / RPM:.0f} rpm is beyond the device's {device.spin_limit / RPM:.0f} rpm "
                              "([spin_device] spin_max or the motor's speed). Fix: ask for less spin")
    return _ramp(device, device.motor_side_inertia, device.gear_ratio * s, dt, braking=False)


def spin_down(device: SpinDevice, spin_rate: float, *, dt: float = 1e-4) -> SpinUp:
    """Braking the wheel alone (the ball has left) from ``spin_rate`` [rad/s, ball] to rest at the braking peak curve.

    The same integral as :func:`spin_up` with J = J_rotor + J_wheel and the drive's braking
    curve (:meth:`pitchbot.arm.drive_train.DriveTrain.torque_available`, ``braking=True``);
    ``motor_speed`` falls from k·s to 0 and ``motor_torque`` holds the magnitudes.
    """
    return _ramp(device, device.rotor_inertia + device.wheel_inertia, device.gear_ratio * abs(float(spin_rate)), dt,
                 braking=True)


def _ramp(device: SpinDevice, inertia: float, target: float, dt: float, *, braking: bool) -> SpinUp:
    """Motor speed 0 → ``target`` [rad/s] (``braking``: ``target`` → 0) on ``inertia`` [kg·m²] at the peak curve.

    Forward Euler at ``dt``, each step at the torque available at its starting speed.
    """
    speeds, torques = [0.0 if not braking else target], []
    w, left = speeds[0], target
    while left > 0.0:
        torque = float(device.drive_train.torque_available(w, braking=braking))
        if torque <= 0.0:
            raise SpinDeviceLimit(f"the motor's envelope gives no torque at {w / RPM:.0f} rpm, short of the "
                                  f"{target / RPM:.0f} rpm needed. Fix: a faster motor or a smaller gear_ratio")
        torques.append(torque)
        change = min(left, torque / inertia * dt)
        left -= change
        w = w - change if braking else w + change
        speeds.append(0.0 if braking and left == 0.0 else (target if left == 0.0 else w))
    torques.append(0.0)  # holding the spin (or at rest): only friction, not modelled
    n = len(speeds)
    time = (n - 1) * dt  # the last step is partial: over by less than dt
    return SpinUp(time, dt * np.arange(n, dtype=float), np.array(speeds), np.array(torques), dt)


def hold_torque(arm: Arm, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, setting: SpinSetting,
                *, with_ball: ArrayLike = True) -> FloatArray:
    """Motor torque about â that keeps the spin s relative to the hand while the hand turns [N·m], (...,).

    The ball and the wheel must follow the hand's angular acceleration about the spin axis,
    α_a = â·α_hand with α_hand = J_O·q̈ + J̇_O·q̇ (d/dt(ω·â) = α·â: â turns with the hand).
    At the contact the force on the ball, F at r_b·n̂, and −F on the wheel at −r_w·n̂ give
    torques r_b·n̂×F and r_w·n̂×F about parallel axes, so the wheel receives the ball's torque
    I_ball·α_a times 1/k, in the same sense. Euler's equation of wheel + rotor about the axle,
    (J_rotor + J_wheel)·α_a = T + I_ball·α_a/k, gives

        T = (J_rotor + J_wheel − I_ball/k)·α_a   (ball in the hand),   T = (J_rotor + J_wheel)·α_a   (after release),

    lossless contact (its loss is (1 − η) of the small power through it). Signed about â, in
    the sense of the motor speed −k·s·â (:func:`duty`). Friction at constant spin is not modelled.
    """
    dev = _device(arm)
    axis = np.einsum("...ij,...j->...i", _hand_rotation(arm, q), device_axis(dev, setting.tilt, setting.gyro))
    qa, dqa = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    alpha = np.einsum("...ij,...j->...i", arm.jacobian(qa)[..., 3:, :], np.asarray(ddq, dtype=float)) \
        + np.einsum("...ij,...j->...i", arm.jacobian_dot(qa, dqa)[..., 3:, :], dqa)
    alpha_a = np.einsum("...i,...i->...", arm.vector_to_statcast(alpha), axis)
    rotating = dev.rotor_inertia + dev.wheel_inertia
    inertia = np.where(np.asarray(with_ball, dtype=bool), rotating - dev.ball_inertia / dev.gear_ratio, rotating)
    return np.asarray(inertia * alpha_a, dtype=float)


def duty(arm: Arm, t: ArrayLike, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, held: ArrayLike,
         setting: SpinSetting, pitches_per_minute: float | None, *, heat: bool = True) -> dict[str, Any]:
    """The device motor over one pitch: its torque against the peak envelope, and its heat when repeated.

    The cycle: :func:`spin_up` from rest (before the motion), :func:`hold_torque` through the
    motion (ball ``held`` up to release, the wheel alone after), :func:`spin_down` after it
    (the next ball is loaded at rest). Every sample's motor torque is held against the peak
    curve of its quadrant (motoring, or braking where T·ω < 0), the drive train's own
    :meth:`~pitchbot.arm.drive_train.DriveTrain.torque_available` as for a joint; the heat is
    the joints' two-node model (:func:`pitchbot.arm.drives.sustained_pitch_rate`,
    :func:`pitchbot.arm.drives.winding_peak`), the cycle resampled at the motion's step.

    Parameters
    ----------
    arm : Arm
        A design with a spin device.
    t : array_like, shape (n,)
        Sample times of the motion [s] (increasing).
    q, dq, ddq : array_like, shape (n, 3)
        The motion [rad], [rad/s], [rad/s²].
    held : array_like of bool, shape (n,)
        The ball is in the hand.
    setting : SpinSetting
    pitches_per_minute : float or None
        The robot's pitch rate (the joints' sustained rate); ``None``: the device's own.
    heat : bool
        ``False``: the envelope check alone (the planner's, per candidate motion); the heat
        keys are then absent.

    Returns
    -------
    dict
        ``motor`` (catalogue key), ``spin_up_s``, ``spin_down_s``, ``cycle_s`` [s];
        ``hold_torque_peak_nm`` [N·m]; ``envelope_ratio`` (largest |T|/available over the
        cycle) and ``envelope_at`` ("spin-up", "throw", "spin-down"); ``sustained_pitches_per_minute``
        (the device alone); ``pitches_per_minute`` (the rate the heat is taken at: the
        robot's, or the device's own if slower or no rate is given); ``winding_peak_c`` and
        ``winding_max_c`` [°C].

    Raises
    ------
    SpinDeviceLimit
        A sample's torque is beyond the motor's peak envelope (the message names the motor,
        the speed, the torques and a fix).
    """
    from pitchbot.arm import drives

    dev = _device(arm)
    train = dev.drive_train
    ts = np.asarray(t, dtype=float)
    step = float(np.median(np.diff(ts)))
    hold = hold_torque(arm, q, dq, ddq, setting, with_ball=held)
    w_m = -dev.gear_ratio * setting.rate   # the motor turns the other way round from the ball, about â
    up, down = spin_up(dev, abs(setting.rate)), spin_down(dev, abs(setting.rate))
    phases = (("spin-up", up.motor_speed, up.motor_torque, False),
              ("throw", np.full(hold.shape, abs(w_m)), np.abs(hold), hold * w_m < 0),
              ("spin-down", down.motor_speed, down.motor_torque, True))
    worst = (0.0, "", 0.0, 0.0, 0.0)
    for name, speed, torque, braking in phases:
        motoring = train.torque_available(speed)
        avail = np.where(braking, train.torque_available(speed, braking=True), motoring)
        ratio = torque / avail
        k = int(np.argmax(ratio))
        if ratio[k] > worst[0]:
            worst = (float(ratio[k]), name, float(speed[k]), float(torque[k]), float(avail[k]))
    if worst[0] > 1.0 + 1e-9:
        raise SpinDeviceLimit(
            f"the spin device's motor ({train.motor_id or 'its [spin_device] datasheet'}) needs {worst[3]:.3g} N·m at "
            f"{worst[2] / RPM:.0f} rpm during the {worst[1]}, beyond its peak envelope of {worst[4]:.3g} N·m there. "
            "Fix: a motor with more peak torque at that speed, a lighter wheel (wheel_inertia), or less spin")
    envelope = {"motor": train.motor_id, "spin_up_s": up.time, "spin_down_s": down.time,
                "hold_torque_peak_nm": float(np.max(np.abs(hold))), "envelope_ratio": worst[0], "envelope_at": worst[1]}
    if not heat:
        return envelope
    # the cycle at the motion's step, for the heat (spin-up and spin-down recomputed at that step)
    grid = np.arange(ts[0], ts[-1], step)
    up_c, down_c = spin_up(dev, abs(setting.rate), dt=step), spin_down(dev, abs(setting.rate), dt=step)
    torque = np.concatenate([up_c.motor_torque[:-1], np.interp(grid, ts, np.abs(hold)), down_c.motor_torque[:-1]])
    speed = np.concatenate([up_c.motor_speed[:-1], np.full(grid.size, abs(w_m)), down_c.motor_speed[:-1]])
    cycle = step * torque.size
    own = drives.sustained_pitch_rate(train.motor, train.thermal, torque, speed, step)
    rate = own if pitches_per_minute is None else min(float(pitches_per_minute), own)
    peak = drives.winding_peak(train.motor, train.thermal, torque, speed, step, rate) if rate > 0 else math.inf
    return {**envelope, "cycle_s": cycle, "sustained_pitches_per_minute": own, "pitches_per_minute": rate,
            "winding_peak_c": peak, "winding_max_c": train.thermal.winding_max_c}


def momentum_inertia(device: SpinDevice, *, with_ball: bool = True) -> float:
    """Net angular momentum of the spinning parts per unit device spin s [kg·m²].

    With the ball in the hand, I_s = I_ball − k·(J_rotor + J_wheel) (:attr:`SpinDevice.spinning_inertia`);
    after release the wheel and rotor keep turning at k·s the other way: −k·(J_rotor + J_wheel).
    """
    wheel = -device.gear_ratio * (device.rotor_inertia + device.wheel_inertia)
    return device.spinning_inertia if with_ball else wheel


def reaction_torque(arm: Arm, q: ArrayLike, dq: ArrayLike, setting: SpinSetting,
                    spin_accel: ArrayLike = 0.0, *, with_ball: ArrayLike = True) -> FloatArray:
    """Torque the device puts on the hand, −dH/dt [N·m, Statcast frame], per sample (..., 3).

    dH/dt = I·ṡ·â + ω_hand × (I·s·â) (module docstring; Euler's equation for a rotor carried
    by a turning body, Greenwood, *Principles of Dynamics*, 2nd ed., 1988, §8.4): the first
    term during spin-up (``spin_accel`` = ṡ [rad/s²]), the gyroscopic second while the arm
    turns. I = :func:`momentum_inertia`, with the ball where ``with_ball`` (bool, or per
    sample (...,)) and the wheel alone after release.
    """
    dev = _device(arm)
    axis = np.einsum("...ij,...j->...i", _hand_rotation(arm, q), device_axis(dev, setting.tilt, setting.gyro))
    inertia = np.where(np.asarray(with_ball, dtype=bool), momentum_inertia(dev), momentum_inertia(dev, with_ball=False))
    H = (inertia * np.asarray(setting.rate, dtype=float))[..., None] * axis
    dH = (inertia * np.asarray(spin_accel, dtype=float))[..., None] * axis \
        + np.cross(hand_angular_velocity(arm, q, dq), H)
    return -dH


def reaction_joint_torque(arm: Arm, q: ArrayLike, dq: ArrayLike, setting: SpinSetting,
                          spin_accel: ArrayLike = 0.0, *, with_ball: ArrayLike = True) -> FloatArray:
    """Extra joint torques the motors supply against the device's reaction, J_Oᵀ·dH/dt [N·m], (..., 3).

    By virtual work: a torque τ_h the hand exerts costs τ = J_O(q)ᵀ·τ_h at the joints
    (Siciliano §3.8.1), both in the base frame. The planner adds these to its inverse
    dynamics (:func:`pitchbot.planning.planner.plan`, ``with_ball`` up to release).
    """
    tau_hand = arm.vector_from_statcast(-reaction_torque(arm, q, dq, setting, spin_accel, with_ball=with_ball))
    return np.einsum("...ji,...j->...i", arm.jacobian(q)[..., 3:, :], tau_hand)


def _device(arm: Arm) -> SpinDevice:
    dev = getattr(arm, "spin_device", None)
    if dev is None:
        raise SpinDeviceLimit("the design has no spin device: the ball leaves with the hand's angular velocity "
                              "only. Fix: add a [spin_device] section (the default design's, pitchbot/data/default_arm.toml)")
    return dev  # type: ignore[no-any-return]


# ----------------------------------------------------------------------------- TOML
def _unit(t: Table, key: str, what: str) -> Vec3:
    v = np.array(t.vector(key, 3, what=what))
    n = float(np.linalg.norm(v))
    if not n > 0:
        raise t.error(key, "is the zero vector", f"give {what} as a direction in DH frame 3")
    if abs(n - 1.0) > 1e-4:
        raise t.error(key, f"has length {n:.6g}, not 1", f"normalise it: {(v / n).round(6).tolist()}")
    return tuple(float(x) for x in v)  # type: ignore[return-value]


def read(top: Table, moments: Callable[[Table, str, str], Vec3]) -> SpinDevice | None:
    """The optional ``[spin_device]`` table of a design file, or ``None``.

    ``moments(table, key, what)`` validates principal moments (the design's own rule).
    """
    t = top.table("spin_device", what="the spin device in the hand", optional=True)
    if t is None:
        return None
    if not any(t.has(k) for k in _train.PART_KEYS + _train.INLINE_KEYS):
        raise t.error("catalog_motor", "missing", "name the wheel motor and its drive: catalog_motor = \"...\", "
                      "catalog_drive = \"...\" (drive catalogue keys), or [spin_device.datasheet] / [spin_device.drive]")
    parts = _train.read_parts(t)
    assert parts is not None
    train, f = parts
    e0 = _unit(t, "axis_zero", "the device axis at zero tilt and gyro (frame 3)")
    d = _unit(t, "throw_axis", "the throwing direction the tilt turns about (frame 3)")
    if abs(float(np.dot(e0, d))) > 1e-4:
        raise t.error("axis_zero", f"is not perpendicular to throw_axis (cosine {float(np.dot(e0, d)):.3g})",
                      "give axis_zero at 90° to throw_axis: the tilt turns it about the throwing direction")
    tilt_min = t.number("tilt_min", unit="rad", what="the lower tilt limit", ge=-math.pi, le=math.pi)
    tilt_max = t.number("tilt_max", unit="rad", what="the upper tilt limit", ge=-math.pi, le=math.pi)
    if not tilt_min < tilt_max:
        raise t.error("tilt_max", f"must be greater than tilt_min ({tilt_min:g} rad)", "swap or correct the limits")
    if tilt_max - tilt_min < math.pi:
        raise t.error("tilt_max", f"the tilt range {tilt_max - tilt_min:g} rad is under π: with the wheel "
                      "reversible it must span π to reach every spin axis", "widen tilt_min/tilt_max to ≥ π rad")
    dev = SpinDevice(
        model=t.string("model", what="the product classes (wheel motor, gimbal)"),
        source=t.string("source", what="where the figures come from"),
        drive_train=train, gear_ratio=f["gear_ratio"], efficiency=f["efficiency"],
        stator_mass=f["stator_mass"], rotor_inertia=f["rotor_inertia"],
        wheel_inertia=t.number("wheel_inertia", unit="kg·m²", what="the wheel's inertia about its axle", ge=0),
        ball_inertia=t.number("ball_inertia", unit="kg·m²", what="the ball's moment of inertia", gt=0),
        mass=t.number("mass", unit="kg", what="the device's mass besides the motor", ge=0),
        com=t.vector("com", 3, unit="m", what="the device's centre of mass in frame 3"),  # type: ignore[arg-type]
        inertia=moments(t, "inertia", "the device's principal moments about its centre of mass"),
        throw_axis=d, axis_zero=e0,
        spin_max=t.number("spin_max", unit="rad/s", what="the device's spin limit", gt=0),
        tilt_min=tilt_min, tilt_max=tilt_max,
        tilt_rate=t.number("tilt_rate", unit="rad/s", what="the tilt actuator's speed", gt=0),
        gyro_max=t.number("gyro_max", unit="rad", what="the gyro angle limit", ge=0, lt=math.pi / 2),
        gyro_rate=t.number("gyro_rate", unit="rad/s", what="the gyro actuator's speed", gt=0),
        spin_rate_sd=t.number("spin_rate_sd", what="1σ relative spin-rate error", ge=0, lt=1, default=0.0),
        axis_sd=t.number("axis_sd", unit="rad", what="1σ error of each gimbal angle", ge=0, default=0.0),
    )
    t.finish()
    return dev


def dump_lines(dev: SpinDevice) -> list[str]:
    """TOML lines of the ``[spin_device]`` table (``from_toml(to_toml(arm)) == arm``)."""
    def num(x: float) -> str:
        return repr(float(x))

    def vec(v: Vec3) -> str:
        return "[" + ", ".join(num(x) for x in v) + "]"

    def q(s: str) -> str:
        return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'

    # the joints' drive-train lines, with this device's meaning of the shared keys
    meaning = {"gear_ratio": "motor speed / ball spin = r_ball / r_wheel",
               "efficiency": "wheel-to-ball transmission efficiency",
               "stator_mass": "kg, the wheel motor", "rotor_inertia": "kg·m², the motor's rotor"}
    train = [f"{line.split('#')[0].rstrip()}  # {meaning[line.split()[0]]}" if line.split()[0] in meaning else line
             for line in _train.dump_lines(dev.drive_train, dev)]
    return ["", "[spin_device]", f"model = {q(dev.model)}", f"source = {q(dev.source)}", *train,
            f"wheel_inertia = {num(dev.wheel_inertia)}  # kg·m², about the axle",
            f"ball_inertia = {num(dev.ball_inertia)}  # kg·m², about a diameter",
            f"mass = {num(dev.mass)}  # kg, everything but the motor",
            f"com = {vec(dev.com)}  # m, frame 3, the whole device",
            f"inertia = {vec(dev.inertia)}  # kg·m², principal moments about com (rigid, not spinning)",
            f"throw_axis = {vec(dev.throw_axis)}  # frame 3: the tilt turns about it",
            f"axis_zero = {vec(dev.axis_zero)}  # frame 3: the spin axis at zero tilt and gyro",
            f"spin_max = {num(dev.spin_max)}  # rad/s, {dev.spin_max / RPM:.0f} rpm relative to the hand",
            f"tilt_min = {num(dev.tilt_min)}  # rad", f"tilt_max = {num(dev.tilt_max)}  # rad",
            f"tilt_rate = {num(dev.tilt_rate)}  # rad/s", f"gyro_max = {num(dev.gyro_max)}  # rad",
            f"gyro_rate = {num(dev.gyro_rate)}  # rad/s",
            f"spin_rate_sd = {num(dev.spin_rate_sd)}  # 1σ, relative", f"axis_sd = {num(dev.axis_sd)}  # rad, 1σ",
            *_train.dump_subtables(dev.drive_train, "spin_device")]


def shipped_device() -> SpinDevice:
    """The shipped spin device: the ``[spin_device]`` section of the default design (``data/default_arm.toml``)."""
    from pitchbot.arm.design import Arm

    dev = Arm.default().spin_device
    assert dev is not None, "pitchbot/data/default_arm.toml lost its [spin_device] section"
    return dev


def with_shipped_device(arm: Arm) -> Arm:
    """``arm`` with the shipped spin device in its hand (CLI ``--spin-device``).

    The default design carries the device already; for a design that has exactly this device
    (the default, or a copy of its section) ``arm`` is returned unchanged.

    Raises
    ------
    SpinDeviceLimit
        The design has a different ``[spin_device]`` of its own.
    """
    dev = shipped_device()
    if arm.spin_device is None:
        return arm.replace(spin_device=dev)
    if arm.spin_device != dev:
        raise SpinDeviceLimit("the design has a [spin_device] section of its own: drop --spin-device (it adds the "
                              "default design's device to a design without one)")
    return arm
