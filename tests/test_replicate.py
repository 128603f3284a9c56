"""Replicating Statcast pitches: targets from a row, the robot's spin, plate location within 0.5 in."""

import json
from pathlib import Path

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.ball.aim import aim
from pitchbot.ball.flight import fly
from pitchbot.ball.statcast import spin_vector, statcast_columns
from pitchbot.balltest.replicate import (
    ReplicationError,
    closest_feasible_release,
    replicate,
    replicate_rows,
    replication_target,
    robot_spin,
)
from pitchbot.cli import main
from pitchbot.field.geometry import RUBBER_Y
from pitchbot.report.balltest import replication_report, replication_set_report
from pitchbot.units import DEG, FT, IN, MPH, RPM

ARM = Arm.default()


def _row_from(p0, v0, rpm=2300.0, axis=210.0):
    """A Statcast row made by flying a pitch (DOP853) and measuring it like Statcast (9-parameter fit)."""
    return statcast_columns(fly(p0, v0, spin_vector(rpm, axis, v0)))


@pytest.fixture(scope="module")
def feasible_row():
    # a release the default arm can throw 90 mph from with 10 % joint-speed margin, aimed with a
    # 2300 rpm spin at a target inside the zone: a pitch the robot could have thrown
    v_dir = np.array([0.0, -90 * MPH, -1.0])
    p, _ = closest_feasible_release(ARM, np.array([-1.0 * FT, RUBBER_Y - 6.0 * FT, 5.8 * FT]), v_dir, margin=0.9)
    def w(v):
        return spin_vector(2300.0, 210.0, v)
    v0 = aim(p, (0.1 * FT, 2.5 * FT), 90 * MPH, w)
    return _row_from(p, v0), p, v0


def test_target_from_a_row():
    p0 = np.array([-1.9 * FT, RUBBER_Y - 6.4 * FT, 5.8 * FT])
    v0 = np.array([1.9, -91.0 * MPH, -1.5])
    row = _row_from(p0, v0)
    t = replication_target(row)
    # Savant: release y = 60.5 ft − extension; the simulated release point comes back exactly
    np.testing.assert_allclose(t.release_point, p0, atol=1e-12)
    assert t.release_speed == pytest.approx(np.linalg.norm(v0))
    assert t.extension == pytest.approx(6.4 * FT)
    # release direction from the 9-parameter fit extrapolated to the release plane: within 0.3°
    cos = t.release_velocity @ v0 / (np.linalg.norm(t.release_velocity) * np.linalg.norm(v0))
    assert np.degrees(np.arccos(min(cos, 1.0))) < 0.3
    assert np.linalg.norm(t.spin) == pytest.approx(2300 * RPM)
    assert t.plate_x == pytest.approx(row["plate_x"] * FT) and t.pfx_z == pytest.approx(row["pfx_z"] * FT)


def test_robot_spin_is_the_end_effector_angular_velocity():
    # Siciliano §3.1.3: J_O = [z0 z1 z2] with z0 = ẑ, z1 = z2 = (s1, −c1, 0) for this arm, so
    # ω = q̇1·z0 + (q̇2 + q̇3)·z1 (base frame) — an independent formula for robot_spin
    q = np.array([0.2, 0.9, -0.6])
    dq = np.array([3.0, 20.0, 30.0])
    v_base = ARM.tip_velocity(q, dq)
    w, dq_back = robot_spin(ARM, q, ARM.vector_to_statcast(v_base))
    np.testing.assert_allclose(dq_back, dq, rtol=1e-9)
    z1 = np.array([np.sin(q[0]), -np.cos(q[0]), 0.0])
    expected = ARM.vector_to_statcast(dq[0] * np.array([0.0, 0.0, 1.0]) + (dq[1] + dq[2]) * z1)
    np.testing.assert_allclose(w, expected, rtol=1e-12, atol=1e-12)


def test_reachable_pitch_reproduces_plate_location(feasible_row):
    row, _, _ = feasible_row
    rep = replicate(row, ARM.replace(spin_device=None), use_planner=False)   # no device: spin="auto" is the arm's
    assert rep.reachable and rep.joint_speed_ok
    np.testing.assert_allclose(rep.release_offset, 0.0, atol=1e-9)
    # the brief: plate location within 0.5 in (predicted by the DOP853 path, aimed by RK4 shooting)
    assert np.hypot(*rep.plate_error) < 0.5 * IN
    assert abs(rep.predicted["plate_x"] - row["plate_x"]) * 12 < 0.5
    assert abs(rep.predicted["plate_z"] - row["plate_z"]) * 12 < 0.5
    assert rep.predicted["release_speed"] == pytest.approx(row["release_speed"], abs=1e-9)
    # the arm's own spin is a few hundred rpm, not the row's 2300: reported as not reproduced
    assert rep.predicted["release_spin_rate"] < 1500
    assert any("spin device" in n for n in rep.notes)
    text = replication_report(rep)
    assert rep.to_dict()["reachable"] is True
    assert text.startswith(f"Replicating row {rep.target.row}: {row['release_speed']:.1f} mph")
    assert f"(error {np.hypot(*rep.plate_error) / IN:.3f} in)" in text and "out of reach" not in text
    assert "not planned: planning not requested" in text


def test_with_a_spin_device_the_movement_is_reproduced_too(feasible_row):
    # same release point, speed, spin and plate location as the throw that made the row: the same
    # flight, so Statcast's movement must come back (to the 9-parameter fit's rounding, < 0.05 in)
    row, _, _ = feasible_row
    rep = replicate(row, ARM, spin="statcast", use_planner=False)
    assert np.hypot(*rep.plate_error) < 0.5 * IN
    assert abs(rep.predicted["pfx_x"] - row["pfx_x"]) * 12 < 0.05
    assert abs(rep.predicted["pfx_z"] - row["pfx_z"]) * 12 < 0.05
    assert rep.predicted["spin_axis"] == pytest.approx(210.0, abs=0.5)


def test_unreachable_release_moves_to_the_closest_feasible_point():
    p0 = np.array([-3.0 * FT, RUBBER_Y - 7.5 * FT, 6.2 * FT])   # 7.5 ft extension: beyond the arm's reach
    row = _row_from(p0, np.array([1.9, -91.0 * MPH, -1.5]))
    rep = replicate(row, ARM, use_planner=False)
    assert not rep.reachable
    assert np.linalg.norm(rep.release_offset) > 0.1
    assert any("out of reach" in n for n in rep.notes)
    # plate location and speed are still reproduced from the release the arm can use
    assert np.hypot(*rep.plate_error) < 0.5 * IN
    assert rep.joint_speed_ok
    assert (RUBBER_Y - rep.release_point[1]) < 7.5 * FT


def test_bad_requests():
    with pytest.raises(ReplicationError, match="spin must be"):
        replicate({}, ARM, spin="magic")
    p0 = np.array([-1.9 * FT, RUBBER_Y - 6.4 * FT, 5.8 * FT])
    row = _row_from(p0, np.array([1.9, -91.0 * MPH, -1.5]))
    bad = dict(row, release_speed=row["release_speed"] * MPH)
    with pytest.raises(ReplicationError, match="looks like m/s"):
        replication_target(bad)
    assert replication_target(row).spin_axis == pytest.approx(210 * DEG)


def test_planned_replication_hits_the_plate_location(feasible_row):
    planning = pytest.importorskip("pitchbot.planning.planner")   # the planner (issue: planning) may not be merged yet
    row, _, _ = feasible_row
    rep = replicate(row, ARM)
    if rep.plan is None:
        pytest.fail(f"planner refused a pitch the arm can throw: {rep.plan_error}")
    assert isinstance(rep.plan, planning.Plan)
    assert np.hypot(*rep.plan_plate_error) < 0.5 * IN


ROWS = Path(__file__).resolve().parent.parent / "examples" / "ball_test" / "statcast_rows.csv"


def test_replicate_rows_of_the_example_file():
    result = replicate_rows(ROWS, arm=ARM, use_planner=False)
    # row 4 of the file (speed typed in m/s) is reported and skipped; rows 2 and 3 replicated
    [problem] = result.report.problems
    assert problem.row == 4 and "m/s" in problem.problem
    assert [r.target.row for r in result.replications] == [2, 3]  # lines in the file
    assert [r.target.index for r in result.replications] == [1, 2]  # data rows, as --index counts
    assert result.replications[0].reachable and not result.replications[1].reachable
    assert all(np.hypot(*r.plate_error) < 0.5 * IN for r in result.replications)
    text = replication_set_report(result)
    assert text.startswith(result.report.summary()) and text.count("Replicating row") == 2
    with pytest.raises(ReplicationError, match="either"):
        replicate_rows(None)
    with pytest.raises(ReplicationError, match="3 data rows"):
        replicate_rows(ROWS, index=7, use_planner=False)
    # row 3 (line 4) is the one typed in m/s: asking for it names the rows that can be used
    with pytest.raises(ReplicationError, match="row 3 did not pass validation; valid rows: 1, 2"):
        replicate_rows(ROWS, index=3, use_planner=False)


def test_replicate_command(capsys):
    assert main(["replicate", str(ROWS), "--no-plan", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["validation"]["problems"][0]["row"] == 4
    assert [r["row"] for r in out["replications"]] == [1, 2]
    assert [r["line"] for r in out["replications"]] == [2, 3]
    assert all(r["pitch_type"] == "FF" for r in out["replications"])  # echoed from the file
    assert all(np.hypot(*r["plate_error_in"]) < 0.5 for r in out["replications"])
    assert main(["replicate", str(ROWS), "--index", "2", "--no-plan"]) == 0
    one = capsys.readouterr().out
    assert one.count("Replicating row") == 1 and "out of reach" in one
    # --index 2 is row 2 (line 3 of the file, after the header), with its pitch type
    assert "Replicating row 2 (line 3) [pitch_type FF]" in one
    # bad requests are exit code 2 with the reason (ReplicationError is a ValueError)
    assert main(["replicate"]) == 2 and "either" in capsys.readouterr().err
    assert main(["replicate", "--row", "release_speed 93"]) == 2 and "key=value" in capsys.readouterr().err


def test_with_the_spin_device_the_rows_spin_is_copied_and_the_differences_named(feasible_row, tmp_path, capsys):
    from pitchbot.balltest.replicate import approach_angles
    from pitchbot.field.geometry import PLATE_FRONT_Y

    row, p0, v0 = feasible_row
    rep = replicate(row, Arm.default(), use_planner=True)   # spin="auto": the design has a device
    assert rep.spin_source == "statcast" and rep.plan is not None, rep.plan_error
    s = rep.plan.summary
    # the row's spin reached by the planned release (the 1 % and 1°), as Savant defines them
    assert s["release_spin_rate"] == pytest.approx(row["release_spin_rate"], rel=0.01)
    assert abs(s["spin_axis"] - row["spin_axis"]) < 1.0
    assert rep.plan.spin["source"] == "device"
    # the row's approach angles from its 9-parameter fit match the flight that made it
    # (its velocity at the front of the plate, DOP853): within the fit's 0.1°
    v = fly(p0, v0, spin_vector(2300.0, 210.0, v0)).at_y(PLATE_FRONT_Y).velocity
    vaa, haa = approach_angles(rep.target.v50, rep.target.a50)
    assert vaa == pytest.approx(np.degrees(-np.arctan(v[2] / v[1])), abs=0.1)
    assert haa == pytest.approx(np.degrees(-np.arctan(v[0] / v[1])), abs=0.1)
    d = rep.to_dict()
    for key in ("release_spin_rate", "spin_axis", "pfx_x", "pfx_z"):   # the robot's and the row's, side by side
        assert key in d["requested"] and key in d["planned_pitch"] and key in d["predicted"]
    assert set(d["approach_deg"]) == {"robot", "row"}
    assert any(n.startswith("approach angles differ by VAA") for n in rep.notes)
