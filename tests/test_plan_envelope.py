"""The planner plans inside the motors' torque–speed envelopes; plans carry their drive and duty reports.

Expected values: the envelope is :func:`pitchbot.arm.drives.torque_available` (its own tests hold it
against the datasheets); here the planner's smooth constraint is held against it, and the plan against
it on a 10 kHz re-sampling of the exact piecewise-cubic motion (ten times the planner's own 1 kHz check).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pitchbot.arm import drive_train, drives
from pitchbot.arm.design import Arm
from pitchbot.field.batter import Batter
from pitchbot.planning.drive_report import drive_figures
from pitchbot.planning.motion import ENVELOPE_SMOOTHING
from pitchbot.planning.planner import Plan, PlanInfeasible, PlanOptions, plan

ARM = Arm.default()
BATTER = Batter.from_height(74 * 0.0254, "R")  # the batter docs/drives.md measures with


def _trains():
    return [(j, m.drive_train) for j, m in enumerate(ARM.motors) if m.drive_train is not None]


def test_voltage_usage_is_one_on_the_voltage_limited_peak_curve():
    """usage(T_avail(ω), ω) = 1 where the voltage limits the curve (< 1 where the current does), both quadrants."""
    for _, tr in _trains():
        no_load = tr.drive.phase_voltage_max / tr.motor.flux_linkage  # rad/s, where the motoring curve ends
        w = np.linspace(0.0, 0.99 * no_load, 60)
        for braking in (False, True):
            t = tr.torque_available(w, braking=braking)
            sign = -1.0 if braking else 1.0
            for s in (1.0, -1.0):  # and mirrored: negative torque at negative speed is the same quadrant
                u = drives.voltage_usage(tr.motor, tr.drive, s * t, s * sign * w)
                current_limited = np.isclose(t, tr.torque_peak, rtol=1e-12)
                assert np.all(u[current_limited] <= 1.0 + 1e-12)
                assert np.allclose(u[~current_limited], 1.0, rtol=1e-9, atol=0)
                assert np.count_nonzero(~current_limited) > 10  # the test reaches past the knee


def test_smooth_knee_is_conservative_and_within_its_bound():
    """The smooth ramp overestimates the current by at most (1/slope − 1/kt)·δ/2 (voltage_usage docstring)."""
    for _, tr in _trains():
        m = tr.motor
        delta = ENVELOPE_SMOOTHING * m.kt * m.knee
        t = np.linspace(0.0, 1.2 * m.torque_peak, 2001)
        w = np.full_like(t, 0.5 * m.speed_max)
        exact = drives.voltage_usage(m, tr.drive, t, w)
        smooth = drives.voltage_usage(m, tr.drive, t, w, smooth=delta)
        assert np.all(smooth >= exact * (1 - 1e-12))
        # the current the smooth form implies, from usage = ((R·i + e)² + (x·i)²)/V²
        e, x, v = m.flux_linkage * w[0], m.pole_pairs * w[0] * m.inductance, tr.drive.phase_voltage_max
        a, r = m.resistance**2 + x**2, m.resistance

        gain = 1 / ((m.torque_peak - m.kt * m.knee) / (m.current_peak - m.knee)) - 1 / m.kt
        i_smooth = (-r * e + np.sqrt((r * e) ** 2 - a * (e * e - smooth * v * v))) / a / np.sqrt(2)  # A rms
        err = i_smooth - np.abs(drives.current_of_torque(m, t))
        if gain >= 0:  # the knee saturates: the smooth ramp's excess, at most gain·δ/2, attained at the knee
            assert np.max(err) <= gain * delta / 2 * (1 + 1e-6)
            assert np.max(err) > 0.9 * gain * delta / 2  # the bound is attained at the knee, not loose
        else:  # torque per amp rises past the knee: taken as linear, I = T/kt (voltage_usage docstring)
            np.testing.assert_allclose(i_smooth, t / m.kt, rtol=1e-6, atol=1e-9)
            assert np.all(err >= -1e-9)


CASES = [(mph, zone) for mph in (80, 90, 100) for zone in (1, 3, 5, 7, 9)]


@pytest.fixture(scope="module")
def plans():
    return {(mph, zone): plan(ARM, batter=BATTER, target=zone, speed_mph=mph) for mph, zone in CASES}


@pytest.mark.parametrize("mph, zone", CASES)
def test_plan_never_exceeds_the_envelope_at_10_khz(plans, mph, zone):
    p = plans[(mph, zone)]
    traj = p.trajectory
    t = np.arange(0.0, traj.duration, 1e-4)
    q, dq, ddq = traj(t)
    held = (t <= p.t_release)[:, None]
    tau = np.where(held, ARM.inverse_dynamics(q, dq, ddq, with_ball=True),
                   ARM.inverse_dynamics(q, dq, ddq, with_ball=False))
    tm = ARM.motor_torque(tau, dq)
    avail = drive_train.torque_available_quadrant(ARM.motors, dq * ARM.gear_ratio, tm)
    ratio = np.abs(tm) / avail
    assert np.max(ratio) <= 1.0, f"{mph} mph zone {zone}: {np.max(ratio, axis=0)}"
    # at the knots the planner holds the margin (its constraint is conservative: driving efficiency)
    qk, dqk, ddqk = traj(p.breaks[1:-1])
    heldk = (p.breaks[1:-1] <= p.t_release)[:, None]
    tauk = np.where(heldk, ARM.inverse_dynamics(qk, dqk, ddqk, with_ball=True),
                    ARM.inverse_dynamics(qk, dqk, ddqk, with_ball=False))
    tmk = ARM.motor_torque(tauk, dqk)
    rk = np.abs(tmk) / drive_train.torque_available_quadrant(ARM.motors, dqk * ARM.gear_ratio, tmk)
    assert np.max(rk) <= (1 - PlanOptions().margin) * (1 + 1e-4)


def test_100_mph_low_in_the_zone_keeps_the_margin_past_the_knee(plans):
    """docs/drives.md measured 0.93–0.94 for zones 7–9 at 100 mph before the planner knew the envelope."""
    for zone in (7, 9):
        assert plans[(100, zone)].drive["joints"][1]["envelope_ratio_max"] <= 0.905


def test_a_plan_carries_its_drive_report_through_json(plans):
    p = plans[(90, 5)]
    assert set(p.drive) >= {"motor_speed", "motor_torque", "torque_available", "peak_power_w", "regen_energy_j",
                            "bus_peak_power_w", "capacitor_f", "brake_resistor", "joints"}
    assert p.drive["motor_speed"].shape == p.dq.shape
    assert np.allclose(p.drive["motor_speed"], p.dq * ARM.gear_ratio)
    assert p.duty["sustained_pitches_per_minute"] > 0
    back = Plan.from_json(p.to_json())
    assert np.array_equal(back.drive["motor_torque"], p.drive["motor_torque"])
    assert np.array_equal(back.drive["joints"][1]["power_w"], p.drive["joints"][1]["power_w"])
    assert back.duty == p.duty
    assert drive_figures(back.drive, back.duty) == drive_figures(p.drive, p.duty)


def test_an_older_plan_file_loads_and_gets_its_drive_report(plans):
    """Format 2 had no drive report: it is derived from the recorded motion and design on loading."""
    p = plans[(90, 5)]
    d = json.loads(p.to_json())
    del d["drive"], d["duty"]
    d["format"] = "pitchbot-plan/2"
    old = Plan.from_json(json.dumps(d))
    assert old.duty["sustained_pitches_per_minute"] == pytest.approx(p.duty["sustained_pitches_per_minute"])
    assert np.allclose(old.drive["bus_power_w"], p.drive["bus_power_w"])


def test_hand_given_motors_have_no_bus_and_still_round_trip():
    """A joint without parts has no winding data: the bus figures are NaN, written as "nan" in JSON."""
    arm = ARM.with_motor(1, torque_peak=ARM.motors[0].torque_peak)  # with_motor drops the parts
    arm = arm.with_motor(2, torque_peak=ARM.motors[1].torque_peak).with_motor(3, torque_peak=ARM.motors[2].torque_peak)
    assert all(m.drive_train is None for m in arm.motors)
    p = plan(arm, batter=BATTER, target=5, speed_mph=80)
    assert np.isnan(p.drive["bus_voltage"]) and p.duty["sustained_pitches_per_minute"] is None
    back = Plan.from_json(p.to_json())
    assert np.isnan(back.drive["capacitor_f"])


def test_a_weak_bus_is_a_named_motor_envelope_failure():
    """Joint 2's AX5190 on a 300 V bus instead of 565 V (an inline [motor.2.drive]): its AM8074-0T's
    motoring curve ends at 329·300/565 = 175 rad/s (1,670 rpm; drives.py's no-load speed V_max/(p·λ) on
    565 V) at the motor, below the ~2,070 rpm 100 mph asks of joint 2."""
    text = ARM.to_toml().replace('catalog_drive = "ax5190"', "").replace(
        "\n[motor.3]", '\n[motor.2.drive]\nsource = "AX5190 on a 300 V bus"\ncurrent_continuous = 90.0\n'
        "current_peak = 180.0\nbus_voltage = 300.0\n\n[motor.3]", 1)
    arm = Arm.from_toml_string(text)
    assert arm.motors[1].drive_train.drive.bus_voltage == 300.0
    with pytest.raises(PlanInfeasible) as err:
        plan(arm, batter=BATTER, target=5, speed_mph=100)
    e = err.value
    assert (e.limit, e.joint) == ("motor envelope", 2)
    assert "rpm" in e.unit and e.required > e.available
    assert "300 V bus" in e.fix and "slower pitch" in e.fix and "rpm" in str(e)


def test_the_readme_drive_figures(plans):
    """The default design's drive figures as the README's verification table states them (zone 5, 74 in
    right-handed batter, 90 / 100 mph), each with the tolerance the README gives."""
    f90 = drive_figures(plans[(90, 5)].drive, plans[(90, 5)].duty)
    f100 = drive_figures(plans[(100, 5)].drive, plans[(100, 5)].duty)
    assert abs(f90["envelope_ratio"][1] - 0.90) < 0.01 and abs(f100["envelope_ratio"][1] - 0.90) < 0.01
    assert abs(f90["envelope_ratio"][2] - 0.90) < 0.01 and abs(f100["envelope_ratio"][2] - 0.90) < 0.01
    assert abs(f90["bus_peak_power_w"] / 1e3 - 64.0) < 1.0 and abs(f100["bus_peak_power_w"] / 1e3 - 72.4) < 1.0
    assert abs(f90["bus_regen_energy_j"] / 1e3 - 2.71) < 0.05 and abs(f100["bus_regen_energy_j"] / 1e3 - 3.38) < 0.05
    assert abs(f90["capacitor_f"] * 1e3 - 38.5) < 1.0 and abs(f100["capacitor_f"] * 1e3 - 48.0) < 1.0
    assert abs(f90["brake_peak_power_w"] / 1e3 - 39.7) < 1.0 and abs(f100["brake_peak_power_w"] / 1e3 - 46.4) < 1.0
    rate90, rate100 = f90["sustained_pitches_per_minute"], f100["sustained_pitches_per_minute"]
    assert abs(rate90 - 41) < 2 and abs(rate100 - 31) < 2
    assert f90["limiting_joint"] == f100["limiting_joint"] == 2
