"""pitchbot.throwing.throw: a planned pitch thrown in closed loop, against the plan and the limits."""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.field.batter import Batter
from pitchbot.throwing import throw as th
from pitchbot.units import IN

PERFECT = {"controller": th.ControllerConfig.perfect(), "sensors": th.SensorConfig.perfect(),
           "release": th.ReleaseConfig.perfect(), "plant": th.PlantConfig.perfect()}


@lru_cache(maxsize=1)
def _plan():
    from pitchbot.planning.planner import plan

    return plan(Arm.default(), batter=Batter.default(), target="middle", speed_mph=90.0)


@lru_cache(maxsize=1)
def _default_throw():
    return th.throw(_plan())


def test_perfect_model_reproduces_the_plan():
    # issue 5 acceptance: perfect model, exact sensors, no delay or latency → the planned pitch
    # measured 0.090 in and −0.025 mph on the default design with its spin device (0.054 in, −0.018 mph
    # without it; the README's figure is the bound)
    s = th.throw(_plan(), **PERFECT).summary()
    assert abs(s["plate_error_in"]) < 0.1
    assert abs(s["release_speed_error_mph"]) < 0.03
    assert s["release_timing_error_ms"] == 0.0
    assert s["violations"] == []
    assert s["type"] == _plan().summary["type"] == "S"


def test_default_imperfections_still_throw_a_strike_and_say_what_went_wrong():
    r = _default_throw()
    s = r.summary()
    assert s["type"] == "S"  # rulebook call for the plan's batter (Batter.default)
    # the predicting trigger moves the release by at most a few of the mechanism's σ (20 µs) plus
    # what it corrects (the bias of the +5 % plant: tens of µs)
    assert abs(s["release_timing_error_ms"]) <= 0.2
    # the imperfections are visible: errors larger than in the perfect case, but bounded
    assert 0.0 < s["plate_error_in"] < 8.5
    assert max(s["tracking_rms_rad"]) > 1e-5
    # every saturation counted in the simulation appears in the list of violations
    for j, ms in enumerate(s["saturation_ms"]):
        assert (ms > 0) == any(v.startswith(f"joint {j + 1} motor torque saturated") for v in s["violations"])


def test_follow_through_stops_inside_the_joint_limits():
    r = _default_throw()
    arm = r.arm
    assert np.all(r.q.min(axis=0) >= arm.q_min) and np.all(r.q.max(axis=0) <= arm.q_max)
    assert np.all(np.abs(r.dq[-1]) < 0.05)  # at rest at the end of the settle time
    assert not [v for v in r.violations if "position" in v or "still moving" in v]


def test_a_limit_violation_is_reported_not_hidden():
    # a soft, underdamped controller on an arm 30 % heavier than its model overshoots the
    # follow-through's end pose, which the plan puts 0.02 rad from the joint limits
    r = th.throw(_plan(), controller=th.ControllerConfig(bandwidth_hz=4.0, damping=0.15),
                 plant=th.PlantConfig(mass_error=0.3))
    over = (r.q.max(axis=0) > r.arm.q_max) | (r.q.min(axis=0) < r.arm.q_min)
    assert over.any()
    for j in np.flatnonzero(over):
        assert any(v.startswith(f"joint {j + 1} position reached") for v in r.violations)


def test_a_torque_saturating_request_is_reported_as_saturation():
    # the same motion on an arm whose elbow motor has 60 % of the peak torque the plan needs (measured:
    # 5.5 ms saturated, −0.18 mph; at 70 % the default design with its spin device saturates 3 ms, −0.09 mph)
    plan = _plan()
    arm = Arm.from_toml_string(plan.design_toml)
    weak = arm.with_motor(3, torque_peak=0.6 * arm.motors[2].torque_peak)
    r = th.throw(dataclasses.replace(plan, design_toml=weak.to_toml()), **PERFECT)
    s = r.summary()
    assert s["saturation_ms"][2] > 1.0
    assert s["peak_motor_torque_Nm"][2] == pytest.approx(weak.motors[2].torque_peak)
    assert any(v.startswith("joint 3 motor torque saturated") for v in s["violations"])
    assert abs(s["release_speed_error_mph"]) > 0.1  # and the pitch suffers for it


def test_plate_location_converges_in_dt():
    # self-convergence of the whole chain (closed loop + release + flight) against 8 RK4 steps per
    # control period; the default is 1 step (PlantConfig.substeps)
    out = {m: th.throw(_plan(), **{**PERFECT, "plant": th.PlantConfig.perfect(substeps=m)}).flight for m in (1, 2, 8)}
    for m in (1, 2):
        d = math.hypot(out[m].plate_x - out[8].plate_x, out[m].plate_z - out[8].plate_z) / IN
        assert d < 1e-3
        dv = abs(out[m].release_speed - out[8].release_speed) / out[8].release_speed
        assert dv < 1e-6
    # with the default imperfections (quantised encoders make the loop sensitive to the last
    # bit) the default step is still within 0.02 in of the fine one (measured 0.011 in on the
    # 1.15 m-base default design; well inside the 0.25 in the plan comparison asks for)
    a = th.throw(_plan(), release=th.ReleaseConfig(trigger="time", jitter=0.0)).flight
    b = th.throw(_plan(), release=th.ReleaseConfig(trigger="time", jitter=0.0), plant=th.PlantConfig(substeps=8)).flight
    assert math.hypot(a.plate_x - b.plate_x, a.plate_z - b.plate_z) / IN < 0.02


def test_batched_throws_equal_single_throws():
    # with no perturbation and no jitter every batched throw is the single throw
    kw = {"release": th.ReleaseConfig(jitter=0.0)}
    one = th.throw(_plan(), **kw)
    b = th.throw_batch(_plan(), 3, perturb=False, **kw)
    np.testing.assert_allclose(b.velocity, np.tile(one.release.velocity, (3, 1)), rtol=1e-12)
    # fly_batch (RK4, 10 ms) against fly (DOP853): the flight module holds them within 1e-3 in
    np.testing.assert_allclose(b.plate_z, one.flight.plate_z, atol=1e-3 * IN)
    assert np.all(b.strike == (one.summary()["type"] == "S"))


def test_monte_carlo_batch_spreads_and_mostly_strikes():
    b = th.throw_batch(_plan(), 48, rng=7)
    s = b.summary()
    assert s["n"] == 48
    assert s["strike_rate"] >= 0.9
    # the perturbations do something: the mechanism's dead time scatters by its σ (the design's
    # electromagnet, 20 µs; 48 draws: the sample σ is within ±30 % of it at 95 %) and moves the plate
    sigma = _plan().arm.release_mechanism.jitter
    assert 0.6 * sigma < np.std(b.latency) < 1.4 * sigma and s["plate_z_error_in_std"] > 0.1
    for name in ("mass", "inertia", "rotor", "viscous", "coulomb"):
        f = b.factors[name]
        e = 0.05 if name in ("mass", "inertia", "rotor") else 0.2
        assert f.shape == (48, 3) and np.all(np.abs(f - 1.0) <= e)


def test_pd_gravity_baseline_also_throws():
    s = th.throw(_plan(), controller=th.ControllerConfig(law="pd_gravity")).summary()
    assert s["plate_error_in"] < 17.0  # within a plate width of the planned location
    assert np.isfinite(s["release_speed"])


@pytest.mark.parametrize(("cls", "kwargs", "match"), [
    (th.ControllerConfig, {"law": "lqr"}, "computed_torque"),
    (th.ControllerConfig, {"bandwidth_hz": 500.0}, "tenth of the sampling"),
    (th.ControllerConfig, {"delay_samples": 2}, "0 or 1"),
    (th.SensorConfig, {"counts_per_rev": 2.5}, "integer"),
    (th.ReleaseConfig, {"latency": 1e-3, "jitter": 2e-3}, "cannot open before"),
    (th.PlantConfig, {"mass_error": 1.5}, "below 1"),
    (th.PlantConfig, {"substeps": 0}, "positive integer"),
])
def test_bad_configuration_is_refused(cls, kwargs, match):
    with pytest.raises(th.ThrowError, match=match):
        cls(**kwargs)


def test_the_plans_own_batter_is_used_not_looked_up_by_name():
    # the plan carries its batter (issue 14): a request naming nobody in the roster no longer matters
    plan = dataclasses.replace(_plan(), request={**_plan().request, "batter": "Nobody"},
                               batter=Batter.from_zone(1.05, 0.5, "L", name="Nobody"))
    r = th.throw(plan, **PERFECT)
    assert r.batter.name == "Nobody" and r.batter.hand == "L"
    assert th.throw(plan, **PERFECT, batter=Batter.default()).batter == Batter.default()  # given: wins


def test_throw_plots_are_written(tmp_path):
    from pitchbot.report.plotting.throw import ball_path_figure, save_throw_plots, torque_figure

    paths = save_throw_plots(_default_throw(), tmp_path)
    assert [p.name for p in paths] == ["throw_tracking.png", "throw_torque.png", "throw_path.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
    # torque panels draw ±peak and ±continuous for each joint; the path figure has side and top views
    fig = torque_figure(_default_throw())
    limits = {round(abs(line.get_ydata()[0]), 9) for line in fig.axes[2].lines if len(line.get_ydata()) == 2}
    m3 = _default_throw().arm.motors[2]
    assert {round(m3.torque_peak, 9), round(m3.torque_continuous, 9)} <= limits
    assert len(ball_path_figure(_default_throw()).axes) == 2


def test_feed_forward_is_the_plans_torque():
    # the baseline's feed-forward is the nominal inverse dynamics along the plan: at the plan's own
    # samples (1 kHz, a subset of the 2 kHz control samples) it must equal plan.tau (planner contract)
    plan = _plan()
    arm = Arm.from_toml_string(plan.design_toml)
    ctrl = th.control_law(arm, th.ControllerConfig())
    ref = th.reference_trajectory(arm, plan, ctrl.period, 0.0)
    k = np.rint(plan.t / ctrl.period).astype(int)
    on_grid = np.abs(k * ctrl.period - plan.t) < 1e-9
    np.testing.assert_allclose(ref.tau_ff[k[on_grid]], plan.tau[on_grid], rtol=1e-9, atol=1e-6)
    assert on_grid.sum() > 0.9 * len(plan.t)


def test_the_plant_does_not_deliver_a_torque_the_voltage_cannot():
    # joint 2's AX5190 on a 400 V bus instead of 565 V: its peak curve bends at ~2,000 rpm instead of
    # 2,838 rpm, so the 90 mph plan (drawn for 565 V) asks for more than exists at 2,400 rpm
    from pitchbot.arm import drives, transmission

    plan = _plan()
    low = plan.design_toml.replace('catalog_drive = "ax5190"', "") + (
        '\n[motor.2.drive]\ncurrent_continuous = 90.0\ncurrent_peak = 180.0\nbus_voltage = 400.0\n'
        'source = "AX5190 (Beckhoff AX5000 manual §6.2.4) on a 400 V bus: a test"\n')
    assert 'catalog_drive = "ax5190"' in plan.design_toml
    r = th.throw(dataclasses.replace(plan, design_toml=low), **PERFECT)
    tr = r.arm.motors[1].drive_train
    assert tr.drive.bus_voltage == 400.0
    # the delivered motor torque at every control sample (transmission inverts the joint torque)
    w = r.dq * r.arm.gear_ratio
    tm = transmission.motor_torque(r.tau_applied, r.dq, r.arm.gear_ratio, r.arm.efficiency)[:, 1]
    braking = tm * w[:, 1] < 0
    avail = np.where(braking, drives.torque_available(tr.motor, tr.drive, w[:, 1], braking=True),
                     drives.torque_available(tr.motor, tr.drive, w[:, 1]))
    assert np.all(np.abs(tm) <= avail * (1 + 1e-9) + 1e-9)
    assert np.max(np.abs(tm) / avail) > 0.999  # and it was held at the limit, not below it
    # the plan asked for more: the reference beyond the envelope is reported as voltage saturation
    s = r.summary()
    assert s["voltage_saturation_ms"][1] > 1.0
    assert any(v.startswith("joint 2 motor torque limited by the bus voltage") for v in s["violations"])
    assert abs(s["release_speed_error_mph"]) > 0.05  # and the pitch suffers for it
    # the default 565 V bus delivers the plan: no voltage saturation
    assert th.throw(plan, **PERFECT).summary()["voltage_saturation_ms"] == [0.0, 0.0, 0.0]


def test_a_repeated_throw_reuses_the_plans_work_and_equals_a_fresh_one():
    # the reference and the release plan are cached per plan (th.per_plan): the cached throw must equal
    # one computed from scratch on an equal but distinct plan object (identity: same inputs, same arithmetic)
    import copy

    p = _plan()
    first = th.throw(p)
    first.q_desired[:] = 0.0  # the result holds copies: changing it cannot reach the cache
    again = th.throw(p)
    fresh = th.throw(copy.deepcopy(p))
    for r in (again, fresh):
        assert r.flight.plate_x == first.flight.plate_x and r.flight.plate_z == first.flight.plate_z
    np.testing.assert_array_equal(again.q_desired, fresh.q_desired)
    np.testing.assert_array_equal(again.q, fresh.q)
    ref = th.reference_trajectory(p.arm, p, 1.0 / th.ControllerConfig().rate_hz, th.PlantConfig().settle,
                                  lead=1.5 / th.ControllerConfig().rate_hz)
    np.testing.assert_array_equal(again.q_desired, ref.q)
    rp = th.release_plan(p, th.ReleaseConfig(), ball=p.ball, env=p.env)
    cached = th.cached_release_plan(p, th.ReleaseConfig(), ball=p.ball, env=p.env)
    assert cached is th.cached_release_plan(p, th.ReleaseConfig(), ball=p.ball, env=p.env)
    np.testing.assert_array_equal(cached.plate_jacobian, rp.plate_jacobian)
    assert cached.compensate == rp.compensate


def test_per_plan_computes_once_and_skips_unhashable_keys():
    # the cache's contract: one call of make per (plan, key); an unhashable key is never cached
    calls = []

    def make():
        calls.append(1)
        return len(calls)

    p = _plan()
    assert th.per_plan(p, ("test-key", 1), make) == th.per_plan(p, ("test-key", 1), make) == 1
    assert th.per_plan(p, ("test-key", [1]), make) == 2 and th.per_plan(p, ("test-key", [1]), make) == 3


def test_the_throws_flight_is_the_reference_dop853_flight():
    # throw() flies the ball on the compiled RK4 (fly(method="auto")); the reference is DOP853 (fly's default, an
    # independent integrator) from the same release state: stated tolerance 1e-6 in at the plate (test_flight.py)
    from pitchbot.ball.flight import fly

    r = _default_throw()
    rel = r.release
    ref = fly(rel.position, rel.velocity, rel.spin, ball=r.ball, env=r.env)
    assert abs(r.flight.plate_x - ref.plate_x) < 1e-6 * IN and abs(r.flight.plate_z - ref.plate_z) < 1e-6 * IN
    assert r.flight.flight_time == pytest.approx(ref.flight_time, abs=1e-9)
    assert r.flight.t_end == pytest.approx(ref.t_end, abs=1e-9)


def test_contacts_equal_the_link_frames_reference():
    # check_contacts takes the elbow and tip from the closed-form kinematics; the reference is the DH frames of
    # kinematics.link_frames (an independent implementation: products of the links' homogeneous transforms),
    # over the default throw's simulated path: the same clearances and times to rounding (1e-12 m)
    from pitchbot.field.geometry import mound_height
    from pitchbot.throwing.contact import check_contacts

    r = _default_throw()
    arm, q = r.arm, r.q
    frames = arm.link_frames(q)
    shoulder, elbow, tip = (frames[:, i, :3, 3] for i in (1, 2, 3))
    h = np.stack([arm.to_statcast(p)[:, 2] - mound_height(arm.to_statcast(p)[:, 0], arm.to_statcast(p)[:, 1])
                  for p in (elbow, tip)])
    ab = elbow - shoulder
    s = np.clip(np.sum((tip - shoulder) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    d = np.linalg.norm(tip - (shoulder + s[:, None] * ab), axis=1)
    c = check_contacts(arm, r.t, q)
    assert c.ground == pytest.approx(h.min(), abs=1e-12)
    assert c.ground_point == ("elbow", "tip")[int(np.argmin(h)) // h.shape[1]]
    assert c.ground_time == r.t[int(np.argmin(h)) % h.shape[1]]
    assert c.self_contact == pytest.approx(d.min(), abs=1e-12) and c.self_time == r.t[int(np.argmin(d))]
