"""Running tasks locally, on processes and on a Dask cluster: same results, in order."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pitchbot import Arm, load_roster, plan
from pitchbot.analysis.cluster import ClusterError, map_tasks
from pitchbot.analysis.montecarlo import run_monte_carlo
from pitchbot.analysis.uncertainty import Uncertainty


def _square(x: int) -> int:
    return x * x


def test_serial_and_processes_keep_task_order() -> None:
    seen: list[tuple[int, int]] = []
    tasks = list(range(7))
    assert map_tasks(_square, tasks, progress=lambda d, t: seen.append((d, t))) == [x * x for x in tasks]
    assert seen[-1] == (7, 7) and len(seen) == 7
    assert map_tasks(_square, tasks, workers=2) == [x * x for x in tasks]


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_bad_worker_counts(workers: Any) -> None:
    with pytest.raises(ClusterError, match="workers"):
        map_tasks(_square, [1, 2], workers=workers)


def test_bad_address() -> None:
    with pytest.raises(ClusterError, match="address"):
        map_tasks(_square, [1], address=8786)


def test_dask_local_cluster_equals_local_run() -> None:
    distributed = pytest.importorskip("distributed")
    p = plan(Arm.default(), batter=load_roster()["typical_r"], target=9, speed_mph=90.0)
    u = Uncertainty.default()
    local = run_monte_carlo(p, u, 600, seed=5, chunk_size=200)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        by_client = run_monte_carlo(p, u, 600, seed=5, chunk_size=200, cluster=client)
        by_address = run_monte_carlo(p, u, 600, seed=5, chunk_size=200, cluster=cluster.scheduler_address)
    for r in (by_client, by_address):
        for k in ("plate_x", "plate_z", "release_speed", "strike", "violated"):
            np.testing.assert_array_equal(r.outputs[k], local.outputs[k])
        assert r.strike_interval == local.strike_interval


def test_verification_on_processes_equals_serial() -> None:
    from pitchbot.analysis.verify import VerifyOptions, verify

    roster = load_roster()
    sub = {k: roster[k] for k in ("short_r", "tall_l")}
    kw = {"roster": sub, "zones": (5,), "speeds": (90.0,), "options": VerifyOptions(n=30, seed=3)}
    serial = verify(Arm.default(), **kw)
    parallel = verify(Arm.default(), workers=2, **kw)
    # The same cells, the same verdicts. Not bit-for-bit: a cold IPOPT solve near its 2 s CPU-time cap
    # (planning/motion.py) converges in one process and is continued from its cap in the other on a loaded
    # machine (seen in a fresh-clone CI run), so the motions, and the margins, may differ slightly.
    def verdicts(rows):
        return [(r.batter, r.zone, r.speed_mph, {k: bool(c.passed) for k, c in r.checks.items()}) for r in rows]

    assert verdicts(serial.rows) == verdicts(parallel.rows)
    for a, b in zip(serial.rows, parallel.rows, strict=True):
        for k in a.checks:
            assert a.checks[k].margin == pytest.approx(b.checks[k].margin, rel=0.05, abs=0.01), (a.batter, k)


def test_progress_counts_task_sizes() -> None:
    # Monte Carlo counts pitches: a task of 3 pitches then one of 2 report 3/5 then 5/5
    for workers in (1, 2):
        seen: list[tuple[int, int]] = []
        assert map_tasks(_square, [1, 2], workers=workers, sizes=[3, 2], progress=lambda d, t, s=seen: s.append((d, t))
                         ) == [1, 4]
        assert seen[-1] == (5, 5) and len(seen) == 2 and seen[0] in ((3, 5), (2, 5))
    with pytest.raises(ValueError, match="one count per task"):
        map_tasks(_square, [1, 2], sizes=[3])


_SCRIPT_IMPORTING_NUMBA = '''
import numba  # before the pool: a spawned worker re-imports this script, so Numba loads there first

from pitchbot.analysis.cluster import process_pool


def threads(_):
    import numba
    return numba.get_num_threads()


if __name__ == "__main__":
    with process_pool(2) as pool:
        print(sorted(set(pool.map(threads, range(4)))))
'''


def test_pool_workers_run_one_numba_thread_even_when_the_main_script_imports_numba(tmp_path) -> None:
    # Expected [1]: process_pool promises one Numba thread per worker (k processes on k cores);
    # a worker that kept Numba's default (one per core) would oversubscribe the machine. (On a
    # one-core machine Numba's default is 1 too, and this cannot tell the two apart.)
    import os
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "main_imports_numba.py"
    script.write_text(_SCRIPT_IMPORTING_NUMBA, encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1] / "src")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=300,
                         check=True)
    assert out.stdout.strip() == "[1]", out.stderr
