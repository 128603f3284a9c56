"""First ``pitchbot throw`` on a fresh clone: wall time of the CLI, with the install's compile apart.

A fresh clone starts with no compiled kernels cached. ``./dev.sh``'s install step runs
``pitchbot precompile`` (the plan, throw and flight kernels, compiled and cached once), so the
first ``pitchbot throw`` after install starts from the cache. With ``NUMBA_CACHE_DIR`` pointed at
an empty temporary directory (the fresh clone) this times, each in a fresh interpreter:

1. ``pitchbot throw`` with the empty cache (what a fresh clone costs without the install's
   compile: compile and run together);
2. ``pitchbot precompile`` into a second empty cache (the install's compile, reported apart);
3. ``pitchbot throw`` after it: the figure against the target;
4. ``pitchbot throw`` once more (every later run).

    python benchmarks/bench_first_throw.py           # all four
    python benchmarks/bench_first_throw.py --quick   # only the warm-cache run (no compile)
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import TARGETS, Row, report

SRC = Path(__file__).resolve().parents[1] / "src"


def cli(cache: str | None, *command: str) -> tuple[float, float]:
    """(wall, CPU) seconds of one ``pitchbot <command>`` in a fresh interpreter; ``cache``: the
    Numba cache dir. CPU is user + system, less sensitive to a shared machine's load."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        args = [*command, "-o", out] if command[0] == "throw" else list(command)
        subprocess.run([sys.executable, "-m", "pitchbot.cli", *args], env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the warm-cache run")
    args = ap.parse_args(argv)
    rows = []
    if args.quick:
        warm, warm_cpu = cli(None, "throw")
    else:
        with tempfile.TemporaryDirectory() as bare, tempfile.TemporaryDirectory() as cache:
            uncached, uncached_cpu = cli(bare, "throw")
            compile_s, compile_cpu = cli(cache, "precompile")
            first, first_cpu = cli(cache, "throw")
            warm, warm_cpu = cli(cache, "throw")
        rows += [Row("install_precompile", "s", compile_s,
                     note=f"pitchbot precompile into an empty Numba cache: the install step's compile, apart "
                          f"({compile_cpu:.1f} s CPU)"),
                 Row("first_throw", "s", first, target=TARGETS["first_throw"], met=first < 10.0,
                     note=f"first pitchbot throw on a fresh clone after install (its precompile); "
                          f"{first_cpu:.1f} s CPU"),
                 Row("first_throw_uncached", "s", uncached,
                     note=f"pitchbot throw with an empty cache and no precompile: compile and run together "
                          f"({uncached_cpu:.1f} s CPU)")]
    rows.append(Row("second_throw", "s", warm, note=f"pitchbot throw with the Numba cache filled; {warm_cpu:.1f} s CPU"))
    report("first_throw", "first pitchbot throw", rows, quick=args.quick)


if __name__ == "__main__":
    main()
