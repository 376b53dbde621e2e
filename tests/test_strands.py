"""The pressure's load on the strands (model/strands.py): hoop equilibrium, FREE kinematics."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper.model.strands import (
    MAX_RADIAL_STRAIN,
    d_net_stretch_d_strain,
    d_tension_d_stretch,
    net_axial_force_N,
    net_stretch,
    radial_strain,
    strand_angle_rad,
    strand_strain,
    strand_tension_N,
)

RI, R, ALPHA = 4.5, 7.5, 14.856  # DAS-PER's cavity, lattice radius and built angle

alphas = st.floats(5.0, 40.0)
stretches = st.floats(0.8, 2.5)
pressures = st.floats(1.0, 120.0)


def test_tension_at_rest_is_the_issue_formula():
    # p ri times the pitch 2 pi R tan(alpha), shared by 4 strands, over cos(alpha)
    p = 80e-3
    a = math.radians(ALPHA)
    expected = p * RI * 2 * math.pi * R * math.tan(a) / 4 / math.cos(a)
    assert strand_tension_N(80.0, RI, R, ALPHA, 1.0) == pytest.approx(expected, rel=1e-14)
    assert strand_tension_N(80.0, RI, R, ALPHA, 1.0) == pytest.approx(1.164, abs=1e-3)


@given(alphas, stretches, pressures)
def test_hoop_equilibrium_over_a_deformed_pitch(alpha, lam, P):
    """Four strands crossing one generator per deformed pitch carry the hoop load p ri of it."""
    a = float(strand_angle_rad(lam, alpha))
    pitch = 2 * math.pi * R * math.tan(a)
    T = float(strand_tension_N(P, RI, R, alpha, lam))
    assert 4 * T * math.cos(a) == pytest.approx(P * 1e-3 * RI * pitch, rel=1e-12)
    # the same as the membrane balance T kappa_n = q of a cable on the cylinder
    area_per_strand_length = pitch * 2 * math.pi * R / (4 * 2 * math.pi * R / math.cos(a))
    q = P * 1e-3 * RI / R * area_per_strand_length
    assert T * math.cos(a) ** 2 / R == pytest.approx(q, rel=1e-12)


@given(alphas, stretches, pressures)
def test_axial_pull_is_the_tensions_axial_component(alpha, lam, P):
    a = float(strand_angle_rad(lam, alpha))
    T = float(strand_tension_N(P, RI, R, alpha, lam))
    assert float(net_axial_force_N(P, RI, R, alpha, lam)) == pytest.approx(
        2 * T * math.sin(a), rel=1e-12)


def test_the_net_alone_holds_the_cap_at_the_magic_angle():
    # both halves' pull equals the cap force p pi ri^2 where tan^2(alpha') = ri / (2 R)
    lam = math.sqrt(RI / (2 * R)) / math.tan(math.radians(ALPHA))
    pull = 2 * float(net_axial_force_N(80.0, RI, R, ALPHA, lam))
    assert pull == pytest.approx(80e-3 * math.pi * RI**2, rel=1e-12)


def test_thin_strands_stretch_as_one_over_d_squared():
    T = 1.0
    assert strand_strain(T, 1.0, 10.05) / strand_strain(T, 2.0, 10.05) == pytest.approx(4.0)
    assert strand_strain(T, 1.0, 10.05) == pytest.approx(T / (10.05 * math.pi / 4))


@given(alphas, st.floats(0.0, 0.5))
def test_net_stretch_satisfies_the_free_kinematics(alpha, eps):
    lam0 = float(net_stretch(eps, alpha))
    a = math.radians(alpha)
    assert (lam0 * math.sin(a)) ** 2 + math.cos(a) ** 2 == pytest.approx((1 + eps) ** 2,
                                                                          rel=1e-12)
    # the strands are then exactly on the cylinder: no radial strain
    assert float(radial_strain(eps, lam0, alpha)) == pytest.approx(0.0, abs=1e-12)
    # held shorter, the strands bulge out; pulled longer, they would neck in
    assert float(radial_strain(eps, 0.9 * lam0, alpha)) > 0
    assert float(radial_strain(eps, 1.1 * lam0, alpha)) < 0


def test_unstretched_strands_leave_the_lattice_where_it_was():
    assert float(net_stretch(0.0, ALPHA)) == pytest.approx(1.0, abs=1e-14)
    assert float(radial_strain(0.0, 1.0, ALPHA)) == pytest.approx(0.0, abs=1e-14)
    # a small strain is amplified by 1 / sin^2(alpha) into axial stretch
    e = 1e-6
    assert (float(net_stretch(e, ALPHA)) - 1) / e == pytest.approx(
        1 / math.sin(math.radians(ALPHA)) ** 2, rel=1e-4)


@settings(max_examples=50)
@given(alphas, stretches, pressures, st.floats(0.0, 0.4))
def test_derivatives_match_finite_differences(alpha, lam, P, eps):
    h = 1e-6
    dT = (strand_tension_N(P, RI, R, alpha, lam + h)
          - strand_tension_N(P, RI, R, alpha, lam - h)) / (2 * h)
    assert float(d_tension_d_stretch(P, RI, R, alpha, lam)) == pytest.approx(float(dT),
                                                                              rel=1e-6)
    dl = (net_stretch(eps + h, alpha) - net_stretch(eps - h, alpha)) / (2 * h)
    assert float(d_net_stretch_d_strain(eps, alpha)) == pytest.approx(float(dl), rel=1e-6)


def test_radial_limit_is_stated():
    assert 0 < MAX_RADIAL_STRAIN.value < 0.2
    assert MAX_RADIAL_STRAIN.source
    assert np.isfinite(radial_strain(0.3, 3.0, ALPHA))  # never nan: slack clipped at 0
