"""The arm design file: validation, round trip, merging into ArmParams, limits, placement on the mound."""

import copy
import math
import tomllib

import numpy as np
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from pitchbot.arm import dynamics as dyn
from pitchbot.arm import transmission
from pitchbot.arm.design import Arm, Joint
from pitchbot.arm.kinematics import InverseKinematicsError
from pitchbot.config import ConfigError
from pitchbot.field import geometry as field
from pitchbot.units import FT, IN, OZ

ARM = Arm.default()
BASE = tomllib.loads(ARM.to_toml())
OPTIONAL = {("name",), ("payload", "ball_mass")} | {("joint", i, k) for i in "123" for k in ("dq_max", "ddq_max")}
# a motor that names catalogue parts takes these from them unless given (pitchbot.arm.drive_train)
OPTIONAL |= {("motor", i, k) for i, m in BASE["motor"].items() if "catalog_motor" in m
             for k in ("rotor_inertia", "allow_weaker_drive")
             + (("catalog_gearbox", "gear_ratio", "efficiency", "stator_mass", "bearing_offset")
                if "catalog_gearbox" in m else ())}  # bearing_offset: optional beside a catalogue gearbox
# the spin device: the rotor from its catalogue motor, the tolerances default to 0
OPTIONAL |= {("spin_device", k) for k in ("rotor_inertia", "spin_rate_sd", "axis_sd")}
OPTIONAL |= {("requirements", "pitches_per_minute")}  # default 2 per minute (pitchbot.arm.design.Requirements)
# pitchbot.arm.compliance: defaults, and a joint's figures may be missing while the compliance is not enabled
OPTIONAL |= {("compliance", k) for k in ("enabled", "damping_ratio", "backlash", "notch_q", "link_modes")}
OPTIONAL |= {("compliance", "3", k) for k in ("stiffness_nm_per_arcmin", "backlash_arcmin")}
STRING_KEYS = {"name", "model", "source", "catalog_motor", "catalog_drive", "catalog_gearbox"}
BOOLEAN_KEYS = {"enabled", "backlash", "link_modes"}  # [compliance] switches
VECTOR_KEYS = {"com", "inertia", "q", "throw_axis", "axis_zero", "stop_min", "stop_max", "stop_stiffness",
               "stop_damping", "absorber_energy", "brake_torque", "brake_delay", "net_min", "net_max"}


def leaves(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from leaves(v, prefix + (k,))
        else:
            yield prefix + (k,)


LEAVES = sorted(leaves(BASE))
MASS_KEYS = [p for p in LEAVES if p[-1] in ("mass", "stator_mass", "ball_mass")]
INERTIA_KEYS = [p for p in LEAVES if p[-1] == "inertia"]


def get_parent(d, path):
    for k in path[:-1]:
        d = d[k]
    return d


def dotted(path):
    return ".".join(path)


def hand_given(d, i):
    """Motor ``i`` of design dict ``d`` with its figures by hand instead of catalogue parts."""
    m = ARM.motors[int(i) - 1]
    d["motor"][i] = {k: getattr(m, k) for k in ("model", "source", "stator_mass", "rotor_inertia", "gear_ratio",
                                                "efficiency", "torque_continuous", "torque_peak", "speed_max",
                                                "viscous", "coulomb")}
    return d


def load(d):
    return Arm.from_toml_string(tomli_w.dumps(d), source="bad.toml")


# ----------------------------------------------------------------------------------------- round trip
def test_default_round_trips_exactly(tmp_path):
    assert Arm.from_toml_string(ARM.to_toml()) == ARM
    f = tmp_path / "arm.toml"
    f.write_text(ARM.to_toml(), encoding="utf-8")
    assert Arm.from_toml(f) == ARM


def test_round_trip_of_awkward_values():
    # floats that need all 17 digits, tiny/huge exponents, quotes and unicode in strings, absent optionals
    arm = ARM.replace(a2=0.1 + 0.2, name='He said "fast"\n\\ 100 mph ⚾ \x7f').with_joint(2, dq_max=None)
    arm = arm.with_motor(3, viscous=1e-300, source="x" * 3).with_payload(ball_mass=5.125 * OZ)
    again = Arm.from_toml_string(arm.to_toml())
    assert again == arm and again.a2 == 0.1 + 0.2 and again.joints[1].dq_max is None


def test_shipped_file_is_documented():
    import importlib.resources
    text = importlib.resources.files("pitchbot").joinpath("data/default_arm.toml").read_text(encoding="utf-8")
    assert "SI" in text.splitlines()[2] and "rpm" in text  # unit header; motor speeds readable in rpm


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        Arm.from_toml(tmp_path / "nope.toml")


# ----------------------------------------------------------------------------------------- malformed files
def typo_of(key, draw):
    i = draw(st.integers(0, len(key) - 1))
    kind = draw(st.sampled_from(["drop", "double", "swap", "upper"]))
    if kind == "drop" and len(key) > 1:
        return key[:i] + key[i + 1:]
    if kind == "swap" and i + 1 < len(key):
        return key[:i] + key[i + 1] + key[i] + key[i + 2:]
    if kind == "upper":
        return key[:i] + key[i].upper() + key[i + 1:]
    return key[:i] + key[i] + key[i:]


@st.composite
def malformed(draw):
    d = copy.deepcopy(BASE)
    kind = draw(st.sampled_from(["delete", "rename", "negate", "triangle", "garbage", "nan"]))
    if kind == "delete":
        path = draw(st.sampled_from([p for p in LEAVES if p not in OPTIONAL]))
        del get_parent(d, path)[path[-1]]
        return d, [dotted(path), "missing"]
    if kind == "rename":
        path = draw(st.sampled_from(LEAVES))
        parent = get_parent(d, path)
        new = typo_of(path[-1], draw)
        if new == path[-1] or new in parent or new in {leaf[-1] for leaf in LEAVES}:  # a typo, not another valid key
            new = path[-1] + "_"
        parent[new] = parent.pop(path[-1])
        # a required key is reported missing (with a did-you-mean when difflib finds the typo);
        # an optional one leaves the typo as an unknown key
        return d, [[dotted(path), dotted(path[:-1] + (new,))]]
    if kind == "negate":
        path = draw(st.sampled_from(MASS_KEYS))
        get_parent(d, path)[path[-1]] *= -1
        return d, [dotted(path), "must be"]
    if kind == "triangle":
        path = draw(st.sampled_from(INERTIA_KEYS))
        a, b, _ = get_parent(d, path)[path[-1]]
        big = draw(st.sampled_from([0, 1, 2]))
        moments = [a, b, a]
        moments[big] = sum(moments) - moments[big] + draw(st.floats(1e-6, 1.0))  # one larger than the other two
        get_parent(d, path)[path[-1]] = moments
        return d, [dotted(path), "triangle inequality"]
    path = draw(st.sampled_from(LEAVES))
    parent, key = get_parent(d, path), path[-1]
    if kind == "nan":
        path = draw(st.sampled_from([p for p in LEAVES if p[-1] not in STRING_KEYS | BOOLEAN_KEYS]))
        parent, key = get_parent(d, path), path[-1]
        if key in VECTOR_KEYS:
            parent[key] = [parent[key][0], math.nan, parent[key][2]]
        else:
            parent[key] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        return d, [dotted(path), "finite"]
    if key in STRING_KEYS:
        parent[key] = draw(st.sampled_from([3.0, True, [1, 2], {"a": 1}]))
    elif key in VECTOR_KEYS:
        parent[key] = draw(st.sampled_from(["1, 2, 3", 1.0, [1.0, 2.0], [1.0, "2", 3.0], [1.0, True, 3.0]]))
    elif key in BOOLEAN_KEYS:
        parent[key] = draw(st.sampled_from(["true", 1.0, [True]]))
    else:
        parent[key] = draw(st.sampled_from(["1.0", True, [1.0], {"value": 1.0}]))
    return d, [dotted(path), "expected"]


@settings(max_examples=120, deadline=None)
@given(malformed())
def test_malformed_files_raise_config_error_naming_the_key(case):
    d, words = case
    with pytest.raises(ConfigError) as err:  # and never another exception type
        load(d)
    msg = str(err.value)
    assert "bad.toml" in msg
    for w in words:
        alternatives = w if isinstance(w, list) else [w]
        assert any(a in msg for a in alternatives), (w, msg)


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["joint"]["2"].update(q_min=1.0, q_max=1.0), ["joint.2.q_max", "greater than q_min"]),
    (lambda d: d["joint"]["3"].update(q_min=2.0, q_max=-2.0), ["joint.3.q_max"]),
    (lambda d: hand_given(d, "2")["motor"]["2"].update(torque_peak=1.0), ["motor.2.torque_peak", "below the continuous"]),
    (lambda d: d["motor"]["1"].update(efficiency=0.0), ["motor.1.efficiency", "> 0"]),
    (lambda d: d["motor"]["1"].update(efficiency=1.05), ["motor.1.efficiency", "≤ 1"]),
    (lambda d: d["motor"]["3"].update(gear_ratio=0.5), ["motor.3.gear_ratio", "≥ 1"]),
    (lambda d: d["link"].update({"4": dict(d["link"]["3"])}), ["link.4", "exactly 3"]),
    (lambda d: d["motor"].pop("3"), ["motor.3", "missing"]),
    (lambda d: d["joint"].update({"0": d["joint"].pop("1")}), ["joint.1", "missing"]),
    (lambda d: d.update(link=[d["link"]["1"], d["link"]["2"], d["link"]["3"]]), ["link", "[link.1]"]),
    (lambda d: d["link"]["2"].update(inertia=[0.0, 0.09, 0.09]), ["link.2.inertia[0]", "> 0"]),
    (lambda d: d["dh"].update(a3=0.0), ["dh.a3", "> 0"]),
    (lambda d: d["base"].update(forward=3.0), ["base.forward", "≤ 1.98"]),
    (lambda d: d["base"].update(yaw=4.0), ["base.yaw"]),
    (lambda d: d["release"].update(q=[0.0, 3.1, 0.0]), ["release.q[1]", "outside joint 2"]),
    (lambda d: d.update(colour="red"), ["'colour'", "unknown key"]),
    # a misspelt gearbox beside a bearing_offset names the typo, not the offset (found by the hypothesis test)
    (lambda d: d["motor"]["2"].update(atalog_gearbox=d["motor"]["2"].pop("catalog_gearbox")),
     ["motor.2.catalog_gearbox", "'atalog_gearbox': a typo?"]),
    (lambda d: d.pop("payload"), ["'payload'", "missing"]),
    (lambda d: d.pop("release"), ["'release'", "missing"]),
    (lambda d: d["link"].pop("2"), ["'link.2'", "missing"]),
    (lambda d: d["payload"].update(ball_mass=-0.145), ["payload.ball_mass"]),
])
def test_specific_errors(edit, words):
    d = copy.deepcopy(BASE)
    edit(d)
    with pytest.raises(ConfigError) as err:
        load(d)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_variation_helpers_validate():
    with pytest.raises(ConfigError, match="motor.2.efficiency"):
        ARM.with_motor(2, efficiency=2.0)
    with pytest.raises(ConfigError, match="dh.a2"):
        ARM.with_link_lengths(-0.5, 0.7)
    with pytest.raises(ConfigError, match="base.height"):
        ARM.with_base(height=-1.0)
    with pytest.raises(ValueError, match="1, 2 or 3"):
        ARM.with_motor(4, efficiency=0.9)


def test_with_link_lengths_scales_links_as_tubes():
    # uniform tube: m ∝ L, com ∝ L, axial moment ∝ m, transverse ∝ m L²
    s2, s3 = 0.7 / ARM.a2, 0.6 / ARM.a3
    arm = ARM.with_link_lengths(0.7, 0.6)
    assert (arm.a2, arm.a3, arm.reach) == (0.7, 0.6, pytest.approx(1.3))
    for i, s in ((1, s2), (2, s3)):
        old, new = ARM.links[i], arm.links[i]
        assert new.mass == pytest.approx(old.mass * s)
        np.testing.assert_allclose(new.com, np.array(old.com) * s)
        np.testing.assert_allclose(new.inertia, np.array(old.inertia) * [s, s**3, s**3])
    assert arm.links[0] == ARM.links[0]
    kept = ARM.with_link_lengths(0.7, 0.6, scale_links=False)
    assert kept.links == ARM.links and kept.a2 == 0.7


# ----------------------------------------------------------------------------------------- merging
def point_cloud(mass, com, moments):
    """Six point masses with the given mass, centre and principal moments (axes of the frame).

    m/6 at com ± s_k e_k gives second moments S_k = Σ m x_k² = m s_k²/3, and I_xx = S_y + S_z etc.,
    so S_x = (Iyy + Izz − Ixx)/2 (≥ 0 by the triangle inequality).
    """
    ixx, iyy, izz = moments
    S = 0.5 * np.array([iyy + izz - ixx, izz + ixx - iyy, ixx + iyy - izz])
    s = np.sqrt(3.0 * S / mass)
    pts = [np.array(com) + sign * s[k] * np.eye(3)[k] for k in range(3) for sign in (-1, 1)]
    return [(mass / 6.0, p) for p in pts]


def inertia_of_points(points):
    m = np.array([w for w, _ in points])
    r = np.array([p for _, p in points])
    c = (m[:, None] * r).sum(0) / m.sum()
    d = r - c
    I = sum(mi * (di @ di * np.eye(3) - np.outer(di, di)) for mi, di in zip(m, d))
    return m.sum(), c, I


@pytest.mark.parametrize("with_ball", [True, False])
@pytest.mark.parametrize("device", [False, True])
def test_params_merge_against_point_masses(with_ball, device):
    arm = Arm.default() if device else Arm.default().replace(spin_device=None)   # the default design has one
    p = arm.params(with_ball=with_ball)
    pl = arm.payload
    dev = arm.spin_device
    assert (dev is not None) == device
    bodies = [
        point_cloud(arm.links[0].mass, arm.links[0].com, arm.links[0].inertia) + [(arm.motors[1].stator_mass, np.zeros(3))],
        point_cloud(arm.links[1].mass, arm.links[1].com, arm.links[1].inertia) + [(arm.motors[2].stator_mass, np.zeros(3))],
        point_cloud(arm.links[2].mass, arm.links[2].com, arm.links[2].inertia) + point_cloud(pl.mass, pl.com, pl.inertia)
        + (point_cloud(dev.total_mass, dev.com, dev.inertia) if dev else [])  # the spin device rides on link 3
        + ([(pl.ball_mass, np.zeros(3))] if with_ball else []),
    ]
    for i, pts in enumerate(bodies):
        m, c, I = inertia_of_points(pts)
        assert p.mass[i] == pytest.approx(m, rel=1e-14)
        np.testing.assert_allclose(p.com[i], c, atol=1e-14)
        np.testing.assert_allclose(p.inertia[i], I, atol=1e-13)
        np.testing.assert_allclose(p.inertia[i], p.inertia[i].T, atol=0)
        assert np.all(np.linalg.eigvalsh(p.inertia[i]) > 0)
    # mass conservation: bodies + motor 1 on the ground = every part of the file
    parts = sum(lk.mass for lk in arm.links) + sum(m.stator_mass for m in arm.motors) + pl.mass + (dev.total_mass if dev else 0.0)
    assert p.mass.sum() + arm.motors[0].stator_mass == pytest.approx(parts + (pl.ball_mass if with_ball else 0))
    assert arm.mass_total == pytest.approx(parts + pl.ball_mass)


def test_params_friction_rotor_gravity():
    p = ARM.params()
    kr = np.array([m.gear_ratio for m in ARM.motors])
    # reflected friction (document in Arm.params): b = k_r² b_m, τ_c = k_r τ_c,m
    np.testing.assert_allclose(p.viscous, kr**2 * [m.viscous for m in ARM.motors])
    np.testing.assert_allclose(p.coulomb, kr * [m.coulomb for m in ARM.motors])
    np.testing.assert_array_equal(p.rotor_inertia, [m.rotor_inertia for m in ARM.motors])
    np.testing.assert_array_equal(p.gear_ratio, kr)
    assert float(p.gravity) == 9.80665 and float(p.a2) == ARM.a2 and float(p.a3) == ARM.a3
    with pytest.raises(ValueError):
        p.mass[0] = 1.0  # cached arrays are read-only


# ----------------------------------------------------------------------------------------- limits
def test_joint_speed_limit_is_the_smaller_of_joint_and_motor():
    m2 = ARM.motors[1]
    assert ARM.dq_max[1] == pytest.approx(min(ARM.joints[1].dq_max, m2.speed_max / m2.gear_ratio))
    free = ARM.with_joint(3, dq_max=None)
    assert free.dq_max[2] == ARM.motors[2].speed_max / ARM.motors[2].gear_ratio
    slow = ARM.with_joint(3, dq_max=1.5)
    assert slow.dq_max[2] == 1.5
    assert np.isinf(ARM.ddq_max[1]) and ARM.ddq_max[0] == ARM.joints[0].ddq_max


def test_joint_speed_limit_includes_the_gearbox_input_speed():
    # the gearbox input turns k_r times the joint, so its n1Max bounds the joint at n1Max/k_r; joint 2's
    # catalogue gearbox allows less than its motor (drive_catalog.toml: n1Max 3000 rpm, motor 5000 rpm)
    m2 = ARM.motors[1]
    gb = m2.drive_train.gearbox if m2.drive_train is not None else None
    assert gb is not None and gb.speed_in_max < m2.speed_max
    free = ARM.with_joint(2, dq_max=None)
    assert free.dq_max[1] == pytest.approx(gb.speed_in_max / m2.gear_ratio)
    assert free.dq_max_limit[1] == "gearbox input speed"
    assert ARM.with_joint(2, dq_max=0.5 * free.dq_max[1]).dq_max_limit[1] == "joint speed"
    hand = ARM.with_motor(3, speed_max=100.0).with_joint(3, dq_max=None)  # hand-given figures: no gearbox named
    assert hand.dq_max[2] == pytest.approx(100.0 / hand.motors[2].gear_ratio) and hand.dq_max_limit[2] == "motor speed"


def test_torque_limits_and_motor_torque():
    eta, kr = ARM.efficiency, ARM.gear_ratio
    np.testing.assert_allclose(ARM.torque_peak_joint, eta * kr * [m.torque_peak for m in ARM.motors])
    np.testing.assert_allclose(ARM.torque_continuous_joint, eta * kr * [m.torque_continuous for m in ARM.motors])
    tau = np.array([[100.0, -200.0, 50.0], [100.0, -200.0, 50.0]])
    dq = np.array([[1.0, -3.0, 0.0], [-1.0, 3.0, -2.0]])
    tm = ARM.motor_torque(tau, dq)
    # driving (τ·q̇ ≥ 0): motor power τ_m·(k_r q̇) = τ q̇ / η ≥ τ q̇; back-driven: = η τ q̇
    np.testing.assert_allclose(tm[0], tau[0] / (kr * eta))
    np.testing.assert_allclose(tm[1], tau[1] * eta / kr)
    p_joint, p_motor = tau * dq, tm * kr * dq
    assert np.all(np.abs(p_motor[0][dq[0] != 0]) >= np.abs(p_joint[0][dq[0] != 0]))
    assert np.all(np.abs(p_motor[1]) <= np.abs(p_joint[1]))
    # peak joint torque needs exactly peak motor torque when driving
    np.testing.assert_allclose(ARM.motor_torque(ARM.torque_peak_joint, np.ones(3)),
                               [m.torque_peak for m in ARM.motors])


# ----------------------------------------------------------------------------------------- placement
def test_base_sits_on_the_mound_surface():
    # OBR 2.01: 10 in on the flat top (6 in in front of the rubber), then −1 in/ft for 6 ft
    from pitchbot.arm.design import Base
    for forward, inches in [(0.0, 10.0), (6 * IN, 10.0), (6 * IN + 3 * FT, 7.0), (6.5 * FT, 4.0)]:
        assert Base(height=1.0, forward=forward).surface_height == pytest.approx(inches * IN)


def test_base_transform_and_conversions():
    T = ARM.base_transform
    b = ARM.base
    # yaw 0: x0 points at home plate (Statcast −y), z0 up; origin over the mound
    np.testing.assert_allclose(T[:3, 0], [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1])
    np.testing.assert_allclose(T[:3, 3], [b.x, field.RUBBER_Y - b.forward, field.mound_height(b.x, field.RUBBER_Y - b.forward) + b.height])
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-15)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    turned = ARM.with_base(yaw=math.pi / 2, x=0.3)
    np.testing.assert_allclose(turned.base_transform[:3, 0], [1, 0, 0], atol=1e-15)  # toward the catcher's right
    p = np.random.default_rng(1).normal(size=(4, 2, 3))
    np.testing.assert_allclose(turned.from_statcast(turned.to_statcast(p)), p, atol=1e-14)
    v = turned.vector_to_statcast(p)
    np.testing.assert_allclose(v, turned.to_statcast(p) - turned.to_statcast(np.zeros(3)), atol=1e-14)
    np.testing.assert_allclose(turned.vector_from_statcast(v), p, atol=1e-14)


# ----------------------------------------------------------------------------------------- methods
def test_inverse_kinematics_filters_by_joint_limits():
    p = ARM.forward_kinematics(ARM.release_q)
    q, branches = ARM.inverse_kinematics(p, return_branches=True)
    # q1 ∈ [−π/2, π/2]: only the front shoulder survives for a point in front of the base
    assert all(b.startswith("front") for b in branches) and len(q) >= 1
    np.testing.assert_allclose(ARM.forward_kinematics(q), np.broadcast_to(p, q.shape), atol=1e-12)
    assert np.all((q >= ARM.q_min) & (q <= ARM.q_max))
    assert any(np.allclose(qk, ARM.release_q) for qk in q)
    j = list(ARM.joints)
    j[1] = Joint(q_min=1.2, q_max=1.5)  # excludes q2 = 0.8 of the release pose's front/up branch
    narrow = ARM.replace(joints=tuple(j), release_q=(0.0, 1.3, 0.0))
    with pytest.raises(InverseKinematicsError) as err:
        narrow.inverse_kinematics(p)
    msg = str(err.value)
    assert "front/up" in msg and "q2 = " in msg and "outside [1.2000, 1.5000]" in msg and "q1 = " in msg


def test_inverse_kinematics_shifts_by_two_pi_into_the_limits():
    j = list(ARM.joints)
    j[0] = Joint(q_min=2.0, q_max=4.0)  # a range that straddles π
    arm = ARM.replace(joints=tuple(j), release_q=(3.0,) + ARM.release_q[1:])
    q = arm.inverse_kinematics([-1.0, -0.2, 0.3])  # atan2 gives q1 ≈ −2.94, i.e. 3.34 after +2π
    assert np.all(q[:, 0] > 3.0) and np.all(q[:, 0] < 4.0)


def test_dynamics_methods_pass_the_merged_params(monkeypatch):
    # record what Arm hands to pitchbot.arm.dynamics: its own prepared model of the right params
    calls = []

    def record(name):
        def f(*args, **kwargs):
            calls.append((name, args, kwargs))
            return name
        return f

    for n in ("mass_matrix", "coriolis_matrix", "gravity_torque", "friction_torque", "inverse_dynamics",
              "forward_dynamics"):
        monkeypatch.setattr(dyn, n, record(n))
    q, dq, x = [0.1, 0.2, 0.3], [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]
    assert ARM.mass_matrix(q, with_ball=False) == "mass_matrix"
    ARM.coriolis_matrix(q, dq)
    ARM.gravity_torque(q)
    ARM.friction_torque(dq)
    ARM.inverse_dynamics(q, dq, x, friction=False)
    ARM.forward_dynamics(q, dq, x, with_ball=False)
    names = [c[0] for c in calls]
    assert names == ["mass_matrix", "coriolis_matrix", "gravity_torque", "friction_torque", "inverse_dynamics",
                     "forward_dynamics"]
    held, free = ARM.dynamics_model(), ARM.dynamics_model(with_ball=False)
    assert calls[0][1][0] is free and calls[0][1][1] == q
    assert calls[1][1] == (held, q, dq)
    assert calls[4][1][0] is held and calls[4][1][1:] == (q, dq, x) and calls[4][2] == {"friction": False}
    assert calls[5][1][0] is free and calls[5][2] == {"friction": True}
    # the models wrap the merged params, made once per Arm instance
    assert held.params is ARM.params() and free.params is ARM.params(with_ball=False)
    assert ARM.dynamics_model() is held and ARM.params() is ARM.params()
    assert ARM.params(with_ball=False).mass[2] == pytest.approx(ARM.params().mass[2] - ARM.payload.ball_mass)


def test_dynamics_model_belongs_to_the_instance_and_gives_the_params_results():
    # a copy with a changed design gets its own models; unchanged results through either path
    other = ARM.with_payload(ball_mass=0.2)
    assert other.dynamics_model() is not ARM.dynamics_model()
    assert other.params().mass[2] == pytest.approx(ARM.params().mass[2] + 0.2 - ARM.payload.ball_mass)
    q, dq, ddq = np.array([0.1, 0.9, 0.4]), np.array([1.0, -2.0, 3.0]), np.array([5.0, 6.0, -7.0])
    np.testing.assert_array_equal(ARM.inverse_dynamics(q, dq, ddq), dyn.inverse_dynamics(ARM.params(), q, dq, ddq))
    np.testing.assert_array_equal(ARM.mass_matrix(q, with_ball=False),
                                  dyn.mass_matrix(ARM.params(with_ball=False), q))


def test_transmission_rule_is_one_function_for_arrays_and_compiled_scalars():
    # pitchbot.arm.transmission is what Arm.motor_torque and the simulator's compiled loop both use
    kr, eta = ARM.gear_ratio, ARM.efficiency
    rng = np.random.default_rng(4)
    tau, dq = rng.normal(0, 50, (100, 3)), rng.normal(0, 5, (100, 3))
    dq[0] = 0.0  # holding still counts as driving
    tm = transmission.motor_torque(tau, dq, kr, eta)
    np.testing.assert_array_equal(ARM.motor_torque(tau, dq), tm)
    np.testing.assert_allclose(tm[0], tau[0] / (kr * eta), rtol=1e-15)
    np.testing.assert_allclose(transmission.joint_torque(tm, dq, kr, eta), tau, rtol=1e-12)
    numba = pytest.importorskip("numba")
    one = numba.njit(transmission.motor_torque)
    for i in range(10):
        assert [one(tau[i, j], dq[i, j], kr[j], eta[j]) for j in range(3)] == list(tm[i])


def test_default_design_is_plausible():
    # a2 0.6–0.7 m, a3 0.7–0.8 m, light links, 100 mph reachable. The release is higher than a human's
    # 5.6–5.9 ft (REFERENCE): the base sits 1.15 m up so the follow-through clears the mound (see the
    # design file's [base] and [release] notes); it must still be a pitch from a plausible height.
    assert 0.6 <= ARM.a2 <= 0.7 and 0.7 <= ARM.a3 <= 0.8
    assert all(lk.mass < 10 for lk in ARM.links[1:])
    z_ft = ARM.to_statcast(ARM.forward_kinematics(ARM.release_q))[2] / FT
    assert 5.6 <= z_ft <= 9.0
    # ball at 44.7 m/s needs joint rates reachable within dq_max at the release pose, toward home plate
    v_dir = ARM.vector_from_statcast([0.0, -1.0, 0.0])
    dq = ARM.joint_velocity(ARM.release_q, 44.704 * v_dir)
    assert np.all(np.abs(dq) <= ARM.dq_max)
    assert all(isinstance(j, Joint) for j in ARM.joints)
