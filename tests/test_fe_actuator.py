"""The 3D finite-element reference (model/fe_actuator.py): the closed-form thick tube, the
symmetric design that must not bend, and the optional-extra import message."""

import math
import sys

import pytest

from dasper.model.fe_actuator import tube_exact
from dasper.model.geometry import Actuator


def test_tube_exact_is_linear_elastic_at_small_pressure():
    # small strain: Lame's incompressible thick tube with closed ends has no axial strain
    # (sigma_z equals the mean of sigma_r and sigma_theta), u = C / r, and the bore grows by
    # u(a) = p a b^2 / (2 mu (b^2 - a^2)), mu = 2 C1
    C1, ri, ro, p = 10.6, 4.5, 10.0, 0.01
    a, lz = tube_exact(p, ri, ro, C1)
    mu = 2 * C1
    u_lin = p * ri * ro**2 / (2 * mu * (ro**2 - ri**2))
    assert (a - ri) == pytest.approx(u_lin, rel=1e-3)
    # closed ends in the linear limit: the axial strain is zero for nu = 1/2
    assert abs(lz - 1) < 1e-3 * (a - ri) / ri


def test_missing_ngsolve_names_the_extra(monkeypatch):
    from dasper.model import fe_actuator

    monkeypatch.setitem(sys.modules, "ngsolve", None)
    with pytest.raises(ImportError, match=r"dasper\[fe3d\]"):
        fe_actuator.solve_fe_actuator(Actuator(), [5.0])


@pytest.mark.slow
def test_thick_tube_matches_the_closed_form():
    pytest.importorskip("ngsolve")
    from dasper.model.fe_actuator import tube_check

    rows = tube_check((4.0, 8.0), mesh_mm=2.5)
    for row in rows:
        # coarse mesh (836 tets): the bore within 0.5 %, the axial stretch within 0.05 %
        assert row["cavity_radius_fe_mm"] == pytest.approx(row["cavity_radius_exact_mm"],
                                                           rel=5e-3)
        assert row["axial_stretch_fe"] == pytest.approx(row["axial_stretch_exact"], rel=5e-4)


@pytest.mark.slow
def test_symmetric_design_does_not_bend():
    pytest.importorskip("ngsolve")
    from dasper.model.fe_actuator import solve_fe_actuator

    res = solve_fe_actuator(Actuator(d1_mm=2.0, d2_mm=2.0), [10.0], E_MPa=30.0, mesh_mm=3.5,
                            eigen_on_failure=False)
    (state,) = res.states
    assert state.converged
    assert state.tip_z_mm > 0.1  # it did lengthen
    # the half mesh is not mirror-symmetric in x: only discretization error may bend it
    assert abs(state.tip_x_mm) < 0.01 * state.tip_z_mm
    assert abs(state.bend_deg) < 0.05
    assert math.isfinite(state.cavity_volume_change_mm3) and state.cavity_volume_change_mm3 > 0
