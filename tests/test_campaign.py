"""Campaign planner: Fisher-information sample size, checked by simulated campaigns (binomial tolerance)."""

import math
import os

import numpy as np
import pytest
from scipy.stats import binom

from pitchbot.ball.ball import Ball
from pitchbot.ball.environment import Environment
from pitchbot.ball.flight import flight_params
from pitchbot.balltest.campaign import (
    CommandedPitch,
    ThrowVariation,
    TrackingSystem,
    plan_campaign,
    rank_pitches,
    simulate_campaign,
    study_campaign,
)
from pitchbot.cli import main
from pitchbot.report.balltest import campaign_check_report, campaign_plan_report, campaign_report
from pitchbot.units import DEG, IN, MPH, RPM

SLOW = os.environ.get("PITCHBOT_SLOW") == "1"
K = 600 if SLOW else 120


@pytest.fixture(scope="module")
def plan():
    return plan_campaign(draws=8)


def _binomial_ok(hits, k, p, tail=0.002):
    """hits is inside the central 1 − 2·tail range of Binomial(k, p)."""
    return binom.ppf(tail, k, p) <= hits <= binom.isf(tail, k, p)


def test_per_throw_precision_against_quadratic_fit_formula(plan):
    # independent estimate: drag is ≈ a constant deceleration a = K·Cd·v̄² along y; the least-squares
    # curvature of N equally spaced samples over T has var(a) = 720·σ²/(N·T⁴) (classical result for a
    # quadratic fit), so sd(ΔCd) ≈ √(720σ²/(N T⁴)) / (K v̄²). Lift, drag's change along the path and
    # the other axes make it approximate: within 10 %.
    n_s = plan.n_samples
    t_span = (n_s - 1) / plan.tracking.frame_rate
    k = float(flight_params(Ball.default(), Environment.standard()).k)
    v_bar = 0.955 * 90 * MPH   # mean speed between 50 ft and the plate (90 → ~81.7 mph at the plate)
    expected = math.sqrt(720 * plan.tracking.sigma ** 2 / (n_s * t_span ** 4)) / (k * v_bar ** 2)
    assert plan.sd_noise_only == pytest.approx(expected, rel=0.10)
    assert plan.sd_per_throw == pytest.approx(plan.sd_noise_only, rel=1e-9)   # no spin variation given


def test_planned_n_is_the_smallest_with_the_power(plan):
    # identity: the plan's n reaches the power and n − 1 does not
    assert plan.achieved_power >= plan.power > plan.power_at(plan.n_throws - 1)
    assert plan.achieved_power == pytest.approx(plan.power_at(plan.n_throws))
    assert plan.se == pytest.approx(plan.sd_per_throw / math.sqrt(plan.n_throws))
    measured = plan_campaign(draws=8, reference="measured")
    # two fits compared: variance doubles, so about twice the throws per ball
    assert measured.sd_per_throw == pytest.approx(plan.sd_per_throw, rel=1e-9)
    assert 1.6 * plan.n_throws <= measured.n_throws <= 2.4 * plan.n_throws
    assert f"→ {plan.n_throws} throws: se(ΔCd) = {plan.se:.5f}" in campaign_plan_report(plan)
    assert "of each ball" in campaign_plan_report(measured) and plan.to_dict()["n_throws"] == plan.n_throws


def test_simulated_campaigns_detect_at_the_planned_rate(plan):
    # the brief's check: the planner's sample size, simulated with the difference and fitted,
    # detects it at the stated rate (binomial tolerance, 0.2 % tails)
    check = simulate_campaign(plan, n_campaigns=K, seed=7)
    hits = int(check.detected.sum())
    assert _binomial_ok(hits, K, check.predicted_power), campaign_check_report(check)
    assert check.predicted_power >= plan.power
    # the estimates scatter as predicted: sample sd within ~4 standard errors of se (χ², k − 1 dof)
    sd = check.estimates[:, 0].std(ddof=1)
    assert sd == pytest.approx(plan.se, rel=4 / math.sqrt(2 * (K - 1)))
    assert abs(check.estimates[:, 0].mean() - plan.delta_cd) < 4 * plan.se / math.sqrt(K)


def test_no_difference_detected_at_the_test_level(plan):
    check = simulate_campaign(plan, n_campaigns=K, true_delta_cd=0.0, seed=8)
    assert check.predicted_power == plan.alpha
    assert _binomial_ok(int(check.detected.sum()), K, plan.alpha)


def test_spin_the_robot_did_not_deliver_inflates_the_scatter_as_predicted():
    var = ThrowVariation(spin_rate_sd=60 * RPM, spin_axis_sd=3 * DEG)
    p = plan_campaign(variation=var, draws=8)
    assert p.sd_per_throw > 1.05 * p.sd_noise_only
    check = simulate_campaign(p, n_campaigns=K, seed=9)
    sd = check.estimates[:, 0].std(ddof=1)
    assert sd == pytest.approx(p.se, rel=4 / math.sqrt(2 * (K - 1)))
    # the fit's own covariance only sees the tracking noise
    assert check.se.mean() == pytest.approx(p.sd_noise_only / math.sqrt(p.n_throws), rel=0.1)


def test_better_tracking_needs_fewer_throws():
    coarse = plan_campaign(tracking=TrackingSystem(sigma=0.5 * IN, frame_rate=100.0), draws=4)
    fine = plan_campaign(tracking=TrackingSystem(sigma=0.1 * IN, frame_rate=300.0), draws=4)
    assert fine.n_throws < coarse.n_throws
    # Cramér–Rao scales with σ/√(samples): 5× less noise and 3× the samples → 5√3 ≈ 8.7× smaller sd
    assert coarse.sd_noise_only / fine.sd_noise_only == pytest.approx(5 * math.sqrt(3), rel=0.05)


def test_rank_pitches_slower_pitch_is_more_informative():
    # var(a) ∝ 1/(N T⁴) ∝ v⁵ at a fixed frame rate, the drag signal ∝ v²: sd(ΔCd) grows like √v
    rows = rank_pitches(speeds_mph=(80.0, 100.0), spins_rpm=(2200.0,), draws=2)
    by_speed = {r["speed_mph"]: r["sd_per_throw"] for r in rows}
    assert rows[0]["speed_mph"] == 80.0
    assert by_speed[100.0] / by_speed[80.0] == pytest.approx(math.sqrt(100 / 80), rel=0.08)


def test_bad_requests_are_refused():
    with pytest.raises(ValueError, match="delta_cd"):
        plan_campaign(delta_cd=0.0)
    with pytest.raises(ValueError, match="reference"):
        plan_campaign(reference="both")
    with pytest.raises(ValueError, match="power"):
        plan_campaign(power=0.01)
    with pytest.raises(ValueError, match="spinless"):
        CommandedPitch.from_analyst(90.0, 0.0)
    with pytest.raises(ValueError, match="sigma"):
        TrackingSystem(sigma=-1.0)
    with pytest.raises(ValueError, match="≥ 0"):
        ThrowVariation(spin_rate_sd=-1.0)
    with pytest.raises(ValueError, match="reference='model'"):
        simulate_campaign(plan_campaign(draws=2, reference="measured"))
    assert np.isfinite(plan_campaign(draws=2).se)


def test_campaign_command_matches_the_library(capsys):
    import json

    # the CLI's defaults are the library's (the variation's SI defaults are kept exactly: draws=16 both)
    lib = plan_campaign()
    assert main(["campaign", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plan"]["n_throws"] == lib.n_throws
    assert out["plan"]["sd_per_throw"] == pytest.approx(lib.sd_per_throw, rel=1e-12)
    assert "simulation" not in out and "ranking" not in out
    assert main(["campaign", "--speed", "80", "--sigma", "0.1"]) == 0
    text = capsys.readouterr().out
    assert "pitch 80 mph, 2200 rpm @ 210°; tracking σ = 0.1 in at 300 Hz" in text and "throws" in text
    # a mix from the command line is the library's mix
    assert main(["campaign", "--pitch", "80:2200:210", "--pitch", "100:2200", "--json"]) == 0
    mix = json.loads(capsys.readouterr().out)["plan"]
    assert [p["speed_mph"] for p in mix["pitches"]] == pytest.approx([80.0, 100.0])
    assert main(["campaign", "--pitch", "fast"]) == 2
    assert "--pitch" in capsys.readouterr().err


def test_study_adds_the_check_and_the_ranking():
    study = study_campaign(simulate=4, rank=False, seed=3)
    d = study.to_dict()
    assert d["simulation"]["n_campaigns"] == 4 and d["plan"]["n_throws"] == study.plan.n_throws
    assert d["simulation"]["detection_rate"] == study.check.detection_rate
    text = campaign_report(study)
    assert text.startswith(campaign_plan_report(study.plan)) and "check: 4 simulated campaigns" in text
    with pytest.raises(ValueError, match="simulate"):
        study_campaign(simulate=-1)
    # the ranking section: one line a pitch, from rank_pitches' rows (a 1-pitch grid keeps it quick)
    from pitchbot.balltest.campaign import CampaignStudy

    rows = tuple(rank_pitches(speeds_mph=(80.0,), spins_rpm=(2200.0,), draws=2))
    ranked = CampaignStudy(study.plan, None, rows)
    assert ranked.to_dict()["ranking"] == list(rows)
    assert f"   80 mph   2200 rpm: {rows[0]['sd_per_throw']:.5f} → {rows[0]['n_throws']} throws" in campaign_report(ranked)


def test_a_pitch_mix_adds_information_and_simulates_as_planned():
    slow, fast = CommandedPitch.from_analyst(80.0, 2200.0), CommandedPitch.from_analyst(100.0, 2200.0)
    one_slow = plan_campaign(slow, draws=4)
    one_fast = plan_campaign(fast, draws=4)
    mix = plan_campaign([slow, fast], draws=4)
    # information per throw is the mean of the two: its sd lies between the pure campaigns'
    assert one_slow.sd_per_throw < mix.sd_per_throw < one_fast.sd_per_throw
    inv_var = 0.5 * (1 / one_slow.sd_per_throw ** 2 + 1 / one_fast.sd_per_throw ** 2)
    assert mix.sd_per_throw == pytest.approx(inv_var ** -0.5, rel=0.02)   # near-diagonal information
    assert len(mix.to_dict()["pitches"]) == 2
    assert "pitch 80 mph, 2200 rpm @ 210°; 100 mph, 2200 rpm @ 210°;" in campaign_plan_report(mix)
    k = 100
    check = simulate_campaign(mix, n_campaigns=k, n_throws=6, seed=11)   # 3 of each, round robin
    sd = check.estimates[:, 0].std(ddof=1)
    assert sd == pytest.approx(mix.sd_per_throw / math.sqrt(6), rel=4 / math.sqrt(2 * (k - 1)))


# ----------------------------------------------------------------------------- the robot's pace
def _paced(arm=None, **kw):
    from pitchbot.arm.design import Arm
    from pitchbot.balltest.campaign import campaign_pace, plan_campaign

    plan = plan_campaign(CommandedPitch.from_analyst(90.0, 2200.0), delta_cd=0.002)
    return plan, campaign_pace(plan, Arm.default() if arm is None else arm, **kw)


def test_campaign_runs_at_the_pace_the_robot_keeps_and_says_how_long():
    import dataclasses as dc

    from pitchbot.arm import drives
    from pitchbot.arm.design import Arm
    from pitchbot.balltest.campaign import PACE_MARGIN, campaign_pace
    from pitchbot.field.batter import Batter
    from pitchbot.planning.drive_report import duty_report
    from pitchbot.planning.planner import plan as plan_pitch
    from pitchbot.report.balltest import campaign_pace_report

    # the design without a spin device: the pitch is the hand's spin (the device's pace:
    # test_with_a_spin_device_the_pace_is_that_of_the_pitch_thrown_with_its_spin)
    arm = Arm.default().replace(spin_device=None)
    plan, pace = _paced(arm)
    # independently: the same pitch planned, its duty (pitchbot.planning.drive_report) and the margin
    robot = plan_pitch(arm, batter=Batter.default(), target=plan.pitch.target, speed_mph=plan.pitch.speed / MPH,
                       allow_outside_requirements=True)
    duty = duty_report(arm, robot)
    assert pace.sustained_pitches_per_minute == pytest.approx(duty["sustained_pitches_per_minute"], rel=1e-12)
    assert pace.limiting_joint == duty["limiting_joint"]
    assert pace.pitches_per_minute == pytest.approx((1 - PACE_MARGIN) * pace.sustained_pitches_per_minute)
    # duration: n − 1 intervals of 60/pace plus the last pitch, n samples × dt as the thermal model counts it
    assert pace.n_pitches == plan.n_throws
    t_pitch = robot.t.size * float(np.median(np.diff(robot.t)))
    assert pace.duration_s == pytest.approx((plan.n_throws - 1) * 60 / pace.pitches_per_minute + t_pitch, rel=1e-9)
    # below the sustained rate the winding never reaches its limit however long the campaign (the
    # periodic steady state at the sustained rate is the limit, approached from below)
    long = dc.replace(plan, n_throws=3000)
    p_long = campaign_pace(long, arm)
    assert p_long.winding_peak_c.max() < p_long.winding_max_c
    assert p_long.winding_peak_c[-1] > p_long.winding_peak_c[0] + 10  # it does warm up
    m = arm.motors[pace.limiting_joint - 1].drive_train
    _, peak = drives.campaign_temperature(
        m.motor, m.thermal, arm.motor_torque(robot.tau, robot.dq)[:, pace.limiting_joint - 1],
        robot.dq[:, pace.limiting_joint - 1] * arm.gear_ratio[pace.limiting_joint - 1],
        float(np.median(np.diff(robot.t))), pace.pitch_times)
    np.testing.assert_allclose(pace.winding_peak_c, peak, rtol=1e-12)
    text = campaign_pace_report(pace)
    assert text.startswith(f"pace: {plan.n_throws} pitches at {pace.pitches_per_minute:.3g} per minute take")


def test_a_faster_pace_than_the_robot_keeps_is_lowered_and_said():
    _, slow = _paced(pace=1.0)
    assert slow.pitches_per_minute == 1.0 and not slow.notes
    _, fast = _paced(pace=1000.0)
    assert fast.pitches_per_minute == pytest.approx(0.9 * fast.sustained_pitches_per_minute)
    assert fast.notes and "1000 pitches/min asked is above" in fast.notes[0] and "back-to-back" in fast.notes[0]


def test_a_design_without_winding_data_cannot_be_paced():
    from pitchbot.arm.design import Arm
    from pitchbot.balltest.campaign import campaign_pace, plan_campaign

    arm = Arm.default()
    for j in (1, 2, 3):  # hand-given ratings drop the parts (Arm.with_motor)
        arm = arm.with_motor(j, torque_peak=arm.motors[j - 1].torque_peak)
    with pytest.raises(ValueError, match="no catalogue drive parts"):
        campaign_pace(plan_campaign(CommandedPitch.from_analyst(90.0, 2200.0)), arm)


def test_winding_plot_is_written(tmp_path):
    from pitchbot.report.plotting.drives import campaign_temperature_figure

    _, pace = _paced()
    fig = campaign_temperature_figure(pace.pitch_times, pace.winding_start_c, pace.winding_peak_c,
                                      winding_max_c=pace.winding_max_c, ambient_c=pace.ambient_c)
    assert fig.axes[0].get_xlabel() == "campaign time [min]"
    out = tmp_path / "w.png"
    fig.savefig(out)
    assert out.stat().st_size > 1000


def test_a_campaign_at_game_spins_takes_pitch_type_presets(capsys):
    # the presets' own figures (data/pitch_types.toml): FF 94.2 mph, 2300 rpm, 211° (RHP); CU 79.3 mph,
    # 2530 rpm, 320° for a left-hander (the mirror of the RHP's 40°)
    ff, cu = CommandedPitch.from_pitch_type("FF"), CommandedPitch.from_pitch_type("CU", "L")
    assert (ff.speed / MPH, ff.spin_rate / RPM, ff.spin_axis / DEG) == pytest.approx((94.2, 2300.0, 211.0))
    assert (cu.speed / MPH, cu.spin_rate / RPM, cu.spin_axis / DEG) == pytest.approx((79.3, 2530.0, 320.0))
    assert main(["campaign", "--pitch", "FF", "--pitch", "CU:L", "--no-pace"]) == 0
    assert "94 mph, 2300 rpm @ 211°; 79 mph, 2530 rpm @ 320°" in capsys.readouterr().out
    assert main(["campaign", "--pitch", "KN", "--no-pace"]) == 2
    assert "a preset: FF, SI" in capsys.readouterr().err


def test_with_a_spin_device_the_pace_is_that_of_the_pitch_thrown_with_its_spin():
    from pitchbot.arm.design import Arm
    from pitchbot.balltest.campaign import campaign_pace, plan_campaign
    from pitchbot.field.batter import Batter
    from pitchbot.planning.drive_report import duty_report
    from pitchbot.planning.planner import plan as plan_pitch

    arm = Arm.default()   # it carries the spin device
    plan = plan_campaign(CommandedPitch.from_pitch_type("FF"), delta_cd=0.002)
    pace = campaign_pace(plan, arm)
    # independently: the FF pitch planned with its spin on the device design, and its duty
    robot = plan_pitch(arm, batter=Batter.default(), target=plan.pitch.target, speed_mph=plan.pitch.speed / MPH,
                       spin_rpm=2300.0, spin_axis_deg=211.0, allow_outside_requirements=True)
    assert robot.spin["source"] == "device"
    assert pace.sustained_pitches_per_minute == pytest.approx(duty_report(arm, robot)["sustained_pitches_per_minute"],
                                                              rel=1e-9)
