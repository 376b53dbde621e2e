"""Layers only point down: model <- cad <- molds <- dasper.

model/ is the physics and imports nothing from cad/, molds/ or dasper/; cad/ (the geometry
library) nothing from molds/ or dasper/; molds/ nothing from dasper/. Checked on the source
with `ast`, so an import inside a function counts as much as one at the top. And importing
the three libraries loads no CLI (click), no plotting (matplotlib) and no dasper.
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
#: what `import model, cad, molds` must not load
HEAVY = ("click", "matplotlib", "dasper")
#: modules that still load one of HEAVY at import, with who removes it. Each is an expected
#: failure (strict: once fixed, the entry must go).
PENDING: dict[str, str] = {
    "molds.render": "matplotlib.use('Agg') at import (issue 12, files out: print-files)",
}


def imported_modules(source: str, module: str) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in `source`, at any depth, relative
    imports resolved against `module` (the dotted name of the file holding it)."""
    found = []
    package = module.split(".")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            found.append((node.lineno, name))
    return found


def layer_violations(source: str, module: str) -> list[str]:
    """Imports in `source` (of `module`) that point up or sideways across FORBIDDEN."""
    banned = FORBIDDEN.get(module.split(".")[0], set())
    return [f"{module}:{line} imports {name}" for line, name in imported_modules(source, module)
            if name.split(".")[0] in banned]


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
    modules = [name for pkg in ("model", "cad", "molds") for name, _ in _modules(pkg)
               if name not in PENDING]
    assert "model.solid" in modules and "cad.lattice" in modules and "molds.mold" in modules
    assert _heavy_loaded_by(modules) == []


@pytest.mark.parametrize("module", sorted(PENDING))
def test_pending_heavy_imports(module):
    """Known offenders, one by one: xfail until fixed, then this fails and the entry goes."""
    if _heavy_loaded_by([module]):
        pytest.xfail(PENDING[module])
    pytest.fail(f"{module} no longer loads {'/'.join(HEAVY)} at import: remove it from PENDING")


def test_the_import_check_trips_on_a_heavy_module():
    assert _heavy_loaded_by(["click"]) == ["click"]
