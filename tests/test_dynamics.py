"""Tests of pitchbot.arm.dynamics: against the slow reference, identities, energy, seed errata.

Expected values come from (a) the independent slow implementation in
``pitchbot.arm.dynamics_reference`` (DH matrix products + complex-step Christoffel symbols),
(b) identities of Lagrangian mechanics (Siciliano et al. 2009, §7.2: Ḃ − 2C skew-symmetric,
energy conservation, forward ∘ inverse = identity), (c) hand-derived expressions written out
in the test, and (d) the seed report's printed formulas (for the errata).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitchbot.arm import closed_form as cf
from pitchbot.arm import dynamics as dyn
from pitchbot.arm import dynamics_reference as ref
from pitchbot.arm.params import ArmParams

BACKENDS = ["numpy"] + (["numba"] if dyn.HAVE_NUMBA else [])


def rotation(rng: np.random.Generator) -> np.ndarray:
    qr, r = np.linalg.qr(rng.normal(size=(3, 3)))
    qr = qr * np.sign(np.diag(r))
    return qr if np.linalg.det(qr) > 0 else -qr


def random_inertia(rng: np.random.Generator, scale: float) -> np.ndarray:
    """A physical inertia tensor: principal moments obeying the triangle inequality, rotated."""
    d = rng.uniform(0.2, 1.0, 3)  # second moments of mass along principal axes
    moments = scale * np.array([d[1] + d[2], d[0] + d[2], d[0] + d[1]])
    R = rotation(rng)
    return R @ np.diag(moments) @ R.T


def random_params(rng: np.random.Generator, *, rotors: bool = True, friction: bool = True) -> ArmParams:
    return ArmParams.make(
        a2=rng.uniform(0.2, 1.0), a3=rng.uniform(0.2, 1.0),
        mass=rng.uniform(0.5, 5.0, 3), com=rng.normal(scale=0.2, size=(3, 3)),
        inertia=np.stack([random_inertia(rng, 0.02) for _ in range(3)]),
        rotor_inertia=rng.uniform(1e-5, 1e-3, 3) if rotors else np.zeros(3),
        gear_ratio=rng.uniform(1.0, 100.0, 3),
        viscous=rng.uniform(0.0, 2.0, 3) if friction else np.zeros(3),
        coulomb=rng.uniform(0.0, 2.0, 3) if friction else np.zeros(3),
        gravity=rng.uniform(9.0, 10.0))


def stack_params(ps: list[ArmParams]) -> ArmParams:
    return ArmParams.make(**{f: np.stack([getattr(p, f) for p in ps]) for f in (
        "a2", "a3", "mass", "com", "inertia", "rotor_inertia", "gear_ratio", "viscous", "coulomb", "gravity")})


def close(a, b, rtol=1e-10):
    """|a − b| ≤ rtol·max(1, |b|max): relative to the size of the quantity."""
    a, b = np.asarray(a), np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * max(1.0, float(np.abs(b).max(initial=0.0))))


# ----------------------------------------------------------------- fast path vs reference
@pytest.mark.parametrize("backend", BACKENDS)
def test_fast_path_matches_reference(backend):
    # expected: the slow reference, an independent construction (DH products, complex step)
    rng = np.random.default_rng(1)
    for _ in range(6):
        P = random_params(rng)
        q, dq, ddq = rng.uniform(-4, 4, (3, 3))
        close(dyn.mass_matrix(P, q, backend=backend), ref.mass_matrix(P, q))
        close(dyn.coriolis_matrix(P, q, dq, backend=backend), ref.coriolis_matrix(P, q, dq))
        close(dyn.coriolis_vector(P, q, dq, backend=backend), ref.coriolis_matrix(P, q, dq) @ dq)
        close(dyn.gravity_torque(P, q, backend=backend), ref.gravity_torque(P, q))
        close(dyn.potential_energy(P, q, backend=backend), ref.potential_energy(P, q))
        close(dyn.friction_torque(P, dq), ref.friction_torque(P, dq))
        for friction in (True, False):
            close(dyn.inverse_dynamics(P, q, dq, ddq, friction=friction, backend=backend),
                  ref.inverse_dynamics(P, q, dq, ddq, friction=friction))
            tau = rng.normal(scale=10, size=3)
            close(dyn.forward_dynamics(P, q, dq, tau, friction=friction, backend=backend),
                  ref.forward_dynamics(P, q, dq, tau, friction=friction), rtol=1e-9)


def test_single_state_fast_path_matches_batch():
    # expected: the batch kernel on a batch of one (different code path, same maths)
    rng = np.random.default_rng(2)
    P = random_params(rng)
    q, dq, ddq = rng.uniform(-3, 3, (3, 3))
    close(dyn.mass_matrix(P, q), dyn.mass_matrix(P, q[None])[0], 1e-14)
    close(dyn.gravity_torque(P, q), dyn.gravity_torque(P, q[None])[0], 1e-14)
    close(dyn.inverse_dynamics(P, q, dq, ddq), dyn.inverse_dynamics(P, q[None], dq[None], ddq[None])[0], 1e-14)
    close(dyn.forward_dynamics(P, q, dq, ddq), dyn.forward_dynamics(P, q[None], dq[None], ddq[None])[0], 1e-13)
    # lists and integer arrays go through the general path and agree
    close(dyn.mass_matrix(P, [0, 1, 2]), dyn.mass_matrix(P, np.array([0.0, 1.0, 2.0])), 1e-14)


@pytest.mark.skipif(not dyn.HAVE_NUMBA, reason="the one-state kernels are numba's")
def test_one_state_kernels_equal_the_batch_kernels_on_a_prepared_model():
    # expected: the batch kernels over the same 200 states (another loop over the same generated
    # expressions, vectorised, with reassociated sums): equal to 1e-12 of the quantity's size
    rng = np.random.default_rng(23)
    M = dyn.DynamicsModel(random_params(rng))
    q, dq, x = rng.uniform(-4, 4, (3, 200, 3)) * [[[1.0]], [[10.0]], [[100.0]]]
    q[0] = 0.0  # q = 0 and dq = 0: sign(0) = 0 in both
    dq[1] = 0.0
    for friction in (True, False):
        tau = dyn.inverse_dynamics(M, q, dq, x, friction=friction)
        ddq = dyn.forward_dynamics(M, q, dq, x, friction=friction)
        for n in range(len(q)):
            close(dyn.inverse_dynamics(M, q[n], dq[n], x[n], friction=friction), tau[n], 1e-12)
            close(dyn.forward_dynamics(M, q[n], dq[n], x[n], friction=friction), ddq[n], 1e-12)
    B, g = dyn.mass_matrix(M, q), dyn.gravity_torque(M, q)
    for n in range(len(q)):
        close(dyn.mass_matrix(M, q[n]), B[n], 1e-12)
        close(dyn.gravity_torque(M, q[n]), g[n], 1e-12)
    # what the one-state kernels refuse takes the general path: same numbers, or its clear error
    v = q[3]
    strided = np.repeat(v, 2)[::2]
    readonly = v.copy()
    readonly.setflags(write=False)
    for other in (strided, readonly, v.astype(">f8"), v.astype(np.float32), list(v), v[None]):
        rows = np.array(other, dtype=float).reshape(-1, 3)
        close(dyn.mass_matrix(M, other), dyn.mass_matrix(M, rows).reshape(np.shape(other) + (3,)), 1e-12)
        close(dyn.inverse_dynamics(M, other, dq[3], x[3]),
              dyn.inverse_dynamics(M, rows, dq[3:4], x[3:4]).reshape(np.shape(other)), 1e-12)
    close(dyn.mass_matrix(M, np.array([0, 1, 2])), dyn.mass_matrix(M, np.array([[0.0, 1.0, 2.0]]))[0], 1e-12)
    for bad in (np.zeros(4), np.zeros(2), np.zeros((3, 1)), np.zeros(())):
        with pytest.raises(ValueError, match=r"expected shape \(\.\.\., 3\)"):
            dyn.mass_matrix(M, bad)
        with pytest.raises(ValueError, match=r"expected shape \(\.\.\., 3\)"):
            dyn.inverse_dynamics(M, np.zeros(3), bad, np.zeros(3))
    with pytest.raises(ValueError, match="wrap the angles"):
        dyn.forward_dynamics(M, np.array([0.0, 2e5, 0.0]), np.zeros(3), np.zeros(3))


def test_numba_and_numpy_backends_agree_on_a_batch():
    # expected: the numpy backend (np.sin/np.cos, np.linalg.solve) on the same generated expressions
    if not dyn.HAVE_NUMBA:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(3)
    P = random_params(rng)
    q, dq, ddq = rng.uniform(-6, 6, (3, 700, 3))  # > 2 blocks of 256, ragged last block
    for f, args in ((dyn.mass_matrix, (q,)), (dyn.coriolis_matrix, (q, dq)), (dyn.coriolis_vector, (q, dq)),
                    (dyn.gravity_torque, (q,)), (dyn.potential_energy, (q,)),
                    (dyn.inverse_dynamics, (q, dq, ddq)), (dyn.forward_dynamics, (q, dq, ddq))):
        close(f(P, *args, backend="numba"), f(P, *args, backend="numpy"), 1e-12)



@pytest.mark.skipif(not dyn.HAVE_NUMBA, reason="the interleaved batch kernel is numba's")
def test_interleaved_kernels_on_ragged_batches_and_large_angles():
    # expected: the numpy backend (np.sin/np.cos, the same generated expressions, another loop) to
    # 1e-14 of the quantity's size, and the slow reference (DH products) on a few states to 1e-10.
    # The batch sizes straddle the vector width (8 states), LLVM's unrolled body (16-32) and B's
    # blocks of cf.MASS_BLOCK = 2048 states: the vectorised loops, their scalar remainders and a
    # ragged last block must agree for every N, 0 and 1 included.
    rng = np.random.default_rng(31)
    P = random_params(rng)
    M = dyn.DynamicsModel(P)
    assert cf.MASS_BLOCK == 2048  # the sizes below straddle its multiples
    for n in (0, 1, 2, 7, 8, 9, 15, 16, 17, 31, 32, 33, 63, 64, 65, 257, 1003, 2047, 2048, 2049, 4103):
        q, dq, ddq = rng.uniform(-7, 7, (3, n, 3)) * [[[1.0]], [[10.0]], [[100.0]]]
        if n > 2:
            dq[1] = 0.0  # sign(0) = 0 in both backends
        for friction in (True, False):
            tau = dyn.inverse_dynamics(M, q, dq, ddq, friction=friction)
            assert tau.shape == (n, 3)
            close(tau, dyn.inverse_dynamics(M, q, dq, ddq, friction=friction, backend="numpy"), 1e-14)
            for k in range(min(n, 3)):
                close(tau[k], ref.inverse_dynamics(P, q[k], dq[k], ddq[k], friction=friction))
        B = dyn.mass_matrix(M, q)
        assert B.shape == (n, 3, 3)
        close(B, dyn.mass_matrix(M, q, backend="numpy"), 1e-14)
        # the layout mass_matrix documents: a view of a (3, 3, n) block, each entry's n values contiguous
        assert n == 0 or B.strides == (8, 24 * n, 8 * n)
        for k in range(min(n, 3)):
            close(B[k], ref.mass_matrix(P, q[k]))
    # a batch of any shape gets its (3, 3, *batch) block seen as (*batch, 3, 3)
    q = rng.uniform(-7, 7, (4, 5, 3))
    B = dyn.mass_matrix(M, q)
    assert B.shape == (4, 5, 3, 3)
    close(B, dyn.mass_matrix(M, q, backend="numpy"), 1e-14)
    close(B[2, 3], ref.mass_matrix(P, q[2, 3]))
    # the fast sincos keeps ~1 ulp up to MAX_ANGLE inside the kernels (it is not reassociated there)
    q, dq, ddq = rng.uniform(-1, 1, (3, 300, 3)) * [[[1e5]], [[10.0]], [[100.0]]]
    close(dyn.inverse_dynamics(M, q, dq, ddq), dyn.inverse_dynamics(M, q, dq, ddq, backend="numpy"), 1e-14)
    close(dyn.mass_matrix(M, q), dyn.mass_matrix(M, q, backend="numpy"), 1e-14)
    # a non-finite q1 gives NaN (the kernels read q1 as 0·q1, see their docstrings); beyond MAX_ANGLE raises
    q[5, 0] = np.nan
    tau, B = dyn.inverse_dynamics(M, q, dq, ddq), dyn.mass_matrix(M, q)
    assert np.isnan(tau[5]).all() and np.isfinite(np.delete(tau, 5, axis=0)).all()
    assert np.isnan(B[5]).all() and np.isfinite(np.delete(B, 5, axis=0)).all()
    q[7, 2] = 2e5
    with pytest.raises(ValueError, match=r"up to 2e\+05 rad.*wrap the angles"):
        dyn.inverse_dynamics(M, q, dq, ddq)
    with pytest.raises(ValueError, match=r"up to 2e\+05 rad.*wrap the angles"):
        dyn.mass_matrix(M, q)


# ----------------------------------------------------------------- identities
def test_bdot_minus_2c_is_skew_symmetric():
    # identity: Ḃ − 2C is skew-symmetric for the Christoffel C (Siciliano eq. 7.48).
    # Ḃ = dB/dt along q̇ by a central difference with step h: truncation O(h²·|B'''|) ≈ 1e-10,
    # rounding ≈ 1e-16·|B|/h ≈ 1e-10 relative, so 1e-7 is a safe bound that a wrong C fails by far.
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(5):
        P = random_params(rng)
        q, dq = rng.uniform(-3, 3, (2, 3))
        Bdot = (dyn.mass_matrix(P, q + h * dq) - dyn.mass_matrix(P, q - h * dq)) / (2 * h)
        N = Bdot - 2 * dyn.coriolis_matrix(P, q, dq)
        scale = np.abs(Bdot).max()
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7 * scale)
        # and C is not trivially skew itself (the test has teeth): Ḃ is not zero here
        assert scale > 1e-3


def test_mass_matrix_symmetric_positive_definite():
    # identity: B = Bᵀ > 0 for a physical design (kinetic energy positive for any q̇ ≠ 0)
    rng = np.random.default_rng(5)
    P = random_params(rng)
    B = dyn.mass_matrix(P, rng.uniform(-4, 4, (500, 3)))
    np.testing.assert_array_equal(B, np.swapaxes(B, -1, -2))
    assert np.linalg.eigvalsh(B).min() > 0


def test_forward_of_inverse_is_identity():
    # identity: forward_dynamics(q, q̇, inverse_dynamics(q, q̇, q̈)) = q̈, with and without friction
    rng = np.random.default_rng(6)
    P = random_params(rng)
    q, dq, ddq = rng.uniform(-5, 5, (3, 1000, 3))
    for friction in (True, False):
        tau = dyn.inverse_dynamics(P, q, dq, ddq, friction=friction)
        close(dyn.forward_dynamics(P, q, dq, tau, friction=friction), ddq, 1e-10)


def test_kinetic_energy_and_power_balance():
    # identity: T = ½ q̇ᵀ B q̇ with the reference B; and the work–energy theorem
    # d(T + U)/dt = q̇ᵀ τ for frictionless τ = B q̈ + C q̇ + g (uses q̇ᵀ C q̇ = ½ q̇ᵀ Ḃ q̇),
    # with d/dt by a central difference along q(t) = q + q̇ t + ½ q̈ t².
    rng = np.random.default_rng(7)
    P = random_params(rng)
    q, dq, ddq = rng.uniform(-2, 2, (3, 3))
    close(dyn.kinetic_energy(P, q, dq), 0.5 * dq @ ref.mass_matrix(P, q) @ dq)
    h = 1e-5

    def energy(t):
        qt, dqt = q + dq * t + 0.5 * ddq * t * t, dq + ddq * t
        return dyn.kinetic_energy(P, qt, dqt) + dyn.potential_energy(P, qt)

    dE = (energy(h) - energy(-h)) / (2 * h)
    power = dq @ dyn.inverse_dynamics(P, q, dq, ddq, friction=False)
    np.testing.assert_allclose(dE, power, rtol=1e-7, atol=1e-7)


def _rk4(P, q, dq, dt, steps):
    def f(x):
        return np.concatenate([x[..., 3:], dyn.forward_dynamics(P, x[..., :3], x[..., 3:], np.zeros_like(x[..., :3]),
                                                                 friction=False)], axis=-1)
    x = np.concatenate([q, dq], axis=-1)
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[..., :3], x[..., 3:]


def test_passive_motion_conserves_energy():
    # identity: with τ = 0 and no friction, T + U is constant (Siciliano §7.2.1).
    # RK4 with dt = 4 ms and 2 ms over 0.5 s: the global error is O(dt⁴); we check the relative energy
    # drift is < 1e-8 (measured 4e-12–4e-11 at dt = 2 ms) AND that halving dt shrinks it ≈ 16×,
    # which a wrong C or g (non-conservative model) cannot satisfy.
    rng = np.random.default_rng(8)
    P = random_params(rng, friction=True)  # friction present in params, switched off in the call
    q0, dq0 = rng.uniform(-1, 1, (4, 3)), rng.uniform(-3, 3, (4, 3))

    def drift(dt):
        q, dq = _rk4(P, q0, dq0, dt, round(0.5 / dt))
        E0 = dyn.kinetic_energy(P, q0, dq0) + dyn.potential_energy(P, q0)
        E1 = dyn.kinetic_energy(P, q, dq) + dyn.potential_energy(P, q)
        scale = dyn.kinetic_energy(P, q0, dq0) + np.abs(dyn.potential_energy(P, q0)) + 1.0
        return np.abs(E1 - E0) / scale

    d1, d2 = drift(4e-3), drift(2e-3)
    assert np.all(d2 < 1e-8)
    assert np.all(d1 / np.maximum(d2, 1e-300) > 8)  # fourth order: ≈ 16


# ----------------------------------------------------------------- batching and broadcasting
def test_batched_equals_loop_over_states():
    # expected: per-state calls (the single-state path) on each row of a (4, 5) batch
    rng = np.random.default_rng(9)
    P = random_params(rng)
    q, dq, ddq = rng.uniform(-3, 3, (3, 4, 5, 3))
    tau = dyn.inverse_dynamics(P, q, dq, ddq)
    B = dyn.mass_matrix(P, q)
    C = dyn.coriolis_matrix(P, q, dq)
    assert tau.shape == (4, 5, 3) and B.shape == (4, 5, 3, 3) and C.shape == (4, 5, 3, 3)
    assert dyn.potential_energy(P, q).shape == (4, 5)
    for i in range(4):
        for j in range(5):
            close(tau[i, j], dyn.inverse_dynamics(P, q[i, j], dq[i, j], ddq[i, j]), 1e-14)
            close(B[i, j], dyn.mass_matrix(P, q[i, j]), 1e-14)
            close(C[i, j], dyn.coriolis_matrix(P, q[i, j], dq[i, j]), 1e-14)


def test_broadcasting_over_parameter_sets_equals_loop():
    # expected: a loop over the designs, each unbatched
    rng = np.random.default_rng(10)
    designs = [random_params(rng) for _ in range(4)]
    PB = stack_params(designs)  # batch (4,)
    q, dq, ddq = rng.uniform(-3, 3, (3, 4, 3))
    tau = dyn.inverse_dynamics(PB, q, dq, ddq)        # one design per state
    ddq_back = dyn.forward_dynamics(PB, q, dq, tau)
    qs = rng.uniform(-3, 3, (6, 1, 3))                 # (6, 1) states × (4,) designs → (6, 4)
    B = dyn.mass_matrix(PB, qs)
    g = dyn.gravity_torque(PB, qs[0, 0])               # one state × 4 designs → (4, 3)
    assert B.shape == (6, 4, 3, 3) and g.shape == (4, 3)
    for k, P in enumerate(designs):
        close(tau[k], dyn.inverse_dynamics(P, q[k], dq[k], ddq[k]), 1e-14)
        close(ddq_back[k], ddq[k], 1e-10)
        close(g[k], dyn.gravity_torque(P, qs[0, 0]), 1e-14)
        close(dyn.friction_torque(PB, dq)[k], dyn.friction_torque(P, dq[k]), 1e-14)
        for i in range(6):
            close(B[i, k], dyn.mass_matrix(P, qs[i, 0]), 1e-14)


# ----------------------------------------------------------------- rotors
def test_rotor_terms_match_siciliano_expressions():
    # expected: T_rotor,i = ½ I_mi (z_{i-1}·ω_{i-1} + k_ri q̇_i)² worked out by hand for this arm:
    # z0·ω0 = 0; z1 ⊥ z0 so z1·ω1 = 0; z2 = z1 so z2·ω2 = q̇2. Hence
    # ΔB = diag(k_r1² I_m1, k_r2² I_m2 + I_m3, k_r3² I_m3) + k_r3 I_m3 (e2 e3ᵀ + e3 e2ᵀ),
    # independent of q, so ΔC = 0 and Δg = 0.
    rng = np.random.default_rng(11)
    P = random_params(rng)
    P0 = ArmParams.make(a2=P.a2, a3=P.a3, mass=P.mass, com=P.com, inertia=P.inertia,
                        rotor_inertia=np.zeros(3), gear_ratio=P.gear_ratio, gravity=P.gravity)
    Im, kr = P.rotor_inertia, P.gear_ratio
    dB = np.array([[kr[0] ** 2 * Im[0], 0, 0],
                   [0, kr[1] ** 2 * Im[1] + Im[2], kr[2] * Im[2]],
                   [0, kr[2] * Im[2], kr[2] ** 2 * Im[2]]])
    q, dq = rng.uniform(-3, 3, (2, 50, 3))
    close(dyn.mass_matrix(P, q) - dyn.mass_matrix(P0, q), np.broadcast_to(dB, (50, 3, 3)), 1e-12)
    close(dyn.coriolis_matrix(P, q, dq) - dyn.coriolis_matrix(P0, q, dq), 0.0, 1e-12)
    # the reflected-inertia diagonal k_r² I_m: with only one rotor, B_ii grows by exactly k_ri² I_mi
    for i in range(3):
        Im_i = np.zeros(3)
        Im_i[i] = Im[i]
        Pi = ArmParams.make(a2=P.a2, a3=P.a3, mass=P.mass, com=P.com, inertia=P.inertia,
                            rotor_inertia=Im_i, gear_ratio=P.gear_ratio, gravity=P.gravity)
        d = dyn.mass_matrix(Pi, q[0]) - dyn.mass_matrix(P0, q[0])
        assert d[i, i] == pytest.approx(kr[i] ** 2 * Im[i], rel=1e-9)


def test_gravity_for_a_horizontal_arm():
    # expected: statics by hand — arm stretched horizontally (q = 0), COMs on the link axes at
    # l2, l3 from their joints: g2 = g0 (m2 l2 + m3 (a2 + l3)), g3 = g0 m3 l3, g1 = 0.
    a2, a3, l2, l3, m = 0.6, 0.4, 0.25, 0.15, (1.0, 3.0, 2.0)
    P = ArmParams.make(a2=a2, a3=a3, mass=m, com=[[0, 0, 0], [l2 - a2, 0, 0], [l3 - a3, 0, 0]],
                       inertia=np.tile(0.01 * np.eye(3), (3, 1, 1)), gravity=9.81)
    np.testing.assert_allclose(dyn.gravity_torque(P, np.zeros(3)),
                               [0.0, 9.81 * (3.0 * l2 + 2.0 * (a2 + l3)), 9.81 * 2.0 * l3], rtol=1e-14)
    # arm straight up (q2 = π/2): no gravity torque about joints 2, 3
    np.testing.assert_allclose(dyn.gravity_torque(P, np.array([0.3, np.pi / 2, 0.0])), 0.0, atol=1e-14)


# ----------------------------------------------------------------- fast sincos
def test_sincos_constants_and_accuracy():
    # expected: π/2 to 300 bits from mpmath; np.sin/np.cos (glibc, correctly rounded to ~0.5 ulp)
    mp = pytest.importorskip("mpmath")
    mp.mp.prec = 300
    assert abs(mp.mpf(cf.PIO2_A) + mp.mpf(cf.PIO2_B) + mp.mpf(cf.PIO2_C) - mp.pi / 2) < mp.mpf(2) ** -120
    x = np.concatenate([np.linspace(-10, 10, 20001), np.random.default_rng(12).uniform(-1e5, 1e5, 5000),
                        np.arange(-64, 65) * np.pi / 4])
    if dyn.HAVE_NUMBA:
        sc = np.array([cf.sincos(v) for v in x[::7]])
        xs = x[::7]
    else:
        sc = np.array([cf.sincos(v) for v in x[::50]])
        xs = x[::50]
    np.testing.assert_allclose(sc[:, 0], np.sin(xs), rtol=0, atol=4e-16)
    np.testing.assert_allclose(sc[:, 1], np.cos(xs), rtol=0, atol=4e-16)
    # the minimax polynomials alone (exact arithmetic on the float64 coefficients) against mpmath's
    # sin and cos on the reduced interval |r| ≤ π/4: 6.5e-18 (sin, relative) and 9.0e-19 (cos), below
    # the 5.9e-17 and 1.1e-18 of the Taylor polynomials to r¹⁵ and r¹⁶ they replaced (the same loop
    # on those coefficients) and well below one ulp (1.1e-16)
    mp.mp.prec = 120
    S = [mp.mpf(c) for c in (cf.S1, cf.S2, cf.S3, cf.S4, cf.S5, cf.S6)]
    C = [mp.mpf(c) for c in (cf.C1, cf.C2, cf.C3, cf.C4, cf.C5, cf.C6)]
    worst_s = worst_c = mp.mpf(0)
    for r in mp.linspace(mp.mpf(1) / 1000, mp.pi / 4, 600):
        u = r * r
        ps = r + r * u * sum(c * u**j for j, c in enumerate(S))
        pc = 1 - u / 2 + u * u * sum(c * u**j for j, c in enumerate(C))
        worst_s = max(worst_s, abs(ps / mp.sin(r) - 1))
        worst_c = max(worst_c, abs(pc - mp.cos(r)))
    assert worst_s < 7e-18 and worst_c < 1e-18, (worst_s, worst_c)


# ----------------------------------------------------------------- bad input
def test_bad_input_gives_clear_errors():
    rng = np.random.default_rng(13)
    P = random_params(rng)
    with pytest.raises(ValueError, match=r"q: expected shape \(\.\.\., 3\)"):
        dyn.mass_matrix(P, np.zeros(4))
    with pytest.raises(ValueError, match="do not broadcast"):
        dyn.inverse_dynamics(P, np.zeros((4, 3)), np.zeros((5, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="wrap the angles"):
        dyn.mass_matrix(P, np.array([[0.0, 2e5, 0.0]]))
    with pytest.raises(ValueError, match="wrap the angles"):
        dyn.inverse_dynamics(P, np.array([0.0, 0.0, -3e5]), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="backend must be"):
        dyn.mass_matrix(P, np.zeros(3), backend="fortran")
    bad = ArmParams.make(a2=0.5, a3=0.5, mass=[1, 1, 1], com=np.zeros((3, 3)),
                         inertia=np.array([[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]] * 3))
    with pytest.raises(ValueError, match="must be symmetric"):
        dyn.mass_matrix(bad, np.zeros(3))
    nan = ArmParams.make(a2=np.nan, a3=0.5, mass=[1, 1, 1], com=np.zeros((3, 3)),
                         inertia=np.tile(np.eye(3), (3, 1, 1)))
    with pytest.raises(ValueError, match="NaN or inf"):
        dyn.gravity_torque(nan, np.zeros(3))
    with pytest.raises(ValueError, match="one parameter set"):
        ref.mass_matrix(stack_params([P, P]), np.zeros(3))


# ----------------------------------------------------------------- the seed's equations
def seed_design(rng: np.random.Generator):
    """The seed's special case as ArmParams (docs/seed-errata.md, "interpretation").

    Link i: mass m_li, COM on the link axis l_i from joint i (link 1: on z0), inertia I_li·𝟙
    about its COM. Motor i: stator point mass m_mi at joint i, rotor inertia I_mi·𝟙 spinning
    about z_{i−1} at k_ri·q̇_i relative to link i−1. Rotor i's inertia transverse to its spin
    axis, I_mi·(𝟙 − z zᵀ), rides rigidly on link i−1; its spin-axis part is ``rotor_inertia``.
    """
    s = {"a2": rng.uniform(0.3, 0.8), "a3": rng.uniform(0.3, 0.8), "ml": rng.uniform(1, 4, 3),
         "mm": rng.uniform(0.5, 2, 3), "Il": rng.uniform(0.01, 0.1, 3), "Im": rng.uniform(1e-4, 1e-3, 3),
         "kr": rng.uniform(5, 50, 3), "g": 9.81}
    s["l2"], s["l3"] = 0.4 * s["a2"], 0.45 * s["a3"]
    h1 = 0.1  # link 1's COM height on z0
    transverse = np.diag([1.0, 1.0, 0.0])
    # body 1 = link 1 + stator 2 (at joint 2 = frame-1 origin) + rotor 2's transverse inertia
    #   frame 1 axes: x1 ⊥ z0, y1 = z0, z1 = joint-2 axis; link-1 COM at height h1 on z0 → (0, h1, 0)
    m1 = s["ml"][0] + s["mm"][1]
    c1 = np.array([0.0, s["ml"][0] * h1 / m1, 0.0])
    I1 = (s["Il"][0] * np.eye(3) + s["Im"][1] * transverse
          + s["ml"][0] * parallel(np.array([0, h1, 0]) - c1) + s["mm"][1] * parallel(-c1))
    # body 2 = link 2 (COM at (l2 − a2, 0, 0)) + stator 3 at joint 3 (frame-2 origin) + rotor 3 transverse
    m2 = s["ml"][1] + s["mm"][2]
    p_l2 = np.array([s["l2"] - s["a2"], 0.0, 0.0])
    c2 = s["ml"][1] * p_l2 / m2
    I2 = (s["Il"][1] * np.eye(3) + s["Im"][2] * transverse
          + s["ml"][1] * parallel(p_l2 - c2) + s["mm"][2] * parallel(-c2))
    # body 3 = link 3
    c3 = np.array([s["l3"] - s["a3"], 0.0, 0.0])
    I3 = s["Il"][2] * np.eye(3)
    P = ArmParams.make(a2=s["a2"], a3=s["a3"], mass=[m1, m2, s["ml"][2]], com=[c1, c2, c3],
                       inertia=[I1, I2, I3], rotor_inertia=s["Im"], gear_ratio=s["kr"], gravity=s["g"])
    return P, s


def parallel(r: np.ndarray) -> np.ndarray:
    """Parallel-axis (Huygens–Steiner) term per unit mass: |r|²𝟙 − r rᵀ."""
    return (r @ r) * np.eye(3) - np.outer(r, r)


def seed_formulas(s: dict, q: np.ndarray) -> dict[str, float]:
    """The seed's B entries and g exactly as printed (its symbols, our numbers)."""
    t1, t2, t3 = q
    c1, s1, c2, s2 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2)
    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
    a2, l2, l3, g = s["a2"], s["l2"], s["l3"], s["g"]
    _, ml2, ml3 = s["ml"]
    _, _, mm3 = s["mm"]
    Il1, Il2, Il3 = s["Il"]
    _, Im2, Im3 = s["Im"]
    _, kr2, kr3 = s["kr"]
    return {
        "B11": (Il1 + Il2 + Im2 + l2**2 * ml2 + Il3 * c23**2 + Il3 * s23**2 + Im3 * c2**2 + Im3 * s2**2
                + ml3 * c1**2 * (l3 * c23 + a2 * c2) ** 2 - l2**2 * ml2 * s2**2
                + ml3 * s1**2 * (l3 * c23 + a2 * c2) ** 2 + a2**2 * mm3 * c1**2 * c2**2),
        "B12": -a2**2 * mm3 * c1 * c2 * s2 * (s1 - s2),
        "B13": 0.0,
        "B22": (Il2 + Il3 + Im3 + Im2 * kr2**2 + a2**2 * ml3 + a2**2 * mm3 + l2**2 * ml2 + l3**2 * ml3
                + 2 * a2 * l3 * ml3 * math.cos(t3)),
        "B23": ml3 * l3**2 + a2 * ml3 * math.cos(t3) * l3 + Im3 * kr3,
        "B33": Im3 * kr3**2 + ml3 * l3**2,
        "g1": 0.0,
        "g2": g * ml3 * (l3 * c23 + a2 * c2) + a2 * g * mm3 * c2 + g * l2 * ml2 * c2,
        "g3": g * l3 * ml3 * c23,
    }


def corrected_formulas(s: dict, q: np.ndarray) -> dict[str, float]:
    """The corrected entries of docs/seed-errata.md for the same special case."""
    _, t2, t3 = q
    c2, c23 = math.cos(t2), math.cos(t2 + t3)
    a2, l2, l3 = s["a2"], s["l2"], s["l3"]
    _, ml2, ml3 = s["ml"]
    mm3 = s["mm"][2]
    Il1, Il2, Il3 = s["Il"]
    Im1, Im2, Im3 = s["Im"]
    kr1, kr2, kr3 = s["kr"]
    return {
        "B11": (kr1**2 * Im1 + Il1 + Il2 + Il3 + Im2 + Im3 + ml2 * l2**2 * c2**2
                + ml3 * (l3 * c23 + a2 * c2) ** 2 + mm3 * a2**2 * c2**2),
        "B12": 0.0,
        "B13": 0.0,
        "B22": (Il2 + Il3 + Im3 + kr2**2 * Im2 + (a2**2 + l3**2 + 2 * a2 * l3 * math.cos(t3)) * ml3
                + a2**2 * mm3 + l2**2 * ml2),
        "B23": Il3 + ml3 * (l3**2 + a2 * l3 * math.cos(t3)) + kr3 * Im3,
        "B33": Il3 + ml3 * l3**2 + kr3**2 * Im3,
    }


def test_seed_mass_matrix_and_gravity_errata():
    # expected: the verified model (this module, checked against Pinocchio and the reference).
    # The seed's printed B11, B12, B23, B33 disagree with it; B13, B22 and g agree. The
    # corrected forms in docs/seed-errata.md agree everywhere. (An error that happened to vanish
    # at one state would not hide: several random states, and the disagreement is asserted.)
    rng = np.random.default_rng(14)
    P, s = seed_design(rng)
    wrong_somewhere = dict.fromkeys(("B11", "B12", "B23", "B33"), False)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 3)
        B = dyn.mass_matrix(P, q)
        g = dyn.gravity_torque(P, q)
        model = {"B11": B[0, 0], "B12": B[0, 1], "B13": B[0, 2], "B22": B[1, 1], "B23": B[1, 2],
                 "B33": B[2, 2], "g1": g[0], "g2": g[1], "g3": g[2]}
        seed = seed_formulas(s, q)
        fixed = corrected_formulas(s, q)
        for k, v in fixed.items():
            assert v == pytest.approx(model[k], rel=1e-12, abs=1e-12), k
        for k in ("B13", "B22", "g1", "g2", "g3"):
            assert seed[k] == pytest.approx(model[k], rel=1e-12, abs=1e-12), k
        for k in wrong_somewhere:
            wrong_somewhere[k] |= abs(seed[k] - model[k]) > 1e-6 * max(1.0, abs(model[k]))
    assert all(wrong_somewhere.values()), wrong_somewhere


def test_seed_coriolis_entries_lack_the_joint_rates():
    # expected: the verified C. The seed prints C entries with no q̇ in them; those that do not
    # depend on its wrong B11/B12 (C13, C22, C23, C31, C32, C33) equal our C at q̇ = (1, 1, 1) —
    # i.e. sums of Christoffel symbols — and so are wrong for any other q̇.
    rng = np.random.default_rng(15)
    P, s = seed_design(rng)
    a2, l3, ml3 = s["a2"], s["l3"], s["ml"][2]
    for _ in range(3):
        t1, t2, t3 = q = rng.uniform(-np.pi, np.pi, 3)
        seed = {
            (0, 2): -(l3 * ml3 * (l3 * math.sin(2 * t2 + 2 * t3) + a2 * math.sin(t3) + a2 * math.sin(2 * t2 + t3))) / 2,
            (1, 1): -a2 * l3 * ml3 * math.sin(t3),
            (1, 2): -2 * a2 * l3 * ml3 * math.sin(t3),
            (2, 0): (l3 * ml3 * (l3 * math.sin(2 * t2 + 2 * t3) + a2 * math.sin(t3) + a2 * math.sin(2 * t2 + t3))) / 2,
            (2, 1): a2 * l3 * ml3 * math.sin(t3),
            (2, 2): 0.0,
        }
        C1 = dyn.coriolis_matrix(P, q, np.ones(3))
        dq = rng.uniform(-5, 5, 3)
        C = dyn.coriolis_matrix(P, q, dq)
        for ij, v in seed.items():
            assert v == pytest.approx(C1[ij], rel=1e-12, abs=1e-12), ij
        # correct forms (docs/seed-errata.md): C22 = −a2 l3 m_l3 s3 q̇3, C23 = −a2 l3 m_l3 s3 (q̇2 + q̇3),
        # C32 = a2 l3 m_l3 s3 q̇2, C13 = seed's C13 · q̇1, C31 = seed's C31 · q̇1
        k = a2 * l3 * ml3 * math.sin(t3)
        np.testing.assert_allclose([C[1, 1], C[1, 2], C[2, 1], C[0, 2], C[2, 0]],
                                   [-k * dq[2], -k * (dq[1] + dq[2]), k * dq[1], seed[(0, 2)] * dq[0],
                                    seed[(2, 0)] * dq[0]], rtol=1e-12, atol=1e-12)
        # C11, C12, C21 from β = B11: ∂β/∂q2 = −(m_l2 l2² + m_m3 a2²) sin 2q2 − 2 m_l3 (l3 c23 + a2 c2)(l3 s23 + a2 s2)
        # and ∂β/∂q3 = −2 m_l3 l3 s23 (l3 c23 + a2 c2) (docs/seed-errata.md)
        l2, ml2, mm3 = s["l2"], s["ml"][1], s["mm"][2]
        c2, s2, c23, s23 = math.cos(t2), math.sin(t2), math.cos(t2 + t3), math.sin(t2 + t3)
        db2 = -(ml2 * l2**2 + mm3 * a2**2) * math.sin(2 * t2) - 2 * ml3 * (l3 * c23 + a2 * c2) * (l3 * s23 + a2 * s2)
        db3 = -2 * ml3 * l3 * s23 * (l3 * c23 + a2 * c2)
        np.testing.assert_allclose([C[0, 0], C[0, 1], C[1, 0]],
                                   [0.5 * (db2 * dq[1] + db3 * dq[2]), 0.5 * db2 * dq[0], -0.5 * db2 * dq[0]],
                                   rtol=1e-12, atol=1e-12)
        # the seed's C11 depends on θ1 (sin 2θ1 terms); nothing in this arm does: it is wrong
        seed_c11 = ((a2**2 * mm3 * math.sin(4 * t2)) / 4 - l3**2 * ml3 * math.sin(2 * t2 + 2 * t3)
                    - (a2**2 * ml3 * math.sin(2 * t2)) / 2 - (a2**2 * mm3 * math.sin(2 * t1)) / 4
                    - (a2**2 * mm3 * math.sin(2 * t2)) / 4 - (a2**2 * mm3 * math.sin(2 * t1 + 2 * t2)) / 4
                    - (l2**2 * ml2 * math.sin(2 * t2)) / 2 - (a2 * l3 * ml3 * math.sin(t3)) / 2
                    - (3 * a2 * l3 * ml3 * math.sin(2 * t2 + t3)) / 2)
        assert abs(seed_c11 - C1[0, 0]) > 1e-6


def test_seed_link3_jacobian_sign_and_inverse_kinematics():
    # expected: the reference's DH forward kinematics. The seed's J_G^{l3} first column has
    # +s1(l3 c23 + a2 c2) in row 1; the COM velocity from q̇1 says −s1(...). The seed's
    # inverse kinematics (θ1 = atan2, cos θ3, sin/cos θ2) is right: it recovers q.
    rng = np.random.default_rng(16)
    P, s = seed_design(rng)
    a2, a3, l3 = s["a2"], s["a3"], s["l3"]
    t1, t2, t3 = q = np.array([0.7, 0.4, -0.9])
    h = 1e-30
    qc = q.astype(complex)
    qc[0] += 1j * h
    T = ref.dh_frames(P, qc)[3]
    com3 = T[:3, 3] + T[:3, :3] @ P.com[2]
    dcom_dq1 = com3.imag / h
    c1, s1, c2, c23 = math.cos(t1), math.sin(t1), math.cos(t2), math.cos(t2 + t3)
    seed_col1 = np.array([s1 * (l3 * c23 + a2 * c2), c1 * (l3 * c23 + a2 * c2), 0.0])
    fixed_col1 = np.array([-s1 * (l3 * c23 + a2 * c2), c1 * (l3 * c23 + a2 * c2), 0.0])
    np.testing.assert_allclose(dcom_dq1, fixed_col1, atol=1e-14)
    assert abs(seed_col1[0] - dcom_dq1[0]) > 0.1
    # inverse kinematics of the wrist point (seed's formulas), elbow sign of the true θ3
    p = ref.dh_frames(P, q)[3][:3, 3]
    x, y, z = p
    th1 = math.atan2(y, x)
    c3 = (x * x + y * y + z * z - a2**2 - a3**2) / (2 * a2 * a3)
    s3 = -math.sqrt(1 - c3 * c3)
    rho = math.hypot(x, y)
    r2 = x * x + y * y + z * z
    s2 = ((a2 + a3 * c3) * z - a3 * s3 * rho) / r2
    c2_ = ((a2 + a3 * c3) * rho + a3 * s3 * z) / r2
    np.testing.assert_allclose([th1, math.atan2(s2, c2_), math.atan2(s3, c3)], q, atol=1e-12)


# ----------------------------------------------------------------- the prepared model
def test_prepared_model_gives_the_same_results_as_the_params():
    # the same kernels run either way: results must be bit-identical, batched and single-state
    rng = np.random.default_rng(21)
    P = random_params(rng)
    M = dyn.DynamicsModel(P)
    assert dyn.prepare(M) is M and dyn.prepare(P) is not M and M.params is P
    q, dq, x = rng.uniform(-2, 2, (3, 50, 3))
    for f, args in ((dyn.mass_matrix, (q,)), (dyn.coriolis_matrix, (q, dq)), (dyn.coriolis_vector, (q, dq)),
                    (dyn.gravity_torque, (q,)), (dyn.potential_energy, (q,)), (dyn.kinetic_energy, (q, dq)),
                    (dyn.friction_torque, (dq,)), (dyn.inverse_dynamics, (q, dq, x)),
                    (dyn.forward_dynamics, (q, dq, x))):
        np.testing.assert_array_equal(f(M, *args), f(P, *args), err_msg=f.__name__)
        np.testing.assert_array_equal(f(M, *(a[0] for a in args)), f(P, *(a[0] for a in args)), err_msg=f.__name__)
    sym = [float(v) for v in dyn.inverse_dynamics_expression(M, q[0], dq[0], x[0], sin=math.sin, cos=math.cos)]
    np.testing.assert_allclose(sym, dyn.inverse_dynamics(M, q[0], dq[0], x[0], friction=False), rtol=1e-12)


def test_prepared_model_is_immutable_and_holds_no_module_state():
    import pickle

    rng = np.random.default_rng(22)
    P = stack_params([random_params(rng), random_params(rng)])
    M = dyn.prepare(P)
    assert M.batch_shape == (2,) and M.lumped.shape == (2, cf.N_LUMPED) and M.lumped_rows.shape == (2, cf.N_LUMPED)
    with pytest.raises(AttributeError, match="immutable"):
        M.lumped = np.zeros(cf.N_LUMPED)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        M.lumped[0, 0] = 1.0
    # no id()-keyed cache left behind in the module
    assert not [k for k, v in vars(dyn).items() if isinstance(v, dict) and not k.startswith("__")]
    again = pickle.loads(pickle.dumps(M))
    np.testing.assert_array_equal(again.lumped, M.lumped)
    with pytest.raises(TypeError, match="must be an ArmParams"):
        dyn.mass_matrix("arm", np.zeros(3))  # type: ignore[arg-type]
