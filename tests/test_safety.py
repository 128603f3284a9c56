"""pitchbot.analysis.safety and throw(plan, fault=...): the ball and the arm after a fault, the keep-out zone."""

from __future__ import annotations

import itertools
import math
from functools import lru_cache

import numpy as np
import pytest
from scipy.spatial import Delaunay

from pitchbot.analysis import safety as sa
from pitchbot.arm.design import Arm
from pitchbot.ball import flight_kernels as fk
from pitchbot.ball.flight import flight_params
from pitchbot.field.batter import Batter
from pitchbot.throwing import faults as fl
from pitchbot.throwing.throw import throw


@lru_cache(maxsize=1)
def _plan():
    from pitchbot.planning.planner import plan

    return plan(Arm.default(), batter=Batter.default(), target="middle", speed_mph=90.0)


@lru_cache(maxsize=1)
def _nominal():
    return throw(_plan())


def _rk4_landing(p0, v0, w, prm, h=1e-4):
    """An independent flight: fixed-step RK4 on the same drag/lift model to z = r, the ground
    crossing interpolated linearly within the last step (error O(h²·g) ≈ 1e-7 m)."""
    def f(s):
        return np.concatenate([s[3:], fk.acceleration(0.0, s[3:], w, prm)])

    s = np.concatenate([p0, v0])
    t = 0.0
    while True:
        k1 = f(s)
        k2 = f(s + 0.5 * h * k1)
        k3 = f(s + 0.5 * h * k2)
        k4 = f(s + h * k3)
        s1 = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if s1[2] <= prm.radius:
            a = (s[2] - prm.radius) / (s[2] - s1[2])
            return s + a * (s1 - s), t + a * h
        s, t = s1, t + h


def test_a_release_20_ms_late_lands_where_an_independent_flight_says():
    r = _nominal()
    fr = throw(_plan(), fault=fl.Fault("release_late", shift=0.02))
    arm = r.arm
    b = fr.ball
    assert b is not None
    assert b.t_separation == pytest.approx(r.release.t + 0.02, abs=1e-12)
    # the ball's state from the joint state it left from, by the arm's own kinematics
    # (the plan's spin source is the end effector: no spin device in the default design)
    assert _plan().request.get("spin", "end effector") == "end effector"
    p0 = arm.to_statcast(arm.forward_kinematics(b.q))
    v0 = arm.vector_to_statcast(arm.tip_velocity(b.q, b.dq))
    w = arm.vector_to_statcast(arm.jacobian(b.q)[3:] @ b.dq)
    np.testing.assert_allclose(b.position, p0, atol=1e-12)
    np.testing.assert_allclose(b.velocity, v0, atol=1e-9)
    land, tl = _rk4_landing(p0, v0, w, flight_params(r.ball, r.env))
    np.testing.assert_allclose(b.landing, land[:3], atol=1e-3)  # 1 mm
    assert b.landing_speed == pytest.approx(float(np.linalg.norm(land[3:])), abs=1e-3)
    assert b.flight_time == pytest.approx(tl, abs=1e-5)
    # and it matters: 20 ms late the ball is thrown into the ground in front of the mound
    assert b.landing[1] > 5.0 and r.flight.front is not None


@lru_cache(maxsize=1)
def _sample():
    faults = (sa.sweep_faults(_plan(), step=0.1, kinds=("sto", "ss1", "supply_loss"))
              + [fl.Fault("release_late", shift=0.02), fl.Fault("release_early", shift=0.02),
                 fl.Fault("release_never")])
    return throw(_plan(), fault=faults)


def test_the_keep_out_zone_contains_every_sampled_ball_path_and_arm_sweep():
    results = _sample()
    zone = sa.keep_out_zone(results, margin=0.3)
    # an independent containment test: Delaunay triangulations of the zone's polygons (SciPy)
    arm_tri, ball_tri = Delaunay(zone.arm_polygon), Delaunay(zone.ball_polygon)
    n_ball = 0
    for r in results:
        pts = r.sweep.reshape(-1, 3)
        assert np.all(zone.contains_arm(pts))
        assert np.all(arm_tri.find_simplex(pts[:, :2]) >= 0) and np.all(pts[:, 2] <= zone.arm_top)
        if r.ball is not None:
            n_ball += 1
            assert np.all(zone.contains_ball(r.ball.path))
            assert np.all(ball_tri.find_simplex(r.ball.path[:, :2]) >= 0)
    assert n_ball >= 5
    # not everything is inside: a point 100 m beside the plate is not, nor one above the zone
    assert not zone.contains(np.array([100.0, 0.0, 1.0]))
    assert not zone.contains(np.array([0.0, 10.0, max(zone.arm_top, zone.ball_top) + 1.0]))


def test_faults_report_travel_impacts_rest_and_the_ball():
    results = {r.fault.label(): r for r in _sample()}
    arm = Arm.default()
    s = arm.safety
    for r in results.values():
        assert r.travel_past_limit.shape == (3,) and np.all(r.travel_past_limit >= 0)
        # every impact energy is the work the absorber took, within what the arm had to give:
        # the arm's kinetic energy peaks at 3.07 kJ in this throw (dynamics.kinetic_energy of the record,
        # joint 2's AM8074-0T + TP300 i = 7)
        for i in r.impacts:
            assert 0 <= i.energy < 3070.0
    # an STO after the release with the brakes (SBC): the brakes take the energy the stops do not
    late = [r for r in results.values() if r.fault.kind == "sto" and r.fault.t > 0.19]
    assert late and all(np.all(r.brake_work <= 0.0) for r in late)
    assert all(r.trip == "safe torque off" for r in late)
    ss1 = [r for r in results.values() if r.fault.kind == "ss1"]
    assert all(r.at_rest and r.time_to_rest <= s.max_time_to_rest for r in ss1)
    never = results["release_never"]
    assert never.ball is None


def test_stopping_data_categories_and_speeds():
    rows = sa.stopping_data(Arm.default(), horizon=1.5)
    assert len(rows) == 2 * 3 * len(sa.SPEED_FRACTIONS)
    for cat in (0, 1):
        for j in (1, 2, 3):
            rs = sorted((r for r in rows if r.category == cat and r.joint == j), key=lambda r: r.speed)
            angles = [r.angle for r in rs]
            # faster starts need more angle to stop (monotone; ∝ speed² at constant torque)
            assert all(a < b for a, b in itertools.pairwise(angles))
    # category 1 stops on the drives first, at their peak torque: 2–7× the brakes' on each joint
    # (design file: 74/36.7, 355/50.8, 37.8/10.2 N·m at the motor), so in less angle
    for j in (1, 2, 3):
        c0 = next(r for r in rows if r.category == 0 and r.joint == j and r.fraction == 1.0)
        c1 = next(r for r in rows if r.category == 1 and r.joint == j and r.fraction == 1.0)
        assert c1.angle < c0.angle
        assert math.isfinite(c1.time)
    # the figures docs/safety.md's stopping table quotes (joint 2 from 26.7 rad/s), pinned as measured
    # ('python tools/safety_figures.py --only stops' prints them to 2-3 digits; 6.9285 rad, 0.5306 s,
    # 1.0500 rad, 0.0817 s from analysis.safety.stopping_data itself), the default design with the spin
    # device on link 3 and joint 2's AM8074-0T + TP300 i = 7 (its brake 7 × 50.8 = 356 N·m at the joint,
    # 508 N·m at the earlier i = 10, where this stop took 5.53 rad and 0.410 s). The category 0 angle is
    # above the issue's estimate (4.9 rad at a constant 500 N·m from 25 rad/s): joint 3's brake holds it,
    # so joint 2's brake stops links 2 and 3 as one body, B22 = 7.79 kg·m² at the pose (6.00 kg·m² if
    # joint 3 were free to turn)
    j2 = {r.category: r for r in rows if r.joint == 2 and abs(r.fraction - 2 / 3) < 1e-9}
    assert j2[0].angle == pytest.approx(6.929, abs=0.005) and j2[0].time == pytest.approx(0.531, abs=0.001)
    assert j2[1].angle == pytest.approx(1.050, abs=0.005) and j2[1].time == pytest.approx(0.082, abs=0.001)
    # joint 1 (vertical axis: no gravity, and its inertia does not change while it turns alone) stops
    # on its brake at a constant deceleration after the brake's engage time d: the angle is then
    # ω0·d + ω0·(t − d)/2 (kinematics), less the little friction takes during d. The figures the
    # table quotes, measured with the TP300 on joint 1 (its motor-side inertia reflects 0.70 kg·m²), pinned
    d = Arm.default().safety.brake_delay[0]
    j1 = next(r for r in rows if r.joint == 1 and r.category == 0 and r.fraction == 1.0)
    assert j1.angle == pytest.approx(j1.speed * (d + (j1.time - d) / 2), rel=0.03)
    assert j1.angle == pytest.approx(0.633, abs=0.005) and j1.time == pytest.approx(0.097, abs=0.001)


def test_safety_command_prints_stopping_data_and_the_zone_and_writes_the_plots(tmp_path, capsys):
    import json

    from pitchbot.cli import main

    plan_file = tmp_path / "plan.json"
    _plan().to_json(plan_file)
    code = main(["safety", "--plan", str(plan_file), "--step", "0.2", "-o", str(tmp_path / "out"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == (0 if out["passed"] else 1)
    assert len(out["stopping_data"]) == 18  # 3 joints × 2 categories × 3 speeds
    assert {c["name"] for c in out["checks"]} >= {"absorbers within rating", "at rest in time",
                                                  "ball speed at the nets", "hard stops outside the joint limits"}
    z = out["keep_out_zone"]
    assert z["y_min"] < z["y_max"] and z["arm_area_m2"] > 0
    for f in out["files"]:
        assert (tmp_path / "out" / f.split("/")[-1]).stat().st_size > 1000
    code = main(["safety", "--plan", str(plan_file), "--step", "0.2", "-o", str(tmp_path / "out")])
    text = capsys.readouterr().out
    assert "Stopping data" in text and "Keep-out zone" in text and ("PASSED" in text or "FAILED" in text)


def test_the_default_design_figures_docs_safety_md_quotes():
    # docs/safety.md quotes these measured figures of the 90 mph pitch to zone 5 ('pitchbot safety
    # --speed 90'; 'python tools/safety_figures.py --only 90' prints them), the default design with
    # the spin device on link 3 and joint 2's AM8074-0T + TP300 i = 7: pinned here, ± 8 J. Each impact is bounded by the arm's kinetic
    # energy when the fault strikes (dynamics.kinetic_energy of the recorded throw): the absorber
    # cannot take more than the arm had.
    from pitchbot.arm import dynamics as dyn

    r = _nominal()
    faults = [fl.Fault("encoder", t=0.2, joint=2), fl.Fault("sto", t=0.2), fl.Fault("supply_loss", t=0.2)]
    got = {f.kind: next(i for i in res.impacts if i.what == "joint 2 lower stop")
           for f, res in zip(faults, throw(_plan(), fault=faults))}
    k = round(0.2 / (r.t[1] - r.t[0]))
    ke = float(dyn.kinetic_energy(r.arm.dynamics_model(with_ball=False), r.q[k], r.dq[k]))
    for kind, (lo, hi) in {"encoder": (862, 878), "sto": (744, 760), "supply_loss": (936, 952)}.items():
        assert lo <= got[kind].energy <= hi, (kind, got[kind].energy)
        assert got[kind].energy < ke
        assert not got[kind].ok  # over the 600 J rating
    # SS1 at every instant of the sweep brakes on the drives: joint 2 never reaches a stop, but joint 3
    # (link 3 heavier by the device) reaches its lower stop after SS1 at 0.240 and 0.260 s, the first
    # over its 250 J rating (423 J and 125 J measured, pinned ± 8 J; 'tools/safety_figures.py --only 90'
    # counts the 2 impacts, the 'pitchbot safety --speed 90 --json' fault list gives each)
    ss1 = throw(_plan(), fault=sa.sweep_faults(_plan(), step=0.02, kinds=("ss1",)))
    hits = {round(res.fault.t, 3): i for res in ss1 for i in res.impacts if "stop" in i.what}
    assert {i.what for i in hits.values()} == {"joint 3 lower stop"}
    assert sorted(hits) == [0.24, 0.26]
    assert 415 <= hits[0.24].energy <= 431 and not hits[0.24].ok
    assert 117 <= hits[0.26].energy <= 133 and hits[0.26].ok


def test_verify_carries_the_safety_verdict():
    # a failed safety criterion fails the matrix and is printed with its note; none asked, none judged
    from pitchbot.analysis.verify import VerificationMatrix, VerifyOptions
    from pitchbot.report.analysis import format_matrix

    check = {"name": "absorbers within rating", "passed": False, "worst": 2514.0, "limit": 600.0, "unit": "J",
             "note": "worst: encoder (joint 2) at 0.220 s"}
    m = VerificationMatrix(rows=[], design="d", options=VerifyOptions(n=0, safety=True), uncertainty="u",
                           safety={"passed": False, "checks": [check], "speed_mph": 100.0, "zone": 5})
    assert not m.passed and m.to_dict()["safety"]["checks"][0]["worst"] == 2514.0
    text = format_matrix(m)
    assert "Safety at 100 mph, zone 5: FAIL absorbers within rating" in text and "VERDICT: FAIL" in text
    assert VerificationMatrix(rows=[], design="d", options=VerifyOptions(n=0), uncertainty="u").passed


def _chromium():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("pitchbot_test_chromium_safety",
                                                  Path(__file__).parent / "browser" / "chromium.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_3d_view_draws_the_keep_out_zone(tmp_path):
    # the zone reaches the page's data as given, and (with a browser) the page draws it as its own
    # layer: hiding that layer changes the picture seen from above
    from io import BytesIO

    from pitchbot.report.view import demo_throw, scene_data, write_view

    demo = demo_throw(Arm.default())
    zone = sa.keep_out_zone(_sample(), margin=0.3)
    data = scene_data(**demo.view_inputs(), keep_out=zone)
    np.testing.assert_allclose(data["keep_out"]["ball"], zone.ball_polygon, atol=1e-4)
    assert data["keep_out"]["arm_top"] == pytest.approx(zone.arm_top + 0.3)
    chromium = _chromium()
    if chromium.unavailable() is not None:
        pytest.skip(chromium.unavailable())
    import matplotlib.image

    path = write_view(tmp_path / "view.html", **demo.view_inputs(), camera="top", keep_out=zone)
    with chromium.browser() as b:
        pg, log = chromium.open_page(b, path.as_uri())
        assert log.errors == [] and "keep-out" in pg.evaluate("pitchbotView.layers")
        shot = [matplotlib.image.imread(BytesIO(pg.locator("#scene").screenshot()), format="png")[..., :3]]
        pg.evaluate("pitchbotView.show('keep-out', false)")
        shot.append(matplotlib.image.imread(BytesIO(pg.locator("#scene").screenshot()), format="png")[..., :3])
        pg.close()
    assert np.abs(shot[0] - shot[1]).max() > 0.05


def test_without_a_fault_the_tracking_law_reproduces_the_recorded_throw():
    # the drives' post-fault law (recorded reference + PD on the deviation) on a gripper that is
    # 0.1 ms late, i.e. on the throw itself: the arm follows the closed loop's record within 15 mrad
    # on every joint (measured 1-10 mrad: the current loop's lag and the separation step are left out)
    r = _nominal()
    fr = throw(_plan(), fault=fl.Fault("release_late", shift=1e-4, horizon=0.3))
    rec = np.stack([np.interp(fr.t, r.t, r.q[:, j]) for j in range(3)], axis=-1)
    dev = np.abs(fr.q - rec).max(axis=0)
    assert np.all(dev < 0.015), dev
    assert fr.impacts == [] and fr.trip == "not tripped"


def test_the_drives_trip_when_their_monitors_say():
    # the design file's monitors: an encoder fault is detected after encoder_detection (2 ms) unless
    # the following error (0.1 rad) trips first; a brake engaging at speed trips on the following error
    s = Arm.default().safety
    enc, brk = throw(_plan(), fault=[fl.Fault("encoder", t=0.15, joint=2), fl.Fault("brake", t=0.15, joint=2)])
    assert enc.trip == "encoder fault detected"
    assert enc.t_torque_off - 0.15 == pytest.approx(s.encoder_detection, abs=1.01e-4)  # one 0.1 ms step
    assert brk.trip == "following error"
    # the brake acts after its 12 ms engage time, and the error needs time to grow past 0.1 rad
    assert brk.t_torque_off > 0.15 + s.brake_delay[1]
    assert np.all(brk.tau_drive[brk.t >= brk.t_torque_off + 1e-3] == 0.0)  # STO after the trip


def test_the_package_exports_the_fault_for_throw():
    # the acceptance call: pitchbot.throw(plan, fault=pitchbot.Fault(...)) with the plan's ball leaving
    # before the fault (release at 0.226 s): its landing is the thrown pitch's (pitch as planned, no catcher)
    import pitchbot

    r = pitchbot.throw(_plan(), fault=pitchbot.Fault("sto", t=0.25))
    assert isinstance(r, fl.FaultResult) and r.trip == "safe torque off" and r.ball is not None
    nominal = _nominal()
    np.testing.assert_allclose(r.ball.position, nominal.release.position, atol=1e-9)
    assert r.ball.landing[1] < 0.0  # past the plate: nobody caught it


@lru_cache(maxsize=3)
def _plan_100(brake_scale: float):
    # the 100 mph pitch to zone 5 as 'pitchbot safety --speed 100 --target 5 --brake-scale K' plans it
    from pitchbot.planning.planner import plan

    arm = Arm.default() if brake_scale == 1.0 else sa.with_brakes_scaled(Arm.default(), brake_scale)
    return plan(arm, batter=Batter.default(), target=5, speed_mph=100.0)


def test_stronger_brakes_and_the_worst_fault_docs_safety_md_quotes():
    # docs/safety.md: the worst fault of 'pitchbot safety --speed 100 --target 5' on joint 2's lower
    # absorber is an encoder fault on joint 2 at 0.220 s, and 'pitchbot safety --speed 100 --target 5
    # --brake-scale 2' (or 3) is the "stronger brakes" fix. Here that fault on each brake scale, the
    # energies pinned as measured (± 8 J; 'python tools/safety_figures.py --only 100,brakes' prints
    # 2514 J and 1452 J as the worst of × 1 and × 2; the × 3 run's fault list, 'pitchbot safety --speed
    # 100 --target 5 --brake-scale 3 --json', gives 470 J), the default design with the spin device on
    # link 3 and joint 2's AM8074-0T + TP300 i = 7
    from pitchbot.arm import dynamics as dyn

    s = Arm.default().safety
    fault = fl.Fault("encoder", t=0.22, joint=2)
    base = _plan_100(1.0)
    nominal = throw(base)
    k = round(0.22 / (nominal.t[1] - nominal.t[0]))
    ke = float(dyn.kinetic_energy(nominal.arm.dynamics_model(with_ball=False), nominal.q[k], nominal.dq[k]))
    got = {}
    for scale in (1.0, 2.0, 3.0):
        p = _plan_100(scale)
        # identity: the planner does not read the brakes, so the scaled design plans the same motion
        np.testing.assert_array_equal(p.q, base.q)
        assert p.arm.safety.brake_torque == pytest.approx([scale * t for t in base.arm.safety.brake_torque])
        assert p.arm.safety.brake_delay == base.arm.safety.brake_delay
        r = throw(p, fault=fault)
        # the drive detects the frozen count after encoder_detection (2 ms; one 0.1 ms step of slack)
        assert r.trip == "encoder fault detected"
        assert r.t_torque_off == pytest.approx(0.22 + s.encoder_detection, abs=1.01e-4)
        got[scale] = {i.what: i for i in r.impacts if "stop" in i.what}
    one = got[1.0]["joint 2 lower stop"]
    assert 2506 <= one.energy <= 2522 and not one.ok and one.energy < ke  # the absorber took less than the arm had
    two = got[2.0]["joint 2 lower stop"]
    assert 0 < two.energy < one.energy  # more brake torque, less left for the stop
    assert 1444 <= two.energy <= 1460 and not two.ok  # still over the 600 J rating
    three = got[3.0]["joint 2 lower stop"]
    assert 462 <= three.energy <= 478 and three.ok  # this fault within the rating (not the × 3 sweep's worst)


def test_brake_scaling_refuses_what_it_cannot_do(tmp_path, capsys):
    # bad input names what is wrong: a scale that is not a positive number, a design with no brakes,
    # and a saved plan (its design is in the file: the scale would not reach it)
    import dataclasses

    from pitchbot.cli import main

    arm = Arm.default()
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="brake torque scale"):
            sa.with_brakes_scaled(arm, bad)
    with pytest.raises(ValueError, match=r"no \[safety\] table"):
        sa.with_brakes_scaled(dataclasses.replace(arm, safety=None), 2.0)
    plan_file = tmp_path / "plan.json"
    _plan().to_json(plan_file)
    assert main(["safety", "--plan", str(plan_file), "--brake-scale", "2"]) == 2
    assert "--brake-scale" in capsys.readouterr().err
