"""Which stiffness method a design gets, and what the cheap one cannot be trusted for.

Three methods of increasing cost (docs/speed-accuracy.md places each on a runtime/error chart):
- "closed-form": Castigliano for one segment, assembled (model/stiffness.py), ~0.02 us;
- "frame": beam finite elements of the whole lattice with clamped ends (model/frame.py), ~30 ms;
- "solid": tetrahedral finite elements of the printed part (model/solid.py, the `fem` extra),
  tens of seconds.
The closed form is the default ("model no more than a scene needs"); `closed_form_warnings`
names the designs where its error against the solid reference is not within the stated bound,
and the finer methods are offered there. Higher-fidelity stiffnesses enter the inverse problems
by defect correction: the closed form scaled by the ratio fine / closed at the current design.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from model.constants import Limit, Material
from model.geometry import LatticeGeometry
from model.stiffness import lattice_stiffness, resolve_material

FIDELITIES = ("closed-form", "frame", "solid")

#: The closed form's error bound the charts are read against, and the design measures beyond
#: which the solid reference shows it is exceeded (docs/speed-accuracy.md, docs/failures.md).
CLOSED_FORM_BOUND = Limit(0.10, "-", "[choice] 10 %: the spread of the paper's own samples "
                          "and of a printed resin's modulus is of this order")
#: Joint zones: two strands crossing at 2 alpha merge over about d / sin(2 alpha); when that is
#: a large share of the segment's arc length the segment is no slender beam between points.
MAX_JOINT_FRACTION = Limit(0.35, "-", "[measured] solid FE vs closed form, docs/solid.md")
#: Strand thickness against the helix's radius of curvature R / cos^2(alpha): curved-beam
#: (Winkler) corrections grow as (d / rho)^2.
MAX_D_OVER_CURVATURE = Limit(0.35, "-", "[choice] curved-beam correction (d/rho)^2/8 < 1.5 %")
#: Dense lattices: strand height d / cos(alpha) against the layer spacing h.
MAX_DENSITY = Limit(0.80, "-", "[measured] solid FE vs closed form, docs/solid.md")


def joint_fraction(geometry: LatticeGeometry) -> float:
    """Share of a segment's arc length inside the two half joint zones at its ends."""
    d = max(geometry.d1_mm, geometry.d2_mm)
    a = math.radians(geometry.alpha_deg)
    zone = d / math.sin(2 * a)  # both halves of a segment's two end zones together
    arc = 0.5 * math.pi * geometry.radius_mm / math.cos(a)
    return zone / arc


def density(geometry: LatticeGeometry) -> float:
    d = max(geometry.d1_mm, geometry.d2_mm)
    return d / math.cos(math.radians(geometry.alpha_deg)) / geometry.layer_spacing_mm


def d_over_curvature(geometry: LatticeGeometry) -> float:
    d = max(geometry.d1_mm, geometry.d2_mm)
    rho = geometry.radius_mm / math.cos(math.radians(geometry.alpha_deg)) ** 2
    return d / rho


def closed_form_warnings(geometry: LatticeGeometry) -> list[str]:
    """Why the closed form may be outside CLOSED_FORM_BOUND for this lattice (empty: inside)."""
    out = []
    jf = joint_fraction(geometry)
    if jf > MAX_JOINT_FRACTION.value:
        out.append(f"joint zones take {jf:.0%} of each segment (> {MAX_JOINT_FRACTION.value:.0%}"
                   "): fused joints stiffen the lattice beyond the beam model")
    den = density(geometry)
    if den > MAX_DENSITY.value:
        out.append(f"strands fill {den:.0%} of the layer spacing (> {MAX_DENSITY.value:.0%}): "
                   "a dense lattice, closer to a slotted tube than to slender beams")
    dr = d_over_curvature(geometry)
    if dr > MAX_D_OVER_CURVATURE.value:
        out.append(f"strand diameter is {dr:.2f} of the helix's radius of curvature "
                   f"(> {MAX_D_OVER_CURVATURE.value:g}): outside slender curved-beam theory")
    if out:
        out.append(f"the closed form may be off by more than {CLOSED_FORM_BOUND.value:.0%}; "
                   "use --fidelity frame or solid for a finer estimate")
    return out


@dataclass(frozen=True)
class StiffnessEstimate:
    method: str
    stiffness_N_per_m: float
    half_stiffness_N_per_m: tuple[float, float]
    runtime_s: float
    warnings: tuple[str, ...] = ()
    detail: str = ""


def estimate_stiffness(geometry: LatticeGeometry, material: Material | str = "flexible-resin",
                       fidelity: str = "closed-form") -> StiffnessEstimate:
    """Whole and half stiffness of a lattice by the chosen method.

    Halves: the closed form treats them as independent; the frame model reports the share of
    the axial force each side carries in the middle layer gap; the solid model measures the
    whole and splits it in the closed form's ratio (a half is not a free-standing part).
    """
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {', '.join(FIDELITIES)} (got {fidelity!r})")
    mat = resolve_material(material)
    g = geometry
    t0 = time.perf_counter()
    closed = lattice_stiffness(g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers, mat)
    warnings = tuple(closed_form_warnings(g)) if fidelity == "closed-form" else ()
    if fidelity == "closed-form":
        return StiffnessEstimate(fidelity, closed.stiffness_N_per_m,
                                 closed.half_stiffness_N_per_m, time.perf_counter() - t0,
                                 warnings, "Castigliano closed form, segments in series")
    if fidelity == "frame":
        from model.frame import FrameSolveError, lattice_frame

        res = lattice_frame(g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers, mat)
        if not res.converged:
            raise FrameSolveError(
                f"frame solve flagged unreliable (residual {res.residual:.1e}, condition "
                f"{res.condition_estimate:.1e})")
        return StiffnessEstimate(fidelity, res.stiffness_N_per_m,
                                 tuple(res.half_stiffness_N_per_m), time.perf_counter() - t0,
                                 (), f"frame FE, {res.elements} Timoshenko elements, clamped "
                                 f"ends, residual {res.residual:.1e}")
    from model.solid import solid_stiffness_N_per_m

    res = solid_stiffness_N_per_m(g, mat)
    k = res.stiffness_N_per_m
    k1, k2 = closed.half_stiffness_N_per_m
    share = k1 / (k1 + k2)
    return StiffnessEstimate(fidelity, k, (k * share, k * (1 - share)),
                             time.perf_counter() - t0, (),
                             f"solid FE, {res.dofs} unknowns, order {res.order}, "
                             f"residual {res.residual:.1e}")


def stiffness_scale(geometry: LatticeGeometry, material: Material | str,
                    fidelity: str) -> tuple[float, float]:
    """Per-side ratio (fine / closed form) of the half stiffnesses: the defect correction the
    actuation model and the inverse problems apply to the closed form."""
    if fidelity == "closed-form":
        return (1.0, 1.0)
    fine = estimate_stiffness(geometry, material, fidelity)
    g = geometry
    closed = lattice_stiffness(g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers, material)
    return tuple(f / c for f, c in zip(fine.half_stiffness_N_per_m,
                                       closed.half_stiffness_N_per_m, strict=True))




@dataclass(frozen=True)
class CorrectedSolve:
    d1_mm: float
    d2_mm: float
    stiffness_scale: tuple[float, float]
    iterations: int
    change: float  # relative change of the diameters in the last iteration


def defect_correction(
    solve: Callable[[tuple[float, float]], tuple[float, float]],
    lattice_of: Callable[[float, float], LatticeGeometry],
    material: Material | str,
    fidelity: str,
    rtol: float = 1e-4,
    max_iterations: int = 8,
) -> CorrectedSolve:
    """Solve an inverse problem with a finer stiffness method at closed-form cost per step.

    `solve(scale)` runs the closed-form inverse with the half stiffnesses multiplied by
    `scale`; the finer method then measures the scale at the solution, and the loop repeats
    until the diameters move by less than `rtol`. The fine/closed ratio varies slowly with d
    (docs/speed-accuracy.md), so two or three fine evaluations suffice; no convergence within
    `max_iterations` raises ArithmeticError rather than returning an unconverged design.
    """
    scale = (1.0, 1.0)
    d1, d2 = solve(scale)
    if fidelity == "closed-form":
        return CorrectedSolve(d1, d2, scale, 0, 0.0)
    change = math.inf
    for it in range(1, max_iterations + 1):
        scale = stiffness_scale(lattice_of(d1, d2), material, fidelity)
        n1, n2 = solve(scale)
        change = max(abs(n1 - d1) / d1, abs(n2 - d2) / d2)
        d1, d2 = n1, n2
        if change < rtol:
            return CorrectedSolve(d1, d2, scale, it, change)
    raise ArithmeticError(f"{fidelity} defect correction did not settle in {max_iterations} "
                          f"iterations (last relative change {change:.1e})")
