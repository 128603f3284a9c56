"""A plan thrown on a physical arm that is not its design: PlantConfig(true_arm=...) and as_built.

The expected values come from identities: an arm whose every body is 5 % denser and whose friction
is 20 % higher is, body for body, the default plant (PlantConfig: the design's bodies and rotors
scaled by 1.05 and its friction by 1.2, the ball unscaled), so throwing on it must give that
plant's throw; and the plan's own design as the true arm must change nothing.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.field.batter import Batter
from pitchbot.learning.simulate import as_built, plate_prediction
from pitchbot.throwing import throw as th
from pitchbot.throwing.sim import scale_params

EXACT = {"mass_error": 0.0, "friction_error": 0.0}


@lru_cache(maxsize=1)
def _plan():
    from pitchbot.planning.planner import plan

    return plan(Arm.default(), batter=Batter.default(), target="middle", speed_mph=90.0)


def denser(arm: Arm, density: float, friction: float) -> Arm:
    """Every body ``density`` times denser (links, stators, gripper, spin device, rotors), friction × ``friction``."""
    built = as_built(arm, mass=density, inertia=density, rotor=density, viscous=friction, coulomb=friction)
    dev = arm.spin_device   # the default design's device rides on link 3 (Arm.params): denser too
    return built.replace(
        motors=tuple(dataclasses.replace(m, stator_mass=m.stator_mass * density) for m in built.motors),
        payload=dataclasses.replace(arm.payload, mass=arm.payload.mass * density,
                                    inertia=tuple(density * x for x in arm.payload.inertia)),
        spin_device=None if dev is None else dataclasses.replace(
            dev, mass=dev.mass * density, stator_mass=dev.stator_mass * density,
            inertia=tuple(density * x for x in dev.inertia)))


def test_as_built_changes_the_made_parts_only():
    arm = Arm.default()
    # factors of one: the design itself (same dynamic parameters)
    same = as_built(arm).params()
    for f in ("mass", "com", "inertia", "rotor_inertia", "viscous", "coulomb"):
        np.testing.assert_array_equal(getattr(same, f), getattr(arm.params(), f))
    b = as_built(arm, mass=(1.1, 1.0, 0.9), com_shift=[[0, 0, 0], [0.01, 0, 0], [0, 0, 0]], coulomb=1.2)
    # the links' own values move by the factors; the stators and gripper do not (body 1's mass
    # is link 1 plus motor 2's stator: only the link's 10 % is added)
    assert b.links[0].mass == pytest.approx(1.1 * arm.links[0].mass)
    assert b.params().mass[0] - arm.params().mass[0] == pytest.approx(0.1 * arm.links[0].mass)
    assert b.links[1].com[0] == pytest.approx(arm.links[1].com[0] + 0.01)
    assert [m.stator_mass for m in b.motors] == [m.stator_mass for m in arm.motors]
    assert b.payload == arm.payload
    np.testing.assert_allclose(b.params().coulomb, 1.2 * arm.params().coulomb)
    with pytest.raises(ValueError, match="as_built mass must be finite and > 0"):
        as_built(arm, mass=(1.0, -1.0, 1.0))


def test_a_denser_true_arm_is_the_default_plant():
    arm = _plan().arm
    heavy = denser(arm, 1.05, 1.2)
    # identity (density scaling keeps every centre of mass): its parameters are the default plant's
    ref = scale_params(arm.params(with_ball=False), mass=1.05, inertia=1.05, rotor=1.05, viscous=1.2, coulomb=1.2)
    got = heavy.params(with_ball=False)
    for f in ("mass", "com", "inertia", "rotor_inertia", "viscous", "coulomb"):
        np.testing.assert_allclose(getattr(got, f), getattr(ref, f), rtol=1e-12, atol=1e-15)
    # so the throw on it is the default throw (5 %, 20 %), and the throw on it with the default
    # factors on top differs (the factors apply to the true arm)
    rel = th.ReleaseConfig(jitter=0.0)
    default = th.throw(_plan(), release=rel).summary()
    on_heavy = th.throw(_plan(), release=rel, plant=th.PlantConfig(true_arm=heavy, **EXACT)).summary()
    for k in ("plate_x", "plate_z", "release_speed"):
        assert on_heavy[k] == pytest.approx(default[k], rel=1e-9, abs=1e-9)
    twice = th.throw(_plan(), release=rel, plant=th.PlantConfig(true_arm=heavy)).summary()
    assert abs(twice["plate_z"] - default["plate_z"]) > 1e-3  # ft; measured 0.031 ft (a further 5 %)
    # the batch: without per-throw perturbation every throw is the same plant
    b0 = th.throw_batch(_plan(), 2, perturb=False, release=rel)
    b1 = th.throw_batch(_plan(), 2, perturb=False, release=rel, plant=th.PlantConfig(true_arm=heavy, **EXACT))
    np.testing.assert_allclose(b1.plate_z, b0.plate_z, rtol=1e-9)
    np.testing.assert_allclose(b1.velocity, b0.velocity, rtol=1e-9)


def test_the_plans_own_design_as_true_arm_changes_nothing():
    # identity: true_arm=None means the plan's design
    a = th.throw(_plan()).summary()
    b = th.throw(_plan(), plant=th.PlantConfig(true_arm=_plan().arm)).summary()
    assert (a["plate_x"], a["plate_z"], a["release_speed"]) == (b["plate_x"], b["plate_z"], b["release_speed"])
    # and plate_prediction of the design on itself: no prediction error
    p = plate_prediction([_plan()], _plan().arm)
    np.testing.assert_array_equal(p.error, 0.0)


def test_a_true_arm_that_cannot_be_thrown_is_named():
    with pytest.raises(th.ThrowError, match="true_arm must be a pitchbot Arm"):
        th.PlantConfig(true_arm="my_arm.toml")  # type: ignore[arg-type]
    arm = _plan().arm
    other = dataclasses.replace(arm, motors=tuple(dataclasses.replace(m, gear_ratio=12.0) for m in arm.motors))
    with pytest.raises(th.ThrowError, match=r"gear ratios \[12.0, 12.0, 12.0\].*\[10.0, 7.0, 10.0\]"):
        th.throw(_plan(), plant=th.PlantConfig(true_arm=other))
