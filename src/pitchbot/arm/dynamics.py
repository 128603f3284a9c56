"""Rigid-body dynamics of the 3R arm with geared motors: fast, batched, closed form.

The joint-space model (Siciliano et al., *Robotics: Modelling, Planning and Control*, 2009,
§7.2–7.3) is

    τ = B(q) q̈ + C(q, q̇) q̇ + F(q̇) + g(q),

with B from eq. 7.32 (links, plus rotors with T_rotor,i = ½ I_mi (z_{i−1}·ω_{i−1} + k_ri q̇_i)²,
eq. 7.27), C from the Christoffel symbols (eq. 7.45, so Ḃ − 2C is skew-symmetric), g the
gradient of the potential energy with gravity along −z0 (eq. 7.39) and F joint friction
viscous·q̇ + coulomb·sign(q̇) (sign(0) = 0). Conventions for the parameters (DH frames, centres
of mass and inertias in DH frame i, rotor i on link i−1) are those of
:class:`~pitchbot.arm.params.ArmParams`.

For this arm the rotor terms are k_r1² I_m1 in B11, k_r2² I_m2 + I_m3 in B22, k_r3 I_m3 in B23 = B32
and k_r3² I_m3 in B33, and q1 drops out of B, C and g (joint 1 turns about gravity).

How it is computed, and why
---------------------------
``tools/derive_dynamics.py`` derives the expressions once with SymPy and writes them to
:mod:`pitchbot.arm.closed_form`, after common-subexpression elimination. Both the
generator and its output are committed. The expressions are written in a Fourier basis:
cos/sin of 2q2, q2 + q3, 2q2 + q3, 2q2 + 2q3, … .

Each design is first reduced to 19 *lumped parameters*. They are computed with numpy over
design batches, once, by :class:`DynamicsModel` (the prepared model: Pinocchio's ``Model``,
held by the caller, e.g. :meth:`pitchbot.arm.design.Arm.dynamics_model`). A state then costs one sincos of
q2 and one of q3 (about 40 flops each), plus about 50 flops for B or 150 for τ. The loops over
the batch are compiled with numba (``@njit(cache=True)``), use an in-house branch-free sincos
(Cody–Waite reduction and minimax polynomials) that vectorises, and allow reassociation of sums
but not ``nnan``/``ninf``, so NaN still propagates.

For one design (the common case) τ and B run *interleaved* kernels
(``closed_form.inverse_dynamics_flat_kernel``, ``mass_matrix_flat_kernel``): the (N, 3) rows
are read as flat arrays with a constant stride of 3, the generated expressions are inlined in
numba's IR, and LLVM vectorises the whole per-state body across states (8 states to an
AVX-512 register). The structure-of-arrays transposes of the inputs happen in registers
(shuffles), not in scratch blocks. B goes out as a structure of arrays, a (3, 3, N) block
that :func:`mass_matrix` returns as a (N, 3, 3) view, because putting its nine entries a
state into C order costs more than computing them (stored with stride 9 LLVM scatters them;
in two stride-3 steps with shuffles, as this kernel did before, 10.1–10.7 ns a state against
6.7–7.5 ns for the block, side by side in one process at 10⁵ states, load average 3.5). A
caller that needs C order pays for it with ``np.ascontiguousarray``. To make the three angles of a
state one load group (shuffles, not gathers) the kernels read q1 too, which the dynamics do
not depend on: it enters as 0·q1, so a non-finite q1 gives NaN (the other paths ignore q1).
One design per state takes the blocked kernels (blocks of 256 states, sincos of a block
first, then the closed form per state, not vectorised across states).

Measured with ``python benchmarks/bench_dynamics.py --cpu-time`` on the 2-core development
machine (shared, load average 5.6–6.3), one thread, per state at batch 10⁵, against
Pinocchio 4.1's ``rnea``/``crba`` called per state from Python in the same rounds (1.4–2.2 µs
and 0.8–1.4 µs under that load), four runs: inverse dynamics 11–13 ns (122–176×), mass
matrix 8.6–12 ns (91–118×). What bounds them, in the same runs: streaming the same bytes in
and out with no arithmetic takes 5.3–8.0 ns a state (τ) and 4.5–7.9 ns (B), and the kernels
on a batch that stays in cache take 9.8–11.0 ns (τ, compute-bound: about 250 flops a state)
and 5.9–6.8 ns (B, 136–208× in cache). At 10⁵ states B is bound by memory, not arithmetic:
it takes 1.3–2.0× its memory floor and 1.5–1.8× its time in cache. B with
``np.ascontiguousarray`` (C order) takes 56–76 ns. The blocked kernels that ``main`` used
before the interleaved ones: 34–38 ns (τ, 33–37×) and 24–31 ns (B, 25–47×) in an earlier
session. The same closed form in plain numpy takes 510–620 ns (τ) and 210–290 ns (B).

The batch loops stay serial. Spreading the blocks over both cores with ``numba.prange``
(``bench_dynamics.py --prange``) gave the same numbers and, at 10⁴ states with the shared
machine under a load average of 9–10, was 88× (τ) and 210× (B) slower in the median round (the worker
threads wait for a core), and it compiles for some 20 s more.

A single state on a prepared model ((3,) float64 inputs, on one design) goes straight to a
one-state kernel compiled for one fixed signature
(:func:`pitchbot.arm.closed_form.single_state_kernel`): numba's dispatcher checks the
dtype, byte order and dimensions in C, the kernel checks the lengths, and it writes into an
array allocated here (boxing a new array inside numba costs more than ``np.empty``). Anything
else — a list, another dtype, a (1, 3) batch, a wrong shape — takes the general path and its
errors. What is left is the floor of any numba call from Python: dispatch and unboxing of five
arrays, one allocation, two Python calls; see ``bench_dynamics.py`` for the figures against
Pinocchio's ``rnea``/``crba``, which are one C++ call each. Given an :class:`ArmParams`
instead of a model, every call first prepares it (about 0.2 ms): prepare once.

JIT cost: the first use in a fresh environment compiles the kernels it calls, each on first
use (measured under load: the τ batch kernel 4 s, B and g 1.5–2 s, a one-state kernel 2 s,
the interleaved τ and B kernels 1.9–2.0 s and 1.8–2.0 s once sincos is compiled (the blocked
ones 3.6–3.9 s and 1.2–1.6 s),
plus numba's own start-up of about 1.5 s that a later process pays too). The B, g and U batch
kernels have one loop, not a copy per parameter layout: as fast, and half the compile time.
numba caches the compiled code on disk (``cache=True``): in ``__pycache__`` next to this
module when that is writable, otherwise in the user's cache directory (``~/.cache/numba``),
or wherever ``NUMBA_CACHE_DIR`` points; a read-only install therefore still compiles only
once per user. Without numba, the numpy path runs the same generated expressions:
``backend="numpy"``, chosen automatically by ``"auto"``.

Angles: the fast sincos is exact to about 1 ulp for |q2|, |q3| ≤ 1e5 rad. Larger angles raise
ValueError; wrap them.

Shapes and broadcasting
-----------------------
States ``q, dq, ddq, tau`` have shape (..., 3). The parameter arrays of ``params`` may carry
leading batch dimensions of their own (``params.mass`` of shape (P..., 3)); the batch shape of
the result is ``np.broadcast_shapes(P..., state batch shapes...)``. The common cases — one
design for many states, or one design per state — cost no copies.

Every function takes a :class:`DynamicsModel` or an :class:`ArmParams`. Given parameters it
prepares them anew on each call (validation and lumped parameters, about 0.2 ms); given a
model it goes straight to the kernels. Prepare once wherever a design is used repeatedly.

Examples
--------
>>> import numpy as np
>>> from pitchbot.arm.params import ArmParams
>>> arm = ArmParams.make(a2=0.5, a3=0.5, mass=[2.0, 3.0, 1.0],
...                      com=[[0, 0, 0], [-0.25, 0, 0], [-0.25, 0, 0]],
...                      inertia=np.tile(0.01 * np.eye(3), (3, 1, 1)))
>>> model = DynamicsModel(arm)              # prepare once, then pass it around
>>> q = np.zeros(3)
>>> np.round(gravity_torque(model, q), 4)   # arm horizontal: g2 = g0 (m2 l2 + m3 (a2 + l3))
array([ 0.    , 14.71  ,  2.4517])
>>> mass_matrix(model, np.zeros((1000, 3))).shape
(1000, 3, 3)
>>> np.allclose(mass_matrix(arm, q), mass_matrix(model, q))  # ArmParams: prepared per call
True
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import closed_form as cf
from pitchbot.arm.params import ArmParams

__all__ = [
    "HAVE_NUMBA", "DynamicsModel", "Model", "coriolis_matrix", "coriolis_vector", "forward_dynamics", "friction_torque",
    "gravity_torque", "inverse_dynamics", "kinetic_energy", "mass_matrix", "potential_energy", "prepare",
]

FloatArray = NDArray[np.float64]
Backend = Literal["auto", "numba", "numpy"]
HAVE_NUMBA: bool = cf.HAVE_NUMBA
MAX_ANGLE: float = cf.MAX_ANGLE


# ------------------------------------------------------------------ the prepared model
class DynamicsModel:
    """A design prepared for the dynamics: validated once, lumped parameters computed once.

    The description/computation split of Pinocchio's ``Model``: make one per design with
    ``DynamicsModel(params)`` (or :func:`prepare`) and pass it to the functions of this module
    in place of the :class:`ArmParams`. Passing the :class:`ArmParams` itself also works, but
    then every call validates it and recomputes its lumped parameters (about 0.2 ms, some
    hundred single-state calls): hold the model wherever the same design is evaluated more
    than once. Immutable; its arrays are
    read-only.

    Parameters
    ----------
    params : ArmParams
        Arm parameters, SI; may carry batch dimensions P.

    Attributes
    ----------
    params : ArmParams
        The parameters it was made from.
    batch_shape : tuple of int
        The parameter batch shape P (``()`` for one design).
    lumped : ndarray, shape (*P, N_LUMPED)
        Lumped parameters of :func:`pitchbot.arm.closed_form.lumped_parameters`.
    viscous, coulomb : ndarray, shape (*P, 3)
        Joint friction coefficients [N·m·s/rad], [N·m].
    lumped_rows, viscous_rows, coulomb_rows : ndarray, shape (prod P or 1, ·)
        The same, C-contiguous with the batch flattened: what compiled loops take.
    packed, packed_rigid : ndarray, shape (*P, N_LUMPED + 6)
        lumped ‖ viscous ‖ coulomb in one read-only row (``packed_rigid``: friction zero), what
        the one-state kernels :func:`pitchbot.arm.closed_form.inverse_dynamics_into` take.

    Raises
    ------
    TypeError
        If ``params`` is not an :class:`ArmParams`.
    ValueError
        If an array has the wrong shape, is not finite, the batch shapes do not broadcast,
        an inertia is not symmetric or a mass is negative (the message names the field).

    Examples
    --------
    >>> import numpy as np
    >>> from pitchbot.arm.params import ArmParams
    >>> model = DynamicsModel(ArmParams.make(a2=0.5, a3=0.5, mass=[2.0, 3.0, 1.0],
    ...                       com=[[0, 0, 0], [-0.25, 0, 0], [-0.25, 0, 0]],
    ...                       inertia=np.tile(0.01 * np.eye(3), (3, 1, 1))))
    >>> np.round(gravity_torque(model, np.zeros(3)), 4)
    array([ 0.    , 14.71  ,  2.4517])
    """

    __slots__ = (
        "_forward_dynamics",
        "_gravity",
        "_inverse_dynamics",
        "_mass_matrix",
        "batch_shape",
        "coulomb",
        "coulomb_rows",
        "lumped",
        "lumped_rows",
        "packed",
        "packed_rigid",
        "params",
        "single",
        "viscous",
        "viscous_rows",
    )
    params: ArmParams
    batch_shape: tuple[int, ...]
    lumped: FloatArray
    viscous: FloatArray
    coulomb: FloatArray
    lumped_rows: FloatArray
    viscous_rows: FloatArray
    coulomb_rows: FloatArray
    packed: FloatArray
    packed_rigid: FloatArray
    single: bool  # one design and numba present: (3,) states take the one-state kernels
    # closed_form.single_state_kernel(name), each fetched on its first one-state call
    _mass_matrix: Callable[..., bool] | None
    _gravity: Callable[..., bool] | None
    _inverse_dynamics: Callable[..., bool] | None
    _forward_dynamics: Callable[..., bool] | None

    def __init__(self, params: ArmParams) -> None:
        if not isinstance(params, ArmParams):
            raise TypeError(f"params must be an ArmParams (or a DynamicsModel made from one), "
                            f"got {type(params).__name__}")
        fields = {
            "a2": (params.a2, ()), "a3": (params.a3, ()), "mass": (params.mass, (3,)),
            "com": (params.com, (3, 3)), "inertia": (params.inertia, (3, 3, 3)),
            "rotor_inertia": (params.rotor_inertia, (3,)), "gear_ratio": (params.gear_ratio, (3,)),
            "viscous": (params.viscous, (3,)), "coulomb": (params.coulomb, (3,)),
            "gravity": (params.gravity, ()),
        }
        batch = []
        for name, (value, tail) in fields.items():
            arr = np.asarray(value, dtype=float)
            if arr.shape[arr.ndim - len(tail):] != tail or arr.ndim < len(tail):
                raise ValueError(f"ArmParams.{name}: expected shape (..., {', '.join(map(str, tail))}), "
                                 f"got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"ArmParams.{name} contains NaN or inf: give finite values")
            batch.append(arr.shape[:arr.ndim - len(tail)])
        try:
            shape = np.broadcast_shapes(*batch)
        except ValueError:
            raise ValueError("ArmParams: the batch dimensions of the parameter arrays do not broadcast "
                             f"({dict(zip(fields, batch))}); give every array the same leading shape") from None
        inertia = np.asarray(params.inertia, dtype=float)
        asym = np.abs(inertia - np.swapaxes(inertia, -1, -2)).max(initial=0.0)
        if asym > 1e-12 * max(1.0, np.abs(inertia).max(initial=0.0)):
            raise ValueError(f"ArmParams.inertia must be symmetric (largest |I - Iᵀ| = {asym:.3g} kg·m²): "
                             "give the inertia tensor about the centre of mass, I_xy = I_yx etc.")
        if np.any(np.asarray(params.mass) < 0) or np.any(np.asarray(params.rotor_inertia) < 0):
            raise ValueError("ArmParams.mass and rotor_inertia must be non-negative")
        p = cf.lumped_parameters(
            np.asarray(params.a2, float), np.asarray(params.a3, float), np.asarray(params.mass, float),
            np.asarray(params.com, float), inertia, np.asarray(params.rotor_inertia, float),
            np.asarray(params.gear_ratio, float), np.asarray(params.gravity, float))
        p = np.ascontiguousarray(np.broadcast_to(p, shape + (cf.N_LUMPED,)))
        visc = np.ascontiguousarray(np.broadcast_to(np.asarray(params.viscous, float), shape + (3,)))
        coul = np.ascontiguousarray(np.broadcast_to(np.asarray(params.coulomb, float), shape + (3,)))
        packed = np.concatenate([p, visc, coul], axis=-1)
        rigid = np.concatenate([p, np.zeros(shape + (6,))], axis=-1)
        for a in (p, visc, coul, packed, rigid):
            a.setflags(write=False)
        values = {"params": params, "batch_shape": shape, "lumped": p, "viscous": visc, "coulomb": coul,
                  "packed": packed, "packed_rigid": rigid, "_mass_matrix": None, "_gravity": None,
                  "_inverse_dynamics": None, "_forward_dynamics": None,
                  "lumped_rows": p.reshape(-1, cf.N_LUMPED), "viscous_rows": visc.reshape(-1, 3),
                  "coulomb_rows": coul.reshape(-1, 3), "single": shape == () and HAVE_NUMBA}
        for k, v in values.items():
            object.__setattr__(self, k, v)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"DynamicsModel is immutable: make a new one from changed ArmParams "
                             f"instead of setting {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("DynamicsModel is immutable")

    def __reduce__(self) -> tuple[type, tuple[ArmParams]]:
        return DynamicsModel, (self.params,)  # pickled as its parameters (re-prepared on load)

    def __repr__(self) -> str:
        return f"DynamicsModel(batch_shape={self.batch_shape})"


Model = DynamicsModel | ArmParams


def prepare(params: Model) -> DynamicsModel:
    """The :class:`DynamicsModel` of ``params`` (returned as is if it already is one)."""
    return params if isinstance(params, DynamicsModel) else DynamicsModel(params)


_ZERO3 = np.zeros((1, 3))
_S3 = (3,)
_S33 = (3, 3)
_ND = np.ndarray
_DM = DynamicsModel
_empty = np.empty


def _bind(prep: DynamicsModel, name: str) -> Callable[..., bool]:
    """closed_form.single_state_kernel(name), held by the model (slot ``_<name>``) after its first call."""
    k = cf.single_state_kernel(name)
    object.__setattr__(prep, "_" + name, k)
    return k


def _flat(arr: FloatArray, shape: tuple[int, ...], batch: tuple[int, ...], width: int) -> FloatArray:
    """Parameter rows as (N or 1, width): a view, copied only if ``shape`` must be broadcast."""
    if shape == batch:
        return arr.reshape(-1, width)
    if not shape:
        return arr.reshape(1, width)
    return np.ascontiguousarray(np.broadcast_to(arr, batch + (width,))).reshape(-1, width)


def _flat_state(arr: FloatArray, shape: tuple[int, ...], batch: tuple[int, ...]) -> FloatArray:
    """States as (N, 3), N = prod(batch): a view, or a broadcast copy."""
    if shape == batch:
        return arr.reshape(-1, 3)
    return np.ascontiguousarray(np.broadcast_to(arr, batch + (3,))).reshape(-1, 3)


def _state(x: ArrayLike, name: str) -> FloatArray:
    a = x if type(x) is np.ndarray and x.dtype == np.float64 else np.asarray(x, dtype=float)
    if a.shape[-1:] != (3,):
        raise ValueError(f"{name}: expected shape (..., 3) (one value per joint), got {np.shape(x)}")
    if not a.flags.c_contiguous:
        a = np.ascontiguousarray(a)
    return a


def _setup(prep: DynamicsModel, states: tuple[FloatArray, ...]) -> tuple[tuple[int, ...], list[FloatArray]]:
    shapes = [s.shape[:-1] for s in states]
    batch = shapes[0]
    if (prep.batch_shape and prep.batch_shape != batch) or any(s != batch for s in shapes[1:]):
        try:
            batch = np.broadcast_shapes(prep.batch_shape, *shapes)
        except ValueError:
            raise ValueError(f"batch shapes do not broadcast: parameters {prep.batch_shape}, states "
                             f"{[tuple(s) for s in shapes]}") from None
    flats = [_flat_state(s, sh, batch) for s, sh in zip(states, shapes)]
    return batch, flats


def _use_numba(backend: Backend) -> bool:
    if backend == "auto":
        return HAVE_NUMBA
    if backend == "numba":
        if not HAVE_NUMBA:
            raise ImportError("backend='numba' needs the numba package (pip install numba); "
                              "use backend='numpy' or 'auto'")
        return True
    if backend == "numpy":
        return False
    raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")


def _check_angles(worst: float) -> None:
    if worst > MAX_ANGLE:
        raise ValueError(f"joint angles q2, q3 up to {worst:.3g} rad: beyond ±{MAX_ANGLE:g} rad the "
                         "fast sincos loses accuracy; wrap the angles (e.g. np.remainder(q, 2π))")


def _trig(q: FloatArray) -> tuple[FloatArray, ...]:
    """numpy path: c2, s2, c3, s3 of (N, 3) states (same angle limit as numba, for consistency)."""
    _check_angles(float(np.abs(q[:, 1:]).max(initial=0.0)))
    return np.cos(q[:, 1]), np.sin(q[:, 1]), np.cos(q[:, 2]), np.sin(q[:, 2])


def _stack(terms: tuple, n: int) -> FloatArray:
    return np.stack([np.broadcast_to(np.asarray(t, dtype=float), (n,)) for t in terms], axis=-1)


_UPPER = np.array([[0, 1, 2], [1, 3, 4], [2, 4, 5]])


# ------------------------------------------------------------------ public API
def mass_matrix(model: Model, q: ArrayLike, *, backend: Backend = "auto") -> FloatArray:
    """Joint-space inertia matrix B(q), Siciliano et al. (2009) eq. 7.32 with rotors (eq. 7.27).

    Parameters
    ----------
    model : DynamicsModel or ArmParams
        The prepared arm (fast), or its parameters (prepared anew on every call, see
        :class:`DynamicsModel`); SI; may carry batch dimensions P (broadcast against the states).
    q : array_like, shape (..., 3)
        Joint angles [rad].
    backend : {"auto", "numba", "numpy"}
        Kernel implementation; "auto" uses numba when it is installed.

    Returns
    -------
    B : ndarray, shape (..., 3, 3)
        Symmetric positive-definite inertia matrix [kg·m²]. A batch on one design with numba
        comes as a view of a (3, 3, ...) block, each entry's values contiguous (what the
        fastest kernel writes, see the module docstring), not in C order; the other paths
        return C order. ``np.ascontiguousarray(B)`` gives C order where a caller needs it.
    """
    prep = model if type(model) is _DM else prepare(model)
    if prep.single and type(q) is _ND and q.ndim == 1 and backend == "auto":
        # one state: straight into the compiled kernel, which checks dtype, dimensions and length
        # (TypeError or False: not one float64 state, take the general path below). Batches skip
        # the try: numba's dispatcher takes about 0.1 ms to refuse a 2-D array.
        out = _empty(_S33)
        try:
            if (prep._mass_matrix or _bind(prep, "mass_matrix"))(prep.packed, q, out):
                return out
        except TypeError:
            pass
    q = _state(q, "q")
    batch, (qf,) = _setup(prep, (q,))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if _use_numba(backend):
        if pf.shape[0] == 1:  # one design: the interleaved kernel, into a (3, 3, *batch) block
            block = np.empty((3, 3) + batch)
            if cf.mass_matrix_flat_kernel(pf[0], qf.reshape(-1), block.reshape(-1)):
                _check_angles(float(np.abs(qf[:, 1:]).max()))
            return np.moveaxis(block, (0, 1), (-2, -1))
        out = np.empty((qf.shape[0], 3, 3))
        _check_angles(cf.mass_matrix_kernel(pf, qf, out))
    else:
        out = _stack(cf.mass_matrix_terms(pf.T, *_trig(qf)), qf.shape[0])[:, _UPPER]
    return out.reshape(batch + (3, 3))


def coriolis_matrix(model: Model, q: ArrayLike, dq: ArrayLike, *, backend: Backend = "auto") -> FloatArray:
    """Coriolis/centrifugal matrix C(q, q̇) from Christoffel symbols (Siciliano eq. 7.45).

    C_ij = Σ_k c_ijk q̇_k, c_ijk = ½(∂b_ij/∂q_k + ∂b_ik/∂q_j − ∂b_jk/∂q_i); with this choice
    Ḃ − 2C is skew-symmetric (eq. 7.48).

    Parameters
    ----------
    model : DynamicsModel or ArmParams
        As in :func:`mass_matrix`.
    q, dq : array_like, shape (..., 3)
        Joint angles [rad] and rates [rad/s].
    backend : {"auto", "numba", "numpy"}

    Returns
    -------
    C : ndarray, shape (..., 3, 3)
        [kg·m²/s]; C q̇ is the vector of Coriolis and centrifugal torques [N·m].
    """
    prep = model if type(model) is _DM else prepare(model)
    q, dq = _state(q, "q"), _state(dq, "dq")
    batch, (qf, dqf) = _setup(prep, (q, dq))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if _use_numba(backend):
        out = np.empty((qf.shape[0], 3, 3))
        _check_angles(cf.coriolis_matrix_kernel(pf, qf, dqf, out))
    else:
        out = _stack(cf.coriolis_matrix_terms(pf.T, *_trig(qf), *dqf.T), qf.shape[0]).reshape(-1, 3, 3)
    return out.reshape(batch + (3, 3))


def coriolis_vector(model: Model, q: ArrayLike, dq: ArrayLike, *, backend: Backend = "auto") -> FloatArray:
    """Coriolis and centrifugal torques C(q, q̇) q̇ [N·m], shape (..., 3), without forming C.

    Computed as Ḃ q̇ − ½ ∂(q̇ᵀ B q̇)/∂q, which equals C q̇ for the Christoffel C (Siciliano §7.2).
    """
    prep = model if type(model) is _DM else prepare(model)
    q, dq = _state(q, "q"), _state(dq, "dq")
    batch, (qf, dqf) = _setup(prep, (q, dq))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if _use_numba(backend):
        out = np.empty((qf.shape[0], 3))
        _check_angles(cf.coriolis_vector_kernel(pf, qf, dqf, out))
    else:
        out = _stack(cf.coriolis_vector_terms(pf.T, *_trig(qf), *dqf.T), qf.shape[0])
    return out.reshape(batch + (3,))


def gravity_torque(model: Model, q: ArrayLike, *, backend: Backend = "auto") -> FloatArray:
    """Gravity torques g(q) = ∂U/∂q [N·m], shape (..., 3), gravity along −z0 (Siciliano eq. 7.39)."""
    prep = model if type(model) is _DM else prepare(model)
    if prep.single and type(q) is _ND and q.ndim == 1 and backend == "auto":  # one state: as in mass_matrix
        out = _empty(_S3)
        try:
            if (prep._gravity or _bind(prep, "gravity"))(prep.packed, q, out):
                return out
        except TypeError:
            pass
    q = _state(q, "q")
    batch, (qf,) = _setup(prep, (q,))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if _use_numba(backend):
        out = np.empty((qf.shape[0], 3))
        _check_angles(cf.gravity_kernel(pf, qf, out))
    else:
        out = _stack(cf.gravity_terms(pf.T, *_trig(qf)), qf.shape[0])
    return out.reshape(batch + (3,))


def potential_energy(model: Model, q: ArrayLike, *, backend: Backend = "auto") -> FloatArray:
    """Potential energy U(q) = Σ_i m_i·gravity·z_Ci [J], shape (...); zero with every COM at z0 = 0."""
    prep = model if type(model) is _DM else prepare(model)
    q = _state(q, "q")
    batch, (qf,) = _setup(prep, (q,))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if _use_numba(backend):
        out = np.empty(qf.shape[0])
        _check_angles(cf.potential_kernel(pf, qf, out))
    else:
        out = _stack(cf.potential_terms(pf.T, *_trig(qf)), qf.shape[0])[:, 0]
    return out.reshape(batch)


def kinetic_energy(model: Model, q: ArrayLike, dq: ArrayLike, *, backend: Backend = "auto") -> FloatArray:
    """Kinetic energy T = ½ q̇ᵀ B(q) q̇ [J], shape (...), links and rotors (Siciliano eq. 7.32)."""
    dq = _state(dq, "dq")
    B = mass_matrix(model, np.broadcast_to(_state(q, "q"), np.broadcast_shapes(np.shape(q), dq.shape)),
                    backend=backend)
    return 0.5 * np.einsum("...i,...ij,...j->...", dq, B, dq)


def friction_torque(model: Model, dq: ArrayLike) -> FloatArray:
    """Joint friction F(q̇) = viscous·q̇ + coulomb·sign(q̇) [N·m], shape (..., 3); sign(0) = 0."""
    dq = _state(dq, "dq")
    prep = model if type(model) is _DM else prepare(model)
    return prep.viscous * dq + prep.coulomb * np.sign(dq)


def inverse_dynamics(model: Model, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, *,
                     friction: bool = True, backend: Backend = "auto") -> FloatArray:
    """Joint torques τ = B(q) q̈ + C(q, q̇) q̇ + F(q̇) + g(q) (Siciliano eq. 7.82 with friction).

    Parameters
    ----------
    model : DynamicsModel or ArmParams
        As in :func:`mass_matrix`; may carry batch dimensions that broadcast against the states.
    q, dq, ddq : array_like, shape (..., 3)
        Joint angles [rad], rates [rad/s] and accelerations [rad/s²].
    friction : bool
        Include joint friction F(q̇) (default True).
    backend : {"auto", "numba", "numpy"}

    Returns
    -------
    tau : ndarray, shape (..., 3)
        Joint torques [N·m] (at the joints, after the gearboxes).
    """
    prep = model if type(model) is _DM else prepare(model)
    if prep.single and type(q) is _ND and q.ndim == 1 and type(dq) is _ND and type(ddq) is _ND and backend == "auto":
        out = _empty(_S3)  # one state: as in mass_matrix
        try:
            if (prep._inverse_dynamics or _bind(prep, "inverse_dynamics"))(
                    prep.packed if friction else prep.packed_rigid, q, dq, ddq, out):
                return out
        except TypeError:
            pass
    q, dq, ddq = _state(q, "q"), _state(dq, "dq"), _state(ddq, "ddq")
    batch, (qf, dqf, ddqf) = _setup(prep, (q, dq, ddq))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if friction:
        fv = _flat(prep.viscous, prep.batch_shape, batch, 3)
        fc = _flat(prep.coulomb, prep.batch_shape, batch, 3)
    else:
        fv = fc = _ZERO3
    if _use_numba(backend):
        out = np.empty((qf.shape[0], 3))
        if pf.shape[0] == 1 and fv.shape[0] == 1:
            # one design: the interleaved kernel (vectorised across states) on the flat (3N,) rows
            packed = (prep.packed if friction else prep.packed_rigid).reshape(-1)
            if cf.inverse_dynamics_flat_kernel(packed, qf.reshape(-1), dqf.reshape(-1), ddqf.reshape(-1),
                                               out.reshape(-1)):
                _check_angles(float(np.abs(qf[:, 1:]).max()))
        else:
            _check_angles(cf.inverse_dynamics_kernel(pf, qf, dqf, ddqf, fv, fc, out))
    else:
        out = _stack(cf.inverse_dynamics_terms(pf.T, *_trig(qf), *dqf.T, *ddqf.T), qf.shape[0])
        out += fv * dqf + fc * np.sign(dqf)
    return out.reshape(batch + (3,))


def forward_dynamics(model: Model, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, *,
                     friction: bool = True, backend: Backend = "auto") -> FloatArray:
    """Joint accelerations q̈ = B(q)⁻¹ (τ − C(q, q̇) q̇ − F(q̇) − g(q)).

    B is factorised per state as L D Lᵀ (closed form for 3×3; B is positive definite for any
    physical design).

    Parameters
    ----------
    model : DynamicsModel or ArmParams
        As in :func:`mass_matrix`.
    q, dq, tau : array_like, shape (..., 3)
        Joint angles [rad], rates [rad/s] and joint torques [N·m].
    friction : bool
        Include joint friction F(q̇) (default True).
    backend : {"auto", "numba", "numpy"}

    Returns
    -------
    ddq : ndarray, shape (..., 3)
        Joint accelerations [rad/s²].
    """
    prep = model if type(model) is _DM else prepare(model)
    if prep.single and type(q) is _ND and q.ndim == 1 and type(dq) is _ND and type(tau) is _ND and backend == "auto":
        out = _empty(_S3)  # one state: as in mass_matrix
        try:
            if (prep._forward_dynamics or _bind(prep, "forward_dynamics"))(
                    prep.packed if friction else prep.packed_rigid, q, dq, tau, out):
                return out
        except TypeError:
            pass
    q, dq, tau = _state(q, "q"), _state(dq, "dq"), _state(tau, "tau")
    batch, (qf, dqf, tauf) = _setup(prep, (q, dq, tau))
    pf = _flat(prep.lumped, prep.batch_shape, batch, cf.N_LUMPED)
    if friction:
        fv = _flat(prep.viscous, prep.batch_shape, batch, 3)
        fc = _flat(prep.coulomb, prep.batch_shape, batch, 3)
    else:
        fv = fc = _ZERO3
    if _use_numba(backend):
        out = np.empty((qf.shape[0], 3))
        _check_angles(cf.forward_dynamics_kernel(pf, qf, dqf, tauf, fv, fc, out))
    else:
        terms = _stack(cf.forward_terms(pf.T, *_trig(qf), *dqf.T), qf.shape[0])
        rhs = tauf - terms[:, 6:] - fv * dqf - fc * np.sign(dqf)
        out = np.linalg.solve(terms[:, :6][:, _UPPER], rhs[..., None])[..., 0].astype(float, copy=False)
    return out.reshape(batch + (3,))


def inverse_dynamics_expression(model: Model, q: object, dq: object, ddq: object, *,
                                sin: object, cos: object) -> tuple[object, object, object]:
    """τ = B q̈ + C q̇ + g (no friction) for ONE design, on any numeric type with arithmetic.

    The same generated closed form as :func:`inverse_dynamics`, evaluated on scalars of
    another library — e.g. CasADi symbols for optimal control, with ``sin=casadi.sin`` and
    ``cos=casadi.cos``. ``q, dq, ddq`` are sequences of three such scalars.

    Parameters
    ----------
    model : DynamicsModel or ArmParams
        A single design (no batch axes).
    q, dq, ddq : sequence of 3 scalars
    sin, cos : callable
        The scalar type's trigonometric functions.

    Returns
    -------
    tuple of 3 scalars
        Joint torques [N·m], friction excluded (add :func:`friction_torque` or a smooth
        version of it yourself).
    """
    p = prepare(model).lumped
    if p.ndim != 1:
        raise ValueError("inverse_dynamics_expression takes a single design, not a batch of them")
    pl = [float(x) for x in p]
    c2, s2, c3, s3 = cos(q[1]), sin(q[1]), cos(q[2]), sin(q[2])  # type: ignore[index,operator]
    return cf.inverse_dynamics_terms(pl, c2, s2, c3, s3, dq[0], dq[1], dq[2],  # type: ignore[index]
                                      ddq[0], ddq[1], ddq[2])  # type: ignore[index]
