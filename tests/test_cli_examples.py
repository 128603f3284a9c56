"""Every example in `pitchbot --help` and in the subcommands' help runs (issue 16, item 5).

tests/test_cli_help.py checks that the examples parse and name ids that exist; this file runs
them, in order, in a temporary folder (with the repository's examples/ folder linked in, so the
paths the help shows are the paths used). Each example runs as printed, except that a long job
gets the smallest size its options allow (:data:`SMALLER`, :data:`NARROWER`): the same code
path on fewer pitches, resamples, zones or speeds. After each run the test checks the exit code
(0: the shipped design meets the verify example's cell; :data:`EXIT` for the few that report a
failed check on it) and that every file the example names as
an output exists and is not empty.

An example that reads a file another example writes (``design my_arm.toml`` after
``design --template > my_arm.toml``, ``view out/plan.json`` after ``plan``) runs after it: the
order is the help's, with such an example moved after the one that makes its input.

Time: the planner is memoised for the run (:func:`memo_planner`: one request, one solve: the
export epilog's ``plan --no-plots`` and the verify cell are the ``plan`` example's pitch). The
examples in :data:`SLOW` each plan pitches of their own (4-40 s each on a loaded 2-core machine;
every example run: 111 s, against ~54 s for the default run): by default they are parsed, and every file
they read is checked to exist when their turn comes; ``PITCHBOT_SLOW_EXAMPLES=1`` runs them too
(all pass: ``PITCHBOT_SLOW_EXAMPLES=1 pytest tests/test_cli_examples.py``).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import time
from pathlib import Path

import pytest

from pitchbot.cli import build_parser, main

ROOT = Path(__file__).resolve().parent.parent

#: Size options turned down when an example gives them: option -> smallest useful value.
#: (--workers 2 becomes 1: two spawned processes cost more than the run here; the worker path
#: is tests/test_montecarlo.py::test_same_seed_same_result_any_number_of_workers.)
SMALLER = {"--n": "2", "--simulate": "2", "--batch": "2", "--bootstrap": "5", "--workers": "1"}
#: Options added to a command whose defaults are a long job (its matrix, its bootstrap), unless given.
NARROWER = {"verify": [("--zones", "5"), ("--speeds", "90"), ("--roster", "one_batter.toml")],
            "characterize": [("--bootstrap", "5")]}
#: Examples run only with PITCHBOT_SLOW_EXAMPLES=1 (seconds each, one run on a loaded 2-core machine with
#: the sizes above: size 40 (eight plans: four hard cases for each of two designs), plan --speed 95 … 6,
#: replicate 5, campaign 4: each a plan of its own; safety 100 (three plans and 329 fault simulations);
#: together they would take the default run past a minute). throw (17 s: a plan, the closed loop, its
#: plots) runs: it is the main job.
SLOW = {"size", "replicate", "campaign", "safety"}
#: Exit codes other than 0 that an example's command gives on the shipped design, and why: 'pitchbot
#: safety' exits 1 on a failed criterion, and the shipped design fails one (docs/safety.md: an encoder
#: fault on joint 2 at 0.220 s on zone 5 puts 2514 J into its 600 J lower absorber). Fixing the design fixes this pin.
EXIT = {"safety": 1}
SLOW_ARGV = [["plan", "--speed", "95", "--target", "low and away", "--batter", "tall_l", "--json"]]
RUN_SLOW = os.environ.get("PITCHBOT_SLOW_EXAMPLES", "") == "1"
#: Options naming a file or folder the command writes.
OUTPUTS = ("-o", "--output", "--html", "--png", "--plot", "--plot-winding")


def commands() -> list[str]:
    """Subcommand names, from the 'positional arguments' block of the top-level help."""
    block = build_parser().format_help().split("positional arguments:")[1].split("options:")[0]
    return re.findall(r"^    (\S+)", block, flags=re.MULTILINE)


def command_help(name: str) -> str:
    """``pitchbot NAME --help``, as printed."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
        build_parser().parse_args([name, "--help"])
    return buf.getvalue()


def help_examples() -> list[list[str]]:
    """The argv of every example command in the top-level help and every subcommand's help.

    A line is an example when it starts with ``pitchbot``; its description (after two spaces)
    is cut off, ``a && b`` gives two commands, and ``> file`` is kept as the last two tokens.
    """
    texts = [build_parser().format_help()] + [command_help(c) for c in commands()]
    out: list[list[str]] = []
    for text in texts:
        blocks = re.split(r"^examples?:\s*$", text, flags=re.MULTILINE)[1:]
        for block in blocks:
            for line in block.splitlines():
                line = line.strip()
                if not line.startswith("pitchbot "):
                    continue
                command = re.split(r"\s{2,}", line)[0]
                for part in command.split(" && "):
                    argv = shlex.split(part)
                    assert argv[0] == "pitchbot", line
                    if argv[1:] not in out:
                        out.append(argv[1:])
    return out


def _as_run(argv: list[str]) -> tuple[list[str], str | None]:
    """(the argv run here, the file a ``>`` redirect writes): the sizes turned down."""
    redirect = None
    if ">" in argv:
        k = argv.index(">")
        argv, redirect = argv[:k], argv[k + 1]
    run = list(argv)
    for i, token in enumerate(run[:-1]):
        if token in SMALLER:
            run[i + 1] = SMALLER[token]
    for option, value in NARROWER.get(run[0], []):
        if option not in run:
            run += [option, value]
    return run, redirect


def _inputs(argv: list[str]) -> list[str]:
    """Paths an example reads: tokens that look like files and are not an output option's value."""
    outs = {argv[i + 1] for i, t in enumerate(argv[:-1]) if t in OUTPUTS}
    return [t for t in argv[1:] if re.search(r"\.(toml|csv|json)$", t) and t not in outs]


def _outputs(argv: list[str]) -> list[str]:
    return [argv[i + 1] for i, t in enumerate(argv[:-1]) if t in OUTPUTS]


def _writes(argv: list[str]) -> list[str]:
    """Files and folders an example writes (its output options, its ``>`` redirect, plan.json of a plan)."""
    run, redirect = _as_run(argv)
    outs = _outputs(run) + ([redirect] if redirect else [])
    return outs + [str(Path(o) / "plan.json") for o in outs if run[0] in ("plan", "throw")]


def _ordered(examples: list[list[str]]) -> list[list[str]]:
    """The help's order, each example after the one that writes a file it reads."""
    made = {o for argv in examples for o in _writes(argv)}
    todo, done, order = list(examples), set(), []
    while todo:
        for argv in todo:
            if not [p for p in _inputs(_as_run(argv)[0]) if p in made and p not in done]:
                break
        else:
            pytest.fail(f"examples read files no example writes first: {todo}")
        todo.remove(argv)
        order.append(argv)
        done |= set(_writes(argv))
    return order


@pytest.fixture
def memo_planner(monkeypatch):
    """``pitchbot.planning.planner.plan`` memoised by its request: a repeated pitch is solved once.

    The key is every argument but ``warm_start`` (a starting guess, not part of the request),
    with the design by its digest; infeasible requests are not kept (they raise each time).
    Every caller imports ``plan`` from the module when it runs, so the patch reaches them all.
    """
    import pitchbot.planning.planner as planner

    solve, kept = planner.plan, {}

    def plan(arm, **kw):
        key = (arm.digest(), repr(sorted((k, repr(v)) for k, v in kw.items() if k != "warm_start")))
        if key not in kept:
            kept[key] = solve(arm, **kw)
        return kept[key]

    monkeypatch.setattr(planner, "plan", plan)
    return kept


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A fresh folder with the repository's examples/ linked in and a one-batter roster for verify."""
    d = tmp_path_factory.mktemp("examples")
    (d / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    (d / "one_batter.toml").write_text('[batter.typical_r]\nname = "Typical right-handed batter"\nhand = "R"\n'
                                       "height = 74\n")
    return d


def test_the_help_has_examples_of_every_command():
    # every command the help lists has an example here to run (a new command needs one)
    names = {argv[0] for argv in help_examples()}
    assert names == set(commands()), f"commands with no example to run: {sorted(set(commands()) - names)}"


def test_every_help_example_runs(workdir, monkeypatch, memo_planner):
    monkeypatch.chdir(workdir)
    examples = help_examples()
    assert len(examples) >= 20   # the 20 of the top-level help and the export epilog's pair (one shared)
    timings, parsed = [], []
    for argv in _ordered(examples):
        run, redirect = _as_run(argv)
        for path in _inputs(run):
            assert Path(path).exists(), f"'pitchbot {shlex.join(argv)}' reads {path}, which does not exist"
        if not RUN_SLOW and (run[0] in SLOW or run in SLOW_ARGV):
            try:
                args = build_parser().parse_args(run)
            except SystemExit as exc:
                pytest.fail(f"'pitchbot {shlex.join(run)}' from --help does not parse (exit {exc.code})")
            assert args.command == run[0]
            parsed.append(shlex.join(run))
            continue
        start = time.perf_counter()
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(run)
            except SystemExit as exc:   # argparse: the example does not parse
                code = exc.code
        timings.append((time.perf_counter() - start, shlex.join(run)))
        assert code == EXIT.get(run[0], 0), f"'pitchbot {shlex.join(run)}' exited {code}:\n{err.getvalue()[-2000:]}"
        assert "Traceback" not in err.getvalue()
        if redirect:
            Path(redirect).write_text(out.getvalue())
        else:
            assert out.getvalue().strip() or err.getvalue().strip(), f"'pitchbot {shlex.join(run)}' said nothing"
        for path in _outputs(run) + ([redirect] if redirect else []):
            p = Path(path)
            assert (p.is_dir() and any(p.iterdir())) or (p.is_file() and p.stat().st_size > 0), \
                f"'pitchbot {shlex.join(run)}' did not write {path}"
    # every example is exercised: run, or (SLOW) parsed with its inputs present
    assert len(timings) + len(parsed) == len(examples) and len(timings) > len(parsed)
    # where the time goes: shown with pytest -s, or when the test fails
    print("\n" + "\n".join(f"  {t:6.1f} s  pitchbot {c}" for t, c in sorted(timings, reverse=True)[:8])
          + ("\n  parsed only (PITCHBOT_SLOW_EXAMPLES=1 runs them): " + "; ".join(parsed) if parsed else ""))
