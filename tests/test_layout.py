"""The import graph of the package, read with :mod:`ast` (nothing is imported).

Three rules of the layout (README "Layout", /work/shared/STYLE.md):

(a) the maths never imports the reports, the command line or a plotting/browser library, and
    the compiled kernels import only numerical libraries, the standard library and each other;
(b) a private name (``_x``) is private to its module, and a private module (``_m.py``) to its
    folder: no code in the repository (package, tests, benchmarks, tools, docs, examples)
    imports one from elsewhere or reaches it as ``mod._x``;
(c) folders import only folders below them in :data:`LAYERS`; folders on one level are
    independent of each other.

Every import counts, including those inside functions (a lazy import is still a dependency).
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "pitchbot"

#: The order of the folders, bottom first. A folder may import only folders on lower levels.
#: ``__init__`` is the public facade (``pitchbot.<name>``), which gathers the layers below it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("units", "config", "io"),       # conversions, data-file validation, atomic writes
    ("field",),                      # plate geometry, batters, zones, targets
    ("arm", "ball"),                 # the robot; the ball and the air
    ("planning",),                   # the pitch as an arm motion
    ("throwing",),                   # the closed loop and the release
    ("analysis", "balltest", "learning"),  # uncertainty, Monte Carlo, verification, sizing; ball testing;
                                           # identification and run-to-run correction
    ("__init__",),                   # the public API
    ("report",),                     # text, HTML, plots, the 3D view
    ("cli",),                        # the command line
)

#: Outside report/ and cli.py nothing may import these (the maths stays light and headless).
PRESENTATION = ("pitchbot.report", "pitchbot.cli", "matplotlib", "playwright")

#: The compiled kernels (numba or plain numpy on flat arrays) and the parameter struct they take.
KERNELS = (
    "analysis/torque_kernels.py",
    "arm/closed_form.py",
    "arm/drive_kernels.py",
    "arm/dynamics.py",
    "arm/kinematics.py",
    "arm/params.py",
    "arm/transmission.py",
    "ball/aero.py",
    "ball/flight_kernels.py",
    "ball/spin.py",
    "planning/trajectory.py",
    "throwing/sim.py",
)
#: Third-party libraries a kernel may import. SciPy is the slow scalar reference beside the fast
#: path (flight_kernels' DOP853 reference); none of these does I/O.
KERNEL_LIBRARIES = ("numpy", "numba", "scipy")

#: Everything in the repository that is Python, for rule (b).
CODE_DIRS = ("src", "tests", "benchmarks", "tools", "docs", "examples")


@dataclass(frozen=True)
class Import:
    file: Path     # the importing file
    line: int
    module: str    # the module imported, dotted ("pitchbot.arm.dynamics", "numpy")
    names: tuple[str, ...] = ()  # for ``from module import a, b``

    def where(self) -> str:
        return f"{self.file.relative_to(ROOT)}:{self.line}"


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


@cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> list[Import]:
    """Every import in ``path``, relative ones resolved against the package."""
    out = []
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Import):
            out += [Import(path, node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = _module_name(path).split(".")
                if path.name != "__init__.py":
                    base = base[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([module] if module else []))
            out.append(Import(path, node.lineno, module, tuple(a.name for a in node.names)))
    return out


def _package_files() -> list[Path]:
    return sorted(PKG.rglob("*.py"))


def _folder(path: Path) -> str:
    """The top-level unit of the package a file belongs to: its folder, or its own name."""
    rel = path.relative_to(PKG)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _targets(imp: Import) -> set[str]:
    """The package's top-level units an import depends on (``__init__`` for the facade)."""
    parts = imp.module.split(".")
    if parts[0] != "pitchbot":
        return set()
    if len(parts) > 1:
        return {parts[1]}
    units = {p.stem if p.is_file() else p.name for p in PKG.iterdir()}
    names = {n for n in imp.names if n in units} if imp.names else set()
    facade = not imp.names or any(n not in units for n in imp.names)
    return names | ({"__init__"} if facade else set())


def _is(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


# -- (a) --------------------------------------------------------------------------------------


def test_only_report_and_cli_import_presentation():
    bad = []
    for path in _package_files():
        if _folder(path) in ("report", "cli"):
            continue
        for imp in _imports(path):
            full = [imp.module] + [f"{imp.module}.{n}" for n in imp.names]
            hit = next((p for p in PRESENTATION for m in full if _is(m, p)), None)
            if hit:
                bad.append(f"{imp.where()} imports {hit}")
    assert not bad, ("the maths must not import reports, plots, the CLI or a browser; return data "
                     "and let report/ or cli.py present it:\n  " + "\n  ".join(bad))


def test_kernels_import_only_numerics_stdlib_and_each_other():
    kernel_modules = {_module_name(PKG / k) for k in KERNELS}
    for k in KERNELS:
        assert (PKG / k).is_file(), f"KERNELS names {k}, which does not exist: update the list"
    bad = []
    for k in KERNELS:
        for imp in _imports(PKG / k):
            top = imp.module.split(".")[0]
            if top == "__future__" or top in sys.stdlib_module_names or top in KERNEL_LIBRARIES:
                continue
            if imp.module in kernel_modules:
                continue
            if imp.module in ("pitchbot.arm", "pitchbot.ball") and all(
                    f"{imp.module}.{n}" in kernel_modules for n in imp.names):
                continue  # ``from pitchbot.arm import dynamics``
            # The physical constants of pitchbot.units (G0, RPM) are physics; its conversion
            # functions are for the edges.
            if imp.module == "pitchbot.units" and imp.names and all(n.isupper() for n in imp.names):
                continue
            bad.append(f"{imp.where()} imports {imp.module}"
                       + (f" ({', '.join(imp.names)})" if imp.names else ""))
    assert not bad, ("a compiled kernel imports only numpy/numba/scipy, the standard library, the "
                     "constants of pitchbot.units and other kernels; take the rest as arguments:\n  "
                     + "\n  ".join(bad))


# -- (b) --------------------------------------------------------------------------------------


def _code_files() -> list[Path]:
    return sorted(p for d in CODE_DIRS for p in (ROOT / d).rglob("*.py"))


def _private_module_allowed(module: str, importer: Path) -> bool:
    """A private module ``pkg._m`` may be imported by modules of ``pkg`` only."""
    parts = module.split(".")
    i = next((i for i, p in enumerate(parts) if _private(p)), None)
    if i is None:
        return True
    if not importer.is_relative_to(PKG):
        return False
    owner = ".".join(parts[:i])
    here = _module_name(importer)
    package = here if importer.name == "__init__.py" else here.rsplit(".", 1)[0]
    return package == owner


def _dotted(node: ast.expr) -> list[str] | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return [node.id] + parts[::-1]


def test_no_private_name_is_used_outside_its_module():
    bad = []
    for path in _code_files():
        bound: dict[str, str] = {}  # local name -> what it refers to in pitchbot
        for imp in _imports(path):
            if not _is(imp.module, "pitchbot"):
                continue
            if not _private_module_allowed(imp.module, path):
                bad.append(f"{imp.where()} imports the private module {imp.module}")
            for n in imp.names:
                full = f"{imp.module}.{n}"
                if _private(n) and not _private_module_allowed(full, path):
                    bad.append(f"{imp.where()} imports {n} from {imp.module}")
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if _is(a.name, "pitchbot"):  # ``import pitchbot.x.y`` binds ``pitchbot``
                        bound[a.asname or "pitchbot"] = a.name if a.asname else "pitchbot"
            elif isinstance(node, ast.ImportFrom) and node.module and _is(node.module, "pitchbot"):
                for a in node.names:
                    bound[a.asname or a.name] = f"{node.module}.{a.name}"
        for node in ast.walk(_tree(path)):
            if not (isinstance(node, ast.Attribute) and _private(node.attr)):
                continue
            chain = _dotted(node)
            if not chain or chain[0] not in bound:
                continue
            target = ".".join([bound[chain[0]]] + chain[1:])
            owner = target.rsplit(".", 1)[0]
            if path.is_relative_to(PKG) and _module_name(path) == owner:
                continue
            bad.append(f"{path.relative_to(ROOT)}:{node.lineno} uses {target}")
    bad = sorted(set(bad))
    assert not bad, ("a private name (_x) is private to its module: make what is shared public "
                     "(a name without the underscore, documented) or keep it inside:\n  "
                     + "\n  ".join(bad))


# -- (c) --------------------------------------------------------------------------------------


def _level() -> dict[str, int]:
    return {name: i for i, level in enumerate(LAYERS) for name in level}


def test_every_folder_has_a_level():
    units = {_folder(p) for p in _package_files()}
    missing = sorted(units - set(_level()))
    assert not missing, f"place {missing} in LAYERS of tests/test_layout.py (and README 'Layout')"


def test_no_upward_imports():
    level = _level()
    bad = []
    for path in _package_files():
        here = _folder(path)
        for imp in _imports(path):
            for there in _targets(imp) - {here}:
                if level[there] >= level[here]:
                    rel = "a folder above" if level[there] > level[here] else "a folder on the same level"
                    bad.append(f"{imp.where()} ({here}) imports {imp.module} ({there}, {rel})")
    assert not bad, ("imports go down the layers " + " < ".join("/".join(l) for l in LAYERS)
                     + ": move the shared code down, or pass it in:\n  " + "\n  ".join(bad))


def test_the_checks_see_real_imports():
    # Guard against a walker that silently finds nothing: known edges of the layout.
    edges = {(_folder(i.file), t) for p in _package_files() for i in _imports(p) for t in _targets(i)}
    assert ("planning", "arm") in edges and ("cli", "report") in edges and ("field", "units") in edges
    mods = {f"{i.module}.{n}" for i in _imports(PKG / "throwing" / "sim.py") for n in i.names}
    mods |= {i.module for i in _imports(PKG / "throwing" / "sim.py")}
    assert "pitchbot.arm.dynamics" in mods and "numba" in mods  # numba: a lazy import in a function
