"""The solid kernel: every call into manifold3d that constructs a body or reads one back.

manifold3d's constructors change between major releases (4.0 renamed `circular_segments` to
`quality` and made invalid input raise `ManifoldError` where 3.x set a status), while the
methods on a body (translate, rotate, the boolean operators, decompose, genus, trim_by_plane)
have stayed put. So the constructors, the union, the status check and the mesh read-back live
here and nowhere else: the next rename is a change to this file. The supported majors are the
ones pyproject.toml declares; tests/test_kernel.py pins what each wrapper builds.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib.metadata import version as _dist_version
from typing import TypeAlias

import manifold3d
import numpy as np

Manifold: TypeAlias = manifold3d.Manifold
CrossSection: TypeAlias = manifold3d.CrossSection

#: the installed manifold3d, as pip names it (report.json and `dasper --version` carry it)
MANIFOLD3D_VERSION = _dist_version("manifold3d")

# the keyword that sets a circle's segment count: `circular_segments` up to 3.x, `quality` from
# 4.0 (an int there is the same count of segments). Read off the signature line of the
# docstring (nanobind functions have no inspect.signature), not the version number, so a
# release that keeps either name keeps working.
def _segments_keyword() -> str:
    signature = (Manifold.cylinder.__doc__ or "").strip().split("\n", 1)[0]
    if "quality" in signature:
        return "quality"
    if "circular_segments" in signature:
        return "circular_segments"
    raise ImportError(f"manifold3d {MANIFOLD3D_VERSION}: cylinder() takes neither `quality` nor "
                      f"`circular_segments` ({signature!r}); dasper supports the majors "
                      "its pyproject.toml declares")


_SEGMENTS_KW = _segments_keyword()

# 4.0 raises on a constructor given a mesh that is not an oriented 2-manifold; 3.x returns a
# body whose status() says so
_KernelError: type[Exception] = getattr(manifold3d, "ManifoldError", RuntimeError)


class KernelError(ValueError):
    """A body the kernel could not build, or one left in an error state by an operation."""


def cylinder(height_mm: float, radius_low_mm: float, radius_high_mm: float = -1.0,
             segments: int = 0, center: bool = False) -> Manifold:
    """A z-axis cylinder (a frustum with two radii) with exactly `segments` sides.

    `segments` 0 leaves the count to manifold3d's default quality; a positive count is always
    passed through, since the straddled radii (dasper.cad.tessellation.straddle_scale) assume it.
    """
    kw = {_SEGMENTS_KW: int(segments)} if segments > 0 else {}
    return Manifold.cylinder(height_mm, radius_low_mm, radius_high_mm, center=center, **kw)


def revolve(section: CrossSection, segments: int) -> Manifold:
    """A cross-section in the (x, z) half plane revolved a full turn, with `segments` sides."""
    return Manifold.revolve(section, **{_SEGMENTS_KW: int(segments)})


def rectangle(width_mm: float, height_mm: float) -> CrossSection:
    """An axis-aligned rectangle with a corner at the origin."""
    return CrossSection.square((width_mm, height_mm))


def cube(size_mm: tuple[float, float, float]) -> Manifold:
    """An axis-aligned box with a corner at the origin."""
    return Manifold.cube(size_mm)


def union(parts: Sequence[Manifold]) -> Manifold:
    """The boolean union of all parts in one batch (faster than pairwise `+`)."""
    return Manifold.batch_boolean(list(parts), manifold3d.OpType.Add)


def from_arrays(verts_mm: np.ndarray, faces: np.ndarray) -> Manifold:
    """A body from vertices (n, 3) float mm and faces (m, 3) int; KernelError if it is not an
    oriented 2-manifold (raised by 4.x, a status in 3.x: both end here)."""
    # own, writable copies: manifold3d 3.1 refuses a read-only array (as the views of another
    # body's arrays are), whatever its dtype and order
    mesh = manifold3d.Mesh64(np.array(verts_mm, dtype=np.float64, order="C"),
                             np.array(faces, dtype=np.uint64, order="C"))
    try:
        body = Manifold(mesh)
    except _KernelError as exc:
        raise KernelError(f"not an oriented 2-manifold: {exc}") from None
    if not is_valid(body):
        raise KernelError(f"not an oriented 2-manifold: {body.status()}")
    return body


def simplified(body: Manifold, tolerance_mm: float) -> Manifold:
    """The body with edges shorter than the tolerance collapsed where that moves no surface by
    more than it (manifold's simplify, 3.2 and later), on the body as one original mesh (so the
    seams between a union's inputs may collapse too)."""
    return body.as_original().simplify(tolerance_mm)


def is_valid(body: Manifold) -> bool:
    """Whether the body (a lazy result included) evaluated without an error."""
    return bool(body.status() == manifold3d.Error.NoError)


def status_text(body: Manifold) -> str:
    """The body's error status as text, for a message."""
    return str(body.status())


def arrays(body: Manifold) -> tuple[np.ndarray, np.ndarray]:
    """The body's vertices (n, 3) float64 mm and faces (m, 3) int64, outward-wound."""
    mesh = body.to_mesh64()
    return (np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3],
            np.asarray(mesh.tri_verts, dtype=np.int64))
