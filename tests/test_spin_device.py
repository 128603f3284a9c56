"""The spin device: ball spin at release, its inverse, limits, the device's load on the arm, and the lift.

Expected values come from independent computations: finite differences of the forward
kinematics (the hand's angular velocity, the device body's motion), scipy's rotations (the
device axis), Newton–Euler for the device's rigid body, the closed-form spin-up of a
constant-torque motor, and a constant-lift estimate of the Magnus rise (Nathan's Cl).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pitchbot
from pitchbot.arm import spin_device as sd
from pitchbot.ball.pitch_types import pitch_types
from pitchbot.config import ConfigError
from pitchbot.planning.release_spin import device_setting, spin_at_release
from pitchbot.units import G0, MPH, RPM

ARM = pitchbot.Arm.default()  # the default design carries the shipped device ([spin_device] of data/default_arm.toml)
BARE = ARM.replace(spin_device=None)
Q = np.array(ARM.release_q)


def _release_dq(speed_mph: float = 90.0, q: np.ndarray = Q) -> np.ndarray:
    """Joint rates giving a release velocity toward the plate, slightly down (a pitch's)."""
    v = np.array([0.0, -1.0, -0.04])
    return ARM.joint_velocity(q, ARM.vector_from_statcast(v / np.linalg.norm(v) * speed_mph * MPH))


DQ = _release_dq()


def _R_hand(q: np.ndarray) -> np.ndarray:
    """Frame 3 → Statcast, from the forward kinematics (not the Jacobian)."""
    return ARM.base_transform[:3, :3] @ ARM.link_frames(q)[3, :3, :3]


def _omega_fd(q: np.ndarray, dq: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Hand angular velocity from central differences of R(q + q̇·t): [ω]× = Ṙ·Rᵀ."""
    Rdot = (_R_hand(q + dq * h) - _R_hand(q - dq * h)) / (2 * h)
    W = Rdot @ _R_hand(q).T
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def _axis_by_rotations(dev: sd.SpinDevice, tilt: float, gyro: float) -> np.ndarray:
    """â: axis_zero turned by the tilt about throw_axis, then tipped by the gyro angle toward it."""
    d = np.array(dev.throw_axis) / np.linalg.norm(dev.throw_axis)
    a = Rotation.from_rotvec(tilt * d).apply(np.array(dev.axis_zero))
    k = np.cross(a, d)
    return Rotation.from_rotvec(gyro * k / np.linalg.norm(k)).apply(a)


# -- kinematics -----------------------------------------------------------------------------------
def test_hand_angular_velocity_matches_finite_differences_of_the_forward_kinematics():
    for dq in (DQ, np.array([3.0, -20.0, 11.0])):
        np.testing.assert_allclose(sd.hand_angular_velocity(ARM, Q, dq), _omega_fd(Q, dq), atol=1e-6)
    # the figure: about 383 rpm of topspin (+x for a pitch toward −y) without a device
    w = sd.hand_angular_velocity(ARM, Q, DQ)
    assert w[0] > 0 and 350 < np.linalg.norm(w) / RPM < 420


@pytest.mark.parametrize("setting", [sd.SpinSetting(2500 * RPM, 0.5, 0.3), sd.SpinSetting(-1800 * RPM, -1.2, -0.9),
                                     sd.SpinSetting(3000 * RPM, 1.6, 1.3)])
def test_ball_spin_is_hand_plus_device_computed_independently(setting):
    dev = ARM.spin_device
    expected = _omega_fd(Q, DQ) + _R_hand(Q) @ (setting.rate * _axis_by_rotations(dev, setting.tilt, setting.gyro))
    np.testing.assert_allclose(sd.ball_spin(ARM, Q, DQ, setting), expected, atol=1e-5)


def test_zero_setting_is_backspin_at_the_release_pose():
    # axis_zero = z3, the elbow axis, which points along −x at q1 = 0: backspin (ball/spin.py's example)
    r = spin_at_release(ARM, Q, DQ, sd.SpinSetting(2000 * RPM, 0.0, 0.0))
    w_dev = r.omega - r.hand
    np.testing.assert_allclose(w_dev / np.linalg.norm(w_dev), [-1.0, 0.0, 0.0], atol=1e-9)


# -- the inverse --------------------------------------------------------------------------------
@pytest.mark.parametrize("code", list(pitch_types()))
@pytest.mark.parametrize("hand", ["R", "L"])
def test_every_preset_round_trips_to_1_percent_and_1_degree(code, hand):
    p = pitch_types()[code].savant(hand)
    q = Q + np.array([0.05, -0.1, 0.15])   # a release state that is not the pose throw_axis was set at
    dq = _release_dq(p["release_speed"], q)
    s = device_setting(ARM, q, dq, spin_rpm=p["release_spin_rate"], spin_axis_deg=p["spin_axis"],
                       spin_efficiency=p["spin_efficiency"])
    r = spin_at_release(ARM, q, dq, s)
    assert r.release_spin_rate == pytest.approx(p["release_spin_rate"], rel=0.01)
    assert abs((r.spin_axis - p["spin_axis"] + 180) % 360 - 180) < 1.0
    assert r.spin_efficiency == pytest.approx(p["spin_efficiency"], abs=0.01)
    dev = ARM.spin_device
    assert dev.tilt_min <= s.tilt <= dev.tilt_max and abs(s.gyro) <= dev.gyro_max
    assert abs(s.rate) <= dev.spin_limit


def test_a_4000_rpm_request_on_a_3000_rpm_device_is_refused_naming_the_limit():
    small = ARM.with_spin_device(spin_max=3000 * RPM)
    with pytest.raises(sd.SpinDeviceLimit, match=r"3000 rpm \(\[spin_device\] spin_max\).*Fix"):
        device_setting(small, Q, DQ, spin_rpm=4000.0, spin_axis_deg=180.0)
    # the hand's topspin counts: 2,700 rpm of backspin needs ~3,080 rpm from the device
    with pytest.raises(sd.SpinDeviceLimit, match="minus the hand's"):
        device_setting(small, Q, DQ, spin_rpm=2700.0, spin_axis_deg=180.0)
    device_setting(small, Q, DQ, spin_rpm=2500.0, spin_axis_deg=180.0)   # within


def test_gyro_and_tilt_limits_are_refused_with_the_key():
    narrow = ARM.with_spin_device(gyro_max=0.3)
    with pytest.raises(sd.SpinDeviceLimit, match="gyro_max"):
        device_setting(narrow, Q, DQ, spin_rpm=2400.0, spin_axis_deg=115.0, spin_efficiency=0.35)
    with pytest.raises(ValueError, match="spin_efficiency"):
        device_setting(ARM, Q, DQ, spin_rpm=2400.0, spin_axis_deg=115.0, spin_efficiency=1.2)
    with pytest.raises(sd.SpinDeviceLimit, match=r"no spin device.*\[spin_device\]"):
        device_setting(BARE, Q, DQ, spin_rpm=2000.0, spin_axis_deg=180.0)


# -- the design file ------------------------------------------------------------------------------
def test_the_section_round_trips_and_is_optional():
    assert pitchbot.Arm.from_toml_string(ARM.to_toml()) == ARM
    assert pitchbot.Arm.from_toml_string(BARE.to_toml()).spin_device is None


def test_the_shipped_device_is_added_to_a_design_without_one_and_refused_beside_another():
    # the shipped device is the default design's section (data/default_arm.toml): adding it back to the
    # design without it gives the default design (identity); the default design is returned as it is
    assert ARM.spin_device is not None and sd.shipped_device() == ARM.spin_device
    assert sd.with_shipped_device(BARE) == ARM
    assert sd.with_shipped_device(ARM) is ARM
    other = ARM.with_spin_device(spin_max=314.0)
    with pytest.raises(sd.SpinDeviceLimit, match=r"\[spin_device\] section of its own.*drop --spin-device"):
        sd.with_shipped_device(other)


@pytest.mark.parametrize(("old", "new", "key"), [
    ('axis_zero = [0.0, 0.0, 1.0]', 'axis_zero = [0.0, 0.0, 2.0]', "spin_device.axis_zero"),
    ('axis_zero = [0.0, 0.0, 1.0]', 'axis_zero = [0.0, 1.0, 0.0]', "spin_device.axis_zero"),
    ('catalog_motor = "premo_1C"', 'catalog_motor = "premo_1X"', "spin_device.catalog_motor"),
    ('wheel_inertia = ', 'wheel_inertai = ', "spin_device.wheel_inertia"),
])
def test_bad_sections_name_the_key(old, new, key):
    text = ARM.to_toml()
    assert old in text
    with pytest.raises(ConfigError) as exc:
        pitchbot.Arm.from_toml_string(text.replace(old, new, 1))
    assert exc.value.key == key and exc.value.fix


# -- the device's load on the arm ------------------------------------------------------------------
def _newton_euler_device(q, dq, ddq, h=1e-5):
    """Joint torques that carry the device's rigid body along q(t), by Newton–Euler and virtual work.

    Base frame, gravity G0 along −z0; velocities and accelerations by finite differences of the
    forward kinematics along q(t) = q + q̇·t + ½·q̈·t².
    """
    dev = ARM.spin_device
    m, c, inertia = dev.total_mass, np.array(dev.com), np.diag(dev.inertia)

    def frame(t):
        T = ARM.link_frames(q + dq * t + 0.5 * ddq * t * t)[3]
        return T[:3, :3], T[:3, :3] @ c + T[:3, 3]

    (Rm, pm), (R0, p0), (Rp, pp) = frame(-h), frame(0.0), frame(h)
    a = (pp - 2 * p0 + pm) / h**2
    W = ((Rp - Rm) / (2 * h)) @ R0.T
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])

    def omega_at(t):
        Wt = ((frame(t + h)[0] - frame(t - h)[0]) / (2 * h)) @ frame(t)[0].T
        return np.array([Wt[2, 1], Wt[0, 2], Wt[1, 0]])

    alpha = (omega_at(h) - omega_at(-h)) / (2 * h)
    Iw = R0 @ inertia @ R0.T
    force = m * (a + np.array([0.0, 0.0, G0]))
    moment = Iw @ alpha + np.cross(w, Iw @ w)
    Jv = np.empty((3, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1e-6
        Jv[:, i] = (ARM.link_frames(q + e)[3, :3, :3] @ c + ARM.link_frames(q + e)[3, :3, 3]
                    - ARM.link_frames(q - e)[3, :3, :3] @ c - ARM.link_frames(q - e)[3, :3, 3]) / 2e-6
    return Jv.T @ force + ARM.jacobian(q)[3:].T @ moment


@pytest.mark.parametrize("state", [(Q, DQ, np.array([5.0, -300.0, -150.0])),
                                   (np.array([0.3, 1.5, 0.4]), np.array([2.0, -10.0, 20.0]), np.array([0.0, 80.0, -40.0]))])
def test_the_device_mass_changes_the_joint_torques_by_newton_euler(state):
    q, dq, ddq = state
    diff = ARM.inverse_dynamics(q, dq, ddq, friction=False) - BARE.inverse_dynamics(q, dq, ddq, friction=False)
    np.testing.assert_allclose(diff, _newton_euler_device(q, dq, ddq), rtol=1e-4, atol=2e-3)
    assert np.max(np.abs(diff)) > 10.0   # 0.85 kg at the tip of a 90 mph throw is not negligible


def test_reaction_torque_is_minus_the_rate_of_change_of_the_spinning_momentum():
    dev = ARM.spin_device
    s = sd.SpinSetting(2600 * RPM, 0.4, 0.2)
    sdot = 5.0e4   # rad/s², spinning up
    h = 1e-6

    def H(t):  # the spinning parts' momentum, I_s·s(t)·R(q(t))·â
        return dev.spinning_inertia * (s.rate + sdot * t) * (_R_hand(Q + DQ * t) @ _axis_by_rotations(dev, s.tilt, s.gyro))

    dH = (H(h) - H(-h)) / (2 * h)
    np.testing.assert_allclose(sd.reaction_torque(ARM, Q, DQ, s, sdot), -dH, rtol=1e-6, atol=1e-9)
    # joint side by virtual work: the power J_Oᵀ·τ_h·q̇ equals τ_h·ω_hand
    tau_j = sd.reaction_joint_torque(ARM, Q, DQ, s, sdot)
    assert tau_j @ DQ == pytest.approx(dH @ sd.hand_angular_velocity(ARM, Q, DQ), rel=1e-9)


def test_spin_up_time_is_the_constant_torque_closed_form_below_the_envelope_knee():
    dev = ARM.spin_device
    target = 2300 * RPM
    w_m = dev.gear_ratio * target
    # the peak curve is flat (the current limit) up to this motor speed: checked, not assumed
    assert float(dev.drive_train.torque_available(w_m)) == pytest.approx(dev.torque_peak, rel=1e-9)
    up = sd.spin_up(dev, target)
    assert up.time == pytest.approx(dev.motor_side_inertia * w_m / dev.torque_peak, abs=up.dt)
    assert up.motor_speed[-1] == pytest.approx(w_m)
    with pytest.raises(sd.SpinDeviceLimit, match="3600 rpm"):
        sd.spin_up(dev, 4000 * RPM)


# -- the ball's flight ---------------------------------------------------------------------------
def test_a_2300_rpm_four_seamer_rises_by_the_nathan_lift():
    ball, env = pitchbot.Ball.default(), pitchbot.Environment.standard()
    p0 = np.array([0.0, 16.8, 1.8])
    v0 = np.array([0.0, -94.0 * MPH, -1.0])
    w = pitch_types()["FF"].spin_rate
    assert w == pytest.approx(2300 * RPM)
    spin = pitchbot.fly(p0, v0, [-w, 0.0, 0.0], ball=ball, env=env)     # pure backspin (axis 180°)
    none = pitchbot.fly(p0, v0, [0.0, 0.0, 0.0], ball=ball, env=env)
    rise = spin.plate_z - none.plate_z
    # constant-lift estimate: Δz = ½·a_L·t², a_L = K·Cl·v̄², K = ρA/(2m), Cl = 1.120·S/(0.583 + 2.333·S)
    # (Nathan's model, ball/aero.py), S = r·ω/v̄ at the mean of the release and plate speeds. The
    # spinning ball also flies longer (Nathan's Cd grows 0.0292 per 1000 rpm), so it falls further
    # under gravity and its initial −1 m/s over the extra time: subtract those (closed form too).
    vbar = 0.5 * (spin.release_speed + spin.plate_speed)
    S = ball.radius * w / vbar
    cl = 1.120 * S / (0.583 + 2.333 * S)
    a_l = env.air_density * ball.area / (2 * ball.mass) * cl * vbar**2
    ts, tn = spin.flight_time, none.flight_time
    assert ts > tn
    estimate = 0.5 * a_l * ts**2 - 0.5 * G0 * (ts**2 - tn**2) - abs(v0[2]) * (ts - tn)
    assert rise == pytest.approx(estimate, rel=0.02)   # measured: 20.42 in against 20.35 in (0.35 %)
    assert 0.45 < rise < 0.60   # 18-24 in from 55 ft; the "about 16 in" is Savant's pfx, from 40 ft


def test_spin_down_is_the_constant_torque_closed_form_on_the_wheel_alone():
    dev = ARM.spin_device
    w_m = dev.gear_ratio * 2600 * RPM
    J = dev.rotor_inertia + dev.wheel_inertia   # the ball has left: rotor and wheel only
    brake = float(dev.drive_train.torque_available(w_m, braking=True))
    # the braking curve is flat (the current limit) from standstill to this speed: checked, not assumed
    assert float(dev.drive_train.torque_available(0.0, braking=True)) == pytest.approx(brake, rel=1e-9)
    down = sd.spin_down(dev, 2600 * RPM)
    assert down.time == pytest.approx(J * w_m / brake, abs=down.dt)
    assert down.motor_speed[0] == pytest.approx(w_m) and down.motor_speed[-1] == 0.0
    assert np.all(np.diff(down.motor_speed) <= 0) and np.all(down.motor_torque[:-1] == pytest.approx(brake))


@pytest.mark.parametrize("with_ball", [True, False])
def test_the_holding_torque_is_lagranges_equation_of_the_spinning_parts(with_ball):
    # Lagrange, independent of the contact-force balance in hold_torque's docstring: with φ the rotor angle
    # relative to the hand about â, φ̇ = −k·s, and ω_a = ω_hand·â, the spinning parts' kinetic energy about
    # their (parallel) axles is T = ½·J_rw·(ω_a + φ̇)² + ½·I_b·(ω_a − φ̇/k)² (the ball only while held);
    # at constant φ̇ the motor torque is d/dt ∂T/∂φ̇. ω_a(t) from finite differences of the forward
    # kinematics along q(t) = q + q̇·t + ½·q̈·t²; ∂T/∂φ̇ by a central difference in φ̇.
    dev = ARM.spin_device
    s = sd.SpinSetting(2400 * RPM, 0.6, -0.3)
    ddq = np.array([40.0, -900.0, 1500.0])
    a3 = _axis_by_rotations(dev, s.tilt, s.gyro)
    J_rw, I_b, k = dev.rotor_inertia + dev.wheel_inertia, dev.ball_inertia if with_ball else 0.0, dev.gear_ratio

    def omega_a(t):
        q, dq = Q + DQ * t + 0.5 * ddq * t * t, DQ + ddq * t
        return _omega_fd(q, dq) @ (_R_hand(q) @ a3)

    def p_phi(t, phidot=-k * s.rate, e=1e-3):
        energy = lambda v: 0.5 * J_rw * (omega_a(t) + v) ** 2 + 0.5 * I_b * (omega_a(t) - v / k) ** 2  # noqa: E731
        return (energy(phidot + e) - energy(phidot - e)) / (2 * e)

    h = 1e-4
    expected = (p_phi(h) - p_phi(-h)) / (2 * h)
    got = sd.hold_torque(ARM, Q, DQ, ddq, s, with_ball=with_ball)
    assert float(got) == pytest.approx(expected, rel=1e-4)
    assert abs(expected) > 1e-3   # the hand's angular acceleration has a part along â here


def test_a_device_motor_short_of_the_holding_torque_is_refused_naming_it():
    # along q(t) = q + q̇·t + ½·q̈·t², a wheel of 5e-3 kg·m² needs (J_rw − I_b/k)·α_a beyond 1.40 N·m
    heavy = ARM.with_spin_device(wheel_inertia=5e-3)
    t = np.linspace(0.0, 0.05, 51)
    ddq = np.array([40.0, -900.0, 1500.0])
    q = Q + np.outer(t, DQ) + 0.5 * np.outer(t * t, ddq)
    dq = DQ + np.outer(t, ddq)
    s = sd.SpinSetting(2400 * RPM, 0.6, -0.3)
    need = np.abs(sd.hold_torque(heavy, q, dq, np.tile(ddq, (t.size, 1)), s))
    assert need.max() > heavy.spin_device.torque_peak   # the premise, from hold_torque (Lagrange-checked above)
    with pytest.raises(sd.SpinDeviceLimit, match=r"premo_1C.*during the throw, beyond its peak envelope.*Fix"):
        sd.duty(heavy, t, q, dq, np.tile(ddq, (t.size, 1)), np.ones(t.size, bool), s, 30.0)
    report = sd.duty(ARM, t, q, dq, np.tile(ddq, (t.size, 1)), np.ones(t.size, bool), s, 30.0)
    assert report["envelope_ratio"] == pytest.approx(1.0) and report["envelope_at"] == "spin-up"


def test_winding_peak_is_the_limit_at_the_sustained_pitch_rate():
    # identity: sustained_pitch_rate bisects for the rate whose steady cycle peaks at winding_max_c; a
    # pitch of 0.3 s at the motor's peak torque then 0.2 s at 40 % (a cycle the motor cannot repeat back to back)
    from pitchbot.arm import drives

    train = ARM.spin_device.drive_train
    dt = 1e-3
    torque = np.concatenate([np.full(300, train.torque_peak), np.full(200, 0.4 * train.torque_peak)])
    speed = np.full(torque.size, 500.0)
    rate = drives.sustained_pitch_rate(train.motor, train.thermal, torque, speed, dt, tol=1e-6)
    assert 0 < rate < 60 / (dt * torque.size)
    peak = drives.winding_peak(train.motor, train.thermal, torque, speed, dt, rate)
    assert peak == pytest.approx(train.thermal.winding_max_c, abs=0.05)
    assert drives.winding_peak(train.motor, train.thermal, torque, speed, dt, 0.5 * rate) < peak
    with pytest.raises(ValueError, match="faster than back-to-back"):
        drives.winding_peak(train.motor, train.thermal, torque, speed, dt, 200.0)
