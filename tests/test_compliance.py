"""The compliant drive train: design figures, the elastic-joint plant (both engines), its limits and modes, MuJoCo."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pitchbot.arm import compliance as cp
from pitchbot.arm import dynamics as dyn
from pitchbot.arm.design import Arm
from pitchbot.arm.drive_train import catalog
from pitchbot.arm.params import ArmParams
from pitchbot.config import ConfigError
from pitchbot.planning.trajectory import PiecewiseQuintic
from pitchbot.throwing import sim
from pitchbot.throwing import throw as th
from pitchbot.units import ARCMIN, DEG

ARM = Arm.default()


class _Release:
    t = 0.3


class _Motion:
    """A forward swing inside every limit, the "release" at its fastest point, then rest: what
    :func:`pitchbot.throwing.throw.reference_trajectory` reads of a plan (trajectory, release.t)."""

    trajectory = PiecewiseQuintic.through(np.array([
        [[0.05, 2.0, 1.4], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        [[0.0, 0.7, 0.8], [-0.3, -9.0, -7.0], [0.0, 0.0, 0.0]],
        [[-0.05, -0.3, 0.2], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]]), [0.3, 0.35])
    release = _Release()


MOTION = _Motion()


# ----------------------------------------------------------------------------- the design's figures
def test_arcmin_is_a_sixtieth_of_a_degree():
    # definition: 1° = 60′
    assert pytest.approx(DEG, rel=1e-15) == 60 * ARCMIN


def test_design_takes_the_catalogue_gearboxes_and_estimates_only_joint_3():
    c = ARM.compliance
    assert c is not None and not c.enabled  # shipped off: the rigid plant stays the default
    # datasheet: Beckhoff AG2400 / alpha TP300 MF, torsional rigidity 700 N·m/arcmin at i = 10 (joint 1,
    # drive_catalog.toml [gearbox.tp300_i10]) and 900 N·m/arcmin at i = 7 (joint 2, [gearbox.tp300_i7]),
    # backlash 3 arcmin for both (default_arm.toml [motor.1], [motor.2])
    assert c.stiffness[:2] == pytest.approx((700.0 / ARCMIN, 900.0 / ARCMIN), rel=1e-12)
    assert c.backlash[:2] == pytest.approx((3 * ARCMIN, 3 * ARCMIN), rel=1e-12)
    assert c.stiffness[0] == catalog().gearboxes["tp300_i10"].stiffness
    assert c.stiffness[1] == catalog().gearboxes["tp300_i7"].stiffness
    # J_m = k_r²·(rotor + gearbox input): AM8062-0L 20 kg·cm² (Beckhoff AM8000 catalogue) + TP300 MF i = 10
    # 49.5 kg·cm² (AG2400 technical data), i = 10: 100 × 69.5e-4 = 0.695 kg·m², the figure joint 1's mode moves with
    _, j_m, _ = th.gearbox_inertias(ARM)
    assert j_m[0] == pytest.approx(100 * (20.0 + 49.5) * 1e-4, rel=1e-12)
    # joint 3 is no catalogue part: its figures are the file's, labelled as an estimate
    assert c.stiffness[2] == pytest.approx(53.0 / ARCMIN) and "ESTIMATE" in c.sources[2]
    assert Arm.from_toml_string(ARM.to_toml()) == ARM


def test_an_enabled_compliance_needs_every_joints_figures():
    text = ARM.to_toml().replace("enabled = false", "enabled = true")
    on = Arm.from_toml_string(text)
    assert on.compliance.enabled and Arm.from_toml_string(on.to_toml()) == on
    # the design's controller notches the gearbox modes once its compliance is enabled (the file's notch_q = 0.7:
    # with the crossover cap, wind-up and aim it scatters less than 0.3, docs/throw.md's controller table)
    assert on.compliance.notch_q == 0.7
    np.testing.assert_array_equal(th.control_law(on, th.ControllerConfig()).notch[:, 2], 0.7)
    assert th.control_law(ARM, th.ControllerConfig()).notch is None  # shipped: rigid, no notch
    assert th.control_law(on, th.ControllerConfig(notch_q=None)).notch is None
    # drop joint 3's figures (no catalogue gearbox to take them from), and with them the tubes after them
    cut = text.split("[compliance.3]")[0].replace("link_modes = true", "link_modes = false")
    with pytest.raises(ConfigError, match=r"compliance\.3\.stiffness_nm_per_arcmin.*missing"):
        Arm.from_toml_string(cut)
    # not enabled: the design loads, and asking the plant for compliance says what is missing
    off = Arm.from_toml_string(cut.replace("enabled = true", "enabled = false"))
    assert off.compliance.missing == [3]
    with pytest.raises(th.ThrowError, match=r"joint 3 has no gearbox stiffness"):
        th.is_compliant(off, th.PlantConfig(compliance=True))
    rigid = dataclasses.replace(ARM, compliance=None)
    with pytest.raises(th.ThrowError, match=r"\[compliance\]"):
        th.is_compliant(rigid, th.PlantConfig(compliance=True))
    assert not th.is_compliant(rigid, th.PlantConfig())
    with pytest.raises(th.ThrowError, match="compliance must be"):
        th.PlantConfig(compliance="yes")  # type: ignore[arg-type]


def test_the_gearbox_torque_has_a_dead_zone_of_the_backlash_and_never_pulls():
    k, c, b = np.full(3, 1e5), np.full(3, 10.0), np.full(3, 2e-3)
    # closed form of the dead zone (pitchbot.arm.compliance): inside |δ| ≤ β/2 nothing, beyond k(|δ| − β/2)
    delta = np.array([0.5e-3, 1.5e-3, -3e-3])
    np.testing.assert_allclose(sim.spring_torque(delta, np.zeros(3), k, c, b), [0.0, 1e5 * 0.5e-3, -1e5 * 2e-3])
    # leaving the contact fast: the damper would pull, the contact does not
    assert sim.spring_torque(np.array([1.1e-3]), np.array([-100.0]), k[:1], c[:1], b[:1])[0] == 0.0
    # no backlash: a plain spring-damper, pulls too
    assert sim.spring_torque(np.array([1e-3]), np.array([-100.0]), k[:1], c[:1], np.zeros(1))[0] == pytest.approx(
        1e5 * 1e-3 - 10.0 * 100.0)


# ----------------------------------------------------------------------------- the plant
def _setup(plant: th.PlantConfig, sensors: th.SensorConfig, controller: th.ControllerConfig, n: int = 1,
           rng: np.random.Generator | None = None):
    arm = ARM.with_compliance(enabled=True)
    ctrl = th.control_law(arm, controller)
    ref = th.reference_trajectory(arm, MOTION, ctrl.period, 0.1)
    drive = th.plant_drive(arm, plant, th.plant_factors(plant, n, rng))
    return drive, ctrl, th.sensor_model(arm, sensors, ctrl.period), ref


@pytest.mark.skipif(not sim.HAVE_NUMBA, reason="needs numba")
def test_compiled_compliant_loop_equals_numpy_loop():
    # the compiled loop against the vectorised numpy loop (different code, same maths; it guards the scalar
    # compliant RK4 step, which replaced one with stage arrays, bit-identical), with backlash, the links' modes,
    # the design's notch (Q = 0.7), one perturbed design per throw and a position trigger on the motor encoder;
    # exact sensors: one encoder count flipped by round-off (1e-10 rad) changes the throw by more than the
    # tolerance, in both engines.
    # The records are compared up to t = 0.4 s (past every separation), not after: once the throw is over joint 1
    # rattles in its backlash (measured, numba engine, throw 0: 10–25 entries/exits of the dead zone per 100
    # samples from 0.4 s, motor-torque steps up to 41.9 N·m; none of it with PlantConfig(backlash=False)), and
    # each contact crossed a round-off earlier or later amplifies the engines' 1e-15–1e-14 N·m differences (e.g.
    # the notch's coefficients are one formula in another order): chaos in the dead zone, not an engine
    # difference. Measured with the design's notch Q 0.7: 2.0e-11 N·m at 0.45 s, 4.3e-9 N·m by 0.75 s; before
    # 0.4 s they agree to 3.1e-11 N·m, and a 0.1 % wrong notch Q in one engine differs by 0.13 N·m there. (The
    # rattle counts and torque steps above, and 5e-11 → 1.7e-5 N·m from 0.45 to 0.75 s, were measured with Q 0.3.)
    drive, ctrl, sens, ref = _setup(th.PlantConfig(), th.SensorConfig.perfect(), th.ControllerConfig.perfect(),
                                    n=3, rng=np.random.default_rng(3))
    assert drive.spring is not None and np.ndim(drive.spring.motor_inertia) == 2
    np.testing.assert_array_equal(ctrl.notch[:, 2], ARM.compliance.notch_q)  # the design's Q
    q0, dq0 = np.tile(ref.q[0], (3, 1)), np.tile(ref.dq[0], (3, 1))
    q_c = MOTION.trajectory(np.array([0.29]))[0][0]
    trig = sim.Trigger(mode="position", delay=np.array([0.0, 1e-3, 2e-3]), joint=1, threshold=float(q_c[1]),
                       direction=-1.0, arm_time=0.2)
    kw = {"substeps": 2, "dq_limit": ARM.dq_max, "record": True, "trigger": trig}
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, None, engine="numba", **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, None, engine="numpy", **kw)
    np.testing.assert_allclose(a.t_separation, b.t_separation, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.q_release, b.q_release, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.dq_motor_release, b.dq_motor_release, rtol=0, atol=1e-7)
    before = a.t < 0.4
    assert np.all(a.t_separation < 0.4) and before.sum() == 800  # the window holds the whole throw
    np.testing.assert_allclose(a.record["q_motor"][before], b.record["q_motor"][before], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.record["tau_ref"][before], b.record["tau_ref"][before], rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.q_end, b.q_end, atol=1e-8)
    assert np.max(np.abs(a.dq_release - a.dq_motor_release)) > 1e-3


def _release(plant: th.PlantConfig, substeps: int) -> np.ndarray:
    drive, ctrl, sens, ref = _setup(plant, th.SensorConfig.perfect(), th.ControllerConfig.perfect())
    s = sim.simulate(drive, ctrl, sens, ref, ref.q[:1], ref.dq[:1], np.array([0.30013]), substeps=substeps,
                     dq_limit=ARM.dq_max)
    return ARM.tip_velocity(s.q_release[0], s.dq_release[0])


def test_a_very_stiff_backlash_free_compliant_plant_reproduces_the_rigid_plant():
    # Spong (1987): as k → ∞ the elastic-joint model tends to the rigid one with the rotor inertia
    # k_r²·I_m added to the diagonal only — pitchbot's armature-only rigid plant. Same controller,
    # same separation instant; RK4 steps fine enough for the stiffened modes (ω·dt ≈ 0.2). The
    # quasi-static deflection is O(τ/k); the ringing the sampled torque steps excite is
    # O(Δτ/√(kJ)): from 100× to 6400× the catalogue stiffness the difference must fall at least as
    # 1/√k (8×). Measured: 2.6e-4 → 1.7e-6 m/s on a 16.6 m/s tip.
    rigid = _release(th.PlantConfig.perfect(armature_only=True, compliance=False), 1)
    # the gearboxes alone (link_modes=False): the links' hinges have their own limit test below
    err = {s: np.linalg.norm(_release(th.PlantConfig.perfect(compliance=True, backlash=False, stiffness_scale=s,
                                                             link_modes=False),
                                      4 * int(math.sqrt(s))) - rigid) for s in (100.0, 6400.0)}
    speed = np.linalg.norm(rigid)
    assert err[6400.0] / speed < 1e-6
    assert err[100.0] / err[6400.0] > 8.0
    # and at the catalogue's stiffness the compliance is visible (the check above can fail)
    real = np.linalg.norm(_release(th.PlantConfig.perfect(compliance=True, backlash=False, link_modes=False), 4) - rigid)
    assert real > 5 * err[100.0]


def _free_vibration(x0: np.ndarray, k: np.ndarray, c: np.ndarray, params: ArmParams, duration: float, h: float
                    ) -> np.ndarray:
    """Unforced motion of the compliant arm from rest at x0 = (q, θ): state at steps of h."""
    drive = sim.compliant(sim.Drive(held=params, free=params, gear_ratio=params.gear_ratio, efficiency=np.ones(3),
                                    torque_peak=np.full(3, np.inf), speed_max=np.full(3, np.inf),
                                    joint_torque_input=True), k, c, np.zeros(3))
    n = round(duration / h)
    # held = free: the separation instant (mid-way) changes nothing
    _, _, x, _ = sim.rk4_open_loop(drive, x0, np.zeros(6), np.zeros((n, 3)), h, 0.5 * duration + 0.3 * h, substeps=1)
    return x


def _frequency(signal: np.ndarray, h: float) -> float:
    """Angular frequency [rad/s] from the upward zero crossings (linear interpolation between samples)."""
    i = np.nonzero((signal[:-1] < 0.0) & (signal[1:] >= 0.0))[0]
    t = (i + signal[i] / (signal[i] - signal[i + 1])) * h
    return float(2.0 * math.pi * (len(t) - 1) / (t[-1] - t[0]))


def _no_gravity_no_friction() -> ArmParams:
    p = ARM.params(with_ball=True)
    return ArmParams.make(a2=p.a2, a3=p.a3, mass=p.mass, com=p.com, inertia=p.inertia, rotor_inertia=p.rotor_inertia,
                          gear_ratio=p.gear_ratio, gravity=0.0)


def test_joint_1_rings_at_the_two_inertia_closed_form_and_decays_at_its_damping_ratio():
    # Closed form (Spong 1987; the two-mass oscillator): with gravity off, the base joint's link
    # inertia J_l = B_l,11(q2, q3) is constant while q2, q3 rest (B_l,12 = B_l,13 = 0 for this arm:
    # principal axes along the DH frames, asserted below), so J_m θ̈ = −kδ − cδ̇, J_l q̈ = kδ + cδ̇ give
    # δ̈ = −k(1/J_m + 1/J_l)δ − c(1/J_m + 1/J_l)δ̇: ω_n = √(k(1/J_m + 1/J_l)), J_m = k_r²·I_m the
    # reflected rotor; with c = 2ζ√(k·J_red) the ratio is ζ, ringing at ω_n√(1 − ζ²) and decaying
    # by exp(−2πζ/√(1 − ζ²)) per cycle.
    p = _no_gravity_no_friction()
    q = np.array([0.0, 0.8, 1.1])
    b = dyn.mass_matrix(sim.compliant(sim.Drive(held=p, free=p, gear_ratio=p.gear_ratio, efficiency=np.ones(3),
                                                torque_peak=np.ones(3), speed_max=np.ones(3)),
                                      np.ones(3), np.zeros(3), np.zeros(3)).held, q)
    assert abs(b[0, 1]) < 1e-12 * b[0, 0] and abs(b[0, 2]) < 1e-12 * b[0, 0]
    j_l, j_m = b[0, 0], p.gear_ratio[0] ** 2 * p.rotor_inertia[0]
    k = np.array(ARM.compliance.stiffness)
    wn = float(cp.natural_frequency(k[0], j_m, j_l))
    assert 2 * math.pi * 100 < wn < 2 * math.pi * 1000  # a gearbox mode of some hundred Hz
    h = 2 * math.pi / wn / 400  # 400 steps per period: RK4's phase error ~ (ωh)⁴/120 ≈ 5e-8
    x0 = np.concatenate([q, q + np.array([1e-5, 0.0, 0.0])])
    x = _free_vibration(x0, k, np.zeros(3), p, 30 * 2 * math.pi / wn, h)
    assert _frequency(x[:, 3] - x[:, 0], h) == pytest.approx(wn, rel=1e-5)
    zeta = 0.05
    c = np.array([float(cp.damping_coefficient(zeta, k[0], j_m, j_l)), 0.0, 0.0])
    x = _free_vibration(x0, k, c, p, 10 * 2 * math.pi / wn, h)
    d = x[:, 3] - x[:, 0]
    assert _frequency(d, h) == pytest.approx(wn * math.sqrt(1 - zeta ** 2), rel=1e-4)
    per = round(2 * math.pi / (wn * math.sqrt(1 - zeta ** 2)) / h)
    peaks = [np.max(np.abs(d[i * per:(i + 1) * per])) for i in range(1, 8)]
    assert np.mean(np.log(np.array(peaks[:-1]) / np.array(peaks[1:]))) == pytest.approx(
        2 * math.pi * zeta / math.sqrt(1 - zeta ** 2), rel=0.02)


@pytest.mark.parametrize("link_modes", [False, True])
def test_the_coupled_elbow_and_shoulder_modes_are_the_linearised_eigenfrequencies(link_modes):
    # Linearised about rest with gravity off: M ẍ + K x = 0 with M = diag(B_l(q0), J_m) in x = (q, θ)
    # and K = [[K_g, −K_g], [−K_g, K_g]], K_g = diag(k); its generalised eigenvalues ω² are the
    # modes (three at 0: the arm turning rigidly). Started along a mode's eigenvector the nonlinear
    # plant must ring at that ω alone. With the links' modes k is each gearbox in series with its
    # tube's root hinge (the shoulder and elbow modes drop from ~200–250 Hz to ~60–100 Hz).
    p = _no_gravity_no_friction()
    q = np.array([0.0, 0.8, 1.1])
    k = ARM.compliance.joint_stiffness(link_modes)
    link = sim.compliant(sim.Drive(held=p, free=p, gear_ratio=p.gear_ratio, efficiency=np.ones(3),
                                   torque_peak=np.ones(3), speed_max=np.ones(3)), k, np.zeros(3), np.zeros(3))
    m = np.zeros((6, 6))
    m[:3, :3] = dyn.mass_matrix(link.held, q)
    m[3:, 3:] = np.diag(link.spring.motor_inertia)
    kg = np.diag(k)
    kk = np.block([[kg, -kg], [-kg, kg]])
    w2, v = np.linalg.eig(np.linalg.solve(m, kk))
    order = np.argsort(w2.real)
    w2, v = w2.real[order], v.real[:, order]
    assert np.all(np.abs(w2[:3]) < 1e-6 * w2[-1])  # the three rigid-body modes
    checked = 0
    for i in (3, 4, 5):
        defl = np.abs(v[3:, i] - v[:3, i])
        if defl[0] > 0.5 * np.max(defl):  # joint 1's own mode: the other test's
            continue
        wn = math.sqrt(w2[i])
        h = 2 * math.pi / wn / 400
        x0 = np.concatenate([q, q]) + 1e-6 * v[:, i] / np.max(np.abs(v[:, i]))
        x = _free_vibration(x0, k, np.zeros(3), p, 12 * 2 * math.pi / wn, h)
        j = int(np.argmax(np.abs(v[3:, i] - v[:3, i])))  # the joint that deflects most in this mode
        assert _frequency(x[:, 3 + j] - x[:, j], h) == pytest.approx(wn, rel=1e-4)
        checked += 1
    assert checked == 2  # the shoulder's and the elbow's coupled modes


# ----------------------------------------------------------------------------- MuJoCo
@pytest.fixture(scope="module")
def pitch_plan():
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import plan

    return plan(ARM, batter=Batter.default(), target="middle", speed_mph=90.0)


@pytest.fixture(scope="module")
def compliant_comparison(pitch_plan):
    pytest.importorskip("mujoco")
    from pitchbot.throwing import mujoco_check as mjcf

    return mjcf.compare_compliant(pitch_plan)


def test_mujoco_agrees_with_pitchbots_compliant_plant_on_the_same_torques(compliant_comparison):
    # the gearboxes alone (compare_compliant's default link_modes=False), backlash-free
    c = compliant_comparison
    # MuJoCo (rotor + spring hinges, an independent engine) and pitchbot's compliant plant replay the same
    # motor torques. Tolerances: those of the rigid comparison (tests/test_mujoco.py), whose residual is
    # MuJoCo's soft weld of the ball (its time constant 2·dt lets the ball lag the tip by ~3e-5 of its
    # speed); measured here 1.1e-6 and 0.015 in (TP300 on joint 1)
    assert c["tip_velocity_rel_diff"] < 3e-6
    assert c["plate_diff_in"] < 0.03
    assert c["q_end_diff_rad"] < 1e-5
    # the check is sensitive: the compliance itself moves the plate far more than the engines disagree
    assert c["rigid_plate_diff_in"] > 10 * c["plate_diff_in"]
    assert c["elastic_tip_speed_mps"] > 0.01
    assert c["release_speed_mph"] > 80.0


# ----------------------------------------------------------------------------- the notch
def test_notch_passes_dc_and_removes_its_centre_frequency():
    # closed form of the biquad (Bristow-Johnson's notch): H(z = 1) = 1, H(e^{jω₀}) = 0
    fs, f0, q = 2000.0, np.array([210.0, 260.0, 400.0]), 1.0
    c = sim.notch_coefficients(f0, q, fs)

    def gain(f: np.ndarray) -> np.ndarray:
        z = np.exp(-2j * np.pi * f / fs)
        return np.abs((c[:, 0] + c[:, 1] * z + c[:, 2] * z * z) / (1.0 + c[:, 3] * z + c[:, 4] * z * z))

    np.testing.assert_allclose(gain(np.zeros(3)), 1.0, rtol=1e-12)
    np.testing.assert_allclose(gain(f0), 0.0, atol=1e-12)
    # an all-pass minus a band-pass: it never amplifies (|H| ≤ 1 on a frequency grid up to Nyquist)
    g = np.array([gain(np.full(3, f)) for f in np.linspace(0.0, fs / 2, 401)])
    assert np.all(g <= 1.0 + 1e-12)
    assert np.all(g[-1] > 0.999)  # and passes Nyquist
    with pytest.raises(ValueError, match="notch frequencies"):
        sim.notch_coefficients(np.array([1500.0, 200.0, 200.0]), q, fs)


@pytest.mark.skipif(not sim.HAVE_NUMBA, reason="needs numba")
def test_compiled_notch_equals_numpy_notch():
    # the scheduled notch in the compiled loop against the numpy loop (backlash-free: with backlash the
    # impacts after the release amplify round-off in both engines alike)
    drive, ctrl, sens, ref = _setup(th.PlantConfig(backlash=False), th.SensorConfig(), th.ControllerConfig(notch_q=1.0),
                                    n=3, rng=np.random.default_rng(5))
    assert ctrl.notch is not None
    q0, dq0 = np.tile(ref.q[0], (3, 1)), np.tile(ref.dq[0], (3, 1))
    ts = np.array([0.3, 0.301, 0.299])
    kw = {"substeps": 1, "dq_limit": ARM.dq_max, "record": True}
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numba", **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numpy", **kw)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.record["tau_ref"], b.record["tau_ref"], rtol=0, atol=1e-6)
    # and the notch acts: without it the same throw differs
    plain = sim.simulate(drive, dataclasses.replace(ctrl, notch=None), sens, ref, q0, dq0, ts, **kw)
    assert np.max(np.abs(plain.record["tau_ref"] - a.record["tau_ref"])) > 1e-3


@pytest.mark.skipif(not sim.HAVE_NUMBA, reason="needs numba")
def test_compiled_compliant_loop_with_sensor_noise_equals_numpy_loop():
    # encoder noise on the motor encoders of the compliant plant: the compiled loop against the numpy loop (the
    # independent implementation, drawing sample by sample) on one seed, to test_compiled_notch_equals_numpy_notch's
    # tolerances (backlash-free for the same reason)
    drive, ctrl, sens, ref = _setup(th.PlantConfig(backlash=False), th.SensorConfig(noise_counts=1.0),
                                    th.ControllerConfig(), n=3, rng=np.random.default_rng(5))
    assert drive.spring is not None and sens.noise_counts == 1.0
    q0, dq0 = np.tile(ref.q[0], (3, 1)), np.tile(ref.dq[0], (3, 1))
    ts = np.array([0.3, 0.301, 0.299])
    kw = {"substeps": 1, "dq_limit": ARM.dq_max, "record": True}
    rng_a, rng_b = np.random.default_rng(21), np.random.default_rng(21)
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numba", rng=rng_a, **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numpy", rng=rng_b, **kw)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.dq_motor_release, b.dq_motor_release, rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.record["q_meas"], b.record["q_meas"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.record["tau_ref"], b.record["tau_ref"], rtol=0, atol=1e-6)
    assert rng_a.standard_normal() == rng_b.standard_normal()  # the same number of draws
    # and the noise acts: the same throw without it differs by far more
    quiet = sim.simulate(drive, ctrl, dataclasses.replace(sens, noise_counts=0.0), ref, q0, dq0, ts, **kw)
    assert np.max(np.abs(quiet.record["tau_ref"] - a.record["tau_ref"])) > 1e-2


def test_the_throw_reports_the_elastic_tip_velocity(pitch_plan):
    # identity: the separation record's elastic velocity is J(q)(q̇ − θ̇) from the simulation's link and
    # motor states; zero on a rigid plant
    arm = ARM.with_compliance(enabled=True)
    p = dataclasses.replace(pitch_plan, design_toml=arm.to_toml())
    assert p.arm.compliance.enabled
    r = th.throw(p)
    s = r.sim
    want = arm.vector_to_statcast(arm.tip_velocity(s.q_release[0], s.dq_release[0])
                                  - arm.tip_velocity(s.q_release[0], s.dq_motor_release[0]))
    np.testing.assert_allclose(r.separation.elastic_velocity, want, rtol=1e-12, atol=1e-12)
    assert np.linalg.norm(want) > 0.05  # the gearboxes ring at release (docs/throw.md: 0.7–1.4 m/s)
    rigid = th.throw(pitch_plan)
    np.testing.assert_array_equal(rigid.separation.elastic_velocity, 0.0)


# ----------------------------------------------------------------------------- the links' bending modes
def _fe_cantilever(ei: float, length: float, beam_mass: float, tip_mass: float, n: int = 40) -> float:
    """First angular frequency [rad/s] of a clamped–free Euler–Bernoulli beam with an end mass, by
    finite elements (cubic Hermite elements, consistent mass matrix: Przemieniecki, Theory of Matrix
    Structural Analysis, 1968, ch. 5 and 11): an independent reference for the lumped hinge."""
    el, mu = length / n, beam_mass / length
    ke = ei / el ** 3 * np.array([[12, 6 * el, -12, 6 * el], [6 * el, 4 * el ** 2, -6 * el, 2 * el ** 2],
                                  [-12, -6 * el, 12, -6 * el], [6 * el, 2 * el ** 2, -6 * el, 4 * el ** 2]])
    me = mu * el / 420 * np.array([[156, 22 * el, 54, -13 * el], [22 * el, 4 * el ** 2, 13 * el, -3 * el ** 2],
                                   [54, 13 * el, 156, -22 * el], [-13 * el, -3 * el ** 2, -22 * el, 4 * el ** 2]])
    size = 2 * (n + 1)
    kk, mm = np.zeros((size, size)), np.zeros((size, size))
    for e in range(n):
        sl = slice(2 * e, 2 * e + 4)
        kk[sl, sl] += ke
        mm[sl, sl] += me
    mm[-2, -2] += tip_mass
    kk, mm = kk[2:, 2:], mm[2:, 2:]  # clamped: the root's deflection and slope are zero
    w2 = np.linalg.eigvals(np.linalg.solve(mm, kk)).real
    return float(math.sqrt(np.min(w2[w2 > 0])))


def test_the_design_gives_links_2_and_3_tubes_and_their_hinges_are_3ei_over_l():
    c = ARM.compliance
    # the shipped design bends its M55 tubes (the standard-modulus tube does not hold the throw: test_compliance_tubes)
    assert c.link_modes and c.tubes[0] is None and c.hinge[0] == math.inf  # the turret does not bend
    # by hand: the file's 80 × 2 mm and 50 × 1.5 mm tubes, E = 300 GPa (M55 unidirectional, A Composites' sheet),
    # I = π/64·(D⁴ − d⁴), k_h = 3EI/L over the DH lengths a2 = 0.65 m, a3 = 0.75 m
    i2 = math.pi / 64 * (0.08 ** 4 - 0.076 ** 4)
    i3 = math.pi / 64 * (0.05 ** 4 - 0.047 ** 4)
    assert c.hinge[1] == pytest.approx(3 * 300e9 * i2 / 0.65, rel=1e-12)
    assert c.hinge[2] == pytest.approx(3 * 300e9 * i3 / 0.75, rel=1e-12)
    assert "ESTIMATE" in c.tubes[1].source and "M55" in c.tubes[2].source
    # springs in series through a massless node: 1/k = 1/k_g + 1/k_h
    k = c.joint_stiffness(True)
    np.testing.assert_allclose(1 / k[1:], 1 / np.array(c.stiffness[1:]) + 1 / np.array(c.hinge[1:]), rtol=1e-12)
    assert k[0] == c.stiffness[0]
    np.testing.assert_array_equal(c.joint_stiffness(False), c.stiffness)
    # the clamped links (motors held) ring at √(k/J_l): measured 41.2 and 39.6 Hz, inside the issue's "roughly
    # 27–55 Hz" (the standard-modulus tube gave 27–29 Hz)
    _, _, j_l = th.gearbox_inertias(ARM)
    f = np.sqrt(k[1:] / j_l[1:]) / (2 * math.pi)
    assert np.all((f > 35) & (f < 45))


@pytest.mark.parametrize("tip_mass", [1e4, 4.0, 0.0])
def test_the_hinged_link_rings_at_the_tube_cantilevers_frequency(tip_mass):
    # Closed forms: the root-hinged rigid link ω_h² = k_h/(M L² + m L²/3), k_h = 3EI/L, against the
    # clamped–free beam with an end mass (finite elements, _fe_cantilever) and Rayleigh's
    # ω² = 3EI/(L³(M + 33m/140)) (Blevins 1979, Table 8-8). For a heavy tip the three agree (the
    # tip-load stiffness is exact); the hinge misses the tube's own mass distribution by at most
    # √((M + 33m/140)/(M + m/3)): 15 % for a bare tube (λ₁ = 1.87510: ω = 3.516√(EI/(mL³)), Blevins Table 8-1).
    tube = cp.Tube(outer_diameter=0.05, wall=0.0015, modulus=127e9)
    length, m = 0.75, 0.26
    ei = tube.flexural_rigidity
    w_h = math.sqrt(cp.hinge_stiffness(tube, length) / (tip_mass * length ** 2 + m * length ** 2 / 3))
    w_fe = _fe_cantilever(ei, length, m, tip_mass)
    w_r = cp.cantilever_frequency(ei, length, tip_mass, m)
    if tip_mass == 0.0:
        assert w_fe == pytest.approx(1.8751040687 ** 2 * math.sqrt(ei / (m * length ** 3)), rel=1e-6)
    bound = 1 - math.sqrt((tip_mass + 33 / 140 * m) / (tip_mass + m / 3))
    assert w_h <= w_fe and 1 - w_h / w_fe <= bound + 0.015  # + Rayleigh's own ≤ 1.5 % (an upper bound)
    assert 0 <= w_r / w_fe - 1 <= 0.015
    if tip_mass == 1e4:
        assert w_h == pytest.approx(w_fe, rel=1e-5) and w_r == pytest.approx(w_fe, rel=1e-5)


def test_tube_tables_are_checked_with_clear_errors():
    text = ARM.to_toml()
    assert "[compliance.link.2]" in text and "outer_diameter" in text  # the template documents them
    with pytest.raises(ConfigError, match=r"compliance\.link\.2\.wall.*more than half"):
        Arm.from_toml_string(text.replace("wall = 0.002", "wall = 0.05"))
    with pytest.raises(ConfigError, match=r"compliance\.link\.3\.modulus"):
        head, tail = text.rsplit("modulus = 300000000000.0", 1)  # link 3's, the last
        Arm.from_toml_string(head + "modulus = -1.0" + tail)
    with pytest.raises(ConfigError, match="link 1 is the turret"):
        Arm.from_toml_string(text + "\n[compliance.link.1]\nouter_diameter = 0.1\n")
    with pytest.raises(ConfigError, match=r"compliance\.link\.2\.source.*missing"):
        Arm.from_toml_string(text.replace('source = "modulus: M55', 'sauce = "modulus: M55', 1))
    bare = text.split("[compliance.link.2]")[0]
    with pytest.raises(ConfigError, match=r"link_modes.*no \[compliance.link.2\]"):
        Arm.from_toml_string(bare)
    off = Arm.from_toml_string(bare.replace("link_modes = true", "link_modes = false"))
    assert not off.compliance.link_modes and off.compliance.tubes == (None, None, None)
    with pytest.raises(th.ThrowError, match=r"link_modes=True\) needs the links' tubes"):
        th.compliant_drive(off, th.PlantConfig(link_modes=True), th.plant_drive(off, th.PlantConfig(compliance=False),
                                                                                 th.plant_factors(th.PlantConfig(), 1, None)))
    with pytest.raises(th.ThrowError, match="link_modes must be"):
        th.PlantConfig(link_modes=1)  # type: ignore[arg-type]


def _release_of(arm: Arm, plant: th.PlantConfig, substeps: int) -> np.ndarray:
    # not with_compliance: its validating round trip would recompute a test's scaled hinges from the tubes
    arm = dataclasses.replace(arm, compliance=dataclasses.replace(arm.compliance, enabled=True))
    ctrl = th.control_law(arm, th.ControllerConfig.perfect())
    ref = th.reference_trajectory(arm, MOTION, ctrl.period, 0.1)
    drive = th.plant_drive(arm, plant, th.plant_factors(plant, 1, None))
    s = sim.simulate(drive, ctrl, th.sensor_model(arm, th.SensorConfig.perfect(), ctrl.period), ref, ref.q[:1],
                     ref.dq[:1], np.array([0.30013]), substeps=substeps, dq_limit=arm.dq_max)
    return np.concatenate([arm.tip_velocity(s.q_release[0], s.dq_release[0]), s.dq_motor_release[0]])


def test_infinitely_stiff_link_hinges_reproduce_the_compliant_joint_plant():
    # k_h → ∞: the series spring tends to the gearbox's alone, k_g·(1 − k_g/k_h + …): at 10⁶ × the tubes'
    # modulus the plant with link modes is the gearbox-only plant to O(k_g/k_h) = 1e-5 of the links' effect
    c = ARM.compliance
    stiff = dataclasses.replace(ARM, compliance=dataclasses.replace(c, hinge=tuple(1e6 * k for k in c.hinge)))
    assert stiff.compliance.hinge[1] > 1e4 * stiff.compliance.stiffness[1]
    cfg = th.PlantConfig.perfect(backlash=False, link_modes=True)  # on: the shipped design keeps them off
    # the gearbox-only reference is the design with its links' modes off (its controller on the gearboxes too)
    gear = _release_of(ARM.with_compliance(link_modes=False),
                       dataclasses.replace(cfg, link_modes=False), 2)
    with_links = _release_of(ARM, cfg, 2)
    nearly = _release_of(stiff, cfg, 2)
    effect = np.linalg.norm(with_links - gear)
    assert effect > 1e-2  # the tubes matter (m/s and rad/s): the check can fail
    assert np.linalg.norm(nearly - gear) < 1e-4 * effect


def test_mujoco_with_the_gearboxes_backlash_agrees(pitch_plan):
    pytest.importorskip("mujoco")
    from pitchbot.throwing import mujoco_check as mjcf

    # MuJoCo's dead zone is its own callback (mjcf.deadband_torque, mjcb_passive) on the rotor-link hinge;
    # same tolerances as the backlash-free comparison above (measured 6.9e-7, 0.015 in)
    c = mjcf.compare_compliant(pitch_plan, backlash=True)
    assert c["tip_velocity_rel_diff"] < 3e-6 and c["plate_diff_in"] < 0.03 and c["q_end_diff_rad"] < 1e-5
    # the play is felt: more elastic tip velocity than without it (0.60 against 0.10 m/s measured)
    assert c["elastic_tip_speed_mps"] > 0.3 and c["rigid_plate_diff_in"] > 10 * c["plate_diff_in"]
    # the callback's law (pitchbot.arm.compliance's definition), by hand
    assert mjcf.deadband_torque(2e-3, 0.0, 1e5, 10.0, 2e-3) == pytest.approx(100.0)
    assert mjcf.deadband_torque(0.5e-3, 5.0, 1e5, 10.0, 2e-3) == 0.0
    assert mjcf.deadband_torque(1.1e-3, -100.0, 1e5, 10.0, 2e-3) == 0.0
    with pytest.raises(ValueError, match="one at a time"):
        mjcf.compare_compliant(pitch_plan, backlash=True, link_modes=True)


def test_mujoco_with_the_links_split_at_their_hinges_agrees(pitch_plan):
    pytest.importorskip("mujoco")
    from pitchbot.throwing import mujoco_check as mjcf

    # MuJoCo splits links 2 and 3 at the tube's hinge: a flange body (armature 1e-5 kg·m²) on the gearbox's
    # spring carrying the link on the tube's; pitchbot has one series spring. Backlash-free, on the same
    # torques. MuJoCo's finer step (ω_flange·dt ≤ 1.5: 171 steps a period) makes its weld stiffer than in the
    # gearbox comparison; the flange's 1e-5 kg·m² is 2e-5 of the forearm's inertia about the elbow. Measured 5.1e-8 and 1.6e-4 in.
    c = mjcf.compare_compliant(pitch_plan, link_modes=True)
    assert c["substeps"] > 100
    assert c["tip_velocity_rel_diff"] < 1e-6 and c["plate_diff_in"] < 0.003 and c["q_end_diff_rad"] < 1e-6
    # and the links' own effect on those torques is four orders larger (3.97 in measured)
    assert c["rigid_plate_diff_in"] > 1000 * c["plate_diff_in"]
    assert c["elastic_tip_speed_mps"] > 0.5  # 1.33 m/s measured, the one-mode estimate 0.7–1 m/s


def test_with_compliance_switches_the_section_and_refuses_a_design_without_one():
    # Arm.with_compliance is dataclasses.replace of the [compliance] section, validated like the other with_*
    on = ARM.with_compliance(enabled=True)
    assert ARM.compliance is not None and not ARM.compliance.enabled  # the shipped design: off
    assert on.compliance == dataclasses.replace(ARM.compliance, enabled=True)
    assert on.to_toml() != ARM.to_toml() and Arm.from_toml_string(on.to_toml()).compliance == on.compliance
    bare = dataclasses.replace(ARM, compliance=None)
    with pytest.raises(ConfigError, match=r"no compliance section.*\[compliance\]"):
        bare.with_compliance(enabled=True)
