"""Sizing: motor catalog, design building, Pareto front, a small sweep."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pitchbot import Arm
from pitchbot.analysis.sizing import HARD_CASES, Design, load_motor_catalog, pareto_front, sweep
from pitchbot.config import ConfigError
from pitchbot.report.plotting.sizing import plot_sizing
from pitchbot.report.sizing import sizing_table
from pitchbot.units import RPM


def test_catalog_loads_with_si_units() -> None:
    cat = load_motor_catalog()
    assert {"akm5x", "akm8x"} <= set(cat)
    for m in cat.values():
        assert 0 < m.torque_continuous <= m.torque_peak and m.speed_max > 0 and m.mass > 0 and m.source
    # the default design now names drive-catalogue parts (pitchbot.arm.drive_train) rather than these classes
    assert all(m.drive_train is not None for m in Arm.default().motors)
    assert cat["akm8x"].speed_max == pytest.approx(3500 * RPM)


@pytest.mark.parametrize("body, key, words", [
    ("torque_peek = 3.0", "motor.x.torque_peek", "unknown key"),
    ("torque_peak = 1.0", "motor.x.torque_peak", "below the continuous"),
])
def test_catalog_errors(tmp_path, body: str, key: str, words: str) -> None:
    text = ('[motor.x]\nmodel = "m"\nsource = "s"\ntorque_continuous = 2.0\nspeed_max_rpm = 3000\n'
            'rotor_inertia_kgcm2 = 1.0\nmass_kg = 2.0\nviscous = 0.0\ncoulomb = 0.0\n'
            + ("torque_peak = 3.0\n" if "peek" in body else "") + body + "\n")
    p = tmp_path / "cat.toml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as e:
        load_motor_catalog(p)
    assert e.value.key == key and words in str(e.value)


def test_design_build_applies_every_variable() -> None:
    cat = load_motor_catalog()
    base = Arm.default()
    arm = Design(0.6, 0.8, 0.5, (12.0, 8.0), ("akm7x", "akm6x")).build(base, cat)
    assert (arm.a2, arm.a3) == (0.6, 0.8)
    # link 3: scaled as a tube by 0.8/0.75 (Arm.with_link_lengths), then the mass factor 0.5
    assert arm.links[2].mass == pytest.approx(base.links[2].mass * 0.8 / 0.75 * 0.5)
    assert arm.links[0] == base.links[0]
    assert arm.motors[1].gear_ratio == 12.0 and arm.motors[2].gear_ratio == 8.0
    assert arm.motors[1].torque_peak == cat["akm7x"].torque_peak
    assert arm.motors[2].stator_mass == cat["akm6x"].mass
    with pytest.raises(ConfigError, match="unknown motor"):
        Design(0.6, 0.8, motors=("akm99", "akm5x")).build(base, cat)


def test_pareto_front_against_brute_force() -> None:
    rng = np.random.default_rng(1)
    pts = rng.integers(0, 6, size=(60, 3)).astype(float)  # ties and duplicates on purpose
    mask = pareto_front(pts)
    for i, a in enumerate(pts):
        dominated = any(np.all(b <= a) and np.any(b < a) for b in pts)
        assert mask[i] == (not dominated)


def test_hard_cases_are_the_extreme_corners_at_100_mph() -> None:
    from pitchbot.field.batter import load_roster
    from pitchbot.field.targets import target_point

    roster = load_roster()
    heights = {k: b.sz_top for k, b in roster.items() if k.startswith(("short", "typical", "tall"))}
    assert {c[2] for c in HARD_CASES} == {100.0}
    top = [target_point(roster[b], z)[1] for b, z, _ in HARD_CASES if z in (1, 3)]
    bottom = [target_point(roster[b], z)[1] for b, z, _ in HARD_CASES if z in (7, 9)]
    # the highest and lowest targets of the whole roster
    all_z = [target_point(roster[k], z)[1] for k, z in itertools.product(heights, range(1, 10))]
    assert max(top) == max(all_z) and min(bottom) == min(all_z)


def test_sweep_keeps_the_passing_design_on_the_front() -> None:
    base = Arm.default()
    designs = [Design(base.a2, base.a3), Design(base.a2, base.a3, 0.8),
               Design(base.a2, base.a3, motors=("akm7x", "akm5x"))]  # a 60 N·m shoulder motor: too weak
    # 90 mph: at 100 mph to tall_r's zone 5 (zone 1 before the spin device joined the default design)
    # the class-figure shoulder motor sits exactly at its planning limit (162 of 162 N·m), which IPOPT
    # meets or misses by rounding
    res = sweep(base, designs=designs, cases=(("tall_r", 5, 90.0),))
    ok, light, weak = res.results
    assert ok.passed and light.passed and not weak.passed
    assert weak.failures[0].startswith("R3: tall_r zone 5 at 90 mph") and "joint 2 motor torque" in weak.failures[0]
    # lighter forearm and upper arm: less moving mass; the peak power barely moves, because the links are
    # a few % of the moving mass and the rotors and the ball's speed set it. Measured on tall_r zone 5 at
    # 90 mph with the spin device: 0.8× links −1.5 % (47,576 against 48,305 W); without the device, at
    # 100 mph: +0.005 % (52,005 against 52,003 W), and before joint 1's TP300 −0.29 %: IPOPT's solutions
    # differ by that much, so the sign of so small a difference is not asserted, only that it stays small
    assert light.moving_mass < ok.moving_mass
    assert abs(light.peak_power_w / ok.peak_power_w - 1.0) < 0.02
    # the front holds passing designs only; which of 0 and 1 is on it rests on that small power difference
    assert res.front and 2 not in res.front and set(res.front) <= {0, 1}
    assert ok.torque_margin > 0 and ok.timing_in_per_ms > 0
    fig = plot_sizing(res)
    assert fig.axes[0].get_xlabel().startswith("total peak motor power")
    table = sizing_table(res)
    # one row a design, the front marked *: designs 0 and 1 pass, 2 fails and is not on the front
    rows = table.splitlines()[2:-1]
    assert len(rows) == 3 and rows[2].startswith("  ") and " no " in rows[2]
    assert [i for i, r in enumerate(rows) if r.startswith("* ")] == sorted(res.front)
    assert table.splitlines()[-1].startswith("2/3 designs pass")
    from pitchbot.report.html import sizing_html

    page = sizing_html(res, arm=base)
    assert page.count("data:image/png;base64,") == 1 and "http" not in page
    # the header names the base design by its digest (Arm.digest: SHA-256 of its canonical TOML)
    assert f"sha256 {base.digest()}" in page and base.digest() != base.replace(a2=base.a2 + 0.01).digest()


# ----------------------------------------------------------------------------- catalogue parts
def _default_plan():
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import plan

    return plan(Arm.default(), batter=Batter.default(), target="middle", speed_mph=90.0)


def test_parts_design_of_the_defaults_own_parts_is_the_default() -> None:
    from pitchbot.analysis.sizing import JointParts, PartsDesign

    base = Arm.default()
    own = PartsDesign((JointParts("am8074_0t", "ax5190", "tp300_i7", 7.0), JointParts("am8044_0j", "ax5125", "", 10.0)))
    arm = own.build(base)
    for a, b in zip(arm.motors, base.motors):
        for k in ("torque_peak", "torque_continuous", "speed_max", "rotor_inertia", "stator_mass", "gear_ratio",
                  "efficiency", "viscous", "coulomb"):
            assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-12), k
    assert arm.motors[1].drive_train.gearbox_id == "tp300_i7" and arm.motors[2].drive_train.gearbox is None


def test_pruning_measures_the_envelope_as_the_drive_report_does() -> None:
    # the base's own parts (no rotor change): the envelope ratio is pitchbot.planning.drive_report's
    # envelope_ratio_max (independent code: Arm.motor_torque and the arm's envelope)
    from pitchbot.analysis.sizing import joint_candidates, no_part_verdict
    from pitchbot.planning.drive_report import drive_report

    base = Arm.default()
    p = _default_plan()
    c2 = joint_candidates(base, [p], 2)
    own = next(c for c in c2 if (c.parts.motor, c.parts.drive, c.parts.gearbox) == ("am8074_0t", "ax5190", "tp300_i7"))
    rep = drive_report(base, p)["joints"][1]
    assert own.envelope_ratio == pytest.approx(rep["envelope_ratio_max"], rel=1e-9)
    # T2B: the TP300 i = 7's 3960 N·m (Beckhoff AG2400 table) against the plan's peak joint torque
    assert own.gearbox_torque_ratio == pytest.approx(np.max(np.abs(p.tau[:, 1])) / 3960.0, rel=1e-9)
    # the catalogue's smallest gearbox at joint 2: nothing fits, and the verdict says by how much
    tiny = joint_candidates(base, [p], 2, gearboxes=["tp004_i10"])
    assert tiny and all(c.gearbox_torque_ratio > 5 for c in tiny)
    text = no_part_verdict(2, tiny)
    assert text.startswith(f"joint 2: no catalogue motor + drive + gearbox of the {len(tiny)} combinations")
    assert "× the gearbox's T2B" in text


def test_size_parts_ranks_planned_combinations_and_reports_the_gearbox_finding() -> None:
    from pitchbot.analysis.sizing import size_parts
    from pitchbot.report.plotting.sizing import plot_parts
    from pitchbot.report.sizing import parts_table

    res = size_parts(Arm.default(), cases=(("tall_r", 1, 100.0),), top=1)
    assert len(res.results) == 1
    best = res.results[0]
    # the lightest kept combination is the default's own (joint 3's estimated gearbox: 8 kg)
    assert best.design.label.endswith("am8044_0j+ax5125+est i=10")
    assert best.passed and best.sustained_pitches_per_minute > 2.0
    # joint 1's TP300 (M2KMax 3900 N·m, Beckhoff AG2400 table) carries the tilting moment its former
    # TP050 (1335 N·m) did not: no gearbox limit breaks, so the verdict names none
    assert best.gearbox_failures == []
    assert not any("a gearbox limit breaks" in v for v in res.verdict)
    table = parts_table(res)
    assert "joint 2:" in table and "verdict:" in table
    assert plot_parts(res).axes[0].get_xlabel() == "moving mass [kg]"
