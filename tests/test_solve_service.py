"""The one solve service (dasper/solve.py): `dasper solve`, `dasper simulate` and the design
pipeline all find their diameters through it, so what they print and write must not change
when their solving moved there.

tests/data/solve_before.json holds what the commands printed (JSON and text) and what
`pipeline.resolve` put in report.json's "solved" section, written by
`python tests/test_solve_service.py --write`. It guards the interface users script against (the
keys, their order, the exit codes, the text) and that no number moves by accident; a model
change that moves them on purpose regenerates the file in the same commit.

Tolerance: a float matches within a relative 1e-9 or an absolute 1e-9. The relative part is the
inverse solves' own `rtol` (dasper.model.inverse): a diameter is defined to that and no closer, and
a
new numpy/scipy release moves the last digits (seen: 2.5e-11 relative on a profile's d1). The
absolute part is for values that are zero but for round-off, the residuals of converged solves
(seen: 3.5724e-12 against 3.5727e-12 deg): 1e-9 in the target's own unit (deg, mm, N/m) is far
below anything printed or measured, and far above the round-off.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
BEFORE = DATA / "solve_before.json"
#: a calibration written once by `dasper calibrate examples/calibration/paper-coupons.toml
#: -o tests/data/paper-coupons-linear.cal.toml --model linear`
CAL = DATA / "paper-coupons-linear.cal.toml"
CAL_MARK = "<calibration file>"
REL = 1e-9  # see the module docstring
ABS = 1e-9

#: name -> the command line (after `dasper`); CAL_MARK stands for the calibration file
CLI_CASES = {
    "stiffness": ["solve", "--stiffness", "25"],
    "stiffness_table2": ["solve", "--stiffness", "25", "--radius-mm", "5", "--layers", "10"],
    "stiffness_corrected": ["solve", "--stiffness", "25", "--fidelity", "corrected"],
    "stiffness_resin_override": ["solve", "--stiffness", "25", "--E-mpa", "12", "--poisson",
                                 "0.45"],
    "half_stiffness": ["solve", "--half-stiffness", "2,6"],
    "stiffness_calibrated": ["solve", "--stiffness", "25", "--radius-mm", "5", "--layers", "10",
                             "--calibration", CAL_MARK],
    "bend_angle": ["solve", "--bend-angle-deg", "15", "--pressure-kpa", "80"],
    "bend_two_diameters": ["solve", "--bend-angle-deg", "10", "--elongation-mm", "15",
                           "--pressure-kpa", "80"],
    "bend_calibrated": ["solve", "--bend-angle-deg", "15", "--pressure-kpa", "80",
                        "--calibration", CAL_MARK],
    "at_stroke": ["solve", "--stiffness", "7", "--at-stroke-mm", "5", "--radius-mm", "5",
                  "--layers", "4"],
    "simulate_diameters": ["simulate", "--d1", "1.5", "--d2", "2.0"],
    "simulate_pressures_calibrated": ["simulate", "--d1", "1.0", "--d2", "2.0", "--pressure-kpa",
                                      "40,80", "--calibration", CAL_MARK],
}

#: name -> (spec file or None for the built-in default, overrides "section.key=value")
SPEC_CASES = {
    "default": (None, []),
    "das_per_b": ("examples/das-per-b.toml", []),
    "stiffness_target": ("examples/stiffness-target.toml", []),
    "table2": ("examples/table2-1.11mm.toml", []),
    "bend_target": ("examples/bend-target.toml", []),
    "profile_pressure": ("examples/profile-pressure.toml", []),
    "half_stiffness": (None, ["target.half_stiffness_N_per_m=[3.0, 5.0]"]),
    "stiffness_corrected": ("examples/stiffness-target.toml", ["simulation.fidelity=corrected"]),
    "overrides": ("examples/stiffness-target.toml",
                  ["materials.resin_E_MPa=12.0", "materials.resin_poisson=0.45"]),
    "silicone_override": ("examples/bend-target.toml", ["materials.silicone_C1_kPa=11.5"]),
    "calibrated": ("examples/stiffness-target.toml", [f"materials.calibration={CAL_MARK}"]),
}
#: report.json keys that are timings, not results
TIMINGS = ("stiffness_runtime_s",)


def run_cli(args: list[str]) -> dict:
    from dasper.cli import main

    res = CliRunner().invoke(main, [str(CAL) if a == CAL_MARK else a for a in args])
    return {"exit_code": res.exit_code, "stdout": res.stdout.replace(str(CAL), CAL_MARK)}


def cli_outputs(args: list[str]) -> dict:
    """What `dasper ARGS --json` and `dasper ARGS` print."""
    js, text = run_cli([*args, "--json"]), run_cli(args)
    return {"exit_code": [js["exit_code"], text["exit_code"]],
            "json": json.loads(js["stdout"]), "text": text["stdout"]}


def solved_section(spec_file: str | None, overrides: list[str]) -> dict:
    """report.json's "solved" section, as `dasper design` writes it, without its timings."""
    from dasper.pipeline import resolve
    from dasper.spec import parse, parse_assignment, read, with_overrides

    spec = read(ROOT / spec_file) if spec_file else parse({}, source="built-in default")
    assignments = [parse_assignment(o.replace(CAL_MARK, str(CAL))) for o in overrides]
    if assignments:
        spec = with_overrides(spec, assignments)
    solved = resolve(spec).solved
    for key in TIMINGS:
        assert solved.pop(key) >= 0
    return json.loads(json.dumps(solved))  # tuples -> lists, as report.json has them


def same(got, want, path: str = "") -> None:
    """Equal to REL or ABS for floats, exactly for everything else; names the first difference."""
    if isinstance(want, float) and isinstance(got, float):
        assert math.isclose(got, want, rel_tol=REL, abs_tol=ABS) or got == want, (
            f"{path}: {got!r} != {want!r}")
    elif isinstance(want, dict):
        assert isinstance(got, dict) and list(got) == list(want), (
            f"{path}: keys {list(got) if isinstance(got, dict) else got} != {list(want)}")
        for k in want:
            same(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{path}: {got!r} != {want!r}"
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            same(g, w, f"{path}[{i}]")
    else:
        assert got == want, f"{path}: {got!r} != {want!r}"


@pytest.fixture(scope="module")
def before() -> dict:
    return json.loads(BEFORE.read_text())


def test_the_comparison_trips_past_its_tolerance_and_on_a_key():
    same({"a": [1.0 + 5e-10, "x", 3e-10]}, {"a": [1.0, "x", 0.0]})
    with pytest.raises(AssertionError, match=r"\.a\[0\]"):
        same({"a": [1.0 + 1e-8]}, {"a": [1.0]})
    with pytest.raises(AssertionError, match=r"\.a\[0\]"):  # near 0: absolute
        same({"a": [1e-8]}, {"a": [0.0]})
    with pytest.raises(AssertionError, match="keys"):
        same({"b": 1.0}, {"a": 1.0})
    with pytest.raises(AssertionError, match="keys"):  # key order is part of the interface
        same({"b": 1.0, "a": 2.0}, {"a": 2.0, "b": 1.0})


# at_stroke is a nonlinear coupon solve of seconds: slow (the other cases keep the CLI fast)
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "at_stroke"
                                  else n for n in sorted(CLI_CASES)])
def test_cli_prints_what_it_printed_before(name, before):
    same(cli_outputs(CLI_CASES[name]), before["cli"][name], name)


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "profile_pressure"
                                  else n for n in sorted(SPEC_CASES)])
def test_report_solved_section_is_unchanged(name, before):
    same(solved_section(*SPEC_CASES[name]), before["spec"][name], name)


def test_a_target_names_what_its_kind_lacks():
    from dasper.solve import Target

    assert Target("stiffness", stiffness_N_per_m=25.0).kind == "stiffness"
    with pytest.raises(ValueError, match="needs stiffness_N_per_m"):
        Target("stiffness")
    with pytest.raises(ValueError, match="needs d1_mm, d2_mm"):
        Target("diameters")
    with pytest.raises(ValueError, match="target kind must be one of"):
        Target("stifness", stiffness_N_per_m=25.0)


def test_the_cli_and_a_spec_override_the_resin_alike():
    """One place applies the overrides: the same --E-mpa/--poisson and [materials] keys solve
    the same diameter on the same lattice, and each says where the value came from."""
    from dasper.model.geometry import LatticeGeometry
    from dasper.solve import Materials, Problem, Target, solve

    cli = cli_outputs(CLI_CASES["stiffness_resin_override"])["json"]
    spec = solved_section("examples/stiffness-target.toml",
                          ["materials.resin_E_MPa=12.0", "materials.resin_poisson=0.45",
                           "target.stiffness_N_per_m=25.0", "lattice.radius_mm=7.5",
                           "lattice.alpha_deg=" + repr(cli["alpha_deg"]),
                           f"lattice.layers={cli['layers']}"])
    assert spec["d1_mm"] == cli["d1_mm"] and cli["E_Pa"] == 12e6 and cli["poisson"] == 0.45
    geo = LatticeGeometry(radius_mm=7.5, alpha_deg=cli["alpha_deg"], layers=cli["layers"],
                          d1_mm=1.0, d2_mm=1.0)
    for source in ("user override", "spec override"):
        s = solve(Problem(Target("stiffness", stiffness_N_per_m=25.0), geo,
                          Materials(resin_E_MPa=12.0, resin_poisson=0.45,
                                    override_source=source)))
        assert s.d1_mm == cli["d1_mm"]
        assert (s.resin.E_source, s.resin.poisson_source) == (source, source)


# --- what a command imports: only what it uses (the CLI imports a command's module when it runs)

#: libraries `dasper solve --stiffness 25` must not load: meshes, the nonlinear frame's sparse
#: solver, plotting (issue 12: solve in 0.3 s; the benchmark times it, this keeps the cause out)
NOT_FOR_SOLVE = ("dasper.cad", "dasper.molds", "scipy", "trimesh", "manifold3d", "matplotlib",
                 "dasper.model.corotational", "dasper.model.frame", "dasper.pipeline")


def loaded_by(args: list[str]) -> set[str]:
    """The modules of NOT_FOR_SOLVE a fresh `dasper ARGS` has loaded when it exits."""
    code = ("import sys\n"
            "from dasper.cli import main\n"
            f"sys.argv = ['dasper', *{args!r}]\n"
            "try:\n"
            "    main()\n"
            "except SystemExit as exc:\n"
            "    assert exc.code == 0, exc.code\n"
            f"bad = {NOT_FOR_SOLVE!r}\n"
            "print(' '.join(sorted({b for b in bad for m in sys.modules\n"
            "                       if m == b or m.startswith(b + '.')})), file=sys.stderr)\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    return set(res.stderr.split())


@pytest.mark.slow
def test_solve_loads_no_mesh_frame_or_plotting_library():
    assert loaded_by(["solve", "--stiffness", "25"]) == set()
    assert loaded_by(["simulate", "--d1", "1.5", "--d2", "2"]) == set()


@pytest.mark.slow
def test_the_import_check_trips_on_a_command_that_needs_them():
    # the coupon runs the nonlinear frame (scipy.sparse); `--help` imports every command
    assert {"scipy", "dasper.model.corotational"} <= loaded_by(["coupon", "--help"])
    assert {"dasper.cad", "dasper.pipeline"} <= loaded_by(["--help"])


def test_every_command_is_where_the_cli_looks_for_it():
    import importlib

    from dasper.cli import COMMAND_MODULES, all_commands

    for name, module in COMMAND_MODULES.items():
        assert name in [c.name for c in importlib.import_module(module).COMMANDS], name
    assert sorted(all_commands()) == sorted(COMMAND_MODULES)


def write_before() -> None:
    data = {
        "_source": "python tests/test_solve_service.py --write (see the module docstring)",
        "cli": {name: cli_outputs(args) for name, args in CLI_CASES.items()},
        "spec": {name: solved_section(*case) for name, case in SPEC_CASES.items()},
    }
    BEFORE.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/test_solve_service.py --write")
    sys.path.insert(0, str(ROOT))
    write_before()
    subprocess.run(["git", "-C", str(ROOT), "status", "--short", str(BEFORE)], check=False)
