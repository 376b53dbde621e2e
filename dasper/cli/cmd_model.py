"""`dasper solve` and `dasper simulate`: the physics model on the command line."""

from __future__ import annotations

import json
import math
from typing import Any

import click

from dasper.calibration_use import (
    annotate_actuation,
    annotate_stiffness,
    calibration_lines,
    calibration_section,
)
from dasper.cli.console import Console
from dasper.cli.exits import reports_bad_input
from dasper.cli.options import (
    CLI_NAMES,
    Quantity,
    body_options,
    calibration_option,
    check_range,
    diameter_options,
    fidelity_option,
    lattice_geometry,
    lattice_options,
    resin_options,
)
from dasper.cli.options import OPTION_OF as SHARED_OPTION_OF
from dasper.errors import EXIT_CHECK_FAILED, InputError, user_parameters, writing
from dasper.model.actuation import DEFAULT_LATTICE_LAW, LATTICE_LAWS, MODELS
from dasper.model.constants import DEFAULT_SILICONE, PAPER, SILICONES
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.model.progress import reporting
from dasper.model.states import CAUTION_PREFIXES, group_warnings, model_state
from dasper.solve import (
    Materials,
    Problem,
    Solution,
    Target,
    check_at_stroke,
    resolve_materials,
    with_diameter_band,
)
from dasper.solve import simulate as simulate_solution
from dasper.solve import solve as solve_problem
from dasper.spec import DEFAULT_PRESSURES_KPA

#: library parameter names -> the CLI option that sets them, for one-line error messages
OPTION_OF = {
    **SHARED_OPTION_OF,
    "layers": "--layers",
    "stiffness": "--stiffness",
    "half stiffness": "--half-stiffness",
    "pressure_kPa": "--pressure-kpa",
    "bend_angle_deg": "--bend-angle-deg",
    "bend_radius_mm": "--bend-radius-mm",
    "elongation_mm": "--elongation-mm",
    "tip_mm": "--tip-mm",
    "cap_mm": "--length-mm",
}


def model_options(fn: Any) -> Any:
    """Lattice geometry, resin and method options of solve and simulate (defaults: the
    paper's actuator)."""
    fn = click.option("--json", "as_json", is_flag=True,
                      help="Print one JSON object on stdout.")(fn)
    fn = fidelity_option()(fn)
    fn = resin_options(fn)
    return lattice_options()(fn)


def emit(result: dict[str, Any], as_json: bool, lines: list[str]) -> None:
    if as_json:
        click.echo(json.dumps(result, indent=2, allow_nan=False))
    else:
        for line in lines:
            click.echo(line)


def stiffness_lines(res: dict[str, Any]) -> list[str]:
    k1, k2 = res["half_stiffness_N_per_m"]
    notes = [f"note: {w}" for w in res.get("stiffness_warnings", [])]
    band = res.get("stiffness_band_N_per_m")
    if band and band["corrected_N_per_m"] is not None:
        notes.append(f"band: closed form {band['closed_form_N_per_m']:.4g} N/m, joint-core "
                     f"corrected {band['corrected_N_per_m']:.4g} N/m (docs/solid.md)")
    method = res.get("stiffness_method", "closed-form")
    if method != "closed-form":
        notes.insert(0, f"{method}: {res['stiffness_detail']}; closed form "
                        f"{res['closed_form_stiffness_N_per_m']:.5g} N/m")
    return [
        *notes,
        f"lattice: R {res['radius_mm']:g} mm, alpha {res['alpha_deg']:.4g} deg, "
        f"n {res['layers']} layers, length {res['length_mm']:.4g} mm, "
        f"resin {res['material']}",
        f"d1 {res['d1_mm']:.4g} mm, d2 {res['d2_mm']:.4g} mm",
        f"stiffness {res['stiffness_N_per_m']:.5g} N/m "
        f"(side 1 {k1:.5g} N/m, side 2 {k2:.5g} N/m)",
    ]


def parse_pair(text: str, option: str, range_name: str) -> list[float]:
    """'K1' or 'K1,K2', each inside RANGES[range_name]."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{option} must be one or two numbers separated by a comma "
                         f"(got {text!r})") from None
    if not 1 <= len(values) <= 2:
        raise InputError(f"{option} must be one or two numbers (got {text!r})")
    return [check_range(range_name, v, option) for v in values]


def actuator_options(fn: Any) -> Any:
    """The body options used when a pressure is asked for (defaults: the paper's actuator)."""
    fn = click.option("--lattice-law", type=click.Choice(LATTICE_LAWS),
                      default=DEFAULT_LATTICE_LAW, show_default=True,
                      help="Half-lattice force law: the nonlinear frame's reduced law or the "
                      "paper's linear spring (docs/model.md sec. 7; the linear spring "
                      "sec. 11.1).")(fn)
    fn = click.option("--silicone", default=DEFAULT_SILICONE, show_default=True,
                      type=click.Choice(sorted(SILICONES)), help="Silicone of the body.")(fn)
    fn = body_options(fn)
    return click.option(
        "--pressure-kpa", "pressure_kpa", default=None, metavar="P|A:B:STEP|P1,P2",
        help="Gauge pressure(s), kPa: one value, a list, or start:stop:step (inclusive), each "
        "in 0..120. Turns on the actuation model.")(fn)


def parse_pressures(text: str) -> list[float]:
    """'80', '0,20,40' or '0:80:10' (start:stop:step, stop included) -> a list of kPa, each
    inside RANGES["pressure_kPa"]."""
    opt = "--pressure-kpa"
    try:
        if ":" in text:
            parts = [float(v) for v in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            a, b, step = parts
            for v in (a, b):
                check_range("pressure_kPa", v, opt)
            if not (math.isfinite(step) and step > 0 and b >= a):
                raise InputError(f"{opt} start:stop:step needs stop >= start and step > 0 "
                                 f"(got {text!r})")
            n = math.floor((b - a) / step + 1e-9) + 1
            if n > 1000:
                raise InputError(f"{opt} asks for {n} pressures; at most 1000 (got {text!r})")
            return [a + i * step for i in range(n)]
        values = [float(v) for v in text.split(",")]
    except InputError:
        raise
    except ValueError:  # float() of what is not a number
        raise InputError(f"{opt} must be a number, a comma list or start:stop:step "
                         f"(got {text!r})") from None
    if len(values) > 1000:
        raise InputError(f"{opt} asks for {len(values)} pressures; at most 1000")
    return [check_range("pressure_kPa", v, opt) for v in values]


def resolve_actuator(radius_mm: float, angle_deg: float, layers: int | None,
                     length_mm: float | None, tis_mm: float, ri_mm: float, ro_mm: float,
                     d1_mm: float, d2_mm: float) -> Actuator:
    if layers is not None:
        raise InputError("--layers cannot be combined with --pressure-kpa: the actuator's "
                         "layer count follows from --length-mm (alpha adjusted so n h = L)")
    with user_parameters({**OPTION_OF, "layers": "--length-mm/--angle-deg"}):
        act = Actuator(Ris_mm=radius_mm, tis_mm=tis_mm, alpha_deg=angle_deg,
                       L_mm=PAPER.L_mm if length_mm is None else length_mm, ri_mm=ri_mm,
                       ro_mm=ro_mm, d1_mm=d1_mm, d2_mm=d2_mm)
        act.lattice  # noqa: B018 - the layer count from the length is validated here
    return act


def _num(v: float | None, fmt: str) -> str:
    return "straight" if v is None else format(v, fmt)


def state_lines(states) -> list[str]:
    lines = [f"{'P kPa':>6} {'bend deg':>9} {'radius mm':>10} {'elong mm':>9} "
             f"{'tip lat mm':>10} {'tip ax mm':>9} {'max strain':>10} {'conv':>5} "
             f"{'residual':>9} {'lat share':>9} {'strand eps':>10} {'radial':>7}"]
    for s in states:
        lines.append(
            f"{s.pressure_kPa:6.4g} {s.bend_angle_deg:9.3f} {_num(s.bend_radius_mm, '10.1f'):>10}"
            f" {s.elongation_mm:9.3f} {s.tip_mm[0]:10.3f} {s.tip_mm[1]:9.3f}"
            f" {s.max_strain:10.3f} {'yes' if s.converged else 'NO':>5} {s.residual:9.1e}"
            f" {s.lattice_share:9.3f} {max(s.strand_strain):10.4f} {max(s.radial_strain):7.4f}"
        )
    # each caution once, grouped by kind over the pressures (the table has the values); the
    # invalid states go to stderr, one line per kind (`simulate`)
    lines += [f"caution: {g.line()}" for g in group_warnings(states) if not g.invalid]
    return lines


def materials(material: str, E_mpa: float | None, poisson: float | None, silicone: str,
              calibration_file: str | None) -> Materials:
    """The --material, --E-mpa, --poisson, --silicone and --calibration options."""
    return Materials(resin=material, silicone=silicone, resin_E_MPa=E_mpa,
                     resin_poisson=poisson, calibration_file=calibration_file,
                     override_names=("--E-mpa", "--poisson"), calibration_name="--calibration")


def problem(target: Target, geometry: LatticeGeometry | Actuator, mats: Materials,
            fidelity: str, lattice_law: str = DEFAULT_LATTICE_LAW,
            pressures_kPa: tuple[float, ...] = (), model: str = "balance") -> Problem:
    """A Problem whose refusals name the command line's options."""
    return Problem(target, geometry, mats, fidelity, lattice_law, pressures_kPa,
                   fidelity_name="--fidelity", names=CLI_NAMES, model=model)


def at_stroke_lines(at: dict[str, Any]) -> list[str]:
    """The report lines of `solve --at-stroke-mm`: both stiffnesses, labelled."""
    lines = [f"stiffness at {at['stroke_mm']:g} mm of coupon pull: "
             f"{at['stiffness_at_stroke_N_per_m']:.5g} N/m (secant, nonlinear frame x "
             f"{at['stiffening_factor']:.4g} on the small-strain stiffness above); the "
             f"small-strain target alone asks for d {at['small_strain_design_d_mm']:.4g} mm"]
    if at["contact_stroke_mm"] is not None:
        lines.append(f"warning: strands touch at {at['contact_stroke_mm']:.2f} mm of pull")
    return lines


def band_lines(result: dict[str, Any], fidelity: str) -> list[str]:
    """The other closed form's diameters, when it has an answer."""
    other = "corrected" if fidelity == "closed-form" else "closed-form"
    alt = result["diameter_band_mm"][other]
    if not isinstance(alt, list):
        return []
    name = {"corrected": "joint-core corrected form", "closed-form": "plain closed form"}
    return [f"band: the {name[other]} asks for d1 {alt[0]:.4g} mm, d2 {alt[1]:.4g} mm"]


def annotate_simulation(result: dict[str, Any], lines: list[str], s: Solution,
                        pressures_kPa: list[float]) -> None:
    """The calibration band of the actuation at these pressures: the model again with the
    modulus moved."""
    m = s.problem.materials
    annotate_actuation(result, lines, lambda r, si: simulate_solution(s, r, si, pressures_kPa),
                       s.resin, s.silicone, s.calibration, m.resin, m.silicone, pressures_kPa)


def lab_test_lines(tests: dict[str, Any] | None) -> list[str]:
    """The energy model's predictions of the two tensile tests, and which tensile modulus."""
    if not tests:
        return []

    def row(key: str, unit: str) -> str:
        return ", ".join(f"{p:g} kPa " + ("lost" if v is None else f"{v:.3g} {unit}")
                         for p, v in zip(tests["pressures_kPa"], tests[key], strict=True))

    how = (f"fitted, {tests['tensile_scale']:.4g} x the flexural modulus"
           if tests["tensile_fitted"] else "not fitted: taken equal to the flexural modulus")
    return [f"blocked force (held straight at its length): {row('blocked_force_N', 'N')}",
            f"outer diameter (free, mid-length): {row('outer_diameter_mm', 'mm')}",
            f"strands' tensile modulus: {how}"]


@click.command()
@click.option("--stiffness", type=Quantity("stiffness_N_per_m"), default=None,
              help="Target axial stiffness of the whole symmetric lattice (N/m).")
@click.option("--half-stiffness", default=None, metavar="K1[,K2]",
              help="Target stiffness of side 1 (and side 2) of an asymmetric lattice (N/m).")
@click.option("--bend-angle-deg", type=Quantity("bend_angle_deg"), default=None,
              help="Bending target at --pressure-kpa: bend angle toward the stiffer side.")
@click.option("--bend-radius-mm", type=Quantity("bend_radius_mm"), default=None,
              help="Bending target at --pressure-kpa: bend radius of the centreline.")
@click.option("--elongation-mm", type=Quantity("elongation_mm"), default=None,
              help="With --bend-angle-deg/--bend-radius-mm: centreline elongation; both "
              "diameters are then found.")
@click.option("--tip-mm", default=None, metavar="LATERAL,AXIAL",
              help="Bending target at --pressure-kpa: tip position (both diameters found).")
@click.option("--profile", default=None, metavar="P:DEG[:ELONG],...",
              help="Profile over pressure: one design fitted by least squares to (pressure "
              "kPa : bend deg toward side 2 [: elongation mm]) points, e.g. 20:2,80:23 "
              "(docs/model.md sec. 10.1).")
@click.option("--at-stroke-mm", type=Quantity("stroke_mm"), default=None,
              help="With --stiffness: the target is the coupon's secant stiffness at this "
              "pull (nonlinear frame, dasper coupon), not the small-strain stiffness.")
@diameter_options(None, None,
                  d1_help="Keep d1 fixed (mm); with a bend angle or radius target d2 is found.",
                  d2_help="Keep d2 fixed (mm; default the paper's 2.0 for one bending target).",
                  printed=False)
@actuator_options
@model_options
@calibration_option
@reports_bad_input(OPTION_OF)
def solve(stiffness, half_stiffness, bend_angle_deg, bend_radius_mm, elongation_mm, tip_mm,
          profile, at_stroke_mm, d1_mm, d2_mm, pressure_kpa, tis_mm, ri_mm, ro_mm, silicone,
          lattice_law, radius_mm, angle_deg, layers, length_mm, material, E_mpa, poisson,
          fidelity, as_json, calibration_file) -> None:
    """Inverse design: the strand diameter(s) that give a target stiffness or bending."""
    bending = [v is not None for v in (bend_angle_deg, bend_radius_mm, elongation_mm, tip_mm)]
    stiff = [v is not None for v in (stiffness, half_stiffness)]
    mats = materials(material, E_mpa, poisson, silicone, calibration_file)
    if profile is not None:
        if any(bending) or any(stiff) or pressure_kpa is not None or d1_mm or d2_mm:
            raise InputError("--profile is a target of its own: give it without --stiffness, "
                             "a bending target, --pressure-kpa, --d1 or --d2")
        from dasper.profile_solve import solve_profile_option

        act = resolve_actuator(radius_mm, angle_deg, layers, length_mm, tis_mm, ri_mm, ro_mm,
                               PAPER.d1_mm, PAPER.d2_mm)
        cal, mat, sil = resolve_materials(mats)
        with user_parameters(OPTION_OF):
            result, lines = solve_profile_option(profile, act, sil, mat, names=CLI_NAMES)
        result["calibration"] = calibration_section(cal, material, silicone)
        lines += calibration_lines(result["calibration"])
        emit(result, as_json, lines)
        return
    if at_stroke_mm is not None:
        check_at_stroke(at_stroke_mm, stiffness, fidelity)
    if any(bending):
        if any(stiff):
            raise InputError("give a stiffness target or a bending target, not both")
        if pressure_kpa is None:
            raise InputError("bending targets need --pressure-kpa P (the pressure they hold at)")
        solve_bending(bend_angle_deg, bend_radius_mm, elongation_mm, tip_mm, d1_mm, d2_mm,
                      pressure_kpa, tis_mm, ri_mm, ro_mm, radius_mm, angle_deg, layers,
                      length_mm, mats, fidelity, as_json, lattice_law)
        return
    if pressure_kpa is not None or d1_mm is not None or d2_mm is not None:
        raise InputError("--pressure-kpa, --d1 and --d2 go with a bending target "
                         "(--bend-angle-deg, --bend-radius-mm, --tip-mm)")
    if sum(stiff) != 1:
        raise InputError("give exactly one target: --stiffness, --half-stiffness, "
                         "--bend-angle-deg, --bend-radius-mm or --tip-mm")
    if stiffness is not None:
        target = Target("stiffness", stiffness_N_per_m=stiffness, at_stroke_mm=at_stroke_mm)
    else:
        k = parse_pair(half_stiffness, "--half-stiffness", "stiffness_N_per_m")
        target = Target("half-stiffness", half_stiffness_N_per_m=(k[0], k[-1]))
    # the geometry is validated with a placeholder diameter; the solved one replaces it
    geo = lattice_geometry(radius_mm, angle_deg, layers, length_mm, 1e-3, 1e-3)
    with Console(quiet=as_json) as say, reporting(say):
        solution = with_diameter_band(solve_problem(problem(target, geo, mats, fidelity),
                                                    progress=say), progress=say)
    result = solution.to_json()
    lines = stiffness_lines(result)
    if solution.at_stroke is not None:
        lines += at_stroke_lines(result["at_stroke"])
    lines += band_lines(result, fidelity)
    annotate_stiffness(result, lines, solution.calibration, material, silicone, solved=True)
    emit(result, as_json, lines)


def solve_bending(bend_angle_deg, bend_radius_mm, elongation_mm, tip_mm, d1_mm, d2_mm,
                  pressure_kpa, tis_mm, ri_mm, ro_mm, radius_mm, angle_deg, layers, length_mm,
                  mats: Materials, fidelity, as_json, lattice_law=DEFAULT_LATTICE_LAW) -> None:
    pressures = parse_pressures(pressure_kpa)
    if len(pressures) != 1:
        raise InputError(f"--pressure-kpa must be one pressure for a bending target "
                         f"(got {pressure_kpa!r})")
    check_range("target_pressure_kPa", pressures[0], "--pressure-kpa (a bending target's)")
    tip = None
    if tip_mm is not None:
        tip = parse_pair(tip_mm, "--tip-mm", "tip_mm")
        if len(tip) != 2:
            raise InputError(f"--tip-mm must be two numbers LATERAL,AXIAL (got {tip_mm!r})")
    # the actuator is validated with the paper's diameters; the solved ones replace them
    act = resolve_actuator(radius_mm, angle_deg, layers, length_mm, tis_mm, ri_mm, ro_mm,
                           PAPER.d1_mm, PAPER.d2_mm)
    target = Target("bending", pressure_kPa=pressures[0], bend_angle_deg=bend_angle_deg,
                    bend_radius_mm=bend_radius_mm, elongation_mm=elongation_mm,
                    tip_mm=None if tip is None else (tip[0], tip[1]), d1_mm=d1_mm, d2_mm=d2_mm)
    # the model's checks of the targets and fixed diameters (ValueError naming them)
    with user_parameters(OPTION_OF):
        solution = solve_problem(problem(target, act, mats, fidelity, lattice_law))
    result = solution.to_json()
    inv = solution.inverse
    assert inv is not None
    s = inv.state
    lines = [
        *stiffness_lines(result),
        f"at {inv.pressure_kPa:g} kPa: bend {s.bend_angle_deg:.4g} deg, radius "
        f"{_num(s.bend_radius_mm, '.4g')} mm, elongation {s.elongation_mm:.4g} mm, tip "
        f"({s.tip_mm[0]:.4g}, {s.tip_mm[1]:.4g}) mm, target residual {inv.residual:.1e}",
    ]
    annotate_stiffness(result, lines, solution.calibration, mats.resin, mats.silicone,
                       solved=True)
    annotate_simulation(result, lines, solution, pressures)
    emit(result, as_json, lines)


@click.command()
@diameter_options(None, None, d1_help="Strand diameter of side 1 (x > 0), mm.",
                  d2_help="Strand diameter of side 2 (x < 0), mm. Default: d1 (symmetric).",
                  d1_required=True, printed=False)
@click.option("--plot", "plot_path", default=None, metavar="FILE.png",
              help="Draw the shapes at the chosen pressures, to scale, with the undeformed "
              "robot (default: the spec's [simulation].pressures_kPa, 0..80 kPa in 10 kPa "
              "steps, if --pressure-kpa is not given).")
@click.option("--model", "actuation_model", type=click.Choice(MODELS), default="balance",
              show_default=True,
              help="Actuation model: the balance on the cap, the total potential minimised "
              "(energy: the pressure acts where it acts, the ring free; docs/model.md sec. 12) "
              "or the paper's (linear springs, no strand load).")
@actuator_options
@model_options
@calibration_option
@reports_bad_input(OPTION_OF)
def simulate(d1_mm, d2_mm, plot_path, pressure_kpa, tis_mm, ri_mm, ro_mm, silicone,
             lattice_law, radius_mm, angle_deg, layers, length_mm, material, E_mpa, poisson,
             fidelity, as_json, calibration_file, actuation_model="balance") -> int | None:
    """Forward model: the lattice stiffness; with --pressure-kpa, bending and elongation.

    Exit code 1 when a state is physically invalid (its warnings are printed).
    """
    d2_mm = d1_mm if d2_mm is None else d2_mm
    mats = materials(material, E_mpa, poisson, silicone, calibration_file)
    # the model sees the strands the printer makes: the CAD ones plus the calibrated offset
    target = Target("diameters", d1_mm=d1_mm, d2_mm=d2_mm, cad_diameters=True)
    if pressure_kpa is None and plot_path is None:
        geo = lattice_geometry(radius_mm, angle_deg, layers, length_mm, d1_mm, d2_mm)
        solution = solve_problem(problem(target, geo, mats, fidelity))
        result = solution.to_json()
        lines = stiffness_lines(result)
        annotate_stiffness(result, lines, solution.calibration, material, silicone)
        emit(result, as_json, lines)
        return None
    pressures = (parse_pressures(pressure_kpa) if pressure_kpa is not None
                 else list(DEFAULT_PRESSURES_KPA))
    act = resolve_actuator(radius_mm, angle_deg, layers, length_mm, tis_mm, ri_mm, ro_mm,
                           d1_mm, d2_mm)
    with Console(quiet=as_json) as say, reporting(say):
        solution = solve_problem(problem(target, act, mats, fidelity, lattice_law,
                                         tuple(pressures), actuation_model), progress=say)
    res = solution.actuation
    assert res is not None
    result = solution.to_json()
    if plot_path is not None:
        from dasper.render import plot_shapes

        assert solution.actuator is not None
        with writing(plot_path):
            plot_shapes(res.states, solution.actuator, plot_path)
        result["plot"] = plot_path
    # whether every state is valid, and each kind of warning once (machine-readable)
    result["model_state"] = model_state(res.states)
    lines = [*stiffness_lines(result), *state_lines(res.states)]
    # the design's own cautions (a state's are printed with its pressure above)
    lines += [f"caution: {w}" for w in res.warnings if w.startswith(CAUTION_PREFIXES)]
    annotate_stiffness(result, lines, solution.calibration, material, silicone)
    annotate_simulation(result, lines, solution, pressures)
    lines += lab_test_lines(result.get("lab_tests"))
    if plot_path is not None:
        lines.append(f"wrote {plot_path}")
    emit(result, as_json, lines)
    # a physically invalid state is an answer the model does not stand behind: say so in the
    # exit code too, and on stderr one line per kind (the states are printed all the same); a
    # caution does not invalidate
    for group in result["model_state"]["invalid"]:
        click.echo(f"invalid: {group['text']}", err=True)
    return None if result["model_state"]["valid"] else EXIT_CHECK_FAILED


COMMANDS = [solve, simulate]
