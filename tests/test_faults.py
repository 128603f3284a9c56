"""pitchbot.throwing.faults: the arm and the ball after a fault (STO, SS1, brakes, gripper)."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest

from pitchbot.arm import dynamics as dyn
from pitchbot.arm.design import Arm
from pitchbot.throwing import faults as fl
from pitchbot.throwing import throw as th
from pitchbot.throwing.configs import ControllerConfig


@lru_cache(maxsize=1)
def _plant() -> fl.PostFaultPlant:
    arm = Arm.default()
    kp, kd = ControllerConfig().gains
    return fl.post_fault_plant(arm, kp=kp, kd=kd, voltage_rows=th.voltage_rows(arm))


def _from_state(q0, dq0, fault):
    """The post-fault integration from one explicit state, the ball held."""
    return fl.post_fault_from_state(_plant(), fault, q0, dq0)


def _energy(q, dq):
    model = _plant().held  # the ball stays in the hand (t_separation = ∞)
    return dyn.kinetic_energy(model, q, dq) + dyn.potential_energy(model, q)


def test_sto_without_friction_conserves_energy_until_a_hard_stop():
    # identity: with no drive torque, no friction and no brake the arm is a conservative system
    # (Siciliano §7.2: T + U constant) until the first hard-stop contact, whose damper then takes energy
    raw = _from_state([0.3, 0.8, 1.1], [2.0, -20.0, -10.0],
                      fl.Fault("sto", t=0.0, brake=False, friction=False, ground=False, horizon=0.4))
    e = _energy(raw.q, raw.dq)
    contact = np.nonzero(np.any(raw.tau[:, 2] != 0.0, axis=1))[0]
    assert len(contact) > 0, "this start must reach a hard stop"
    first = contact[0]
    assert first > 100
    assert np.max(np.abs(e[:first] - e[0])) < 1e-6 * e[0]  # RK4 at 0.1 ms: far below a ppm
    assert e[-1] < e[0] - 1.0  # the absorber's damper dissipated energy
    assert raw.stop[:, 0].max() > 0.0


def test_controlled_stop_ends_at_rest_within_the_predicted_angle():
    # joint 1 turns about gravity and is decoupled in B (B12 = B13 = 0 for this arm): SS1 brakes it
    # at the peak motor torque, back-driven through the gearbox, T = k_r·τ_pk/η, plus Coulomb friction
    # c and viscous b. Closed form of B11·θ̈ = −(T + c) − b·θ̇ from ω0 to rest:
    # θ = (B/b)·[ω0 − ((T + c)/b)·ln(1 + b·ω0/(T + c))]
    p = _plant()
    q0, w0 = np.array([0.0, 0.8, 1.1]), 3.0
    raw = _from_state(q0, [w0, 0.0, 0.0], fl.Fault("ss1", t=0.0, ground=False, horizon=0.6))
    B = dyn.mass_matrix(p.held, q0)[0, 0]
    T = p.gear_ratio[0] * p.torque_peak[0] / p.efficiency[0] + p.held.coulomb[0]
    b = p.held.viscous[0]
    theta = (B / b) * (w0 - (T / b) * math.log1p(b * w0 / T))
    travel = raw.q[-1, 0] - q0[0]
    # the last 0.1 rad/s is braked proportionally (the stop's speed band) and the brakes take 11 ms
    # to act: together under 0.1·(0.1·B/T + 0.011) rad more than the closed form
    assert theta - 1e-4 <= travel <= theta + 0.1 * (0.1 * B / T + 0.011) + 1e-4
    assert np.all(np.abs(raw.dq[-1]) < fl.REST_SPEED)
    assert fl.TRIPS[raw.trip] == "SS1 complete (brakes applied)"


def test_a_brake_engaging_at_speed_absorbs_the_energy_the_dynamics_say():
    # work–energy theorem: with STO, no friction and no contact, the only non-conservative torque
    # is the brakes', so ΔE(T + U) = ∫ τ_brake·q̇ dt. Both sides use the plant's own model (the spin
    # device's mass and inertia on link 3 included; its gyroscopic reaction is not in the post-fault
    # plant, and would do no work at a constant wheel speed). With joint 2's AM8074-0T + TP300 i = 7
    # joint 3 stops at 0.150 s while joint 2 still turns, and joint 2 at 0.179 s: a stopped joint's
    # brake then holds it as a constraint (q̈ = 0). Solved as free and reset each step, it had let the
    # other joint feel a fictitious acceleration through B23: −2.7 J of 277 J with the device on the
    # earlier joint 2 (i = 10, joint 2 stopping first at 0.125 s; −0.13 J without the device, B23 1.33
    # against 0.73 kg·m²). Measured now: −0.17 J of 260 J, the trapezoid over the brakes' engaging steps
    fault = fl.Fault("sto", t=0.0, brake=True, friction=False, ground=False, hard_stops=False, horizon=0.3)
    raw = _from_state([0.0, 0.8, 0.2], [1.5, 6.0, 8.0], fault)
    e = _energy(raw.q, raw.dq)
    power = np.einsum("ij,ij->i", raw.tau[:, 1], raw.dq)
    work = float(np.sum(0.5 * (power[1:] + power[:-1])) * fault.dt)
    drop = float(e[-1] - e[0])
    assert drop < -50.0  # the brakes took a real share of the energy
    assert work == pytest.approx(drop, rel=5e-3)
    assert np.all(np.abs(raw.dq[-1]) < fl.REST_SPEED)


def test_fault_descriptions_are_checked():
    with pytest.raises(fl.FaultError, match="unknown fault kind"):
        fl.Fault("stop", t=0.1)
    with pytest.raises(fl.FaultError, match="shift > 0"):
        fl.Fault("release_late")
    with pytest.raises(fl.FaultError, match="names its joint"):
        fl.Fault("encoder", t=0.1)


def test_mound_and_hard_stop_contact_torques_match_the_arms_kinematics():
    # the kernel's own elbow/tip kinematics against the arm's (link_frames, jacobian): a pose with
    # the tip 0.1-0.3 m into the mound and joint 2 0.01 rad past its lower stop, at rest, so the
    # contact torques are the springs alone: τ = k_g·depth·∂z_tip/∂q and τ2 = k_stop·0.01
    arm, p = Arm.default(), _plant()
    q = np.array([0.3, p.stop_min[1] - 0.01, -0.3])
    raw = _from_state(q, np.zeros(3), fl.Fault("sto", t=0.0, brake=False, horizon=1e-4))
    frames = arm.link_frames(q)
    elbow, tip = frames[2, :3, 3], frames[3, :3, 3]
    g = p.ground

    def depth(pt):
        return g[0] + g[1] * pt[0] + g[2] * pt[1] - pt[2]

    assert depth(tip) > 0.05 and depth(elbow) < 0.0  # only the tip is in the ground
    expected = p.ground_stiffness * depth(tip) * arm.jacobian(q)[2]  # row z of J_P (base frame: z up)
    np.testing.assert_allclose(raw.tau[0, 3], expected, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(raw.tau[0, 2], [0.0, p.stop_stiffness[1] * 0.01, 0.0], rtol=1e-9)

