"""The one solve service: from a target (a stiffness, two half stiffnesses, a bend at a pressure,
or given diameters) to the strand diameters, their stiffness and, asked for, the actuation.

`dasper solve`, `dasper simulate` and the design pipeline's solve stage all call `solve`; they
only turn their options or spec into a `Problem` and print or write the `Solution`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from dasper.errors import InputError, numerical, user_parameters
from dasper.law_range import (
    PROBLEM_NAMES,
    InputNames,
    law_alternative,
    law_angle_refusal,
    law_fill_refusal,
    law_refusal,
)
from dasper.model.actuation import DEFAULT_LATTICE_LAW
from dasper.model.constants import DEFAULT_RESIN, DEFAULT_SILICONE, Material, Silicone
from dasper.model.fidelity import (
    DEFAULT_FIDELITY,
    MethodNotApplicable,
    StiffnessEstimate,
    closed_form_warnings,
    defect_correction,
    estimate_stiffness,
    stiffness_band,
)
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.model.stiffness import (
    LatticeStiffness,
    UnreachableTarget,
    diameter_for_stiffness_mm,
    lattice_stiffness,
)

if TYPE_CHECKING:
    from dasper.model.actuation import ActuationResult
    from dasper.model.calibration import Calibration
    from dasper.model.inverse import InverseResult
    from dasper.model.solid import SurfaceBuilder

#: what a target can be: the pipeline's [target] kinds but "profile" (dasper/profile_solve.py)
TARGET_KINDS = ("stiffness", "half-stiffness", "bending", "diameters")
#: fidelities whose small-strain stiffness `solve --at-stroke-mm` can carry to a stroke: the
#: solid one takes minutes per design and the carry needs several designs
AT_STROKE_FIDELITIES = ("closed-form", "corrected", "frame")


def surface_builder(fidelity: str) -> SurfaceBuilder | None:
    """cad's surface of the printed part for the solid method (model builds no geometry), None
    for the others: only the solid method imports the geometry library (manifold3d)."""
    if fidelity != "solid":
        return None
    from dasper.cad.lattice import solid_surface

    return solid_surface


# ---------------------------------------------------------------------------------------------
# inputs


@dataclass(frozen=True)
class Target:
    """What the diameters must give. `kind` in TARGET_KINDS; the values that kind needs:

    stiffness: stiffness_N_per_m (symmetric lattice), optionally at_stroke_mm (the coupon's
    secant at that pull instead of the small-strain stiffness). half-stiffness:
    half_stiffness_N_per_m (side 1, side 2). bending: pressure_kPa and bend_angle_deg or
    bend_radius_mm, with elongation_mm or tip_mm (lateral, axial) for both diameters, else one
    fixed (d1_mm or d2_mm, at the actuator's when neither). diameters: d1_mm, d2_mm, with
    `cad_diameters` when they are drawn ones the printer thickens by the calibration's offset.

    Parameters
    ----------
    kind : str
        "stiffness", "half-stiffness", "bending" or "diameters".
    stiffness_N_per_m : float, optional
        Axial stiffness of the whole symmetric lattice, N/m (a stiffness target).
    half_stiffness_N_per_m : (float, float), optional
        Stiffness of side 1 (x > 0) and side 2 (x < 0), N/m (a half-stiffness target).
    at_stroke_mm : float, optional
        With a stiffness target: the coupon's secant stiffness at this pull, mm, instead of
        the small-strain stiffness.
    pressure_kPa : float, optional
        Gauge pressure the bending target holds at, kPa.
    bend_angle_deg : float, optional
        Bend angle of the tip toward the stiffer side, deg.
    bend_radius_mm : float, optional
        Bend radius of the centreline, mm.
    elongation_mm : float, optional
        Centreline elongation, mm, with a bend angle or radius: both diameters are found.
    tip_mm : (float, float), optional
        Tip position (lateral, axial), mm: both diameters are found.
    d1_mm : float, optional
        Strand diameter of side 1 (x > 0), mm: a diameters target's, or a bending target's
        fixed side.
    d2_mm : float, optional
        Strand diameter of side 2 (x < 0), mm, as d1_mm.
    stiffer_side : int, default 2
        The side a one-diameter bending target bends toward (1 or 2).
    cad_diameters : bool, default False
        A diameters target's d1_mm, d2_mm are drawn ones (the model adds the calibration's
        as-printed offset).

    Raises
    ------
    ValueError
        An unknown kind, or a value the kind needs missing.
    """

    kind: str
    stiffness_N_per_m: float | None = None
    half_stiffness_N_per_m: tuple[float, float] | None = None
    at_stroke_mm: float | None = None
    pressure_kPa: float | None = None
    bend_angle_deg: float | None = None
    bend_radius_mm: float | None = None
    elongation_mm: float | None = None
    tip_mm: tuple[float, float] | None = None
    d1_mm: float | None = None
    d2_mm: float | None = None
    stiffer_side: int = 2
    cad_diameters: bool = False

    def __post_init__(self) -> None:
        if self.kind not in TARGET_KINDS:
            raise ValueError(f"target kind must be one of {', '.join(TARGET_KINDS)} "
                             f"(got {self.kind!r})")
        need = {"stiffness": ("stiffness_N_per_m",),
                "half-stiffness": ("half_stiffness_N_per_m",),
                "bending": ("pressure_kPa",), "diameters": ("d1_mm", "d2_mm")}[self.kind]
        missing = [name for name in need if getattr(self, name) is None]
        if missing:
            raise ValueError(f"a {self.kind} target needs {', '.join(missing)}")


@dataclass(frozen=True)
class Materials:
    """The resin and silicone by name, the overrides of their constants (None: the table's) and
    a calibration file (None: uncalibrated). `override_source` says where an override came from
    in the material's record; `override_names` (modulus, Poisson ratio) and `calibration_name`
    name the settings in error messages.

    Parameters
    ----------
    resin : str, default "flexible-resin"
        The lattice's resin, a key of dasper.model.constants.RESINS.
    silicone : str, default "ecoflex-00-35"
        The body's silicone, a key of dasper.model.constants.SILICONES.
    resin_E_MPa : float, optional
        Override of the resin's Young's modulus, MPa.
    resin_poisson : float, optional
        Override of the resin's Poisson ratio, -.
    silicone_C1_kPa : float, optional
        Override of the silicone's neo-Hookean C1, kPa.
    calibration_file : str, optional
        A calibration file written by `dasper calibrate` (or dasper.calibrate).
    override_source : str, default "user override"
        Where an override came from, as the material's record states it.
    override_names : (str, str), default ("materials.resin_E_MPa", "materials.resin_poisson")
        What error messages call the modulus and Poisson ratio overrides (the CLI and the
        spec set their own option and key names).
    calibration_name : str, default "materials.calibration_file"
        What error messages call the calibration file.
    """

    resin: str = DEFAULT_RESIN
    silicone: str = DEFAULT_SILICONE
    resin_E_MPa: float | None = None
    resin_poisson: float | None = None
    silicone_C1_kPa: float | None = None
    calibration_file: str | None = None
    override_source: str = "user override"
    override_names: tuple[str, str] = ("materials.resin_E_MPa", "materials.resin_poisson")
    calibration_name: str = "materials.calibration_file"


@dataclass(frozen=True)
class Problem:
    """One solve: the target, the lattice or actuator (its diameters placeholders the solve
    replaces, or the given ones of a diameters target), the materials, the stiffness method,
    the actuation model's lattice law and the pressures to simulate (none: no actuation).
    `fidelity_name` names the method's setting in error messages and `names` the geometry's:
    by default the Problem's own fields; the spec and the CLI set their key and option names.

    Parameters
    ----------
    target : Target
        What the diameters must give.
    geometry : LatticeGeometry or Actuator
        The lattice (a stiffness target) or the actuator (a bending target, or pressures to
        simulate), mm and deg; its d1_mm, d2_mm are placeholders the solve replaces.
    materials : Materials, default Materials()
        Resin, silicone, their overrides and the calibration.
    fidelity : str, default "closed-form"
        Stiffness method: "closed-form", "corrected", "frame" or "solid".
    lattice_law : str, default "reduced"
        Half-lattice force law of the actuation model: "reduced" or "linear".
    pressures_kPa : tuple of float, default ()
        Gauge pressures to simulate, kPa (none: no actuation).
    fidelity_name : str, default "problem.fidelity"
        What error messages call the method's setting.
    names : dasper.law_range.InputNames, default PROBLEM_NAMES
        What error messages call the geometry's inputs.
    model : str, default "balance"
        Actuation model (dasper.model.actuation.MODELS): "balance", "energy" or "paper".
    """

    target: Target
    geometry: LatticeGeometry | Actuator
    materials: Materials = Materials()
    fidelity: str = DEFAULT_FIDELITY
    lattice_law: str = DEFAULT_LATTICE_LAW
    pressures_kPa: tuple[float, ...] = ()
    fidelity_name: str = "problem.fidelity"
    names: InputNames = PROBLEM_NAMES
    model: str = "balance"


def resin_with_overrides(key: str, E_MPa: float | None = None, poisson: float | None = None,
                         source: str = "user override") -> Material:
    """The resin `key` with its modulus and Poisson ratio overridden where given (the one place
    overrides are applied; the Material checks them: ValueError "material E_Pa ...")."""
    from dasper.model.stiffness import resolve_material

    resin = resolve_material(key)
    changes: dict[str, Any] = {}
    if E_MPa is not None:
        changes.update(E_Pa=E_MPa * 1e6, E_source=source)
    if poisson is not None:
        changes.update(poisson=poisson, poisson_source=source)
    return dataclasses.replace(resin, **changes) if changes else resin


def resolve_materials(m: Materials, predictor: str = "linear"
                      ) -> tuple[Calibration | None, Material, Silicone]:
    """The calibration and the resin and silicone a prediction uses: the tables' materials, the
    overrides, then the calibration (both setting one constant is refused: InputError). With
    no calibration named the resin's built-in one is used, fitted with `predictor` (the model
    of the prediction: "linear" for the closed forms, "frame" for the frame models)."""
    from dasper.calibration_use import calibrate_materials, default_calibration, load
    from dasper.model.silicone import resolve_silicone

    names = dict(zip(("material E_Pa", "material poisson"), m.override_names, strict=True))
    with user_parameters(names):
        resin = resin_with_overrides(m.resin, m.resin_E_MPa, m.resin_poisson, m.override_source)
        silicone = resolve_silicone(m.silicone)
    if m.silicone_C1_kPa is not None:
        silicone = dataclasses.replace(silicone, C1_Pa=m.silicone_C1_kPa * 1e3,
                                       C1_source=m.override_source)
    cal = load(m.calibration_file, m.calibration_name) or default_calibration(
        m.calibration_file, m.resin, m.resin_E_MPa is not None, predictor)
    if cal is None:
        return None, resin, silicone
    resin, silicone = calibrate_materials(
        cal, m.resin, resin, m.silicone, silicone,
        resin_overridden=m.resin_E_MPa is not None,
        silicone_overridden=m.silicone_C1_kPa is not None)
    return cal, resin, silicone


# ---------------------------------------------------------------------------------------------
# the result


@dataclass(frozen=True)
class AtStroke:
    """A stiffness target met at a stroke of the coupon pull (`diameter_at_stroke`)."""

    lattice: LatticeGeometry
    stroke_mm: float
    stiffness_at_stroke_N_per_m: float
    small_strain_stiffness_N_per_m: float
    #: the secant at the stroke over the small-strain stiffness, on the nonlinear frame
    stiffening_factor: float
    max_strand_strain: float
    #: where the strands touch during the pull, None: not within it
    contact_stroke_mm: float | None
    iterations: int
    method: str
    #: the diameter the small-strain target alone asks for (None: not solved for it)
    small_strain_design_d_mm: float | None = None

    def to_json(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name != "lattice"}


@dataclass(frozen=True)
class Solution:
    """The solved design: its lattice (and actuator), materials, the stiffness by the chosen
    method and by the closed form, and what the target kind adds."""

    problem: Problem
    lattice: LatticeGeometry
    actuator: Actuator | None
    resin: Material
    silicone: Silicone
    calibration: Calibration | None
    stiffness: StiffnessEstimate
    closed_form: LatticeStiffness
    #: the plain and joint-core corrected closed forms (dasper.model.fidelity.stiffness_band)
    band_N_per_m: dict[str, float | None]
    #: the closed form's validity notes, or the finer method's own warnings
    warnings: tuple[str, ...]
    #: defect-correction steps of a stiffness target (0 for the closed form)
    defect_iterations: int = 0
    inverse: InverseResult | None = None
    #: `solve --at-stroke-mm`: the coupon-secant design (diameter_at_stroke's record)
    at_stroke: AtStroke | None = None
    #: the diameters by this method and by the other closed form (or why that one has none)
    diameter_band_mm: dict[str, Any] | None = None
    actuation: ActuationResult | None = None

    @property
    def d1_mm(self) -> float:
        return self.lattice.d1_mm

    @property
    def d2_mm(self) -> float:
        return self.lattice.d2_mm

    @property
    def stiffness_scale(self) -> tuple[float, float]:
        """Per side, the chosen method's half stiffness over the closed form's (what the
        actuation model multiplies its closed-form springs by)."""
        if self.problem.fidelity == "closed-form":
            return (1.0, 1.0)
        (f1, f2), (c1, c2) = (self.stiffness.half_stiffness_N_per_m,
                              self.closed_form.half_stiffness_N_per_m)
        return (f1 / c1, f2 / c2)

    def stiffness_json(self) -> dict[str, Any]:
        """The stiffness keys `dasper solve/simulate --json` start with (a stable interface)."""
        geo, fidelity = self.lattice, self.problem.fidelity
        return {
            "d1_mm": geo.d1_mm,
            "d2_mm": geo.d2_mm,
            "stiffness_N_per_m": self.stiffness.stiffness_N_per_m,
            "half_stiffness_N_per_m": list(self.stiffness.half_stiffness_N_per_m),
            "stiffness_method": fidelity,
            "stiffness_detail": self.stiffness.detail,
            "stiffness_warnings": list(self.warnings),
            "closed_form_stiffness_N_per_m": self.closed_form.stiffness_N_per_m,
            "stiffness_band_N_per_m": self.band_N_per_m,
            "radius_mm": geo.radius_mm,
            "alpha_deg": geo.alpha_deg,
            "layers": geo.layers,
            "length_mm": geo.length_mm,
            "layer_spacing_mm": geo.layer_spacing_mm,
            "material": self.resin.name,
            "E_Pa": self.resin.E_Pa,
            "poisson": self.resin.poisson,
        }

    def to_json(self) -> dict[str, Any]:
        """`dasper solve --json` / `dasper simulate --json`, before the calibration's keys (the
        keys and their order are a stable interface, checked by tests/test_solve_service.py)."""
        out = self.stiffness_json()
        kind = self.problem.target.kind
        if self.at_stroke is not None:
            out["at_stroke"] = self.at_stroke.to_json()
        if kind in ("stiffness", "half-stiffness") and self.problem.fidelity != "closed-form":
            out["defect_correction_iterations"] = self.defect_iterations
        if self.diameter_band_mm is not None:
            out["diameter_band_mm"] = self.diameter_band_mm
        if self.inverse is not None:
            out.update(self.inverse.to_dict())
        if self.actuator is not None and (self.inverse is not None or self.actuation is not None):
            out["actuator"] = actuator_json(self.actuator)
            out["silicone"] = self.silicone.name
        if self.actuation is not None:
            out["lattice_law"] = self.problem.lattice_law
            out["model"] = self.problem.model
            out["states"] = [state_json(s) for s in self.actuation.states]
            out["warnings"] = list(self.actuation.warnings)
            if self.actuation.lab_tests is not None:
                tests = self.actuation.lab_tests
                out["lab_tests"] = {
                    "pressures_kPa": [s.pressure_kPa for s in self.actuation.states],
                    **{k: ([None if not math.isfinite(x) else x for x in v]
                           if isinstance(v, list) else v) for k, v in tests.items()},
                    "tensile_fitted": tensile_fitted(self)}
        return out

    def report_json(self) -> dict[str, Any]:
        """report.json's "solved" section (keys and order a stable interface, checked by
        tests/test_solve_service.py)."""
        geo, closed, stiff = self.lattice, self.closed_form, self.stiffness
        out: dict[str, Any] = {"target": self.problem.target.kind}
        if self.inverse is not None:
            out["inverse"] = self.inverse.to_dict()
        out.update({
            "d1_mm": geo.d1_mm, "d2_mm": geo.d2_mm,
            "stiffness_N_per_m": stiff.stiffness_N_per_m,
            "half_stiffness_N_per_m": list(stiff.half_stiffness_N_per_m),
            "closed_form_stiffness_N_per_m": closed.stiffness_N_per_m,
            "closed_form_half_stiffness_N_per_m": list(closed.half_stiffness_N_per_m),
            "stiffness_band_N_per_m": self.band_N_per_m,
            "radius_mm": geo.radius_mm, "layers": geo.layers,
            "alpha_requested_deg": (self.actuator.alpha_deg if self.actuator is not None
                                    else geo.alpha_deg),
            "alpha_used_deg": geo.alpha_deg, "length_mm": geo.length_mm,
            "layer_spacing_mm": geo.layer_spacing_mm,
            "slit_mm": geo.slit_mm(),
            "stiffness_method": self.problem.fidelity,
            "stiffness_detail": stiff.detail,
            "stiffness_runtime_s": stiff.runtime_s,
            "stiffness_scale": [f / c for f, c in zip(stiff.half_stiffness_N_per_m,
                                                     closed.half_stiffness_N_per_m, strict=True)],
        })
        return out


def actuator_json(act: Actuator) -> dict[str, Any]:
    return {"Ris_mm": act.Ris_mm, "tis_mm": act.tis_mm, "alpha_deg": act.alpha_deg,
            "alpha_used_deg": act.alpha_used_deg, "layers": act.layers, "L_mm": act.L_mm,
            "ri_mm": act.ri_mm, "ro_mm": act.ro_mm}


def state_json(state: Any) -> dict[str, Any]:
    """One pressure's JSON object: the keys with a fixed order first, then the rest."""
    d = state.to_dict()
    first = ("pressure_kPa", "bend_angle_deg", "bend_radius_mm", "elongation_mm", "tip_mm",
             "max_strain", "converged", "residual")
    # a failed state may hold inf/nan: JSON has no such numbers, null says "no value"
    def finite(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return [finite(x) for x in v] if isinstance(v, list) else v

    d = {k: finite(v) for k, v in d.items()}
    return {**{k: d[k] for k in first}, **{k: v for k, v in d.items() if k not in first}}


def _check_law_range(p: Problem, d1: float | None, d2: float | None) -> None:
    """Refuse, before any solve, an actuation the reduced law does not cover: the lattice's
    angle, the diameters of a diameters target, a bending target's fixed diameter, and a
    lattice whose printable strands all lie outside the law's fill (`d1`, `d2`: the diameters
    the model sees, None while they are to be solved)."""
    act, t, names = p.geometry, p.target, p.names
    if p.lattice_law != "reduced" or p.model != "balance" or not isinstance(act, Actuator):
        return
    refusal = law_angle_refusal(act, names)
    if refusal is None and d1 is not None and d2 is not None:
        sides = []
        for name, typed, seen in ((names.d1_mm, t.d1_mm, d1), (names.d2_mm, t.d2_mm, d2)):
            shown = typed if typed is not None else seen
            label = f"{name} {shown:g} mm"
            if abs(seen - shown) > 1e-12:
                label += f" ({seen:.4g} mm as printed)"
            sides.append((label, seen))
        refusal = law_fill_refusal(act, sides, names)
    elif refusal is None and t.kind == "bending":
        from dasper.model.geometry import printable_diameter_range_mm
        from dasper.model.reduced_law import law_diameter_range_mm

        lat = act.lattice
        lo, hi = printable_diameter_range_mm(lat.radius_mm, lat.alpha_deg)
        law_lo, law_hi = law_diameter_range_mm(lat.radius_mm, lat.alpha_deg)
        if law_hi <= lo or law_lo >= hi:
            refusal = InputError(
                f"at {names.Ris_mm} {lat.radius_mm:g} and strand angle {lat.alpha_deg:.4g} deg "
                f"the reduced law covers strands of {law_lo:.3g}..{law_hi:.3g} mm, none "
                f"printable ({lo:g}..{hi:.3g} mm); " + law_alternative(names, "fill", True))
        elif t.tip_mm is None and t.elongation_mm is None:  # one diameter fixed
            side = 1 if t.d1_mm is not None else 2
            d = t.d1_mm if side == 1 else (t.d2_mm if t.d2_mm is not None else act.d2_mm)
            name = names.fixed_d_mm or (names.d1_mm if side == 1 else names.d2_mm)
            assert d is not None
            whose = "" if t.d1_mm is not None or t.d2_mm is not None else "'s default"
            refusal = law_fill_refusal(
                act, [(f"{name} {d:g} mm (the fixed side {side}{whose})", d)], names)
    if refusal is not None:
        raise refusal


# ---------------------------------------------------------------------------------------------
# solving


def _with_diameters(geometry: LatticeGeometry | Actuator, d1_mm: float, d2_mm: float
                    ) -> LatticeGeometry | Actuator:
    return dataclasses.replace(geometry, d1_mm=d1_mm, d2_mm=d2_mm)


def _lattice(geometry: LatticeGeometry | Actuator) -> LatticeGeometry:
    return geometry.lattice if isinstance(geometry, Actuator) else geometry


def _stiffness_inverse(target: Target, geo: LatticeGeometry, resin: Material
                       ) -> Callable[[tuple[float, float]], tuple[float, float]]:
    """The closed-form inverse of a stiffness target with the half stiffnesses scaled."""
    args = (geo.radius_mm, geo.alpha_deg, geo.layers, resin)
    if target.kind == "stiffness":
        k = target.stiffness_N_per_m
        assert k is not None  # Target.__post_init__

        def symmetric(scale: tuple[float, float]) -> tuple[float, float]:
            # a symmetric lattice: both halves scale alike
            d = float(diameter_for_stiffness_mm(k / (0.5 * sum(scale)), *args, q=4))
            return d, d

        return symmetric
    k1, k2 = target.half_stiffness_N_per_m or (0.0, 0.0)

    def halves(scale: tuple[float, float]) -> tuple[float, float]:
        return (float(diameter_for_stiffness_mm(k1 / scale[0], *args, q=2)),
                float(diameter_for_stiffness_mm(k2 / scale[1], *args, q=2)))

    return halves


def _bending_inverse(p: Problem, resin: Material, silicone: Silicone, found: dict[str, Any]
                     ) -> Callable[[tuple[float, float]], tuple[float, float]]:
    from dasper.model.inverse import inverse_design

    t, act, pressure = p.target, p.geometry, p.target.pressure_kPa
    if not isinstance(act, Actuator):
        raise InputError("a bending target needs an actuator (a silicone body), not a lattice")
    assert pressure is not None  # Target.__post_init__

    def inverse(scale: tuple[float, float]) -> tuple[float, float]:
        # inverse_design checks its targets and fixed diameters first (ValueError naming them)
        found["inv"] = inverse_design(
            pressure, bend_angle_deg=t.bend_angle_deg, bend_radius_mm=t.bend_radius_mm,
            elongation_mm=t.elongation_mm, tip_mm=t.tip_mm, d1_mm=t.d1_mm, d2_mm=t.d2_mm,
            actuator=act, silicone=silicone, resin=resin, stiffer_side=t.stiffer_side,
            stiffness_scale=scale, lattice_law=p.lattice_law)
        return found["inv"].d1_mm, found["inv"].d2_mm

    return inverse


def solve(p: Problem, progress: Callable[[str], None] | None = None) -> Solution:
    """The diameters that meet `p.target` by `p.fidelity`, their stiffness and, with
    pressures, the actuation.

    Raises InputError for a bad material or calibration, UnreachableTarget (a ValueError) for a
    target no printable diameter meets, ValueError for inconsistent model parameters (callers
    name them after their options or keys), NumericalError when a method fails. `progress`
    hears each step of an at-stroke design.
    """
    from dasper.calibration_use import printed_mm

    cal, resin, silicone = resolve_materials(
        p.materials, "frame" if p.fidelity in ("frame", "solid") else "linear")
    t, fidelity = p.target, p.fidelity
    method = f"{p.fidelity_name} {fidelity}"
    surface = surface_builder(fidelity)
    geometry = p.geometry

    def lattice_of(d1: float, d2: float) -> LatticeGeometry:
        return _lattice(_with_diameters(geometry, d1, d2))

    found: dict[str, Any] = {}
    iterations = 0
    if p.model != "balance" and t.kind == "bending":
        raise InputError(f"problem.model must be 'balance' for a bending target: the inverse "
                         f"designs run on the balance model (got {p.model!r})")
    if t.kind == "diameters":
        assert t.d1_mm is not None and t.d2_mm is not None  # Target.__post_init__
        d1, d2 = t.d1_mm, t.d2_mm
        if t.cad_diameters:  # the model sees the strands the printer makes
            d1, d2 = (printed_mm(d, cal, p.materials.resin) for d in (d1, d2))
        _check_law_range(p, d1, d2)
    else:
        _check_law_range(p, None, None)
        inverse = (_bending_inverse(p, resin, silicone, found) if t.kind == "bending"
                   else _stiffness_inverse(t, _lattice(geometry), resin))
        with numerical(f"{method} defect correction", ArithmeticError), _law_named(p), \
                _method_named(p):
            fixed = defect_correction(inverse, lattice_of, resin, fidelity, surface=surface)
        d1, d2, iterations = fixed.d1_mm, fixed.d2_mm, fixed.iterations
        if t.kind == "bending":
            d1, d2 = found["inv"].d1_mm, found["inv"].d2_mm
        elif p.lattice_law == "reduced" and isinstance(geometry, Actuator):
            # a stiffness target solved on an actuator (a design): its actuation follows
            refusal = law_fill_refusal(geometry, [(f"the solved d1 {d1:.4g} mm", d1),
                                                  (f"the solved d2 {d2:.4g} mm", d2)], p.names)
            if refusal is not None:
                raise refusal
    geometry = _with_diameters(geometry, d1, d2)
    at_stroke = None
    if t.at_stroke_mm is not None:  # K is the secant at that stroke of the coupon pull
        assert t.stiffness_N_per_m is not None
        at_stroke = dataclasses.replace(
            diameter_at_stroke(_lattice(geometry), resin, fidelity, t.stiffness_N_per_m,
                               t.at_stroke_mm, progress), small_strain_design_d_mm=d1)
        geometry = at_stroke.lattice
    lattice = _lattice(geometry)
    # the frame and solid methods' failures are numerical (their own types, and the solid's
    # ArithmeticError when no interior is usable); the model's limits, not the input's
    with numerical(method, ArithmeticError), _method_named(p):
        stiff = estimate_stiffness(lattice, resin, fidelity, surface=surface)
    closed = lattice_stiffness(lattice.d1_mm, lattice.d2_mm, lattice.radius_mm,
                               lattice.alpha_deg, lattice.layers, resin)
    warnings = tuple(closed_form_warnings(lattice)) if fidelity == "closed-form" \
        else tuple(stiff.warnings)
    solution = Solution(
        problem=p, lattice=lattice,
        actuator=geometry if isinstance(geometry, Actuator) else None,
        resin=resin, silicone=silicone, calibration=cal, stiffness=stiff, closed_form=closed,
        band_N_per_m=stiffness_band(lattice, resin), warnings=warnings,
        defect_iterations=iterations, inverse=found.get("inv"), at_stroke=at_stroke)
    if p.pressures_kPa:
        with _law_named(p):
            solution = dataclasses.replace(solution, actuation=simulate(solution, resin, silicone))
    return solution


@contextlib.contextmanager
def _method_named(p: Problem) -> Iterator[None]:
    """Around a stiffness method: a lattice the method has no model of (MethodNotApplicable,
    the corrected form's meeting joint cores) is refused naming the method's setting."""
    try:
        yield
    except MethodNotApplicable as exc:
        text = str(exc)
        if text.startswith("fidelity "):
            text = text[len("fidelity "):]
        raise InputError(f"{p.fidelity_name} {text}") from None


@contextlib.contextmanager
def _law_named(p: Problem) -> Iterator[None]:
    """Around the model's use of the reduced law: its LawRangeError, should a design reach it
    past the checks before the solve, is refused naming the problem's inputs."""
    from dasper.model.reduced_law import LawRangeError

    try:
        yield
    except LawRangeError as exc:
        act = p.geometry if isinstance(p.geometry, Actuator) else None
        raise law_refusal(exc, act, p.names) from None


def simulate(s: Solution, resin: Material | None = None, silicone: Silicone | None = None,
             pressures_kPa: list[float] | None = None) -> ActuationResult:
    """The actuation of the solved actuator over the problem's pressures (or these), with its
    materials or the ones given (a calibration band re-runs it with the modulus moved)."""
    from dasper.model.actuation import simulate as run_model

    if s.actuator is None:
        raise InputError("the actuation model needs an actuator (a silicone body), not a lattice")
    pressures = list(s.problem.pressures_kPa) if pressures_kPa is None else pressures_kPa
    return run_model(s.actuator, pressures,
                     silicone=s.silicone if silicone is None else silicone,
                     resin=s.resin if resin is None else resin,
                     stiffness_scale=s.stiffness_scale, lattice_law=s.problem.lattice_law,
                     model=s.problem.model, tensile_scale=tensile_scale(s))


def tensile_fitted(s: Solution) -> bool:
    """Whether the calibration fitted this resin's tensile modulus to robot tests."""
    cal = s.calibration
    return bool(cal is not None and cal.tensile_fitted
                and cal.tensile_resin == s.problem.materials.resin)


def tensile_scale(s: Solution) -> float:
    """The strands' tensile modulus over the flexural one: the calibration's (when it fitted
    this resin's), else 1 (the energy model's default; its outputs say so)."""
    cal = s.calibration
    if cal is None or cal.tensile_scale is None or cal.tensile_resin != s.problem.materials.resin:
        return 1.0
    return float(cal.tensile_scale)


def with_diameter_band(s: Solution, progress: Callable[[str], None] | None = None) -> Solution:
    """`s` with the diameters the other closed form asks for (the band of docs/speed-accuracy.md:
    the plain form against the joint-core corrected one), or why it has none."""
    p = s.problem
    fidelity = p.fidelity
    other = "corrected" if fidelity == "closed-form" else "closed-form"
    geometry = p.geometry
    inverse = _stiffness_inverse(p.target, _lattice(geometry), s.resin)
    band: dict[str, Any] = {fidelity: [s.d1_mm, s.d2_mm]}
    try:
        alt = defect_correction(
            inverse, lambda d1, d2: dataclasses.replace(s.lattice, d1_mm=d1, d2_mm=d2), s.resin,
            other)
        band[other] = [alt.d1_mm, alt.d2_mm]
    except (UnreachableTarget, ArithmeticError, MethodNotApplicable) as exc:
        band[other] = str(exc)  # the other form's answer, or why it has none
    if s.at_stroke is not None and isinstance(band[other], list):
        assert p.target.stiffness_N_per_m is not None and p.target.at_stroke_mm is not None
        d = band[other][0]  # the band at the same stroke
        at = diameter_at_stroke(dataclasses.replace(s.lattice, d1_mm=d, d2_mm=d), s.resin, other,
                                p.target.stiffness_N_per_m, p.target.at_stroke_mm, progress)
        band[other] = [at.lattice.d1_mm] * 2
    return dataclasses.replace(s, diameter_band_mm=band)


# ---------------------------------------------------------------------------------------------
# a stiffness at a stroke of the coupon pull


def check_at_stroke(stroke_mm: float, stiffness: float | None, fidelity: str) -> None:
    """Refuse `solve --at-stroke-mm` input before any solve starts."""
    if stiffness is None:
        raise InputError("--at-stroke-mm goes with --stiffness (a symmetric coupon)")
    if fidelity not in AT_STROKE_FIDELITIES:
        raise InputError(f"--at-stroke-mm works with --fidelity {', '.join(AT_STROKE_FIDELITIES)}"
                         f" (got {fidelity!r})")
    if not (math.isfinite(stroke_mm) and stroke_mm > 0):
        raise InputError(f"--at-stroke-mm must be a finite number > 0 mm (got {stroke_mm:g})")


def diameter_at_stroke(geo: LatticeGeometry, mat: Material, fidelity: str,
                       target_N_per_m: float, stroke_mm: float,
                       progress: Callable[[str], None] | None = None,
                       elements_per_segment: int | None = None) -> AtStroke:
    """The symmetric lattice whose stiffness at `stroke_mm` of the coupon pull is the target.

    The stiffness at a stroke S is the secant F(S) / S of the free coupon (clamped plate) on
    the nonlinear frame. It is carried to the chosen fidelity through the frame's stiffening
    factor: K_S(d) = K_fidelity(d) * (F(S) / S) / K_0,frame(d), so the small-strain design basis
    (closed form, corrected, frame) keeps its meaning and only the large-stretch factor is the
    frame's. Solved for d by fixed-point steps d <- d (target / K_S(d))^(1/4) (K ~ d^4 at small
    strain), from `geo`'s diameter, to 1e-4 relative. `progress` hears each step.
    """
    # the nonlinear frame (scipy.sparse) only for this target: a plain solve does not load it
    from dasper.model.coupon_pull import DEFAULT_COUPON_ELEMENTS, coupon_test

    elements = DEFAULT_COUPON_ELEMENTS if elements_per_segment is None else elements_per_segment
    check_at_stroke(stroke_mm, target_N_per_m, fidelity)
    d = geo.d1_mm
    history = []
    for _ in range(12):
        g = dataclasses.replace(geo, d1_mm=d, d2_mm=d)
        k_small = estimate_stiffness(g, mat, fidelity).stiffness_N_per_m
        curve = coupon_test(d, d, g.radius_mm, g.alpha_deg, g.layers, stroke_mm, stroke_mm, mat,
                            elements)
        factor = curve.force_N[-1] / (stroke_mm * 1e-3) / curve.small_strain_stiffness_N_per_m
        k_at = k_small * factor
        history.append((d, k_at))
        if progress is not None:
            progress(f"at-stroke design ({fidelity}): d {d:.5g} mm gives {k_at:.5g} N/m at "
                     f"{stroke_mm:g} mm")
        if abs(k_at / target_N_per_m - 1.0) < 1e-4:
            return AtStroke(
                lattice=g, stroke_mm=stroke_mm, stiffness_at_stroke_N_per_m=k_at,
                small_strain_stiffness_N_per_m=k_small, stiffening_factor=factor,
                max_strand_strain=float(curve.max_surface_strain[-1]),
                contact_stroke_mm=None if math.isnan(curve.contact_stroke_mm)
                else float(curve.contact_stroke_mm),
                iterations=len(history),
                method="secant F(S)/S of the free coupon on the nonlinear frame, as a factor on "
                       f"the {fidelity} small-strain stiffness")
        d *= (target_N_per_m / k_at) ** 0.25
    raise ArithmeticError(f"--at-stroke-mm: no diameter found in {len(history)} steps "
                          f"(last d {history[-1][0]:.4g} mm, K {history[-1][1]:.4g} N/m)")
