"""The documented ranges are the enforced ones: every input inside them is answered (exit 0, 1,
2 or 3, never 70), and a refusal is one line naming the option or key, the range and the value.

- the reduced lattice law covers a narrower angle and strand fill than the inputs: an actuation
  outside its table is refused by name, pointing at `--lattice-law linear` (docs/model.md
  sec. 7 "Range");
- the commands that write a print file take the printable strand diameters, one range for the
  option, the spec key and the CAD check; the analysis commands take the wider one;
- an empty spec file says, in one line, that it builds the built-in default.
"""

from __future__ import annotations

import json
import re

import click
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dasper.cli import all_commands, main
from dasper.cli.options import Quantity
from dasper.model.constants import STRANDS
from dasper.spec import RANGES, SCHEMA, parse, read

A, D, DP = RANGES["alpha_deg"], RANGES["d_mm"], RANGES["printable_d_mm"]
LINEAR_ANGLES = f"--lattice-law linear covers {A.low:g}..{A.high:g} deg"
SPEC_LINEAR = '[simulation].lattice_law = "linear" covers'


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line(res) -> str:
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.output and "internal error" not in res.output
    return lines[0]


# --- the reduced law's angle: refused by name, the linear law named (these exited 70)


@pytest.mark.parametrize("angle", [1, 5, 7.9, 30, 30.1, 35, 60])
@pytest.mark.parametrize("extra", [["--pressure-kpa", 80], ["--pressure-kpa", 80, "--fidelity",
                                                             "frame"], ["--plot", "p.png"]],
                         ids=["pressure", "frame", "plot"])
def test_simulate_outside_the_laws_angle_exits_2_naming_the_angle(angle, extra, tmp_path,
                                                                  monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run("simulate", "--d1", 1, "--d2", 2, "--angle-deg", angle, *extra)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith(f"error: --angle-deg {angle:g}")
    assert "reduced law's range 8..30 deg" in line and line.endswith(LINEAR_ANGLES)
    assert re.search(r"as built is [\d.]+ deg|is outside", line)
    assert list(tmp_path.iterdir()) == []  # no plot either


@pytest.mark.parametrize("angle", [5, 7.9, 30, 35, 60])
def test_the_linear_law_named_in_the_refusal_answers_there(angle):
    res = run("simulate", "--d1", 1, "--d2", 2, "--angle-deg", angle, "--pressure-kpa", 80,
              "--lattice-law", "linear", "--json")
    assert res.exit_code in (0, 1), res.output
    assert json.loads(res.stdout)["lattice_law"] == "linear"


def test_the_refusal_says_the_angle_as_built_when_it_differs_from_the_one_asked():
    # 30 deg is the table's end, but whole layers over 50 mm build 31.2 deg
    line = one_line(run("simulate", "--d1", 1, "--pressure-kpa", 80, "--angle-deg", 30))
    assert "--angle-deg 30: the lattice's strand angle as built is 31.23 deg" in line
    assert "--length-mm 50 mm" in line
    # inside the table as built: answered
    assert run("simulate", "--d1", 1, "--pressure-kpa", 80, "--angle-deg", 29).exit_code in (0, 1)


@pytest.mark.parametrize("args", [
    ["solve", "--bend-angle-deg", 15, "--pressure-kpa", 80, "--angle-deg", 5],
    ["solve", "--bend-angle-deg", 15, "--pressure-kpa", 80, "--angle-deg", 35],
    ["solve", "--tip-mm", "5,60", "--pressure-kpa", 80, "--angle-deg", 5],
    ["solve", "--bend-radius-mm", 300, "--pressure-kpa", 80, "--angle-deg", 7.9, "--d1", 1],
])
def test_solve_bending_outside_the_laws_angle_names_the_angle_and_the_linear_law(args):
    res = run(*args)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: --angle-deg") and line.endswith(LINEAR_ANGLES)


def test_a_profile_outside_the_laws_angle_is_refused_without_an_alternative():
    # profiles are fitted with the reduced law only: the line says so instead of a law
    res = run("solve", "--profile", "20:2,80:23", "--angle-deg", 5)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: --angle-deg 5: the lattice's strand angle as built is 4.95")
    assert "8..30 deg" in line and "profile targets are solved with the reduced law only" in line


# --- the reduced law's strand fill


@pytest.mark.parametrize("d,radius,ri,ro,fill", [
    (2.4, 3, 0.2, 6, "1.99"),  # the thick end: strands of adjacent layers overlap
    (0.05, 7.5, 4.5, 10, "0.0166"),  # the thin end, inside the analysis range
    (0.6, 20, 16, 23, "0.0408"),  # a printable strand on a wide, steep lattice
])
def test_simulate_outside_the_laws_fill_names_the_diameter(d, radius, ri, ro, fill):
    res = run("simulate", "--d1", d, "--d2", d, "--radius-mm", radius, "--ri-mm", ri,
              "--ro-mm", ro, "--angle-deg", 25 if radius == 20 else 15, "--pressure-kpa", 80)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith(f"error: --d1 {d:g} mm is strand fill {fill} at --radius-mm {radius:g}")
    assert "reduced law's range 0.06..0.97" in line
    assert line.endswith("--lattice-law linear covers every strand fill")
    lin = run("simulate", "--d1", d, "--d2", d, "--radius-mm", radius, "--ri-mm", ri,
              "--ro-mm", ro, "--angle-deg", 25 if radius == 20 else 15, "--pressure-kpa", 80,
              "--lattice-law", "linear")
    assert lin.exit_code in (0, 1), lin.output


def test_a_bending_targets_fixed_diameter_outside_the_fill_is_named():
    # R 3 mm: the table ends at d 1.17 mm, the fixed side's default 2 mm is beyond it
    res = run("solve", "--bend-angle-deg", 15, "--pressure-kpa", 80, "--radius-mm", 3,
              "--ri-mm", 0.2, "--ro-mm", 6)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: --d2 2 mm (the fixed side 2's default) is strand fill 1.66")
    assert "d 0.0725..1.17 mm here" in line
    given = run("solve", "--bend-angle-deg", 15, "--pressure-kpa", 80, "--radius-mm", 3,
                "--ri-mm", 0.2, "--ro-mm", 6, "--d1", 1.5)
    assert one_line(given).startswith("error: --d1 1.5 mm (the fixed side 1) is strand fill")


def test_a_lattice_whose_printable_strands_all_overfill_the_table_is_refused():
    res = run("solve", "--bend-angle-deg", 5, "--pressure-kpa", 80, "--radius-mm", 2,
              "--angle-deg", 10, "--tis-mm", 1, "--ri-mm", 0.5, "--ro-mm", 4)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: at --radius-mm 2 and strand angle 10")
    assert "none printable" in line and "--lattice-law linear" in line


# --- the same in design, by the spec's keys


def test_design_outside_the_laws_angle_names_the_key(tmp_path):
    res = run("design", "-o", tmp_path / "d", "--quiet", "--set", "actuator.alpha_deg=5")
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: [actuator].alpha_deg 5: the lattice's strand angle as built")
    assert "[actuator].L_mm 50 mm" in line and "8..30 deg" in line
    assert line.endswith(f"{SPEC_LINEAR} {A.low:g}..{A.high:g} deg")
    assert list(tmp_path.iterdir()) == []


def test_design_outside_the_laws_fill_names_the_diameter_key(tmp_path):
    res = run("design", "-o", tmp_path / "d", "--quiet", "--set", "target.d1_mm=0.6",
              "--set", "target.d2_mm=0.6", "--set", "actuator.Ris_mm=20",
              "--set", "actuator.alpha_deg=25", "--set", "actuator.ri_mm=16",
              "--set", "actuator.ro_mm=23")
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: [target].d1_mm 0.6 mm is strand fill")
    assert "[actuator].Ris_mm 20" in line and line.endswith(f"{SPEC_LINEAR} every strand fill")
    assert list(tmp_path.iterdir()) == []


def test_design_of_a_profile_outside_the_laws_angle_names_the_key(tmp_path):
    from tests.test_exit_codes import EXAMPLES

    res = run("design", EXAMPLES / "profile-pressure.toml", "-o", tmp_path / "d", "--quiet",
              "--set", "actuator.alpha_deg=35")
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: [actuator].alpha_deg 35:")
    assert "profile targets are solved with the reduced law only" in line


@pytest.mark.slow
def test_a_design_with_the_linear_law_builds_outside_the_reduced_laws_angle(tmp_path):
    out = tmp_path / "d"
    res = run("design", "-o", out, "--quiet", "--set", "actuator.alpha_deg=35",
              "--set", 'simulation.lattice_law="linear"', "--set", 'output.parts=["lattice"]',
              "--tolerance-mm", 0.2)
    assert res.exit_code in (0, 1), res.output
    report = json.loads((out / "report.json").read_text())
    assert report["solved"]["alpha_used_deg"] > 30


# --- a stiffness method without a model of the lattice (exited 70 too)


def test_the_corrected_form_where_joint_cores_meet_names_the_method():
    res = run("simulate", "--d1", 1, "--d2", 2, "--angle-deg", 5, "--fidelity", "corrected")
    assert res.exit_code == 2, res.output
    line = one_line(res)
    assert line.startswith("error: --fidelity corrected: the rigid joint cores of a 2 mm strand")
    assert line.endswith("use --fidelity solid")


def test_in_design_the_method_is_named_by_its_key(tmp_path):
    res = run("design", "-o", tmp_path / "d", "--quiet", "--set", "lattice.layers=3",
              "--set", "lattice.alpha_deg=4", "--set", 'output.parts=["lattice"]',
              "--fidelity", "corrected")
    assert res.exit_code == 2, res.output
    assert one_line(res).startswith("error: [simulation].fidelity corrected: the rigid joint")


# --- fuzz: the documented ranges, through the CLI, never exit 70


@given(angle=st.floats(A.low, A.high), d1=st.floats(D.low, D.high),
       d2=st.one_of(st.none(), st.floats(D.low, D.high)),
       pressure=st.one_of(st.none(), st.floats(0.0, RANGES["pressure_kPa"].high)),
       law=st.sampled_from(["reduced", "reduced", "linear"]),
       fidelity=st.sampled_from(["closed-form", "closed-form", "corrected"]))
@settings(max_examples=60, deadline=None)
def test_fuzz_simulate_over_the_documented_ranges_never_exits_70(angle, d1, d2, pressure, law,
                                                                 fidelity):
    args = ["simulate", "--d1", d1, "--angle-deg", angle, "--lattice-law", law,
            "--fidelity", fidelity]
    args += ["--d2", d2] if d2 is not None else []
    args += ["--pressure-kpa", pressure] if pressure is not None else []
    res = run(*args)
    assert res.exit_code in (0, 1, 2, 3), (args, res.output)
    if res.exit_code == 2:
        line = one_line(res)
        # one line that names the parameter it refuses
        assert re.match(r"error: (at )?--[a-z][a-z0-9-]*", line), (args, line)


@given(angle=st.floats(A.low, A.high), d2=st.one_of(st.none(), st.floats(DP.low, DP.high)),
       law=st.sampled_from(["reduced", "linear"]))
@settings(max_examples=8, deadline=None)
def test_fuzz_solve_bending_over_the_documented_angles_never_exits_70(angle, d2, law):
    args = ["solve", "--bend-angle-deg", 10, "--pressure-kpa", 80, "--angle-deg", angle,
            "--lattice-law", law]
    args += ["--d2", d2] if d2 is not None else []
    res = run(*args)
    assert res.exit_code in (0, 1, 2, 3), (args, res.output)
    if res.exit_code == 2:
        one_line(res)


@pytest.mark.slow
@given(angle=st.floats(A.low, A.high))
@settings(max_examples=6, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_fuzz_design_over_the_documented_angles_never_exits_70(angle, tmp_path_factory):
    # the design's refusals come before anything is built; the few angles that pass build a
    # short lattice-only part list quickly
    out = tmp_path_factory.mktemp("fz") / "d"
    res = run("design", "-o", out, "--quiet", "--set", f"actuator.alpha_deg={angle!r}",
              "--set", 'output.parts=["lattice"]', "--tolerance-mm", 0.2)
    assert res.exit_code in (0, 1, 2, 3), res.output
    if res.exit_code == 2:
        line = one_line(res)  # naming the key, or the parameter of the part it refuses
        assert re.search(r"\[[a-z]+\]\.|\b[a-z0-9]+_(mm|deg)\b", line), line
        assert not out.exists()


# --- printable strand diameters: one range for option, key and check


PRINT_COMMANDS = {"design": ("d1_mm", "d2_mm"), "lattice": ("d1_mm", "d2_mm"),
                  "mold": ("d1_mm", "d2_mm"), "coupon": ("d_mm", "d1_mm", "d2_mm")}
ANALYSIS_COMMANDS = {"simulate": ("d1_mm", "d2_mm"), "solve": ("d1_mm", "d2_mm")}


def test_the_printable_range_is_the_strand_limits_and_every_print_command_takes_it():
    assert (DP.low, DP.high) == (STRANDS.min_diameter_mm.value, STRANDS.max_diameter_mm.value)
    commands = all_commands()
    for table, rng in ((PRINT_COMMANDS, DP), (ANALYSIS_COMMANDS, D)):
        for name, params in table.items():
            for param in params:
                p = next(p for p in commands[name].params if p.name == param)
                assert isinstance(p, click.Option) and isinstance(p.type, Quantity)
                assert p.type.range is rng, (name, param)
    for key in ("d1_mm", "d2_mm", "fixed_d_mm"):
        assert RANGES[SCHEMA["target"][key].range] is DP, key


@pytest.mark.parametrize("args,option", [
    (["lattice", "--d1", 2.5, "-o", "x.stl"], "--d1"),
    (["lattice", "--d2", 0.59, "-o", "x.stl"], "--d2"),
    (["mold", "--d2", 2.5, "-o", "m"], "--d2"),
    (["coupon", "--d", 2.5], "--d"),
    (["coupon", "--d1", 1, "--d2", 2.41], "--d2"),
    (["design", "--d1", 2.5, "-o", "d"], "--d1"),
    (["design", "--set", "target.d2_mm=2.5", "-o", "d"], "[target].d2_mm"),
    (["design", "--set", "target.fixed_d_mm=2.5", "--set", "target.pressure_kPa=80",
      "--set", "target.bend_angle_deg=5", "-o", "d"], "[target].fixed_d_mm"),
])
def test_a_print_command_refuses_an_unprintable_diameter_by_name(args, option, tmp_path,
                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run(*args)
    assert res.exit_code == 2, res.output
    line = one_line(res)
    bound = f"<= {DP.high:g}" if "2.4" in line or "2.5" in str(args) else f">= {DP.low:g}"
    assert line.startswith(f"error: {option} must be "), line
    assert bound in line and "(got " in line
    assert list(tmp_path.iterdir()) == []


def test_the_printable_maximum_is_accepted_and_the_cad_check_enforces_it(tmp_path):
    from dasper.cad.lattice import check_printable
    from dasper.model.geometry import LatticeGeometry

    res = run("lattice", "--d1", DP.high, "--d2", DP.high, "--layers", 2, "--tolerance-mm", 0.2,
              "-o", tmp_path / "x.stl")
    assert res.exit_code in (0, 1), res.output
    with pytest.raises(ValueError, match=r"d2_mm must be <= 2.4 mm, the printable maximum"):
        check_printable(LatticeGeometry(7.5, 15.0, 2, 1.5, 2.5))


def test_the_analysis_commands_keep_their_wider_range():
    assert run("simulate", "--d1", 2.5).exit_code == 0
    res = run("simulate", "--d1", 10.5)
    assert one_line(res) == f"error: --d1 must be <= {D.high:g} (got 10.5)"


# --- an empty spec says so


@pytest.mark.parametrize("text", ["", "# only a comment\n", "[target]\n[actuator]\n"])
def test_a_spec_file_without_keys_has_the_note(text, tmp_path):
    spec_file = tmp_path / "s.toml"
    spec_file.write_text(text)
    assert read(spec_file).empty_note() == (f"note: {spec_file} holds no keys: the built-in "
                                            "default (DAS-PER A) is used")
    given_file = tmp_path / "g.toml"
    given_file.write_text(text + '\nname = "g"\n' if not text.startswith("[") else
                          '[target]\nd1_mm = 1.0\n')
    assert read(given_file).empty_note() is None
    assert parse({}).empty_note() is None  # the built-in default without a file: no note


@pytest.mark.slow
def test_design_of_an_empty_spec_says_so_in_one_line_and_not_under_quiet(tmp_path):
    spec_file = tmp_path / "s.toml"
    spec_file.write_text("# nothing yet\n")
    quick = ["--set", "lattice.layers=3", "--set", 'output.parts=["lattice"]',
             "--tolerance-mm", 0.2]
    res = run("design", spec_file, "-o", tmp_path / "a", *quick)
    assert res.exit_code == 0, res.output
    notes = [line for line in res.stderr.splitlines() if "holds no keys" in line]
    assert notes == [f"note: {spec_file} holds no keys: the built-in default (DAS-PER A) is "
                     "used with the command-line overrides"]
    res = run("design", spec_file, "-o", tmp_path / "b", "--quiet", *quick)
    assert res.exit_code == 0 and res.stderr == "", res.output
