"""The silicone section integrals: closed forms against adaptive quadrature, stress laws,
derivatives, and the measured quadrature-order table."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from dasper.model.constants import SILICONES
from dasper.model.geometry import Actuator
from dasper.model.silicone import (
    SiliconeSection,
    cauchy_stress_MPa,
    gauss_chebyshev_rule,
    nominal_stress_MPa,
    quadrature_error_table,
    section_energy_Nmm_per_mm,
    section_force_moment,
    section_force_moment_quadrature,
    strain_energy_density_MPa,
)

C1 = SILICONES["ecoflex-00-35"].C1_Pa * 1e-6
SECTION = SiliconeSection.of(Actuator())


def reference(a, b, section=SECTION):
    """F and M by adaptive quadrature over each disk's chord (high-order reference).

    x = r sin t makes the chord weight smooth: dA = 2 r^2 cos^2 t dt.
    """
    F = M = 0.0
    for r, s in zip(section.radii_mm, section.signs, strict=True):
        def f(t, r=r):
            x = r * math.sin(t)
            return float(nominal_stress_MPa(a - b * x, C1)) * 2 * r * r * math.cos(t) ** 2

        # absolute floors at round-off of the terms: M vanishes by symmetry when b = 0
        kw = {"epsrel": 1e-13, "limit": 200}
        F += s * quad(f, -math.pi / 2, math.pi / 2, epsabs=1e-14 * r * r, **kw)[0]
        M += s * quad(lambda t, f=f, r=r: r * math.sin(t) * f(t), -math.pi / 2, math.pi / 2,
                      epsabs=1e-14 * r**3, **kw)[0]
    return F, M


@pytest.mark.parametrize("a,b", [(1.0, 0.0), (1.3, 0.02), (2.0, -0.15), (1.1, 0.1),
                                 (0.95, 0.0), (1.7, 1e-9), (3.0, 0.29)])
def test_closed_form_matches_adaptive_quadrature(a, b):
    got = section_force_moment(a, b, SECTION, C1)
    F, M = reference(a, b)
    scale = abs(F) + abs(M) / SECTION.outer_mm + 1e-12
    assert abs(float(got.force_N) - F) / scale < 1e-12
    assert abs(float(got.moment_Nmm) - M) / scale < 1e-12


def test_section_area_and_inertia_are_the_annulus_less_the_lattice_tube():
    a = Actuator()
    area = math.pi * (a.ro_mm**2 - a.ri_mm**2) - math.pi * (
        (a.Ris_mm + a.tis_mm / 2) ** 2 - (a.Ris_mm - a.tis_mm / 2) ** 2)
    assert SECTION.area_mm2 == pytest.approx(area, rel=1e-14)
    # small-strain limit: F = 8 C1 A (lambda - 1), M = -8 C1 I theta (plane strain, mu = 2 C1)
    r = section_force_moment(1.0, 0.0, SECTION, C1)
    assert float(r.dF_da) == pytest.approx(8 * C1 * SECTION.area_mm2, rel=1e-12)
    assert float(r.dM_db) == pytest.approx(-8 * C1 * SECTION.second_moment_mm4, rel=1e-12)


def test_stress_laws():
    lam = np.linspace(0.5, 3, 11)
    # nominal = Cauchy / lambda (the deformed area is A0 / lambda), = dW / dlambda
    np.testing.assert_allclose(nominal_stress_MPa(lam, C1), cauchy_stress_MPa(lam, C1) / lam,
                               rtol=1e-14)
    h = 1e-6
    dW = (strain_energy_density_MPa(lam + h, C1) - strain_energy_density_MPa(lam - h, C1)) / 2 / h
    # the central difference errs by h^2 W'''/6 (truncation, ~1e-13 MPa here) plus eps W / h
    # (round-off, ~1e-11 MPa at W ~ 0.1 MPa): relative where the stress is far from 0, absolute
    # at lambda 1, where it is exactly 0
    np.testing.assert_allclose(dW, nominal_stress_MPa(lam, C1), rtol=1e-8, atol=1e-10)
    assert float(cauchy_stress_MPa(1.0, C1)) == 0.0


@pytest.mark.parametrize("a,b", [(1.3, 0.02), (2.0, -0.15), (1.1, 0.09)])
def test_jacobian_and_energy_gradient(a, b):
    r = section_force_moment(a, b, SECTION, C1)
    h = 1e-6
    fa = [section_force_moment(a + s * h, b, SECTION, C1) for s in (1, -1)]
    fb = [section_force_moment(a, b + s * h, SECTION, C1) for s in (1, -1)]
    scale = abs(float(r.dF_da)) + abs(float(r.dM_db))
    for got, num in ((r.dF_da, (fa[0].force_N - fa[1].force_N) / 2 / h),
                     (r.dM_da, (fa[0].moment_Nmm - fa[1].moment_Nmm) / 2 / h),
                     (r.dF_db, (fb[0].force_N - fb[1].force_N) / 2 / h),
                     (r.dM_db, (fb[0].moment_Nmm - fb[1].moment_Nmm) / 2 / h)):
        assert abs(float(got) - float(num)) / scale < 1e-7
    # energy per length: d/da = F, -d/db = M; the Hessian is symmetric (dF/db = -dM/da)
    e = [section_energy_Nmm_per_mm(a + s * h, b, SECTION, C1) for s in (1, -1)]
    assert float((e[0] - e[1]) / 2 / h) == pytest.approx(float(r.force_N), abs=1e-7)
    e = [section_energy_Nmm_per_mm(a, b + s * h, SECTION, C1) for s in (1, -1)]
    assert float(-(e[0] - e[1]) / 2 / h) == pytest.approx(float(r.moment_Nmm), abs=1e-6)
    assert float(r.dF_db) == pytest.approx(-float(r.dM_da), rel=1e-14)


def test_outside_the_domain_is_nan_not_a_number():
    # lambda <= 0 somewhere on the section: no finite answer is returned
    r = section_force_moment(1.0, 0.2, SECTION, C1)  # lambda(+ro) = -1
    assert not np.isfinite(float(r.force_N))


def test_gauss_chebyshev_is_exact_for_polynomials_and_converges():
    u, w = gauss_chebyshev_rule(5)
    for k in range(10):  # degree <= 2n - 1 = 9
        exact = quad(lambda t, k=k: math.cos(t) ** 2 * math.sin(t) ** k, -math.pi / 2,
                     math.pi / 2, epsabs=1e-14)[0]
        assert float(np.sum(w * u**k)) == pytest.approx(exact, abs=1e-14)
    ref = section_force_moment(1.5, 0.03, SECTION, C1)
    errs = [abs(float(section_force_moment_quadrature(1.5, 0.03, SECTION, C1, n)[0])
                - float(ref.force_N)) for n in (2, 4, 8)]
    assert errs[0] > errs[1] > errs[2]
    with pytest.raises(ValueError, match="order"):
        gauss_chebyshev_rule(0)


def test_error_table_rows_fall_with_order():
    rows = quadrature_error_table(orders=(4, 16, 48), repeats=3)
    assert rows[0]["method"] == "closed"
    errs = [r["max_rel_error"] for r in rows[1:]]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-12
    assert all(r["time_us"] > 0 for r in rows)
