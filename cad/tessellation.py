"""Segment counts from a chordal tolerance in mm: how finely to facet a circle and how often to
place a ring along a helix so the mesh stays within the tolerance of the exact surface.

Both errors are *straddled*: polygon vertices sit slightly outside the exact circle and ring
centres slightly outside the exact helix, so the mesh deviates by +-e instead of 0..-2e. For the
same tolerance this needs sqrt(2) fewer segments in each direction (half the triangles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dasper.model.constants import DEFAULT_TOLERANCE_MM

# Share of the tolerance given to the circumferential facets; the rest goes to the ring spacing.
# Both errors fall as 1/count^2 and the triangle count is their product, so an equal split
# minimizes triangles for a given total (Lagrange: a/N^2 = b/M^2 at the optimum).
CIRCUMFERENTIAL_SHARE = 0.5

MIN_SIDES = 6  # below this a "tube" is a prism whose cross-section no longer reads as round
MAX_SEGMENTS = 100_000  # guard against a tolerance that would exhaust memory


def _check_tolerance(tolerance_mm: float) -> float:
    t = float(tolerance_mm)
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"tolerance_mm must be > 0 (got {tolerance_mm!r})")
    return t


def straddle_scale(sides: int) -> float:
    """Vertex radius / exact radius that balances a regular polygon about its circle.

    Vertices at k r and edge midpoints at k r cos(pi/N) deviate equally when
    k = 2 / (1 + cos(pi/N)).
    """
    return 2.0 / (1.0 + math.cos(math.pi / sides))


def polygon_deviation_mm(radius_mm: float, sides: int) -> float:
    """Largest distance between a straddled N-gon and its circle of radius r.

    .. math:: e = r (1 - \\cos(\\pi/N)) / (1 + \\cos(\\pi/N)) = r \\tan^2(\\pi / 2N)
    """
    return radius_mm * math.tan(math.pi / (2 * sides)) ** 2


def circle_sides(radius_mm: float, tolerance_mm: float) -> int:
    """Fewest sides of a straddled polygon within `tolerance_mm` of a circle of `radius_mm`."""
    t = _check_tolerance(tolerance_mm)
    if not radius_mm > 0:
        raise ValueError(f"radius_mm must be > 0 (got {radius_mm!r})")
    n = math.ceil(math.pi / (2.0 * math.atan(math.sqrt(t / radius_mm))) - 1e-9)
    n = max(MIN_SIDES, n)
    if n > MAX_SEGMENTS:
        raise ValueError(f"tolerance_mm {t:g} needs {n} sides on r {radius_mm:g} mm: too fine")
    return n


def helix_sag_mm(helix_radius_mm: float, dphi: float) -> float:
    """Radial sag of a helix chord spanning plan angle `dphi`: R (1 - cos(dphi/2))."""
    return helix_radius_mm * (1.0 - math.cos(0.5 * dphi))


def ring_step_deviation_mm(
    helix_radius_mm: float,
    alpha_deg: float,
    tube_radius_mm: float,
    dphi: float,
    radius_curvature_per_mm: float = 0.0,
) -> float:
    """Largest deviation the ring spacing adds on a tube of radius r around a helix.

    The outer fibre of the tube is a helix of radius R + r whose chords sag by
    (R + r)(1 - cos(dphi/2)); the ring centres are lifted outward by half the centreline sag,
    which takes R/2 (1 - cos(dphi/2)) off. A varying tube radius r(s) adds its own chord sag
    |r''| ds^2 / 8 along the arc length step ds = R dphi / cos(alpha).
    """
    ds = helix_radius_mm * dphi / math.cos(math.radians(alpha_deg))
    lift = 0.5 * helix_sag_mm(helix_radius_mm, dphi)
    outer = helix_sag_mm(helix_radius_mm + tube_radius_mm, dphi) - lift
    return outer + abs(radius_curvature_per_mm) * ds * ds / 8.0


def helix_step(
    helix_radius_mm: float,
    alpha_deg: float,
    tube_radius_mm: float,
    tolerance_mm: float,
    radius_curvature_per_mm: float = 0.0,
) -> float:
    """Largest plan-angle step (rad) whose ring-spacing deviation stays within `tolerance_mm`.

    Solved by bisection on the monotone `ring_step_deviation_mm`.
    """
    t = _check_tolerance(tolerance_mm)

    def dev(dphi: float) -> float:
        return ring_step_deviation_mm(
            helix_radius_mm, alpha_deg, tube_radius_mm, dphi, radius_curvature_per_mm
        )

    lo, hi = 0.0, math.pi / 2
    if dev(hi) <= t:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if dev(mid) <= t:
            lo = mid
        else:
            hi = mid
    if lo <= 0:
        raise ValueError(f"tolerance_mm {t:g} is too fine to place rings along the helix")
    return lo


@dataclass(frozen=True)
class TubeTessellation:
    """Facets of one swept tube: `sides` around, a ring every `dphi` rad of plan angle.

    `vertex_scale` multiplies the exact radius at the ring vertices; `centre_lift_mm` moves the
    ring centres radially outward from the helix (both straddle the error about zero).
    `predicted_deviation_mm` is the sum of the two error bounds, <= the tolerance.
    """

    sides: int
    dphi: float
    vertex_scale: float
    centre_lift_mm: float
    predicted_deviation_mm: float


def tube_tessellation(
    helix_radius_mm: float,
    alpha_deg: float,
    max_tube_radius_mm: float,
    tolerance_mm: float = DEFAULT_TOLERANCE_MM,
    radius_curvature_per_mm: float = 0.0,
    span_rad: float | None = None,
) -> TubeTessellation:
    """Minimum facets meeting `tolerance_mm` for a tube swept along a helix.

    Parameters
    ----------
    helix_radius_mm : float, mm
        Radius R of the centreline helix.
    alpha_deg : float, deg
        Helix angle to the horizontal.
    max_tube_radius_mm : float, mm
        Largest tube radius along the sweep (facets are sized for it).
    tolerance_mm : float, mm
        Chordal tolerance of the whole mesh.
    radius_curvature_per_mm : float, 1/mm
        Largest |d^2 r / ds^2| of the tube radius (tapers, bulges).
    span_rad : float, rad, optional
        Plan angle the tube spans: the step is shrunk so a whole number of steps fits.
    """
    t = _check_tolerance(tolerance_mm)
    tc = CIRCUMFERENTIAL_SHARE * t
    sides = circle_sides(max_tube_radius_mm, tc)
    ec = polygon_deviation_mm(max_tube_radius_mm, sides)
    # what the facets leave of the tolerance goes to the ring spacing
    dphi = helix_step(helix_radius_mm, alpha_deg, max_tube_radius_mm, t - ec,
                      radius_curvature_per_mm)
    if span_rad is not None:
        steps = max(1, math.ceil(span_rad / dphi - 1e-9))
        if steps > MAX_SEGMENTS:
            raise ValueError(f"tolerance_mm {t:g} needs {steps} rings: too fine")
        dphi = span_rad / steps
    ea = ring_step_deviation_mm(helix_radius_mm, alpha_deg, max_tube_radius_mm, dphi,
                                radius_curvature_per_mm)
    return TubeTessellation(
        sides=sides,
        dphi=dphi,
        vertex_scale=straddle_scale(sides),
        centre_lift_mm=0.5 * helix_sag_mm(helix_radius_mm, dphi),
        predicted_deviation_mm=ec + ea,
    )


def revolve_sides(max_radius_mm: float, tolerance_mm: float = DEFAULT_TOLERANCE_MM) -> int:
    """Sides of a straddled revolved profile (the end rings) within `tolerance_mm`."""
    return circle_sides(max_radius_mm, tolerance_mm)
