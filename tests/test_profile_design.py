"""Profile targets as the spec and the CLI give them (dasper/profile_design.py): parsing with
errors that name the key, the examples solved end to end, and their pictures."""

import tomllib
from pathlib import Path

import pytest

from dasper.profile_design import (
    parse_profile_option,
    parse_profile_target,
    profile_kind,
    solve_profile,
    write_pictures,
)
from model.constants import DEFAULT_RESIN, DEFAULT_SILICONE
from model.geometry import Actuator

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


@pytest.mark.parametrize("example", ["hook.toml", "three-zone.toml", "profile-pressure.toml"])
def test_examples_solve_and_draw(example, tmp_path):
    t = parse_profile_target(target_of(example))
    sol = solve_profile(t, Actuator(), DEFAULT_SILICONE, DEFAULT_RESIN)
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
