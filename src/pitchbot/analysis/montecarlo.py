"""Monte Carlo: throw a planned pitch many times under uncertainty and measure the outcome.

:func:`run_monte_carlo` draws the uncertain quantities (:mod:`pitchbot.analysis.uncertainty`) in
chunks of fixed size, each seeded from ``(seed, chunk)``, runs a per-sample *simulator* on
each chunk (in this process, on local processes or on a Dask cluster:
:func:`pitchbot.analysis.cluster.map_tasks`) and summarises:

- strike probability with a confidence interval: Wilson's score interval (E. B. Wilson,
  "Probable inference, the law of succession, and statistical inference", JASA 22, 1927,
  209–212) or the exact Clopper–Pearson interval (Biometrika 26, 1934, 404–413);
- plate-location dispersion: mean, covariance, σx, σz and the 95 % ellipse
  (semi-axes √(χ²₂,₀.₉₅·λᵢ) of the covariance's eigenvalues λᵢ, χ²₂,₀.₉₅ = −2 ln 0.05);
- the release-speed distribution (mean, σ, percentiles);
- the limit-violation rate (with its Wilson interval);
- a sensitivity ranking: Spearman's rank correlation ρ of every varied input with plate_x
  and plate_z, combined into the share of the plate-location variance it explains alone,
  (ρx²·σx² + ρz²·σz²)/(σx² + σz²) — a rank-based (monotone, not necessarily linear)
  measure, free from the same samples (Saltelli et al., *Global Sensitivity Analysis: The
  Primer*, Wiley 2008, §1.2).

Simulators have the signature ``simulate(plan, samples, rng, *, batter, ball, env) -> dict``
with arrays of length n: ``plate_x``, ``plate_z`` [m] (NaN if the ball never reaches the
plate), ``release_speed`` [m/s], ``strike`` and ``violated`` (bool), and optionally
``inputs``, a dict of per-sample inputs the simulator drew itself (for the sensitivity
ranking). A simulator that takes a ``progress`` keyword is given ``progress(k)``, to call as
its first k samples are done (both registered ones do, so a chunk's count advances by
sub-batches of :data:`PROGRESS_BATCH` pitches). Two are registered in :data:`ENGINES`: ``"open_loop"`` (:func:`open_loop_release`, here) and ``"closed_loop"``
(:func:`closed_loop_throw`, the closed-loop simulation :func:`pitchbot.throwing.throw.throw_batch`).
The statistics live in :mod:`pitchbot.analysis.statistics` (re-exported here).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pitchbot.analysis.statistics import (
    CHI2_2DOF_95,
    INTERVALS,
    clopper_pearson_interval,
    dispersion_ellipse,
    normal_quantile,
    sensitivity_ranking,
    varied_columns,
    wilson_interval,
)
from pitchbot.analysis.uncertainty import Distribution, Samples, Uncertainty, stream
from pitchbot.arm.spin_device import SpinSetting

if TYPE_CHECKING:
    from pitchbot.arm.design import Arm
    from pitchbot.arm.release import ReleaseMechanism
    from pitchbot.ball.ball import Ball
    from pitchbot.ball.environment import Environment
    from pitchbot.ball.flight_kernels import FlightParams
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import Plan

__all__ = ["CHI2_2DOF_95", "ENGINES", "MonteCarloError", "MonteCarloResult", "clopper_pearson_interval",
           "closed_loop_throw", "device_tolerance", "dispersion_ellipse", "open_loop_release", "run_monte_carlo",
           "sensitivity_ranking", "wilson_interval"]

FloatArray = NDArray[np.float64]
Simulator = Callable[..., dict[str, Any]]

#: Samples per chunk: the unit of work and of seeding (results depend on it, not on workers).
DEFAULT_CHUNK = 2000
#: Pitches flown (and, closed loop, simulated) together between two progress reports within a
#: chunk. Each pitch's flight is independent of the others', so the split changes no result
#: (tests/test_montecarlo.py checks byte-identical outputs). 500: the per-call cost of the
#: compiled kernels stays within the timing noise (tools/time_progress_batch.py, interleaved in one
#: process on a loaded 2-core machine: +1 % for 10,000 open-loop and 2,000 closed-loop pitches,
#: median of 5, runs spreading −4 % to +14 %; 250 measured +12 % and +20 % open loop in two runs).
PROGRESS_BATCH = 500
_OUTPUTS = ("plate_x", "plate_z", "release_speed", "strike", "violated")


class MonteCarloError(ValueError):
    """A Monte Carlo run cannot be done as asked (the message says what to change)."""


# ---------------------------------------------------------------------------------------
# Result
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """The outcome of :func:`run_monte_carlo` (SI units; :meth:`summary` in analysts' units).

    Attributes
    ----------
    n, seed : int
    engine : str
    strike_count : int
    strike_probability : float
    strike_interval : (float, float)
        Confidence interval of the strike probability (``interval`` method, ``confidence``).
    reached_rate : float
        Fraction of pitches that reached the front of the plate.
    violation_rate : float
        Fraction of throws that exceeded a limit of the arm.
    violation_interval : (float, float)
    plate_mean : ndarray (2,)
        Mean (plate_x, plate_z) [m] of the pitches that reached the plate.
    plate_cov : ndarray (2, 2)
        Their covariance [m²].
    ellipse : dict
        95 % ellipse (:func:`dispersion_ellipse`) [m, rad].
    release_speed : dict
        ``mean``, ``std``, ``p05``, ``p50``, ``p95`` [m/s].
    sensitivity : list of dict
        :func:`sensitivity_ranking` of the varied inputs.
    target : (float, float)
        The plan's predicted plate location [m].
    outputs : dict of ndarray
        Per-pitch ``plate_x``, ``plate_z``, ``release_speed``, ``strike``, ``violated``.
    inputs : dict of ndarray
        Per-pitch varied inputs in the uncertainty file's units.
    confidence : float
    interval : str
    """

    n: int
    seed: int
    engine: str
    strike_count: int
    strike_probability: float
    strike_interval: tuple[float, float]
    reached_rate: float
    violation_rate: float
    violation_interval: tuple[float, float]
    plate_mean: FloatArray
    plate_cov: FloatArray
    ellipse: dict[str, float]
    release_speed: dict[str, float]
    sensitivity: list[dict[str, Any]]
    target: tuple[float, float]
    outputs: dict[str, NDArray[Any]] = field(repr=False)
    inputs: dict[str, FloatArray] = field(repr=False)
    confidence: float = 0.95
    interval: str = "wilson"

    @property
    def sigma_x(self) -> float:
        """Standard deviation of plate_x [m]."""
        return float(math.sqrt(self.plate_cov[0, 0]))

    @property
    def sigma_z(self) -> float:
        """Standard deviation of plate_z [m]."""
        return float(math.sqrt(self.plate_cov[1, 1]))

    def to_dataframe(self) -> Any:
        """One row per pitch (pandas): ``plate_x``, ``plate_z`` (ft), ``release_speed`` (mph) and
        ``type`` ("S"/"B") as Statcast's columns, ``violated``, then the varied inputs by their
        uncertainty-file names and units; :meth:`summary` in ``attrs``."""
        from pitchbot.io import dataframe
        from pitchbot.units import FT, MPH

        o = self.outputs
        cols: dict[str, Any] = {"plate_x": np.asarray(o["plate_x"]) / FT, "plate_z": np.asarray(o["plate_z"]) / FT,
                                "release_speed": np.asarray(o["release_speed"]) / MPH,
                                "type": np.where(np.asarray(o["strike"], dtype=bool), "S", "B"),
                                "violated": np.asarray(o["violated"], dtype=bool)}
        cols.update({k: np.asarray(v) for k, v in self.inputs.items() if np.ndim(v) == 1})
        return dataframe(cols, **self.summary())

    def summary(self) -> dict[str, Any]:
        """Plain numbers for JSON and the terminal: inches, mph, degrees, rates."""
        from pitchbot.units import IN, MPH

        return {
            "n": self.n, "seed": self.seed, "engine": self.engine,
            "strike_probability": self.strike_probability,
            "strike_interval": list(self.strike_interval), "confidence": self.confidence,
            "interval": self.interval, "reached_rate": self.reached_rate,
            "violation_rate": self.violation_rate, "violation_interval": list(self.violation_interval),
            "plate_x_mean_in": float(self.plate_mean[0] / IN), "plate_z_mean_in": float(self.plate_mean[1] / IN),
            "plate_x_bias_in": float((self.plate_mean[0] - self.target[0]) / IN),
            "plate_z_bias_in": float((self.plate_mean[1] - self.target[1]) / IN),
            "sigma_x_in": self.sigma_x / IN, "sigma_z_in": self.sigma_z / IN,
            "ellipse95_in": {"semi_major": self.ellipse["semi_major"] / IN,
                             "semi_minor": self.ellipse["semi_minor"] / IN,
                             "angle_deg": math.degrees(self.ellipse["angle"])},
            "release_speed_mph": {k: v / MPH for k, v in self.release_speed.items()},
            "sensitivity": [dict(r) for r in self.sensitivity],
        }


# ---------------------------------------------------------------------------------------
# Simulators
# ---------------------------------------------------------------------------------------
_BALL = ("ball.mass_oz", "ball.circumference_in", "ball.drag_factor", "ball.lift_factor")
_AIR = ("environment.temperature_f", "environment.wind_x_mph", "environment.wind_y_mph", "environment.wind_z_mph")
#: Planes through the plate region on which the track is sampled for the rulebook call
#: (as :func:`pitchbot.ball.flight.fly_batch` with ``track=24``: spacing < 5 cm).
_TRACK = 24


def _flight_params(ball: Ball, env: Environment, s: Samples) -> tuple[FlightParams, FloatArray]:
    """Per-sample flight parameters, built as arrays (no per-sample Ball/Environment objects).

    The same quantities :func:`pitchbot.ball.flight.flight_params` computes from a ball and an
    environment — K = ρ·A/(2m), the radius, ν and the wind — with the sampled mass, size,
    drag and lift factors, temperature (air density by Nathan's formula,
    :func:`pitchbot.ball.environment.air_density`, at the environment's pressure, humidity and
    elevation) and wind. Quantities the file does not set keep the given ball's and air's values.
    Returns the parameters and the radii (n,).
    """
    from pitchbot.ball import flight_kernels as core
    from pitchbot.ball.aero import NathanAero, kinematic_viscosity
    from pitchbot.ball.environment import air_density
    from pitchbot.units import G0, pa_to_mmhg

    n = s.n
    mass = s["ball.mass_oz"] if "ball.mass_oz" in s.active else np.full(n, ball.mass)
    circ = s["ball.circumference_in"] if "ball.circumference_in" in s.active else np.full(n, ball.circumference)
    radius = circ / (2.0 * math.pi)
    aero = ball.aero
    fields = {f.name: np.full(n, float(getattr(aero, f.name)))
              for f in dataclasses.fields(aero)}  # type: ignore[arg-type]  # every AeroModel is a dataclass
    if "ball.drag_factor" in s.active or "ball.lift_factor" in s.active:
        if not isinstance(aero, NathanAero):
            raise MonteCarloError(f"drag_factor and lift_factor scale Nathan's model; this ball uses "
                                  f"{type(aero).__name__}: fix them at 1 in the uncertainty file")
        fields["cd0"] = fields["cd0"] * s["ball.drag_factor"]
        fields["cd_spin"] = fields["cd_spin"] * s["ball.drag_factor"]
        fields["cl_a"] = fields["cl_a"] * s["ball.lift_factor"]
    temp = s["environment.temperature_f"] if "environment.temperature_f" in s.active else np.full(n, env.temperature)
    density = np.vectorize(air_density, excluded={"station"})(
        temp - 273.15, pa_to_mmhg(env.pressure), 100.0 * env.relative_humidity, env.elevation,
        station=env.pressure_is_station)
    wind = np.stack([s["environment.wind_x_mph"], s["environment.wind_y_mph"], s["environment.wind_z_mph"]],
                    axis=-1) + np.asarray(env.wind)
    prm = core.FlightParams(model=type(aero)(**fields), k=density * math.pi * radius**2 / (2.0 * mass),
                            radius=radius, nu=np.asarray(kinematic_viscosity(temp, density)), wind=wind, g=G0)
    return prm, radius


def _select(prm: FlightParams, b: slice) -> FlightParams:
    """The samples ``b`` of per-sample flight parameters (every field an array over the samples, as
    :func:`_flight_params` builds them)."""
    from pitchbot.ball import flight_kernels as core

    model = type(prm.model)(**{f.name: getattr(prm.model, f.name)[b]  # type: ignore[arg-type]
                               for f in dataclasses.fields(prm.model)})  # type: ignore[arg-type]
    return core.FlightParams(model=model, k=prm.k[b], radius=prm.radius[b], nu=prm.nu[b], wind=prm.wind[b], g=prm.g)


def _fly(p: FloatArray, v: FloatArray, w: FloatArray, s: Samples, batter: Batter, ball: Ball,
         env: Environment, progress: Callable[[int], None] | None = None
         ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Fly every sample (vectorised RK4, :func:`pitchbot.ball.flight_kernels.rk4_batch`) and call the strikes.

    With nothing of the ball or air sampled this is :func:`pitchbot.ball.flight.fly_batch`; with
    per-sample parameters the compiled core is called directly, on the same planes (chosen
    from the whole chunk's largest ball). Flown :data:`PROGRESS_BATCH` samples at a time, with
    ``progress(k)`` after each batch: each ball's flight depends only on its own inputs.
    """
    from pitchbot.ball import flight_kernels as core
    from pitchbot.ball.flight import fly_batch
    from pitchbot.field.geometry import PLATE_FRONT_Y, PLATE_MID_Y, PLATE_REAR_Y
    from pitchbot.field.zone import rulebook_distance

    batches = [slice(i, min(i + PROGRESS_BATCH, s.n)) for i in range(0, s.n, PROGRESS_BATCH)]
    parts: list[tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]] = []
    if not any(k in s.active for k in _BALL + _AIR):
        for b in batches:
            bf = fly_batch(p[b], v[b], w[b], ball=ball, env=env, on_miss="nan", track=_TRACK)
            assert bf.track is not None  # asked for with track=_TRACK
            parts.append((bf.plate_x, bf.plate_z, bf.track, bf.reached))
            if progress is not None:
                progress(b.stop)
        radius = np.full(s.n, ball.radius)
    else:
        prm, radius = _flight_params(ball, env, s)
        r_max = float(np.max(radius))
        track_y = tuple(np.linspace(PLATE_FRONT_Y + r_max + 0.01, -r_max - 0.01, _TRACK))
        planes = tuple(sorted({PLATE_FRONT_Y, PLATE_MID_Y, PLATE_REAR_Y} | set(track_y), reverse=True))
        front = planes.index(PLATE_FRONT_Y)
        for b in batches:
            res = core.rk4_batch(p[b], v[b], w[b], _select(prm, b), planes=planes, dt=1e-2, t_max=5.0)
            hit = np.isfinite(res.t[:, front])
            parts.append((np.where(hit, res.position[:, front, 0], np.nan),
                          np.where(hit, res.position[:, front, 2], np.nan),
                          res.position[:, [planes.index(y) for y in track_y], :], hit))
            if progress is not None:
                progress(b.stop)
    px, pz, track, reached = (np.concatenate(a) for a in zip(*parts))
    strike = np.zeros(s.n, dtype=bool)
    assert track is not None
    ok = reached & np.all(np.isfinite(track), axis=(1, 2))
    if ok.any():
        d = np.asarray(rulebook_distance(track[ok], batter.sz_bot, batter.sz_top))
        strike[ok] = d <= radius[ok]
    return px, pz, strike


_COMPONENTS: dict[tuple[str, bytes], dict[str, FloatArray]] = {}


def torque_components(plan: Plan) -> dict[str, FloatArray]:
    """The planned motion's joint torque split into parts linear in each uncertain design factor.

    Inverse dynamics is linear in every body's inertial parameters (mass with its first and
    second moments at a fixed centre of mass; the inertia tensor about the centre of mass),
    in the rotor inertias and in the friction coefficients (Siciliano et al. 2009, §7.2.1,
    the regressor form τ = Y(q, q̇, q̈)·π). So the torque of a perturbed arm is
    Σₖ fₖ·τₖ over these parts, each computed once here from parameter sets that keep only one
    part: body i's mass (com kept, inertia tensor zero), body i's inertia tensor (mass zero),
    rotor j's inertia, and friction. Shapes (T, 3) each; ``sum`` is the full torque.
    """
    from pitchbot.arm import dynamics as dyn
    from pitchbot.arm.params import ArmParams

    cache_key = (plan.design_toml, np.ascontiguousarray(plan.coefficients).tobytes() + np.asarray(plan.t).tobytes())
    if cache_key in _COMPONENTS:
        return _COMPONENTS[cache_key]
    arm = plan.arm
    t, q, dq, ddq = plan.t, plan.q, plan.dq, plan.ddq
    held = t <= plan.t_release
    out: dict[str, FloatArray] = {}

    def part(with_ball: bool, **keep: Any) -> FloatArray:
        p = arm.params(with_ball=with_ball)
        zero3, zero33 = np.zeros(3), np.zeros((3, 3, 3))
        prm = ArmParams.make(a2=float(p.a2), a3=float(p.a3), mass=keep.get("mass", zero3), com=p.com,
                             inertia=keep.get("inertia", zero33), rotor_inertia=keep.get("rotor", zero3),
                             gear_ratio=p.gear_ratio, gravity=float(p.gravity))
        return dyn.inverse_dynamics(prm, q, dq, ddq, friction=False)

    for wb in (True, False):
        p = arm.params(with_ball=wb)
        for i in range(3):
            m = np.zeros(3)
            m[i] = p.mass[i]
            inertia = np.zeros((3, 3, 3))
            inertia[i] = p.inertia[i]
            rot = np.zeros(3)
            rot[i] = p.rotor_inertia[i]
            for key, kw in ((f"mass{i}", {"mass": m}), (f"inertia{i}", {"inertia": inertia}),
                            (f"rotor{i}", {"rotor": rot})):
                value = part(wb, **kw)
                out[key] = np.where(held[:, None], out[key], value) if key in out else value
    out["friction"] = np.asarray(arm.friction_torque(dq))
    out["sum"] = sum((out[k] for k in out if k != "friction"), np.zeros_like(dq)) + out["friction"]
    if len(_COMPONENTS) > 8:
        _COMPONENTS.clear()
    _COMPONENTS[cache_key] = out
    return out


def _violations(plan: Plan, s: Samples, dq_release: FloatArray) -> NDArray[np.bool_]:
    """Whether the planned motion, on each sampled arm and motors, exceeds a drive limit.

    Torque: the motor torque of the planned motion on the sampled arm (:func:`torque_components`,
    gearbox efficiency by :func:`pitchbot.arm.transmission.motor_torque`, the peak over the motion
    by :func:`pitchbot.analysis.torque_kernels.peak_motor_torque`) against the peak torque scaled
    by the sampled torque-constant factor. Speed: the joint speed at the (perturbed) release
    against the joint speed limit.
    """
    from pitchbot.analysis.torque_kernels import peak_motor_torque

    arm = plan.arm
    design = [k for k in s.active if k.startswith("design.")]
    available = np.asarray(arm.torque_peak_motor) * s["design.torque_constant_factor"]  # (n, 3)
    if design and set(design) != {"design.torque_constant_factor"}:
        c = torque_components(plan)
        fric = c["friction"]
        # twelve parts: 3 masses, 3 inertia tensors, 3 rotors, and each joint's friction alone
        # (its factor is per joint), so the torque is weights @ parts
        parts = np.stack([c[f"{k}{i}"] for k in ("mass", "inertia", "rotor") for i in range(3)]
                         + [np.where(np.arange(3) == j, fric, 0.0) for j in range(3)])  # (12, T, 3)
        weights = np.concatenate([s["design.body_mass_factor"], s["design.body_inertia_factor"],
                                  s["design.rotor_inertia_factor"], s["design.friction_factor"]], axis=1)  # (n, 12)
        peak = peak_motor_torque(weights, parts, plan.dq, arm.gear_ratio, arm.efficiency)  # (n, 3)
    else:
        peak = np.broadcast_to(np.max(np.abs(plan.tau_motor), axis=0), available.shape)
    over_torque = np.any(peak > available * (1 + 1e-9), axis=1)
    over_speed = np.any(np.abs(dq_release) > np.asarray(arm.dq_max), axis=1)
    return over_torque | over_speed


def open_loop_release(plan: Plan, samples: Samples, rng: np.random.Generator, *, batter: Batter, ball: Ball,
                      env: Environment, progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """The open-loop release simulator: the arm follows the plan, the errors enter at release.

    Per sample: the ball leaves at t_release + latency + jitter with the arm's state taken
    from the plan there (:attr:`pitchbot.planning.planner.Plan.trajectory`, exact), plus the joint
    position and speed errors; position p = FK(q), velocity R·J_P(q)·q̇ and — for a plan
    with the hand's spin — spin R·J_O(q)·q̇ (Statcast frame, R the base rotation), as the
    planner does. The ball (mass, size, drag, lift) and the air (temperature, wind) vary per
    sample; :func:`pitchbot.ball.flight.fly_batch` flies them all at once and the rulebook strike
    is called on the track through the plate. Design factors enter only the limit check
    (:func:`_violations`): an open-loop arm tracks the plan whatever its masses.

    The release jitter is the design's mechanism's (``Arm.release_mechanism``, drawn from
    ``rng``) unless the uncertainty file gives ``release.jitter_ms`` (then that overrides it):
    one source of truth with :func:`pitchbot.throwing.throw.throw`. An uncertainty with no
    quantities at all (``Uncertainty.none()``) varies nothing, the mechanism included.
    """
    arm = plan.arm
    traj = plan.trajectory
    jitter = samples["release.jitter_ms"]
    inputs = {}
    if samples.varied and "release.jitter_ms" not in samples.varied:
        mech = arm.release_mechanism
        jitter = jitter + mech.draw_dead_time(rng, samples.n) - mech.dead_time
        inputs["release.mechanism_delay_ms"] = jitter * 1e3  # drawn here: ranked with the file's inputs
    dt = samples["release.latency_ms"] + jitter
    t = plan.t_release + dt
    if np.any(t < 0) or np.any(t > traj.duration):
        raise MonteCarloError(f"release timing errors up to {np.max(np.abs(dt)) * 1e3:.3g} ms move the release "
                              "outside the planned motion: give smaller latency/jitter distributions")
    q, dq, _ = traj(t)
    q = q + samples["sensor.joint_position_noise_rad"]
    dq = dq + samples["sensor.joint_speed_noise_radps"]
    rot = arm.base_transform[:3, :3]
    jac = arm.jacobian(q)
    p = arm.to_statcast(arm.forward_kinematics(q))
    v = np.einsum("ij,nj->ni", rot, np.einsum("nij,nj->ni", jac[:, :3], dq))
    setting = plan.spin_setting
    if setting is not None and samples.varied:
        setting, drawn = device_tolerance(arm, setting, rng, samples.n)
        inputs.update(drawn)
    w = plan.ball_spin(q, dq, setting)
    px, pz, strike = _fly(p, v, w, samples, batter, ball, env, progress)
    return {"plate_x": px, "plate_z": pz, "release_speed": np.linalg.norm(v, axis=1), "strike": strike,
            "violated": _violations(plan, samples, dq), "inputs": inputs}


def device_tolerance(arm: Arm, setting: SpinSetting, rng: np.random.Generator, n: int
                     ) -> tuple[SpinSetting, dict[str, FloatArray]]:
    """``n`` spin-device settings drawn about ``setting`` within the device's tolerance.

    Normal errors of 1σ ``[spin_device] spin_rate_sd`` (relative) on the rate and
    ``axis_sd`` [rad] on each gimbal angle (tilt and gyro, independently). Returns the
    batched setting and the drawn errors as Monte Carlo inputs (rpm, deg) for the ranking.
    """
    dev = arm.spin_device
    assert dev is not None
    rate_err = dev.spin_rate_sd * rng.standard_normal(n)
    tilt_err, gyro_err = dev.axis_sd * rng.standard_normal((2, n))
    # a batch of settings: SpinSetting's fields broadcast (arm.spin_device.device_spin)
    drawn = SpinSetting(setting.rate * (1.0 + rate_err), setting.tilt + tilt_err,  # type: ignore[arg-type]
                        setting.gyro + gyro_err)  # type: ignore[arg-type]
    return drawn, {"spin_device.rate_error_rpm": setting.rpm * rate_err,
                   "spin_device.tilt_error_deg": np.degrees(tilt_err),
                   "spin_device.gyro_error_deg": np.degrees(gyro_err)}


def _half_width(d: Distribution | None) -> float:
    """Half-width of a uniform with the same standard deviation (√3·σ) in the quantity's unit."""
    return 0.0 if d is None else math.sqrt(3.0) * d.std


def closed_loop_throw(plan: Plan, samples: Samples, rng: np.random.Generator, *, batter: Batter, ball: Ball,
                      env: Environment, uncertainty: Uncertainty | None = None, trigger: str | None = None,
                      mechanism: ReleaseMechanism | None = None, progress: Callable[[int], None] | None = None
                      ) -> dict[str, Any]:
    """The closed-loop simulator: :func:`pitchbot.throwing.throw.throw_batch`, then the sampled ball and air.

    The closed-loop simulation draws its own plant and release imperfections from ``rng``,
    with spreads matched to the uncertainty file: the mass/inertia and friction errors as
    uniform half-widths √3·σ of the file's distributions; the release is the design's
    mechanism and the default trigger (:class:`pitchbot.throwing.configs.ReleaseConfig`), its
    jitter replaced by the file's ``release.jitter_ms`` σ if the file gives one, the latency
    bias a delay the trigger does not compensate; the sensors are the simulation's own encoder model
    (the file's joint-state errors at release are the open-loop stand-in for what the closed
    loop computes). The ball's state at separation is then flown with
    the sampled balls and air, exactly as in :func:`open_loop_release`.

    Violated: a joint over its speed limit or beyond its range during the throw (a drive at
    its torque limit is *saturated*: the loop clips the command and recovers). The
    simulation's own draws — gripper latency, plant factors — and the total saturation time
    are returned as extra ``inputs`` (``closed_loop.*``) so the sensitivity ranking covers them;
    a spin device's rate and gimbal errors are drawn as in the open loop (:func:`device_tolerance`).
    """
    try:
        from pitchbot.throwing import throw as throwing
    except ImportError:
        raise MonteCarloError("engine 'closed_loop' needs pitchbot.throwing.throw (the closed-loop simulation); "
                              "use engine='open_loop'") from None
    u = uncertainty or Uncertainty.none()
    d = u.distributions
    mass_err = min(0.5, max(_half_width(d.get("design.body_mass_factor")),
                            _half_width(d.get("design.body_inertia_factor"))))
    fric_err = min(0.9, _half_width(d.get("design.friction_factor")))
    bias = float(np.mean(samples["release.latency_ms"]))
    mech = mechanism if mechanism is not None else plan.arm.release_mechanism
    jit = d.get("release.jitter_ms")
    if jit is not None or not d:  # the file's jitter overrides; Uncertainty.none() varies nothing
        mech = mech.with_jitter(0.0 if jit is None else jit.std * 1e-3)
    release = throwing.ReleaseConfig(mechanism=mech, latency_bias=bias)
    if trigger is not None:
        release = dataclasses.replace(release, trigger=trigger)  # type: ignore[arg-type]  # ReleaseConfig validates it
    res = throwing.throw_batch(plan, samples.n, release=release,
                               plant=throwing.PlantConfig(mass_error=mass_err, friction_error=fric_err),
                               rng=rng, batter=batter, ball=ball, env=env, batch=PROGRESS_BATCH,
                               progress=None if progress is None else lambda k: progress(k // 2))
    drawn: dict[str, FloatArray] = {}
    w = res.spin
    setting = plan.spin_setting
    if setting is not None and samples.varied:
        # the device's own tolerance, as in the open loop; its error turns with the hand, taken at the
        # planned release pose (the simulated one differs from it by well under a milliradian)
        perturbed, drawn = device_tolerance(plan.arm, setting, rng, samples.n)
        q, dq = np.tile(plan.release.q, (samples.n, 1)), np.tile(plan.release.dq, (samples.n, 1))
        w = w + plan.ball_spin(q, dq, perturbed) - plan.ball_spin(q, dq)
    # half the count for the arm's simulation, half for the ball's flight (each about half the time)
    px, pz, strike = _fly(res.position, res.velocity, w, samples, batter, ball, env,
                          None if progress is None else lambda k: progress((samples.n + k) // 2))
    # a drive at its torque limit is saturated, not violated (the closed loop clips and recovers);
    # a violation is a joint over its speed limit or beyond its range
    violated = np.any(res.overspeed_time > 0, axis=1) | np.any(res.position_excess > 0, axis=1)
    inputs = {"closed_loop.latency_ms": np.asarray(res.latency) * 1e3,
              "closed_loop.saturation_ms": np.sum(res.saturation_time, axis=1) * 1e3}
    inputs.update({f"closed_loop.{k}_factor": np.asarray(v) for k, v in res.factors.items()})
    inputs.update(drawn)
    return {"plate_x": px, "plate_z": pz, "release_speed": res.release_speed, "strike": strike,
            "violated": violated, "inputs": inputs}


#: Simulators by name.
ENGINES: dict[str, Simulator] = {"open_loop": open_loop_release, "closed_loop": closed_loop_throw}


# ---------------------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------------------
def _resolve(engine: str | Simulator) -> tuple[str, Simulator]:
    if callable(engine):
        return getattr(engine, "__name__", "custom"), engine
    if engine not in ENGINES:
        raise MonteCarloError(f"unknown engine {engine!r}; use one of {', '.join(ENGINES)} or a function "
                              "simulate(plan, samples, rng, *, batter, ball, env) -> dict")
    return engine, ENGINES[engine]


def _chunk_task(task: tuple[Any, ...], report: Callable[[int], None] | None = None) -> dict[str, NDArray[Any]]:
    """One chunk: draw its samples, simulate, return outputs and varied inputs (module-level: picklable).

    ``report(k)``, if given, is passed on as the simulator's ``progress`` when it takes one.
    """
    plan, uncertainty, engine, batter, ball, env, seed, chunk, size = task
    _, sim = _resolve(engine)
    s = uncertainty.sample(size, seed=seed, chunk=chunk)
    kw: dict[str, Any] = {"batter": batter, "ball": ball, "env": env}
    if sim is closed_loop_throw:
        kw["uncertainty"] = uncertainty
    if report is not None and "progress" in inspect.signature(sim).parameters:
        kw["progress"] = report
    out = sim(plan, s, stream(seed, chunk, "simulator"), **kw)
    missing = [k for k in _OUTPUTS if k not in out]
    if missing:
        raise MonteCarloError(f"the simulator returned no {', '.join(missing)}: it must return {', '.join(_OUTPUTS)}")
    res = {k: np.asarray(out[k]) for k in _OUTPUTS}
    for k, v in res.items():
        if v.shape != (size,):
            raise MonteCarloError(f"the simulator's {k!r} has shape {v.shape}; expected ({size},)")
    res.update({f"in:{k}": s.raw[k] for k in s.varied})
    # inputs a simulator draws itself (e.g. the closed loop's latency and plant factors)
    res.update({f"in:{k}": np.asarray(v) for k, v in out.get("inputs", {}).items()})
    return res


def run_monte_carlo(plan: Plan, uncertainty: Uncertainty | None, n: int, *, seed: int,
                    engine: str | Simulator = "open_loop", batter: Batter | None = None, ball: Ball | None = None,
                    env: Environment | None = None, chunk_size: int = DEFAULT_CHUNK, workers: int | None = 1,
                    cluster: Any = None, progress: Callable[[int, int], None] | None = None,
                    confidence: float = 0.95, interval: str = "wilson") -> MonteCarloResult:
    """Throw ``plan`` ``n`` times under ``uncertainty`` and summarise (module docstring).

    Parameters
    ----------
    plan : pitchbot.Plan
    uncertainty : Uncertainty or None
        What varies (None: :meth:`Uncertainty.default`).
    n : int
        Pitches.
    seed : int
        Reproducibility: the same seed (and ``chunk_size``) gives the same result on any number
        of workers or machines.
    engine : {"open_loop", "closed_loop"} or callable
        The per-sample simulator (:data:`ENGINES`).
    batter, ball, env : optional
        Default: the plan's own (``plan.batter``, ``plan.ball``, ``plan.env``); a value given
        here wins. Ball and air are the nominal ones the uncertainty perturbs.
    chunk_size : int
        Samples per task.
    workers : int or None
        Local processes (1: this process; None: every core).
    cluster : str or dask.distributed.Client, optional
        Run the chunks on this Dask cluster instead (:func:`pitchbot.analysis.cluster.map_tasks`).
    progress : callable(done, total), optional
        Called with the pitches done so far and ``n``: every :data:`PROGRESS_BATCH` pitches in
        this process (``workers=1``), as chunks finish on other processes or a cluster. The
        count never goes down and ends at ``n``.
    confidence : float
    interval : {"wilson", "clopper-pearson"}

    Returns
    -------
    MonteCarloResult
    """
    from pitchbot.analysis.cluster import map_tasks
    from pitchbot.units import FT

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise MonteCarloError(f"n must be an integer ≥ 2 (pitches), got {n!r}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise MonteCarloError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if interval not in INTERVALS:
        raise MonteCarloError(f"interval must be one of {', '.join(INTERVALS)}, got {interval!r}")
    try:
        normal_quantile(confidence)
    except ValueError as exc:
        raise MonteCarloError(str(exc)) from None
    uncertainty = uncertainty if uncertainty is not None else Uncertainty.default()
    name, _ = _resolve(engine)
    batter = batter if batter is not None else plan.batter
    ball = ball if ball is not None else plan.ball
    env = env if env is not None else plan.env
    n = int(n)
    sizes = [min(chunk_size, n - i) for i in range(0, n, chunk_size)]
    tasks = [(plan, uncertainty, engine, batter, ball, env, int(seed), k, m) for k, m in enumerate(sizes)]
    parts = map_tasks(_chunk_task, tasks, workers=workers, address=cluster, progress=progress, sizes=sizes,
                      within=True)
    data = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    px, pz = data["plate_x"].astype(float), data["plate_z"].astype(float)
    strike, violated = data["strike"].astype(bool), data["violated"].astype(bool)
    reached = np.isfinite(px) & np.isfinite(pz)
    k = int(strike.sum())
    ci = INTERVALS[interval]
    if reached.sum() >= 2:
        pts = np.stack([px[reached], pz[reached]])
        mean, cov = pts.mean(axis=1), np.atleast_2d(np.cov(pts))
    else:
        mean, cov = np.full(2, np.nan), np.full((2, 2), np.nan)
    speed = data["release_speed"].astype(float)
    inputs = {key[3:]: v for key, v in data.items() if key.startswith("in:")}
    sens = sensitivity_ranking(varied_columns(inputs, tuple(inputs)), px, pz) if reached.sum() >= 3 else []
    return MonteCarloResult(
        n=n, seed=int(seed), engine=name, strike_count=k, strike_probability=k / n,
        strike_interval=ci(k, n, confidence), reached_rate=float(reached.mean()),
        violation_rate=float(violated.mean()), violation_interval=ci(int(violated.sum()), n, confidence),
        plate_mean=mean, plate_cov=cov,
        ellipse=dispersion_ellipse(cov) if np.all(np.isfinite(cov)) else {},
        release_speed={"mean": float(speed.mean()), "std": float(speed.std(ddof=1)),
                       "p05": float(np.percentile(speed, 5)), "p50": float(np.percentile(speed, 50)),
                       "p95": float(np.percentile(speed, 95))},
        sensitivity=sens, target=(float(plan.summary["plate_x"]) * FT, float(plan.summary["plate_z"]) * FT),
        outputs={"plate_x": px, "plate_z": pz, "release_speed": speed, "strike": strike, "violated": violated},
        inputs=inputs, confidence=confidence, interval=interval)

