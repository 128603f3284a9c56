"""Benchmark: pitchbot.arm.dynamics against Pinocchio called per state from Python.

Two sections, each measured in one run against Pinocchio, after a warm-up call that also
triggers numba's JIT:

* batched: time per state of inverse dynamics and the mass matrix (numba and numpy backends,
  batch 10⁵ and 10³, on a prepared :class:`~pitchbot.arm.dynamics.DynamicsModel`) against
  Pinocchio's ``rnea``/``crba`` in a Python loop over the same states, and the slow reference;
  with what bounds the batched figures, in the same rounds: the memory floor (the same bytes
  streamed in and out, no arithmetic, :func:`floor_kernels`) and the kernels on a batch of
  2048 states that stays in cache (the compute floor). The numpy rows alternate with
  Pinocchio's loop in rounds of their own (see the comment in :func:`main`);
* single state: ns per call of the raw compiled one-state kernel, the core call on a prepared
  model (``dynamics.inverse_dynamics(model, q, dq, ddq)``, ``dynamics.mass_matrix(model, q)``),
  :meth:`Arm.inverse_dynamics` / :meth:`Arm.mass_matrix` of the default design, and
  Pinocchio's ``rnea``/``crba``; with the ratios Arm / core call (target ≤ 1.5) and
  Arm / Pinocchio.

Each timing is the median of several rounds; within a round every contender is timed once,
in an order reversed every other round, so a slow spell of the shared machine falls on all
of them alike (``time.perf_counter``). The load average before and after the run is printed
and saved: on the shared 2-core machine it moves every figure, the ratios least.

``--cpu-time`` times every contender by this thread's CPU time (``time.thread_time``)
instead of wall time: every contender here is single-threaded, and on a loaded machine CPU
time leaves out the slices the OS gives other processes, which wall time charges at random
(not with ``--prange``, whose worker threads it would not see).

``--prange`` adds the batched kernels' loop over blocks of states written with
``numba.prange`` (``parallel=True``, threads = numba's default, the machine's cores) from the
same public per-state expressions, against the serial kernels in the same rounds. It compiles
for about half a minute, and is not the default because it is slower on a loaded machine.

    python benchmarks/bench_dynamics.py           # about 15 s
    python benchmarks/bench_dynamics.py --quick   # smoke run, a few seconds
    python benchmarks/bench_dynamics.py --quick --cpu-time
    python benchmarks/bench_dynamics.py --quick --prange
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np
from common import TARGETS, Row, alternate, repeat, report

from pitchbot.arm import closed_form as cf
from pitchbot.arm import dynamics as dyn
from pitchbot.arm import dynamics_reference as ref
from pitchbot.arm.design import Arm
from pitchbot.arm.params import ArmParams


def design() -> ArmParams:
    """A plausible pitching arm: 0.35 m upper arm, 0.45 m forearm + hand, geared motors."""
    return ArmParams.make(
        a2=0.35, a3=0.45, mass=[4.0, 3.0, 1.5],
        com=[[0.0, 0.05, 0.0], [-0.18, 0.01, 0.0], [-0.25, 0.0, 0.01]],
        inertia=[np.diag([0.02, 0.015, 0.02]), np.diag([0.004, 0.04, 0.04]), np.diag([0.002, 0.03, 0.03])],
        rotor_inertia=[1.2e-4, 1.2e-4, 6e-5], gear_ratio=[50.0, 50.0, 20.0],
        viscous=[0.5, 0.5, 0.2], coulomb=[1.0, 1.0, 0.5])


def pinocchio_model(P: ArmParams):
    """Pinocchio model of the same arm (see tests/test_dynamics_pinocchio.py), armature k_r²·I_m."""
    import pinocchio as pin

    def rot_x(a: float) -> np.ndarray:
        return np.array([[1.0, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])

    model = pin.Model()
    X = [pin.SE3(rot_x(al), np.array([a, 0.0, 0.0]))
         for al, a in zip((np.pi / 2, 0.0, 0.0), (0.0, float(P.a2), float(P.a3)))]
    parent = 0
    for i in range(3):
        parent = model.addJoint(parent, pin.JointModelRZ(), pin.SE3.Identity() if i == 0 else X[i - 1], f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia(float(P.mass[i]), P.com[i].copy(), P.inertia[i].copy()), X[i])
    model.gravity = pin.Motion(np.array([0.0, 0.0, -float(P.gravity)]), np.zeros(3))
    model.armature = P.gear_ratio**2 * P.rotor_inertia
    return pin, model, model.createData()


def prange_kernels() -> tuple[Callable[..., None], Callable[..., None]]:
    """τ and B over a batch, one shared design, blocks of states spread over threads by prange.

    The serial kernels' structure (sincos of a block first, then the closed form per state)
    written with public names of :mod:`pitchbot.arm.closed_form`; friction as in
    ``inverse_dynamics_kernel``. No angle check: the benchmark's angles are within ±π.
    """
    import numba

    block = cf.BLOCK
    par = numba.njit(error_model="numpy", fastmath={"contract", "reassoc", "nsz", "arcp"}, parallel=True)
    id_terms, mm_terms, trig_block, sign = cf.inverse_dynamics_terms_jit, cf.mass_matrix_terms_jit, cf.trig_block, cf.sign

    @par
    def tau(pn, fv, fc, q, dq, ddq, out):  # pragma: no cover - compiled
        n_all = q.shape[0]
        for b in numba.prange((n_all + block - 1) // block):
            n0 = b * block
            n1 = min(n_all, n0 + block)
            t = np.empty((6, block))
            trig_block(q, n0, n1, t)  # the serial kernels' own block of cos, sin (and the angle check)
            for n in range(n0, n1):
                i = n - n0
                v1, v2, v3 = dq[n, 0], dq[n, 1], dq[n, 2]
                t1, t2, t3 = id_terms(pn, t[0, i], t[1, i], t[2, i], t[3, i], v1, v2, v3, ddq[n, 0], ddq[n, 1], ddq[n, 2])
                out[n, 0] = t1 + fv[0] * v1 + fc[0] * sign(v1)
                out[n, 1] = t2 + fv[1] * v2 + fc[1] * sign(v2)
                out[n, 2] = t3 + fv[2] * v3 + fc[2] * sign(v3)

    @par
    def mass(pn, q, out):  # pragma: no cover - compiled
        n_all = q.shape[0]
        for b in numba.prange((n_all + block - 1) // block):
            n0 = b * block
            n1 = min(n_all, n0 + block)
            t = np.empty((6, block))
            trig_block(q, n0, n1, t)  # the serial kernels' own block of cos, sin (and the angle check)
            for n in range(n0, n1):
                i = n - n0
                b11, b12, b13, b22, b23, b33 = mm_terms(pn, t[0, i], t[1, i], t[2, i], t[3, i])
                out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = b11, b12, b13
                out[n, 1, 0], out[n, 1, 1], out[n, 1, 2] = b12, b22, b23
                out[n, 2, 0], out[n, 2, 1], out[n, 2, 2] = b13, b23, b33

    return tau, mass


def floor_kernels() -> tuple[Callable[..., None], Callable[..., None]]:
    """Memory floors: stream the bytes of τ and B (in and out, flat (3N,) / (9N,)) with no arithmetic.

    τ reads q, dq, ddq (72 B a state) and writes 24 B; B reads q (24 B) and writes 72 B. These
    loops move the same bytes in contiguous, vectorised streams (for B one stream in and three
    out, 3N values each, as the (3, 3, N) block that ``closed_form.mass_matrix_flat_kernel``
    writes), so a kernel that computes can approach them but not beat them.
    """
    import numba

    @numba.njit(error_model="numpy")
    def stream_tau(q, dq, ddq, out):  # pragma: no cover - compiled
        for k in range(q.shape[0]):
            out[k] = q[k] + dq[k] + ddq[k]

    @numba.njit(error_model="numpy")
    def stream_b(q, out):  # pragma: no cover - compiled
        m = q.shape[0]
        for j in range(m):
            v = q[j]
            out[j] = v
            out[m + j] = v
            out[2 * m + j] = v

    return stream_tau, stream_b


def dispatch_floor() -> Callable[..., bool]:
    """A compiled function of the raw τ kernel's five arrays that does no dynamics: with its
    ``np.empty(3)``, the least a call from Python into a Numba kernel costs (what bounds the
    single-state figures)."""
    import numba

    @numba.njit
    def touch(p: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, out: np.ndarray) -> bool:
        out[0] = p[0] + q[0] + dq[0] + ddq[0]
        return True

    return touch  # type: ignore[no-any-return]


def single_state(n_calls: int, n_rounds: int, clock: Callable[[], float]) -> dict[str, float]:
    """The single-state section: kernel, core call, Arm method and Pinocchio, ns per call."""
    arm = Arm.default()
    model = arm.dynamics_model()
    rng = np.random.default_rng(1)
    q, dq, ddq = rng.uniform(-np.pi, np.pi, (3, 3))
    dq *= 10.0
    P, packed = model.params, model.packed
    c: dict[str, Callable[[], object]] = {}
    if dyn.HAVE_NUMBA:
        k_tau, k_b = cf.single_state_kernel("inverse_dynamics"), cf.single_state_kernel("mass_matrix")
        c["kernel tau"] = lambda: k_tau(packed, q, dq, ddq, np.empty(3))
        c["kernel B"] = lambda: k_b(packed, q, np.empty((3, 3)))
        floor = dispatch_floor()
        c["floor"] = lambda: floor(packed, q, dq, ddq, np.empty(3))
    c["core tau"] = lambda: dyn.inverse_dynamics(model, q, dq, ddq)
    c["core B"] = lambda: dyn.mass_matrix(model, q)
    c["Arm tau"] = lambda: arm.inverse_dynamics(q, dq, ddq)
    c["Arm B"] = lambda: arm.mass_matrix(q)
    try:
        pin, pmodel, pdata = pinocchio_model(P)
    except ImportError:
        pin = None
    if pin is not None:
        c["pinocchio rnea"] = lambda: pin.rnea(pmodel, pdata, q, dq, ddq)
        c["pinocchio crba"] = lambda: pin.crba(pmodel, pdata, q)
    for f in c.values():
        f()
    t = {k: v / n_calls for k, v in alternate({k: repeat(f, n_calls) for k, f in c.items()}, n_rounds, clock=clock).items()}
    print(f"\nsingle state, default design (Arm.default()), median of {n_rounds} rounds of {n_calls} calls:")
    labels = {"kernel tau": "inverse_dynamics_into + np.empty (raw kernel)",
              "core tau": "dynamics.inverse_dynamics(model, ...)",
              "Arm tau": "Arm.inverse_dynamics(q, dq, ddq)", "pinocchio rnea": "pinocchio.rnea",
              "kernel B": "mass_matrix_into + np.empty (raw kernel)", "core B": "dynamics.mass_matrix(model, q)",
              "Arm B": "Arm.mass_matrix(q)", "pinocchio crba": "pinocchio.crba",
              "floor": "a Numba call of the same 5 arrays, no dynamics"}
    if "floor" in t:
        print(f"  {labels['floor']:46s} {t['floor'] * 1e9:8.0f} ns")
    for kind, pin_key in (("tau", "pinocchio rnea"), ("B", "pinocchio crba")):
        for key in (f"kernel {kind}", f"core {kind}", f"Arm {kind}", pin_key):
            if key in t:
                print(f"  {labels[key]:46s} {t[key] * 1e9:8.0f} ns")
        arm_t = t[f"Arm {kind}"]
        line = f"  Arm / core call {arm_t / t[f'core {kind}']:.2f} (target <= 1.5)"
        if f"kernel {kind}" in t:
            line += f", Arm / raw kernel {arm_t / t[f'kernel {kind}']:.2f}"
        if pin_key in t:
            line += f", Arm / Pinocchio {arm_t / t[pin_key]:.2f}"
        print(line)
    return t


def numba_threads() -> int:
    import numba
    return int(numba.get_num_threads())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short smoke run (small batches, 7 rounds)")
    ap.add_argument("--prange", action="store_true", help="also time prange (parallel=True) batch loops")
    ap.add_argument("--cpu-time", action="store_true", help="time by this thread's CPU time, not wall time")
    args = ap.parse_args(argv)
    if args.cpu_time and args.prange:
        ap.error("--cpu-time does not see prange's worker threads: time --prange by wall time")
    clock = time.thread_time if args.cpu_time else time.perf_counter
    big, small, n_rounds, n_single_rounds, n_single, n_pin, n_ref = (
        (10_000, 1_000, 7, 41, 300, 5_000, 20) if args.quick else (100_000, 1_000, 7, 101, 1_000, 50_000, 200))
    # single state: many short rounds (a few hundred µs each, under the OS's time slice) so the
    # median drops the rounds in which another process got the core
    load_before = os.getloadavg()

    P = design()
    M = dyn.DynamicsModel(P)  # prepared once, as every caller should
    rng = np.random.default_rng(0)
    q, dq, ddq = rng.uniform(-np.pi, np.pi, (3, big, 3))
    dq *= 10.0

    t0 = time.perf_counter()
    for backend in ("auto", "numpy"):  # warm up (numba JIT, or loading its cache)
        dyn.inverse_dynamics(M, q[:10], dq[:10], ddq[:10], backend=backend)
        dyn.mass_matrix(M, q[:10], backend=backend)
    dyn.inverse_dynamics(M, q[0], dq[0], ddq[0])
    dyn.mass_matrix(M, q[0])
    warm = time.perf_counter() - t0

    # batched section: Pinocchio's loop and our batches alternate within each round
    contenders: dict[str, Callable[[], object]] = {}
    per_state: dict[str, int] = {}
    have_pin = True
    try:
        pin, model, data = pinocchio_model(P)
    except ImportError:
        have_pin = False
    if have_pin:
        Q, V, A = list(q[:n_pin]), list(dq[:n_pin]), list(ddq[:n_pin])

        def pin_rnea() -> None:
            for a, b, c in zip(Q, V, A):
                pin.rnea(model, data, a, b, c)

        def pin_crba() -> None:
            for a in Q:
                pin.crba(model, data, a)

        contenders["pinocchio rnea, Python loop"], per_state["pinocchio rnea, Python loop"] = pin_rnea, n_pin
        contenders["pinocchio crba, Python loop"], per_state["pinocchio crba, Python loop"] = pin_crba, n_pin
        q1, v1, a1 = q[0].copy(), dq[0].copy(), ddq[0].copy()
        # sanity: the two libraries agree on this design (up to the rotor terms armature lacks)
        extra = np.array([[0, 0, 0], [0, 1.0, P.gear_ratio[2]], [0, P.gear_ratio[2], 0]]) * P.rotor_inertia[2]
        err = np.abs(dyn.inverse_dynamics(M, q1, v1, a1, friction=False)
                     - pin.rnea(model, data, q1, v1, a1) - extra @ a1).max()
    keys: list[tuple[str, str]] = []
    slow: dict[str, Callable[[], object]] = {}  # the numpy backend: timed in rounds of its own, see below
    for n in (big, small):
        qs, dqs, ddqs = q[:n], dq[:n], ddq[:n]
        calls = max(1, big // n)  # time several calls of a small batch: each timing covers ~big states
        for backend in (["numba"] if dyn.HAVE_NUMBA else []) + ["numpy"]:
            def run_id(qs=qs, dqs=dqs, ddqs=ddqs, backend=backend, calls=calls) -> None:
                for _ in range(calls):
                    dyn.inverse_dynamics(M, qs, dqs, ddqs, backend=backend)

            def run_mm(qs=qs, backend=backend, calls=calls) -> None:
                for _ in range(calls):
                    dyn.mass_matrix(M, qs, backend=backend)

            for label, fn, key in ((f"inverse_dynamics {backend}, batch {n}", run_id, "rnea"),
                                   (f"mass_matrix      {backend}, batch {n}", run_mm, "crba")):
                (slow if backend == "numpy" else contenders)[label], per_state[label] = fn, n * calls
                keys.append((label, key))
    if dyn.HAVE_NUMBA:
        # mass_matrix returns a view of the (3, 3, N) block its kernel writes: what C order costs on
        # top. In the numpy rows' rounds: its second 7 MB array page-faults the next ones, as theirs do.
        def run_mm_c(qs=q) -> None:
            np.ascontiguousarray(dyn.mass_matrix(M, qs))

        label = f"mass_matrix numba + C order, batch {big}"
        slow[label], per_state[label] = run_mm_c, big
        keys.append((label, "crba"))
    floors: list[tuple[str, str]] = []
    if dyn.HAVE_NUMBA:
        # what bounds the batched kernels: the same bytes streamed (memory), and the kernels on a
        # batch that stays in cache (2048 states, 200 kB: L2), called big // 2048 times (compute)
        stream_tau, stream_b = floor_kernels()
        flat = [a.reshape(-1) for a in (q, dq, ddq)]
        stream_tau(*flat, np.empty(3 * big))
        stream_b(flat[0], np.empty(9 * big))
        hot, reps = 2048, max(1, big // 2048)
        pk, pl = M.packed.copy(), M.lumped.copy()
        hot_q, hot_dq, hot_ddq = (a[:hot].reshape(-1).copy() for a in (q, dq, ddq))
        hot_t, hot_b = np.empty(3 * hot), np.empty(9 * hot)

        def hot_tau() -> None:
            for _ in range(reps):
                cf.inverse_dynamics_flat_kernel(pk, hot_q, hot_dq, hot_ddq, hot_t)

        def hot_mass() -> None:
            for _ in range(reps):
                cf.mass_matrix_flat_kernel(pl, hot_q, hot_b)

        hot_tau()
        hot_mass()
        for label, fn, n_states, key in (
                ("memory floor tau: 72 B in, 24 B out", lambda: stream_tau(*flat, np.empty(3 * big)), big, "rnea"),
                ("memory floor B:   24 B in, 72 B out", lambda: stream_b(flat[0], np.empty(9 * big)), big, "crba"),
                (f"tau kernel, {hot} states in cache", hot_tau, hot * reps, "rnea"),
                (f"B kernel,   {hot} states in cache", hot_mass, hot * reps, "crba")):
            contenders[label], per_state[label] = fn, n_states
            floors.append((label, key))
    if args.prange and dyn.HAVE_NUMBA:
        t0 = time.perf_counter()
        tau_par, mass_par = prange_kernels()
        out_t, out_b = np.empty((big, 3)), np.empty((big, 3, 3))
        tau_par(M.lumped, M.viscous, M.coulomb, q, dq, ddq, out_t)
        mass_par(M.lumped, q, out_b)
        prange_compile = time.perf_counter() - t0
        # the same numbers as the serial kernels (same expressions, same order per state)
        prange_err = max(np.abs(out_t - dyn.inverse_dynamics(M, q, dq, ddq)).max(),
                         np.abs(out_b - dyn.mass_matrix(M, q)).max())
        for label, fn, key in ((f"inverse_dynamics prange, batch {big}", lambda: tau_par(
                M.lumped, M.viscous, M.coulomb, q, dq, ddq, out_t), "rnea"),
                               (f"mass_matrix      prange, batch {big}", lambda: mass_par(M.lumped, q, out_b), "crba")):
            contenders[label], per_state[label] = fn, big
            keys.append((label, key))
    med = alternate(contenders, n_rounds, clock=clock)
    t = {k: v / per_state[k] for k, v in med.items()}
    # The numpy backend alternates with Pinocchio's loops in rounds of its own: its temporaries
    # (hundreds of MB at 1e5 states) make glibc hand memory back to the OS, and in shared rounds the
    # numba kernels' next output page-faulted (measured: 570 faults, about 1 ms, per mass_matrix
    # call at 1e5 states), a cost of the numpy rows, not of the kernels.
    pin_loops = {k: f for k, f in contenders.items() if k.startswith("pinocchio")}
    t_np = {k: v / per_state[k] for k, v in alternate({**pin_loops, **slow}, n_rounds, clock=clock).items()}
    t.update({k: t_np[k] for k in slow})
    base_np = {"rnea": t_np.get("pinocchio rnea, Python loop"), "crba": t_np.get("pinocchio crba, Python loop")}
    t_ref = alternate({"ref": lambda: [ref.inverse_dynamics(P, q[i], dq[i], ddq[i]) for i in range(n_ref)]},
                   1, clock=clock)["ref"] / n_ref

    print(f"pitchbot.arm.dynamics benchmark ({'quick' if args.quick else 'full'}; numba: {dyn.HAVE_NUMBA}; "
          f"clock: {'thread CPU time' if args.cpu_time else 'wall'}; "
          f"warm-up incl. JIT/cache load {warm:.2f} s)")
    print(f"\nbatched, median of {n_rounds} rounds; Pinocchio loop over {n_pin} states timed in the same rounds "
          f"(numpy rows: in rounds of their own, again with Pinocchio's loop):")
    print(f"{'':42s} {'per state':>12s}  {'Pinocchio time / ours':>22s}")
    base = {"rnea": t.get("pinocchio rnea, Python loop"), "crba": t.get("pinocchio crba, Python loop")}
    for label in ("pinocchio rnea, Python loop", "pinocchio crba, Python loop"):
        if label in t:
            print(f"{label:42s} {t[label] * 1e9:9.1f} ns")
    for label, key in keys + floors + [("reference inverse_dynamics (slow)", "rnea")]:
        tt = t_ref if label.startswith("reference") else t[label]
        b = base_np if label in slow else base
        ratio = f"{b[key] / tt:10.1f}x vs {key}" if b.get(key) else ""
        print(f"{label:42s} {tt * 1e9:9.1f} ns  {ratio}")
    if have_pin:
        print(f"check: |tau_pitchbot - (rnea + Siciliano rotor terms)| = {err:.2e} N·m")
    if args.prange and dyn.HAVE_NUMBA:
        print(f"prange: {numba_threads()} threads, compile {prange_compile:.1f} s, "
              f"largest difference from the serial kernels {prange_err:.1e}")
    ts = single_state(n_single, n_single_rounds, clock)
    load_after = os.getloadavg()
    print(f"\nload average (1, 5, 15 min) before {', '.join(f'{x:.2f}' for x in load_before)}, "
          f"after {', '.join(f'{x:.2f}' for x in load_after)} on {os.cpu_count()} CPUs")

    rows = []
    for key, label, pin_label in (("batched_id", f"inverse_dynamics numba, batch {big}", "pinocchio rnea, Python loop"),
                                  ("batched_mm", f"mass_matrix      numba, batch {big}", "pinocchio crba, Python loop")):
        ours, theirs = t.get(label), t.get(pin_label)
        if ours is None:
            continue
        ratio = theirs / ours if theirs else None
        rows.append(Row(key, "ns/state", ours * 1e9, theirs and theirs * 1e9, ratio, TARGETS[key],
                        None if ratio is None else ratio >= 100.0, f"batch {big}, median of {n_rounds}"))
    for key, ours_k, pin_k in (("single_id", "Arm tau", "pinocchio rnea"), ("single_mm", "Arm B", "pinocchio crba")):
        theirs = ts.get(pin_k)
        ratio = theirs / ts[ours_k] if theirs else None
        rows.append(Row(key, "ns/call", ts[ours_k] * 1e9, theirs and theirs * 1e9, ratio, TARGETS[key],
                        None if ratio is None else ratio >= 1.0, "Arm.default(), one state"))
    if "floor" in ts:
        theirs = ts.get("pinocchio rnea")
        rows.append(Row("single_dispatch_floor", "ns/call", ts["floor"] * 1e9, theirs and theirs * 1e9,
                        theirs and theirs / ts["floor"],
                        note="a Numba call of the raw kernel's 5 arrays + np.empty(3), no dynamics, against "
                             "pinocchio.rnea: what bounds single_id and single_mm"))
    for (label, key), figure in zip(floors, ("batched_id_memory_floor", "batched_mm_memory_floor",
                                             "batched_id_in_cache", "batched_mm_in_cache")):
        theirs = base.get(key)
        rows.append(Row(figure, "ns/state", t[label] * 1e9, theirs and theirs * 1e9, theirs and theirs / t[label],
                        note=label + ": what bounds the batched figure"))
    rows.append(Row("dynamics_first_call", "s", warm, note="warm-up incl. numba JIT or cache load, not in the medians"))
    report("dynamics", "pitchbot.arm.dynamics against Pinocchio", rows, quick=args.quick, numba=dyn.HAVE_NUMBA,
           clock="thread_time" if args.cpu_time else "perf_counter", load_before=load_before, load_after=load_after,
           per_state_ns={k: v * 1e9 for k, v in t.items()}, single_state_ns={k: v * 1e9 for k, v in ts.items()})


if __name__ == "__main__":
    main()
