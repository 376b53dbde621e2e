"""`dasper solve` and `dasper simulate`: the physics model on the command line."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import click

from cad.lattice import solid_surface
from dasper.calibration_use import (
    annotate_actuation,
    annotate_stiffness,
    calibrated,
    calibration_lines,
    calibration_option,
    calibration_section,
    printed_mm,
)
from dasper.errors import (
    EXIT_CHECK_FAILED,
    InputError,
    numerical,
    reports_bad_input,
    user_parameters,
    writing,
)
from dasper.options import OPTION_OF as SHARED_OPTION_OF
from dasper.options import (
    Quantity,
    body_options,
    check_range,
    diameter_options,
    fidelity_option,
    lattice_geometry,
    lattice_options,
    resin_options,
)
from dasper.spec import DEFAULT_PRESSURES_KPA
from model.actuation import DEFAULT_LATTICE_LAW, LATTICE_LAWS
from model.constants import DEFAULT_SILICONE, PAPER, SILICONES, Material
from model.fidelity import (
    DEFAULT_FIDELITY,
    closed_form_warnings,
    defect_correction,
    estimate_stiffness,
    stiffness_band,
    stiffness_scale,
)
from model.geometry import Actuator, LatticeGeometry
from model.stiffness import (
    UnreachableTarget,
    diameter_for_stiffness_mm,
    lattice_stiffness,
    resolve_material,
)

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


def resolve_resin(material: str, E_mpa: float | None, poisson: float | None) -> Material:
    """The resin with the user's overrides (their ranges are checked by the options)."""
    mat = resolve_material(material)
    changes: dict[str, Any] = {}
    if E_mpa is not None:
        changes["E_Pa"] = E_mpa * 1e6
        changes["E_source"] = "user override"
    if poisson is not None:
        changes["poisson"] = poisson
        changes["poisson_source"] = "user override"
    with user_parameters({"material E_Pa": "--E-mpa", "material poisson": "--poisson"}):
        return dataclasses.replace(mat, **changes) if changes else mat


def resolve_geometry(radius_mm: float, angle_deg: float, layers: int | None,
                     length_mm: float | None, d1_mm: float, d2_mm: float) -> LatticeGeometry:
    """Layers given: use alpha as given. Otherwise round L / h and adjust alpha to span L."""
    return lattice_geometry(radius_mm, angle_deg, layers, length_mm, d1_mm, d2_mm)


def geometry_dict(geo: LatticeGeometry) -> dict[str, Any]:
    return {
        "radius_mm": geo.radius_mm,
        "alpha_deg": geo.alpha_deg,
        "layers": geo.layers,
        "length_mm": geo.length_mm,
        "layer_spacing_mm": geo.layer_spacing_mm,
    }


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


def stiffness_result(geo: LatticeGeometry, mat,
                     fidelity: str = DEFAULT_FIDELITY) -> dict[str, Any]:
    with numerical(f"stiffness by {fidelity}", ArithmeticError):
        ks = estimate_stiffness(geo, mat, fidelity, surface=solid_surface)
    closed = lattice_stiffness(geo.d1_mm, geo.d2_mm, geo.radius_mm, geo.alpha_deg, geo.layers,
                               mat)
    return {
        "d1_mm": geo.d1_mm,
        "d2_mm": geo.d2_mm,
        "stiffness_N_per_m": ks.stiffness_N_per_m,
        "half_stiffness_N_per_m": list(ks.half_stiffness_N_per_m),
        "stiffness_method": fidelity,
        "stiffness_detail": ks.detail,
        "stiffness_warnings": list(closed_form_warnings(geo)) if fidelity == "closed-form"
        else list(ks.warnings),
        "closed_form_stiffness_N_per_m": closed.stiffness_N_per_m,
        "stiffness_band_N_per_m": stiffness_band(geo, mat),
        **geometry_dict(geo),
        "material": mat.name,
        "E_Pa": mat.E_Pa,
        "poisson": mat.poisson,
    }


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
                      "paper's linear spring (docs/model.md sec. 8).")(fn)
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


def state_dict(state) -> dict[str, Any]:
    """One pressure's JSON object: the keys issue 3 fixes first, then the rest."""
    d = state.to_dict()
    first = ("pressure_kPa", "bend_angle_deg", "bend_radius_mm", "elongation_mm", "tip_mm",
             "max_strain", "converged", "residual")
    # a failed state may hold inf/nan: JSON has no such numbers, null says "no value"
    d = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}
    return {**{k: d[k] for k in first}, **{k: v for k, v in d.items() if k not in first}}


def actuator_dict(act: Actuator) -> dict[str, Any]:
    return {"Ris_mm": act.Ris_mm, "tis_mm": act.tis_mm, "alpha_deg": act.alpha_deg,
            "alpha_used_deg": act.alpha_used_deg, "layers": act.layers, "L_mm": act.L_mm,
            "ri_mm": act.ri_mm, "ro_mm": act.ro_mm}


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
    for s in states:
        for w in s.warnings:
            lines.append(f"warning: {s.pressure_kPa:g} kPa: {w}")
    return lines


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
              "(docs/model.md sec. 9.1).")
@click.option("--at-stroke-mm", type=Quantity("stroke_mm"), default=None,
              help="With --stiffness: the target is the coupon's secant stiffness at this "
              "pull (nonlinear frame, dasper coupon), not the small-strain stiffness.")
@diameter_options(None, None,
                  d1_help="Keep d1 fixed (mm); with a bend angle or radius target d2 is found.",
                  d2_help="Keep d2 fixed (mm; default the paper's 2.0 for one bending target).")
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
    if profile is not None:  # issue 15
        if any(bending) or any(stiff) or pressure_kpa is not None or d1_mm or d2_mm:
            raise InputError("--profile is a target of its own: give it without --stiffness, "
                             "a bending target, --pressure-kpa, --d1 or --d2")
        from dasper.profile_design import solve_profile_option

        act = resolve_actuator(radius_mm, angle_deg, layers, length_mm, tis_mm, ri_mm, ro_mm,
                               PAPER.d1_mm, PAPER.d2_mm)
        cal, mat, sil = calibrated(calibration_file, material,
                                   resolve_resin(material, E_mpa, poisson), silicone,
                                   E_mpa is not None)
        with user_parameters(OPTION_OF):
            result, lines = solve_profile_option(profile, act, sil, mat)
        result["calibration"] = calibration_section(cal, material, silicone)
        lines += calibration_lines(result["calibration"])
        emit(result, as_json, lines)
        return
    if at_stroke_mm is not None:
        from dasper.cmd_coupon import check_at_stroke
        check_at_stroke(at_stroke_mm, stiffness, fidelity)
    if any(bending):
        if any(stiff):
            raise InputError("give a stiffness target or a bending target, not both")
        if pressure_kpa is None:
            raise InputError("bending targets need --pressure-kpa P (the pressure they hold at)")
        solve_bending(bend_angle_deg, bend_radius_mm, elongation_mm, tip_mm, d1_mm, d2_mm,
                      pressure_kpa, tis_mm, ri_mm, ro_mm, silicone, radius_mm, angle_deg,
                      layers, length_mm, material, E_mpa, poisson, fidelity, as_json,
                      lattice_law, calibration_file)
        return
    if pressure_kpa is not None or d1_mm is not None or d2_mm is not None:
        raise InputError("--pressure-kpa, --d1 and --d2 go with a bending target "
                         "(--bend-angle-deg, --bend-radius-mm, --tip-mm)")
    if sum(stiff) != 1:
        raise InputError("give exactly one target: --stiffness, --half-stiffness, "
                         "--bend-angle-deg, --bend-radius-mm or --tip-mm")
    cal, mat, _ = calibrated(calibration_file, material, resolve_resin(material, E_mpa, poisson),
                             silicone, E_mpa is not None)
    # the geometry is validated with a placeholder diameter; the solved one replaces it
    geo = resolve_geometry(radius_mm, angle_deg, layers, length_mm, 1e-3, 1e-3)
    args = (geo.radius_mm, geo.alpha_deg, geo.layers, mat)
    if stiffness is not None:

        def closed_inverse(scale: tuple[float, float]) -> tuple[float, float]:
            # a symmetric lattice: both halves scale alike
            d = float(diameter_for_stiffness_mm(stiffness / (0.5 * sum(scale)), *args, q=4))
            return d, d
    else:
        targets = parse_pair(half_stiffness, "--half-stiffness", "stiffness_N_per_m")
        targets = [targets[0], targets[-1]]

        def closed_inverse(scale: tuple[float, float]) -> tuple[float, float]:
            d1, d2 = (float(diameter_for_stiffness_mm(k / s, *args, q=2))
                      for k, s in zip(targets, scale, strict=True))
            return d1, d2

    with numerical(f"{fidelity} defect correction", ArithmeticError):
        fixed = defect_correction(closed_inverse,
                                  lambda d1, d2: dataclasses.replace(geo, d1_mm=d1, d2_mm=d2),
                                  mat, fidelity, surface=solid_surface)
    geo = dataclasses.replace(geo, d1_mm=fixed.d1_mm, d2_mm=fixed.d2_mm)
    at_stroke = None
    if at_stroke_mm is not None:  # K is the secant at that stroke (dasper/cmd_coupon.py)
        from dasper.cmd_coupon import at_stroke_lines, diameter_at_stroke
        at_stroke = diameter_at_stroke(geo, mat, fidelity, stiffness, at_stroke_mm, as_json)
        at_stroke["small_strain_design_d_mm"] = geo.d1_mm
        geo = at_stroke.pop("geometry")
    result = stiffness_result(geo, mat, fidelity)
    if at_stroke is not None:
        result["at_stroke"] = at_stroke
    if fidelity != "closed-form":
        result["defect_correction_iterations"] = fixed.iterations
    # the band: what the other closed form would ask for (docs/speed-accuracy.md, defaults)
    other = "corrected" if fidelity == "closed-form" else "closed-form"
    try:
        alt = defect_correction(closed_inverse,
                                lambda d1, d2: dataclasses.replace(geo, d1_mm=d1, d2_mm=d2),
                                mat, other)
        result["diameter_band_mm"] = {fidelity: [geo.d1_mm, geo.d2_mm],
                                      other: [alt.d1_mm, alt.d2_mm]}
    except (UnreachableTarget, ArithmeticError) as exc:  # the other form's answer, or why not
        result["diameter_band_mm"] = {fidelity: [geo.d1_mm, geo.d2_mm], other: str(exc)}
    if at_stroke is not None and isinstance(result["diameter_band_mm"][other], list):
        d = result["diameter_band_mm"][other][0]  # the band at the same stroke
        result["diameter_band_mm"][other] = [diameter_at_stroke(dataclasses.replace(
            geo, d1_mm=d, d2_mm=d), mat, other, stiffness, at_stroke_mm, as_json)[
            "geometry"].d1_mm] * 2
    lines = stiffness_lines(result) + ([] if at_stroke is None else at_stroke_lines(at_stroke))
    alt = result["diameter_band_mm"][other]
    if isinstance(alt, list):
        name = {"corrected": "joint-core corrected form", "closed-form": "plain closed form"}
        lines.append(f"band: the {name[other]} asks for d1 {alt[0]:.4g} mm, d2 {alt[1]:.4g} mm")
    annotate_stiffness(result, lines, cal, material, silicone, solved=True)
    emit(result, as_json, lines)


def solve_bending(bend_angle_deg, bend_radius_mm, elongation_mm, tip_mm, d1_mm, d2_mm,
                  pressure_kpa, tis_mm, ri_mm, ro_mm, silicone, radius_mm, angle_deg, layers,
                  length_mm, material, E_mpa, poisson, fidelity, as_json,
                  lattice_law=DEFAULT_LATTICE_LAW, calibration_file=None) -> None:
    from model.actuation import simulate as run_model
    from model.inverse import inverse_design

    pressures = parse_pressures(pressure_kpa)
    if len(pressures) != 1:
        raise InputError(f"--pressure-kpa must be one pressure for a bending target "
                         f"(got {pressure_kpa!r})")
    check_range("target_pressure_kPa", pressures[0], "--pressure-kpa (a bending target's)")
    cal, mat, sil = calibrated(calibration_file, material,
                               resolve_resin(material, E_mpa, poisson), silicone,
                               E_mpa is not None)
    tip = None
    if tip_mm is not None:
        tip = parse_pair(tip_mm, "--tip-mm", "tip_mm")
        if len(tip) != 2:
            raise InputError(f"--tip-mm must be two numbers LATERAL,AXIAL (got {tip_mm!r})")
    # the actuator is validated with the paper's diameters; the solved ones replace them
    act = resolve_actuator(radius_mm, angle_deg, layers, length_mm, tis_mm, ri_mm, ro_mm,
                           PAPER.d1_mm, PAPER.d2_mm)
    solved = {}

    def closed_inverse(scale: tuple[float, float]) -> tuple[float, float]:
        # inverse_design checks its targets and fixed diameters first (ValueError naming them)
        with user_parameters(OPTION_OF):
            solved["inv"] = inverse_design(
                pressures[0], bend_angle_deg=bend_angle_deg, bend_radius_mm=bend_radius_mm,
                elongation_mm=elongation_mm, tip_mm=tip, d1_mm=d1_mm, d2_mm=d2_mm,
                actuator=act, silicone=sil, resin=mat, stiffness_scale=scale,
                lattice_law=lattice_law)
        return solved["inv"].d1_mm, solved["inv"].d2_mm

    with numerical(f"{fidelity} defect correction", ArithmeticError):
        defect_correction(closed_inverse,
                          lambda d1, d2: dataclasses.replace(act, d1_mm=d1, d2_mm=d2).lattice,
                          mat, fidelity, surface=solid_surface)
    inv = solved["inv"]
    act = dataclasses.replace(act, d1_mm=inv.d1_mm, d2_mm=inv.d2_mm)
    result = {**stiffness_result(act.lattice, mat, fidelity), **inv.to_dict(),
              "actuator": actuator_dict(act), "silicone": SILICONES[silicone].name}
    s = inv.state
    lines = [
        *stiffness_lines(result),
        f"at {inv.pressure_kPa:g} kPa: bend {s.bend_angle_deg:.4g} deg, radius "
        f"{_num(s.bend_radius_mm, '.4g')} mm, elongation {s.elongation_mm:.4g} mm, tip "
        f"({s.tip_mm[0]:.4g}, {s.tip_mm[1]:.4g}) mm, target residual {inv.residual:.1e}",
    ]
    annotate_stiffness(result, lines, cal, material, silicone, solved=True)
    scale = stiffness_scale(act.lattice, mat, fidelity, surface=solid_surface)
    annotate_actuation(result, lines, lambda r, si: run_model(
        act, pressures, silicone=si, resin=r, stiffness_scale=scale), mat, sil, cal, material,
        silicone, pressures)
    emit(result, as_json, lines)


@click.command()
@diameter_options(None, None, d1_help="Strand diameter of side 1 (x > 0), mm.",
                  d2_help="Strand diameter of side 2 (x < 0), mm. Default: d1 (symmetric).",
                  d1_required=True)
@click.option("--plot", "plot_path", default=None, metavar="FILE.png",
              help="Draw the shapes at the chosen pressures, to scale, with the undeformed "
              "robot (default: the spec's [simulation].pressures_kPa, 0..80 kPa in 10 kPa "
              "steps, if --pressure-kpa is not given).")
@actuator_options
@model_options
@calibration_option
@reports_bad_input(OPTION_OF)
def simulate(d1_mm, d2_mm, plot_path, pressure_kpa, tis_mm, ri_mm, ro_mm, silicone,
             lattice_law, radius_mm, angle_deg, layers, length_mm, material, E_mpa, poisson,
             fidelity, as_json, calibration_file) -> int | None:
    """Forward model: the lattice stiffness; with --pressure-kpa, bending and elongation.

    Exit code 1 when a state is physically invalid (its warnings are printed).
    """
    d2_mm = d1_mm if d2_mm is None else d2_mm
    cal, mat, sil = calibrated(calibration_file, material,
                               resolve_resin(material, E_mpa, poisson), silicone,
                               E_mpa is not None)
    # the model sees the strands the printer makes: the CAD ones plus the calibrated offset
    d1_mm, d2_mm = (printed_mm(d, cal, material) for d in (d1_mm, d2_mm))
    if pressure_kpa is None and plot_path is None:
        geo = resolve_geometry(radius_mm, angle_deg, layers, length_mm, d1_mm, d2_mm)
        result = stiffness_result(geo, mat, fidelity)
        lines = stiffness_lines(result)
        annotate_stiffness(result, lines, cal, material, silicone)
        emit(result, as_json, lines)
        return None
    from dasper.render import plot_shapes
    from model.actuation import simulate as run_model

    pressures = (parse_pressures(pressure_kpa) if pressure_kpa is not None
                 else list(DEFAULT_PRESSURES_KPA))
    act = resolve_actuator(radius_mm, angle_deg, layers, length_mm, tis_mm, ri_mm, ro_mm,
                           d1_mm, d2_mm)
    with numerical(f"stiffness by {fidelity}", ArithmeticError):
        scale = stiffness_scale(act.lattice, mat, fidelity, surface=solid_surface)
    res = run_model(act, pressures, silicone=sil, resin=mat, stiffness_scale=scale,
                    lattice_law=lattice_law)
    result = {**stiffness_result(act.lattice, mat, fidelity), "actuator": actuator_dict(act),
              "silicone": SILICONES[silicone].name, "lattice_law": lattice_law,
              "states": [state_dict(s) for s in res.states], "warnings": list(res.warnings)}
    if plot_path is not None:
        with writing(plot_path):
            plot_shapes(res.states, act, plot_path)
        result["plot"] = plot_path
    lines = [*stiffness_lines(result), *state_lines(res.states)]
    annotate_stiffness(result, lines, cal, material, silicone)
    annotate_actuation(result, lines, lambda r, si: run_model(
        act, pressures, silicone=si, resin=r, stiffness_scale=scale), mat, sil, cal, material,
        silicone, pressures)
    if plot_path is not None:
        lines.append(f"wrote {plot_path}")
    emit(result, as_json, lines)
    # a physically invalid state is an answer the model does not stand behind: say so in the
    # exit code too (the states are printed all the same)
    return EXIT_CHECK_FAILED if res.warnings else None


COMMANDS = [solve, simulate]
