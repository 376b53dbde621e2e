"""The solid kernel (cad/kernel.py) builds the same bodies on every manifold3d major that
pyproject.toml allows, and the FE surface split (cad/refine.py) is conforming and flat."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper.cad import kernel
from dasper.cad.refine import split_edges_to_length
from dasper.cad.tessellation import straddle_scale


@pytest.mark.parametrize("segments", [6, 7, 16, 33])
def test_cylinder_has_exactly_the_segments_asked_for(segments):
    # the straddled radius (dasper.cad.tessellation) is exact only for this count of sides
    c = kernel.cylinder(2.0, 1.0, segments=segments)
    assert c.num_vert() == 2 * segments
    area = 0.5 * segments * math.sin(2 * math.pi / segments)  # regular polygon, r 1
    assert c.volume() == pytest.approx(2.0 * area, rel=1e-12)
    cone = kernel.cylinder(1.0, 1.0, 0.5, segments)
    assert cone.volume() == pytest.approx(area * (1 + 0.5 + 0.25) / 3, rel=1e-12)


def test_revolve_has_the_segments_and_straddles_the_radius():
    n = 24
    k = straddle_scale(n)
    ring = kernel.revolve(kernel.rectangle(k * 1.0, 3.0).translate((k * 2.0, 0.0)), n)
    v, f = kernel.arrays(ring)
    r = np.hypot(v[:, 0], v[:, 1])
    assert sorted(set(np.round(r / k, 9))) == [2.0, 3.0]
    assert len(v) == 4 * n and f.dtype == np.int64 and ring.genus() == 1


def test_a_mesh_that_is_not_a_manifold_is_refused_by_the_kernel():
    v, f = kernel.arrays(kernel.cube((1.0, 1.0, 1.0)))
    assert kernel.is_valid(kernel.from_arrays(v, f))
    with pytest.raises(kernel.KernelError, match="2-manifold"):
        kernel.from_arrays(v, f[:-1])  # one face missing: an open surface


def test_a_read_only_array_makes_a_body():
    """manifold3d 3.x refuses a read-only array (another body's arrays are views): the kernel
    copies, so arrays from anywhere make a body."""
    v, f = kernel.arrays(kernel.cube((1.0, 1.0, 1.0)))
    v, f = v.copy(), f.copy()
    v.flags.writeable = f.flags.writeable = False
    assert kernel.is_valid(kernel.from_arrays(v, f))


def test_union_of_overlapping_boxes():
    a = kernel.cube((2.0, 1.0, 1.0))
    b = kernel.cube((2.0, 1.0, 1.0)).translate((1.0, 0.0, 0.0))
    assert kernel.union([a, b]).volume() == pytest.approx(3.0, rel=1e-12)


def test_version_names_the_libraries_a_bug_report_needs():
    from dasper.cli import main

    res = CliRunner().invoke(main, ["--version"])
    assert res.exit_code == 0
    line = res.output.strip()
    assert line.startswith("dasper ") and "\n" not in line
    for pkg in ("manifold3d", "trimesh", "numpy", "scipy"):
        assert f"{pkg} " in line and f"{pkg} not installed" not in line
    assert f"manifold3d {kernel.MANIFOLD3D_VERSION}" in line


def _check_split(v, f, h):
    v2, f2 = split_edges_to_length(v, f, h)
    before = trimesh.Trimesh(v, f, process=False)
    after = trimesh.Trimesh(v2, f2, process=False)
    edges = np.linalg.norm(v2[f2[:, [1, 2, 0]]] - v2[f2], axis=2)
    assert edges.max() <= h
    assert after.is_watertight and after.is_winding_consistent  # conforming: no T-junction
    assert after.volume == pytest.approx(before.volume, rel=1e-12)  # flat splits only
    assert after.area == pytest.approx(before.area, rel=1e-12)
    return v2, f2


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(st.floats(0.05, 3.0), st.floats(0.3, 5.0), st.integers(6, 40))
def test_split_is_conforming_flat_and_short(h, length, sides):
    v, f = kernel.arrays(kernel.cylinder(length, 0.7, 0.4, sides))
    _check_split(v, f, h)


def test_split_leaves_a_fine_surface_alone_and_trips_on_a_long_edge():
    v, f = kernel.arrays(kernel.cube((1.0, 1.0, 1.0)))
    v2, f2 = split_edges_to_length(v, f, 2.0)  # every edge <= sqrt(2)
    assert np.array_equal(v2, v) and np.array_equal(f2, f)
    v3, _ = _check_split(v, f, 0.3)
    assert len(v3) > len(v)
    with pytest.raises(ValueError, match="max_edge_mm must be > 0"):
        split_edges_to_length(v, f, 0.0)


def test_the_split_check_trips_on_a_t_junction():
    # the property above must catch a non-conforming split: halve one face's edge only
    v, f = kernel.arrays(kernel.cube((1.0, 1.0, 1.0)))
    a, b, c = f[0]
    m = len(v)
    bad_v = np.vstack([v, 0.5 * (v[a] + v[b])])
    bad_f = np.vstack([f[1:], [[a, m, c], [m, b, c]]])
    assert not trimesh.Trimesh(bad_v, bad_f, process=False).is_watertight
