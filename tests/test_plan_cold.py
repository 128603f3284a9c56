"""A cold plan's two stages (motion.ThrowOCP.solve): without the ground rows, then with them only if needed.

Expected values: a KKT point of the problem without the ground rows that satisfies them is a KKT
point of the whole problem (the added rows inactive, their multipliers zero), so it is the plan, after
one solve; the ground rows are re-checked here from the knots with the arm's own link lengths
(elbow at a2·sin q2, tip a3·sin(q2 + q3) above it), independently of the transcription's rows.
"""

from __future__ import annotations

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.field.batter import Batter
from pitchbot.planning import motion
from pitchbot.planning.planner import PlanOptions, plan

ARM = Arm.default()
BATTER = Batter.from_height(74 * 0.0254, "R")


@pytest.fixture
def solves(monkeypatch):
    """The names of the solvers each IPOPT call used, in order."""
    names: list[str] = []
    inner = motion.interruptible

    def counted(solver, **kwargs):
        names.append(solver.name())
        return inner(solver, **kwargs)

    monkeypatch.setattr(motion, "interruptible", counted)
    return names


def _heights(p):
    q = np.vstack([p.coefficients[:, 0], p.q[-1:]])  # every knot's angles (the last: the plan's end)
    elbow = ARM.a2 * np.sin(q[:, 1])
    return elbow, elbow + ARM.a3 * np.sin(q[:, 1] + q[:, 2])


def test_a_first_solve_clear_of_the_ground_is_the_plan(solves):
    p = plan(ARM, batter=BATTER, target=5, speed_mph=90)
    assert solves == ["throw"]  # one cold solve: nothing to add for the ground
    floor = -ARM.base.height + PlanOptions().ground_clearance
    for h in _heights(p):
        assert np.all(h >= floor - 1e-8)


def test_a_first_solve_through_the_ground_is_solved_again_from_there(solves):
    # 0.3 m of clearance: the motion without the ground rows brings the elbow or tip lower than that
    clearance = 0.3
    p = plan(ARM, batter=BATTER, target=5, speed_mph=90, options=PlanOptions(ground_clearance=clearance))
    assert solves[:2] == ["throw", "throw_warm"]  # then warm from the first solution and multipliers
    floor = -ARM.base.height + clearance
    low = min(float(np.min(h)) for h in _heights(p))
    assert low >= floor - 1e-6  # IPOPT's constraint tolerance
    assert low <= floor + 1e-3  # and the ground is what the second solve had to meet


def test_with_the_envelope_inactive_the_plan_is_the_rectangles_plan():
    """Where the envelope rows bind nowhere, both designs' problems have the same optimum."""
    rect = ARM
    for j, m in enumerate(ARM.motors, start=1):
        rect = rect.with_motor(j, torque_peak=m.torque_peak)  # the catalogue parts dropped: the rectangle
    assert all(m.drive_train is None for m in rect.motors)
    a = plan(ARM, batter=BATTER, target=5, speed_mph=90)
    b = plan(rect, batter=BATTER, target=5, speed_mph=90)
    # the envelope's rows come near binding (≤ 1 − margin of the curve) only where the curve is the
    # current limit, the rectangle's own value: there the two problems' rows are the same bound
    near = 0.97 * (1.0 - PlanOptions().margin)
    binding = 0
    for m, d in zip(ARM.motors, a.drive["joints"]):
        hot = np.abs(d["motor_torque"]) > near * d["torque_available_quadrant"]
        np.testing.assert_allclose(d["torque_available_quadrant"][hot], m.torque_peak, rtol=1e-9)
        binding += int(np.count_nonzero(hot))
    assert binding > 0  # the 90 mph pitch does press joint 2 and 3 against their peak current
    # IPOPT's tolerance 1e-6 on a 0.45 s plan; before, the two wind-ups differed by 19 ms
    np.testing.assert_allclose(a.breaks, b.breaks, rtol=0, atol=1e-4)
