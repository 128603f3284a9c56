"""Contact of the arm with the mound and with itself over a simulated throw.

The planner keeps the elbow and the tip ``PlanOptions.ground_clearance`` (0.1 m) above a flat
floor at the base; the closed loop does not follow the plan exactly (a saturated drive lags),
and the real mound slopes (OBR 2.01: 1 in per ft toward the plate). This check measures what
the simulated arm did against the rulebook mound (:func:`pitchbot.field.geometry.mound_height`):
the least height of the elbow and the tip (the hand and ball) above the surface under them, and
the least distance of the tip from the upper arm (the forearm folding into it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import kinematics as kin
from pitchbot.field.geometry import mound_height

__all__ = ["CONTACT_CLEARANCE", "Contacts", "check_contacts"]

#: Least clearance a throw must keep [m]: half the planner's 0.1 m ground margin, about a hand's
#: thickness around the ball (a point model of the elbow and the tip cannot see the housings).
CONTACT_CLEARANCE: Final = 0.05


@dataclass(frozen=True)
class Contacts:
    """The least clearances over a throw [m] and when they happened [s].

    Attributes
    ----------
    ground : float
        Least height of the elbow or the tip above the mound surface under it.
    ground_point : str
        ``"elbow"`` or ``"tip"``: which one came closest.
    ground_time : float
    self_contact : float
        Least distance of the tip from the upper arm (the segment joint 2 → elbow).
    self_time : float
    clearance : float
        The clearance required (:data:`CONTACT_CLEARANCE` unless given).
    """

    ground: float
    ground_point: str
    ground_time: float
    self_contact: float
    self_time: float
    clearance: float

    @property
    def ok(self) -> bool:
        """Both clearances at least :attr:`clearance`."""
        return self.ground >= self.clearance and self.self_contact >= self.clearance

    def messages(self) -> list[str]:
        """One line per clearance below the required one (empty when :attr:`ok`)."""
        out = []
        if self.ground < self.clearance:
            out.append(f"the {self.ground_point} came within {self.ground * 100:.1f} cm of the mound at "
                       f"t = {self.ground_time:.3f} s (at least {self.clearance * 100:.0f} cm required)"
                       + (": it hit the ground" if self.ground < 0 else ""))
        if self.self_contact < self.clearance:
            out.append(f"the tip came within {self.self_contact * 100:.1f} cm of the upper arm at t = {self.self_time:.3f} s "
                       f"(at least {self.clearance * 100:.0f} cm required)")
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"ground_clearance_m": self.ground, "ground_point": self.ground_point,
                "ground_time_s": self.ground_time, "self_clearance_m": self.self_contact, "self_time_s": self.self_time,
                "required_clearance_m": self.clearance, "contact_ok": self.ok}


def _distance_from_origin_segment(p: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance of points p (K, 3) from the segments 0 → b (K, 3) [m]."""
    px, py, pz, bx, by, bz = p[:, 0], p[:, 1], p[:, 2], b[:, 0], b[:, 1], b[:, 2]
    s = np.clip((px * bx + py * by + pz * bz) / np.maximum(bx * bx + by * by + bz * bz, 1e-300), 0.0, 1.0)
    dx, dy, dz = px - s * bx, py - s * by, pz - s * bz
    return np.asarray(np.sqrt(dx * dx + dy * dy + dz * dz))


def check_contacts(arm: Any, t: ArrayLike, q: ArrayLike, *, clearance: float | None = None) -> Contacts:
    """The arm's clearances from the mound and from itself along the joint path ``q`` (K, 3) at times ``t`` (K,).

    Parameters
    ----------
    arm : pitchbot.Arm
    t : array_like, shape (K,)
        Sample times [s].
    q : array_like, shape (K, 3)
        Joint angles [rad] (the simulated, true motion).
    clearance : float, optional
        Required clearance [m]; default :data:`CONTACT_CLEARANCE`.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    tip = arm.forward_kinematics(q)
    # the closed forms, not 4×4 frame products over every sample (kinematics.link_frames, the tests' reference);
    # the shoulder (joint 2, DH frame 1's origin) is the base frame's origin
    elbow = kin.elbow_position(arm.a2, q)
    w = arm.to_statcast(np.concatenate([elbow, tip]))  # both points at once: (2K, 3)
    h = (w[:, 2] - np.asarray(mound_height(w[:, 0], w[:, 1]))).reshape(2, -1)  # (2, K): elbow, tip
    j, k = np.unravel_index(int(np.argmin(h)), h.shape)
    d = _distance_from_origin_segment(tip, elbow)  # the upper arm: the shoulder (the origin) → the elbow
    m = int(np.argmin(d))
    return Contacts(ground=float(h[j, k]), ground_point=("elbow", "tip")[j], ground_time=float(t[k]),
                    self_contact=float(d[m]), self_time=float(t[m]),
                    clearance=CONTACT_CLEARANCE if clearance is None else float(clearance))
