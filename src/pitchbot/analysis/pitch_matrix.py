"""What a design throws per pitch type: each preset planned with its spin, as measured.

For each Statcast pitch-type preset (:mod:`pitchbot.ball.pitch_types`) and each speed and
target asked for, :func:`pitchbot.planning.planner.plan` is called with the preset's spin
(``pitch=code``): the hand's angular velocity plus the design's spin device. A row records
what the plan predicts in Savant's columns — speed, spin rate, spin axis, active spin and
pfx (inches, catcher's view) — beside the preset's typical figures, or why it could not be
planned (the planner's refusal, which names the limit).

The default grid is the README's table (``pitchbot pitch-types --plan``): every
preset at its typical speed into zone 5 of the typical right-handed batter. The
verification grid (``pitchbot verify --pitch-types``) adds the 80/90/100 mph points within
:data:`SPEED_BAND_MPH` of each preset's typical speed and the zone's corners.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pitchbot.ball.aim import AimError
from pitchbot.ball.pitch_types import PITCH_CODES, pitch_type
from pitchbot.planning.planner import SPEED_REQUIREMENT_MPH, PlanError, plan
from pitchbot.units import FT, IN

if TYPE_CHECKING:
    from pitchbot.arm.design import Arm
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import Plan

__all__ = ["CORNER_ZONES", "SPEED_BAND_MPH", "PitchRow", "plan_pitch_types", "verification_speeds"]

#: The verification grid's targets: the middle and the four corners of the zone (Statcast numbers).
CORNER_ZONES = (5, 1, 3, 7, 9)

#: How far from a preset's typical speed the verification grid goes: a curveball at 100 mph
#: is not a curveball (Savant's pitch types overlap by about this much in speed).
SPEED_BAND_MPH = 10.0


@dataclass(frozen=True)
class PitchRow:
    """One preset planned at one speed and target.

    Attributes
    ----------
    code, name, hand : str
        Statcast ``pitch_type``, its name, the pitcher's hand of the preset.
    speed_mph : float
        The speed asked for [mph].
    target : int or str
        Zone or named target.
    measured : dict or None
        The plan's ``release_speed`` [mph], ``release_spin_rate`` [rpm], ``spin_axis`` [deg],
        ``spin_efficiency``, ``pfx_x``, ``pfx_z`` [in], ``zone``, and the spin device's
        ``device_envelope_ratio`` (its motor's largest torque / peak curve over the cycle),
        ``device_winding_c`` / ``device_winding_max_c`` [°C] at ``device_pitches_per_minute``
        and the peak ``reaction_joint_torque_nm`` (NaN without a device setting); ``None`` if
        it was refused.
    typical : dict
        The preset's figures in the same names (:meth:`pitchbot.ball.pitch_types.PitchType.savant`).
    outside_requirements : bool
        The speed is outside the 80–100 mph requirement (planned anyway: the preset's own speed).
    error : str or None
        Why it could not be planned.
    """

    code: str
    name: str
    hand: str
    speed_mph: float
    target: int | str
    measured: dict[str, float] | None
    typical: dict[str, float]
    outside_requirements: bool
    error: str | None = None

    @property
    def passed(self) -> bool:
        """Planned, the preset's spin reached (rate to 1 %, axis to 1°), for a zone target in that zone, and the
        device motor's winding under its limit at the robot's sustained pitch rate."""
        m = self.measured
        if m is None:
            return False
        rate = abs(m["release_spin_rate"] - self.typical["release_spin_rate"]) <= 0.01 * self.typical["release_spin_rate"]
        axis = abs((m["spin_axis"] - self.typical["spin_axis"] + 180.0) % 360.0 - 180.0) <= 1.0
        zone = not isinstance(self.target, int) or m["zone"] == self.target
        # the device motor's winding at the robot's sustained pitch rate (NaN: no device in use)
        heat = not m.get("device_winding_c", math.nan) > m.get("device_winding_max_c", math.nan)
        return bool(rate and axis and zone and heat)

    def to_dict(self) -> dict[str, Any]:
        return {"code": self.code, "name": self.name, "hand": self.hand, "speed_mph": self.speed_mph,
                "target": self.target, "measured": self.measured, "typical": self.typical,
                "outside_requirements": self.outside_requirements, "error": self.error, "passed": self.passed}


def verification_speeds(code: str) -> list[float]:
    """The 80/90/100 mph points within :data:`SPEED_BAND_MPH` of the preset's typical speed [mph]."""
    typical = pitch_type(code).savant()["release_speed"]
    return [s for s in (80.0, 90.0, 100.0) if abs(s - typical) <= SPEED_BAND_MPH]


def _measured(p: Plan) -> dict[str, float]:
    s = p.summary
    motor = (p.spin or {}).get("motor") or {}   # the device motor's duty (planning/planner.py: Plan.spin)
    return {"release_speed": s["release_speed"], "release_spin_rate": s["release_spin_rate"],
            "spin_axis": s["spin_axis"], "spin_efficiency": s["spin_efficiency"],
            "pfx_x": s["pfx_x"] * FT / IN, "pfx_z": s["pfx_z"] * FT / IN, "zone": s.get("zone"),
            "device_envelope_ratio": motor.get("envelope_ratio", math.nan),
            "device_winding_c": motor.get("winding_peak_c", math.nan),
            "device_winding_max_c": motor.get("winding_max_c", math.nan),
            "device_pitches_per_minute": motor.get("pitches_per_minute", math.nan),
            "reaction_joint_torque_nm": max((p.spin or {}).get("reaction_joint_torque_nm", [math.nan]))}


def plan_pitch_types(arm: Arm, *, batter: Batter, hand: str = "R", codes: Sequence[str] = PITCH_CODES,
                     targets: Sequence[int | str] = (5,), speeds: Callable[[str], Sequence[float]] | None = None,
                     progress: Callable[[int, int], None] | None = None, **plan_options: Any) -> list[PitchRow]:
    """Plan every preset of ``codes`` at each of ``speeds(code)`` [mph] into each target.

    ``speeds=None`` is each preset's typical speed (planned even if outside the 80–100 mph
    requirement, e.g. the curveball's 79.3 mph; the row says so). Each plan is warm-started
    from the previous one and, if that fails, planned from scratch. ``plan_options`` go to
    :func:`pitchbot.plan` (``ball``, ``env``, ``options``).
    """
    grid = [(code, float(v), target) for code in codes
            for v in (speeds(code) if speeds is not None else [pitch_type(code).savant(hand)["release_speed"]])
            for target in targets]
    rows: list[PitchRow] = []
    previous: Plan | None = None
    lo, hi = SPEED_REQUIREMENT_MPH
    for i, (code, speed, target) in enumerate(grid):
        preset = pitch_type(code)
        outside = not lo <= speed <= hi
        kwargs = {"batter": batter, "target": target, "speed_mph": speed, "pitch": code, "hand": hand,
                  "allow_outside_requirements": outside, **plan_options}
        p: Plan | None = None
        error = None
        for warm in ((previous, None) if previous is not None else (None,)):
            try:
                p = plan(arm, warm_start=warm, **kwargs)
                break
            except (PlanError, AimError) as exc:   # the refusal names the limit (or the miss): the row reports it
                error = str(exc)
        rows.append(PitchRow(code, preset.name, hand, speed, target, None if p is None else _measured(p),
                             preset.savant(hand), outside, None if p is not None else error))
        previous = p if p is not None else previous
        if progress is not None:
            progress(i + 1, len(grid))
    return rows
