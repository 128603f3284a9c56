"""pitchbot.planning.gearbox_report: every gearbox limit checked at every sample, with named failures."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.arm.reactions import joint_reactions
from pitchbot.field.batter import Batter
from pitchbot.planning.gearbox_report import gearbox_loads, gearbox_report, load_cycles_per_pitch


@lru_cache(maxsize=1)
def _plan():
    from pitchbot.planning.planner import plan

    return plan(Arm.default(), batter=Batter.default(), target="middle", speed_mph=90.0)


def _with_gearbox(arm: Arm, joint: int, **changes) -> Arm:
    """The design with joint ``joint``'s catalogue gearbox limits changed (a design made to break one)."""
    m = arm.motors[joint - 1]
    tr = m.drive_train
    gb = dataclasses.replace(tr.gearbox, **changes)
    motors = list(arm.motors)
    motors[joint - 1] = dataclasses.replace(m, drive_train=dataclasses.replace(tr, gearbox=gb))
    return dataclasses.replace(arm, motors=tuple(motors))


def test_loads_are_the_reactions_at_every_sample_with_the_ball_until_release():
    plan = _plan()
    arm = Arm.from_toml_string(plan.design_toml)
    loads = gearbox_loads(arm, plan)
    k_held = int(np.searchsorted(plan.t, plan.release.t)) - 1
    k_free = k_held + 2
    for k, with_ball in ((k_held, True), (k_free, False)):
        r = joint_reactions(arm.params(with_ball=with_ball), plan.q[k], plan.dq[k], plan.ddq[k])
        np.testing.assert_allclose(loads["radial_force"][k], r.radial_force, rtol=1e-12)
    # the output torque is the plan's joint torque less the rotor's own inertia torque k_r²·I_m·q̈
    # (plus, for joint 3, rotor 3's coupling k_r3·I_m3·q̈2; pitchbot.arm.dynamics' rotor terms)
    p = arm.params(with_ball=False)
    k = k_free + 20
    rotor = p.gear_ratio ** 2 * p.rotor_inertia * plan.ddq[k]
    rotor[2] += p.gear_ratio[2] * p.rotor_inertia[2] * plan.ddq[k, 1]
    np.testing.assert_allclose(loads["output_torque"][k], plan.tau[k] - rotor, rtol=1e-6, atol=1e-6)


def test_load_cycles_count_torque_reversals():
    assert load_cycles_per_pitch(np.array([0.0, 1.0, 2.0, 1.0, 0.0])) == 1
    assert load_cycles_per_pitch(np.array([1.0, -1.0, 1e-6, 1.0])) == 3  # 1e-6 is under the 2 % floor
    # an idle joint: ±3 N·m of Coulomb friction flipping with a round-off speed (joint 1's 0.3 N·m at the
    # motor × k_r = 10) is 7 reversals against its own peak, none against 2 % of a 1794 N·m T2N (TP300 i = 10)
    chatter = 3.0 * np.array([1, -1, 1, -1, 1, -1, 1, -1], dtype=float)
    assert load_cycles_per_pitch(chatter) == 8
    assert load_cycles_per_pitch(chatter, reference=1794.0) == 1
    # a real reversal well above the floor still counts
    assert load_cycles_per_pitch(np.array([0.0, 900.0, -900.0, 0.0]), reference=1794.0) == 2


def test_the_default_design_passes_where_the_old_base_gearbox_tilted():
    # the default 90 mph pitch to the middle: joint 1's demand is above the 1335 N·m M2KMax of the
    # TP050 the base used to have (Beckhoff AG2400 'TP050 MF' table), and within the TP300's 3900 N·m
    # (the 'TP300 MF' table) that replaced it; joint 2's TP300 holds; joint 3 names no catalogue gearbox
    plan = _plan()
    arm = Arm.from_toml_string(plan.design_toml)
    rep = gearbox_report(arm, plan)
    j1, j2, j3 = rep["joints"]
    assert j1["gearbox"] == "tp300_i10" and j1["checked"]
    assert 1335.0 < j1["peak_tilting_moment"] < 3900.0
    assert j1["margins"]["tilting_moment"] == pytest.approx(3900.0 / j1["peak_tilting_moment"], rel=1e-12)
    assert j2["checked"] and j2["failures"] == ()
    # measured 1.17 with the spin device on the forearm (1.53 without it): the README's gearbox row,
    # asserted to ± 0.05 in tests/test_verify_gearbox.py
    assert j2["margins"]["acceleration_torque"] > 1.1
    assert j3["checked"] is False and "no catalogue gearbox" in j3["note"]
    assert rep["failures"] == [] and rep["ok"]
    # every checked limit is reported with its catalogue figure (the Gearbox field) and demand = allowed / margin
    gb = arm.motors[0].drive_train.gearbox
    assert j1["limits"]["tilting_moment"]["allowed"] == gb.tilting_moment_max == 3900.0
    assert j1["limits"]["tilting_moment"]["demand"] == pytest.approx(j1["peak_tilting_moment"], rel=1e-12)


def test_joint_2_radial_force_tilts_its_bearing_by_the_offset():
    # a planar joint (joint 2 turns about a horizontal axis, the arm moves in one plane for the middle):
    # at the DH origin the moment has no part normal to the axis, so about a point d along the axis the
    # tilting moment is |d| × the radial force (μ_p = μ − d z × f with f ⊥ z); d = the design's 0.10 m
    plan = _plan()
    arm = Arm.from_toml_string(plan.design_toml)
    d = arm.motors[1].drive_train.bearing_offset
    assert d == 0.10
    loads = gearbox_loads(arm, plan)
    np.testing.assert_allclose(loads["tilting_moment"][:, 1], abs(d) * loads["radial_force"][:, 1],
                               rtol=1e-9, atol=1e-6)
    # and it is checked: the TP300's M2KMax over the largest of it
    j2 = gearbox_report(arm, plan)["joints"][1]
    assert j2["margins"]["tilting_moment"] == pytest.approx(3900.0 / (d * j2["peak_radial_force"]), rel=1e-9)


@pytest.mark.parametrize("joint, name", [
    (2, "acceleration_torque"), (2, "rated_torque"), (2, "emergency_stop_torque"), (2, "input_speed"),
    (2, "mean_input_speed"), (1, "axial_force"), (2, "radial_force"), (1, "tilting_moment"), (2, "tilting_moment"),
    (2, "cycle_rate")])
def test_each_limit_breaks_with_its_own_named_failure(joint, name):
    plan = _plan()
    arm = Arm.from_toml_string(plan.design_toml)
    base = gearbox_report(arm, plan)["joints"][joint - 1]
    gb = arm.motors[joint - 1].drive_train.gearbox
    rate = None
    if name == "cycle_rate":  # 2 load cycles a pitch × 10 a minute = 1200/h > the 1000/h of T2B, no factor table
        rate = 10.0
        arm2 = arm
    else:
        # a gearbox whose limit is half the demand measured on the default (margin 0.5); the others unchanged
        demand = {"acceleration_torque": ("torque_accel", base["peak_output_torque"]),
                  "rated_torque": ("torque_rated", gb.torque_rated / base["margins"]["rated_torque"]),
                  "emergency_stop_torque": ("torque_estop", base["estop_torque"]),
                  "input_speed": ("speed_in_max", base["peak_input_speed"]),
                  "mean_input_speed": ("speed_in_rated", gb.speed_in_rated / base["margins"]["mean_input_speed"]),
                  "axial_force": ("axial_force_max", base["peak_axial_force"]),
                  "radial_force": ("radial_force_max", base["peak_radial_force"]),
                  "tilting_moment": ("tilting_moment_max", base["peak_tilting_moment"])}[name]
        changes = {demand[0]: 0.5 * demand[1]}
        if name == "acceleration_torque":  # T2N ≤ T2B is validated: keep T2N at or under the new T2B
            changes["torque_rated"] = min(gb.torque_rated, 0.5 * demand[1])
        arm2 = _with_gearbox(arm, joint, **changes)
    rep = gearbox_report(arm2, plan, pitches_per_minute=rate)
    J = rep["joints"][joint - 1]
    assert name in J["failures"]
    assert f"joint {joint}: {name}" in rep["failures"]
    if name != "cycle_rate":
        assert J["margins"][name] == pytest.approx(0.5, rel=1e-9)
    # and nothing else new broke on that joint (T2N follows a lowered T2B down)
    expected_extra = {"rated_torque"} if name == "acceleration_torque" else set()
    assert set(J["failures"]) - set(base["failures"]) - {name} <= expected_extra
    # a healthy gearbox there: twice the demand passes
    if name not in ("cycle_rate", "acceleration_torque"):
        healthy = {demand[0]: 2.0 * demand[1]}
        if name == "rated_torque":  # T2N ≤ T2B is validated: raise T2B with it where twice the demand passes it
            healthy["torque_accel"] = max(gb.torque_accel, 2.0 * demand[1])
        ok = gearbox_report(_with_gearbox(arm, joint, **healthy), plan)["joints"][joint - 1]
        assert name not in ok["failures"]


def test_bad_pace_is_refused():
    plan = _plan()
    with pytest.raises(ValueError, match="pitches_per_minute"):
        gearbox_report(Arm.from_toml_string(plan.design_toml), plan, pitches_per_minute=0.0)
