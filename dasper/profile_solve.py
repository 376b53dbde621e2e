"""Solve a profile target with the model (the fit over pressure, model/profile_fit.py, or the
zones, model/zones.py) into a ProfileSolution, and the pipeline's and CLI's hooks around it:
the spec's target solved, the graded body over pressure, its lattice, `dasper solve --profile`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dasper.model.constants import Material, Silicone
from dasper.model.geometry import Actuator
from dasper.model.profile_fit import PressureProfileFit, fit_pressure_profile
from dasper.model.profile_forward import WEIGHT_PER_DEG, WEIGHT_PER_MM, ForwardModel
from dasper.model.zones import LengthProfile, design_centreline, design_zones
from dasper.profile_plots import plot_pressure_profile
from dasper.profile_spec import ProfileTarget, parse_profile_option, profile_target_of

if TYPE_CHECKING:
    from dasper.law_range import InputNames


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
        from dasper.cad.graded import GradedLattice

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


def solve_profile_option(text: str, actuator: Actuator, silicone: Silicone | str,
                         resin: Material | str, stiffer_side: int = 2,
                         plot_path: Path | None = None, names: InputNames | None = None
                         ) -> tuple[dict[str, Any], list[str]]:
    """`dasper solve --profile 20:5,80:40`: the fit as a JSON-able dict and text lines
    (`names`: what a refusal calls the geometry's inputs; the CLI passes its options).

    Raises ProfileUnreachable (a ValueError: exit 2) naming the points out of reach and the
    nearest reachable curve."""
    from dasper.law_range import PROBLEM_NAMES, law_refusal
    from dasper.model.reduced_law import LawRangeError

    target = ProfileTarget("pressure", points=parse_profile_option(text),
                           stiffer_side=stiffer_side)
    try:
        sol = solve_profile(target, actuator, silicone, resin)
    except LawRangeError as exc:  # named by the options; profiles have no other law
        raise law_refusal(exc, actuator, names or PROBLEM_NAMES, alternative=False) from None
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


# ---------------------------------------------------------------------------------------------
# the pipeline's hooks (dasper/pipeline.py calls these; each a few lines there)


def resolve_spec_profile(spec: Any, actuator: Actuator, silicone: Silicone | str,
                         resin: Material | str, error: type[Exception] = ValueError,
                         progress: Callable[[str], None] | None = None) -> ProfileSolution:
    """Read and solve the spec's profile target; any refusal becomes `error` (the pipeline's
    DesignError: exit 2) with its message, the key or zone first. A numerical failure (the
    centreline split not settling) stays an ArithmeticError for the caller to report."""
    from dasper.law_range import SPEC_NAMES, law_refusal
    from dasper.model.reduced_law import LawRangeError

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
    from `dasper.model.actuation.simulate`'s result: `states` (with `to_dict`), `warnings`,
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
    from dasper.cad.graded import build_graded_lattice

    return build_graded_lattice(graded, tolerance_mm, end_rings, actuator=solution.actuator)
