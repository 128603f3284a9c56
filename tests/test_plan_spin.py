"""The planner with a spin request: spin at release, the spin reached, the lift it gives, the device's load, refusals.

Expected values come from independent computations: the angular rows of the geometric
Jacobian and the forward kinematics' hand rotation (the ball's spin at release), scipy's
rotations (the device axis), Savant's own definitions applied to the planned release
(:func:`pitchbot.ball.statcast.savant_spin`, rate to 1 % and axis to 1°: the issue's
acceptance), a constant-lift estimate of Nathan's Magnus rise, and Newton–Euler for the
device's rigid body along the planned motion (finite differences of the forward kinematics).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pitchbot
from pitchbot.arm import spin_device as sd
from pitchbot.ball.statcast import savant_spin
from pitchbot.planning.planner import PLAN_FORMAT, Plan, PlanError, SpinInfeasible
from pitchbot.units import G0, IN, RPM

ARM = pitchbot.Arm.default()  # the default design carries the shipped device ([spin_device] of data/default_arm.toml)
BARE = ARM.replace(spin_device=None)
BATTER = pitchbot.Batter.default()


@pytest.fixture(scope="module")
def ff() -> Plan:
    # warm-started from a hand-spin plan at the same speed (a cold IPOPT start is slower under load)
    hand = pitchbot.plan(ARM, batter=BATTER, target=5, speed_mph=94.2)
    return pitchbot.plan(ARM, batter=BATTER, target=5, pitch="FF", warm_start=hand)


def _axis_by_rotations(dev: sd.SpinDevice, tilt: float, gyro: float) -> np.ndarray:
    """â: axis_zero turned by the tilt about throw_axis, then tipped by the gyro angle toward it."""
    d = np.array(dev.throw_axis) / np.linalg.norm(dev.throw_axis)
    a = Rotation.from_rotvec(tilt * d).apply(np.array(dev.axis_zero))
    k = np.cross(a, d)
    return Rotation.from_rotvec(gyro * k / np.linalg.norm(k)).apply(a)


def test_the_request_is_recorded_with_the_preset_filled_in(ff):
    r = ff.request
    # the FF preset of data/pitch_types.toml (right-handed): 94.2 mph, 2300 rpm, 211°, 0.90 active
    assert (r["pitch"], r["hand"], r["spin"]) == ("FF", "R", "device")
    assert (r["speed_mph"], r["spin_rpm"], r["spin_axis_deg"], r["spin_efficiency"]) == pytest.approx(
        (94.2, 2300.0, 211.0, 0.90))
    assert ff.spin["typical"]["pfx_z"] == pytest.approx(16.0)   # the preset's typical movement, beside the prediction


def test_ball_spin_at_release_is_hand_plus_device_from_the_jacobian(ff):
    r, s = ff.release, ff.spin_setting
    assert s is not None and ff.spin["source"] == "device"
    R0 = ARM.base_transform[:3, :3]
    hand = R0 @ (ARM.jacobian(r.q)[3:] @ r.dq)                       # angular rows of the geometric Jacobian
    R3 = R0 @ ARM.link_frames(r.q)[3, :3, :3]                         # frame 3 → Statcast, from the FK
    device = R3 @ (s.rate * _axis_by_rotations(ARM.spin_device, s.tilt, s.gyro))
    np.testing.assert_allclose(r.spin, hand + device, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ff.spin["hand"], hand, atol=1e-9)
    # the hand alone gives ~380 rpm of topspin (docs/spin.md): the device does the rest
    assert 300 < np.linalg.norm(hand) / RPM < 450 and np.linalg.norm(device) / RPM > 2000
    # a saved plan throws the same spin (plan.ball_spin is what the closed loop and Monte Carlo use)
    again = Plan.from_json(ff.to_json())
    np.testing.assert_allclose(again.ball_spin(r.q, r.dq), r.spin, atol=1e-9)


@pytest.mark.parametrize("ask", [{"pitch": "FF"}, {"pitch": "CU", "hand": "L", "speed_mph": 82.0},
                                 {"speed_mph": 90.0, "spin_rpm": 1800.0, "spin_axis_deg": 250.0, "spin_efficiency": 0.8},
                                 {"speed_mph": 90.0, "spin_rpm": 0.0, "spin_axis_deg": 180.0}],
                         ids=["FF", "CU-L-82mph", "1800rpm@250", "no-spin"])
def test_the_requested_spin_rate_and_axis_are_reached(ask, ff):
    p = ff if ask == {"pitch": "FF"} else pitchbot.plan(ARM, batter=BATTER, target=5, warm_start=ff, **ask)
    want = p.request
    rpm, axis, eff = (float(x) for x in savant_spin(p.release.spin, p.release.velocity))  # Savant's definitions
    assert rpm == pytest.approx(want["spin_rpm"], rel=0.01, abs=1.0)
    if want["spin_rpm"] > 0:
        assert abs((axis - want["spin_axis_deg"] + 180) % 360 - 180) < 1.0
        assert eff == pytest.approx(want["spin_efficiency"], abs=0.01)
        assert p.summary["release_spin_rate"] == pytest.approx(rpm) and p.summary["spin_axis"] == pytest.approx(axis)
    # and it is still the pitch asked for: on the target at the speed (the aim flew this spin)
    assert abs(p.summary["release_speed"] - want["speed_mph"]) < 0.05
    assert p.summary["zone"] == 5


def test_a_2300_rpm_four_seamer_rises_by_the_nathan_lift(ff):
    r = ff.release
    spun, none = ff.flight(), pitchbot.fly(r.position, r.velocity, np.zeros(3), ball=ff.ball, env=ff.env)
    rise = spun.plate_z - none.plate_z
    assert ff.sensitivities["spin_effect_in"][1] == pytest.approx(rise / IN)
    # constant-lift estimate Δz = ½·a_L·ẑ·l̂·t², a_L = K·Cl·v̄², K = ρA/(2m), Nathan's Cl = 1.120·S/(0.583 + 2.333·S)
    # with S = r·ω⊥/v̄ at the mean of the release and plate speeds; l̂ = ω⊥ × v̂ / |ω⊥| from the
    # release state. The spinning ball flies longer (Nathan's Cd grows with ω⊥): its extra fall
    # under gravity and its initial vz over the extra time are subtracted (closed form too).
    ball, env = ff.ball, ff.env
    v_hat = r.velocity / np.linalg.norm(r.velocity)
    w_perp = r.spin - (r.spin @ v_hat) * v_hat
    up = np.cross(w_perp, v_hat)[2] / np.linalg.norm(w_perp)
    vbar = 0.5 * (spun.release_speed + spun.plate_speed)
    S = ball.radius * np.linalg.norm(w_perp) / vbar
    cl = 1.120 * S / (0.583 + 2.333 * S)
    a_l = env.air_density * ball.area / (2 * ball.mass) * cl * vbar**2
    ts, tn = spun.flight_time, none.flight_time
    estimate = 0.5 * a_l * up * ts**2 - 0.5 * G0 * (ts**2 - tn**2) + r.velocity[2] * (ts - tn)
    assert rise == pytest.approx(estimate, rel=0.03)
    assert 0.85 < up < 0.88      # cos(211° − 180°) = 0.857 of the lift is vertical (Savant's axis)
    assert 15 * IN < rise < 20 * IN   # from 55 ft; compare the spinless pitch and the 383 rpm topspin one


def test_the_device_mass_changes_the_joint_torques_by_newton_euler(ff):
    # the wind-up (ball and device in the hand), off the release instant where the jerk jumps
    k = np.searchsorted(ff.t, np.linspace(0.05, ff.t_release - 0.01, 7))
    # the planned torques also carry the spinning parts' gyroscopic reaction (checked on its own below)
    diff = ff.tau[k] - BARE.inverse_dynamics(ff.q[k], ff.dq[k], ff.ddq[k], with_ball=True) \
        - sd.reaction_joint_torque(ARM, ff.q[k], ff.dq[k], ff.spin_setting)
    np.testing.assert_allclose(diff, _device_torques(ff, ff.t[k], ARM.spin_device), rtol=1e-4, atol=5e-3)
    assert np.max(np.abs(diff)) > 10.0   # 0.85 kg at the tip of a 94 mph throw is not negligible


def _device_torques(p: Plan, t: np.ndarray, dev: sd.SpinDevice, h: float = 1e-5) -> np.ndarray:
    """Joint torques of the device's rigid body along the plan: Jᵀ of Newton–Euler from FK differences."""
    traj = p.trajectory
    c = np.array(dev.com)
    inertia = np.diag(dev.inertia)
    out = []
    for ti in t:
        def frame(s: float) -> np.ndarray:
            return ARM.link_frames(traj(np.array([s]))[0][0])[3]

        def com(s: float) -> np.ndarray:
            f = frame(s)
            return f[:3, :3] @ c + f[:3, 3]

        def omega(s: float) -> np.ndarray:
            W = (frame(s + h)[:3, :3] - frame(s - h)[:3, :3]) / (2 * h) @ frame(s)[:3, :3].T
            return np.array([W[2, 1], W[0, 2], W[1, 0]])

        a = (com(ti + h) - 2 * com(ti) + com(ti - h)) / h**2
        w, alpha = omega(ti), (omega(ti + h) - omega(ti - h)) / (2 * h)
        R = frame(ti)[:3, :3]
        Iw = R @ inertia @ R.T
        force = dev.total_mass * (a + np.array([0.0, 0.0, G0]))
        moment = Iw @ alpha + np.cross(w, Iw @ w)
        q = traj(np.array([ti]))[0][0]
        Jv = np.empty((3, 3))
        for i in range(3):
            e = np.zeros(3)
            e[i] = 1e-6
            fp, fm = ARM.link_frames(q + e)[3], ARM.link_frames(q - e)[3]
            Jv[:, i] = (fp[:3, :3] @ c + fp[:3, 3] - fm[:3, :3] @ c - fm[:3, 3]) / 2e-6
        out.append(Jv.T @ force + ARM.jacobian(q)[3:].T @ moment)
    return np.array(out)


def test_a_spin_beyond_the_device_is_refused_naming_the_limit():
    small = ARM.with_spin_device(spin_max=3000 * RPM)
    with pytest.raises(SpinInfeasible, match=r"beyond the device's 3000 rpm \(\[spin_device\] spin_max\)\. Fix:"):
        pitchbot.plan(small, batter=BATTER, target=5, speed_mph=90.0, spin_rpm=4000.0, spin_axis_deg=180.0)
    # a design without a device: only the hand's own spin can be asked for
    with pytest.raises(SpinInfeasible, match=r"no spin device: the ball leaves with the hand's \d+ rpm.*Fix: add a "
                                             r"\[spin_device\] section"):
        pitchbot.plan(BARE, batter=BATTER, target=5, pitch="FF")


@pytest.mark.parametrize("ask, words", [
    ({"spin_rpm": 2000.0}, "needs spin_axis_deg"),
    ({"spin_rpm": -5.0, "spin_axis_deg": 180.0}, "spin_rpm must be >= 0"),
    ({"spin_rpm": 2000.0, "spin_axis_deg": 180.0, "spin_efficiency": 1.5}, "in [0, 1]"),
    ({"pitch": "KN"}, "use one of FF, SI"),
    ({"pitch": "FF", "hand": "S"}, "'R' or 'L'"),
    ({"spin": [0.0, 0.0, 0.0], "spin_rpm": 100.0, "spin_axis_deg": 0.0}, "not both"),
    ({"spin_axis_deg": 180.0}, "need spin_rpm"),
])
def test_bad_spin_requests_say_what_to_change(ask, words):
    ask = {"speed_mph": 90.0, **ask} if "pitch" not in ask else ask
    with pytest.raises(PlanError) as err:
        pitchbot.plan(ARM, batter=BATTER, target=5, **ask)
    assert words in str(err.value)
    assert not isinstance(err.value, SpinInfeasible)   # bad input, not beyond the device


def test_the_plan_file_records_the_spin_and_older_files_still_load(ff):
    d = json.loads(ff.to_json())
    assert d["format"] == PLAN_FORMAT == "pitchbot-plan/4"
    again = Plan.from_json(json.dumps(d))
    assert again.spin_setting == ff.spin_setting and again.spin["typical"] == ff.spin["typical"]
    # a /3 file (before the spin record): its spin came from the hand, as its request says
    d3 = {k: v for k, v in d.items() if k != "spin"}
    d3["format"] = "pitchbot-plan/3"
    d3["request"] = {**d3["request"], "spin": "end effector"}
    old = Plan.from_json(json.dumps(d3))
    assert old.spin == {"source": "hand"} and old.spin_setting is None
    r = old.release
    np.testing.assert_allclose(old.ball_spin(r.q, r.dq), sd.hand_angular_velocity(ARM, r.q, r.dq), atol=1e-12)
    assert not math.isnan(old.summary["release_spin_rate"])


def test_the_ff_figures_docs_spin_md_quotes(ff):
    # docs/spin.md "What the planner does with it" quotes these, as measured on this plan: keep them equal
    sp, (dx, dz) = ff.spin, ff.sensitivities["spin_effect_in"]
    assert abs(dz - 17.2) < 0.1 and abs(dx + 10.3) < 0.1
    assert abs(sp["device_rpm"] - 2618) < 5 and sp["device_limit_rpm"] == pytest.approx(3600)
    assert abs(math.degrees(sp["setting"]["tilt"]) - 27.7) < 0.1 and abs(math.degrees(sp["setting"]["gyro"]) - 22.4) < 0.1
    assert abs(sp["spin_up_s"] * 1000 - 22) < 0.5 and abs(sp["gimbal_s"] * 1000 - 48) < 0.5
    assert abs(max(sp["reaction_joint_torque_nm"]) - 0.12) < 0.005
    assert abs(ff.summary["pfx_x"] * 12 + 5.3) < 0.05 and abs(ff.summary["pfx_z"] * 12 - 10.8) < 0.05


def test_the_monte_carlo_draws_the_device_within_its_tolerance(ff):
    from pitchbot.analysis.montecarlo import device_tolerance, run_monte_carlo
    from pitchbot.analysis.uncertainty import Uncertainty

    dev, s, n = ARM.spin_device, ff.spin_setting, 20000
    drawn, drawn_inputs = device_tolerance(ARM, s, np.random.default_rng(3), n)
    q, dq = np.tile(ff.release.q, (n, 1)), np.tile(ff.release.dq, (n, 1))
    device = ff.ball_spin(q, dq, drawn) - sd.hand_angular_velocity(ARM, q, dq)
    # |ω_dev| = |s|: its scatter is the rate's, spin_rate_sd (1 %, [spin_device] of data/default_arm.toml), to sampling error
    assert np.std(np.linalg.norm(device, axis=1)) / abs(s.rate) == pytest.approx(dev.spin_rate_sd, rel=0.03)
    # the axis: a tilt error δθ about d̂ turns â by δθ·cos γ, a gyro error by δγ (module docstring's â(θ, γ)),
    # so the rms angle from the nominal axis is axis_sd·√(cos²γ + 1) for small errors
    a0 = ff.ball_spin(ff.release.q, ff.release.dq) - sd.hand_angular_velocity(ARM, ff.release.q, ff.release.dq)
    cos = device @ a0 / (np.linalg.norm(device, axis=1) * np.linalg.norm(a0))
    rms = np.sqrt(np.mean(np.arccos(np.clip(cos, -1, 1)) ** 2))
    assert rms == pytest.approx(dev.axis_sd * math.sqrt(math.cos(s.gyro) ** 2 + 1), rel=0.03)
    assert np.std(drawn_inputs["spin_device.tilt_error_deg"]) == pytest.approx(math.degrees(dev.axis_sd), rel=0.03)
    # and a Monte Carlo of the plan ranks them with the other inputs
    r = run_monte_carlo(ff, Uncertainty.default(), 200, seed=1, batter=BATTER)
    assert {"spin_device.rate_error_rpm", "spin_device.tilt_error_deg", "spin_device.gyro_error_deg"} <= set(r.inputs)
    assert np.std(r.inputs["spin_device.rate_error_rpm"]) == pytest.approx(s.rpm * dev.spin_rate_sd, rel=0.2)


def test_the_device_gives_the_gyro_part_the_way_it_needs_less_gyro_angle(ff):
    # Savant's active fraction leaves the gyro part's sign open (release_spin.device_setting): both
    # signs give the requested Savant figures; the plan's setting is the one with the smaller |γ|
    from pitchbot.ball.statcast import spin_vector

    r, req = ff.release, ff.request
    gyro = math.degrees(math.acos(req["spin_efficiency"]))
    options = [sd.setting_for(ARM, r.q, r.dq, spin_vector(req["spin_rpm"], req["spin_axis_deg"], r.velocity, g))
               for g in (gyro, -gyro)]
    assert abs(ff.spin_setting.gyro) == pytest.approx(min(abs(o.gyro) for o in options), abs=1e-9)
    assert abs(options[0].gyro - options[1].gyro) > 0.1   # the two really differ


def test_the_cli_plans_a_preset_with_the_device_and_refuses_it_without(tmp_path, capsys):
    from pitchbot.cli import main

    bare = tmp_path / "bare.toml"   # the default design without its [spin_device] section
    bare.write_text(BARE.to_toml(), encoding="utf-8")
    # without a device: the design cannot (exit 1, the "request cannot be met" code), with the fix named
    assert main(["plan", "--pitch", "FF", "--design", str(bare), "--no-plots", "-o", str(tmp_path)]) == 1
    assert "no spin device" in capsys.readouterr().err
    # --spin-device gives it the default design's device; explicit values win over the preset's (here
    # the speed); the request and the summary say so
    assert main(["plan", "--pitch", "FF", "--speed", "90", "--design", str(bare), "--spin-device", "--no-plots",
                 "--json", "-o", str(tmp_path)]) == 0
    s = json.loads(capsys.readouterr().out)["summary"]
    assert abs(s["release_speed"] - 90.0) < 0.05 and s["release_spin_rate"] == pytest.approx(2300, rel=0.01)
    saved = Plan.from_json((tmp_path / "plan.json").read_text(encoding="utf-8"))
    assert saved.request["pitch"] == "FF" and saved.request["speed_mph"] == 90.0 and saved.spin["source"] == "device"
    # the default design has the device: the flag is not needed, and says so; the plan is the same one
    # (the same design, so the same deterministic solve)
    assert main(["plan", "--pitch", "FF", "--speed", "90", "--spin-device", "--no-plots", "--json",
                 "-o", str(tmp_path)]) == 0
    out = capsys.readouterr()
    assert "--spin-device is not needed" in out.err and json.loads(out.out)["summary"] == s
    # a bad option value is bad input (exit 2) before any planning
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--spin-efficiency", "1.5"])
    assert exc.value.code == 2


def test_the_exported_release_trigger_carries_the_device_setting(ff):
    from pitchbot.throwing.export import release_trigger

    got, s = release_trigger(ff)["spin_device"], ff.spin_setting
    # the plan's own setting, in the export's units (rpm, degrees): the controller sets it before the motion
    assert got["rate_rpm"] == pytest.approx(s.rate / RPM) and got["tilt_deg"] == pytest.approx(math.degrees(s.tilt))
    assert got["gyro_deg"] == pytest.approx(math.degrees(s.gyro)) and got["spin_up_s"] == ff.spin["spin_up_s"]
    hand = pitchbot.plan(ARM, batter=BATTER, target=5, speed_mph=90.0, warm_start=ff)
    assert release_trigger(hand)["spin_device"] is None


def test_a_re_aimed_plan_asks_for_the_same_spin(ff):
    # what the run-to-run aim correction re-plans with (learning/simulate.py): the recorded request
    assert ff.spin_arguments() == {"spin_rpm": 2300.0, "spin_axis_deg": 211.0, "spin_efficiency": 0.9}
    moved = pitchbot.plan(ARM, batter=BATTER, target=(0.05, 0.75), speed_mph=94.2, warm_start=ff,
                          **ff.spin_arguments())
    rpm, axis, _ = savant_spin(moved.release.spin, moved.release.velocity)
    assert float(rpm) == pytest.approx(2300.0, rel=0.01) and abs(float(axis) - 211.0) < 1.0


def test_a_sinker_to_the_far_corner_is_beyond_joint_1s_motor():
    # the pitch-type matrix's finding (pitchbot verify --pitch-types): the arm-side break of
    # a sinker (preset pfx_x −15 in) thrown to the zone's +x side at 90 mph needs the base joint to swing
    # the arm sideways harder than its motor allows; the refusal names joint 1 and the fix
    from pitchbot.planning.planner import PlanInfeasible

    with pytest.raises(PlanInfeasible) as err:
        pitchbot.plan(ARM, batter=BATTER, target=3, pitch="SI", speed_mph=90.0)
    assert (err.value.joint, err.value.limit) == (1, "motor torque") and err.value.required > err.value.available
    assert "gear ratio" in err.value.fix
    # docs/spin.md quotes it: 2.7 % over joint 1's 74.16 N·m peak at the motor (the TP300 at ratio 10)
    assert err.value.available == pytest.approx(ARM.torque_peak_motor[0], rel=1e-6)
    assert 1.02 < err.value.required / err.value.available < 1.035


def test_a_preset_speed_outside_the_requirement_says_which_speed_to_give():
    # the curveball preset's 79.3 mph (data/pitch_types.toml) is below requirement 3's 80 mph
    with pytest.raises(PlanError, match=r"the CU preset's typical 79\.3 mph is outside .* give speed_mph=80 "
                                        r"\(CLI: --speed 80\), or allow_outside_requirements=True"):
        pitchbot.plan(ARM, batter=BATTER, target=5, pitch="CU", hand="L")


def test_the_closed_loop_monte_carlo_draws_the_device_too(ff):
    from pitchbot.analysis.montecarlo import run_monte_carlo
    from pitchbot.analysis.uncertainty import Uncertainty

    dev = ARM.spin_device
    r = run_monte_carlo(ff, Uncertainty.default(), 40, seed=2, engine="closed_loop", batter=BATTER)
    # the drawn errors are the device's datasheet tolerance ([spin_device] of data/default_arm.toml: 1 %, 1°), to sampling error
    rate = r.inputs["spin_device.rate_error_rpm"]
    assert len(rate) == 40 and 0.5 < np.std(rate) / (ff.spin_setting.rpm * dev.spin_rate_sd) < 1.5
    assert 0.5 < np.std(r.inputs["spin_device.gyro_error_deg"]) / math.degrees(dev.axis_sd) < 1.5


# -- the spinning parts' reaction on the arm, and the device motor --------------------------------
def test_the_planned_torques_carry_the_spinning_parts_gyroscopic_reaction(ff):
    # H(t) = I·s·R₃(q(t))·â with I = I_ball − k·(J_rotor + J_wheel) in the hand and −k·(J_rotor + J_wheel)
    # after release (the wheel counter-rotates; the ball has left), from the design's raw figures; the arm
    # must supply dH/dt, at the joints J_Oᵀ·dH/dt (virtual work). dH/dt by central differences of H
    # along the planned motion (forward kinematics, not the Jacobian), away from the release instant.
    dev, s, traj = ARM.spin_device, ff.spin_setting, ff.trajectory
    rotating = dev.rotor_inertia + dev.wheel_inertia
    a = _axis_by_rotations(dev, s.tilt, s.gyro)
    h = 1e-6

    def H(t: float, inertia: float) -> np.ndarray:
        return inertia * s.rate * (ARM.link_frames(traj(np.array([t]))[0][0])[3, :3, :3] @ a)

    times = np.concatenate([np.linspace(0.05, ff.t_release - 0.01, 6), np.linspace(ff.t_release + 0.01, ff.t[-1] - 0.01, 4)])
    k = np.searchsorted(ff.t, times)
    held = ff.t[k] <= ff.t_release
    free = ARM.inverse_dynamics(ff.q[k], ff.dq[k], ff.ddq[k], with_ball=False)
    rigid = np.where(held[:, None], ARM.inverse_dynamics(ff.q[k], ff.dq[k], ff.ddq[k], with_ball=True), free)
    expected = []
    for ti, hi in zip(ff.t[k], held, strict=True):
        inertia = dev.ball_inertia - dev.gear_ratio * rotating if hi else -dev.gear_ratio * rotating
        dH = (H(ti + h, inertia) - H(ti - h, inertia)) / (2 * h)
        expected.append(ARM.jacobian(traj(np.array([ti]))[0][0])[3:].T @ dH)
    np.testing.assert_allclose(ff.tau[k] - rigid, np.array(expected), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ff.tau_motor, ARM.motor_torque(ff.tau, ff.dq), rtol=1e-12, atol=1e-9)
    # negligible against every joint's limit: docs/spin.md quotes 0.43 N·m at most (joint 1, the wheel alone
    # in the follow-through), under 1e-3 of each joint's peak at the joint (motor peak × gear ratio)
    reaction = ff.tau - np.where((ff.t <= ff.t_release)[:, None],
                                 ARM.inverse_dynamics(ff.q, ff.dq, ff.ddq, with_ball=True),
                                 ARM.inverse_dynamics(ff.q, ff.dq, ff.ddq, with_ball=False))
    peak = np.max(np.abs(reaction), axis=0)
    assert abs(peak.max() - 0.43) < 0.01
    assert np.all(peak < 1e-3 * ARM.torque_peak_motor * ARM.gear_ratio)


def test_the_reaction_moves_the_open_loop_pitch_by_about_a_tenth_of_an_inch(ff):
    # the plant (throwing/sim.py) does not carry the reaction: this bounds what that leaves out. Replay the
    # rigid-body torques open loop in the plant with and without the reaction taken off (the device pushing
    # back on motors that deliver only the rigid-body torque), no feedback to correct it, and fly both.
    from pitchbot.throwing import sim

    s, T, tr = ff.spin_setting, 2.5e-4, ff.t_release
    grid = np.arange(0.0, tr + 20 * T, T) + 0.5 * T   # zero-order hold at each interval's midpoint
    q, dq, ddq = ff.trajectory(grid)
    held = grid <= tr
    tau = np.where(held[:, None], ARM.inverse_dynamics(q, dq, ddq, with_ball=True),
                   ARM.inverse_dynamics(q, dq, ddq, with_ball=False))
    free = ARM.params(with_ball=False)
    drive = sim.Drive(held=sim.add_point_mass(free, ARM.payload.ball_mass), free=free, gear_ratio=ARM.gear_ratio,
                      efficiency=ARM.efficiency, torque_peak=np.full(3, np.inf), speed_max=np.full(3, np.inf),
                      joint_torque_input=True)
    q0, dq0, _ = ff.trajectory(np.array([0.0]))
    plate = []
    for applied in (tau, tau - sd.reaction_joint_torque(ARM, q, dq, s, with_ball=held)):
        qs, dqs, _, _ = sim.rk4_open_loop(drive, q0[0], dq0[0], applied, T, tr, substeps=1)
        f = pitchbot.fly(ARM.to_statcast(ARM.forward_kinematics(qs)), ARM.vector_to_statcast(ARM.tip_velocity(qs, dqs)),
                         ff.ball_spin(qs, dqs), ball=ff.ball, env=ff.env)
        plate.append(np.array([f.plate_x, f.plate_z]))
    moved = float(np.linalg.norm(plate[1] - plate[0]) / IN)
    assert 0.05 < moved < 0.2   # measured 0.12 in (docs/spin.md), against a ball 2.9 in across


def test_the_device_motor_stays_in_its_envelope_and_under_its_winding_limit(ff):
    from pitchbot.arm import drives

    m, dev, s = ff.spin["motor"], ARM.spin_device, ff.spin_setting
    train = dev.drive_train
    # the spin-up runs on the peak curve (ratio 1 there); holding the spin through the throw takes far less
    assert m["envelope_ratio"] == pytest.approx(1.0) and m["envelope_at"] == "spin-up" and m["motor"] == "premo_1C"
    assert m["hold_torque_peak_nm"] < 0.1 * train.torque_peak
    # the cycle: spin-up, the motion, spin-down (each to one step of its integration)
    assert m["cycle_s"] == pytest.approx(m["spin_up_s"] + ff.duty["pitch_duration_s"] + m["spin_down_s"], abs=3e-3)
    # the heat at the robot's sustained pitch rate (the joints'), below the device's own limit
    assert m["pitches_per_minute"] == pytest.approx(min(ff.duty["sustained_pitches_per_minute"],
                                                        m["sustained_pitches_per_minute"]))
    assert m["winding_peak_c"] < m["winding_max_c"] == train.thermal.winding_max_c
    # docs/spin.md quotes these, as measured on this plan
    assert abs(m["winding_peak_c"] - 49.9) < 1 and abs(m["pitches_per_minute"] - 32.1) < 0.5  # joint 2 AM8074-0T + TP300 i = 7
    assert abs(m["sustained_pitches_per_minute"] - 60 / m["cycle_s"]) < 0.5   # the device alone: back-to-back
    assert abs(m["hold_torque_peak_nm"] - 0.035) < 0.002
    # the winding figure is the two-node model's steady cycle: a time march of 3,000 pitches reaches it
    up, down = sd.spin_up(dev, abs(s.rate), dt=1e-3), sd.spin_down(dev, abs(s.rate), dt=1e-3)
    grid = np.arange(ff.t[0], ff.t[-1], 1e-3)
    hold = np.interp(grid, ff.t, np.abs(sd.hold_torque(ARM, ff.q, ff.dq, ff.ddq, s, with_ball=ff.t <= ff.t_release)))
    torque = np.concatenate([up.motor_torque[:-1], hold, down.motor_torque[:-1]])
    speed = np.concatenate([up.motor_speed[:-1], np.full(grid.size, dev.gear_ratio * abs(s.rate)), down.motor_speed[:-1]])
    _, peaks = drives.campaign_temperature(train.motor, train.thermal, torque, speed, 1e-3,
                                           np.arange(3000) * 60 / m["pitches_per_minute"])
    assert peaks[-1] == pytest.approx(m["winding_peak_c"], abs=0.05)
    # and the plan's report says it
    from pitchbot.report.text import plan_report

    assert "spin device motor (premo_1C): peak 1.00× its envelope (spin-up)" in plan_report(ff, ARM)
    assert f"winding {m['winding_peak_c']:.0f} °C of 140 °C at {m['pitches_per_minute']:.1f} pitches/min" in plan_report(ff, ARM)


def test_a_device_motor_beyond_its_envelope_is_refused_naming_the_limit(ff):
    # a 5e-3 kg·m² wheel (400× the shipped one): holding the spin while the hand turns needs more than the
    # premo 1C's 1.40 N·m; its rigid mass is unchanged, so the arm's motion is the same
    heavy = ARM.with_spin_device(wheel_inertia=5e-3)
    with pytest.raises(SpinInfeasible, match=r"spin device's motor \(premo_1C\).*during the throw.*peak envelope.*Fix"):
        pitchbot.plan(heavy, batter=BATTER, target=5, pitch="FF", warm_start=ff,
                      options=pitchbot.PlanOptions(candidates=1))
