"""The silicone body as an incompressible neo-Hookean solid held at lambda_theta = 1 by the lattice:
its axial stress, and the force and moment its cross-section carries under a linear stretch field.

Units inside this module: mm, N, MPa (= N/mm^2). docs/model.md (sec. 2) derives every formula.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import DEFAULT_SILICONE, SILICONES, Silicone, by_name
from dasper.model.geometry import Actuator


def resolve_silicone(silicone: Silicone | str = DEFAULT_SILICONE) -> Silicone:
    """`silicone` itself, or the silicone of dasper.model.constants.SILICONES it names."""
    return silicone if isinstance(silicone, Silicone) else by_name(SILICONES, silicone, "silicone")


def cauchy_stress_MPa(stretch: ArrayLike, C1_MPa: float) -> NDArray:
    """Axial Cauchy (true) stress of the constrained neo-Hookean silicone (paper assumptions 1, 4).

    With lambda_theta = 1 (the lattice) and sigma_r = 0 (assumption 1), incompressibility gives
    lambda_r = 1 / lambda and the pressure p = 2 C1 lambda_r^2, so

    .. math:: \\sigma_z = 2 C_1 (\\lambda^2 - \\lambda^{-2})
    """
    lam = np.asarray(stretch, dtype=float)
    return 2.0 * C1_MPa * (lam**2 - lam**-2)


def nominal_stress_MPa(stretch: ArrayLike, C1_MPa: float) -> NDArray:
    """Axial nominal (first Piola) stress: force per undeformed area, s = sigma / lambda.

    The deformed area element is lambda_r lambda_theta dA0 = dA0 / lambda, so

    .. math:: s = \\frac{dW}{d\\lambda} = 2 C_1 (\\lambda - \\lambda^{-3})
    """
    lam = np.asarray(stretch, dtype=float)
    return 2.0 * C1_MPa * (lam - lam**-3)


def strain_energy_density_MPa(stretch: ArrayLike, C1_MPa: float) -> NDArray:
    """W = C1 (I1 - 3) with I1 = lambda^2 + lambda^-2 + 1 (N mm / mm^3 = MPa)."""
    lam = np.asarray(stretch, dtype=float)
    return C1_MPa * (lam**2 + lam**-2 - 2.0)


@dataclass(frozen=True)
class SiliconeSection:
    """The silicone cross-section as signed disks: the annulus ri..ro less the lattice tube.

    Paper assumption 5: the lattice displaces a tube Ris +- tis/2, so the section is
    disk(ro) - disk(Ris + tis/2) + disk(Ris - tis/2) - disk(ri).
    """

    radii_mm: tuple[float, ...]
    signs: tuple[float, ...]
    # derived once: the solver evaluates the section thousands of times
    area_mm2: float = field(init=False, repr=False)
    second_moment_mm4: float = field(init=False, repr=False)
    _r: NDArray = field(init=False, repr=False, compare=False)
    _s: NDArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.radii_mm) != len(self.signs) or not self.radii_mm:
            raise ValueError("radii_mm and signs must be equally long and not empty "
                             f"(got {len(self.radii_mm)} and {len(self.signs)})")
        if not all(math.isfinite(r) and r > 0 for r in self.radii_mm):
            raise ValueError(f"radii_mm must be finite and > 0 (got {self.radii_mm})")
        pairs = list(zip(self.radii_mm, self.signs, strict=True))
        object.__setattr__(self, "area_mm2", sum(s * math.pi * r**2 for r, s in pairs))
        object.__setattr__(self, "second_moment_mm4",
                           sum(s * math.pi * r**4 / 4 for r, s in pairs))
        object.__setattr__(self, "_r", np.asarray(self.radii_mm, dtype=float))
        object.__setattr__(self, "_s", np.asarray(self.signs, dtype=float))

    @classmethod
    def of(cls, actuator: Actuator) -> SiliconeSection:
        a = actuator
        return cls(
            radii_mm=(a.ro_mm, a.Ris_mm + a.tis_mm / 2, a.Ris_mm - a.tis_mm / 2, a.ri_mm),
            signs=(1.0, -1.0, 1.0, -1.0),
        )

    @property
    def outer_mm(self) -> float:
        return max(self.radii_mm)


@dataclass(frozen=True)
class SectionResult:
    """Force (N) and moment (N mm) of the silicone section and their derivatives.

    Derivatives are with respect to the centre stretch a = lambda_c and the curvature per unit
    undeformed length b = theta (1/mm); every array has the broadcast shape of (a, b).
    """

    force_N: NDArray
    moment_Nmm: NDArray
    dF_da: NDArray
    dF_db: NDArray
    dM_da: NDArray
    dM_db: NDArray


def _disk_terms(a: NDArray, b: NDArray, r: NDArray) -> tuple[NDArray, ...]:
    """Closed-form disk integrals of lambda^-3 and x lambda^-3, lambda = a - b x, and derivatives.

    .. math::
        \\int_{disk} \\lambda^{-3} dA = \\pi r^2 q^{-3}, \\qquad
        \\int_{disk} x \\lambda^{-3} dA = \\pi r^4 b \\frac{a + 2 q}{q^3 (a + q)^2},
        \\qquad q = \\sqrt{a^2 - b^2 r^2}

    Neither form cancels as b -> 0 (q -> a), so no series is needed; both need a > |b| r.
    The last axis of r runs over the disks; a and b carry a trailing axis of length 1.
    """
    br2 = (b * r) ** 2
    q2 = a * a - br2
    q = np.sqrt(q2)
    q3 = q2 * q
    q5 = q3 * q2
    apq = a + q
    a2q = a + 2 * q
    pr2 = math.pi * r * r
    pr4 = pr2 * r * r
    Q0 = pr2 / q3
    den1 = q3 * apq * apq
    Q1 = pr4 * b * a2q / den1
    dQ0_da = -3.0 * pr2 * a / q5
    dQ0_db = 3.0 * pr4 * b / q5
    # dQ1/da = -dQ0/db: both are -3 and +3 times the integral of x lambda^-4
    dQ1_db = pr4 * (a2q / den1 + br2 * (3 * a * a + 9 * a * q + 8 * q2) / (q5 * apq**3))
    return Q0, Q1, dQ0_da, dQ0_db, dQ1_db


def section_force_moment(
    stretch_centre: ArrayLike,
    theta_per_mm: ArrayLike,
    section: SiliconeSection,
    C1_MPa: float,
) -> SectionResult:
    """Axial force and moment of the silicone section under lambda(x) = lambda_c - theta x.

    .. math::
        F_s = \\int 2 C_1 (\\lambda - \\lambda^{-3}) dA_0, \\qquad
        M_s = \\int x \\, 2 C_1 (\\lambda - \\lambda^{-3}) dA_0

    The polynomial part is exact (lambda_c A and -theta I); the lambda^-3 part is the closed
    form of `_disk_terms` over the signed disks of `section`. Inputs broadcast; the stretch
    must stay positive over the section (lambda_c > |theta| ro), else the result is nan.
    """
    a = np.asarray(stretch_centre, dtype=float)
    b = np.asarray(theta_per_mm, dtype=float)
    if a.shape != b.shape:
        a, b = np.broadcast_arrays(a, b)
    r, sg = section._r, section._s
    with np.errstate(invalid="ignore", divide="ignore"):
        Q0, Q1, dQ0a, dQ0b, dQ1b = (
            t @ sg for t in _disk_terms(a[..., None], b[..., None], r)
        )
    A, I = section.area_mm2, section.second_moment_mm4
    c = 2.0 * C1_MPa
    return SectionResult(
        force_N=c * (a * A - Q0),
        moment_Nmm=c * (-b * I - Q1),
        dF_da=c * (A - dQ0a),
        dF_db=-c * dQ0b,
        dM_da=c * dQ0b,
        dM_db=c * (-I - dQ1b),
    )


def section_energy_Nmm_per_mm(
    stretch_centre: ArrayLike, theta_per_mm: ArrayLike, section: SiliconeSection, C1_MPa: float
) -> NDArray:
    """Strain energy of the silicone per unit undeformed length, integral of W over the section.

    .. math::
        \\int \\lambda^2 dA = a^2 A + b^2 I, \\qquad
        \\int_{disk} \\lambda^{-2} dA = \\frac{2 \\pi r^2}{q (a + q)}
    """
    a = np.asarray(stretch_centre, dtype=float)
    b = np.asarray(theta_per_mm, dtype=float)
    inv2 = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        for r, s in zip(section.radii_mm, section.signs, strict=True):
            q = np.sqrt(a * a - (b * r) ** 2)
            inv2 = inv2 + s * 2.0 * math.pi * r * r / (q * (a + q))
    A, I = section.area_mm2, section.second_moment_mm4
    return C1_MPa * (a * a * A + b * b * I + inv2 - 2.0 * A)


def gauss_chebyshev_rule(order: int) -> tuple[NDArray, NDArray]:
    """Nodes u_k and weights w_k with sum w_k f(u_k) ~ integral_{-1}^{1} sqrt(1 - u^2) f(u) du.

    Gauss-Chebyshev of the second kind: the weight sqrt(1 - u^2) is the chord of a disk, so the
    rule integrates a disk exactly for polynomials in x of degree <= 2 order - 1.
    """
    if isinstance(order, bool) or int(order) != order or order < 1:
        raise ValueError(f"order must be a whole number >= 1 (got {order!r})")
    k = np.arange(1, int(order) + 1)
    t = k * math.pi / (order + 1)
    return np.cos(t), math.pi / (order + 1) * np.sin(t) ** 2


def section_force_moment_quadrature(
    stretch_centre: ArrayLike,
    theta_per_mm: ArrayLike,
    section: SiliconeSection,
    C1_MPa: float,
    order: int,
) -> tuple[NDArray, NDArray]:
    """F_s and M_s by Gauss-Chebyshev quadrature in x on each disk (the alternative method)."""
    a = np.asarray(stretch_centre, dtype=float)[..., None]
    b = np.asarray(theta_per_mm, dtype=float)[..., None]
    u, w = gauss_chebyshev_rule(order)
    F = M = np.zeros(())  # 0-d: the disks' sums broadcast onto it
    for r, s in zip(section.radii_mm, section.signs, strict=True):
        x = r * u
        sn = nominal_stress_MPa(a - b * x, C1_MPa)
        # the chord of the disk is 2 sqrt(r^2 - x^2) = 2 r sqrt(1 - u^2), and dx = r du
        F = F + s * 2 * r * r * np.sum(w * sn, axis=-1)
        M = M + s * 2 * r**3 * np.sum(w * u * sn, axis=-1)
    return F, M


#: (lambda_c, theta ro / lambda_c) over which the error table is measured: the valid design
#: space reaches lambda_c ~ 2.5 at 120 kPa and |theta| ro / lambda_c up to ~0.1; the table
#: goes far beyond (0.9, inner side near zero stretch) to show where quadrature degrades.
ERROR_CASES = tuple(
    (lc, e) for lc in (1.0, 1.5, 2.5) for e in (0.0, 0.05, 0.1, 0.3, 0.6, 0.9)
)


def quadrature_error_table(
    actuator: Actuator | None = None,
    orders: tuple[int, ...] = (2, 4, 6, 8, 12, 16, 24, 32, 48),
    repeats: int = 200,
    max_eccentricity: float = 0.9,
) -> list[dict[str, float | str]]:
    """Measured error and cost of the section integrals: quadrature order vs the closed form.

    Returns one dict per method: ``method`` ("closed" or "gauss"), ``order`` (0 for closed),
    ``max_rel_error`` (over ERROR_CASES with theta ro / lambda_c <= max_eccentricity, relative
    to the closed form's |F| + |M| / ro), ``time_us`` (median of `repeats` vectorized calls on
    all cases, per case). The closed form itself is checked against adaptive quadrature in the
    tests. This feeds the speed/accuracy chart.
    """
    section = SiliconeSection.of(actuator or Actuator())
    C1 = SILICONES[DEFAULT_SILICONE].C1_Pa * 1e-6
    cases = [c for c in ERROR_CASES if c[1] <= max_eccentricity]
    lc = np.array([c[0] for c in cases])
    th = np.array([c[1] for c in cases]) * lc / section.outer_mm
    ref = section_force_moment(lc, th, section, C1)
    scale = np.abs(ref.force_N) + np.abs(ref.moment_Nmm) / section.outer_mm + 1e-300

    def timed(fn) -> float:
        samples = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            samples.append(time.perf_counter() - t0)
        return float(np.median(samples)) / len(cases) * 1e6

    rows: list[dict[str, float | str]] = [
        {"method": "closed", "order": 0, "max_rel_error": 0.0,
         "time_us": timed(lambda: section_force_moment(lc, th, section, C1))}]
    for n in orders:
        F, M = section_force_moment_quadrature(lc, th, section, C1, n)
        err = (np.abs(F - ref.force_N) + np.abs(M - ref.moment_Nmm) / section.outer_mm) / scale
        rows.append({
            "method": "gauss", "order": n, "max_rel_error": float(err.max()),
            "time_us": timed(lambda n=n: section_force_moment_quadrature(lc, th, section, C1, n)),
        })
    return rows
