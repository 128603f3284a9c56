"""Run independent tasks (Monte Carlo chunks, design sweeps) on one or more machines.

One function, :func:`map_tasks`, runs ``fn(task)`` for every task and returns the results
in task order:

- ``workers=1`` (default) and no address: in this process, one after another;
- ``workers=k`` (or ``None`` for every core): local processes through
  :class:`concurrent.futures.ProcessPoolExecutor`;
- ``address="tcp://host:8786"`` (or a ``dask.distributed.Client``): an existing Dask
  distributed cluster, through the client's :class:`concurrent.futures.Executor`
  (``Client.get_executor()``), so both paths share one code path.

Results never depend on where tasks run: callers split work into tasks of a fixed size
with their own seeds (:func:`pitchbot.analysis.montecarlo.run_monte_carlo` seeds chunk ``k`` from
``(seed, k)``), and results come back in task order.

Why Dask and not Ray: Dask distributed is pure Python, installs from PyPI with no
compiled runtime of its own, starts a cluster from Python (``LocalCluster``) or the
command line (``dask scheduler`` / ``dask worker``), and its client *is* a
``concurrent.futures.Executor`` — the same interface as the local process pool, so the
cluster path adds no second way of running tasks. Ray brings a large binary runtime
(raylet, object store) whose wheels trail new Python versions, for features (actors,
GPUs scheduling, shared object store) that independent NumPy tasks of ~1 MB do not need.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import CancelledError, Executor, Future, ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

__all__ = ["ClusterError", "cpu_count", "map_tasks", "process_pool"]

T = TypeVar("T")
R = TypeVar("R")
Progress = Callable[[int, int], None]


class ClusterError(RuntimeError):
    """The cluster cannot be reached or used (the message says how to fix it)."""


def cpu_count() -> int:
    """Cores this process may use (``os.sched_getaffinity`` where available)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _dask_client(address: Any) -> tuple[Any, bool]:
    """A Dask client for ``address`` (a string, or an existing client), and whether we own it."""
    if hasattr(address, "get_executor"):
        return address, False
    if not isinstance(address, str) or not address:
        raise ClusterError(f"cluster address must be a string like 'tcp://10.0.0.5:8786' or a "
                           f"dask.distributed.Client, got {address!r}")
    try:
        from dask.distributed import Client
    except ImportError:
        raise ClusterError("running on a cluster needs Dask: pip install 'dask[distributed]'") from None
    try:
        return Client(address, timeout=30), True
    except (OSError, TimeoutError, ValueError) as exc:  # ValueError: a malformed address
        raise ClusterError(f"cannot connect to the Dask scheduler at {address!r} ({exc}); start one with "
                           "'dask scheduler' and workers with 'dask worker ADDRESS', or drop --cluster "
                           "to run locally") from None


def _run(executor: Executor, fn: Callable[[T], R], tasks: Sequence[T], progress: Progress | None,
         sizes: Sequence[int]) -> list[R]:
    futures: dict[Future[R], int] = {executor.submit(fn, t): i for i, t in enumerate(tasks)}
    out: list[Any] = [None] * len(tasks)
    done, total = 0, sum(sizes)
    try:
        for f in as_completed(futures):
            i = futures[f]
            out[i] = f.result()
            done += sizes[i]
            if progress is not None:
                progress(done, total)
    except CancelledError:
        # a Dask scheduler that dies (or is restarted) cancels every future it held
        for f in futures:
            f.cancel()
        raise ClusterError(f"the work was cancelled after {done} of {total}: the Dask scheduler stopped or "
                           "lost its workers; check that 'dask scheduler' and its workers are running, or drop "
                           "--cluster to run locally") from None
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return out


def map_tasks(fn: Callable[..., R], tasks: Sequence[T], *, workers: int | None = 1, address: Any = None,
              progress: Progress | None = None, sizes: Sequence[int] | None = None,
              within: bool = False) -> list[R]:
    """``[fn(t) for t in tasks]``, run serially, on local processes or on a Dask cluster.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to other processes).
    tasks : sequence
        Its arguments, one per task (picklable).
    workers : int or None
        Local processes; 1 (default) runs in this process, None uses every core. Ignored
        with ``address``.
    address : str, dask.distributed.Client or concurrent.futures.Executor, optional
        A running Dask scheduler (``"tcp://host:8786"``), a client to use, or any executor
        (e.g. a warm :func:`process_pool`).
    progress : callable(done, total), optional
        Called after each finished task.
    sizes : sequence of int, optional
        What each task counts for in ``progress`` (e.g. its number of pitches); default 1 each.
    within : bool
        ``fn`` reports its own progress: in this process it is called as ``fn(task, report)``
        and ``report(k)`` says k of the task's ``sizes`` are done (so a 2,000-pitch task
        advances the count pitch by pitch, not 0 → 2,000). On other processes or a cluster a
        callback cannot cross back, so there ``fn(task, None)`` and progress is per task.

    Returns
    -------
    list
        Results in task order.

    Raises
    ------
    ClusterError
        Bad ``workers`` or an unreachable cluster.

    Examples
    --------
    >>> map_tasks(abs, [-1, 2, -3])
    [1, 2, 3]
    """
    tasks = list(tasks)
    sizes = [1] * len(tasks) if sizes is None else [int(k) for k in sizes]
    if len(sizes) != len(tasks):
        raise ValueError(f"sizes must give one count per task: {len(sizes)} for {len(tasks)} tasks")
    remote: Callable[[T], R] = functools.partial(_without_report, fn) if within else fn
    if isinstance(address, Executor):
        return _run(address, remote, tasks, progress, sizes)
    if address is not None:
        client, own = _dask_client(address)
        try:
            return _run(client.get_executor(pure=False), remote, tasks, progress, sizes)
        finally:
            if own:
                client.close()
    if workers is None:
        workers = cpu_count()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ClusterError(f"workers must be a positive integer (or None for every core), got {workers!r}")
    if workers == 1 or len(tasks) <= 1:
        out = []
        total = sum(sizes)
        for i, t in enumerate(tasks):
            before = sum(sizes[:i])
            if within:
                report = None if progress is None else _offset(progress, before, sizes[i], total)
                out.append(fn(t, report))
            else:
                out.append(fn(t))
            if progress is not None:
                progress(before + sizes[i], total)
        return out
    # spawn, not fork: the parent may already run OpenMP threads (Numba's parallel loops), and
    # forking such a process is unsafe (GNU libgomp aborts the child)
    with process_pool(min(workers, len(tasks))) as pool:
        return _run(pool, remote, tasks, progress, sizes)


def _without_report(fn: Callable[..., R], task: Any) -> R:
    """``fn(task, None)``: a ``within`` task run where its progress cannot be reported (module-level: picklable)."""
    return fn(task, None)


def _offset(progress: Progress, before: int, size: int, total: int) -> Callable[[int], None]:
    """A task's ``report(k)``: the overall count ``before + k``, never past the task's own size."""
    def report(k: int) -> None:
        progress(before + min(max(int(k), 0), size), total)

    return report


def _one_thread_per_process() -> None:
    # k processes on k cores: Numba's parallel loops in each would oversubscribe them. Runs in
    # the fresh (spawned) worker before its first task.
    # (a NUMBA_NUM_THREADS the user set is kept)
    threads = int(os.environ.setdefault("NUMBA_NUM_THREADS", "1"))
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    # A spawned worker first re-imports the parent's main script; if that script imports Numba,
    # Numba has read its thread count already and the variable above comes too late.
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


def process_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """A pool of spawned local worker processes, one Numba thread each; reusable across runs.

    Pass it as ``address`` (``cluster=`` in the callers) to keep its workers warm between
    runs; :func:`map_tasks` with ``workers=k`` makes and closes one per call.
    """
    # spawn, not fork: the parent may already run OpenMP threads (Numba's parallel loops), and
    # forking such a process is unsafe (GNU libgomp aborts the child)
    ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers or cpu_count(), mp_context=ctx,
                               initializer=_one_thread_per_process)
