"""Castigliano axial stiffness of the quad-helix lattice, closed form, vectorized (docs/model.md).

One quarter-turn segment on radius R at strand angle alpha, grounded (clamped) at one joint and
guided at the other: the loaded joint carries the axial force P, may translate freely in x and
y, and may not rotate. docs/model.md derives why a joint inside the lattice behaves so (the
lattice's mirror and two-fold symmetries) and why the segment then carries no net force in x, y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import DEFAULT_RESIN, RESINS, Material, by_name
from dasper.model.geometry import layer_spacing_mm, printable_diameter_range_mm
from dasper.model.units import MM

#: energy terms the closed form can include; "full" is the default
TERMS = {
    "full": ("bending", "torsion", "axial", "shear"),
    "bending-torsion": ("bending", "torsion"),  # the paper's list (its eq. 1)
}


def energy_terms(terms: str) -> tuple[str, ...]:
    """The energy terms a `terms` name stands for (TERMS); a ValueError for any other name."""
    return by_name(TERMS, terms, "terms")


def shear_coefficient(poisson: ArrayLike) -> NDArray:
    """Timoshenko shear coefficient of a solid circular section (Cowper 1966).

    .. math:: \\kappa = 6 (1 + \\nu) / (7 + 6 \\nu)
    """
    nu = np.asarray(poisson, dtype=float)
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def _bending_torsion_factor(alpha_rad: NDArray, poisson: NDArray) -> NDArray:
    """Dimensionless f with Delta_bt = f P R^3 / (E I cos alpha), the redundant moments eliminated.

    The moment along the segment is M(phi) = P R (mu + e_phi(phi)) with mu the unknown constant
    (the loaded joint's moment reaction, shifted). With I1 = I2 = I and G J = E I / (1 + nu) the
    bending plus torsion energy is (|M|^2 + nu T^2) / (2 E I) per length. Integrating over
    phi in [0, pi/2] gives a quadratic in (u, mu_z), u = mu_y - mu_x (mu_x + mu_y drops out):
    f = a u^2 + 2 b u mu_z + c mu_z^2 + 2 e u + 2 g mu_z + k, minimized (zero joint rotation).
    """
    ca, sa, nu = np.cos(alpha_rad), np.sin(alpha_rad), poisson
    pi = math.pi
    a = pi / 4 + nu * ca**2 * (pi / 8 + 0.25)
    b = nu * ca * sa
    c = pi / 2 + nu * (pi / 2) * sa**2
    e = 1.0 + nu * ca**2
    g = nu * (pi / 2) * sa * ca
    k = pi / 2 + nu * (pi / 2) * ca**2
    return k - (c * e**2 - 2 * b * e * g + a * g**2) / (a * c - b**2)


def segment_compliance_parts_m_per_N(
    d_mm: ArrayLike,
    radius_mm: ArrayLike,
    alpha_deg: ArrayLike,
    E_Pa: ArrayLike,
    poisson: ArrayLike,
) -> dict[str, NDArray]:
    """Axial compliance of one segment, split by energy term.

    Parameters
    ----------
    d_mm : (...) float, mm        strand diameter
    radius_mm : (...) float, mm   lattice radius R
    alpha_deg : (...) float, deg  strand angle to the horizontal
    E_Pa, poisson : (...) float   resin modulus and Poisson ratio

    Returns
    -------
    dict with keys "bending_torsion", "axial", "shear", each (...) float, m/N.
    """
    d = np.asarray(d_mm, dtype=float) * MM
    R = np.asarray(radius_mm, dtype=float) * MM
    alpha = np.radians(np.asarray(alpha_deg, dtype=float))
    E = np.asarray(E_Pa, dtype=float)
    nu = np.asarray(poisson, dtype=float)
    I = math.pi * d**4 / 64.0
    A = math.pi * d**2 / 4.0
    G = E / (2.0 * (1.0 + nu))
    ca, sa = np.cos(alpha), np.sin(alpha)
    length = R * (math.pi / 2) / ca  # arc length of the quarter turn
    # The net force on the segment is P z_hat: axial part P sin(alpha), shear part P cos(alpha).
    return {
        "bending_torsion": _bending_torsion_factor(alpha, nu) * R**3 / (E * I * ca),
        "axial": length * sa**2 / (E * A),
        "shear": length * ca**2 / (shear_coefficient(nu) * G * A),
    }


def segment_compliance_m_per_N(
    d_mm: ArrayLike,
    radius_mm: ArrayLike,
    alpha_deg: ArrayLike,
    E_Pa: ArrayLike,
    poisson: ArrayLike,
    terms: str = "full",
) -> NDArray:
    """Delta / P of one segment (m/N), the sum of the energy terms named by `terms`."""
    included = energy_terms(terms)
    parts = segment_compliance_parts_m_per_N(d_mm, radius_mm, alpha_deg, E_Pa, poisson)
    total = parts["bending_torsion"]
    if "axial" in included:
        total = total + parts["axial"]
    if "shear" in included:
        total = total + parts["shear"]
    return total


def lattice_stiffness_N_per_m(
    d_mm: ArrayLike,
    radius_mm: ArrayLike,
    alpha_deg: ArrayLike,
    layers: ArrayLike,
    material: Material | str = DEFAULT_RESIN,
    q: int = 4,
    terms: str = "full",
) -> NDArray:
    """Axial stiffness K = q P / (n Delta) (paper eq. 10-12).

    q = 4 for the whole symmetric lattice (four segments share each layer's load), q = 2 for one
    half of an asymmetric one; the n segments in series add their deflections.
    """
    mat = resolve_material(material)
    c = segment_compliance_m_per_N(d_mm, radius_mm, alpha_deg, mat.E_Pa, mat.poisson, terms)
    return q / (np.asarray(layers, dtype=float) * c)


def resolve_material(material: Material | str) -> Material:
    """`material` itself, or the resin of dasper.model.constants.RESINS it names."""
    return material if isinstance(material, Material) else by_name(RESINS, material, "material")


@dataclass(frozen=True)
class LatticeStiffness:
    """Stiffness of a (possibly asymmetric) lattice: the whole, and each half."""

    d1_mm: float
    d2_mm: float
    stiffness_N_per_m: float
    half_stiffness_N_per_m: tuple[float, float]


def lattice_stiffness(
    d1_mm: float,
    d2_mm: float,
    radius_mm: float,
    alpha_deg: float,
    layers: int,
    material: Material | str = DEFAULT_RESIN,
    terms: str = "full",
) -> LatticeStiffness:
    """Each half as q = 2; the whole is their sum (for d1 = d2 this equals q = 4)."""
    k1, k2 = (
        float(lattice_stiffness_N_per_m(d, radius_mm, alpha_deg, layers, material, 2, terms))
        for d in (d1_mm, d2_mm)
    )
    return LatticeStiffness(d1_mm, d2_mm, k1 + k2, (k1, k2))


class UnreachableTarget(ValueError):
    """A design target that no printable geometry reaches."""


def diameter_for_stiffness_mm(
    stiffness_N_per_m: ArrayLike,
    radius_mm: float,
    alpha_deg: float,
    layers: int,
    material: Material | str = DEFAULT_RESIN,
    q: int = 4,
    terms: str = "full",
    d_min_mm: float | None = None,
    d_max_mm: float | None = None,
    rtol: float = 1e-12,
) -> NDArray:
    """Inverse of `lattice_stiffness_N_per_m` in d: the strand diameter giving the target.

    q = 4: the symmetric diameter for a whole-lattice target; q = 2: the diameter of one half for
    a half-stiffness target. K(d) is strictly increasing (every compliance term falls with d),
    so Newton on log K against log d from the pure-bending guess d ~ K^(1/4) converges in a few
    steps; a target outside K(d_min)..K(d_max) raises UnreachableTarget naming the range.
    The default range is `printable_diameter_range_mm(R, alpha)`: the resin's limits and the
    diameter at which adjacent layers merge.
    """
    lo, hi = printable_diameter_range_mm(radius_mm, alpha_deg)
    d_min_mm = lo if d_min_mm is None else d_min_mm
    d_max_mm = hi if d_max_mm is None else d_max_mm
    if not d_max_mm > d_min_mm:
        raise UnreachableTarget(
            f"no printable strand diameter at R {radius_mm:g} mm, alpha {alpha_deg:g} deg: "
            f"layers {layer_spacing_mm(radius_mm, alpha_deg):.3g} mm apart merge above "
            f"d {d_max_mm:.3g} mm, below the {d_min_mm:g} mm minimum strand"
        )
    target = np.asarray(stiffness_N_per_m, dtype=float)
    if not np.all(np.isfinite(target)) or np.any(target <= 0):
        bad = target[~(np.isfinite(target) & (target > 0))].ravel()[0]
        raise ValueError(f"stiffness must be a finite number > 0 N/m (got {bad:g})")

    def k_of(d: NDArray) -> NDArray:
        return lattice_stiffness_N_per_m(d, radius_mm, alpha_deg, layers, material, q, terms)

    k_lo, k_hi = float(k_of(np.array(d_min_mm))), float(k_of(np.array(d_max_mm)))
    outside = (target < k_lo * (1 - 1e-12)) | (target > k_hi * (1 + 1e-12))
    if np.any(outside):
        bad = float(target[outside].ravel()[0])
        what = "stiffness" if q == 4 else "half stiffness"
        raise UnreachableTarget(
            f"{what} {bad:g} N/m is out of reach: printable diameters "
            f"{d_min_mm:.3g}..{d_max_mm:.3g} mm reach {k_lo:.4g}..{k_hi:.4g} N/m at "
            f"R {radius_mm:g} mm, alpha {alpha_deg:g} deg, n {layers}"
        )
    log_d = np.full(target.shape, math.log(0.5 * (d_min_mm + d_max_mm)))
    for _ in range(60):
        d = np.exp(log_d)
        k = k_of(d)
        # d(log K)/d(log d) by a central difference: the exponent is between 2 and 4.
        eps = 1e-6
        slope = (np.log(k_of(d * math.exp(eps))) - np.log(k_of(d * math.exp(-eps)))) / (2 * eps)
        step = (np.log(target) - np.log(k)) / slope
        log_d = np.clip(log_d + step, math.log(d_min_mm) - 0.1, math.log(d_max_mm) + 0.1)
        if np.all(np.abs(step) < rtol):
            break
    d = np.exp(log_d)
    residual = np.abs(k_of(d) / target - 1.0)
    if np.any(residual > 1e-9):
        raise ArithmeticError(
            f"inverse stiffness solve did not converge (relative residual {residual.max():.2e})"
        )
    return d
