"""Integrators for the pitched ball's flight (state = position and velocity, Statcast frame, SI).

Equation of motion (Nathan's model; :mod:`pitchbot.ball.aero`):

    dp/dt = v,   dv/dt = a_aero(v − v_wind, ω, t) − g ẑ,

with the spin vector ω constant in direction (a torque-free sphere; the spin magnitude
may decay, see ``tau_spin``).

Two paths, held against each other in the tests:

- :func:`integrate` — one pitch, SciPy's DOP853 (8th order, dense output of order 7)
  with terminal and non-terminal events located by root-finding on the dense output
  (``scipy.integrate.solve_ivp``). The reference path. For :class:`~pitchbot.ball.aero.NathanAero`
  its right-hand side is the batch kernel's compiled acceleration (:func:`nathan_rhs_compiled`)
  when Numba is installed: the same equations as :func:`acceleration`, equal to rounding.
- :func:`rk4_batch` — N pitches at once, classical fixed-step RK4 vectorised over the
  batch, plane crossings located inside the last step by cubic Hermite interpolation of
  the position (from p and v at both ends of the step, error O(h⁴)) solved by Newton's
  method; velocity at the crossing by Hermite interpolation from v and a. With the
  default 10 ms step of :func:`pitchbot.ball.flight.fly_batch` the plate location agrees with DOP853
  to ~1e-8 in (measured over 60–100 mph pitches with any spin; tests hold it under 1e-3 in).
  For :class:`~pitchbot.ball.aero.NathanAero` the same scheme also exists compiled with
  Numba (parallel over the batch, :func:`rk4_batch_nathan_compiled`), used automatically
  when Numba is installed; it agrees with the NumPy path to rounding.
- :func:`integrate_rk4` — one pitch, the same RK4 step compiled (Numba, one thread) at a fine fixed
  step (default 1 ms), with a dense output: the quintic Hermite interpolant of the position through
  p, v and a at both ends of each step, its derivative for the velocity (:class:`HermiteSolution`);
  the events are roots of that interpolant. The fast stand-in for :func:`integrate` where many
  single pitches are flown (:func:`pitchbot.throwing.throw.throw`); tests/test_flight.py holds it
  against DOP853.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.ball.aero import AeroModel, aero_acceleration

__all__ = [
    "SERIAL_MAX",
    "STATUS_AWAY",
    "STATUS_GROUND",
    "STATUS_OK",
    "STATUS_TIMEOUT",
    "BatchCrossings",
    "DenseFlight",
    "FlightParams",
    "HermiteSolution",
    "acceleration",
    "integrate",
    "integrate_rk4",
    "nathan_rhs_compiled",
    "rk4_batch",
    "threads_at_most",
]

Array = NDArray[np.float64]

STATUS_OK = 0        #: crossed every plane
STATUS_GROUND = 1    #: hit the ground (z = r) before the last plane
STATUS_TIMEOUT = 2   #: still in the air, short of the plane, at t_max (too slow)
STATUS_AWAY = 3      #: moving away from the plate (vy ≥ 0) before reaching it


@dataclass(frozen=True)
class FlightParams:
    """Everything the equation of motion needs besides the state, in SI.

    Attributes
    ----------
    model : AeroModel
        Drag/lift coefficients (parameters scalar or shape (N,)).
    k : float or ndarray (N,)
        K = ρA/(2m) [1/m].
    radius : float or ndarray (N,)
        Ball radius [m] (spin factor, Reynolds number, ground contact z = r).
    nu : float or ndarray (N,)
        Kinematic viscosity of air [m²/s].
    wind : ndarray, shape (3,) or (N, 3)
        Air velocity [m/s].
    g : float
        Gravitational acceleration [m/s²].
    """

    model: AeroModel
    k: Any
    radius: Any
    nu: Any
    wind: Any
    g: float


def acceleration(t: ArrayLike, v: Array, omega: Array, prm: FlightParams) -> Array:
    """dv/dt [m/s²] for velocities ``v`` (..., 3) and spins ``omega`` (..., 3)."""
    a = aero_acceleration(prm.model, v - prm.wind, omega, prm.k, prm.radius, prm.nu, t)
    a[..., 2] -= prm.g
    return a


def integrate(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, prm: FlightParams, *,
              planes: tuple[float, ...], rtol: float = 1e-10, atol: float = 1e-11,
              t_max: float = 10.0) -> Any:
    """Integrate one pitch until it reaches the ground (z = r), with plane events.

    Parameters
    ----------
    p0, v0 : array_like, shape (3,)
        Release position [m] and velocity [m/s].
    omega : array_like, shape (3,)
        Spin [rad/s].
    prm : FlightParams
        Scalar parameters.
    planes : tuple of float
        y values [m] whose crossings (moving toward −y) are recorded as events 0..P−1.
    rtol, atol : float
        DOP853 tolerances (atol in m and m/s).
    t_max : float
        Give up after this time [s].

    Returns
    -------
    scipy OdeResult
        With ``sol`` (dense output), ``t_events`` / ``y_events`` for each plane, then the
        ground (terminal) and the reversal vy = 0 (terminal).
    """
    from scipy.integrate import solve_ivp  # heavy import (~0.3 s), only the scalar path needs it

    omega = np.asarray(omega, dtype=float)
    r = float(prm.radius)
    compiled = nathan_rhs_compiled(omega, prm)

    def rhs(t: float, s: Array) -> Array:
        return np.concatenate([s[3:], acceleration(t, s[3:], omega, prm)])

    events = []
    for y in planes:
        def ev(t: float, s: Array, y: float = y) -> float:
            return s[1] - y
        ev.direction = -1  # type: ignore[attr-defined]
        events.append(ev)

    def ground(t: float, s: Array) -> float:
        return s[2] - r
    ground.terminal = True  # type: ignore[attr-defined]
    ground.direction = -1  # type: ignore[attr-defined]

    def reversal(t: float, s: Array) -> float:
        return s[4]
    reversal.terminal = True  # type: ignore[attr-defined]
    reversal.direction = 1  # type: ignore[attr-defined]

    s0 = np.concatenate([np.asarray(p0, dtype=float), np.asarray(v0, dtype=float)])
    return solve_ivp(rhs if compiled is None else compiled, (0.0, t_max), s0, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                     events=[*events, ground, reversal])


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class BatchCrossings:
    """Result of :func:`rk4_batch`.

    Attributes
    ----------
    t : ndarray, shape (N, P)
        Crossing time of each plane [s] (NaN if not reached).
    position, velocity : ndarray, shape (N, P, 3)
        State at each crossing [m], [m/s].
    status : ndarray of int, shape (N,)
        ``STATUS_OK``, ``STATUS_GROUND``, ``STATUS_TIMEOUT`` or ``STATUS_AWAY``.
    """

    t: Array
    position: Array
    velocity: Array
    status: NDArray[np.int64]


def _hermite_root(y0: Array, y1: Array, dy0: Array, dy1: Array, target: Array) -> Array:
    """θ in [0, 1] where the cubic Hermite through (y0, dy0·h) → (y1, dy1·h) equals ``target``.

    ``dy0``, ``dy1`` are slopes already multiplied by the step h.
    """
    theta = np.clip((target - y0) / (y1 - y0), 0.0, 1.0)
    for _ in range(6):
        t2, t3 = theta * theta, theta * theta * theta
        f = ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + theta) * dy0
             + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * dy1 - target)
        df = ((6 * t2 - 6 * theta) * y0 + (3 * t2 - 4 * theta + 1) * dy0
              + (-6 * t2 + 6 * theta) * y1 + (3 * t2 - 2 * theta) * dy1)
        theta = np.clip(theta - f / df, 0.0, 1.0)
    return theta


def _hermite(p0: Array, p1: Array, m0: Array, m1: Array, theta: Array) -> Array:
    th = theta[:, None]
    t2, t3 = th * th, th * th * th
    return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + th) * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * m1


def rk4_batch(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, prm: FlightParams, *,
              planes: tuple[float, ...], dt: float = 1e-2, t_max: float = 5.0,
              engine: str = "auto") -> BatchCrossings:
    """Fly N pitches at once with fixed-step RK4 and record where each crosses each plane.

    Parameters
    ----------
    p0, v0, omega : array_like, shape (N, 3)
        Release positions [m], velocities [m/s], spins [rad/s].
    prm : FlightParams
        Parameters, scalar or shape (N,) (wind (3,) or (N, 3)).
    planes : tuple of float
        y values [m], in decreasing order (the ball flies toward −y).
    dt : float
        Step [s].
    t_max : float
        Pitches not past the last plane by then get ``STATUS_TIMEOUT`` [s].
    engine : {"auto", "numpy", "numba"}
        "auto" runs :class:`~pitchbot.ball.aero.NathanAero` batches on the compiled path
        (:func:`rk4_batch_nathan_compiled`, ~4× faster) when Numba is installed, anything
        else on NumPy.

    Returns
    -------
    BatchCrossings
    """
    if engine not in ("auto", "numpy", "numba"):
        raise ValueError(f"engine must be 'auto', 'numpy' or 'numba', got {engine!r}")
    from pitchbot.ball.aero import NathanAero
    if engine == "numba" or (engine == "auto" and isinstance(prm.model, NathanAero) and numba_available()):
        return rk4_batch_nathan_compiled(np.asarray(p0, dtype=float), np.asarray(v0, dtype=float),
                                         np.asarray(omega, dtype=float), prm, planes=planes, dt=dt, t_max=t_max)
    p = np.array(p0, dtype=float)
    v = np.array(v0, dtype=float)
    w = np.asarray(omega, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or v.shape != p.shape or w.shape != p.shape:
        raise ValueError(f"p0, v0 and spin must all have shape (N, 3); got {p.shape}, {v.shape}, {w.shape}")
    if list(planes) != sorted(planes, reverse=True):
        raise ValueError(f"planes must be in decreasing y (the order the ball meets them), got {planes}")
    n, n_planes = p.shape[0], len(planes)
    out_t = np.full((n, n_planes), np.nan)
    out_p = np.full((n, n_planes, 3), np.nan)
    out_v = np.full((n, n_planes, 3), np.nan)
    status = np.zeros(n, dtype=np.int64)
    radius = np.broadcast_to(np.asarray(prm.radius, dtype=float), (n,))
    done = np.zeros(n, dtype=bool)
    next_plane = np.zeros(n, dtype=np.int64)
    plane_y = np.asarray(planes, dtype=float)
    t = 0.0
    a = acceleration(t, v, w, prm)
    h = dt
    while not done.all():
        if t >= t_max:
            status[~done] = STATUS_TIMEOUT
            break
        k1v = a
        k1p = v
        k2p = v + 0.5 * h * k1v
        k2v = acceleration(t + 0.5 * h, k2p, w, prm)
        k3p = v + 0.5 * h * k2v
        k3v = acceleration(t + 0.5 * h, k3p, w, prm)
        k4p = v + h * k3v
        k4v = acceleration(t + h, k4p, w, prm)
        p_new = p + (h / 6.0) * (k1p + 2 * k2p + 2 * k3p + k4p)
        v_new = v + (h / 6.0) * (k1v + 2 * k2v + 2 * k3v + k4v)
        a_new = acceleration(t + h, v_new, w, prm)
        # plane crossings inside this step (a pitch may cross several planes in one step)
        for _ in range(n_planes):
            idx = np.nonzero(~done & (next_plane < n_planes))[0]
            if idx.size == 0:
                break
            target = plane_y[next_plane[idx]]
            hit = p_new[idx, 1] <= target
            idx, target = idx[hit], target[hit]
            if idx.size == 0:
                break
            theta = _hermite_root(p[idx, 1], p_new[idx, 1], h * v[idx, 1], h * v_new[idx, 1], target)
            j = next_plane[idx]
            out_t[idx, j] = t + theta * h
            out_p[idx, j] = _hermite(p[idx], p_new[idx], h * v[idx], h * v_new[idx], theta)
            out_p[idx, j, 1] = target
            out_v[idx, j] = _hermite(v[idx], v_new[idx], h * a[idx], h * a_new[idx], theta)
            next_plane[idx] += 1
        finished = ~done & (next_plane >= n_planes)
        done |= finished
        grounded = ~done & (p_new[:, 2] <= radius)
        status[grounded] = STATUS_GROUND
        away = ~done & ~grounded & (v_new[:, 1] >= 0.0)
        status[away] = STATUS_AWAY
        done |= grounded | away
        p, v, a = p_new, v_new, a_new
        t += h
    return BatchCrossings(out_t, out_p, out_v, status)


# --------------------------------------------------------------------------------------------
# Compiled fast path for Nathan's model (same equations as aero_acceleration + rk4_batch;
# held against the NumPy path and the scalar DOP853 path in tests/test_flight.py).
_RPM_K = 1000.0 * 2.0 * np.pi / 60.0  # 1000 rpm in rad/s


def _nathan_acc_py(vx, vy, vz, wx, wy, wz, t, c):
    k, r, cd0, cds, cla, clb, clc, tau, windx, windy, windz, g = c
    ux, uy, uz = vx - windx, vy - windy, vz - windz
    speed = np.sqrt(ux * ux + uy * uy + uz * uz)
    inv = 1.0 / speed
    hx, hy, hz = ux * inv, uy * inv, uz * inv
    wp = wx * hx + wy * hy + wz * hz
    px, py, pz = wx - wp * hx, wy - wp * hy, wz - wp * hz
    w_perp = np.sqrt(px * px + py * py + pz * pz)
    w_eff = w_perp * np.exp(-t / tau)
    s = r * w_eff * inv
    cd = cd0 + cds * (w_eff / _RPM_K)
    cl = cla * s / (clb + clc * s)
    drag = k * cd * speed
    lift = k * cl * speed * speed / w_perp if w_perp > 0.0 else 0.0
    ax = -drag * ux + lift * (py * hz - pz * hy)
    ay = -drag * uy + lift * (pz * hx - px * hz)
    az = -drag * uz + lift * (px * hy - py * hx) - g
    return ax, ay, az


def _hroot_py(y0, y1, m0, m1, target):
    th = (target - y0) / (y1 - y0)
    th = min(max(th, 0.0), 1.0)
    for _ in range(6):
        t2, t3 = th * th, th * th * th
        f = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + th) * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * m1 - target
        df = (6 * t2 - 6 * th) * y0 + (3 * t2 - 4 * th + 1) * m0 + (-6 * t2 + 6 * th) * y1 + (3 * t2 - 2 * th) * m1
        th = min(max(th - f / df, 0.0), 1.0)
    return th


def _h_py(a0, a1, m0, m1, th):
    t2, t3 = th * th, th * th * th
    return (2 * t3 - 3 * t2 + 1) * a0 + (t3 - 2 * t2 + th) * m0 + (-2 * t3 + 3 * t2) * a1 + (t3 - t2) * m1


def _rk4_step_py(x, y, z, vx, vy, vz, ax, ay, az, wx, wy, wz, t, h, c):  # pragma: no cover - compiled by numba
    # one classical RK4 step of length h from (p, v) with a = _nathan_acc(v) at t given: the new p and v
    # (the batch and the dense kernels share it; no fastmath, so either gives the same bits)
    k2x, k2y, k2z = vx + 0.5 * h * ax, vy + 0.5 * h * ay, vz + 0.5 * h * az
    b2x, b2y, b2z = _nathan_acc(k2x, k2y, k2z, wx, wy, wz, t + 0.5 * h, c)
    k3x, k3y, k3z = vx + 0.5 * h * b2x, vy + 0.5 * h * b2y, vz + 0.5 * h * b2z
    b3x, b3y, b3z = _nathan_acc(k3x, k3y, k3z, wx, wy, wz, t + 0.5 * h, c)
    k4x, k4y, k4z = vx + h * b3x, vy + h * b3y, vz + h * b3z
    b4x, b4y, b4z = _nathan_acc(k4x, k4y, k4z, wx, wy, wz, t + h, c)
    return (x + (h / 6.0) * (vx + 2 * k2x + 2 * k3x + k4x),
            y + (h / 6.0) * (vy + 2 * k2y + 2 * k3y + k4y),
            z + (h / 6.0) * (vz + 2 * k2z + 2 * k3z + k4z),
            vx + (h / 6.0) * (ax + 2 * b2x + 2 * b3x + b4x),
            vy + (h / 6.0) * (ay + 2 * b2y + 2 * b3y + b4y),
            vz + (h / 6.0) * (az + 2 * b2z + 2 * b3z + b4z))


def _nathan_batch_py(p0, v0, w, k, r, cd0, cds, cla, clb, clc, tau, wind, g, planes, dt, t_max,
                     out_t, out_p, out_v, status):  # pragma: no cover - compiled by numba
    # calls the compiled _nathan_acc, _rk4_step, _hroot, _h and numba.prange, bound by _compiled_kernel()
    n = p0.shape[0]
    n_planes = planes.shape[0]
    for i in _prange(n):
        x, y, z = p0[i, 0], p0[i, 1], p0[i, 2]
        vx, vy, vz = v0[i, 0], v0[i, 1], v0[i, 2]
        wx, wy, wz = w[i, 0], w[i, 1], w[i, 2]
        c = (k[i], r[i], cd0[i], cds[i], cla[i], clb[i], clc[i], tau[i], wind[i, 0], wind[i, 1], wind[i, 2], g)
        t = 0.0
        h = dt
        ax, ay, az = _nathan_acc(vx, vy, vz, wx, wy, wz, t, c)
        j = 0
        st = STATUS_TIMEOUT
        while t < t_max:
            xn, yn, zn, vxn, vyn, vzn = _rk4_step(x, y, z, vx, vy, vz, ax, ay, az, wx, wy, wz, t, h, c)
            axn, ayn, azn = _nathan_acc(vxn, vyn, vzn, wx, wy, wz, t + h, c)
            while j < n_planes and yn <= planes[j]:
                th = _hroot(y, yn, h * vy, h * vyn, planes[j])
                out_t[i, j] = t + th * h
                out_p[i, j, 0] = _h(x, xn, h * vx, h * vxn, th)
                out_p[i, j, 1] = planes[j]
                out_p[i, j, 2] = _h(z, zn, h * vz, h * vzn, th)
                out_v[i, j, 0] = _h(vx, vxn, h * ax, h * axn, th)
                out_v[i, j, 1] = _h(vy, vyn, h * ay, h * ayn, th)
                out_v[i, j, 2] = _h(vz, vzn, h * az, h * azn, th)
                j += 1
            x, y, z, vx, vy, vz, ax, ay, az = xn, yn, zn, vxn, vyn, vzn, axn, ayn, azn
            t += h
            if j >= n_planes:
                st = STATUS_OK
                break
            if z <= c[1]:
                st = STATUS_GROUND
                break
            if vy >= 0.0:
                st = STATUS_AWAY
                break
        status[i] = st


def _nathan_rhs_py(t, s, w, c):  # pragma: no cover - compiled by numba
    # ds/dt of one pitch (state s (6,), spin w (3,), the kernel's constants c (12,)): the batch kernel's
    # _nathan_acc, bound by _compiled_kernel()
    ax, ay, az = _nathan_acc(s[3], s[4], s[5], w[0], w[1], w[2], t,
                             (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11]))
    out = np.empty(6)
    out[0], out[1], out[2], out[3], out[4], out[5] = s[3], s[4], s[5], ax, ay, az
    return out


def _nathan_dense_py(p0, v0, w, c, dt, t_max, out):  # pragma: no cover - compiled by numba
    # one pitch by the batch kernel's RK4 step (its _nathan_acc, bound by _compiled_kernel()), every step's
    # t, p, v, a written to a row of out (rows ≥ ⌈t_max/dt⌉ + 1, 10 columns) until the ball reaches the
    # ground (z ≤ r), turns away (vy ≥ 0) or t_max; returns the number of rows written
    x, y, z = p0[0], p0[1], p0[2]
    vx, vy, vz = v0[0], v0[1], v0[2]
    wx, wy, wz = w[0], w[1], w[2]
    t = 0.0
    ax, ay, az = _nathan_acc(vx, vy, vz, wx, wy, wz, t, c)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3], out[0, 4] = t, x, y, z, vx
    out[0, 5], out[0, 6], out[0, 7], out[0, 8], out[0, 9] = vy, vz, ax, ay, az
    m = 1
    while t < t_max and m < out.shape[0]:
        h = min(dt, t_max - t)
        x, y, z, vx, vy, vz = _rk4_step(x, y, z, vx, vy, vz, ax, ay, az, wx, wy, wz, t, h, c)
        t = t + h
        ax, ay, az = _nathan_acc(vx, vy, vz, wx, wy, wz, t, c)
        out[m, 0], out[m, 1], out[m, 2], out[m, 3], out[m, 4] = t, x, y, z, vx
        out[m, 5], out[m, 6], out[m, 7], out[m, 8], out[m, 9] = vy, vz, ax, ay, az
        m += 1
        if z <= c[1] or vy >= 0.0:
            break
    return m


def _quintic_py(th):  # pragma: no cover - compiled by numba
    # the quintic Hermite basis on [0, 1] (weights of p0, h·v0, h²·a0, h²·a1, h·v1, p1), its first and second θ-derivatives
    t2 = th * th
    t3, t4, t5 = t2 * th, t2 * t2, t2 * t2 * th
    w = (1 - 10 * t3 + 15 * t4 - 6 * t5, th - 6 * t3 + 8 * t4 - 3 * t5, 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5,
         0.5 * t3 - t4 + 0.5 * t5, -4 * t3 + 7 * t4 - 3 * t5, 10 * t3 - 15 * t4 + 6 * t5)
    d = (-30 * t2 + 60 * t3 - 30 * t4, 1 - 18 * t2 + 32 * t3 - 15 * t4, th - 4.5 * t2 + 6 * t3 - 2.5 * t4,
         1.5 * t2 - 4 * t3 + 2.5 * t4, -12 * t2 + 28 * t3 - 15 * t4, 30 * t2 - 60 * t3 + 30 * t4)
    dd = (-60 * th + 180 * t2 - 120 * t3, -36 * th + 96 * t2 - 60 * t3, 1 - 9 * th + 18 * t2 - 10 * t3,
          3 * th - 12 * t2 + 10 * t3, -24 * th + 84 * t2 - 60 * t3, 60 * th - 180 * t2 + 120 * t3)
    return w, d, dd


def _step_coefficients_py(rows, k, j):  # pragma: no cover - compiled by numba
    # the coefficients p0, h·v0, h²·a0, h²·a1, h·v1, p1 of component j (0–2) of the position in step k, and h
    h = rows[k + 1, 0] - rows[k, 0]
    return ((rows[k, 1 + j], h * rows[k, 4 + j], h * h * rows[k, 7 + j], h * h * rows[k + 1, 7 + j],
             h * rows[k + 1, 4 + j], rows[k + 1, 1 + j]), h)


def _dot6_py(a, b):  # pragma: no cover - compiled by numba
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


def _dense_at_py(rows, ts, out):  # pragma: no cover - compiled by numba
    # the dense state (6,) at each time of ts into out (len(ts), 6): the quintic Hermite of the position through
    # p, v, a at both ends of the step holding t (the first or last step outside the rows' span), its derivative
    m = rows.shape[0]
    for i in range(ts.shape[0]):
        t = ts[i]
        k = np.searchsorted(rows[:, 0], t, side="right") - 1
        k = min(max(k, 0), m - 2)
        h = rows[k + 1, 0] - rows[k, 0]
        w, d, _ = _quintic((t - rows[k, 0]) / h)
        for j in range(3):
            c, _ = _step_coefficients(rows, k, j)
            out[i, j] = _dot6(w, c)
            out[i, 3 + j] = _dot6(d, c) / h


def _step_root_py(rows, k, comp, target):  # pragma: no cover - compiled by numba
    # the time inside step k where component comp (0–2 position, 3–5 velocity) of the dense state equals
    # target: Newton's method in θ on the step's interpolant, kept inside its bracket by bisection
    c, h = _step_coefficients(rows, k, comp % 3)
    lo, hi = 0.0, 1.0
    g_lo = rows[k, 1 + comp] - target  # the state's columns: 1–3 p, 4–6 v
    g_hi = rows[k + 1, 1 + comp] - target
    th = g_lo / (g_lo - g_hi) if g_lo != g_hi else 0.5
    for _ in range(60):
        w, d, dd = _quintic(th)
        if comp < 3:  # the position and its θ-derivative
            g, dg = _dot6(w, c) - target, _dot6(d, c)
        else:  # the velocity (the position's time derivative) and its θ-derivative
            g, dg = _dot6(d, c) / h - target, _dot6(dd, c) / h
        if g == 0.0:
            break
        if (g < 0.0) == (g_lo < 0.0):
            lo, g_lo = th, g
        else:
            hi = th
        new = th - g / dg if dg != 0.0 else 0.5 * (lo + hi)
        if not (lo < new < hi):
            new = 0.5 * (lo + hi)
        done = abs(new - th) <= 1e-15
        th = new
        if done:
            break
    return rows[k, 0] + th * h


_RHS: Any = None  # the compiled one-pitch right-hand side, built with _KERNEL
_DENSE: Any = None  # the compiled one-pitch dense RK4 (_nathan_dense_py), built with _KERNEL
_DENSE_AT: Any = None  # its compiled dense evaluation and step root (_dense_at_py, _step_root_py)
_STEP_ROOT: Any = None
_KERNEL: Any = None  # the compiled batch kernel, built on first use (importing numba costs ~0.15 s)
#: Batches of at most this many pitches run the compiled kernel on one thread (:func:`threads_at_most`):
#: waking the parallel kernel's second thread on the busy cores can cost more than flying them (measured
#: on the 2 shared cores, load 3–5: 12–19 ms a launch at times, against 14 µs for 1 pitch, 0.14 ms for 12
#: and 0.8 ms for 64 on one thread; 1,000 pitches 26–40 ms parallel, 26–48 ms on one). Each pitch's
#: arithmetic is the same either way.
SERIAL_MAX = 256


@contextmanager
def threads_at_most(k: int) -> Iterator[None]:
    """Run the compiled parallel kernels called inside on at most ``k`` of Numba's threads
    (``numba.set_num_threads``, which is per calling thread), the previous number restored after.
    A no-op without Numba."""
    if not numba_available():
        yield
        return
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(k), before)))
    try:
        yield
    finally:
        numba.set_num_threads(before)
# the compiled helpers the kernel calls by global name, bound by _compiled_kernel()
_nathan_acc: Any = None
_rk4_step: Any = None
_quintic: Any = None
_step_coefficients: Any = None
_dot6: Any = None
_hroot: Any = None
_h: Any = None
_prange: Any = None


def numba_available() -> bool:
    """Whether the compiled Nathan path can run (Numba importable)."""
    import importlib.util

    return importlib.util.find_spec("numba") is not None


def _compiled_kernel() -> Any:
    """Compile (once; cached on disk by Numba) the Nathan-model batch kernel."""
    global _KERNEL, _RHS, _DENSE, _DENSE_AT, _STEP_ROOT, _nathan_acc, _rk4_step, _hroot, _h, _prange
    global _quintic, _step_coefficients, _dot6
    if _KERNEL is None:
        import numba

        _nathan_acc = numba.njit(cache=True)(_nathan_acc_py)
        _rk4_step = numba.njit(cache=True)(_rk4_step_py)
        _hroot = numba.njit(cache=True)(_hroot_py)
        _h = numba.njit(cache=True)(_h_py)
        _prange = numba.prange
        _RHS = numba.njit(cache=True)(_nathan_rhs_py)
        _DENSE = numba.njit(cache=True)(_nathan_dense_py)
        _quintic = numba.njit(cache=True)(_quintic_py)
        _step_coefficients = numba.njit(cache=True)(_step_coefficients_py)
        _dot6 = numba.njit(cache=True)(_dot6_py)
        _DENSE_AT = numba.njit(cache=True)(_dense_at_py)
        _STEP_ROOT = numba.njit(cache=True)(_step_root_py)
        _KERNEL = numba.njit(cache=True, parallel=True)(_nathan_batch_py)
    return _KERNEL


def nathan_rhs_compiled(omega: Array, prm: FlightParams) -> Any:
    """The right-hand side ``f(t, s) -> ds/dt`` (s = (p, v), shape (6,)) of one pitch with spin ``omega`` (3,),
    compiled (Numba), for :func:`integrate`: the batch kernel's own Nathan acceleration, the same
    equations as :func:`acceleration` (they agree to rounding, tests/test_flight.py). None
    when Numba is missing or the model is not exactly :class:`~pitchbot.ball.aero.NathanAero` (the
    NumPy right-hand side is used then)."""
    from pitchbot.ball.aero import NathanAero

    if type(prm.model) is not NathanAero or not numba_available():
        return None
    m = prm.model
    wind = np.broadcast_to(np.asarray(prm.wind, dtype=float), (3,))
    c = np.array([prm.k, prm.radius, m.cd0, m.cd_spin, m.cl_a, m.cl_b, m.cl_c, m.tau_spin, *wind, prm.g], dtype=float)
    w = np.ascontiguousarray(omega, dtype=float)
    _compiled_kernel()
    f = _RHS

    def rhs(t: float, s: Array) -> Array:
        return f(float(t), s, w, c)  # type: ignore[no-any-return]
    return rhs


def rk4_batch_nathan_compiled(p0: Array, v0: Array, omega: Array, prm: FlightParams, *,
                              planes: tuple[float, ...], dt: float = 1e-2, t_max: float = 5.0,
                              parallel: bool | None = None) -> BatchCrossings:
    """:func:`rk4_batch` for :class:`~pitchbot.ball.aero.NathanAero`, compiled with Numba (parallel over N).

    Same steps, same Hermite crossings; raises ``RuntimeError`` if Numba is not installed. ``parallel``:
    run on Numba's threads (True) or one thread (False); default by size, one thread up to
    :data:`SERIAL_MAX` pitches. Both give the same result (tests/test_flight.py).
    """
    if not numba_available():
        raise RuntimeError("numba is not installed; use engine='numpy' (or install numba)")
    from pitchbot.ball.aero import NathanAero
    if not isinstance(prm.model, NathanAero):
        raise TypeError("the compiled path implements NathanAero only")
    p0, v0, omega = (np.ascontiguousarray(a, dtype=float) for a in (p0, v0, omega))
    n = p0.shape[0]
    m = prm.model

    def col(x: Any) -> Array:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (n,)))

    out_t = np.full((n, len(planes)), np.nan)
    out_p = np.full((n, len(planes), 3), np.nan)
    out_v = np.full((n, len(planes), 3), np.nan)
    status = np.zeros(n, dtype=np.int64)
    wind = np.ascontiguousarray(np.broadcast_to(np.asarray(prm.wind, dtype=float), (n, 3)))
    kernel = _compiled_kernel()
    on_all = n > SERIAL_MAX if parallel is None else parallel
    with nullcontext() if on_all else threads_at_most(1):
        kernel(p0, v0, omega, col(prm.k), col(prm.radius), col(m.cd0), col(m.cd_spin), col(m.cl_a),
               col(m.cl_b), col(m.cl_c), col(m.tau_spin), wind, float(prm.g),
               np.asarray(planes, dtype=float), float(dt), float(t_max), out_t, out_p, out_v, status)
    return BatchCrossings(out_t, out_p, out_v, status)


# --------------------------------------------------------------------------------------------
# One pitch by compiled fixed-step RK4 with a dense output (integrate_rk4), held against DOP853
# (integrate) in tests/test_flight.py.
class HermiteSolution:
    """The dense output of :func:`integrate_rk4`: called like SciPy's ``OdeSolution``, ``sol(t)`` is the
    state (6,) at a scalar time or (6, ...) at an array of them.

    Inside step [t_k, t_k + h] the position is the quintic Hermite interpolant through p, v, a at both
    ends (error O(h⁶) on exact end values), the velocity its time derivative (O(h⁵)).

    Parameters
    ----------
    rows : ndarray, shape (M, 10)
        Per step end t [s], p [m], v [m/s], a [m/s²], in increasing t (M ≥ 2).
    """

    def __init__(self, rows: Array) -> None:
        self.rows = rows

    def __call__(self, t: ArrayLike) -> Array:
        ta = np.asarray(t, dtype=float)
        out = np.empty((ta.size, 6))
        _compiled_kernel()
        _DENSE_AT(self.rows, np.ascontiguousarray(ta.reshape(-1)), out)
        return out.T.reshape((6, *ta.shape))


@dataclass(frozen=True, eq=False)  # holds arrays
class DenseFlight:
    """Result of :func:`integrate_rk4`, with the fields of SciPy's ``OdeResult`` that :func:`pitchbot.ball.flight.fly` reads.

    Attributes
    ----------
    t : ndarray, shape (M,)
        Step ends [s], the last one the terminal event's time.
    sol : HermiteSolution
    t_events : list of ndarray
        Per event (the planes, then the ground and the reversal, as :func:`integrate`) its time [s] (0 or 1 of them).
    y_events : list of ndarray
        The state (k, 6) at those times.
    status : int
        1 a terminal event ended the flight, 0 it reached ``t_max``.
    message : str
    """

    t: Array
    sol: HermiteSolution
    t_events: list[Array]
    y_events: list[Array]
    status: int
    message: str


def integrate_rk4(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, prm: FlightParams, *,
                  planes: tuple[float, ...], dt: float = 2e-3, t_max: float = 10.0) -> DenseFlight:
    """:func:`integrate` by compiled fixed-step RK4 (Nathan's model, Numba): the same events, a dense output.

    Parameters
    ----------
    p0, v0, omega : array_like, shape (3,)
        Release position [m], velocity [m/s], spin [rad/s].
    prm : FlightParams
        Scalar parameters; ``prm.model`` exactly :class:`~pitchbot.ball.aero.NathanAero`.
    planes : tuple of float
        y values [m] whose crossings (moving toward −y) are events 0..P−1; then the ground z = r and the
        reversal vy = 0, both terminal.
    dt : float
        Step [s]. At the default 2 ms the plate location is within 1e-6 in of DOP853 at rtol 1e-12
        (tests/test_flight.py).
    t_max : float
        [s].

    Returns
    -------
    DenseFlight

    Raises
    ------
    RuntimeError
        Numba is not installed.
    TypeError
        The model is not Nathan's.
    """
    if not numba_available():
        raise RuntimeError("numba is not installed; use integrate() (DOP853)")
    from pitchbot.ball.aero import NathanAero

    if type(prm.model) is not NathanAero:
        raise TypeError("the compiled one-pitch path implements NathanAero only; use integrate() (DOP853)")
    m = prm.model
    wind = np.broadcast_to(np.asarray(prm.wind, dtype=float), (3,))
    c = (float(prm.k), float(prm.radius), float(m.cd0), float(m.cd_spin), float(m.cl_a), float(m.cl_b),
         float(m.cl_c), float(m.tau_spin), float(wind[0]), float(wind[1]), float(wind[2]), float(prm.g))
    _compiled_kernel()
    out = np.empty((int(np.ceil(t_max / dt)) + 2, 10))
    n_rows = _DENSE(np.asarray(p0, dtype=float), np.asarray(v0, dtype=float), np.asarray(omega, dtype=float), c,
                    float(dt), float(t_max), out)
    rows = out[:n_rows].copy()
    sol = HermiteSolution(rows)
    last = n_rows - 2  # the last step
    t_end, status, message = float(rows[-1, 0]), 0, "the end of the time span was reached"
    # the terminal events inside the last step (the kernel stops on the first step ending past one); the earlier wins
    ends = []
    if rows[-1, 3] <= prm.radius:
        ends.append((_STEP_ROOT(rows, last, 2, float(prm.radius)), len(planes)))
    if rows[-1, 5] >= 0.0:
        ends.append((_STEP_ROOT(rows, last, 4, 0.0), len(planes) + 1))
    t_ev: list[Array] = [np.empty(0) for _ in range(len(planes) + 2)]
    if ends:
        t_end, which = min(ends)
        t_ev[which] = np.array([t_end])
        status, message = 1, "a termination event occurred"
    y = rows[:, 2]
    for i, plane in enumerate(planes):  # y falls while vy < 0: the first step ending at or below the plane
        k = int(np.argmax(y[1:] <= plane))
        if y[k + 1] <= plane < y[k]:
            tc = float(_STEP_ROOT(rows, k, 1, float(plane)))
            if tc <= t_end:
                t_ev[i] = np.array([tc])
    y_ev = [sol(te).T if len(te) else np.empty((0, 6)) for te in t_ev]
    t_steps = rows[:, 0].copy()
    t_steps[-1] = t_end  # the flight ends at its terminal event, inside the last step
    return DenseFlight(t=t_steps, sol=sol, t_events=t_ev, y_events=y_ev, status=status, message=message)
