"""cad/coupon.py: the pull-test coupon is one watertight body of the genus its loops imply,
with the blocks and holes it states, over the printable coupon designs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dasper.cad.checks import check_mesh
from dasper.cad.coupon import GRIPS, block_compliance_ratio, build_coupon, coupon_expected_genus
from dasper.cad.lattice import build_lattice, end_planes_mm
from dasper.model.geometry import LatticeGeometry, printable_diameter_range_mm


@st.composite
def coupons(draw):
    R = draw(st.floats(4.0, 9.0))
    alpha = draw(st.floats(12.0, 30.0))
    lo, hi = printable_diameter_range_mm(R, alpha)
    assume(hi > lo + 0.05)
    d = draw(st.floats(lo, min(hi, 0.35 * R)))
    n = draw(st.integers(2, 8))
    return LatticeGeometry(R, alpha, n, d, draw(st.sampled_from([d, 0.8 * d + 0.2 * hi])))


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(coupons())
def test_coupon_topology_and_size(g):
    try:
        c = build_coupon(g, tolerance_mm=0.05)
    except ValueError:
        assume(False)  # a lattice the CAD refuses (it names why) is no coupon to test
    mesh = c.to_trimesh()
    assert mesh.is_watertight and mesh.body_count == 1
    assert c.genus == coupon_expected_genus(g.layers) == (2 - mesh.euler_number) // 2
    lattice = build_lattice(g, tolerance_mm=0.05)
    z_lo, z_hi = end_planes_mm(g, lattice.rings)
    H = GRIPS.height_mm.value
    assert c.height_mm == pytest.approx(2 * H + (z_hi - z_lo), abs=1e-6)
    side = 2 * (lattice.rings[0].outer_radius_mm + GRIPS.margin_mm.value)
    assert mesh.extents[:2] == pytest.approx([side, side], abs=1e-6)
    # the blocks are solid but for the pin hole and the vent: volume of two blocks less the
    # holes, plus the lattice between the collar faces, within the tessellation's error
    r_pin, r_vent = GRIPS.pin_hole_d_mm.value / 2, GRIPS.vent_d_mm.value / 2
    block = side * side * H - math.pi * r_pin**2 * side - math.pi * r_vent**2 * (H / 2 - r_pin)
    assert mesh.volume == pytest.approx(2 * block + lattice.volume_mm3, rel=0.03)


@pytest.mark.slow
def test_paper_coupons_pass_the_checks():
    for d in (0.74, 1.66):
        c = build_coupon(LatticeGeometry(5.0, 15.0, 10, d, d))
        results = {r.name: r for r in check_mesh(c.to_trimesh())}
        assert all(r.status != "fail" for r in results.values()), results
        # the vent drains the bore: no cup even with the base sealed on the platform
        assert results["cups on the platform"].status == "pass"
        assert results["stands upright"].status == "pass"


def test_without_the_vent_the_bore_is_a_cup(monkeypatch):
    """The check the vent answers trips when the vent is too narrow to drain at the voxel
    pitch: the reason for the vent is real."""
    import dasper.cad.coupon as cc

    class NoVent(cc.GripRules):
        vent_d_mm = cc.Limit(0.01, "mm", "test: effectively closed")

    monkeypatch.setattr(cc, "GRIPS", NoVent())
    c = cc.build_coupon(LatticeGeometry(5.0, 15.0, 10, 1.11, 1.11))
    results = {r.name: r for r in check_mesh(c.to_trimesh())}
    assert results["cups on the platform"].status == "warn"
    assert results["cups on the platform"].value > 10.0


def test_blocks_are_stiff_next_to_the_lattice():
    c = build_coupon(LatticeGeometry(5.0, 15.0, 10, 1.66, 1.66))
    assert block_compliance_ratio(c, 120.0, 10.05e6) < 1e-3
    assert np.isinf(block_compliance_ratio(c, 120.0, 0.0))
