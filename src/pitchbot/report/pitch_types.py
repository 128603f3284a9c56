"""The table of what a design throws per pitch type (:func:`pitchbot.analysis.pitch_matrix.plan_pitch_types`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from pitchbot.analysis.pitch_matrix import PitchRow

__all__ = ["pitch_type_matrix", "pitch_type_table"]

#: The header of :func:`pitch_type_table` (the README's table starts with it).
HEADER = ("| code | pitch | mph | rpm | axis ° | active | pfx_x in | pfx_z in | zone | preset pfx_x, pfx_z in |\n"
          "|---|---|---|---|---|---|---|---|---|---|")


def pitch_type_table(rows: Sequence[PitchRow]) -> str:
    """A Markdown table: per row the planned speed, spin rate, axis, active spin, pfx and zone beside the preset's pfx.

    A refused row shows the refusal instead; a speed outside 80–100 mph is marked with ``*``.
    """
    lines = [HEADER]
    for r in rows:
        typ = f"{r.typical['pfx_x']:+.1f}, {r.typical['pfx_z']:+.1f}"
        if r.measured is None:
            lines.append(f"| {r.code} | {r.name} | {r.speed_mph:.1f} | refused: {r.error} | | | | | | {typ} |")
            continue
        m = r.measured
        star = "*" if r.outside_requirements else ""
        lines.append(f"| {r.code} | {r.name} | {m['release_speed']:.1f}{star} | {m['release_spin_rate']:.0f} | "
                     f"{m['spin_axis']:.0f} | {m['spin_efficiency']:.2f} | {m['pfx_x']:+.1f} | {m['pfx_z']:+.1f} | "
                     f"{m['zone']} | {typ} |")
    return "\n".join(lines)


def pitch_type_matrix(rows: Sequence[PitchRow]) -> str:
    """``pitchbot verify --pitch-types``: per preset, speed and target, the zone and spin reached, and pass/FAIL."""
    lines = ["Pitch-type matrix: each preset's spin at 80/90/100 mph near its typical speed, zone 5 and the corners",
             "(device: its motor's peak torque / envelope, winding °C at the robot's sustained rate; reaction: "
             "the spinning parts' peak gyroscopic torque on a joint, N·m)",
             f"{'':4}{'mph':>6}{'zone':>6}{'got':>5}{'rpm':>7}{'want':>6}{'axis°':>7}{'want':>6}{'active':>8}"
             f"{'pfx_x':>7}{'pfx_z':>7}{'env':>6}{'°C':>6}{'react':>7}  result"]
    for r in rows:
        t = r.typical
        if r.measured is None:
            lines.append(f"{r.code:<4}{r.speed_mph:>6.1f}{r.target!s:>6}  FAIL: {r.error}")
            continue
        m = r.measured
        lines.append(f"{r.code:<4}{r.speed_mph:>6.1f}{r.target!s:>6}{m['zone']!s:>5}{m['release_spin_rate']:>7.0f}"
                     f"{t['release_spin_rate']:>6.0f}{m['spin_axis']:>7.1f}{t['spin_axis']:>6.0f}"
                     f"{m['spin_efficiency']:>8.2f}{m['pfx_x']:>7.1f}{m['pfx_z']:>7.1f}"
                     f"{m.get('device_envelope_ratio', math.nan):>6.2f}{m.get('device_winding_c', math.nan):>6.0f}"
                     f"{m.get('reaction_joint_torque_nm', math.nan):>7.2f}  {'pass' if r.passed else 'FAIL'}")
    n = sum(r.passed for r in rows)
    lines.append(f"{n} of {len(rows)} pass (planned, spin rate within 1 %, axis within 1°, in the zone aimed at, "
                 "the device motor's winding under its limit)")
    return "\n".join(lines)
