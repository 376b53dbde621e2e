"""`dasper solve` / `dasper simulate` (stiffness) through click's CliRunner."""

import dataclasses
import json

import pytest
from click.testing import CliRunner

from dasper.cli import main
from dasper.model.constants import RESINS
from dasper.model.stiffness import lattice_stiffness_N_per_m


def run(*args):
    return CliRunner().invoke(main, list(args))


def test_solve_table2_json_roundtrip():
    res = run("solve", "--stiffness", "25", "--radius-mm", "5", "--layers", "10", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["d1_mm"] == out["d2_mm"]
    assert out["stiffness_N_per_m"] == pytest.approx(25, rel=1e-9)
    # the built-in calibration's modulus (the default resin's), as the solve took it
    resin = dataclasses.replace(RESINS["flexible-resin"], E_Pa=out["E_Pa"])
    assert out["E_Pa"] > 3 * RESINS["flexible-resin"].E_Pa
    assert float(lattice_stiffness_N_per_m(out["d1_mm"], 5, 15, 10, resin)) == \
        pytest.approx(25)
    assert sum(out["half_stiffness_N_per_m"]) == pytest.approx(25)


def test_solve_half_stiffness_gives_two_diameters():
    res = run("solve", "--half-stiffness", "2,6", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["d1_mm"] < out["d2_mm"]
    assert out["half_stiffness_N_per_m"] == pytest.approx([2, 6])


def test_simulate_default_geometry_is_the_papers_actuator():
    res = run("simulate", "--d1", "1.5", "--d2", "2.0", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["radius_mm"] == 7.5 and out["length_mm"] == pytest.approx(50)
    k1, k2 = out["half_stiffness_N_per_m"]
    assert k1 < k2 and out["stiffness_N_per_m"] == pytest.approx(k1 + k2)


@pytest.mark.parametrize("args,needle", [
    (["simulate", "--d1", "0"], "--d1 must be >= 0.01 (got 0)"),
    (["simulate", "--d1", "-1.5"], "--d1 must be >= 0.01"),
    (["simulate", "--d1", "nan"], "--d1 must be finite"),
    (["simulate", "--d1", "1", "--angle-deg", "90"], "--angle-deg must be <= 89 (got 90)"),
    (["simulate", "--d1", "1", "--angle-deg", "0"], "--angle-deg must be >= 1"),
    (["simulate", "--d1", "3", "--radius-mm", "1"], "--radius-mm: radius_mm must exceed d/2"),
    (["solve", "--stiffness", "0"], "--stiffness must be >= 1e-06 (got 0)"),
    (["solve", "--stiffness", "-5"], "--stiffness must be >= 1e-06"),
    (["solve", "--stiffness", "inf"], "--stiffness must be finite"),
    (["solve", "--stiffness", "1e6"], "out of reach: printable diameters"),
    (["solve", "--stiffness", "25", "--material", "steel"], "--material"),
    (["simulate", "--d1", "x"], "--d1 must be a number (got 'x')"),
    (["solve"], "give exactly one target"),
    (["simulate", "--d1", "1", "--poisson", "0.7"], "--poisson must be < 0.5 (got 0.7)"),
    (["simulate", "--d1", "1", "--layers", "0"], "--layers must be >= 1 (got 0)"),
    (["simulate", "--d1", "1", "--layers", "1001"], "--layers must be <= 1000 (got 1001)"),
])
def test_bad_input_is_one_line_exit_2(args, needle):
    res = run(*args)
    assert res.exit_code == 2
    assert needle in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert "Traceback" not in res.output
