"""The arm and ball as MJCF, and an independent check of the throw in MuJoCo.

:func:`arm_to_mjcf` writes the design as a MuJoCo model (MJCF XML): three hinge joints with
MuJoCo's body frames at the joints (z along the joint axis, DH frame i = body frame ·
Tx(a_i)·Rx(α_i); Siciliano §2.8), each body's merged inertia from
:meth:`pitchbot.arm.design.Arm.params` (``with_ball=False``) moved into its body frame, rotor inertia
as joint ``armature`` = k_r²·I_m (MuJoCo's armature is diagonal: the rotor's off-diagonal
terms I_m3 in B22 and k_r3·I_m3 in B23 are absent), joint-side viscous friction as
``damping``, one ``motor`` actuator per joint taking joint torque (gear 1, unlimited), and
the ball as a free body held at the tip by a ``weld`` equality, switched off through
``data.eq_active`` at separation. Gravity −G0 along z (the world frame is DH frame 0),
contacts off, RK4.

With ``spring`` (a compliant drive train, :mod:`pitchbot.arm.compliance`) each joint becomes two
hinges on the same axis: a rotor body on hinge ``m{i}`` (the motor angle θ, armature k_r²·I_m,
the friction as its damping, the actuator on it) carrying the link on hinge ``q{i}``, whose angle
is then relative, φ = q − θ, with the gearbox as MuJoCo's joint ``stiffness`` k and ``damping`` c:
its passive force −kφ − cφ̇ is the gearbox torque kδ + cδ̇ on the link (δ = θ − q) and its
reaction on the rotor — the two-inertia model of pitchbot's compliant plant. The gearboxes'
backlash is a ``mjcb_passive`` callback on that hinge (:func:`deadband_torque`; MuJoCo's joint
springs are linear). With ``hinge`` links 2 and 3 are split at their tubes' bending hinges: a
flange body on the gearbox's spring (hinge ``g{i}``) carries the link on the tube's (``q{i}``),
a tendon damper spanning the two.

:func:`replay` runs a recorded joint-torque sequence open loop in MuJoCo;
:func:`compare` runs the same sequence in pitchbot's plant (:func:`pitchbot.throwing.sim.rk4_open_loop`,
armature-only variant, same RK4 and step) and flies both balls with pitchbot's flight model
(MuJoCo has no Magnus force). Differences that remain are listed in ``docs/throw.md``.

``mujoco`` is imported only inside the functions that need it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pitchbot.arm import dynamics as dyn
from pitchbot.arm.design import Arm
from pitchbot.arm.params import ArmParams
from pitchbot.throwing import sim as core
from pitchbot.units import IN, MPH

if TYPE_CHECKING:
    from pitchbot.ball.ball import Ball
    from pitchbot.ball.environment import Environment
    from pitchbot.ball.flight import Flight
    from pitchbot.planning.planner import Plan
    from pitchbot.throwing.throw import ControllerConfig

FloatArray = NDArray[np.float64]

__all__ = ["MujocoRelease", "arm_to_mjcf", "ball_sphere_inertia", "closed_loop", "compare", "compare_compliant",
           "deadband_torque", "link_state", "replay", "set_initial_state"]

# DH α_i of the anthropomorphic arm (Siciliano §2.9.7): link 1 twists by π/2, links 2 and 3 not.
_ALPHA = (math.pi / 2.0, 0.0, 0.0)


def ball_sphere_inertia(mass: float, radius: float) -> float:
    """Moment of inertia of a solid sphere about its centre, (2/5)·m·r² [kg·m²]."""
    return 0.4 * mass * radius * radius


def _rx(alpha: float) -> FloatArray:
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v: Any) -> str:
    return " ".join(_f(x) for x in np.ravel(v))


def arm_to_mjcf(arm: Arm, *, params: ArmParams | None = None, ball_mass: float | None = None,
                ball_radius: float = 0.0367, ball_inertia: float | None = None, timestep: float = 2.5e-4,
                weld_timeconst: float | None = None, spring: tuple[FloatArray, FloatArray] | None = None,
                hinge: tuple[FloatArray, FloatArray, float] | None = None, backlash: FloatArray | None = None) -> str:
    """MJCF text of the arm (no ball on the links) plus a welded free-body ball.

    Parameters
    ----------
    arm : Arm
    params : ArmParams, optional
        Link bodies and friction to export (a single design, no ball); default
        ``arm.params(with_ball=False)``.
    ball_mass : float, optional
        [kg]; default the design's ``payload.ball_mass``.
    ball_radius : float
        [m] (only the sphere geom and the default inertia use it).
    ball_inertia : float, optional
        The ball's moment of inertia about its centre [kg·m²]; default a solid sphere.
    timestep : float
        MuJoCo's step [s] (RK4).
    weld_timeconst : float, optional
        Time constant of the weld's soft constraint [s]; default 2·timestep, the stiffest
        MuJoCo allows without disabling its safety clamp.
    spring : (ndarray, ndarray), optional
        Gearbox stiffness k [N·m/rad] and damping c [N·m·s/rad] per joint, shape (3,) each: the
        compliant drive train (module docstring); None = rigid joints.
    hinge : (ndarray, ndarray, float), optional
        With ``spring``: each link's bending hinge, stiffness k_h and damping c_h per joint (∞
        stiffness = no hinge on that link), and the armature ε [kg·m²] of the output flange that
        splits the gearbox spring from the tube's: the link becomes flange body on hinge
        ``g{i}`` (the gearbox, ``spring``) carrying the link on hinge ``q{i}`` (the tube).
    backlash : ndarray, shape (3,), optional
        With ``spring``: joints whose play β > 0 get no MuJoCo stiffness or damping on their
        gearbox hinge; :func:`replay` applies the dead-zone torque through ``mjcb_passive``.

    Returns
    -------
    str
        MJCF XML.
    """
    p = params if params is not None else arm.params(with_ball=False)
    if np.ndim(p.mass) != 1:
        raise ValueError("arm_to_mjcf exports one design: params must not carry a batch axis")
    mb = arm.payload.ball_mass if ball_mass is None else float(ball_mass)
    ib = ball_sphere_inertia(mb, ball_radius) if ball_inertia is None else float(ball_inertia)
    tc = 2.0 * timestep if weld_timeconst is None else float(weld_timeconst)
    a = (0.0, float(arm.a2), float(arm.a3))
    kr, im = np.asarray(p.gear_ratio), np.asarray(p.rotor_inertia)
    lines = [
        f'<mujoco model="{arm.name or "pitchbot arm"}">',
        '  <compiler angle="radian" inertiafromgeom="false"/>',
        f'  <option timestep="{_f(timestep)}" integrator="RK4" gravity="0 0 {_f(-float(p.gravity))}">',
        '    <flag contact="disable"/>',
        '  </option>',
        '  <worldbody>',
    ]
    indent = "    "
    dampers: list[tuple[int, float]] = []
    for i in range(3):
        r = _rx(_ALPHA[i])
        com = np.array([a[i], 0.0, 0.0]) + r @ np.asarray(p.com[i])
        inertia = r @ np.asarray(p.inertia[i]) @ r.T
        full = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
        if i == 0:
            pose = 'pos="0 0 0"'
        else:
            w, x = math.cos(_ALPHA[i - 1] / 2.0), math.sin(_ALPHA[i - 1] / 2.0)  # quaternion of Rx(α)
            pose = f'pos="{_f(a[i - 1])} 0 0" quat="{_f(w)} {_f(x)} 0 0"'
        armature = _f(kr[i] ** 2 * im[i])
        if spring is not None:  # the rotor on its own hinge, the link on the gearbox spring
            kg, cg = (0.0, 0.0) if backlash is not None and backlash[i] > 0 else (spring[0][i], spring[1][i])
            split = hinge is not None and math.isfinite(float(hinge[0][i]))
            lines += [
                f'{indent}<body name="rotor{i + 1}" {pose}>',
                (f'{indent}  <joint name="m{i + 1}" type="hinge" axis="0 0 1" pos="0 0 0" '
                 f'armature="{armature}" damping="{_f(p.viscous[i])}"/>'),
                # a rotor body needs a mass for MuJoCo; its spin inertia is the armature: 1 µg
                f'{indent}  <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>',
            ]
            if split:  # the output flange between the gearbox's spring and the tube's hinge
                assert hinge is not None
                lines += [
                    f'{indent}  <body name="flange{i + 1}" pos="0 0 0">',
                    (f'{indent}    <joint name="g{i + 1}" type="hinge" axis="0 0 1" pos="0 0 0" '
                     f'armature="{_f(hinge[2])}" stiffness="{_f(kg)}"/>'),
                    f'{indent}    <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>',
                ]
                indent += "  "
                # the damper spans the pair (a tendon on g + q, below): on the light flange alone
                # it would make an overdamped mode of rate c/ε no explicit step can follow
                dampers.append((i + 1, cg))
                kg, cg = float(hinge[0][i]), 0.0
            lines += [
                f'{indent}  <body name="link{i + 1}" pos="0 0 0">',
                (f'{indent}    <joint name="q{i + 1}" type="hinge" axis="0 0 1" pos="0 0 0" '
                 f'stiffness="{_f(kg)}" damping="{_f(cg)}"/>'),
            ]
            indent += "  "
        else:
            lines += [
                f'{indent}<body name="link{i + 1}" {pose}>',
                (f'{indent}  <joint name="q{i + 1}" type="hinge" axis="0 0 1" pos="0 0 0" '
                 f'armature="{armature}" damping="{_f(p.viscous[i])}"/>'),
            ]
        lines.append(f'{indent}  <inertial pos="{_vec(com)}" mass="{_f(p.mass[i])}" fullinertia="{_vec(full)}"/>')
        indent += "  "
    lines.append(f'{indent}<site name="tip" pos="{_f(a[2])} 0 0"/>')
    while indent != "    ":
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += [
        f'    <body name="ball" pos="{_f(a[1] + a[2])} 0 0">',
        '      <freejoint name="ball"/>',
        f'      <inertial pos="0 0 0" mass="{_f(mb)}" diaginertia="{_vec([ib, ib, ib])}"/>',
        f'      <geom type="sphere" size="{_f(ball_radius)}" contype="0" conaffinity="0" mass="0"/>',
        '    </body>',
        '  </worldbody>',
        '  <equality>',
        (f'    <weld name="grip" body1="link3" body2="ball" relpose="{_f(a[2])} 0 0 1 0 0 0" '
        f'solref="{_f(tc)} 1" solimp="0.9999 0.9999 0.001 0.5 2"/>'),
        '  </equality>',
    ]
    if dampers:
        lines.append('  <tendon>')
        for j, cj in dampers:  # δ̇ = −(φ̇_g + φ̇_q): the gearbox-and-tube pair's damper, rotor to link
            lines += [f'    <fixed name="damper{j}" damping="{_f(cj)}">',
                      f'      <joint joint="g{j}" coef="1"/>', f'      <joint joint="q{j}" coef="1"/>', '    </fixed>']
        lines.append('  </tendon>')
    lines.append('  <actuator>')
    for i in range(3):
        on = f"m{i + 1}" if spring is not None else f"q{i + 1}"
        lines.append(f'    <motor name="m{i + 1}" joint="{on}" gear="1" ctrllimited="false"/>')
    lines += ['  </actuator>', '</mujoco>', '']
    return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class MujocoRelease:
    """MuJoCo's state at separation, base frame (DH frame 0), SI.

    Attributes
    ----------
    q, dq : ndarray, shape (3,)
        Joint state.
    tip_position, tip_velocity : ndarray, shape (3,)
        The ``tip`` site (origin of DH frame 3).
    ball_position, ball_velocity, ball_spin : ndarray, shape (3,)
        The free ball's centre, velocity and angular velocity (world axes).
    q_end : ndarray, shape (3,)
        Joint positions at the end of the replay.
    """

    q: FloatArray
    dq: FloatArray
    tip_position: FloatArray
    tip_velocity: FloatArray
    ball_position: FloatArray
    ball_velocity: FloatArray
    ball_spin: FloatArray
    q_end: FloatArray


def _model(arm: Arm, params: ArmParams | None, timestep: float, ball_radius: float,
           ball_inertia: float | None, spring: tuple[FloatArray, FloatArray] | None = None,
           hinge: tuple[FloatArray, FloatArray, float] | None = None, backlash: FloatArray | None = None) -> Any:
    import mujoco

    xml = arm_to_mjcf(arm, params=params, timestep=timestep, ball_radius=ball_radius, ball_inertia=ball_inertia,
                      spring=spring, hinge=hinge, backlash=backlash)
    return mujoco.MjModel.from_xml_string(xml)


def _address(m: Any, name: str) -> int | None:
    """qpos (= qvel: hinges before the free joint) address of joint ``name``, None if the model has none."""
    try:
        return int(m.jnt_qposadr[m.joint(name).id])
    except KeyError:
        return None


def _joints(m: Any) -> tuple[list[int], list[int] | None, int, int]:
    """qpos (= qvel) addresses of the link hinges q1–q3, the rotor hinges m1–m3 (None on a rigid
    model), and the ball's qpos and qvel addresses."""
    link = [int(m.jnt_qposadr[m.joint(f"q{i}").id]) for i in (1, 2, 3)]
    rotor = [int(m.jnt_qposadr[m.joint(f"m{i}").id]) for i in (1, 2, 3)] if _address(m, "m1") is not None else None
    ball = m.joint("ball").id
    return link, rotor, int(m.jnt_qposadr[ball]), int(m.jnt_dofadr[ball])


def _gearbox_hinges(m: Any) -> list[int]:
    """Per joint the address of the gearbox's hinge: the flange's ``g{i}`` on a split link, else ``q{i}``."""
    out = []
    for i in (1, 2, 3):
        g = _address(m, f"g{i}")
        out.append(g if g is not None else int(m.jnt_qposadr[m.joint(f"q{i}").id]))
    return out


def link_state(m: Any, d: Any) -> tuple[FloatArray, FloatArray]:
    """The links' absolute joint angles and speeds (q = θ + φ on a compliant model, θ + φ_g + φ_h on
    a split link)."""
    link, rotor, _, _ = _joints(m)
    q, dq = d.qpos[link].copy(), d.qvel[link].copy()
    if rotor is not None:
        q += d.qpos[rotor]
        dq += d.qvel[rotor]
        for j, g in enumerate(_gearbox_hinges(m)):
            if g != link[j]:
                q[j] += d.qpos[g]
                dq[j] += d.qvel[g]
    return q, dq


def set_initial_state(mujoco: Any, m: Any, d: Any, arm: Arm, q0: FloatArray, dq0: FloatArray,
                      motor: tuple[FloatArray, FloatArray] | None = None,
                      split: FloatArray | None = None) -> None:
    """Put the arm at (q0, dq0) with the ball welded to the tip; on a compliant model the rotors
    at ``motor`` = (θ0, θ̇0) (default: at the links' state, no deflection). On a split link the
    deflection θ − q is shared between the gearbox and the tube in the ratio ``split`` (3,), the
    tube's share (k/k_h: the same torque through both springs)."""
    link, rotor, bq, bv = _joints(m)
    if rotor is not None:
        th, dth = motor if motor is not None else (q0, dq0)
        d.qpos[rotor], d.qvel[rotor] = th, dth
        d.qpos[link], d.qvel[link] = q0 - th, dq0 - dth
        for j, g in enumerate(_gearbox_hinges(m)):
            if g != link[j]:
                share = 0.0 if split is None else float(split[j])
                rel, drel = q0[j] - th[j], dq0[j] - dth[j]
                d.qpos[link[j]], d.qvel[link[j]] = share * rel, share * drel
                d.qpos[g], d.qvel[g] = (1.0 - share) * rel, (1.0 - share) * drel
    else:
        d.qpos[link], d.qvel[link] = q0, dq0
    mujoco.mj_kinematics(m, d)
    bid = m.body("link3").id
    rot = d.xmat[bid].reshape(3, 3)
    jac = arm.jacobian(q0)
    d.qpos[bq:bq + 3] = arm.forward_kinematics(q0)
    d.qpos[bq + 3:bq + 7] = d.xquat[bid]
    d.qvel[bv:bv + 3] = jac[:3] @ dq0
    d.qvel[bv + 3:bv + 6] = rot.T @ (jac[3:] @ dq0)  # a free joint's angular velocity is in the body frame
    mujoco.mj_forward(m, d)


_SEPARATION = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


def _state(mujoco: Any, m: Any, d: Any) -> _SEPARATION:
    mujoco.mj_forward(m, d)
    sid = m.site("tip").id
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel, 0)  # [angular, linear], world axes
    bid = m.body("ball").id
    rot = d.xmat[bid].reshape(3, 3)
    _, _, bq, bv = _joints(m)
    q, dq = link_state(m, d)
    return (q, dq, d.site_xpos[sid].copy(), vel[3:].copy(),
            d.qpos[bq:bq + 3].copy(), d.qvel[bv:bv + 3].copy(), rot @ d.qvel[bv + 3:bv + 6])


def deadband_torque(delta: float, rate: float, stiffness: float, damping: float, backlash: float) -> float:
    """The gearbox's torque on the link [N·m] at deflection δ [rad] and its rate [rad/s], for MuJoCo's
    ``mjcb_passive``: written again from :mod:`pitchbot.arm.compliance`'s definition (zero inside the
    play |δ| ≤ β/2, beyond it k(δ ∓ β/2) + cδ̇, a contact pushing only), not :func:`pitchbot.throwing.sim.spring_torque`."""
    half = 0.5 * backlash
    if delta > half:
        return max(stiffness * (delta - half) + damping * rate, 0.0)
    if delta < -half:
        return min(stiffness * (delta + half) + damping * rate, 0.0)
    return 0.0


def replay(arm: Arm, q0: FloatArray, dq0: FloatArray, tau: FloatArray, period: float, t_separation: float, *,
           substeps: int = 2, params: ArmParams | None = None, ball_radius: float = 0.0367,
           ball_inertia: float | None = None, spring: tuple[FloatArray, FloatArray] | None = None,
           motor: tuple[FloatArray, FloatArray] | None = None,
           hinge: tuple[FloatArray, FloatArray, float] | None = None,
           backlash: FloatArray | None = None) -> MujocoRelease:
    """Apply a joint-torque sequence open loop in MuJoCo (zero-order hold at ``period``).

    The step that contains ``t_separation`` is split there (``opt.timestep`` set for one step):
    the weld is switched off exactly at separation, as pitchbot's plant does.

    Parameters
    ----------
    arm : Arm
    q0, dq0 : ndarray, shape (3,)
        Initial joint state; the ball starts at the tip, moving with it.
    tau : ndarray, shape (K, 3)
        Joint torques [N·m].
    period : float
        Hold time of each torque [s].
    t_separation : float
        [s].
    substeps : int
        MuJoCo steps per period (dt = period / substeps).
    params, ball_radius, ball_inertia, spring
        As for :func:`arm_to_mjcf` (with ``spring`` the torques act on the rotors).
    motor : (ndarray, ndarray), optional
        The rotors' initial (θ0, θ̇0), shape (3,) each, on a compliant model.
    hinge, backlash
        As for :func:`arm_to_mjcf`: the links split at their bending hinges, and the gearboxes'
        play (its dead zone applied by a ``mjcb_passive`` callback, :func:`deadband_torque`, on each
        gearbox hinge; the initial deflection then holds the teeth in contact on the loaded side).

    Returns
    -------
    MujocoRelease
        ``q``, ``dq`` and ``q_end`` are the links' (absolute) joint state.
    """
    import mujoco

    dt = period / substeps
    m = _model(arm, params, dt, ball_radius, ball_inertia, spring, hinge, backlash)
    d = mujoco.MjData(m)
    split = None
    if hinge is not None and spring is not None:
        k_g, k_h = np.asarray(spring[0], float), np.asarray(hinge[0], float)
        # the tube's share of a deflection beyond the play: the same torque through both springs
        split = np.where(np.isfinite(k_h), k_g / (k_g + np.where(np.isfinite(k_h), k_h, 1.0)), 0.0)
    q0, dq0 = np.asarray(q0, float), np.asarray(dq0, float)
    set_initial_state(mujoco, m, d, arm, q0, dq0, motor, split)
    if backlash is not None and motor is not None and split is not None:
        # the play is the gearbox's: the tube carries k_eff(|δ| − β/2), the gearbox the rest
        link, _, _, _ = _joints(m)
        for j, g in enumerate(_gearbox_hinges(m)):
            if g != link[j]:
                rel = q0[j] - motor[0][j]  # = −δ
                excess = np.sign(rel) * max(abs(rel) - 0.5 * float(backlash[j]), 0.0)
                d.qpos[link[j]] = float(split[j]) * excess
                d.qpos[g] = rel - d.qpos[link[j]]
        mujoco.mj_forward(m, d)
    if backlash is not None and spring is not None and np.any(np.asarray(backlash) > 0):
        gear = _gearbox_hinges(m)
        dof = gear  # hinges come before the ball's free joint: qpos and qvel addresses are equal
        k, c, b = (np.asarray(x, dtype=float) for x in (spring[0], spring[1], backlash))

        def passive(_m: Any, data: Any) -> None:
            for j in range(3):
                if b[j] > 0:  # the hinge's angle is φ = −δ (link relative to rotor)
                    data.qfrc_passive[dof[j]] += deadband_torque(-data.qpos[gear[j]], -data.qvel[dof[j]],
                                                                 k[j], c[j], b[j])

        mujoco.set_mjcb_passive(passive)
    try:
        return _replay_steps(mujoco, m, d, tau, period, t_separation, substeps)
    finally:
        mujoco.set_mjcb_passive(None)


def _replay_steps(mujoco: Any, m: Any, d: Any, tau: FloatArray, period: float, t_separation: float,
                  substeps: int) -> MujocoRelease:
    dt = period / substeps
    state: _SEPARATION | None = None
    for k in range(tau.shape[0]):
        d.ctrl[:] = tau[k]
        for j in range(substeps):
            t = k * period + j * dt
            if state is None and t + dt > t_separation:
                h1 = t_separation - t
                if h1 > 1e-12:
                    m.opt.timestep = h1
                    mujoco.mj_step(m, d)
                state = _state(mujoco, m, d)
                d.eq_active[0] = 0
                if dt - h1 > 1e-12:
                    m.opt.timestep = dt - h1
                    mujoco.mj_step(m, d)
                m.opt.timestep = dt
            else:
                mujoco.mj_step(m, d)
    if state is None:
        raise ValueError(f"t_separation = {t_separation} s is outside the replayed span 0–{tau.shape[0] * period} s")
    return MujocoRelease(*state, q_end=link_state(m, d)[0])


def _replay_params(arm: Arm, ball_inertia: float) -> tuple[ArmParams, ArmParams]:
    """pitchbot's (free, held) parameters of a replay: no Coulomb friction (MuJoCo's is another model),
    the ball a point mass at the tip plus its own moment of inertia (MuJoCo's free sphere, welded)."""
    free = core.scale_params(arm.params(with_ball=False), coulomb=0.0)
    held = core.add_point_mass(free, arm.payload.ball_mass)
    held = ArmParams.make(a2=held.a2, a3=held.a3, mass=held.mass, com=held.com,
                          inertia=held.inertia + np.array([0.0, 0.0, 1.0])[:, None, None] * ball_inertia * np.eye(3),
                          rotor_inertia=held.rotor_inertia, gear_ratio=held.gear_ratio, viscous=held.viscous,
                          coulomb=held.coulomb, gravity=held.gravity)
    return free, held


def _plate_distance_in(f1: Flight, f2: Flight) -> float:
    """How far apart two flights cross the plate [in]."""
    return float(math.hypot(f1.plate_x - f2.plate_x, f1.plate_z - f2.plate_z) / IN)


def _fly(arm: Arm, p: FloatArray, v: FloatArray, w: FloatArray, ball: Ball, env: Environment) -> Flight:
    from pitchbot.ball.flight import fly

    return fly(arm.to_statcast(p), arm.vector_to_statcast(v), arm.vector_to_statcast(w), ball=ball, env=env)


def compare(plan: Plan, *, controller: ControllerConfig | None = None, substeps: int = 2,
            ball: Ball | None = None, env: Environment | None = None) -> dict[str, Any]:
    """Throw ``plan`` in closed loop, replay its joint torques in MuJoCo and in pitchbot, compare.

    First :func:`pitchbot.throwing.throw.throw` runs the plan on the nominal plant without Coulomb
    friction, with an ideal current loop, exact sensors and an instant release (``controller``
    as given, default computed torque). The joint torque the drives delivered at each control
    sample, held for the period, is then the input of two open-loop runs: MuJoCo
    (:func:`replay`) and pitchbot's plant (:func:`pitchbot.throwing.sim.rk4_open_loop`) with the
    armature-only rotor model MuJoCo has, the same RK4 step and the same separation instant.
    Coulomb friction is off in both (MuJoCo's ``frictionloss`` is a different,
    constraint-based model). A third run, pitchbot with its full rotor model, measures the
    off-diagonal rotor terms. The ball's own moment of inertia (a solid sphere in MuJoCo) is
    added to link 3 in pitchbot's held parameters.

    ``substeps`` RK4 steps per control period in both engines (default 2, 0.25 ms: the weld's
    time constant is 2·dt, so a finer step makes MuJoCo's grip stiffer).

    ``ball`` and ``env`` (the ball MuJoCo carries and the flights' ball and air) default to the
    plan's own (``plan.ball``, ``plan.env``); a value given here wins.

    Returns
    -------
    dict
        ``tip_velocity_rel_diff`` (|Δv|/|v| between MuJoCo's and pitchbot's armature-only
        tip velocity at separation), ``tip_position_diff_m``, ``ball_velocity_rel_diff``
        (MuJoCo's ball against its own tip: the weld's softness), ``ball_spin_diff_radps``,
        ``plate_diff_in`` (pitchbot vs MuJoCo, both balls flown with pitchbot's flight model),
        ``offdiag_velocity_rel_diff`` and ``offdiag_plate_diff_in`` (pitchbot full vs
        armature-only), ``q_end_diff_rad`` (20 ms after separation), ``release_speed_mph``,
        the three flights and MuJoCo's :class:`MujocoRelease`.
    """
    from pitchbot.throwing.throw import PlantConfig, ReleaseConfig, SensorConfig, throw

    ball = ball if ball is not None else plan.ball
    env = env if env is not None else plan.env
    result = throw(plan, controller=controller, sensors=SensorConfig.perfect(), release=ReleaseConfig.perfect(),
                   plant=PlantConfig.perfect(coulomb=False, substeps=substeps), ball=ball, env=env)
    arm = result.arm
    period = float(result.t[1] - result.t[0])
    m = substeps or result.configs["plant"].substeps
    t_sep = float(result.release.t)
    k_end = math.ceil(t_sep / period) + 40  # 20 ms past separation: enough to see both arms carry on
    tau = np.asarray(result.tau_applied[:k_end])
    q0, dq0 = result.q[0], result.dq[0]
    bl = ball
    ib = ball_sphere_inertia(arm.payload.ball_mass, bl.radius)
    free, held = _replay_params(arm, ib)
    im3, kr3 = float(free.rotor_inertia[2]), float(free.gear_ratio[2])
    delta_b = np.array([[0.0, 0.0, 0.0], [0.0, -im3, -kr3 * im3], [0.0, -kr3 * im3, 0.0]])

    def pitchbot_run(db: FloatArray | None) -> tuple[FloatArray, ...]:
        drive = core.Drive(held=held, free=free, gear_ratio=arm.gear_ratio, efficiency=arm.efficiency,
                           torque_peak=np.full(3, np.inf), speed_max=np.full(3, np.inf), delta_b=db,
                           joint_torque_input=True)
        qs, dqs, qk, _ = core.rk4_open_loop(drive, q0, dq0, tau, period, t_sep, substeps=m)
        return qs, dqs, qk[-1]

    q_a, dq_a, qend_a = pitchbot_run(delta_b)
    q_f, dq_f, _ = pitchbot_run(None)
    mj = replay(arm, q0, dq0, tau, period, t_sep, substeps=m, params=free, ball_radius=bl.radius, ball_inertia=ib)
    v_a = arm.tip_velocity(q_a, dq_a)
    v_f = arm.tip_velocity(q_f, dq_f)
    w_a = arm.jacobian(q_a)[3:] @ dq_a
    w_f = arm.jacobian(q_f)[3:] @ dq_f
    f_a = _fly(arm, arm.forward_kinematics(q_a), v_a, w_a, bl, env)
    f_f = _fly(arm, arm.forward_kinematics(q_f), v_f, w_f, bl, env)
    f_mj = _fly(arm, mj.ball_position, mj.ball_velocity, mj.ball_spin, bl, env)
    speed = float(np.linalg.norm(v_a))

    return {
        "tip_velocity_rel_diff": float(np.linalg.norm(mj.tip_velocity - v_a) / speed),
        "tip_position_diff_m": float(np.linalg.norm(mj.tip_position - arm.forward_kinematics(q_a))),
        "ball_velocity_rel_diff": float(np.linalg.norm(mj.ball_velocity - mj.tip_velocity) / speed),
        "ball_spin_diff_radps": float(np.linalg.norm(mj.ball_spin - w_a)),
        "plate_diff_in": _plate_distance_in(f_mj, f_a),
        "offdiag_velocity_rel_diff": float(np.linalg.norm(v_f - v_a) / speed),
        "offdiag_plate_diff_in": _plate_distance_in(f_f, f_a),
        "q_end_diff_rad": float(np.max(np.abs(mj.q_end - qend_a))),
        "release_speed_mph": speed / MPH,
        "flight_pitchbot": f_a, "flight_pitchbot_full": f_f, "flight_mujoco": f_mj, "mujoco": mj,
    }


def compare_compliant(plan: Plan, *, substeps: int = 2, ball: Ball | None = None, env: Environment | None = None,
                      stiffness_scale: float = 1.0, link_modes: bool | None = False, backlash: bool = False,
                      mujoco_substeps: int | None = None, flange_inertia: float = 1e-5) -> dict[str, Any]:
    """:func:`compare` for the compliant drive train.

    The plan is thrown on pitchbot's compliant plant (the design's ``[compliance]`` stiffness ×
    ``stiffness_scale`` and damping, :func:`pitchbot.throwing.throw.compliant_drive`; nominal, no
    Coulomb friction, ideal current loop, exact sensors, instant release) with the computed-torque
    controller without computation delay (with one sample of delay the gearbox modes go unstable
    in closed loop: ``docs/throw.md``). The drive torques it delivered to the motors, held over each
    control period, are replayed open loop on three plants with the same RK4 step: MuJoCo's rotor +
    spring hinges (:func:`arm_to_mjcf` with ``spring``), pitchbot's compliant plant, and pitchbot's
    rigid armature-only plant (the size of the compliance's own effect, which the first two must
    agree far better than).

    With ``link_modes`` (None: the design's) the links bend: pitchbot's plant has each gearbox in
    series with its tube's root hinge as one spring (:mod:`pitchbot.arm.compliance`), MuJoCo splits
    the link at the hinge — a flange body of armature ``flange_inertia`` [kg·m²] on the gearbox's
    spring carrying the link on the tube's spring (undamped springs,
    the pair's damper c a tendon from rotor to link: the series pair is then exactly pitchbot's
    spring-damper as the flange's inertia → 0). The flange's own mode, √((k_g + k_h)/ε), needs
    MuJoCo's finer step ``mujoco_substeps`` (default: ω·dt ≤ 1.5); pitchbot keeps ``substeps``.
    With ``backlash`` both have the gearboxes' play, MuJoCo through :func:`deadband_torque` on the
    gearbox hinge; not together with the link modes (on a split link the play is the gearbox's
    alone and the pair's damper spans both springs: inside the play MuJoCo's tube would still
    carry its damper's torque, pitchbot's series element nothing — two models, not two engines).

    Returns
    -------
    dict
        ``tip_velocity_rel_diff`` and ``plate_diff_in`` (MuJoCo vs pitchbot, compliant),
        ``elastic_tip_speed_mps`` (|J(q)(q̇ − θ̇)| at separation in pitchbot: the part of the tip's
        velocity the motor encoders do not see), ``rigid_velocity_rel_diff`` and ``rigid_plate_diff_in``
        (pitchbot compliant vs rigid on the same torques), ``q_end_diff_rad`` (links, 20 ms after
        separation), ``release_speed_mph``, ``substeps`` (the replays' steps per period), the flights
        and MuJoCo's :class:`MujocoRelease`.
    """
    from pitchbot.throwing.throw import (
        ControllerConfig,
        PlantConfig,
        ReleaseConfig,
        SensorConfig,
        compliant_drive,
        throw,
    )

    ball = ball if ball is not None else plan.ball
    env = env if env is not None else plan.env
    comp = plan.arm.compliance
    on = comp is not None and (comp.link_modes if link_modes is None else link_modes)
    if backlash and on:
        raise ValueError("compare_compliant compares the backlash (link_modes=False) and the link modes "
                         "(backlash=False) one at a time: with both, the split link's play is a different model")
    cfg = PlantConfig.perfect(coulomb=False, substeps=substeps, compliance=True, backlash=backlash,
                              stiffness_scale=stiffness_scale, link_modes=link_modes)
    result = throw(plan, controller=ControllerConfig.perfect(), sensors=SensorConfig.perfect(),
                   release=ReleaseConfig.perfect(), plant=cfg, ball=ball, env=env)
    arm = result.arm
    assert comp is not None  # the throw was compliant
    period = float(result.t[1] - result.t[0])
    t_sep = float(result.release.t)
    k_end = math.ceil(t_sep / period) + 40
    tau = np.asarray(result.tau_applied[:k_end])
    rec = result.sim.record
    assert rec is not None  # throw() records
    th0, dth0 = rec["q_motor"][0, 0], rec["dq_motor"][0, 0]
    q0, dq0 = result.q[0], result.dq[0]
    free, held = _replay_params(arm, ball_sphere_inertia(arm.payload.ball_mass, ball.radius))
    rigid = core.Drive(held=held, free=free, gear_ratio=arm.gear_ratio, efficiency=arm.efficiency,
                       torque_peak=np.full(3, np.inf), speed_max=np.full(3, np.inf), joint_torque_input=True)
    spring = compliant_drive(arm, cfg, rigid).spring
    assert spring is not None
    k, c = np.asarray(spring.stiffness, dtype=float), np.asarray(spring.damping, dtype=float)
    play = np.asarray(spring.backlash, dtype=float)
    hinge = None
    sub = substeps
    gear = (k, c)
    if on:
        k_h = np.asarray(comp.hinge, dtype=float) * stiffness_scale
        k_g = np.asarray(comp.stiffness, dtype=float) * stiffness_scale
        k_g = np.where(np.isfinite(k_h), k_g, k)
        hinge = (k_h, np.zeros(3), float(flange_inertia))
        gear = (k_g, c)  # on a split link c is the pair's damper, rotor to link (arm_to_mjcf)
        w_f = math.sqrt(float(np.max(np.where(np.isfinite(k_h), k_g + k_h, 0.0))) / flange_inertia)
        sub = mujoco_substeps or max(substeps, math.ceil(w_f * period / 1.5))
    elif mujoco_substeps:
        sub = mujoco_substeps
    flex = core.compliant(rigid, k, c, play)
    xs, vs, xk, _ = core.rk4_open_loop(flex, np.concatenate([q0, th0]), np.concatenate([dq0, dth0]), tau, period,
                                       t_sep, substeps=substeps)
    q_p, dq_p = xs[:3], vs[:3]
    im3, kr3 = float(free.rotor_inertia[2]), float(free.gear_ratio[2])
    delta_b = np.array([[0.0, 0.0, 0.0], [0.0, -im3, -kr3 * im3], [0.0, -kr3 * im3, 0.0]])
    q_r, dq_r, _, _ = core.rk4_open_loop(replace(rigid, delta_b=delta_b), q0, dq0, tau, period, t_sep,
                                         substeps=substeps)
    mj = replay(arm, q0, dq0, tau, period, t_sep, substeps=sub, params=free, ball_radius=ball.radius,
                ball_inertia=ball_sphere_inertia(arm.payload.ball_mass, ball.radius), spring=gear,
                motor=(th0, dth0), hinge=hinge, backlash=play if np.any(play > 0) else None)
    v_p, v_r = arm.tip_velocity(q_p, dq_p), arm.tip_velocity(q_r, dq_r)
    f_p = _fly(arm, arm.forward_kinematics(q_p), v_p, arm.jacobian(q_p)[3:] @ dq_p, ball, env)
    f_r = _fly(arm, arm.forward_kinematics(q_r), v_r, arm.jacobian(q_r)[3:] @ dq_r, ball, env)
    f_mj = _fly(arm, mj.ball_position, mj.ball_velocity, mj.ball_spin, ball, env)
    speed = float(np.linalg.norm(v_p))

    return {
        "tip_velocity_rel_diff": float(np.linalg.norm(mj.tip_velocity - v_p) / speed),
        "plate_diff_in": _plate_distance_in(f_mj, f_p),
        "elastic_tip_speed_mps": float(np.linalg.norm(v_p - arm.tip_velocity(q_p, vs[3:]))),
        "rigid_velocity_rel_diff": float(np.linalg.norm(v_r - v_p) / speed),
        "rigid_plate_diff_in": _plate_distance_in(f_r, f_p),
        "q_end_diff_rad": float(np.max(np.abs(mj.q_end - xk[-1, :3]))),
        "release_speed_mph": speed / MPH,
        "substeps": sub,
        "flight_pitchbot": f_p, "flight_pitchbot_rigid": f_r, "flight_mujoco": f_mj, "mujoco": mj,
    }


def closed_loop(result: Any, *, substeps: int | None = None,
                torque: Callable[..., FloatArray] | None = None) -> tuple[FloatArray, FloatArray]:
    """The same closed-loop throw stepped in MuJoCo from Python (the benchmark's baseline).

    Computed torque with the nominal model (:func:`pitchbot.arm.dynamics.inverse_dynamics`,
    single-state path) on the same reference as pitchbot's controller, exact sensors, the
    result's control period and computation delay, joint torque held over each period, the
    weld switched off at the first MuJoCo step at or after the result's separation instant.

    Parameters
    ----------
    result : pitchbot.throwing.throw.ThrowResult
    substeps : int, optional
        MuJoCo steps per control period; default the result's.
    torque : callable, optional
        ``torque(model, q, dq, ddq)`` of the controller, ``model`` a
        :class:`~pitchbot.arm.dynamics.DynamicsModel`; default
        :func:`pitchbot.arm.dynamics.inverse_dynamics` (the benchmark passes the raw compiled
        kernel, the call pitchbot's own loop makes, to compare like with like).

    Returns
    -------
    q, dq : ndarray, shape (K, 3)
        Joint state at the control samples.
    """
    import mujoco

    from pitchbot.throwing.throw import reference_trajectory

    arm = result.arm
    cfg = result.configs["controller"]
    period = float(result.t[1] - result.t[0])
    m_sub = substeps or result.configs["plant"].substeps
    ref = reference_trajectory(arm, result.plan, period, result.configs["plant"].settle)
    m = _model(arm, None, period / m_sub, 0.0367, None)
    d = mujoco.MjData(m)
    set_initial_state(mujoco, m, d, arm, ref.q[0], ref.dq[0])
    kp, kd = cfg.gains
    held, free = arm.dynamics_model(with_ball=True), arm.dynamics_model(with_ball=False)
    t_sep = float(result.release.t)
    K = len(ref.q)
    qs, dqs = np.empty((K, 3)), np.empty((K, 3))
    u_prev = None
    for k in range(K):
        q, dq = d.qpos[:3].copy(), d.qvel[:3].copy()
        qs[k], dqs[k] = q, dq
        a = ref.ddq[k] + kp * (ref.q[k] - q) + kd * (ref.dq[k] - dq)
        u = (torque or dyn.inverse_dynamics)(held if ref.held[k] else free, q, dq, a)
        d.ctrl[:] = u if (cfg.delay_samples == 0 or u_prev is None) else u_prev
        u_prev = u
        for _ in range(m_sub):
            if d.eq_active[0] and d.time >= t_sep - 1e-12:
                d.eq_active[0] = 0
            mujoco.mj_step(m, d)
    return qs, dqs
