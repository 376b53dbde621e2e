"""The printable quad-helix: topology, tessellation accuracy, refusals, export round trip."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dasper.cad.exchange import export_lattice, load_mesh
from dasper.cad.lattice import (
    LATTICE_SHAPE,
    LatticeBuildError,
    build_lattice,
    check_fits_actuator,
    check_printable,
    expected_genus,
    measure_deviation,
)
from dasper.cad.tessellation import (
    circle_sides,
    polygon_deviation_mm,
    straddle_scale,
    tube_tessellation,
)
from dasper.model.constants import STRANDS
from dasper.model.geometry import Actuator, LatticeGeometry

SMALL = LatticeGeometry(radius_mm=7.5, alpha_deg=15.0, layers=3, d1_mm=1.5, d2_mm=2.0)


def _roundtrip(lm, tmp_path, name="part.stl") -> trimesh.Trimesh:
    return load_mesh(export_lattice(tmp_path / name, lm))


def _genus_of(mesh: trimesh.Trimesh) -> int:
    return (2 - mesh.euler_number) // 2


@st.composite
def designs(draw):
    g = LatticeGeometry(
        radius_mm=draw(st.floats(5.0, 10.0)),
        alpha_deg=draw(st.floats(12.0, 35.0)),
        layers=draw(st.integers(1, 4)),
        d1_mm=draw(st.floats(STRANDS.min_diameter_mm.value, 2.2)),
        d2_mm=draw(st.floats(STRANDS.min_diameter_mm.value, 2.2)),
    )
    try:
        check_printable(g)
    except ValueError:
        assume(False)
    return g


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(g=designs(), rings=st.booleans())
def test_lattice_is_one_closed_body_with_the_genus_of_its_loops(g, rings, tmp_path):
    tol = 0.05
    lm = build_lattice(g, tolerance_mm=tol, end_rings=rings)
    mesh = _roundtrip(lm, tmp_path)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    assert len(mesh.split(only_watertight=False)) == 1
    assert _genus_of(mesh) == expected_genus(g.layers, rings) == lm.manifold.genus()
    dev = measure_deviation(lm, samples=5000, seed=1)
    assert dev.max_mm <= tol * (1 + 1e-6)
    # the surface lies within `tol` of the exact one on both builds, so their volumes differ
    # by at most area x (tol + tol_fine)
    fine = build_lattice(g, tolerance_mm=tol / 4, end_rings=rings)
    bound = mesh.area * (tol + tol / 4)
    assert abs(lm.volume_mm3 - fine.volume_mm3) <= bound


def test_paper_lattice_genus_matches_the_measured_count():
    # fabrication.md: 15 layers at Ris 7.5 without rings measured genus 29 (32 joints)
    g = LatticeGeometry(radius_mm=7.5, alpha_deg=15.0, layers=15, d1_mm=1.5, d2_mm=2.0)
    lm = build_lattice(g, tolerance_mm=0.1, end_rings=False)
    assert lm.manifold.genus() == 29 == expected_genus(15, False)


@pytest.mark.slow
def test_default_build_meets_the_printer_tolerance(tmp_path):
    lm = build_lattice(Actuator().lattice)
    assert lm.tolerance_mm == pytest.approx(0.025)
    dev = measure_deviation(lm, samples=20_000)
    assert dev.max_mm <= lm.tolerance_mm
    assert dev.max_with_creases_mm <= 2 * lm.tolerance_mm
    mesh = _roundtrip(lm, tmp_path)
    assert mesh.is_volume and _genus_of(mesh) == 2 * 16 - 1 + 4


@pytest.mark.slow
def test_deviation_and_triangles_follow_the_tolerance():
    devs, tris = [], []
    for tol in (0.05, 0.0125, 0.003125):
        lm = build_lattice(SMALL, tolerance_mm=tol)
        dev = measure_deviation(lm, samples=5000)
        assert dev.max_mm <= tol
        devs.append(dev.max_mm)
        tris.append(lm.triangles)
    assert devs[0] > devs[1] > devs[2]
    # both facet counts go as tol^-1/2, so triangles go as 1/tol: x4 per step, within rounding
    assert 2.5 < tris[1] / tris[0] < 6 and 2.5 < tris[2] / tris[1] < 6


def test_swapping_sides_is_a_half_turn():
    # rotating by pi about z maps side 1 onto side 2 and keeps handedness
    a = build_lattice(SMALL, tolerance_mm=0.05)
    b = build_lattice(LatticeGeometry(7.5, 15.0, 3, 2.0, 1.5), tolerance_mm=0.05)
    # polygons start at different angles on the two builds, so only the facets differ: far
    # less than the tolerance bound area x 2 tol
    bound = a.to_trimesh().area * 2 * 0.05
    assert abs(a.volume_mm3 - b.volume_mm3) < 1e-2 * bound


def test_frame_is_rotation_minimizing():
    lm = build_lattice(SMALL, tolerance_mm=0.1, end_rings=False)
    for s in lm.strands:
        u = np.linspace(0, 2, 2001)
        T, U, V = s.frame(u)
        # the frame turns only about the binormal-normal plane: dU has no V component
        dU = np.diff(U, axis=0)
        twist = np.einsum("ij,ij->i", dU, V[:-1]) / np.diff(u)
        bend = np.linalg.norm(dU, axis=1) / np.diff(u)
        assert np.max(np.abs(twist)) < 1e-2 * np.max(bend)
        assert np.allclose(np.einsum("ij,ij->i", T, U), 0, atol=1e-12)


def test_sides_get_their_diameters_and_boundary_joints_taper():
    lm = build_lattice(SMALL, tolerance_mm=0.1)
    s = next(x for x in lm.strands if x.chi < 0)  # no bulge: plain radius profile
    mid = (np.arange(SMALL.layers) + 0.5) * math.pi / 2
    phi = s.phase + s.chi * mid
    expect = np.where(np.cos(phi) > 0, SMALL.d1_mm / 2, SMALL.d2_mm / 2)
    assert np.allclose(s.radius_mm(mid), expect)
    u = np.linspace(0.3, 2.5, 5000)
    r = s.radius_mm(u)
    assert np.max(np.abs(np.diff(r))) < 5e-3  # continuous: no step at the boundary joint
    assert r.min() >= SMALL.d1_mm / 2 - 1e-12 and r.max() <= SMALL.d2_mm / 2 + 1e-12


def test_end_rings_are_documented_size_and_flat_base():
    lm = build_lattice(SMALL, tolerance_mm=0.05)
    dmax = max(SMALL.d1_mm, SMALL.d2_mm)
    ring = lm.rings[0]
    assert ring.outer_radius_mm - ring.inner_radius_mm == pytest.approx(
        LATTICE_SHAPE.end_ring_width.value * dmax)
    assert ring.height_mm == pytest.approx(LATTICE_SHAPE.end_ring_height.value * dmax)
    z0, z1 = lm.z_range_mm
    assert z0 == pytest.approx(-ring.height_mm / 2, abs=1e-6)
    assert z1 == pytest.approx(SMALL.length_mm + ring.height_mm / 2, abs=1e-6)



@pytest.mark.parametrize("g", [
    LatticeGeometry(5.0, 15.0, 3, 1.66, 1.66),  # Table II's thickest: collar cut to 1.23 mm
    LatticeGeometry(10.0, 10.0, 2, 2.0, 2.0),
    SMALL,  # full-height collar
])
def test_part_ends_on_the_whole_collar_face(g):
    """The end joints of a dense lattice reach past a shortened collar; they are cut flush, so
    the part stands, seats and is clamped on the collar's full annulus, not on strand tips
    (before the cut the solid FE bench clamped a few tip nodes: a singular stiffness)."""
    lm = build_lattice(g, tolerance_mm=0.05)
    lo, hi = lm.rings[0], lm.rings[1]
    z0, z1 = lm.z_range_mm
    assert z0 == pytest.approx(lo.z_min_mm, abs=1e-9)
    assert z1 == pytest.approx(hi.z_max_mm, abs=1e-9)
    mesh = lm.to_trimesh()
    # the collar is a revolved polygon of ring_sides sides, its radii scaled to straddle
    n, k = lm.ring_sides, straddle_scale(lm.ring_sides)
    annulus = 0.5 * n * math.sin(2 * math.pi / n) * k**2 * (
        lo.outer_radius_mm**2 - lo.inner_radius_mm**2)
    for z, sign in ((z0, -1.0), (z1, 1.0)):
        on_face = (np.abs(mesh.triangles[:, :, 2] - z).max(axis=1) < 1e-9) & (
            mesh.face_normals[:, 2] * sign > 0.99)
        assert mesh.area_faces[on_face].sum() == pytest.approx(annulus, rel=1e-9)

def test_collars_enclose_the_tessellated_end_joints():
    """The collar is the part's face in the mold seat: no strand pokes through it. At tol 0.1
    with 14 sides an edge midpoint of the outer face sat 0.097 mm inside radius 7.7, and an end
    joint (reach 7.614 mm) came 0.008 mm through it (d 1, R 7, alpha 12, L 30); the mold's
    "collar seat gap roof_outer" then read 0.140 mm for its 0.15 mm clearance."""
    from dasper.cad import kernel

    act = Actuator(d1_mm=1.0, d2_mm=1.0, Ris_mm=7.0, alpha_deg=12.0, L_mm=30.0)
    lm = build_lattice(act.lattice, 0.1, actuator=act)
    k = straddle_scale(lm.ring_sides)
    for ring in lm.rings:
        cs = kernel.rectangle(k * (ring.outer_radius_mm - ring.inner_radius_mm), ring.height_mm)
        collar = kernel.revolve(cs.translate((k * ring.inner_radius_mm, ring.z_min_mm)),
                                lm.ring_sides)
        band = kernel.cube((40.0, 40.0, ring.height_mm)).translate(
            (-20.0, -20.0, ring.z_min_mm))
        # within the collar's height all material is the collar's (round-off ~1e-12 mm3)
        assert ((lm.manifold ^ band) - collar).volume() < 1e-9 * collar.volume()


@pytest.mark.parametrize(
    ("kwargs", "param"),
    [
        ({"d1_mm": 0.5}, "d1_mm"),
        ({"d2_mm": 2.3, "radius_mm": 5.0}, "d2_mm"),
        ({"layers": 60}, "layers"),
        ({"radius_mm": 80.0, "d1_mm": 2.0}, "radius_mm"),
    ],
)
def test_unprintable_geometry_is_refused_naming_the_parameter(kwargs, param):
    base = {"radius_mm": 7.5, "alpha_deg": 15.0, "layers": 3, "d1_mm": 1.5, "d2_mm": 2.0}
    base.update(kwargs)
    with pytest.raises(ValueError, match=f"^{param}"):
        build_lattice(LatticeGeometry(**base), tolerance_mm=0.1)


def test_lattice_that_hits_the_tube_or_breaks_out_is_refused():
    g = LatticeGeometry(radius_mm=5.0, alpha_deg=15.0, layers=3, d1_mm=2.0, d2_mm=2.0)
    act = Actuator(Ris_mm=5.0, tis_mm=0.4, ri_mm=4.5, ro_mm=10.0)
    with pytest.raises(ValueError, match="center tube"):
        check_fits_actuator(g, act)
    g2 = LatticeGeometry(radius_mm=7.5, alpha_deg=15.0, layers=3, d1_mm=2.0, d2_mm=2.0)
    thin = Actuator(ro_mm=9.0)
    with pytest.raises(ValueError, match="break through"):
        check_fits_actuator(g2, thin)
    check_fits_actuator(Actuator().lattice, Actuator())  # the paper's DAS-PER A fits


def test_tessellation_counts_are_minimal():
    from dasper.cad.tessellation import CIRCUMFERENTIAL_SHARE, ring_step_deviation_mm

    r, tol = 1.0, 0.0125
    n = circle_sides(r, tol)
    assert polygon_deviation_mm(r, n) <= tol < polygon_deviation_mm(r, n - 1)
    tt = tube_tessellation(7.5, 15.0, 1.0, 0.025)
    assert tt.predicted_deviation_mm <= 0.025
    # minimal: one side fewer breaks the circumferential share, a 5 % longer ring step the rest
    tc = CIRCUMFERENTIAL_SHARE * 0.025
    assert polygon_deviation_mm(1.0, tt.sides) <= tc < polygon_deviation_mm(1.0, tt.sides - 1)
    rest = 0.025 - polygon_deviation_mm(1.0, tt.sides)
    assert ring_step_deviation_mm(7.5, 15.0, 1.0, 1.05 * tt.dphi, 0.0) > rest
    # a coarser tolerance gets fewer sides and longer steps
    coarser = tube_tessellation(7.5, 15.0, 1.0, 0.1)
    assert coarser.sides < tt.sides and coarser.dphi > tt.dphi
    assert tt.predicted_deviation_mm < coarser.predicted_deviation_mm <= 0.1
    with pytest.raises(ValueError, match="tolerance_mm"):
        tube_tessellation(7.5, 15.0, 1.0, -1.0)


def test_3mf_carries_millimetres_and_the_design(tmp_path):
    lm = build_lattice(SMALL, tolerance_mm=0.1)
    path = export_lattice(tmp_path / "part.3mf", lm)
    model = zipfile.ZipFile(path).read("3D/3dmodel.model").decode()
    assert 'unit="millimeter"' in model
    assert '<metadata name="dasper:d2_mm">2</metadata>' in model
    mesh = load_mesh(path)
    assert mesh.is_volume and mesh.volume == pytest.approx(lm.volume_mm3, rel=1e-5)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_export_refuses_unknown_suffix(tmp_path):
    lm = build_lattice(SMALL, tolerance_mm=0.1)
    with pytest.raises(ValueError, match=r"stl or \.3mf"):
        export_lattice(tmp_path / "part.obj", lm)
    assert list(tmp_path.iterdir()) == []


def test_vertices_that_coincide_in_float32_are_merged_within_the_limit(tmp_path):
    """d1 1.25 / d2 1.75 on 4 layers: the union leaves two vertices 1.4e-7 mm apart, one
    float32 position. The build collapses that edge (dasper.cad.lattice.FLOAT32_MERGE_MM) and the
    written STL reads back watertight, with as many distinct vertices as the mesh has."""
    geometry = LatticeGeometry(layers=4, d1_mm=1.25, d2_mm=1.75)
    lat = build_lattice(geometry)
    v32 = lat.vertices.astype(np.float32)
    assert len(np.unique(v32, axis=0)) == len(v32)
    assert lat.manifold.genus() == expected_genus(4, True)
    path = tmp_path / "x.stl"
    export_lattice(path, lat)
    back = trimesh.load(str(path), force="mesh")
    assert back.is_watertight and len(back.vertices) == len(lat.vertices)


def test_a_merge_that_cannot_separate_the_vertices_is_refused(monkeypatch):
    """If collapsing the short edge does not help, the build still refuses the lattice
    (LatticeBuildError, exit 3) rather than write an STL that would not be manifold."""
    import manifold3d

    monkeypatch.setattr(manifold3d.Manifold, "simplify", lambda self, tol=0: self)
    with pytest.raises(LatticeBuildError, match="coincide in float32"):
        build_lattice(LatticeGeometry(layers=4, d1_mm=1.25, d2_mm=1.75))
