"""Export an :class:`~pitchbot.arm.design.Arm` design as URDF (for Pinocchio, MuJoCo, ROS tools).

DH and URDF place a joint's rotation differently: DH link i is Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)
(rotate first), while a URDF joint applies its fixed ``<origin>`` first and then rotates about
its axis. The mapping used here (one joint per DH joint, axis z):

* URDF link ``link<i>``'s frame = DH frame i−1 rotated by θ_i about z_{i−1};
* joint i+1's ``<origin>`` in ``link<i>`` = Tz(d_i)·Tx(a_i)·Rx(α_i), i.e. Rx(π/2) for joint 2
  and Tx(a2) for joint 3; the same transform places the massless DH-frame links
  ``dh_frame_1``, ``dh_frame_2`` and ``tool0`` (DH frame 3, the ball's centre at release),
  and ``tip`` is kept on ``tool0`` by a fixed joint (MuJoCo fuses fixed links unless told not
  to: the file says ``fusestatic="false"`` in MuJoCo's ``<mujoco>`` extension).

The root link ``world`` is the Statcast frame (:mod:`pitchbot.field.geometry`: origin at the
rear point of home plate, +y toward the pitcher, +z up) and holds the pitcher's rubber; the fixed
joint ``world_to_base`` places ``base_link`` (DH frame 0, at joint 2) at
:attr:`Arm.base_transform` on the mound. The base's yaw is about z, so gravity stays −z.

Each link carries only its own inertial; the motor stators (point masses at joints 2 and 3;
motor 1's on the fixed base), the gripper and the ball are separate child links on fixed
joints, so a URDF reader merges them itself — an independent check of
:meth:`pitchbot.arm.design.Arm.params`. Limits: position [q_min, q_max], velocity =
:attr:`Arm.dq_max`, effort = :attr:`Arm.torque_peak_joint`. Visual and collision geometry
comes from :func:`arm_shapes` (it never enters the dynamics).

URDF has no field for a motor's rotor inertia. Each joint gets a standard ``<transmission>``
(``transmission_interface/SimpleTransmission``, ``<mechanicalReduction>`` = k_r) whose
``<actuator>`` carries the extension elements ``<rotorInertia>`` (I_m, motor side, kg·m²) and
``<armature>`` (k_r²·I_m, joint side, kg·m²); URDF readers ignore them. Give the armature to
the simulator yourself: MuJoCo's joint ``armature`` (:func:`pitchbot.throwing.mujoco_check.arm_to_mjcf`
does) and Pinocchio's ``model.armature`` take the reflected diagonal term k_r²·I_m only; the
gyroscopic coupling terms of the rotors (e.g. k_r3·I_m3 in B23, Siciliano §7.3) are in
:mod:`pitchbot.arm.dynamics` but in neither simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal
from xml.sax.saxutils import quoteattr

import numpy as np

from pitchbot.field import geometry as field

if TYPE_CHECKING:
    from pitchbot.arm.design import Arm

__all__ = ["BALL_RADIUS", "HOUSING_DENSITY", "Shape", "arm_shapes", "arm_to_urdf", "dh_offsets"]

#: Ball radius for drawing: a 9 1/8 in circumference, the middle of OBR 3.01's 9 to 9 1/4 in [m].
BALL_RADIUS = 9.125 * 0.0254 / (2.0 * math.pi)
#: Mean density of a servo motor with its planetary gearbox, for its drawn size only [kg/m³]
#: (never in the dynamics): an aluminium-cased motor and steel gears, about 30 kg in a
#: ~0.25 m × ⌀0.24 m envelope (a Kollmorgen AKM8x + WITTENSTEIN SP+ 180 pair) ≈ 2,700 kg/m³.
HOUSING_DENSITY = 2700.0

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Shape:
    """One piece of the arm's visual and collision geometry.

    Attributes
    ----------
    name : str
        What it is (``"link2_tube"``, ``"motor2_housing"``, ...).
    link : str
        The URDF link it is rigid with.
    kind : {"cylinder", "sphere", "box"}
    size : tuple of float
        Cylinder (radius, length) with its axis along the shape's z; sphere (radius,); box
        (x, y, z) edge lengths [m].
    xyz, rpy : tuple of 3 float
        Pose of the shape's centre in the link's frame [m, rad].
    collision : bool
        Whether it is also collision geometry (the ball is not: it leaves the hand).
    """

    name: str
    link: str
    kind: Literal["cylinder", "sphere", "box"]
    size: tuple[float, ...]
    xyz: Vec3
    rpy: Vec3 = (0.0, 0.0, 0.0)
    collision: bool = True


def dh_offsets(a2: float, a3: float) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """Fixed transform Tz(d_i)·Tx(a_i)·Rx(α_i) of each DH link as URDF (xyz, rpy).

    Returns
    -------
    list of 3 (xyz [m], rpy [rad]) pairs
        DH frame i in URDF link i's frame, i = 1, 2, 3.

    Examples
    --------
    >>> dh_offsets(0.6, 0.7)[0]
    ((0.0, 0.0, 0.0), (1.5707963267948966, 0.0, 0.0))
    """
    return [((0.0, 0.0, 0.0), (float(np.pi / 2), 0.0, 0.0)),
            ((float(a2), 0.0, 0.0), (0.0, 0.0, 0.0)),
            ((float(a3), 0.0, 0.0), (0.0, 0.0, 0.0))]


def _housing_radius(mass: float) -> float:
    """Radius of a cylinder as long as it is wide holding ``mass`` at :data:`HOUSING_DENSITY`."""
    return float((mass / (2.0 * math.pi * HOUSING_DENSITY)) ** (1.0 / 3.0))


def arm_shapes(arm: Arm) -> tuple[Shape, ...]:
    """The arm's drawn and collision geometry, sized from the design's own numbers.

    * Links 2 and 3 are tubes from joint to joint (length a_i); a thin-walled tube has the
      axial moment I_xx = m·r², so r = √(I_xx/m) (the default design's 80 and 50 mm tubes).
    * Link 1 is a vertical turret centred on its centre of mass, 2·|c_y| tall (y1 is vertical),
      radius from a solid cylinder's axial moment I_yy = m·r²/2; a pedestal of the same radius
      (``base_link``) carries it down to the mound.
    * Each motor + gearbox is a cylinder along its joint axis as long as it is wide, holding the
      stator mass at :data:`HOUSING_DENSITY`; motor 1 stands at the foot of the pedestal.
    * The gripper is a box around its centre of mass; the ball a sphere of :data:`BALL_RADIUS`
      at ``tool0`` (visual only).

    Returns
    -------
    tuple of Shape
        In URDF link frames (see :func:`arm_to_urdf`).

    Examples
    --------
    >>> from pitchbot.arm.design import Arm
    >>> tube = {s.name: s for s in arm_shapes(Arm.default())}["link2_tube"]
    >>> round(tube.size[0], 3), tube.size[1]
    (0.04, 0.65)
    """
    out: list[Shape] = []
    l1 = arm.links[0]
    height = max(2.0 * abs(l1.com[1]), 0.05)
    r1 = math.sqrt(2.0 * l1.inertia[1] / l1.mass)
    out.append(Shape("link1_turret", "link1", "cylinder", (r1, height), (0.0, 0.0, -height / 2)))
    pedestal = arm.base.height - height
    if pedestal > 0:
        out.append(Shape("pedestal", "base_link", "cylinder", (r1, pedestal),
                         (0.0, 0.0, -height - pedestal / 2)))
    along_x = (0.0, math.pi / 2, 0.0)  # a cylinder's z onto the link's x
    for i, length in ((1, arm.a2), (2, arm.a3)):
        link = arm.links[i]
        r = math.sqrt(link.inertia[0] / link.mass)
        out.append(Shape(f"link{i + 1}_tube", f"link{i + 1}", "cylinder", (r, float(length)),
                         (float(length) / 2, 0.0, 0.0), along_x))
    r = _housing_radius(arm.motors[0].stator_mass)
    out.append(Shape("motor1_housing", "base_link", "cylinder", (r, 2 * r), (0.0, 0.0, -arm.base.height + r)))
    for j, frame in ((1, "motor2_stator"), (2, "motor3_stator")):
        r = _housing_radius(arm.motors[j].stator_mass)
        out.append(Shape(f"motor{j + 1}_housing", frame, "cylinder", (r, 2 * r), (0.0, 0.0, 0.0)))
    pl = arm.payload
    length = max(2.0 * abs(pl.com[0]), 2.0 * BALL_RADIUS)
    out.append(Shape("hand", "gripper", "box", (length, 2.0 * BALL_RADIUS, 2.0 * BALL_RADIUS),
                     (-length / 2 - BALL_RADIUS, 0.0, 0.0)))
    out.append(Shape("ball", "ball", "sphere", (BALL_RADIUS,), (0.0, 0.0, 0.0),
                     collision=False))
    return tuple(out)


def _f(x: float) -> str:
    return repr(float(x))


def _triple(v: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(_f(x) for x in v)


def _origin(xyz: tuple[float, ...], rpy: tuple[float, ...] = (0.0, 0.0, 0.0)) -> str:
    return f'<origin xyz="{_triple(xyz)}" rpy="{_triple(rpy)}"/>'


def _inertial(mass: float, com: tuple[float, ...], moments: tuple[float, ...],
              rpy: tuple[float, ...] = (0.0, 0.0, 0.0)) -> str:
    ixx, iyy, izz = moments
    return (f"<inertial>{_origin(com, rpy)}<mass value=\"{_f(mass)}\"/>"
            f"<inertia ixx=\"{_f(ixx)}\" ixy=\"0.0\" ixz=\"0.0\" iyy=\"{_f(iyy)}\" iyz=\"0.0\" "
            f"izz=\"{_f(izz)}\"/></inertial>")


#: RGBA of each kind of part: the tubes carbon grey, housings aluminium, the ball white.
_COLOURS = {"link": "0.15 0.15 0.17 1", "motor": "0.70 0.72 0.75 1", "hand": "0.85 0.45 0.10 1",
            "ball": "0.97 0.97 0.95 1", "pedestal": "0.35 0.35 0.38 1", "rubber": "1 1 1 1"}


def _geometry(s: Shape) -> str:
    if s.kind == "cylinder":
        return f'<geometry><cylinder radius="{_f(s.size[0])}" length="{_f(s.size[1])}"/></geometry>'
    if s.kind == "sphere":
        return f'<geometry><sphere radius="{_f(s.size[0])}"/></geometry>'
    return f'<geometry><box size="{_triple(s.size)}"/></geometry>'


def _visuals(shapes: list[Shape]) -> str:
    out = []
    for s in shapes:
        colour = next(v for k, v in _COLOURS.items() if s.name.startswith(k))
        out.append(f"<visual name={quoteattr(s.name)}>{_origin(s.xyz, s.rpy)}{_geometry(s)}"
                   f"<material name=\"{s.name.split('_')[0]}\"><color rgba=\"{colour}\"/></material></visual>")
        if s.collision:
            out.append(f"<collision name={quoteattr(s.name + '_collision')}>{_origin(s.xyz, s.rpy)}{_geometry(s)}</collision>")
    return "".join(out)


def _rpy_of(R: np.ndarray) -> Vec3:
    """URDF roll-pitch-yaw (R = Rz(y)·Ry(p)·Rx(r)) of a rotation matrix, away from pitch ±90°."""
    return (float(math.atan2(R[2, 1], R[2, 2])), float(-math.asin(max(-1.0, min(1.0, R[2, 0])))),
            float(math.atan2(R[1, 0], R[0, 0])))


def arm_to_urdf(arm: Arm, *, name: str | None = None, with_ball: bool = True, world: bool = True) -> str:
    """URDF text for ``arm`` (see the module docstring for the frame mapping).

    Parameters
    ----------
    arm : Arm
        The design.
    name : str, optional
        Robot name; default ``"pitchbot_arm"``.
    with_ball : bool
        Include the ball as a fixed point-mass link at ``tool0``.
    world : bool
        Root the tree at a ``world`` link (the Statcast frame, with the rubber) and place
        ``base_link`` on the mound; False roots it at ``base_link`` (DH frame 0).

    Returns
    -------
    str
        A URDF document. Lengths in m, masses in kg, inertias in kg·m², angles in rad,
        velocity limits in rad/s, effort limits in N·m (joint side).

    Examples
    --------
    >>> from pitchbot.arm.design import Arm
    >>> text = arm_to_urdf(Arm.default())
    >>> text.count("<joint "), text.count("<transmission ")  # 3 revolute, 11 fixed (one the spin device), 3 in transmissions
    (17, 3)
    """
    offsets = dh_offsets(arm.a2, arm.a3)
    dq_max, effort = arm.dq_max, arm.torque_peak_joint
    robot = name or "pitchbot_arm"
    shapes: dict[str, list[Shape]] = {}
    for s in arm_shapes(arm):
        shapes.setdefault(s.link, []).append(s)

    def link(name: str, inertial: str = "") -> str:
        return f"  <link name=\"{name}\">{inertial}{_visuals(shapes.get(name, []))}</link>"

    def fixed(child: str, parent_link: str, xyz: tuple[float, ...] = (0.0, 0.0, 0.0),
              rpy: tuple[float, ...] = (0.0, 0.0, 0.0), joint: str | None = None) -> str:
        return (f"  <joint name=\"{joint or child + '_mount'}\" type=\"fixed\"><parent link=\"{parent_link}\"/>"
                f"<child link=\"{child}\"/>" + _origin(xyz, rpy) + "</joint>")

    out = [
        '<?xml version="1.0"?>',
        f"<robot name={quoteattr(robot)}>",
        "  <!-- Generated by pitchbot.arm.urdf from an Arm design. SI units: m, kg, kg·m², rad, rad/s, N·m.",
        "       world = Statcast frame (rear point of home plate, +y to the pitcher, +z up); base_link = DH frame 0.",
        "       URDF link i = DH frame i-1 rotated by q_i; DH frame i = fixed link dh_frame_i (tool0 for i = 3).",
        "       Rotor inertias are NOT in URDF (it has no field for them): each <transmission> actuator carries them",
        "       as the extension elements <rotorInertia> (motor side) and <armature> (k_r² I_m, joint side): "
        + ", ".join(f"I_m{i} = {_f(m.rotor_inertia)} kg·m² at k_r{i} = {_f(m.gear_ratio)}"
                    for i, m in enumerate(arm.motors, 1))
        + "; set the reflected k_r²·I_m as MuJoCo joint armature / Pinocchio model.armature. -->",
        # MuJoCo's URDF extension: keep the fixed frames (tip) and the visual geometry
        '  <mujoco><compiler fusestatic="false" discardvisual="false" inertiafromgeom="false"/></mujoco>',
    ]
    if world:
        rubber = Shape("rubber", "world", "box", (field.RUBBER_WIDTH, field.RUBBER_DEPTH, field.RUBBER_HEIGHT),
                       (0.0, field.RUBBER_Y + field.RUBBER_DEPTH / 2, field.RUBBER_HEIGHT / 2))
        shapes["world"] = [rubber]
        T = arm.base_transform
        out += [link("world"), fixed("base_link", "world", tuple(T[:3, 3]), _rpy_of(T[:3, :3]),
                                     joint="world_to_base")]
    out += [
        link("base_link"),
        # motor 1 is on the ground: a point mass on the fixed base, at joint 1 (origin of frame 0)
        link("motor1_stator", _inertial(arm.motors[0].stator_mass, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))),
        fixed("motor1_stator", "base_link"),
    ]
    parent = "base_link"
    parent_origin: tuple[tuple[float, float, float], tuple[float, float, float]] = ((0.0, 0.0, 0.0),
                                                                                     (0.0, 0.0, 0.0))
    for i, (body, joint) in enumerate(zip(arm.links, arm.joints), 1):
        xyz, rpy = offsets[i - 1]
        # link i's own inertial: given in DH frame i, which sits at Tz(d)Tx(a)Rx(α) in this link's frame
        R = _rx(rpy[0])
        com = np.asarray(xyz) + R @ np.asarray(body.com)
        out.append(link(f"link{i}", _inertial(body.mass, tuple(com), body.inertia, rpy)))
        out.append(
            f"  <joint name=\"joint{i}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"link{i}\"/>"
            + _origin(*parent_origin) + '<axis xyz="0 0 1"/>'
            + f"<limit lower=\"{_f(joint.q_min)}\" upper=\"{_f(joint.q_max)}\" velocity=\"{_f(dq_max[i - 1])}\" "
            f"effort=\"{_f(effort[i - 1])}\"/></joint>")
        frame = "tool0" if i == 3 else f"dh_frame_{i}"
        out.append(link(frame))
        out.append(fixed(frame, f"link{i}", xyz, rpy, joint=f"{frame}_fixed"))
        parent, parent_origin = f"link{i}", (xyz, rpy)

    zero = (0.0, 0.0, 0.0)
    # stator of motor i+1 at joint i+1 = origin of DH frame i, rigid with link i
    out += [link("motor2_stator", _inertial(arm.motors[1].stator_mass, zero, zero)),
            fixed("motor2_stator", "dh_frame_1"),
            link("motor3_stator", _inertial(arm.motors[2].stator_mass, zero, zero)),
            fixed("motor3_stator", "dh_frame_2")]
    pl = arm.payload
    out += [link("gripper", _inertial(pl.mass, pl.com, pl.inertia)), fixed("gripper", "tool0")]
    if arm.spin_device is not None:  # its rigid body; the spin itself is not a URDF joint
        sd = arm.spin_device
        out += [link("spin_device", _inertial(sd.total_mass, sd.com, sd.inertia)), fixed("spin_device", "tool0")]
    if with_ball:
        out += [link("ball", _inertial(pl.ball_mass, zero, zero)), fixed("ball", "tool0")]
    # the ball's centre at release, kept as its own frame for tools that fuse massless links
    out += [link("tip"), fixed("tip", "tool0", joint="tip_fixed")]
    for i, m in enumerate(arm.motors, 1):
        out.append(
            f"  <transmission name=\"transmission{i}\"><type>transmission_interface/SimpleTransmission</type>"
            f"<joint name=\"joint{i}\"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>"
            f"</joint><actuator name=\"motor{i}\"><mechanicalReduction>{_f(m.gear_ratio)}</mechanicalReduction>"
            f"<rotorInertia>{_f(m.rotor_inertia)}</rotorInertia>"
            f"<armature>{_f(m.gear_ratio ** 2 * m.rotor_inertia)}</armature></actuator></transmission>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _rx(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
