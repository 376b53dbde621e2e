"""Bending-profile designs for the pipeline and the CLI: read a profile target from the spec
(`[target] profile`, `[[target.zones]]`, `centreline_mm`) or `--profile`, solve it with
model/profile.py, and draw its pictures (bend over pressure, centreline target vs predicted).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from model.constants import MAX_PRESSURE_KPA, PAPER, Material, Silicone
from model.geometry import Actuator
from model.profile import (
    TOLERANCE_DEG,
    TOLERANCE_MM,
    WEIGHT_PER_DEG,
    WEIGHT_PER_MM,
    ForwardModel,
    LengthProfile,
    PressureProfileFit,
    ProfilePoint,
    Zone,
    design_centreline,
    design_zones,
    fit_pressure_profile,
    zones_from_centreline,
)

#: the [target] keys that make a profile target, and the keys a profile target may also use
PROFILE_KEYS = ("profile", "zones", "centreline_mm")
PROFILE_OPTIONS = ("zone_lengths_mm", "profile_tolerance_deg", "profile_tolerance_mm")
#: the other [target] keys a profile target reads: its working pressure (zones), the stiffer
#: side (over pressure) and the base diameter (zones)
TARGET_KEYS = ("pressure_kPa", "fixed_side", "fixed_d_mm")
ZONE_KEYS = ("length_mm", "bend_angle_deg", "curvature_per_mm", "elongation_mm", "name")
POINT_KEYS = ("pressure_kPa", "bend_angle_deg", "elongation_mm", "tip_mm", "weight")


@dataclass(frozen=True)
class ProfileTarget:
    """A parsed profile target. kind "pressure": `points`; kind "zones": `zones` at
    `pressure_kPa` (from `centreline_mm` when `centreline` is set)."""

    kind: str
    points: tuple[ProfilePoint, ...] = ()
    zones: tuple[Zone, ...] = ()
    pressure_kPa: float | None = None
    centreline: tuple[tuple[float, float], ...] | None = None
    stiffer_side: int = 2
    base_diameter_mm: float = PAPER.d2_mm
    tolerance_deg: float = TOLERANCE_DEG
    tolerance_mm: float = TOLERANCE_MM

    @property
    def length_mm(self) -> float | None:
        return float(sum(z.length_mm for z in self.zones)) if self.zones else None


def profile_kind(target: dict[str, Any]) -> str | None:
    """"pressure", "zones" or None (not a profile target) from a raw [target] table."""
    if "profile" in target:
        return "pressure"
    if "zones" in target or "centreline_mm" in target:
        return "zones"
    return None


def _number(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{where} must be a finite number (got {v!r})")
    return float(v)


def _point(where: str, row: Any) -> ProfilePoint:
    if isinstance(row, dict):
        bad = sorted(set(row) - set(POINT_KEYS))
        if bad:
            raise ValueError(f"{where}: unknown key {bad[0]!r} (known: {', '.join(POINT_KEYS)})")
        if "pressure_kPa" not in row:
            raise ValueError(f"{where}: pressure_kPa is required")
        kw: dict[str, Any] = {}
        for k in POINT_KEYS:
            if k in row:
                kw[k] = (tuple(_number(f"{where}.{k}", x) for x in row[k]) if k == "tip_mm"
                         else _number(f"{where}.{k}", row[k]))
        if "tip_mm" in kw and len(kw["tip_mm"]) != 2:
            raise ValueError(f"{where}.tip_mm must be [lateral, axial] (got {row['tip_mm']!r})")
    elif isinstance(row, (list, tuple)) and len(row) in (2, 3):
        vals = [_number(f"{where}[{i}]", x) for i, x in enumerate(row)]
        kw = {"pressure_kPa": vals[0], "bend_angle_deg": vals[1]}
        if len(vals) == 3:
            kw["elongation_mm"] = vals[2]
    else:
        raise ValueError(f"{where} must be [pressure_kPa, bend_angle_deg] or "
                         f"[pressure_kPa, bend_angle_deg, elongation_mm] or a table "
                         f"(got {row!r})")
    try:
        return ProfilePoint(**kw)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _zone(where: str, row: Any, index: int) -> Zone:
    if not isinstance(row, dict):
        raise ValueError(f"{where} must be a table with length_mm and bend_angle_deg or "
                         f"curvature_per_mm (got {row!r})")
    bad = sorted(set(row) - set(ZONE_KEYS))
    if bad:
        raise ValueError(f"{where}: unknown key {bad[0]!r} (known: {', '.join(ZONE_KEYS)})")
    if "length_mm" not in row:
        raise ValueError(f"{where}: length_mm is required")
    kw: dict[str, Any] = {k: _number(f"{where}.{k}", row[k]) for k in ZONE_KEYS
                          if k in row and k != "name"}
    name = row.get("name", f"zone {index + 1}")
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"{where}.name must be a non-empty string (got {name!r})")
    try:
        return Zone(name=name, **kw)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def parse_profile_target(target: dict[str, Any], where: str = "[target]") -> ProfileTarget:
    """Read a profile target from a raw [target] table; ValueError naming the key."""
    kind = profile_kind(target)
    if kind is None:
        raise ValueError(f"{where} has none of {', '.join(PROFILE_KEYS)}")
    given = [k for k in PROFILE_KEYS if k in target]
    if len(given) != 1:
        raise ValueError(f"{where}: give one of {', '.join(PROFILE_KEYS)} (got "
                         f"{', '.join(given)})")
    clash = [k for k in ("bend_angle_deg", "bend_radius_mm", "elongation_mm", "tip_mm",
                         "d1_mm", "d2_mm", "stiffness_N_per_m", "half_stiffness_N_per_m")
             if target.get(k) is not None]
    if clash:
        raise ValueError(f"{where}.{clash[0]} cannot be combined with {given[0]} (a profile "
                         "target sets the bend itself)")
    common: dict[str, Any] = {}
    for key, name in (("profile_tolerance_deg", "tolerance_deg"),
                      ("profile_tolerance_mm", "tolerance_mm")):
        if target.get(key) is not None:
            v = _number(f"{where}.{key}", target[key])
            if not v > 0:
                raise ValueError(f"{where}.{key} must be > 0 (got {v:g})")
            common[name] = v
    side = target.get("fixed_side", 2)
    if side not in (1, 2) or isinstance(side, bool):
        raise ValueError(f"{where}.fixed_side must be 1 or 2 (got {side!r})")
    base = target.get("fixed_d_mm")
    base = PAPER.d2_mm if base is None else _number(f"{where}.fixed_d_mm", base)
    common.update(stiffer_side=int(side), base_diameter_mm=base)
    if kind == "pressure":
        rows = target["profile"]
        if not isinstance(rows, list) or not rows:
            raise ValueError(f"{where}.profile must be a non-empty list of points "
                             f"(got {rows!r})")
        if target.get("pressure_kPa") is not None:
            raise ValueError(f"{where}.pressure_kPa cannot be combined with profile (each "
                             "point has its pressure)")
        pts = tuple(_point(f"{where}.profile[{i}]", r) for i, r in enumerate(rows))
        if len({p.pressure_kPa for p in pts}) != len(pts):
            raise ValueError(f"{where}.profile: two points have the same pressure_kPa")
        return ProfileTarget("pressure", points=pts, **common)
    if target.get("pressure_kPa") is None:
        raise ValueError(f"{where}.pressure_kPa is required with {given[0]} (the working "
                         "pressure of the shape)")
    P = _number(f"{where}.pressure_kPa", target["pressure_kPa"])
    if not 0 < P <= MAX_PRESSURE_KPA.value:
        raise ValueError(f"{where}.pressure_kPa must be in (0, {MAX_PRESSURE_KPA.value:g}] "
                         f"kPa (got {P:g})")
    if "zones" in target:
        rows = target["zones"]
        if not isinstance(rows, list) or not rows:
            raise ValueError(f"{where}.zones must be a non-empty list of tables (got {rows!r})")
        zones = tuple(_zone(f"{where}.zones[{i}]", r, i) for i, r in enumerate(rows))
        return ProfileTarget("zones", zones=zones, pressure_kPa=P, **common)
    pts = target["centreline_mm"]
    lengths = target.get("zone_lengths_mm")
    if not isinstance(lengths, list) or not lengths:
        raise ValueError(f"{where}.zone_lengths_mm is required with centreline_mm: the "
                         "undeformed length of each zone, mm")
    lengths = [_number(f"{where}.zone_lengths_mm[{i}]", v) for i, v in enumerate(lengths)]
    if not isinstance(pts, list) or not all(isinstance(p, list) and len(p) == 2 for p in pts):
        raise ValueError(f"{where}.centreline_mm must be a list of [x, z] points (got {pts!r})")
    cl = tuple((_number(f"{where}.centreline_mm[{i}]", p[0]),
                _number(f"{where}.centreline_mm[{i}]", p[1])) for i, p in enumerate(pts))
    try:
        zones = tuple(zones_from_centreline(cl, lengths))
    except ValueError as exc:
        raise ValueError(f"{where}.centreline_mm: {exc}") from None
    return ProfileTarget("zones", zones=zones, pressure_kPa=P, centreline=cl, **common)


def parse_profile_option(text: str) -> tuple[ProfilePoint, ...]:
    """`--profile 20:5,80:40` (pressure kPa : bend deg [: elongation mm], comma separated)."""
    pts = []
    for i, item in enumerate(str(text).split(",")):
        parts = item.strip().split(":")
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            raise ValueError(f"--profile point {i + 1} {item.strip()!r} must be "
                             "pressure:angle[:elongation] numbers, e.g. 20:5,80:40") from None
        if len(vals) not in (2, 3):
            raise ValueError(f"--profile point {i + 1} {item.strip()!r} must be "
                             "pressure:angle[:elongation], e.g. 20:5,80:40")
        try:
            pts.append(ProfilePoint(vals[0], vals[1], vals[2] if len(vals) == 3 else None))
        except ValueError as exc:
            raise ValueError(f"--profile point {i + 1}: {exc}") from None
    if len({p.pressure_kPa for p in pts}) != len(pts):
        raise ValueError("--profile: two points have the same pressure")
    return tuple(pts)


# ---------------------------------------------------------------------------------------------
# solving


@dataclass(frozen=True)
class ProfileSolution:
    """A solved profile: the fit over pressure or the zones, and the body they make."""

    target: ProfileTarget
    forward: ForwardModel
    fit: PressureProfileFit | None = None
    length: LengthProfile | None = None

    def length_profile(self) -> LengthProfile:
        """The zones' solution (a profile along the length)."""
        if self.length is None:  # solve_profile sets the fit or the zones, never neither
            raise ValueError("a profile over pressure has no zones")
        return self.length

    def pressure_fit(self) -> PressureProfileFit:
        """The fit over pressure (a profile over pressure)."""
        if self.fit is None:
            raise ValueError("a profile along the length has no fit over pressure")
        return self.fit

    @property
    def actuator(self) -> Actuator:
        """The whole body; for zones its d1, d2 are each side's largest (what the lattice's
        collars and the mold are sized for)."""
        if self.fit is not None:
            return dataclasses.replace(self.forward.actuator, d1_mm=self.fit.d1_mm,
                                       d2_mm=self.fit.d2_mm)
        return self.length_profile().actuator

    def graded(self):
        """The graded lattice of the zones (None for a profile over pressure)."""
        if self.length is None:
            return None
        from cad.graded import GradedLattice

        lat = self.length.actuator.lattice
        z = self.length.zones
        return GradedLattice(lat.radius_mm, lat.alpha_deg, tuple(d.layers for d in z),
                             tuple(d.d1_mm for d in z), tuple(d.d2_mm for d in z),
                             tuple(d.name for d in z))

    def summary(self) -> dict[str, Any]:
        t = self.target
        out: dict[str, Any] = {"kind": t.kind, "tolerance_deg": t.tolerance_deg,
                               "tolerance_mm": t.tolerance_mm}
        if self.fit is not None:
            out.update(self.fit.to_dict(), stiffer_side=t.stiffer_side)
        else:
            out.update(self.length_profile().to_dict(), base_diameter_mm=t.base_diameter_mm,
                       target_from="centreline_mm" if t.centreline else "zones")
        return out

    def report_lines(self) -> list[str]:
        """Markdown for the report: the fit's residual per point, or the zones' table."""
        if self.fit is not None:
            f = self.fit
            lines = [f"Profile over pressure: d1 {f.d1_mm:.4g} mm, d2 {f.d2_mm:.4g} mm by "
                     f"least squares (weights {WEIGHT_PER_DEG:g} per deg, {WEIGHT_PER_MM:g} per "
                     f"mm, times each point's weight); cost {f.cost:.3g}.", "",
                     "| pressure kPa | quantity | target | predicted | residual | met |",
                     "|---|---|---|---|---|---|"]
            for r in f.residuals:
                lines.append(f"| {r.pressure_kPa:g} | {r.quantity} | {r.target:.4g} | "
                             f"{r.predicted:.4g} | {r.residual:+.3g} | "
                             f"{'yes' if r.met else 'no'} |")
            return lines
        lp = self.length_profile()
        dev = lp.deviation()
        lines = [f"Profile along the length at {lp.pressure_kPa:g} kPa: {len(lp.zones)} zones "
                 f"on one lattice (alpha used {lp.layout.alpha_used_deg:.4g} deg, layers "
                 f"{lp.layout.layer_spacing_mm:.4g} mm apart); bend > 0 toward side 1 (x > 0).",
                 "", "| zone | layers | length mm | d1 mm | d2 mm | target | predicted angle "
                 "deg | elongation mm | deviation |", "|---|---|---|---|---|---|---|---|---|"]
        for z in lp.zones:
            unit = "deg" if z.zone.bend_angle_deg is not None else "1/mm"
            lines.append(f"| {z.name} | {z.layers} | {z.length_mm:.4g} | {z.d1_mm:.4g} | "
                         f"{z.d2_mm:.4g} | {z.zone.describe()} | {z.angle_deg:.4g} | "
                         f"{z.state.elongation_mm:.4g} | {z.deviation:+.2g} {unit} |")
        tip = lp.predicted.points_mm[-1]
        lines += ["", f"Centreline against the target: largest deviation "
                      f"{dev['max_deviation_mm']:.3g} mm, tip error {dev['tip_error_mm']:.3g} "
                      f"mm; predicted tip ({tip[0]:.4g}, {tip[1]:.4g}) mm."]
        return lines


def solve_profile(target: ProfileTarget, actuator: Actuator, silicone: Silicone | str,
                  resin: Material | str, length_given: bool = False,
                  progress: Callable[[str], None] | None = None) -> ProfileSolution:
    """Solve a profile target on `actuator`'s section. A zones target sets the body length
    (sum of the zones); `length_given` says the spec also set L_mm, which must then agree."""
    if target.kind == "zones":
        L = target.length_mm
        if L is None:  # the spec reader refuses a zones target without zones
            raise ValueError("[target].zones: no zones to set the length")
        if length_given and abs(actuator.L_mm - L) > 1e-9 * L:
            raise ValueError(f"[actuator].L_mm {actuator.L_mm:g} differs from the zones' total "
                             f"length {L:g} mm: leave L_mm out or make them agree")
        cap = min(actuator.cap_mm, 0.5 * L)
        try:
            actuator = dataclasses.replace(actuator, L_mm=L, cap_mm=cap)
        except ValueError as exc:
            raise ValueError(f"[target].zones: {exc}") from None
    fwd = ForwardModel(actuator, silicone, resin)
    if target.kind == "pressure":
        if progress:
            progress(f"profile over pressure: fitting d1, d2 to {len(target.points)} points")
        fit = fit_pressure_profile(target.points, fwd, target.stiffer_side,
                                   target.tolerance_deg, target.tolerance_mm)
        return ProfileSolution(target, fwd, fit=fit)
    if target.pressure_kPa is None:  # the spec reader asks a length profile for its pressure
        raise ValueError("[target].pressure_kPa: a profile along the length needs its pressure")
    if target.centreline is not None:
        length = design_centreline(target.centreline, [z.length_mm for z in target.zones],
                                   target.pressure_kPa, fwd, target.base_diameter_mm, progress)
    else:
        length = design_zones(target.zones, target.pressure_kPa, fwd, target.base_diameter_mm,
                              target.tolerance_deg, target.tolerance_mm, progress=progress)
    return ProfileSolution(target, fwd, length=length)


# ---------------------------------------------------------------------------------------------
# pictures


def _figure(size: tuple[float, float]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def plot_pressure_profile(fit: PressureProfileFit, forward: ForwardModel, path: Path,
                          pressures_kPa: Sequence[float] = ()) -> None:
    """Bend angle (and elongation, when targeted) over pressure: the target points and the
    fitted design's predicted curve."""
    top = max([p.pressure_kPa for p in fit.points] + list(pressures_kPa) + [10.0])
    grid = np.linspace(0.0, min(top, MAX_PRESSURE_KPA.value), 41)
    states = fit.curve(forward, [float(p) for p in grid])
    with_elong = any(p.elongation_mm is not None for p in fit.points)
    fig = _figure((9.0 if with_elong else 6.0, 4.5))
    axes = [fig.add_subplot(1, 2 if with_elong else 1, k + 1) for k in range(2 if with_elong
                                                                              else 1)]
    panels = [("bend_angle_deg", "bend angle (deg), toward the stiffer side",
               [s.bend_angle_deg for s in states])]
    if with_elong:
        panels.append(("elongation_mm", "elongation (mm)", [s.elongation_mm for s in states]))
    for ax, (q, label, ys) in zip(axes, panels, strict=True):
        ax.plot(grid, ys, color="C0", lw=1.6,
                label=f"predicted, d1 {fit.d1_mm:.3g} mm, d2 {fit.d2_mm:.3g} mm")
        rs = [r for r in fit.residuals if r.quantity == q]
        ax.plot([r.pressure_kPa for r in rs], [r.target for r in rs], "o", mfc="none",
                color="C3", ms=8, label="target")
        for r in rs:
            ax.annotate(f"{r.residual:+.2g}", (r.pressure_kPa, r.target), fontsize=7,
                        xytext=(5, -10), textcoords="offset points")
        ax.set_xlabel("pressure (kPa gauge)")
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_title("bend over pressure: target points, predicted curve (residuals)",
                      fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def plot_centreline(length: LengthProfile, path: Path, pressures_kPa: Sequence[float]) -> None:
    """Left: target and predicted centreline at the working pressure, zone ends marked.
    Right: the predicted centreline at each of `pressures_kPa`."""
    from matplotlib import colormaps

    fig = _figure((10.0, 6.4))
    ax, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    L = sum(z.length_mm for z in length.zones)
    pred = length.predicted
    tgt = length.target
    dev = length.deviation()
    for a in (ax, ax2):
        a.plot([0, 0], [0, L], color="0.6", lw=1.0, ls=":", label="undeformed")
        ro = length.forward.actuator.ro_mm
        a.plot([-1.5 * ro, 1.5 * ro], [0, 0], color="k", lw=2)  # the base
    ax.plot(tgt[:, 0], tgt[:, 1], color="k", lw=1.2, ls="--", label="target")
    start = 0
    for k, (z, end) in enumerate(zip(length.zones, pred.zone_ends, strict=True)):
        seg = pred.points_mm[start:end + 1]
        ax.plot(seg[:, 0], seg[:, 1], color=f"C{k % 10}", lw=2.2,
                label=f"{z.name}: d1 {z.d1_mm:.3g}, d2 {z.d2_mm:.3g} mm, {z.angle_deg:.1f} deg")
        ax.plot(*seg[-1], "o", color=f"C{k % 10}", ms=4)
        start = end
    ax.set_title(f"at {length.pressure_kPa:g} kPa: largest deviation "
                 f"{dev['max_deviation_mm']:.2g} mm, tip error {dev['tip_error_mm']:.2g} mm",
                 fontsize=9)
    cm = colormaps["viridis"]
    ps = sorted(set(pressures_kPa) | {length.pressure_kPa})
    for i, P in enumerate(ps):
        shape = length.shape_at(P) if P > 0 else None
        pts = shape.points_mm if shape is not None else np.array([[0.0, 0.0], [0.0, L]])
        ax2.plot(pts[:, 0], pts[:, 1], color=cm(0.1 + 0.8 * i / max(len(ps) - 1, 1)),
                 lw=2.0 if P == length.pressure_kPa else 1.0, label=f"{P:g} kPa")
    ax2.set_title("predicted centreline over pressure", fontsize=9)
    for a in (ax, ax2):
        a.set_aspect("equal")
        a.set_xlabel("x (mm), side 1 at x > 0")
        a.set_ylabel("z (mm)")
        a.grid(True, lw=0.3)
        a.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.93, bottom=0.24, wspace=0.3)
    fig.savefig(path, dpi=130)


def write_pictures(solution: ProfileSolution, out: Path,
                   pressures_kPa: Sequence[float]) -> list[str]:
    """The profile's pictures into `out`; returns their file names."""
    if solution.fit is not None:
        name = "profile_pressure.png"
        plot_pressure_profile(solution.fit, solution.forward, out / name, pressures_kPa)
    else:
        name = "centreline.png"
        plot_centreline(solution.length_profile(), out / name, pressures_kPa)
    return [name]


def solve_profile_option(text: str, actuator: Actuator, silicone: Silicone | str,
                         resin: Material | str, stiffer_side: int = 2,
                         plot_path: Path | None = None) -> tuple[dict[str, Any], list[str]]:
    """`dasper solve --profile 20:5,80:40`: the fit as a JSON-able dict and text lines.

    Raises ProfileUnreachable (a ValueError: exit 2) naming the points out of reach and the
    nearest reachable curve."""
    from dasper.law_range import law_refusal
    from model.reduced_law import LawRangeError

    target = ProfileTarget("pressure", points=parse_profile_option(text),
                           stiffer_side=stiffer_side)
    try:
        sol = solve_profile(target, actuator, silicone, resin)
    except LawRangeError as exc:  # named by the options; profiles have no other law
        raise law_refusal(exc, actuator, alternative=False) from None
    fit = sol.pressure_fit()
    if plot_path is not None:
        plot_pressure_profile(fit, sol.forward, Path(plot_path))
    lines = [f"d1 {fit.d1_mm:.4g} mm, d2 {fit.d2_mm:.4g} mm (profile over pressure, "
             f"least squares: {WEIGHT_PER_DEG:g} per deg, {WEIGHT_PER_MM:g} per mm)"]
    for r in fit.residuals:
        u = "deg" if r.quantity.endswith("_deg") else "mm"
        lines.append(f"  {r.pressure_kPa:g} kPa: {r.quantity} target {r.target:.4g}, predicted "
                     f"{r.predicted:.4g}, residual {r.residual:+.3g} {u}")
    return sol.summary(), lines


def plot_body_shapes(length: LengthProfile, states: Sequence[Any], path: Path) -> None:
    """The graded body's shapes over pressure, to scale, in the bending plane: centreline and
    the side lines at x0 = +-ro (each zone's arc offset along its normal), zone ends marked."""
    from matplotlib import colormaps

    from dasper.render import draw_undeformed, shapes_legend

    fig = _figure((8.0, 6.5))
    ax = fig.add_subplot(1, 1, 1)
    act = length.forward.actuator
    L, ro = sum(z.length_mm for z in length.zones), act.ro_mm
    undeformed = draw_undeformed(ax, L, ro)
    cm = colormaps["viridis"]
    for i, st in enumerate(states):
        c = cm(0.15 + 0.7 * i / max(len(states) - 1, 1))
        pts = st.shape.points_mm
        # headings along the chain: the tangent of each polyline step
        d = np.diff(pts, axis=0)
        phi = np.concatenate([[0.0], np.arctan2(d[:, 0], d[:, 1])])
        nx, nz = np.cos(phi), -np.sin(phi)
        label = (f"{st.pressure_kPa:g} kPa: tip {st.bend_angle_signed_deg:+.1f} deg, "
                 f"+{st.elongation_mm:.1f} mm" + ("" if st.valid else " (invalid)"))
        ax.plot(pts[:, 0] + ro * nx, pts[:, 1] + ro * nz, color=c, lw=1.4, label=label)
        ax.plot(pts[:, 0] - ro * nx, pts[:, 1] - ro * nz, color=c, lw=1.4)
        ax.plot(pts[:, 0], pts[:, 1], color=c, lw=0.8, ls="--")
        ends = pts[list(st.shape.zone_ends[:-1])]
        ax.plot(ends[:, 0], ends[:, 1], "o", color=c, ms=3)
    ax.plot([-1.5 * ro, 1.5 * ro], [0, 0], color="k", lw=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm), side 1 at x > 0")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"graded DAS-PER, {len(length.zones)} zones (model; dots: zone ends)",
                 fontsize=10)
    shapes_legend(ax, undeformed)
    ax.grid(True, lw=0.3)
    fig.subplots_adjust(left=0.1, right=0.6, bottom=0.08, top=0.95)
    fig.savefig(path, dpi=150)


# ---------------------------------------------------------------------------------------------
# the pipeline's hooks (dasper/pipeline.py calls these; each a few lines there)


def profile_target_of(spec: Any) -> ProfileTarget:
    """The spec's profile target (ValueError naming the key)."""
    raw = {k: v for k, v in spec.values["target"].items()
           if v is not None and (spec.is_given("target", k) or k in ("fixed_side",
                                                                   "fixed_d_mm"))}
    return parse_profile_target(raw)


def resolve_spec_profile(spec: Any, actuator: Actuator, silicone: Silicone | str,
                         resin: Material | str, error: type[Exception] = ValueError,
                         progress: Callable[[str], None] | None = None) -> ProfileSolution:
    """Read and solve the spec's profile target; any refusal becomes `error` (the pipeline's
    DesignError: exit 2) with its message, the key or zone first. A numerical failure (the
    centreline split not settling) stays an ArithmeticError for the caller to report."""
    from dasper.law_range import SPEC_NAMES, law_refusal
    from model.reduced_law import LawRangeError

    try:
        target = profile_target_of(spec)
        return solve_profile(target, actuator, silicone, resin,
                             length_given=spec.is_given("actuator", "L_mm"), progress=progress)
    except LawRangeError as exc:  # named by the spec's keys; profiles have no other law
        raise error(law_refusal(exc, actuator, SPEC_NAMES, alternative=False).message) from None
    except ValueError as exc:
        text = str(exc)
        raise error(text if text.startswith("[") else f"[target]: {text}") from None


@dataclass(frozen=True)
class BodyActuation:
    """A graded body over the spec's pressures, in the shape the pipeline and report read
    from `model.actuation.simulate`'s result: `states` (with `to_dict`), `warnings`,
    `converged`."""

    states: tuple
    warnings: tuple[str, ...]

    @property
    def converged(self) -> bool:
        return all(s.converged for s in self.states)


def body_actuation(solution: ProfileSolution, pressures_kPa: Sequence[float]) -> BodyActuation:
    """The zones' bodies chained at each pressure (a profile along the length only)."""
    states = tuple(solution.length_profile().body_states([float(p) for p in pressures_kPa]))
    notes = tuple(dict.fromkeys(f"{s.pressure_kPa:g} kPa: {w}" for s in states
                                for w in s.warnings))
    return BodyActuation(states, notes)


def build_profile_lattice(solution: ProfileSolution, tolerance_mm: float, end_rings: bool):
    """The graded lattice of a zones profile, checked (ValueError naming the zone or the
    transition) and built; None for a profile over pressure (a uniform lattice)."""
    graded = solution.graded()
    if graded is None:
        return None
    from cad.graded import build_graded_lattice

    return build_graded_lattice(graded, tolerance_mm, end_rings, actuator=solution.actuator)


def profile_pictures(design: Any, work: Path) -> list[str]:
    """The report's profile pictures: for zones also `actuation.png` as the graded body's
    shapes over pressure (the uniform `plot_shapes` would draw one arc)."""
    sol = design.profile
    pressures = design.spec.get("simulation", "pressures_kPa")
    names = write_pictures(sol, work, pressures)
    if sol.length is not None and design.actuation is not None:
        plot_body_shapes(sol.length, design.actuation.states, work / "actuation.png")
    return names


def profile_markdown(design: Any) -> list[str]:
    """The report's "Bending profile" section."""
    sol = design.profile
    pic = "centreline.png" if sol.length is not None else "profile_pressure.png"
    lines = ["## Bending profile", "", f"![profile]({pic})", ""]
    lines += sol.report_lines()
    if sol.length is not None:
        lines += ["", "The solved-design table above lists each zone's diameters; its "
                  "stiffness is that of each side's largest strands (what the collars and the "
                  "mold are sized for); the lattice is graded zone by zone as in this table."]
        graded = sol.graded()
        from cad.graded import transitions

        for t in transitions(graded):
            a, b = t["between"]
            lines.append(f"- transition {a} -> {b} at z {t['z_mm']:.4g} mm: over "
                         f"{t['length_mm']:.3g} mm of strand ({t['layers']:.2f} layer), "
                         f"steepest wall {t['slope']:.2f}, crossing tubes "
                         f"{t['joint_gap_mm']:.3g} mm apart in radius at its joint")
    return [*lines, ""]
