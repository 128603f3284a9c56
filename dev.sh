#!/usr/bin/env bash
# pitchbot's one entry point for people and CI.
#   ./dev.sh demo   set up a virtual environment and run the main job (plan + throw a pitch) on the default design
#   ./dev.sh test   set up (with test dependencies), lint (ruff, mypy) and run the whole test suite
#   ./dev.sh bench  set up, run the benchmark scripts and print one table of every figure against its target
# Needs only Python >= 3.11 and git; everything else comes from the package registries.
set -euo pipefail
cd "$(dirname "$0")"
PY="${PYTHON:-}"
if [ -z "$PY" ]; then
  for cand in python3.11 python3.12 python3.13 python3; do
    if command -v "$cand" >/dev/null 2>&1; then PY="$cand"; break; fi
  done
fi
[ -x .venv/bin/python ] || "$PY" -m venv .venv
install() {  # quiet, idempotent install of the package and the extras asked for
  .venv/bin/python -m pip install -q --disable-pip-version-check -e ".[$1]"
  # compile the kernels once per change of the sources, so the first real run starts from the cache
  if [ ! -e .venv/.precompiled ] || [ -n "$(find src -name '*.py' -newer .venv/.precompiled -print -quit)" ]; then
    .venv/bin/pitchbot precompile && touch .venv/.precompiled
  fi
}
browser() {  # Debian's chromium for the browser tests (never a browser download of a test tool)
  if ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null
    else
      echo "browser tests will be skipped: install Debian's chromium (apt-get install -y chromium)" >&2
    fi
  fi
}
lint() {  # the checks that keep the code honest: ruff's rules and mypy, zero findings
  .venv/bin/ruff check -q src tests benchmarks tools examples docs
  .venv/bin/python -m mypy src
}
cmd="${1:-demo}"; shift || true
case "$cmd" in
  demo)  install test; .venv/bin/pitchbot throw -o out "$@" ;;
  test)  install test; browser; lint; .venv/bin/python -m pytest "$@" ;;
  bench) install test; rm -f benchmarks/results/*.json
         for b in benchmarks/bench_*.py; do echo "== $b"; .venv/bin/python "$b" "$@"; done
         echo "== all figures (benchmarks/results/*.json)"; .venv/bin/python benchmarks/table.py ;;
  *) echo "usage: ./dev.sh demo|test|bench [args]" >&2; exit 2 ;;
esac
