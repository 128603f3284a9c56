"""Kinematics of the 3R anthropomorphic arm, batched, on plain SI arrays.

DH table (Siciliano et al., *Robotics: Modelling, Planning and Control*, 2009, §2.9.7,
anthropomorphic arm; the table of the seed design):

====  ===  ===  =====  =====
link   a    d     α      θ
====  ===  ===  =====  =====
 1     0    0    π/2    q1
 2     a2   0    0      q2
 3     a3   0    0      q3
====  ===  ===  =====  =====

Frame 0 (the base frame) has z0 vertical up and its origin at joints 1 and 2. The tip
(origin of frame 3, where the ball sits) is, with r = a2·c2 + a3·c23 and h = a2·s2 + a3·s23,

    p = (c1·r, s1·r, h).

Every function takes a leading batch axis: ``q`` of shape (..., 3), ``a2`` and ``a3``
scalars or arrays broadcastable against ``q[..., 0]``. Lengths in m, angles in rad,
velocities in m/s and rad/s.

Singular configurations (Siciliano §3.3): det J_P = −a2·a3·s3·(a2·c2 + a3·c23), so the
position Jacobian loses rank when

* s3 = 0: the elbow is stretched (q3 = 0) or folded (q3 = ±π), the tip on the boundary
  of the workspace (|p| = a2 + a3 or |a2 − a3|);
* a2·c2 + a3·c23 = 0: the wrist (tip) is on the z0 axis, where q1 has no effect.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "IKSolutions",
    "InverseKinematicsError",
    "SingularityError",
    "dh_transform",
    "elbow_position",
    "forward_kinematics",
    "inverse_kinematics",
    "inverse_kinematics_branch",
    "jacobian",
    "jacobian_dot",
    "joint_velocity",
    "link_frames",
    "manipulability",
    "min_singular_value",
    "tip_velocity",
]


class InverseKinematicsError(ValueError):
    """A tip position has no (or no unique-enough) inverse kinematics solution."""


class SingularityError(ValueError):
    """The position Jacobian is (numerically) singular at the requested pose."""


class IKSolutions(NamedTuple):
    """All inverse-kinematics solutions of one tip position.

    Attributes
    ----------
    q : ndarray, shape (k, 3)
        Joint angles [rad], each wrapped to (−π, π], k ∈ {2, 4}.
    branch : tuple of str, length k
        ``"<shoulder>/<elbow>"`` with shoulder ``front`` (q1 = atan2(py, px): the arm
        leans toward the tip) or ``back`` (q1 + π: the arm reaches over the z0 axis),
        and elbow ``up`` or ``down`` (the elbow above or below the straight line
        from joint 2 to the tip), or ``straight`` when s3 = 0 (both elbows coincide).
    """

    q: FloatArray
    branch: tuple[str, ...]


def _q(q: ArrayLike) -> FloatArray:
    a = np.asarray(q, dtype=float)
    if a.ndim == 0 or a.shape[-1] != 3:
        raise ValueError(f"q must have shape (..., 3) (three joint angles in rad), got shape {a.shape}")
    return a


def _lengths(a2: ArrayLike, a3: ArrayLike) -> tuple[FloatArray, FloatArray]:
    A2, A3 = np.asarray(a2, dtype=float), np.asarray(a3, dtype=float)
    if np.any(~(A2 > 0)) or np.any(~(A3 > 0)):
        raise ValueError(f"link lengths must be > 0 m, got a2={a2!r}, a3={a3!r}")
    return A2, A3


def dh_transform(a: ArrayLike, d: ArrayLike, alpha: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Homogeneous transform of one DH link, A = Rz(θ)·Tz(d)·Tx(a)·Rx(α).

    Siciliano §2.8.2, eq. (2.52).

    Parameters
    ----------
    a, d : array_like, shape (...)
        Link length and offset [m].
    alpha, theta : array_like, shape (...)
        Link twist and joint angle [rad].

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Frame i in frame i−1.

    Examples
    --------
    >>> import numpy as np
    >>> A = dh_transform(0.5, 0.0, 0.0, np.pi / 2)
    >>> np.round(A[:3, 3], 12).tolist()
    [0.0, 0.5, 0.0]
    """
    a, d, alpha, theta = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, d, alpha, theta)))
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    out = np.zeros(a.shape + (4, 4))
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2], out[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2], out[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    out[..., 2, 1], out[..., 2, 2], out[..., 2, 3] = sa, ca, d
    out[..., 3, 3] = 1.0
    return out


def link_frames(a2: ArrayLike, a3: ArrayLike, q: ArrayLike) -> FloatArray:
    """All DH frames 0..3 in the base frame.

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q : array_like, shape (..., 3)
        Joint angles [rad].

    Returns
    -------
    ndarray, shape (..., 4, 4, 4)
        ``T[..., i]`` = T_i^0 (``T[..., 0]`` is the identity).

    Examples
    --------
    >>> T = link_frames(0.6, 0.7, [0.0, 0.0, 0.0])
    >>> T[3, :3, 3].tolist()
    [1.2999999999999998, 0.0, 0.0]
    """
    q = _q(q)
    A2, A3 = _lengths(a2, a3)
    shape = np.broadcast_shapes(q.shape[:-1], A2.shape, A3.shape)
    q = np.broadcast_to(q, shape + (3,))
    zero = np.zeros(shape)
    A_1 = dh_transform(zero, zero, np.full(shape, np.pi / 2), q[..., 0])
    A_2 = dh_transform(np.broadcast_to(A2, shape), zero, zero, q[..., 1])
    A_3 = dh_transform(np.broadcast_to(A3, shape), zero, zero, q[..., 2])
    out = np.empty(shape + (4, 4, 4))
    out[..., 0, :, :] = np.eye(4)
    out[..., 1, :, :] = A_1
    out[..., 2, :, :] = A_1 @ A_2
    out[..., 3, :, :] = out[..., 2, :, :] @ A_3
    return out


def _trig(q: FloatArray) -> tuple[FloatArray, ...]:
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    return np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2), np.cos(q2 + q3), np.sin(q2 + q3), np.sin(q3)


def forward_kinematics(a2: ArrayLike, a3: ArrayLike, q: ArrayLike) -> FloatArray:
    """Tip position (origin of DH frame 3) in the base frame.

    p = (c1·(a2·c2 + a3·c23), s1·(a2·c2 + a3·c23), a2·s2 + a3·s23) (Siciliano eq. 2.70).

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q : array_like, shape (..., 3)
        Joint angles [rad].

    Returns
    -------
    ndarray, shape (..., 3)
        Tip position [m].

    Examples
    --------
    >>> import numpy as np
    >>> np.round(forward_kinematics(0.6, 0.7, [0.0, np.pi / 2, 0.0]), 12).tolist()
    [0.0, 0.0, 1.3]
    """
    q = _q(q)
    A2, A3 = _lengths(a2, a3)
    c1, s1, c2, s2, c23, s23, _ = _trig(q)
    r = A2 * c2 + A3 * c23
    h = A2 * s2 + A3 * s23
    return np.stack(np.broadcast_arrays(c1 * r, s1 * r, h), axis=-1)


def elbow_position(a2: ArrayLike, q: ArrayLike) -> FloatArray:
    """Elbow position (origin of DH frame 2, joint 3's axis) in the base frame [m], shape (..., 3).

    p = (c1·a2·c2, s1·a2·c2, a2·s2): :func:`forward_kinematics` with the forearm left out (the
    shoulder, DH frame 1's origin, is the base frame's origin: a1 = d1 = 0). ``q3`` is not used.
    """
    q = _q(q)
    A2 = np.asarray(a2, dtype=float)
    if np.any(~(A2 > 0)):
        raise ValueError(f"link lengths must be > 0 m, got a2={a2!r}")
    c1, s1, c2, s2 = np.cos(q[..., 0]), np.sin(q[..., 0]), np.cos(q[..., 1]), np.sin(q[..., 1])
    r = A2 * c2
    return np.stack(np.broadcast_arrays(c1 * r, s1 * r, A2 * s2), axis=-1)


def jacobian(a2: ArrayLike, a3: ArrayLike, q: ArrayLike) -> FloatArray:
    """Geometric Jacobian of the tip, base frame.

    Column i is (z_{i−1} × (p − p_{i−1}); z_{i−1}) (Siciliano §3.1.3, eq. 3.30), with
    z0 = (0, 0, 1), z1 = z2 = (s1, −c1, 0), p0 = p1 = 0, p2 = a2·(c1·c2, s1·c2, s2).

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q : array_like, shape (..., 3)
        Joint angles [rad].

    Returns
    -------
    ndarray, shape (..., 6, 3)
        Rows 0–2: linear velocity per joint rate [m/rad]; rows 3–5: angular velocity [-].
    """
    q = _q(q)
    A2, A3 = _lengths(a2, a3)
    c1, s1, c2, s2, c23, s23, _ = _trig(q)
    r = A2 * c2 + A3 * c23
    h = A2 * s2 + A3 * s23
    shape = np.broadcast_shapes(r.shape, c1.shape)
    J = np.zeros(shape + (6, 3))
    J[..., 0, 0], J[..., 1, 0] = -s1 * r, c1 * r
    J[..., 0, 1], J[..., 1, 1], J[..., 2, 1] = -c1 * h, -s1 * h, r
    J[..., 0, 2], J[..., 1, 2], J[..., 2, 2] = -c1 * A3 * s23, -s1 * A3 * s23, A3 * c23
    J[..., 5, 0] = 1.0
    for k in (1, 2):
        J[..., 3, k], J[..., 4, k] = s1, -c1
    return J


def jacobian_dot(a2: ArrayLike, a3: ArrayLike, q: ArrayLike, dq: ArrayLike) -> FloatArray:
    """Time derivative of the geometric Jacobian, dJ/dt = Σ_k ∂J/∂q_k · q̇_k.

    Needed for the tip acceleration a = J·q̈ + J̇·q̇ (the time derivative of the
    differential kinematics v = J·q̇, Siciliano §3.1 and §3.7). Derived term by term from :func:`jacobian` with ṙ = −(a2·s2·q̇2 + a3·s23·q̇23),
    ḣ = a2·c2·q̇2 + a3·c23·q̇23, q̇23 = q̇2 + q̇3.

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q, dq : array_like, shape (..., 3)
        Joint angles [rad] and rates [rad/s].

    Returns
    -------
    ndarray, shape (..., 6, 3)
        [m/(rad·s)] and [1/s].
    """
    q, dq = _q(q), _q(dq)
    A2, A3 = _lengths(a2, a3)
    c1, s1, c2, s2, c23, s23, _ = _trig(q)
    d1, d2, d23 = dq[..., 0], dq[..., 1], dq[..., 1] + dq[..., 2]
    r = A2 * c2 + A3 * c23
    h = A2 * s2 + A3 * s23
    dr = -(A2 * s2 * d2 + A3 * s23 * d23)
    dh = A2 * c2 * d2 + A3 * c23 * d23
    shape = np.broadcast_shapes(r.shape, d1.shape)
    Jd = np.zeros(shape + (6, 3))
    Jd[..., 0, 0] = -c1 * d1 * r - s1 * dr
    Jd[..., 1, 0] = -s1 * d1 * r + c1 * dr
    Jd[..., 0, 1] = s1 * d1 * h - c1 * dh
    Jd[..., 1, 1] = -c1 * d1 * h - s1 * dh
    Jd[..., 2, 1] = dr
    Jd[..., 0, 2] = A3 * (s1 * d1 * s23 - c1 * c23 * d23)
    Jd[..., 1, 2] = -A3 * (c1 * d1 * s23 + s1 * c23 * d23)
    Jd[..., 2, 2] = -A3 * s23 * d23
    for k in (1, 2):
        Jd[..., 3, k], Jd[..., 4, k] = c1 * d1, s1 * d1
    return Jd


def _wrap(angle: FloatArray) -> FloatArray:
    """Wrap to (−π, π]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def inverse_kinematics(a2: float, a3: float, p: ArrayLike, *, tol: float = 1e-9) -> IKSolutions:
    """All joint-angle solutions placing the tip at ``p`` (Siciliano §2.12.4).

    q1 = atan2(py, px) (shoulder front) or q1 + π (shoulder back);
    c3 = (|p|² − a2² − a3²)/(2·a2·a3), s3 = ±√(1 − c3²) (two elbows);
    q2 = atan2((a2 + a3·c3)·pz − a3·s3·ρ, (a2 + a3·c3)·ρ + a3·s3·pz) with ρ = ±√(px² + py²)
    (+ for front, − for back).

    Parameters
    ----------
    a2, a3 : float
        Link lengths [m].
    p : array_like, shape (3,)
        Tip position in the base frame [m].
    tol : float
        Relative tolerance: points within ``tol·(a2 + a3)`` outside the reach are
        treated as on its boundary (rounding); points within that distance of the z0
        axis are rejected as on-axis.

    Returns
    -------
    IKSolutions
        ``q`` of shape (k, 3) and ``branch`` labels; k = 4 for a generic point, 2 on
        the workspace boundary (s3 = 0).

    Raises
    ------
    InverseKinematicsError
        If the point is out of reach (|p| > a2 + a3 or |p| < |a2 − a3|) or on the z0
        axis (every q1 is a solution).

    Examples
    --------
    >>> sol = inverse_kinematics(0.6, 0.7, [0.9, 0.2, 0.4])
    >>> sol.branch
    ('front/up', 'front/down', 'back/up', 'back/down')
    >>> import numpy as np
    >>> bool(np.allclose(forward_kinematics(0.6, 0.7, sol.q), [0.9, 0.2, 0.4]))
    True
    """
    A2, A3 = float(a2), float(a3)
    if not (A2 > 0 and A3 > 0):
        raise ValueError(f"link lengths must be > 0 m, got a2={a2!r}, a3={a3!r}")
    P = np.asarray(p, dtype=float)
    if P.shape != (3,) or not np.all(np.isfinite(P)):
        raise ValueError(f"p must be one finite point of shape (3,) [m], got {p!r}")
    px, py, pz = P
    reach, inner = A2 + A3, abs(A2 - A3)
    eps = tol * reach
    dist = float(np.linalg.norm(P))
    if dist > reach + eps or dist < inner - eps:
        raise InverseKinematicsError(
            f"point {P.tolist()} m is out of reach: its distance from joint 2 is {dist:.6g} m, "
            f"the arm reaches between |a2 - a3| = {inner:.6g} m and a2 + a3 = {reach:.6g} m")
    rho = float(np.hypot(px, py))
    if rho <= eps:
        raise InverseKinematicsError(
            f"point {P.tolist()} m is on the z0 axis (horizontal distance {rho:.3g} m): every q1 "
            "places the tip there (infinitely many solutions); give a point off the base axis or "
            "choose q1 yourself")
    c3 = (dist**2 - A2**2 - A3**2) / (2.0 * A2 * A3)
    c3 = min(1.0, max(-1.0, c3))  # only rounding can push |c3| past 1 here: the reach was checked above
    s3_abs = float(np.sqrt(1.0 - c3 * c3))
    straight = s3_abs <= tol
    q_list: list[list[float]] = []
    labels: list[str] = []
    phi = float(np.arctan2(py, px))
    for shoulder, q1, rho_s in (("front", phi, rho), ("back", phi + np.pi, -rho)):
        # elbow "up" (above the joint-2-to-tip line) is s3 < 0 on the front branch, s3 > 0 on the back
        elbows = (("straight", 0.0),) if straight else (("up", -s3_abs if rho_s > 0 else s3_abs),
                                                        ("down", s3_abs if rho_s > 0 else -s3_abs))
        for elbow, s3 in elbows:
            k = A2 + A3 * c3
            q2 = np.arctan2(k * pz - A3 * s3 * rho_s, k * rho_s + A3 * s3 * pz)
            q3 = np.arctan2(s3, c3)
            q_list.append([q1, float(q2), float(q3)])
            labels.append(f"{shoulder}/{elbow}")
    return IKSolutions(_wrap(np.array(q_list)), tuple(labels))


def inverse_kinematics_branch(a2: ArrayLike, a3: ArrayLike, p: ArrayLike, *, shoulder: str = "front",
                              elbow: str = "up", tol: float = 1e-9) -> FloatArray:
    """One inverse-kinematics branch for a batch of tip positions (same formulas as
    :func:`inverse_kinematics`, Siciliano §2.12.4).

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    p : array_like, shape (..., 3)
        Tip positions in the base frame [m].
    shoulder : {"front", "back"}
    elbow : {"up", "down"}
        The branch, labelled as in :class:`IKSolutions` (on the workspace boundary
        both elbows give the same answer).
    tol : float
        Relative tolerance, as in :func:`inverse_kinematics`.

    Returns
    -------
    ndarray, shape (..., 3)
        Joint angles [rad], wrapped to (−π, π].

    Raises
    ------
    InverseKinematicsError
        If any point is out of reach or on the z0 axis (the message gives the first
        batch index).
    ValueError
        For an unknown branch name.

    Examples
    --------
    >>> q = inverse_kinematics_branch(0.6, 0.7, [[0.9, 0.2, 0.4], [1.0, -0.3, 0.1]], elbow="down")
    >>> bool(np.allclose(forward_kinematics(0.6, 0.7, q), [[0.9, 0.2, 0.4], [1.0, -0.3, 0.1]]))
    True
    """
    if shoulder not in ("front", "back") or elbow not in ("up", "down"):
        raise ValueError(f"branch must be shoulder 'front'/'back' and elbow 'up'/'down', got {shoulder!r}, {elbow!r}")
    P = _q(p)
    A2, A3 = _lengths(a2, a3)
    px, py, pz = P[..., 0], P[..., 1], P[..., 2]
    dist = np.sqrt(px * px + py * py + pz * pz)
    rho = np.hypot(px, py)
    reach, inner = A2 + A3, np.abs(A2 - A3)
    eps = tol * reach
    out_of_reach = (dist > reach + eps) | (dist < inner - eps)
    on_axis = rho <= eps
    for bad, what in ((out_of_reach, "out of reach (distance from joint 2 outside [|a2 - a3|, a2 + a3])"),
                      (on_axis, "on the z0 axis (every q1 is a solution)")):
        if np.any(bad):
            flat = int(np.argmax(np.ravel(bad)))
            idx = tuple(int(i) for i in np.unravel_index(flat, bad.shape))
            first = np.broadcast_to(P, bad.shape + (3,)).reshape(-1, 3)[flat]
            raise InverseKinematicsError(
                f"{int(np.count_nonzero(bad))} point(s) are {what}; first at batch index {idx}: "
                f"{first.tolist()} m, at distance {float(np.ravel(np.broadcast_to(dist, bad.shape))[flat]):.6g} m")
    c3 = np.clip((dist**2 - A2**2 - A3**2) / (2.0 * A2 * A3), -1.0, 1.0)  # reach checked above
    s3_abs = np.sqrt(1.0 - c3 * c3)
    sign_rho = 1.0 if shoulder == "front" else -1.0
    # "up" is s3 < 0 on the front shoulder and s3 > 0 on the back one (see inverse_kinematics)
    s3 = s3_abs * (-sign_rho if elbow == "up" else sign_rho)
    rho_s = sign_rho * rho
    k = A2 + A3 * c3
    q1 = np.arctan2(py, px) + (0.0 if shoulder == "front" else np.pi)
    q2 = np.arctan2(k * pz - A3 * s3 * rho_s, k * rho_s + A3 * s3 * pz)
    q3 = np.arctan2(s3, c3)
    return _wrap(np.stack(np.broadcast_arrays(q1, q2, q3), axis=-1))


def tip_velocity(a2: ArrayLike, a3: ArrayLike, q: ArrayLike, dq: ArrayLike) -> FloatArray:
    """Tip linear velocity v = J_P(q)·q̇ (Siciliano eq. 3.2).

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q, dq : array_like, shape (..., 3)
        Joint angles [rad] and rates [rad/s].

    Returns
    -------
    ndarray, shape (..., 3)
        Tip velocity in the base frame [m/s].
    """
    J = jacobian(a2, a3, q)[..., :3, :]
    return np.einsum("...ij,...j->...i", J, _q(dq))


def min_singular_value(a2: ArrayLike, a3: ArrayLike, q: ArrayLike) -> FloatArray:
    """Smallest singular value of J_P [m/rad]: the distance-to-singularity measure.

    It is the smallest tip speed per unit joint-rate norm; zero exactly at the two
    singular configurations listed in the module docstring.
    """
    J = jacobian(a2, a3, q)[..., :3, :]
    sv: FloatArray = np.linalg.svd(J, compute_uv=False)[..., -1].astype(float, copy=False)
    return sv


def joint_velocity(a2: ArrayLike, a3: ArrayLike, q: ArrayLike, v: ArrayLike, *,
                   rcond: float = 1e-6) -> FloatArray:
    """Joint rates that give the tip velocity ``v``: q̇ = J_P⁻¹·v (Siciliano §3.5).

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q : array_like, shape (..., 3)
        Joint angles [rad].
    v : array_like, shape (..., 3)
        Tip velocity in the base frame [m/s].
    rcond : float
        Refuse poses whose smallest singular value of J_P is below ``rcond·(a2 + a3)``.

    Returns
    -------
    ndarray, shape (..., 3)
        Joint rates [rad/s].

    Raises
    ------
    SingularityError
        If any pose of the batch is that close to a singularity.
    """
    q, v = _q(q), _q(v)
    A2, A3 = _lengths(a2, a3)
    JP = jacobian(A2, A3, q)[..., :3, :]
    sigma = np.linalg.svd(JP, compute_uv=False)[..., -1]
    limit = rcond * (A2 + A3)
    bad = sigma < limit
    if np.any(bad):
        flat = int(np.argmax(np.ravel(bad)))
        idx = tuple(int(i) for i in np.unravel_index(flat, bad.shape))
        qb = np.broadcast_to(q, bad.shape + (3,)).reshape(-1, 3)[flat]
        a2b = float(np.ravel(np.broadcast_to(A2, bad.shape))[flat])
        a3b = float(np.ravel(np.broadcast_to(A3, bad.shape))[flat])
        s3 = float(np.sin(qb[2]))
        r = a2b * float(np.cos(qb[1])) + a3b * float(np.cos(qb[1] + qb[2]))
        which = []
        if abs(s3) * min(a2b, a3b) <= abs(r):
            which.append(f"the elbow is stretched or folded (sin q3 = {s3:.3g})")
        if abs(r) <= abs(s3) * min(a2b, a3b) or abs(r) < 1e-9:
            which.append(f"the tip is on the z0 axis (a2 c2 + a3 c23 = {r:.3g} m)")
        raise SingularityError(
            f"J_P is (nearly) singular at {int(np.count_nonzero(bad))} pose(s), first at batch index {idx}: "
            f"smallest singular value {float(np.min(sigma)):.3g} m/rad < {float(np.max(limit)):.3g}; "
            + " and ".join(which) + ". Move the pose away from the singularity or lower rcond")
    shape = np.broadcast_shapes(JP.shape[:-2], v.shape[:-1])
    JP = np.broadcast_to(JP, shape + (3, 3))
    v = np.broadcast_to(v, shape + (3,))
    return np.linalg.solve(JP, v[..., None])[..., 0]


def manipulability(a2: ArrayLike, a3: ArrayLike, q: ArrayLike) -> FloatArray:
    """Yoshikawa's manipulability √det(J_P·J_Pᵀ) = |det J_P| = a2·a3·|s3·(a2·c2 + a3·c23)|.

    Siciliano §3.9, eq. (3.56), and §3.3 for the determinant.

    Parameters
    ----------
    a2, a3 : array_like, shape (...)
        Link lengths [m].
    q : array_like, shape (..., 3)
        Joint angles [rad].

    Returns
    -------
    ndarray, shape (...)
        [m³].

    Examples
    --------
    >>> import numpy as np
    >>> float(manipulability(0.6, 0.7, [0.0, 0.0, np.pi / 2]).round(12))
    0.252
    """
    q = _q(q)
    A2, A3 = _lengths(a2, a3)
    _, _, c2, _, c23, _, s3 = _trig(q)
    return np.abs(A2 * A3 * s3 * (A2 * c2 + A3 * c23))
