"""Geometric primitives of the mold: z-axis cylinders, frustums, annuli and boxes (mm)
whose polygons straddle the exact surface (dasper.cad.tessellation), so every circle is within the
chordal tolerance."""

from __future__ import annotations

import math
from typing import TypeAlias

from dasper.cad import kernel
from dasper.cad.tessellation import circle_sides, straddle_scale

M: TypeAlias = kernel.Manifold


def sides_for(radius_mm: float, tolerance_mm: float) -> int:
    """Sides of a circle within `tolerance_mm`, rounded up to a multiple of 4 so the split
    plane x = 0 and the plane y = 0 run through vertices."""
    n = circle_sides(radius_mm, tolerance_mm)
    return 4 * math.ceil(n / 4)


def cylinder(r: float, z0: float, z1: float, sides: int, r_top: float | None = None) -> M:
    """A z-axis cylinder (or frustum) from z0 to z1 whose polygons straddle the exact radius."""
    k = straddle_scale(sides)
    rt = r if r_top is None else r_top
    return kernel.cylinder(z1 - z0, k * r, k * rt, sides).translate((0, 0, z0))


def annulus(r_in: float, r_out: float, z0: float, z1: float, sides: int) -> M:
    k = straddle_scale(sides)
    cs = kernel.rectangle(k * (r_out - r_in), z1 - z0).translate((k * r_in, z0))
    return kernel.revolve(cs, sides)


def box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> M:
    return kernel.cube((x1 - x0, y1 - y0, z1 - z0)).translate((x0, y0, z0))
