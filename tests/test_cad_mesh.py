"""The printability checks run on trimesh.Trimesh: the readers hand them the mesh as a printer
reads it (exactly equal positions merged, nothing else merged, dropped or reordered), the rows
follow trimesh's own quantities, the mold's topology predicates tell bad meshes apart on every
supported trimesh, and importing the checks leaves trimesh unloaded until a mesh is made."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from dasper.cad.checks import check_mesh
from dasper.cad.exchange import (
    as_trimesh,
    export_lattice,
    merge_exact,
    read_mesh,
    read_surface,
    stl_round_trip_surface,
)
from dasper.cad.lattice import build_lattice
from dasper.cad.mesh_queries import convex_hull_2d
from dasper.model.constants import FORM3, PRINT_CHECKS
from dasper.model.geometry import LatticeGeometry
from tests.test_cad_checks import _box

ROOT = Path(__file__).resolve().parents[1]


def _by_name(results):
    return {r.name: r for r in results}


@pytest.fixture(scope="module")
def lattice_file(tmp_path_factory):
    geo = LatticeGeometry(radius_mm=5.0, alpha_deg=15.0, layers=4, d1_mm=1.0, d2_mm=1.5)
    lm = build_lattice(geo, 0.1)
    return export_lattice(tmp_path_factory.mktemp("m") / "l.stl", lm)


def test_the_reader_keeps_the_mesh_as_read(lattice_file):
    mesh = read_surface(lattice_file)
    vertices, faces = read_mesh(lattice_file)
    assert isinstance(mesh, trimesh.Trimesh)
    assert np.array_equal(mesh.vertices, vertices) and np.array_equal(mesh.faces, faces)


def test_unmerged_corners_stay_unmerged():
    # a box as a triangle soup: trimesh's default processing would merge its corners into a
    # closed box; the checks must see the open soup a slicer would see without the merge
    soup = _box().triangles.reshape(-1, 3)
    faces = np.arange(len(soup)).reshape(-1, 3)
    as_read = as_trimesh(soup, faces)
    assert len(as_read.vertices) == len(soup) and np.array_equal(as_read.faces, faces)
    assert _by_name(check_mesh(as_read, only=("watertight",)))["watertight"].status == "fail"
    merged = as_trimesh(*merge_exact(soup[faces]))
    assert _by_name(check_mesh(merged, only=("watertight",)))["watertight"].status == "pass"


def test_the_rows_follow_trimeshs_quantities(lattice_file):
    mesh = read_surface(lattice_file)
    r = _by_name(check_mesh(mesh))
    assert r["build volume"].value in [float(e) for e in mesh.extents]
    assert r["positive volume"].value == pytest.approx(mesh.volume, rel=1e-9)
    # the down-facing area by trimesh's face normals and areas, the flat base left out
    z = mesh.vertices[:, 2]
    fn = mesh.face_normals
    base = (fn[:, 2] < -0.999) & np.all(
        z[mesh.faces] <= z.min() + PRINT_CHECKS.base_tolerance_mm.value, axis=1)
    down = fn[:, 2] < -math.cos(math.radians(FORM3.overhang_min_angle_deg.value))
    assert r["overhangs"].value == pytest.approx(float(mesh.area_faces[down & ~base].sum()),
                                                 rel=1e-9)


def test_standing_reads_trimeshs_centre_of_mass():
    box = _box()  # 10 mm, corner at the origin
    assert _by_name(check_mesh(box, only=("stands upright",)))["stands upright"].value \
        == pytest.approx(5.0)
    box.center_mass = [100.0, 5.0, 5.0]  # as if weighted far beyond its +x face
    row = _by_name(check_mesh(box, only=("stands upright",)))["stands upright"]
    assert row.status == "warn" and row.value == pytest.approx(-90.0)


def test_open_flipped_and_two_body_meshes_are_told_apart():
    # the predicates the mold's STL round trip reads (molds/checks.py)
    box = _box()
    good = stl_round_trip_surface(box.vertices, box.faces)
    assert (good.is_watertight, good.is_volume, good.body_count) == (True, True, 1)
    holed = as_trimesh(box.vertices, box.faces[1:])
    assert not holed.is_watertight and not holed.is_volume
    flipped = box.faces.copy()
    flipped[0] = flipped[0, ::-1]
    assert not as_trimesh(box.vertices, flipped).is_winding_consistent
    two = trimesh.util.concatenate([box, _box(at=(20.0, 0.0, 0.0))])
    assert as_trimesh(two.vertices, two.faces).body_count == 2
    inside_out = as_trimesh(box.vertices, box.faces[:, ::-1])
    assert inside_out.volume == pytest.approx(-1000.0) and not inside_out.is_volume


@pytest.mark.slow
def test_importing_the_checks_loads_no_trimesh():
    # trimesh costs ~0.4 s to import: the checks' modules take it only where a mesh is made
    code = ("import sys\n"
            "import dasper.cad.checks, dasper.cad.exchange, dasper.molds.checks\n"
            "print('trimesh' in sys.modules)\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    assert res.stdout.split() == ["False"]


def test_the_hull_of_a_square_with_inner_and_edge_points():
    pts = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1], [1, 0], [0.5, 1.5]], dtype=float)
    hull = convex_hull_2d(pts)
    assert {tuple(p) for p in hull} == {(0, 0), (2, 0), (2, 2), (0, 2)}  # no edge midpoint
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(4.0)  # ccw
    assert len(convex_hull_2d(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))) < 3
