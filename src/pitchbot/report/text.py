"""A human-readable design report of an :class:`~pitchbot.arm.design.Arm` (and a JSON-ready summary).

SI inside; the report adds ft, mph, rpm and degrees where a person reads them, all
converted by :mod:`pitchbot.units`. Statcast quantities (``release_pos_x``,
``release_pos_z``, ``release_extension``) follow the Baseball Savant CSV documentation.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from pitchbot.arm.design import Arm
from pitchbot.field import geometry as field
from pitchbot.units import m_to_ft, mps_to_mph, rad_to_deg, radps_to_rpm

__all__ = ["design_report", "design_summary", "drive_lines", "gearbox_lines", "max_speed_along", "max_tip_speed", "release_window"]


def max_tip_speed(arm: Arm, q: Any) -> tuple[float, np.ndarray]:
    """Largest tip speed |J_P(q)·q̇| over the box |q̇_i| ≤ dq_max_i, and the q̇ reaching it.

    |J_P·q̇| is convex in q̇, so its maximum over the box is at one of the 8 vertices.

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (3,)
        Pose [rad].

    Returns
    -------
    speed : float
        [m/s].
    dq : ndarray, shape (3,)
        The vertex [rad/s].
    """
    vertices = np.array(list(itertools.product((-1.0, 1.0), repeat=3))) * arm.dq_max
    speeds = np.linalg.norm(arm.tip_velocity(np.broadcast_to(np.asarray(q, float), (8, 3)), vertices), axis=-1)
    k = int(np.argmax(speeds))
    return float(speeds[k]), vertices[k]


def max_speed_along(arm: Arm, q: Any, direction: Any) -> tuple[float, np.ndarray]:
    """Largest tip speed in a given base-frame direction within the joint speed limits.

    Maximise s subject to J_P(q)·q̇ = s·d, |q̇_i| ≤ dq_max_i: with J_P invertible
    q̇ = s·J_P⁻¹·d, so s = min_i dq_max_i / |(J_P⁻¹·d)_i|.

    Returns
    -------
    speed : float
        [m/s] (0 at a singular pose, smallest singular value of J_P < 1e-9·reach).
    dq : ndarray, shape (3,)
        The joint rates [rad/s].
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    J = arm.jacobian(q)[:3, :]
    if arm.min_singular_value(q) < 1e-9 * arm.reach:  # singular: only a plane of velocities is reachable
        return 0.0, np.zeros(3)
    x = np.linalg.solve(J, d)
    with np.errstate(divide="ignore"):
        s = float(np.min(arm.dq_max / np.abs(x)))
    return s, s * x


def release_window(arm: Arm, n: int = 25) -> dict[str, list[float]]:
    """Range of Statcast release coordinates the tip reaches inside the joint limits [ft].

    Sampled on an n×n×n grid of joint angles within [q_min, q_max]; tip positions
    below the mound surface at the base (``base.surface_height``, a floor
    that ignores the slope under the tip) are dropped.

    Returns
    -------
    dict
        ``release_pos_x_ft``, ``release_pos_z_ft``, ``release_extension_ft``: [min, max].
    """
    grids = [np.linspace(lo, hi, n) for lo, hi in zip(arm.q_min, arm.q_max)]
    q = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, 3)
    p = arm.to_statcast(arm.forward_kinematics(q))
    p = p[p[:, 2] >= arm.base.surface_height]
    ext = field.RUBBER_Y - p[:, 1]
    return {
        "release_pos_x_ft": [float(m_to_ft(p[:, 0].min())), float(m_to_ft(p[:, 0].max()))],
        "release_pos_z_ft": [float(m_to_ft(p[:, 2].min())), float(m_to_ft(p[:, 2].max()))],
        "release_extension_ft": [float(m_to_ft(ext.min())), float(m_to_ft(ext.max()))],
    }


def design_summary(arm: Arm) -> dict[str, Any]:
    """Everything the report prints, as plain JSON-serialisable values (SI plus labelled extras).

    Examples
    --------
    >>> s = design_summary(Arm.default())
    >>> s["reach_m"]
    1.4
    """
    params = arm.params()
    b = arm.base
    q_rel = np.asarray(arm.release_q, dtype=float)
    p_rel = arm.to_statcast(arm.forward_kinematics(q_rel))
    home = arm.vector_from_statcast([0.0, -1.0, 0.0])  # horizontal, toward home plate
    v_box, dq_box = max_tip_speed(arm, q_rel)
    v_home, dq_home = max_speed_along(arm, q_rel, home)
    joints = []
    for i, (j, m) in enumerate(zip(arm.joints, arm.motors)):
        joints.append({
            "joint": i + 1,
            "q_min_rad": j.q_min, "q_max_rad": j.q_max,
            "q_min_deg": float(rad_to_deg(j.q_min)), "q_max_deg": float(rad_to_deg(j.q_max)),
            "dq_max_rad_s": float(arm.dq_max[i]), "dq_max_rpm": float(radps_to_rpm(arm.dq_max[i])),
            "dq_max_joint_rad_s": j.dq_max, "ddq_max_rad_s2": j.ddq_max,
            "motor": {
                "model": m.model, "source": m.source, "stator_mass_kg": m.stator_mass,
                "rotor_inertia_kg_m2": m.rotor_inertia, "gear_ratio": m.gear_ratio, "efficiency": m.efficiency,
                "torque_continuous_nm": m.torque_continuous, "torque_peak_nm": m.torque_peak,
                "speed_max_rad_s": m.speed_max, "speed_max_rpm": float(radps_to_rpm(m.speed_max)),
                "reflected_inertia_kg_m2": m.gear_ratio**2 * m.rotor_inertia,
            },
            "joint_side": {
                "torque_continuous_nm": float(arm.torque_continuous_joint[i]),
                "torque_peak_nm": float(arm.torque_peak_joint[i]),
                "speed_max_rad_s": m.speed_max / m.gear_ratio,
                "speed_max_rpm": float(radps_to_rpm(m.speed_max / m.gear_ratio)),
                "viscous_nms_rad": float(params.viscous[i]), "coulomb_nm": float(params.coulomb[i]),
            },
        })
    return {
        "name": arm.name,
        "dh": [{"link": 1, "a_m": 0.0, "d_m": 0.0, "alpha_rad": float(np.pi / 2), "theta": "q1"},
               {"link": 2, "a_m": arm.a2, "d_m": 0.0, "alpha_rad": 0.0, "theta": "q2"},
               {"link": 3, "a_m": arm.a3, "d_m": 0.0, "alpha_rad": 0.0, "theta": "q3"}],
        "base": {
            "height_m": b.height, "x_m": b.x, "forward_m": b.forward, "yaw_rad": b.yaw,
            "mound_height_m": b.surface_height,
            "joint2_statcast_m": arm.base_transform[:3, 3].tolist(),
            "joint2_height_ft": float(m_to_ft(arm.base_transform[2, 3])),
        },
        "reach_m": arm.reach,
        "inner_reach_m": abs(arm.a2 - arm.a3),
        "release_window": release_window(arm),
        "masses_kg": {
            "links": [lk.mass for lk in arm.links],
            "motors": [m.stator_mass for m in arm.motors],
            "gripper": arm.payload.mass, "ball": arm.payload.ball_mass,
            "bodies": params.mass.tolist(),
            "moving": arm.mass_moving, "total": arm.mass_total,
        },
        "joints": joints,
        "release_pose": {
            "q_rad": q_rel.tolist(),
            "release_pos_x_ft": float(m_to_ft(p_rel[0])),
            "release_pos_z_ft": float(m_to_ft(p_rel[2])),
            "release_extension_ft": float(m_to_ft(field.RUBBER_Y - p_rel[1])),
            "manipulability_m3": float(arm.manipulability(q_rel)),
            "min_singular_value_m": float(arm.min_singular_value(q_rel)),
            "max_tip_speed_m_s": v_box, "max_tip_speed_mph": float(mps_to_mph(v_box)),
            "max_tip_speed_dq_rad_s": dq_box.tolist(),
            "max_speed_toward_plate_m_s": v_home,
            "max_speed_toward_plate_mph": float(mps_to_mph(v_home)),
            "max_speed_toward_plate_dq_rad_s": dq_home.tolist(),
        },
    }


def _fmt_opt(x: float | None, spec: str = ".3g") -> str:
    return "-" if x is None else format(x, spec)


def design_report(arm: Arm) -> str:
    """A plain-text design report (what ``pitchbot design`` would print).

    Examples
    --------
    >>> print(design_report(Arm.default()).splitlines()[0])
    Arm design: pitchbot research prototype (default)
    """
    s = design_summary(arm)
    b, r, m = s["base"], s["release_pose"], s["masses_kg"]
    w = s["release_window"]
    out = [f"Arm design: {s['name'] or '(unnamed)'}", ""]
    out += ["DH table (Siciliano §2.9.7)", "  link   a [m]    d [m]   alpha [rad]  theta"]
    for row in s["dh"]:
        out.append(f"  {row['link']:>4}  {row['a_m']:7.4f}  {row['d_m']:7.4f}  {row['alpha_rad']:11.4f}  {row['theta']}")
    out += ["", "Base on the mound (Statcast frame)",
            (f"  joint 2 {b['height_m']:.3f} m above the mound surface ({b['mound_height_m']:.3f} m above home plate "
            f"there), {b['forward_m']:.3f} m in front of the rubber, x = {b['x_m']:.3f} m, yaw {b['yaw_rad']:.3f} rad"),
            f"  joint 2 at height {b['joint2_height_ft']:.2f} ft above home plate",
            "", "Reach",
            f"  {s['inner_reach_m']:.3f} m to {s['reach_m']:.3f} m from joint 2",
            ("  release window inside the joint limits, above the mound: "
            f"release_pos_z {w['release_pos_z_ft'][0]:.2f} to {w['release_pos_z_ft'][1]:.2f} ft, "
            f"release_extension {w['release_extension_ft'][0]:.2f} to {w['release_extension_ft'][1]:.2f} ft, "
            f"release_pos_x {w['release_pos_x_ft'][0]:.2f} to {w['release_pos_x_ft'][1]:.2f} ft"),
            "", "Masses [kg]",
            "  links " + ", ".join(f"{x:.3f}" for x in m["links"])
            + "; motor stators " + ", ".join(f"{x:.3f}" for x in m["motors"])
            + f"; gripper {m['gripper']:.3f}; ball {m['ball']:.3f}",
            "  merged bodies 1-3 " + ", ".join(f"{x:.3f}" for x in m["bodies"])
            + f"; moving {m['moving']:.3f}; total {m['total']:.3f}",
            "", "Joints (joint side)",
            ("  joint  q_min..q_max [deg]   dq_max [rad/s] (rpm)   ddq_max [rad/s²]   "
            "torque cont/peak [N·m]")]
    for j in s["joints"]:
        js = j["joint_side"]
        out.append(f"  {j['joint']:>5}  {j['q_min_deg']:7.1f}..{j['q_max_deg']:6.1f}     "
                   f"{j['dq_max_rad_s']:7.2f} ({j['dq_max_rpm']:6.1f})      {_fmt_opt(j['ddq_max_rad_s2']):>8}"
                   f"          {js['torque_continuous_nm']:.1f} / {js['torque_peak_nm']:.1f}")
    out += ["", "Motors (motor side -> joint side)"]
    for j in s["joints"]:
        mo, js = j["motor"], j["joint_side"]
        out += [f"  motor {j['joint']}: {mo['model']}",
                (f"    k_r {mo['gear_ratio']:g}, efficiency {mo['efficiency']:g}; torque {mo['torque_continuous_nm']:g}"
                f" / {mo['torque_peak_nm']:g} N·m at the motor -> {js['torque_continuous_nm']:.1f} / "
                f"{js['torque_peak_nm']:.1f} N·m at the joint"),
                (f"    speed {mo['speed_max_rpm']:.0f} rpm at the motor -> {js['speed_max_rpm']:.1f} rpm "
                f"({js['speed_max_rad_s']:.2f} rad/s) at the joint; rotor {mo['rotor_inertia_kg_m2']:.3g} kg·m² "
                f"(reflected {mo['reflected_inertia_kg_m2']:.3g}); stator {mo['stator_mass_kg']:g} kg"),
                f"    source: {mo['source']}"]
    out += ["", "Representative release pose",
            "  q = [" + ", ".join(f"{x:.3f}" for x in r["q_rad"]) + "] rad: "
            f"release_pos_x {r['release_pos_x_ft']:.2f} ft, release_pos_z {r['release_pos_z_ft']:.2f} ft, "
            f"release_extension {r['release_extension_ft']:.2f} ft",
            (f"  manipulability {r['manipulability_m3']:.4f} m³, smallest singular value of J_P "
            f"{r['min_singular_value_m']:.4f} m/rad"),
            f"  max tip speed within the joint speed limits: {r['max_tip_speed_m_s']:.1f} m/s "
            f"({r['max_tip_speed_mph']:.1f} mph) at dq = [" + ", ".join(f"{x:.1f}" for x in r['max_tip_speed_dq_rad_s'])
            + "] rad/s",
            f"  max speed horizontally toward home plate: {r['max_speed_toward_plate_m_s']:.1f} m/s "
            f"({r['max_speed_toward_plate_mph']:.1f} mph) at dq = ["
            + ", ".join(f"{x:.1f}" for x in r['max_speed_toward_plate_dq_rad_s']) + "] rad/s",
            ""]
    return "\n".join(out)


def _target_label(target: Any) -> str:
    if isinstance(target, int):
        return f"zone {target}"
    if isinstance(target, str):
        return repr(target)
    return f"plate_x {m_to_ft(target[0]):+.2f} ft, plate_z {m_to_ft(target[1]):.2f} ft"


def _spin_lines(plan: Any) -> list[str]:
    """Where the ball's spin comes from, what it is (Savant's terms), and what it does at the plate."""
    s, sens, sp = plan.summary, plan.sensitivities, plan.spin
    source = {"hand": "the hand", "device": "the hand + the spin device", "given": "as given"}[sp.get("source", "hand")]
    lines = [(f"  spin ({source}): {s['release_spin_rate']:.0f} rpm, spin_axis {s['spin_axis']:.0f}° "
              f"(180 = backspin, 0 = topspin), {s['spin_efficiency']:.2f} active; it moves the pitch by "
              f"{sens['spin_effect_in'][0]:+.1f} in (x), {sens['spin_effect_in'][1]:+.1f} in (z) at the plate")]
    st = sp.get("setting")
    if st:
        lines.append(f"  spin device: {sp['device_rpm']:.0f} of {sp['device_limit_rpm']:.0f} rpm, tilt "
                     f"{math.degrees(st['tilt']):+.1f}°, gyro {math.degrees(st['gyro']):+.1f}°; set before the motion "
                     f"(spin-up {sp['spin_up_s'] * 1000:.0f} ms, gimbal {sp['gimbal_s'] * 1000:.0f} ms); reaction on "
                     f"the joints ≤ {max(sp['reaction_joint_torque_nm']):.2f} N·m with the ball in the hand (in the planned torques)")
        mo = sp.get("motor")
        if mo:
            lines.append(f"  spin device motor ({mo['motor']}): peak {mo['envelope_ratio']:.2f}× its envelope "
                         f"({mo['envelope_at']}), holding the spin through the throw ≤ {mo['hold_torque_peak_nm']:.3f} N·m; "
                         f"winding {mo['winding_peak_c']:.0f} °C of {mo['winding_max_c']:.0f} °C at "
                         f"{mo['pitches_per_minute']:.1f} pitches/min (its own limit {mo['sustained_pitches_per_minute']:.0f}/min)")
    return lines


def plan_report(plan: Any, arm: Arm) -> str:
    """What a user wants to know about a planned pitch, in the units analysts and engineers read.

    Parameters
    ----------
    plan : pitchbot.planning.planner.Plan
    arm : Arm
        The design it was planned for (for the limits).
    """
    s, r, req, sens = plan.summary, plan.release, plan.requirements, plan.sensitivities
    ask = plan.request
    typical = plan.spin.get("typical")
    lines = [
        f"Pitch: {ask['speed_mph']:g} mph to {_target_label(ask['target'])} for {ask['batter']}",
        "",
        "Release",
        (f"  release_speed {s['release_speed']:.2f} mph   release_pos_x {s['release_pos_x']:.2f} ft   "
        f"release_pos_z {s['release_pos_z']:.2f} ft   release_extension {s['release_extension']:.2f} ft"),
        (f"  at t = {r.t * 1000:.0f} ms of a {plan.t[-1] * 1000:.0f} ms motion "
        f"(wind-up {plan.durations[0] * 1000:.0f} ms, follow-through {plan.durations[1] * 1000:.0f} ms)"),
        "  joint   q [deg]   dq [rad/s] (of limit)",
    ]
    for j in range(3):
        lines.append(f"      {j + 1}  {rad_to_deg(r.q[j]):8.1f}  {r.dq[j]:9.2f} ({abs(r.dq[j]) / arm.dq_max[j]:5.1%})")
    lines += [*_spin_lines(plan),
        "",
        "Predicted pitch (Statcast columns)",
        (f"  plate_x {s['plate_x']:+.3f} ft ({s['plate_x'] * 12:+.2f} in)   plate_z {s['plate_z']:.3f} ft "
        f"({s['plate_z'] * 12:.2f} in)   zone {s.get('zone', '-')}   {'strike' if s.get('type') == 'S' else 'ball'}"),
        (f"  plate speed {s['plate_speed']:.1f} mph   flight time {s['flight_time'] * 1000:.0f} ms   "
        f"pfx_x {s['pfx_x'] * 12:+.1f} in   pfx_z {s['pfx_z'] * 12:+.1f} in"
        + (f"   (typical {typical['pitch']}: {typical['pfx_x']:+.1f}, {typical['pfx_z']:+.1f} in)" if typical else "")),
        (f"  sensitivity to release timing: {sens['timing_in_per_ms_total']:.1f} in per ms "
        f"(x {sens['timing_in_per_ms'][0]:+.1f}, z {sens['timing_in_per_ms'][1]:+.1f})"),
        "",
        "Drives (peak over the motion, against the design's limits)",
        ("  joint  motor torque [N·m] peak/limit   RMS   joint torque peak [N·m]   speed peak [rpm motor] (limit)"
        "   power peak [kW]   energy [J]"),
    ]
    for j in range(3):
        lines.append(
            f"      {j + 1}  {req['torque_peak_motor'][j]:8.1f} / {arm.torque_peak_motor[j]:6.1f} "
            f"({1 - plan.margins['motor_torque'][j]:5.1%})  {req['torque_rms_motor'][j]:6.1f}"
            f"   {req['torque_peak_joint'][j]:10.1f}            {req['speed_peak_motor_rpm'][j]:7.0f} "
            f"({radps_to_rpm(arm.motors[j].speed_max):5.0f})          {req['power_peak_motor'][j] / 1000:6.2f}"
            f"        {req['energy_positive_motor'][j]:7.1f}")
    lines.append("  (RMS over the whole motion; compare it with the motor's continuous torque "
                 f"{', '.join(f'{x:g}' for x in arm.torque_continuous_motor)} N·m for repeated pitches)")
    lines += drive_lines(plan.drive, plan.duty)
    if plan.design_toml:
        lines += gearbox_lines(plan.gearbox)
    return "\n".join(lines) + "\n"


def gearbox_lines(report: dict[str, Any]) -> list[str]:
    """Each joint's gearbox against its catalogue limits (``plan.gearbox``), as report lines: per
    checked joint the tightest limits (demand / allowed), then each broken limit with its fix."""
    from pitchbot.planning.gearbox_report import failure_messages

    lines = ["", f"Gearboxes against their catalogue limits (at {report['pitches_per_minute']:g} pitches/min)"]
    for j, g in enumerate(report["joints"]):
        if not g["checked"]:
            lines.append(f"  joint {j + 1}: {g['note']}")
            continue
        figs = sorted(((k, v) for k, v in g["limits"].items() if v["demand"] > 0 and v["allowed"] > 0),
                      key=lambda kv: -kv[1]["demand"] / kv[1]["allowed"])
        lines.append(f"  joint {j + 1} {g['gearbox']}: " + ", ".join(
            f"{v['symbol']} {v['demand']:,.0f}/{v['allowed']:,.0f} {v['unit']}" for _, v in figs[:4])
            + ("  OK" if not g["failures"] else "  FAILS"))
    lines += [f"  {m}" for m in failure_messages(report)]
    return lines


def drive_lines(drive: dict[str, Any], duty: dict[str, Any]) -> list[str]:
    """The drive and DC-bus figures of a plan (``plan.drive``, ``plan.duty``), as report lines.

    Per joint the worst operating point against the torque–speed envelope (needed / available
    in its quadrant, at what motor speed), peak electrical power and regenerated energy; then
    the bus's peak power, the energy it takes back per pitch, the capacitor bank or brake
    resistor that absorbs it, and the sustained pitch rate. Empty if the plan has no report.
    """
    if not drive:
        return []
    lines = ["", "Drives against the torque–speed envelope, and the DC bus",
             "  joint  worst point: needed / available [N·m] at [rpm]   peak power [kW]   regenerated [J]"]
    for j, J in enumerate(drive["joints"]):
        k = int(J["envelope_ratio_at"])
        lines.append(f"      {j + 1}  {abs(J['motor_torque'][k]):7.1f} / {J['torque_available_quadrant'][k]:6.1f} "
                     f"({J['envelope_ratio_max']:5.1%}) at {radps_to_rpm(abs(J['motor_speed'][k])):5.0f}"
                     f"{'' if J['motor_torque'][k] * J['motor_speed'][k] >= 0 else ' braking':8s}"
                     f"   {J['peak_power_w'] / 1000:6.2f}          {J['regen_energy_j']:7.0f}")
    u = drive["bus_voltage"]
    if not math.isfinite(u):
        lines.append("  bus: no catalogue drives in the design (hand-given motor figures): not modelled")
        return lines
    brake = drive["brake_resistor"]
    lines += [
        (f"  bus at {u:g} V: peak {drive['bus_peak_power_w'] / 1000:.1f} kW ({drive['bus_peak_current_a']:.0f} A), "
         f"regenerated {drive['bus_regen_energy_j'] / 1000:.2f} kJ per pitch"),
        (f"  absorbed by a capacitor bank of {drive['capacitor_f'] * 1000:.0f} mF ({u:g} → {drive['bus_voltage_max']:g} V) "
         f"or a brake resistor of {brake['peak_power_w'] / 1000:.1f} kW peak, ≤ {brake['resistance_max_ohm']:.1f} Ω, "
         f"{brake['energy_per_pitch_j'] / 1000:.2f} kJ per pitch"),
    ]
    rate = duty.get("sustained_pitches_per_minute") if duty else None
    if rate is not None:
        lines.append(f"  sustained pitch rate: {rate:.0f} pitches/min (joint {duty['limiting_joint']} limits; "
                     "two-node thermal model with estimated losses)")
    return lines


def throw_report(summary: dict[str, Any]) -> str:
    """The closed-loop throw against its plan (``ThrowResult.summary()``), as a person reads it."""
    s = summary
    deg = [f"{rad_to_deg(x):.3f}" for x in s["tracking_rms_rad"]]
    at_release = [f"{rad_to_deg(x):.3f}" for x in s["tracking_release_rad"]]
    peak = ", ".join(f"{a:.1f}/{b:.1f}" for a, b in zip(s["peak_motor_torque_Nm"], s["torque_peak_motor_Nm"]))
    lines = [
        "Thrown in closed loop",
        (f"  release_speed {s['release_speed']:.2f} mph ({s['release_speed_error_mph']:+.2f} vs plan), "
        f"release {s['release_timing_error_ms']:+.3f} ms from the planned instant"),
        (f"  plate_x {s['plate_x']:+.3f} ft, plate_z {s['plate_z']:.3f} ft: {s['plate_error_in']:.2f} in from the plan "
        f"(x {s['plate_x_error_in']:+.2f}, z {s['plate_z_error_in']:+.2f}); zone {s['zone']}, "
        f"{'strike' if s['type'] == 'S' else 'ball'}"),
        f"  tracking error RMS [deg] {', '.join(deg)}; at release {', '.join(at_release)}",
        (f"  peak motor torque / limit [N·m] {peak}; saturated {', '.join(f'{x:.1f}' for x in s['saturation_ms'])} ms, "
        f"over speed {', '.join(f'{x:.1f}' for x in s['overspeed_ms'])} ms"),
        "  limits: " + ("all held" if not s["violations"] else "; ".join(map(str, s["violations"]))),
    ]
    return "\n".join(lines) + "\n"
