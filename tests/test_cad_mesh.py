"""dasper.cad.mesh.TriangleMesh, the checks' own mesh (issue 12: no trimesh import on the design
path), against trimesh: the same quantities, the same check results, on good and bad meshes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from dasper.cad.checks import check_mesh
from dasper.cad.exchange import export_lattice, load_mesh, read_surface
from dasper.cad.lattice import build_lattice
from dasper.cad.mesh import TriangleMesh
from dasper.cad.mesh_queries import convex_hull_2d
from dasper.model.geometry import LatticeGeometry
from tests.test_cad_checks import EXTRA_ROWS, TRIPS, _box


def _ours(m: trimesh.Trimesh) -> TriangleMesh:
    return TriangleMesh(m.vertices, m.faces)


def _rows(results):
    return [(r.name, r.status, r.value, r.limit, r.detail) for r in results]


@pytest.fixture(scope="module")
def lattice_file(tmp_path_factory):
    geo = LatticeGeometry(radius_mm=5.0, alpha_deg=15.0, layers=4, d1_mm=1.0, d2_mm=1.5)
    lm = build_lattice(geo, 0.1)
    return export_lattice(tmp_path_factory.mktemp("m") / "l.stl", lm)


def test_the_quantities_are_trimeshs(lattice_file):
    theirs, ours = load_mesh(lattice_file), read_surface(lattice_file)
    assert np.array_equal(ours.face_normals, theirs.face_normals)
    assert np.allclose(ours.vertex_normals, theirs.vertex_normals, atol=1e-9)
    assert np.array_equal(ours.center_mass, theirs.center_mass)
    assert ours.volume == theirs.volume
    assert np.allclose(ours.centroid, theirs.centroid, rtol=0, atol=1e-12)
    assert np.array_equal(ours.bounds, theirs.bounds)
    assert np.array_equal(np.sort(np.sort(ours.face_adjacency, axis=1), axis=0),
                          np.sort(np.sort(theirs.face_adjacency, axis=1), axis=0))
    assert len(ours.edges_unique) == len(theirs.edges_unique)
    assert (ours.is_watertight, ours.is_winding_consistent, ours.is_volume, ours.body_count) \
        == (theirs.is_watertight, theirs.is_winding_consistent, theirs.is_volume,
            theirs.body_count)


def test_every_check_gives_the_same_row_on_either_mesh(lattice_file):
    assert _rows(check_mesh(read_surface(lattice_file))) == _rows(
        check_mesh(load_mesh(lattice_file)))


@pytest.mark.parametrize("name", sorted({*TRIPS, *EXTRA_ROWS}))
def test_each_tripping_mesh_trips_ours_as_it_trips_trimesh(name):
    make, status = {**TRIPS, **EXTRA_ROWS}[name]
    mesh = make()
    ours = {r.name: r for r in check_mesh(_ours(mesh), voxel_pitch_mm=0.25)}
    theirs = {r.name: r for r in check_mesh(mesh, voxel_pitch_mm=0.25)}
    assert ours[name].status == status
    assert _rows(ours.values()) == _rows(theirs.values())


def test_open_flipped_and_two_body_meshes_are_told_apart():
    box = _box()
    holed = TriangleMesh(box.vertices, box.faces[1:])
    assert not holed.is_watertight and not holed.is_volume
    flipped = box.faces.copy()
    flipped[0] = flipped[0, ::-1]
    assert not TriangleMesh(box.vertices, flipped).is_winding_consistent
    two = trimesh.util.concatenate([box, _box(at=(20.0, 0.0, 0.0))])
    assert TriangleMesh(two.vertices, two.faces).body_count == 2 == two.body_count
    inside_out = TriangleMesh(box.vertices, box.faces[:, ::-1])
    assert inside_out.volume == pytest.approx(-1000.0) and not inside_out.is_volume


def test_the_hull_of_a_square_with_inner_and_edge_points():
    pts = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1], [1, 0], [0.5, 1.5]], dtype=float)
    hull = convex_hull_2d(pts)
    assert {tuple(p) for p in hull} == {(0, 0), (2, 0), (2, 2), (0, 2)}  # no edge midpoint
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(4.0)  # ccw
    assert len(convex_hull_2d(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))) < 3
