"""The Python front door (dasper/__init__.py, dasper/api.py): the README's script runs and prints
what the README says, every exported name resolves and is documented, every result's
`.to_json()` is JSON, `import dasper` alone stays light, and bad input is one InputError line
naming the parameter."""

from __future__ import annotations

import contextlib
import dataclasses
import inspect
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dasper
from dasper.design_record import Design
from dasper.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def readme_section(title: str) -> str:
    """The README's "## title" section, up to the next "## " heading."""
    m = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## )", README, re.S | re.M)
    assert m, f'README.md has no "## {title}" section'
    return m.group(1)


def fenced(section: str, lang: str) -> str:
    blocks = re.findall(rf"^```{lang}\n(.*?)^```$", section, re.S | re.M)
    assert len(blocks) == 1, f"expected one ```{lang} block, found {len(blocks)}"
    return blocks[0]


@pytest.fixture(scope="module")
def readme_run(tmp_path_factory):
    """The README's "From Python" script, run once in an empty folder: (its namespace, what it
    printed, the folder)."""
    section = readme_section("From Python")
    code = fenced(section, "python")
    cwd = tmp_path_factory.mktemp("readme")
    outputs = ROOT / "outputs"
    before = sorted(p.name for p in outputs.iterdir()) if outputs.exists() else None
    namespace: dict = {"__name__": "__readme__"}
    printed = io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(printed):
        exec(compile(code, "README.md (From Python)", "exec"), namespace)
    after = sorted(p.name for p in outputs.iterdir()) if outputs.exists() else None
    assert after == before, "the README's script wrote into outputs/"
    return namespace, printed.getvalue(), cwd


@pytest.mark.slow  # a whole design (the README's script)
def test_the_readme_script_runs_and_prints_what_the_readme_says(readme_run):
    namespace, printed, cwd = readme_run
    assert printed == fenced(readme_section("From Python"), "text"), (
        "the README's script printed something else than its 'It prints:' block:\n" + printed)
    assert list(cwd.iterdir()) == [], "the README's script left files in its working folder"
    assert isinstance(namespace["design"], Design)


def test_the_readme_section_follows_the_first_one():
    headings = re.findall(r"^## (.+)$", README, re.M)
    assert headings[:2] == ["Two commands on a fresh machine", "From Python"]


def test_the_readme_check_trips_on_a_missing_block():
    with pytest.raises(AssertionError, match="expected one ```python block"):
        fenced("no code here\n", "python")


# --- the names


EXPECTED = {"design", "solve", "simulate", "coupon", "calibrate", "read_spec", "Target",
            "Problem", "Materials", "Actuator", "LatticeGeometry", "build_lattice",
            "build_mold", "check_mesh", "__version__"}


def test_every_exported_name_resolves():
    assert set(dasper.__all__) == EXPECTED
    assert set(dasper.__all__) <= set(dir(dasper))
    for name in dasper.__all__:
        assert getattr(dasper, name) is not None, name
    star: dict = {}
    exec("from dasper import *", star)
    assert set(dasper.__all__) <= set(star)
    assert re.fullmatch(r"\d+\.\d+\.\d+.*|0\+unknown", dasper.__version__)
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        dasper.nonexistent  # noqa: B018


def test_solve_is_the_function_and_stays_the_module():
    """dasper.solve is the module dasper/solve.py (patching its names works) and calls the
    front door's solve."""
    import dasper.solve as module

    assert module is sys.modules["dasper.solve"] and module.Problem is dasper.Problem
    assert callable(dasper.solve)
    assert list(inspect.signature(dasper.solve).parameters) == ["problem", "progress"]
    got = dasper.solve(dasper.Problem(dasper.Target("stiffness", stiffness_N_per_m=25),
                                      dasper.LatticeGeometry(radius_mm=5, layers=10)))
    assert got.d1_mm == pytest.approx(dasper.api.solve(got.problem).d1_mm)


def _documented(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc if re.search(r"^(Parameters|Attributes)\n-{10,}$", doc, re.M) else ""


RESULT_TYPES = ("CalibrationResult", "ChecksResult", "LatticeResult", "MoldResult")


@pytest.mark.parametrize("name", sorted(EXPECTED - {"__version__"}) + list(RESULT_TYPES))
def test_every_exported_name_has_a_numpydoc_docstring(name):
    obj = getattr(dasper, name, None) or getattr(dasper.api, name)
    doc = _documented(obj)
    assert doc, f"{name}: no numpydoc 'Parameters' or 'Attributes' section"
    if dataclasses.is_dataclass(obj):
        missing = [f.name for f in dataclasses.fields(obj)
                   if not re.search(rf"^{f.name} :", doc, re.M)]
        assert not missing, f"{name}: fields not documented: {missing}"
    if inspect.isfunction(obj) or name == "solve":
        assert re.search(r"^Returns\n-{7,}$", doc, re.M), f"{name}: no 'Returns' section"
        params = [p for p in inspect.signature(obj).parameters if p != "self"]
        missing = [p for p in params if not re.search(rf"^{p} :", doc, re.M)]
        assert not missing, f"{name}: parameters not documented: {missing}"


def test_the_docstring_check_trips_on_a_plain_docstring():
    def plain(x):
        """Does a thing with x."""

    assert _documented(plain) == ""


# --- the results


@pytest.mark.slow  # a whole design (the README's script)
def test_every_result_is_json(readme_run, tmp_path):
    namespace, _, _ = readme_run
    lattice = dasper.build_lattice(dasper.LatticeGeometry(radius_mm=5, alpha_deg=15, layers=3,
                                                          d1_mm=1.2, d2_mm=1.2))
    results = {
        "simulate": namespace["b"],
        "solve": namespace["bend"],
        "design": namespace["design"],
        "coupon": dasper.coupon(dasper.LatticeGeometry(radius_mm=5, alpha_deg=15, layers=3,
                                                       d1_mm=1.11, d2_mm=1.11), 5.0, 5.0),
        "calibrate": dasper.calibrate(ROOT / "examples/calibration/paper-coupons.toml",
                                      tmp_path / "cal.toml", model="linear"),
        "build_lattice": lattice,
        "check_mesh": dasper.check_mesh(lattice),
        "build_mold": dasper.build_mold(dasper.Actuator(d1_mm=1.0), lattice=None),
    }
    for name, result in results.items():
        data = result.to_json()
        assert isinstance(data, dict) and data, name
        json.dumps(data, allow_nan=False)  # strict: no nan, no numpy, no objects
    assert results["build_lattice"].to_json()["genus"] == lattice.genus > 0
    assert {r["name"] for r in results["check_mesh"].to_json()["checks"]} >= {"watertight"}
    assert (tmp_path / "cal.toml").is_file()


def test_the_json_check_trips_on_numpy_and_nan():
    import numpy as np

    for bad in ({"x": np.float32(1.0)}, {"x": float("nan")}):
        with pytest.raises((TypeError, ValueError)):
            json.dumps(bad, allow_nan=False)


# --- import cost


def _loaded_by(code: str) -> list[str]:
    """The heavy packages (and dasper's service modules) a fresh process loads running `code`."""
    probe = (f"{code}\nimport sys\n"
             "heavy = {n.split('.')[0] for n in sys.modules} & "
             "{'click', 'matplotlib', 'manifold3d', 'trimesh'}\n"
             "services = [n for n in sys.modules if n.startswith('dasper.')]\n"
             "print(' '.join(sorted(heavy | ({'dasper-services'} if services else set()))))")
    res = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    return res.stdout.split()


@pytest.mark.slow  # a fresh process
def test_import_dasper_alone_loads_nothing_heavy():
    assert _loaded_by("import dasper") == []


@pytest.mark.slow  # a fresh process
def test_the_front_door_loads_no_cli_plotting_or_geometry_until_a_part_is_built():
    assert _loaded_by("from dasper import design, solve, simulate, calibrate, check_mesh"
                      ) == ["dasper-services"]


@pytest.mark.slow  # a fresh process
def test_the_import_check_trips_on_the_cli():
    assert "click" in _loaded_by("import dasper.cli")


@pytest.mark.slow  # a fresh process
def test_solve_is_callable_whatever_imported_its_module_first():
    code = ("import dasper.pipeline, dasper\n"
            "s = dasper.solve(dasper.Problem(dasper.Target('diameters', d1_mm=1.5, d2_mm=2.0),"
            " dasper.LatticeGeometry()))\n"
            "print(round(s.d1_mm, 3))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         check=True)
    assert res.stdout.split() == ["1.5"]


# --- bad input


@pytest.mark.parametrize("call, named", [
    (lambda: dasper.simulate(-1.0, 2.0), ["d1_mm", ">=", "-1"]),
    (lambda: dasper.simulate(1.0, 2.0, [0, 200]), ["pressures_kPa[1]", "<=", "200"]),
    (lambda: dasper.simulate(1.0, 2.0, fidelity="exact"), ["fidelity", "one of", "'exact'"]),
    (lambda: dasper.simulate(1.0, 2.0, materials=dasper.Materials(resin="wood")),
     ["materials.resin", "one of", "'wood'"]),
    (lambda: dasper.solve(dasper.Problem(dasper.Target("stiffness", stiffness_N_per_m=1e5),
                                         dasper.LatticeGeometry())),
     ["problem.target", "out of reach", "100000"]),
    (lambda: dasper.coupon(dasper.LatticeGeometry(), stroke_mm=0), ["stroke_mm", ">", "0"]),
    (lambda: dasper.read_spec(overrides={"actuator.L_mm": -5}), ["L_mm", ">=", "-5"]),
    (lambda: dasper.build_lattice(dasper.LatticeGeometry(d1_mm=0.3)), ["d1_mm", ">=", "0.3"]),
    (lambda: dasper.build_lattice(tolerance_mm=0), ["tolerance_mm", ">=", "0"]),
    (lambda: dasper.check_mesh(ROOT / "no-such.stl"), ["mesh", "not found", "no-such.stl"]),
    (lambda: dasper.calibrate(ROOT / "examples/calibration/paper-coupons.toml", model="fit"),
     ["model", "one of", "'fit'"]),
], ids=["d1", "pressure", "fidelity", "resin", "unreachable", "stroke", "spec", "strand",
        "tolerance", "mesh", "model"])
def test_bad_input_is_one_line_naming_the_parameter_the_rule_and_the_value(call, named):
    with pytest.raises(InputError) as info:
        call()
    text = str(info.value)
    assert isinstance(info.value, ValueError) and "\n" not in text
    assert all(part in text for part in named), text
