"""R5, the gearboxes within their catalogue ratings: `plan.gearbox`, the verification, the reports.

Expected values: a gearbox limit set to half of what the default 90 mph pitch to zone 5 asks of it
must fail with margin 0.5 (allowed / demanded, the definition), naming the joint, the limit, the
catalogue symbol and the fix; the base's former TP050 (M2KMax 1335 N·m, Beckhoff AG2400 'TP050 MF'
table) is below that pitch's tilting moment at the turret, the TP300 (3900 N·m, 'TP300 MF') above it.
"""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache
from importlib import resources

import pytest

from pitchbot.analysis.verify import REQUIREMENTS, VerifyOptions, gearbox_check, verify
from pitchbot.arm.design import Arm
from pitchbot.config import ConfigError
from pitchbot.field.batter import Batter
from pitchbot.planning.gearbox_report import LIMITS, gearbox_report
from pitchbot.planning.planner import plan
from pitchbot.report.analysis import format_matrix
from pitchbot.report.html import drives_section
from pitchbot.report.text import gearbox_lines

ARM = Arm.default()
BATTER = Batter.from_height(74 * 0.0254, "R")
# the shipped design file with the base's former gearbox (TP050 MF i = 10) at joint 1 (its mass,
# inertia and efficiency then follow from the TP050's catalogue entry, as they did)
OLD_BASE = (resources.files("pitchbot") / "data" / "default_arm.toml").read_text(encoding="utf-8").replace(
    'catalog_gearbox = "tp300_i10"', 'catalog_gearbox = "tp050_i10"', 1)


@lru_cache(maxsize=1)
def _plan():
    return plan(ARM, batter=BATTER, target=5, speed_mph=90.0)


def _broken(joint: int, name: str) -> tuple[Arm, float]:
    """The default design with joint ``joint``'s gearbox limit ``name`` at half the default pitch's
    demand (SI), and that pace [pitches/min] for the cycle rate."""
    p = _plan()
    base = p.gearbox["joints"][joint - 1]
    m = ARM.motors[joint - 1]
    gb = m.drive_train.gearbox
    lim = LIMITS[name]
    demand = {"radial_force": base["peak_radial_force"],  # a flange output publishes none: not in limits
              "cycle_rate": base["cycles_per_hour"]}.get(name)
    if demand is None:
        demand = base["limits"][name]["demand"] / lim.scale
    assert demand > 0, f"the default pitch asks nothing of joint {joint}'s {name}"
    changes = {lim.field: 0.5 * demand}
    if name == "acceleration_torque":  # T2N ≤ T2B is validated
        changes["torque_rated"] = min(gb.torque_rated, 0.5 * demand)
    train = dataclasses.replace(m.drive_train, gearbox=dataclasses.replace(gb, **changes))
    motors = list(ARM.motors)
    motors[joint - 1] = dataclasses.replace(m, drive_train=train)
    return dataclasses.replace(ARM, motors=tuple(motors)), ARM.requirements.pitches_per_minute


def test_plan_gearbox_is_the_report_at_the_design_pace():
    p = _plan()
    assert "R5" in REQUIREMENTS
    direct = gearbox_report(ARM, p, pitches_per_minute=ARM.requirements.pitches_per_minute)
    assert p.gearbox["failures"] == direct["failures"] == [] and p.gearbox["ok"]
    assert [j["margins"] for j in p.gearbox["joints"]] == [j["margins"] for j in direct["joints"]]
    assert p.gearbox["pitches_per_minute"] == 2.0  # the design file's [requirements]
    check = gearbox_check(p.gearbox)
    worst = min(m for j in p.gearbox["joints"] if j["checked"] for m in j["margins"].values() if math.isfinite(m))
    assert check.passed and check.margin == pytest.approx(worst - 1.0) and "joint 3 not checked" in check.note


@pytest.mark.parametrize("joint, name", [
    (2, "acceleration_torque"), (2, "rated_torque"), (2, "emergency_stop_torque"), (2, "input_speed"),
    (2, "mean_input_speed"), (1, "axial_force"), (2, "radial_force"), (1, "tilting_moment"),
    (2, "tilting_moment"), (2, "cycle_rate")])
def test_each_limit_fails_r5_naming_it_and_its_fix(joint, name):
    arm, rate = _broken(joint, name)
    rep = gearbox_report(arm, _plan(), pitches_per_minute=rate)
    assert name in rep["joints"][joint - 1]["failures"]
    if name != "cycle_rate":
        assert rep["joints"][joint - 1]["margins"][name] == pytest.approx(0.5, rel=1e-9)
    check = gearbox_check(rep)
    assert not check.passed and check.margin < 0
    lim = LIMITS[name]
    assert f"joint {joint} gearbox '{arm.motors[joint - 1].drive_train.gearbox_id}' {name}" in check.note
    assert f"({lim.symbol})" in check.note and f"fix: {lim.fix}" in check.note
    text = "\n".join(gearbox_lines(rep))
    assert "FAILS" in text and f"{name}: the pitch asks" in text


def test_no_catalogue_gearbox_is_not_verifiable():
    rep = {"joints": [{"checked": False, "margins": {}, "failures": ()}] * 3, "failures": []}
    check = gearbox_check(rep)
    assert check.passed and math.isnan(check.margin) and "not verified" in check.note


@pytest.fixture(scope="module")
def matrices():
    kw = {"roster": {"b74": BATTER}, "zones": [5], "speeds": [90.0], "options": VerifyOptions(n=0)}
    return verify(ARM, **kw), verify(Arm.from_toml_string(OLD_BASE), **kw)


def test_verify_fails_r5_on_the_base_gearbox_that_tilts(matrices):
    default, old = matrices
    assert Arm.from_toml_string(OLD_BASE).motors[0].stator_mass == pytest.approx(13.6 + 14.0)  # AM8062 + TP050
    assert default.requirement("R5")["passed"] and default.passed
    r5 = old.requirement("R5")
    assert not r5["passed"] and not old.passed
    assert all(old.requirement(k)["passed"] for k in ("R1", "R2", "R3", "R4"))  # only the gearbox fails
    msg = r5["failures"][0]
    assert "joint 1 gearbox 'tp050_i10' tilting_moment" in msg and "1,335 N·m (M2KMax)" in msg and "fix:" in msg
    j1 = old.gearbox_margins()[0]
    assert j1["gearbox"] == "tp050_i10" and j1["failed_pitches"] == {"tilting_moment": 1}
    assert j1["margins"]["tilting_moment"] < 1.0 < default.gearbox_margins()[0]["margins"]["tilting_moment"]
    assert old.to_dict()["gearbox"][0]["failed_pitches"] == {"tilting_moment": 1}
    text = format_matrix(old)
    assert "Gearbox joint 1 (tp050_i10): tightest limit tilting_moment" in text and "FAILS tilting_moment" in text
    assert "Gearboxes (R5)" in drives_section(default)


def test_plan_and_throw_reports_show_the_gearboxes():
    from pitchbot.report.text import plan_report

    text = plan_report(_plan(), ARM)
    assert "Gearboxes against their catalogue limits (at 2 pitches/min)" in text
    assert "joint 1 tp300_i10: M2KMax" in text and "joint 3: no catalogue gearbox named" in text


def test_bearing_offset_is_design_data_that_needs_a_gearbox():
    assert [m.drive_train.bearing_offset for m in ARM.motors] == [-0.15, 0.10, 0.0]  # default_arm.toml
    assert Arm.from_toml_string(ARM.to_toml()) == ARM  # written and read back
    # joint 3 names no gearbox: a bearing_offset there would check nothing
    line = 'catalog_drive = "ax5125"'
    text = ARM.to_toml().replace(line, line + "\nbearing_offset = 0.2  #", 1)
    assert text != ARM.to_toml()
    with pytest.raises(ConfigError) as err:
        Arm.from_toml_string(text, source="my_arm.toml")
    assert "motor.3.bearing_offset" in str(err.value) and "catalog_gearbox" in str(err.value)


def test_the_readme_gearbox_figures():
    """The default design's gearbox margins as the README's verification table states them (zone 5,
    74 in right-handed batter, 90 / 100 mph, 2 pitches/min; allowed / demanded, ± 0.05)."""
    g90 = _plan().gearbox["joints"]
    g100 = plan(ARM, batter=BATTER, target=5, speed_mph=100.0).gearbox["joints"]
    tilt90, tilt100 = g90[0]["margins"]["tilting_moment"], g100[0]["margins"]["tilting_moment"]
    assert abs(tilt90 - 1.76) < 0.05 and abs(tilt100 - 1.60) < 0.05
    t2b90, t2b100 = g90[1]["margins"]["acceleration_torque"], g100[1]["margins"]["acceleration_torque"]
    assert abs(t2b90 - 2.06) < 0.05 and abs(t2b100 - 2.03) < 0.05
    n90, n100 = g90[1]["margins"]["input_speed"], g100[1]["margins"]["input_speed"]
    assert abs(n90 - 1.66) < 0.05 and abs(n100 - 1.45) < 0.05
    assert not any(j["failures"] for j in g90 + g100)
