"""Every pitch-type preset plans on the design with the spin device, and the README's table is what it throws.

Expected values: the presets' own figures (data/pitch_types.toml: speed, spin rate, axis,
active spin; the issue's acceptance — rate to 1 %, axis to 1°, the target zone) and, for the
README, the table the planner produces (``pitchbot pitch-types --plan``), compared
figure by figure to the precision the README prints.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

import pitchbot
from pitchbot.analysis.pitch_matrix import plan_pitch_types, verification_speeds
from pitchbot.ball.pitch_types import PITCH_CODES
from pitchbot.report.pitch_types import HEADER, pitch_type_table

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def rows():
    return plan_pitch_types(pitchbot.Arm.default(), batter=pitchbot.Batter.default())   # typical_r, zone 5, R presets


def test_every_preset_plans_zone_5_with_its_spin_at_its_typical_speed(rows):
    assert [r.code for r in rows] == list(PITCH_CODES)
    for r in rows:
        assert r.error is None and r.measured is not None, f"{r.code}: {r.error}"
        m, t = r.measured, r.typical
        assert m["zone"] == 5
        assert abs(m["release_speed"] - t["release_speed"]) < 0.05
        assert m["release_spin_rate"] == pytest.approx(t["release_spin_rate"], rel=0.01)
        assert abs((m["spin_axis"] - t["spin_axis"] + 180) % 360 - 180) < 1.0
        assert m["spin_efficiency"] == pytest.approx(t["spin_efficiency"], abs=0.01)
        # only the curveball's typical 79.3 mph is below the 80-100 mph requirement (planned anyway, marked)
        assert r.outside_requirements == (r.code == "CU")


def _readme_table() -> list[list[str]]:
    assert HEADER in README, "README.md lost the pitch-type table (pitchbot pitch-types --plan)"
    body = README.split(HEADER, 1)[1].strip("\n").split("\n\n", 1)[0]
    return [[c.strip() for c in line.strip().strip("|").split("|")] for line in body.splitlines()]


def test_the_readme_table_is_what_the_design_throws(rows):
    readme = _readme_table()
    ours = [[c.strip() for c in line.strip().strip("|").split("|")] for line in pitch_type_table(rows).splitlines()[2:]]
    assert [r[0] for r in readme] == [r[0] for r in ours]
    for got, want in zip(readme, ours, strict=True):
        for i, (a, b) in enumerate(zip(got, want, strict=True)):
            numbers_a, numbers_b = re.findall(r"[-+]?\d+(?:\.\d+)?", a), re.findall(r"[-+]?\d+(?:\.\d+)?", b)
            if i < 2 or not numbers_b:
                assert a == b
                continue
            # the printed precision: ± half a unit of the last digit (a figure on a rounding edge may flip)
            for x, y in zip(numbers_a, numbers_b, strict=True):
                unit = 10.0 ** -len(y.split(".")[1]) if "." in y else 1.0
                assert abs(float(x) - float(y)) <= unit * 0.51 + 1e-9, f"README {got[0]} column {i}: {a} vs {b}"


def test_the_verification_speeds_stay_near_each_presets_speed():
    # 80/90/100 mph within 10 mph of the typical speed: FF 94.2 -> 90, 100; CU 79.3 -> 80; SL 85.5 -> 80, 90
    assert verification_speeds("FF") == [90.0, 100.0]
    assert verification_speeds("CU") == [80.0]
    assert verification_speeds("SL") == [80.0, 90.0]


def test_the_verification_matrix_passes_a_preset_only_with_its_spin_and_zone():
    # zone 5 and a corner for two presets at their verification speeds (the full grid is
    # `pitchbot verify --pitch-types`); pass = the preset's rate to 1 %, axis to 1°, zone hit.
    # The curveball low and inside (zone 7) is the aim that failed to converge while the gyro part's
    # sign could flip between Newton trials (planner._release_for keeps it fixed now)
    from pitchbot.report.pitch_types import pitch_type_matrix

    rows = plan_pitch_types(pitchbot.Arm.default(), batter=pitchbot.Batter.default(), codes=("FF", "CU"), targets=(5, 7),
                            speeds=verification_speeds)
    assert [(r.code, r.speed_mph, r.target) for r in rows] == [
        ("FF", 90.0, 5), ("FF", 90.0, 7), ("FF", 100.0, 5), ("FF", 100.0, 7), ("CU", 80.0, 5), ("CU", 80.0, 7)]
    for r in rows:
        assert r.passed, (r.code, r.speed_mph, r.target, r.error, r.measured)
        assert r.measured["zone"] == r.target
    text = pitch_type_matrix(rows)
    assert text.splitlines()[-1].startswith("6 of 6 pass")
    # a row whose spin is off is a FAIL (the same criterion, not a copy of the planner's own check)

    off = dataclasses.replace(rows[0], measured={**rows[0].measured, "spin_axis": rows[0].typical["spin_axis"] + 2.0})
    assert not off.passed and "FAIL" in pitch_type_matrix([off])
    # so is one whose spin device motor's winding passes its limit at the robot's sustained pitch rate
    m = rows[0].measured
    assert m["device_winding_c"] < m["device_winding_max_c"] and m["device_envelope_ratio"] <= 1.0 + 1e-9
    hot = dataclasses.replace(rows[0], measured={**m, "device_winding_c": m["device_winding_max_c"] + 1.0})
    assert not hot.passed and "FAIL" in pitch_type_matrix([hot])
