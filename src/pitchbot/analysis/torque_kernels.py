"""Peak motor torque along one motion for many perturbed arms at once (the Monte Carlo's limit check).

A perturbed arm's joint torque along a planned motion is a weighted sum of fixed parts,
τ(t) = Σₖ wₖ·τₖ(t): inverse dynamics is linear in the inertial parameters, the rotor inertias
and the friction coefficients (Siciliano et al. 2009, §7.2.1, the regressor form τ = Y·π;
the parts are :func:`pitchbot.analysis.montecarlo.torque_components`). The limit check needs,
per sample and joint, the peak over time of the motor-shaft torque |τ_m(t)|, by the gearbox
rule of :func:`pitchbot.arm.transmission.motor_torque`.

Written with numpy that is a (samples, time, 3) array per operation — 21 MB for a default 2,000-pitch
chunk of a 442-step motion, a dozen times over — and it took about half of a Monte Carlo pitch's
CPU time (cProfile of 20,000 open-loop pitches: 4.6 of 8.1 s; 50–75 µs a pitch alone).
:func:`peak_motor_torque` runs the sums along time in cache instead (Numba, parallel over the
samples, compiled on first use and cached on disk): about 6 µs a pitch, the same bits. Each
sample is computed alone, so the result does not depend on the thread count.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import transmission

__all__ = ["peak_motor_torque"]

_KERNEL: Any = None  # compiled on first use (importing Numba costs ~0.15 s)


def _peak_py(weights: NDArray[np.float64], parts: NDArray[np.float64], used: NDArray[np.bool_],
             dq: NDArray[np.float64], gear_ratio: NDArray[np.float64], efficiency: NDArray[np.float64],
             out: NDArray[np.float64]) -> None:  # pragma: no cover - compiled
    # parts is (3, K, T) and dq (3, T): the sums run along time over contiguous memory (SIMD);
    # used[j, k] is False for a part that is zero on joint j all along (adding it adds exactly 0)
    n, n_parts = weights.shape
    n_t = dq.shape[1]
    for i in _prange(n):
        tau = np.empty(n_t)
        for j in range(3):
            tau[:] = 0.0
            for k in range(n_parts):
                if used[j, k]:
                    wk = weights[i, k]
                    for t in range(n_t):
                        tau[t] += wk * parts[j, k, t]
            peak = 0.0
            for t in range(n_t):
                m = abs(_motor_torque(tau[t], dq[j, t], gear_ratio[j], efficiency[j]))
                if m > peak:
                    peak = m
            out[i, j] = peak


_prange: Any = range
_motor_torque: Any = transmission.motor_torque


def _kernel() -> Any:
    global _KERNEL, _prange, _motor_torque
    if _KERNEL is None:
        import numba

        # error_model="numpy": no exception path on the divisions (by a gear ratio and an
        # efficiency, both validated positive), as in pitchbot.throwing.sim
        _motor_torque = numba.njit(cache=True, error_model="numpy", inline="always")(transmission.motor_torque)
        _prange = numba.prange
        _KERNEL = numba.njit(cache=True, error_model="numpy", parallel=True)(_peak_py)
    return _KERNEL


def peak_motor_torque(weights: ArrayLike, parts: ArrayLike, dq: ArrayLike, gear_ratio: ArrayLike,
                      efficiency: ArrayLike) -> NDArray[np.float64]:
    """Per sample and joint, max over time of |τ_m(t)|, τ_m the motor torque of τ(t) = Σₖ wₖ·τₖ(t).

    Equal to ``np.max(np.abs(motor_torque(np.einsum("nk,ktj->ntj", weights, parts), dq,
    gear_ratio, efficiency)), axis=1)`` (tests/test_torque_kernels.py), without the
    (n, T, 3) intermediates.

    Parameters
    ----------
    weights : array_like, shape (n, K)
        Each sample's weight of each part (dimensionless factors).
    parts : array_like, shape (K, T, 3)
        Joint-torque parts along the motion [N·m].
    dq : array_like, shape (T, 3)
        Joint speeds along the motion [rad/s] (they choose driving or back-driven).
    gear_ratio, efficiency : array_like, shape (3,)
        Per joint (:func:`pitchbot.arm.transmission.motor_torque`).

    Returns
    -------
    ndarray, shape (n, 3)
        Peak motor-shaft torque [N·m] of each sample on each joint (0 for an empty motion).
    """
    w = np.ascontiguousarray(weights, dtype=float)
    p = np.asarray(parts, dtype=float)
    v = np.ascontiguousarray(dq, dtype=float)
    kr = np.ascontiguousarray(np.broadcast_to(np.asarray(gear_ratio, dtype=float), (3,)))
    eta = np.ascontiguousarray(np.broadcast_to(np.asarray(efficiency, dtype=float), (3,)))
    if w.ndim != 2 or p.ndim != 3 or p.shape[0] != w.shape[1] or p.shape[2] != 3 or v.shape != p.shape[1:]:
        raise ValueError(f"weights must be (n, K), parts (K, T, 3) and dq (T, 3); got {w.shape}, {p.shape} "
                         f"and {v.shape}")
    out = np.empty((w.shape[0], 3))
    by_joint = np.ascontiguousarray(p.transpose(2, 0, 1))  # (3, K, T)
    _kernel()(w, by_joint, np.any(by_joint != 0.0, axis=2), np.ascontiguousarray(v.T), kr, eta, out)
    return out
