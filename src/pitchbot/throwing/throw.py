"""Throw a planned pitch: closed-loop simulation, release, flight, and what went wrong.

:func:`throw` executes a plan (:func:`pitchbot.planning.planner.plan`) with real drives, sensors,
controller and gripper (:mod:`pitchbot.throwing.sim` has the models), separates the ball at the
instant the gripper actually opens, flies it (:func:`pitchbot.ball.flight.fly`) and compares the
pitch with the plan. :func:`throw_batch` runs N throws at once with per-throw
perturbations, for Monte Carlo. Design notes and the reasons for every default:
``docs/throw.md``.

The configuration objects are frozen dataclasses. Their defaults are the *documented
default imperfections*:

* plant (:class:`PlantConfig`): masses and inertias of the links, motors, gripper and rotors
  5 % above the nominal design, friction 20 % above it, a 1 kHz current loop, RK4 with one
  step per control period (0.5 ms, converged: ``docs/throw.md``); ``PlantConfig(true_arm=...)``
  puts another physical arm under the plan's controller;
* sensors (:class:`SensorConfig`): 2¹⁷-count encoders at the motor, velocity by filtered
  differentiation (500 Hz), no extra noise;
* controller (:class:`ControllerConfig`): computed torque with the nominal model at 2 kHz,
  one sample of computation delay, ω_n = 2π·20 rad/s, ζ = 1;
* release (:class:`ReleaseConfig`): the design's release mechanism (``[release_mechanism]``,
  :mod:`pitchbot.arm.release`) fired by the predicting trigger, its mean delay compensated.

Each has ``perfect()``: with all four perfect the simulated pitch reproduces the plan.
The configurations live in :mod:`pitchbot.throwing.configs`, the results in
:mod:`pitchbot.throwing.results`; both are re-exported here.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar, overload

import numpy as np
from numpy.typing import NDArray

from pitchbot.arm import drives
from pitchbot.arm import dynamics as dyn
from pitchbot.arm import release as rel
from pitchbot.arm.design import Arm
from pitchbot.arm.params import ArmParams
from pitchbot.throwing import sim as core
from pitchbot.throwing.configs import (
    CROSSOVER_CAP,
    ControllerConfig,
    PlantConfig,
    ReleaseConfig,
    SensorConfig,
    ThrowError,
)
from pitchbot.throwing.contact import check_contacts
from pitchbot.throwing.faults import Fault, FaultResult
from pitchbot.throwing.results import BatchThrowResult, Separation, SimulatedRelease, ThrowResult

if TYPE_CHECKING:
    from pitchbot.ball.ball import Ball
    from pitchbot.ball.environment import Environment
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import Plan

FloatArray = NDArray[np.float64]
_T = TypeVar("_T")

__all__ = [
    "BatchThrowResult",
    "ControllerConfig",
    "PlantConfig",
    "ReleaseConfig",
    "ReleasePlan",
    "SensorConfig",
    "Separation",
    "SimulatedRelease",
    "ThrowError",
    "ThrowResult",
    "aim_release",
    "cached_release_plan",
    "joint_bandwidths",
    "link_model",
    "per_plan",
    "physical_arm",
    "release_plan",
    "release_trigger",
    "throw",
    "throw_batch",
    "windup_stiffness",
]


# ----------------------------------------------------------------------------- building blocks
@dataclass(frozen=True)
class _Setup:
    """What :func:`throw` and :func:`throw_batch` share."""

    controller: ControllerConfig
    sensors: SensorConfig
    release: ReleaseConfig
    plant: PlantConfig
    rng: np.random.Generator
    arm: Arm
    plant_arm: Arm  # the physical robot: ``plant.true_arm`` or the plan's design
    batter: Batter
    ball: Ball
    env: Environment
    ctrl: core.ControlLaw
    ref: core.Reference  # the controller's: the motors' reference with the wind-up feed-forward
    link_ref: core.Reference  # the plan at the control samples (the links' reference)


#: Per-plan results that depend only on the plan and hashable configuration (the reference at the
#: control samples, the release plan with its 12 sensitivity flights): keyed by ``id(plan)``, each
#: entry dropped when its plan is garbage-collected. A plan is frozen, so these never go stale.
_PLAN_CACHE: dict[int, dict[Hashable, Any]] = {}


def per_plan(plan: Plan, key: Hashable, make: Callable[[], _T]) -> _T:
    """``make()`` computed once per ``plan`` and ``key`` (a repeated :func:`throw` of one plan
    skips the work); computed afresh, uncached, when ``key`` is not hashable."""
    try:
        hash(key)
    except TypeError:
        return make()
    entry = _PLAN_CACHE.get(id(plan))
    if entry is None:
        entry = _PLAN_CACHE[id(plan)] = {}
        weakref.finalize(plan, _PLAN_CACHE.pop, id(plan), None)
    if key not in entry:
        entry[key] = make()
    return entry[key]  # type: ignore[no-any-return]


def _setup(plan: Plan, controller: ControllerConfig | None, sensors: SensorConfig | None,
           release: ReleaseConfig | None, plant: PlantConfig | None, rng: np.random.Generator | int | None,
           batter: Batter | None, ball: Ball | None, env: Environment | None) -> _Setup:
    """Configs with defaults, the plan's arm and the physical one, batter, ball and air (unless
    given), the control law and the reference sampled at its rate."""
    controller = controller or ControllerConfig()
    plant = plant or PlantConfig()
    arm = plan.arm
    ctrl = per_plan(plan, ("control_law", controller), lambda: control_law(arm, controller))
    lead = (ctrl.delay + 0.5) * ctrl.period
    link_ref = per_plan(plan, ("reference", ctrl.period, plant.settle, lead, None),
                        lambda: reference_trajectory(arm, plan, ctrl.period, plant.settle, lead=lead))
    k = windup_stiffness(arm, controller)
    ref = link_ref if k is None else per_plan(
        plan, ("reference", ctrl.period, plant.settle, lead, tuple(k.tolist())),
        lambda: reference_trajectory(arm, plan, ctrl.period, plant.settle, lead=lead, windup=k))
    return _Setup(controller=controller, sensors=sensors or SensorConfig(), release=release or ReleaseConfig(),
                  plant=plant, rng=_rng(rng), arm=arm, plant_arm=physical_arm(plan, plant), batter=batter if batter is not None else plan.batter,
                  ball=ball if ball is not None else plan.ball, env=env if env is not None else plan.env,
                  ctrl=ctrl, ref=ref, link_ref=link_ref)


def _design_compliant(arm: Arm) -> bool:
    """Whether the design's ``[compliance]`` is enabled (the "design" defaults of the controller and trigger)."""
    return arm.compliance is not None and arm.compliance.enabled


def windup_stiffness(arm: Arm, cfg: ControllerConfig) -> FloatArray | None:
    """The joint stiffness k (3,) [N·m/rad] the wind-up feed-forward uses (``ControllerConfig.windup``):
    the gearbox's, in series with its link's bending hinge when the design's ``link_modes`` is on
    (:meth:`pitchbot.arm.compliance.Compliance.joint_stiffness`); None when it is off (always off
    without the design's ``[compliance]`` figures)."""
    on = _design_compliant(arm) if cfg.windup == "design" else bool(cfg.windup)
    if not on:
        return None
    if arm.compliance is None or arm.compliance.missing:
        raise ThrowError("ControllerConfig(windup=True) feeds forward the gearboxes' wind-up: the design needs "
                         "every joint's [compliance] figures")
    return arm.compliance.joint_stiffness()


def physical_arm(plan: Plan, plant: PlantConfig) -> Arm:
    """The arm the plant simulates: ``plant.true_arm``, or the plan's design.

    Raises :class:`ThrowError` if the true arm's gear ratios are not the plan's.
    """
    arm = plan.arm if plant.true_arm is None else plant.true_arm
    if not np.array_equal(arm.gear_ratio, plan.arm.gear_ratio):
        raise ThrowError(f"plant true_arm has gear ratios {arm.gear_ratio.tolist()}, the plan's design "
                         f"{plan.arm.gear_ratio.tolist()}: a true arm differs in what is built, not in its gearboxes")
    return arm


def reference_trajectory(arm: Arm, plan: Plan, period: float, settle: float, lead: float = 0.0,
                         windup: FloatArray | None = None) -> core.Reference:
    """The desired motion at the control samples.

    ``lead`` [s]: the command computed at t_k is held over [t_k + d·T, t_k + (d+1)·T] (d the
    computation delay), so the feed-forward acceleration and torque are taken at the middle of
    that interval, t_k + (d + ½)·T — the ZOH's half-sample lag and the delay compensated in
    the feed-forward (the feedback still compares with the reference at t_k).

    ``windup`` (3,) [N·m/rad]: the gearbox stiffnesses k of the wind-up feed-forward
    (``ControllerConfig.windup``): the position and velocity references become the motors',
    θ_d = q_d + τ_l/k and θ̇_d = q̇_d + τ̇_l/k, τ_l = B_l(q_d)q̈_d + C q̇_d + g the links' own inverse
    dynamics (no rotors, no friction: those act on the motors), with the ball while the plan
    holds it. For the elastic joint J_m θ̈ + k(θ − q) = τ, B_l q̈ + n = k(θ − q) (Spong 1987) this
    is the motor motion that puts the link exactly on the plan (the link angle is the flat
    output: De Luca and Book, "Robots with flexible elements", Springer Handbook of Robotics);
    τ̇_l by central differences of the exact plan (±10 µs).
    """
    traj = plan.trajectory
    duration = float(traj.duration)
    t_r = float(plan.release.t)
    K = math.floor((duration + settle) / period) + 1
    t = (np.arange(K) * period).astype(float)

    def sample(times: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        times = np.maximum(times, 0.0)  # before t = 0 the arm holds its start pose (the plan starts at rest)
        inside = times <= duration
        q, dq, ddq = (np.empty((len(times), 3)) for _ in range(3))
        q[inside], dq[inside], ddq[inside] = traj(times[inside])
        q[~inside], dq[~inside], ddq[~inside] = traj(np.array([duration]))[0][0], 0.0, 0.0
        return q, dq, ddq

    q, dq, ddq = sample(t)
    q_ff, dq_ff, ddq_ff = sample(t + lead) if lead else (q, dq, ddq)
    held = t <= t_r  # the plan has the ball on the tip for t ≤ t_release
    held_p, free_p = arm.dynamics_model(with_ball=True), arm.dynamics_model(with_ball=False)
    tau_ff, g_d, inertia = (np.empty((K, 3)) for _ in range(3))
    for mask, p in ((held, held_p), (~held, free_p)):
        if mask.any():
            tau_ff[mask] = dyn.inverse_dynamics(p, q_ff[mask], dq_ff[mask], ddq_ff[mask])
            g_d[mask] = dyn.gravity_torque(p, q[mask])
            inertia[mask] = np.diagonal(dyn.mass_matrix(p, q[mask]), axis1=-2, axis2=-1)
    if windup is not None:
        k = np.asarray(windup, dtype=float)
        if k.shape != (3,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
            raise ThrowError(f"windup stiffness must be 3 finite numbers > 0 N·m/rad, got {windup!r}")
        h = 1e-5
        link_held, link_free = (link_model(arm.params(with_ball=b)) for b in (True, False))

        def deflection(times: FloatArray) -> FloatArray:
            qs, dqs, ddqs = sample(times)
            tau = np.empty((K, 3))
            for mask, p in ((held, link_held), (~held, link_free)):  # the sample's ball state, not the shifted time's
                if mask.any():
                    tau[mask] = dyn.inverse_dynamics(p, qs[mask], dqs[mask], ddqs[mask])
            return tau / k

        q = q + deflection(t)
        dq = dq + (deflection(t + h) - deflection(t - h)) / (2.0 * h)
    return core.Reference(q, dq, ddq_ff, tau_ff, g_d, inertia, held)


def link_model(p: ArmParams) -> ArmParams:
    """The links alone of ``p``: no rotor inertia, no friction (both are the motors' in the
    elastic-joint model, :mod:`pitchbot.arm.compliance`)."""
    z = np.zeros(3)
    return ArmParams.make(a2=p.a2, a3=p.a3, mass=p.mass, com=p.com, inertia=p.inertia, rotor_inertia=z,
                          gear_ratio=p.gear_ratio, viscous=z, coulomb=z, gravity=p.gravity)


def joint_bandwidths(arm: Arm, cfg: ControllerConfig) -> FloatArray:
    """Each joint's closed-loop natural frequency f_n [Hz] (3,): ``cfg.bandwidth_hz``, capped on a
    compliant design by ``cfg.crossover_cap`` (:class:`ControllerConfig`).

    Above its gearbox mode a joint's motor moves alone, so the feedback, scaled by the whole joint
    inertia J_m + J_l, crosses over on the motor near f_c = 2ζ f_n (1 + J_l/J_m) (docs/throw.md); the
    cap keeps f_c ≤ cap × the two-inertia mode f_0 = √(k(1/J_m + 1/J_l))/2π, J_m, J_l at the design's
    release pose (:func:`gearbox_inertias`): f_n ≤ cap·f_0/(2ζ(1 + J_l/J_m)).
    """
    from pitchbot.arm.compliance import natural_frequency

    f_n = np.full(3, float(cfg.bandwidth_hz))
    cap = cfg.crossover_cap
    if cap == "design":
        cap = CROSSOVER_CAP if _design_compliant(arm) else None
    if cap is None:
        return f_n
    if arm.compliance is None or arm.compliance.missing:
        raise ThrowError("ControllerConfig(crossover_cap=...) caps the gains below the gearbox modes: the design "
                         "needs every joint's [compliance] figures")
    k, j_m, j_l = gearbox_inertias(arm)
    f_0 = natural_frequency(k, j_m, j_l) / (2.0 * math.pi)
    return np.asarray(np.minimum(f_n, float(cap) * f_0 / (2.0 * cfg.damping * (1.0 + j_l / j_m))), dtype=float)


def control_law(arm: Arm, cfg: ControllerConfig) -> core.ControlLaw:
    """The controller ``cfg`` for the design ``arm`` (:class:`pitchbot.throwing.sim.ControlLaw`): per-joint
    gains (:func:`joint_bandwidths`), the nominal models (prepared), the notch if any."""
    w_n = 2.0 * math.pi * joint_bandwidths(arm, cfg)
    kp, kd = w_n * w_n, 2.0 * cfg.damping * w_n  # ControllerConfig.gains, per joint
    notch = None
    quality = cfg.notch_q
    if quality == "design":
        c = arm.compliance
        quality = c.notch_q if c is not None and c.enabled else None
    if quality is not None:
        if arm.compliance is None or arm.compliance.missing:
            raise ThrowError("ControllerConfig(notch_q=...) notches the gearbox modes: the design needs every "
                             "joint's [compliance] figures")
        k, j_m, _ = gearbox_inertias(arm)
        notch = np.stack([k, j_m, np.full(3, float(quality))], axis=1)
    # the nominal models prepared here, once, not on every simulate() of this law
    return core.ControlLaw(law=cfg.law, kp=kp, kd=kd, nominal_held=dyn.prepare(arm.params(with_ball=True)),
                           nominal_free=dyn.prepare(arm.params(with_ball=False)),
                           gear_ratio=arm.gear_ratio, efficiency=arm.efficiency, period=1.0 / cfg.rate_hz,
                           delay=cfg.delay_samples, notch=notch)


def sensor_model(arm: Arm, cfg: SensorConfig, period: float) -> core.SensorModel:
    res = None if cfg.counts_per_rev is None else 2.0 * math.pi / (cfg.counts_per_rev * arm.gear_ratio)
    alpha = None if cfg.velocity_filter_hz is None else 1.0 - math.exp(-2.0 * math.pi * cfg.velocity_filter_hz * period)
    return core.SensorModel(resolution=res, noise_counts=cfg.noise_counts, velocity_alpha=alpha)


def plant_factors(cfg: PlantConfig, n: int, rng: np.random.Generator | None) -> dict[str, FloatArray]:
    """Perturbation factors, (n, 3) each: deterministic 1 + e (rng None) or uniform in [1 − e, 1 + e]."""
    out = {}
    for name, e in (("mass", cfg.mass_error), ("inertia", cfg.mass_error), ("rotor", cfg.mass_error),
                    ("viscous", cfg.friction_error), ("coulomb", cfg.friction_error)):
        out[name] = np.full((n, 3), 1.0 + e) if rng is None else 1.0 + e * rng.uniform(-1.0, 1.0, (n, 3))
    if not cfg.coulomb:
        out["coulomb"] = np.zeros((n, 3))
    return out


def plant_drive(arm: Arm, cfg: PlantConfig, factors: dict[str, FloatArray], *, joint_torque_input: bool = False
           ) -> core.Drive:
    free = core.scale_params(arm.params(with_ball=False), **factors)
    held = core.add_point_mass(free, arm.payload.ball_mass)
    delta_b = None
    if cfg.armature_only:
        im3, kr3 = free.rotor_inertia[..., 2], free.gear_ratio[..., 2]
        delta_b = np.zeros(np.shape(im3) + (3, 3))
        delta_b[..., 1, 1] = -im3
        delta_b[..., 1, 2] = delta_b[..., 2, 1] = -kr3 * im3
    tc = 0.0 if cfg.current_bandwidth_hz is None else 1.0 / (2.0 * math.pi * cfg.current_bandwidth_hz)
    drive = core.Drive(voltage=voltage_rows(arm) if cfg.voltage_limit else None,
                       held=held, free=free, gear_ratio=arm.gear_ratio, efficiency=arm.efficiency,
                       torque_peak=np.array([m.torque_peak for m in arm.motors]),
                       speed_max=np.array([m.speed_max for m in arm.motors]), current_time_constant=tc,
                       speed_band=cfg.speed_band, delta_b=delta_b, joint_torque_input=joint_torque_input)
    return compliant_drive(arm, cfg, drive) if is_compliant(arm, cfg) else drive


def _prepared(drive: core.Drive) -> core.Drive:
    """``drive`` with its true models prepared (:func:`pitchbot.arm.dynamics.prepare`) once, for repeated simulations."""
    from dataclasses import replace

    return replace(drive, held=dyn.prepare(drive.held), free=dyn.prepare(drive.free))


def gearbox_inertias(arm: Arm) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per joint (3,) the design's joint stiffness k [N·m/rad], motor inertia J_m = k_r²·I_m and the
    link's own inertia J_l = B_l,jj (no rotors) at the release pose, ball in the hand [kg·m²]: the
    two-inertia model of each joint (:mod:`pitchbot.arm.compliance`) the crossover cap and the notch
    are set on. k is the gearbox's, in series with its link's bending hinge when the design's
    ``link_modes`` is on (:meth:`pitchbot.arm.compliance.Compliance.joint_stiffness`): with the tubes'
    modes the joint's lowest mode is the series one (docs/throw.md, "How stiff the tubes must be")."""
    assert arm.compliance is not None
    nominal = arm.params(with_ball=True)
    j_m = nominal.gear_ratio ** 2 * nominal.rotor_inertia
    j_l = np.diagonal(dyn.mass_matrix(link_model(nominal), np.asarray(arm.release_q, dtype=float)))
    return arm.compliance.joint_stiffness(), np.asarray(j_m, dtype=float), np.asarray(j_l, dtype=float)


def is_compliant(arm: Arm, cfg: PlantConfig) -> bool:
    """Whether ``cfg`` asks for the compliant plant of ``arm`` (``PlantConfig.compliance``)."""
    if cfg.compliance is None:
        return arm.compliance is not None and arm.compliance.enabled
    if cfg.compliance and arm.compliance is None:
        raise ThrowError("PlantConfig(compliance=True) needs the design's gearbox figures: add a [compliance] "
                         "table to the design file (pitchbot.arm.compliance) or use compliance=False")
    if cfg.compliance and arm.compliance is not None and arm.compliance.missing:
        j = arm.compliance.missing[0]
        raise ThrowError(f"PlantConfig(compliance=True): joint {j} has no gearbox stiffness in the design: name a "
                         f"catalog_gearbox in [motor.{j}] or add [compliance.{j}] with its figures")
    return bool(cfg.compliance)


def compliant_drive(arm: Arm, cfg: PlantConfig, drive: core.Drive) -> core.Drive:
    """``drive`` with the design's gearbox compliance (:func:`pitchbot.throwing.sim.compliant`): stiffness
    (the gearbox's, in series with the link's bending hinge when ``cfg.link_modes``, the design's by
    default: :meth:`pitchbot.arm.compliance.Compliance.joint_stiffness`) × ``cfg.stiffness_scale``, backlash (unless ``cfg.backlash`` is off), and the damper c = 2ζ√(k·J_red) of
    :func:`pitchbot.arm.compliance.damping_coefficient` with the nominal motor inertia k_r²·I_m and
    the link's own diagonal inertia B_l,jj at the design's release pose, ball in the hand."""
    from pitchbot.arm.compliance import damping_coefficient

    c = arm.compliance
    assert c is not None  # is_compliant checked it
    _, j_m, j_l = gearbox_inertias(arm)
    if cfg.link_modes and not any(x is not None for x in c.tubes):
        raise ThrowError("PlantConfig(link_modes=True) needs the links' tubes: add [compliance.link.2] and/or "
                         "[compliance.link.3] to the design file (pitchbot.arm.compliance)")
    k = c.joint_stiffness(cfg.link_modes) * cfg.stiffness_scale  # the gearbox, in series with the link's hinge
    backlash = np.asarray(c.backlash) if cfg.backlash else np.zeros(3)
    return core.compliant(drive, k, damping_coefficient(c.damping_ratio, k, j_m, j_l), backlash)


# ----------------------------------------------------------------------------- the release
@dataclass(frozen=True, eq=False)
class ReleasePlan:
    """The release of one plan with one mechanism, prepared once (SI).

    Attributes
    ----------
    mechanism : ReleaseMechanism
    force_needed : float
        m_b |a − g| on the planned path at the planned release [N].
    separation_extra : float
        Opening time before the ball separates, t_o (1 − F_need/F_h) [s].
    compensate : float
        The delay the trigger fires ahead of the planned release [s].
    plate_jacobian : ndarray, shape (2, 6)
        ∂(plate_x, plate_z)/∂(q, q̇) at the planned release [m/rad, m·s/rad].
    plate_rate : ndarray, shape (2,)
        ∂(plate_x, plate_z)/∂t_release along the plan [m/s].
    """

    mechanism: rel.ReleaseMechanism
    force_needed: float
    separation_extra: float
    compensate: float
    plate_jacobian: FloatArray
    plate_rate: FloatArray

    @property
    def timing_sensitivity(self) -> float:
        """|∂plate/∂t| [m/s]: the plate miss per second of separation-time error."""
        return float(np.linalg.norm(self.plate_rate))


def release_plan(plan: Plan, cfg: ReleaseConfig, *, ball: Ball | None = None, env: Environment | None = None
                 ) -> ReleasePlan:
    """The mechanism, its separation force and delay, and the plate's sensitivities for ``plan``."""
    from pitchbot.ball.flight import fly_batch

    arm = plan.arm
    mech = cfg.resolve(arm.release_mechanism)
    if mech.kind == "spring_catch" and cfg.trigger != "position":
        raise ThrowError("a spring catch is tripped by the arm's position: use trigger='position' "
                         f"(got {cfg.trigger!r}) or another mechanism")
    t_r = float(plan.release.t)
    q, dq, ddq = (x[0] for x in plan.trajectory(np.array([t_r])))
    f_need = float(rel.force_needed(arm.jacobian(q), arm.jacobian_dot(q, dq), dq, ddq, arm.payload.ball_mass)[0])
    try:
        extra = mech.opening_time * rel.opening_fraction(mech, f_need)
    except ValueError as exc:
        raise ThrowError(str(exc)) from None
    comp = rel.effective_delay(mech, f_need) if cfg.latency_nominal is None else cfg.latency_nominal
    # central differences of the plate crossing in the release state (steps ~1e-6 of the scale)
    x0 = np.concatenate([q, dq])
    steps = np.concatenate([np.full(3, 1e-5), np.full(3, 1e-4)])
    xs = np.vstack([x0 + sgn * np.diag(steps)[i] for i in range(6) for sgn in (1.0, -1.0)])
    p, v, w = _ball_state(arm, plan, xs[:, :3], xs[:, 3:])
    b = fly_batch(p, v, w, ball=ball if ball is not None else plan.ball, env=env if env is not None else plan.env)
    plate = np.stack([b.plate_x, b.plate_z], axis=-1).reshape(6, 2, 2)
    jac = ((plate[:, 0] - plate[:, 1]) / (2.0 * steps[:, None])).T
    rate = jac @ np.concatenate([dq, ddq])
    return ReleasePlan(mechanism=mech, force_needed=f_need, separation_extra=extra, compensate=float(comp),
                       plate_jacobian=jac, plate_rate=rate)


def cached_release_plan(plan: Plan, cfg: ReleaseConfig, *, ball: Ball, env: Environment) -> ReleasePlan:
    """:func:`release_plan`, computed once per plan, release configuration, ball and air (:func:`per_plan`)."""
    return per_plan(plan, ("release_plan", cfg, ball, env), lambda: release_plan(plan, cfg, ball=ball, env=env))


def release_trigger(plan: Plan, cfg: ReleaseConfig, rp: ReleasePlan, ref: core.Reference, ctrl: core.ControlLaw,
                    delay: FloatArray) -> core.Trigger:
    """The trigger of ``cfg.trigger`` for ``plan`` (:class:`pitchbot.throwing.sim.Trigger`)."""
    t_r = float(plan.release.t)
    t_cmd = t_r - rp.compensate
    arm_time = t_cmd - 0.02  # armed 20 ms ahead: long after the wind-up, before any error matters
    if cfg.trigger == "time":
        return core.Trigger(mode="time", delay=delay, t_fire=t_cmd)
    if cfg.trigger == "position":
        q_c, dq_c, _ = (x[0] for x in plan.trajectory(np.array([t_cmd])))
        j = int(np.argmax(np.abs(dq_c))) if cfg.trigger_joint is None else cfg.trigger_joint - 1
        return core.Trigger(mode="position", delay=delay, joint=j, threshold=float(q_c[j]),
                            direction=float(np.sign(dq_c[j]) or 1.0), arm_time=arm_time)
    d = rp.plate_rate
    gain = rp.plate_jacobian.T @ d / float(d @ d)
    return core.Trigger(mode="predict", delay=delay, arm_time=arm_time, gain=gain, t_target=t_r,
                        compensate=rp.compensate, ready=ctrl.delay)


#: Iterations of :func:`aim_release` (each one nominal closed-loop throw and flight); it stops early once
#: the nominal miss is below :data:`AIM_TOLERANCE`.
AIM_ITERATIONS = 4
#: The nominal plate miss [m] at which :func:`aim_release` stops (0.01 in).
AIM_TOLERANCE = 2.54e-4


def _aims_at_model(arm: Arm, cfg: ReleaseConfig) -> bool:
    return _design_compliant(arm) if cfg.aim == "design" else cfg.aim == "model"


def _aim(su: _Setup, plan: Plan, rp: ReleasePlan) -> ReleasePlan:
    """``rp`` with its compensated delay calibrated on the design's nominal compliant model
    (``ReleaseConfig.aim``): the nominal closed-loop throw's plate miss Δp moves the fire time by
    d·Δp/|d|² (d = ∂plate/∂t, the least-squares time shift of the predicting trigger), repeated
    (a fixed-point iteration) until the miss is below :data:`AIM_TOLERANCE`; the best iterate is kept."""
    from dataclasses import replace

    from pitchbot.ball.flight import fly_batch
    from pitchbot.units import FT

    arm = su.arm
    if arm.compliance is None or arm.compliance.missing:
        raise ThrowError("ReleaseConfig(aim='model') calibrates the trigger on the design's compliant model: the "
                         "design needs every joint's [compliance] figures")
    nominal = replace(su.plant, mass_error=0.0, friction_error=0.0, true_arm=None, compliance=True)
    drive = plant_drive(arm, nominal, plant_factors(nominal, 1, None))
    sens = sensor_model(arm, replace(su.sensors, noise_counts=0.0), su.ctrl.period)
    delay = np.array([rp.mechanism.dead_time + rp.separation_extra])  # the mean: no jitter
    target = np.array([plan.summary["plate_x"], plan.summary["plate_z"]]) * FT
    d = rp.plate_rate
    best, best_miss = rp, math.inf
    for _ in range(AIM_ITERATIONS):
        trig = release_trigger(plan, su.release, rp, su.ref, su.ctrl, delay)
        s = core.simulate(drive, su.ctrl, sens, su.ref, su.ref.q[0][None], su.ref.dq[0][None], None,
                          substeps=su.plant.substeps, dq_limit=arm.dq_max, trigger=trig)
        assert s.t_separation is not None
        if not np.isfinite(s.t_separation[0]):
            raise ThrowError(f"aiming the {su.release.trigger} trigger on the nominal compliant model: it never "
                             "released the ball (use ReleaseConfig(aim='plan'))")
        q_rel, dq_rel = s.q_release, s.dq_release
        _, _, _, dvec, _ = _separate(arm, rp, q_rel, dq_rel, _ddq_at(plan, s.t_separation), su.ball.radius)
        pos, vel, spin = _ball_state(arm, plan, q_rel, dq_rel)
        b = fly_batch(pos, vel + arm.vector_to_statcast(dvec), spin, ball=su.ball, env=su.env)
        miss = np.array([b.plate_x[0], b.plate_z[0]]) - target
        if not np.all(np.isfinite(miss)):
            raise ThrowError("aiming the trigger on the nominal compliant model: its ball never reached the plate")
        if float(np.linalg.norm(miss)) < best_miss:
            best, best_miss = rp, float(np.linalg.norm(miss))
        if best_miss < AIM_TOLERANCE:
            break
        rp = replace(rp, compensate=rp.compensate + float(d @ miss / (d @ d)))
    return best


def _aimed_release_plan(su: _Setup, plan: Plan) -> ReleasePlan:
    """The release plan :func:`throw` and :func:`throw_batch` fire with: :func:`cached_release_plan`, aimed on the
    nominal compliant model when the configuration asks (:func:`_aim`), the aim once per plan and configuration
    (:func:`per_plan`). The aim is deterministic (the nominal model, no noise, the mean delay: the key holds what
    it reads), and its nominal throws and flights took a tenth of a 1,000-throw compliant batch."""
    from dataclasses import replace

    rp = cached_release_plan(plan, su.release, ball=su.ball, env=su.env)
    if not _aims_at_model(su.arm, su.release):
        return rp
    nominal = replace(su.plant, mass_error=0.0, friction_error=0.0, true_arm=None, compliance=True)
    key = ("aim", su.controller, replace(su.sensors, noise_counts=0.0), su.release, nominal, su.ball, su.env)
    return per_plan(plan, key, lambda: _aim(su, plan, rp))


def aim_release(plan: Plan, *, controller: ControllerConfig | None = None, sensors: SensorConfig | None = None,
                release: ReleaseConfig | None = None, plant: PlantConfig | None = None) -> ReleasePlan:
    """The release of ``plan`` as :func:`throw` uses it: :func:`release_plan`, and with
    ``ReleaseConfig(aim="model")`` (the default once the design's compliance is enabled) its
    delay calibrated on the design's nominal compliant model, so that the trigger aims at the
    link state the motor encoders do not see (``docs/throw.md``)."""
    su = _setup(plan, controller, sensors, release, plant, None, None, None, None)
    rp = release_plan(plan, su.release, ball=su.ball, env=su.env)
    return _aim(su, plan, rp) if _aims_at_model(su.arm, su.release) else rp


def _separate(arm: Arm, rp: ReleasePlan, q: FloatArray, dq: FloatArray, ddq: FloatArray, ball_radius: float
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per throw (..., 3): force needed [N], its unit direction and Δv (base frame), Δω bound."""
    f, u = rel.force_needed(arm.jacobian(q), arm.jacobian_dot(q, dq), dq, ddq, arm.payload.ball_mass)
    dv, dw = rel.separation_residual(rp.mechanism, f, arm.payload.ball_mass, ball_radius)
    return f, u, dv, u * dv[..., None], dw


def _ddq_at(plan: Plan, t: FloatArray) -> FloatArray:
    """q̈ at separation, taken from the plan: the loop tracks it within a few per cent, and the
    force it sets moves Δv (eq. 2 of :mod:`pitchbot.arm.release`, ~0.06 m/s) by less than 1 mm/s."""
    return plan.trajectory(np.minimum(t, float(plan.trajectory.duration)))[2]


def voltage_rows(arm: Arm) -> FloatArray:
    """The plant's voltage-limit constants (3, 7): the named motor + drive of each joint
    (:func:`pitchbot.arm.drives.voltage_row`), unlimited on a joint without drive data."""
    rows = core.unlimited_voltage()
    for j, m in enumerate(arm.motors):
        if m.drive_train is not None:
            rows[j] = drives.voltage_row(m.drive_train.motor, m.drive_train.drive)
    return rows


def _rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(0 if rng is None else rng)


def _ball_state(arm: Arm, plan: Plan, q: FloatArray, dq: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Ball position, velocity and spin in the Statcast frame from the true joint state (..., 3)."""
    position = arm.to_statcast(arm.forward_kinematics(q))
    velocity = arm.vector_to_statcast(arm.tip_velocity(q, dq))
    # the hand's J_O·q̇ at the true release state, plus the spin device's planned setting if any
    return position, velocity, plan.ball_spin(q, dq)


def _violations(arm: Arm, s: core.SimResult, i: int, period: float) -> list[str]:
    out = []
    lo, hi = arm.q_min, arm.q_max
    for j in range(3):
        if s.q_max_reached[i, j] > hi[j]:
            out.append(f"joint {j + 1} position reached {s.q_max_reached[i, j]:.4f} rad, beyond its upper limit "
                       f"{hi[j]:.4f} rad by {s.q_max_reached[i, j] - hi[j]:.4f} rad")
        if s.q_min_reached[i, j] < lo[j]:
            out.append(f"joint {j + 1} position reached {s.q_min_reached[i, j]:.4f} rad, beyond its lower limit "
                       f"{lo[j]:.4f} rad by {lo[j] - s.q_min_reached[i, j]:.4f} rad")
        if s.saturated_samples[i, j]:
            out.append(f"joint {j + 1} motor torque saturated at ±{arm.motors[j].torque_peak:g} N·m for "
                       f"{s.saturated_samples[i, j] * period * 1e3:.1f} ms")
        if s.voltage_saturated_samples[i, j]:
            out.append(f"joint {j + 1} motor torque limited by the bus voltage (back-EMF at speed) for "
                       f"{s.voltage_saturated_samples[i, j] * period * 1e3:.1f} ms")
        if s.overspeed_samples[i, j]:
            out.append(f"joint {j + 1} motor above its maximum speed for {s.overspeed_samples[i, j] * period * 1e3:.1f} ms")
        elif s.joint_speed_samples[i, j]:
            out.append(f"joint {j + 1} above its joint speed limit {arm.dq_max[j]:.4g} rad/s for "
                       f"{s.joint_speed_samples[i, j] * period * 1e3:.1f} ms")
        if abs(s.dq_end[i, j]) > 0.05:
            out.append(f"joint {j + 1} still moving at {s.dq_end[i, j]:.3f} rad/s at the end of the "
                       "simulation: the follow-through did not stop")
    return out


# ----------------------------------------------------------------------------- public API
@overload
def throw(plan: Plan, *, controller: ControllerConfig | None = ..., sensors: SensorConfig | None = ...,
          release: ReleaseConfig | None = ..., plant: PlantConfig | None = ...,
          rng: np.random.Generator | int | None = ..., batter: Batter | None = ..., ball: Ball | None = ...,
          env: Environment | None = ..., fault: None = ...) -> ThrowResult: ...
@overload
def throw(plan: Plan, *, controller: ControllerConfig | None = ..., sensors: SensorConfig | None = ...,
          release: ReleaseConfig | None = ..., plant: PlantConfig | None = ...,
          rng: np.random.Generator | int | None = ..., batter: Batter | None = ..., ball: Ball | None = ...,
          env: Environment | None = ..., fault: Fault) -> FaultResult: ...
@overload
def throw(plan: Plan, *, controller: ControllerConfig | None = ..., sensors: SensorConfig | None = ...,
          release: ReleaseConfig | None = ..., plant: PlantConfig | None = ...,
          rng: np.random.Generator | int | None = ..., batter: Batter | None = ..., ball: Ball | None = ...,
          env: Environment | None = ..., fault: Sequence[Fault]) -> list[FaultResult]: ...
def throw(plan: Plan, *, controller: ControllerConfig | None = None, sensors: SensorConfig | None = None,
          release: ReleaseConfig | None = None, plant: PlantConfig | None = None,
          rng: np.random.Generator | int | None = None, batter: Batter | None = None, ball: Ball | None = None,
          env: Environment | None = None, fault: Fault | Sequence[Fault] | None = None
          ) -> ThrowResult | FaultResult | list[FaultResult]:
    """Simulate one throw of ``plan`` in closed loop and fly the ball.

    Parameters
    ----------
    plan : pitchbot.planning.planner.Plan
        Uses ``trajectory``, ``release``, ``summary``, ``arm``, ``request`` and the batter,
        ball and air it records.
    controller, sensors, release, plant : config, optional
        Defaults: the documented default imperfections (module docstring); ``X.perfect()``
        for an ideal component.
    rng : numpy.random.Generator or int, optional
        Draws the gripper jitter and sensor noise; an int seeds one; default seed 0 (a
        given call is reproducible).
    batter, ball, env : optional
        Who the pitch is called for and the ball and air it is flown with; default the plan's
        own (``plan.batter``, ``plan.ball``, ``plan.env``). A value given here wins.
    fault : pitchbot.throwing.faults.Fault or sequence of them, optional
        A fault during the throw: the result is then a
        :class:`~pitchbot.throwing.faults.FaultResult` (:mod:`pitchbot.throwing.faults`); a
        sequence gives one per fault, all from the same nominal throw.

    Returns
    -------
    ThrowResult, or FaultResult (list of them) with ``fault``

    Raises
    ------
    ThrowError
        Bad configuration.
    pitchbot.PlanError
        A plan without a design.
    pitchbot.ball.flight.FlightError
        The simulated ball never reaches the plate (the message says why).
    """
    from pitchbot.ball.flight import fly

    su = _setup(plan, controller, sensors, release, plant, rng, batter, ball, env)
    arm, ctrl, ref, gen = su.arm, su.ctrl, su.ref, su.rng
    factors = plant_factors(su.plant, 1, None)  # the plant's true parameters (fixed, not drawn: rng None)
    drive = per_plan(plan, ("plant_drive", su.plant), lambda: _prepared(plant_drive(su.plant_arm, su.plant, factors)))
    rp = _aimed_release_plan(su, plan)
    delay = np.maximum(rp.mechanism.draw_dead_time(gen, 1) + rp.separation_extra + su.release.latency_bias, 0.0)
    trig = release_trigger(plan, su.release, rp, ref, ctrl, delay)
    q0, dq0 = ref.q[0][None], ref.dq[0][None]
    s = core.simulate(drive, ctrl, sensor_model(arm, su.sensors, ctrl.period), ref, q0, dq0, None,
                      substeps=su.plant.substeps, dq_limit=arm.dq_max, rng=gen, record=True, trigger=trig)
    rec = s.record
    assert rec is not None and s.t_separation is not None and s.t_fire is not None
    if not np.isfinite(s.t_separation[0]):
        raise ThrowError(f"the {su.release.trigger} trigger never released the ball: the arm did not reach "
                         "its trigger condition (check the plan, or use trigger='time')")
    t_sep, t_cmd = float(s.t_separation[0]), float(s.t_fire[0])
    q_rel, dq_rel = s.q_release[0], s.dq_release[0]
    f, u, dv, dvec, dw = _separate(su.plant_arm, rp, q_rel, dq_rel, _ddq_at(plan, np.array([t_sep]))[0],
                                   su.ball.radius)
    p, v, w = _ball_state(su.plant_arm, plan, q_rel, dq_rel)
    v_ball = v + arm.vector_to_statcast(dvec)
    flight = fly(p, v_ball, w, ball=su.ball, env=su.env, method="auto")  # compiled RK4, DOP853 to 1e-6 in
    assert s.dq_motor_release is not None
    elastic = v - arm.vector_to_statcast(arm.tip_velocity(q_rel, s.dq_motor_release[0]))
    sep = Separation(t=t_sep, t_fire=t_cmd, tip_velocity=v, force_needed=float(f), force_holding=rp.mechanism.holding_force,
                     direction=arm.vector_to_statcast(u), velocity_residual=float(dv), spin_residual=float(dw),
                     elastic_velocity=elastic)
    rel_ = SimulatedRelease(t=t_sep, t_command=t_cmd, q=q_rel, dq=dq_rel, position=p, velocity=v_ball, spin=w)
    contacts = check_contacts(su.plant_arm, s.t, rec["q"][:, 0])
    result = ThrowResult(
        plan=plan, arm=arm, batter=su.batter, t=s.t, q=rec["q"][:, 0], dq=rec["dq"][:, 0], q_desired=su.link_ref.q.copy(),
        dq_desired=su.link_ref.dq.copy(), q_measured=rec["q_meas"][:, 0], dq_estimated=rec["dq_est"][:, 0],
        tau_command=rec["u"][:, 0], tau_motor=rec["tau_ref"][:, 0], tau_applied=rec["tau_joint"][:, 0],
        release=rel_, flight=flight, violations=_violations(arm, s, 0, ctrl.period) + contacts.messages(),
        configs={"controller": su.controller, "sensors": su.sensors, "release": su.release, "plant": su.plant},
        sim=s, ball=su.ball, env=su.env, separation=sep, contacts=contacts)
    if fault is None:
        return result
    from pitchbot.throwing import faults

    def rerun(t_separation: float) -> core.SimResult:  # the same closed loop, the ball leaving at t_separation
        return core.simulate(drive, ctrl, sensor_model(arm, su.sensors, ctrl.period), ref, q0, dq0,
                             np.array([t_separation]), substeps=su.plant.substeps, dq_limit=arm.dq_max,
                             rng=gen, record=True)

    kp, kd = su.controller.gains
    # after the fault the physical arm moves (PlantConfig.true_arm), rigid: faults.py's model
    pf = faults.post_fault_plant(su.plant_arm, plant_factors=factors, kp=kp, kd=kd,
                                 voltage_rows=voltage_rows(arm) if su.plant.voltage_limit else core.unlimited_voltage())
    out = [faults.run_fault(result, f, plant=pf, rerun=rerun, ball_state=lambda q, dq: _ball_state(su.plant_arm, plan, q, dq))
           for f in ([fault] if isinstance(fault, Fault) else fault)]
    return out[0] if isinstance(fault, Fault) else out


def throw_batch(plan: Plan, n: int, *, controller: ControllerConfig | None = None,
                sensors: SensorConfig | None = None, release: ReleaseConfig | None = None,
                plant: PlantConfig | None = None, rng: np.random.Generator | int | None = None,
                perturb: bool = True, batter: Batter | None = None, ball: Ball | None = None,
                env: Environment | None = None, chunk: int = 4096, batch: int | None = None,
                progress: Callable[[int], None] | None = None) -> BatchThrowResult:
    """Simulate ``n`` throws of ``plan`` at once (Monte Carlo), each with its own imperfections.

    Per throw: the release mechanism's dead time (its distribution), sensor noise, and — with
    ``perturb`` — the true masses, inertias, rotor inertias and friction (factors uniform in
    1 ± ``mass_error`` / ``friction_error``, see :class:`PlantConfig`). With ``perturb=False``
    every throw has the plant of :func:`throw`, so with no jitter and no noise each throw
    equals :func:`throw`'s.

    Parameters
    ----------
    plan : Plan
    n : int
        Number of throws (≥ 1).
    controller, sensors, release, plant, rng, batter, ball, env
        As for :func:`throw` (batter, ball and air default to the plan's own).
    perturb : bool
    chunk : int
        Throws simulated together (memory ~ chunk × 0.5 kB per state array; with sensor
        noise also the chunk's noise, drawn before its loop: samples × chunk × 24 B, 137 MB
        for 1,400 samples × 4,096 throws).
    batch : int, optional
        Simulate at most this many throws at a time, for ``progress``, when that changes no
        result: without sensor noise no throw's simulation draws random numbers, and each
        depends only on its own plant and release (with noise the throws of a chunk share
        the generator's stream, so the chunk stays whole).
    progress : callable(k), optional
        Called with the throws simulated so far, after each batch (the flight follows).

    Returns
    -------
    BatchThrowResult
    """
    from pitchbot.ball.flight import fly_batch
    from pitchbot.field.zone import is_strike

    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ThrowError(f"n must be a positive integer number of throws, got {n!r}")
    su = _setup(plan, controller, sensors, release, plant, rng, batter, ball, env)
    arm, ctrl, ref, gen = su.arm, su.ctrl, su.ref, su.rng
    sens = sensor_model(arm, su.sensors, ctrl.period)
    factors = plant_factors(su.plant, n, gen if perturb else None)
    rp = _aimed_release_plan(su, plan)
    latency = np.maximum(rp.mechanism.draw_dead_time(gen, n) + rp.separation_extra + su.release.latency_bias, 0.0)
    parts = []
    step = chunk if batch is None or su.sensors.noise_counts > 0 else max(1, min(chunk, int(batch)))
    for i0 in range(0, n, step):
        sl = slice(i0, min(n, i0 + step))
        m = sl.stop - sl.start
        drive = plant_drive(su.plant_arm, su.plant, {k: v[sl] for k, v in factors.items()})
        trig = release_trigger(plan, su.release, rp, ref, ctrl, latency[sl])
        parts.append(core.simulate(drive, ctrl, sens, ref, np.tile(ref.q[0], (m, 1)), np.tile(ref.dq[0], (m, 1)),
                                   None, substeps=su.plant.substeps, dq_limit=arm.dq_max, rng=gen, trigger=trig))
        if progress is not None:
            progress(sl.stop)

    def cat(name: str) -> FloatArray:
        return np.concatenate([getattr(s, name) for s in parts])

    q_rel, dq_rel = cat("q_release"), cat("dq_release")
    t_sep, t_fire = cat("t_separation"), cat("t_fire")
    if not np.all(np.isfinite(t_sep)):
        raise ThrowError(f"the {su.release.trigger} trigger never released the ball in "
                         f"{int(np.sum(~np.isfinite(t_sep)))} of {n} throws (use trigger='time')")
    _, _, _, dvec, _ = _separate(su.plant_arm, rp, q_rel, dq_rel, _ddq_at(plan, t_sep), su.ball.radius)
    p, v, w = _ball_state(su.plant_arm, plan, q_rel, dq_rel)
    v = v + arm.vector_to_statcast(dvec)
    bf = fly_batch(p, v, w, ball=su.ball, env=su.env, on_miss="nan", track=24)
    strike = np.zeros(n, dtype=bool)
    assert bf.track is not None  # asked for with track=24
    ok = bf.reached & np.all(np.isfinite(bf.track), axis=(1, 2))
    if ok.any():
        strike[ok] = np.asarray(is_strike(bf.track[ok], su.batter.sz_bot, su.batter.sz_top,
                                          ball_radius=su.ball.radius, rule="rulebook"))
    T = ctrl.period
    K = len(ref.q)
    excess = np.maximum(np.maximum(cat("q_max_reached") - arm.q_max, arm.q_min - cat("q_min_reached")), 0.0)
    return BatchThrowResult(
        t_separation=t_sep, latency=latency, position=p, velocity=v, spin=w, plate_x=bf.plate_x,
        plate_z=bf.plate_z, strike=strike, tracking_rms=np.sqrt(cat("sq_error_sum") / K),
        tracking_max=cat("max_abs_error"), saturation_time=cat("saturated_samples") * T,
        voltage_saturation_time=cat("voltage_saturated_samples") * T,
        overspeed_time=cat("overspeed_samples") * T, joint_speed_time=cat("joint_speed_samples") * T,
        position_excess=excess, factors=factors, plan_summary=dict(plan.summary), t_fire=t_fire)
