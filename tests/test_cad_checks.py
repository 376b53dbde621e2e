"""Printability checks on good meshes and on broken ones made here."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest
import trimesh

from dasper.cad import kernel
from dasper.cad.checks import MESH_CHECKS, check_mesh, worst_status
from dasper.cad.exchange import export_lattice, export_mesh, load_mesh
from dasper.cad.lattice import build_lattice
from dasper.cad.mesh_queries import first_hits
from dasper.cad.tessellation import circle_sides, straddle_scale
from dasper.model.constants import FORM3, PRINT_CHECKS
from dasper.model.geometry import LatticeGeometry

SMALL = LatticeGeometry(radius_mm=7.5, alpha_deg=15.0, layers=2, d1_mm=1.5, d2_mm=2.0)


def _by_name(results):
    return {r.name: r for r in results}


def _from_manifold(m: manifold3d.Manifold) -> trimesh.Trimesh:
    mesh = m.to_mesh64()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3],
                           np.asarray(mesh.tri_verts), process=False)


def _box(size=(10.0, 10.0, 10.0), at=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    return _from_manifold(manifold3d.Manifold.cube(size).translate(at))


def test_good_box_passes_everything():
    res = check_mesh(_box())
    assert worst_status(res) == "pass", [r for r in res if r.status != "pass"]
    r = _by_name(res)
    assert r["resin volume"].value == pytest.approx(1.0)  # 1000 mm3 = 1 mL
    # walls thicker than the ray cap read as the cap ("at least")
    assert r["wall thickness"].value == PRINT_CHECKS.thickness_ray_cap_mm.value


def test_lattice_read_back_has_no_failures(tmp_path):
    lm = build_lattice(SMALL, tolerance_mm=0.05)
    res = _by_name(check_mesh(load_mesh(export_lattice(tmp_path / "l.stl", lm))))
    assert all(r.status != "fail" for r in res.values())
    assert res["stands upright"].status == "pass"
    assert res["wall thickness"].value == pytest.approx(SMALL.d1_mm, rel=0.05)
    assert res["cups"].value == 0.0
    # the closed collar holds liquid when it seals on the platform
    assert res["cups on the platform"].status == "warn"


def test_hole_fails_watertight():
    box = _box()
    holed = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    r = _by_name(check_mesh(holed))
    assert r["watertight"].status == "fail" and r["watertight"].value == 3
    assert r["cups"].status == "fail"  # cannot be evaluated on an open mesh


def test_flipped_faces_fail_winding():
    box = _box()
    faces = box.faces.copy()
    faces[:2] = faces[:2, ::-1]
    r = _by_name(check_mesh(trimesh.Trimesh(box.vertices, faces, process=False)))
    assert r["consistent winding"].status == "fail" and r["consistent winding"].value > 0
    assert r["watertight"].status == "pass"


def test_two_bodies_fail():
    a, b = _box(), _box(at=(20.0, 0.0, 0.0))
    both = trimesh.util.concatenate([a, b])
    r = _by_name(check_mesh(both))
    assert r["one body"].status == "fail" and r["one body"].value == 2


def test_thin_wall_fails():
    plate = _box(size=(10.0, 10.0, 0.2))
    r = _by_name(check_mesh(plate))
    assert r["wall thickness"].status == "fail"
    assert r["wall thickness"].value == pytest.approx(0.2, rel=1e-6)
    assert r["wall thickness"].limit == FORM3.supported_wall_mm.value


def test_cup_fails_with_its_volume():
    pocket = 6.0
    cup = manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (pocket, pocket, 8.0)).translate((2, 2, 4))
    res = check_mesh(_from_manifold(cup), voxel_pitch_mm=0.25)
    r = _by_name(res)
    assert r["cups"].status == "fail"
    # voxel counting error: at most one cell layer over the pocket's wetted surface
    expect = pocket * pocket * 6.0
    assert abs(r["cups"].value - expect) <= 0.25 * (pocket * pocket + 4 * pocket * 6.0)
    assert worst_status(res) == "fail"


def test_upside_down_cup_only_holds_on_the_platform():
    bell = manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (6.0, 6.0, 6.0)).translate((2, 2, -1))
    r = _by_name(check_mesh(_from_manifold(bell), voxel_pitch_mm=0.25))
    assert r["cups"].value == 0.0
    assert r["cups on the platform"].status == "warn"
    assert r["cups on the platform"].value > 0.5 * 6 * 6 * 5


def test_closed_cavity_is_trapped_volume():
    hollow = manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (4.0, 4.0, 4.0)).translate((3, 3, 3))
    r = _by_name(check_mesh(_from_manifold(hollow), voxel_pitch_mm=0.25))
    assert r["one body"].status == "pass"
    assert r["cups"].status == "fail"
    assert abs(r["cups"].value - 64.0) <= 0.25 * 6 * 16


def test_part_that_cannot_stand_warns():
    # a post with a long arm at its top: the centre of mass is far outside the post's foot
    post = manifold3d.Manifold.cube((2, 2, 10))
    arm = manifold3d.Manifold.cube((20, 2, 2)).translate((0, 0, 10))
    r = _by_name(check_mesh(_from_manifold(post + arm)))
    assert r["stands upright"].status == "warn" and r["stands upright"].value < 0


def test_lattice_without_rings_has_feathered_ends():
    # cutting 15 deg strands flat leaves knife edges: the wall check must see them
    lm = build_lattice(SMALL, tolerance_mm=0.1, end_rings=False)
    r = _by_name(check_mesh(lm.to_trimesh()))
    assert r["wall thickness"].status == "fail"


def test_too_tall_fails_build_volume():
    r = _by_name(check_mesh(_box(size=(FORM3.build_x_mm.value + 5, 5.0, 5.0))))
    assert r["build volume"].status == "warn"  # fits only stood up
    r = _by_name(check_mesh(_box(size=(150.0, 150.0, 190.0))))
    assert r["build volume"].status == "fail"


def test_ray_thickness_error_on_a_known_strand():
    # a straight strand faceted as the lattice facets it (straddled polygon, half the tolerance)
    for d in (0.6, 1.0, 2.0):
        n = circle_sides(d / 2, 0.0125)
        rod = kernel.cylinder(10.0, d / 2 * straddle_scale(n), segments=n)
        mesh = _from_manifold(rod)
        res = _by_name(check_mesh(mesh, samples=2000))
        # the facet normal ray misses the axis by up to half a facet: chord >= d cos(pi/N)
        assert d * np.cos(np.pi / n) * 0.99 <= res["wall thickness"].value <= d * straddle_scale(n)


def test_first_hits_matches_brute_force():
    rng = np.random.default_rng(3)
    mesh = trimesh.creation.icosphere(3, radius=2.0)
    o = rng.uniform(-1.0, 1.0, size=(200, 3))
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    got = first_hits(mesh.triangles, o, d, 10.0)
    # from inside a sphere of radius 2 the exit distance solves |o + t d| = 2
    b = np.einsum("ij,ij->i", o, d)
    exact = -b + np.sqrt(b * b - (np.einsum("ij,ij->i", o, o) - 4.0))
    assert np.all(got <= exact + 1e-9) and np.all(got >= exact - 0.05)


def test_unknown_material_is_refused():
    with pytest.raises(ValueError, match="material"):
        check_mesh(_box(), material="nope")


def test_limits_come_with_sources(tmp_path):
    path = export_mesh(tmp_path / "b.stl", _box().vertices, _box().faces)
    for r in check_mesh(load_mesh(path)):
        assert r.source
    assert PRINT_CHECKS.max_cup_volume_mm3.source


def test_slit_check_warns_on_dense_lattices_and_refusal_only_when_strands_merge():
    from dasper.cad.checks import slit_check
    from dasper.cad.lattice import check_printable
    from dasper.model.geometry import LatticeGeometry

    # the paper's 1.66 mm Table II sample: slit 0.386 mm, printable but below the 0.5 mm rule
    dense = LatticeGeometry(5.0, 15.0, 10, 1.66, 1.66)
    check_printable(dense)
    result = slit_check(dense)
    assert result.status == "warn" and result.value == pytest.approx(0.386, abs=1e-3)
    assert slit_check(LatticeGeometry(5.0, 15.0, 10, 1.11, 1.11)).status == "pass"
    with pytest.raises(ValueError, match=r"d1_mm 2 leaves a slit .* or the strands merge"):
        check_printable(LatticeGeometry(5.0, 15.0, 10, 2.0, 2.0))


# --- every registered check has a mesh that must trip it and one that must not


def _inside_out() -> trimesh.Trimesh:
    b = _box()
    return trimesh.Trimesh(b.vertices, b.faces[:, ::-1], process=False)


def _sliver() -> trimesh.Trimesh:
    """The box with one face split at a point 1e-12 mm off its edge: still closed, but one of
    the three new triangles has an area ~1e-11 mm2, below the degenerate limit."""
    b = _box()
    v, f = b.vertices.copy(), b.faces.copy()
    a, bb, c = f[0]
    p = 0.5 * (v[a] + v[bb])
    inward = (v[c] - p) / np.linalg.norm(v[c] - p)
    v = np.vstack((v, p + 1e-12 * inward))
    k = len(v) - 1
    f = np.vstack(([[a, bb, k], [bb, c, k], [c, a, k]], f[1:]))
    return trimesh.Trimesh(v, f, process=False)


def _overlapping_boxes(depth_mm: float) -> trimesh.Trimesh:
    """Two boxes in one file, the second reaching `depth_mm` into the first through x = 10."""
    a = _box()
    b = _box(at=(10.0 - depth_mm, 2.0, 2.0), size=(10.0, 6.0, 6.0))
    return trimesh.util.concatenate([a, b])


def _shelf() -> trimesh.Trimesh:
    """A post with a flat shelf at mid-height: 16 mm2 of level, down-facing surface."""
    post = manifold3d.Manifold.cube((4, 4, 10))
    shelf = manifold3d.Manifold.cube((4, 4, 1)).translate((4, 0, 5))
    return _from_manifold(post + shelf)


def _too_long() -> trimesh.Trimesh:
    return _box(size=(FORM3.build_x_mm.value + 11.0, 5.0, 5.0))  # 156 mm along x


def _cup() -> trimesh.Trimesh:
    return _from_manifold(manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (6.0, 6.0, 8.0)).translate((2, 2, 4)))


def _bell() -> trimesh.Trimesh:
    return _from_manifold(manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (6.0, 6.0, 6.0)).translate((2, 2, -1)))


def _t_post() -> trimesh.Trimesh:
    return _from_manifold(manifold3d.Manifold.cube((2, 2, 10))
                          + manifold3d.Manifold.cube((20, 2, 2)).translate((0, 0, 10)))


def _holed() -> trimesh.Trimesh:
    b = _box()
    return trimesh.Trimesh(b.vertices, b.faces[1:], process=False)


def _flipped_two() -> trimesh.Trimesh:
    b = _box()
    f = b.faces.copy()
    f[:2] = f[:2, ::-1]
    return trimesh.Trimesh(b.vertices, f, process=False)


# check name -> (mesh that must trip it, the status it must get), in the registry's names
TRIPS = {
    "watertight": (_holed, "fail"),
    "consistent winding": (_flipped_two, "fail"),
    "one body": (lambda: trimesh.util.concatenate([_box(), _box(at=(20.0, 0.0, 0.0))]), "fail"),
    "positive volume": (_inside_out, "fail"),
    "degenerate faces": (_sliver, "warn"),
    "self-intersection": (lambda: _overlapping_boxes(3.0), "fail"),
    "build volume": (_too_long, "warn"),
    "wall thickness": (lambda: _box(size=(10.0, 10.0, 0.2)), "fail"),
    "stands upright": (_t_post, "warn"),
    "overhangs": (_shelf, "warn"),
    "cups": (_cup, "fail"),
    "resin volume": (_inside_out, "fail"),
}
# rows a check returns besides its own name, with their tripping mesh
EXTRA_ROWS = {"cups on the platform": (_bell, "warn")}


def test_every_registered_check_has_a_tripping_mesh():
    assert set(TRIPS) == set(MESH_CHECKS)


@pytest.mark.parametrize("name", sorted({*TRIPS, *EXTRA_ROWS}))
def test_each_check_trips_on_its_bad_mesh_and_not_on_a_good_one(name):
    make, status = {**TRIPS, **EXTRA_ROWS}[name]
    only = (name,) if name in MESH_CHECKS else ("cups",)
    bad = _by_name(check_mesh(make(), only=only, voxel_pitch_mm=0.25))[name]
    assert bad.status == status, bad
    good = _by_name(check_mesh(_box(), only=only, voxel_pitch_mm=0.25))[name]
    assert good.status == "pass", good


def test_degenerate_face_count_and_overhang_area_are_measured():
    r = _by_name(check_mesh(_sliver(), only=("degenerate faces", "watertight")))
    assert r["watertight"].status == "pass"  # the sliver keeps the box closed
    assert r["degenerate faces"].value == 1
    r = _by_name(check_mesh(_shelf(), only=("overhangs",)))
    assert r["overhangs"].value == pytest.approx(16.0)  # the shelf's underside, 4 x 4 mm
    r = _by_name(check_mesh(_box(size=(10.0, 10.0, 0.5)), only=("wall thickness",)))
    assert r["wall thickness"].status == "warn"  # printable when supported, not unsupported


def test_self_intersection_depth_is_measured_against_the_printer_resolution():
    deep = _by_name(check_mesh(_overlapping_boxes(3.0), only=("self-intersection",)))
    row = deep["self-intersection"]
    assert row.status == "fail" and row.limit == FORM3.xy_resolution_mm.value
    # each crossing pair's depth is how far the shallower triangle reaches behind the other;
    # the boxes overlap by 3 mm, so no pair reaches deeper
    assert FORM3.xy_resolution_mm.value < row.value <= 3.0 + 1e-9
    # 0.05 mm, twice the resolution: fails (the limit is the resolution, not a multiple)
    mid = _by_name(check_mesh(_overlapping_boxes(0.05), only=("self-intersection",)))
    assert mid["self-intersection"].status == "fail"
    assert mid["self-intersection"].value == pytest.approx(0.05, rel=1e-6)
    # a float32-sized crossing (1e-6 mm) is below what the printer resolves: passes, counted
    shallow = _by_name(check_mesh(_overlapping_boxes(1e-6), only=("self-intersection",)))
    assert shallow["self-intersection"].status == "pass"
    assert 0 < shallow["self-intersection"].value <= 1e-5
    assert not shallow["self-intersection"].detail.startswith("0 faces")
    # boxes that only touch (shared plane, no crossing) do not intersect
    touching = _by_name(check_mesh(_overlapping_boxes(0.0), only=("self-intersection",)))
    assert touching["self-intersection"].value == 0.0


def test_self_intersections_on_the_lattice_are_float32_rounding():
    from dasper.cad.mesh_queries import self_intersections

    lm = build_lattice(SMALL, tolerance_mm=0.05)
    _n, depth = self_intersections(lm.to_trimesh())
    assert depth < 1e-4 * FORM3.xy_resolution_mm.value


def test_build_volume_row_names_the_binding_axis():
    r = _by_name(check_mesh(_too_long(), only=("build volume",)))["build volume"]
    assert r.status == "warn" and r.axis == "x"
    assert r.value == pytest.approx(FORM3.build_x_mm.value + 11.0)
    assert r.limit == FORM3.build_x_mm.value
    assert "fits turned" in r.detail
    r = _by_name(check_mesh(_box(size=(100.0, 100.0, 200.0)), only=("build volume",)))[
        "build volume"]
    assert r.status == "fail" and r.axis == "z"  # no turn puts 200 mm under 185
    assert (r.value, r.limit) == (pytest.approx(200.0), FORM3.build_z_mm.value)
    r = _by_name(check_mesh(_box(size=(10.0, 20.0, 100.0)), only=("build volume",)))[
        "build volume"]
    assert r.status == "pass" and r.axis == "z" and r.limit == FORM3.build_z_mm.value


def test_every_row_states_value_limit_unit_and_source():
    from dasper.cad.checks import CheckResult, Status

    for r in check_mesh(_box()):
        assert isinstance(r, CheckResult) and isinstance(r.status, Status)
        assert r.unit and r.source
        d = r.to_dict()
        # report.json keys: the first six are stable since issue 4, detail and axis added
        assert list(d)[:6] == ["name", "status", "value", "limit", "unit", "source"]
        assert d["status"] in ("pass", "warn", "fail") and type(d["status"]) is str
    with pytest.raises(ValueError, match="status must be pass, warn or fail"):
        CheckResult("x", "ok", 1.0, 1.0, "mm", "s")


def test_first_hits_cell_size_does_not_change_the_hits():
    rng = np.random.default_rng(5)
    lm = build_lattice(SMALL, tolerance_mm=0.05)
    mesh = lm.to_trimesh()
    pick = rng.choice(len(mesh.faces), 500)
    pts = mesh.triangles[pick].mean(axis=1)
    d = -mesh.face_normals[pick]
    ref = first_hits(mesh.triangles, pts, d, 6.0, cell_mm=2.0)
    for cell in (None, 0.1, 0.5):
        assert np.array_equal(first_hits(mesh.triangles, pts, d, 6.0, cell_mm=cell), ref)
