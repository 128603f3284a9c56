"""The ball's spin at release in Savant's terms, and the device setting for a requested spin.

Joins the arm's side (:mod:`pitchbot.arm.spin_device`: ω_ball = ω_hand + R₃·s·â) and the
ball's (:mod:`pitchbot.ball.spin`: rate, spin axis, active spin judged against the release
velocity). It lives here, above both, because arm/ and ball/ may not import each other.
Savant's units at this edge: rpm, degrees, the active-spin fraction.

Examples
--------
>>> import numpy as np, pitchbot
>>> from pitchbot.units import MPH
>>> arm = pitchbot.Arm.default()  # the default design carries the spin device
>>> q = np.array(arm.release_q)
>>> dq = arm.joint_velocity(q, arm.vector_from_statcast([0.0, -90 * MPH, -2.0]))
>>> s = device_setting(arm, q, dq, spin_rpm=2300.0, spin_axis_deg=210.0, spin_efficiency=0.9)
>>> r = spin_at_release(arm, q, dq, s)
>>> round(r.release_spin_rate), round(r.spin_axis), round(r.spin_efficiency, 3)
(2300, 210, 0.9)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm.design import Arm
from pitchbot.arm.spin_device import (
    SpinDeviceLimit,
    SpinSetting,
    ball_spin,
    hand_angular_velocity,
    setting_for,
)
from pitchbot.ball.spin import split_spin
from pitchbot.ball.statcast import savant_spin, spin_vector

__all__ = ["ReleaseSpin", "device_setting", "spin_at_release"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)  # holds arrays
class ReleaseSpin:
    """The ball's spin at release.

    Attributes
    ----------
    omega : ndarray, shape (3,)
        ω_ball [rad/s, Statcast frame].
    hand : ndarray, shape (3,)
        Its hand part ω_hand = J_O·q̇ [rad/s].
    velocity : ndarray, shape (3,)
        Release velocity the decomposition is judged against [m/s].
    release_spin_rate : float
        |ω| [rpm].
    spin_axis : float
        Savant spin axis [deg, 0–360).
    spin_efficiency : float
        Active-spin fraction |ω⊥|/|ω|.
    gyro : float
        Signed gyro component ω·v̂ [rad/s] (hand and device together).
    """

    omega: FloatArray
    hand: FloatArray
    velocity: FloatArray
    release_spin_rate: float
    spin_axis: float
    spin_efficiency: float
    gyro: float


def spin_at_release(arm: Arm, q: ArrayLike, dq: ArrayLike, setting: SpinSetting | None = None) -> ReleaseSpin:
    """The spin the ball leaves with at release state (q, q̇) and device ``setting``.

    ``setting=None`` is no device spin: the hand's angular velocity alone.
    """
    v = arm.vector_to_statcast(arm.tip_velocity(q, dq))
    w = ball_spin(arm, q, dq, setting)
    rate, axis, eff = savant_spin(w, v)
    gyro, _ = split_spin(w, v)
    return ReleaseSpin(w, hand_angular_velocity(arm, q, dq), v, float(rate), float(axis),
                       float(eff) if math.isfinite(float(eff)) else 1.0, float(gyro))


def device_setting(arm: Arm, q: ArrayLike, dq: ArrayLike, *, spin_rpm: float, spin_axis_deg: float,
                   spin_efficiency: float = 1.0) -> SpinSetting:
    """The device setting giving (``spin_rpm``, ``spin_axis_deg``, ``spin_efficiency``) at release.

    The gyro part may point along the flight or against it (Savant reports only the
    fraction); both are tried and the one with the smaller device gyro angle kept.

    Raises
    ------
    ValueError
        A spin rate < 0 or an efficiency outside [0, 1].
    SpinDeviceLimit
        What the device cannot reach, naming the limit and a fix (e.g. 4,000 rpm on a
        3,000 rpm device).
    """
    if not (math.isfinite(spin_rpm) and spin_rpm >= 0):
        raise ValueError(f"spin_rpm must be ≥ 0, got {spin_rpm!r}; reverse the spin by adding 180° to the spin axis")
    if not 0.0 <= spin_efficiency <= 1.0:
        raise ValueError(f"spin_efficiency must be in [0, 1] (the active-spin fraction), got {spin_efficiency!r}")
    v = arm.vector_to_statcast(arm.tip_velocity(q, dq))
    gyro_deg = math.degrees(math.acos(spin_efficiency))
    found: list[SpinSetting] = []
    error: SpinDeviceLimit | None = None
    for sign in (1.0, -1.0) if gyro_deg > 0 else (1.0,):
        try:
            found.append(setting_for(arm, q, dq, spin_vector(spin_rpm, spin_axis_deg, v, sign * gyro_deg)))
        except SpinDeviceLimit as exc:
            error = error or exc
    if not found:
        assert error is not None
        raise error
    return min(found, key=lambda s: abs(s.gyro))
