"""The default resin is calibrated: the packaged calibrations are what `dasper calibrate` makes
of the paper's coupons, every prediction uses the one of its own model, and the data-sheet
modulus stays one option away."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from dasper.cli import main

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "model" / "data"
SAMPLES = ROOT / "examples" / "calibration" / "paper-coupons.toml"
STIFFNESS = ["solve", "--stiffness", "25", "--radius-mm", "5", "--angle-deg", "15", "--layers",
             "10", "--json"]


def _same(got, want, path=""):
    """Equal but floats, which may differ in their last digits across numpy releases."""
    if isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-9), path
    elif isinstance(want, dict):
        assert sorted(got) == sorted(want), path
        for k in want:
            _same(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _same(g, w, f"{path}[{i}]")
    else:
        assert got == want, path


@pytest.mark.parametrize("model", ["linear", "frame"])
def test_the_packaged_calibration_is_what_calibrate_makes_of_the_paper_coupons(model, tmp_path,
                                                                               monkeypatch):
    monkeypatch.chdir(ROOT)  # the samples path recorded in the file is the repository's
    out = tmp_path / "cal.toml"
    res = CliRunner().invoke(main, ["calibrate", "examples/calibration/paper-coupons.toml",
                                    "-o", str(out), "--model", model, "--quiet"])
    assert res.exit_code == 0, res.output
    shipped = tomllib.loads((DATA / f"flexible-resin.{model}.cal.toml").read_text())
    made = tomllib.loads(out.read_text())
    for when in (shipped, made):  # when it was written is not what it holds
        del when["calibration"]["date"]
    _same(made, shipped)


def run(args: list[str]) -> dict:
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_the_default_is_the_packaged_linear_calibration():
    default = run(STIFFNESS)
    explicit = run([*STIFFNESS, "--calibration",
                    str(DATA / "flexible-resin.linear.cal.toml")])
    assert default["d1_mm"] == pytest.approx(explicit["d1_mm"], rel=1e-12)
    assert default["calibration"]["calibrated"] is True
    assert "built-in calibration" in default["calibration"]["file"]


def test_the_data_sheet_is_one_option_away_and_an_override_stands_alone():
    datasheet = run([*STIFFNESS, "--material", "flexible-resin-datasheet"])
    none = run([*STIFFNESS, "--calibration", "none"])
    override = run([*STIFFNESS, "--E-mpa", "10.05"])
    default = run(STIFFNESS)
    assert datasheet["d1_mm"] == pytest.approx(none["d1_mm"], rel=1e-12)
    assert override["d1_mm"] == pytest.approx(none["d1_mm"], rel=1e-12)
    assert none["calibration"]["calibrated"] is False
    # the calibrated resin is stiffer: a thinner strand meets the same target
    assert default["d1_mm"] < 0.8 * none["d1_mm"]


def test_a_coupon_prediction_uses_the_frame_fit_and_no_refit_note():
    res = CliRunner().invoke(main, ["coupon", "--d", "1.11", "--radius-mm", "5", "--layers",
                                    "10"])
    assert res.exit_code == 0, res.output
    assert "flexible-resin.frame.cal.toml" in res.output
    assert "refit with dasper calibrate" not in res.output
    solve = CliRunner().invoke(main, STIFFNESS[:-1])
    assert "refit with dasper calibrate" not in solve.output


def test_a_spec_can_ask_for_no_calibration(tmp_path):
    from dasper.pipeline import resolve
    from dasper.spec import parse

    on = resolve(parse({}, source="built-in default"))
    off = resolve(parse({"materials": {"calibration": "none"}}, source="built-in default"))
    assert on.solved["stiffness_N_per_m"] > 2.5 * off.solved["stiffness_N_per_m"]
