"""The four configurations of a simulated throw: controller, sensors, release, plant.

Frozen dataclasses validated on construction (:class:`ThrowError` names the bad value).
Their defaults are the documented default imperfections (:mod:`pitchbot.throwing.throw`,
``docs/throw.md``); each has ``perfect()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from pitchbot.arm.design import Arm
from pitchbot.arm.release import CATALOGUE, ReleaseMechanism

__all__ = ["CROSSOVER_CAP", "DEFAULT_TRIGGER", "TRIGGERS", "ControllerConfig", "PlantConfig", "ReleaseConfig", "SensorConfig", "ThrowError"]


class ThrowError(ValueError):
    """A throw that cannot be simulated as asked (bad configuration or plan)."""


def _positive(name: str, value: Any, *, allow_none: bool = False, allow_zero: bool = False) -> None:
    if value is None and allow_none:
        return
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        need = "≥ 0" if allow_zero else "> 0"
        raise ThrowError(f"{name} must be a finite number {need}{' or None' if allow_none else ''}, got {value!r}")


#: The default crossover cap of a compliant design's joints (``ControllerConfig.crossover_cap``): the
#: feedback's crossover on the motor alone at most the gearbox mode. It lowers only joint 3 (to 10 Hz:
#: its link is 11× its motor, its crossover at 20 Hz twice its mode); at 20 Hz it held the elbow in a
#: limit cycle through its backlash at 80 and 90 mph (docs/throw.md).
CROSSOVER_CAP = 1.0


@dataclass(frozen=True)
class ControllerConfig:
    """The joint controller.

    Attributes
    ----------
    law : {"computed_torque", "pd_gravity"}
        Computed torque with the nominal model (Siciliano §8.5.2), or the baseline PD +
        gravity compensation + plan feed-forward (:mod:`pitchbot.throwing.sim`).
    bandwidth_hz : float
        Closed-loop natural frequency f_n [Hz]: ω_n = 2π f_n, K_P = ω_n², K_D = 2ζω_n.
        20 Hz: a decade below the 2 kHz sampling and well below the 1 kHz current loop,
        so the 1.5 samples of delay cost ~15° of phase at the ≈ 2ω_n crossover.
    damping : float
        ζ (1 = critically damped: no overshoot toward the joint limits in the follow-through).
    rate_hz : float
        Sampling rate [Hz] (default 2 kHz, a common servo position-loop rate).
    delay_samples : int
        Computation delay, 0 or 1 sample (default 1: the command computed from the sample at
        t_k is applied at t_k+1).
    notch_q : float, None or "design"
        A notch filter of quality Q on each joint's torque command at its gearbox mode (the
        two-inertia frequency of the design's ``[compliance]`` figures at the measured pose,
        :class:`pitchbot.throwing.sim.ControlLaw`); None = no notch; "design" (default): the
        design's ``[compliance] notch_q`` when its compliance is enabled, else none.
    windup : bool or "design"
        Feed forward the gearboxes' wind-up: the feedback compares the motor encoders with the
        motor-side reference θ_d = q_d + τ_l(q_d, q̇_d, q̈_d)/k (and θ̇_d its derivative), τ_l the
        links' inverse dynamics along the plan and k the design's gearbox stiffness: the motor
        angle that puts an elastic joint's link on the plan (Spong 1987's reduced model solved
        for the motor angle; the link angle is its flat output: De Luca and Book, "Robots with
        flexible elements", Springer Handbook of Robotics). Without it the controller holds the motors, not the links, on the plan and the links lag by τ_l/k.
        "design" (default): on when the design's compliance is enabled, else off.
    crossover_cap : float, None or "design"
        On a compliant design, lower a joint's bandwidth until its feedback's crossover on the
        motor alone, 2ζ f_n (1 + J_l/J_m), is at most this fraction of its gearbox mode
        (:func:`pitchbot.throwing.throw.joint_bandwidths`); None = every joint at
        ``bandwidth_hz``; "design" (default): :data:`CROSSOVER_CAP` when the design's compliance
        is enabled, else none.
    """

    law: Literal["computed_torque", "pd_gravity"] = "computed_torque"
    bandwidth_hz: float = 20.0
    damping: float = 1.0
    rate_hz: float = 2000.0
    delay_samples: int = 1
    notch_q: float | Literal["design"] | None = "design"
    windup: bool | Literal["design"] = "design"
    crossover_cap: float | Literal["design"] | None = "design"

    def __post_init__(self) -> None:
        if self.law not in ("computed_torque", "pd_gravity"):
            raise ThrowError(f"controller law must be 'computed_torque' or 'pd_gravity', got {self.law!r}")
        _positive("controller bandwidth_hz", self.bandwidth_hz)
        _positive("controller damping", self.damping)
        _positive("controller rate_hz", self.rate_hz)
        if self.notch_q != "design":
            _positive("controller notch_q", self.notch_q, allow_none=True)
        if self.crossover_cap != "design":
            _positive("controller crossover_cap", self.crossover_cap, allow_none=True)
        if self.windup not in (True, False, "design"):
            raise ThrowError(f"controller windup must be True, False or 'design', got {self.windup!r}")
        if self.delay_samples not in (0, 1):
            raise ThrowError(f"controller delay_samples must be 0 or 1, got {self.delay_samples!r}")
        if self.bandwidth_hz > self.rate_hz / 10:
            raise ThrowError(f"controller bandwidth {self.bandwidth_hz:g} Hz is above a tenth of the sampling "
                             f"rate {self.rate_hz:g} Hz: lower the bandwidth or raise rate_hz")

    @classmethod
    def perfect(cls, **changes: Any) -> ControllerConfig:
        """No computation delay (other defaults unchanged)."""
        return cls(**{"delay_samples": 0, **changes})

    @property
    def gains(self) -> tuple[float, float]:
        """(K_P [1/s²], K_D [1/s])."""
        wn = 2.0 * math.pi * self.bandwidth_hz
        return wn * wn, 2.0 * self.damping * wn


@dataclass(frozen=True)
class SensorConfig:
    """Joint encoders and velocity estimation.

    Attributes
    ----------
    counts_per_rev : int or None
        Encoder counts per motor revolution (default 2¹⁷ = 131072, a common 17-bit absolute
        servo encoder); None = exact position.
    noise_counts : float
        Gaussian position noise before quantisation [counts rms] (default 0).
    velocity_filter_hz : float or None
        Cut-off of the first-order low-pass on the differentiated tracking error [Hz]
        (default 500 Hz); None = the true velocity is measured.
    """

    counts_per_rev: int | None = 2**17
    noise_counts: float = 0.0
    velocity_filter_hz: float | None = 500.0

    def __post_init__(self) -> None:
        if self.counts_per_rev is not None and (not isinstance(self.counts_per_rev, int)
                                                or self.counts_per_rev < 4):
            raise ThrowError(f"counts_per_rev must be an integer ≥ 4 or None, got {self.counts_per_rev!r}")
        _positive("sensor noise_counts", self.noise_counts, allow_zero=True)
        _positive("velocity_filter_hz", self.velocity_filter_hz, allow_none=True)
        if self.noise_counts > 0 and self.counts_per_rev is None:
            raise ThrowError("noise_counts is in encoder counts: give counts_per_rev too")

    @classmethod
    def perfect(cls) -> SensorConfig:
        """Exact position and velocity."""
        return cls(counts_per_rev=None, noise_counts=0.0, velocity_filter_hz=None)


#: The release triggers (:class:`ReleaseConfig`).
TRIGGERS = ("time", "position", "predict")
#: The default trigger: the best of the three in the closed-loop Monte Carlo (docs/throw.md).
DEFAULT_TRIGGER = "predict"


@dataclass(frozen=True)
class ReleaseConfig:
    """The release: which mechanism lets go of the ball and what tells it to (``docs/throw.md``).

    The mechanism's figures (dead time, jitter, opening, holding force) are the design's own
    (``Arm.release_mechanism``, the design file's ``[release_mechanism]``, cited in
    :mod:`pitchbot.arm.release`): the one source of the release's defaults for :func:`throw`,
    :func:`throw_batch`, the Monte Carlo and ``verify``.

    Attributes
    ----------
    trigger : {"time", "position", "predict"}
        "time": the open command at the planned release minus the mechanism's mean delay;
        "position": a hardware position-compare on one joint's encoder at the angle the plan
        has at that instant; "predict": from the measured joint state, fire when the predicted
        plate crossing reaches the target, compensating the mean delay
        (:class:`pitchbot.throwing.sim.Trigger`). Default :data:`DEFAULT_TRIGGER`.
    mechanism : ReleaseMechanism, optional
        Instead of the design's.
    latency : float, optional
        Override the mechanism's mean dead time [s].
    jitter : float, optional
        Override its spread: half-width of a uniform spread [s] (``pitchbot throw --jitter-ms``).
    latency_nominal : float, optional
        The delay the trigger compensates [s]; default the mechanism's mean (plus its opening
        to separation, :func:`pitchbot.arm.release.effective_delay`).
    trigger_joint : int, optional
        The position trigger's joint (1–3); default the fastest at the planned release.
    latency_bias : float
        Mean delay above what the trigger compensates (a calibration residual) [s].
    aim : {"plan", "model", "design"}
        What the compensated delay aims at. "plan": the planned release state (the delay is the
        mechanism's, :func:`pitchbot.arm.release.effective_delay`). "model": also the elastic
        state the motor encoders cannot see: the trigger is calibrated on a throw of the
        design's NOMINAL compliant model (nominal masses and friction, the design's gearbox
        figures, the same controller, no jitter), its plate miss turned into a release-time
        shift along ∂plate/∂t (:func:`pitchbot.throwing.throw.aim_release`). "design"
        (default): "model" when the design's compliance is enabled, else "plan".
    """

    trigger: Literal["time", "position", "predict"] = DEFAULT_TRIGGER  # type: ignore[assignment]
    mechanism: ReleaseMechanism | None = None
    latency: float | None = None
    jitter: float | None = None
    latency_nominal: float | None = None
    trigger_joint: int | None = None
    latency_bias: float = 0.0
    aim: Literal["plan", "model", "design"] = "design"

    def __post_init__(self) -> None:
        if self.aim not in ("plan", "model", "design"):
            raise ThrowError(f"release aim must be 'plan', 'model' or 'design', got {self.aim!r}")
        if self.trigger not in TRIGGERS:
            raise ThrowError(f"release trigger must be one of {', '.join(TRIGGERS)}, got {self.trigger!r}")
        _positive("release latency", self.latency, allow_none=True, allow_zero=True)
        _positive("release jitter", self.jitter, allow_none=True, allow_zero=True)
        _positive("release latency_nominal", self.latency_nominal, allow_none=True, allow_zero=True)
        if self.jitter is not None and self.latency is not None and self.jitter > self.latency > 0:
            raise ThrowError(f"release jitter {self.jitter:g} s exceeds the latency {self.latency:g} s: the "
                             "gripper cannot open before it is told to")
        if not math.isfinite(self.latency_bias):
            raise ThrowError(f"release latency_bias must be finite, got {self.latency_bias!r}")
        if self.trigger_joint is not None and self.trigger_joint not in (1, 2, 3):
            raise ThrowError(f"trigger_joint must be 1, 2 or 3, got {self.trigger_joint!r}")

    @classmethod
    def perfect(cls) -> ReleaseConfig:
        """Instant, exact separation at the planned time (an ideal switch, time-triggered)."""
        return cls(trigger="time", mechanism=CATALOGUE["ideal"], latency=0.0, jitter=0.0)

    def resolve(self, design_mechanism: ReleaseMechanism) -> ReleaseMechanism:
        """The mechanism used: this config's or the design's, with the overrides applied."""
        m = self.mechanism or design_mechanism
        if self.latency is not None:
            m = replace(m, dead_time=self.latency)
        if self.jitter is not None:
            m = replace(m, jitter=self.jitter / math.sqrt(3.0), jitter_dist="uniform")
        return m


@dataclass(frozen=True)
class PlantConfig:
    """The true arm and drives, and how they are integrated.

    Attributes
    ----------
    mass_error : float
        Model error of every mass and inertia except the ball's (links, motor stators,
        gripper, rotors): in :func:`throw` the true values are (1 + mass_error) × nominal; in
        :func:`throw_batch` each body's mass and inertia and each rotor get an independent
        factor uniform in [1 − e, 1 + e]. Default 0.05.
    friction_error : float
        The same for viscous and Coulomb friction (default 0.2: friction is known worse).
    current_bandwidth_hz : float or None
        −3 dB bandwidth of the current (torque) loop [Hz], a first-order lag (default 1 kHz);
        None = ideal.
    substeps : int
        RK4 steps per control period (default 1: 0.5 ms at 2 kHz; the release velocity is
        then converged to < 1e-8 and the plate location to < 1e-4 in, see ``tests/test_sim.py``
        and ``tests/test_throw.py``; the cost is proportional to it).
    settle : float
        Time simulated after the plan ends [s], to see the arm stop (default 0.25 s).
    armature_only : bool
        Drop the rotor's off-diagonal inertia terms (I_m3 in B22, k_r3·I_m3 in B23), as MuJoCo's
        diagonal armature does (default False).
    coulomb : bool
        Include Coulomb friction (default True).
    speed_band : float
        Driving torque fades to zero over this fraction of the motor's maximum speed
        beyond it (default 0.05).
    voltage_limit : bool
        Limit each joint's delivered motor torque to what its drive's bus voltage allows at the
        motor speed (back-EMF and resistance, :mod:`pitchbot.arm.drives`) where the design names
        its motor and drive (default True); joints without drive data keep the rectangle.
    true_arm : Arm, optional
        The physical robot, when it is not the plan's design: its links, stators, gripper,
        rotors, friction, motors and drives (and its kinematics, for where the ball leaves)
        make the plant, while the controller, its feed-forward and the release trigger keep
        the plan's model. For example the truth of an identification study thrown with a plan
        made on the design file or on the identified one (``docs/identification.md``). The
        ``mass_error`` and ``friction_error`` factors apply on top of it: give 0 for exactly
        this arm. Its gear ratios must be the plan's (the controller reads the joint angle
        from the motor encoder through them). Default: the plan's own design.
    compliance : bool or None
        A compliant drive train (gearbox stiffness, damping and backlash, the motors as their
        own bodies: :mod:`pitchbot.arm.compliance`, :mod:`pitchbot.throwing.sim`) with the design's
        ``[compliance]`` figures. None (default): as the design file's ``enabled`` says (rigid
        for a design without the table); True: compliant (the design must have the table);
        False: rigid.
    stiffness_scale : float
        Multiplies every spring of the compliant plant, gearbox and link hinge alike (a study knob;
        default 1).
    backlash : bool
        Keep the design's gearbox backlash in the compliant plant (default True; False: a
        backlash-free spring-damper).
    link_modes : bool or None
        Include the links' first bending modes in the compliant plant (each tube's root hinge in
        series with its gearbox, :mod:`pitchbot.arm.compliance`). None (default): the design's
        ``[compliance] link_modes`` (true when it gives the tubes); False: the gearboxes alone.
    """

    mass_error: float = 0.05
    friction_error: float = 0.2
    current_bandwidth_hz: float | None = 1000.0
    substeps: int = 1
    settle: float = 0.25
    armature_only: bool = False
    coulomb: bool = True
    speed_band: float = 0.05
    voltage_limit: bool = True
    true_arm: Arm | None = field(default=None, repr=False)  # repr: a whole design would drown the figures
    compliance: bool | None = None
    stiffness_scale: float = 1.0
    backlash: bool = True
    link_modes: bool | None = None

    def __post_init__(self) -> None:
        if self.true_arm is not None and not isinstance(self.true_arm, Arm):
            raise ThrowError(f"plant true_arm must be a pitchbot Arm (the physical robot), got "
                             f"{type(self.true_arm).__name__}")
        for name in ("mass_error", "friction_error"):
            v = getattr(self, name)
            _positive(f"plant {name}", v, allow_zero=True)
            if v >= 1:
                raise ThrowError(f"plant {name} must be below 1 (a fraction), got {v!r}")
        _positive("current_bandwidth_hz", self.current_bandwidth_hz, allow_none=True)
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise ThrowError(f"plant substeps must be a positive integer, got {self.substeps!r}")
        _positive("plant settle", self.settle)
        _positive("plant speed_band", self.speed_band)
        if self.compliance not in (None, True, False):
            raise ThrowError(f"plant compliance must be True, False or None (the design's), got {self.compliance!r}")
        _positive("plant stiffness_scale", self.stiffness_scale)
        if not (self.link_modes is None or isinstance(self.link_modes, bool)):
            raise ThrowError(f"plant link_modes must be True, False or None (the design's), got {self.link_modes!r}")

    @classmethod
    def perfect(cls, **changes: Any) -> PlantConfig:
        """The true plant equals the nominal model, with an ideal current loop."""
        return cls(**{"mass_error": 0.0, "friction_error": 0.0, "current_bandwidth_hz": None, **changes})
