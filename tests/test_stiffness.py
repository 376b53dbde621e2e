"""The closed-form lattice stiffness: closed forms, limiting cases, invariants, inverse."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dasper.model.castigliano_quadrature import segment_compliance_quadrature_m_per_N
from dasper.model.constants import RESINS, STRANDS
from dasper.model.geometry import printable_diameter_range_mm
from dasper.model.stiffness import (
    UnreachableTarget,
    diameter_for_stiffness_mm,
    lattice_stiffness,
    lattice_stiffness_N_per_m,
    segment_compliance_m_per_N,
    segment_compliance_parts_m_per_N,
)

RESIN = RESINS["flexible-resin"]


@pytest.mark.parametrize("d,R,alpha,nu", [(1.11, 5, 15, 0.45), (0.5, 3, 5, 0.3),
                                          (2.5, 10, 45, 0.49), (1.0, 7.5, 30, 0.0)])
def test_closed_form_equals_quadrature(d, R, alpha, nu):
    # the closed form eliminates the redundants by hand algebra; the quadrature writes each
    # energy term separately and eliminates them numerically: they must agree to round-off
    for terms, closed_terms in ((("bending", "torsion"), "bending-torsion"),
                                (("bending", "torsion", "axial", "shear"), "full")):
        closed = segment_compliance_m_per_N(d, R, alpha, RESIN.E_Pa, nu, terms=closed_terms)
        numeric = segment_compliance_quadrature_m_per_N(d, R, alpha, RESIN.E_Pa, nu,
                                                         terms=terms)
        assert float(closed) == pytest.approx(numeric, rel=1e-12)


def test_cowper_shear_coefficient_of_a_circle():
    # Cowper (1966), solid circle: kappa = 6 (1 + nu) / (7 + 6 nu), written out here rather
    # than imported, since the quadrature that checks the closed form imports it
    from dasper.model.stiffness import shear_coefficient

    assert float(shear_coefficient(0.3)) == pytest.approx(0.886, abs=5e-4)
    for nu in (0.0, 0.3, 0.45, 0.5):
        assert float(shear_coefficient(nu)) == pytest.approx(6 * (1 + nu) / (7 + 6 * nu),
                                                             rel=1e-15)
    assert float(shear_coefficient(0.0)) == pytest.approx(6 / 7)


def test_boundary_condition_ordering():
    # more constraint, less compliance: clamped < guided < pinned-guided
    c = {bc: segment_compliance_quadrature_m_per_N(1.11, 5, 15, RESIN.E_Pa, RESIN.poisson, bc)
         for bc in ("clamped", "guided", "pinned-guided", "pinned")}
    assert c["clamped"] < c["guided"] < c["pinned-guided"]
    assert c["clamped"] < c["pinned"] < c["pinned-guided"]


def test_bending_torsion_scales_as_d4():
    d = np.array([0.74, 1.11, 1.66])
    k = lattice_stiffness_N_per_m(d, 5, 15, 10, terms="bending-torsion")
    np.testing.assert_allclose(k / k[0], (d / d[0]) ** 4, rtol=1e-12)


def test_full_model_scaling_between_d2_and_d4():
    # shear and axial compliance go as d^-2: the local exponent falls from 4 toward 2
    d = np.geomspace(0.5, 2.5, 9)
    k = lattice_stiffness_N_per_m(d, 5, 15, 10)
    slope = np.diff(np.log(k)) / np.diff(np.log(d))
    assert np.all(slope < 4) and np.all(slope > 2) and np.all(np.diff(slope) < 0)


def test_trends_with_R_n_alpha():
    assert np.all(np.diff(lattice_stiffness_N_per_m(1.11, np.linspace(3, 10, 8), 15, 10)) < 0)
    k_n = lattice_stiffness_N_per_m(1.11, 5, 15, np.arange(1, 31))
    np.testing.assert_allclose(k_n * np.arange(1, 31), k_n[0], rtol=1e-12)  # exactly 1/n
    # at a fixed number of layers a steeper strand is a longer segment with the same lever arm
    alphas = np.linspace(5, 45, 9)
    assert np.all(np.diff(lattice_stiffness_N_per_m(1.11, 5, alphas, 10)) < 0)
    # at a fixed lattice length (the paper's statement) fewer, steeper segments are stiffer
    h = 0.5 * math.pi * 5 * np.tan(np.radians(alphas))
    assert np.all(np.diff(lattice_stiffness_N_per_m(1.11, 5, alphas, 50.0 / h)) > 0)


def test_axial_energy_small_shear_not():
    parts = segment_compliance_parts_m_per_N(1.11, 5, 15, RESIN.E_Pa, RESIN.poisson)
    total = sum(parts.values())
    assert parts["axial"] / total < 0.002
    assert 0.02 < parts["shear"] / total < 0.1


@given(d1=st.floats(0.5, 2.5), d2=st.floats(0.5, 2.5), R=st.floats(3, 10),
       alpha=st.floats(5, 45), n=st.integers(1, 40))
@settings(max_examples=200, deadline=None)
def test_halves_sum_to_whole_and_symmetric_equals_q4(d1, d2, R, alpha, n):
    ks = lattice_stiffness(d1, d2, R, alpha, n)
    k1 = lattice_stiffness_N_per_m(d1, R, alpha, n, q=2)
    k2 = lattice_stiffness_N_per_m(d2, R, alpha, n, q=2)
    assert ks.stiffness_N_per_m == pytest.approx(k1 + k2, rel=1e-12)
    sym = lattice_stiffness(d1, d1, R, alpha, n)
    assert sym.stiffness_N_per_m == pytest.approx(
        float(lattice_stiffness_N_per_m(d1, R, alpha, n, q=4)), rel=1e-12)
    swapped = lattice_stiffness(d2, d1, R, alpha, n)
    assert swapped.half_stiffness_N_per_m == ks.half_stiffness_N_per_m[::-1]


@given(u=st.floats(0, 1), R=st.floats(3, 10), alpha=st.floats(5, 45), n=st.integers(1, 40),
       q=st.sampled_from([2, 4]), terms=st.sampled_from(["full", "bending-torsion"]))
@settings(max_examples=200, deadline=None)
def test_inverse_of_forward_is_identity(u, R, alpha, n, q, terms):
    lo, hi = printable_diameter_range_mm(R, alpha)
    assume(hi > lo)
    d = lo + u * (hi - lo)
    k = lattice_stiffness_N_per_m(d, R, alpha, n, q=q, terms=terms)
    back = diameter_for_stiffness_mm(k, R, alpha, n, q=q, terms=terms)
    assert float(back) == pytest.approx(d, rel=1e-9)


def test_inverse_vectorized():
    d = np.linspace(0.7, 1.9, 50)
    k = lattice_stiffness_N_per_m(d, 5, 15, 10)
    np.testing.assert_allclose(diameter_for_stiffness_mm(k, 5, 15, 10), d, rtol=1e-9)


def test_printable_range_closes_the_slit():
    lo, hi = printable_diameter_range_mm(5, 15)
    assert lo == STRANDS.min_diameter_mm.value
    h = 0.5 * math.pi * 5 * math.tan(math.radians(15))
    assert h - hi / math.cos(math.radians(15)) == pytest.approx(STRANDS.merge_slit_mm.value)
    assert printable_diameter_range_mm(7.5, 15)[1] == STRANDS.max_diameter_mm.value
    with pytest.raises(UnreachableTarget, match="no printable strand diameter"):
        diameter_for_stiffness_mm(1.0, 3, 5, 10)  # h = 0.41 mm: every strand merges


def test_unreachable_target_states_range():
    with pytest.raises(UnreachableTarget, match=r"reach .*N/m at R 5 mm"):
        diameter_for_stiffness_mm(1e4, 5, 15, 10)
    with pytest.raises(ValueError, match="stiffness must be a finite number > 0"):
        diameter_for_stiffness_mm(-1, 5, 15, 10)


def test_poisson_ratio_matters_little():
    ks = [lattice_stiffness_N_per_m(1.11, 5, 15, 10, q=4,
                                    material=_with_nu(nu)) for nu in (0.40, 0.45, 0.49)]
    assert max(ks) / min(ks) - 1 < 0.02


def _with_nu(nu):
    import dataclasses
    return dataclasses.replace(RESIN, poisson=nu)


def test_compliance_rejects_unknown_terms():
    with pytest.raises(ValueError, match="terms must be one of"):
        segment_compliance_m_per_N(1, 5, 15, 1e7, 0.45, terms="everything")
