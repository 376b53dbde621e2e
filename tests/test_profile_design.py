"""Profile targets as the spec and the CLI give them (dasper/profile_spec.py, profile_solve.py,
profile_report.py): parsing with errors that name the key, the examples solved end to end,
and their pictures."""

import tomllib
from pathlib import Path

import pytest

from dasper.model.constants import DEFAULT_RESIN, DEFAULT_SILICONE
from dasper.model.geometry import Actuator
from dasper.profile_report import write_pictures
from dasper.profile_solve import solve_profile
from dasper.profile_spec import parse_profile_option, parse_profile_target, profile_kind

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def target_of(name: str) -> dict:
    return tomllib.loads((EXAMPLES / name).read_text())["target"]


def test_the_table_and_array_forms_are_one_profile():
    a = parse_profile_target({"profile": [[20, 5], [80, 40, 30]]})
    b = parse_profile_target({"profile": [{"pressure_kPa": 20, "bend_angle_deg": 5},
                                          {"pressure_kPa": 80, "bend_angle_deg": 40,
                                           "elongation_mm": 30}]})
    assert a == b and a.kind == "pressure" and a.points[1].elongation_mm == 30.0
    assert parse_profile_option("20:5, 80:40:30") == a.points
    assert profile_kind({"zones": []}) == "zones" and profile_kind({"bend_angle_deg": 3}) is None


@pytest.mark.parametrize(("target", "message"), [
    ({"profile": [[20]]}, r"\[target\]\.profile\[0\] must be \[pressure_kPa, bend_angle_deg\]"),
    ({"profile": [[20, 5], [20, 6]]}, "two points have the same pressure_kPa"),
    ({"profile": [[20, -5]]}, r"\[target\]\.profile\[0\]: bend_angle_deg must be >= 0"),
    ({"profile": [[200, 5]]}, r"profile\[0\]: pressure_kPa must be in \(0, 120\]"),
    ({"profile": [{"pressure_kPa": 20, "angle": 5}]}, r"profile\[0\]: unknown key 'angle'"),
    ({"profile": [[20, 5]], "pressure_kPa": 40}, "pressure_kPa cannot be combined with profile"),
    ({"profile": [[20, 5]], "bend_angle_deg": 4}, "bend_angle_deg cannot be combined"),
    ({"zones": [{"length_mm": 20, "bend_angle_deg": 0}]}, r"pressure_kPa is required"),
    ({"zones": [{"bend_angle_deg": 0}], "pressure_kPa": 80}, r"zones\[0\]: length_mm is required"),
    ({"zones": [{"length_mm": 20}], "pressure_kPa": 80},
     r"zones\[0\]: zone 1: give exactly one of bend_angle_deg, curvature_per_mm"),
    ({"zones": [{"length_mm": "x", "bend_angle_deg": 0}], "pressure_kPa": 80},
     r"zones\[0\]\.length_mm must be a finite number"),
    ({"centreline_mm": [[0, 10], [1, 20]], "pressure_kPa": 80}, "zone_lengths_mm is required"),
    ({"zones": [], "pressure_kPa": 80}, "zones must be a non-empty list"),
])
def test_bad_profile_targets_name_the_key(target, message):
    with pytest.raises(ValueError, match=message):
        parse_profile_target(target)


def test_bad_profile_options_name_the_point():
    with pytest.raises(ValueError, match=r"--profile point 2 '80' must be pressure:angle"):
        parse_profile_option("20:5,80")
    with pytest.raises(ValueError, match=r"--profile point 1 'a:5' must be"):
        parse_profile_option("a:5")


def test_a_zones_target_refuses_a_conflicting_body_length():
    t = parse_profile_target(target_of("hook.toml"))
    with pytest.raises(ValueError, match=r"\[actuator\]\.L_mm 50 differs from the zones' total "
                       "length 80 mm"):
        solve_profile(t, Actuator(), DEFAULT_SILICONE, DEFAULT_RESIN, length_given=True)


@pytest.mark.slow
@pytest.mark.parametrize("example", ["hook.toml", "three-zone.toml", "profile-pressure.toml"])
def test_examples_solve_and_draw(example, tmp_path):
    from dasper.calibration_use import builtin_calibration
    from dasper.model.calibration import calibrated_material
    from dasper.model.constants import RESINS

    # the examples are written for the default resin as a user gets it: calibrated
    cal = builtin_calibration(DEFAULT_RESIN)
    resin = calibrated_material(RESINS[DEFAULT_RESIN], cal, DEFAULT_RESIN)
    t = parse_profile_target(target_of(example))
    sol = solve_profile(t, Actuator(), DEFAULT_SILICONE, resin)
    names = write_pictures(sol, tmp_path, [0.0, 20.0, 40.0, 60.0, 80.0])
    for n in names:
        assert (tmp_path / n).stat().st_size > 10_000
    text = "\n".join(sol.report_lines())
    if t.kind == "zones":
        assert sol.graded() is not None
        assert len(sol.length.zones) == len(t.zones)
        for z in sol.length.zones:
            assert z.name in text and f"{z.d1_mm:.4g}" in text
            assert abs(z.deviation) < 1e-6
        assert "largest deviation" in text and "tip error" in text
    else:
        assert sol.fit.met and "| met |" in text


# ---------------------------------------------------------------------------------------------
# through the CLI (`dasper design`): every example runs in tests/test_design.py; here the
# product is measured and the refusals are checked


def design(spec_text: str, tmp_path: Path, *extra: str):
    from click.testing import CliRunner

    from dasper.cli import main

    spec = tmp_path / "spec.toml"
    spec.write_text(spec_text)
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["design", str(spec), "-o", str(out), "--quiet", *extra])
    return res, out


@pytest.mark.slow
def test_hook_design_writes_a_graded_lattice_of_the_solved_zones(tmp_path):
    import json

    from dasper.cad.exchange import load_mesh
    from tests.test_profile_lattice import _section_areas

    # at the data-sheet modulus, where the distal zone's thin strands bulge (a caution below)
    text = (EXAMPLES / "hook.toml").read_text() + \
        '\n[output]\nparts = ["lattice"]\n[materials]\ncalibration = "none"\n'
    res, out = design(text, tmp_path)
    assert res.exit_code == 0, res.output
    report = json.loads((out / "report.json").read_text())
    prof = report["solved"]["profile"]
    assert [z["name"] for z in prof["zones"]] == ["proximal", "distal"]
    assert {"centreline.png", "actuation.png", "internal_structure.stl"} <= set(report["files"])
    md = (out / "report.md").read_text()
    assert "## Bending profile" in md and "| distal |" in md and "tip error" in md
    # a graded design is summarised by its zones' diameters, not each side's largest
    (prox, dist) = prof["zones"]
    assert res.stdout.splitlines()[0].startswith(
        f"hook: graded, 2 zones: proximal d1 {prox['d1_mm']:.4g}, d2 {prox['d2_mm']:.4g} mm; "
        f"distal d1 {dist['d1_mm']:.4g}, d2 {dist['d2_mm']:.4g} mm; stiffness")
    # the bending zone's thin side is thinner than the straight zone's
    assert dist["d2_mm"] < prox["d2_mm"] - 0.5
    assert f"d2 {report['solved']['d2_mm']:.4g} mm," not in res.stdout
    assert (f"| strand diameter side 2 (x < 0), d2 | graded: proximal {prox['d2_mm']:.4g}, "
            f"distal {dist['d2_mm']:.4g} mm (largest 2 mm) |") in md
    # the distal zone's strand bulge: one note for all its pressures, a caution (exit 0)
    notes = [ln for ln in res.stdout.splitlines() if ln.startswith("note: actuation:")]
    assert len(notes) == 1 and notes[0].startswith(
        "note: actuation: distal: radial strain of the strands above 0.05 at ")
    assert report["model_state"]["valid"] is True
    # the strands in the written file: each zone's side-2 strand at its own diameter
    mesh = load_mesh(out / "internal_structure.stl")
    h = prof["layer_spacing_mm"]
    import math

    sin_a = math.sin(math.radians(prof["alpha_used_deg"]))
    for z_mm, zone in ((2.5 * h, prof["zones"][0]), ((prof["zones"][0]["layers"] + 4.5) * h,
                                                     prof["zones"][1])):
        sec = _section_areas(mesh, z_mm)
        for side, d in ((1, zone["d1_mm"]), (2, zone["d2_mm"])):
            assert len(sec[side]) == 2
            for a in sec[side]:
                # the ellipse pi r^2 / sin(alpha) of a straight tube; the helix's curvature
                # adds ~3 % at d = 2 on R = 7.5 (measured 3.4 %)
                assert a == pytest.approx(math.pi * (d / 2) ** 2 / sin_a, rel=0.06)
    assert report["lattice_mesh"]["genus"] == 2 * sum(z["layers"] for z in prof["zones"]) + 3


@pytest.mark.parametrize(("zones", "message"), [
    ('[[target.zones]]\nlength_mm = 25\nbend_angle_deg = 0\n'
     '[[target.zones]]\nname = "distal"\nlength_mm = 55\nbend_angle_deg = 170\n',
     r"error: \[target\]: distal: bend 170 deg at 80 kPa is out of reach: a piece 54\.4 mm "
     r"long .* reaches bend angle"),
    ('[[target.zones]]\nlength_mm = 50\nbend_angle_deg = 3\n'
     '[[target.zones]]\nname = "tip"\nlength_mm = 1\nbend_angle_deg = 1\n',
     r"error: \[target\]: tip: length_mm 1 is shorter than one layer: h = 3\.157 mm"),
    ('[[target.zones]]\nlength_mm = 50\nbend_angle_deg = 3\nwidth_mm = 2\n',
     r"error: \[target\]\.zones\[0\]: unknown key 'width_mm'"),
])
def test_design_refuses_a_bad_zone_naming_it(zones, message, tmp_path):
    res, out = design(f'name = "bad"\n[target]\npressure_kPa = 80.0\n{zones}', tmp_path)
    assert res.exit_code == 2, res.output
    assert len(res.output.strip().splitlines()) == 1
    assert __import__("re").search(message, res.output), res.output
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["spec.toml"]


@pytest.mark.slow
def test_design_refuses_an_unreachable_pressure_profile(tmp_path):
    res, out = design('name = "bad"\n[target]\nprofile = [[20, 5], [80, 40]]\n', tmp_path)
    assert res.exit_code == 2, res.output
    assert "bend angle 5 deg at 20 kPa is out of reach" in res.output
    assert "the nearest reachable curve" in res.output and not out.exists()


@pytest.mark.slow
def test_solve_profile_on_the_cli():
    import json

    from click.testing import CliRunner

    from dasper.cli import main

    run = CliRunner().invoke
    res = run(main, ["solve", "--profile", "20:4,80:25"])
    assert res.exit_code == 0, res.output
    assert "residual" in res.output and "d1 " in res.output
    res = run(main, ["solve", "--profile", "20:4,80:25", "--json"])
    data = json.loads(res.stdout)
    assert data["kind"] == "pressure" and len(data["points"]) == 2
    assert all(p["met"] for p in data["points"])
    res = run(main, ["solve", "--profile", "20:5,80:40"])
    assert res.exit_code == 2 and "the nearest reachable curve" in res.output
    res = run(main, ["solve", "--profile", "20:5,80"])
    assert res.exit_code == 2 and "--profile point 2" in res.output
    res = run(main, ["solve", "--profile", "20:2", "--pressure-kpa", "80"])
    assert res.exit_code == 2 and "--profile is a target of its own" in res.output
