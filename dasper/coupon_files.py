"""`dasper coupon -o DIR`: the printable pull-test coupon, its predicted force-elongation curve
and a one-page protocol, written into a temp folder and moved into place (never partial)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.cad.checks import FAIL, check_mesh, format_results, worst_status
from dasper.cad.coupon import GRIPS, CouponMesh, block_compliance_ratio, build_coupon
from dasper.cad.exchange import (
    BOOKKEEPING,
    OutputExistsError,
    PrintPart,
    centred_on_plate,
    check_replaceable,
    export_mesh,
    load_mesh,
    plate_file_name,
    staged_folder,
    threemf_bytes,
    write_file_atomic,
)
from dasper.calibration_io import read_calibration
from dasper.calibration_use import applies, printed_mm
from dasper.errors import InputError, user_parameters, writing
from dasper.model.calibration import (
    Band,
    Calibration,
    Protocol,
    calibrated_material,
    stiffness_band,
    uncalibrated_note,
)
from dasper.model.constants import FORM3, RESINS, Material
from dasper.model.geometry import LatticeGeometry


@dataclass
class CouponFiles:
    out_dir: Path
    files: list[str]
    checks: list[dict[str, Any]]
    predicted_N_per_m: float
    band: dict[str, Any]
    curve: dict[str, list[float]]
    notes: list[str] = field(default_factory=list)

    @property
    def failed(self) -> bool:
        return any(c["status"] == FAIL for c in self.checks)


@dataclass(frozen=True)
class PredictedCurve:
    """A predicted pull test at the calibrated modulus: the force at each elongation, the band
    of its protocol stiffness and the force band that follows (None without a band)."""

    elongation_mm: NDArray  # (n,)
    force_N: NDArray  # (n,)
    force_low_N: NDArray | None  # (n,), the force at the band's low and high stiffness
    force_high_N: NDArray | None
    protocol_stiffness_N_per_m: float
    band: Band  # of the protocol stiffness, N/m
    model: str  # the predictor's name
    E_Pa: float  # the resin modulus the force is at
    safety: tuple[str, ...] = ()  # the protocol's warnings: where a strand breaks, strands touch


def curve_with_band(elongation_mm: ArrayLike, force_N: ArrayLike, stiffness_N_per_m: float,
                    cal: Calibration | None, d_mm: float, model: str, E_Pa: float
                    ) -> PredictedCurve:
    """A predicted curve (already at the calibrated modulus) with the calibration's band."""
    x = np.asarray(elongation_mm, dtype=float)
    f = np.asarray(force_N, dtype=float)
    # the solver's zero-stroke reaction is round-off (1e-35 N): print it as the zero it is
    f = np.where(np.abs(f) < 1e-12 * max(float(np.abs(f).max()), 1e-300), 0.0, f)
    k = float(stiffness_N_per_m)
    band = stiffness_band(k, cal, d_mm)
    lo = hi = None
    if band.low is not None and band.high is not None:
        lo, hi = f * band.low / k, f * band.high / k
    return PredictedCurve(elongation_mm=x, force_N=f, force_low_N=lo, force_high_N=hi,
                          protocol_stiffness_N_per_m=k, band=band, model=model, E_Pa=E_Pa)


def _curve_csv(curve: PredictedCurve) -> str:
    lo, hi = curve.force_low_N, curve.force_high_N
    lines = ["elongation_mm,force_N" + (",force_low_N,force_high_N" if lo is not None else "")]
    for i, x in enumerate(curve.elongation_mm):
        row = [f"{x:.6g}", f"{curve.force_N[i]:.6g}"]
        if lo is not None and hi is not None:
            row += [f"{lo[i]:.6g}", f"{hi[i]:.6g}"]
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def _short(band: Band, cal: Calibration | None) -> str:
    text = f"protocol stiffness {band.value:.3g} N/m"
    if cal is None:
        return f"{text}, uncalibrated"
    if band.low is None or band.high is None:
        return f"{text}, {Path(cal.source).name}, no band"
    return f"{text}, band {band.low:.3g}..{band.high:.3g} N/m ({Path(cal.source).name})"


def _curve_png(curve: PredictedCurve, title: str, model: str, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    x, f = curve.elongation_mm, curve.force_N
    if curve.force_low_N is not None and curve.force_high_N is not None:
        ax.fill_between(x, curve.force_low_N, curve.force_high_N, color="tab:blue",
                        alpha=0.2, label="calibration band")
    ax.plot(x, f, "o-", color="tab:blue", label=f"predicted: {model}")
    k = curve.protocol_stiffness_N_per_m
    ax.plot(x, k * x * 1e-3, "--", color="grey",
            label=f"protocol stiffness {k:.4g} N/m")
    ax.set_xlabel("elongation (mm)")
    ax.set_ylabel("force (N)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(str(path))


def protocol_markdown(coupon_mesh: CouponMesh, resin: str, protocol: Protocol,
                      curve: PredictedCurve, block_ratio: float, checks_text: str,
                      cal: Calibration | None, command: str, plate_name: str) -> str:
    """The one-page protocol: print, mount, pull, record, fit. `block_ratio`: the grip blocks'
    stretch over the lattice's (dasper.cad.coupon.block_compliance_ratio)."""
    g = coupon_mesh.geometry
    band = curve.band
    model = curve.model
    cal_line = (f"Calibration: {cal.label}." if cal is not None
                else f"Prediction {uncalibrated_note('resin')}.")
    banded = curve.force_low_N is not None and curve.force_high_N is not None
    lows = curve.force_low_N if curve.force_low_N is not None else curve.force_N
    highs = curve.force_high_N if curve.force_high_N is not None else curve.force_N
    rows = "\n".join(
        f"| {x:g} | {f:.4g} |" + (f" {lo:.4g}..{hi:.4g} |" if banded else "")
        for x, f, lo, hi in zip(curve.elongation_mm, curve.force_N, lows, highs, strict=True))
    head = "| elongation mm | predicted force N |" + (" band N |" if banded else "")
    sep = "|---|---|" + ("---|" if banded else "")
    n_read = len(curve.elongation_mm)
    safety = "".join(f"\n- {note}" for note in curve.safety)
    gauge, side = coupon_mesh.gauge_length_mm, coupon_mesh.block_side_mm
    block_h, pin, vent = coupon_mesh.block_height_mm, GRIPS.pin_hole_d_mm.value, \
        GRIPS.vent_d_mm.value
    d = g.d1_mm
    dname = f"{d:g}" if g.symmetric else f"{g.d1_mm:g} / {g.d2_mm:g}"
    return f"""# Pull-test coupon: d {dname} mm, R {g.radius_mm:g} mm, alpha {g.alpha_deg:.4g} \
deg, n {g.layers} ({RESINS[resin].name})

Written by `{command}`. Files: `coupon.stl` (the part, mm, z up), `{plate_name}` (the part
centred on the {FORM3.name} plate), `predicted-curve.csv` and `.png`, `checks.json`.

## 1. Print
- Resin {RESINS[resin].name}, standing on a grip block as written (z up), on supports (the
  overhang check below warns: the upper block's underside and the strands at {g.alpha_deg:.3g}
  deg are flatter than the printer's self-supporting angle). Wash, post-cure as you will for
  the robots' lattices, and write down how: the modulus moves with the cure.
- Checks (cad/checks.py): {checks_text}

## 2. Measure before pulling
- Caliper the strand diameter at three mid-segment places on different strands (not at a
  joint): nominal {dname} mm. These go into `calipered_d_mm` and let the calibration fit the
  printer's diameter offset.

## 3. Mount
- Coupon: lattice {g.length_mm:.4g} mm between the end joint planes, {gauge:.4g} mm between
  the collar faces; grip blocks {side:.3g} x {side:.3g} x {block_h:g} mm, each with a
  {pin:g} mm transverse pin hole (along y) and a {vent:g} mm axial vent.
- Fixed end: clamp the bottom block by its two plain faces (the +-x faces, no hole) with at
  least 8 mm of jaw engagement, or pin it through the hole. Stage end: the top block in the
  clamp (or on the hook) of the force gauge on the linear stage. Align the coupon's axis with
  the stage's travel; a tilted coupon bends.
- With the coupon hanging unloaded, zero the gauge and the elongation reading.
- The blocks are stiff next to the lattice: their stretch is {block_ratio:.2g} of the
  lattice's (solid blocks, F L / (E A)).

## 4. Pull
- {protocol.trials} trials. In each: pull in {protocol.step_mm:g} mm increments up to
  {protocol.stroke_mm:g} mm ({n_read} readings with zero), read the force at each increment
  once it has settled (the resin relaxes: wait the same time, e.g. 10 s, at every increment),
  then return to zero and let the coupon rest a minute before the next trial.
- Stop and note it if a strand cracks, a grip slips or strands touch.{safety}
- Predicted by the {model}: protocol stiffness {band.text()}. Forces:

{head}
{sep}
{rows}

## 5. Record
- One CSV per trial, header `elongation_mm,force_N`, a row per increment (zero included).
- Coupon ID, print date, resin and lot, post-cure, the calipered diameters, room temperature.
- Add the coupon to a samples file:

```toml
[[coupon]]
name = "coupon-d{d:g}-1"
d_mm = {d:g}
radius_mm = {g.radius_mm:g}
alpha_deg = {g.alpha_deg:.6g}
layers = {g.layers}
resin = "{resin}"
calipered_d_mm = []        # the three readings, mm
curves = ["trial-1.csv", "trial-2.csv", "trial-3.csv", "trial-4.csv", "trial-5.csv"]
protocol = {{ step_mm = {protocol.step_mm:g}, stroke_mm = {protocol.stroke_mm:g}, \
trials = {protocol.trials}, region = "{protocol.region}" }}
```

## 6. Fit
`dasper calibrate samples.toml -o calibration.toml`, then pass `--calibration calibration.toml`
to solve, simulate, coupon and design (or `[materials] calibration` in a spec). Two coupons of
different diameters give a leave-one-out band; five make it firm (docs/calibration.md).

{cal_line}
"""


def write_coupon_files(out_dir: str | Path, geometry: LatticeGeometry, resin: str,
                       protocol: Protocol, curve: PredictedCurve, cal: Calibration | None,
                       command: str, force: bool = False, tolerance_mm: float | None = None,
                       progress: Callable[[str], None] | None = None) -> CouponFiles:
    """Build, check and write the coupon's files into `out_dir` (ValueError on bad input).

    `curve` is the predicted pull test (`curve_with_band` on a curve
    `dasper coupon` has just solved)."""
    say = progress or (lambda _m: None)
    out = Path(out_dir)
    check_output_dir(out, force)
    say("building the coupon")
    kwargs = {} if tolerance_mm is None else {"tolerance_mm": tolerance_mm}
    mesh = build_coupon(geometry, **kwargs)
    block_ratio = block_compliance_ratio(mesh, curve.protocol_stiffness_N_per_m, curve.E_Pa)
    resin_name = RESINS[resin].name
    plate_name = plate_file_name(resin_name)
    with writing(out), staged_folder(out, force=force) as work:
        meta = mesh.metadata()
        export_mesh(work / "coupon.stl", mesh.vertices, mesh.faces, meta)
        g = mesh.geometry
        part = PrintPart("pull_test_coupon", mesh.vertices, mesh.faces, resin_name,
                         orientation="standing on its bottom grip block, as modelled")
        write_file_atomic(work / plate_name, threemf_bytes(
            centred_on_plate(part), f"DAS-PER pull-test coupon d {g.d1_mm:g} mm", meta))
        say("checking the coupon (cad/checks.py)")
        results = check_mesh(load_mesh(work / "coupon.stl"), material=resin)
        checks = [r.to_dict() for r in results]
        (work / "checks.json").write_text(json.dumps(checks, indent=2) + "\n")
        (work / "checks.txt").write_text(format_results(results) + "\n")
        summary = (f"overall {worst_status(results)}; "
                   + ", ".join(f"{r.name} {r.status}" for r in results if r.status != "pass"))
        (work / "predicted-curve.csv").write_text(_curve_csv(curve))
        _curve_png(curve, f"coupon d {g.d1_mm:g}/{g.d2_mm:g} mm, R {g.radius_mm:g} mm, alpha "
                   f"{g.alpha_deg:.3g} deg, n {g.layers}\n{_short(curve.band, cal)}",
                   curve.model, work / "predicted-curve.png")
        (work / "protocol.md").write_text(protocol_markdown(
            mesh, resin, protocol, curve, block_ratio, summary, cal, command, plate_name))
    return CouponFiles(
        out_dir=out, files=sorted(p.name for p in out.iterdir() if p.name not in BOOKKEEPING),
        checks=checks, predicted_N_per_m=curve.protocol_stiffness_N_per_m,
        band=curve.band.to_dict(),
        curve={"elongation_mm": [float(v) for v in curve.elongation_mm],
               "force_N": [float(v) for v in curve.force_N]},
        notes=[curve.band.text()])


def coupon_files_dict(res: CouponFiles) -> dict[str, Any]:
    return {"output_dir": str(res.out_dir), "files": res.files,
            "predicted_protocol_stiffness_N_per_m": res.predicted_N_per_m, "band": res.band,
            "checks": res.checks, "predicted_curve": res.curve}


def coupon_run_outputs(out_dir: str | Path | None, res: dict[str, Any], geometry: LatticeGeometry,
                       resin: str, stroke_mm: float, step_mm: float, region: str,
                       cal: Calibration | None, force: bool,
                       progress: Callable[[str], None] | None = None
                       ) -> tuple[list[str], CouponFiles | None]:
    """What `dasper coupon` adds to its simulation: the band line of the protocol stiffness
    and, with -o, the print files built on the curve it has just solved."""
    k = res.get("protocol_stiffness_N_per_m")
    if k is None:
        return [], None
    typed = cal
    # a calibration of another resin is not applied (calibration_use.printed_mm): no band,
    # no offset, and the output says so
    cal = cal if applies(cal, resin) else None
    band = stiffness_band(k, cal, geometry.d1_mm)
    res["protocol_stiffness_band"] = band.to_dict()
    res["calibration"] = None if cal is None else cal.label
    lines = [f"protocol stiffness {band.text()}"]
    if typed is not None and cal is None:
        note = not_applied_note(typed, resin)
        res["calibration_note"] = note
        lines.append(f"note: {note}")
    if cal is not None and cal.predictor and not cal.predictor.startswith("nonlinear frame"):
        lines.append(f"note: the scale was fitted with the {cal.predictor}; this prediction "
                     "uses the nonlinear frame: refit with dasper calibrate --model frame to "
                     "match them")
    if out_dir is None:
        return lines, None
    protocol = Protocol(step_mm=step_mm, stroke_mm=stroke_mm, region=region)
    x = [r["stroke_mm"] for r in res["curve"]]
    f = [r["force_N"] for r in res["curve"]]
    curve = curve_with_band(x, f, k, cal, geometry.d1_mm,
                            "nonlinear frame (dasper coupon)", res["material"]["E_MPa"] * 1e6)
    ms, contact = res.get("max_strand_strain"), res.get("contact")
    safety = []
    if ms:
        safety.append(f"Predicted largest strand strain {100 * ms['value']:.1f} % at "
                      f"{ms['at_stroke_mm']:g} mm (the resin breaks at "
                      f"{100 * ms['elongation_at_break']:.0f} %)"
                      + (f": it would break from {ms['break_stroke_mm']:.1f} mm; stop before"
                         if ms.get("exceeds_break") and ms.get("break_stroke_mm") else "."))
    if contact and contact.get("stroke_mm") is not None:
        safety.append(f"Strands are predicted to touch at {contact['stroke_mm']:.2f} mm: the "
                      "curve beyond is not the model's.")
    curve = dataclasses.replace(curve, safety=tuple(safety))
    g = geometry
    d = f"--d {g.d1_mm:g}" if g.symmetric else f"--d1 {g.d1_mm:g} --d2 {g.d2_mm:g}"
    command = (f"dasper coupon {d} --radius-mm {g.radius_mm:g} --angle-deg {g.alpha_deg:.6g} "
               f"--layers {g.layers} --stroke-mm {stroke_mm:g} --step-mm {step_mm:g} "
               f"-o {out_dir}" + (f" --calibration {typed.source}" if typed else ""))
    files = write_coupon_files(out_dir, geometry, resin, protocol, curve, cal, command, force,
                               progress=progress)
    res["output"] = coupon_files_dict(files)
    checks = files.checks
    fails = [c["name"] for c in checks if c["status"] == FAIL]
    lines.append(f"wrote {files.out_dir}/: {', '.join(files.files)}")
    lines.append(f"checks: {sum(c['status'] == 'pass' for c in checks)} pass, "
                 f"{sum(c['status'] == 'warn' for c in checks)} warn, {len(fails)} fail"
                 + (": " + ", ".join(fails) if fails else ""))
    return lines, files


def check_output_dir(out_dir: str | Path | None, force: bool) -> None:
    """Refuse an -o folder that is not empty (without --force), that --force may not replace
    (files dasper did not write: `check_replaceable`) or has no parent: before the solve, so a
    refusal costs nothing."""
    if out_dir is None:
        return
    out = Path(out_dir)
    if out.exists() and not (out.is_dir() and (force or not any(out.iterdir()))):
        raise InputError(f"-o: {out} exists and is not an empty folder; pass --force to "
                         "replace it")
    if force and out.is_dir():
        try:
            check_replaceable(out)
        except OutputExistsError as exc:
            raise InputError(str(exc)) from None
    if not out.parent.exists():
        raise InputError(f"-o: directory {str(out.parent)!r} does not exist")


def coupon_calibration(calibration_file: str | None, resin: str, material: Material,
                       E_mpa: float | None, out_dir: str | Path | None = None,
                       force: bool = False) -> tuple[Calibration | None, Material,
                                                     Callable[[float], float]]:
    """`--calibration` and `-o` of dasper coupon, checked before the solve: the calibration,
    the calibrated resin, and the map from a nominal strand to the one the printer makes."""
    check_output_dir(out_dir, force)
    from dasper.calibration_use import NO_CALIBRATION, default_calibration

    if calibration_file is None or calibration_file == NO_CALIBRATION:
        # the coupon is predicted by the nonlinear frame: the built-in fit of the same model
        cal = default_calibration(calibration_file, resin, E_mpa is not None, "frame")
        if cal is None:
            return None, material, lambda d: d
        return cal, calibrated_material(material, cal, resin), lambda d: printed_mm(d, cal, resin)
    if E_mpa is not None:
        raise InputError("--E-mpa and --calibration both set the modulus: give one")
    with user_parameters(prefix="--calibration: "):
        cal = read_calibration(calibration_file)
    # the offset, like the modulus, is the calibrated resin's only
    return cal, calibrated_material(material, cal, resin), lambda d: printed_mm(d, cal, resin)


def not_applied_note(cal: Calibration, resin: str) -> str:
    """What a coupon prediction says of a calibration that does not calibrate its resin."""
    of = f"resin {cal.resin}" if cal.resin and cal.resin_scale is not None else "no resin"
    return (f"{cal.source} calibrates {of}, not {resin}: not applied (data-sheet modulus, no "
            "diameter offset, no band)")
