"""The throwing motion as an optimal-control problem (direct transcription, CasADi + IPOPT).

Two phases share the release knot: wind-up (rest → release, ball on the tip) and
follow-through (release → rest, ball gone). Each phase has N intervals of equal length
h = T/N with T free. The state at a knot is (q, q̇, q̈) and the control is the jerk, constant
over an interval, so the kinematics integrate *exactly*:

    q⁺ = q + q̇h + q̈h²/2 + jh³/6,   q̇⁺ = q̇ + q̈h + jh²/2,   q̈⁺ = q̈ + jh.

Joint torques at each knot come from the verified closed-form inverse dynamics
(:func:`pitchbot.arm.dynamics.inverse_dynamics_expression`, the same expressions as the
batched model; friction with a smooth sign), so there is no dynamics-integration error in
the plan at all; the planner then re-checks the exact piecewise-cubic motion on a 1 kHz grid
with the exact friction and efficiency model. Constraints: joint position, velocity and
acceleration limits; the elbow and the tip at least ``ground_clearance`` above the mound
surface under the base; |τ| ≤ (1 − margin)·k_r·η·τ_peak,motor (the driving bound — back-driven
torques need less, so this is conservative); for a joint whose design names its motor and
drive, also the motor's voltage limit at its speed k_r·q̇ for the torque τ/(k_r·η·(1 − margin)),
:func:`pitchbot.arm.drives.voltage_usage` ≤ 1 — with the rectangle this is
|τ_m| ≤ (1 − margin)·(peak curve at k_r·q̇), in the quadrant the signs of τ and q̇ select
(more current means more voltage in both quadrants below the no-load speed, so the driving
bound's larger torque is conservative here too); rest at both ends; the release state fixed.

Cost: the integral of the squared torque normalised by its limit (minimum effort; holding a
pose against gravity costs too, so the motion does not dawdle), plus the squared plate
sensitivity to release timing [(in/ms)²] with a stated weight, plus a small jerk penalty
that keeps the motion smooth. This is the formulation of e.g. the throwing-robot literature
(minimum effort with margins); CasADi/IPOPT is the usual tool for it in Python (REFERENCE.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: δ of the smooth saturation knee in the envelope constraint, as a fraction of each motor's
#: knee torque (:func:`pitchbot.arm.drives.voltage_usage`): the planned current is at most
#: 1 % of the knee torque's worth of current high (conservative), and the NLP stays smooth.
ENVELOPE_SMOOTHING = 0.02


@dataclass(frozen=True)
class MotionSolution:
    """A solved throwing motion.

    Attributes
    ----------
    breaks : ndarray, shape (N0 + N1 + 1,)
        Knot times [s]; the release is at ``breaks[n_windup]``.
    coefficients : ndarray, shape (N0 + N1, 6, 3)
        Piecewise-polynomial coefficients (cubic: c4 = c5 = 0) for
        :class:`pitchbot.planning.trajectory.PiecewiseQuintic`.
    n_windup : int
        Number of wind-up intervals.
    durations : ndarray, shape (2,)
        Wind-up and follow-through durations [s].
    ddq_release : ndarray, shape (3,)
        Joint accelerations at release [rad/s²].
    success : bool
        Whether IPOPT converged to a feasible point.
    status : str
        IPOPT's return status.
    guess : ndarray
        The solution vector and its multipliers (to warm-start a neighbouring problem).
    """

    breaks: FloatArray
    coefficients: FloatArray
    n_windup: int
    durations: FloatArray
    ddq_release: FloatArray
    success: bool
    status: str
    guess: FloatArray


def _smooth_sign(x: Any, eps: float = 1e-2) -> Any:
    import casadi as ca

    return ca.tanh(x / eps)


def interruptible(solver: Any, **kwargs: Any) -> Any:
    """``solver(**kwargs)``, with Ctrl-C honoured.

    CasADi catches the KeyboardInterrupt raised inside IPOPT's callbacks, stops the solve (status
    ``NonIpopt_Exception_Thrown``) and returns as if the solve had merely failed, so the planner
    would try the next release. A SIGINT handler notes the interrupt (and still raises, to stop
    IPOPT at once); after the solve the interrupt is raised again here.
    """
    import signal
    import threading

    if (threading.current_thread() is not threading.main_thread()  # handlers live in the main thread only
            or signal.getsignal(signal.SIGINT) is signal.SIG_IGN):
        return solver(**kwargs)
    interrupted = []

    def note(signum: int, frame: Any) -> None:
        interrupted.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, note)
    try:
        res = solver(**kwargs)
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupted:
        raise KeyboardInterrupt
    return res


class ThrowOCP:
    """The transcribed problem for one arm and one release state (built once, solved many times).

    Parameters
    ----------
    arm : pitchbot.Arm
    q_release, dq_release : array_like, shape (3,)
        The release state [rad, rad/s].
    timing_rows : (A, b)
        Plate movement per second of release delay = A·q̈_r + b [m/s], A (2, 3), b (2,).
    margin, position_margin, timing_weight, min_duration, max_duration :
        As in :class:`pitchbot.planning.planner.PlanOptions`.
    intervals : (int, int)
        Intervals in the wind-up and the follow-through.
    ground_clearance : float
        Least height of the elbow and the tip above the mound surface under the base [m].
    """

    def __init__(self, arm: Any, *, margin: float, position_margin: float, timing_weight: float,
                 min_duration: float, max_duration: float, intervals: tuple[int, int] = (40, 30),
                 ground_clearance: float = 0.1) -> None:
        import casadi as ca

        from pitchbot.arm import drives
        from pitchbot.arm.dynamics import inverse_dynamics_expression

        self.arm = arm
        self.n0, self.n1 = intervals
        n_knots = self.n0 + self.n1 + 1
        self.nx = 9 * n_knots
        self.nu = 3 * (self.n0 + self.n1)
        X = ca.SX.sym("X", 9, n_knots)
        U = ca.SX.sym("U", 3, self.n0 + self.n1)
        T = ca.SX.sym("T", 2)
        P = ca.SX.sym("P", 2 * 3 + 3)  # timing rows A (2×3, row-major), b (2,) and a spare for the release index
        self.jerk_scale = 1e4  # rad/s³: keeps the decision variables O(1) for IPOPT
        lim = (1.0 - margin) * np.asarray(arm.gear_ratio) * np.asarray(arm.efficiency) * np.asarray(
            arm.torque_peak_motor)
        self.tau_limit = lim
        visc = [np.asarray(arm.params().viscous), np.asarray(arm.params(with_ball=False).viscous)]
        coul = [np.asarray(arm.params().coulomb), np.asarray(arm.params(with_ball=False).coulomb)]
        params = [arm.params(with_ball=True), arm.params(with_ball=False)]
        # joints whose parts give a torque–speed envelope; the others keep the rectangle alone
        envelope = [(j, m.drive_train) for j, m in enumerate(arm.motors) if m.drive_train is not None]

        self_lo = np.asarray(arm.q_min) + position_margin
        self_hi = np.asarray(arm.q_max) - position_margin
        self_dq = (1.0 - margin) * np.asarray(arm.dq_max)
        g: list[Any] = []
        lbg: list[float] = []
        ubg: list[float] = []
        effort = 0
        jerk: Any = 0  # a CasADi SX sum
        k = 0
        for phase, n in enumerate((self.n0, self.n1)):
            h = T[phase] / n
            for _ in range(n):
                x, xn, u = X[:, k], X[:, k + 1], U[:, k] * self.jerk_scale
                q, dq, ddq = x[0:3], x[3:6], x[6:9]
                pred = ca.vertcat(q + dq * h + ddq * h**2 / 2 + u * h**3 / 6, dq + ddq * h + u * h**2 / 2, ddq + u * h)
                g.append(xn - pred)
                lbg += [0.0] * 9
                ubg += [0.0] * 9
                # mid-interval position and speed: the cubic can overshoot between knots
                g.append(ca.vertcat(q + dq * h / 2 + ddq * h**2 / 8 + u * h**3 / 48,
                                    dq + ddq * h / 2 + u * h**2 / 8))
                lbg += [*self_lo, *(-self_dq)]
                ubg += [*self_hi, *self_dq]
                jerk += h * ca.sumsqr(U[:, k])
                k += 1
            # torque at every knot of the phase (its start knot belongs to it too: the release
            # knot is checked with the ball in the wind-up and without it in the follow-through)
            first = 0 if phase == 0 else self.n0
            for kk in range(first, first + n + 1):
                q, dq, ddq = X[0:3, kk], X[3:6, kk], X[6:9, kk]
                tau = ca.vertcat(*cast(list[Any], inverse_dynamics_expression(params[phase], [q[0], q[1], q[2]],
                                                              [dq[0], dq[1], dq[2]], [ddq[0], ddq[1], ddq[2]],
                                                              sin=ca.sin, cos=ca.cos)))
                tau = tau + visc[phase] * dq + coul[phase] * _smooth_sign(dq)
                r = tau / lim
                g.append(r)
                lbg += [-1.0] * 3
                ubg += [1.0] * 3
                for j, train in envelope:
                    # the voltage limit at this motor speed for the torque scaled by the margin
                    t_m = tau[j] / (arm.gear_ratio[j] * arm.efficiency[j] * (1.0 - margin))
                    g.append(drives.voltage_usage(train.motor, train.drive, t_m, arm.gear_ratio[j] * dq[j],
                                                  smooth=ENVELOPE_SMOOTHING * train.motor.kt * train.motor.knee,
                                                  sqrt=ca.sqrt))
                    lbg.append(-ca.inf)
                    ubg.append(1.0)
                weight = 0.5 if kk in (first, first + n) else 1.0  # trapezoid
                effort += weight * (T[phase] / n) * ca.sumsqr(r)
        # the elbow and the tip stay ground_clearance above the mound surface under the base
        floor = -arm.base.height + ground_clearance
        self._ground_rows = np.arange(len(lbg), len(lbg) + 2 * n_knots)
        for kk in range(n_knots):
            elbow = arm.a2 * ca.sin(X[1, kk])
            g.append(ca.vertcat(elbow, elbow + arm.a3 * ca.sin(X[1, kk] + X[2, kk])))
            lbg += [floor, floor]
            ubg += [ca.inf, ca.inf]
        A = ca.reshape(P[0:6], 3, 2).T
        b = P[6:8]
        timing = (ca.mtimes(A, X[6:9, self.n0]) + b) / (0.0254 * 1000.0)  # in/ms
        cost = effort + timing_weight * ca.sumsqr(timing) + 1e-4 * jerk
        w = ca.vertcat(ca.reshape(X, -1, 1), ca.reshape(U, -1, 1), T)
        self._g_bounds = (np.array(lbg), np.array(ubg))
        nlp = {"x": w, "f": cost, "g": ca.vertcat(*g), "p": P}
        # an infeasible release state shows within ~150 iterations; stop there and try the next one.
        # An iteration budget, not a CPU-time cap: the same problem then stops at the same point
        # however loaded the machine is (the 54 benchmark cases take at most 170 iterations a solve)
        common: dict[str, Any] = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 200,
                  "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-4}
        self.solver = ca.nlpsol("throw", "ipopt", nlp, {**common, "ipopt.mu_strategy": "adaptive"})
        # from a neighbouring solution: start close to the central path (small μ, primal-dual start)
        self.warm_solver = ca.nlpsol("throw_warm", "ipopt", nlp, {
            **common, "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5,
            "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
            "ipopt.warm_start_slack_bound_push": 1e-6})
        self._lo, self._hi, self._dq = self_lo, self_hi, self_dq
        ddq_max = np.asarray(arm.ddq_max)
        self._ddq = np.where(np.isfinite(ddq_max), (1.0 - margin) * ddq_max, 1e6)
        self.duration_bounds = (min_duration, max_duration)

    def _bounds(self, q_r: FloatArray, dq_r: FloatArray) -> tuple[FloatArray, FloatArray]:
        n_knots = self.n0 + self.n1 + 1
        lo = np.tile(np.concatenate([self._lo, -self._dq, -self._ddq]), (n_knots, 1))
        hi = np.tile(np.concatenate([self._hi, self._dq, self._ddq]), (n_knots, 1))
        for kk in (0, n_knots - 1):  # at rest
            lo[kk, 3:] = hi[kk, 3:] = 0.0
        lo[self.n0, 0:6] = hi[self.n0, 0:6] = np.concatenate([q_r, dq_r])
        ulo = np.full(self.nu, -1e3)
        uhi = np.full(self.nu, 1e3)
        tlo = np.full(2, self.duration_bounds[0])
        thi = np.full(2, self.duration_bounds[1])
        # X is stored column-major by CasADi's reshape: knot after knot
        return (np.concatenate([lo.ravel(), ulo, tlo]), np.concatenate([hi.ravel(), uhi, thi]))

    def initial_guess(self, q_r: FloatArray, dq_r: FloatArray) -> FloatArray:
        """Constant acceleration from rest to the release speed, and back to rest."""
        room = np.minimum(q_r - self._lo, self._hi - q_r)
        speed = np.maximum(np.abs(dq_r), 1e-3)
        t0 = float(np.clip(np.min(2 * np.maximum(room, 0.05) / speed), *self.duration_bounds))
        t1 = t0
        knots = []
        for phase, (n, T) in enumerate(((self.n0, t0), (self.n1, t1))):
            s = np.linspace(0.0, 1.0, n + 1)[:, None]
            if phase == 0:
                dq = dq_r * s
                q = q_r - dq_r * T * (1 - s**2) / 2
                ddq = np.broadcast_to(dq_r / T, q.shape)
            else:
                dq = dq_r * (1 - s)
                q = q_r + dq_r * T * (s - s**2 / 2)
                ddq = np.broadcast_to(-dq_r / T, q.shape)
            x = np.concatenate([np.clip(q, self._lo, self._hi), dq, ddq], axis=1)
            knots.append(x if phase == 0 else x[1:])
        X = np.concatenate(knots)
        return np.concatenate([X.ravel(), np.zeros(self.nu), [t0, t1]])

    def solve(self, q_r: FloatArray, dq_r: FloatArray, timing: tuple[FloatArray, FloatArray],
              guess: FloatArray | None = None) -> MotionSolution:
        """Solve for the release state (q_r, q̇_r); ``guess`` is a neighbour's :attr:`MotionSolution.guess`."""
        lbx, ubx = self._bounds(q_r, dq_r)
        A, b = timing
        p = np.concatenate([np.asarray(A, float).ravel(), np.asarray(b, float), [0.0]])
        lbg, ubg = self._g_bounds
        n_w = len(lbx)
        if guess is None:
            # IPOPT rarely finds its way around the ground from a naive start: solve without it
            # first, then from there with it, only if the first solution goes below it
            solver = self.solver
            free = lbg.copy()
            free[self._ground_rows] = -np.inf
            first = interruptible(solver, x0=np.clip(self.initial_guess(q_r, dq_r), lbx, ubx), lbx=lbx, ubx=ubx,
                                  lbg=free, ubg=ubg, p=p)
            clear = np.asarray(first["g"]).ravel()[self._ground_rows] >= lbg[self._ground_rows]
            if solver.stats().get("success", False) and np.all(clear):
                # a KKT point of the problem without the ground rows that keeps clear of the ground
                # is one of the whole problem (the ground rows inactive, their multipliers zero):
                # a second solve from there, restarted at IPOPT's initial barrier, only wandered
                # along the nearly flat wind-up direction to another point (issue 10)
                res = first
            elif solver.stats().get("success", False):
                # from the first solution and its multipliers, near the central path
                solver = self.warm_solver
                res = interruptible(solver, x0=first["x"], lam_x0=first["lam_x"], lam_g0=first["lam_g"],
                                    lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
            else:
                res = interruptible(solver, x0=first["x"], lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
        else:
            g = np.asarray(guess, dtype=float)
            solver = self.warm_solver
            res = interruptible(solver, x0=np.clip(g[:n_w], lbx, ubx), lam_x0=g[n_w:2 * n_w], lam_g0=g[2 * n_w:],
                                lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
        stats = solver.stats()
        w = np.asarray(res["x"]).ravel()
        n_knots = self.n0 + self.n1 + 1
        X = w[: self.nx].reshape(n_knots, 9)
        U = w[self.nx: self.nx + self.nu].reshape(-1, 3) * self.jerk_scale
        T = w[-2:]
        h = np.concatenate([np.full(self.n0, T[0] / self.n0), np.full(self.n1, T[1] / self.n1)])
        breaks = np.concatenate([[0.0], np.cumsum(h)])
        coeffs = np.zeros((self.n0 + self.n1, 6, 3))
        coeffs[:, 0] = X[:-1, 0:3]
        coeffs[:, 1] = X[:-1, 3:6]
        coeffs[:, 2] = X[:-1, 6:9] / 2
        coeffs[:, 3] = U / 6
        ok = bool(stats.get("success", False))
        return MotionSolution(breaks=breaks, coefficients=coeffs, n_windup=self.n0, durations=T.copy(),
                              ddq_release=X[self.n0, 6:9].copy(), success=ok,
                              status=str(stats.get("return_status", "")),
                              guess=np.concatenate([w, np.asarray(res["lam_x"]).ravel(),
                                                    np.asarray(res["lam_g"]).ravel()]))
