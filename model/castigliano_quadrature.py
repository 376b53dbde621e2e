"""Castigliano by quadrature: an independent numerical route to the closed form in
model/stiffness.py, and the same segment under other boundary conditions (docs/model.md uses
them to explain the difference from the paper's Table II).

The segment's end loads at the loaded joint B are the generalized forces
(Fz = P, Fx, Fy, Mx, My, Mz). Each of them is either a redundant (its conjugate displacement at B
is zero: Castigliano's dU/dX = 0 eliminates it) or zero (that displacement is free). The
section resultants follow from statics of the part between the section and B, the energy
density is written term by term (M1, M2 on the normal and binormal, T on the tangent, N on the
tangent, shear V on normal and binormal), and the 6 x 6 energy matrix is built by Gauss-Legendre
quadrature along the helix.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial.legendre import leggauss

from dasper.model.stiffness import shear_coefficient
from dasper.model.units import MM

#: redundant sets: which end loads at B are reactions of a fixed displacement
BOUNDARY_CONDITIONS: dict[str, tuple[int, ...]] = {
    # index into (Fz, Fx, Fy, Mx, My, Mz); Fz = P is always the applied load
    "guided": (3, 4, 5),  # rotations fixed, x and y free: the joint inside the lattice (ours)
    "clamped": (1, 2, 3, 4, 5),  # rotations and x, y fixed
    "pinned-guided": (),  # rotations free, x and y free
    "pinned": (1, 2),  # rotations free, x and y fixed
}


def segment_compliance_quadrature_m_per_N(
    d_mm: float,
    radius_mm: float,
    alpha_deg: float,
    E_Pa: float,
    poisson: float,
    boundary: str = "guided",
    terms: tuple[str, ...] = ("bending", "torsion", "axial", "shear"),
    span_rad: float = math.pi / 2,
    nodes: int = 64,
) -> float:
    """Delta / P (m/N) of one helical segment of plan angle `span_rad`, clamped at phi = 0."""
    if boundary not in BOUNDARY_CONDITIONS:
        raise ValueError(f"boundary must be one of {sorted(BOUNDARY_CONDITIONS)} "
                         f"(got {boundary!r})")
    x, w = leggauss(nodes)
    phi = (x + 1) * span_rad / 2
    w = w * span_rad / 2
    a = math.radians(alpha_deg)
    d, R = d_mm * MM, radius_mm * MM
    I = math.pi * d**4 / 64
    A = math.pi * d**2 / 4
    G = E_Pa / (2 * (1 + poisson))
    J = 2 * I
    kappa = float(shear_coefficient(poisson))
    zero = 0 * phi
    c = R * math.tan(a)
    tangent = np.stack([-np.sin(phi) * math.cos(a), np.cos(phi) * math.cos(a),
                        zero + math.sin(a)], 1)
    normal = np.stack([-np.cos(phi), -np.sin(phi), zero], 1)
    binormal = np.cross(tangent, normal)
    centre = np.stack([R * np.cos(phi), R * np.sin(phi), c * phi], 1)
    end = np.array([R * math.cos(span_rad), R * math.sin(span_rad), c * span_rad])
    arm = end - centre
    force = np.zeros((nodes, 3, 6))
    moment = np.zeros((nodes, 3, 6))
    for j, unit in enumerate(np.eye(3)[[2, 0, 1]]):  # Fz, Fx, Fy
        force[:, :, j] = unit
        moment[:, :, j] = np.cross(arm, unit)
    moment[:, :, 3:] = np.eye(3)

    def on(axis: np.ndarray, field: np.ndarray) -> np.ndarray:
        return np.einsum("ni,nij->nj", axis, field)

    def energy(component: np.ndarray, rigidity: float) -> np.ndarray:
        return np.einsum("n,nj,nk->jk", w, component, component) / rigidity

    H = np.zeros((6, 6))
    if "bending" in terms:
        H += energy(on(normal, moment), E_Pa * I) + energy(on(binormal, moment), E_Pa * I)
    if "torsion" in terms:
        H += energy(on(tangent, moment), G * J)
    if "axial" in terms:
        H += energy(on(tangent, force), E_Pa * A)
    if "shear" in terms:
        H += energy(on(normal, force), kappa * G * A) + energy(on(binormal, force), kappa * G * A)
    H *= R / math.cos(a)  # ds / dphi
    red = list(BOUNDARY_CONDITIONS[boundary])
    if not red:
        return float(H[0, 0])
    return float(H[0, 0] - H[0, red] @ np.linalg.solve(H[np.ix_(red, red)], H[red, 0]))
