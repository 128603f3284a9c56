"""Flight: vacuum closed form, convergence, batch vs scalar, events, errors, published figures."""

import importlib.util

import numpy as np
import pytest

from pitchbot.ball.aero import ConstantAero, LabAero, NathanAero
from pitchbot.ball.ball import Ball
from pitchbot.ball.environment import Environment
from pitchbot.ball.flight import FlightError, fly, fly_batch
from pitchbot.ball.statcast import spin_vector, statcast_columns
from pitchbot.field.geometry import PLATE_FRONT_Y, PLATE_MID_Y
from pitchbot.units import FT, G0, IN, MPH, OZ, RPM

P0 = np.array([-1.8 * FT, 54.5 * FT, 5.9 * FT])  # a typical RHP release (REFERENCE: 6.3–6.5 ft ext., 5.6–5.9 ft)
VACUUM = Ball(Ball.default().mass, Ball.default().circumference, ConstantAero(cd=0.0, cl=0.0), name="vacuum")


def _pitches(n, seed=0):
    rng = np.random.default_rng(seed)
    p0 = P0 + rng.normal(0, 0.05, (n, 3))
    v0 = np.c_[rng.normal(0.8, 0.3, n), -rng.uniform(75, 100, n) * MPH, rng.normal(0.3, 0.3, n)]
    w = np.c_[rng.uniform(-2600, 1500, n), rng.normal(0, 900, n), rng.normal(0, 900, n)] * RPM
    return p0, v0, w


def test_vacuum_parabola_exactly():
    # Cd = Cl = 0: x = x0 + vx·t, y = y0 + vy·t, z = z0 + vz·t − g t²/2 (closed form)
    v0 = np.array([1.0, -85 * MPH, 1.5])
    f = fly(P0, v0, [-200.0, 30.0, 0.0], ball=VACUUM)
    t = (P0[1] - PLATE_FRONT_Y) / -v0[1]
    assert f.flight_time == pytest.approx(t, rel=1e-12)
    assert f.plate_x == pytest.approx(P0[0] + v0[0] * t, abs=1e-10)
    assert f.plate_z == pytest.approx(P0[2] + v0[2] * t - 0.5 * G0 * t * t, abs=1e-10)
    np.testing.assert_allclose(f.front.velocity, v0 - [0, 0, G0 * t], atol=1e-10)
    bf = fly_batch(P0[None], v0[None], np.zeros((1, 3)), ball=VACUUM)
    assert bf.plate_z[0] == pytest.approx(P0[2] + v0[2] * t - 0.5 * G0 * t * t, abs=1e-10)
    assert bf.flight_time[0] == pytest.approx(t, rel=1e-12)


def test_default_tolerance_converged():
    # reference: the same DOP853 at rtol 1e-13; the brief asks < 0.01 in at the plate
    for v0, w in [([0.8, -90 * MPH, 0.3], [-2200 * RPM, 0, 0]), ([2.0, -78 * MPH, 2.0], [900 * RPM, 0, -1500 * RPM])]:
        f, ref = fly(P0, v0, w), fly(P0, v0, w, rtol=1e-13, atol=1e-14)
        assert abs(f.plate_x - ref.plate_x) < 1e-4 * IN and abs(f.plate_z - ref.plate_z) < 1e-4 * IN
        assert abs(f.flight_time - ref.flight_time) < 1e-9


ENGINES = ["numpy"] + (["numba"] if importlib.util.find_spec("numba") else [])


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("aero", [NathanAero(cd0=0.33, tau_spin=30.0), LabAero()])
def test_batch_matches_scalar(engine, aero):
    # the fast path against the obvious one (< 0.001 in at the plate, brief), incl. wind and mixed balls
    if engine == "numba" and not isinstance(aero, NathanAero):
        pytest.skip("the compiled path implements Nathan's model only")
    p0, v0, w = _pitches(12)
    envs = [Environment.standard(), Environment(wind=(2.0, -3.0, 0.5), name="windy")] * 6
    other = NathanAero() if isinstance(aero, NathanAero) else LabAero(cd_spin_slope=0.2)
    balls = [Ball(5.1 * OZ, 9.1 * IN, other), Ball(5.2 * OZ, 9.2 * IN, aero)] * 6
    bf = fly_batch(p0, v0, w, ball=balls, env=envs, engine=engine)
    for i in range(12):
        f = fly(p0[i], v0[i], w[i], ball=balls[i], env=envs[i])
        assert abs(bf.plate_x[i] - f.plate_x) < 1e-3 * IN
        assert abs(bf.plate_z[i] - f.plate_z) < 1e-3 * IN
        assert abs(bf.t[i, 0] - f.flight_time) < 1e-7
        np.testing.assert_allclose(bf.velocity[i, 0], f.front.velocity, atol=1e-6)
        np.testing.assert_allclose(bf.position[i, 1], f.mid.position, atol=1e-3 * IN)
        np.testing.assert_allclose(bf.position[i, 2], f.rear.position, atol=1e-3 * IN)


def test_batch_track_through_the_plate():
    # the sampled track lies on the scalar trajectory (same y planes, x and z from the dense output)
    p0, v0, w = _pitches(4, seed=3)
    bf = fly_batch(p0, v0, w, track=16)
    assert bf.track.shape == (4, 16, 3)
    r = Ball.default().radius
    y = bf.track[0, :, 1]
    assert y[0] == pytest.approx(PLATE_FRONT_Y + r + 0.01) and y[-1] == pytest.approx(-r - 0.01)
    assert np.all(np.diff(y) < 0) and np.max(-np.diff(y)) < 0.05        # batter.is_strike wants ≤ 5 cm
    for i in range(4):
        f = fly(p0[i], v0[i], w[i])
        for j in (0, 7, 15):
            np.testing.assert_allclose(bf.track[i, j], f.at_y(bf.track[i, j, 1]).position, atol=1e-3 * IN)
    np.testing.assert_allclose(fly_batch(p0, v0, w).position, bf.position, atol=1e-12)
    with pytest.raises(FlightError, match="track"):
        fly_batch(p0, v0, w, track=1)


def test_events_on_their_planes_and_dense_output():
    f = fly(P0, [0.8, -90 * MPH, 0.3], [-2200 * RPM, 0, 0])
    assert f.front.position[1] == pytest.approx(PLATE_FRONT_Y, abs=1e-12)
    assert f.mid.position[1] == pytest.approx(PLATE_MID_Y, abs=1e-12)
    assert f.rear.position[1] == pytest.approx(0.0, abs=1e-12)
    assert f.ground.position[2] == pytest.approx(f.ball.radius, abs=1e-12)
    assert 0 < f.front.t < f.mid.t < f.rear.t < f.ground.t
    np.testing.assert_allclose(f.position(f.front.t), f.front.position, atol=1e-12)
    np.testing.assert_allclose(f.at_y(PLATE_FRONT_Y).position, f.front.position, atol=1e-10)
    # speed decreases monotonically along the flight (drag only does negative work here)
    speeds = np.linalg.norm(f.velocity(np.linspace(0, f.front.t, 50)), axis=-1)
    assert np.all(np.diff(speeds) < 0)
    with pytest.raises(FlightError, match="within the flight"):
        f.position(f.t_end + 1.0)


def test_clear_errors():
    with pytest.raises(FlightError, match="away from the plate"):
        fly(P0, [0.0, 30.0, 0.0], [0, 0, 0])
    with pytest.raises(FlightError, match="hits the ground"):
        fly(P0, [0.0, -20 * MPH, 0.0], [0, 0, 0])
    with pytest.raises(FlightError, match="in front of the plate"):
        fly([0, 0.1, 1.8], [0.0, -40, 0.0], [0, 0, 0])
    with pytest.raises(FlightError, match="3 finite numbers"):
        fly(P0, [0.0, -40.0], [0, 0, 0])
    with pytest.raises(FlightError, match="stops moving toward the plate"):   # 50 m/s head wind (+y)
        fly(P0, [0.0, -15 * MPH, 8.0], [0, 0, 0], env=Environment(wind=(0.0, 45.0, 0.0)))
    p0, v0, w = _pitches(3)
    v0[1] = [0.0, -20 * MPH, 0.0]
    with pytest.raises(FlightError, match="1 of 3 pitches never reach the plate"):
        fly_batch(p0, v0, w)
    bf = fly_batch(p0, v0, w, on_miss="nan")
    assert bf.reached.tolist() == [True, False, True] and bf.status[1] == 1
    with pytest.raises(FlightError, match=r"shape \(N, 3\)"):
        fly_batch(P0, v0[0], w[0])
    with pytest.raises(FlightError, match="one aerodynamic model class"):
        fly_batch(p0, v0, w, ball=[Ball.default(), VACUUM, Ball.default()])
    with pytest.raises(FlightError, match="engine"):
        fly_batch(p0, v0, w, engine="gpu")


def test_published_fastball_figures():
    # 90 mph, 2200 rpm pure backspin, ~6 ft high, 55 ft out, standard conditions.
    # REFERENCE.md (Nathan): a 90 mph pitch loses about 9 % of its speed and flies about 0.4 s.
    # "Fastball" (2016 documentary, as reported by the Calgary Herald, 2016-03-25): 450 ms for a 90 mph
    # fastball "from pitcher to plate", 396 ms for 100 mph. We read that as release to the rear point;
    # tolerance ±15 ms covers a ±1.5 ft uncertainty in where the clock starts.
    # Tolerances on the REFERENCE figures: ±1.5 points of speed loss, ±0.03 s.
    v0 = np.array([0.0, -90 * MPH, 0.0])
    f = fly([0.0, 55 * FT, 6 * FT], v0, spin_vector(2200.0, 180.0, v0))
    loss = 1 - f.plate_speed / f.release_speed
    assert 0.075 < loss < 0.105
    assert f.flight_time == pytest.approx(0.42, abs=0.03)
    assert f.rear.t == pytest.approx(0.450, abs=0.015)
    v100 = np.array([0.0, -100 * MPH, 0.0])
    f100 = fly([0.0, 55 * FT, 6 * FT], v100, spin_vector(2200.0, 180.0, v100))
    assert f100.rear.t == pytest.approx(0.396, abs=0.015)
    # vertical break: the Magnus rise at the plate equals ½·K·Cl·v̄²·t² with Nathan's published Cl at the
    # mean speed (independent estimate, a few % for the speed and angle variation along the path)
    c = statcast_columns(f)
    b, e = f.ball, f.env
    k = e.air_density * b.area / (2 * b.mass)
    vbar = 0.5 * (f.release_speed + f.plate_speed)
    s = b.radius * 2200 * RPM / vbar
    rise = 0.5 * k * (1.120 * s / (0.583 + 2.333 * s)) * vbar ** 2 * f.flight_time ** 2
    assert c["movement_z_release"] * FT == pytest.approx(rise, rel=0.03)


def test_reproduces_a_published_pitchfx_fastball():
    # A 2019 MLB feed row (four-seamer): at y = 50 ft x0 = −1.42, z0 = 6.07 ft, v = (5.28, −128.95, −6.89)
    # ft/s; measured end_speed 80.7 mph, ay = 28.9 ft/s², pfx_z = 9.98 in (github.com/azeemba/
    # baseball-data-analysis, 2019_pitches.csv). Spin was not published, so we check the spin-insensitive
    # parts: plate speed within 0.5 mph (±500 rpm moves it ±0.3 mph) and ay within 10 %, and that the
    # spin needed for the measured pfx_z (axis from the measured pfx direction) is an ordinary
    # four-seam spin, 1300–2600 rpm.
    p0 = np.array([-1.42, 50.0, 6.07]) * FT
    v0 = np.array([5.28, -128.95, -6.89]) * FT
    axis = np.degrees(np.arctan2(9.98, -5.07)) + 90.0
    cols = {rpm: statcast_columns(fly(p0, v0, spin_vector(rpm, axis, v0))) for rpm in (1300, 2000, 2600)}
    assert cols[2000]["plate_speed"] == pytest.approx(80.7, abs=0.5)
    assert cols[2000]["ay"] == pytest.approx(28.9, rel=0.10)
    assert cols[1300]["pfx_z"] * 12 < 9.98 < cols[2600]["pfx_z"] * 12


def test_denver_pitch_breaks_less():
    # thinner air (≈18 % less dense): less drag and less Magnus rise, so the same fastball arrives faster
    # and lower; the rise scales with ρ (K ∝ ρ), so its ratio is close to the density ratio
    v0 = np.array([0.0, -90 * MPH, 0.0])
    w = spin_vector(2200.0, 180.0, v0)
    sea = statcast_columns(fly(P0, v0, w, env=Environment.park("sea_level")))
    den = statcast_columns(fly(P0, v0, w, env=Environment.park("coors_field")))
    assert den["plate_speed"] > sea["plate_speed"]
    ratio = Environment.park("coors_field").air_density / Environment.park("sea_level").air_density
    assert den["movement_z_release"] / sea["movement_z_release"] == pytest.approx(ratio, rel=0.03)


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="the compiled right-hand side needs numba")
def test_compiled_one_pitch_rhs_is_the_numpy_one(monkeypatch):
    # fly()'s DOP853 runs on the batch kernel's compiled Nathan acceleration; the reference is the same
    # DOP853 on the NumPy right-hand side (flight_kernels.acceleration, an independent implementation):
    # same equations, so rounding apart (stated tolerance 1e-6 in at the plate, 1e-12 relative per step)
    from pitchbot.ball import flight_kernels as fk
    from pitchbot.ball.flight import flight_params

    ball = Ball(Ball.default().mass, Ball.default().circumference, NathanAero(cd0=0.33, tau_spin=30.0), name="decay")
    env = Environment(wind=(2.0, -3.0, 0.5), name="windy")
    p0, v0, w = _pitches(6, seed=3)
    prm = flight_params(ball, env)
    for i in range(6):
        rhs = fk.nathan_rhs_compiled(w[i], prm)
        assert rhs is not None
        s = np.r_[p0[i], v0[i]]
        np.testing.assert_allclose(rhs(0.2, s), np.r_[v0[i], fk.acceleration(0.2, v0[i], w[i], prm)], rtol=1e-12)
    fast = [fly(p0[i], v0[i], w[i], ball=ball, env=env) for i in range(6)]
    monkeypatch.setattr(fk, "nathan_rhs_compiled", lambda omega, prm: None)  # the NumPy right-hand side
    for i, f in enumerate(fast):
        ref = fly(p0[i], v0[i], w[i], ball=ball, env=env)
        assert abs(f.plate_x - ref.plate_x) < 1e-6 * IN and abs(f.plate_z - ref.plate_z) < 1e-6 * IN
        assert f.flight_time == pytest.approx(ref.flight_time, abs=1e-12)
    monkeypatch.undo()
    # a model the compiled path does not implement keeps the NumPy right-hand side
    lab = Ball(Ball.default().mass, Ball.default().circumference, LabAero(), name="lab")
    assert fk.nathan_rhs_compiled(w[0], flight_params(lab, env)) is None


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="the compiled one-pitch RK4 needs numba")
def test_compiled_rk4_flight_is_dop853():
    # fly(method="rk4") (compiled fixed-step RK4, quintic Hermite dense output, events as roots of it) against the
    # reference DOP853 at rtol 1e-12 (an independent integrator): stated tolerance 1e-6 in at every event and along
    # the dense output (measured ~1e-10 in at the 2 ms default), incl. wind and spin decay
    ball = Ball(Ball.default().mass, Ball.default().circumference, NathanAero(cd0=0.33, tau_spin=3.0), name="decay")
    cases = [(Ball.default(), Environment.standard()), (ball, Environment(wind=(2.0, -3.0, 0.5), name="windy"))]
    p0, v0, w = _pitches(8, seed=5)
    for i in range(8):
        b, env = cases[i % 2]
        ref = fly(p0[i], v0[i], w[i], ball=b, env=env, rtol=1e-12, atol=1e-13)
        f = fly(p0[i], v0[i], w[i], ball=b, env=env, method="rk4")
        for name in ("front", "mid", "rear", "ground"):
            a, r = getattr(f, name), getattr(ref, name)
            np.testing.assert_allclose(a.position, r.position, atol=1e-6 * IN)
            np.testing.assert_allclose(a.velocity, r.velocity, atol=1e-6)
            assert a.t == pytest.approx(r.t, abs=1e-10)
        assert f.front.position[1] == pytest.approx(PLATE_FRONT_Y, abs=1e-12)  # on its plane
        assert f.ground.position[2] == pytest.approx(b.radius, abs=1e-12)
        assert f.t_end == pytest.approx(ref.t_end, abs=1e-10)
        ts = np.linspace(0.0, f.t_end, 101)
        np.testing.assert_allclose(f.state(ts), ref.state(ts), atol=1e-6 * IN)
        np.testing.assert_allclose(f.at_y(1.0).position, ref.at_y(1.0).position, atol=1e-6 * IN)
        s, sr = f.summary(), ref.summary()
        for col in ("plate_x", "plate_z", "pfx_x", "pfx_z", "release_speed", "vx0", "vy0", "az"):
            assert s[col] == pytest.approx(sr[col], rel=1e-9, abs=1e-9), col
    # a coarse step is still held (5 ms: stated 1e-5 in)
    f = fly(p0[0], v0[0], w[0], method="rk4", dt=5e-3)
    ref = fly(p0[0], v0[0], w[0], rtol=1e-12, atol=1e-13)
    assert abs(f.plate_x - ref.plate_x) < 1e-5 * IN and abs(f.plate_z - ref.plate_z) < 1e-5 * IN


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="the compiled one-pitch RK4 needs numba")
def test_compiled_rk4_flight_errors_and_fallback():
    # the same FlightError messages as DOP853's; a model it does not implement: "rk4" refuses, "auto" is DOP853
    for method in ("dop853", "rk4"):
        with pytest.raises(FlightError, match="hits the ground"):
            fly(P0, [0.0, -30 * MPH, -5.0], [0, 0, 0], method=method)
        with pytest.raises(FlightError, match="stops moving toward the plate"):
            fly(P0, [0.0, -20.0, 5.0], [0, 0, 0], env=Environment(wind=(0.0, 60.0, 0.0), name="gale"), method=method)
    lab = Ball(Ball.default().mass, Ball.default().circumference, LabAero(), name="lab")
    with pytest.raises(FlightError, match="NathanAero"):
        fly(P0, [0.8, -90 * MPH, 0.3], [-2200 * RPM, 0, 0], ball=lab, method="rk4")
    a = fly(P0, [0.8, -90 * MPH, 0.3], [-2200 * RPM, 0, 0], ball=lab, method="auto")
    d = fly(P0, [0.8, -90 * MPH, 0.3], [-2200 * RPM, 0, 0], ball=lab)
    assert a.plate_x == d.plate_x and a.plate_z == d.plate_z  # the same DOP853
    with pytest.raises(FlightError, match="method"):
        fly(P0, [0.8, -90 * MPH, 0.3], [0, 0, 0], method="euler")
    with pytest.raises(FlightError, match="dt"):
        fly(P0, [0.8, -90 * MPH, 0.3], [0, 0, 0], method="rk4", dt=0.05)


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="the compiled batch kernel needs numba")
def test_small_batches_on_one_thread_equal_the_parallel_kernel():
    # a batch of up to SERIAL_MAX pitches runs the compiled kernel on one thread; the reference is the same kernel
    # on numba's threads: each pitch's arithmetic is the same, so bit for bit (incl. wind, spin decay, a miss)
    from pitchbot.ball import flight_kernels as fk
    from pitchbot.ball.flight import PLANES, flight_params

    p0, v0, w = _pitches(40, seed=7)
    v0[3] = [0.0, -30 * MPH, -5.0]  # lands short of the plate
    ball = Ball(Ball.default().mass, Ball.default().circumference, NathanAero(cd0=0.33, tau_spin=3.0), name="decay")
    prm = flight_params(ball, Environment(wind=(2.0, -3.0, 0.5), name="windy"), 40)
    a = fk.rk4_batch_nathan_compiled(p0, v0, w, prm, planes=PLANES, parallel=False)
    b = fk.rk4_batch_nathan_compiled(p0, v0, w, prm, planes=PLANES, parallel=True)
    for x, y in ((a.t, b.t), (a.position, b.position), (a.velocity, b.velocity), (a.status, b.status)):
        np.testing.assert_array_equal(x, y)
    assert a.status[3] == fk.STATUS_GROUND and np.all(a.status[np.arange(40) != 3] == fk.STATUS_OK)
    assert fk.SERIAL_MAX >= 40  # so fly_batch took the one-thread path for these
    np.testing.assert_array_equal(fly_batch(p0, v0, w, ball=ball, env=Environment(wind=(2.0, -3.0, 0.5), name="windy"),
                                            on_miss="nan").plate_z[:3], a.position[:3, 0, 2])
