"""The README says what the code does: its Python block runs, its commands parse, its
verification table names tests that exist and the figures those tests assert."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README, flags=re.DOTALL | re.MULTILINE)


def test_readme_has_a_python_block():
    assert _blocks("python"), "README.md has no ```python block to run"


@pytest.mark.parametrize("i", range(len(_blocks("python"))))
def test_python_block_runs(i, tmp_path, monkeypatch):
    # Run as a reader would paste it, in an empty directory.
    monkeypatch.chdir(tmp_path)
    code = _blocks("python")[i]
    exec(compile(code, f"README.md python block {i + 1}", "exec"), {"__name__": "__readme__"})


def _commands() -> list[list[str]]:
    out = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("pitchbot "):
                words = shlex.split(line.split(">")[0])  # drop a shell redirection
                out.append(words[1:])
    return out


@pytest.mark.parametrize("argv", _commands(), ids=lambda a: " ".join(a)[:60])
def test_readme_command_parses(argv):
    # Every `pitchbot ...` line of the README is accepted by the parser (options and choices).
    from pitchbot.cli import build_parser

    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"README command `pitchbot {' '.join(argv)}` is rejected by the CLI (exit {exc.code})")


def _table_rows() -> list[list[str]]:
    section = README.split("## Verification", 1)[1].split("\n## ", 1)[0]
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in section.splitlines() if line.startswith("|")]
    return [r for r in rows[2:] if len(r) == 4]  # skip the header and the ---|--- line


def test_verification_table_names_existing_tests():
    rows = _table_rows()
    assert len(rows) >= 15, "the README's verification table was not found or lost rows"
    missing = [(r[0], f) for r in rows for f in re.findall(r"`(tests/[\w/]+\.py)`", r[3])
               if not (ROOT / f).is_file()]
    assert all(re.search(r"`tests/", r[3]) for r in rows), "every row names its test file"
    assert not missing, f"the README's verification table names tests that do not exist: {missing}"


#: README verification-table figures and the assertion that makes each one true:
#: (row, figure as the README writes it, test file, the assertion as the test writes it).
FIGURES = [
    ("planner", "< 0.1 in", "tests/test_planning.py", 'abs(p.summary["plate_x"] * FT - x) < 0.1 * IN'),
    ("planner", "< 0.05 mph", "tests/test_planning.py", 'abs(p.summary["release_speed"] - speed_mph) < 0.05'),
    ("closed loop", "< 0.1 in", "tests/test_throw.py", 'abs(s["plate_error_in"]) < 0.1'),
    ("closed loop", "< 0.03 mph", "tests/test_throw.py", 'abs(s["release_speed_error_mph"]) < 0.03'),
    ("closed loop vs MuJoCo", "tip velocity < 3e-6", "tests/test_mujoco.py", 'c["tip_velocity_rel_diff"] < 3e-6'),
    ("closed loop vs MuJoCo", "plate < 0.03 in", "tests/test_mujoco.py", 'c["plate_diff_in"] < 0.03'),
    ("compliant drive train", "σ_plate 0.87 in", "tests/test_compliance_control.py", "abs(sigma - 0.87) < 0.02"),
    ("compliant drive train", "(rigid 0.61 in)", "tests/test_compliance_control.py", "abs(sigma_rigid - 0.61) < 0.02"),
    ("planner with spin", "1 %, 1°", "tests/test_plan_spin.py",
     'assert rpm == pytest.approx(want["spin_rpm"], rel=0.01, abs=1.0)'),
    ("planner with spin", "3 % (17.2 in)", "tests/test_plan_spin.py", "assert rise == pytest.approx(estimate, rel=0.03)"),
    ("drives", "j2 0.90 / 0.90 of the envelope", "tests/test_plan_envelope.py",
     'abs(f90["envelope_ratio"][1] - 0.90) < 0.01 and abs(f100["envelope_ratio"][1] - 0.90) < 0.01'),
    ("drives", "j3 0.90 / 0.90", "tests/test_plan_envelope.py",
     'abs(f90["envelope_ratio"][2] - 0.90) < 0.01 and abs(f100["envelope_ratio"][2] - 0.90) < 0.01'),
    ("drives", "bus peak 64.0 / 72.4 kW", "tests/test_plan_envelope.py",
     'abs(f90["bus_peak_power_w"] / 1e3 - 64.0) < 1.0 and abs(f100["bus_peak_power_w"] / 1e3 - 72.4) < 1.0'),
    ("drives", "regenerated 2.71 / 3.38 kJ", "tests/test_plan_envelope.py",
     'abs(f90["bus_regen_energy_j"] / 1e3 - 2.71) < 0.05 and abs(f100["bus_regen_energy_j"] / 1e3 - 3.38) < 0.05'),
    ("drives", "capacitor 38.5 / 48.0 mF", "tests/test_plan_envelope.py",
     'abs(f90["capacitor_f"] * 1e3 - 38.5) < 1.0 and abs(f100["capacitor_f"] * 1e3 - 48.0) < 1.0'),
    ("drives", "brake resistor 39.7 / 46.4 kW", "tests/test_plan_envelope.py",
     'abs(f90["brake_peak_power_w"] / 1e3 - 39.7) < 1.0 and abs(f100["brake_peak_power_w"] / 1e3 - 46.4) < 1.0'),
    ("drives", "41 / 31 pitches/min", "tests/test_plan_envelope.py", "abs(rate90 - 41) < 2 and abs(rate100 - 31) < 2"),
    ("gearboxes", "joint 1 TP300 tilting moment 1.76 / 1.60", "tests/test_verify_gearbox.py",
     "abs(tilt90 - 1.76) < 0.05 and abs(tilt100 - 1.60) < 0.05"),
    ("gearboxes", "joint 2 TP300 i = 7 T2B 2.06 / 2.03", "tests/test_verify_gearbox.py",
     "abs(t2b90 - 2.06) < 0.05 and abs(t2b100 - 2.03) < 0.05"),
    ("gearboxes", "input speed 1.66 / 1.45", "tests/test_verify_gearbox.py",
     "abs(n90 - 1.66) < 0.05 and abs(n100 - 1.45) < 0.05"),
]


@pytest.mark.parametrize("row, figure, test_file, assertion", FIGURES, ids=[f"{r}: {f}" for r, f, *_ in FIGURES])
def test_verification_figure_is_what_its_test_asserts(row, figure, test_file, assertion):
    rows = {r[0]: r for r in _table_rows()}
    assert row in rows, f"README verification table has no row {row!r}"
    assert figure in rows[row][2], f"README row {row!r} claims {rows[row][2]!r}, its test asserts {figure!r}"
    assert test_file in rows[row][3]
    assert assertion in (ROOT / test_file).read_text(encoding="utf-8"), (
        f"{test_file} no longer asserts `{assertion}`: update the README's figure {figure!r} and FIGURES")


def test_planning_margin_in_the_readme_is_the_default():
    from pitchbot.planning.planner import PlanOptions

    claimed = re.findall(r"with a (\d+(?:\.\d+)?) % margin", README)
    assert claimed, "README no longer states the planner's torque margin"
    assert all(float(c) == pytest.approx(100 * PlanOptions().margin) for c in claimed)


def test_pitch_type_table_names_its_command_and_the_test_that_checks_it():
    # the README's per-pitch-type table is measured: tests/test_pitch_table.py re-plans every
    # preset and compares each figure to the README (to the printed precision)
    from pitchbot.report.pitch_types import HEADER

    section = README.split("### Pitch types and spin", 1)[1].split("\n## ", 1)[0]
    assert HEADER in section
    assert "`pitchbot pitch-types --plan`" in section and "`tests/test_pitch_table.py`" in section
    test = (ROOT / "tests/test_pitch_table.py").read_text(encoding="utf-8")
    assert "def test_the_readme_table_is_what_the_design_throws" in test
    from pitchbot.cli import build_parser

    build_parser().parse_args(["pitch-types", "--plan"])
