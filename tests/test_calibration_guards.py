"""Calibrations that cannot be physical are refused: stiffness that does not rise with the strand
diameter, a leave-one-out band too wide to serve (unless asked for) or of 100 % or more; a
calibration of one diameter says so; a calibration of another resin is not applied to a
coupon (model/calibration.py, dasper/cli/cmd_calibrate.py, dasper/coupon_files.py)."""

from __future__ import annotations

import itertools
import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dasper.calibration_io import read_calibration
from dasper.cli import main
from dasper.model.calibration import (
    MAX_BAND,
    WIDE_BAND,
    Calibration,
    CalibrationError,
    Coupon,
    CouponTest,
    Curve,
    CylinderTest,
    LinearPredictor,
    Protocol,
    fit_resin,
    fit_silicone,
    stiffness_band,
    uniaxial_nominal_stress_MPa,
)
from dasper.model.constants import RESINS

EXAMPLE = Path(__file__).parent.parent / "examples" / "calibration" / "paper-coupons.toml"
RESIN = "flexible-resin"
MAT = RESINS[RESIN]
LIN = LinearPredictor()


def raw(d: float, **kw) -> float:
    """The linear closed form's stiffness of a coupon at the data sheet's modulus (N/m)."""
    return LIN.stiffness_N_per_m(Coupon(d, **kw), MAT)


def coupon(name: str, d: float, *k: float, **kw) -> CouponTest:
    return CouponTest(name, Coupon(d, **kw), RESIN, Protocol(), stiffness_N_per_m=k)


def two_scales_band(r: float) -> float:
    """The leave-one-out band of two coupons whose own scales differ by the factor r."""
    return math.sqrt(((r - 1) ** 2 + (1 / r - 1) ** 2) / 2)


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def samples(*coupons: tuple[str, float, float], fit: str = "") -> str:
    """A samples file of coupons (name, d_mm, one stiffness each), an optional [fit] table."""
    text = f"[fit]\n{fit}\n" if fit else ""
    for name, d, k in coupons:
        text += f'[[coupon]]\nname = "{name}"\nd_mm = {d}\nstiffness_N_per_m = {k!r}\n'
    return text


def assert_refused(res, out: Path, *needles: str) -> None:
    """Exit 2, one error line (the last on stderr, after the progress) naming what it must,
    nothing written."""
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert lines[-1].startswith("error: "), res.stderr
    assert sum(line.startswith("error") for line in lines) == 1
    for needle in needles:
        assert needle in lines[-1], (needle, lines[-1])
    assert "Traceback" not in res.output
    assert not out.exists()


# ---- stiffness must rise with the diameter --------------------------------------------------


def test_a_thicker_coupon_softer_than_a_thinner_one_is_refused():
    # the paper's coupons with the stiffnesses swapped: the thick one 20x softer
    with pytest.raises(CalibrationError, match=r"stiffness must rise with the strand diameter"
                       r".*'thick' \(d 1.66 mm, 5.52 N/m\) is not stiffer than coupon 'thin'"):
        fit_resin([coupon("thin", 0.74, 109.66), coupon("thick", 1.66, 5.52)])
    # equal is not rising either (k ~ d^4)
    with pytest.raises(CalibrationError, match="must rise"):
        fit_resin([coupon("a", 1.0, 20.0), coupon("b", 1.2, 20.0)])
    # three diameters: the middle one out of order is named with its neighbour
    with pytest.raises(CalibrationError, match=r"'c' \(d 1.3 mm.*not stiffer than coupon 'b'"):
        fit_resin([coupon("a", 0.8, 3 * raw(0.8)), coupon("b", 1.0, 3 * raw(1.0)),
                   coupon("c", 1.3, 2.5 * raw(1.0))])


def test_repeats_are_compared_by_their_mean_and_other_designs_not_at_all():
    # one repeat at d 1.0 is stiffer than the d 1.05 coupon, their mean is not: physical
    fit = fit_resin([coupon("r1", 1.0, 20.0), coupon("r2", 1.0, 30.0),
                     coupon("t", 1.05, 28.0)])
    assert fit.diameters_mm == (1.0, 1.05)
    with pytest.raises(CalibrationError, match=r"coupons 'r1', 'r2' \(d 1 mm, mean 25 N/m\)"):
        fit_resin([coupon("r1", 1.0, 20.0), coupon("r2", 1.0, 30.0), coupon("t", 1.05, 24.0)])
    # a thicker coupon of a larger radius may be softer: another design, not compared
    wide = {"radius_mm": 7.5}
    fit = fit_resin([coupon("a", 1.0, 3 * raw(1.0)),
                     coupon("b", 1.2, 3 * raw(1.2, **wide), **wide)])
    assert fit.coupons[1].measured_N_per_m < fit.coupons[0].measured_N_per_m
    assert fit.scale == pytest.approx(3.0, rel=1e-9)


def test_calibrate_refuses_stiffness_falling_with_d(tmp_path):
    s = write(tmp_path / "s.toml", samples(("thin", 0.74, 109.66), ("thick", 1.66, 5.52)))
    out = tmp_path / "cal.toml"
    res = run("calibrate", s, "-o", out, "--model", "linear")
    assert_refused(res, out, "must rise with the strand diameter", "'thick'", "'thin'")
    # asking for a wide band does not make it physical
    res = run("calibrate", s, "-o", out, "--model", "linear", "--allow-wide-band")
    assert_refused(res, out, "must rise with the strand diameter")


# ---- a band too wide to serve ---------------------------------------------------------------


def test_a_wide_band_is_refused_unless_allowed():
    r = 1.7  # the two coupons disagree on the scale by 1.7x: band ~57 %
    assert WIDE_BAND.value < two_scales_band(r) < MAX_BAND
    tests = [coupon("a", 0.74, 3 * raw(0.74)), coupon("b", 1.66, 3 * r * raw(1.66))]
    with pytest.raises(CalibrationError, match=r"band \+-57.4% over the coupons 'a' .*'b' .*"
                       r"wider than \+-50%.*--allow-wide-band"):
        fit_resin(tests)
    fit = fit_resin(tests, allow_wide_band=True)
    assert fit.band == pytest.approx(two_scales_band(r), rel=1e-9)
    assert any("wider than +-50%" in w and "kept as asked" in w for w in fit.warnings)
    # just inside the limit: fitted without asking and without that warning
    r = 1.5
    assert two_scales_band(r) < WIDE_BAND.value
    fit = fit_resin([coupon("a", 0.74, 3 * raw(0.74)), coupon("b", 1.66, 3 * r * raw(1.66))])
    assert not any("kept as asked" in w for w in fit.warnings)


def test_a_band_of_100_percent_or_more_is_refused_even_when_allowed():
    r = 2.5
    assert two_scales_band(r) > MAX_BAND
    tests = [coupon("a", 0.74, 3 * raw(0.74)), coupon("b", 1.66, 3 * r * raw(1.66))]
    with pytest.raises(CalibrationError, match=r"100% or more.*zero or negative"):
        fit_resin(tests, allow_wide_band=True)


def test_calibrate_wide_band_option_and_samples_key(tmp_path):
    k_a, k_b = 3 * raw(0.74), 3 * 1.7 * raw(1.66)
    s = write(tmp_path / "s.toml", samples(("a", 0.74, k_a), ("b", 1.66, k_b)))
    out = tmp_path / "cal.toml"
    res = run("calibrate", s, "-o", out, "--model", "linear")
    assert_refused(res, out, "wider than +-50%", "'a'", "'b'", "--allow-wide-band")
    res = run("calibrate", s, "-o", out, "--model", "linear", "--allow-wide-band")
    assert res.exit_code == 0, res.output
    assert "warning: band +-57.4% is wider than +-50%" in res.stdout
    cal = read_calibration(out)
    assert cal.resin_band == pytest.approx(two_scales_band(1.7), rel=1e-9)
    assert "--allow-wide-band" in out.read_text().splitlines()[0]
    # the samples file's key does the same
    keyed = write(tmp_path / "k.toml", samples(("a", 0.74, k_a), ("b", 1.66, k_b),
                                               fit="allow_wide_band = true"))
    res = run("calibrate", keyed, "-o", tmp_path / "k-cal.toml", "--model", "linear")
    assert res.exit_code == 0, res.output
    bad = write(tmp_path / "b.toml", samples(("a", 0.74, k_a), ("b", 1.66, k_b),
                                             fit='allow_wide_band = "yes"'))
    res = run("calibrate", bad, "-o", tmp_path / "b-cal.toml", "--model", "linear")
    assert_refused(res, tmp_path / "b-cal.toml", "allow_wide_band must be true or false")


def cylinder(name: str, C1_kPa: float) -> CylinderTest:
    x = np.linspace(0, 42.0, 8)
    f = 250 * uniaxial_nominal_stress_MPa(1 + x / 42, C1_kPa * 1e-3)
    return CylinderTest(name, "ecoflex-00-35", 250.0, 42.0, (Curve(x, f, source=name),))


def test_the_silicone_band_is_held_to_the_same_limits():
    r = 1.7
    with pytest.raises(CalibrationError, match=r"cylinders 'a' .*'b' .*wider than \+-50%"):
        fit_silicone([cylinder("a", 12.0), cylinder("b", 12.0 * r)])
    fit = fit_silicone([cylinder("a", 12.0), cylinder("b", 12.0 * r)], allow_wide_band=True)
    assert fit.band == pytest.approx(two_scales_band(r), rel=1e-9)
    assert any("kept as asked" in w for w in fit.warnings)
    with pytest.raises(CalibrationError, match="100% or more"):
        fit_silicone([cylinder("a", 12.0), cylinder("b", 30.0)], allow_wide_band=True)
    assert fit_silicone([cylinder("a", 12.0), cylinder("b", 12.5)]).band < 0.05


def test_a_calibration_file_with_a_band_of_100_percent_is_refused(tmp_path):
    base = {"source": "c.toml", "date": "d", "samples": "s", "sample_names": ("a",),
            "resin": RESIN, "resin_scale": 3.0, "E_nominal_Pa": MAT.E_Pa}
    with pytest.raises(ValueError, match="resin_band must be >= 0 and < 1"):
        Calibration(resin_band=1.0, **base)
    with pytest.raises(ValueError, match="silicone_band must be >= 0 and < 1"):
        Calibration(silicone_band=3.2, **base)
    Calibration(resin_band=0.99, **base)
    cal = write(tmp_path / "cal.toml", f"""
        [calibration]
        format = 1
        [resin]
        resin = "{RESIN}"
        scale = 3.0
        E_nominal_MPa = 10.05
        band = 324.38
        """)
    res = run("coupon", "--d", "1.0", "--layers", "4", "--stroke-mm", "10", "--calibration",
              cal, "--quiet")
    assert res.exit_code == 2 and "resin_band must be >= 0 and < 1" in res.stderr


# ---- one diameter ---------------------------------------------------------------------------


def test_coupons_of_one_diameter_are_a_single_diameter_calibration():
    fit = fit_resin([coupon("r1", 1.11, 24.0), coupon("r2", 1.11, 26.0)])
    assert fit.diameters_mm == (1.11,) and fit.single_diameter
    assert fit.d_range_mm == (1.11, 1.11)
    # the band is the spread of the repeats: each predicted from the other
    assert fit.band == pytest.approx(two_scales_band(26.0 / 24.0), rel=1e-9)
    assert any("one diameter (d 1.11 mm) over 2 coupons" in w and "spread of these repeats"
               in w for w in fit.warnings)
    two = fit_resin([coupon("a", 0.74, 5.52), coupon("b", 1.66, 109.66)])
    assert not two.single_diameter and not any("one diameter" in w for w in two.warnings)


def test_a_prediction_off_a_single_diameter_calibration_says_one_diameter():
    cal = Calibration(source="c.toml", date="d", samples="s", sample_names=("r1", "r2"),
                      resin=RESIN, resin_scale=3.0, E_nominal_Pa=MAT.E_Pa, resin_band=0.08,
                      d_range_mm=(1.11, 1.11))
    assert "outside" not in stiffness_band(25.0, cal, 1.11).note
    note = stiffness_band(25.0, cal, 1.5).note
    assert "outside the calibrated d 1.11 mm (one diameter)" in note and ".." not in note


def test_calibrate_of_one_diameter_says_so(tmp_path):
    s = write(tmp_path / "s.toml", samples(("r1", 1.11, 24.0), ("r2", 1.11, 26.0)))
    out = tmp_path / "cal.toml"
    res = run("calibrate", s, "-o", out, "--model", "linear")
    assert res.exit_code == 0, res.output
    assert "1.11..1.11" not in res.stdout
    assert "over 2 repeats of one diameter, d 1.11 mm" in res.stdout
    assert "warning: one diameter (d 1.11 mm)" in res.stdout
    import tomllib

    doc = tomllib.loads(out.read_text())
    assert doc["resin"]["diameters_mm"] == [1.11]
    assert read_calibration(out).resin_band == pytest.approx(two_scales_band(26 / 24))


# ---- what must still pass -------------------------------------------------------------------


@pytest.mark.slow
def test_paper_coupons_keep_their_published_fit(tmp_path):
    """The default model (the nonlinear frame) on the paper's two coupons."""
    out = tmp_path / "cal.toml"
    res = run("calibrate", EXAMPLE, "-o", out, "--quiet")
    assert res.exit_code == 0, res.output
    assert "fitted modulus scale 3.186" in res.stdout
    assert "band for a new design: +-15.4%" in res.stdout and "d 0.74..1.66 mm" in res.stdout
    assert "wider than" not in res.stdout and "one diameter" not in res.stdout
    cal = read_calibration(out)
    assert cal.resin_scale == pytest.approx(3.186, abs=5e-4)
    assert cal.resin_band == pytest.approx(0.154, abs=5e-4)


def test_a_sane_synthetic_set_passes(tmp_path):
    rng = np.random.default_rng(4)
    diameters = (0.8, 1.0, 1.3, 1.66)
    rows = [(f"c{d}", d, float(2.4 * raw(d) * (1 + rng.normal(0, 0.03)))) for d in diameters]
    assert all(a[2] < b[2] for a, b in itertools.pairwise(rows))
    s = write(tmp_path / "s.toml", samples(*rows))
    res = run("calibrate", s, "-o", tmp_path / "cal.toml", "--model", "linear", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)["resin"]
    assert doc["scale"] == pytest.approx(2.4, rel=0.05)
    assert doc["band"] < 0.1 and doc["diameters_mm"] == list(diameters)
    assert doc["d_range_mm"] == [0.8, 1.66]
    assert not any("wider than" in w or "one diameter" in w for w in doc["warnings"])


# ---- a calibration of another resin on dasper coupon ----------------------------------------


@pytest.mark.slow
def test_coupon_ignores_the_offset_and_band_of_another_resins_calibration(tmp_path):
    """dasper coupon applied a calibration's diameter offset (and its band) whatever its resin;
    calibration_use.printed_mm applies them to the calibrated resin only."""
    from dasper.coupon_files import coupon_calibration

    def calibration_file(resin: str) -> Path:
        return write(tmp_path / f"{resin}.toml", f"""
            [calibration]
            format = 1
            date = "2026-01-01"
            samples = ["a", "b"]
            [resin]
            resin = "{resin}"
            scale = 2.0
            E_nominal_MPa = {RESINS[resin].E_Pa / 1e6!r}
            diameter_offset_mm = 0.05
            band = 0.1
            d_range_mm = [0.74, 1.66]
            """)

    other, own = calibration_file("flexible-80a"), calibration_file(RESIN)
    _, mat, printed = coupon_calibration(str(other), RESIN, MAT, None)
    assert printed(1.0) == 1.0 and mat == MAT
    _, mat, printed = coupon_calibration(str(own), RESIN, MAT, None)
    assert printed(1.0) == pytest.approx(1.05) and mat.E_Pa == pytest.approx(2 * MAT.E_Pa)

    args = ("coupon", "--d", "1.0", "--radius-mm", "5", "--layers", "4", "--stroke-mm", "10",
            "--quiet")
    plain = run(*args, "--json", "--calibration", "none")
    assert plain.exit_code == 0, plain.output
    res = run(*args, "--json", "--calibration", other)
    assert res.exit_code == 0, res.output
    doc, base = json.loads(res.stdout), json.loads(plain.stdout)
    assert doc["protocol_stiffness_N_per_m"] == pytest.approx(
        base["protocol_stiffness_N_per_m"], rel=1e-12)
    assert doc["protocol_stiffness_band"]["low"] is None
    assert "uncalibrated" in doc["protocol_stiffness_band"]["note"]
    assert doc["calibration"] is None
    note = doc["calibration_note"]
    assert "flexible-80a" in note and RESIN in note and "not applied" in note
    text = run(*args, "--calibration", other)
    assert text.exit_code == 0 and f"note: {note}" in text.stdout
    # the same resin's calibration applies: offset, modulus and band
    res = run(*args, "--json", "--calibration", own)
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["protocol_stiffness_band"]["low"] is not None
    assert doc["protocol_stiffness_N_per_m"] > 2 * base["protocol_stiffness_N_per_m"]
    assert "calibration_note" not in doc
