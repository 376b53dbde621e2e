"""The default actuation model: the half lattices on the embedded reduced law, the strands under
the pressure's hoop tension (model/strands.py). Symmetry, an independent re-assembly of the
balance, the arc quadrature, the new per-state outputs and the warnings that must trip."""

import math

import numpy as np
import pytest
from actuation_cases import act, diam
from hypothesis import given, settings
from hypothesis import strategies as st

import dasper.model.balance as B
from dasper.model.actuation import ActuationModel, simulate, sweep
from dasper.model.balance import balance, half_terms, lattice_force_moment
from dasper.model.equilibrium import RESIDUAL_TOL
from dasper.model.geometry import Actuator
from dasper.model.silicone import section_force_moment_quadrature
from dasper.model.strands import INVALID_RADIAL_STRAIN, MAX_RADIAL_STRAIN, strand_tension_N

FEW = settings(max_examples=10, deadline=None)


def test_default_is_the_reduced_law_with_loaded_strands():
    r = simulate(act(1.5, 2.0), [80.0])
    assert (r.lattice_law, r.strand_model) == ("reduced", "full")
    m = ActuationModel.of(act(1.5, 2.0))
    assert m.law1 is not None and not m.closed_form


def test_arc_quadrature_of_linear_springs_equals_the_closed_form():
    m = ActuationModel.of(act(1.0, 2.0), lattice_law="linear", strand_model="none")
    a, b = np.array([1.0, 1.3, 1.7]), np.array([0.0, 2e-3, -4e-3])
    F, M, Fa, Fb, Ma, Mb = lattice_force_moment(m, a, b, np.zeros(3))
    k1, k2, x1, R = float(m.k1L_N), float(m.k2L_N), m.lever_mm, m.Ris_mm
    assert F == pytest.approx((k1 + k2) * (a - 1) - (k1 - k2) * x1 * b, rel=1e-13, abs=1e-15)
    assert M == pytest.approx((k1 - k2) * x1 * (a - 1) - (k1 + k2) * R**2 / 2 * b, rel=1e-13,
                              abs=1e-15)
    assert Fa == pytest.approx(np.full(3, k1 + k2), rel=1e-13)
    assert Fb == pytest.approx(np.full(3, -(k1 - k2) * x1), rel=1e-13)
    assert Ma == pytest.approx(np.full(3, (k1 - k2) * x1), rel=1e-13)
    assert Mb == pytest.approx(np.full(3, -(k1 + k2) * R**2 / 2), rel=1e-13)


@FEW
@given(d=diam, p=st.floats(5.0, 80.0))
def test_equal_diameters_do_not_bend_exactly(d, p):
    s = simulate(act(d, d), [p]).states[0]
    assert s.theta_per_mm == 0.0 and s.bend_radius_mm is None and s.converged
    assert s.strand_tension_N[0] == s.strand_tension_N[1]


@FEW
@given(d1=diam, d2=diam, p=st.floats(5.0, 80.0))
def test_swapping_diameters_mirrors_the_bend(d1, d2, p):
    a, b = simulate(act(d1, d2), [p]).states[0], simulate(act(d2, d1), [p]).states[0]
    assert b.bend_angle_signed_deg == pytest.approx(-a.bend_angle_signed_deg, rel=1e-9,
                                                    abs=1e-10)
    assert b.elongation_mm == pytest.approx(a.elongation_mm, rel=1e-10)
    assert b.radial_strain == pytest.approx(a.radial_strain[::-1], rel=1e-9, abs=1e-12)
    assert a.converged and b.converged


@pytest.mark.parametrize("d1,d2,p", [(1.0, 2.0, 80.0), (1.5, 2.0, 40.0), (2.2, 0.9, 100.0)])
def test_equilibrium_holds_with_independent_quadratures(d1, d2, p):
    """Re-assemble the balance: silicone by Gauss-Chebyshev, each half by a 2000-point
    midpoint rule over its arc (not the solver's Gauss-Legendre nodes)."""
    a = act(d1, d2)
    s = simulate(a, [p]).states[0]
    m = ActuationModel.of(a)
    F, M = section_force_moment_quadrature(s.stretch_centre, s.theta_per_mm, m.section,
                                           m.C1_MPa, 96)
    n = 2000
    phi = (np.arange(n) + 0.5) / n * math.pi - math.pi / 2
    for side, sign in ((1, 1.0), (2, -1.0)):
        x = sign * a.Ris_mm * np.cos(phi)
        lam = (s.stretch_centre - s.theta_per_mm * x)[None, :]
        g = half_terms(m, side, lam, np.array([p]))["g"][0]
        F += g.mean()
        M += (g * x).mean()
    Fp = p * 1e-3 * math.pi * a.ri_mm**2
    assert float(F) == pytest.approx(Fp, rel=1e-6)
    assert abs(float(M)) < 1e-6 * Fp * a.ro_mm


def test_jacobian_matches_finite_differences():
    m = ActuationModel.of(act(1.0, 2.0))
    a, b, P = np.array([1.3]), np.array([1.5e-3]), np.array([60.0 * 1e-3])
    _RF, _RM, J11, J12, J21, J22, _ = balance(m, a, b, P)
    h = 1e-7
    for i, (da, db) in enumerate(((h, 0.0), (0.0, h))):
        p = balance(m, a + da, b + db, P)
        q = balance(m, a - da, b - db, P)
        dRF = (p[0] - q[0]) / (2 * h)
        dRM = (p[1] - q[1]) / (2 * h)
        assert float((J11, J12)[i][0]) == pytest.approx(float(dRF[0]), rel=1e-5)
        assert float((J21, J22)[i][0]) == pytest.approx(float(dRM[0]), rel=1e-5)


def test_arc_nodes_are_enough(monkeypatch):
    base = simulate(act(1.0, 2.0), [80.0]).states[0]
    phi, w = np.polynomial.legendre.leggauss(64)
    monkeypatch.setattr(B, "ARC_NODES", 64)
    monkeypatch.setattr(B, "ARC_COS", np.cos(0.5 * math.pi * phi))
    monkeypatch.setattr(B, "ARC_WEIGHTS", 0.5 * w)
    fine = simulate(act(1.0, 2.0), [80.0]).states[0]
    assert base.bend_angle_signed_deg == pytest.approx(fine.bend_angle_signed_deg, rel=1e-6)
    assert base.elongation_mm == pytest.approx(fine.elongation_mm, rel=1e-7)


def test_state_reports_the_strands_and_the_lattice_share():
    a = act(1.5, 2.0)
    r = simulate(a, [0.0, 40.0, 80.0])
    s0, s80 = r.states[0], r.states[2]
    assert s0.strand_tension_N == (0.0, 0.0) and s0.lattice_share == 0.0
    assert s0.radial_strain == (0.0, 0.0)
    lat = a.lattice
    lam_max = max(s80.stretch_centre + abs(s80.theta_per_mm) * a.Ris_mm, s80.stretch_centre)
    # the largest tension sits where the half is most stretched, at an end of its arc; on the
    # radius the stretched strands hold it differs from the reference radius's by O(eps)
    T = float(strand_tension_N(80.0, a.ri_mm, a.Ris_mm, lat.alpha_deg, lam_max))
    assert max(s80.strand_tension_N) == pytest.approx(T, rel=0.02)
    # thin strands stretch more: side 1 (1.5 mm) more than side 2 (2.0 mm)
    assert s80.strand_strain[0] > s80.strand_strain[1] > 0
    assert s80.resin_strain >= max(s80.strand_strain)
    paper = simulate(a, [80.0], lattice_law="linear", strand_model="none").states[0]
    assert 0 < paper.lattice_share < s80.lattice_share < 1
    d = s80.to_dict()
    for k in ("lattice_share", "strand_tension_N", "strand_strain", "radial_strain"):
        assert k in d


@pytest.mark.parametrize("side", [1, 2])
def test_hoop_equilibrium_on_the_radius_the_strands_hold(side):
    m = ActuationModel.of(act(1.0, 2.0))
    lam = np.array([[1.0, 1.3, 1.7, 2.1]])
    t = half_terms(m, side, lam, np.array([80.0]))
    hoop = 1.0 + t["radial_strain"]
    tan_a = lam * math.tan(math.radians(m.alpha_deg)) / hoop
    a = np.arctan(tan_a)
    pitch = 2 * math.pi * m.Ris_mm * hoop * tan_a
    assert 4 * t["tension_N"] * np.cos(a) == pytest.approx(80e-3 * m.ri_mm * pitch, rel=1e-12)
    assert t["pull_N"] == pytest.approx(2 * t["tension_N"] * np.sin(a), rel=1e-12)
    # the strands fit the helix of that radius (the fixed point has converged)
    al = math.radians(m.alpha_deg)
    fit = (lam * math.sin(al)) ** 2 + (hoop * math.cos(al)) ** 2
    assert fit == pytest.approx((1 + t["strand_strain"]) ** 2, rel=1e-4)


def test_strand_fixed_point_converges_on_thin_strands_at_high_pressure():
    m = ActuationModel.of(act(0.6, 0.6))
    lam = np.array([[1.0, 1.5, 2.2]])
    t = half_terms(m, 1, lam, np.array([120.0]))
    al = math.radians(m.alpha_deg)
    hoop = 1.0 + t["radial_strain"]
    fit = (lam * math.sin(al)) ** 2 + (hoop * math.cos(al)) ** 2
    assert fit == pytest.approx((1 + t["strand_strain"]) ** 2, rel=1e-4)


def test_radial_strain_warning_trips_and_stays_quiet():
    # past INVALID_RADIAL_STRAIN: an invalid state, not a caution
    thin = simulate(act(0.6, 0.6), [80.0]).states[0]
    assert max(thin.radial_strain) > INVALID_RADIAL_STRAIN.value
    assert any(w.startswith("radial strain") and "far outside the model" in w
               for w in thin.warnings) and not thin.valid
    # between the two limits: a caution, valid follows the other warnings alone
    mild = simulate(act(1.0, 2.0), [80.0]).states[0]
    assert MAX_RADIAL_STRAIN.value < max(mild.radial_strain) < INVALID_RADIAL_STRAIN.value
    assert any("radial strain" in w and "assumption 1" in w for w in mild.warnings)
    others = [w for w in mild.warnings if not w.startswith("radial strain")]
    assert mild.valid == (not others) and mild.valid
    low = simulate(act(2.0, 2.0), [10.0]).states[0]
    assert max(low.radial_strain) < MAX_RADIAL_STRAIN.value and low.valid


def test_law_range_warning_trips():
    # the strands' pull locks the default robot near the netting angle (lambda ~ 2), so the
    # law's 0.8..2.2 is left only without it: a soft silicone and no strand load
    import dataclasses

    from dasper.model.constants import SILICONES

    soft = dataclasses.replace(SILICONES["ecoflex-00-35"], C1_Pa=2e3)
    s = simulate(act(0.8, 0.8), [100.0], silicone=soft, strand_model="none").states[0]
    assert s.stretch_centre > 2.2
    assert any("reduced law's range" in w for w in s.warnings) and not s.valid
    out = sweep(np.array([0.8, 2.0]), np.array([0.8, 2.0]), [100.0, 10.0], silicone=soft,
                strand_model="none")
    assert not out["valid"][0, 0] and out["valid"][1, 1]


def test_sweep_matches_simulate_on_the_default():
    d1 = np.array([[0.7, 1.2], [2.0, 2.4]])
    d2 = np.array([[2.0, 2.1], [0.9, 2.4]])
    out = sweep(d1, d2, [20.0, 80.0])
    assert out["bend_angle_deg"].shape == (2, 2, 2)
    for i in range(2):
        for j in range(2):
            s = simulate(act(d1[i, j], d2[i, j]), [80.0]).states[0]
            assert out["bend_angle_signed_deg"][1, i, j] == pytest.approx(
                s.bend_angle_signed_deg, rel=1e-8, abs=1e-10)
            assert out["elongation_mm"][1, i, j] == pytest.approx(s.elongation_mm, rel=1e-10)
            assert out["lattice_share"][1, i, j] == pytest.approx(s.lattice_share, rel=1e-9)
    assert out["converged"].all() and out["residual"].max() < RESIDUAL_TOL


def test_bad_law_names_raise():
    with pytest.raises(ValueError, match="lattice_law must be one of"):
        ActuationModel.of(act(1.0, 2.0), lattice_law="cubic")
    with pytest.raises(ValueError, match="strand_model must be one of"):
        ActuationModel.of(act(1.0, 2.0), strand_model="rubber")


def test_inverse_searches_only_what_the_law_covers():
    # R 6 mm at alpha 10 deg: the law's table ends at d 1.57 mm (fill 0.97), below the
    # printable 2.4 mm; the inverse searches up to there instead of refusing the grid
    from dasper.model.inverse import inverse_design

    a = Actuator(Ris_mm=6.0, alpha_deg=10.0, d1_mm=1.0, d2_mm=1.5)
    s = simulate(dataclasses_replace(a, d1_mm=1.2), [40.0]).states[0]
    inv = inverse_design(40.0, bend_angle_deg=s.bend_angle_deg, actuator=a, d2_mm=1.5)
    assert inv.d1_mm == pytest.approx(1.2, rel=1e-6)
    with pytest.raises(ValueError, match="reduced law's table ends"):
        inverse_design(40.0, bend_angle_deg=1.0, actuator=a, d2_mm=2.0)


def dataclasses_replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)


def test_take_is_the_model_of_the_designs_taken():
    # the solver's halving and the naive benchmark pick designs out of a batch: the pick must
    # be the model of those designs, reduced laws included
    d1, d2 = np.array([0.7, 1.2, 2.0]), np.array([2.0, 0.9, 1.5])
    idx = np.array([2, 0])
    sub = ActuationModel.of(None, d1, d2).take(idx)
    ref = ActuationModel.of(None, d1[idx], d2[idx])
    for k in ("k1L_N", "k2L_N", "resin_gain1", "resin_gain2", "axial_stiffness_N", "d1_mm",
              "d2_mm"):
        np.testing.assert_array_equal(getattr(sub, k), getattr(ref, k), err_msg=k)
    for side in ("law1", "law2"):
        for k in ("value", "slope", "strain"):
            np.testing.assert_array_equal(getattr(getattr(sub, side), k),
                                          getattr(getattr(ref, side), k), err_msg=side + k)
    with pytest.raises(AssertionError):  # the check sees a wrong pick
        np.testing.assert_array_equal(ActuationModel.of(None, d1, d2).take(idx[::-1]).k1L_N,
                                      ref.k1L_N)
