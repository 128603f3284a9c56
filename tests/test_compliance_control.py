"""The controller and trigger for the compliant drive train: the wind-up feed-forward, the trigger aimed on
the nominal compliant model, and what they buy at 100 mph, zone 5 (docs/throw.md, "compliant drive train")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitchbot.arm import dynamics as dyn
from pitchbot.arm.design import Arm
from pitchbot.arm.params import ArmParams
from pitchbot.throwing import throw as th

RIGID = Arm.default()  # the shipped design: compliance table present, not enabled
COMPLIANT = RIGID.with_compliance(enabled=True)


@pytest.fixture(scope="module")
def plans():
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import plan

    return {name: plan(arm, batter=Batter.default(), target=5, speed_mph=100.0)
            for name, arm in (("rigid", RIGID), ("compliant", COMPLIANT))}


def _links_alone(p: ArmParams) -> ArmParams:
    # the links without the rotors and friction, built here from the parameters (not th.link_model)
    z = np.zeros(3)
    return ArmParams.make(a2=p.a2, a3=p.a3, mass=p.mass, com=p.com, inertia=p.inertia, rotor_inertia=z,
                          gear_ratio=p.gear_ratio, viscous=z, coulomb=z, gravity=p.gravity)


# ----------------------------------------------------------------------------- the wind-up feed-forward
def test_the_windup_reference_is_the_elastic_joints_motor_angle(plans):
    p = plans["compliant"]
    T = 1.0 / th.ControllerConfig().rate_hz
    k = np.asarray(COMPLIANT.compliance.stiffness)
    plain = th.reference_trajectory(COMPLIANT, p, T, 0.05)
    wound = th.reference_trajectory(COMPLIANT, p, T, 0.05, windup=k)
    # Spong (1987): B_l q̈ + n = k(θ − q), so the motor angle that puts the link on the plan is θ = q + τ_l/k,
    # τ_l the links' own inverse dynamics (the ball on while the plan holds it)
    t = np.arange(len(plain.q)) * T
    inside = t <= float(p.trajectory.duration)
    q, dq, ddq = p.trajectory(t[inside])
    tau = np.where(plain.held[inside, None],
                   dyn.inverse_dynamics(_links_alone(COMPLIANT.params(with_ball=True)), q, dq, ddq),
                   dyn.inverse_dynamics(_links_alone(COMPLIANT.params(with_ball=False)), q, dq, ddq))
    np.testing.assert_allclose(wound.q[inside] - plain.q[inside], tau / k, rtol=1e-10, atol=1e-14)
    # its rate against finite differences of the same samples (0.5 ms steps), where τ_l is smooth: away from
    # the quintics' knots (the jerk, hence τ̇_l, jumps there) and the release (the ball leaves)
    rate = np.gradient(tau / k, T, axis=0)
    kinks = np.concatenate([p.trajectory.breaks, [float(p.release.t)]])
    smooth = np.min(np.abs(t[inside, None] - kinks[None, :]), axis=1) > 1.5 * T
    err = np.abs((wound.dq[inside] - plain.dq[inside]) - rate)[smooth]
    assert err.max() < 1e-2 * np.abs(rate).max()
    # the wind-up is not negligible: the elbow's gearbox winds up by hundreds of µrad at release (τ_l/k)
    assert np.abs(wound.q - plain.q)[:, 2].max() > 2e-4
    # the feed-forward terms are untouched (they are the plan's inverse dynamics)
    np.testing.assert_array_equal(wound.tau_ff, plain.tau_ff)
    np.testing.assert_array_equal(wound.ddq, plain.ddq)


def test_an_infinitely_stiff_windup_is_the_plain_reference(plans):
    # the stiff limit k → ∞ of θ = q + τ_l/k is the rigid reference (identity)
    p = plans["compliant"]
    k = np.asarray(COMPLIANT.compliance.stiffness) * 1e9
    plain = th.reference_trajectory(COMPLIANT, p, 5e-4, 0.05)
    stiff = th.reference_trajectory(COMPLIANT, p, 5e-4, 0.05, windup=k)
    np.testing.assert_allclose(stiff.q, plain.q, rtol=0, atol=1e-11)
    np.testing.assert_allclose(stiff.dq, plain.dq, rtol=0, atol=1e-8)
    with pytest.raises(th.ThrowError, match="windup stiffness"):
        th.reference_trajectory(COMPLIANT, p, 5e-4, 0.05, windup=np.array([1.0, 0.0, 1.0]))


def test_the_rigid_design_keeps_its_controller_and_trigger(plans):
    p = plans["rigid"]
    # "design" resolves to off when the design's compliance is not enabled (configs.py)
    assert th.windup_stiffness(RIGID, th.ControllerConfig()) is None
    assert th.windup_stiffness(COMPLIANT, th.ControllerConfig()) is not None
    assert th.aim_release(p).compensate == th.release_plan(p, th.ReleaseConfig()).compensate
    a = th.throw(p).summary()
    b = th.throw(p, controller=th.ControllerConfig(windup=False), release=th.ReleaseConfig(aim="plan")).summary()
    assert a["plate_z_error_in"] == b["plate_z_error_in"] and a["plate_x_error_in"] == b["plate_x_error_in"]
    with pytest.raises(th.ThrowError, match="aim"):
        th.ReleaseConfig(aim="elsewhere")  # type: ignore[arg-type]
    with pytest.raises(th.ThrowError, match="windup"):
        th.ControllerConfig(windup="yes")  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- the crossover cap
def test_the_crossover_cap_lowers_only_the_joint_whose_motor_crossover_passes_its_mode():
    cfg = th.ControllerConfig()
    k, j_m, j_l = th.gearbox_inertias(COMPLIANT)
    f_0 = np.sqrt(k * (1.0 / j_m + 1.0 / j_l)) / (2.0 * np.pi)  # the two-inertia mode (closed form)
    crossover = 2.0 * cfg.damping * cfg.bandwidth_hz * (1.0 + j_l / j_m)  # at the nominal 20 Hz
    f_n = th.joint_bandwidths(COMPLIANT, cfg)
    below = crossover <= th.CROSSOVER_CAP * f_0
    np.testing.assert_array_equal(f_n[below], cfg.bandwidth_hz)
    # where it is capped, the motor's crossover lands on cap × f_0 exactly
    np.testing.assert_allclose(2.0 * cfg.damping * f_n[~below] * (1.0 + j_l / j_m)[~below],
                               th.CROSSOVER_CAP * f_0[~below], rtol=1e-12)
    # the shipped design: joint 3's link is 11× its motor (0.90 against 0.08 kg·m²) and is the one capped
    # with the M55 tubes bending, joints 2 and 3 are capped on their series springs (measured 8.0 and 5.6 Hz)
    assert list(below) == [True, False, False] and 7.0 < f_n[1] < 9.0 and 5.0 < f_n[2] < 6.5
    # the gains follow: K_P = ω_n², K_D = 2ζω_n per joint (Siciliano §8.5.2, as ControllerConfig.gains)
    law = th.control_law(COMPLIANT, cfg)
    np.testing.assert_allclose(law.kp, (2.0 * np.pi * f_n) ** 2, rtol=1e-12)
    np.testing.assert_allclose(law.kd, 2.0 * cfg.damping * 2.0 * np.pi * f_n, rtol=1e-12)
    # a rigid design, or the cap off, keeps every joint at the configured bandwidth
    np.testing.assert_array_equal(th.joint_bandwidths(RIGID, cfg), cfg.bandwidth_hz)
    np.testing.assert_array_equal(th.control_law(RIGID, cfg).kp, cfg.gains[0])
    np.testing.assert_array_equal(th.joint_bandwidths(COMPLIANT, th.ControllerConfig(crossover_cap=None)), 20.0)
    with pytest.raises(th.ThrowError, match="crossover_cap"):
        th.ControllerConfig(crossover_cap=-1.0)


# ----------------------------------------------------------------------------- what it buys
def test_with_compliance_the_default_throw_meets_the_rigid_accuracy(plans):
    rigid = th.throw(plans["rigid"]).summary()
    p = plans["compliant"]
    # the aim is calibrated on the nominal compliant model: on a plant with the nominal masses and friction it
    # removes the bias the motor encoders cannot see (measured −0.04 in aimed, −3.39 in unaimed, notch Q 0.7)
    nominal = th.PlantConfig(mass_error=0.0, friction_error=0.0)
    aimed = th.throw(p, plant=nominal).summary()
    unaimed = th.throw(p, plant=nominal, release=th.ReleaseConfig(aim="plan")).summary()
    assert abs(aimed["plate_error_in"]) < 0.3
    assert unaimed["plate_error_in"] > 1.2
    # on the default imperfect plant (5 % heavier, 20 % more friction) it cannot: measured +0.95 in against the
    # rigid throw's −0.36 in (the series-spring controller's joint 2 and 3 bandwidths are 8.0 and 5.6 Hz, so a
    # mass error moves the release more than on the rigid arm); the Monte Carlo's bias (+0.07 in) averages it over
    # the uncertainty file's draws
    default = th.throw(p).summary()
    assert math.hypot(default["plate_x_error_in"] - rigid["plate_x_error_in"],
                      default["plate_z_error_in"] - rigid["plate_z_error_in"]) < 2.2
    assert abs(default["plate_error_in"]) < 2.0


def test_the_compliant_monte_carlo_at_100_mph_zone_5(plans):
    # README: the default design with its electromagnet, the predicting trigger and the compliance on, in the
    # closed-loop Monte Carlo of the shipped uncertainty file (`pitchbot montecarlo --speed 100 --target 5
    # --engine closed_loop --n 2000 --design compliant.toml`, docs/throw.md), against the rigid plant's
    from pitchbot.analysis.montecarlo import run_monte_carlo
    from pitchbot.analysis.uncertainty import Uncertainty

    def run(name):
        s = run_monte_carlo(plans[name], Uncertainty.default(), 2000, seed=0, engine="closed_loop").summary()
        return math.hypot(s["sigma_x_in"], s["sigma_z_in"]), s["plate_z_bias_in"]

    sigma, bias = run("compliant")
    sigma_rigid, bias_rigid = run("rigid")
    # measured on the shipped design (joint 2 AM8074-0T + TP300 i = 7, the M55 tubes bending, notch Q 0.7): 0.87 in
    # (bias +0.07 in) compliant, 0.61 in (−0.06 in) rigid: within 0.35 in of the rigid scatter and 0.5 in of its
    # bias (with the notch of 0.3 it was 0.92 in, +0.44 in; before the re-sizing and the tubes, with the gearboxes
    # alone: 0.71 in, −0.24 in)
    assert abs(sigma - 0.87) < 0.02
    assert abs(sigma_rigid - 0.61) < 0.02
    assert sigma - sigma_rigid < 0.35
    assert abs(bias - bias_rigid) < 0.55 and abs(bias_rigid) < 0.2


def test_a_standard_modulus_tube_is_what_the_shipped_design_could_not_hold(plans):
    # README and docs/throw.md ("How stiff the tubes must be"): the shipped design bends its M55 tubes; with the
    # standard-modulus tube (127 GPa, Goodwinds' sheet) at the same walls the controller set on the gearboxes
    # loses two strikes in five, and the one set on the gearbox-and-tube series spring scatters 1.8× the
    # gearboxes' alone. Measured with the design's notch Q 0.7 (seeded, 1000 throws, 100 mph zone 5): gearbox-set
    # +13.36 in, σ_z 12.56 in, strike 0.606; series-set +0.17 in, σ_z 0.68 in, strike 1.000; gearboxes alone
    # +0.03 in, 0.37 in, 1.000. (With the notch of 0.3 the gearbox-set one lost the throw outright: the aimed
    # trigger's nominal throw landed short; series-set 0.99 in, gearboxes alone 0.44 in.)
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import plan

    c = COMPLIANT.compliance
    assert c is not None and c.link_modes and c.tubes[1] is not None

    def design(link_modes: bool) -> Arm:
        text = COMPLIANT.to_toml().replace(f"modulus = {c.tubes[1].modulus!r}", "modulus = 127000000000.0")  # type: ignore[union-attr]
        arm = Arm.from_toml_string(text)
        assert arm.compliance is not None and arm.compliance.tubes[1].modulus == 127e9  # type: ignore[union-attr]
        return arm.with_compliance(enabled=True, link_modes=link_modes)

    bent = th.PlantConfig(compliance=True, link_modes=True)
    series = plan(design(True), batter=Batter.default(), target=5, speed_mph=100.0)
    on = th.throw_batch(series, 1000, rng=1, plant=bent).summary()
    assert abs(on["plate_z_error_in_mean"] - 0.17) < 0.1 and abs(on["plate_z_error_in_std"] - 0.68) < 0.05
    assert on["strike_rate"] == 1.0
    gearbox_set = plan(design(False), batter=Batter.default(), target=5, speed_mph=100.0)
    lost = th.throw_batch(gearbox_set, 1000, rng=1, plant=bent).summary()
    assert abs(lost["plate_z_error_in_std"] - 12.56) < 0.5 and abs(lost["strike_rate"] - 0.606) < 0.02
    alone = th.throw_batch(gearbox_set, 1000, rng=1, plant=th.PlantConfig(compliance=True, link_modes=False)).summary()
    assert abs(alone["plate_z_error_in_mean"] - 0.03) < 0.1 and abs(alone["plate_z_error_in_std"] - 0.37) < 0.05
    assert alone["strike_rate"] == 1.0
    assert on["plate_z_error_in_std"] > 1.5 * alone["plate_z_error_in_std"]
