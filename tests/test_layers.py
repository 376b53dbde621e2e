"""Layers only point down: model <- cad <- molds <- dasper.

model/ is the physics and imports nothing from cad/, molds/ or dasper/; cad/ (the geometry
library) nothing from molds/ or dasper/; molds/ nothing from dasper/. Checked on the source
with `ast`, so an import inside a function counts as much as one at the top. And importing
the three libraries loads no CLI (click), no plotting (matplotlib) and no dasper; no module
imports a private (leading-underscore) name from another top-level package.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: package -> the project packages it must not import
FORBIDDEN = {
    "model": {"cad", "molds", "dasper"},
    "cad": {"molds", "dasper"},
    "molds": {"dasper"},
}
#: import cycles still to untie, each with its way out. Exact: a new cycle fails the test, and
#: so does a fixed one until its entry goes.
KNOWN_CYCLES: list[list[str]] = []
#: what `import model, cad, molds` must not load
HEAVY = ("click", "matplotlib", "dasper")
#: the project's top-level packages: a private name of one is not for the others
PROJECT = ("model", "cad", "molds", "dasper", "benchmarks", "tests")
#: private names still imported across packages, each with its way out. Exact, as KNOWN_CYCLES
KNOWN_PRIVATE_IMPORTS: list[str] = []


def imports(source: str, module: str) -> list[tuple[int, str, tuple[str, ...]]]:
    """(line, absolute module name, the names taken from it) of every import in `source`, at
    any depth, relative imports resolved against `module` (the dotted name of the file holding
    it); the names are empty for a plain `import a.b`."""
    found: list[tuple[int, str, tuple[str, ...]]] = []
    package = module.split(".")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, ()) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            found.append((node.lineno, name, tuple(alias.name for alias in node.names)))
    return found


def imported_modules(source: str, module: str) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in `source` (see `imports`)."""
    return [(line, name) for line, name, _ in imports(source, module)]


def layer_violations(source: str, module: str) -> list[str]:
    """Imports in `source` (of `module`) that point up or sideways across FORBIDDEN."""
    banned = FORBIDDEN.get(module.split(".")[0], set())
    return [f"{module}:{line} imports {name}" for line, name in imported_modules(source, module)
            if name.split(".")[0] in banned]


def import_graph(sources: dict[str, str]) -> dict[str, set[str]]:
    """module -> the modules of `sources` it imports (at any depth; `from pkg import mod`
    counts as importing pkg.mod)."""
    graph: dict[str, set[str]] = {}
    for module, source in sources.items():
        names = {n for _, base, taken in imports(source, module)
                 for n in (base, *(f"{base}.{t}" for t in taken))}
        graph[module] = {n for n in names if n in sources and n != module}
    return graph


def private_imports(source: str, module: str) -> list[str]:
    """Leading-underscore names `source` (of `module`) imports from a module of another of the
    project's top-level packages: a helper another package needs wants a public name."""
    top = module.split(".")[0]
    return [f"{module}:{line} imports {name}.{t}" for line, name, taken in imports(source, module)
            if name.split(".")[0] in PROJECT and name.split(".")[0] != top
            for t in taken if t.startswith("_") and not t.startswith("__")]


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected group of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(groups)


def _modules(package: str) -> list[tuple[str, Path]]:
    out = []
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append((".".join(parts), path))
    return out


def test_the_layer_check_trips_on_an_upward_import():
    """The checker sees imports at any depth, absolute or relative."""
    src = ("import numpy\n"
           "def f():\n"
           "    from cad.lattice import build_lattice\n"
           "    import dasper.cli\n"
           "    from ..molds import mold\n")
    assert layer_violations(src, "model.solid") == [
        "model.solid:3 imports cad.lattice", "model.solid:4 imports dasper.cli",
        "model.solid:5 imports molds"]
    assert layer_violations(src, "dasper.pipeline") == []
    assert layer_violations("from . import geometry\n", "model.solid") == []
    assert imported_modules("from . import geometry\n", "model.solid") == [(1, "model")]


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layers_only_point_down(package):
    modules = _modules(package)
    assert modules, f"no modules found in {package}/"
    bad = [v for name, path in modules for v in layer_violations(path.read_text(), name)]
    assert not bad, "\n".join(bad)


def _heavy_loaded_by(modules: list[str]) -> list[str]:
    code = ("import importlib, sys\n"
            f"for m in {modules!r}:\n"
            "    importlib.import_module(m)\n"
            f"print(' '.join(sorted({{n.split('.')[0] for n in sys.modules}} & {set(HEAVY)!r})))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         check=True)
    return res.stdout.split()


def test_importing_the_libraries_loads_no_cli_plotting_or_dasper():
    modules = [name for pkg in ("model", "cad", "molds") for name, _ in _modules(pkg)]
    assert "model.solid" in modules and "cad.lattice" in modules and "molds.mold" in modules
    assert _heavy_loaded_by(modules) == []


def test_the_import_check_trips_on_a_heavy_module():
    assert _heavy_loaded_by(["click"]) == ["click"]


def test_the_cycle_check_trips_on_two_modules_importing_each_other():
    sources = {"dasper.pipeline": "def f():\n    from dasper.report import write_report\n",
               "dasper.report": "def g():\n    from dasper import pipeline\n",
               "dasper.design_record": "import dasper.spec\n", "dasper.spec": ""}
    graph = import_graph(sources)
    assert graph["dasper.report"] == {"dasper.pipeline"}
    assert import_cycles(graph) == [["dasper.pipeline", "dasper.report"]]
    sources["dasper.report"] = "from dasper.design_record import Design\n"
    assert import_cycles(import_graph(sources)) == []


def test_no_module_imports_one_that_imports_it_back():
    """Layers point down inside a package too: no import cycle among the project's modules
    (the design record lives in dasper.design_record so pipeline and report need not)."""
    sources = {name: path.read_text() for pkg in ("model", "cad", "molds", "dasper")
               for name, path in _modules(pkg)}
    graph = import_graph(sources)
    assert "dasper.design_record" in graph["dasper.report"]
    assert import_cycles(graph) == KNOWN_CYCLES, (
        "an import cycle appeared, or a known one is gone (then remove it from KNOWN_CYCLES)")


def test_the_private_import_check_trips_on_another_packages_private_name():
    src = ("from model.actuation import simulate, _balance\n"
           "def f():\n"
           "    from cad.lattice import QUARTER, _strands\n"
           "    from benchmarks.naive_actuation import solve_naive\n"
           "    from .timing import _median\n"
           "    from model import __version__\n")
    assert private_imports(src, "benchmarks.bench_actuation") == [
        "benchmarks.bench_actuation:1 imports model.actuation._balance",
        "benchmarks.bench_actuation:3 imports cad.lattice._strands"]
    # inside one package a private helper may be shared; a third-party one is not ours to judge
    assert private_imports("from model.reduced_law import _table\n", "model.balance") == []
    assert private_imports("from numpy._typing import NDArray\n", "model.balance") == []


def test_no_module_imports_a_private_name_of_another_package():
    modules = [m for pkg in PROJECT for m in _modules(pkg)]
    assert "tests.test_layers" in dict(modules) and "benchmarks.naive_actuation" in dict(modules)
    found = [v for name, path in modules for v in private_imports(path.read_text(), name)]
    assert found == KNOWN_PRIVATE_IMPORTS, (
        "a private name is imported across packages, or a known one is gone (then remove it "
        "from KNOWN_PRIVATE_IMPORTS):\n" + "\n".join(found))
