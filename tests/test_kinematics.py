"""Kinematics of the 3R arm against finite differences, the seed's printed matrices and identities."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pitchbot.arm import kinematics as kin

RNG = np.random.default_rng(20261213)
H = 1e-6  # central-difference step [rad]; truncation error O(H²) ~ 1e-12, rounding ~ 1e-10


def random_q(n):
    return RNG.uniform(-np.pi, np.pi, size=(n, 3))


def rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def homog(R=None, p=(0, 0, 0)):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.eye(3) if R is None else R, p
    return T


def vee(S):
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def test_dh_transform_is_rz_tz_tx_rx():
    # Siciliano eq. (2.52): A = Rot(z, θ) Trans(z, d) Trans(x, a) Rot(x, α), built from elementary matrices
    for a, d, alpha, theta in RNG.uniform(-2, 2, size=(20, 4)):
        expected = homog(rz(theta)) @ homog(p=(0, 0, d)) @ homog(p=(a, 0, 0)) @ homog(rx(alpha))
        np.testing.assert_allclose(kin.dh_transform(a, d, alpha, theta), expected, atol=1e-14)


def test_link_frames_match_the_seed_formulas():
    # The seed report prints R_2^0, R_3^0 and r_3^0 (correct there); written out here by hand
    a2, a3 = 0.65, 0.75
    for q1, q2, q3 in random_q(25):
        c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
        c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
        R20 = np.array([[c1 * c2, -c1 * s2, s1], [s1 * c2, -s1 * s2, -c1], [s2, c2, 0]])
        R30 = np.array([[c1 * c23, -c1 * s23, s1], [s1 * c23, -s1 * s23, -c1], [s23, c23, 0]])
        r30 = np.array([a2 * c1 * c2 + a3 * c1 * c23, a2 * s1 * c2 + a3 * s1 * c23, a2 * s2 + a3 * s23])
        T = kin.link_frames(a2, a3, [q1, q2, q3])
        np.testing.assert_allclose(T[2, :3, :3], R20, atol=1e-14)
        np.testing.assert_allclose(T[3, :3, :3], R30, atol=1e-14)
        np.testing.assert_allclose(T[3, :3, 3], r30, atol=1e-14)
        np.testing.assert_allclose(kin.forward_kinematics(a2, a3, [q1, q2, q3]), r30, atol=1e-14)
        np.testing.assert_allclose(T[0], np.eye(4))


def test_batched_shapes_match_a_loop():
    # batch semantics: the vectorised call equals a Python loop over single poses
    q = RNG.uniform(-3, 3, size=(4, 5, 3))
    dq = RNG.uniform(-30, 30, size=(4, 5, 3))
    a2 = RNG.uniform(0.3, 1.0, size=(4, 1))
    a3 = 0.7
    T, p, J, Jd = (kin.link_frames(a2, a3, q), kin.forward_kinematics(a2, a3, q), kin.jacobian(a2, a3, q),
                   kin.jacobian_dot(a2, a3, q, dq))
    assert T.shape == (4, 5, 4, 4, 4) and p.shape == (4, 5, 3) and J.shape == (4, 5, 6, 3) and Jd.shape == J.shape
    for i in range(4):
        for j in range(5):
            np.testing.assert_allclose(T[i, j], kin.link_frames(a2[i, 0], a3, q[i, j]), atol=1e-14)
            np.testing.assert_allclose(J[i, j], kin.jacobian(a2[i, 0], a3, q[i, j]), atol=1e-14)
            np.testing.assert_allclose(Jd[i, j], kin.jacobian_dot(a2[i, 0], a3, q[i, j], dq[i, j]), atol=1e-13)


def test_elbow_position_is_link_frame_2s_origin():
    # expected: the origin of DH frame 2 from the 4×4 frame products (link_frames), on a batch
    q = RNG.uniform(-3, 3, size=(50, 3))
    np.testing.assert_allclose(kin.elbow_position(0.8, q), kin.link_frames(0.8, 0.7, q)[:, 2, :3, 3], atol=1e-14)
    with pytest.raises(ValueError, match="link lengths"):
        kin.elbow_position(0.0, q)


def test_jacobian_position_rows_are_fk_derivatives():
    # J_P column k = ∂p/∂q_k, by central differences of forward kinematics
    for q in random_q(20):
        a2, a3 = RNG.uniform(0.2, 1.5, size=2)
        J = kin.jacobian(a2, a3, q)
        for k in range(3):
            e = np.zeros(3)
            e[k] = H
            fd = (kin.forward_kinematics(a2, a3, q + e) - kin.forward_kinematics(a2, a3, q - e)) / (2 * H)
            np.testing.assert_allclose(J[:3, k], fd, atol=1e-8)


def test_jacobian_angular_rows_from_rotation_derivative():
    # ω_k = vee(∂R/∂q_k · Rᵀ) with R = R_3^0 from link_frames (angular velocity of the tip frame)
    for q in random_q(20):
        a2, a3 = RNG.uniform(0.2, 1.5, size=2)
        J = kin.jacobian(a2, a3, q)
        R = kin.link_frames(a2, a3, q)[3, :3, :3]
        for k in range(3):
            e = np.zeros(3)
            e[k] = H
            dR = (kin.link_frames(a2, a3, q + e)[3, :3, :3] - kin.link_frames(a2, a3, q - e)[3, :3, :3]) / (2 * H)
            S = dR @ R.T
            np.testing.assert_allclose(S, -S.T, atol=1e-8)  # skew-symmetric, as Ṙ Rᵀ must be
            np.testing.assert_allclose(J[3:, k], vee(S), atol=1e-8)


def test_jacobian_dot_is_the_time_derivative_of_j():
    # dJ/dt along q(t) = q + t·dq, by central differences in t
    for q in random_q(20):
        a2, a3 = RNG.uniform(0.2, 1.5, size=2)
        dq = RNG.uniform(-40, 40, size=3)
        h = 1e-7
        fd = (kin.jacobian(a2, a3, q + h * dq) - kin.jacobian(a2, a3, q - h * dq)) / (2 * h)
        np.testing.assert_allclose(kin.jacobian_dot(a2, a3, q, dq), fd, atol=1e-6 * (1 + np.abs(fd).max()))


def test_tip_acceleration_from_j_and_jdot():
    # a = J_P q̈ + J̇_P q̇ against the second derivative of p(q(t)) along a parabola q(t) = q + t dq + t²/2 ddq
    a2, a3 = 0.65, 0.75
    q, dq, ddq = RNG.uniform(-2, 2, 3), RNG.uniform(-20, 20, 3), RNG.uniform(-200, 200, 3)
    h = 1e-4

    def p(t):
        return kin.forward_kinematics(a2, a3, q + t * dq + 0.5 * t * t * ddq)

    fd = (p(h) - 2 * p(0.0) + p(-h)) / h**2
    acc = kin.jacobian(a2, a3, q)[:3] @ ddq + kin.jacobian_dot(a2, a3, q, dq)[:3] @ dq
    np.testing.assert_allclose(acc, fd, rtol=1e-5, atol=1e-3)


def test_tip_velocity_and_back():
    a2, a3 = 0.65, 0.75
    q = np.array([[0.3, 0.4, 1.2], [-1.0, 2.0, -0.7]])
    dq = np.array([[1.0, -20.0, 30.0], [5.0, 3.0, -40.0]])
    v = kin.tip_velocity(a2, a3, q, dq)
    h = 1e-7  # v = d/dt p(q + t dq)
    fd = (kin.forward_kinematics(a2, a3, q + h * dq) - kin.forward_kinematics(a2, a3, q - h * dq)) / (2 * h)
    np.testing.assert_allclose(v, fd, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(kin.joint_velocity(a2, a3, q, v), dq, rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("q", [[0.2, 0.5, 0.0], [0.2, 0.5, np.pi], [0.1, -2.0, 0.0]])
def test_joint_velocity_refuses_singular_poses(q):
    # q3 = 0 and q3 = π: elbow stretched/folded (s3 = 0), named in the message
    with pytest.raises(kin.SingularityError, match="stretched or folded"):
        kin.joint_velocity(0.65, 0.75, q, [1.0, 0.0, 0.0])
    batch = np.array([[0.3, 0.4, 1.0], q])  # the batch index of the first bad pose is reported
    with pytest.raises(kin.SingularityError, match=r"batch index \(1,\)"):
        kin.joint_velocity(0.65, 0.75, batch, np.ones((2, 3)))


def test_joint_velocity_refuses_wrist_on_axis():
    # a2 c2 + a3 c23 = 0: choose q3 so the tip is above joint 1 (the second singularity)
    a2, a3, q2 = 0.65, 0.75, 0.3
    q3 = np.arccos(-a2 * np.cos(q2) / a3) - q2
    assert abs(a2 * np.cos(q2) + a3 * np.cos(q2 + q3)) < 1e-12
    with pytest.raises(kin.SingularityError, match="z0 axis") as err:
        kin.joint_velocity(a2, a3, [0.0, q2, q3], [1.0, 0.0, 0.0])
    assert "stretched" not in str(err.value)


def test_manipulability_and_singular_values():
    for q in random_q(20):
        a2, a3 = RNG.uniform(0.2, 1.5, size=2)
        JP = kin.jacobian(a2, a3, q)[:3]
        # √det(J Jᵀ) computed numerically, against the closed form of the module
        assert kin.manipulability(a2, a3, q) == pytest.approx(np.sqrt(abs(np.linalg.det(JP @ JP.T))), rel=1e-9)
        assert kin.min_singular_value(a2, a3, q) == pytest.approx(np.linalg.svd(JP)[1][-1], rel=1e-9)
    # zero exactly at the two documented singularities
    assert kin.manipulability(0.6, 0.7, [0.3, 0.8, 0.0]) == pytest.approx(0.0, abs=1e-15)
    assert kin.min_singular_value(0.6, 0.7, [0.3, 0.8, np.pi]) == pytest.approx(0.0, abs=1e-12)


reach_case = st.tuples(
    st.floats(0.2, 1.5), st.floats(0.2, 1.5),       # a2, a3 [m]
    st.floats(0.02, 0.98),                          # where the radius sits between |a2-a3| and a2+a3
    st.floats(-np.pi, np.pi), st.floats(-1.4, 1.4), # azimuth, elevation (kept off the z0 axis)
)


@settings(max_examples=150, deadline=None)
@given(reach_case)
def test_fk_of_every_ik_branch_is_the_point(case):
    a2, a3, frac, az, el = case
    lo, hi = abs(a2 - a3), a2 + a3
    r = lo + frac * (hi - lo)
    p = r * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    sol = kin.inverse_kinematics(a2, a3, p)
    assert sol.q.shape == (4, 3)  # generic point: four branches
    np.testing.assert_allclose(kin.forward_kinematics(a2, a3, sol.q), np.broadcast_to(p, (4, 3)),
                               atol=1e-9 * (1 + r))
    # the four solutions are distinct (pairwise angle distance, wrapped)
    d = np.abs(np.angle(np.exp(1j * (sol.q[:, None, :] - sol.q[None, :, :])))).max(axis=-1)
    assert np.all(d[~np.eye(4, dtype=bool)] > 1e-6)
    assert np.all(sol.q > -np.pi) and np.all(sol.q <= np.pi)


def test_branch_labels_are_geometric():
    # "up" = elbow above the straight line joint 2 → tip, measured in the vertical plane through the tip
    a2, a3 = 0.65, 0.75
    for p in ([0.9, 0.2, 0.4], [-0.3, 0.8, -0.5], [0.5, -0.5, 0.9]):
        sol = kin.inverse_kinematics(a2, a3, p)
        for q, label in zip(sol.q, sol.branch):
            T = kin.link_frames(a2, a3, q)
            elbow, tip = T[2, :3, 3], T[3, :3, 3]
            u = np.array([tip[0], tip[1], 0.0]) / np.hypot(tip[0], tip[1])
            above = elbow[2] - tip[2] * (elbow @ u) / (tip @ u)
            assert (above > 0) == label.endswith("/up"), label
            q1_front = np.arctan2(p[1], p[0])
            assert np.isclose(np.cos(q[0] - q1_front), 1.0 if label.startswith("front") else -1.0)


def test_boundary_point_gives_two_straight_solutions():
    sol = kin.inverse_kinematics(0.6, 0.7, [1.3, 0.0, 0.0])  # |p| = a2 + a3: elbow stretched
    assert sol.branch == ("front/straight", "back/straight")
    np.testing.assert_allclose(sol.q[0], [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(kin.forward_kinematics(0.6, 0.7, sol.q), [[1.3, 0, 0]] * 2, atol=1e-12)


@pytest.mark.parametrize("p, words", [
    ([1.0, 1.0, 0.5], ["out of reach", "1.5", "a2 + a3 = 1.3"]),
    ([0.05, 0.0, 0.0], ["out of reach", "|a2 - a3| = 0.1"]),
    ([0.0, 0.0, 0.9], ["z0 axis", "infinitely many"]),
])
def test_ik_errors_are_clear(p, words):
    with pytest.raises(kin.InverseKinematicsError) as err:
        kin.inverse_kinematics(0.6, 0.7, p)
    assert isinstance(err.value, ValueError)
    for w in words:
        assert w in str(err.value)


def test_bad_shapes_and_lengths():
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        kin.forward_kinematics(0.6, 0.7, [0.0, 1.0])
    with pytest.raises(ValueError, match="> 0"):
        kin.jacobian(-0.6, 0.7, [0.0, 1.0, 0.0])


def test_batched_branch_matches_the_all_branch_solution():
    # the batched single-branch solver against the per-point solver, row by row
    a2, a3 = 0.65, 0.75
    pts = RNG.uniform(-1.0, 1.0, size=(3, 4, 3))
    pts *= (RNG.uniform(0.2, 1.35, size=(3, 4, 1)) / np.linalg.norm(pts, axis=-1, keepdims=True))
    for shoulder in ("front", "back"):
        for elbow in ("up", "down"):
            q = kin.inverse_kinematics_branch(a2, a3, pts, shoulder=shoulder, elbow=elbow)
            assert q.shape == (3, 4, 3)
            for i in range(3):
                for j in range(4):
                    sol = kin.inverse_kinematics(a2, a3, pts[i, j])
                    np.testing.assert_allclose(q[i, j], sol.q[sol.branch.index(f"{shoulder}/{elbow}")], atol=1e-12)
    with pytest.raises(kin.InverseKinematicsError, match=r"out of reach.*batch index \(1,\)"):
        kin.inverse_kinematics_branch(a2, a3, [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    with pytest.raises(kin.InverseKinematicsError, match="z0 axis"):
        kin.inverse_kinematics_branch(a2, a3, [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="branch"):
        kin.inverse_kinematics_branch(a2, a3, [1.0, 0.0, 0.0], elbow="sideways")
