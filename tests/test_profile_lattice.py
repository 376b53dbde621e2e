"""The graded lattice (cad/graded.py): one zone is today's lattice, any zone set is one
watertight body after an STL round trip, the strands in the written file have each zone's
size, transitions stay within a layer, and unprintable zones or transitions are refused."""

import io
import math

import numpy as np
import pytest
import trimesh
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dasper.cad.checks import check_mesh
from dasper.cad.exchange import stl_bytes
from dasper.cad.graded import (
    JOINT_RADIUS_GAP,
    GradedLattice,
    build_graded_lattice,
    check_graded_printable,
    joint_gaps,
    transitions,
)
from dasper.cad.lattice import QUARTER, build_lattice, expected_genus, lattice_strands
from dasper.model.geometry import LatticeGeometry

R, ALPHA = 7.5, 15.0


def round_trip(mesh) -> trimesh.Trimesh:
    data = stl_bytes(mesh.vertices, mesh.faces)
    return trimesh.load(io.BytesIO(data), file_type="stl")


def test_one_zone_is_todays_lattice_exactly():
    geo = LatticeGeometry(radius_mm=R, alpha_deg=ALPHA, layers=4, d1_mm=1.2, d2_mm=1.8)
    today = build_lattice(geo)
    one = build_graded_lattice(GradedLattice(R, ALPHA, (4,), (1.2,), (1.8,)))
    np.testing.assert_array_equal(one.vertices, today.vertices)
    np.testing.assert_array_equal(one.faces, today.faces)
    # equal zones, and the per-layer path with one pair repeated, change nothing either
    two = build_graded_lattice(GradedLattice(R, ALPHA, (1, 3), (1.2, 1.2), (1.8, 1.8)))
    np.testing.assert_array_equal(two.vertices, today.vertices)
    layered = build_lattice(geo, layer_diameters_mm=np.tile([1.2, 1.8], (4, 1)))
    np.testing.assert_array_equal(layered.vertices, today.vertices)
    np.testing.assert_array_equal(layered.faces, today.faces)


@pytest.mark.slow
@settings(max_examples=4, deadline=None)
@given(zones=st.lists(st.tuples(st.integers(1, 3), st.sampled_from([0.8, 1.1, 1.4, 1.7, 2.0]),
                                st.sampled_from([0.8, 1.1, 1.4, 1.7, 2.0])),
                      min_size=2, max_size=3),
       end_rings=st.booleans())
def test_graded_lattice_is_one_watertight_body_after_an_stl_round_trip(zones, end_rings):
    graded = GradedLattice(R, ALPHA, tuple(z[0] for z in zones), tuple(z[1] for z in zones),
                           tuple(z[2] for z in zones))
    try:
        check_graded_printable(graded, end_rings)
    except ValueError:
        assume(False)  # a refused design (near-tangent joint) is tested on its own
    lat = build_graded_lattice(graded, end_rings=end_rings)
    assert lat.manifold.genus() == expected_genus(sum(graded.zone_layers), end_rings)
    back = round_trip(lat)
    assert back.is_watertight and back.is_volume
    results = {c.name: c.status for c in check_mesh(back, samples=500)}
    assert results["watertight"] == "pass" and results["one body"] == "pass"


def _section_areas(mesh: trimesh.Trimesh, z: float) -> dict[int, list[float]]:
    """Areas of the strand sections cut by the plane z, by side (1: x > 0, 2: x < 0)."""
    sec = mesh.section(plane_origin=[0, 0, z], plane_normal=[0, 0, 1])
    out: dict[int, list[float]] = {1: [], 2: []}
    for loop in sec.discrete:
        x, y = loop[:, 0], loop[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        out[1 if x.mean() > 0 else 2].append(area)
    return out


def test_strands_in_the_written_stl_have_each_zones_size():
    graded = GradedLattice(R, ALPHA, (3, 3), (1.6, 1.6), (1.6, 0.8))
    lat = build_graded_lattice(graded)
    back = round_trip(lat)
    h = lat.geometry.layer_spacing_mm
    # mid-gap planes, away from the joints: four separate strand sections each
    lower = _section_areas(back, 1.5 * h)
    upper = _section_areas(back, 4.5 * h)
    sin_a = math.sin(math.radians(lat.geometry.alpha_deg))
    for sec, d2 in ((lower, 1.6), (upper, 0.8)):
        assert len(sec[1]) == 2 and len(sec[2]) == 2
        # a tube of radius r crossing a plane at alpha: an ellipse of area pi r^2 / sin(alpha)
        for a in sec[2]:
            assert a == pytest.approx(math.pi * (d2 / 2) ** 2 / sin_a, rel=0.03)
        for a in sec[1]:
            assert a == pytest.approx(math.pi * 0.8**2 / sin_a, rel=0.03)


def test_a_transition_spans_less_than_one_layer():
    graded = GradedLattice(R, ALPHA, (2, 2), (2.0, 2.0), (2.0, 0.8))
    (t,) = transitions(graded)
    assert 0 < t["layers"] < 1.0 and t["z_mm"] == pytest.approx(2 * graded.geometry.
                                                               layer_spacing_mm)
    for s in lattice_strands(graded.geometry, True, graded.layer_diameters_mm()):
        u_b = 2 * QUARTER
        before, after = s.side_radii[1], s.side_radii[2]
        edge = np.array([u_b - s.taper_u - 1e-9, u_b + s.taper_u + 1e-9])
        assert s.base_radius_mm(edge) == pytest.approx([before, after], abs=1e-12)


def test_a_near_tangent_transition_is_refused():
    # at the boundary joint the bulged right-handed tube is 0.0038 mm from the left-handed
    graded = GradedLattice(R, ALPHA, (3, 3), (1.0, 0.9), (1.0, 1.2), ("base", "tip"))
    gap = joint_gaps(graded)[3]["gap_mm"]
    assert gap < JOINT_RADIUS_GAP.value
    with pytest.raises(ValueError, match=r"transition base -> tip at z .* differ in radius by "
                       r"0\.00375 mm .*under 0\.025 mm .*JOINT_RADIUS_GAP"):
        build_graded_lattice(graded)
    # a little off it, it builds
    ok = GradedLattice(R, ALPHA, (3, 3), (1.0, 0.8), (1.0, 1.2), ("base", "tip"))
    check_graded_printable(ok)


def test_unprintable_zones_are_refused_naming_the_zone():
    with pytest.raises(ValueError, match=r"tip: d2_mm must be >= 0\.6 mm"):
        build_graded_lattice(GradedLattice(R, ALPHA, (3, 3), (1.0, 1.0), (1.0, 0.5),
                                           ("base", "tip")))
    with pytest.raises(ValueError, match=r"tip: d1_mm must be <= 2\.4 mm, the printable maximum"):
        build_graded_lattice(GradedLattice(R, ALPHA, (3, 3), (1.0, 3.0), (1.0, 1.0),
                                           ("base", "tip")))
    with pytest.raises(ValueError, match=r"tip: d1_mm 1\.7 leaves a slit"):  # at 8 deg
        build_graded_lattice(GradedLattice(R, 8.0, (3, 3), (1.0, 1.7), (1.0, 1.0),
                                           ("base", "tip")))
    with pytest.raises(ValueError, match=r"zone 2: layers must be a whole number >= 1"):
        GradedLattice(R, ALPHA, (3, 0), (1.0, 1.0), (1.0, 1.0))
    with pytest.raises(ValueError, match="one entry per zone"):
        GradedLattice(R, ALPHA, (3, 3), (1.0,), (1.0, 1.0))
