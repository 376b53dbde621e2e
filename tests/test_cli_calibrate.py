"""`dasper calibrate` and `dasper coupon -o` through click's CliRunner, in tmp_path."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dasper.cad.checks import check_mesh
from dasper.cad.coupon import GRIPS, coupon_expected_genus
from dasper.cad.exchange import load_mesh
from dasper.calibration_io import read_calibration
from dasper.cli import main
from dasper.model.calibration import Coupon, LinearPredictor, uniaxial_nominal_stress_MPa
from dasper.model.constants import RESINS

EXAMPLE = Path(__file__).parent.parent / "examples" / "calibration" / "paper-coupons.toml"
MAT = RESINS["flexible-resin"]


def plate_vertices_strict(path: Path) -> np.ndarray:
    """The one part of a plate 3MF, placed, as lib3mf reads it in strict mode."""
    import lib3mf

    model = lib3mf.get_wrapper().CreateModel()
    reader = model.QueryReader("3mf")
    reader.SetStrictModeActive(True)
    reader.ReadFromFile(str(path))
    assert reader.GetWarningCount() == 0
    it = model.GetBuildItems()
    assert it.MoveNext()
    item = it.GetCurrent()
    mesh = model.GetMeshObjectByID(item.GetObjectResource().GetResourceID())
    v = np.array([list(p.Coordinates) for p in mesh.GetVertices()])
    t = item.GetObjectTransform()
    m = np.array([[t.Fields[i][j] for j in range(3)] for i in range(4)])
    assert not it.MoveNext()
    return np.hstack([v, np.ones((len(v), 1))]) @ m


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def test_paper_example_fits_and_writes_a_calibration(tmp_path):
    out = tmp_path / "cal.toml"
    res = run("calibrate", EXAMPLE, "-o", out, "--model", "linear")
    assert res.exit_code == 0, res.output
    assert "fitted modulus scale" in res.stdout and "band for a new design" in res.stdout
    cal = read_calibration(out)
    # the linear closed form at the data sheet's modulus, and the measured values
    k = [LinearPredictor().stiffness_N_per_m(Coupon(d), MAT) for d in (0.74, 1.66)]
    m = np.array([5.52, 109.66])
    a = np.array(k) / m
    assert cal.resin_scale == pytest.approx(a.sum() / (a * a).sum(), rel=1e-12)
    assert cal.sample_names == ("table2-0.74mm", "table2-1.66mm")
    assert cal.diameter_offset_mm == 0.0 and cal.d_range_mm == (0.74, 1.66)
    # two coupons: each predicted from the other's scale alone
    s = m / np.array(k)
    expected = np.sqrt(np.mean([(s[1] / s[0] - 1) ** 2, (s[0] / s[1] - 1) ** 2]))
    assert cal.resin_band == pytest.approx(expected, rel=1e-9)
    # --json carries the same numbers
    res = run("calibrate", EXAMPLE, "-o", out, "--model", "linear", "--force", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["resin"]["scale"] == pytest.approx(cal.resin_scale)
    assert [c["raw_N_per_m"] for c in doc["resin"]["coupons"]] == pytest.approx(k)


def synthetic_samples(tmp_path: Path, scale: float, rng) -> Path:
    """Two coupons with five noisy trials each (linear model at `scale` x the data sheet) and a
    silicone cylinder at C1 = 12 kPa, as CSV files next to the samples file."""
    x = np.arange(0, 31, 5.0)
    blocks = []
    for d in (0.8, 1.5):
        k = scale * LinearPredictor().stiffness_N_per_m(Coupon(d), MAT)
        files = []
        for t in range(5):
            f = k * x * 1e-3 * (1 + rng.normal(0, 0.005, x.size))
            name = f"c{d}-t{t}.csv"
            rows = "\n".join(f"{a:g},{b:.6g}" for a, b in zip(x, f, strict=True))
            (tmp_path / name).write_text(f"elongation_mm,force_N\n{rows}\n")
            files.append(name)
        blocks.append(f"""
            [[coupon]]
            name = "d{d}"
            d_mm = {d}
            curves = {json.dumps(files)}
            """)
    xs = np.linspace(0, 63, 10)
    fs = 250 * uniaxial_nominal_stress_MPa(1 + xs / 42, 12e-3)
    (tmp_path / "cyl.csv").write_text("elongation_mm,force_N\n" + "\n".join(
        f"{a:g},{b:.6g}" for a, b in zip(xs, fs, strict=True)) + "\n")
    blocks.append("""
        [[cylinder]]
        name = "cyl"
        area_mm2 = 250
        length_mm = 42
        curves = ["cyl.csv"]
        """)
    return write(tmp_path / "samples.toml", "".join(textwrap.dedent(b) for b in blocks))


def test_csv_samples_recover_scale_and_C1(tmp_path):
    rng = np.random.default_rng(2)
    samples = synthetic_samples(tmp_path, 2.2, rng)
    res = run("calibrate", samples, "-o", tmp_path / "cal.toml", "--model", "linear")
    assert res.exit_code == 0, res.output
    cal = read_calibration(tmp_path / "cal.toml")
    assert cal.resin_scale == pytest.approx(2.2, rel=0.01)
    assert cal.C1_Pa == pytest.approx(12e3, rel=1e-6)
    assert "R^2 1.0000" in res.stdout
    assert "one cylinder" in res.stdout  # flagged: no band on C1


def two_coupons(a_N_per_m: float, b_N_per_m: float, b_resin: str | None = None) -> str:
    """A samples file of two coupons, "a" (d 0.74 mm) and "b" (d 1.66 mm, of `b_resin` if
    given), one stiffness each."""
    resin = f'resin = "{b_resin}"\n        ' if b_resin else ""
    return f"""
        [[coupon]]
        name = "a"
        d_mm = 0.74
        stiffness_N_per_m = {a_N_per_m}
        [[coupon]]
        name = "b"
        d_mm = 1.66
        {resin}stiffness_N_per_m = {b_N_per_m}
        """


REFUSALS = {
    "one point": ("""
        [[coupon]]
        d_mm = 1.0
        stiffness_N_per_m = 20.0
        """, "one measurement"),
    "trade-off": ("""
        [fit]
        diameter_offset = true""" + two_coupons(5.52, 109.66),
                  "trades off with the modulus scale"),
    "units": (two_coupons(0.00552, 0.10966), "units look wrong"),
    "mixed resins": (two_coupons(5.52, 109.66, b_resin="flexible-80a"), "more than one resin"),
    "unknown key": ("""
        [[coupon]]
        d_mm = 0.74
        stifness_N_per_m = 5.52
        """, "unknown key 'stifness_N_per_m'"),
    "bad region": ("""
        [[coupon]]
        d_mm = 0.74
        stiffness_N_per_m = [5.5, 5.6]
        protocol = { region = "linear" }
        """, "region must be auto, all or first-N"),
    "empty": ("""
        [samples]
        name = "nothing"
        """, "no [[coupon]], [[cylinder]] or [[robot]]"),
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_refusals_exit_2_with_one_line_and_no_file(tmp_path, case):
    text, message = REFUSALS[case]
    samples = write(tmp_path / "s.toml", text)
    out = tmp_path / "cal.toml"
    res = run("calibrate", samples, "-o", out, "--model", "linear")
    assert res.exit_code == 2, res.output
    assert message in res.stderr
    lines = res.stderr.strip().splitlines()
    assert lines[-1].startswith("error: ") and "Traceback" not in res.output
    assert sum(line.startswith("error") for line in lines) == 1
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [samples]


def test_refuses_csv_problems(tmp_path):
    x = np.arange(0, 31, 5.0)
    cases = {
        "mN.csv": ("elongation_mm,force_mN\n" + "\n".join(f"{a:g},{a:g}" for a in x),
                   "units look wrong: the header"),
        "drop.csv": ("\n".join(f"{a:g},{v:g}" for a, v in zip(x, [0, 1, 2, 1, 4, 5, 6],
                                                            strict=True)),
                     "not monotonic"),
        "metres.csv": ("\n".join(f"{a / 1000:g},{a:g}" for a in x), "elongation must be in mm"),
    }
    for name, (body, message) in cases.items():
        (tmp_path / name).write_text(body + "\n")
        samples = write(tmp_path / "s.toml", f"""
            [[coupon]]
            d_mm = 1.0
            curves = ["{name}"]
            """)
        res = run("calibrate", samples, "-o", tmp_path / "cal.toml", "--model", "linear")
        assert res.exit_code == 2, (name, res.output)
        assert message in res.stderr, (name, res.stderr)
        assert not (tmp_path / "cal.toml").exists()
    res = run("calibrate", tmp_path / "missing.toml", "-o", tmp_path / "cal.toml")
    assert res.exit_code == 2 and "samples file not found" in res.stderr


def test_existing_output_needs_force(tmp_path):
    out = tmp_path / "cal.toml"
    out.write_text("keep")
    res = run("calibrate", EXAMPLE, "-o", out, "--model", "linear")
    assert res.exit_code == 2 and "--force" in res.stderr
    assert out.read_text() == "keep"


@pytest.mark.slow
def test_coupon_writes_a_printable_coupon(tmp_path):
    """The issue's command: the coupon passes the checks, and the STL is the part described."""
    out = tmp_path / "coupon"
    res = run("coupon", "--d", "1.11", "--radius-mm", "5", "--layers", "10", "-o", out)
    assert res.exit_code == 0, res.output
    files = sorted(p.name for p in out.iterdir())
    assert files == [".dasper-manifest.json", "checks.json", "checks.txt", "coupon.stl",
                     "plate_flexible-resin.3mf", "predicted-curve.csv", "predicted-curve.png",
                     "protocol.md"]
    # the default resin's built-in calibration, the nonlinear frame's fit (the coupon's model)
    assert "built-in calibration (flexible-resin.frame.cal.toml" in res.stdout
    mesh = load_mesh(out / "coupon.stl")
    results = check_mesh(mesh)
    assert all(r.status != "fail" for r in results)
    assert mesh.is_watertight and mesh.body_count == 1
    assert mesh.euler_number == 2 - 2 * coupon_expected_genus(10)
    # the blocks: square, 12 mm each, the lattice between them; the plate copy on the plate
    ext = mesh.extents
    assert ext[0] == pytest.approx(ext[1], abs=0.05)
    assert ext[2] > 2 * GRIPS.height_mm.value + 21.0
    on_plate = plate_vertices_strict(out / "plate_flexible-resin.3mf")
    assert on_plate[:, 2].min() == pytest.approx(0.0, abs=1e-6)
    centre = 0.5 * (on_plate.min(axis=0) + on_plate.max(axis=0))
    assert centre[:2] == pytest.approx([72.5, 72.5], abs=0.05)
    assert np.ptp(on_plate, axis=0) == pytest.approx(ext, abs=1e-3)
    # strands: a ray across a strand between joints measures ~1.11 mm (the wall thickness
    # check's minimum is the thinnest feature, the strands)
    wall = next(r for r in results if r.name == "wall thickness")
    assert 0.9 * 1.11 < wall.value <= 1.11 * 1.01
    curve = np.loadtxt(out / "predicted-curve.csv", delimiter=",", skiprows=1)
    assert curve[:, 0].tolist() == [0, 5, 10, 15, 20, 25, 30]
    assert np.all(np.diff(curve[:, 1]) > 0)
    text = (out / "protocol.md").read_text()
    for needle in ("5 mm increments", "30 mm", "5 trials", "calipered_d_mm", "dasper calibrate"):
        assert needle in text
    # refuses to overwrite, leaves the folder as it was
    res = run("coupon", "--d", "1.11", "--radius-mm", "5", "--layers", "10", "-o", out,
              "--quiet")
    assert res.exit_code == 2 and "--force" in res.stderr


@pytest.mark.slow
def test_coupon_with_a_calibration_carries_its_band(tmp_path):
    cal = tmp_path / "cal.toml"
    res = run("calibrate", EXAMPLE, "-o", cal, "--model", "linear", "--plot", tmp_path / "f.png")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    band = read_calibration(cal).resin_band
    out = tmp_path / "short"
    args = ("coupon", "--d", "1.0", "--radius-mm", "5", "--layers", "4", "--stroke-mm", "10",
            "--quiet")
    plain = run(*args, "--json", "--calibration", "none")
    assert plain.exit_code == 0, plain.output
    k_plain = json.loads(plain.stdout)["protocol_stiffness_N_per_m"]
    res = run(*args, "-o", out, "--calibration", cal, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    scale = read_calibration(cal).resin_scale
    # force is proportional to E: the calibrated prediction is the scale times the raw one
    assert doc["protocol_stiffness_N_per_m"] == pytest.approx(scale * k_plain, rel=1e-6)
    b = doc["protocol_stiffness_band"]
    assert (b["low"], b["high"]) == pytest.approx(
        (doc["protocol_stiffness_N_per_m"] * (1 - band), doc["protocol_stiffness_N_per_m"]
         * (1 + band)))
    assert doc["calibration"].startswith(str(cal))
    curve = np.loadtxt(out / "predicted-curve.csv", delimiter=",", skiprows=1)
    assert curve.shape[1] == 4 and np.all(curve[1:, 2] < curve[1:, 1])
    assert np.all(curve[1:, 1] < curve[1:, 3])
    assert "cal.toml" in (out / "protocol.md").read_text()
    # a calibration and an explicit modulus both set E: refused before any solve
    res = run(*args, "--calibration", cal, "--E-mpa", "20")
    assert res.exit_code == 2 and "set the modulus" in res.stderr
    res = run(*args, "--calibration", tmp_path / "missing.toml")
    assert res.exit_code == 2 and "calibration file not found" in res.stderr


def test_predictions_with_a_calibration_carry_band_and_source(tmp_path):
    """dasper/calibration_use.py: what solve, simulate and design add to a prediction."""
    import dataclasses

    from dasper import calibration_use as cu
    from dasper.model.actuation import simulate
    from dasper.model.constants import SILICONES
    from dasper.model.geometry import Actuator

    path = tmp_path / "cal.toml"
    assert run("calibrate", EXAMPLE, "-o", path, "--model", "linear").exit_code == 0
    cal = cu.load(str(path))
    resin, sil = cu.calibrate_materials(cal, "flexible-resin", MAT, "ecoflex-00-35",
                                        SILICONES["ecoflex-00-35"])
    assert resin.E_Pa == pytest.approx(cal.resin_scale * MAT.E_Pa)
    assert sil == SILICONES["ecoflex-00-35"]  # no cylinder in the paper example
    with pytest.raises(ValueError, match="set twice"):
        cu.calibrate_materials(cal, "flexible-resin", MAT, "ecoflex-00-35",
                               SILICONES["ecoflex-00-35"], resin_overridden=True)
    result, lines = {"stiffness_N_per_m": 25.0, "d1_mm": 1.1, "d2_mm": 1.1}, []
    cu.annotate_stiffness(result, lines, cal, "flexible-resin", "ecoflex-00-35", solved=True)
    b = result["stiffness_calibration_band"]
    assert (b["low"], b["high"]) == pytest.approx((25 * (1 - cal.resin_band),
                                                   25 * (1 + cal.resin_band)))
    text = "\n".join(lines)
    assert str(path) in text and "table2-0.74mm" in text and cal.date in text
    assert "silicone ecoflex-00-35: uncalibrated" in text and "cylinder" in text
    assert "cad_d_mm" not in result  # no offset in the paper example
    # with an offset the CAD strand is the solved one less it
    off = dataclasses.replace(cal, diameter_offset_mm=0.05)
    result, lines = {"stiffness_N_per_m": 25.0, "d1_mm": 1.1, "d2_mm": 1.2}, []
    cu.annotate_stiffness(result, lines, off, "flexible-resin", "ecoflex-00-35", solved=True)
    assert result["cad_d_mm"] == pytest.approx([1.05, 1.15])
    # uncalibrated: said so, with the test that calibrates
    result, lines = {"stiffness_N_per_m": 25.0, "d1_mm": 1.1, "d2_mm": 1.1}, []
    cu.annotate_stiffness(result, lines, None, "flexible-resin", "ecoflex-00-35")
    assert not result["calibration"]["calibrated"]
    assert result["stiffness_calibration_band"]["low"] is None
    assert any("uncalibrated" in line and "dasper coupon" in line for line in lines)
    # actuation: the band over the resin modulus x (1 -+ band) brackets the prediction
    act = Actuator(d1_mm=1.0, d2_mm=2.0)
    res = simulate(act, [40.0, 80.0], sil, resin)
    out, lines = {}, []
    cu.annotate_actuation(out, lines, lambda r, s: simulate(act, [40.0, 80.0], s, r), resin,
                          sil, cal, "flexible-resin", "ecoflex-00-35", [40.0, 80.0])
    for st, band in zip(res.states, out["states_band"], strict=True):
        lo, hi = band["bend_angle_deg"]
        assert lo < st.bend_angle_deg < hi
    assert len(lines) == 3 and "80 kPa" in lines[-1]


FAST_DESIGN = ["--set", 'output.parts=["lattice"]', "--tolerance-mm", "0.2", "--quiet"]


@pytest.mark.slow
def test_design_with_and_without_a_calibration(tmp_path):
    """The issue's `dasper design --calibration cal.toml`: the fitted modulus is the design's,
    the report names the file, its date and samples, and every prediction has its band;
    without one the report says uncalibrated and which test would calibrate."""
    cal_path = tmp_path / "cal.toml"
    assert run("calibrate", EXAMPLE, "-o", cal_path, "--model", "linear").exit_code == 0
    cal = read_calibration(cal_path)
    plain = run("design", "-o", tmp_path / "plain", "--calibration", "none", *FAST_DESIGN)
    assert plain.exit_code == 0, plain.output
    calibrated = run("design", "-o", tmp_path / "cal", "--calibration", cal_path, *FAST_DESIGN)
    assert calibrated.exit_code == 0, calibrated.output
    p = json.loads((tmp_path / "plain" / "report.json").read_text())
    c = json.loads((tmp_path / "cal" / "report.json").read_text())
    assert not p["calibration"]["calibrated"]
    assert "dasper coupon" in p["calibration"]["resin"]["uncalibrated"]
    assert "cylinder" in p["calibration"]["silicone"]["uncalibrated"]
    assert p["calibration"]["states_band"] is None
    assert "uncalibrated" in (tmp_path / "plain" / "report.md").read_text()
    # the calibrated design: E scaled, so the stiffness of the same strands scales with it
    assert c["calibration"]["calibrated"] and c["calibration"]["file"] == str(cal_path)
    assert c["calibration"]["date"] == cal.date
    assert c["calibration"]["samples"] == ["table2-0.74mm", "table2-1.66mm"]
    assert c["materials"]["resin"]["E_Pa"] == pytest.approx(cal.resin_scale * MAT.E_Pa)
    k_plain, k_cal = p["solved"]["stiffness_N_per_m"], c["solved"]["stiffness_N_per_m"]
    assert k_cal == pytest.approx(cal.resin_scale * k_plain, rel=1e-9)
    band = c["calibration"]["stiffness_band"]
    assert (band["low"], band["high"]) == pytest.approx((k_cal * (1 - cal.resin_band),
                                                         k_cal * (1 + cal.resin_band)))
    # every actuation state lies inside its band; a stiffer lattice bends more toward side 2
    assert len(c["calibration"]["states_band"]) == len(c["states"])
    for st, b in zip(c["states"], c["calibration"]["states_band"], strict=True):
        assert b["pressure_kPa"] == st["pressure_kPa"]
        lo, hi = b["bend_angle_deg"]
        assert lo - 1e-9 <= st["bend_angle_deg"] <= hi + 1e-9
    assert c["states"][-1]["bend_angle_deg"] > p["states"][-1]["bend_angle_deg"]
    md = (tmp_path / "cal" / "report.md").read_text()
    assert "## Calibration" in md and str(cal_path) in md and "band at 80 kPa" in md
    assert str(cal_path) in calibrated.stdout and "band" in calibrated.stdout


@pytest.mark.slow
def test_spec_calibration_key_is_relative_to_the_spec(tmp_path):
    folder = tmp_path / "lab"
    folder.mkdir()
    assert run("calibrate", EXAMPLE, "-o", folder / "cal.toml", "--model", "linear"
               ).exit_code == 0
    spec = write(folder / "spec.toml", """
        name = "calibrated"
        [materials]
        calibration = "cal.toml"
        [lattice]
        layers = 3
        [output]
        parts = ["lattice"]
        """)
    res = run("design", spec, "-o", tmp_path / "out", "--tolerance-mm", "0.2", "--quiet")
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "out" / "report.json").read_text())
    assert data["calibration"]["calibrated"]
    assert data["calibration"]["file"] == str(folder / "cal.toml")
    # an explicit modulus and a calibration of the same resin: refused, nothing written
    res = run("design", spec, "-o", tmp_path / "twice", "--set", "materials.resin_E_MPa=20",
              "--quiet")
    assert res.exit_code == 2 and "set twice" in res.stderr
    assert not (tmp_path / "twice").exists()
    bad = write(folder / "bad.toml", """
        name = "bad"
        [materials]
        calibration = "missing.toml"
        """)
    res = run("design", bad, "-o", tmp_path / "bad", "--quiet")
    assert res.exit_code == 2 and "[materials].calibration: calibration file not found" \
        in res.stderr
    assert not (tmp_path / "bad").exists()


def test_solve_and_simulate_with_a_calibration(tmp_path):
    cal_path = tmp_path / "cal.toml"
    assert run("calibrate", EXAMPLE, "-o", cal_path, "--model", "linear").exit_code == 0
    cal = read_calibration(cal_path)
    plain = json.loads(run("solve", "--stiffness", "25", "--radius-mm", "5", "--layers", "10",
                           "--json", "--calibration", "none").stdout)
    res = run("solve", "--stiffness", "25", "--radius-mm", "5", "--layers", "10", "--json",
              "--calibration", cal_path)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    # a stiffer resin needs a thinner strand for the same stiffness
    assert out["d1_mm"] < plain["d1_mm"]
    assert out["stiffness_N_per_m"] == pytest.approx(25.0, rel=1e-6)
    assert out["calibration"]["file"] == str(cal_path)
    b = out["stiffness_calibration_band"]
    assert (b["low"], b["high"]) == pytest.approx((25 * (1 - cal.resin_band),
                                                   25 * (1 + cal.resin_band)))
    assert plain["stiffness_calibration_band"]["low"] is None
    res = run("simulate", "--d1", "1.0", "--d2", "2.0", "--pressure-kpa", "40,80", "--json",
              "--calibration", cal_path)
    assert res.exit_code == 0, res.output
    sim = json.loads(res.stdout)
    for st, band in zip(sim["states"], sim["states_band"], strict=True):
        assert band["bend_angle_deg"][0] < st["bend_angle_deg"] < band["bend_angle_deg"][1]
    res = run("simulate", "--d1", "1.0", "--calibration", cal_path, "--E-mpa", "20")
    assert res.exit_code == 2 and "set twice" in res.stderr


def test_a_calibration_of_another_model_is_said_so():
    from dasper import calibration_use as cu
    from dasper.model.calibration import Calibration

    base = {"source": "c.toml", "date": "d", "samples": "s", "sample_names": ("a",),
            "resin": "flexible-resin", "resin_scale": 3.0, "E_nominal_Pa": MAT.E_Pa}
    frame = Calibration(predictor="nonlinear frame (corotational)", **base)
    linear = Calibration(predictor="linear closed form (Castigliano)", **base)
    sec = cu.calibration_section(frame, "flexible-resin", "ecoflex-00-35")
    assert "--model linear" in sec["model_note"]
    assert any("--model linear" in line for line in cu.calibration_lines(sec))
    assert "model_note" not in cu.calibration_section(linear, "flexible-resin", "ecoflex-00-35")
    assert "model_note" not in cu.calibration_section(
        frame, "flexible-resin", "ecoflex-00-35", prediction_model="nonlinear frame")
