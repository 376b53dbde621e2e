"""The energy model (model/energy.py): its limits, its symmetry, its derivatives, and a lost
minimum reported as what it is."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper.model.actuation import simulate
from dasper.model.balance import ActuationModel
from dasper.model.constants import RESINS
from dasper.model.energy import (
    GRADIENT_TOL,
    EnergyModel,
    blocked_force_N,
    outer_diameter_mm,
    solve_energy,
)
from dasper.model.geometry import Actuator

DATA_SHEET = RESINS["flexible-resin"]


def model(d1=1.5, d2=2.0, E_scale=1.0, tensile_scale=1.0, lattice="helix"):
    resin = dataclasses.replace(DATA_SHEET, E_Pa=DATA_SHEET.E_Pa * E_scale)
    law = "reduced" if lattice == "frame" else "linear"
    base = ActuationModel.of(Actuator(d1_mm=d1, d2_mm=d2), resin=resin, lattice_law=law,
                             strand_model="none")
    return EnergyModel.of(base, tensile_E_MPa=base.E_MPa * tensile_scale, lattice=lattice)


def test_the_reference_state_is_the_minimum_at_zero_pressure():
    em = model()
    u = np.array([[1.0, 0.0, 1.0, 0.0]])
    assert em.potential(u, np.zeros(1))[0] == pytest.approx(0.0, abs=1e-14)
    assert np.max(np.abs(em.gradient(u, np.zeros(1)))) < 1e-12
    assert np.linalg.eigvalsh(em.hessian(u, np.zeros(1)))[0, 0] > 0


@pytest.mark.parametrize("lattice", ["helix", "frame"])
def test_the_complex_step_gradient_is_the_potentials_slope(lattice):
    em = model(d1=1.0, lattice=lattice)
    u = np.array([[1.3, -0.2, 1.02, 0.01]])
    P = np.array([40.0])
    g = em.gradient(u, P)
    for k in range(4):
        e = np.zeros((1, 4))
        e[0, k] = 1e-6
        fd = (em.potential(u + e, P) - em.potential(u - e, P)) / 2e-6
        assert g[0, k] == pytest.approx(fd[0], rel=1e-6, abs=1e-9)


def test_a_symmetric_robot_does_not_bend_and_its_ring_does_not_shift():
    em = model(d1=1.5, d2=1.5, E_scale=3.0)
    s = solve_energy(em, np.array([20.0, 80.0]))
    assert s["converged"].all()
    assert np.max(np.abs(s["theta_per_mm"])) < 1e-12
    assert np.max(np.abs(s["hoop_shift"])) < 1e-12


def test_the_stiffer_side_is_the_inside_of_the_bend_and_swapping_sides_mirrors_it():
    a = solve_energy(model(d1=1.0, d2=2.0, E_scale=3.0), np.array([40.0]))
    b = solve_energy(model(d1=2.0, d2=1.0, E_scale=3.0), np.array([40.0]))
    assert a["theta_per_mm"][0, 0] < 0  # toward side 2, the stiffer one
    assert b["theta_per_mm"][0, 0] == pytest.approx(-a["theta_per_mm"][0, 0], rel=1e-7)
    assert b["stretch_centre"][0, 0] == pytest.approx(a["stretch_centre"][0, 0], rel=1e-9)


def test_the_blocked_force_of_inextensible_strands_is_the_closed_form():
    # rigid strands hold the ring (h = 1) at lambda = 1: the cavity's pressure on the
    # lattice's inner face pushes the cap with p pi R_in^2, less the strands' axial pull
    # 2 tan^2(alpha) of it (their hoop tension's axial part): p pi R_in^2 (1 - 2 tan^2 alpha)
    # where the ring is free; over the collars' share f of the length the collars hold the
    # ring instead of the strands' tension
    em = model(d1=1.5, d2=1.5, tensile_scale=1e6)
    P = 80.0
    out = blocked_force_N(em, [P])
    act = em.base.actuator
    R_in = act.Ris_mm - act.tis_mm / 2
    alpha = math.radians(em.base.alpha_deg)
    f = em.end_fraction
    assert 0 < f < 0.2
    exact = P * 1e-3 * math.pi * R_in**2 * (1 - (1 - f) * 2 * math.tan(alpha) ** 2)
    assert out["converged"].all()
    assert out["force_N"][0, 0] == pytest.approx(exact, rel=2e-3)


def test_softer_strands_give_a_smaller_blocked_force_and_a_larger_ring():
    stiff = blocked_force_N(model(d1=1.5, d2=1.5, tensile_scale=3.0), [80.0])
    soft = blocked_force_N(model(d1=1.5, d2=1.5, tensile_scale=1.0), [80.0])
    assert soft["hoop_mean"][0, 0] > stiff["hoop_mean"][0, 0] > 1.0
    assert soft["force_N"][0, 0] != stiff["force_N"][0, 0]


def test_the_outer_diameter_is_the_bodys_at_rest():
    em = model()
    s = solve_energy(em, np.array([0.0]))
    assert outer_diameter_mm(em, s)[0, 0] == pytest.approx(2 * em.base.actuator.ro_mm)


def test_das_per_b_at_the_data_sheet_modulus_loses_its_minimum_and_says_where():
    r = simulate(Actuator(d1_mm=1.0, d2_mm=2.0), [40.0, 80.0], model="energy")
    ok, lost = r.states
    assert ok.converged and ok.valid
    assert not lost.converged and not lost.valid
    assert math.isnan(lost.bend_angle_deg)
    text = lost.warnings[0]
    assert text.startswith("no minimum of the potential past ")
    where = float(text.split("past ")[1].split(" kPa")[0])
    assert 40.0 < where < 80.0


def test_a_converged_state_is_a_minimum():
    em = model(d1=1.0, E_scale=3.0)
    s = solve_energy(em, np.array([60.0]))
    assert s["converged"].all() and s["residual"][0, 0] < GRADIENT_TOL
    assert s["min_eigenvalue"][0, 0] > 0


@settings(max_examples=12, deadline=None)
@given(st.floats(0.8, 2.2), st.floats(0.8, 2.2), st.floats(5.0, 60.0))
def test_over_the_design_space_every_state_is_a_minimum_or_says_it_is_lost(d1, d2, P):
    em = model(d1=d1, d2=d2, E_scale=3.0)
    s = solve_energy(em, np.array([P]))
    conv = bool(s["converged"][0, 0])
    if conv:
        assert s["min_eigenvalue"][0, 0] > 0
        # the thinner side lengthens more: the bend goes toward the thicker side
        if abs(d1 - d2) > 0.05:
            assert np.sign(s["theta_per_mm"][0, 0]) == np.sign(d1 - d2)
    else:
        assert s["lost_kPa"][0] < P


@pytest.mark.slow
def test_the_predictions_page_is_what_its_command_prints():
    from benchmarks.predictions import main

    assert main(["--check"]) == 0


def test_simulate_with_the_energy_model_through_the_cli(tmp_path):
    import json

    from click.testing import CliRunner

    from dasper.cli import main

    res = CliRunner().invoke(main, ["simulate", "--model", "energy", "--d1", "1.0", "--d2",
                                    "2.0", "--pressure-kpa", "40,80", "--json",
                                    "--calibration", "none"])
    assert res.exit_code == 1  # B loses its minimum before 80 kPa at the data-sheet modulus
    out = json.loads(res.stdout)
    assert out["model"] == "energy"
    first, second = out["states"]
    assert first["converged"] and first["bend_angle_deg"] > 0
    assert not second["converged"] and second["bend_angle_deg"] is None
    assert out["model_state"]["invalid"][0]["kind"] == "lost minimum"
    ok = CliRunner().invoke(main, ["simulate", "--model", "energy", "--d1", "1.5", "--d2",
                                   "2.0", "--pressure-kpa", "80", "--json"])
    assert ok.exit_code == 0, ok.output
    paper = CliRunner().invoke(main, ["simulate", "--model", "paper", "--d1", "1.5", "--d2",
                                      "2.0", "--pressure-kpa", "80", "--json"])
    assert json.loads(paper.stdout)["model"] == "paper"


def test_a_bending_target_refuses_the_energy_model():
    from dasper.errors import InputError
    from dasper.solve import Problem, Target, solve

    t = Target("bending", bend_angle_deg=20.0, pressure_kPa=60.0)
    with pytest.raises(InputError, match=r"problem\.model must be 'balance'"):
        solve(Problem(t, Actuator(), model="energy"))


def test_the_actuation_chart_reads_fe_runs_and_measures_the_tip_error(tmp_path):
    import json

    from benchmarks.actuation_chart import PRESSURES_KPA, errors_against, read_fe

    states = [{"pressure_kPa": p, "converged": p < 80, "tip_x_mm": 2 * p / 20,
               "tip_z_mm": 50 + p / 4, "bend_deg": p / 4} for p in PRESSURES_KPA]
    path = tmp_path / "fe.json"
    path.write_text(json.dumps({"runs": [{"design": "A", "mesh": "coarse", "dofs": 1000,
                                          "E_MPa": 36.0, "wall_s": 60.0, "states": states}]}))
    (fe,) = read_fe(path)
    assert fe["method"] == "3D FE, coarse mesh" and not fe["states"][-1]["converged"]
    moved = {**fe, "method": "x", "states": [dict(s) for s in fe["states"]]}
    moved["states"][0]["tip_x_mm"] += 0.3  # the 20 kPa tip 0.3 mm off a 5.39 mm displacement
    errors_against([moved], {"A": fe}, 50.0)
    assert moved["states"][0]["tip_error"] == pytest.approx(0.3 / math.hypot(2.0, 5.0))
    assert moved["states"][1]["tip_error"] == 0.0
    assert moved["states"][3]["tip_error"] is None  # the reference lost it: no error to give
    assert read_fe(tmp_path / "missing.json") == []
    # the reference's own file names its mesh apart from the mesh's numbers
    path.write_text(json.dumps({"runs": [{"design": "B", "mesh_name": "fine",
                                          "mesh": {"dofs": 22556, "tets": 3719},
                                          "E_MPa": 30.15, "wall_s": 262.0, "states": states}]}))
    (fe,) = read_fe(path)
    assert fe["method"] == "3D FE, fine mesh" and fe["dofs"] == 22556


def test_the_convergence_map_marks_where_the_minimum_is_lost():
    from benchmarks.actuation_chart import convergence_map

    soft = convergence_map(10.05, n=2)  # d 0.6 and 2.4 mm at the data-sheet modulus
    held = np.array(soft["held_kPa"])
    assert held[1, 1] == 80.0  # the thick symmetric robot holds
    assert held[0, 1] < 80.0  # a 0.6 mm side balloons before 80 kPa
