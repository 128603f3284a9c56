"""The pitching arm's design as data, and the :class:`Arm` that computes with it.

A design is a small TOML file (SI units; the shipped example is
``pitchbot/data/default_arm.toml``) read into frozen dataclasses:

* ``[dh]`` — link lengths a2, a3 of the anthropomorphic 3R arm (Siciliano et al.,
  *Robotics: Modelling, Planning and Control*, 2009, §2.9.7; see
  :mod:`pitchbot.arm.kinematics`);
* ``[base]`` — where the arm stands on the mound (:class:`Base`);
* ``[link.1]`` … ``[link.3]`` — each link's own mass, centre of mass and principal
  moments of inertia (:class:`Link`);
* ``[joint.1]`` … ``[joint.3]`` — joint limits (:class:`Joint`);
* ``[motor.1]`` … ``[motor.3]`` — gear motors (:class:`Motor`);
* ``[payload]`` — gripper and ball (:class:`Payload`);
* ``[release]`` — a representative release pose, used by the design report;
* ``[release_mechanism]`` — what holds and lets go of the ball (optional; a catalogue entry and
  overrides, :mod:`pitchbot.arm.release`).
* ``[compliance]`` — optional: the gearboxes' torsional stiffness, damping and backlash for the
  compliant closed-loop plant (:mod:`pitchbot.arm.compliance`); absent = rigid only.
* ``[spin_device]`` — optional: the wheel that spins the ball (:mod:`pitchbot.arm.spin_device`);
  its mass and inertia join link 3.
* ``[requirements]`` (optional) — what the design must achieve beyond the design notes' three
  (:class:`Requirements`: the sustained pitch rate).
* ``[safety]`` (optional) — hard stops, absorbers, brakes, bus, nets and the safety criteria
  (:mod:`pitchbot.arm.hard_stops`).

:meth:`Arm.params` merges everything rigid with link *i* into body *i* of
:class:`pitchbot.arm.params.ArmParams`, the input of :mod:`pitchbot.arm.dynamics`.

Examples
--------
>>> arm = Arm.default()
>>> arm.reach
1.4
>>> Arm.from_toml_string(arm.to_toml()) == arm
True
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.resources
import json
import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import drive_train as _train
from pitchbot.arm import hard_stops as _safety
from pitchbot.arm import kinematics as kin
from pitchbot.arm import spin_device as _spin
from pitchbot.arm.compliance import Compliance, dump_compliance, parse_compliance
from pitchbot.arm.drive_train import DriveTrain
from pitchbot.arm.hard_stops import SafetyDesign
from pitchbot.arm.params import ArmParams
from pitchbot.arm.release import ReleaseMechanism, dump_mechanism, parse_mechanism
from pitchbot.arm.release import default as default_mechanism
from pitchbot.arm.spin_device import SpinDevice
from pitchbot.arm.transmission import motor_torque
from pitchbot.config import ConfigError, Table, load_toml, parse_toml
from pitchbot.field import geometry as field
from pitchbot.units import G0, OZ, RPM

if TYPE_CHECKING:
    from types import ModuleType

    from pitchbot.arm.dynamics import DynamicsModel

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]

__all__ = [
    "BALL_MASS",
    "Arm",
    "Base",
    "Joint",
    "Link",
    "Motor",
    "Payload",
    "combine_bodies",
]

#: Default ball mass [kg]: 0.145 kg, inside the OBR 3.01 range of 5–5.25 oz (0.142–0.149 kg).
BALL_MASS = 0.145
#: Farthest in front of the rubber's front edge the mound model (flat top + slope) reaches [m].
_MOUND_MODEL_END = field.MOUND_FLAT_FRONT + field.MOUND_SLOPE_LENGTH


# ----------------------------------------------------------------------------- design dataclasses
@dataclass(frozen=True)
class Base:
    """Placement of the arm's base on the mound (Statcast frame, see :mod:`pitchbot.field.geometry`).

    Attributes
    ----------
    height : float
        Height of joint 2 (origin of DH frame 0) above the mound surface at the base [m].
    x : float
        Statcast x of the base axis z0 [m]; 0 = centre of the rubber.
    forward : float
        Distance of the base axis in front of the rubber's front edge, toward home plate [m].
    yaw : float
        Direction of DH x0, measured about +z from the Statcast −y axis [rad]; 0 = x0
        points at home plate, positive turns x0 toward +x (the catcher's right).
    """

    height: float
    x: float = 0.0
    forward: float = 0.0
    yaw: float = 0.0

    @cached_property  # every frame change (Arm.base_transform) reads it: mound_height once, not per call
    def surface_height(self) -> float:
        """Height of the mound surface under the base axis above home plate [m] (:func:`pitchbot.field.geometry.mound_height`)."""
        return float(field.mound_height(self.x, field.RUBBER_Y - self.forward))


@dataclass(frozen=True)
class Link:
    """A link's own rigid body, without motors or payload.

    Attributes
    ----------
    mass : float
        [kg].
    com : tuple of 3 float
        Centre of mass in DH frame i [m].
    inertia : tuple of 3 float
        Principal moments (Ixx, Iyy, Izz) about the centre of mass, axes along DH
        frame i [kg·m²].
    """

    mass: float
    com: Vec3
    inertia: Vec3


@dataclass(frozen=True)
class Joint:
    """Joint limits (joint side).

    Attributes
    ----------
    q_min, q_max : float
        Position limits [rad].
    dq_max : float or None
        Speed limit from the joint itself (bearings, cabling) [rad/s]; ``None`` = only
        the motor's limit applies.
    ddq_max : float or None
        Acceleration limit [rad/s²]; ``None`` = none beyond the torque limits.
    """

    q_min: float
    q_max: float
    dq_max: float | None = None
    ddq_max: float | None = None


@dataclass(frozen=True)
class Motor:
    """A gear motor driving one joint (Siciliano §7.3 notation; motor-shaft quantities).

    Attributes
    ----------
    model : str
        Product class, e.g. servo motor frame size and gearbox.
    source : str
        Datasheet or catalogue the figures come from.
    stator_mass : float
        Mass of the whole motor and gearbox [kg], treated as a point mass at its joint.
    rotor_inertia : float
        Rotor (plus gearbox input) inertia about the spin axis, motor side [kg·m²].
    gear_ratio : float
        k_r ≥ 1: motor speed / joint speed.
    efficiency : float
        Gearbox efficiency η, 0 < η ≤ 1 (see :meth:`Arm.motor_torque`).
    torque_continuous, torque_peak : float
        Motor-shaft torque limits [N·m].
    speed_max : float
        Maximum motor-shaft speed [rad/s].
    viscous : float
        Viscous friction at the motor shaft b_m [N·m·s/rad].
    coulomb : float
        Coulomb friction at the motor shaft τ_c,m [N·m].
    drive_train : pitchbot.arm.drive_train.DriveTrain or None
        The catalogue motor, drive and gearbox the figures above follow from, when the
        design file names them (``catalog_motor`` …); ``None`` for hand-given figures.
    """

    model: str
    source: str
    stator_mass: float
    rotor_inertia: float
    gear_ratio: float
    efficiency: float
    torque_continuous: float
    torque_peak: float
    speed_max: float
    viscous: float
    coulomb: float
    drive_train: DriveTrain | None = None


@dataclass(frozen=True)
class Payload:
    """Gripper and ball, rigid with link 3.

    Attributes
    ----------
    mass : float
        Gripper mass [kg].
    com : tuple of 3 float
        Gripper centre of mass in DH frame 3 [m].
    inertia : tuple of 3 float
        Gripper principal moments about its centre of mass, axes of frame 3 [kg·m²].
    ball_mass : float
        Ball mass [kg], a point mass at the origin of frame 3 (the release point).
    """

    mass: float
    com: Vec3
    inertia: Vec3
    ball_mass: float = BALL_MASS


# ----------------------------------------------------------------------------- merging
def combine_bodies(masses: ArrayLike, coms: ArrayLike, inertias: ArrayLike
                   ) -> tuple[float, FloatArray, FloatArray]:
    """Merge rigid bodies expressed in one frame into one body.

    Combined mass M = Σ m_k, centre of mass c = Σ m_k·c_k / M, inertia about c by the
    parallel-axis (Huygens–Steiner) theorem, I = Σ I_k + m_k·(|d_k|²·1 − d_k·d_kᵀ),
    d_k = c_k − c (Siciliano §7.2.1).

    Parameters
    ----------
    masses : array_like, shape (n,)
        [kg]; point masses have zero inertia.
    coms : array_like, shape (n, 3)
        [m].
    inertias : array_like, shape (n, 3, 3)
        Each about its own centre of mass [kg·m²].

    Returns
    -------
    mass : float
    com : ndarray, shape (3,)
    inertia : ndarray, shape (3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> m, c, I = combine_bodies([1.0, 1.0], [[-1, 0, 0], [1, 0, 0]], np.zeros((2, 3, 3)))
    >>> float(m), c.tolist(), np.diag(I).tolist()
    (2.0, [0.0, 0.0, 0.0], [0.0, 2.0, 2.0])
    """
    m = np.asarray(masses, dtype=float)
    c = np.asarray(coms, dtype=float)
    inertia = np.asarray(inertias, dtype=float)
    total = float(m.sum())
    com = (m[:, None] * c).sum(axis=0) / total
    d = c - com
    shift = m[:, None, None] * (np.einsum("ki,ki->k", d, d)[:, None, None] * np.eye(3)
                                - np.einsum("ki,kj->kij", d, d))
    return total, com, (inertia + shift).sum(axis=0)


@dataclass(frozen=True)
class Requirements:
    """What a design must achieve that its parts decide (``[requirements]`` in the design file).

    Attributes
    ----------
    pitches_per_minute : float
        Least sustained pitch rate [1/min] (:func:`pitchbot.planning.drive_report.duty_report`):
        a ball-testing campaign is hundreds of pitches and its pace is a requirement (issue 10).
        Default 2 per minute.
    """

    pitches_per_minute: float = 2.0


# ----------------------------------------------------------------------------- the arm
@dataclass(frozen=True)
class Arm:
    """A complete arm design and the kinematics and dynamics computed from it.

    Build one with :meth:`from_toml`, :meth:`from_toml_string` or :meth:`default`; vary
    it with :meth:`replace`, :meth:`with_link_lengths`, :meth:`with_base`,
    :meth:`with_motor`, :meth:`with_payload`. All quantities SI, angles in rad;
    kinematics in the base frame (DH frame 0) unless a method says Statcast.

    Attributes
    ----------
    a2, a3 : float
        DH link lengths [m].
    base : Base
    links, joints, motors : tuple of 3
        :class:`Link`, :class:`Joint`, :class:`Motor` for i = 1, 2, 3.
    payload : Payload
    release_q : tuple of 3 float
        A representative release pose [rad] (for the design report; a planner chooses
        the real one).
    name : str
        Free text.
    release_mechanism : pitchbot.arm.release.ReleaseMechanism
        What holds and lets go of the ball (default: the catalogue's default entry).
    spin_device : SpinDevice or None
        The device that spins the ball in the hand (``None``: the ball leaves with the
        hand's angular velocity only).
    requirements : Requirements
        The design's own requirements (default: :class:`Requirements`'s).
    compliance : pitchbot.arm.compliance.Compliance or None
        The drive train's compliance (``[compliance]``); None = the design is rigid only.
    safety : SafetyDesign or None
        Hard stops, brakes, bus and nets, and the safety criteria (``[safety]``).
    """

    a2: float
    a3: float
    base: Base
    links: tuple[Link, Link, Link]
    joints: tuple[Joint, Joint, Joint]
    motors: tuple[Motor, Motor, Motor]
    payload: Payload
    release_q: Vec3
    name: str = ""
    release_mechanism: ReleaseMechanism = dataclasses.field(default_factory=default_mechanism)
    spin_device: SpinDevice | None = None
    requirements: Requirements = Requirements()
    compliance: Compliance | None = None
    safety: SafetyDesign | None = None

    # -- construction ----------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path) -> Arm:
        """Read and validate a design file (every problem is a :class:`ConfigError`)."""
        return _parse(load_toml(path))

    @classmethod
    def from_toml_string(cls, text: str, *, source: str = "<string>") -> Arm:
        """Read and validate design TOML text."""
        return _parse(parse_toml(text, source=source))

    @classmethod
    def default(cls) -> Arm:
        """The shipped research-prototype design ``pitchbot/data/default_arm.toml`` (read once)."""
        return _default_arm()

    def to_toml(self) -> str:
        """The design as TOML text; ``Arm.from_toml_string(arm.to_toml()) == arm``."""
        return _dump(self)

    def digest(self) -> str:
        """A short fingerprint of the design's values: the first 12 hex digits of the SHA-256 of
        :meth:`to_toml` (the canonical text, so the same design read from differently formatted
        files has one digest, and any changed value another). Reports print it to name the design.
        """
        return hashlib.sha256(self.to_toml().encode("utf-8")).hexdigest()[:12]

    def replace(self, **changes: Any) -> Arm:
        """A copy with fields replaced (as :func:`dataclasses.replace`), validated.

        Raises
        ------
        ConfigError
            If the result is not a valid design (the message names the TOML key).
        """
        new = dataclasses.replace(self, **changes)
        return Arm.from_toml_string(_dump(new), source="<Arm.replace>")

    def with_link_lengths(self, a2: float, a3: float, *, scale_links: bool = True) -> Arm:
        """A copy with new link lengths, for sizing studies.

        With ``scale_links`` (default) links 2 and 3 are scaled as uniform tubes of
        unchanged cross-section: with s = a_new/a_old, mass × s, centre of mass × s,
        axial moment Ixx × s, transverse moments Iyy, Izz × s³ (thin rod, m·L²/12).
        Otherwise the link bodies are kept as they are.
        """
        links = list(self.links)
        if scale_links:
            for i, (new, old) in ((1, (a2, self.a2)), (2, (a3, self.a3))):
                if not (isinstance(new, (int, float)) and new > 0):
                    raise ConfigError("<Arm.with_link_lengths>", f"dh.a{i + 1}",
                                      f"must be a number > 0 m, got {new!r}", "give a positive length")
                s = float(new) / old
                lk = links[i]
                ixx, iyy, izz = lk.inertia
                links[i] = Link(lk.mass * s, (lk.com[0] * s, lk.com[1] * s, lk.com[2] * s),
                                (ixx * s, iyy * s**3, izz * s**3))
        return self.replace(a2=a2, a3=a3, links=tuple(links))

    def with_base(self, **changes: Any) -> Arm:
        """A copy with base fields replaced, e.g. ``arm.with_base(height=0.9)``."""
        return self.replace(base=dataclasses.replace(self.base, **changes))

    def with_motor(self, joint: int, **changes: Any) -> Arm:
        """A copy with fields of motor ``joint`` (1, 2 or 3) replaced."""
        if joint not in (1, 2, 3):
            raise ValueError(f"joint must be 1, 2 or 3, got {joint!r}")
        motors = list(self.motors)
        train = _train.after_change(motors[joint - 1].drive_train, changes)  # parts no longer fixing them
        motors[joint - 1] = dataclasses.replace(motors[joint - 1], **{**changes, "drive_train": train})
        return self.replace(motors=tuple(motors))

    def with_joint(self, joint: int, **changes: Any) -> Arm:
        """A copy with fields of joint ``joint`` (1, 2 or 3) replaced."""
        if joint not in (1, 2, 3):
            raise ValueError(f"joint must be 1, 2 or 3, got {joint!r}")
        joints = list(self.joints)
        joints[joint - 1] = dataclasses.replace(joints[joint - 1], **changes)
        return self.replace(joints=tuple(joints))

    def with_payload(self, **changes: Any) -> Arm:
        """A copy with payload fields replaced, e.g. ``arm.with_payload(ball_mass=0.149)``."""
        return self.replace(payload=dataclasses.replace(self.payload, **changes))

    def with_spin_device(self, **changes: Any) -> Arm:
        """A copy with spin-device fields replaced, e.g. ``arm.with_spin_device(spin_max=314.0)``."""
        if self.spin_device is None:
            raise ConfigError("<Arm.with_spin_device>", "spin_device", "the design has no spin device",
                              "add a [spin_device] section to the design file")
        return self.replace(spin_device=dataclasses.replace(self.spin_device, **changes))

    def with_compliance(self, **changes: Any) -> Arm:
        """A copy with ``[compliance]`` fields replaced, e.g. ``arm.with_compliance(enabled=True)``."""
        if self.compliance is None:
            raise ConfigError("<Arm.with_compliance>", "compliance", "the design has no compliance section",
                              "add a [compliance] section to the design file")
        return self.replace(compliance=dataclasses.replace(self.compliance, **changes))

    # -- masses and dynamic parameters -----------------------------------------------------
    def params(self, *, with_ball: bool = True) -> ArmParams:
        """Dynamic parameters: everything rigid with link i merged into body i.

        Body 1 = link 1 + stator of motor 2 (point mass at the origin of frame 1 =
        joint 2); body 2 = link 2 + stator of motor 3 (point mass at the origin of
        frame 2 = joint 3); body 3 = link 3 + gripper + the spin device's rigid body (if
        any) + ball (point mass at the origin of frame 3) if ``with_ball``. Motor 1's stator is on the ground. Merged by
        :func:`combine_bodies`. Joint-side friction is the motor's reflected through
        the gearbox: viscous = k_r²·b_m, coulomb = k_r·τ_c,m (Siciliano §7.3 and
        §8.3; gearbox losses are not added here). Gravity is G0 = 9.80665 m/s².

        The arrays of the result are read-only, computed once per :class:`Arm` instance.
        """
        return self._params_held if with_ball else self._params_free

    @cached_property
    def _params_held(self) -> ArmParams:
        return _params(self, True)

    @cached_property
    def _params_free(self) -> ArmParams:
        return _params(self, False)

    def dynamics_model(self, *, with_ball: bool = True) -> DynamicsModel:
        """The prepared dynamics of :meth:`params` (made once per :class:`Arm` instance).

        Pass it to the functions of :mod:`pitchbot.arm.dynamics` (Pinocchio's
        ``Model``): ``dynamics.inverse_dynamics(arm.dynamics_model(), q, dq, ddq)``.
        """
        return self._model_held if with_ball else self._model_free

    @cached_property
    def _dyn(self) -> ModuleType:
        # pitchbot.arm.dynamics, imported on first use (it loads numba, ~0.3 s, and `import pitchbot`
        # stays light); held per instance so a call costs one attribute lookup, not an import
        from pitchbot.arm import dynamics
        return dynamics

    @cached_property
    def _model_held(self) -> DynamicsModel:
        return self._dyn.DynamicsModel(self._params_held)

    @cached_property
    def _model_free(self) -> DynamicsModel:
        return self._dyn.DynamicsModel(self._params_free)

    @property
    def mass_moving(self) -> float:
        """Mass carried by joint 1, ball included [kg]."""
        return float(np.sum(self.params().mass))

    @property
    def mass_total(self) -> float:
        """Everything: links, all three motors, gripper and ball [kg]."""
        return self.mass_moving + self.motors[0].stator_mass

    # -- limits in joint terms ------------------------------------------------------------
    @property
    def q_min(self) -> FloatArray:
        """Lower position limits, shape (3,) [rad]."""
        return np.array([j.q_min for j in self.joints])

    @property
    def q_max(self) -> FloatArray:
        """Upper position limits, shape (3,) [rad]."""
        return np.array([j.q_max for j in self.joints])

    def _speed_bounds(self) -> list[dict[str, float]]:
        """Each joint's speed bounds in joint terms [rad/s], keyed by the limit's name."""
        out = []
        for j, m in zip(self.joints, self.motors):
            b = {"motor speed": m.speed_max / m.gear_ratio}
            gb = m.drive_train.gearbox if m.drive_train is not None else None
            if gb is not None:  # n1Max at the gearbox input: k_r·|q̇| ≤ n1Max
                b["gearbox input speed"] = gb.speed_in_max / m.gear_ratio
            if j.dq_max is not None:
                b["joint speed"] = j.dq_max
            out.append(b)
        return out

    @property
    def dq_max(self) -> FloatArray:
        """Joint speed limits, shape (3,) [rad/s]: min(joint dq_max, motor speed_max / k_r, and a
        catalogue gearbox's maximum input speed n1Max / k_r); :attr:`dq_max_limit` names which."""
        return np.array([min(b.values()) for b in self._speed_bounds()])

    @property
    def dq_max_limit(self) -> tuple[str, str, str]:
        """Which bound sets each joint's :attr:`dq_max`: "motor speed", "gearbox input speed" or
        "joint speed" (the first of these on a tie)."""
        names = [min(b, key=lambda k: b[k]) for b in self._speed_bounds()]
        return (names[0], names[1], names[2])

    @property
    def ddq_max(self) -> FloatArray:
        """Joint acceleration limits, shape (3,) [rad/s²]; ``inf`` where the design sets none."""
        return np.array([math.inf if j.ddq_max is None else j.ddq_max for j in self.joints])

    @property
    def torque_peak_joint(self) -> FloatArray:
        """Peak joint torque while the motor drives, η·k_r·τ_peak, shape (3,) [N·m]."""
        return np.array([m.efficiency * m.gear_ratio * m.torque_peak for m in self.motors])

    @property
    def torque_continuous_joint(self) -> FloatArray:
        """Continuous joint torque while the motor drives, η·k_r·τ_cont, shape (3,) [N·m]."""
        return np.array([m.efficiency * m.gear_ratio * m.torque_continuous for m in self.motors])

    @property
    def torque_peak_motor(self) -> FloatArray:
        """Peak motor-shaft torques [N·m], shape (3,)."""
        return np.array([m.torque_peak for m in self.motors])

    @property
    def torque_continuous_motor(self) -> FloatArray:
        """Continuous (rated) motor-shaft torques [N·m], shape (3,)."""
        return np.array([m.torque_continuous for m in self.motors])

    @property
    def gear_ratio(self) -> FloatArray:
        """k_r, shape (3,)."""
        return np.array([m.gear_ratio for m in self.motors])

    @property
    def efficiency(self) -> FloatArray:
        """η, shape (3,)."""
        return np.array([m.efficiency for m in self.motors])

    def torque_available(self, motor_speed: ArrayLike) -> FloatArray:
        """Peak motor-shaft torque [N·m] available at ``motor_speed`` [rad/s], shape (..., 3).

        From the catalogue motor + drive envelope where the design names its parts
        (:func:`pitchbot.arm.drive_train.torque_available`, motoring quadrant); a joint
        with hand-given figures keeps today's rectangle, ``torque_peak`` up to ``speed_max``.
        """
        return _train.torque_available(self.motors, motor_speed)

    def torque_continuous_available(self, motor_speed: ArrayLike) -> FloatArray:
        """Continuous motor-shaft torque [N·m] at ``motor_speed`` [rad/s], shape (..., 3).

        The thermal S1 curve of the named parts; for hand-given figures the rectangle
        ``torque_continuous`` up to ``speed_max``.
        """
        return _train.torque_continuous_available(self.motors, motor_speed)

    def motor_torque(self, tau: ArrayLike, dq: ArrayLike) -> FloatArray:
        """Motor-shaft torque needed for joint torque ``tau`` at joint speed ``dq``.

        Efficiency convention (:func:`pitchbot.arm.transmission.motor_torque`): when the
        motor drives the load (τ·q̇ ≥ 0, power flows to the joint; holding still counts as
        driving) it must supply τ/(k_r·η); when the load back-drives the motor (τ·q̇ < 0)
        the gearbox losses help and it supplies τ·η/k_r.

        Parameters
        ----------
        tau : array_like, shape (..., 3)
            Joint torques [N·m].
        dq : array_like, shape (..., 3)
            Joint speeds [rad/s].

        Returns
        -------
        ndarray, shape (..., 3)
            Motor-shaft torques [N·m].
        """
        tau = np.asarray(tau, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if tau.shape[-1:] != (3,) or dq.shape[-1:] != (3,):
            raise ValueError(f"tau and dq must have shape (..., 3), got {tau.shape} and {dq.shape}")
        return motor_torque(tau, dq, self.gear_ratio, self.efficiency)

    # -- placement on the mound ---------------------------------------------------------------
    @property
    def base_transform(self) -> FloatArray:
        """Homogeneous transform base frame (DH frame 0) → Statcast frame, shape (4, 4) [m].

        x0 = (sin ψ, −cos ψ, 0), y0 = (cos ψ, sin ψ, 0), z0 = up, origin at
        (x, RUBBER_Y − forward, mound surface + height).
        """
        b = self.base
        s, c = math.sin(b.yaw), math.cos(b.yaw)
        T = np.eye(4)
        T[:3, :3] = [[s, c, 0.0], [-c, s, 0.0], [0.0, 0.0, 1.0]]
        T[:3, 3] = (b.x, field.RUBBER_Y - b.forward, b.surface_height + b.height)
        return T

    def to_statcast(self, p_base: ArrayLike) -> FloatArray:
        """Points (..., 3) in the base frame → Statcast frame [m]."""
        T = self.base_transform
        return np.asarray(p_base, dtype=float) @ T[:3, :3].T + T[:3, 3]

    def from_statcast(self, p: ArrayLike) -> FloatArray:
        """Points (..., 3) in the Statcast frame → base frame [m]."""
        T = self.base_transform
        return (np.asarray(p, dtype=float) - T[:3, 3]) @ T[:3, :3]

    def vector_to_statcast(self, v: ArrayLike) -> FloatArray:
        """Free vectors (velocities, forces), shape (..., 3), base frame → Statcast frame."""
        return np.asarray(v, dtype=float) @ self.base_transform[:3, :3].T

    def vector_from_statcast(self, v: ArrayLike) -> FloatArray:
        """Free vectors, shape (..., 3), Statcast frame → base frame."""
        return np.asarray(v, dtype=float) @ self.base_transform[:3, :3]

    # -- kinematics (base frame) -------------------------------------------------------------------
    @property
    def reach(self) -> float:
        """a2 + a3 [m]: the farthest the tip gets from joint 2."""
        return self.a2 + self.a3

    def forward_kinematics(self, q: ArrayLike) -> FloatArray:
        """Tip position (..., 3) [m] in the base frame; see :func:`kinematics.forward_kinematics`."""
        return kin.forward_kinematics(self.a2, self.a3, q)

    def link_frames(self, q: ArrayLike) -> FloatArray:
        """DH frames 0..3 in the base frame, shape (..., 4, 4, 4)."""
        return kin.link_frames(self.a2, self.a3, q)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Geometric Jacobian (..., 6, 3) in the base frame."""
        return kin.jacobian(self.a2, self.a3, q)

    def jacobian_dot(self, q: ArrayLike, dq: ArrayLike) -> FloatArray:
        """Time derivative of the geometric Jacobian (..., 6, 3)."""
        return kin.jacobian_dot(self.a2, self.a3, q, dq)

    def tip_velocity(self, q: ArrayLike, dq: ArrayLike) -> FloatArray:
        """Tip velocity J_P·q̇ (..., 3) [m/s] in the base frame."""
        return kin.tip_velocity(self.a2, self.a3, q, dq)

    def joint_velocity(self, q: ArrayLike, v: ArrayLike, *, rcond: float = 1e-6) -> FloatArray:
        """Joint rates (..., 3) [rad/s] giving base-frame tip velocity ``v``."""
        return kin.joint_velocity(self.a2, self.a3, q, v, rcond=rcond)

    def manipulability(self, q: ArrayLike) -> FloatArray:
        """√det(J_P·J_Pᵀ) (...) [m³]."""
        return kin.manipulability(self.a2, self.a3, q)

    def min_singular_value(self, q: ArrayLike) -> FloatArray:
        """Smallest singular value of J_P (...) [m/rad]."""
        return kin.min_singular_value(self.a2, self.a3, q)

    def inverse_kinematics(self, p: ArrayLike, *, return_branches: bool = False
                           ) -> FloatArray | tuple[FloatArray, tuple[str, ...]]:
        """All solutions inside the joint limits for base-frame tip position ``p`` (3,).

        Each branch of :func:`kinematics.inverse_kinematics` is kept if every angle,
        shifted by a multiple of 2π if needed (the one nearest the middle of the
        range), is within [q_min, q_max].

        Returns
        -------
        q : ndarray, shape (k, 3)
            [rad], k ≥ 1.
        branches : tuple of str
            Only with ``return_branches``: the branch label of each row.

        Raises
        ------
        InverseKinematicsError
            Out of reach, on the z0 axis, or every branch outside the joint limits (the
            message names the joint limit that excludes each branch).
        """
        sol = kin.inverse_kinematics(self.a2, self.a3, p)
        lo, hi = self.q_min, self.q_max
        mid = 0.5 * (lo + hi)
        shifted = sol.q + 2.0 * np.pi * np.round((mid - sol.q) / (2.0 * np.pi))
        keep, reasons = [], []
        for k, (qk, label) in enumerate(zip(shifted, sol.branch)):
            bad = [f"q{i + 1} = {qk[i]:.4f} rad outside [{lo[i]:.4f}, {hi[i]:.4f}]"
                   for i in range(3) if not (lo[i] <= qk[i] <= hi[i])]
            if bad:
                reasons.append(f"{label}: " + "; ".join(bad))
            else:
                keep.append(k)
        if not keep:
            raise kin.InverseKinematicsError(
                f"no inverse-kinematics solution for {np.asarray(p, dtype=float).tolist()} m is inside "
                "the joint limits: " + " | ".join(reasons) + ". Move the point or widen [joint.N] q_min/q_max")
        q = shifted[keep]
        if return_branches:
            return q, tuple(sol.branch[k] for k in keep)
        return q

    # -- dynamics (pitchbot.arm.dynamics on this design's prepared models) -------------------------
    # The models are looked up directly (not through dynamics_model()): a single-state call
    # costs about a microsecond, so one extra Python call would show.
    def mass_matrix(self, q: ArrayLike, *, with_ball: bool = True) -> FloatArray:
        """B(q), shape (..., 3, 3) [kg·m²], via :func:`pitchbot.arm.dynamics.mass_matrix`."""
        return self._dyn.mass_matrix(self._model_held if with_ball else self._model_free, q)

    def coriolis_matrix(self, q: ArrayLike, dq: ArrayLike, *, with_ball: bool = True) -> FloatArray:
        """C(q, q̇), shape (..., 3, 3) [kg·m²/s]."""
        return self._dyn.coriolis_matrix(self._model_held if with_ball else self._model_free, q, dq)

    def gravity_torque(self, q: ArrayLike, *, with_ball: bool = True) -> FloatArray:
        """g(q), shape (..., 3) [N·m]."""
        return self._dyn.gravity_torque(self._model_held if with_ball else self._model_free, q)

    def friction_torque(self, dq: ArrayLike) -> FloatArray:
        """Joint friction τ_f(q̇), shape (..., 3) [N·m]."""
        return self._dyn.friction_torque(self._model_held, dq)

    def inverse_dynamics(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, *, with_ball: bool = True,
                         friction: bool = True) -> FloatArray:
        """Joint torques τ (..., 3) [N·m] for the motion (q, q̇, q̈)."""
        return self._dyn.inverse_dynamics(self._model_held if with_ball else self._model_free, q, dq, ddq,
                                          friction=friction)

    def forward_dynamics(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, *, with_ball: bool = True,
                         friction: bool = True) -> FloatArray:
        """Joint accelerations q̈ (..., 3) [rad/s²] under joint torques τ."""
        return self._dyn.forward_dynamics(self._model_held if with_ball else self._model_free, q, dq, tau,
                                          friction=friction)

    # -- export ----------------------------------------------------------------------------------------
    def to_urdf(self, *, name: str | None = None) -> str:
        """URDF text of this design; see :func:`pitchbot.arm.urdf.arm_to_urdf`."""
        from pitchbot.arm.urdf import arm_to_urdf
        return arm_to_urdf(self, name=name)


@lru_cache(maxsize=1)
def _default_arm() -> Arm:
    res = importlib.resources.files("pitchbot").joinpath("data/default_arm.toml")
    return Arm.from_toml_string(res.read_text(encoding="utf-8"), source="pitchbot/data/default_arm.toml")


def _readonly(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


def _params(arm: Arm, with_ball: bool) -> ArmParams:
    zero = np.zeros((3, 3))
    masses, coms, inertias = [], [], []
    for i, link in enumerate(arm.links):
        parts_m = [link.mass]
        parts_c = [np.array(link.com)]
        parts_i = [np.diag(link.inertia)]
        if i < 2:  # stator of motor i+2 sits at joint i+2 = origin of frame i+1
            parts_m.append(arm.motors[i + 1].stator_mass)
            parts_c.append(np.zeros(3))
            parts_i.append(zero)
        else:
            pl = arm.payload
            parts_m.append(pl.mass)
            parts_c.append(np.array(pl.com))
            parts_i.append(np.diag(pl.inertia))
            if arm.spin_device is not None:
                sd = arm.spin_device
                parts_m.append(sd.total_mass)
                parts_c.append(np.array(sd.com))
                parts_i.append(np.diag(sd.inertia))
            if with_ball:
                parts_m.append(pl.ball_mass)
                parts_c.append(np.zeros(3))
                parts_i.append(zero)
        m, c, inertia = combine_bodies(parts_m, np.array(parts_c), np.array(parts_i))
        masses.append(m)
        coms.append(c)
        inertias.append(inertia)
    kr = np.array([m.gear_ratio for m in arm.motors])
    p = ArmParams.make(
        a2=arm.a2, a3=arm.a3, mass=masses, com=coms, inertia=inertias,
        rotor_inertia=[m.rotor_inertia for m in arm.motors], gear_ratio=kr,
        viscous=kr**2 * np.array([m.viscous for m in arm.motors]),
        coulomb=kr * np.array([m.coulomb for m in arm.motors]), gravity=G0,
    )
    for f in dataclasses.fields(p):
        _readonly(getattr(p, f.name))
    return p


# ----------------------------------------------------------------------------- TOML reading
_TRIANGLE_FIX = "principal moments of a rigid body satisfy Ixx + Iyy ≥ Izz, Iyy + Izz ≥ Ixx, Izz + Ixx ≥ Iyy"


def _position(t: Table, key: str, what: str) -> Vec3:
    """A point [m] within the sanity range of a length (a centre of mass, in its link's frame)."""
    v = t.vector(key, 3, unit="m", what=what)
    for k, x in enumerate(v):
        if abs(x) > SANE["length"]:
            raise t.error(f"{key}[{k}]", f"must be within ±{SANE['length']:g} m ({what}), got {x:g} m",
                          "give the position in metres")
    return v  # type: ignore[return-value]


def _moments(t: Table, key: str, what: str) -> Vec3:
    v = t.vector(key, 3, unit="kg·m²", what=what)
    for k, x in enumerate(v):
        if not 0 < x <= SANE["inertia"]:
            raise t.error(f"{key}[{k}]", f"principal moment must be > 0 and ≤ {SANE['inertia']:g} kg·m², got {x:g}",
                          "give positive moments of inertia about the centre of mass, in kg·m²")
    ixx, iyy, izz = v
    scale = 1e-12 * (ixx + iyy + izz)
    for (a, b, c, name) in ((ixx, iyy, izz, "Ixx + Iyy < Izz"), (iyy, izz, ixx, "Iyy + Izz < Ixx"),
                            (izz, ixx, iyy, "Izz + Ixx < Iyy")):
        if a + b < c - scale:
            raise t.error(key, f"violates the triangle inequality ({name}: {list(v)})", _TRIANGLE_FIX)
    return v  # type: ignore[return-value]


def _numbered(top: Table, key: str, what: str) -> list[Table]:
    """The three tables [key.1], [key.2], [key.3]."""
    raw = top.data.get(key)
    if isinstance(raw, list):
        raise top.error(key, f"expected tables [{key}.1], [{key}.2], [{key}.3], got an array of tables",
                        f"write '[{key}.1]' … '[{key}.3]' instead of '[[{key}]]'")
    t = top.required_table(key, what=what)
    subs = [t.required_table(str(i), what=f"{what} {i}") for i in (1, 2, 3)]
    for k in t.data:
        if k not in ("1", "2", "3"):
            raise t.error(k, f"unknown {what}: the arm has exactly 3 (numbered 1, 2, 3)",
                          f"remove [{key}.{k}] or rename it to 1, 2 or 3")
    return subs


#: Sanity ranges of a design's values (SI): far beyond any pitching arm, they only catch a typo or a
#: unit slip (a length in mm, 1e300) before it reaches the maths as an overflow or an Infinity.
SANE: Final = {"length": 5.0, "mass": 500.0, "angle": 4 * math.pi, "speed": 1e3, "acceleration": 1e5,
               "torque": 1e4, "rotor_inertia": 1.0, "gear_ratio": 1e3, "motor_speed": 1e4, "viscous": 100.0,
               "inertia": 100.0}


def _parse(top: Table) -> Arm:
    name = top.string("name", what="a free-text name of the design", default="")

    dh = top.required_table("dh", what="DH link lengths")
    a2 = dh.number("a2", unit="m", what="the upper-arm length a2", gt=0, le=SANE["length"])
    a3 = dh.number("a3", unit="m", what="the forearm length a3", gt=0, le=SANE["length"])
    dh.finish()

    bt = top.required_table("base", what="the base placement on the mound")
    base = Base(
        height=bt.number("height", unit="m", what="height of joint 2 above the mound surface", gt=0,
                          le=SANE["length"]),
        x=bt.number("x", unit="m", what="Statcast x of the base axis",
                    ge=-field.MOUND_DIAMETER / 2, le=field.MOUND_DIAMETER / 2),
        forward=bt.number("forward", unit="m", what="distance of the base axis in front of the rubber",
                          ge=0.0, le=_MOUND_MODEL_END),
        yaw=bt.number("yaw", unit="rad", what="direction of x0 from the Statcast -y axis",
                      ge=-math.pi, le=math.pi),
    )
    bt.finish()

    links = []
    for t in _numbered(top, "link", "link"):
        links.append(Link(
            mass=t.number("mass", unit="kg", what="the link's mass", gt=0, le=SANE["mass"]),
            com=_position(t, "com", "centre of mass in DH frame i"),
            inertia=_moments(t, "inertia", "principal moments [Ixx, Iyy, Izz] about the centre of mass"),
        ))
        t.finish()

    joints = []
    for t in _numbered(top, "joint", "joint"):
        q_min = t.number("q_min", unit="rad", what="the lower position limit", ge=-SANE["angle"])
        q_max = t.number("q_max", unit="rad", what="the upper position limit", le=SANE["angle"])
        if not q_min < q_max:
            raise t.error("q_max", f"must be greater than q_min, got q_min = {q_min:g} rad ≥ q_max = {q_max:g} rad",
                          "swap or correct the limits")
        joints.append(Joint(
            q_min=q_min, q_max=q_max,
            dq_max=t.number("dq_max", unit="rad/s", what="the joint speed limit", gt=0, le=SANE["speed"],
                            default=None),
            ddq_max=t.number("ddq_max", unit="rad/s²", what="the joint acceleration limit", gt=0,
                             le=SANE["acceleration"], default=None),
        ))
        t.finish()

    motors = []
    for t in _numbered(top, "motor", "motor"):
        parts = _train.read_parts(t)  # catalogue parts: the ratings follow from them
        if parts is not None:
            motors.append(Motor(
                model=t.string("model", what="the product class (motor and gearbox)"),
                source=t.string("source", what="the datasheet the figures come from"),
                viscous=t.number("viscous", unit="N·m·s/rad", what="viscous friction at the motor shaft", ge=0,
                            le=SANE["viscous"]),
                coulomb=t.number("coulomb", unit="N·m", what="Coulomb friction at the motor shaft", ge=0,
                            le=SANE["torque"]),
                drive_train=parts[0], **parts[1]))
            t.finish()
            continue
        cont = t.number("torque_continuous", unit="N·m", what="continuous motor-shaft torque", gt=0, le=SANE["torque"])
        peak = t.number("torque_peak", unit="N·m", what="peak motor-shaft torque", gt=0, le=SANE["torque"])
        if peak < cont:
            raise t.error("torque_peak", f"peak torque {peak:g} N·m is below the continuous torque {cont:g} N·m",
                          "peak must be ≥ torque_continuous")
        motors.append(Motor(
            model=t.string("model", what="the product class (motor and gearbox)"),
            source=t.string("source", what="the datasheet the figures come from"),
            stator_mass=t.number("stator_mass", unit="kg", what="motor and gearbox mass", ge=0, le=SANE["mass"]),
            rotor_inertia=t.number("rotor_inertia", unit="kg·m²", what="rotor inertia, motor side", ge=0, le=SANE["rotor_inertia"]),
            gear_ratio=t.number("gear_ratio", what="the gear ratio k_r", ge=1, le=SANE["gear_ratio"]),
            efficiency=t.number("efficiency", what="the gearbox efficiency", gt=0, le=1),
            torque_continuous=cont, torque_peak=peak,
            speed_max=t.number("speed_max", unit="rad/s", what="maximum motor-shaft speed", gt=0, le=SANE["motor_speed"]),
            viscous=t.number("viscous", unit="N·m·s/rad", what="viscous friction at the motor shaft", ge=0,
                            le=SANE["viscous"]),
            coulomb=t.number("coulomb", unit="N·m", what="Coulomb friction at the motor shaft", ge=0,
                            le=SANE["torque"]),
        ))
        t.finish()

    pt = top.required_table("payload", what="gripper and ball")
    payload = Payload(
        mass=pt.number("mass", unit="kg", what="the gripper's mass", gt=0, le=SANE["mass"]),
        com=_position(pt, "com", "the gripper's centre of mass in frame 3"),
        inertia=_moments(pt, "inertia", "the gripper's principal moments about its centre of mass"),
        ball_mass=pt.number("ball_mass", unit="kg", what="the ball's mass", gt=0, le=SANE["mass"], default=BALL_MASS),
    )
    pt.finish()

    rt = top.required_table("release", what="a representative release pose")
    release_q = rt.vector("q", 3, unit="rad", what="the representative release pose")
    for i, (qi, j) in enumerate(zip(release_q, joints)):
        if not j.q_min <= qi <= j.q_max:
            raise rt.error(f"q[{i}]", f"q{i + 1} = {qi:g} rad is outside joint {i + 1}'s limits "
                           f"[{j.q_min:g}, {j.q_max:g}]", "choose a pose inside the joint limits")
    rt.finish()
    mechanism = parse_mechanism(top.table("release_mechanism", what="the release mechanism", optional=True))
    spin_device = _spin.read(top, _moments)
    requirements = Requirements()
    qt = top.table("requirements", what="the design's own requirements", optional=True)
    if qt is not None:
        requirements = Requirements(pitches_per_minute=qt.number(
            "pitches_per_minute", unit="1/min", what="the least sustained pitch rate", gt=0,
            default=Requirements.pitches_per_minute))
        qt.finish()
    compliance = parse_compliance(top.table("compliance", what="the drive train's compliance", optional=True),
                                  tuple(m.drive_train.gearbox if m.drive_train is not None else None for m in motors),
                                  lengths=(0.0, a2, a3))
    safety = _safety.read(top)
    top.finish()
    return Arm(a2=a2, a3=a3, base=base, links=tuple(links), joints=tuple(joints),  # type: ignore[arg-type]
               motors=tuple(motors), payload=payload, release_q=release_q, name=name,  # type: ignore[arg-type]
               release_mechanism=mechanism, spin_device=spin_device, requirements=requirements,
               compliance=compliance, safety=safety)


# ----------------------------------------------------------------------------- TOML writing
def _num(x: float) -> str:
    return repr(float(x))


def _vec(v: tuple[float, ...]) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _str(s: str) -> str:
    # JSON string escapes are valid TOML basic-string escapes; DEL must be escaped in TOML too
    return json.dumps(s).replace("\x7f", "\\u007f")


def _dump(arm: Arm) -> str:
    b = arm.base
    lines = [
        "# pitchbot arm design. SI units throughout: m, kg, kg·m², rad, rad/s, rad/s², N·m, N·m·s/rad.",
        "# Frames: DH frames of the 3R anthropomorphic arm (Siciliano §2.9.7); Statcast frame for [base].",
        _train.TEMPLATE_NOTE,
        f"name = {_str(arm.name)}",
        "",
        "[dh]",
        f"a2 = {_num(arm.a2)}",
        f"a3 = {_num(arm.a3)}",
        "",
        "[base]",
        f"height = {_num(b.height)}",
        f"x = {_num(b.x)}",
        f"forward = {_num(b.forward)}",
        f"yaw = {_num(b.yaw)}",
    ]
    for i, lk in enumerate(arm.links, 1):
        lines += ["", f"[link.{i}]", f"mass = {_num(lk.mass)}", f"com = {_vec(lk.com)}",
                  f"inertia = {_vec(lk.inertia)}"]
    for i, j in enumerate(arm.joints, 1):
        lines += ["", f"[joint.{i}]", f"q_min = {_num(j.q_min)}", f"q_max = {_num(j.q_max)}"]
        if j.dq_max is not None:
            lines.append(f"dq_max = {_num(j.dq_max)}")
        if j.ddq_max is not None:
            lines.append(f"ddq_max = {_num(j.ddq_max)}")
    for i, m in enumerate(arm.motors, 1):
        if m.drive_train is not None:
            lines += ["", f"[motor.{i}]", f"model = {_str(m.model)}", f"source = {_str(m.source)}",
                      *_train.dump_lines(m.drive_train, m), f"viscous = {_num(m.viscous)}",
                      f"coulomb = {_num(m.coulomb)}", *_train.dump_subtables(m.drive_train, f"motor.{i}")]
            continue
        lines += [
            "", f"[motor.{i}]", f"model = {_str(m.model)}", f"source = {_str(m.source)}",
            f"stator_mass = {_num(m.stator_mass)}", f"rotor_inertia = {_num(m.rotor_inertia)}",
            f"gear_ratio = {_num(m.gear_ratio)}", f"efficiency = {_num(m.efficiency)}",
            f"torque_continuous = {_num(m.torque_continuous)}", f"torque_peak = {_num(m.torque_peak)}",
            f"speed_max = {_num(m.speed_max)}  # {m.speed_max / RPM:.0f} rpm",
            f"viscous = {_num(m.viscous)}", f"coulomb = {_num(m.coulomb)}",
        ]
    p = arm.payload
    lines += ["", "[payload]", f"mass = {_num(p.mass)}", f"com = {_vec(p.com)}",
              f"inertia = {_vec(p.inertia)}",
              f"ball_mass = {_num(p.ball_mass)}  # {p.ball_mass / OZ:.2f} oz",
              "", "[release]", f"q = {_vec(arm.release_q)}", "", *dump_mechanism(arm.release_mechanism),
              "", "[requirements]",
              f"pitches_per_minute = {_num(arm.requirements.pitches_per_minute)}  # sustained, 1/min"]
    if arm.spin_device is not None:
        lines += ["", *_spin.dump_lines(arm.spin_device)]
    if arm.compliance is not None:
        lines += ["", *dump_compliance(arm.compliance)]
    if arm.safety is not None:
        lines += ["", *_safety.dump_lines(arm.safety)]
    return "\n".join(lines + [""])
