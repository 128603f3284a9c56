"""The compiled peak motor torque of the Monte Carlo's limit check, held against numpy."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pitchbot import Arm, load_roster, plan
from pitchbot.analysis.montecarlo import torque_components
from pitchbot.analysis.torque_kernels import peak_motor_torque
from pitchbot.analysis.uncertainty import Uncertainty
from pitchbot.arm.transmission import motor_torque


def _numpy_peak(weights: Any, parts: Any, dq: Any, gear: Any, eff: Any) -> Any:
    # the independent, obviously-correct form: the whole (n, T, 3) torque, then the gearbox rule
    tau = np.einsum("nk,ktj->ntj", weights, parts)
    return np.max(np.abs(motor_torque(tau, dq[None], gear, eff)), axis=1)


def test_equals_the_numpy_form_on_random_motions() -> None:
    # torques and speeds of both signs, and exact zeros of the speed (holding still drives):
    # every branch of the gearbox rule; agreement to rounding (the sums may run in another order)
    rng = np.random.default_rng(3)
    weights = rng.normal(1.0, 0.3, (50, 7))
    parts = rng.normal(0.0, 40.0, (7, 120, 3))
    parts[4, :, 1] = 0.0  # a part that is zero on one joint all along (the kernel skips it)
    dq = rng.normal(0.0, 5.0, (120, 3))
    dq[::10] = 0.0
    gear, eff = np.array([50.0, 7.0, 10.0]), np.array([0.9, 0.7, 0.95])
    np.testing.assert_allclose(peak_motor_torque(weights, parts, dq, gear, eff),
                               _numpy_peak(weights, parts, dq, gear, eff), rtol=1e-13, atol=0.0)


def test_closed_form_driving_and_back_driven() -> None:
    # one part of constant torque 10 N·m, weight 2: 20/(k·η) driving (q̇ > 0), 20·η/k back-driven
    # (q̇ < 0) (pitchbot.arm.transmission's module docstring)
    parts = np.full((1, 5, 3), 10.0)
    dq = np.array([[1.0, -1.0, 0.0]] * 5)
    got = peak_motor_torque(np.array([[2.0]]), parts, dq, 10.0, 0.8)
    np.testing.assert_allclose(got, [[20.0 / 8.0, 20.0 * 0.8 / 10.0, 20.0 / 8.0]], rtol=1e-15)


def test_the_monte_carlos_parts_and_factors() -> None:
    # the Monte Carlo's own case: the planned motion's twelve parts under the default uncertainty's
    # design factors, against the numpy form the limit check used before (same arithmetic)
    p = plan(Arm.default(), batter=load_roster()["typical_r"], target=1, speed_mph=100.0)
    s = Uncertainty.default().sample(300, seed=4, chunk=0)
    c = torque_components(p)
    parts = np.stack([c[f"{k}{i}"] for k in ("mass", "inertia", "rotor") for i in range(3)]
                     + [np.where(np.arange(3) == j, c["friction"], 0.0) for j in range(3)])
    weights = np.concatenate([s["design.body_mass_factor"], s["design.body_inertia_factor"],
                              s["design.rotor_inertia_factor"], s["design.friction_factor"]], axis=1)
    arm = p.arm
    got = peak_motor_torque(weights, parts, p.dq, arm.gear_ratio, arm.efficiency)
    np.testing.assert_allclose(got, _numpy_peak(weights, parts, p.dq, arm.gear_ratio, arm.efficiency),
                               rtol=1e-13, atol=0.0)
    # all factors 1: the plan's own peak motor torque (the parts sum to the planned torque)
    ones = peak_motor_torque(np.ones((1, 12)), parts, p.dq, arm.gear_ratio, arm.efficiency)[0]
    np.testing.assert_allclose(ones, np.max(np.abs(p.tau_motor), axis=0), rtol=1e-9)


def test_result_does_not_depend_on_the_thread_count() -> None:
    # each sample is computed alone: one thread and every thread give the same bits
    numba = pytest.importorskip("numba")
    rng = np.random.default_rng(5)
    args = (rng.normal(1.0, 0.1, (64, 4)), rng.normal(0.0, 9.0, (4, 80, 3)), rng.normal(0.0, 3.0, (80, 3)),
            np.array([9.0, 7.0, 5.0]), np.array([0.9, 0.8, 0.85]))
    many = peak_motor_torque(*args)
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = peak_motor_torque(*args)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one, many)


def test_bad_shapes_are_named() -> None:
    with pytest.raises(ValueError, match=r"parts \(K, T, 3\)"):
        peak_motor_torque(np.ones((2, 3)), np.ones((4, 5, 3)), np.ones((5, 3)), 1.0, 1.0)
