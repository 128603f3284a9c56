"""The CLI is thin: it calls the library and turns errors into exit codes and messages."""

import json

import pytest

from pitchbot.cli import main


def test_design_report_and_json(capsys):
    assert main(["design"]) == 0
    out = capsys.readouterr().out
    assert "DH table" in out and "0.6500" in out
    assert main(["design", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, dict) and data


def test_template_round_trips_through_the_loader(tmp_path, capsys):
    from pitchbot.arm.design import Arm

    path = tmp_path / "arm.toml"
    assert main(["design", "--template", "-o", str(path)]) == 0
    assert Arm.from_toml(path) == Arm.default()


def test_bad_design_is_exit_2_with_message(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[dh]\na2 = -1\n")
    assert main(["design", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "a2" in err


def test_urdf_and_batters(tmp_path, capsys):
    out = tmp_path / "arm.urdf"
    assert main(["urdf", "-o", str(out)]) == 0
    assert out.read_text().lstrip().startswith("<?xml") or "<robot" in out.read_text()
    assert main(["batters", "--json"]) == 0
    roster = json.loads(capsys.readouterr().out)
    assert len(roster) >= 6 and {b["hand"] for b in roster.values()} == {"R", "L"}


def test_zone_chart_png(tmp_path):
    out = tmp_path / "zone.png"
    assert main(["zone-chart", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_main_job(tmp_path, capsys):
    assert main(["plan", "--speed", "92", "--target", "low and away", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "release_speed 92.00 mph" in out and "zone 9" in out and "in per ms" in out
    from pitchbot.planning.planner import Plan

    p = Plan.from_json((tmp_path / "plan.json").read_text())
    assert abs(p.summary["release_speed"] - 92) < 1e-6  # the aim solves the speed exactly (measured 1e-14)


def test_plan_refusals_are_exit_codes(tmp_path, capsys):
    assert main(["plan", "--speed", "120", "-o", str(tmp_path)]) == 2
    assert "outside the requirement" in capsys.readouterr().err
    weak = tmp_path / "weak.toml"
    from pitchbot.arm.design import Arm

    weak.write_text(Arm.default().with_motor(2, torque_peak=20.0, torque_continuous=10.0).to_toml())
    assert main(["plan", "--design", str(weak), "--speed", "95", "-o", str(tmp_path)]) == 1
    assert "infeasible" in capsys.readouterr().err


def test_throw_json_reports_errors_against_the_plan(capsys):
    assert main(["throw", "--perfect", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["throw"]
    # a perfect model reproduces the plan: the bounds of tests/test_throw.py (measured 0.090 in, −0.025 mph)
    assert out["type"] == "S" and abs(out["plate_error_in"]) < 0.1 and abs(out["release_speed_error_mph"]) < 0.03


def test_campaign_and_montecarlo_commands(capsys):
    assert main(["campaign", "--json"]) == 0
    camp = json.loads(capsys.readouterr().out)
    assert camp["plan"]["n_throws"] == 6  # README: 6 throws detect ΔCd = 0.005 at 95 % with 80 % power
    assert camp["plan"]["achieved_power"] >= 0.8
    assert main(["montecarlo", "--n", "500", "--json"]) == 0
    mc = json.loads(capsys.readouterr().out)
    from pitchbot.analysis.montecarlo import wilson_interval

    k = round(mc["strike_probability"] * 500)
    assert mc["interval"] == "wilson" and mc["strike_interval"] == pytest.approx(wilson_interval(k, 500))
    assert mc["strike_probability"] >= 0.98  # the default pitch down the middle (measured 500 of 500)


def test_verify_command_small_matrix(tmp_path, capsys):
    html = tmp_path / "report.html"
    code = main(["verify", "--zones", "5", "--speeds", "90", "--n", "50", "--html", str(html)])
    text = capsys.readouterr().out
    assert code == 0 and "PASS" in text
    assert html.read_text().startswith("<!DOCTYPE html>")


def test_progress_is_one_line_per_stage_off_a_terminal(capsys):
    from pitchbot.cli import Progress

    p = Progress("monte carlo", enabled=False)
    for done in (500, 1000, 1500, 2000):
        p(done, 2000)
    err = capsys.readouterr().err
    # one line, at the end, naming the stage, the pitches (not chunks) and the rate (tqdm's meter)
    assert err.count("\n") == 1 and err.startswith("monte carlo: 100%")
    assert "2000/2000" in err and "pitch/s" in err
    # on a terminal: tqdm's live bar, closed with the stage
    live = Progress("verify", enabled=True)
    for done in (3, 6):
        live(done, 6)
    err = capsys.readouterr().err
    assert "verify" in err and "6/6" in err and "pitch/s" in err


def test_precompile_leaves_every_kernel_it_compiled_in_the_cache(capsys):
    """``pitchbot precompile`` (run by ./dev.sh after install) must leave a Numba cache entry for
    each kernel the main job compiled, or a fresh clone's first throw compiles again. Numba
    writes one index file (``<name>-<line>.py311.nbi``) beside each cached function."""
    import pathlib
    import warnings

    from numba.core.errors import NumbaWarning
    from numba.core.registry import CPUDispatcher

    import pitchbot.arm.closed_form
    import pitchbot.ball.flight_kernels
    import pitchbot.throwing.sim

    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaWarning)  # "cannot cache …" would be a warning
        assert main(["precompile"]) == 0
    assert "compiled and cached" in capsys.readouterr().err
    modules = (pitchbot.throwing.sim, pitchbot.ball.flight_kernels, pitchbot.arm.closed_form)
    used = {m.__name__: [d for d in vars(m).values() if isinstance(d, CPUDispatcher) and d.signatures]
            for m in modules}
    # the closed loop, the flight and the dynamics each compile at least one entry point
    assert all(used.values()), {k: len(v) for k, v in used.items()}
    for d in (d for ds in used.values() for d in ds):
        index = list(pathlib.Path(d.stats.cache_path).glob(f"*{d.__name__}-*.nbi"))
        assert index, f"{d.__name__} was compiled but has no cache index in {d.stats.cache_path}"
