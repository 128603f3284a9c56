"""R4, the sustained pitch rate: a design-file requirement, judged on each plan's duty; the drive figures in reports.

Expected values: the default 90 mph pitch to zone 5 sustains about 38 pitches a minute (the README's
verification table, asserted in tests/test_plan_envelope.py), so a required 2 /min passes with a margin
of about 36 and a required 100 /min fails.
"""

from __future__ import annotations

import math

import pytest

from pitchbot.analysis.verify import REQUIREMENTS, VerifyOptions, pitch_rate_check, verify
from pitchbot.arm.design import Arm, Requirements
from pitchbot.config import ConfigError
from pitchbot.field.batter import Batter
from pitchbot.planning.planner import Plan, plan
from pitchbot.report.html import drives_section, verification_html
from pitchbot.report.text import plan_report

ARM = Arm.default()
BATTER = Batter.from_height(74 * 0.0254, "R")


def _with_rate(text: str) -> str:
    return ARM.to_toml().replace("pitches_per_minute = 2.0", text)


def test_the_default_design_requires_two_pitches_a_minute_and_round_trips():
    assert ARM.requirements == Requirements(pitches_per_minute=2.0)
    arm = Arm.from_toml_string(_with_rate("pitches_per_minute = 12.5"))
    assert arm.requirements.pitches_per_minute == 12.5
    assert Arm.from_toml_string(arm.to_toml()) == arm
    no_table = ARM.to_toml().split("[requirements]")[0]
    assert Arm.from_toml_string(no_table).requirements == Requirements()


@pytest.mark.parametrize("line, problem", [("pitches_per_minute = -1.0", "> 0"),
                                           ("pitches_per_minute = 0.0", "> 0"),
                                           ("pitches_per_minut = 2.0", "pitches_per_minute")])
def test_a_bad_pitch_rate_requirement_names_its_key(line, problem):
    with pytest.raises(ConfigError) as err:
        Arm.from_toml_string(_with_rate(line), source="my_arm.toml")
    assert "requirements.pitches_per_minut" in str(err.value) and problem in str(err.value)


def test_pitch_rate_check():
    assert "R4" in REQUIREMENTS
    ok = pitch_rate_check(55.0, 2.0)
    assert ok.passed and ok.margin == 53.0 and ok.unit == "pitches/min"
    slow = pitch_rate_check(1.5, 2.0)
    assert not slow.passed and slow.margin == -0.5
    unknown = pitch_rate_check(None, 2.0)
    assert unknown.passed and math.isnan(unknown.margin) and "not verified" in unknown.note


@pytest.fixture(scope="module")
def matrices():
    fast = Arm.from_toml_string(_with_rate("pitches_per_minute = 100.0"))
    kw = {"roster": {"b74": BATTER}, "zones": [5], "speeds": [90.0], "options": VerifyOptions(n=0)}
    return verify(ARM, **kw), verify(fast, **kw)


def test_verify_judges_r4_against_the_design_file(matrices):
    default, fast = matrices
    r4 = default.requirement("R4")
    assert r4["passed"] and r4["worst_margin"] == pytest.approx(39, abs=2)
    assert not fast.requirement("R4")["passed"] and not fast.passed
    assert "required 100" in fast.requirement("R4")["failures"][0]
    d = default.drive_figures()
    assert d["pitches_per_minute_required"] == 2.0
    assert d["sustained_pitches_per_minute"] == pytest.approx(41, abs=2)
    assert d["bus_peak_power_w"] == pytest.approx(64.0e3, abs=1e3)
    assert default.to_dict()["drive"]["capacitor_f"] == pytest.approx(38.5e-3, abs=1e-3)


def test_reports_show_the_drive_figures(matrices):
    p = plan(ARM, batter=BATTER, target=5, speed_mph=90)
    text = plan_report(p, ARM)
    assert "bus at 565 V: peak 64.0 kW" in text and "sustained pitch rate: 41 pitches/min (joint 2" in text
    assert "capacitor bank of 39 mF" in text
    page = verification_html(matrices[0], drive_plan=p)
    assert "Drives and DC bus" in page and 'alt="operating points"' in page and "R4" in page
    assert 'alt="operating points"' not in drives_section(matrices[0])  # no plan, no plot


def test_throw_prints_the_drives_and_saves_their_plot(tmp_path, capsys):
    from pitchbot.cli import main

    assert main(["throw", "--perfect", "-o", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "Drives against the torque–speed envelope, and the DC bus" in text and "sustained pitch rate" in text
    assert (tmp_path / "drives.png").stat().st_size > 10_000
    assert Plan.from_json((tmp_path / "plan.json").read_text()).duty["sustained_pitches_per_minute"] > 2
    # issue 10, R5: throw prints each gearbox against its catalogue limits; a loaded plan derives them again
    assert "Gearboxes against their catalogue limits" in text and "joint 1 tp300_i10: M2KMax" in text
    assert Plan.from_json((tmp_path / "plan.json").read_text()).gearbox["ok"]
