"""Which stiffness method a design gets, and what the cheap one cannot be trusted for.

Four methods (docs/speed-accuracy.md places each on a runtime/error chart):
- "closed-form": Castigliano for one segment, assembled (model/stiffness.py), ~0.02 us;
- "corrected": the same with rigid joint cores, derived from the geometry (model/correction.py);
- "frame": beam finite elements of the whole lattice with clamped ends (model/frame.py), ~30 ms;
- "solid": tetrahedral finite elements of the printed part (model/solid.py, the `fem` extra),
  tens of seconds; the caller passes the part's surface (`surface=`, a
  `dasper.model.solid.SurfaceBuilder` such as `dasper.cad.lattice.solid_surface`): model builds no
  geometry.
The closed form is the default ("model no more than a scene needs"); `closed_form_warnings`
names the designs where its error against the solid reference is not within the stated bound,
and the finer methods are offered there. Higher-fidelity stiffnesses enter the inverse problems
by defect correction: the closed form scaled by the ratio fine / closed at the current design.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from dasper.model.constants import DEFAULT_RESIN, Limit, Material
from dasper.model.geometry import LatticeGeometry, segment_arc_mm
from dasper.model.stiffness import lattice_stiffness, resolve_material

if TYPE_CHECKING:  # dasper.model.solid loads nothing heavy either, but only the solid path needs it
    from dasper.model.solid import SurfaceBuilder

FIDELITIES = ("closed-form", "corrected", "frame", "solid")


class MethodNotApplicable(ValueError):
    """A stiffness method with no model of this lattice (the corrected closed form where the
    rigid joint cores meet): the input is outside that method's reach, which is no bug; the
    message names the method that reaches it."""


#: The design basis unless asked otherwise: the paper's model class, until prints say otherwise
#: (docs/model.md sec. 5); the finer ones are reported beside it as a band.
DEFAULT_FIDELITY = "closed-form"

#: What the solid reference found of the corrected closed form's per-segment compliance, by the
#: strand density d / cos(alpha) / h: the error range (fractions) measured in each band
#: (docs/solid.md; `python -m benchmarks.bench_solid --out benchmarks/results --part plot`
#: prints the table these come from, and tests/test_fidelity.py checks them against it).
CORRECTED_MAX_DENSITY_LOW = Limit(
    0.30, "-", "[measured] solid FE: up to this density the corrected form was within "
    "-13..+2 % (6 lattices, density 0.12..0.30)")
CORRECTED_MAX_DENSITY = Limit(
    0.70, "-", "[measured] solid FE: between 0.30 and 0.62 the corrected form was off by "
    "-23..+47 % (12 lattices); at 0.73 and 0.82 by +174 and +113 % (R 10, alpha 10, d 2; the "
    "d 1.66 mm Table II lattice), the rigid cores then nearly filling the segment")
CORRECTED_ERROR_RANGES = {"low": (-0.13, 0.02), "mid": (-0.23, 0.47), "dense": (1.13, 1.74)}
#: the same, per interior layer of the whole lattice, on the paper designs' lattices with unequal
#: halves (DAS-PER A and B: d1 1.5 and 1.0 mm, d2 2.0 mm; density 0.66), solved at 7 layers
CORRECTED_ASYMMETRIC_RANGE = (0.58, 0.62)


def _pct_range(band: str) -> str:
    lo, hi = CORRECTED_ERROR_RANGES[band]
    return f"{lo:+.0%}..{hi:+.0%}".replace("%", " %")


#: The closed form's error bound the charts are read against, and the design measures beyond
#: which the solid reference shows it is exceeded (docs/speed-accuracy.md, docs/failures.md).
CLOSED_FORM_BOUND = Limit(0.10, "-", "[choice] 10 %: the spread of the paper's own samples "
                          "and of a printed resin's modulus is of this order")
#: Joint zones: two strands crossing at 2 alpha merge over about d / sin(2 alpha); when that is
#: a large share of the segment's arc length the segment is no slender beam between points.
MAX_JOINT_FRACTION = Limit(
    0.03, "-", "[measured] solid FE (docs/solid.md, `python -m benchmarks.bench_solid --out "
    "benchmarks/results --part plot`): the closed form's segment compliance is 14..20 % above "
    "the solid's at joint fraction 0.060..0.064 and 46..1070 % at 0.13..0.41, 2.3..29 x the "
    "fraction; at the smallest ratio the 10 % bound is crossed at 0.043 (below every lattice "
    "measured), taken down to 0.03 for margin")
#: Strand thickness against the helix's radius of curvature R / cos^2(alpha): curved-beam
#: (Winkler) corrections grow as (d / rho)^2.
MAX_D_OVER_CURVATURE = Limit(0.35, "-", "[choice] curved-beam correction (d/rho)^2/8 < 1.5 %")
#: Dense lattices: strand height d / cos(alpha) against the layer spacing h.
MAX_DENSITY = Limit(0.80, "-", "[choice] strand height 80 % of the layer spacing: the slit "
                    "is then under a quarter of h (the paper's 1.66 mm sample: 82 %)")


def joint_fraction(geometry: LatticeGeometry) -> float:
    """Share of a segment's arc length inside the two half joint zones at its ends."""
    d = max(geometry.d1_mm, geometry.d2_mm)
    a = math.radians(geometry.alpha_deg)
    zone = d / math.sin(2 * a)  # both halves of a segment's two end zones together
    return zone / segment_arc_mm(geometry.radius_mm, geometry.alpha_deg)


def density(geometry: LatticeGeometry) -> float:
    d = max(geometry.d1_mm, geometry.d2_mm)
    return d / math.cos(math.radians(geometry.alpha_deg)) / geometry.layer_spacing_mm


def d_over_curvature(geometry: LatticeGeometry) -> float:
    d = max(geometry.d1_mm, geometry.d2_mm)
    rho = geometry.radius_mm / math.cos(math.radians(geometry.alpha_deg)) ** 2
    return d / rho


def corrected_band(geometry: LatticeGeometry) -> str:
    """The density band of CORRECTED_ERROR_RANGES this lattice falls in."""
    den = density(geometry)
    if den <= CORRECTED_MAX_DENSITY_LOW.value:
        return "low"
    return "mid" if den <= CORRECTED_MAX_DENSITY.value else "dense"


def corrected_form_warnings(geometry: LatticeGeometry) -> list[str]:
    """What the solid reference found of the corrected closed form at this lattice's density."""
    out = []
    if not geometry.symmetric:
        lo, hi = CORRECTED_ASYMMETRIC_RANGE
        out.append(f"the density bands were measured with d1 = d2; on the paper designs' "
                   f"lattices with unequal halves the solid FE found the corrected form "
                   f"{lo:+.0%}..{hi:+.0%} too compliant per layer".replace("%", " %"))
    return out + _corrected_band_warning(geometry)


def _corrected_band_warning(geometry: LatticeGeometry) -> list[str]:
    den = density(geometry)
    band = corrected_band(geometry)
    if band == "low":
        return [f"at strand densities up to {CORRECTED_MAX_DENSITY_LOW.value:.0%} (this "
                f"lattice: {den:.0%}) the solid FE found the corrected form's per-segment "
                f"compliance off by {_pct_range('low')}"]
    if band == "mid":
        return [f"strands fill {den:.0%} of the layer spacing: at "
                f"{CORRECTED_MAX_DENSITY_LOW.value:.0%}..{CORRECTED_MAX_DENSITY.value:.0%} the "
                f"solid FE found the corrected form's per-segment compliance off by "
                f"{_pct_range('mid')} (docs/solid.md)"]
    return [f"strands fill {den:.0%} of the layer spacing (> {CORRECTED_MAX_DENSITY.value:.0%}): "
            f"the solid FE found the corrected form {_pct_range('dense')} too compliant there; "
            "only --fidelity solid is near the printed part"]


def closed_form_warnings(geometry: LatticeGeometry) -> list[str]:
    """Why the closed form may be outside CLOSED_FORM_BOUND for this lattice (empty: inside)."""
    out = []
    jf = joint_fraction(geometry)
    if jf > MAX_JOINT_FRACTION.value:
        out.append(f"joint zones take {jf:.0%} of each segment (> {MAX_JOINT_FRACTION.value:.0%}"
                   "): fused joints stiffen the printed lattice beyond the beam model (the "
                   "solid FE measured 1.14..11.7 x at 6..41 %)")
    den = density(geometry)
    if den > MAX_DENSITY.value:
        out.append(f"strands fill {den:.0%} of the layer spacing (> {MAX_DENSITY.value:.0%}): "
                   "a dense lattice, closer to a slotted tube than to slender beams")
    dr = d_over_curvature(geometry)
    if dr > MAX_D_OVER_CURVATURE.value:
        out.append(f"strand diameter is {dr:.2f} of the helix's radius of curvature "
                   f"(> {MAX_D_OVER_CURVATURE.value:g}): outside slender curved-beam theory")
    if out:
        finer = ("--fidelity solid (minutes) is near the printed part; the corrected form is "
                 "also far off at this density" if density(geometry) > CORRECTED_MAX_DENSITY.value
                 else "--fidelity corrected (joint cores, instant) or solid (minutes) is finer")
        out.append(f"the closed form may be off by more than {CLOSED_FORM_BOUND.value:.0%}; "
                   f"{finer}; the frame model shares the beam assumptions")
    return out


@dataclass(frozen=True)
class StiffnessEstimate:
    method: str
    stiffness_N_per_m: float
    half_stiffness_N_per_m: tuple[float, float]
    runtime_s: float
    warnings: tuple[str, ...] = ()
    detail: str = ""


def estimate_stiffness(geometry: LatticeGeometry, material: Material | str = DEFAULT_RESIN,
                       fidelity: str = DEFAULT_FIDELITY, *,
                       surface: SurfaceBuilder | None = None) -> StiffnessEstimate:
    """Whole and half stiffness of a lattice by the chosen method (cached: a solid estimate
    takes minutes, and the defect correction and the report ask for the same design again).

    `surface` builds the printed part's surface for the "solid" method (required there,
    unused by the others): see dasper.model.solid.SurfaceBuilder.
    """
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {', '.join(FIDELITIES)} (got {fidelity!r})")
    return _estimate_cached(geometry, resolve_material(material), fidelity,
                            surface if fidelity == "solid" else None)


@functools.lru_cache(maxsize=256)
def _estimate_cached(geometry: LatticeGeometry, material: Material, fidelity: str,
                     surface: SurfaceBuilder | None = None) -> StiffnessEstimate:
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
    if fidelity == "corrected":
        from dasper.model.correction import corrected_lattice_stiffness_N_per_m, joint_cores_meet

        for d in (g.d1_mm, g.d2_mm):
            if bool(joint_cores_meet(d, g.radius_mm, g.alpha_deg)):
                raise MethodNotApplicable(
                    f"fidelity corrected: the rigid joint cores of a {d:g} mm strand meet within "
                    f"a segment at radius_mm {g.radius_mm:g}, alpha_deg {g.alpha_deg:.4g}: no "
                    "beam is left to bend; use --fidelity solid")
        k1, k2 = (float(corrected_lattice_stiffness_N_per_m(d, g.radius_mm, g.alpha_deg,
                                                            g.layers, mat.E_Pa, mat.poisson,
                                                            q=2))
                  for d in (g.d1_mm, g.d2_mm))
        return StiffnessEstimate(fidelity, k1 + k2, (k1, k2), time.perf_counter() - t0,
                                 tuple(corrected_form_warnings(g)),
                                 "closed form with rigid joint cores r / sin(2 alpha)")
    if fidelity == "frame":
        from dasper.model.frame import lattice_frame

        res = lattice_frame(g, mat).checked()
        h1, h2 = res.half_stiffness_N_per_m
        return StiffnessEstimate(fidelity, res.stiffness_N_per_m, (h1, h2),
                                 time.perf_counter() - t0,
                                 (), f"frame FE, {res.elements} Timoshenko elements, clamped "
                                 f"ends, residual {res.residual:.1e}")
    if surface is None:
        # a caller's bug, not bad input: the layer above model must hand the surface in
        raise TypeError("fidelity 'solid' needs surface=, the printed part's surface builder "
                        "(e.g. dasper.cad.lattice.solid_surface): model builds no geometry")
    k, detail = solid_stiffness(g, mat, surface)
    k1, k2 = closed.half_stiffness_N_per_m
    share = k1 / (k1 + k2)
    return StiffnessEstimate(fidelity, k, (k * share, k * (1 - share)),
                             time.perf_counter() - t0, (), detail)


#: Above this many layers the solid model is not solved whole (about 1e5 unknowns a layer at
#: the default P2 mesh, docs/solid.md: 16 layers would need ~1.6 M unknowns and ~10 GB) but at
#: this many, whose middle two layer gaps lie two gaps from either collar; the missing layers
#: are added with those gaps' energy compliance (docs/solid.md: end effects measured out to
#: n 12 on P1 had decayed within two gaps to a few %).
SOLID_MAX_WHOLE_LAYERS = 6


#: Lengths tried in turn for a long lattice's solid solve: TetGen's refinement fails on some
#: lengths and not on the next (measured on the DAS-PER A lattice: 6 layers fail in
#: split_subface, 5 and 7 mesh; DAS-PER B: 5 and 6 fail, 7 meshes), and the middle gaps'
#: compliance does not depend on which.
SOLID_LENGTHS = (SOLID_MAX_WHOLE_LAYERS, SOLID_MAX_WHOLE_LAYERS + 1, SOLID_MAX_WHOLE_LAYERS - 1,
                 SOLID_MAX_WHOLE_LAYERS + 2)


def solid_stiffness(g: LatticeGeometry, mat: Material,
                    surface: SurfaceBuilder) -> tuple[float, str]:
    """Whole-lattice stiffness by the solid FE (N/m) and how it was found: the whole lattice
    up to SOLID_MAX_WHOLE_LAYERS, else a shorter one (SOLID_LENGTHS in turn) with its middle
    layer gaps repeated."""
    from dasper.model.solid import SolidMeshError, solid_stiffness_N_per_m

    if g.layers <= SOLID_MAX_WHOLE_LAYERS:
        res = solid_stiffness_N_per_m(g, mat, check=True, layer_compliances=False,
                                      surface=surface)
        return res.stiffness_N_per_m, (f"solid FE, {res.dofs} unknowns, P{res.order}, residual "
                                       f"{res.residual:.1e}, {res.mesher}, {res.runtime_s:.0f} s")
    failures = []
    for n0 in (n for n in SOLID_LENGTHS if n < g.layers):
        short = LatticeGeometry(g.radius_mm, g.alpha_deg, n0, g.d1_mm, g.d2_mm)
        try:
            res = solid_stiffness_N_per_m(short, mat, check=True, surface=surface)
        except SolidMeshError as exc:
            failures.append(f"{n0} layers: {exc}")
            continue
        c_layer = res.interior_segment_compliance_m_per_N(1 if g.symmetric else 2) / 4
        k = 1.0 / (1.0 / res.stiffness_N_per_m + (g.layers - n0) * c_layer)
        if not (math.isfinite(k) and k > 0):
            raise ArithmeticError(f"solid FE at {n0} layers gave no usable interior "
                                  f"compliance ({c_layer!r} m/N per layer)")
        return k, (f"solid FE at {n0} layers ({res.dofs} unknowns, P{res.order}, residual "
                   f"{res.residual:.1e}, {res.mesher}, {res.runtime_s:.0f} s), its middle "
                   f"layer gaps repeated to n {g.layers}")
    raise SolidMeshError("no length of the lattice meshed: " + "; ".join(failures))


def stiffness_scale(geometry: LatticeGeometry, material: Material | str, fidelity: str, *,
                    surface: SurfaceBuilder | None = None) -> tuple[float, float]:
    """Per-side ratio (fine / closed form) of the half stiffnesses: the defect correction the
    actuation model and the inverse problems apply to the closed form (`surface`: as in
    estimate_stiffness)."""
    if fidelity == "closed-form":
        return (1.0, 1.0)
    fine = estimate_stiffness(geometry, material, fidelity, surface=surface)
    g = geometry
    closed = lattice_stiffness(g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers, material)
    (f1, f2), (c1, c2) = fine.half_stiffness_N_per_m, closed.half_stiffness_N_per_m
    return (f1 / c1, f2 / c2)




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
    max_iterations: int = 12,
    *,
    surface: SurfaceBuilder | None = None,
) -> CorrectedSolve:
    """Solve an inverse problem with a finer stiffness method at closed-form cost per step.

    `solve(scale)` runs the closed-form inverse with the half stiffnesses multiplied by
    `scale`; the finer method then measures the scale at the solution, and the loop repeats
    until the diameters move by less than `rtol`. The fine/closed ratio varies slowly with d
    (docs/speed-accuracy.md), so two or three fine evaluations suffice; no convergence within
    `max_iterations` raises ArithmeticError rather than returning an unconverged design.
    `surface`: the part's surface builder, needed by the "solid" method (estimate_stiffness).
    """
    scale = (1.0, 1.0)
    x = solve(scale)
    if fidelity == "closed-form":
        return CorrectedSolve(x[0], x[1], scale, 0, 0.0)

    def fixed_point_map(d: tuple[float, float]) -> tuple[tuple[float, float], tuple[float, float]]:
        sc = stiffness_scale(lattice_of(*d), material, fidelity, surface=surface)
        return solve(sc), sc

    # x* = F(x*), F(x) = closed-form inverse with the fine/closed ratio measured at x. Plain
    # iteration contracts only by (dln ratio / dln d) / (dln K / dln d), slow where the ratio
    # grows fast with d (the joint-core correction); a per-side secant on F(x) - x is quick.
    prev_x = prev_h = None
    change = math.inf
    for it in range(1, max_iterations + 1):
        y, scale = fixed_point_map(x)
        h = (y[0] - x[0], y[1] - x[1])
        change = max(abs(h[0]) / x[0], abs(h[1]) / x[1])
        if change < rtol:
            return CorrectedSolve(y[0], y[1], scale, it, change)
        nxt = list(y)
        if prev_x is not None and prev_h is not None:
            for i in (0, 1):
                dh = h[i] - prev_h[i]
                if dh != 0 and x[i] != prev_x[i]:
                    nxt[i] = x[i] - h[i] * (x[i] - prev_x[i]) / dh
        if not all(math.isfinite(v) and v > 0 for v in nxt):
            nxt = list(y)
        prev_x, prev_h, x = x, h, (nxt[0], nxt[1])
    raise ArithmeticError(f"{fidelity} defect correction did not settle in {max_iterations} "
                          f"iterations (last relative change {change:.1e})")


def stiffness_band(geometry: LatticeGeometry, material: Material | str) -> dict[str, float | None]:
    """The two closed forms side by side, whole lattice (N/m): the plain one (the paper's model
    class, the default) and the joint-core corrected one (None where the cores meet). The solid
    reference lay above the plain form and near or above the corrected one in every lattice
    measured (docs/solid.md): reported as a band, not swapped in."""
    plain = estimate_stiffness(geometry, material, "closed-form").stiffness_N_per_m
    try:
        corrected = estimate_stiffness(geometry, material, "corrected").stiffness_N_per_m
    except ValueError:
        corrected = None
    return {"closed_form_N_per_m": plain, "corrected_N_per_m": corrected}


#: the estimate without the cache, for timing it (benchmarks/speed_accuracy.py)
estimate_stiffness_uncached = _estimate_cached.__wrapped__
