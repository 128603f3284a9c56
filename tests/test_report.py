"""The design report and its JSON summary."""

import json

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.field import geometry as field
from pitchbot.report.text import design_report, design_summary, max_speed_along, max_tip_speed, release_window
from pitchbot.units import FT, MPH, RPM

ARM = Arm.default()


def test_summary_is_json_and_consistent():
    s = json.loads(json.dumps(design_summary(ARM)))  # serialisable as is
    assert s["reach_m"] == ARM.a2 + ARM.a3 and s["inner_reach_m"] == pytest.approx(abs(ARM.a2 - ARM.a3))
    assert s["masses_kg"]["total"] == pytest.approx(ARM.mass_total)
    assert s["masses_kg"]["bodies"] == pytest.approx(ARM.params().mass.tolist())
    j2 = s["joints"][1]
    # motor 2: 5000 rpm at the shaft (AM8074-0T), 714 rpm after a 7:1 gearbox (the shipped file's figures)
    assert j2["motor"]["speed_max_rpm"] == pytest.approx(ARM.motors[1].speed_max / RPM)
    assert j2["joint_side"]["speed_max_rpm"] == pytest.approx(j2["motor"]["speed_max_rpm"] / ARM.motors[1].gear_ratio)
    assert j2["joint_side"]["torque_peak_nm"] == pytest.approx(ARM.torque_peak_joint[1])
    r = s["release_pose"]
    p = ARM.to_statcast(ARM.forward_kinematics(ARM.release_q))
    assert r["release_pos_z_ft"] == pytest.approx(p[2] / FT)
    assert r["release_extension_ft"] == pytest.approx((field.RUBBER_Y - p[1]) / FT)
    assert r["max_tip_speed_mph"] == pytest.approx(r["max_tip_speed_m_s"] / MPH)
    assert s["base"]["joint2_statcast_m"] == pytest.approx(ARM.base_transform[:3, 3].tolist())


def test_max_tip_speed_is_the_box_maximum():
    # brute force: no random joint rate inside the box beats the vertex maximum, and the vertex attains it
    q = np.array(ARM.release_q)
    v, dq = max_tip_speed(ARM, q)
    assert np.allclose(np.abs(dq), ARM.dq_max)
    assert np.linalg.norm(ARM.tip_velocity(q, dq)) == pytest.approx(v)
    rng = np.random.default_rng(3)
    samples = rng.uniform(-1, 1, size=(20000, 3)) * ARM.dq_max
    assert np.linalg.norm(ARM.tip_velocity(q, samples), axis=-1).max() <= v + 1e-9


def test_max_speed_along_a_direction():
    q = np.array(ARM.release_q)
    d = ARM.vector_from_statcast([0.0, -1.0, 0.0])
    v, dq = max_speed_along(ARM, q, d)
    vel = ARM.tip_velocity(q, dq)
    np.testing.assert_allclose(vel, v * d, atol=1e-9)  # along d, with speed v
    assert np.all(np.abs(dq) <= ARM.dq_max + 1e-9) and np.any(np.isclose(np.abs(dq), ARM.dq_max))
    assert v >= 44.704  # the default design can release at 100 mph toward the plate from this pose
    assert max_speed_along(ARM, [0.0, 0.3, 0.0], d)[0] == 0.0  # singular pose (q3 = 0)


def test_release_window_contains_the_release_pose():
    w = release_window(ARM)
    r = design_summary(ARM)["release_pose"]
    for key in ("release_pos_x_ft", "release_pos_z_ft", "release_extension_ft"):
        lo, hi = w[key]
        assert lo <= r[key] <= hi
    assert w["release_pos_z_ft"][0] >= 0.0  # tip positions below the mound are dropped


def test_report_text():
    text = design_report(ARM)
    assert text.startswith(f"Arm design: {ARM.name}")
    for needle in ("DH table", "Base on the mound", "release window", "Masses [kg]", "Joints", "Motors",
                   "5000 rpm", "714.3 rpm", "mph", ARM.motors[2].source):
        assert needle in text, needle
    assert f"{ARM.mass_total:.3f}" in text
