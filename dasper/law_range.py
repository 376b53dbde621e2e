"""The reduced lattice law's range (the strand angle as built, the strand fill) refused by
name: the message names the option or spec key (`InputNames`), the range, the value and the
setting that covers it. Shared by the solve service, the profile solve and the spec's docs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from dasper.errors import InputError
from dasper.ranges import RANGES

if TYPE_CHECKING:
    from dasper.model.geometry import Actuator
    from dasper.model.reduced_law import LawRangeError


@dataclass(frozen=True)
class InputNames:
    """What a refusal calls the inputs it points at: the fields of a Problem (the default,
    `PROBLEM_NAMES`), the spec's keys (`SPEC_NAMES`) or the command line's options (the CLI
    keeps its own). `fixed_d_mm` names a bending target's fixed diameter (None: the side's own
    name); `linear_law` is the setting that selects the linear lattice law."""

    alpha_deg: str = "problem.geometry.alpha_deg"
    L_mm: str = "problem.geometry.L_mm"
    Ris_mm: str = "problem.geometry.Ris_mm"
    d1_mm: str = "problem.target.d1_mm"
    d2_mm: str = "problem.target.d2_mm"
    fixed_d_mm: str | None = None
    linear_law: str = 'problem.lattice_law="linear"'


PROBLEM_NAMES = InputNames()
SPEC_NAMES = InputNames("[actuator].alpha_deg", "[actuator].L_mm", "[actuator].Ris_mm",
                        "[target].d1_mm", "[target].d2_mm", "[target].fixed_d_mm",
                        '[simulation].lattice_law = "linear"')




def law_alternative(names: InputNames, quantity: str, alternative: bool) -> str:
    """What covers a design outside the reduced law: the linear law (not for profiles)."""
    if not alternative:
        return "profile targets are solved with the reduced law only"
    if quantity == "alpha_deg":
        return (f"{names.linear_law} covers {RANGES['alpha_deg'].low:g}.."
                f"{RANGES['alpha_deg'].high:g} deg")
    return f"{names.linear_law} covers every strand fill"


def law_angle_refusal(actuator: Actuator, names: InputNames = PROBLEM_NAMES,
                      alternative: bool = True) -> InputError | None:
    """The refusal of an actuator whose lattice angle (as built) the reduced law does not
    cover, naming the angle's setting, the range, the value and what covers it; None inside."""
    from dasper.model.reduced_law import law_range

    lo, hi = law_range("alpha_deg")
    used = actuator.lattice.alpha_deg
    if lo <= used <= hi:
        return None
    return InputError(_angle_text(actuator.alpha_deg, used, actuator.L_mm, lo, hi, names)
                      + "; " + law_alternative(names, "alpha_deg", alternative))


def _angle_text(requested: float | None, used: float, length_mm: float | None, lo: float,
                hi: float, names: InputNames) -> str:
    if requested is not None and abs(requested - used) > 1e-9 * max(1.0, used):
        span = f" {names.L_mm} {length_mm:g} mm" if length_mm is not None else " the body"
        return (f"{names.alpha_deg} {requested:g}: the lattice's strand angle as built is "
                f"{used:.4g} deg (whole layers span{span}), outside the reduced law's range "
                f"{lo:g}..{hi:g} deg")
    return f"{names.alpha_deg} {used:.4g} is outside the reduced law's range {lo:g}..{hi:g} deg"


def law_fill_refusal(actuator: Actuator, sides: list[tuple[str, float]],
                     names: InputNames = PROBLEM_NAMES, alternative: bool = True
                     ) -> InputError | None:
    """The refusal of the first strand (label, diameter the model sees) whose fill
    d / ((pi/2) R sin alpha) the reduced law does not cover at the actuator's lattice; None
    when every one is inside."""
    from dasper.model.reduced_law import fill_fraction, law_diameter_range_mm, law_range

    lat = actuator.lattice
    lo, hi = law_range("fill")
    for label, d in sides:
        u = float(fill_fraction(d, lat.radius_mm, lat.alpha_deg))
        if lo * (1 - 1e-9) <= u <= hi * (1 + 1e-9):
            continue
        d_lo, d_hi = law_diameter_range_mm(lat.radius_mm, lat.alpha_deg)
        return InputError(
            f"{label} is strand fill {u:.3g} at {names.Ris_mm} {lat.radius_mm:g} and strand "
            f"angle {lat.alpha_deg:.4g} deg (fill = d / ((pi/2) R sin alpha)), outside the "
            f"reduced law's range {lo:g}..{hi:g}, i.e. d {d_lo:.3g}..{d_hi:.3g} mm here; "
            + law_alternative(names, "fill", alternative))
    return None


def law_refusal(exc: LawRangeError, actuator: Actuator | None, names: InputNames = PROBLEM_NAMES,
                alternative: bool = True) -> InputError:
    """The model's LawRangeError as a refusal naming the input (`actuator`: the geometry the
    caller built, for the requested angle; the model may have cut a piece of it)."""
    alt = law_alternative(names, exc.quantity, alternative)
    if exc.quantity == "alpha_deg":
        requested = actuator.alpha_deg if actuator is not None else None
        length = None  # the layers span the actuator's length, or (zones) the zones'
        try:
            if actuator is not None and abs(actuator.lattice.alpha_deg - exc.value) < 1e-9:
                length = actuator.L_mm
        except ValueError:
            pass
        return InputError(_angle_text(requested, exc.value, length, exc.low, exc.high, names)
                          + "; " + alt)
    where = ""
    if actuator is not None:
        lat = actuator.lattice
        where = f" at {names.Ris_mm} {lat.radius_mm:g} and strand angle {lat.alpha_deg:.4g} deg"
    return InputError(f"a strand fill of {exc.value:.3g}{where} (fill = d / ((pi/2) R sin alpha)) "
                      f"is outside the reduced law's range {exc.low:g}..{exc.high:g}; {alt}")
