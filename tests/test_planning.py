"""The planner: every zone at 80/90/100 mph, consistent with the verified models, limits honest.

Each check recomputes a plan's numbers from an independent path: the tip velocity from the
Jacobian, the torques from Pinocchio's RNEA on the exported URDF, the plate location by flying the
release state again, and the limits from the design file.
"""

import dataclasses
import json

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.ball.flight import fly
from pitchbot.field.batter import Batter
from pitchbot.field.targets import target_point
from pitchbot.planning.planner import Plan, PlanError, PlanInfeasible, PlanOptions, plan
from pitchbot.units import FT, IN, MPH

ARM = Arm.default()
RHB = Batter.from_height(74 * IN, "R", name="typical RHB")  # REFERENCE: a 74 in batter, ABS zone
LHB = Batter.from_height(74 * IN, "L", name="typical LHB")


@pytest.fixture(scope="module")
def default_plan():
    return plan(ARM, batter=RHB, target=5, speed_mph=90)


@pytest.mark.parametrize("batter", [RHB, LHB], ids=["R", "L"])
@pytest.mark.parametrize("speed_mph", [80, 90, 100])
def test_every_zone_plans_on_target_at_speed(batter, speed_mph):
    # issue 4: the default design throws every zone location 1–9 for a typical batter at 80/90/100 mph
    for zone in range(1, 10):
        p = plan(ARM, batter=batter, target=zone, speed_mph=speed_mph)
        x, z = target_point(batter, zone)
        assert abs(p.summary["plate_x"] * FT - x) < 0.1 * IN
        assert abs(p.summary["plate_z"] * FT - z) < 0.1 * IN
        assert abs(p.summary["release_speed"] - speed_mph) < 0.05
        assert p.summary["zone"] == zone
        assert all(m >= 0 for key in ("motor_torque", "joint_speed") for m in p.margins[key])


def test_release_state_is_the_tip_state(default_plan):
    p = default_plan
    r = p.release
    # the exact trajectory passes through the release state at t_release
    q, dq, _ = p.trajectory(r.t)
    np.testing.assert_allclose(q, r.q, atol=1e-9)
    np.testing.assert_allclose(dq, r.dq, atol=1e-9)
    # ball velocity = J_P(q_r)·q̇_r (rotated into the Statcast frame), position = FK
    np.testing.assert_allclose(ARM.vector_to_statcast(ARM.tip_velocity(r.q, r.dq)), r.velocity, rtol=1e-12,
                               atol=1e-10)
    np.testing.assert_allclose(ARM.to_statcast(ARM.forward_kinematics(r.q)), r.position, atol=1e-12)
    # the hand's spin is the end effector's angular velocity J_O·q̇
    np.testing.assert_allclose(ARM.vector_to_statcast(ARM.jacobian(r.q)[3:] @ r.dq), r.spin, atol=1e-9)
    assert abs(np.linalg.norm(r.velocity) - 90 * MPH) < 0.05 * MPH


def test_predicted_pitch_recomputed_by_flying_again(default_plan):
    r = default_plan.release
    f = fly(r.position, r.velocity, r.spin)
    assert abs(f.plate_x / FT - default_plan.summary["plate_x"]) < 1e-9
    assert abs(f.plate_z / FT - default_plan.summary["plate_z"]) < 1e-9


def _pinocchio_torques(q, dq, ddq, *, with_ball):
    """τ by Pinocchio's RNEA on the design's URDF (Pinocchio's own parser), plus the rotor and
    friction terms a URDF cannot hold, written out by hand: armature k_r²·I_m on the diagonal,
    Siciliano §7.3's I_m3 in B22 and k_r3·I_m3 in B23 = B32, and viscous·q̇ + coulomb·sign(q̇)."""
    pin = pytest.importorskip("pinocchio")
    from pitchbot.arm.urdf import arm_to_urdf
    from pitchbot.units import G0

    model = pin.buildModelFromXML(arm_to_urdf(ARM, with_ball=with_ball))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -G0]), np.zeros(3))
    data = model.createData()
    P = ARM.params(with_ball=with_ball)
    kr, Im = np.asarray(P.gear_ratio), np.asarray(P.rotor_inertia)
    rotor = np.diag(kr**2 * Im)
    rotor[1, 1] += Im[2]
    rotor[1, 2] = rotor[2, 1] = kr[2] * Im[2]
    rnea = np.array([pin.rnea(model, data, *x) for x in zip(q, dq, ddq)])
    return rnea + ddq @ rotor.T + P.viscous * dq + P.coulomb * np.sign(dq)


def test_torques_recomputed_from_the_motion(default_plan):
    # independent of the planner's dynamics: Pinocchio on the exported URDF (itself checked
    # against Pinocchio's frames and inertias in tests/test_urdf.py)
    p = default_plan
    held = p.t <= p.t_release
    tau = np.where(held[:, None], _pinocchio_torques(p.q, p.dq, p.ddq, with_ball=True),
                   _pinocchio_torques(p.q, p.dq, p.ddq, with_ball=False))
    np.testing.assert_allclose(p.tau, tau, rtol=1e-9, atol=1e-9 * np.abs(tau).max())
    np.testing.assert_allclose(p.tau_motor, ARM.motor_torque(tau, p.dq), rtol=1e-9, atol=1e-6)
    # and the samples are the exact motion's
    q, _dq, ddq = p.trajectory(p.t)
    np.testing.assert_allclose(p.q, q, atol=1e-12)
    np.testing.assert_allclose(p.ddq, ddq, atol=1e-9)


def test_limits_hold_with_the_reported_margins(default_plan):
    p = default_plan
    peak_m = np.max(np.abs(p.tau_motor), axis=0)
    np.testing.assert_allclose(p.margins["motor_torque"], 1 - peak_m / ARM.torque_peak_motor, rtol=1e-12)
    np.testing.assert_allclose(p.margins["joint_speed"], 1 - np.max(np.abs(p.dq), axis=0) / ARM.dq_max,
                               rtol=1e-12)
    assert np.all(peak_m <= ARM.torque_peak_motor)
    assert np.all(np.abs(p.dq) <= ARM.dq_max)
    assert np.all(p.q >= ARM.q_min) and np.all(p.q <= ARM.q_max)
    # starts and ends at rest
    np.testing.assert_allclose(p.dq[[0, -1]], 0.0, atol=1e-9)
    assert p.t[0] == 0.0 and 0 < p.t_release < p.t[-1]


def test_drive_requirements_are_consistent(default_plan):
    r = default_plan.requirements
    kr = ARM.gear_ratio
    np.testing.assert_allclose(r["speed_peak_motor_rpm"], np.array(r["speed_peak_joint"]) * kr * 60 / (2 * np.pi))
    assert all(rms <= peak + 1e-12 for rms, peak in zip(r["torque_rms_joint"], r["torque_peak_joint"]))
    assert all(e >= 0 for e in r["energy_positive_joint"])
    # the motor supplies at least the work the joints do (gearbox losses): η ≤ 1
    assert all(em >= ej - 1e-9 for em, ej in zip(r["energy_positive_motor"], r["energy_positive_joint"]))


def test_sensitivities_reported(default_plan):
    s = default_plan.sensitivities
    assert len(s["timing_in_per_ms"]) == 2 and s["timing_in_per_ms_total"] > 0
    assert np.shape(s["joint_speed_in_per_radps"]) == (2, 3)
    assert len(s["spin_effect_in"]) == 2


def test_timing_sensitivity_matches_a_late_release(default_plan):
    # Independent check of the in/ms figure: release 0.01 ms late from the exact motion, fly, compare.
    p = default_plan
    dt = 1e-5
    q, dq, _ = p.trajectory(p.t_release + dt)
    pos = ARM.to_statcast(ARM.forward_kinematics(q))
    vel = ARM.vector_to_statcast(ARM.tip_velocity(q, dq))
    late = fly(pos, vel, p.release.spin)
    moved = np.array([late.plate_x / IN - p.summary["plate_x"] * 12, late.plate_z / IN - p.summary["plate_z"] * 12])
    np.testing.assert_allclose(moved / (dt * 1000), p.sensitivities["timing_in_per_ms"], rtol=0.02, atol=0.05)


def test_json_round_trip(default_plan, tmp_path):
    path = tmp_path / "plan.json"
    text = default_plan.to_json(path)
    back = Plan.from_json(path.read_text())
    assert back.summary == json.loads(text)["summary"]
    np.testing.assert_array_equal(back.tau, default_plan.tau)
    np.testing.assert_array_equal(back.release.velocity, default_plan.release.velocity)
    np.testing.assert_allclose(np.stack(back.trajectory(0.1)), np.stack(default_plan.trajectory(0.1)))
    with pytest.raises(PlanError, match="not a pitchbot plan"):
        Plan.from_json("{}")


@pytest.mark.parametrize("speed", [79.9, 100.5, float("nan"), -5])
def test_speed_outside_requirement_is_refused(speed):
    with pytest.raises(PlanError, match="mph"):
        plan(ARM, batter=RHB, target=5, speed_mph=speed)


def test_outside_requirement_on_request():
    p = plan(ARM, batter=RHB, target=5, speed_mph=75, allow_outside_requirements=True)
    assert abs(p.summary["release_speed"] - 75) < 0.05


def test_target_outside_zone_is_refused():
    with pytest.raises(ValueError, match="zone"):
        plan(ARM, batter=RHB, target=(0.0, 5.0 * FT), speed_mph=90)


def test_weak_motor_names_the_failing_limit():
    weak = ARM.with_motor(2, torque_peak=20.0, torque_continuous=10.0)
    with pytest.raises(PlanInfeasible) as err:
        plan(weak, batter=RHB, target=5, speed_mph=95)
    e = err.value
    assert e.limit == "motor torque" and e.joint == 2 and e.required > e.available
    assert "joint 2 motor torque" in str(e) and "gear ratio" in str(e)


def test_slow_motor_names_the_speed_limit():
    # 150 rad/s at the motors → 15 rad/s at joints 2 and 3: at most ~15·(1.4 + 0.75) ≈ 32 m/s at the tip,
    # well short of 100 mph = 44.7 m/s, whatever the release pose
    slow = ARM.with_motor(2, speed_max=150.0).with_motor(3, speed_max=150.0)
    with pytest.raises(PlanInfeasible) as err:
        plan(slow, batter=RHB, target=5, speed_mph=100)
    assert err.value.limit == "motor speed"
    assert "slower pitch" in str(err.value)


def test_slow_gearbox_names_its_input_speed():
    # joint 2's gearbox allowed 30 rad/s at its input = 30/k_r ≈ 4 rad/s at the joint: with joint 3 at most
    # 45 rad/s × 0.75 m ≈ 34 m/s, no release pose reaches 100 mph (44.7 m/s), and joint 2 is the furthest
    # over its bound. The changed gearbox is not a catalogue part: set on the frozen design directly.
    m2 = ARM.motors[1]
    assert m2.drive_train is not None and m2.drive_train.gearbox is not None
    gb = dataclasses.replace(m2.drive_train.gearbox, speed_in_max=30.0)
    motors = list(ARM.motors)
    motors[1] = dataclasses.replace(m2, drive_train=dataclasses.replace(m2.drive_train, gearbox=gb))
    slow = dataclasses.replace(ARM, motors=tuple(motors))
    assert slow.dq_max_limit[1] == "gearbox input speed"
    with pytest.raises(PlanInfeasible) as err:
        plan(slow, batter=RHB, target=5, speed_mph=100)
    assert err.value.limit == "gearbox input speed" and err.value.joint == 2
    assert err.value.available == pytest.approx((1.0 - PlanOptions().margin) * 30.0 / m2.gear_ratio)  # with the margin
    assert "joint 2 gearbox input speed" in str(err.value) and "n1Max" in str(err.value)


def test_warm_start_gives_the_same_pitch(default_plan):
    p = plan(ARM, batter=RHB, target=6, speed_mph=90, warm_start=default_plan)
    x, z = target_point(RHB, 6)
    assert abs(p.summary["plate_x"] * FT - x) < 0.1 * IN and abs(p.summary["plate_z"] * FT - z) < 0.1 * IN


def test_elbow_and_tip_stay_above_the_mound(default_plan):
    # frames 2 and 3 are the elbow and the tip; the base sits base.height above the mound surface
    frames = ARM.link_frames(default_plan.q)
    assert np.min(frames[:, 2:4, 2, 3]) >= -ARM.base.height + 0.1 - 1e-3  # ground_clearance 0.1 m (knots)
