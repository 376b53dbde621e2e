"""Contact between the strands of a deformed frame: the closest distance between element
segments, and the smallest surface gap (mm) between strands that stand apart as printed, which
the frame cannot carry when they touch (it has no contact).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from dasper.model.corotational import FrameModel
from dasper.model.frame import LatticeMesh
from dasper.model.units import MM


def _segment_distances(p0: NDArray, p1: NDArray, q0: NDArray, q1: NDArray) -> NDArray:
    """Closest distance between segments p0-p1 and q0-q1 (vectorized, Ericson 5.1.9)."""
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - b * b
    s = np.where(denom > 1e-30 * a * e, np.clip((b * f - c * e) / np.where(
        denom > 0, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / e
    t_c = np.clip(t, 0.0, 1.0)
    s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a, 0.0,
                                                                             1.0), s))
    cp = p0 + d1 * s[:, None]
    cq = q0 + d2 * t_c[:, None]
    return np.linalg.norm(cp - cq, axis=1)


def contact_tracker(mesh: LatticeMesh, model: FrameModel) -> Callable[[NDArray], float]:
    """Smallest surface gap (mm) between strands that stand apart as printed.

    Which pairs count: two elements whose centrelines are, in the as-printed lattice, at
    least twice the sum of their radii apart. Pairs closer than that meet at a fused joint
    (or are neighbours along a strand) and overlap by design; a pair that was apart and comes
    within the sum of radii is a contact the frame cannot carry. The gap is the centreline
    distance minus the sum of radii; negative means touching.
    """
    el = model.elements
    ne = len(el)
    i, j = np.triu_indices(ne, k=1)
    x = model.nodes_m
    rsum = 0.5 * (model.diameter_m[i] + model.diameter_m[j])
    d0 = _segment_distances(x[el[i, 0]], x[el[i, 1]], x[el[j, 0]], x[el[j, 1]])
    keep = d0 >= 2.0 * rsum
    i, j, rsum = i[keep], j[keep], rsum[keep]

    def gap_mm(pos: NDArray) -> float:
        if len(i) == 0:
            return math.inf
        a, b = pos[el[:, 0]], pos[el[:, 1]]
        mid = 0.5 * (a + b)
        half = 0.5 * np.linalg.norm(b - a, axis=1)
        # two segments are no closer than their midpoints' distance minus both half lengths,
        # and no farther than their midpoints' distance: the smallest gap is at most `upper`,
        # so only pairs whose lower bound is below it need the exact distance
        centre = np.linalg.norm(mid[i] - mid[j], axis=1)
        lower = centre - half[i] - half[j] - rsum
        upper = np.min(centre - rsum)
        near = lower <= upper
        ii, jj = i[near], j[near]
        d = _segment_distances(a[ii], b[ii], a[jj], b[jj])
        return float(np.min(d - rsum[near]) / MM)

    return gap_mm
