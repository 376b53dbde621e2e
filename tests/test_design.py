"""`dasper design`: every example end to end, the output folder's contract, exit codes, and a
fuzz of the CLI that must never leave a traceback or a partial folder."""

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dasper.cli import main

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))
# one 3MF plate per resin: the lattice's (named by its resin key) and the mold's
ACTUATOR_FILES = {"internal_structure.stl", "mold_half_1.stl", "mold_half_2.stl",
                  "center_pin.stl", "plate_grey-resin.3mf", "report.json", "report.md",
                  "report.html", "actuation.png", "stiffness.png", "parts.png",
                  "mold_section.png"}
LATTICE_FILES = {"internal_structure.stl", "report.json", "report.md", "report.html",
                 "stiffness.png", "parts.png"}


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir()] if folder.exists() else []


def _spec_target(example: Path) -> dict:
    import tomllib

    return tomllib.loads(example.read_text()).get("target", {})


@pytest.mark.slow
@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_designs(example, tmp_path):
    out = tmp_path / "out"
    res = run("design", example, "-o", out, "--quiet")
    # every example is a design that is fine: no check may fail on it (issue 11)
    assert res.exit_code == 0, res.output
    report = json.loads((out / "report.json").read_text())
    names = set(report["files"])
    expected = LATTICE_FILES if report["actuator"] is None else ACTUATOR_FILES
    expected = expected | {f"plate_{report['inputs']['materials']['resin']}.3mf"}
    assert expected <= names <= {p.name for p in out.iterdir()}
    assert all((out / n).stat().st_size > 0 for n in names)
    assert not [c for c in report["checks"] if c["status"] == "fail"]
    # the six stages, and the pictures and plates drawn beside them (dasper/background.py)
    assert set(report["timings_s"]) == {"solve", "simulate", "lattice", "mold", "checks",
                                           "report", "pictures"}
    solved = report["solved"]
    assert solved["stiffness_N_per_m"] == pytest.approx(sum(solved["half_stiffness_N_per_m"]))
    # the design is what the example asks for
    target = _spec_target(example)
    if "d1_mm" in target:
        assert (solved["d1_mm"], solved["d2_mm"]) == (target["d1_mm"], target["d2_mm"])
        assert (report["lattice"]["d1_mm"], report["lattice"]["d2_mm"]) == (
            target["d1_mm"], target["d2_mm"])
    if "stiffness_N_per_m" in target:
        assert solved["d1_mm"] == solved["d2_mm"]
        assert solved["stiffness_N_per_m"] == pytest.approx(target["stiffness_N_per_m"],
                                                            rel=1e-6)
    if "bend_angle_deg" in target:
        at = [s for s in report["states"] if s["pressure_kPa"] == target["pressure_kPa"]]
        assert at and at[0]["bend_angle_deg"] == pytest.approx(target["bend_angle_deg"],
                                                               rel=1e-6)
        fixed = "d1_mm" if target.get("fixed_side", 2) == 1 else "d2_mm"
        assert solved[fixed] == target.get("fixed_d_mm", 2.0)
    for key in ("radius_mm", "alpha_deg", "layers"):
        if key in (lat := _spec_section(example, "lattice")):
            got = solved["alpha_requested_deg" if key == "alpha_deg" else key]
            assert got == lat[key], key
    if report["actuator"] is not None:
        assert [s["pressure_kPa"] for s in report["states"]] == report["inputs"]["simulation"][
            "pressures_kPa"]
        assert all(s["converged"] for s in report["states"])
    # nothing but the finished folder is left beside it
    assert leftovers(tmp_path) == ["out"]


def _spec_section(example: Path, section: str) -> dict:
    import tomllib

    return tomllib.loads(example.read_text()).get(section, {})


@pytest.mark.slow
@pytest.mark.parametrize("fixed_side", [None, 1])
def test_bend_target_holds_the_fixed_side_default_side_2(fixed_side, tmp_path):
    """[target].fixed_side defaults to 2: side 2 keeps fixed_d_mm (default 2.0 mm) and side 1
    is solved, softer, so the robot bends toward side 2 (x < 0)."""
    spec = tmp_path / "bend.toml"
    extra = "" if fixed_side is None else f"fixed_side = {fixed_side}\n"
    # 3 deg at 40 kPa: within the default model's reach with the softer side below 2 mm (at
    # 80 kPa such strands bulge past the radial-strain limit, docs/model.md sec. 8.3)
    spec.write_text("[target]\npressure_kPa = 40.0\nbend_angle_deg = 3.0\n" + extra
                    + '[output]\nparts = ["lattice"]\n')
    res = run("design", spec, "-o", tmp_path / "out", "--quiet", "--tolerance-mm", "0.1")
    assert res.exit_code == 0, res.output
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    d1, d2 = report["solved"]["d1_mm"], report["solved"]["d2_mm"]
    last = next(s for s in report["states"] if s["pressure_kPa"] == 40.0)
    assert last["bend_angle_deg"] == pytest.approx(3.0, rel=1e-6)
    if fixed_side is None:
        assert d2 == 2.0 and d1 < d2
        assert last["tip_x_mm"] < 0  # toward the stiffer side 2
    else:
        assert d1 == 2.0 and d2 < d1
        assert last["tip_x_mm"] > 0


@pytest.mark.slow
def test_default_design_is_das_per_a_and_refuses_overwrite(tmp_path):
    out = tmp_path / "a"
    res = run("design", "-o", out, "--quiet")
    assert res.exit_code == 0, res.output
    report = json.loads((out / "report.json").read_text())
    assert (report["solved"]["d1_mm"], report["solved"]["d2_mm"]) == (1.5, 2.0)
    assert report["name"] == "das-per-a"
    before = (out / "report.json").read_text()
    res = run("design", "-o", out, "--quiet")
    assert res.exit_code == 2
    assert "exists; use --force" in res.stderr
    assert (out / "report.json").read_text() == before
    res = run("design", "-o", out, "--quiet", "--force", "--d1", "1.2",
              "--set", "output.parts=[\"lattice\"]")
    assert res.exit_code == 0, res.output
    assert json.loads((out / "report.json").read_text())["solved"]["d1_mm"] == 1.2
    assert not (out / "mold_half_1.stl").exists()  # the old folder was replaced whole
    assert sorted(leftovers(tmp_path)) == ["a"]


@pytest.mark.parametrize("args,needle", [
    (["--set", "actuator.ro_mm=4.0"], "[actuator].ro_mm must exceed ri_mm"),
    (["--set", "actuator.zz=1"], "unknown key [actuator].zz"),
    (["--d1", "-1"], "--d1 must be >= 0.6 (got -1)"),
    (["--set", "target.d1_mm=-1"], "[target].d1_mm must be >= 0.6 (got -1)"),
    (["--d1", "0.3"], "--d1 must be >= 0.6 (got 0.3)"),
    (["--tolerance-mm", "0"], "--tolerance-mm must be >= 0.005"),
    (["--set", "printer.tolerance_mm=0"], "[printer].tolerance_mm must be >= 0.005"),
    (["--set", "target.stiffness_N_per_m=1e6"], "out of reach"),
    (["--set", "simulation.pressures_kPa=[0, 500]"],
     "[simulation].pressures_kPa[1] must be <= 120 (got 500)"),
    (["--set", "bogus"], "--set must be section.key=VALUE"),
    (["does-not-exist.toml"], "spec file not found"),
])
def test_bad_input_exit_2_one_line_no_folder(args, needle, tmp_path):
    out = tmp_path / "x"
    res = run("design", *args, "-o", out, "--quiet")
    assert res.exit_code == 2, res.output
    assert needle in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert "Traceback" not in res.output
    assert leftovers(tmp_path) == []


# --- fuzz: random spec text and values through the CLI

keys = st.sampled_from(["name", "target.d1_mm", "target.d2_mm", "target.stiffness_N_per_m",
                        "target.pressure_kPa", "target.bend_angle_deg", "actuator.ro_mm",
                        "actuator.ri_mm", "actuator.L_mm", "actuator.alpha_deg",
                        "lattice.layers", "printer.tolerance_mm", "output.parts",
                        "simulation.pressures_kPa", "materials.resin", "nope.key"])
raw_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(lambda v: repr(v).replace("inf", "inf")),
    st.integers(-10**12, 10**12).map(str), st.text(max_size=6).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "true", "[]", "[1, 2]", '["lattice"]', "{a = 1}",
                     '"x"', "1e308", "-0.0", "0.5", "2.0"]))


@pytest.mark.slow
@given(pairs=st.lists(st.tuples(keys, raw_values), max_size=3),
       garbage=st.one_of(st.none(), st.binary(max_size=40)))
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_fuzz_cli_never_tracebacks_nor_leaves_partial_folders(pairs, garbage, tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    args = ["design", "-o", str(root / "out"), "--quiet", "--tolerance-mm", "0.2",
            "--set", 'output.parts=["lattice"]']
    if garbage is not None:
        spec = root / "spec.toml"
        spec.write_bytes(garbage)
        args.insert(1, str(spec))
    for key, value in pairs:
        args += ["--set", f"{key}={value}"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code in (0, 1, 2), (args, res.output)
    assert "Traceback" not in res.output and "internal error" not in res.output, args
    names = sorted(p.name for p in root.iterdir() if p.name != "spec.toml")
    if res.exit_code == 2:
        assert names == [], (args, names)
        assert len(res.stderr.strip().splitlines()) == 1
    else:
        assert names == ["out"]


@pytest.mark.slow
def test_a_failing_check_exits_1_and_still_writes_the_design(tmp_path):
    # ro 9.5 mm: the nominal cover outside the collar (0.6 mm) is accepted, but the worst-case
    # stack (seat gap, print accuracy, parting step) leaves less than 0.5 mm: a real failure
    out = tmp_path / "thin"
    res = run("design", "-o", out, "--quiet", "--tolerance-mm", "0.1",
              "--set", "actuator.ro_mm=9.5")
    assert res.exit_code == 1, res.output
    report = json.loads((out / "report.json").read_text())
    failed = {c["name"]: c for c in report["checks"] if c["status"] == "fail"}
    # (at this coarse tolerance the faceted strands also come within 0.5 mm of the wall)
    assert set(failed) <= {"worst-case cover outside (lattice seat + parting step)",
                           "silicone cover lattice to outer surface"}
    row = failed["worst-case cover outside (lattice seat + parting step)"]
    assert row["part"] == "mold" and row["value"] < row["limit"] == 0.5
    assert {"name", "status", "value", "limit", "unit", "source", "detail", "axis"} <= set(row)
