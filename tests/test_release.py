"""The release: the mechanism as a device, its triggers, the separation and the jitter budget (issue 11)."""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from typing import Any

import numpy as np
import pytest

import pitchbot
from pitchbot.analysis.release_budget import jitter_budget, plate_scatter
from pitchbot.arm import release as rel
from pitchbot.arm.design import Arm
from pitchbot.config import ConfigError
from pitchbot.field.batter import load_roster
from pitchbot.throwing import sim
from pitchbot.throwing import throw as th
from pitchbot.units import FT, IN

IDEAL_LOOP = {"controller": th.ControllerConfig.perfect(), "sensors": th.SensorConfig.perfect()}


@lru_cache(maxsize=2)
def _plan(mph: float = 100.0) -> Any:
    from pitchbot.planning.planner import plan

    return plan(Arm.default(), batter=load_roster()["typical_r"], target="middle", speed_mph=mph)


def _fd_force(arm: Arm, plan: Any, t: float, h: float = 2e-5) -> float:
    """m|a − g| from a central second difference of the tip's path FK(q(t)) (independent of J, J̇)."""
    q = plan.trajectory(np.array([t - h, t, t + h]))[0]
    p = arm.forward_kinematics(q)
    a = (p[2] - 2.0 * p[1] + p[0]) / h**2
    return float(arm.payload.ball_mass * np.linalg.norm(a - rel.GRAVITY_BASE))


def test_separation_force_is_m_times_the_tips_acceleration_on_its_path() -> None:
    p = _plan()
    arm = p.arm
    t_r = float(p.release.t)
    q, dq, ddq = (x[0] for x in p.trajectory(np.array([t_r])))
    f = rel.force_needed(arm.jacobian(q), arm.jacobian_dot(q, dq), dq, ddq, arm.payload.ball_mass)[0]
    # O(h²) finite differences at h = 20 µs of a piecewise-polynomial plan: ~1e-4 relative
    assert float(f) == pytest.approx(_fd_force(arm, p, t_r), rel=2e-4)
    # the estimate is ~120 g, ~170 N at 90 mph; at 100 mph measured 190 N (134 g; 212 N before the
    # spin device; tools/throw_figures.py --only release)
    assert 170.0 < float(f) < 250.0
    # the throw's record: a perfect loop follows the plan, so the force at its separation is the path's
    r = th.throw(p, **IDEAL_LOOP, plant=th.PlantConfig.perfect(),
                 release=th.ReleaseConfig(trigger="time", jitter=0.0))
    assert r.separation is not None
    assert r.separation.force_needed == pytest.approx(_fd_force(arm, p, r.separation.t), rel=2e-3)
    assert r.separation.force_needed < r.separation.force_holding


def test_separation_comes_when_the_holding_force_falls_below_the_need() -> None:
    # eq. (1) of pitchbot.arm.release with the design's electromagnet and no jitter
    p = _plan()
    mech = p.arm.release_mechanism
    r = th.throw(p, release=th.ReleaseConfig(trigger="time", jitter=0.0))
    s = r.separation
    assert s is not None
    f_plan = th.release_plan(p, th.ReleaseConfig()).force_needed
    expected = mech.dead_time + mech.opening_time * (1.0 - f_plan / mech.holding_force)
    assert s.t - s.t_fire == pytest.approx(expected, abs=1e-12)
    # the fingers' last push (eq. 2): ½|a|τ_r, a few cm/s, along the force the hand supplied
    a = s.force_needed / p.arm.payload.ball_mass
    assert s.velocity_residual == pytest.approx(0.5 * a * mech.opening_time * s.force_needed / mech.holding_force,
                                                rel=1e-9)
    np.testing.assert_allclose(r.release.velocity - s.tip_velocity, s.velocity_residual * s.direction, atol=1e-12)
    # the spin bound 2.5 μ Δv / r: measured 2.5 rad/s (3.1 before the spin device) against this plan's 44 rad/s of hand
    # spin and ~230 rad/s of a pitched four-seamer; a bound, not applied
    assert s.spin_residual < 0.1 * np.linalg.norm(r.release.spin)


def test_a_mechanism_too_weak_for_the_path_is_refused() -> None:
    weak = dataclasses.replace(rel.CATALOGUE["electromagnet"], holding_force=50.0)
    with pytest.raises(th.ThrowError, match="holds it with 50 N"):
        th.throw(_plan(), release=th.ReleaseConfig(mechanism=weak))


@pytest.mark.parametrize("trigger", ["position", "predict"])
def test_compiled_triggers_match_the_numpy_loop(trigger: str) -> None:
    p = _plan()
    arm = p.arm
    cfg = th.ReleaseConfig(trigger=trigger)  # type: ignore[arg-type]
    ctrl = th.control_law(arm, th.ControllerConfig())
    ref = th.reference_trajectory(arm, p, ctrl.period, 0.25, lead=1.5 * ctrl.period)
    rp = th.release_plan(p, cfg)
    n = 4
    delay = rp.separation_extra + np.linspace(0.4e-3, 0.6e-3, n)
    trig = th.release_trigger(p, cfg, rp, ref, ctrl, delay)
    factors = th.plant_factors(th.PlantConfig(), n, np.random.default_rng(3))
    drive = th.plant_drive(arm, th.PlantConfig(), factors)
    sens = th.sensor_model(arm, th.SensorConfig(), ctrl.period)
    q0, dq0 = np.tile(ref.q[0], (n, 1)), np.tile(ref.dq[0], (n, 1))
    kw: dict[str, Any] = {"substeps": 1, "dq_limit": arm.dq_max, "trigger": trig}
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, None, engine="numba", **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, None, engine="numpy", **kw)
    assert a.t_fire is not None and b.t_fire is not None
    assert np.all(np.isfinite(a.t_fire))
    np.testing.assert_allclose(a.t_fire, b.t_fire, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=1e-7)
    if trigger == "position":  # it fires where the true joint angle crosses the threshold
        j = trig.joint
        assert np.all(trig.direction * (a.q_release[:, j] - trig.threshold) > 0)


def test_the_predicting_trigger_removes_an_injected_model_bias() -> None:
    # inject a model bias: the true arm is 10 % heavier than the controller's model, ideal sensors,
    # no jitter. The time trigger keeps the bias the tracking lag leaves at release; the predicting
    # trigger sees the lag in the measured state and moves the release to cancel it.
    p = _plan()
    kw: dict[str, Any] = {**IDEAL_LOOP, "plant": th.PlantConfig(mass_error=0.1)}
    timed = th.throw(p, release=th.ReleaseConfig(trigger="time", jitter=0.0), **kw).summary()
    pred = th.throw(p, release=th.ReleaseConfig(trigger="predict", jitter=0.0), **kw).summary()
    # measured: time −1.74 in, predict −0.21 in (−0.83, −0.24 before the spin device; the rest: the
    # deviation keeps growing in the ~1 ms between the last measurement and the separation, and the
    # fingers' push)
    assert abs(timed["plate_z_error_in"]) > 0.5
    assert abs(pred["plate_z_error_in"]) < 0.35 * abs(timed["plate_z_error_in"])


def test_jitter_budget_is_what_a_monte_carlo_at_that_jitter_measures() -> None:
    p = _plan()
    b = jitter_budget(p, 0.5, n=400, seed=1)
    assert b.trigger == "predict" and 0.0 < b.jitter < 1e-3
    # independent: the planner's own figure flies a release 1 ms late again (a finite, not a
    # differential, step: 15.2 against 15.3 in/ms on the default design at 100 mph, zone 5)
    assert b.timing_in_per_ms == pytest.approx(p.sensitivities["timing_in_per_ms_total"], rel=0.03)
    mech = p.arm.release_mechanism.with_jitter(b.jitter)
    r = plate_scatter(p, mechanism=mech, n=800, seed=2)  # independent draws
    # 95 % bootstrap interval of the radial σ of the Monte Carlo at the budget
    rng = np.random.default_rng(0)
    dx, dz = r["plate_x"] - r["plate_x"].mean(), r["plate_z"] - r["plate_z"].mean()
    boot = []
    for _ in range(400):
        i = rng.integers(0, len(dx), len(dx))
        boot.append(np.hypot(np.std(dx[i], ddof=1), np.std(dz[i], ddof=1)) / IN)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    assert lo <= 0.5 <= hi
    # the other way round: the catalogue's pneumatic finger scatters by many inches
    assert b.catalogue_scatter_in["pneumatic_finger"] > 5.0
    assert pitchbot.release_jitter_budget is not None


def test_design_file_names_a_cited_mechanism_and_round_trips() -> None:
    arm = Arm.default()
    assert arm.release_mechanism == rel.CATALOGUE["electromagnet"]
    assert Arm.from_toml_string(arm.to_toml()) == arm
    for name, m in rel.CATALOGUE.items():
        assert m.source, name
        if name != "ideal":
            assert "estimate" in m.source  # no document gives a jitter: each says how it was estimated
    text = arm.to_toml().split("[release_mechanism]")[0] + '[release_mechanism]\nmodel = "solenoid_latch"\njitter = 1e-4\n'
    other = Arm.from_toml_string(text)
    assert other.release_mechanism.kind == "solenoid_latch" and other.release_mechanism.jitter == 1e-4
    with pytest.raises(ConfigError, match="electromagnet"):
        Arm.from_toml_string(text.replace("solenoid_latch", "electromagnett"))


def test_release_config_overrides_and_errors() -> None:
    m = th.ReleaseConfig(latency=1e-3, jitter=0.2e-3).resolve(rel.CATALOGUE["electromagnet"])
    assert m.dead_time == 1e-3 and m.jitter_dist == "uniform" and m.jitter == pytest.approx(0.2e-3 / np.sqrt(3))
    with pytest.raises(th.ThrowError, match="trigger"):
        th.ReleaseConfig(trigger="sound")  # type: ignore[arg-type]
    with pytest.raises(th.ThrowError, match="trigger_joint"):
        th.ReleaseConfig(trigger_joint=4)


def test_monte_carlo_takes_the_designs_jitter_when_the_file_gives_none() -> None:
    from pitchbot.analysis.montecarlo import run_monte_carlo
    from pitchbot.analysis.uncertainty import Uncertainty

    p = _plan()
    u = Uncertainty.default()
    assert "release.jitter_ms" not in u.distributions
    r = run_monte_carlo(p, u, 2000, seed=0)
    d = r.inputs["release.mechanism_delay_ms"] * 1e-3
    # 2000 draws: the sample σ is within ±4 % of the mechanism's at 95 %
    assert np.std(d) == pytest.approx(p.arm.release_mechanism.jitter, rel=0.06)
    assert r.plate_mean[1] == pytest.approx(p.summary["plate_z"] * FT, abs=1.0 * IN)


def test_release_pictures_draw_what_the_throw_computed(tmp_path: Any) -> None:
    from pitchbot.report.plotting.release import release_window_figure, save_release_plots

    r = th.throw(_plan())
    fig = release_window_figure(r)
    assert len(fig.axes) == 3  # speed, force, opening
    # the separation marker sits at the record's force needed, at t = 0 (time from separation)
    marker = next(ln for ln in fig.axes[1].get_lines() if ln.get_marker() == "o")
    assert marker.get_xdata()[0] == 0.0 and marker.get_ydata()[0] == pytest.approx(r.separation.force_needed)
    px = np.full(50, r.plan.summary["plate_x"] * FT)
    pz = r.plan.summary["plate_z"] * FT + np.linspace(-0.01, 0.01, 50)
    paths = save_release_plots(r, tmp_path, scatters={"predict": (px + np.linspace(-0.01, 0.01, 50), pz)})
    assert [p.name for p in paths] == ["release_window.png", "release_scatter.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
