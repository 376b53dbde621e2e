"""Castigliano closed form corrected for the fused joints of the printed lattice (docs/solid.md).

The plain closed form (dasper.model.stiffness) bends the whole quarter turn between joint centres.
In
the print, two strands crossing at 2 alpha share their material near the joint: a fibre of one
strand stays inside the other until it leaves the other's surface. Here that core is rigid and
the rest of the segment bends as in the closed form, with the CAD's own strand profile (the
joint bulge of the right-handed strands, dasper.model.constants.LATTICE_SHAPE). Nothing is fitted.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import LATTICE_SHAPE
from dasper.model.stiffness import energy_terms, shear_coefficient
from dasper.model.units import MM

#: Gauss-Legendre points over the free part of a segment: the integrands are trigonometric
#: polynomials times the smooth bulge profile; 48 points reproduce the plain closed form's
#: analytic integral to 1e-13 (tests/test_solid.py)
_GAUSS_POINTS = 48


def rigid_joint_half_length_mm(
    partner_d_mm: ArrayLike, alpha_deg: ArrayLike, partner_bulge: ArrayLike = 0.0
) -> NDArray:
    """Arc length from a joint centre over which a strand is held rigid by the crossing strand.

    In the tangent plane the two strands are strips crossing at theta = 2 alpha. A fibre of
    strand 1 at offset y (|y| <= r1) from its axis leaves strand 2 (half-width r2) at
    x(y) = (r2 + y cos theta) / sin theta along strand 1; averaged over the section, y drops out:

    .. math:: s_j = \\frac{r_2}{\\sin 2\\alpha}

    i.e. where strand 1's centreline leaves strand 2 (the rigid end offset of frame analysis:
    a member is rigid inside the joint up to the other member's face). r2 includes the partner's
    joint bulge when it has one.
    """
    r2 = 0.5 * np.asarray(partner_d_mm, dtype=float) * (1.0 + np.asarray(partner_bulge, float))
    return r2 / np.sin(2.0 * np.radians(np.asarray(alpha_deg, dtype=float)))


def segment_compliance_with_cores(
    d: float, R: float, alpha: float, E: float, nu: float, s_rigid: float,
    bulge: float, bulge_half: float, terms: tuple[str, ...],
) -> float:
    """Delta/P of one quarter-turn segment (SI), rigid for arc length s_rigid at both ends.

    The moment at phi is M = P R (mu + e(phi)), e = (1 - sin phi, cos phi, 0), with mu the
    loaded joint's unknown moment; energy density (|M|^2 + nu T^2) / (2 E I(s)), T = M . t;
    the joint's zero rotation makes mu minimize the energy (as in dasper.model.stiffness), now over
    the free part only and with the strand's radius profile r(s) = r (1 + b cos^2(pi s/(2 s_b))).
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    length = R * (math.pi / 2) / ca
    if 2.0 * s_rigid >= length:
        return 0.0  # the joint cores meet: no free strand left (the caller flags this)
    phi0 = s_rigid * ca / R
    x, w = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    half = 0.5 * (math.pi / 2 - 2.0 * phi0)
    phi = phi0 + half * (x + 1.0)
    w = w * half
    # arc length to the nearer joint, for the bulge window
    s = np.minimum(phi, math.pi / 2 - phi) * R / ca
    r = 0.5 * d * np.ones_like(phi)
    if bulge > 0:
        win = np.where(s < bulge_half, np.cos(0.5 * math.pi * np.minimum(s / bulge_half, 1)) ** 2,
                       0.0)
        r = r * (1.0 + bulge * win)
    I = math.pi * (2 * r) ** 4 / 64.0
    A = math.pi * r**2
    t = np.stack([-ca * np.sin(phi), ca * np.cos(phi), np.full_like(phi, sa)])  # (3, q)
    e = np.stack([1.0 - np.sin(phi), np.cos(phi), np.zeros_like(phi)])
    # weight per point of |m|^2 + nu (m.t)^2 with the 1/I(s) and ds = R dphi / cos(alpha)
    q = w * (R / ca) / (E * I)
    Q = q[None, None] * (np.eye(3)[:, :, None] + nu * t[:, None] * t[None, :])  # (3, 3, q)
    Amat = Q.sum(axis=2)
    b = np.einsum("ijq,jq->i", Q, e)
    c = float(np.einsum("iq,ijq,jq->", e, Q, e))
    delta = R**2 * (c - b @ np.linalg.solve(Amat, b))
    G = E / (2.0 * (1.0 + nu))
    ds = w * R / ca
    if "axial" in terms:
        delta += float(np.sum(ds * sa**2 / (E * A)))
    if "shear" in terms:
        delta += float(np.sum(ds * ca**2 / (shear_coefficient(nu) * G * A)))
    return float(delta)


def corrected_segment_compliance_m_per_N(
    d_mm: ArrayLike,
    radius_mm: ArrayLike,
    alpha_deg: ArrayLike,
    E_Pa: ArrayLike,
    poisson: ArrayLike,
    terms: str = "full",
    bulge: float = LATTICE_SHAPE.joint_bulge.value,
    bulge_half_length_r: float = LATTICE_SHAPE.joint_bulge_half_length.value,
) -> NDArray:
    """Delta / P of one segment (m/N) with rigid joint cores and the CAD's joint bulge.

    Same signature and meaning as dasper.model.stiffness.segment_compliance_m_per_N (K = 4 / (n c)
    for a symmetric lattice), plus the bulge the CAD gives right-handed strands at joints
    (bulge = 0 for a lattice of plain strands). A layer holds two right-handed segments
    (bulged, rigid over r / sin 2 alpha: the partner is plain) and two left-handed ones (plain,
    rigid over r (1 + bulge) / sin 2 alpha); all four share the joint displacements, so they act
    in parallel and the returned c is the one that gives the layer's stiffness, 4 / (2/c_R + 2/c_L).
    With both rigid lengths zero and no bulge this is the plain closed form exactly.

    Where the joint cores of one segment meet (2 s_j >= the quarter-turn arc length
    pi R / (2 cos alpha)) the strands no longer bend at all: the result is nan.
    """
    included = energy_terms(terms)
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                   for v in (d_mm, radius_mm, alpha_deg, E_Pa, poisson)))
    out = np.empty(arrays[0].shape)
    for idx in np.ndindex(out.shape):
        d, R, a, E, nu = (float(v[idx]) for v in arrays)
        alpha = math.radians(a)
        length = R * (math.pi / 2) / math.cos(alpha)
        s_r = float(rigid_joint_half_length_mm(d, a, 0.0))  # right-handed: partner is plain
        s_l = float(rigid_joint_half_length_mm(d, a, bulge))  # left-handed: partner bulges
        # the CAD caps the bulge window at 45 % of a quarter turn
        bh = min(bulge_half_length_r * 0.5 * d, 0.45 * length)
        if 2 * max(s_r, s_l) >= length:
            out[idx] = math.nan
            continue
        c_r = segment_compliance_with_cores(d * MM, R * MM, alpha, E, nu, s_r * MM, bulge, bh * MM,
                                      included)
        c_l = segment_compliance_with_cores(d * MM, R * MM, alpha, E, nu, s_l * MM, 0.0, bh * MM,
                                      included)
        out[idx] = 4.0 / (2.0 / c_r + 2.0 / c_l)
    return out


def corrected_lattice_stiffness_N_per_m(
    d_mm: ArrayLike,
    radius_mm: ArrayLike,
    alpha_deg: ArrayLike,
    layers: ArrayLike,
    E_Pa: float,
    poisson: float,
    q: int = 4,
) -> NDArray:
    """K = q / (n c) with the corrected segment compliance (no end collars: see docs/solid.md)."""
    c = corrected_segment_compliance_m_per_N(d_mm, radius_mm, alpha_deg, E_Pa, poisson)
    return q / (np.asarray(layers, dtype=float) * c)


def joint_cores_meet(d_mm: ArrayLike, radius_mm: ArrayLike, alpha_deg: ArrayLike,
                     bulge: float = LATTICE_SHAPE.joint_bulge.value) -> NDArray:
    """True where a segment's two rigid joint cores overlap: no beam model applies there."""
    s = rigid_joint_half_length_mm(d_mm, alpha_deg, bulge)
    length = np.asarray(radius_mm, float) * (math.pi / 2) / np.cos(np.radians(alpha_deg))
    return 2 * s >= length
