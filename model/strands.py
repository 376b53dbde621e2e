"""The pressure as a load on the lattice's strands: hoop equilibrium gives every strand a tension,
the tension stretches it, and the helix turns that stretch into axial extension or radial growth.

This is the mechanism of fiber-reinforced actuators (Bishop-Moehle and Krishnan's FREE
kinematics; Polygerinos et al., IEEE T-RO 2015; Connolly, Walsh and Bertoldi, PNAS 2017), here
with strands that are stiff beams, not inextensible fibres. docs/model.md (sec. 8) derives it.
Units inside: mm, N, MPa (N/mm^2); pressure in at the interface as kPa gauge.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import Limit
from dasper.model.units import KPA_TO_MPA

#: the paper's assumption 1 ("radial strain small") as a checked output: a state whose strands
#: would grow the radius by more than this on either side is reported with a warning.
MAX_RADIAL_STRAIN = Limit(
    0.05, "-", "[choice] 5 % of the lattice radius (0.38 mm at Ris 7.5 mm): the paper saw "
    "'little to no observable ballooning' (Sec. V) and assumes the radial strain small (A1)"
)

#: Past this radial strain a state is invalid, not merely cautioned: the model is far outside
#: what it describes. It holds the silicone and the cavity at their reference radius (A1) while
#: the strands say the lattice's radius has grown by r; the terms it leaves out grow with r. At
#: r = sqrt(2) - 1 the section the pressure acts on has doubled its area, so the cap force the
#: model leaves out on that side, ((1 + r)^2 - 1) of the one it keeps, equals it; and the hoop
#: load on the grown cavity (at least 1 + r times p ri) stretches the strands by as much again,
#: from the model's ~0.41 to ~0.59, the Formlabs Flexible Resin's 60 % elongation at break.
#: docs/model.md sec. 8 ("Assumption 1 as a checked output") argues it.
INVALID_RADIAL_STRAIN = Limit(
    math.sqrt(2.0) - 1.0, "-", "[choice] sqrt(2) - 1 = 0.414: the lattice's section has "
    "doubled its area (the cap force the model leaves out equals the one it keeps) and the "
    "hoop load on the grown cavity would stretch the strands to the Flexible Resin's 60 % "
    "elongation at break"
)


def strand_angle_rad(stretch: ArrayLike, alpha_deg: float) -> NDArray:
    """Current strand angle to the horizontal when the half is stretched by `stretch` with its
    joints held on the cylinder (lambda_theta = 1): tan alpha' = lambda tan alpha.

    The joints keep their angular places (a quarter turn apart) and their radius, so a segment
    that stays on the cylinder spans the same arc (pi/2) R and the axial lambda h.
    """
    lam = np.asarray(stretch, dtype=float)
    return np.arctan(lam * math.tan(math.radians(alpha_deg)))


def strand_tension_N(
    pressure_kPa: ArrayLike, ri_mm: float, R_mm: float, alpha_deg: float, stretch: ArrayLike = 1.0
) -> NDArray:
    """Tension of every strand from hoop equilibrium (paper assumption 1: the lattice carries the
    whole hoop load), at the current strand angle.

    Cut the body along one generator of the lattice cylinder. Per unit of deformed axial length
    the cavity's pressure pulls the cut apart with the hoop load p ri (ri is held: no
    ballooning). Over one deformed pitch 2 pi R tan(alpha') the four strands cross the cut
    once each, each with the circumferential component T cos(alpha'), so

    .. math:: T = \\frac{p \\, r_i \\, 2 \\pi R \\tan\\alpha'}{4 \\cos\\alpha'}
                = \\frac{\\pi p r_i R \\sin\\alpha'}{2 \\cos^2\\alpha'}

    which is also the membrane balance T kappa_n = q of a cable on the cylinder (normal
    curvature cos^2(alpha') / R, radial load q per strand length). At lambda = 1 this is the
    undeformed formula T = pi p ri R sin(alpha) / (2 cos^2 alpha) (1.16 N at 80 kPa on
    DAS-PER's cavity).
    """
    a = strand_angle_rad(stretch, alpha_deg)
    p = np.asarray(pressure_kPa, dtype=float) * KPA_TO_MPA
    return math.pi * p * ri_mm * R_mm * np.sin(a) / (2.0 * np.cos(a) ** 2)


def strand_area_mm2(d_mm: ArrayLike) -> NDArray:
    d = np.asarray(d_mm, dtype=float)
    return math.pi * d * d / 4.0


def strand_strain(tension_N: ArrayLike, d_mm: ArrayLike, E_MPa: float) -> NDArray:
    """Axial strain of a strand of diameter d under `tension_N` (linear elastic resin):
    eps = T / (E pi d^2 / 4). Thin strands stretch as 1/d^2, not as the lattice's 1/d^4."""
    return np.asarray(tension_N, dtype=float) / (E_MPa * strand_area_mm2(d_mm))


def net_stretch(strand_strain_: ArrayLike, alpha_deg: float) -> NDArray:
    """Axial stretch that strands lengthened by `strand_strain_` reach on the cylinder with the
    joints held (lambda_theta = 1): the helix kinematics of a FREE,

    .. math:: (1 + \\varepsilon)^2 = \\lambda^2 \\sin^2\\alpha + \\lambda_\\theta^2 \\cos^2\\alpha

    solved for lambda at lambda_theta = 1. At alpha = 15 deg a strand strain eps gives
    lambda - 1 ~ eps / sin^2(alpha) = 15 eps: the flat helix is a strong lever.
    """
    e = np.asarray(strand_strain_, dtype=float)
    a = math.radians(alpha_deg)
    return np.sqrt(np.maximum((1.0 + e) ** 2 - math.cos(a) ** 2, 0.0)) / math.sin(a)


def d_net_stretch_d_strain(strand_strain_: ArrayLike, alpha_deg: float) -> NDArray:
    """d lambda_0 / d eps of `net_stretch` (for the Jacobian)."""
    e = np.asarray(strand_strain_, dtype=float)
    a = math.radians(alpha_deg)
    lam0 = net_stretch(e, alpha_deg)
    return (1.0 + e) / (math.sin(a) ** 2 * lam0)


def radial_strain(strand_strain_: ArrayLike, stretch: ArrayLike, alpha_deg: float) -> NDArray:
    """Radial (= hoop) strain the strands would take if their length were not used up axially:
    lambda_theta - 1 from the same kinematics at the actual axial stretch,

    .. math:: \\lambda_\\theta = \\sqrt{(1 + \\varepsilon)^2 - \\lambda^2 \\sin^2\\alpha} /
              \\cos\\alpha

    Positive where the half is held shorter than its stretched strands reach (the strands are
    slack on the cylinder and bulge out between the joints under the pressure); negative where
    the flexure of the segments lengthens the half beyond it (the segments straighten inward,
    which the embedded law carries). Assumption 1 needs the positive part small.
    """
    e = np.asarray(strand_strain_, dtype=float)
    lam = np.asarray(stretch, dtype=float)
    a = math.radians(alpha_deg)
    s2 = (1.0 + e) ** 2 - (lam * math.sin(a)) ** 2
    return np.sqrt(np.maximum(s2, 0.0)) / math.cos(a) - 1.0


def net_axial_force_N(
    pressure_kPa: ArrayLike, ri_mm: float, R_mm: float, alpha_deg: float, stretch: ArrayLike
) -> NDArray:
    """Axial pull of one half's strand tensions on the cap: two strands cut by any horizontal
    plane, each with the axial component T sin(alpha'),

    .. math:: F_T = 2 T \\sin\\alpha' = \\pi p r_i R \\tan^2\\alpha' = \\pi p r_i R \\lambda^2
              \\tan^2\\alpha

    Both halves together pull 2 pi p ri R tan^2(alpha'), against the cap's p pi ri^2: the net
    alone would hold the cap at tan^2(alpha') = ri / (2 R), the magic angle of a netting tube.
    """
    lam = np.asarray(stretch, dtype=float)
    p = np.asarray(pressure_kPa, dtype=float) * KPA_TO_MPA
    return math.pi * p * ri_mm * R_mm * (lam * math.tan(math.radians(alpha_deg))) ** 2


def d_tension_d_stretch(
    pressure_kPa: ArrayLike, ri_mm: float, R_mm: float, alpha_deg: float, stretch: ArrayLike
) -> NDArray:
    """dT / d lambda of `strand_tension_N` (for the Jacobian).

    T = c sin(a) / cos^2(a) with tan a = lambda t: dT/da = c (cos^2 a + 2 sin^2 a) / cos^3 a,
    da/dlambda = t cos^2 a.
    """
    t = math.tan(math.radians(alpha_deg))
    a = strand_angle_rad(stretch, alpha_deg)
    p = np.asarray(pressure_kPa, dtype=float) * KPA_TO_MPA
    c = math.pi * p * ri_mm * R_mm / 2.0
    ca, sa = np.cos(a), np.sin(a)
    return c * (ca * ca + 2.0 * sa * sa) / ca**3 * t * ca * ca
