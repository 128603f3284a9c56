"""Monte Carlo throughput: pitches per second on one process, on all cores and on a local Dask cluster.

One pitch (typical right-handed batter, zone 1, 100 mph) is planned once; then the same
Monte Carlo (default uncertainty, open-loop release simulator, same seed) runs

1. in this process (the baseline),
2. on local processes, one per core (:func:`pitchbot.analysis.cluster.process_pool`, a spawned
   :class:`concurrent.futures.ProcessPoolExecutor` with one Numba thread per process),
3. on a ``dask.distributed.LocalCluster`` with one single-threaded worker per core,

and the pitches per second of each are printed with the ratio to the baseline measured in the
same run: the one-process run and the warm process pool alternate round by round (median).
Every run is checked to give the same plate locations (the seed fixes the result, not the
worker count). Process start-up (worker imports, Numba compilation) is timed separately from
the steady state (the pool's first run). Note that the baseline is not single-threaded: its
compiled kernels (the flight, the limit check) run Numba-parallel over the batch on every core
of this process. So a third contender, alternated with the two, is the same process on one
Numba thread: the pool's workers do that work each, so two of them can reach at best
2 × (baseline time) / (one-thread time) against the baseline (Amdahl's bound, printed as
``montecarlo_bound``), and the pool against one thread (``montecarlo_process_scaling``, ideally
2) says how much the processes themselves lose. These need the machine otherwise idle: Linux
shares the CPU between sessions (``sched_autogroup``), not processes, so while another job runs
two processes get about the share one gets; the share of the CPU other jobs used just before
and after the rounds is printed and saved (``busy_elsewhere``). The full run also compares the per-pitch CPU cost of 10⁵ and 10⁶ runs with that of 10⁴ (issue 15
asks it flat up to 10⁶; the 10⁶ run takes minutes); ``--quick`` skips that and the Dask cluster.

``--matrix`` also times the full verification matrix (shipped roster × zones 1–9 × 80/90/100 mph).

Run: ``python benchmarks/bench_montecarlo.py`` (``--quick``: fewer pitches).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import TARGETS, Row, alternate, report

from pitchbot.analysis.cluster import cpu_count, process_pool
from pitchbot.analysis.montecarlo import run_monte_carlo
from pitchbot.analysis.uncertainty import Uncertainty
from pitchbot.arm.design import Arm
from pitchbot.field.batter import load_roster
from pitchbot.planning.planner import plan


def _timed(fn, *args, **kwargs):  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t


def _busy_elsewhere(seconds: float = 1.0) -> float:
    """Fraction of the machine's CPU time other jobs use while this process sleeps ``seconds`` (Linux
    ``/proc/stat``; NaN elsewhere)."""
    def snapshot() -> tuple[int, int]:
        with open("/proc/stat", encoding="ascii") as f:
            ticks = [int(x) for x in f.readline().split()[1:]]
        return sum(ticks), ticks[3] + ticks[4]  # all, idle + iowait

    try:
        total0, idle0 = snapshot()
        time.sleep(seconds)
        total1, idle1 = snapshot()
    except OSError:
        return float("nan")
    return 1.0 - (idle1 - idle0) / max(total1 - total0, 1)


def _one_numba_thread(fn):  # type: ignore[no-untyped-def]
    """``fn`` run with this process's Numba kernels on one thread, as each pool worker runs them."""
    import numba

    def run() -> None:
        before = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            fn()
        finally:
            numba.set_num_threads(before)
    return run


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="2000 pitches instead of 20000")
    ap.add_argument("--matrix", action="store_true", help="also time the full verification matrix")
    args = ap.parse_args(argv)
    n = 2000 if args.quick else 20000
    chunk = 500 if args.quick else 2500
    cores = cpu_count()
    p = plan(Arm.default(), batter=load_roster()["typical_r"], target=1, speed_mph=100.0)
    u = Uncertainty.default()
    run_monte_carlo(p, u, 200, seed=0)  # compile and warm the caches of this process

    busy_before = _busy_elsewhere()
    n_rounds = 3
    with process_pool(cores) as pool:
        _, start = _timed(run_monte_carlo, p, u, n, seed=1, chunk_size=chunk, cluster=pool)
        outs: dict = {}
        t = alternate({"one": lambda: outs.__setitem__("one", run_monte_carlo(p, u, n, seed=1, chunk_size=chunk)),
                       "one_thread": _one_numba_thread(
                           lambda: outs.__setitem__("one_thread", run_monte_carlo(p, u, n, seed=1, chunk_size=chunk))),
                       "pool": lambda: outs.__setitem__("pool", run_monte_carlo(p, u, n, seed=1, chunk_size=chunk,
                                                                                cluster=pool))}, n_rounds)
    t1, t1t, tp = t["one"], t["one_thread"], t["pool"]
    base = outs["one"]
    rows_txt = [("1 process", t1, None), ("1 process, one Numba thread", t1t, None),
                (f"{cores} local processes (warm pool)", tp, start)]
    same = [np.array_equal(outs[k].outputs["plate_x"], base.outputs["plate_x"], equal_nan=True)
            for k in ("one_thread", "pool")]
    try:
        if args.quick:
            raise ImportError("skipped in --quick")
        from distributed import Client, LocalCluster
    except ImportError as exc:
        print(f"no Dask cluster figure ({exc}; needs pip install 'dask[distributed]')")
    else:
        # one Numba thread per worker too (set before the worker starts, so before Numba loads)
        with LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=40, env={"NUMBA_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
            _, dstart = _timed(run_monte_carlo, p, u, n, seed=1, chunk_size=chunk, cluster=client)
            dask_res, td = _timed(run_monte_carlo, p, u, n, seed=1, chunk_size=chunk, cluster=client)
        rows_txt.append((f"Dask LocalCluster, {cores} workers", td, dstart))
        same.append(np.array_equal(dask_res.outputs["plate_x"], base.outputs["plate_x"], equal_nan=True))

    print(f"Monte Carlo, open-loop release, default uncertainty: {n} pitches in chunks of {chunk}, {cores} cores")
    print(f"{'where':<40s} {'time s':>8s} {'pitches/s':>10s} {'vs 1 process':>12s} {'first run s':>11s}")
    for name, tt, first in rows_txt:
        print(f"{name:<40s} {tt:8.2f} {n / tt:10.0f} {t1 / tt:12.2f} {'' if first is None else f'{first:11.2f}'}")
    print(f"same result on every path: {all(same)}")
    busy = (busy_before, _busy_elsewhere())
    if max(busy) > 0.25:
        # Linux shares the CPU between sessions (sched_autogroup), not processes: while another
        # session keeps cores busy, this one's processes together get about the share one gets
        print(f"other jobs used {busy[0]:.0%} and {busy[1]:.0%} of the machine just before and after the rounds: "
              "the 2-process figures say little (the scheduler shares the CPU between sessions, not processes)")
    rows = [Row("montecarlo", "pitches/s", n / tp, n / t1, t1 / tp, TARGETS["montecarlo"], t1 / tp >= 1.8,
                f"{cores} processes against one, {n} pitches, median of {n_rounds} alternated rounds"),
            Row("montecarlo_bound", "x", cores * t1 / t1t,
                note=f"what {cores} processes can reach against one at perfect scaling: {cores} x (one process, "
                     f"{t1:.2f} s) / (one process on one Numba thread, {t1t:.2f} s), same rounds"),
            Row("montecarlo_process_scaling", "x", t1t / tp,
                note=f"{cores} processes against one process on one Numba thread (ideal {cores}), same rounds"),
            Row("montecarlo_pool_first_run", "s", start, note="the pool's first run: worker start, imports, JIT")]
    if not args.quick:
        # per-pitch CPU time (one process) at 1e4, 1e5 and 1e6 pitches; 1e4 timed before and after
        # the big runs, so a slow spell of the shared machine shows as a spread of the baseline
        cost: dict[int, list[float]] = {}
        for size in (10_000, 100_000, 1_000_000, 10_000):
            c0 = time.process_time()
            run_monte_carlo(p, u, size, seed=2, chunk_size=chunk)
            cost.setdefault(size, []).append((time.process_time() - c0) / size * 1e6)
        small = float(np.mean(cost[10_000]))
        for size in (100_000, 1_000_000):
            ratio = small / cost[size][0]
            rows.append(Row(f"montecarlo_scaling_{size:.0e}".replace("+0", ""), "us/pitch", cost[size][0], small, ratio,
                            TARGETS["montecarlo_scaling"], ratio >= 0.9,
                            note=f"CPU per pitch at {size:.0e} (pitchbot column) against 1e4 (baseline column, "
                                 f"{cost[10_000][0]:.1f} and {cost[10_000][1]:.1f} before and after), one process"))
    report("montecarlo", "Monte Carlo throughput", rows, quick=args.quick, same_result=all(same),
           busy_elsewhere=busy)

    if args.matrix:
        from pitchbot.analysis.verify import VerifyOptions, format_matrix, verify

        m, tm = _timed(verify, Arm.default(), options=VerifyOptions(n=200))
        print(format_matrix(m, failures_only=True))
        print(f"full verification matrix: {len(m.rows)} pitches planned and Monte Carlo'd (n = 200 each) "
              f"in {tm:.1f} s on one process")


if __name__ == "__main__":
    main()
