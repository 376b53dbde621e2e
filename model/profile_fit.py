"""A bending profile over pressure: one design (d1, d2) fitted by least squares to several
(pressure, bend) points, optionally with an elongation or a tip position at each.

The model is reached through dasper.model.profile_forward.ForwardModel only; docs/model.md
sec. 10.1 states the fit and why it always returns a physically valid design.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dasper.model.profile_forward import (
    BISECTIONS,
    TOLERANCE_DEG,
    TOLERANCE_MM,
    WEIGHT_PER_DEG,
    WEIGHT_PER_MM,
    ForwardModel,
    ProfileUnreachable,
    check_pressure,
    design_diameter_range_mm,
)
from dasper.model.states import invalidating

#: points per axis of the diameter grid the fit starts from
GRID_POINTS = 9


@dataclass(frozen=True)
class ProfilePoint:
    """One target point: the bend (deg, toward the stiffer side, >= 0) at a pressure, and
    optionally the elongation of the centreline or the tip position (lateral, axial), mm."""

    pressure_kPa: float
    bend_angle_deg: float | None = None
    elongation_mm: float | None = None
    tip_mm: tuple[float, float] | None = None
    weight: float = 1.0

    def __post_init__(self) -> None:
        check_pressure("pressure_kPa", self.pressure_kPa)
        if self.bend_angle_deg is None and self.tip_mm is None:
            raise ValueError(f"profile point at {self.pressure_kPa:g} kPa needs bend_angle_deg "
                             "or tip_mm")
        if self.bend_angle_deg is not None and not (math.isfinite(self.bend_angle_deg)
                                                    and self.bend_angle_deg >= 0):
            raise ValueError(f"bend_angle_deg must be >= 0 (toward the stiffer side) "
                             f"(got {self.bend_angle_deg:g} at {self.pressure_kPa:g} kPa)")
        if self.elongation_mm is not None and not math.isfinite(self.elongation_mm):
            raise ValueError(f"elongation_mm must be finite (got {self.elongation_mm!r})")
        if self.tip_mm is not None:
            tip = tuple(float(v) for v in self.tip_mm)
            if len(tip) != 2 or not all(math.isfinite(v) for v in tip) or tip[0] < 0:
                raise ValueError(f"tip_mm must be (lateral >= 0, axial) mm (got {self.tip_mm!r})")
            object.__setattr__(self, "tip_mm", tip)
        if not (math.isfinite(self.weight) and self.weight > 0):
            raise ValueError(f"weight must be > 0 (got {self.weight:g} at "
                             f"{self.pressure_kPa:g} kPa)")

    def terms(self) -> list[tuple[str, float, float]]:
        """(quantity, target, weight per unit) of each residual this point contributes."""
        out = []
        if self.bend_angle_deg is not None:
            out.append(("bend_angle_deg", self.bend_angle_deg, self.weight * WEIGHT_PER_DEG))
        if self.elongation_mm is not None:
            out.append(("elongation_mm", self.elongation_mm, self.weight * WEIGHT_PER_MM))
        if self.tip_mm is not None:
            out.append(("tip_lateral_mm", self.tip_mm[0], self.weight * WEIGHT_PER_MM))
            out.append(("tip_axial_mm", self.tip_mm[1], self.weight * WEIGHT_PER_MM))
        return out


def _quantity(state: Any, name: str) -> float:
    if name == "tip_lateral_mm":
        return float(state.tip_mm[0])
    if name == "tip_axial_mm":
        return float(state.tip_mm[1])
    return float(getattr(state, name))


@dataclass(frozen=True)
class PointResidual:
    """Predicted minus target of one quantity at one point, and its bound."""

    pressure_kPa: float
    quantity: str
    target: float
    predicted: float
    residual: float
    tolerance: float
    reachable: tuple[float, float]  # range printable designs reach at this pressure

    @property
    def met(self) -> bool:
        return abs(self.residual) <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["reachable"] = list(self.reachable)
        d["met"] = self.met
        return d


@dataclass(frozen=True)
class PressureProfileFit:
    """The design that fits a profile over pressure best, and its residual at every point."""

    d1_mm: float
    d2_mm: float
    points: tuple[ProfilePoint, ...]
    states: tuple  # the model's state at each point's pressure
    residuals: tuple[PointResidual, ...]
    cost: float  # sum of (weight * residual)^2, the least-squares objective

    @property
    def met(self) -> bool:
        return all(r.met for r in self.residuals)

    def curve(self, forward: ForwardModel, pressures_kPa: Sequence[float]) -> tuple:
        """States of the fitted design at other pressures (the predicted curve)."""
        return forward.states(self.d1_mm, self.d2_mm, pressures_kPa)

    def to_dict(self) -> dict[str, Any]:
        return {"d1_mm": self.d1_mm, "d2_mm": self.d2_mm, "cost": self.cost, "met": self.met,
                "weights": {"per_deg": WEIGHT_PER_DEG, "per_mm": WEIGHT_PER_MM},
                "points": [r.to_dict() for r in self.residuals]}


def fit_pressure_profile(
    points: Sequence[ProfilePoint],
    forward: ForwardModel,
    stiffer_side: int = 2,
    tolerance_deg: float = TOLERANCE_DEG,
    tolerance_mm: float = TOLERANCE_MM,
    d_range_mm: tuple[float, float] | None = None,
) -> PressureProfileFit:
    """Strand diameters (d1, d2) whose bend over pressure fits the target points best.

    Weighted least squares over the points,

    .. math:: \\min_{d_1, d_2} \\sum_i \\sum_q \\left(w_i w_q (y_{iq}(d_1, d_2) - t_{iq})\\right)^2

    with y the model's bend angle (deg), elongation or tip coordinates (mm) at the point's
    pressure, w_q = WEIGHT_PER_DEG or WEIGHT_PER_MM and w_i the point's weight. The stiffer
    side is `stiffer_side` (the bend is toward it). A coarse grid over the printable
    triangle d_soft <= d_stiff gives the start of a bounded trust-region solve.

    The fit is always a physically valid design: when the least-squares optimum is invalid
    (past a strain limit), the nearest valid design on the way to it is taken instead.
    Raises ProfileUnreachable when a residual exceeds its tolerance: the message names the
    points out of reach, what valid printable designs reach at each of their pressures, and
    the nearest valid reachable curve (the fit, kept in `.nearest`).
    """
    from scipy.optimize import least_squares

    pts = tuple(points)
    if not pts:
        raise ValueError("profile must have at least one point (got none)")
    if stiffer_side not in (1, 2):
        raise ValueError(f"stiffer_side must be 1 or 2 (got {stiffer_side!r})")
    pressures = sorted({p.pressure_kPa for p in pts})
    if len(pressures) != len(pts):
        raise ValueError("profile points must have distinct pressures (got a repeated one)")
    dmin, dmax = d_range_mm or design_diameter_range_mm(
        forward.actuator.lattice.radius_mm, forward.actuator.lattice.alpha_deg)
    terms = [(p, q, t, w) for p in pts for (q, t, w) in p.terms()]
    tol = {q: (tolerance_deg if q.endswith("_deg") else tolerance_mm) for _, q, _, _ in terms}

    def pair(soft: float, stiff: float) -> tuple[float, float]:
        return (stiff, soft) if stiffer_side == 1 else (soft, stiff)

    def predicted(states: Sequence) -> NDArray:
        by_p = {s.pressure_kPa: s for s in states}
        return np.array([_quantity(by_p[p.pressure_kPa], q) for p, q, _, _ in terms])

    target = np.array([t for _, _, t, _ in terms])
    weight = np.array([w for _, _, _, w in terms])
    g = np.linspace(dmin, dmax, GRID_POINTS)
    grid = [(soft, stiff) for i, soft in enumerate(g) for stiff in g[i:]]
    designs = [pair(*x) for x in grid]
    rows = [forward.states(d1, d2, pressures) for d1, d2 in designs]
    values_arr = np.array([predicted(st) for st in rows])
    valid_arr = np.array([all(s.valid for s in st) for st in rows])
    if not valid_arr.any():
        raise ProfileUnreachable("no printable design gives a valid state at the profile's "
                                 f"pressures {', '.join(f'{p:g}' for p in pressures)} kPa")
    cost0 = np.where(valid_arr, (((values_arr - target) * weight) ** 2).sum(axis=1), np.inf)
    x0 = np.array(grid[int(np.argmin(cost0))])

    def resid(x: NDArray) -> NDArray:
        return (predicted(forward.states(*pair(x[0], x[1]), pressures)) - target) * weight

    sol = least_squares(resid, x0, bounds=([dmin, dmin], [dmax, dmax]), x_scale=0.1,
                        diff_step=1e-6, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    x, invalid_note = sol.x, ""
    states = forward.states(*pair(x[0], x[1]), pressures)
    bad_states = [s for s in states if not s.valid]
    if bad_states:
        # The least squares does not see validity, so its optimum can lie past a strain
        # limit. The nearest VALID curve is then looked for on the segment from the best
        # valid grid design x0 to that optimum: bisection on validity gives the last valid
        # point, kept if it fits better than x0 (validity may not be convex, so both ends
        # are checked, never assumed).
        s = bad_states[0]
        invalid_note = (f"; the closer fit d1 {pair(x[0], x[1])[0]:.3g} mm, d2 "
                        f"{pair(x[0], x[1])[1]:.3g} mm is physically invalid at "
                        f"{s.pressure_kPa:g} kPa: {invalidating(s)[0]}")
        lo_t, hi_t = 0.0, 1.0
        for _ in range(BISECTIONS):
            t = 0.5 * (lo_t + hi_t)
            xt = x0 + t * (sol.x - x0)
            if all(st.valid for st in forward.states(*pair(xt[0], xt[1]), pressures)):
                lo_t = t
            else:
                hi_t = t
        xb = x0 + lo_t * (sol.x - x0)
        x = xb if float(np.sum(resid(xb) ** 2)) <= float(np.sum(resid(x0) ** 2)) else x0
        states = forward.states(*pair(x[0], x[1]), pressures)
        if not all(st.valid for st in states):
            raise ArithmeticError("the nearest valid profile fit is not valid when evaluated "
                                  "again (the model is not deterministic)")
    d1, d2 = pair(float(x[0]), float(x[1]))
    pred = predicted(states)
    by_p = {s.pressure_kPa: s for s in states}
    # what valid designs reach at each point: the valid grid designs and the fit (itself
    # valid), so the range never leaves out the nearest curve it is reported with
    lo = np.minimum(np.where(valid_arr[:, None], values_arr, np.inf).min(axis=0), pred)
    hi = np.maximum(np.where(valid_arr[:, None], values_arr, -np.inf).max(axis=0), pred)
    residuals = tuple(
        PointResidual(p.pressure_kPa, q, t, float(y), float(y - t), tol[q], (float(a), float(b)))
        for (p, q, t, _), y, a, b in zip(terms, pred, lo, hi, strict=True))
    fit = PressureProfileFit(d1, d2, pts, tuple(by_p[p.pressure_kPa] for p in pts), residuals,
                             float(np.sum(((pred - target) * weight) ** 2)))
    if not fit.met:
        raise ProfileUnreachable(_describe_miss(fit, dmin, dmax) + invalid_note, fit)
    return fit


def _unit(q: str) -> str:
    return "deg" if q.endswith("_deg") else "mm"


def _label(q: str) -> str:
    return q.replace("_deg", "").replace("_mm", "").replace("_", " ")


def _describe_miss(fit: PressureProfileFit, dmin: float, dmax: float) -> str:
    parts = []
    for r in fit.residuals:
        if r.met:
            continue
        u = _unit(r.quantity)
        alone = r.reachable[0] - r.tolerance <= r.target <= r.reachable[1] + r.tolerance
        why = ("reachable alone, not together with the other points" if alone else
               f"printable designs reach {r.reachable[0]:.3g}..{r.reachable[1]:.3g} {u} there")
        parts.append(f"{_label(r.quantity)} {r.target:g} {u} at {r.pressure_kPa:g} kPa is out of "
                     f"reach by {r.residual:+.3g} {u} (tolerance {r.tolerance:g} {u}; {why})")
    curve = ", ".join(f"{_label(r.quantity)} {r.predicted:.3g} {_unit(r.quantity)} at "
                      f"{r.pressure_kPa:g} kPa" for r in fit.residuals)
    return (f"profile {'; '.join(parts)}; the nearest reachable curve (printable d "
            f"{dmin:g}..{dmax:g} mm) is d1 {fit.d1_mm:.3g} mm, d2 {fit.d2_mm:.3g} mm: {curve}")
