"""The forward model the bending profiles are solved against, and what both profile inverses
(model/profile_fit.py over pressure, model/zones.py along the length) share: the searched
diameter range, the pressure check, the tolerances and least-squares weights, the refusal.

Both reach the single-segment actuation model only through `ForwardModel`, which calls the
public `dasper.model.actuation.simulate` (whatever law it uses by default) and reads the public
fields of its states. docs/model.md sec. 10 states the profiles and their assumptions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from dasper.model import actuation
from dasper.model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    MAX_PRESSURE_KPA,
    Material,
    Silicone,
)
from dasper.model.geometry import Actuator, printable_diameter_range_mm
from dasper.model.stiffness import UnreachableTarget

#: a profile point or a zone is met when its angle is within this of the target [choice]:
#: about the repeatability of a bend measured on a photo of the robot
TOLERANCE_DEG = 1.0
#: and its elongation / tip coordinate within this [choice], a caliper reading on silicone
TOLERANCE_MM = 1.0
#: the least-squares weights: a residual of 1 deg counts as much as one of 1 mm
WEIGHT_PER_DEG = 1.0
WEIGHT_PER_MM = 1.0
#: bisection steps toward the nearest valid profile fit (2**-30 of the segment)
BISECTIONS = 30


class ProfileUnreachable(UnreachableTarget):
    """A profile no printable design meets; `nearest` holds the best design found (or None)."""

    def __init__(self, message: str, nearest: Any = None):
        super().__init__(message)
        self.nearest = nearest


# ---------------------------------------------------------------------------------------------
# the forward model behind a small interface


@dataclass(frozen=True)
class ForwardModel:
    """The single-segment model of one body: states of a design (d1, d2) at pressures.

    Everything here goes through `dasper.model.actuation.simulate` (looked up at call time, so a new
    default law is used without change) and the states' public fields: stretch_centre,
    theta_per_mm, bend_angle_deg, bend_angle_signed_deg, elongation_mm, tip_mm, tip_x_mm,
    valid, warnings.
    """

    actuator: Actuator
    silicone: Silicone | str = DEFAULT_SILICONE
    resin: Material | str = DEFAULT_RESIN
    stiffness_scale: tuple[float, float] = (1.0, 1.0)

    def states(self, d1_mm: float, d2_mm: float, pressures_kPa: Sequence[float],
               length_mm: float | None = None) -> tuple:
        """States of the body (or of a piece `length_mm` long of the same lattice)."""
        act = dataclasses.replace(self.actuator, d1_mm=float(d1_mm), d2_mm=float(d2_mm))
        if length_mm is not None:
            act = piece_actuator(act, length_mm)
        return actuation.simulate(act, list(pressures_kPa), self.silicone, self.resin,
                                  self.stiffness_scale).states


def piece_actuator(actuator: Actuator, length_mm: float) -> Actuator:
    """The actuator cut to `length_mm` of its lattice: same section, same strand angle.

    The angle is set to the one `actuator.lattice` uses, so a piece of whole layers has the
    same layer spacing as the body. The cap thickness does not enter the balance; it is only
    kept below the piece length, which the Actuator requires.
    """
    alpha = actuator.lattice.alpha_deg
    return dataclasses.replace(actuator, L_mm=float(length_mm), alpha_deg=alpha,
                               cap_mm=min(actuator.cap_mm, 0.5 * float(length_mm)))


def design_diameter_range_mm(radius_mm: float, alpha_deg: float) -> tuple[float, float]:
    """The diameters a profile searches: printable (dasper.model.geometry) and inside the reduced
    law's table, which the forward model uses. Raises LawRangeError when the lattice's angle
    is outside the table or no printable strand's fill is inside it."""
    from dasper.model.reduced_law import LawRangeError, law_diameter_range_mm, law_range

    a_lo, a_hi = law_range("alpha_deg")
    if not a_lo <= alpha_deg <= a_hi:
        raise LawRangeError(f"alpha_deg must be in the reduced law's range {a_lo:g}..{a_hi:g} "
                            f"deg (got {alpha_deg:g})", "alpha_deg", alpha_deg, a_lo, a_hi)
    lo, hi = printable_diameter_range_mm(radius_mm, alpha_deg)
    law_lo, law_hi = law_diameter_range_mm(radius_mm, alpha_deg)
    if law_hi <= lo or law_lo >= hi:
        u_lo, u_hi = law_range("fill")
        d_near = lo if law_hi <= lo else hi
        raise LawRangeError(f"the reduced law covers strands of {law_lo:.3g}..{law_hi:.3g} mm "
                            f"here, none printable ({lo:g}..{hi:.3g} mm)", "fill",
                            d_near * u_lo / law_lo, u_lo, u_hi)
    return max(lo, law_lo), min(hi, law_hi)


def check_pressure(name: str, p: float) -> float:
    p = float(p)
    if not (math.isfinite(p) and 0 < p <= MAX_PRESSURE_KPA.value):
        raise ValueError(f"{name} must be in (0, {MAX_PRESSURE_KPA.value:g}] kPa, the model's "
                         f"stated range (got {p:g})")
    return p
