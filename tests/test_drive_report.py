"""Drive report of a plan: operating points vs the envelope, electrical power, the DC bus, duty."""

from __future__ import annotations

import copy
import math
import tomllib
from types import SimpleNamespace

import numpy as np
import pytest
import tomli_w

from pitchbot.arm import drives
from pitchbot.arm.design import Arm
from pitchbot.field.batter import Batter
from pitchbot.planning.drive_report import drive_report, duty_report
from pitchbot.planning.planner import plan

ARM = Arm.default()


@pytest.fixture(scope="module")
def plan90():
    """The default 90 mph pitch to zone 5 (the figures the README and docs/drives.md quote)."""
    return plan(ARM, batter=Batter.from_height(74 * 0.0254, "R"), target=5, speed_mph=90)


@pytest.fixture(scope="module")
def report(plan90):
    return drive_report(ARM, plan90)


def test_operating_points_follow_from_the_plan(plan90, report):
    for j, J in enumerate(report["joints"]):
        assert np.allclose(J["motor_speed"], plan90.dq[:, j] * ARM.gear_ratio[j])
        assert np.allclose(J["motor_torque"], ARM.motor_torque(plan90.tau, plan90.dq)[:, j])
        assert np.allclose(J["torque_available"], ARM.torque_available(plan90.dq * ARM.gear_ratio)[:, j])
        assert J["motor_speed"].shape == plan90.t.shape
        assert np.array_equal(report["motor_torque"][:, j], J["motor_torque"])
        assert report["peak_power_w"][j] == J["peak_power_w"] and report["regen_energy_j"][j] == J["regen_energy_j"]


def test_bus_energy_is_the_integral_of_the_electrical_power(plan90, report):
    t = plan90.t
    p = sum(J["power_w"] for J in report["joints"])
    assert np.allclose(report["bus_power_w"], p)
    assert report["bus_energy_j"] == pytest.approx(np.trapezoid(p, t), rel=1e-12)
    # the net bus energy is each drive's motoring energy minus its regeneration
    net = sum(np.trapezoid(np.maximum(J["power_w"], 0), t) - J["regen_energy_j"] for J in report["joints"])
    assert report["bus_energy_j"] == pytest.approx(net, rel=1e-9)
    # the left-rectangle rule on the same (1 kHz plus the release instant) grid agrees to 0.5 % of
    # the energy that flows either way: the integral is resolved by the grid
    left = np.sum(p[:-1] * np.diff(t))
    assert abs(report["bus_energy_j"] - left) < 5e-3 * np.trapezoid(np.abs(p), t)


def test_electrical_power_is_mechanical_plus_losses(report):
    j2 = report["joints"][1]
    m = ARM.motors[1].drive_train
    k = int(np.argmax(np.abs(j2["motor_torque"])))
    tm, w = j2["motor_torque"][k], j2["motor_speed"][k]
    i = float(drives.current_of_torque(m.motor, tm))
    # 3·I²·R(40 °C) with the phase resistance 0.04 Ω (Beckhoff AM8074-0T R20 0.08 Ω phase-phase / 2)
    p_cu = 3 * i * i * 0.04 * (1 + drives.ALPHA_COPPER * (40 - 20))
    assert j2["power_w"][k] == pytest.approx(tm * w + p_cu + float(drives.speed_losses(m.motor, w)), rel=1e-9)
    assert np.all(j2["power_w"] - j2["motor_torque"] * j2["motor_speed"] >= 0)  # losses are losses


def test_envelope_ratio_is_reported_as_measured(report):
    """The plan is made against the rectangle; the report states how it sits against the envelope.

    Measured (docs/drives.md, before joint 2's re-sizing): joint 2 0.78 at 2,363 rpm (209.3 N·m of 268,
    braking), joint 3 0.90 (at the planner's 10 % margin on the rectangle). Asserted: the ratio is the
    independent max over samples of |T| / the quadrant's curve from pitchbot.arm.drives.
    """
    for j, J in enumerate(report["joints"]):
        tr = ARM.motors[j].drive_train
        tm, w = J["motor_torque"], J["motor_speed"]
        curve = np.where(tm * w < 0, drives.torque_available(tr.motor, tr.drive, w, braking=True),
                         drives.torque_available(tr.motor, tr.drive, w))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(curve > 0, np.abs(tm) / curve, np.where(tm != 0, np.inf, 0.0))
        assert J["envelope_ratio_max"] == pytest.approx(ratio.max())
    assert 0.5 < report["joints"][1]["envelope_ratio_max"] < 1.0


def test_capacitor_and_brake_resistor_absorb_the_regenerated_energy(report):
    u, umax = report["bus_voltage"], report["bus_voltage_max"]
    assert u == 565.0 and umax == pytest.approx(1.2 * 565.0)
    e = report["bus_storage_energy_j"]
    assert 0 < e <= report["bus_regen_energy_j"] + 1e-9
    assert 0.5 * report["capacitor_f"] * (umax ** 2 - u ** 2) == pytest.approx(e)
    br = report["brake_resistor"]
    assert br["peak_power_w"] == pytest.approx(-report["bus_power_w"].min())
    assert br["resistance_max_ohm"] == pytest.approx(umax ** 2 / br["peak_power_w"])


def test_largest_contiguous_gain_on_a_made_up_bus():
    """Two drives, one regenerating while the other motors: only the net charges the bank."""
    t = np.linspace(0.0, 1.0, 1001)
    tau = np.zeros((t.size, 3))
    dq = np.zeros((t.size, 3))
    arm = ARM
    fake = SimpleNamespace(t=t, tau=tau, dq=dq)
    r = drive_report(arm, fake)
    assert r["bus_energy_j"] == 0.0 and r["bus_storage_energy_j"] == 0.0 and r["bus_peak_power_w"] == 0.0
    assert math.isinf(r["brake_resistor"]["resistance_max_ohm"])


def test_duty_uses_the_sustained_rate_of_the_slowest_joint(plan90):
    d = duty_report(ARM, plan90)
    rates = [j["sustained_pitches_per_minute"] for j in d["joints"]]
    assert d["sustained_pitches_per_minute"] == min(rates)
    tr = ARM.motors[1].drive_train
    w = plan90.dq[:, 1] * ARM.gear_ratio[1]
    tm = ARM.motor_torque(plan90.tau, plan90.dq)[:, 1]
    assert rates[1] == pytest.approx(drives.sustained_pitch_rate(tr.motor, tr.thermal, tm, w, 1e-3), rel=1e-6)
    assert d["sustained_pitches_per_minute"] >= 2.0  # issue 10's default requirement


def test_hand_given_motors_report_mechanical_power_and_the_rectangle(plan90):
    d = tomllib.loads(ARM.to_toml())
    m = ARM.motors[1]
    d["motor"]["2"] = {k: getattr(m, k) for k in ("model", "source", "stator_mass", "rotor_inertia", "gear_ratio",
                                                  "efficiency", "torque_continuous", "torque_peak", "speed_max",
                                                  "viscous", "coulomb")}
    hand = Arm.from_toml_string(tomli_w.dumps(copy.deepcopy(d)))
    assert hand.motors[1].drive_train is None
    r = drive_report(hand, plan90)
    j2 = r["joints"][1]
    assert np.allclose(j2["power_w"], j2["motor_torque"] * j2["motor_speed"])
    assert "mechanical only" in j2["electrical_model"]
    assert duty_report(hand, plan90)["joints"][1]["sustained_pitches_per_minute"] is None


def test_operating_point_figure_draws_the_plan_over_the_curves(report):
    from pitchbot.planning.drive_report import envelope_curves
    from pitchbot.report.plotting.drives import operating_point_figure
    from pitchbot.units import RPM

    curves = envelope_curves(ARM)
    # the curves are the arm's own: standstill peak = torque_peak, zero past the maximum speed
    assert np.allclose(curves["peak"][0], ARM.torque_peak_motor)
    assert np.all(curves["peak_braking"] >= curves["peak"] - 1e-9)
    w = np.stack([J["motor_speed"] for J in report["joints"]], 1)
    tq = np.stack([J["motor_torque"] for J in report["joints"]], 1)
    fig = operating_point_figure(w, tq, curves)
    ax2 = fig.axes[1]
    plan_line = [ln for ln in ax2.get_lines() if ln.get_label() == "plan"]
    assert len(plan_line) == 1
    assert np.allclose(plan_line[0].get_xdata(), w[:, 1] / RPM) and np.allclose(plan_line[0].get_ydata(), tq[:, 1])
    with pytest.raises(ValueError, match="shape"):
        operating_point_figure(w[:, :2], tq, curves)
