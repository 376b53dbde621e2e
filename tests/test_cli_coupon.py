"""`dasper coupon` through click's CliRunner: the paper's protocol, its reports and refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

import dasper.model.corotational as cr
import dasper.model.coupon_pull as cp
from dasper.cli import main
from dasper.model.calibration import read_protocol, region_increments
from dasper.model.frame import lattice_frame
from dasper.model.geometry import LatticeGeometry

FAST = ["--elements-per-segment", "4"]


def run(*args: str):
    return CliRunner().invoke(main, list(args))


@pytest.mark.slow
@pytest.mark.parametrize("lattice", [
    ["--d", "0.74"], ["--d", "1.11"], ["--d", "1.66"],  # the paper's Table II coupons
    ["--d1", "1.5", "--d2", "2.0", "--radius-mm", "7.5", "--length-mm", "50"],  # DAS-PER A
])
def test_paper_coupons_follow_the_protocol(lattice: list[str]) -> None:
    # the data-sheet modulus, as the frame below takes it
    res = run("coupon", *lattice, *FAST, "--json", "--calibration", "none")
    assert res.exit_code == 0, res.output
    assert res.stderr == ""  # --json: silent
    out = json.loads(res.stdout)
    curve = out["curve"]
    assert [r["stroke_mm"] for r in curve] == pytest.approx([0, 5, 10, 15, 20, 25, 30])
    assert all(r["converged"] and r["residual"] < cr.RESIDUAL_TOL for r in curve)
    force = [r["force_N"] for r in curve]
    assert np.all(np.diff(force) > 0)
    slopes = [r["increment_slope_N_per_m"] for r in curve[1:]]
    assert slopes == pytest.approx(list(np.diff(force) / 5e-3))
    lat = out["lattice"]
    linear = lattice_frame(LatticeGeometry(lat["radius_mm"], lat["alpha_deg"], lat["layers"],
                                           lat["d1_mm"], lat["d2_mm"]),
                           elements_per_segment=4).stiffness_N_per_m
    assert out["small_strain_stiffness_N_per_m"] == pytest.approx(linear, rel=1e-6)
    # the curve stiffens, so the protocol's average sits between the start and the end
    assert linear < out["protocol_stiffness_N_per_m"] < slopes[-1]
    region = out["linear_region"]
    assert out["protocol_stiffness_N_per_m"] == pytest.approx(
        np.mean(slopes[:region["increments"]]))
    assert 0 < out["max_strand_strain"]["value"] < out["max_strand_strain"]["elongation_at_break"]
    assert out["contact"]["stroke_mm"] is None
    assert out["completed"]


def test_das_per_a_is_the_lattice_of_50_mm() -> None:
    res = run("coupon", "--d1", "1.5", "--d2", "2.0", "--radius-mm", "7.5", "--length-mm", "50",
              *FAST, "--stroke-mm", "5", "--json")
    out = json.loads(res.stdout)
    assert out["lattice"]["length_mm"] == pytest.approx(50.0)
    assert out["lattice"]["layers"] == 16


def test_linear_region_rules() -> None:
    slopes = [10.0, 10.5, 11.0, 14.0, 20.0]
    assert region_increments(slopes, "auto", 0.10) == 3  # 14 is 25 % above the run's mean
    assert region_increments(slopes, "auto", 0.01) == 1  # at least the first increment
    assert region_increments(slopes, "auto", 0.50) == 4
    assert region_increments(slopes, "all", 0.10) == 5
    assert region_increments(slopes, "first-2", 0.10) == 2
    with pytest.raises(ValueError, match="needs 6 increments"):
        region_increments(slopes, "first-6")
    # a simulated curve: only converged increments count, the region's stroke is read off it
    stroke = [0.0, 1.0, 2.0, 3.0, 4.0]
    force = [0.0, 0.010, 0.0205, 0.0315, 0.050]
    reading = read_protocol(stroke, force, [True] * 5, "auto", 0.10)
    assert reading is not None and reading.increments == 3
    assert reading.stiffness_N_per_m == pytest.approx((10.0 + 10.5 + 11.0) / 3)
    assert reading.stroke_mm == (0.0, 3.0)
    assert read_protocol(stroke, force, [True, False, False, False, False]) is None


@pytest.mark.slow
def test_linear_region_option_changes_the_protocol_stiffness() -> None:
    args = ["coupon", "--d", "1.11", "--layers", "4", *FAST, "--stroke-mm", "9", "--step-mm",
            "3", "--json"]
    allr = json.loads(run(*args, "--linear-region", "all").stdout)
    first = json.loads(run(*args, "--linear-region", "first-1").stdout)
    f = [r["force_N"] for r in allr["curve"]]
    assert allr["protocol_stiffness_N_per_m"] == pytest.approx(f[-1] / 9e-3)  # the secant
    assert first["protocol_stiffness_N_per_m"] == pytest.approx(f[1] / 3e-3)
    assert first["protocol_stiffness_N_per_m"] < allr["protocol_stiffness_N_per_m"]


def test_text_report_names_every_figure() -> None:
    res = run("coupon", "--d", "1.11", "--layers", "4", *FAST, "--stroke-mm", "6", "--step-mm",
              "3", "--quiet")
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    for needle in ("small-strain stiffness:", "protocol stiffness:", "linear region auto",
                   "largest strand strain:", "elongation at break 60 %", "contact: none",
                   "strands straight at"):
        assert needle in res.stdout


@pytest.mark.slow
def test_strand_strain_above_break_is_reported() -> None:
    """Pulled until the strands are straight (4 layers, 40 mm): they must stretch past 60 %."""
    res = run("coupon", "--d", "1.11", "--layers", "4", "--elements-per-segment", "2",
              "--stroke-mm", "40", "--step-mm", "10")
    assert res.exit_code == 0, res.output
    assert "EXCEEDS" in res.stdout
    assert "exceeds the resin's elongation at break" in res.stderr
    out = json.loads(run("coupon", "--d", "1.11", "--layers", "4", "--elements-per-segment",
                         "2", "--stroke-mm", "40", "--step-mm", "10", "--json").stdout)
    assert out["max_strand_strain"]["exceeds_break"]
    first = next(r["stroke_mm"] for r in out["curve"] if r["max_strand_strain"] > 0.6)
    assert first - 10 < out["max_strand_strain"]["break_stroke_mm"] <= first
    assert out["straight_strand_stroke_mm"] < 40


@pytest.mark.slow
def test_contact_is_reported_and_marks_the_states_beyond() -> None:
    res = run("coupon", "--d", "1.4", "--radius-mm", "2.5", "--angle-deg", "30", "--layers", "4",
              *FAST, "--stroke-mm", "12", "--step-mm", "2", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    touch = out["contact"]["stroke_mm"]
    assert touch is not None and 4 < touch < 12
    assert [r["beyond_contact"] for r in out["curve"]] == [
        r["stroke_mm"] > touch for r in out["curve"]]
    text = run("coupon", "--d", "1.4", "--radius-mm", "2.5", "--angle-deg", "30", "--layers",
               "4", *FAST, "--stroke-mm", "12", "--step-mm", "2")
    assert "strands touch at" in text.stderr


def test_exhausted_cutback_exits_1_with_the_partial_curve(monkeypatch) -> None:
    """Newton allowed one iteration only: no increment converges, the command says so."""
    monkeypatch.setattr(cr, "MAX_ITERATIONS", 1)
    res = run("coupon", "--d", "1.11", "--layers", "4", *FAST, "--stroke-mm", "6", "--step-mm",
              "3", "--json")
    assert res.exit_code == 1
    out = json.loads(res.stdout)
    assert not out["completed"] and "cut-back exhausted" in out["message"]
    assert not out["curve"][-1]["converged"]
    assert "error: the nonlinear solve stopped" in res.stderr


def test_plot_is_written(tmp_path) -> None:
    png = tmp_path / "coupon.png"
    res = run("coupon", "--d", "1.11", "--layers", "4", *FAST, "--stroke-mm", "6", "--step-mm",
              "3", "--quiet", "--plot", str(png))
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["coupon.png"]  # no temporary left


#: a bad command line (after `dasper coupon`, which adds --stroke-mm 30 unless the row has one)
#: | what its one-line error must say
BAD_INPUT = """
--d 0                               | --d must be >= 0.6
--d -1                              | --d must be >= 0.6
                                    | give the strand diameter
--d1 1.0                            | give the strand diameter
--d 1 --d1 1                        | not both
--d 1 --step-mm 40                  | --step-mm must not exceed --stroke-mm
--d 1 --stroke-mm 0                 | --stroke-mm must be > 0
--d 1 --stroke-mm nan               | --stroke-mm must be finite
--d 1 --stroke-mm 500               | --stroke-mm must be <= 185
--d 1 --stroke-mm 150               | --stroke-mm must be at most 5 x
--d 1 --linear-region middle        | --linear-region must be auto, all or first-N
--d 1 --linear-region first-9       | first-N needs 1 <= N <= 6
--d 1 --linearity-tol 0             | --linearity-tol': 0.0 is not in the range 0<x<1
--d 1 --layers 4 --length-mm 20     | --layers or --length-mm
--d 2 --radius-mm 0.9               | --radius-mm: radius_mm must exceed d/2
--d 1 --angle-deg 95                | --angle-deg must be <= 89
--d 1 --layers 0                    | --layers
--d 1 --elements-per-segment 1      | --elements-per-segment
--d 1 --material steel              | --material
--d 1 --E-mpa -3                    | --E-mpa must be >= 0.1
"""


@pytest.mark.parametrize(("args", "needle"), [
    (args.split(), needle.strip())
    for args, needle in (row.split("|") for row in BAD_INPUT.strip("\n").splitlines())])
def test_bad_input_is_one_line_exit_2(args: list[str], needle: str, tmp_path) -> None:
    png = tmp_path / "never.png"
    res = run("coupon", *args, "--stroke-mm" if "--stroke-mm" not in args else "--quiet",
              *(["30"] if "--stroke-mm" not in args else []), "--plot", str(png))
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert needle in lines[0], lines[0]
    assert not png.exists()


def test_plot_into_a_missing_folder_is_refused(tmp_path) -> None:
    res = run("coupon", "--d", "1.11", "--layers", "2", *FAST, "--stroke-mm", "2", "--step-mm",
              "1", "--plot", str(tmp_path / "nope" / "c.png"))
    assert res.exit_code == 2
    assert res.stderr.startswith("error: --plot: the folder")
    assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_diameter_at_stroke_meets_the_target_and_is_thinner() -> None:
    """A stiffness asked at 10 mm of pull needs a thinner strand than the same small-strain
    stiffness (the coupon stiffens), and the design it returns meets it when re-simulated."""
    from dasper.model.geometry import LatticeGeometry
    from dasper.model.stiffness import diameter_for_stiffness_mm, resolve_material
    from dasper.solve import diameter_at_stroke

    mat = resolve_material("flexible-resin")
    d_small = float(diameter_for_stiffness_mm(7.0, 5.0, 15.0, 4, mat))
    geo = LatticeGeometry(radius_mm=5.0, alpha_deg=15.0, layers=4, d1_mm=d_small, d2_mm=d_small)
    out = diameter_at_stroke(geo, mat, "closed-form", 7.0, 5.0, elements_per_segment=4)
    d = out.lattice.d1_mm
    assert d < d_small
    assert out.stiffness_at_stroke_N_per_m == pytest.approx(7.0, rel=2e-4)
    assert out.stiffening_factor > 1.0
    again = cp.coupon_test(d, d, 5.0, 15.0, 4, 5.0, 5.0, mat, 4)
    factor = again.force_N[-1] / 5e-3 / again.small_strain_stiffness_N_per_m
    assert factor == pytest.approx(out.stiffening_factor, rel=1e-9)


@pytest.mark.slow
def test_solve_at_stroke_keeps_both_stiffnesses_labelled() -> None:
    """solve --stiffness K alone is small-strain; with --at-stroke-mm K is the coupon's secant
    at that stroke, the design is thinner, and the JSON carries both."""
    base = ["solve", "--stiffness", "7", "--radius-mm", "5", "--layers", "4", "--json"]
    small = json.loads(run(*base).stdout)
    res = run(*base, "--at-stroke-mm", "5")
    assert res.exit_code == 0, res.output
    assert res.stderr == ""  # --json: silent
    out = json.loads(res.stdout)
    at = out["at_stroke"]
    assert at["stiffness_at_stroke_N_per_m"] == pytest.approx(7.0, rel=2e-4)
    assert at["small_strain_design_d_mm"] == pytest.approx(small["d1_mm"])
    assert out["d1_mm"] < small["d1_mm"]
    assert out["stiffness_N_per_m"] == pytest.approx(at["small_strain_stiffness_N_per_m"])
    assert out["stiffness_N_per_m"] < 7.0
    assert "at_stroke" not in small


@pytest.mark.parametrize(("args", "needle"), [
    (["--half-stiffness", "2,6", "--at-stroke-mm", "5"], "--at-stroke-mm goes with --stiffness"),
    (["--stiffness", "7", "--at-stroke-mm", "0"], "--at-stroke-mm must be > 0"),
    (["--stiffness", "7", "--at-stroke-mm", "5", "--fidelity", "solid"],
     "--at-stroke-mm works with --fidelity"),
])
def test_solve_at_stroke_refuses_bad_input(args: list[str], needle: str) -> None:
    res = run("solve", *args)
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("error:") and needle in res.stderr
