"""pitchbot.throwing.sim: parameter helpers, drive model, and the closed loop (engines, batching, dt)."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from pitchbot.arm import drives, transmission
from pitchbot.arm import dynamics as dyn
from pitchbot.arm.design import Arm, combine_bodies
from pitchbot.planning.trajectory import PiecewiseQuintic
from pitchbot.throwing import sim
from pitchbot.throwing import throw as th

ARM = Arm.default()


def _motion() -> SimpleNamespace:
    """A modest swing inside every limit: rest → a moving mid knot ("release") → rest.

    Only what :func:`pitchbot.throwing.throw.reference_trajectory` reads (trajectory, release.t) is needed here.
    """
    knots = np.array([[[0.1, 1.8, 1.2], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                      [[0.0, 0.6, 0.9], [-0.5, -8.0, -6.0], [0.0, 0.0, 0.0]],
                      [[-0.1, -0.2, 0.4], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    traj = PiecewiseQuintic.through(knots, [0.3, 0.3])
    return SimpleNamespace(trajectory=traj, release=SimpleNamespace(t=0.3))


MOTION = _motion()


def _setup(plant: th.PlantConfig, sensors: th.SensorConfig, controller: th.ControllerConfig | None = None,
           n: int = 1, rng: np.random.Generator | None = None):
    controller = controller or th.ControllerConfig()
    ctrl = th.control_law(ARM, controller)
    ref = th.reference_trajectory(ARM, MOTION, ctrl.period, 0.1)
    drive = th.plant_drive(ARM, plant, th.plant_factors(plant, n, rng))
    return drive, ctrl, th.sensor_model(ARM, sensors, ctrl.period), ref


def test_add_point_mass_matches_the_arms_merge():
    # independent implementation: Arm.params merges the ball with pitchbot.arm.design.combine_bodies
    p = sim.add_point_mass(ARM.params(with_ball=False), ARM.payload.ball_mass)
    ref = ARM.params(with_ball=True)
    for name in ("mass", "com", "inertia"):
        np.testing.assert_allclose(getattr(p, name), getattr(ref, name), rtol=1e-12, atol=1e-15)
    # batched ball masses: body 3 mass grows by exactly each ball mass
    pb = sim.add_point_mass(ARM.params(with_ball=False), np.array([0.142, 0.149]))
    np.testing.assert_allclose(pb.mass[:, 2] - ARM.params(with_ball=False).mass[2], [0.142, 0.149], rtol=1e-12)
    # a point mass off the origin: same as merging it with combine_bodies (independent code)
    p0 = ARM.params(with_ball=False)
    point = np.array([-0.1, 0.02, 0.0])
    moved = sim.add_point_mass(p0, 0.3, point)
    m, c, inertia = combine_bodies([p0.mass[2], 0.3], [p0.com[2], point], [p0.inertia[2], np.zeros((3, 3))])
    assert moved.mass[2] == pytest.approx(m)
    np.testing.assert_allclose(moved.com[2], c, atol=1e-15)
    np.testing.assert_allclose(moved.inertia[2], inertia, atol=1e-15)


def test_scaling_all_inertial_parameters_scales_b_and_g():
    # identity: τ = B q̈ + C q̇ + g is linear in the inertial parameters (Siciliano §7.2.5),
    # so scaling every mass, inertia and rotor inertia by s scales B and g by s
    s = 1.07
    p0 = ARM.params(with_ball=False)
    p1 = sim.scale_params(p0, mass=s, inertia=s, rotor=s)
    q = np.random.default_rng(1).uniform(-1.0, 1.0, (5, 3))
    np.testing.assert_allclose(dyn.mass_matrix(p1, q), s * dyn.mass_matrix(p0, q), rtol=1e-12)
    np.testing.assert_allclose(dyn.gravity_torque(p1, q), s * dyn.gravity_torque(p0, q), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="scale factors"):
        sim.scale_params(p0, mass=0.0)


def test_drive_conversions_invert_and_the_speed_envelope_only_cuts_driving_torque():
    kr, eta = ARM.gear_ratio, ARM.efficiency
    rng = np.random.default_rng(2)
    tau, dq = rng.normal(0, 50, (200, 3)), rng.normal(0, 10, (200, 3))
    # identity: the drive delivers what it was asked for below the speed limit
    tm = transmission.motor_torque(tau, dq, kr, eta)
    np.testing.assert_allclose(sim.joint_torque(tm, dq, kr, eta), tau, rtol=1e-12)
    # the convention, written out: τ/(k_r·η) while driving (τ·q̇ ≥ 0), τ·η/k_r while back-driven
    np.testing.assert_allclose(tm, np.where(tau * dq >= 0, tau / (kr * eta), tau * eta / kr), rtol=1e-12)
    smax = np.array([m.speed_max for m in ARM.motors])
    fast = smax / kr * 1.06  # 6 % over: beyond the 5 % fade band
    assert np.all(sim.joint_torque(np.ones(3), fast, kr, eta, smax) == 0.0)  # driving: none left
    np.testing.assert_allclose(sim.joint_torque(-np.ones(3), fast, kr, eta, smax), -kr / eta)  # braking: all
    half = smax / kr * 1.025  # half-way through the band: half the torque
    np.testing.assert_allclose(sim.joint_torque(np.ones(3), half, kr, eta, smax), 0.5 * kr * eta)


@pytest.mark.skipif(not sim.HAVE_NUMBA, reason="needs numba")
@pytest.mark.parametrize("law", ["computed_torque", "pd_gravity"])
def test_compiled_loop_equals_numpy_loop(law):
    # the compiled loop against the slow, vectorised numpy loop (same maths, different code)
    plant, sensors = th.PlantConfig(), th.SensorConfig()
    drive, ctrl, sens, ref = _setup(plant, sensors, th.ControllerConfig(law=law), n=3,
                                    rng=np.random.default_rng(3))
    ts = np.array([0.3003, 0.29987, 0.3])
    q0, dq0 = np.tile(ref.q[0], (3, 1)), np.tile(ref.dq[0], (3, 1))
    kw = {"substeps": 2, "dq_limit": ARM.dq_max, "record": True}
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numba", **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numpy", **kw)
    np.testing.assert_allclose(a.q_release, b.q_release, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.record["tau_ref"], b.record["tau_ref"], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(a.saturated_samples, b.saturated_samples)
    np.testing.assert_allclose(a.q_end, b.q_end, atol=1e-8)


@pytest.mark.skipif(not sim.HAVE_NUMBA, reason="needs numba")
def test_compiled_loop_with_sensor_noise_equals_numpy_loop():
    # the compiled loop with encoder noise against the numpy loop, the independent implementation that draws
    # the noise sample by sample: on one seed both quantise the same noisy positions, so they agree to the
    # noise-free engines' tolerances (test_compiled_loop_equals_numpy_loop)
    drive, ctrl, sens, ref = _setup(th.PlantConfig(), th.SensorConfig(noise_counts=1.0), n=3,
                                    rng=np.random.default_rng(3))
    assert sens.noise_counts == 1.0
    ts = np.array([0.3003, 0.29987, 0.3])
    q0, dq0 = np.tile(ref.q[0], (3, 1)), np.tile(ref.dq[0], (3, 1))
    kw = {"substeps": 2, "dq_limit": ARM.dq_max, "record": True}
    rng_a, rng_b = np.random.default_rng(11), np.random.default_rng(11)
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numba", rng=rng_a, **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numpy", rng=rng_b, **kw)
    np.testing.assert_allclose(a.q_release, b.q_release, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.record["q_meas"], b.record["q_meas"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.record["tau_ref"], b.record["tau_ref"], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(a.saturated_samples, b.saturated_samples)
    np.testing.assert_allclose(a.q_end, b.q_end, atol=1e-8)
    # both took the same number of draws from the stream: the generators are left in one state
    assert rng_a.standard_normal() == rng_b.standard_normal()
    # and the noise acts, from the generator: a noise-free run and another seed each differ by far more
    quiet = sim.simulate(drive, ctrl, dataclasses.replace(sens, noise_counts=0.0), ref, q0, dq0, ts, **kw)
    other = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, rng=np.random.default_rng(12), **kw)
    for c in (quiet, other):
        assert np.max(np.abs(c.record["tau_ref"] - a.record["tau_ref"])) > 1e-2
        assert np.max(np.abs(c.record["q_meas"] - a.record["q_meas"])) >= 0.99 * np.min(sens.resolution)


@pytest.mark.parametrize("engine", ["numpy"] + (["numba"] if sim.HAVE_NUMBA else []))
def test_batched_throws_equal_single_throws(engine):
    plant, sensors = th.PlantConfig(), th.SensorConfig()
    rng = np.random.default_rng(4)
    drive, ctrl, sens, ref = _setup(plant, sensors, n=3, rng=rng)
    ts = np.array([0.2992, 0.3001, 0.30017])
    q0, dq0 = np.tile(ref.q[0], (3, 1)), np.tile(ref.dq[0], (3, 1))
    batch = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, substeps=2, dq_limit=ARM.dq_max, engine=engine)
    for i in range(3):
        one = sim.Drive(held=_row(drive.held, i), free=_row(drive.free, i), gear_ratio=drive.gear_ratio,
                        efficiency=drive.efficiency, torque_peak=drive.torque_peak, speed_max=drive.speed_max,
                        current_time_constant=drive.current_time_constant)
        s = sim.simulate(one, ctrl, sens, ref, q0[i:i + 1], dq0[i:i + 1], ts[i:i + 1], substeps=2,
                         dq_limit=ARM.dq_max, engine=engine)
        np.testing.assert_allclose(s.dq_release[0], batch.dq_release[i], rtol=0, atol=1e-10)
        np.testing.assert_allclose(s.sq_error_sum[0], batch.sq_error_sum[i], rtol=1e-9, atol=1e-18)
    # different designs and release instants really give different throws
    assert np.ptp(batch.dq_release[:, 2]) > 1e-4


def _row(p, i):
    """Design i of a batch of parameters (fields without the batch axis are shared)."""
    return type(p).make(a2=p.a2, a3=p.a3, mass=p.mass[i], com=p.com[i] if p.com.ndim == 3 else p.com,
                        inertia=p.inertia[i],
                        rotor_inertia=p.rotor_inertia[i], gear_ratio=p.gear_ratio, viscous=p.viscous[i],
                        coulomb=p.coulomb[i], gravity=p.gravity)


def _release_velocity(m: int, smooth: bool) -> np.ndarray:
    drive, ctrl, sens, ref = _setup(th.PlantConfig.perfect(substeps=m, coulomb=not smooth), th.SensorConfig.perfect(),
                                    th.ControllerConfig.perfect())
    if smooth:  # η = 1: no switch between driving and back-driven losses inside a step
        drive = dataclasses.replace(drive, efficiency=np.ones(3))
    s = sim.simulate(drive, ctrl, sens, ref, ref.q[:1], ref.dq[:1], np.array([0.30013]), substeps=m,
                     dq_limit=ARM.dq_max)
    return ARM.tip_velocity(s.q_release[0], s.dq_release[0])


def test_rk4_is_fourth_order_on_a_smooth_plant():
    # classical RK4 has global error O(dt⁴): halving dt divides the error by ~16 (Hairer et al. I, §II.1);
    # reference: 32 steps per control period
    v = {m: _release_velocity(m, smooth=True) for m in (1, 2, 4, 32)}
    err = {m: np.linalg.norm(v[m] - v[32]) for m in (1, 2, 4)}
    assert 8.0 < err[1] / err[2] < 32.0
    # at 4 steps the error can already be round-off (8e-14 m/s on the default arm with catalogue
    # parts, whose heavier joint-2 rotor makes the motion smoother): the ratio is only meaningful above it
    if err[4] > 100 * np.finfo(float).eps * np.linalg.norm(v[32]):
        assert 8.0 < err[2] / err[4] < 32.0


def test_release_state_converges_with_the_rk4_step():
    # with Coulomb friction and the efficiency switch the right-hand side has jumps inside steps, so
    # the order drops, but the release velocity is already converged to < 1e-8 (relative) at one RK4
    # step per control period; reference: 32 steps per period
    v = {m: _release_velocity(m, smooth=False) for m in (1, 2, 32)}
    for m in (1, 2):
        assert np.linalg.norm(v[m] - v[32]) / np.linalg.norm(v[32]) < 1e-8


def test_bad_input_is_refused_with_a_clear_message():
    drive, ctrl, sens, ref = _setup(th.PlantConfig(), th.SensorConfig())
    with pytest.raises(ValueError, match="separation times must be inside"):
        sim.simulate(drive, ctrl, sens, ref, ref.q[:1], ref.dq[:1], np.array([5.0]), substeps=2,
                     dq_limit=ARM.dq_max)
    with pytest.raises(ValueError, match="substeps"):
        sim.simulate(drive, ctrl, sens, ref, ref.q[:1], ref.dq[:1], np.array([0.3]), substeps=0,
                     dq_limit=ARM.dq_max)
    noisy = sim.SensorModel(resolution=sens.resolution, noise_counts=1.0, velocity_alpha=0.5)
    with pytest.raises(ValueError, match="rng"):
        sim.simulate(drive, ctrl, noisy, ref, ref.q[:1], ref.dq[:1], np.array([0.3]), substeps=2,
                     dq_limit=ARM.dq_max)


def test_encoder_quantisation_step_is_one_count_at_the_motor():
    # 2**17 counts per motor revolution through a 10:1 gearbox: 2π/(2**17·10) rad at the joint
    s = th.sensor_model(ARM, th.SensorConfig(), 1 / 2000)
    np.testing.assert_allclose(s.resolution, 2 * math.pi / (2**17 * ARM.gear_ratio))
    # α of a first-order low-pass at 500 Hz sampled at 2 kHz: 1 − exp(−2π·500/2000)
    assert s.velocity_alpha == pytest.approx(1 - math.exp(-math.pi / 2))


# ----------------------------------------------------------------------------- the voltage limit
def _low_bus(fraction: float) -> np.ndarray:
    """The default design's voltage-limit rows with the phase-voltage limit cut to ``fraction``."""
    rows = th.voltage_rows(ARM).copy()
    rows[:, 3] *= fraction
    return rows


def test_the_voltage_limit_is_the_drives_envelope():
    # sim.voltage_limit against pitchbot.arm.drives.torque_available (the same phasor equations,
    # written there through the vectorised envelope): a command beyond the envelope is cut to it,
    # one inside passes unchanged, motoring and braking each by their own curve
    w = np.linspace(-900.0, 900.0, 40)[:, None] * np.ones(3)  # motor speed [rad/s], not 0
    for j, m in enumerate(ARM.motors):
        tr = m.drive_train
        drive_ = dataclasses.replace(tr.drive, bus_voltage=0.5 * tr.drive.bus_voltage)
        rows = th.voltage_rows(ARM)
        rows[j] = drives.voltage_row(tr.motor, drive_)
        for sign in (1.0, -1.0):
            big = sign * np.sign(w) * 1e4  # far beyond any motor: the delivered torque is the voltage limit
            out = sim.voltage_limit(big, w, rows)[:, j]
            braking = sign < 0
            # the plant leaves the current limit to its reference clip (±torque_peak): where the
            # envelope is below the current limit it is the voltage's, and the plant cuts to it
            env = drives.torque_available(dataclasses.replace(tr.motor, speed_max=1e4), drive_, w[:, j],
                                          braking=braking)
            by_voltage = env < tr.torque_peak * (1 - 1e-9)
            assert by_voltage.sum() >= 4  # the test reaches the voltage-limited speeds
            np.testing.assert_allclose(np.abs(out[by_voltage]), env[by_voltage], rtol=1e-12)
            assert np.all(np.abs(out[~by_voltage]) >= tr.torque_peak * (1 - 1e-9))
        slow = w / 20.0  # ≤ 45 rad/s: far inside the envelope, nothing is cut
        small = 0.01 * np.sign(slow)
        np.testing.assert_array_equal(sim.voltage_limit(small, slow, rows), small)


def test_an_infinite_bus_voltage_reproduces_the_rectangular_plant_exactly():
    # no voltage limit (None, as before drives had data) against rows with V_max = ∞: bit-identical
    plant, sensors = th.PlantConfig(), th.SensorConfig()
    drive, ctrl, sens, ref = _setup(plant, sensors, n=1)
    ts = np.array([0.3003])
    q0, dq0 = ref.q[:1], ref.dq[:1]
    kw = {"substeps": 1, "dq_limit": ARM.dq_max, "record": True}
    for engine in ["numpy"] + (["numba"] if sim.HAVE_NUMBA else []):
        a = sim.simulate(dataclasses.replace(drive, voltage=None), ctrl, sens, ref, q0, dq0, ts, engine=engine, **kw)
        b = sim.simulate(dataclasses.replace(drive, voltage=_low_bus(np.inf)), ctrl, sens, ref, q0, dq0, ts,
                         engine=engine, **kw)
        for name in ("q_release", "dq_release", "q_end", "dq_end", "saturated_samples"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        np.testing.assert_array_equal(a.record["tau_joint"], b.record["tau_joint"])
        assert not b.voltage_saturated_samples.any()


@pytest.mark.skipif(not sim.HAVE_NUMBA, reason="needs numba")
def test_compiled_voltage_limit_equals_numpy():
    # a bus at 10 % of the design's: the modest swing (joint 2 motor at ~80 rad/s) hits the voltage limit
    plant, sensors = th.PlantConfig(), th.SensorConfig()
    drive, ctrl, sens, ref = _setup(plant, sensors, n=2, rng=np.random.default_rng(5))
    drive = dataclasses.replace(drive, voltage=_low_bus(0.1))
    ts = np.array([0.3003, 0.29987])
    q0, dq0 = np.tile(ref.q[0], (2, 1)), np.tile(ref.dq[0], (2, 1))
    kw = {"substeps": 2, "dq_limit": ARM.dq_max, "record": True}
    a = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numba", **kw)
    b = sim.simulate(drive, ctrl, sens, ref, q0, dq0, ts, engine="numpy", **kw)
    assert a.voltage_saturated_samples.sum() > 10
    np.testing.assert_array_equal(a.voltage_saturated_samples, b.voltage_saturated_samples)
    np.testing.assert_allclose(a.dq_release, b.dq_release, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.record["tau_joint"], b.record["tau_joint"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("fraction", [1.0, 0.1])
def test_voltage_floor_is_below_the_voltage_limit_at_every_speed(fraction):
    # the compiled loop skips the voltage limit below voltage_floor's bound, so the bound must never exceed the
    # limit (sim.voltage_limit_torque, the full formula) at any speed of its cell, motoring or braking: checked on
    # a dense sweep of motor speeds over the table (the design's bus, and one at 10 % whose no-load speed falls
    # inside the table), the cell index computed as the compiled loop computes it
    volt = _low_bus(fraction)
    w_max = np.array([m.speed_max for m in ARM.motors])  # the motors' maximum speeds, as plant_drive sets them
    table = sim.voltage_floor(volt, w_max)
    np.testing.assert_array_equal(table[:, :7], volt)  # the limit's own constants, unchanged
    for j in range(3):
        w = np.linspace(0.0, 1.2 * w_max[j], 200_001)  # and beyond the table
        cell = (w * table[j, 7]).astype(int)
        w, cell = w[cell < sim.VOLTAGE_FLOOR_CELLS], cell[cell < sim.VOLTAGE_FLOOR_CELLS]
        bound = table[j, 8 + cell]
        rows = np.tile(volt[j], (w.size, 1))
        for sign in (1.0, -1.0):  # τ_m·ω_m > 0: motoring, else braking
            lim = sim.voltage_limit_torque(rows, w, np.full(w.size, sign))
            assert np.all(bound <= lim), (j, sign, float(np.max(bound - lim)))
        if fraction == 1.0:  # on the design's bus a useful bound, not just a safe one: typically within 2 %
            lim = sim.voltage_limit_torque(rows, w, np.ones(w.size))
            assert np.count_nonzero(bound) > 1000 and np.median(bound[bound > 0] / lim[bound > 0]) > 0.98


def test_voltage_floor_memo_returns_what_it_computes():
    # voltage_floor keeps its table per input: a repeated call equals the first (identity), a caller's change to
    # the returned array does not reach the next call, and another bus gives its own table (no stale entry)
    volt, low = _low_bus(1.0), _low_bus(0.1)
    w_max = np.array([m.speed_max for m in ARM.motors])
    first = sim.voltage_floor(volt, w_max)
    kept = first.copy()
    first[:, 8:] = -1.0
    again = sim.voltage_floor(volt, w_max)
    np.testing.assert_array_equal(again, kept)
    other = sim.voltage_floor(low, w_max)
    np.testing.assert_array_equal(other[:, :7], low)
    assert not np.array_equal(other, again)
    np.testing.assert_array_equal(sim.voltage_floor(volt.copy(), w_max.copy()), again)
