"""Invalid means invalid: a state far outside what the actuation model describes (the strands'
radial strain past INVALID_RADIAL_STRAIN) is invalid in every command that reports states
(exit 1, one stderr line per kind, a `valid` flag in the JSON, the first line of report.md),
while a mild step past the paper's assumption 1 (above MAX_RADIAL_STRAIN, up to the invalid
threshold) stays a caution, printed once per kind with its count and pressures."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from dasper.cli import main
from dasper.model.actuation import simulate, sweep
from dasper.model.calibration import RESIN_TEST
from dasper.model.constants import RESINS
from dasper.model.geometry import Actuator
from dasper.model.states import group_warnings
from dasper.model.strands import INVALID_RADIAL_STRAIN, MAX_RADIAL_STRAIN

ROOT = Path(__file__).resolve().parents[1]
#: DAS-PER A with side 1 thinned to 0.65 mm: radial strain 0.416 at 70 kPa and 0.498 at 80 kPa,
#: far past the invalid threshold, below it (a caution) at 20..60 kPa
THIN = ("--d1", "0.65", "--d2", "2.0")
#: a design run that writes only the lattice, coarsely tessellated (seconds, not tens)
QUICK = ("--quiet", "--tolerance-mm", "0.1", "--set", 'output.parts=["lattice"]')


def run(*args: object):
    # the states these tests name are the data-sheet modulus's (uncalibrated), as the model's
    # functions above take it; the default resin's built-in calibration stiffens them
    if args and args[0] in ("simulate", "design"):
        args = (*args, "--calibration", "none")
    return CliRunner().invoke(main, [str(a) for a in args])


# ---- the threshold ---------------------------------------------------------------------------


def test_the_invalid_threshold_is_named_with_its_source():
    t = INVALID_RADIAL_STRAIN.value
    assert t == pytest.approx(math.sqrt(2.0) - 1.0, rel=1e-12)
    # the section's area doubled: the cap force left out equals the one kept
    assert (1.0 + t) ** 2 == pytest.approx(2.0, rel=1e-12)
    assert MAX_RADIAL_STRAIN.value < t < RESINS["flexible-resin"].elongation_at_break
    assert "sqrt(2) - 1" in INVALID_RADIAL_STRAIN.source and "60 %" in INVALID_RADIAL_STRAIN.source


def test_docs_state_the_threshold_and_its_reason():
    """docs/model.md sec. 6 gives the same number as the constant, and why."""
    text = (ROOT / "docs" / "model.md").read_text()
    paras = text.split("\n\n")
    k = next(i for i, p in enumerate(paras) if "`INVALID_RADIAL_STRAIN`" in p)
    flat = " ".join(paras[k].split())
    assert f"Above **{INVALID_RADIAL_STRAIN.value:.3g}** (`INVALID_RADIAL_STRAIN`" in flat
    assert "sqrt(2) - 1" in flat and "elongation at break" in flat
    # the caution limit beside it, in the paragraph before
    caution = " ".join(paras[k - 1].split())
    assert f"Above **{MAX_RADIAL_STRAIN.value * 100:g} %** (`MAX_RADIAL_STRAIN`" in caution


def test_the_hoop_feedback_argument_holds_at_the_threshold():
    """The threshold's second reason, checked on the model: where a side's radial strain is
    sqrt(2) - 1, its strands' strain times 1 + r (the hoop load on the grown cavity) is the
    Flexible Resin's elongation at break within a few percent."""
    from scipy.optimize import brentq

    def radial(d1: float) -> float:
        return max(simulate(Actuator(d1_mm=d1), [80.0]).states[0].radial_strain)

    t = INVALID_RADIAL_STRAIN.value
    d = brentq(lambda x: radial(x) - t, 0.6, 1.0, xtol=1e-6)
    s = simulate(Actuator(d1_mm=d), [80.0]).states[0]
    assert max(s.strand_strain) * (1 + t) == pytest.approx(0.6, rel=0.05)


# ---- the states ------------------------------------------------------------------------------


def test_a_state_past_the_threshold_is_invalid_and_a_mild_one_a_caution():
    res = simulate(Actuator(d1_mm=0.65), [40.0, 80.0])
    mild, far = res.states
    assert MAX_RADIAL_STRAIN.value < max(mild.radial_strain) < INVALID_RADIAL_STRAIN.value
    assert mild.valid and [f.invalid for f in mild.findings] == [False]
    assert max(far.radial_strain) > INVALID_RADIAL_STRAIN.value
    assert not far.valid and [f.invalid for f in far.findings] == [True]
    assert far.to_dict()["valid"] is False and mild.to_dict()["valid"] is True
    # the vectorized validity the inverse searches with says the same
    g = sweep([0.65], [2.0], [40.0, 80.0])
    assert g["valid"].ravel().tolist() == [True, False]


def test_the_inverse_refuses_a_bend_reached_only_past_the_threshold():
    from dasper.model.inverse import inverse_design
    from dasper.model.stiffness import UnreachableTarget

    # 27 deg at 80 kPa with d2 2 mm needs d1 ~0.68 mm: radial strain 0.45
    with pytest.raises(UnreachableTarget):
        inverse_design(80.0, bend_angle_deg=27.0)
    ok = inverse_design(80.0, bend_angle_deg=20.0)  # d1 ~0.89 mm: radial 0.25, a caution
    assert ok.state.valid and ok.state.warnings


def test_warnings_group_by_kind_with_count_pressures_and_extreme():
    res = simulate(Actuator(d1_mm=0.65), [0.0, 20.0, 40.0, 60.0, 70.0, 80.0])
    groups = group_warnings(res.states)
    assert [(g.invalid, g.count) for g in groups] == [(False, 3), (True, 2)]
    caution, invalid = groups
    assert caution.pressures_kPa == (20.0, 40.0, 60.0)
    assert caution.extreme == pytest.approx(max(res.states[3].radial_strain))
    assert caution.line().startswith(
        "radial strain of the strands above 0.05 at 3 pressures (20..60 kPa, up to 0.34): "
        "the hoop tension")
    assert invalid.line().startswith(
        "radial strain of the strands above 0.414 at 2 pressures (70..80 kPa, up to 0.498): "
        "far outside the model")


def test_a_graded_body_is_valid_with_cautions_alone():
    from dasper.model.zones import BodyState, chain_arcs

    st = simulate(Actuator(d1_mm=1.0), [80.0]).states[0]  # a caution, valid
    body = BodyState(80.0, (st,), ("distal",), chain_arcs([st.stretch_centre],
                     [st.theta_per_mm], [50.0]), 50.0)
    assert body.warnings and body.valid
    assert [f.where for f in body.findings] == ["distal"]
    assert group_warnings([body])[0].line().startswith("distal: radial strain of the strands")
    far = simulate(Actuator(d1_mm=0.65), [80.0]).states[0]
    bad = BodyState(80.0, (st, far), ("a", "b"), chain_arcs(
        [st.stretch_centre, far.stretch_centre], [st.theta_per_mm, far.theta_per_mm],
        [25.0, 25.0]), 50.0)
    assert not bad.valid and bad.to_dict()["valid"] is False


# ---- dasper simulate -------------------------------------------------------------------------


def test_simulate_exits_1_naming_the_invalid_state_on_stderr_and_in_the_json():
    res = run("simulate", *THIN, "--pressure-kpa", "0:80:10")
    assert res.exit_code == 1, res.output
    invalid = [ln for ln in res.stderr.splitlines() if ln.startswith("invalid:")]
    assert invalid == [ln for ln in invalid if "radial strain of the strands above 0.414 at 2 "
                       "pressures (70..80 kPa, up to 0.498)" in ln] and len(invalid) == 1
    assert "invalid" not in res.stdout
    # the cautions below the threshold: once, on stdout
    assert res.stdout.count("caution: radial strain") == 1
    js = run("simulate", *THIN, "--pressure-kpa", "40,80", "--json")
    assert js.exit_code == 1
    out = json.loads(js.stdout)
    assert out["model_state"]["valid"] is False
    assert [s["valid"] for s in out["states"]] == [True, False]
    (group,) = out["model_state"]["invalid"]
    assert group["kind"] == "radial strain of the strands above 0.414"
    assert group["pressures_kPa"] == [80.0] and group["count"] == 1
    assert [c["kind"] for c in out["model_state"]["cautions"]] == [
        "radial strain of the strands above 0.05"]


def test_simulate_of_a_mild_caution_exits_0_and_says_it_once():
    res = run("simulate", "--d1", "1.5", "--d2", "2.0", "--pressure-kpa", "0:80:10", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["model_state"]["valid"] is True and out["model_state"]["invalid"] == []
    text = run("simulate", "--d1", "1.5", "--d2", "2.0", "--pressure-kpa", "0:80:10")
    assert text.exit_code == 0 and not text.stderr
    assert ("caution: radial strain of the strands above 0.05 at 2 pressures (70..80 kPa, up "
            "to 0.0699)") in text.stdout
    # the calibration advice once, on the resin's own line
    assert text.stdout.count(RESIN_TEST) == 1


# ---- dasper design ---------------------------------------------------------------------------


@pytest.mark.slow
def test_design_past_the_threshold_exits_1_and_report_md_says_so_first(tmp_path):
    out = tmp_path / "thin"
    res = run("design", *THIN, "-o", out, *QUICK)
    assert res.exit_code == 1, res.output
    first = (out / "report.md").read_text().splitlines()[0]
    assert first.startswith("**Invalid model state**")
    assert ("radial strain of the strands above 0.414 at 2 pressures (70..80 kPa, up to "
            "0.498): far outside the model") in first
    report = json.loads((out / "report.json").read_text())
    assert report["model_state"]["valid"] is False
    assert [g["pressures_kPa"] for g in report["model_state"]["invalid"]] == [[70.0, 80.0]]
    # one stderr line per kind; not repeated among the notes
    invalid = [ln for ln in res.stderr.splitlines() if ln.startswith("invalid:")]
    assert len(invalid) == 1 and "above 0.414" in invalid[0]
    assert "0.414" not in res.stdout
    # the table cell is short; the reason is said once, on the first line
    md = (out / "report.md").read_text()
    assert "| invalid: radial strain of the strands above 0.414 (0.498) |" in md
    assert md.count("far outside the model") == 1
    assert "docs/" not in md  # the docs are not installed beside the report: no pointer there


@pytest.mark.slow
def test_design_with_a_caution_exits_0_and_prints_each_note_once(tmp_path):
    out = tmp_path / "a"
    res = run("design", "-o", out, *QUICK)
    assert res.exit_code == 0, res.output
    assert not [ln for ln in res.stderr.splitlines() if ln.startswith("invalid:")]
    notes = [ln for ln in res.stdout.splitlines() if ln.startswith("note: actuation:")]
    assert notes == ["note: actuation: radial strain of the strands above 0.05 at 2 pressures "
                     "(70..80 kPa, up to 0.0699): the hoop tension stretches them so far that "
                     "they bulge between the joints (the paper's assumption 1 fails)"]
    lines = res.stdout.splitlines()
    assert len(lines) == len(set(lines))  # nothing printed twice
    assert res.stdout.count(RESIN_TEST) == 1  # the calibration advice once
    md = (out / "report.md").read_text()
    assert md.startswith("# DAS-PER design `das-per-a`")
    assert md.count(RESIN_TEST) == 1
    assert md.count("the hoop tension stretches them") == 1  # in the notes only
    report = json.loads((out / "report.json").read_text())
    assert report["model_state"]["valid"] is True
    assert [g["count"] for g in report["model_state"]["cautions"]] == [2]


def test_summary_line_lists_a_graded_lattices_zones():
    """The summary of a graded design names every zone's diameters, not each side's largest
    (which is what `solved` d1, d2 hold)."""
    from types import SimpleNamespace

    from dasper.cli.cmd_design import summary_line

    zones = [SimpleNamespace(name="proximal", d1_mm=2.0, d2_mm=2.0),
             SimpleNamespace(name="distal", d1_mm=2.0, d2_mm=0.7979)]
    solved = {"d1_mm": 2.0, "d2_mm": 2.0, "stiffness_N_per_m": 8.474,
              "half_stiffness_N_per_m": [4.237, 4.237], "layers": 25, "alpha_used_deg": 15.2}
    graded = SimpleNamespace(spec=SimpleNamespace(name="hook"), solved=solved,
                             profile=SimpleNamespace(length=SimpleNamespace(zones=zones)))
    line = summary_line(graded)
    assert line.startswith("hook: graded, 2 zones: proximal d1 2, d2 2 mm; distal d1 2, "
                           "d2 0.7979 mm; stiffness 8.474 N/m at each side's largest strands")
    uniform = SimpleNamespace(spec=SimpleNamespace(name="b"), solved=solved, profile=None)
    assert re.match(r"b: d1 2 mm, d2 2 mm, stiffness 8\.474 N/m \(sides", summary_line(uniform))
