"""Stiffness fidelities: the closed form's self-diagnosis, the corrected and frame estimates,
and the defect correction that carries a finer method into the inverse problems."""

import json

import pytest
from click.testing import CliRunner

from dasper.cli import main
from model.fidelity import (
    closed_form_warnings,
    defect_correction,
    estimate_stiffness,
    stiffness_band,
)
from model.geometry import LatticeGeometry
from model.stiffness import diameter_for_stiffness_mm

TABLE_II = LatticeGeometry(5.0, 15.0, 10, 1.11, 1.11)
SLENDER = LatticeGeometry(10.0, 45.0, 10, 0.6, 0.6)  # joint fraction 0.027


def test_closed_form_flags_dense_lattices_not_slender_ones():
    assert any("joint zones" in w for w in closed_form_warnings(TABLE_II))
    assert closed_form_warnings(SLENDER) == []
    # the lattice where the solid found the closed form least off (+20 %) is still flagged
    assert closed_form_warnings(LatticeGeometry(10.0, 30.0, 4, 1.0, 1.0))


@pytest.mark.parametrize("g", [TABLE_II, SLENDER, LatticeGeometry(7.5, 14.86, 16, 1.5, 2.0)])
def test_band_orders_the_methods(g):
    band = stiffness_band(g, "flexible-resin")
    frame = estimate_stiffness(g, fidelity="frame")
    # rigid joint cores only stiffen; the frame model shares the beam assumptions
    assert band["corrected_N_per_m"] > band["closed_form_N_per_m"]
    # ... within the clamped ends' effect (docs/model.md sec. 2: K_frame = 4 / (c (n - delta)),
    # delta 0.66 layers at alpha 45: 7 % at n 10)
    assert frame.stiffness_N_per_m == pytest.approx(band["closed_form_N_per_m"], rel=0.08)
    assert sum(frame.half_stiffness_N_per_m) == pytest.approx(frame.stiffness_N_per_m)


def test_corrected_refuses_where_joint_cores_meet():
    with pytest.raises(ValueError, match="rigid joint cores"):
        estimate_stiffness(LatticeGeometry(2.0, 3.0, 10, 1.0, 1.0), fidelity="corrected")


@pytest.mark.parametrize("fidelity", ["corrected", "frame"])
def test_defect_correction_hits_the_target_with_the_fine_method(fidelity):
    target = 25.0
    g = LatticeGeometry(5.0, 15.0, 10, 1.0, 1.0)

    def closed_inverse(scale):
        d = float(diameter_for_stiffness_mm(target / (0.5 * sum(scale)), 5.0, 15.0, 10))
        return d, d

    fixed = defect_correction(closed_inverse, lambda a, b: LatticeGeometry(5.0, 15.0, 10, a, b),
                              "flexible-resin", fidelity)
    k = estimate_stiffness(LatticeGeometry(5.0, 15.0, 10, fixed.d1_mm, fixed.d2_mm),
                           fidelity=fidelity).stiffness_N_per_m
    assert k == pytest.approx(target, rel=1e-3)
    assert 1 <= fixed.iterations <= 12
    assert g.d1_mm  # the geometry itself is untouched


def test_cli_fidelity_and_band():
    res = CliRunner().invoke(main, ["solve", "--stiffness", "25", "--radius-mm", "5",
                                    "--layers", "10", "--fidelity", "corrected", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["stiffness_method"] == "corrected"
    assert out["stiffness_N_per_m"] == pytest.approx(25, rel=1e-3)
    assert out["closed_form_stiffness_N_per_m"] < 25
    res = CliRunner().invoke(main, ["simulate", "--d1", "1.11", "--radius-mm", "5",
                                    "--layers", "10"])
    assert "note: joint zones take 27%" in res.stdout and "band: closed form 6.923" in res.stdout
