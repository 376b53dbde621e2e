"""Inverse design of the strand diameters from bending targets (docs/model.md sec. 9.5), on the
forward model of model/actuation.py: a grid bracket then Brent for one free diameter, the
nearest grid point then bounded least squares for two.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dasper.model.actuation import simulate, sweep
from dasper.model.balance import DEFAULT_LATTICE_LAW, ActuationModel
from dasper.model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    MAX_PRESSURE_KPA,
    STRANDS,
    Material,
    Silicone,
)
from dasper.model.equilibrium import RESIDUAL_TOL, check_pressures, newton, solve_equilibrium
from dasper.model.geometry import Actuator
from dasper.model.states import ActuationState, invalidating, shape_quantities, strains, validity


class _Forward:
    """Forward evaluations at one pressure, warm-started from the nearest solved design."""

    def __init__(self, actuator: Actuator, pressure_kPa: float, silicone, resin,
                 stiffness_scale: tuple[float, float] = (1.0, 1.0),
                 lattice_law: str = DEFAULT_LATTICE_LAW, strand_model: str = "full"):
        self.act, self.P, self.silicone, self.resin = actuator, pressure_kPa, silicone, resin
        self.scale = stiffness_scale
        self.law = lattice_law
        self.strands = strand_model
        self._seed: tuple[NDArray, NDArray, NDArray, NDArray] | None = None

    def grid(self, d1: NDArray, d2: NDArray) -> dict[str, NDArray]:
        out = sweep(d1, d2, [self.P], self.act, silicone=self.silicone, resin=self.resin,
                    stiffness_scale=self.scale, lattice_law=self.law, strand_model=self.strands)
        out = {k: (v[0] if k != "pressure_kPa" else v) for k, v in out.items()}
        self._seed = (np.ravel(np.broadcast_to(d1, out["stretch_centre"].shape)),
                      np.ravel(np.broadcast_to(d2, out["stretch_centre"].shape)),
                      out["stretch_centre"].ravel(), out["theta_per_mm"].ravel())
        return out

    def at(self, d1: float, d2: float) -> dict[str, float]:
        m = ActuationModel.of(self.act, np.array([d1]), np.array([d2]), self.silicone,
                              self.resin, self.scale, self.law, self.strands)
        a0, b0 = np.ones(1), np.zeros(1)
        if self._seed is not None:
            s1, s2, sa, sb = self._seed
            k = int(np.argmin((s1 - d1) ** 2 + (s2 - d2) ** 2))
            a0, b0 = sa[k:k + 1], sb[k:k + 1]
        a, b, res, _, _ = newton(m, a0, b0, np.array([self.P]))
        if not res[0] < RESIDUAL_TOL:  # the warm start is always safe, but be sure
            sol = solve_equilibrium(m, [self.P])
            a, b, res = sol["stretch_centre"][0], sol["theta_per_mm"][0], sol["residual"][0]
        out = {"stretch_centre": a, "theta_per_mm": b, "residual": res,
               "converged": res < RESIDUAL_TOL}
        out.update(shape_quantities(a, b, m.L_mm))
        out.update(strains(m, a, b, self.P))
        out["valid"] = validity(m, np.array([self.P]), out)
        return {k: (float(v[0]) if np.ndim(v) else float(v)) for k, v in out.items()}


@dataclass(frozen=True)
class InverseResult:
    """Strand diameters that reach the targets, and what they achieve."""

    pressure_kPa: float  # the question: these targets at this pressure
    targets: dict[str, Any]
    d1_mm: float  # the answer, and the state it reaches
    d2_mm: float
    state: ActuationState
    residual: float  # largest relative mismatch of an achieved value to its target

    def to_dict(self) -> dict[str, Any]:
        s = self.state
        return {
            "d1_mm": self.d1_mm, "d2_mm": self.d2_mm, "pressure_kPa": self.pressure_kPa,
            "targets": dict(self.targets),
            "bend_angle_deg": s.bend_angle_deg, "bend_radius_mm": s.bend_radius_mm,
            "elongation_mm": s.elongation_mm, "tip_mm": list(s.tip_mm),
            "residual": self.residual, "model_residual": s.residual,
            "converged": s.converged, "warnings": list(s.warnings),
        }


def _positive(name: str, v: float | None, allow_zero: bool = False) -> None:
    if v is None:
        return
    ok = math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        raise ValueError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0 "
                         f"(got {v:g})")


def _fmt_range(lo: float, hi: float, unit: str) -> str:
    return f"{lo:.3g}..{hi:.3g} {unit}"


def inverse_design(
    pressure_kPa: float,
    *,
    bend_angle_deg: float | None = None,
    bend_radius_mm: float | None = None,
    elongation_mm: float | None = None,
    tip_mm: Sequence[float] | None = None,
    d1_mm: float | None = None,
    d2_mm: float | None = None,
    actuator: Actuator | None = None,
    stiffer_side: int = 2,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    d_min_mm: float = STRANDS.min_diameter_mm.value,
    d_max_mm: float = STRANDS.max_diameter_mm.value,
    rtol: float = 1e-9,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
    lattice_law: str = DEFAULT_LATTICE_LAW,
    strand_model: str = "full",
) -> InverseResult:
    """Strand diameters (d1, d2) in d_min..d_max that reach bending targets at `pressure_kPa`.

    - bend_angle_deg or bend_radius_mm alone: one diameter is fixed (d2 by default, or the one
      given, at the actuator's value when neither is given) and the other is found. The branch
      where the free side is the softer one (bending toward the fixed side) is tried first.
    - bend_angle_deg or bend_radius_mm with elongation_mm, or tip_mm = (lateral, axial): both
      diameters are found, with `stiffer_side` (default 2, as the paper's d1 < d2) the stiffer.

    Raises UnreachableTarget (a ValueError) naming what printable diameters reach at this
    pressure when no valid state meets the targets, ValueError for inconsistent input.
    """
    from dasper.model.stiffness import UnreachableTarget

    act = actuator if actuator is not None else Actuator()
    P = float(check_pressures(pressure_kPa)[0])
    if P <= 0:
        raise ValueError(f"pressure_kPa must be > 0 for a bending target (got {P:g})")
    if P > MAX_PRESSURE_KPA.value:
        raise ValueError(f"pressure_kPa must be <= the model's limit {MAX_PRESSURE_KPA.value:g} "
                         f"kPa (got {P:g})")
    _positive("bend_angle_deg", bend_angle_deg)
    _positive("bend_radius_mm", bend_radius_mm)
    _positive("elongation_mm", elongation_mm)
    if stiffer_side not in (1, 2):
        raise ValueError(f"stiffer_side must be 1 or 2 (got {stiffer_side!r})")
    if not 0 < d_min_mm < d_max_mm:
        raise ValueError(f"d_min_mm must be in (0, d_max_mm) (got {d_min_mm:g}, {d_max_mm:g})")
    shape_targets = [t for t in (bend_angle_deg, bend_radius_mm, tip_mm) if t is not None]
    if len(shape_targets) != 1:
        raise ValueError("give exactly one of bend_angle_deg, bend_radius_mm, tip_mm")
    if tip_mm is not None:
        if elongation_mm is not None:
            raise ValueError("elongation_mm cannot be combined with tip_mm (the tip fixes it)")
        tip = tuple(float(v) for v in tip_mm)
        if len(tip) != 2 or not all(math.isfinite(v) for v in tip) or tip[0] < 0 or tip[1] <= 0:
            raise ValueError(f"tip_mm must be (lateral >= 0, axial > 0) mm (got {tip_mm!r})")
    for name, d in (("d1_mm", d1_mm), ("d2_mm", d2_mm)):
        if d is not None and not (math.isfinite(d) and d_min_mm <= d <= d_max_mm):
            raise ValueError(f"{name} must be a printable diameter in {d_min_mm:g}..{d_max_mm:g}"
                             f" mm (got {d:g})")
    two_d = tip_mm is not None or elongation_mm is not None
    if d1_mm is not None and d2_mm is not None:
        raise ValueError("d1_mm and d2_mm are both fixed: nothing to solve (give at most one)")
    if two_d and (d1_mm is not None or d2_mm is not None):
        raise ValueError("two targets need both diameters free: do not fix d1_mm or d2_mm")

    if lattice_law == "reduced":
        # the law's table spans strand fill 0.06..0.97 (0.97: strands of adjacent layers all
        # but touching, past the printable slit): search only the diameters it covers
        from dasper.model.reduced_law import LawRangeError, law_diameter_range_mm, law_range

        lat = act.lattice
        a_lo, a_hi = law_range("alpha_deg")
        if not a_lo <= lat.alpha_deg <= a_hi:
            raise LawRangeError(f"alpha_deg must be in the reduced law's range {a_lo:g}..{a_hi:g}"
                                f" deg (got {lat.alpha_deg:g})", "alpha_deg", lat.alpha_deg,
                                a_lo, a_hi)
        law_lo, law_hi = law_diameter_range_mm(lat.radius_mm, lat.alpha_deg)
        if law_hi <= d_min_mm or law_lo >= d_max_mm:
            u_lo, u_hi = law_range("fill")
            # the fill of the printable strand nearest the table: even it is outside
            d_near = d_min_mm if law_hi <= d_min_mm else d_max_mm
            raise LawRangeError(f"the reduced law covers strands of {law_lo:.3g}..{law_hi:.3g} mm "
                                f"at this lattice, none in d_min_mm..d_max_mm {d_min_mm:g}.."
                                f"{d_max_mm:g}", "fill", d_near * u_lo / law_lo, u_lo, u_hi)
        for name, d in (("d1_mm", d1_mm), ("d2_mm", d2_mm)):
            if d is not None and d > law_hi * (1 + 1e-9):
                raise ValueError(f"{name} must be at most {law_hi:.4g} mm, where the reduced "
                                 f"law's table ends (got {d:g})")
            if d is not None and d < law_lo * (1 - 1e-9):
                raise ValueError(f"{name} must be at least {law_lo:.4g} mm, where the reduced "
                                 f"law's table starts (got {d:g})")
        d_min_mm, d_max_mm = max(d_min_mm, law_lo), min(d_max_mm, law_hi)
    fwd = _Forward(act, P, silicone, resin, stiffness_scale, lattice_law, strand_model)
    targets: dict[str, Any] = {}
    if bend_angle_deg is not None:
        targets["bend_angle_deg"] = bend_angle_deg
    if bend_radius_mm is not None:
        targets["bend_radius_mm"] = bend_radius_mm
    if elongation_mm is not None:
        targets["elongation_mm"] = elongation_mm
    if tip_mm is not None:
        targets["tip_mm"] = list(tip)

    if not two_d:
        d1, d2 = _inverse_1d(fwd, bend_angle_deg, bend_radius_mm, d1_mm, d2_mm, act,
                             d_min_mm, d_max_mm, rtol, UnreachableTarget)
    else:
        d1, d2 = _inverse_2d(fwd, targets, stiffer_side, d_min_mm, d_max_mm, rtol,
                             UnreachableTarget)
    result = simulate(dataclasses.replace(act, d1_mm=d1, d2_mm=d2), [P], silicone, resin,
                      stiffness_scale, lattice_law=lattice_law, strand_model=strand_model)
    state = result.states[0]
    mism = []
    for k, v in targets.items():
        if k == "tip_mm":
            scale = max(abs(v[0]), abs(v[1]))
            mism.append(max(abs(state.tip_mm[0] - v[0]), abs(state.tip_mm[1] - v[1])) / scale)
        else:
            got = getattr(state, k)
            mism.append(abs(got - v) / abs(v))
    if not state.valid:
        raise UnreachableTarget(
            f"{_describe(targets, P)} is reached only by a physically invalid state "
            f"(d1 {d1:.4g} mm, d2 {d2:.4g} mm): {'; '.join(invalidating(state))}"
        )
    return InverseResult(pressure_kPa=P, targets=targets, d1_mm=d1, d2_mm=d2, state=state,
                         residual=float(max(mism)))


def _describe(targets: dict[str, Any], P: float) -> str:
    parts = []
    for k, v in targets.items():
        if k == "tip_mm":
            parts.append(f"tip ({v[0]:g}, {v[1]:g}) mm")
        else:
            parts.append(f"{k.replace('_deg', '').replace('_mm', '').replace('_', ' ')} "
                         f"{v:g} {'deg' if k.endswith('_deg') else 'mm'}")
    return f"{' and '.join(parts)} at {P:g} kPa"


#: grid of the free diameter(s) the inverse brackets its roots on
GRID_1D = 49
GRID_2D = 25


def _inverse_1d(fwd, angle, radius, d1_fixed, d2_fixed, act, dmin, dmax, rtol, Unreachable):
    """One free diameter: bracket on a grid, then Brent on the bend angle or the curvature."""
    from scipy.optimize import brentq

    free = 2 if d1_fixed is not None else 1  # d2 is fixed unless d1 is given
    fixed_value = (d2_fixed if d2_fixed is not None else act.d2_mm) if free == 1 else d1_fixed
    if not dmin <= fixed_value <= dmax:
        raise ValueError(f"d{3 - free}_mm must be a printable diameter in {dmin:g}..{dmax:g} mm "
                         f"(got {fixed_value:g})")
    grid = np.linspace(dmin, dmax, GRID_1D)
    grid = np.unique(np.concatenate([grid, [fixed_value]]))
    pair = (grid, np.full_like(grid, fixed_value)) if free == 1 else (
        np.full_like(grid, fixed_value), grid)
    g = fwd.grid(*pair)

    if angle is not None:
        def value(o):  # deg
            return o["bend_angle_deg"]
        target = angle
    else:
        def value(o):  # centreline curvature 1/mm, regular through straight
            return np.abs(o["theta_per_mm"]) / o["stretch_centre"]
        target = 1.0 / radius
    vals = value(g)
    valid = g["valid"]

    def at(d):
        o = fwd.at(*((d, fixed_value) if free == 1 else (fixed_value, d)))
        return value(o) - target

    # branch order: free side softer first (free < fixed), then stiffer
    branches = [grid <= fixed_value, grid >= fixed_value]
    for mask in branches:
        idx = np.nonzero(mask & valid)[0]
        f = vals[idx] - target
        # a grid point on the target within round-off (e.g. the printable bound) is the answer
        hit = np.nonzero(np.abs(f) <= 1e-10 * abs(target))[0]
        if hit.size:
            d = float(grid[idx[hit[0]]])
            return (d, fixed_value) if free == 1 else (fixed_value, d)
        for k in range(len(idx) - 1):
            if idx[k + 1] != idx[k] + 1:
                continue
            if f[k] * f[k + 1] < 0:
                d = brentq(at, grid[idx[k]], grid[idx[k + 1]], xtol=1e-12, rtol=rtol * 1e-3)
                return (float(d), fixed_value) if free == 1 else (fixed_value, float(d))
    fixed_name = f"d{3 - free}"
    if valid.any():
        lo, hi = float(vals[valid].min()), float(vals[valid].max())
        if angle is not None:
            reach = _fmt_range(lo, hi, "deg")
        else:
            rmin = 1.0 / hi if hi > 0 else math.inf
            rmax = 1.0 / lo if lo > 0 else math.inf
            reach = "bend radius " + (f"{rmin:.3g} mm..straight" if not math.isfinite(rmax)
                                      else _fmt_range(rmin, rmax, "mm"))
    else:
        reach = "no valid state"
    what = (f"bend angle {angle:g} deg" if angle is not None else f"bend radius {radius:g} mm")
    raise Unreachable(
        f"{what} at {fwd.P:g} kPa is out of reach: with {fixed_name} {fixed_value:g} mm fixed, "
        f"printable d{free} {dmin:g}..{dmax:g} mm reach {reach}"
    )


def _inverse_2d(fwd, targets, stiffer_side, dmin, dmax, rtol, Unreachable):
    """Both diameters: nearest grid point, then bounded least squares in (d_soft, d_stiff)."""
    from scipy.optimize import least_squares

    g1 = np.linspace(dmin, dmax, GRID_2D)
    soft, stiff = np.meshgrid(g1, g1, indexing="ij")
    keep = soft <= stiff
    soft, stiff = soft[keep], stiff[keep]

    def pair(s, t):
        return (s, t) if stiffer_side == 2 else (t, s)

    g = fwd.grid(*pair(soft, stiff))

    def outputs(o) -> NDArray:
        vals = []
        for k in targets:
            if k == "bend_angle_deg":
                vals.append(np.asarray(o["bend_angle_deg"]))
            elif k == "bend_radius_mm":
                # curvature keeps the straight designs finite
                vals.append(np.asarray(np.abs(o["theta_per_mm"]) / o["stretch_centre"]))
            elif k == "elongation_mm":
                vals.append(np.asarray(o["elongation_mm"]))
            else:
                vals.append(np.asarray(np.abs(o["tip_x_mm"])))
                vals.append(np.asarray(o["tip_z_mm"]))
        return np.stack(vals, axis=-1)

    tvec = []
    for k, v in targets.items():
        if k == "bend_radius_mm":
            tvec.append(1.0 / v)
        elif k == "tip_mm":
            tvec.extend(v)
        else:
            tvec.append(v)
    tvec = np.array(tvec)
    G = outputs(g)
    span = np.ptp(G[g["valid"]], axis=0) if g["valid"].any() else np.ones(len(tvec))
    span = np.where(span > 0, span, 1.0)
    dist = np.where(g["valid"], np.linalg.norm((G - tvec) / span, axis=-1), np.inf)
    k0 = int(np.argmin(dist))

    def resid(x):
        o = fwd.at(*pair(x[0], x[1]))
        return (outputs({k: np.array(v) for k, v in o.items()}) - tvec) / span

    x0 = np.array([soft[k0], stiff[k0]])
    sol = least_squares(resid, x0, bounds=([dmin, dmin], [dmax, dmax]), x_scale=0.1,
                        xtol=1e-14, ftol=1e-14, gtol=1e-14, diff_step=1e-7)
    mism = np.abs(sol.fun) * span / np.maximum(np.abs(tvec), 1e-12)
    if np.all(np.isfinite(mism)) and mism.max() < 1e3 * rtol:
        s, t = float(sol.x[0]), float(sol.x[1])
        return pair(s, t)
    # say what is reachable, per target, over the valid printable designs
    names = []
    for k in targets:
        if k == "tip_mm":
            names += [("tip lateral", "mm"), ("tip axial", "mm")]
        elif k == "bend_radius_mm":
            names.append(("curvature", "1/mm"))
        else:
            names.append((k.replace("_deg", "").replace("_mm", "").replace("_", " "),
                          "deg" if k.endswith("_deg") else "mm"))
    if g["valid"].any():
        Gv = G[g["valid"]]
        ranges = ", ".join(f"{n} {_fmt_range(Gv[:, i].min(), Gv[:, i].max(), u)}"
                           for i, (n, u) in enumerate(names))
    else:
        ranges = "no valid state"
    # the nearest design offered must be one the ranges above speak of: the least squares may
    # end on an invalid state (thin strands past the radial-strain limit), and then the
    # nearest valid grid design is the answer
    x_near = sol.x
    if g["valid"].any() and not bool(np.all(fwd.at(*pair(sol.x[0], sol.x[1]))["valid"])):
        x_near = np.array([soft[k0], stiff[k0]])
    near = resid(x_near) * span + tvec
    nearest = ", ".join(f"{n} {near[i]:.3g} {u}" for i, (n, u) in enumerate(names))
    raise Unreachable(
        f"{_describe(targets, fwd.P)} is out of reach: printable diameters {dmin:g}..{dmax:g} mm"
        f" reach {ranges} (not every combination); the nearest is {nearest} at "
        f"d1 {pair(*x_near)[0]:.3g} mm, d2 {pair(*x_near)[1]:.3g} mm"
    )
