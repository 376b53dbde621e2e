"""The strands' tensile modulus from cast robots (model/tensile.py): a synthetic round trip
through the fit and through `dasper calibrate`, and the refusals."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from dasper.model.calibration import CalibrationError
from dasper.model.constants import RESINS
from dasper.model.geometry import Actuator
from dasper.model.tensile import RobotTest, fit_tensile, predict_robot

RESIN = RESINS["flexible-resin"]
ROBOT = Actuator(d1_mm=1.0, d2_mm=1.0)
PRESSURES = (20.0, 40.0, 60.0)


def synthetic(kind: str, scale: float, name: str = "syn") -> RobotTest:
    probe = RobotTest(name, kind, ROBOT, "flexible-resin", PRESSURES, (1.0,) * 3)
    values = predict_robot(probe, RESIN, scale)
    return RobotTest(name, kind, ROBOT, "flexible-resin", PRESSURES,
                     tuple(float(v) for v in values))


@pytest.mark.parametrize("kind", ["diameter", "blocked_force"])
def test_a_synthetic_robot_gives_back_its_tensile_scale(kind):
    fit = fit_tensile([synthetic(kind, 2.5)], RESIN, "flexible-resin", "")
    assert fit.scale == pytest.approx(2.5, rel=1e-3)
    assert fit.fitted and fit.band is None
    assert fit.robots[0].rms_error < 1e-4
    assert any("no leave-one-out band" in w for w in fit.warnings)


def test_a_stiffer_tensile_modulus_grows_the_ring_less():
    soft = predict_robot(synthetic("diameter", 1.0), RESIN, 1.0)
    stiff = predict_robot(synthetic("diameter", 1.0), RESIN, 5.0)
    # the ring grows less, so the free robot keeps less of its diameter as it extends
    assert (stiff < soft).all()


def test_a_robot_test_refuses_an_asymmetric_robot_and_unequal_lists():
    with pytest.raises(CalibrationError, match="symmetric robot"):
        RobotTest("x", "diameter", Actuator(d1_mm=1.0, d2_mm=2.0), "flexible-resin",
                  (20.0,), (19.0,))
    with pytest.raises(CalibrationError, match="equally long"):
        RobotTest("x", "diameter", ROBOT, "flexible-resin", (20.0, 40.0), (19.0,))
    with pytest.raises(CalibrationError, match="kind must be one of"):
        RobotTest("x", "volume", ROBOT, "flexible-resin", (20.0,), (19.0,))


@pytest.mark.slow
def test_calibrate_fits_the_tensile_scale_of_two_synthetic_robots(tmp_path):
    from dasper.cli import main

    a, b = synthetic("diameter", 2.0, "calipers"), synthetic("blocked_force", 2.0, "scale")
    rows = []
    for t in (a, b):
        rows.append(f"""
[[robot]]
name = "{t.name}"
kind = "{t.kind}"
d_mm = 1.0
pressures_kPa = {list(t.pressures_kPa)}
values = {list(t.values)}
""")
    samples = tmp_path / "robots.toml"
    samples.write_text('[samples]\nresin = "flexible-resin"\n' + "".join(rows))
    out = tmp_path / "cal.toml"
    res = CliRunner().invoke(main, ["calibrate", str(samples), "-o", str(out), "--json"])
    assert res.exit_code == 0, res.output
    fit = json.loads(res.stdout)["tensile"]
    assert fit["fitted"] and fit["scale"] == pytest.approx(2.0, rel=1e-3)
    assert fit["band"] < 1e-3  # both robots say the same scale
    assert any("data sheet" in w for w in fit["warnings"])  # no coupon: the flexural E is it
    written = tomllib.loads(out.read_text())
    assert written["tensile"]["scale"] == pytest.approx(2.0, rel=1e-3)
    # and the prediction uses it
    sim = CliRunner().invoke(main, ["simulate", "--model", "energy", "--d1", "1.0", "--d2", "1.0",
                                    "--pressure-kpa", "20,40,60", "--calibration", str(out),
                                    "--json"])
    assert sim.exit_code == 0, sim.output
    tests = json.loads(sim.stdout)["lab_tests"]
    assert tests["tensile_fitted"] and tests["tensile_scale"] == pytest.approx(2.0, rel=1e-3)
    assert tests["outer_diameter_mm"] == pytest.approx(list(a.values), rel=1e-4)
    assert tests["blocked_force_N"] == pytest.approx(list(b.values), rel=1e-4)


def test_calibrate_with_coupons_only_says_the_tensile_modulus_is_the_flexural_one(tmp_path):
    from dasper.calibration_io import fit_tensile_samples
    from dasper.cli import main
    from dasper.model.tensile import NOT_FITTED

    assert fit_tensile_samples([], None) is None  # nothing to say without coupons or robots
    out = tmp_path / "cal.toml"
    coupons = Path(__file__).resolve().parents[1] / "examples/calibration/paper-coupons.toml"
    res = CliRunner().invoke(main, ["calibrate", str(coupons),
                                    "-o", str(out), "--json", "--model", "linear"])
    assert res.exit_code == 0, res.output
    fit = json.loads(res.stdout)
    assert fit["tensile"]["fitted"] is False and fit["tensile"]["scale"] == 1.0
    assert fit["tensile"]["E_tensile_MPa"] == pytest.approx(fit["resin"]["E_effective_MPa"])
    assert NOT_FITTED in fit["tensile"]["warnings"]
    sim = CliRunner().invoke(main, ["simulate", "--model", "energy", "--d1", "1.5",
                                    "--pressure-kpa", "40", "--calibration", str(out)])
    assert "strands' tensile modulus: not fitted" in sim.stdout
