"""The physical range of every numeric input, one table for the spec keys and the CLI options
that set the same quantity (docs/spec.md "Ranges" is generated from it). A module of its own
so that what refuses a value (the spec reader, the solve service's refusals) can share it
without importing each other."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dasper.model.constants import FORM3, MAX_LAYERS, MAX_PRESSURE_KPA, STRANDS


@dataclass(frozen=True)
class Range:
    """The physical range of one quantity, the same for the spec key and the CLI option, with
    why it ends there. Inside it every command answers in a few seconds."""

    low: float | None
    high: float | None
    unit: str
    why: str
    low_open: bool = False
    high_open: bool = False

    def violation(self, value: float) -> str | None:
        """The broken rule as "must be > 0 (got -1)", or None when `value` is inside."""
        if not math.isfinite(value):
            return f"must be finite (got {value!r})"
        if self.low is not None:
            if self.low_open and not value > self.low:
                return f"must be > {self.low:g} (got {value:g})"
            if not self.low_open and not value >= self.low:
                return f"must be >= {self.low:g} (got {value:g})"
        if self.high is not None:
            if self.high_open and not value < self.high:
                return f"must be < {self.high:g} (got {value:g})"
            if not self.high_open and not value <= self.high:
                return f"must be <= {self.high:g} (got {value:g})"
        return None

    def text(self) -> str:
        """The rule as docs show it: "> 0; <= 10"."""
        rule = []
        if self.low is not None:
            rule.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            rule.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        return "; ".join(rule)


_PLATE_MM = FORM3.build_x_mm.value / 2  # a radius beyond half the plate cannot be printed
_HEIGHT_MM = FORM3.build_z_mm.value

#: One table of ranges for every numeric input: spec keys and CLI options both check against
#: it (docs/spec.md "Ranges"). Cross-key rules (ro > ri, R > d/2, printable diameters) follow.
RANGES: dict[str, Range] = {
    "d_mm": Range(0.01, 10.0, "mm", "strand diameter for analysis only (`simulate`, `solve`), "
                  "from a tenth of the laser spot; what is printed is `printable_d_mm`"),
    "printable_d_mm": Range(STRANDS.min_diameter_mm.value, STRANDS.max_diameter_mm.value, "mm",
                            "strand diameter of a part that is printed (`design` and its spec, "
                            "`lattice`, `mold`, `coupon`): the resin's thinnest strand to the "
                            "thickest that keeps a slit at the paper's geometry "
                            "(dasper.model.constants.STRANDS); the slit is then checked with the "
                            "geometry"),
    "radius_mm": Range(0.1, _PLATE_MM, "mm", "a radius or wall from 0.1 mm to half the "
                       "Form 3's 145 mm plate"),
    "alpha_deg": Range(1, 89, "deg", "strand angle to the horizontal; flatter strands fuse "
                       "into rings, steeper ones leave no joint in a printable length"),
    "length_mm": Range(0.1, _HEIGHT_MM, "mm", "from 0.1 mm to the Form 3's 185 mm build "
                       "height"),
    "layers": Range(1, MAX_LAYERS, "-", "layer gaps in series (dasper.model.constants.MAX_LAYERS)"),
    "tolerance_mm": Range(0.005, 0.5, "mm", "chordal tolerance: 5 um (finer than the laser "
                          "spot; meshes grow as 1/tolerance) to 0.5 mm (a quarter of a strand)"),
    "pressure_kPa": Range(0, MAX_PRESSURE_KPA.value, "kPa", "gauge pressure, up to the model's "
                          "stated limit (dasper.model.constants.MAX_PRESSURE_KPA)"),
    "E_MPa": Range(0.1, 5000.0, "MPa", "resin modulus: soft elastomers (0.1 MPa) to rigid "
                   "photopolymers (a few GPa)"),
    "poisson": Range(0, 0.5, "-", "isotropic, compressible", high_open=True),
    "C1_kPa": Range(0.1, 1000.0, "kPa", "neo-Hookean C1 of a castable silicone (Ecoflex "
                    "00-35: 10.6 kPa)"),
    "stiffness_N_per_m": Range(1e-6, 1e6, "N/m", "axial stiffness target; what printable "
                               "diameters reach is checked with the geometry"),
    "bend_angle_deg": Range(0.01, 360, "deg", "bend of the tip; straight (0) is a d1 = d2 "
                            "design, given without solving"),
    "bend_radius_mm": Range(0.1, 1e5, "mm", "centreline bend radius; beyond 100 m the robot "
                            "is straight to print precision"),
    "elongation_mm": Range(0.001, _HEIGHT_MM, "mm", "centreline elongation"),
    "tip_mm": Range(0, 1000.0, "mm", "tip position entries (lateral >= 0, axial > 0)"),
    "target_pressure_kPa": Range(0.1, MAX_PRESSURE_KPA.value, "kPa", "pressure of a bending "
                                 "target: from 0.1 kPa, where DAS-PER B bends 0.005 deg (`dasper "
                                 "simulate --d1 1.0 --d2 2.0 --pressure-kpa 0.1`)"),
    "fixed_side": Range(1, 2, "-", "side 1 (x > 0) or side 2 (x < 0)"),
    "stroke_mm": Range(0, _HEIGHT_MM, "mm", "pull of a coupon test (the paper: 30 mm); the "
                       "command also holds it to 5 x the lattice length", low_open=True),
    "profile_tolerance_deg": Range(0.001, 90, "deg", "how near a profile's bend must come to "
                                   "its target (docs/model.md sec. 10.1)"),
    "profile_tolerance_mm": Range(0.001, _HEIGHT_MM, "mm", "how near a profile's elongation or "
                                  "tip must come to its target"),
}
