"""The pitched ball's flight: :func:`fly` one pitch, :func:`fly_batch` many.

Statcast frame, SI units: origin at the rear point of home plate on the ground, +x to
the catcher's right, +y toward the pitcher, +z up (a pitch has vy < 0); positions in m,
velocities in m/s, spin ω in rad/s (right-hand rule: pure backspin on a pitch is ω along
−x). Physics: Nathan's model (:mod:`pitchbot.ball.aero`), gravity g = 9.80665 m/s².

Events (found by root-finding on the dense output, not by stepping over them): the front
of the plate y = 17 in (where ``plate_x``, ``plate_z`` are read), mid-plate y = 8.5 in
(the ABS plane), the rear point y = 0 and the ground z = r.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.ball import flight_kernels as core
from pitchbot.ball.aero import NathanAero, stack_models
from pitchbot.ball.ball import Ball
from pitchbot.ball.environment import Environment
from pitchbot.field.geometry import PLATE_FRONT_Y, PLATE_MID_Y, PLATE_REAR_Y
from pitchbot.units import FT, G0, MPH

__all__ = ["BatchFlight", "Crossing", "Flight", "FlightError", "flight_params", "fly", "fly_batch"]

Array = NDArray[np.float64]
PLANES = (PLATE_FRONT_Y, PLATE_MID_Y, PLATE_REAR_Y)


class FlightError(ValueError):
    """The pitch cannot do what was asked (never reaches the plate, bad input)."""


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class Crossing:
    """The ball at an event.

    Attributes
    ----------
    t : float
        Time since release [s].
    position : ndarray, shape (3,)
        [m].
    velocity : ndarray, shape (3,)
        [m/s].
    """

    t: float
    position: Array
    velocity: Array


def flight_params(ball: Ball | Sequence[Ball], env: Environment | Sequence[Environment],
                  n: int | None = None) -> core.FlightParams:
    """:class:`~pitchbot.ball.flight_kernels.FlightParams` from a ball and an environment (or N of each).

    K = ρ·A/(2m) with ρ from :attr:`Environment.air_density`.
    """
    balls = [ball] if isinstance(ball, Ball) else list(ball)
    envs = [env] if isinstance(env, Environment) else list(env)
    for name, items in (("ball", balls), ("env", envs)):
        if n is not None and len(items) not in (1, n):
            raise FlightError(f"{name}: give one or {n} (one per pitch), got {len(items)}")
    if len(balls) == 1 and len(envs) == 1:
        b, e = balls[0], envs[0]
        rho = e.air_density
        return core.FlightParams(model=b.aero, k=rho * b.area / (2.0 * b.mass), radius=b.radius,
                                 nu=e.kinematic_viscosity, wind=e.wind_vector, g=G0)
    m = n or max(len(balls), len(envs))
    balls = balls * m if len(balls) == 1 else balls
    envs = envs * m if len(envs) == 1 else envs
    rho_n = np.array([e.air_density for e in envs])
    area = np.array([b.area for b in balls])
    mass = np.array([b.mass for b in balls])
    try:
        model = stack_models([b.aero for b in balls])
    except ValueError as exc:
        raise FlightError(str(exc)) from None
    return core.FlightParams(model=model, k=rho_n * area / (2.0 * mass), radius=np.array([b.radius for b in balls]),
                             nu=np.array([e.kinematic_viscosity for e in envs]),
                             wind=np.array([e.wind for e in envs]), g=G0)


def _vec3(name: str, x: ArrayLike) -> Array:
    a = np.asarray(x, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise FlightError(f"{name} must be 3 finite numbers (x, y, z) in SI units, got {x!r}")
    return a


def _check_release(p0: Array, v0: Array, radius: Any) -> None:
    """Shared checks for one or many pitches (arrays (..., 3))."""
    if np.any(p0[..., 1] <= PLATE_FRONT_Y):
        raise FlightError(f"release y must be in front of the plate (> {PLATE_FRONT_Y:.4f} m = 17 in); "
                          f"got {np.min(p0[..., 1]):.4f} m")
    if np.any(v0[..., 1] >= 0.0):
        raise FlightError("the pitch is thrown away from the plate (vy ≥ 0); in the Statcast frame a pitch "
                          "has vy < 0 (+y points from the plate to the pitcher)")
    if np.any(p0[..., 2] <= radius):
        raise FlightError(f"release height must be above the ground by more than the ball radius; "
                          f"got z = {np.min(p0[..., 2]):.4f} m")


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class Flight:
    """One simulated pitch: dense trajectory plus events.

    Attributes
    ----------
    p0, v0, spin : ndarray, shape (3,)
        Release position [m], velocity [m/s], spin vector [rad/s].
    ball : Ball
    env : Environment
    front, mid, rear : Crossing or None
        Front of the plate (always present), mid-plate and rear point (None if the ball
        lands in between).
    ground : Crossing or None
        Where the ball reaches z = r (None if not within ``t_max``).
    """

    p0: Array
    v0: Array
    spin: Array
    ball: Ball
    env: Environment
    front: Crossing
    mid: Crossing | None
    rear: Crossing | None
    ground: Crossing | None
    _sol: Any = field(repr=False, compare=False)
    t_end: float = 0.0

    # -- dense output ---------------------------------------------------------------
    def state(self, t: ArrayLike) -> Array:
        """State (x, y, z, vx, vy, vz) at times ``t`` [s], shape (..., 6)."""
        t = np.asarray(t, dtype=float)
        if np.any(t < 0.0) or np.any(t > self.t_end + 1e-12):
            raise FlightError(f"times must be within the flight, 0–{self.t_end:.4f} s")
        return np.moveaxis(self._sol(t), 0, -1)

    def position(self, t: ArrayLike) -> Array:
        """Position [m] at times ``t``, shape (..., 3)."""
        return self.state(t)[..., :3]

    def velocity(self, t: ArrayLike) -> Array:
        """Velocity [m/s] at times ``t``, shape (..., 3)."""
        return self.state(t)[..., 3:]

    def at_y(self, y: float) -> Crossing:
        """Where the ball crosses the plane y [m] (root of the dense output by Brent's method)."""
        y_end = float(self._sol(self.t_end)[1])
        if not (y_end <= y <= self.p0[1]):
            raise FlightError(f"the flight spans y = {y_end:.3f}–{self.p0[1]:.3f} m; {y} m is outside it")
        if y == self.p0[1]:
            return Crossing(0.0, self.p0.copy(), self.v0.copy())
        from scipy.optimize import brentq  # scipy.optimize is slow to import; only needed here
        tc = brentq(lambda t: self._sol(t)[1] - y, 0.0, self.t_end, xtol=1e-15, rtol=1e-15)
        s = self._sol(tc)
        return Crossing(float(tc), s[:3], s[3:])

    # -- analyst quantities ------------------------------------------------------------
    @property
    def plate_x(self) -> float:
        """x at the front of the plate [m]."""
        return float(self.front.position[0])

    @property
    def plate_z(self) -> float:
        """z at the front of the plate [m]."""
        return float(self.front.position[2])

    @property
    def flight_time(self) -> float:
        """Release to the front of the plate [s]."""
        return self.front.t

    @property
    def release_speed(self) -> float:
        """|v0| [m/s]."""
        return float(np.linalg.norm(self.v0))

    @property
    def plate_speed(self) -> float:
        """Speed at the front of the plate [m/s]."""
        return float(np.linalg.norm(self.front.velocity))

    def summary(self, batter: Any = None, *, rule: Literal["rulebook", "abs"] = "rulebook") -> dict[str, Any]:
        """Statcast columns in Savant's units (:func:`pitchbot.ball.statcast.statcast_columns`).

        With a :class:`pitchbot.field.batter.Batter`, adds ``sz_top``, ``sz_bot`` (ft), ``zone``
        and ``type`` ("S" or "B" by ``rule``: "rulebook" or "abs"; :func:`pitchbot.ball.statcast.summary`).
        """
        from pitchbot.ball.statcast import summary

        return summary(self, batter, rule=rule)


def fly(p0: ArrayLike, v0: ArrayLike, spin: ArrayLike, *, ball: Ball | None = None,
        env: Environment | None = None, rtol: float = 1e-10, atol: float = 1e-11,
        t_max: float = 10.0, method: Literal["dop853", "rk4", "auto"] = "dop853", dt: float = 2e-3) -> Flight:
    """Fly one pitch from release to the ground.

    Parameters
    ----------
    p0 : array_like, shape (3,)
        Release position [m], Statcast frame (y ≈ 16.8 m for 55 ft).
    v0 : array_like, shape (3,)
        Release velocity [m/s] (vy < 0).
    spin : array_like, shape (3,)
        Spin vector ω [rad/s] (:func:`pitchbot.ball.statcast.spin_vector` builds it from rpm and
        Savant's spin axis).
    ball : Ball, optional
        Default :meth:`Ball.default`.
    env : Environment, optional
        Default :meth:`Environment.standard`.
    rtol, atol : float
        DOP853 tolerances; the defaults put the plate location within ~1e-7 in of rtol 1e-13.
    t_max : float
        Give up after this flight time [s].
    method : {"dop853", "rk4", "auto"}
        "dop853" (default): SciPy's DOP853, the reference (:func:`pitchbot.ball.flight_kernels.integrate`).
        "rk4": compiled fixed-step RK4 with a quintic Hermite dense output
        (:func:`pitchbot.ball.flight_kernels.integrate_rk4`; Nathan's model and Numba only), about 30×
        faster; at the default ``dt`` within 1e-6 in of DOP853 at the plate (tests/test_flight.py).
        "auto": "rk4" when it can run (Numba installed, the ball's model exactly
        :class:`~pitchbot.ball.aero.NathanAero`), else "dop853".
    dt : float
        The "rk4" step [s], in (0, 0.01].

    Returns
    -------
    Flight

    Raises
    ------
    FlightError
        Bad input, or the ball never reaches the front of the plate (says why: too slow,
        hits the ground first, thrown away from the plate, blown back by wind).

    Examples
    --------
    A 90 mph fastball with 2200 rpm of pure backspin from 6 ft high, 55 ft out:

    >>> import numpy as np
    >>> from pitchbot.units import FT, MPH, RPM
    >>> f = fly([0.0, 55 * FT, 6 * FT], [0.0, -90 * MPH, 0.0], [-2200 * RPM, 0.0, 0.0])
    >>> round(f.flight_time, 3), round(f.plate_speed / f.release_speed, 3)
    (0.428, 0.903)
    """
    ball = ball or Ball.default()
    env = env or Environment.standard()
    p0, v0, spin = _vec3("p0", p0), _vec3("v0", v0), _vec3("spin", spin)
    _check_release(p0, v0, ball.radius)
    prm = flight_params(ball, env)
    if method not in ("dop853", "rk4", "auto"):
        raise FlightError(f"method must be 'dop853', 'rk4' or 'auto', got {method!r}")
    compiled = type(prm.model) is NathanAero and core.numba_available()
    if method == "rk4" and not compiled:
        raise FlightError("method='rk4' needs Numba and a ball with NathanAero exactly; use method='dop853' or 'auto'")
    res: Any
    if method == "dop853" or not compiled:
        res = core.integrate(p0, v0, spin, prm, planes=PLANES, rtol=rtol, atol=atol, t_max=t_max)
    else:
        if not (0.0 < dt <= 0.01):
            raise FlightError(f"dt must be in (0, 0.01] s for the rk4 flight, got {dt!r}")
        res = core.integrate_rk4(p0, v0, spin, prm, planes=PLANES, dt=dt, t_max=t_max)
    if res.status == -1:
        raise FlightError(f"integration failed: {res.message}")

    def crossing(i: int) -> Crossing | None:
        if len(res.t_events[i]) == 0:
            return None
        s = res.y_events[i][0]
        return Crossing(float(res.t_events[i][0]), s[:3].copy(), s[3:].copy())

    front, mid, rear, ground, reversal = (crossing(i) for i in range(5))
    if front is None:
        if ground is not None:
            raise FlightError(f"the ball hits the ground at y = {ground.position[1] / FT:.1f} ft "
                              f"({ground.t:.2f} s) before reaching the plate: throw faster or higher")
        if reversal is not None:
            raise FlightError(f"the ball stops moving toward the plate at y = {reversal.position[1] / FT:.1f} ft "
                              "(wind or spin turned it back)")
        raise FlightError(f"the ball has not reached the plate after {t_max} s: too slow "
                          f"({np.linalg.norm(v0) / MPH:.1f} mph)")
    return Flight(p0=p0, v0=v0, spin=spin, ball=ball, env=env, front=front, mid=mid, rear=rear,
                  ground=ground, _sol=res.sol, t_end=float(res.t[-1]))


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class BatchFlight:
    """Plate crossings of N pitches (:func:`fly_batch`).

    Attributes
    ----------
    t : ndarray, shape (N, 3)
        Times [s] at the front, mid-plate and rear planes (NaN if not reached).
    position, velocity : ndarray, shape (N, 3, 3)
        State at those planes [m], [m/s].
    status : ndarray of int, shape (N,)
        0 ok, 1 hit the ground first, 2 too slow (t_max), 3 turned away.
    track : ndarray, shape (N, n, 3), or None
        Ball-centre positions [m] on ``n`` planes spanning the plate, from y = 17 in + r + 1 cm
        down to y = −r − 1 cm (spacing < 5 cm for n ≥ 12), when ``fly_batch(track=n)``: the
        sampled track :func:`pitchbot.field.zone.is_strike` takes for the rulebook zone.
    """

    t: Array
    position: Array
    velocity: Array
    status: NDArray[np.int64]
    track: Array | None = None

    @property
    def plate_x(self) -> Array:
        """x at the front of the plate [m], shape (N,)."""
        return self.position[:, 0, 0]

    @property
    def plate_z(self) -> Array:
        """z at the front of the plate [m], shape (N,)."""
        return self.position[:, 0, 2]

    @property
    def flight_time(self) -> Array:
        """Release to front of plate [s], shape (N,)."""
        return self.t[:, 0]

    @property
    def reached(self) -> NDArray[np.bool_]:
        """Pitches that reached the front of the plate."""
        return np.isfinite(self.t[:, 0])


_REASONS = {core.STATUS_GROUND: "hit the ground before the plate", core.STATUS_TIMEOUT: "too slow (t_max)",
            core.STATUS_AWAY: "turned away from the plate"}


def fly_batch(p0: ArrayLike, v0: ArrayLike, spin: ArrayLike, *,
              ball: Ball | Sequence[Ball] | None = None,
              env: Environment | Sequence[Environment] | None = None,
              dt: float = 1e-2, t_max: float = 5.0, on_miss: str = "raise",
              engine: str = "auto", track: int = 0) -> BatchFlight:
    """Fly N pitches at once (vectorised fixed-step RK4; Monte Carlo's path).

    Parameters
    ----------
    p0, v0, spin : array_like, shape (N, 3)
        Release positions [m], velocities [m/s], spin vectors [rad/s].
    ball, env : one, or a sequence of N
        Default official ball, standard conditions. Balls in one batch share an aero model class.
    dt : float
        RK4 step [s], at most 0.05. The flight is so smooth that the default 10 ms keeps the plate
        location within ~1e-7 in of the scalar path (60–100 mph, any spin; 40 ms: ~1e-6 in).
    t_max : float
        [s].
    on_miss : {"raise", "nan"}
        What to do if some pitch does not reach the front of the plate: raise
        :class:`FlightError` naming how many and why, or return NaN for them (``status`` says why).
    engine : {"auto", "numpy", "numba"}
        "auto": Nathan-model batches run compiled (Numba, parallel) when Numba is installed,
        everything else vectorised in NumPy (:func:`pitchbot.ball.flight_kernels.rk4_batch`).
    track : int
        If > 0, also record the ball centre on this many planes through the plate region
        (:attr:`BatchFlight.track`); 0 (default) records only the three plate planes.

    Returns
    -------
    BatchFlight

    Examples
    --------
    >>> import numpy as np
    >>> from pitchbot.units import FT, MPH, RPM
    >>> n = 4
    >>> p0 = np.tile([0.0, 55 * FT, 6 * FT], (n, 1))
    >>> v0 = np.tile([0.0, -90 * MPH, 0.0], (n, 1)); v0[:, 0] = np.linspace(-1, 1, n)
    >>> w = np.tile([-2200 * RPM, 0.0, 0.0], (n, 1))
    >>> bf = fly_batch(p0, v0, w)
    >>> bf.plate_x.shape, bool(np.all(np.diff(bf.plate_x) > 0))
    ((4,), True)
    """
    if on_miss not in ("raise", "nan"):
        raise FlightError(f"on_miss must be 'raise' or 'nan', got {on_miss!r}")
    if not (0.0 < dt <= 0.05):
        raise FlightError(f"dt must be in (0, 0.05] s for plate accuracy; got {dt}")
    p = np.asarray(p0, dtype=float)
    v = np.asarray(v0, dtype=float)
    w = np.asarray(spin, dtype=float)
    for name, a in (("p0", p), ("v0", v), ("spin", w)):
        if a.ndim != 2 or a.shape[1] != 3:
            raise FlightError(f"{name} must have shape (N, 3), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise FlightError(f"{name} contains NaN or infinity")
    if not (p.shape == v.shape == w.shape):
        raise FlightError(f"p0, v0 and spin must have the same shape, got {p.shape}, {v.shape}, {w.shape}")
    n = p.shape[0]
    prm = flight_params(ball if ball is not None else Ball.default(),
                        env if env is not None else Environment.standard(), n)
    _check_release(p, v, np.asarray(prm.radius))
    if not isinstance(track, int) or track < 0 or track == 1:
        raise FlightError(f"track must be 0 (off) or a number of planes ≥ 2, got {track!r}")
    r_max = float(np.max(prm.radius))
    track_y = tuple(np.linspace(PLATE_FRONT_Y + r_max + 0.01, -r_max - 0.01, track)) if track else ()
    planes = tuple(sorted(set(PLANES) | set(track_y), reverse=True))
    try:
        res = core.rk4_batch(p, v, w, prm, planes=planes, dt=dt, t_max=t_max, engine=engine)
    except (ValueError, TypeError, RuntimeError) as exc:
        raise FlightError(str(exc)) from None
    main = [planes.index(y) for y in PLANES]
    track_pos = res.position[:, [planes.index(y) for y in track_y], :] if track else None
    missed = ~np.isfinite(res.t[:, main[0]])
    if on_miss == "raise" and missed.any():
        first = int(np.argmax(missed))
        counts = {_REASONS[s]: int(np.sum(res.status[missed] == s)) for s in np.unique(res.status[missed])}
        raise FlightError(f"{int(missed.sum())} of {n} pitches never reach the plate ({counts}); first is "
                          f"pitch {first}. Pass on_miss='nan' to get NaN for them instead")
    status = res.status.copy()
    # a pitch that crossed the three plate planes is OK even if it lands before the last track plane
    status[(status == core.STATUS_GROUND) & np.all(np.isfinite(res.t[:, main]), axis=1)] = core.STATUS_OK
    return BatchFlight(res.t[:, main], res.position[:, main], res.velocity[:, main], status, track_pos)

