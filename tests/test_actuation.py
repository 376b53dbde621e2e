"""The actuation model: exact limits, symmetry, monotonicity, equilibrium checked independently,
inverse(forward(x)) == x, invalid states flagged, the coarse convergence map, the shape plot."""

import dataclasses
import math

import numpy as np
import pytest
from actuation_cases import DMAX, DMIN, act, diam
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.naive_actuation import convergence_map
from dasper.model.actuation import PAPER_PRESSURES_KPA, ActuationModel, simulate
from dasper.model.constants import PAPER, RESINS, SILICONES
from dasper.model.equilibrium import RESIDUAL_TOL, newton, solve_equilibrium
from dasper.model.inverse import inverse_design
from dasper.model.silicone import section_force_moment_quadrature
from dasper.model.states import centreline_and_sides
from dasper.model.stiffness import UnreachableTarget, lattice_stiffness_N_per_m
from dasper.render import plot_shapes

pressure = st.floats(5.0, 80.0)
FEW = settings(max_examples=15, deadline=None)
#: the paper's model: linear springs, no strand load (its closed-form properties are tested here;
#: tests/test_actuation_nonlinear.py tests the default)
PAPER_MODEL = {"lattice_law": "linear", "strand_model": "none"}


def test_zero_pressure_is_the_straight_unstretched_robot():
    s = simulate(act(1.0, 2.0), [0.0]).states[0]
    assert s.stretch_centre == 1.0 and s.theta_per_mm == 0.0
    assert s.bend_angle_deg == 0.0 and s.bend_radius_mm is None and s.elongation_mm == 0.0
    assert s.tip_mm == (0.0, PAPER.L_mm) and s.side_stretch == (1.0, 1.0)
    assert s.converged and s.residual == 0.0 and s.valid


@FEW
@given(d=diam, p=pressure)
def test_equal_diameters_do_not_bend_exactly(d, p):
    s = simulate(act(d, d), [p], **PAPER_MODEL).states[0]
    assert s.theta_per_mm == 0.0 and s.bend_angle_deg == 0.0 and s.bend_radius_mm is None
    assert s.tip_mm[0] == 0.0 and s.elongation_mm > 0 and s.converged


@FEW
@given(d1=diam, d2=diam, p=pressure)
def test_swapping_diameters_mirrors_the_bend(d1, d2, p):
    a, b = (simulate(act(d1, d2), [p], **PAPER_MODEL).states[0],
            simulate(act(d2, d1), [p], **PAPER_MODEL).states[0])
    assert b.bend_angle_signed_deg == pytest.approx(-a.bend_angle_signed_deg, rel=1e-12,
                                                    abs=1e-12)
    assert b.tip_x_mm == pytest.approx(-a.tip_x_mm, rel=1e-12, abs=1e-12)
    assert b.elongation_mm == pytest.approx(a.elongation_mm, rel=1e-12)
    assert b.side_stretch == pytest.approx(a.side_stretch[::-1], rel=1e-12)
    # the bend is toward the stiffer side: side 1 (+x) when d1 > d2
    if d1 > d2 + 1e-3:
        assert a.bend_angle_signed_deg > 0 and a.tip_x_mm > 0


@pytest.mark.parametrize("d1,d2", [(1.5, 2.0), (1.0, 2.0), (2.4, 0.6)])
def test_bend_and_elongation_grow_with_pressure(d1, d2):
    r = simulate(act(d1, d2), PAPER_PRESSURES_KPA, **PAPER_MODEL)
    ang = [s.bend_angle_deg for s in r.states]
    el = [s.elongation_mm for s in r.states]
    assert np.all(np.diff(ang) > 0) and np.all(np.diff(el) > 0)
    assert r.converged and all(s.residual < RESIDUAL_TOL for s in r.states)


@pytest.mark.parametrize("d1,d2,p", [(1.0, 2.0, 80.0), (1.5, 2.0, 40.0), (2.3, 0.7, 110.0)])
def test_equilibrium_holds_with_an_independent_quadrature(d1, d2, p):
    # re-assemble the balance from its parts, with Gauss quadrature for the silicone instead
    # of the closed form, and the stiffness straight from the stiffness model
    a = act(d1, d2)
    s = simulate(a, [p], **PAPER_MODEL).states[0]
    m = ActuationModel.of(a, **PAPER_MODEL)
    F, M = section_force_moment_quadrature(s.stretch_centre, s.theta_per_mm, m.section,
                                           m.C1_MPa, 96)
    lat = a.lattice
    x1 = 2 * a.Ris_mm / math.pi
    lc, th = s.stretch_centre, s.theta_per_mm
    for d, x in ((d1, x1), (d2, -x1)):
        KL = float(lattice_stiffness_N_per_m(d, a.Ris_mm, lat.alpha_deg, lat.layers, q=2)) \
            * 1e-3 * a.L_mm
        F += KL * (lc - 1 - th * x)
        M += KL * ((lc - 1) * x - th * a.Ris_mm**2 / 2)
    Fp = p * 1e-3 * math.pi * a.ri_mm**2
    assert float(F) == pytest.approx(Fp, rel=1e-10)
    assert abs(float(M)) < 1e-10 * Fp * a.ro_mm


def test_the_public_entry_keeps_its_names_and_imports_no_inverse():
    import dasper.model.actuation
    import dasper.model.balance
    import dasper.model.states

    for name in dasper.model.actuation.__all__:
        assert hasattr(dasper.model.actuation, name), name
    assert dasper.model.actuation.ActuationState is dasper.model.states.ActuationState
    assert dasper.model.actuation.ActuationModel is dasper.model.balance.ActuationModel
    # the inverse builds on the forward model, not the other way round (tests/test_layers.py)
    assert not hasattr(dasper.model.actuation, "inverse_design")


def test_pressure_order_does_not_change_a_state():
    # (the vectorized sweep against single runs: tests/test_actuation_nonlinear.py)
    p = [80.0, 0.0, 35.0, 35.0]
    r = simulate(act(1.2, 2.1), p)
    assert [s.pressure_kPa for s in r.states] == p
    ref = simulate(act(1.2, 2.1), [35.0]).states[0]
    assert r.states[2].bend_angle_deg == pytest.approx(ref.bend_angle_deg, rel=1e-10)


def test_newton_converges_without_continuation_from_the_unloaded_state():
    # the potential is convex, so the damped Newton converges from any start: one jump 0 -> 120
    m = ActuationModel.of(act(0.6, 2.4), **PAPER_MODEL)
    a, b, res, _it, _J = newton(m, np.ones(1), np.zeros(1), np.array([120.0]))
    ref = solve_equilibrium(m, [120.0])
    assert res[0] < RESIDUAL_TOL
    assert a[0] == pytest.approx(ref["stretch_centre"][0], rel=1e-10)
    assert b[0] == pytest.approx(ref["theta_per_mm"][0], rel=1e-8)


def test_shape_quantities_are_consistent():
    s = simulate(act(1.0, 2.0), [70.0]).states[0]
    L = PAPER.L_mm
    arc = s.stretch_centre * L
    assert s.bend_radius_mm == pytest.approx(arc / math.radians(s.bend_angle_deg), rel=1e-12)
    psi = math.radians(s.bend_angle_deg)
    assert s.tip_mm[0] == pytest.approx(s.bend_radius_mm * (1 - math.cos(psi)), rel=1e-12)
    assert s.tip_mm[1] == pytest.approx(s.bend_radius_mm * math.sin(psi), rel=1e-12)
    assert s.elongation_mm == pytest.approx(arc - L, rel=1e-12)
    assert s.max_strain == pytest.approx(max(abs(v - 1) for v in s.side_stretch), rel=1e-12)
    # each drawn side line is as long as its stretch says: L (lambda_c -+ theta ro)
    _, side1, side2 = centreline_and_sides(s, act(1.0, 2.0), samples=4000)
    for (x, z), lam in ((side1, s.side_stretch[0]), (side2, s.side_stretch[1])):
        assert np.sum(np.hypot(np.diff(x), np.diff(z))) == pytest.approx(lam * L, rel=1e-6)


def test_a_denormal_bend_is_straight_not_an_overflow():
    """A pressure of 1e-302 kPa bends by a denormal angle: the radius is inf (straight), with no
    overflow warning (the suite turns warnings into errors; it exited 70 on numpy 1.26)."""
    from dasper.model.states import shape_quantities

    q = shape_quantities(np.array([1.0, 1.0]), np.array([1e-310, 0.0]), PAPER.L_mm)
    assert np.all(np.isinf(q["bend_radius_mm"]))
    assert np.all(q["tip_x_mm"] >= 0) and np.allclose(q["tip_z_mm"], PAPER.L_mm)
    s = simulate(act(1.5, 1.0), [1.1665795231290236e-302]).states[0]
    assert s.bend_angle_deg < 1e-290 and s.elongation_mm < 1e-290


def test_invalid_states_are_flagged():
    base = act(0.6, 2.4)
    stiff = dataclasses.replace(RESINS["flexible-resin"], E_Pa=2e9)
    s = simulate(base, [130.0], resin=stiff, **PAPER_MODEL).states[0]
    assert not s.valid
    assert any("inner-side stretch" in w for w in s.warnings)
    assert any("above the model's stated limit" in w for w in s.warnings)
    weak = dataclasses.replace(SILICONES["ecoflex-00-35"], elongation_at_break=0.3)
    s = simulate(base, [80.0], silicone=weak, **PAPER_MODEL).states[0]
    assert any("silicone strain" in w for w in s.warnings)
    brittle = dataclasses.replace(RESINS["flexible-resin"], elongation_at_break=0.02)
    s = simulate(base, [80.0], resin=brittle, **PAPER_MODEL).states[0]
    assert any("resin strain" in w for w in s.warnings)
    r = simulate(base, [40.0, 80.0], **PAPER_MODEL)
    assert r.states[0].valid and r.states[1].valid and not r.warnings


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_bad_pressures_raise(bad):
    with pytest.raises(ValueError, match="pressure_kPa"):
        simulate(act(1.0, 2.0), [10.0, bad])


@FEW
@given(d1=st.floats(DMIN, 1.9), p=st.floats(20.0, 80.0))
def test_inverse_of_forward_bend_angle_recovers_d1(d1, p):
    s = simulate(act(d1, 2.0), [p], **PAPER_MODEL).states[0]
    inv = inverse_design(p, bend_angle_deg=s.bend_angle_deg, **PAPER_MODEL)
    assert inv.d2_mm == 2.0
    assert inv.d1_mm == pytest.approx(d1, rel=1e-6)
    assert inv.state.bend_angle_deg == pytest.approx(s.bend_angle_deg, rel=1e-8)
    assert inv.residual < 1e-8


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(d1=st.floats(DMIN, 1.6), dd=st.floats(0.3, 1.0), p=st.floats(30.0, 80.0))
def test_inverse_of_forward_two_targets_recovers_both(d1, dd, p):
    d2 = min(d1 + dd, DMAX)
    s = simulate(act(d1, d2), [p], **PAPER_MODEL).states[0]
    for kw in ({"bend_angle_deg": s.bend_angle_deg, "elongation_mm": s.elongation_mm},
               {"tip_mm": s.tip_mm}):
        inv = inverse_design(p, **kw, **PAPER_MODEL)
        assert inv.d1_mm == pytest.approx(d1, rel=1e-5)
        assert inv.d2_mm == pytest.approx(d2, rel=1e-5)
        assert inv.residual < 1e-6


def test_inverse_bend_radius_and_fixed_d1():
    s = simulate(act(1.0, 1.7), [60.0], **PAPER_MODEL).states[0]
    inv = inverse_design(60.0, bend_radius_mm=s.bend_radius_mm, d1_mm=1.0, **PAPER_MODEL)
    assert inv.d1_mm == 1.0 and inv.d2_mm == pytest.approx(1.7, rel=1e-6)
    assert inv.state.bend_radius_mm == pytest.approx(s.bend_radius_mm, rel=1e-8)


def test_unreachable_targets_say_what_is_reachable():
    with pytest.raises(UnreachableTarget, match=r"bend angle 120 deg at 80 kPa is out of reach: "
                       r"with d2 2 mm fixed, printable d1 0.6..2.4 mm reach 0..\d"):
        inverse_design(80.0, bend_angle_deg=120.0)
    with pytest.raises(UnreachableTarget, match=r"bend radius 10 mm at 80 kPa is out of reach"):
        inverse_design(80.0, bend_radius_mm=10.0, **PAPER_MODEL)
    with pytest.raises(UnreachableTarget, match=r"tip \(60, 80\) mm at 80 kPa is out of reach: "
                       r"printable diameters 0.6..2.4 mm reach tip lateral"):
        inverse_design(80.0, tip_mm=(60.0, 80.0), **PAPER_MODEL)
    with pytest.raises(UnreachableTarget, match="elongation"):
        inverse_design(80.0, bend_angle_deg=10.0, elongation_mm=5.0, **PAPER_MODEL)


def test_the_nearest_design_offered_lies_in_the_reach_it_states():
    """The least squares may end on an invalid state (thin strands past the radial-strain
    limit): the nearest design named must be a valid one, inside the stated ranges (it once
    said elongations reach 12.6..19.5 mm, then offered one at 21.1 mm)."""
    import re

    with pytest.raises(UnreachableTarget) as err:
        inverse_design(80.0, bend_angle_deg=15.0, elongation_mm=30.0)
    text = str(err.value)
    lo, hi = map(float, re.search(r"elongation (\S+)\.\.(\S+) mm \(", text).groups())
    near = float(re.search(r"the nearest is .*elongation (\S+) mm at", text).group(1))
    assert lo - 0.05 <= near <= hi + 0.05, text
    d1, d2 = map(float, re.search(r"at d1 (\S+) mm, d2 (\S+) mm", text).groups())
    state = simulate(act(d1, d2), [80.0]).states[0]
    assert state.valid, text


@pytest.mark.parametrize("kw,match", [
    ({}, "exactly one of"),
    ({"bend_angle_deg": 5, "bend_radius_mm": 100}, "exactly one of"),
    ({"bend_angle_deg": -5}, "bend_angle_deg must be"),
    ({"bend_angle_deg": 5, "d1_mm": 1.0, "d2_mm": 2.0}, "nothing to solve"),
    ({"bend_angle_deg": 5, "elongation_mm": 10, "d2_mm": 2.0}, "both diameters free"),
    ({"bend_angle_deg": 5, "d2_mm": 3.0}, "printable diameter"),
    ({"tip_mm": (1.0,)}, "tip_mm must be"),
])
def test_inverse_bad_input(kw, match):
    with pytest.raises(ValueError, match=match):
        inverse_design(50.0, **kw)
    with pytest.raises(ValueError, match="pressure_kPa"):
        inverse_design(200.0, bend_angle_deg=5)


@pytest.mark.slow
def test_coarse_convergence_map():
    d = np.linspace(DMIN, DMAX, 5)
    r = convergence_map(d, d, [0.0, 40.0, 80.0], model=PAPER_MODEL)
    # ours: converged and valid everywhere in the printable design space
    assert r["ours_converged"].all() and r["valid"].all()
    assert r["ours_residual"].max() < RESIDUAL_TOL
    # the naive (R_b, psi) fsolve cannot represent the straight robot: it fails on d1 = d2
    diag = np.eye(d.size, dtype=bool)
    assert not r["naive_agrees"][:, diag].any()
    assert r["naive_agrees"][1:, ~diag].any()  # ...and is right elsewhere some of the time


def test_plot_shapes_writes_a_png(tmp_path):
    a = act(1.0, 2.0)
    r = simulate(a, [0.0, 40.0, 80.0])
    path = tmp_path / "shapes.png"
    plot_shapes(r.states, a, str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---- the CLI: dasper simulate / solve with pressures and bending targets


def run(*args):
    from click.testing import CliRunner

    from dasper.cli import main
    # these tests hold the CLI to the model's functions, which take the data-sheet modulus
    if args and args[0] in ("solve", "simulate"):
        args = (*args, "--calibration", "none")
    return CliRunner().invoke(main, list(args))


def test_cli_simulate_table_json_and_plot(tmp_path):
    import json
    res = run("simulate", "--d1", "1.0", "--d2", "2.0", "--pressure-kpa", "0:80:10")
    # DAS-PER B: the 1 mm strands' hoop stretch bulges them past the stated 5 % from 30 kPa
    # on (the paper's assumption 1 fails in the model), up to 0.191 at 80 kPa: well below the
    # invalid threshold (0.414), so a caution, printed once for all its pressures, and exit 0
    # (docs/model.md sec. 6, "Assumption 1 as a checked output")
    assert res.exit_code == 0, res.output
    assert res.stdout.count("radial strain") == 1
    assert ("caution: radial strain of the strands above 0.05 at 6 pressures (30..80 kPa, up "
            "to 0.191): the hoop tension") in res.stdout
    assert "invalid" not in res.stderr
    rows = [ln for ln in res.stdout.splitlines() if ln[:6].strip().replace(".", "").isdigit()]
    assert [float(r.split()[0]) for r in rows] == list(PAPER_PRESSURES_KPA)
    plot = tmp_path / "b.png"
    res = run("simulate", "--d1", "1.0", "--d2", "2.0", "--pressure-kpa", "20,40,80",
              "--plot", str(plot), "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    # the stiffness keys stay; the actuation adds `states`
    assert {"d1_mm", "d2_mm", "stiffness_N_per_m", "half_stiffness_N_per_m"} <= set(out)
    keys = ["pressure_kPa", "bend_angle_deg", "bend_radius_mm", "elongation_mm", "tip_mm",
            "max_strain", "converged", "residual"]
    assert [list(s)[:8] for s in out["states"]] == [keys] * 3
    direct = simulate(act(1.0, 2.0), [80.0]).states[0]
    assert out["states"][2]["bend_angle_deg"] == pytest.approx(direct.bend_angle_deg, rel=1e-12)
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_cli_simulate_invalid_state_warns_and_exits_1(monkeypatch):
    # the CLI refuses pressures above the model's limit at the boundary (exit 2) ...
    res = run("simulate", "--d1", "1.0", "--d2", "2.0", "--pressure-kpa", "130")
    assert res.exit_code == 2
    assert "--pressure-kpa must be <= 120 (got 130)" in res.stderr
    # ... and a state the model does not stand behind still warns and exits 1
    import dataclasses

    from dasper import spec

    wider = dataclasses.replace(spec.RANGES["pressure_kPa"], high=200.0)
    monkeypatch.setitem(spec.RANGES, "pressure_kPa", wider)
    res = run("simulate", "--d1", "1.0", "--d2", "2.0", "--pressure-kpa", "130")
    assert res.exit_code == 1
    # named on stderr, one line per kind of invalid state
    assert ("invalid: pressure above the model's stated limit 120 kPa at 1 pressure (130 kPa, "
            "130)") in res.stderr.splitlines()
    assert "invalid" not in res.stdout


def test_cli_solve_bending_targets():
    import json
    # the default model at 80 kPa: thin strands bulge past the radial limit, so with d2 2 mm
    # fixed the valid bends are small; 5 deg is reached with d1 above d2 (toward side 1)
    res = run("solve", "--bend-angle-deg", "5", "--pressure-kpa", "80", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["d2_mm"] == 2.0 and out["bend_angle_deg"] == pytest.approx(5, rel=1e-9)
    for k in ("d1_mm", "bend_radius_mm", "elongation_mm", "tip_mm", "residual"):
        assert k in out
    assert out["warnings"] == []
    # the paper's linear springs stay selectable
    res = run("solve", "--bend-angle-deg", "4", "--pressure-kpa", "80", "--lattice-law",
              "linear", "--json")
    assert res.exit_code == 0, res.output
    lin = json.loads(res.stdout)
    direct = inverse_design(80.0, bend_angle_deg=4.0, lattice_law="linear")
    assert lin["d1_mm"] == pytest.approx(direct.d1_mm, rel=1e-9)
    tip = simulate(act(1.9, 2.3), [50.0]).states[0].tip_mm
    res = run("solve", "--tip-mm", f"{tip[0]!r},{tip[1]!r}", "--pressure-kpa", "50", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert (out["d1_mm"], out["d2_mm"]) == pytest.approx((1.9, 2.3), rel=1e-5)


def test_cli_simulate_lattice_law_option():
    import json
    res = run("simulate", "--d1", "1.5", "--d2", "2.0", "--pressure-kpa", "40", "--json",
              "--lattice-law", "linear")
    out = json.loads(res.stdout)
    assert out["lattice_law"] == "linear"
    direct = simulate(act(1.5, 2.0), [40.0], lattice_law="linear").states[0]
    s = out["states"][0]
    assert s["bend_angle_deg"] == pytest.approx(direct.bend_angle_deg, rel=1e-12)
    for k in ("lattice_share", "strand_tension_N", "strand_strain", "radial_strain"):
        assert k in s
    res = run("simulate", "--d1", "1.5", "--pressure-kpa", "40", "--lattice-law", "cubic")
    assert res.exit_code == 2 and "lattice-law" in res.stderr


@pytest.mark.parametrize("args,message", [
    (["solve", "--bend-angle-deg", "120", "--pressure-kpa", "80"],
     "error: bend angle 120 deg at 80 kPa is out of reach: with d2 2 mm fixed, printable d1 "
     "0.6..2.4 mm reach 0.."),
    (["solve", "--bend-angle-deg", "10"], "error: bending targets need --pressure-kpa"),
    (["solve", "--bend-angle-deg", "10", "--stiffness", "5", "--pressure-kpa", "8"],
     "error: give a stiffness target or a bending target, not both"),
    (["solve", "--tip-mm", "3", "--pressure-kpa", "80"], "error: --tip-mm must be two numbers"),
    (["solve", "--bend-angle-deg", "-3", "--pressure-kpa", "80"],
     "error: --bend-angle-deg must be >= 0.01 (got -3)"),
    (["solve", "--bend-angle-deg", "5", "--pressure-kpa", "10,20"],
     "error: --pressure-kpa must be one pressure"),
    (["simulate", "--d1", "1", "--pressure-kpa", "-5"],
     "error: --pressure-kpa must be >= 0 (got -5)"),
    (["simulate", "--d1", "1", "--pressure-kpa", "0:80"], "error: --pressure-kpa must be"),
    (["simulate", "--d1", "1", "--pressure-kpa", "80:0:10"], "stop >= start"),
    (["simulate", "--d1", "1", "--pressure-kpa", "10", "--layers", "10"],
     "error: --layers cannot be combined with --pressure-kpa"),
    (["simulate", "--d1", "1", "--pressure-kpa", "10", "--ri-mm", "7"],
     "must lie inside ri_mm..ro_mm"),
    (["simulate", "--d1", "-1", "--pressure-kpa", "10"], "error: --d1 must be >= 0.01"),
])
def test_cli_bad_input_one_line_exit_2(args, message):
    res = run(*args)
    assert res.exit_code == 2, res.output
    assert message in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.output
