"""`dasper coupon`: the paper's stiffness-coupon pull test, simulated with the nonlinear frame
(model/coupon_pull.py): force-elongation curve, small-strain and protocol stiffness, strand
strain against the resin's limit, and where the strands would touch."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import tempfile
import time
from typing import Any

import click
import numpy as np

from dasper.cli.console import Console
from dasper.cli.exits import reports_bad_input
from dasper.cli.options import Quantity, lattice_geometry, resolve_resin
from dasper.design_record import finite_json  # a diverged, flagged state's NaN -> null
from dasper.errors import EXIT_CHECK_FAILED, InputError, user_parameters
from dasper.model.calibration import LINEAR_REGION_TOLERANCE, read_protocol
from dasper.model.constants import DEFAULT_RESIN, RESINS
from dasper.model.corotational import NonlinearFrameError
from dasper.model.coupon_pull import (
    COUPON_PLATES,
    DEFAULT_COUPON_ELEMENTS,
    coupon_test,
)
from dasper.model.geometry import layer_spacing_mm, segment_arc_mm
from dasper.model.progress import Step
from dasper.model.stiffness import lattice_stiffness

OPTION_OF = {
    "d1_mm": "--d1",
    "d2_mm": "--d2",
    "radius_mm": "--radius-mm",
    "alpha_deg": "--angle-deg",
    "layers": "--layers",
    "L_mm": "--length-mm",
    "stroke_mm": "--stroke-mm",
    "step_mm": "--step-mm",
    "elements_per_segment": "--elements-per-segment",
    "plate": "--plate",
}

#: default tolerance of --linear-region auto: the slope of every increment in the region stays
#: within this fraction of the region's mean slope
DEFAULT_LINEARITY_TOL = LINEAR_REGION_TOLERANCE.value  # 0.10, the model's rule


def coupon_result(curve, geo, mat, plate: str, rule: str, tol: float,
                  seconds: float) -> dict[str, Any]:
    stroke = curve.stroke_mm
    force = curve.force_N
    slopes = [float(v) for v in np.diff(force) / (np.diff(stroke) * 1e-3)]
    rows = []
    contact = curve.contact_stroke_mm
    for i in range(len(stroke)):
        rows.append({
            "stroke_mm": float(stroke[i]),
            "force_N": float(force[i]),
            "increment_slope_N_per_m": None if i == 0 else slopes[i - 1],
            "tangent_N_per_m": None if math.isnan(curve.tangent_N_per_m[i])
            else float(curve.tangent_N_per_m[i]),
            "max_strand_strain": float(curve.max_surface_strain[i]),
            "converged": bool(curve.converged[i]),
            # a failed increment may end before any residual (a singular first tangent)
            "residual": float(curve.residual[i]) if math.isfinite(curve.residual[i]) else None,
            "beyond_contact": bool(not math.isnan(contact) and stroke[i] > contact),
        })
    result: dict[str, Any] = {
        "lattice": {
            "d1_mm": geo.d1_mm, "d2_mm": geo.d2_mm, "radius_mm": geo.radius_mm,
            "alpha_deg": geo.alpha_deg, "layers": geo.layers, "length_mm": curve.length_mm,
        },
        "material": {"name": mat.name, "E_MPa": mat.E_Pa / 1e6,
                     "elongation_at_break": mat.elongation_at_break},
        "plate": plate,
        "elements": curve.elements,
        "curve": rows,
        "small_strain_stiffness_N_per_m": curve.small_strain_stiffness_N_per_m,
        "closed_form_stiffness_N_per_m": float(lattice_stiffness(
            geo.d1_mm, geo.d2_mm, geo.radius_mm, geo.alpha_deg, geo.layers, mat).stiffness_N_per_m),
        # every strand straight: beyond this stroke the strands themselves must stretch
        "straight_strand_stroke_mm": float(
            geo.layers * segment_arc_mm(geo.radius_mm, geo.alpha_deg) - curve.length_mm),
        "completed": curve.completed,
        "message": curve.message,
        "solve_time_s": seconds,
    }
    reading = read_protocol(stroke, force, curve.converged, rule, tol)
    if reading is not None:
        result["protocol_stiffness_N_per_m"] = reading.stiffness_N_per_m
        result["linear_region"] = {"rule": rule, "tolerance": tol if rule == "auto" else None,
                                   "increments": reading.increments,
                                   "stroke_mm": list(reading.stroke_mm), "how": reading.how}
    else:
        result["protocol_stiffness_N_per_m"] = None
        result["linear_region"] = None
    i_max = int(np.argmax(curve.max_surface_strain))
    strain = float(curve.max_surface_strain[-1])
    result["max_strand_strain"] = {
        "value": strain,
        "axial_only": float(curve.max_axial_strain[-1]),
        "at_stroke_mm": float(stroke[i_max]),
        "elongation_at_break": mat.elongation_at_break,
        "exceeds_break": bool(strain > mat.elongation_at_break),
        "break_stroke_mm": None if strain <= mat.elongation_at_break
        else curve.stroke_at_strain_mm(mat.elongation_at_break),
    }
    result["contact"] = {
        "stroke_mm": None if math.isnan(contact) else float(contact),
        "min_gap_mm": float(np.min(curve.contact_gap_mm)),
    }
    return result


def result_lines(res: dict[str, Any]) -> list[str]:
    lat = res["lattice"]
    lines = [
        f"coupon: d1 {lat['d1_mm']:g} / d2 {lat['d2_mm']:g} mm, R {lat['radius_mm']:g} mm, "
        f"alpha {lat['alpha_deg']:.4g} deg, n {lat['layers']} (length {lat['length_mm']:.2f} mm),"
        f" {res['material']['name']}, plate {res['plate']}, {res['elements']} elements, "
        f"solved in {res['solve_time_s']:.1f} s",
        f"{'stroke_mm':>9} {'force_N':>10} {'slope_N/m':>10} {'tangent_N/m':>11} "
        f"{'strain_%':>8} {'residual':>9}",
    ]
    for r in res["curve"]:
        k = r["increment_slope_N_per_m"]
        slope = "" if k is None else f"{k:.4g}"
        tang = "" if r["tangent_N_per_m"] is None else f"{r['tangent_N_per_m']:.4g}"
        flag = "" if r["converged"] else "  NOT CONVERGED"
        flag += "  (beyond contact)" if r["beyond_contact"] else ""
        res_txt = "" if r["residual"] is None else f"{r['residual']:.1e}"
        lines.append(f"{r['stroke_mm']:9.3g} {r['force_N']:10.4g} {slope:>10} {tang:>11} "
                     f"{100 * r['max_strand_strain']:8.2f} {res_txt:>9}{flag}")
    lines.append(f"strands straight at a stroke of {res['straight_strand_stroke_mm']:.1f} mm "
                 "(strand length minus lattice length)")
    lines.append(f"small-strain stiffness: {res['small_strain_stiffness_N_per_m']:.4g} N/m "
                 "(tangent at zero stroke: the linear frame); closed form (the paper's method): "
                 f"{res['closed_form_stiffness_N_per_m']:.4g} N/m")
    if res["protocol_stiffness_N_per_m"] is not None:
        lr = res["linear_region"]
        lines.append(f"protocol stiffness: {res['protocol_stiffness_N_per_m']:.4g} N/m (average "
                     f"gradient over {lr['increments']} increment(s), 0-{lr['stroke_mm'][1]:g} "
                     f"mm; linear region {lr['how']})")
    ms = res["max_strand_strain"]
    verdict = (f"EXCEEDS it from {ms['break_stroke_mm']:.1f} mm" if ms["exceeds_break"]
               else "below it")
    lines.append(f"largest strand strain: {100 * ms['value']:.1f} % (axial "
                 f"{100 * ms['axial_only']:.2f} %) at {ms['at_stroke_mm']:g} mm; resin elongation "
                 "at break "
                 f"{100 * ms['elongation_at_break']:.0f} %: {verdict}")
    c = res["contact"]
    if c["stroke_mm"] is None:
        lines.append(f"contact: none along the stroke (smallest gap between strands "
                     f"{c['min_gap_mm']:.2f} mm)")
    else:
        lines.append(f"contact: strands touch at {c['stroke_mm']:.2f} mm; the frame has no "
                     "contact, so the curve beyond is not the coupon's")
    return lines


def write_plot(res: dict[str, Any], plot_path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stroke = np.array([r["stroke_mm"] for r in res["curve"]])
    force = np.array([r["force_N"] for r in res["curve"]])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(stroke, force, "o-", label="nonlinear frame")
    k0 = res["small_strain_stiffness_N_per_m"]
    ax.plot(stroke, k0 * stroke * 1e-3, "--", label=f"small-strain {k0:.3g} N/m")
    if res["protocol_stiffness_N_per_m"] is not None:
        kp = res["protocol_stiffness_N_per_m"]
        ax.plot(stroke, kp * stroke * 1e-3, ":", label=f"protocol {kp:.3g} N/m")
    if res["contact"]["stroke_mm"] is not None:
        ax.axvline(res["contact"]["stroke_mm"], color="r", lw=0.8, label="strands touch")
    lat = res["lattice"]
    ax.set_title(f"coupon d {lat['d1_mm']:g}/{lat['d2_mm']:g} mm, R {lat['radius_mm']:g} mm, "
                 f"n {lat['layers']}")
    ax.set_xlabel("elongation (mm)")
    ax.set_ylabel("force (N)")
    ax.legend()
    fig.tight_layout()
    # write next to the target, then move: no partial file under the asked name
    folder = os.path.dirname(os.path.abspath(plot_path))
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        tmp_file = os.path.join(tmp, "plot.png")
        fig.savefig(tmp_file, dpi=120)
        plt.close(fig)
        shutil.move(tmp_file, plot_path)


@click.command()
@click.option("--d", "d_mm", type=Quantity("printable_d_mm"),
              default=None, help="Strand diameter (both sides), mm.")
@click.option("--d1", "d1_mm", type=Quantity("printable_d_mm"),
              default=None, help="Side-1 (x > 0) diameter, mm.")
@click.option("--d2", "d2_mm", type=Quantity("printable_d_mm"),
              default=None, help="Side-2 (x < 0) diameter, mm.")
@click.option("--radius-mm", type=Quantity("radius_mm"), default=5.0, show_default=True,
              help="Lattice radius R (the paper's coupons: 5).")
@click.option("--angle-deg", type=Quantity("alpha_deg"), default=15.0, show_default=True,
              help="Strand angle alpha to the horizontal.")
@click.option("--layers", type=Quantity("layers", integer=True), default=None,
              help="n, layer gaps (the paper's coupons: 10). Default 10, or from --length-mm.")
@click.option("--length-mm", type=Quantity("length_mm"), default=None,
              help="Lattice length instead of --layers (alpha adjusted so n h equals it).")
@click.option("--stroke-mm", type=Quantity("stroke_mm"), default=30.0, show_default=True,
              help="Total pull (the paper: 30).")
@click.option("--step-mm", type=Quantity("stroke_mm"), default=5.0, show_default=True,
              help="Increment of the protocol (the paper: 5).")
@click.option("--linear-region", default="auto", show_default=True,
              help="Increments averaged into the protocol stiffness: auto, all or first-N.")
@click.option("--linearity-tol",
              type=click.FloatRange(0, 1, min_open=True, max_open=True),
              default=DEFAULT_LINEARITY_TOL, show_default=True,
              help="auto: largest deviation of an increment's slope from the region's mean.")
@click.option("--plate", type=click.Choice(COUPON_PLATES), default="clamped", show_default=True,
              help="Pulled plate: clamped (no sideways motion, the paper's grips) or guided.")
@click.option("--elements-per-segment", type=click.IntRange(2, 64), default=DEFAULT_COUPON_ELEMENTS,
              show_default=True, help="Beam elements per quarter-turn segment.")
@click.option("--material", default=DEFAULT_RESIN, show_default=True,
              type=click.Choice(sorted(RESINS)), help="Resin of the lattice.")
@click.option("--E-mpa", "E_mpa", type=Quantity("E_MPa"), default=None,
              help="Override the resin's Young's modulus (MPa).")
@click.option("--poisson", type=Quantity("poisson"),
              default=None, help="Override the resin's Poisson ratio.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Write the force-elongation chart (PNG).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress on stderr.")
@click.option("-o", "--output", "out_dir", default=None, metavar="DIR",
              help="Write the printable coupon (STL, plate 3MF), its predicted curve (CSV, PNG) "
              "and protocol.md into DIR (docs/calibration.md).")
@click.option("--force", is_flag=True,
              help="With -o: replace an existing folder that dasper wrote.")
@click.option("--calibration", "calibration_file", default=None, metavar="FILE.toml",
              help="A calibration from dasper calibrate: the fitted modulus, the as-printed "
              "diameter offset and the band.")
@reports_bad_input(OPTION_OF)
def coupon(d_mm, d1_mm, d2_mm, radius_mm, angle_deg, layers, length_mm, stroke_mm, step_mm,
           linear_region, linearity_tol, plate, elements_per_segment, material, E_mpa, poisson,
           plot_path, as_json, quiet, out_dir, force, calibration_file) -> int:
    """Simulate the paper's coupon pull test (5 mm increments to 30 mm) with the nonlinear frame.

    One end plate clamped, the other pulled along the axis on a rigid plate that does not
    rotate (clamped: nor slide sideways); every other joint is free, so the radius may shrink.
    """
    if d_mm is not None:
        if d1_mm is not None or d2_mm is not None:
            raise InputError("give --d, or --d1 and --d2, not both")
        d1_mm = d2_mm = d_mm
    elif d1_mm is None or d2_mm is None:
        raise InputError("give the strand diameter: --d D, or --d1 D1 --d2 D2")
    if step_mm > stroke_mm:
        raise InputError(f"--step-mm must not exceed --stroke-mm (got {step_mm:g} > "
                         f"{stroke_mm:g})")
    if stroke_mm / step_mm > 200:
        raise InputError(f"--stroke-mm / --step-mm must be at most 200 increments "
                         f"(got {stroke_mm / step_mm:.0f})")
    if linear_region != "auto" and linear_region != "all" and not re.fullmatch(
            r"first-\d+", linear_region):
        raise InputError(f"--linear-region must be auto, all or first-N (got {linear_region!r})")
    m = re.fullmatch(r"first-(\d+)", linear_region)
    n_increments = math.ceil(stroke_mm / step_mm - 1e-9)
    if m and not 1 <= int(m.group(1)) <= n_increments:
        raise InputError(f"--linear-region: first-N needs 1 <= N <= {n_increments} increments "
                         f"(got {linear_region!r})")
    mat = resolve_resin(material, E_mpa, poisson)
    # the print files pull in dasper.cad.checks (trimesh): imported only when a coupon runs
    from dasper.coupon_files import coupon_calibration, coupon_run_outputs

    cal, mat, printed = coupon_calibration(calibration_file, material, mat, E_mpa, out_dir,
                                           force)
    if layers is None and length_mm is None:
        layers = 10
    geo = lattice_geometry(radius_mm, angle_deg, layers, length_mm, d1_mm, d2_mm)
    h = layer_spacing_mm(geo.radius_mm, geo.alpha_deg)
    if stroke_mm > 5.0 * geo.layers * h:
        raise InputError(f"--stroke-mm must be at most 5 x the lattice length "
                         f"{geo.layers * h:.3g} mm (got {stroke_mm:g})")

    if plot_path:  # before the solve: a typo in the path must not cost the run
        folder = os.path.dirname(os.path.abspath(plot_path))
        if not os.path.isdir(folder):
            raise InputError(f"--plot: the folder {folder} does not exist")
    show = not (as_json or quiet)
    t0 = time.perf_counter()
    bar = Console(quiet=not show)

    def progress(lam: float, lam_end: float) -> None:
        bar(Step(f"coupon pull to {lam_end * 1e3:g} mm", lam, lam_end))

    try:
        # the bar closes however the pull ends (a pull that stops early never reaches 100 %)
        with user_parameters(OPTION_OF), bar:
            curve = coupon_test(printed(geo.d1_mm), printed(geo.d2_mm), geo.radius_mm,
                                geo.alpha_deg, geo.layers, stroke_mm, step_mm, mat,
                                elements_per_segment, plate, raise_on_failure=False,
                                progress=progress)
    except NonlinearFrameError as exc:  # not raised with raise_on_failure=False; kept for safety
        raise InputError(str(exc)) from None
    seconds = time.perf_counter() - t0
    res = coupon_result(curve, geo, mat, plate, linear_region, linearity_tol, seconds)
    say = bar if show else None
    extra, files = coupon_run_outputs(out_dir, res, geo, material, stroke_mm, step_mm,
                                      linear_region, cal, force, say)
    if plot_path:
        write_plot(res, plot_path)
    if as_json:
        click.echo(json.dumps(finite_json(res), indent=2, allow_nan=False))
    else:
        for line in [*result_lines(res), *extra]:
            click.echo(line)
    if not as_json and not quiet:
        if res["max_strand_strain"]["exceeds_break"]:
            click.echo("warning: the largest strand strain exceeds the resin's elongation at "
                       "break: the coupon would break before the end of the stroke", err=True)
        if res["contact"]["stroke_mm"] is not None:
            click.echo(f"warning: strands touch at {res['contact']['stroke_mm']:.2f} mm; "
                       "states beyond are marked (the frame has no contact)", err=True)
    if not curve.completed:
        click.echo(f"error: the nonlinear solve stopped: {curve.message}", err=True)
        return EXIT_CHECK_FAILED
    return EXIT_CHECK_FAILED if files is not None and files.failed else 0


COMMANDS = [coupon]
