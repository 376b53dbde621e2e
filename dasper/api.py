"""dasper's Python front door: one function per command, each returning a typed result whose
`.to_json()` is a JSON-able dict. `import dasper` re-exports them (lazily, dasper/__init__.py):

========================  =======================================  ===========================
function                  what it does                             returns
========================  =======================================  ===========================
design(spec, out_dir)     spec -> solve -> lattice -> mold ->      dasper.design_record.Design
                          checks -> report, into a folder
solve(problem)            the strand diameters that meet a         dasper.solve.Solution
                          Target, their stiffness, the actuation
simulate(d1, d2, p)       an actuator's stiffness and its bend,    dasper.solve.Solution
                          elongation and tip per pressure
coupon(lattice)           the paper's coupon pull test on the      dasper.model.coupon_pull.
                          nonlinear frame                          CouponCurve
calibrate(samples)        the resin's modulus and the silicone's   CalibrationResult
                          C1 fitted to pull tests
read_spec(path)           a validated design spec                  dasper.spec.Spec
build_lattice(geometry)   the printable quad-helix lattice         LatticeResult
build_mold(actuator)      the casting mold and its checks          MoldResult
check_mesh(mesh)          printability checks of a part            ChecksResult
========================  =======================================  ===========================

Bad input raises dasper.errors.InputError (a ValueError) with one line naming the parameter,
the rule and the value, as the command line does (exit code 2 there); a numerical method that
fails raises dasper.errors.NumericalError (an ArithmeticError; exit code 3); a file that cannot
be written or read dasper.errors.EnvError (exit code 74).

No click here and no dasper.cli: the command line is built on the same services, not on this
module. The geometry library (manifold3d, trimesh) loads only when a function that builds or
checks a part runs.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dasper.design_record import Design, finite_json
from dasper.errors import InputError, numerical, user_parameters, writing
from dasper.law_range import InputNames
from dasper.model.actuation import DEFAULT_LATTICE_LAW, LATTICE_LAWS, MODELS
from dasper.model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    DEFAULT_TOLERANCE_MM,
    PRINT_RESINS,
    RESINS,
    SILICONES,
    Material,
)
from dasper.model.fidelity import DEFAULT_FIDELITY, FIDELITIES
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.model.progress import Progress, Step, emit, reporting
from dasper.ranges import RANGES, Range
from dasper.solve import Materials, Problem, Solution, Target
from dasper.solve import solve as solve_problem
from dasper.spec import DEFAULT_PRESSURES_KPA, Spec

if TYPE_CHECKING:
    import trimesh

    from dasper.cad.checks import CheckResult
    from dasper.cad.lattice import LatticeMesh
    from dasper.model.calibration import ResinFit, SiliconeFit
    from dasper.model.coupon_pull import CouponCurve
    from dasper.model.tensile import TensileFit
    from dasper.molds.mold import MoldParts

__all__ = [
    "CalibrationResult",
    "ChecksResult",
    "LatticeResult",
    "MoldResult",
    "build_lattice",
    "build_mold",
    "calibrate",
    "check_mesh",
    "coupon",
    "design",
    "read_spec",
    "simulate",
    "solve",
]

#: what a refusal calls the inputs of `simulate`: its own parameters
SIMULATE_NAMES = InputNames("actuator.alpha_deg", "actuator.L_mm", "actuator.Ris_mm", "d1_mm",
                            "d2_mm", None, 'lattice_law="linear"')


# ---------------------------------------------------------------------------------------------
# checking the arguments: one line naming the parameter, the rule and the value


def _number(name: str, value: Any, rule: Range | None = None) -> float:
    """`value` as a float inside `rule` (InputError naming `name` otherwise)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a number (got {value!r})")
    v = float(value)
    broken = (rule.violation(v) if rule is not None
              else None if math.isfinite(v) else f"must be finite (got {value!r})")
    if broken is not None:
        raise InputError(f"{name} {broken}")
    return v


def _choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    allowed = list(allowed)
    if value not in allowed:
        raise InputError(f"{name} must be one of {', '.join(allowed)} (got {value!r})")
    return value


def _instance(name: str, value: Any, kind: Any, what: str) -> Any:
    if not isinstance(value, kind):
        raise InputError(f"{name} must be {what} (got {type(value).__name__} {value!r})")
    return value


def _path(name: str, value: Any) -> Path:
    if not isinstance(value, str | os.PathLike) or str(value) == "":
        raise InputError(f"{name} must be a file or folder path (got {value!r})")
    return Path(value)


def _pressures(name: str, values: Any) -> tuple[float, ...]:
    if isinstance(values, numbers.Real):
        values = [values]
    if isinstance(values, str) or not isinstance(values, Iterable):
        raise InputError(f"{name} must be a list of pressures in kPa (got {values!r})")
    out = tuple(_number(f"{name}[{i}]", v, RANGES["pressure_kPa"]) for i, v in enumerate(values))
    if len(out) > 1000:
        raise InputError(f"{name} must hold at most 1000 pressures (got {len(out)})")
    return out


def _materials(value: Materials | None) -> Materials:
    if value is None:
        value = Materials()
    _instance("materials", value, Materials, "a dasper.Materials")
    _choice("materials.resin", value.resin, sorted(RESINS))
    _choice("materials.silicone", value.silicone, sorted(SILICONES))
    return value


def _resin(name: str, value: str | Material) -> str | Material:
    return value if isinstance(value, Material) else _choice(name, value, sorted(RESINS))


# ---------------------------------------------------------------------------------------------
# solve and simulate


def _solve(problem: Problem, progress: Progress | None, prefix: str = "") -> Solution:
    # the model's checks of the targets and its unreachable targets are ValueErrors: bad input
    with reporting(progress), user_parameters(prefix=prefix):
        return solve_problem(problem, progress=progress)


def solve(problem: Problem, progress: Progress | None = None) -> Solution:
    """The strand diameters that meet a target, their stiffness and, given pressures, the
    actuation (what `dasper solve` and `dasper simulate` print).

    Parameters
    ----------
    problem : dasper.Problem
        The target (dasper.Target: a stiffness, two half stiffnesses, a bend at a pressure, or
        given diameters), the lattice or actuator it is solved on (its diameters are
        placeholders the solve replaces, mm), the materials, the stiffness method
        (`fidelity`), the actuation model's lattice law and the pressures to simulate (kPa;
        none: no actuation).
    progress : callable, optional
        Hears each step of a long solve: a line (str) or a dasper.model.progress.Step.

    Returns
    -------
    dasper.solve.Solution
        `d1_mm`, `d2_mm` : the solved strand diameters of side 1 (x > 0) and side 2 (x < 0),
        mm; `stiffness.stiffness_N_per_m` : the lattice's axial stiffness by the chosen
        method, N/m; `inverse` : a bending target's achieved state; `actuation.states` : bend
        (deg), radius (mm), elongation (mm), tip (mm) per pressure. `.to_json()` is
        `dasper solve --json`'s object.

    Raises
    ------
    InputError
        A bad target, material or calibration, or a target no printable diameter meets; the
        message names the Problem's field (``problem.target: ...``,
        ``problem.geometry.alpha_deg ...``) unless the Problem carries names of its own.
    NumericalError
        A stiffness method or the actuation model failed on input inside the ranges.
    """
    _instance("problem", problem, Problem, "a dasper.Problem")
    _instance("problem.target", problem.target, Target, "a dasper.Target")
    _instance("problem.geometry", problem.geometry, LatticeGeometry | Actuator,
              "a dasper.LatticeGeometry or a dasper.Actuator")
    _choice("problem.fidelity", problem.fidelity, FIDELITIES)
    _choice("problem.lattice_law", problem.lattice_law, LATTICE_LAWS)
    _choice("problem.model", problem.model, MODELS)
    _pressures("problem.pressures_kPa", problem.pressures_kPa)
    changes: dict[str, Any] = {"materials": _materials(problem.materials)}
    # as the design's "[target]: ...": what the model refuses is the target's
    return _solve(dataclasses.replace(problem, **changes), progress, prefix="problem.target: ")


def simulate(d1_mm: float, d2_mm: float,
             pressures_kPa: Sequence[float] | float = DEFAULT_PRESSURES_KPA,
             actuator: Actuator | None = None, *, materials: Materials | None = None,
             fidelity: str = DEFAULT_FIDELITY, lattice_law: str = DEFAULT_LATTICE_LAW,
             progress: Progress | None = None) -> Solution:
    """The forward model of one actuator: its lattice stiffness and, per pressure, its bend,
    elongation and tip (`dasper simulate --d1 D1 --d2 D2 --pressure-kpa ...`).

    Parameters
    ----------
    d1_mm : float
        Strand diameter of side 1 (x > 0), mm, as drawn (a calibration's as-printed offset
        is added for the model); 0.01..10.
    d2_mm : float
        Strand diameter of side 2 (x < 0), mm, as d1_mm.
    pressures_kPa : sequence of float or float, default 0, 10, ..., 80
        Gauge pressures, kPa, each 0..120 (at most 1000); empty: the stiffness alone.
    actuator : dasper.Actuator, optional
        The silicone body and its lattice geometry (Ris_mm, tis_mm, alpha_deg, L_mm, ri_mm,
        ro_mm, cap_mm; mm, deg); its d1_mm and d2_mm are replaced by the ones above. Default:
        the paper's body (DAS-PER A's; with d1 1.0, d2 2.0 it is DAS-PER B).
    materials : dasper.Materials, optional
        Resin, silicone, their overrides and a calibration file. Default: the tables'.
    fidelity : str, default "closed-form"
        Stiffness method: "closed-form", "corrected", "frame" or "solid".
    lattice_law : str, default "reduced"
        Half-lattice force law of the actuation model: "reduced" (the nonlinear frame's
        reduced law) or "linear" (the paper's springs).
    progress : callable, optional
        Hears each step of a long run: a line (str) or a dasper.model.progress.Step.

    Returns
    -------
    dasper.solve.Solution
        `stiffness.stiffness_N_per_m` (N/m) and `stiffness.half_stiffness_N_per_m` (N/m per
        side); `actuation.states`, one per pressure: `bend_angle_deg` (deg),
        `bend_radius_mm` (mm, None when straight), `elongation_mm` (mm), `tip_mm` (lateral,
        axial; mm), `warnings`. `.to_json()` is `dasper simulate --json`'s object.

    Raises
    ------
    InputError
        A value outside its range, an actuator the model does not cover (named by the
        parameter: ``d1_mm``, ``actuator.alpha_deg``, ...).
    NumericalError
        The stiffness method or the actuation model failed on input inside the ranges.
    """
    d1 = _number("d1_mm", d1_mm, RANGES["d_mm"])
    d2 = _number("d2_mm", d2_mm, RANGES["d_mm"])
    pressures = _pressures("pressures_kPa", pressures_kPa)
    act = Actuator() if actuator is None else _instance("actuator", actuator, Actuator,
                                                        "a dasper.Actuator")
    _choice("fidelity", fidelity, FIDELITIES)
    _choice("lattice_law", lattice_law, LATTICE_LAWS)
    with user_parameters(prefix="actuator: "):
        act = dataclasses.replace(act, d1_mm=d1, d2_mm=d2)
        act.lattice  # noqa: B018 - the layer count from the length is validated here
    # the model sees the strands the printer makes: as drawn plus the calibration's offset
    target = Target("diameters", d1_mm=d1, d2_mm=d2, cad_diameters=True)
    problem = Problem(target, act, _materials(materials), fidelity, lattice_law, pressures,
                      fidelity_name="fidelity", names=SIMULATE_NAMES)
    return _solve(problem, progress)


# ---------------------------------------------------------------------------------------------
# specs and designs


def read_spec(path: str | os.PathLike | None = None,
              overrides: Mapping[str, Any] | None = None) -> Spec:
    """Read and validate a design spec (docs/spec.md), with overrides merged key by key.

    Parameters
    ----------
    path : str or os.PathLike, optional
        A TOML spec file (examples/*.toml). None: the built-in default, DAS-PER A.
    overrides : mapping of str to value, optional
        "section.key" (or "name") to a value, as `dasper design --set section.key=VALUE`:
        ``{"target.d1_mm": 1.0, "actuator.L_mm": 60.0}``; units as the spec's keys
        (mm, deg, kPa, N/m).

    Returns
    -------
    dasper.spec.Spec
        Every key present, the defaults filled in; `values[section][key]`, `name`, `given`
        (the keys set by the file or the overrides).

    Raises
    ------
    InputError
        An unreadable or invalid spec, an unknown key, a value outside its range (a SpecError
        naming the key, the rule and the value).
    """
    from dasper.spec import parse, read, with_overrides

    if path is None:
        spec = parse({}, source="built-in default (DAS-PER A)")
    else:
        spec = read(_path("path", path))
    if overrides:
        _instance("overrides", overrides, Mapping, "a mapping of 'section.key' to a value")
        spec = with_overrides(spec, dict(overrides))
    return spec


def design(spec: Spec | str | os.PathLike | None, out_dir: str | os.PathLike, *,
           overrides: Mapping[str, Any] | None = None, force: bool = False,
           progress: Progress | None = None) -> Design:
    """Design to print (`dasper design`): solve, simulate, build the lattice and the mold,
    check them and write every file and the report into `out_dir`.

    Parameters
    ----------
    spec : dasper.spec.Spec, str, os.PathLike or None
        A spec (from `read_spec`) or the path of a spec file; None: the built-in DAS-PER A.
    out_dir : str or os.PathLike
        The folder to write. It appears whole when every stage has succeeded; on an error
        nothing is left behind.
    overrides : mapping of str to value, optional
        Spec keys to override, as `read_spec`'s (``{"target.d1_mm": 1.0}``).
    force : bool, default False
        Replace an existing `out_dir` that dasper wrote (a folder holding anything else is
        refused).
    progress : callable, optional
        Hears each stage ("[1/6] solve ...") and each step of a long one.

    Returns
    -------
    dasper.design_record.Design
        `solved` (report.json's "solved": d1_mm, d2_mm in mm, stiffness_N_per_m in N/m, ...),
        `actuation`, `checks` (rows with "status" "pass" | "warn" | "fail"), `files` (name to
        size in bytes), `notes`, `timings_s`. `.to_json()` is report.json's object.

    Raises
    ------
    InputError
        A bad spec, an unreachable target, a part that would not print, or an `out_dir`
        that exists (without `force`) or holds files dasper did not write.
    NumericalError
        A numerical method failed on input inside the ranges.
    EnvError
        `out_dir` could not be written (the message names the path).
    """
    from dasper.pipeline import run_design

    folder = _path("out_dir", out_dir)
    if not isinstance(spec, Spec):
        spec = read_spec(spec, overrides)
    elif overrides:
        from dasper.spec import with_overrides

        spec = with_overrides(spec, dict(overrides))
    try:
        with reporting(progress), writing(folder):
            return run_design(spec, folder, force=force, progress=progress)
    except InputError as exc:  # cad.exchange's refusals name the command line's option
        text = str(exc)
        if "--force" not in text:
            raise
        text = text.replace("use --force", "pass force=True").replace("--force:", "force:")
        raise type(exc)(text) from None


# ---------------------------------------------------------------------------------------------
# the coupon pull and the calibration


def coupon(lattice: LatticeGeometry, stroke_mm: float = 30.0, step_mm: float = 5.0, *,
           resin: str | Material = DEFAULT_RESIN, plate: str = "clamped",
           elements_per_segment: int | None = None,
           progress: Progress | None = None) -> CouponCurve:
    """The paper's pull test of a free lattice coupon on the nonlinear (corotational) frame
    (`dasper coupon`): force, tangent, strand strain and contact along the stroke.

    Parameters
    ----------
    lattice : dasper.LatticeGeometry
        The coupon: radius_mm, alpha_deg, layers, d1_mm, d2_mm (mm, deg); the paper's
        Table II coupons are ``LatticeGeometry(radius_mm=5, alpha_deg=15, layers=10,
        d1_mm=d, d2_mm=d)``.
    stroke_mm : float, default 30
        Total pull of the plate, mm (> 0, at most 5 x the lattice length).
    step_mm : float, default 5
        Increment of the protocol, mm (> 0, <= stroke_mm, at most 200 increments).
    resin : str or dasper.model.constants.Material, default "flexible-resin"
        The lattice's resin: a key of dasper.model.constants.RESINS or a Material.
    plate : str, default "clamped"
        The pulled plate: "clamped" (no sideways motion, the paper's grips) or "guided".
    elements_per_segment : int, optional
        Beam elements per quarter-turn segment (2..64; default 8).
    progress : callable, optional
        Hears the pull's progress (dasper.model.progress.Step, mm of stroke).

    Returns
    -------
    dasper.model.coupon_pull.CouponCurve
        `stroke_mm` (mm), `force_N` (N), `tangent_N_per_m` (N/m) per reported state,
        `small_strain_stiffness_N_per_m` (N/m), `max_surface_strain` (-),
        `contact_stroke_mm` (mm; nan: no contact). `.to_json()` holds them as lists.

    Raises
    ------
    InputError
        A value outside its range (named).
    NumericalError
        The nonlinear path could not be followed to the stroke.
    """
    from dasper.model.coupon_pull import COUPON_PLATES, DEFAULT_COUPON_ELEMENTS, coupon_test

    geo = _instance("lattice", lattice, LatticeGeometry, "a dasper.LatticeGeometry")
    stroke = _number("stroke_mm", stroke_mm, RANGES["stroke_mm"])
    step = _number("step_mm", step_mm, RANGES["stroke_mm"])
    if step > stroke:
        raise InputError(f"step_mm must not exceed stroke_mm (got {step:g} > {stroke:g})")
    if stroke / step > 200:
        raise InputError(f"stroke_mm / step_mm must be at most 200 increments "
                         f"(got {stroke / step:.0f})")
    if stroke > 5.0 * geo.length_mm:
        raise InputError(f"stroke_mm must be at most 5 x the lattice length "
                         f"{geo.length_mm:.3g} mm (got {stroke:g})")
    material = _resin("resin", resin)
    _choice("plate", plate, COUPON_PLATES)
    elements = DEFAULT_COUPON_ELEMENTS if elements_per_segment is None else elements_per_segment
    if isinstance(elements, bool) or not isinstance(elements, int) or not 2 <= elements <= 64:
        raise InputError(f"elements_per_segment must be a whole number in 2..64 "
                         f"(got {elements_per_segment!r})")

    def pulled(lam_m: float, end_m: float) -> None:
        emit(progress, Step(f"coupon pull to {end_m * 1e3:g} mm", lam_m, end_m))

    with user_parameters(), numerical("the coupon pull on the nonlinear frame", ArithmeticError):
        return coupon_test(geo.d1_mm, geo.d2_mm, geo.radius_mm, geo.alpha_deg, geo.layers,
                           stroke, step, material, elements, plate, progress=pulled)


@dataclass(frozen=True)
class CalibrationResult:
    """The fits of `calibrate` and the calibration file they make.

    Attributes
    ----------
    resin : dasper.model.calibration.ResinFit or None
        The resin's fit (None: the samples hold no coupon): `scale` (-, on the data sheet's
        modulus), `E_effective_Pa` (Pa), `diameter_offset_mm` (mm, as printed less as
        drawn), `band` (-, relative leave-one-out error), `coupons` (per coupon, N/m).
    silicone : dasper.model.calibration.SiliconeFit or None
        The silicone's fit (None: no cylinder): `C1_Pa` (Pa), `r_squared`, `band`.
    toml : str
        The calibration file's text.
    calibration_file : pathlib.Path or None
        Where it was written (None: not written); give it to
        ``dasper.Materials(calibration_file=...)`` to calibrate a prediction.
    tensile : dasper.model.tensile.TensileFit or None
        The strands' tensile modulus (energy model): `scale` (-, on the flexural modulus),
        `E_tensile_Pa` (Pa), `fitted` (False: no robot sample, the scale is 1), `robots`.
    """

    resin: ResinFit | None
    silicone: SiliconeFit | None
    toml: str
    calibration_file: Path | None = None
    tensile: TensileFit | None = None

    @property
    def warnings(self) -> tuple[str, ...]:
        """Every warning of the fits, the resin's first."""
        return (*(self.resin.warnings if self.resin else ()),
                *(self.silicone.warnings if self.silicone else ()),
                *(self.tensile.warnings if self.tensile else ()))

    def to_json(self) -> dict[str, Any]:
        """`dasper calibrate --json`'s object: the fits' numbers per material, and the file."""
        from dasper.calibration_io import fit_dict

        out = fit_dict(self.resin, self.silicone, self.tensile)
        out["calibration_file"] = (None if self.calibration_file is None
                                   else str(self.calibration_file))
        return finite_json(out)


def calibrate(samples_file: str | os.PathLike, out: str | os.PathLike | None = None, *,
              model: str | None = None, allow_wide_band: bool | None = None,
              force: bool = False, progress: Progress | None = None) -> CalibrationResult:
    """Fit the resin's modulus scale (and the as-printed diameter offset, from calipered
    diameters) and the silicone's C1 to pull tests (`dasper calibrate`).

    Parameters
    ----------
    samples_file : str or os.PathLike
        The samples TOML file: [[coupon]] and [[cylinder]] tests (docs/calibration.md;
        examples/calibration/paper-coupons.toml).
    out : str or os.PathLike, optional
        The calibration file to write (.toml); None: nothing is written (the text is in the
        result's `toml`).
    model : str, optional
        The coupon model the scale is fitted to: "frame" (the default, the nonlinear frame)
        or "linear" (the closed form); predictions should use the same.
    allow_wide_band : bool, optional
        Keep a leave-one-out band wider than +-50 % (refused otherwise). Default: the samples
        file's [fit] allow_wide_band, else False.
    force : bool, default False
        Replace an existing `out`.
    progress : callable, optional
        Hears each coupon's model run.

    Returns
    -------
    CalibrationResult
        `resin` and `silicone` fits, the file's `toml` text and `calibration_file`.

    Raises
    ------
    InputError
        An unreadable or invalid samples file, a fit refused as ill-posed or unphysical
        (stiffness not rising with d, a band too wide), an `out` that exists without `force`.
    NumericalError
        The coupon model failed.
    EnvError
        A file could not be read or written (the message names it).
    """
    from dasper.calibration_io import calibration_toml, fit_tensile_samples, read_samples
    from dasper.model.calibration import (
        DEFAULT_PREDICTOR,
        PREDICTORS,
        fit_resin,
        fit_silicone,
        predictor_named,
    )

    samples = _path("samples_file", samples_file)
    name = _choice("model", DEFAULT_PREDICTOR if model is None else model, sorted(PREDICTORS))
    out_path = None if out is None else _path("out", out)
    if out_path is not None:
        if out_path.exists() and not force:
            raise InputError(f"out: {out_path} exists; pass force=True to replace it")
        if not out_path.parent.is_dir():
            raise InputError(f"out: folder {str(out_path.parent)!r} does not exist")
    if allow_wide_band is not None and not isinstance(allow_wide_band, bool):
        raise InputError(f"allow_wide_band must be True, False or None (got {allow_wide_band!r})")
    with reporting(progress), user_parameters():
        with writing(samples):
            coupons, cylinders, robots, options = read_samples(samples)
        wide = (options.get("allow_wide_band", False) if allow_wide_band is None
                else allow_wide_band)
        resin = silicone = None
        if coupons:
            with numerical(f"the {name} coupon model", ArithmeticError):
                resin = fit_resin(coupons, predictor_named(name, progress=progress),
                                  diameter_offset=options.get("diameter_offset", "auto"),
                                  allow_wide_band=wide)
        if cylinders:
            silicone = fit_silicone(cylinders, allow_wide_band=wide)
        with numerical("the energy model", ArithmeticError):
            tensile = fit_tensile_samples(robots, resin)
    call = (f"dasper.calibrate({str(samples)!r}" + (f", {str(out_path)!r}" if out_path else "")
            + f", model={name!r})")
    text = calibration_toml(samples, resin, silicone, call, tensile=tensile)
    if out_path is not None:
        from dasper.cad.exchange import write_file_atomic

        with writing(out_path):
            write_file_atomic(out_path, text.encode())
    return CalibrationResult(resin, silicone, text, out_path, tensile)


# ---------------------------------------------------------------------------------------------
# parts: the lattice, the mold, the checks


@dataclass(frozen=True)
class LatticeResult:
    """A built lattice (`build_lattice`): the mesh and what it measures.

    Attributes
    ----------
    mesh : dasper.cad.lattice.LatticeMesh
        The watertight body: `vertices` (n, 3) mm, `faces` (m, 3), `manifold`, `geometry`.
    vertex_count : int
        Vertices of the triangle mesh.
    face_count : int
        Triangles of the mesh.
    volume_mm3 : float
        Volume of the part, mm^3 (resin: volume_mm3 / 1000 mL).
    genus : int
        Genus of the body (through-holes), 2 n - 1 for n layer gaps, + 4 with end rings.
    """

    mesh: LatticeMesh
    vertex_count: int
    face_count: int
    volume_mm3: float
    genus: int

    @property
    def geometry(self) -> LatticeGeometry:
        """The lattice built (mm, deg)."""
        return self.mesh.geometry

    def write(self, path: str | os.PathLike, resin: str = DEFAULT_RESIN) -> Path:
        """Write the part as binary STL (mm) or 3MF (upright on the plate, with the design's
        metadata), by the suffix of `path`; returns the path written. `resin`: a key of
        dasper.model.constants.RESINS, named in a 3MF."""
        from dasper.cad.exchange import export_lattice

        target = _path("path", path)
        key = _choice("resin", resin, sorted(RESINS))
        with writing(target), user_parameters():
            return export_lattice(target, self.mesh, resin=RESINS[key].name)

    def to_json(self) -> dict[str, Any]:
        g = self.mesh
        return finite_json({
            "geometry": dataclasses.asdict(g.geometry), "length_mm": g.geometry.length_mm,
            "tolerance_mm": g.tolerance_mm, "end_rings": g.end_rings,
            "vertex_count": self.vertex_count, "face_count": self.face_count,
            "volume_mm3": self.volume_mm3, "resin_volume_mL": self.volume_mm3 / 1000.0,
            "genus": self.genus, "z_range_mm": list(g.z_range_mm),
            "predicted_deviation_mm": g.predicted_deviation_mm})


def build_lattice(geometry: LatticeGeometry | Actuator | None = None,
                  tolerance_mm: float = DEFAULT_TOLERANCE_MM, *,
                  end_rings: bool = True) -> LatticeResult:
    """Build the printable quad-helix lattice as one watertight body (`dasper lattice`).

    Parameters
    ----------
    geometry : dasper.LatticeGeometry or dasper.Actuator, optional
        The lattice (radius_mm, alpha_deg, layers, d1_mm, d2_mm; mm, deg), or an actuator,
        whose lattice is built and held to fit in its silicone wall. Default: DAS-PER A's.
    tolerance_mm : float, default 0.025
        Chordal tolerance: the mesh stays within it of the exact surface, mm (0.005..0.5).
    end_rings : bool, default True
        Add the flat end collars.

    Returns
    -------
    LatticeResult
        The mesh, its vertex and face counts, volume (mm^3) and genus; `.write(path)` writes
        it as STL or 3MF.

    Raises
    ------
    InputError
        A lattice that would not print as designed (strands below the resin's minimum,
        merged layers, too tall for the printer), or one that does not fit its actuator; the
        message names the parameter.
    NumericalError
        The union of the strands failed (not one body, wrong genus).
    """
    from dasper.cad.lattice import LatticeBuildError, check_printable
    from dasper.cad.lattice import build_lattice as build

    shape = Actuator().lattice if geometry is None else _instance(
        "geometry", geometry, LatticeGeometry | Actuator,
        "a dasper.LatticeGeometry or a dasper.Actuator")
    tol = _number("tolerance_mm", tolerance_mm, RANGES["tolerance_mm"])
    rings = _instance("end_rings", end_rings, bool, "True or False")
    actuator = shape if isinstance(shape, Actuator) else None
    with user_parameters():
        lattice = shape.lattice if isinstance(shape, Actuator) else shape
        check_printable(lattice, rings)  # before the build: named, not a failed union
    with user_parameters(), numerical("the lattice build", LatticeBuildError):
        mesh = build(lattice, tolerance_mm=tol, end_rings=rings, actuator=actuator)
    return LatticeResult(mesh, int(mesh.vertices.shape[0]), mesh.triangles, mesh.volume_mm3,
                         mesh.expected_genus)


@dataclass(frozen=True)
class ChecksResult:
    """Printability checks of one part (`check_mesh`), each row with its limit and source.

    Attributes
    ----------
    part : str
        What was checked (a file's stem, "internal_structure", "mold", ...).
    resin : str
        The resin whose rules applied (a key of dasper.model.constants.PRINT_RESINS).
    rows : tuple of dasper.cad.checks.CheckResult
        One per check: `name`, `status` ("pass" | "warn" | "fail"), `value` and `limit` in
        `unit`, `comparison`, `source`, `detail`.
    """

    part: str
    resin: str
    rows: tuple[CheckResult, ...]

    @property
    def overall(self) -> str:
        """The worst status: "pass", "warn" or "fail"."""
        from dasper.cad.checks import worst_status

        return worst_status(self.rows).value

    @property
    def passed(self) -> bool:
        """No check failed (a warning passes: the part prints, with care)."""
        return all(r.passed for r in self.rows)

    def to_json(self) -> dict[str, Any]:
        """`dasper check --json`'s rows (CheckResult.to_dict) with the part and the verdict."""
        return finite_json({"part": self.part, "resin": self.resin, "overall": self.overall,
                            "passed": self.passed,
                            "checks": [{"part": self.part, **r.to_dict()} for r in self.rows]})


def check_mesh(mesh: str | os.PathLike | LatticeResult | trimesh.Trimesh, *,
               resin: str = DEFAULT_RESIN, only: Iterable[str] | None = None) -> ChecksResult:
    """Printability checks of a part as it stands (z up: its print orientation), each against
    its limit (`dasper check`): watertight, one body, self-intersection, build volume, wall
    thickness, overhangs, standing, cups, resin volume.

    Parameters
    ----------
    mesh : str, os.PathLike, LatticeResult or trimesh.Trimesh
        A mesh file in mm (STL, 3MF, OBJ, PLY; read as a printer reads it), a built lattice
        (checked as its STL reads back, with the slit between its layers), or a mesh in mm.
    resin : str, default "flexible-resin"
        The resin it is printed in, whose rules apply: a key of
        dasper.model.constants.PRINT_RESINS.
    only : iterable of str, optional
        The names of the checks to run (dasper.cad.checks.MESH_CHECKS); default: all.

    Returns
    -------
    ChecksResult
        The rows (dasper.cad.checks.CheckResult), `overall` and `passed`.

    Raises
    ------
    InputError
        A file that cannot be read as a mesh, an unknown resin or check (named).
    EnvError
        The file could not be read.
    """
    from dasper.cad import checks as cad_checks

    key = _choice("resin", resin, PRINT_RESINS)
    names = None if only is None else list(only)
    rows: list[CheckResult] = []
    if isinstance(mesh, LatticeResult):
        from dasper.cad.exchange import stl_round_trip_surface

        part = "internal_structure"
        surface = stl_round_trip_surface(mesh.mesh.vertices, mesh.mesh.faces)
        if names is None:
            rows.append(cad_checks.slit_check(mesh.geometry))
    elif isinstance(mesh, str | os.PathLike):
        from dasper.cad.exchange import read_surface

        path = _path("mesh", mesh)
        part = path.stem
        with writing(path), user_parameters(prefix="mesh: "):
            surface = read_surface(path)
    elif hasattr(mesh, "faces") and hasattr(mesh, "vertices"):
        part, surface = "mesh", mesh
    else:
        raise InputError(f"mesh must be a mesh file path, a LatticeResult or a trimesh.Trimesh "
                         f"(got {type(mesh).__name__})")
    with user_parameters():
        rows += cad_checks.check_mesh(surface, material=key, only=names)
    return ChecksResult(part, key, tuple(rows))


@dataclass(frozen=True)
class MoldResult:
    """A built casting mold (`build_mold`) and its checks.

    Attributes
    ----------
    parts : dasper.molds.mold.MoldParts
        The printed parts (`parts["mold_half_1"]`, `"mold_half_2"`, `"center_pin"`), the
        casting, the seated lattice; `silicone_volume_mm3` (mm^3), `mix_mass_g`,
        `part_a_g`, `part_b_g` (g), `clearances_mm`, `cover_mm` (mm).
    checks : ChecksResult
        Every mold check (dasper.molds.checks.check_mold): watertight parts in the build
        volume, no overlaps, cavity dimensions, cover, fits, silicone volume.
    """

    parts: MoldParts
    checks: ChecksResult

    def write(self, out_dir: str | os.PathLike) -> dict[str, str]:
        """Write the parts (STL), the grey-resin plate (3MF), the section picture (PNG) and
        mold.json into `out_dir` (`dasper mold -o DIR`); returns the paths by name."""
        from dasper.molds.files import write_mold

        folder = _path("out_dir", out_dir)
        with writing(folder), user_parameters(prefix="out_dir: "):
            return write_mold(self.parts, folder, list(self.checks.rows))["paths"]

    def to_json(self) -> dict[str, Any]:
        """mold.json's summary: the actuator, volumes (mm^3), masses (g), clearances and cover
        (mm), concentricity (mm) and the checks' rows."""
        from dasper.molds.files import summary

        return finite_json(_json_numbers({**summary(self.parts, list(self.checks.rows)),
                                         "overall": self.checks.overall}))


def build_mold(actuator: Actuator | None = None, tolerance_mm: float = DEFAULT_TOLERANCE_MM,
               *, silicone: str = DEFAULT_SILICONE,
               lattice: LatticeResult | None = None) -> MoldResult:
    """Build the two mold halves, the center pin, the seated lattice and the casting, and
    check them (`dasper mold`).

    Parameters
    ----------
    actuator : dasper.Actuator, optional
        The robot to cast (Ris_mm, tis_mm, alpha_deg, L_mm, ri_mm, ro_mm, d1_mm, d2_mm,
        cap_mm; mm, deg). Default: DAS-PER A.
    tolerance_mm : float, default 0.025
        Chordal tolerance of every curved surface, mm (0.005..0.5).
    silicone : str, default "ecoflex-00-35"
        The silicone poured: a key of dasper.model.constants.SILICONES (density, mix ratio).
    lattice : LatticeResult, optional
        The lattice already built for this actuator (`build_lattice(actuator)`); built here
        if not given.

    Returns
    -------
    MoldResult
        The parts and the checks; `.write(out_dir)` writes the files.

    Raises
    ------
    InputError
        Geometry the mold cannot cast (cap too thin, a lattice that does not fit between the
        tube and the wall, a tube too thin for its pin), or a lattice that would not print;
        the message names the parameter.
    NumericalError
        A boolean of the mold's solids failed.
    """
    from dasper.molds.checks import check_mold
    from dasper.molds.mold import build_mold as build

    act = Actuator() if actuator is None else _instance("actuator", actuator, Actuator,
                                                        "a dasper.Actuator")
    tol = _number("tolerance_mm", tolerance_mm, RANGES["tolerance_mm"])
    _choice("silicone", silicone, sorted(SILICONES))
    if lattice is not None:
        _instance("lattice", lattice, LatticeResult, "a LatticeResult (build_lattice's)")
    else:
        lattice = build_lattice(act, tol)
    with user_parameters(), numerical("the mold build", RuntimeError):
        parts = build(act, tolerance_mm=tol, lattice=lattice.mesh, silicone=silicone)
    checks = check_mold(parts)
    return MoldResult(parts, ChecksResult("mold", parts.rules.resin, tuple(checks)))


def _json_numbers(value: Any) -> Any:
    """numpy scalars and arrays inside `value` as Python numbers and lists (JSON-able)."""
    if isinstance(value, dict):
        return {k: _json_numbers(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_numbers(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, str):  # numpy scalar or array
        return value.tolist()
    return value
