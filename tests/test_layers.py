"""Layers only point down: dasper.model <- dasper.cad <- dasper.molds <- dasper <- dasper.cli.

dasper.model (the folder model/) is the physics and imports nothing from cad/, molds/ or the
services; dasper.cad (the geometry library) nothing from molds/ or the services; dasper.molds
nothing from the services; the services (dasper's other modules) nothing from the CLI,
dasper.cli, which alone imports click. Checked on the source with `ast`, so an import inside a
function counts as much as one at the top. And importing the three libraries loads no CLI
(click), no plotting (matplotlib) and no service; no module imports a private
(leading-underscore) name from another layer.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: folder -> the dotted name its modules install under
FOLDERS = {"model": "dasper.model", "cad": "dasper.cad", "molds": "dasper.molds",
           "dasper": "dasper", "tests": "tests", "benchmarks": "benchmarks"}
#: the layers, lowest first; a module's layer is the longest that prefixes its name
LAYERS = ("dasper.model", "dasper.cad", "dasper.molds", "dasper", "dasper.cli")
#: layer -> the layers (and third-party packages) it must not import
FORBIDDEN = {
    "dasper.model": {"dasper.cad", "dasper.molds", "dasper", "dasper.cli", "click"},
    "dasper.cad": {"dasper.molds", "dasper", "dasper.cli", "click"},
    "dasper.molds": {"dasper", "dasper.cli", "click"},
    "dasper": {"dasper.cli", "click"},
}
#: import cycles still to untie, each with its way out. Exact: a new cycle fails the test, and
#: so does a fixed one until its entry goes.
KNOWN_CYCLES: list[list[str]] = []
#: what importing the three libraries must not load (a service: a dasper module outside them)
HEAVY = ("click", "matplotlib", "dasper-services")
#: the project's layers and its tests and benchmarks: a private name of one is not for another
PROJECT = ("tests", "benchmarks", *LAYERS)
#: private names still imported across layers, each with its way out. Exact, as KNOWN_CYCLES
KNOWN_PRIVATE_IMPORTS: list[str] = []


def layer(name: str) -> str:
    """The layer (or top-level package) of a dotted module name: "dasper.model.solid" ->
    "dasper.model", "dasper.cli.cmd_design" -> "dasper.cli", "numpy.linalg" -> "numpy"."""
    found = [lay for lay in PROJECT if name == lay or name.startswith(lay + ".")]
    return max(found, key=len) if found else name.split(".")[0]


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
    banned = FORBIDDEN.get(layer(module), set())
    return [f"{module}:{line} imports {name}" for line, name in imported_modules(source, module)
            if layer(name) in banned]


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
    project's layers: a helper another layer needs wants a public name."""
    top = layer(module)
    return [f"{module}:{line} imports {name}.{t}" for line, name, taken in imports(source, module)
            if layer(name) in PROJECT and layer(name) != top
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


def _modules(folder: str) -> list[tuple[str, Path]]:
    """(dotted name as installed, path) of every module in the folder; in a checkout
    dasper/model, dasper/cad and dasper/molds are links to the top-level folders, read there."""
    out = []
    base = ROOT / folder
    for path in sorted(base.rglob("*.py")):
        rel = path.relative_to(base)
        if folder == "dasper" and rel.parts[0] in ("model", "cad", "molds"):
            continue
        parts = rel.with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append((".".join((FOLDERS[folder], *parts)), path))
    return out


def _layer_modules(lay: str) -> list[tuple[str, Path]]:
    """The modules of one layer (dasper's services: dasper's own modules but the CLI's)."""
    folder = next(f for f, name in FOLDERS.items() if name == lay or lay.startswith(name + "."))
    return [(name, path) for name, path in _modules(folder) if layer(name) == lay]


def test_the_layer_check_trips_on_an_upward_import():
    """The checker sees imports at any depth, absolute or relative."""
    src = ("import numpy\n"
           "def f():\n"
           "    from dasper.cad.lattice import build_lattice\n"
           "    import dasper.cli\n"
           "    from ..molds import mold\n")
    assert layer_violations(src, "dasper.model.solid") == [
        "dasper.model.solid:3 imports dasper.cad.lattice",
        "dasper.model.solid:4 imports dasper.cli", "dasper.model.solid:5 imports dasper.molds"]
    assert layer_violations(src, "dasper.pipeline") == ["dasper.pipeline:4 imports dasper.cli"]
    assert layer_violations(src, "dasper.cli.cmd_design") == []
    assert layer_violations("from . import geometry\n", "dasper.model.solid") == []
    assert imported_modules("from . import geometry\n", "dasper.model.solid") == [
        (1, "dasper.model")]


def test_click_is_the_clis_alone():
    """The services and the libraries never import click: a script that calls dasper's Python
    front door loads no CLI."""
    src = "def f():\n    import click\n    from click import echo\n"
    assert layer_violations(src, "dasper.pipeline") == [
        "dasper.pipeline:2 imports click", "dasper.pipeline:3 imports click"]
    assert layer_violations(src, "dasper.cad.checks") != []
    assert layer_violations(src, "dasper.cli.console") == []
    assert layer("dasper.cli") == "dasper.cli" and layer("dasper.clipboard") == "dasper"


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layers_only_point_down(package):
    modules = _layer_modules(package)
    assert modules, f"no modules found in {package}"
    bad = [v for name, path in modules for v in layer_violations(path.read_text(), name)]
    assert not bad, "\n".join(bad)


def _heavy_loaded_by(modules: list[str]) -> list[str]:
    code = ("import importlib, sys\n"
            f"for m in {modules!r}:\n"
            "    importlib.import_module(m)\n"
            "libraries = ('dasper.model', 'dasper.cad', 'dasper.molds')\n"
            "services = [n for n in sys.modules if n.startswith('dasper.')\n"
            "            and not n.startswith(tuple(lib + '.' for lib in libraries))\n"
            "            and n not in libraries]\n"
            "heavy = {n.split('.')[0] for n in sys.modules} & {'click', 'matplotlib'}\n"
            "print(' '.join(sorted(heavy | ({'dasper-services'} if services else set()))))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         check=True)
    return res.stdout.split()


@pytest.mark.slow
def test_importing_the_libraries_loads_no_cli_plotting_or_dasper():
    modules = [name for pkg in ("model", "cad", "molds") for name, _ in _modules(pkg)]
    assert {"dasper.model.solid", "dasper.cad.lattice", "dasper.molds.mold"} <= set(modules)
    assert _heavy_loaded_by(modules) == []


@pytest.mark.slow
def test_the_import_check_trips_on_a_heavy_module():
    assert _heavy_loaded_by(["click"]) == ["click"]
    assert _heavy_loaded_by(["dasper.model.geometry", "dasper.spec"]) == ["dasper-services"]


def test_the_cycle_check_trips_on_two_modules_importing_each_other():
    sources = {"dasper.pipeline": "def f():\n    from dasper.report import write_report\n",
               "dasper.report": "def g():\n    from dasper import pipeline\n",
               "dasper.design_record": "import dasper.spec\n", "dasper.spec": ""}
    graph = import_graph(sources)
    assert graph["dasper.report"] == {"dasper.pipeline"}
    assert import_cycles(graph) == [["dasper.pipeline", "dasper.report"]]
    sources["dasper.report"] = "from dasper.design_record import Design\n"
    assert import_cycles(import_graph(sources)) == []


@pytest.mark.slow
def test_no_module_imports_one_that_imports_it_back():
    """Layers point down inside a package too: no import cycle among the project's modules
    (the design record lives in dasper.design_record so pipeline and report need not)."""
    sources = {name: path.read_text() for folder in ("model", "cad", "molds", "dasper")
               for name, path in _modules(folder)}
    graph = import_graph(sources)
    assert "dasper.design_record" in graph["dasper.report"]
    assert import_cycles(graph) == KNOWN_CYCLES, (
        "an import cycle appeared, or a known one is gone (then remove it from KNOWN_CYCLES)")


def test_the_private_import_check_trips_on_another_packages_private_name():
    src = ("from dasper.model.actuation import simulate, _balance\n"
           "def f():\n"
           "    from dasper.cad.lattice import QUARTER, _strands\n"
           "    from benchmarks.naive_actuation import solve_naive\n"
           "    from .timing import _median\n"
           "    from dasper.model import __version__\n")
    assert private_imports(src, "benchmarks.bench_actuation") == [
        "benchmarks.bench_actuation:1 imports dasper.model.actuation._balance",
        "benchmarks.bench_actuation:3 imports dasper.cad.lattice._strands"]
    # inside one package a private helper may be shared; a third-party one is not ours to judge
    assert private_imports("from dasper.model.reduced_law import _table\n",
                           "dasper.model.balance") == []
    assert private_imports("from numpy._typing import NDArray\n", "dasper.model.balance") == []


@pytest.mark.slow
def test_no_module_imports_a_private_name_of_another_package():
    modules = [m for folder in FOLDERS for m in _modules(folder)]
    assert "tests.test_layers" in dict(modules) and "benchmarks.naive_actuation" in dict(modules)
    found = [v for name, path in modules for v in private_imports(path.read_text(), name)]
    assert found == KNOWN_PRIVATE_IMPORTS, (
        "a private name is imported across packages, or a known one is gone (then remove it "
        "from KNOWN_PRIVATE_IMPORTS):\n" + "\n".join(found))
