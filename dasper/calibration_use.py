"""Predictions with a calibration: the `--calibration FILE` option of solve, simulate, coupon and
design and `[materials] calibration` of a spec all go through here (docs/calibration.md)."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeGuard

from dasper.calibration_io import read_calibration, read_calibration_text
from dasper.errors import InputError, user_parameters
from dasper.model.calibration import (
    RESIN_TEST,
    SILICONE_TEST,
    Calibration,
    as_printed_mm,
    calibrated_material,
    calibrated_silicone,
    corner_band,
    nominal_for_mm,
    stiffness_band,
)
from dasper.model.constants import DEFAULT_RESIN, Material, Silicone
from dasper.model.geometry import LatticeGeometry

if TYPE_CHECKING:
    from dasper.spec import Spec


#: `--calibration none` / `calibration = "none"`: no calibration, not even the built-in one
NO_CALIBRATION = "none"
#: the resins calibrated by default, and their packaged calibration per coupon model: each
#: file is `dasper calibrate examples/calibration/paper-coupons.toml --model MODEL` (the
#: paper's two Table II coupons), checked by tests/test_builtin_calibration.py. The model a
#: prediction uses picks the file, so a prediction never uses a scale fitted by another model.
BUILTIN_CALIBRATIONS = {DEFAULT_RESIN: {"linear": f"{DEFAULT_RESIN}.linear.cal.toml",
                                         "frame": f"{DEFAULT_RESIN}.frame.cal.toml"}}
#: what a report calls the built-in calibration (in place of its installed path)
BUILTIN_SOURCE = "built-in calibration ({file}: the paper's two Table II coupons)"


@functools.lru_cache(maxsize=8)
def builtin_calibration(resin_key: str, predictor: str = "linear") -> Calibration | None:
    """The packaged calibration of `resin_key` fitted with `predictor` ("linear" or "frame"),
    or None for a resin without one (the data sheet's modulus then stands, as for
    "flexible-resin-datasheet")."""
    files = BUILTIN_CALIBRATIONS.get(resin_key)
    if files is None:
        return None
    from importlib.resources import files as package_files

    name = files[predictor]
    text = package_files("dasper.model").joinpath("data", name).read_text(encoding="utf-8")
    cal = read_calibration_text(text, BUILTIN_SOURCE.format(file=name))
    # its samples file is the repository's, not the user's: named, not given as a path
    return dataclasses.replace(cal, samples="the paper-coupons samples shipped with dasper")


def default_calibration(calibration_file: str | None, resin_key: str, E_overridden: bool,
                        predictor: str = "linear") -> Calibration | None:
    """The calibration a prediction uses when none is named: the resin's built-in one, unless
    the modulus is overridden (the override then stands alone) or "none" was asked for."""
    if calibration_file is not None or E_overridden:
        return None
    return builtin_calibration(resin_key, predictor)


def load(path: str | None, name: str = "--calibration") -> Calibration | None:
    """The calibration of a `--calibration` option or the spec key `name` (None:
    uncalibrated, also for "none"); InputError naming it if bad."""
    if path in (None, "", NO_CALIBRATION):
        return None
    with user_parameters(prefix=f"{name}: "):
        return read_calibration(path)


def calibrate_materials(cal: Calibration | None, resin_key: str, resin: Material,
                        silicone_key: str, silicone: Silicone, resin_overridden: bool = False,
                        silicone_overridden: bool = False) -> tuple[Material, Silicone]:
    """The resin and silicone a calibrated prediction uses.

    An explicit modulus or C1 override and a calibration of the same material would both set
    it: refused (ValueError), since which one wins is not obvious to the reader of a report.
    """
    if cal is None:
        return resin, silicone
    if resin_overridden and cal.resin == resin_key and cal.resin_scale is not None:
        raise InputError(f"the resin modulus is set twice: by an override and by the "
                         f"calibration {cal.source}; give one")
    if silicone_overridden and cal.silicone == silicone_key and cal.C1_Pa is not None:
        raise InputError(f"the silicone C1 is set twice: by an override and by the "
                         f"calibration {cal.source}; give one")
    return (calibrated_material(resin, cal, resin_key),
            calibrated_silicone(silicone, cal, silicone_key))


def applies(cal: Calibration | None, resin_key: str) -> TypeGuard[Calibration]:
    """Whether `cal` calibrates this resin (true: `cal` is a Calibration)."""
    return cal is not None and cal.resin == resin_key and cal.resin_scale is not None


def printed_mm(d_nominal_mm: float, cal: Calibration | None, resin_key: str) -> float:
    """The strand the printer makes for a CAD diameter (the calibration's offset)."""
    return as_printed_mm(d_nominal_mm, cal) if applies(cal, resin_key) else d_nominal_mm


def nominal_mm(d_as_printed_mm: float, cal: Calibration | None, resin_key: str) -> float:
    """The CAD diameter to draw for a strand the model asks for."""
    return nominal_for_mm(d_as_printed_mm, cal) if applies(cal, resin_key) else d_as_printed_mm


#: the stiffness model of solve, simulate and design (the closed form, model/stiffness.py)
CLOSED_FORM = "linear closed form"


def calibration_section(cal: Calibration | None, resin_key: str, silicone_key: str,
                        prediction_model: str = CLOSED_FORM) -> dict[str, Any]:
    """What a report says about the calibration (JSON-ready): the file, its date and samples,
    what it changed; or that the prediction is uncalibrated and which test calibrates it.

    A scale absorbs what its model leaves out, so a calibration fitted with another model than
    the prediction's is said so (`model_note`)."""
    # the calibration's numbers for these two materials (None: it does not calibrate that one)
    scale = cal.resin_scale if cal is not None and cal.resin == resin_key else None
    C1_Pa = cal.C1_Pa if cal is not None and cal.silicone == silicone_key else None
    out: dict[str, Any] = {"calibrated": scale is not None or C1_Pa is not None}
    if cal is not None:
        out.update(file=cal.source, date=cal.date, samples_file=cal.samples,
                   samples=list(cal.sample_names), model=cal.predictor,
                   warnings=list(cal.warnings))
    if cal is not None and scale is not None:
        out["resin"] = {"resin": resin_key, "modulus_scale": scale,
                        "E_effective_MPa": scale * cal.E_nominal_Pa / 1e6
                        if cal.E_nominal_Pa else None,
                        "diameter_offset_mm": cal.diameter_offset_mm, "band": cal.resin_band,
                        "d_range_mm": list(cal.d_range_mm) if cal.d_range_mm else None}
    else:
        out["resin"] = {"resin": resin_key, "uncalibrated": RESIN_TEST}
    if cal is not None and C1_Pa is not None:
        out["silicone"] = {"silicone": silicone_key, "C1_kPa": C1_Pa / 1e3,
                           "band": cal.silicone_band}
    else:
        out["silicone"] = {"silicone": silicone_key, "uncalibrated": SILICONE_TEST}
    if (cal is not None and scale is not None and cal.predictor
            and not cal.predictor.startswith(prediction_model)):
        out["model_note"] = (f"the scale was fitted with the {cal.predictor}; this prediction "
                             f"uses the {prediction_model}: refit with dasper calibrate --model "
                             f"{'linear' if prediction_model == CLOSED_FORM else 'frame'} to "
                             "match them")
    if cal is not None and scale is None and C1_Pa is None:
        out["note"] = (f"{cal.source} calibrates {cal.resin or '-'} / {cal.silicone or '-'}, "
                       f"not {resin_key} / {silicone_key}: not applied")
    return out


def calibration_lines(section: dict[str, Any]) -> list[str]:
    """The report's calibration lines (terminal and report.md)."""
    lines = []
    if "file" in section:
        lines.append(f"calibration: {section['file']} ({section['date']}; samples "
                     f"{', '.join(section['samples'])} from {section['samples_file']}; "
                     f"fitted with the {section['model'] or 'unnamed'} model)")
    r, s = section["resin"], section["silicone"]
    if "uncalibrated" in r:
        lines.append(f"resin {r['resin']}: uncalibrated (data-sheet modulus); to calibrate: "
                     f"{r['uncalibrated']}")
    else:
        band = "band not estimated" if r["band"] is None else f"band +-{r['band']:.1%}"
        lines.append(f"resin {r['resin']}: modulus x {r['modulus_scale']:.4g} "
                     f"(E_eff {r['E_effective_MPa']:.4g} MPa), diameter offset "
                     f"{r['diameter_offset_mm']:+.3f} mm, {band}")
    if "uncalibrated" in s:
        lines.append(f"silicone {s['silicone']}: uncalibrated (C1 from the paper); to "
                     f"calibrate: {s['uncalibrated']}")
    else:
        band = "band not estimated" if s["band"] is None else f"band +-{s['band']:.1%}"
        lines.append(f"silicone {s['silicone']}: C1 {s['C1_kPa']:.4g} kPa, {band}")
    for key in ("note", "model_note"):
        if key in section:
            lines.append(f"note: {section[key]}")
    return lines


def stiffness_band_dict(stiffness_N_per_m: float, cal: Calibration | None, resin_key: str,
                        d_mm: float | None = None) -> dict[str, Any]:
    """The band of a lattice stiffness (proportional to the resin's modulus)."""
    return stiffness_band(stiffness_N_per_m, cal if applies(cal, resin_key) else None,
                          d_mm).to_dict()


def band_line(name: str, band: dict[str, Any], fmt: str = ".4g") -> str:
    if band["low"] is None:
        # uncalibrated: the test that calibrates is said once, on the resin's own line
        # (calibration_lines), not again on every prediction
        note = "uncalibrated: no band" if RESIN_TEST in band["note"] else band["note"]
        return f"{name}: {format(band['value'], fmt)} {band['unit']} ({note})"
    return (f"{name}: {format(band['value'], fmt)} {band['unit']}, band "
            f"{format(band['low'], fmt)}..{format(band['high'], fmt)} {band['unit']} "
            f"({band['note']})")


#: the actuation quantities a band is given for, and how to read them from a state
STATE_QUANTITIES: dict[str, Callable[[Any], float]] = {
    "bend_angle_deg": lambda s: s.bend_angle_deg,
    "elongation_mm": lambda s: s.elongation_mm,
    "tip_lateral_mm": lambda s: s.tip_mm[0],
    "tip_axial_mm": lambda s: s.tip_mm[1],
}


def actuation_bands(simulate: Callable[[Material, Silicone], Any], resin: Material,
                    silicone: Silicone, cal: Calibration | None, resin_key: str,
                    silicone_key: str) -> list[dict[str, list[float]]] | None:
    """Per pressure, the band of bend, elongation and tip over the calibration's corners
    (dasper.model.calibration.corner_band): `simulate(resin, silicone)` returns an ActuationResult;
    the resin's modulus and the C1 are moved by their bands. None without a band."""
    use = dataclasses.replace(cal, resin_scale=cal.resin_scale if applies(cal, resin_key)
                              else None,
                              C1_Pa=cal.C1_Pa if cal is not None and cal.silicone ==
                              silicone_key else None) if cal is not None else None

    def predict(a: float, c: float) -> dict[tuple[int, str], float]:
        res = simulate(dataclasses.replace(resin, E_Pa=resin.E_Pa * a),
                       dataclasses.replace(silicone, C1_Pa=silicone.C1_Pa * c))
        return {(i, k): fn(s) for i, s in enumerate(res.states)
                for k, fn in STATE_QUANTITIES.items()}

    corners = corner_band(predict, use)
    if corners is None:
        return None
    n = 1 + max(i for i, _ in corners)
    return [{k: list(corners[i, k]) for k in STATE_QUANTITIES} for i in range(n)]


def actuation_band_lines(pressures_kPa: list[float], bands: list[dict[str, list[float]]] | None,
                         cal: Calibration | None) -> list[str]:
    if cal is None:  # the test that calibrates is on the resin's line (calibration_lines)
        return ["band: uncalibrated prediction (no band)"]
    if bands is None:
        return [f"band: {cal.source} carries no band (one coupon / one cylinder)"]
    lines = [f"band over the calibration ({cal.source}: resin modulus and C1 at their "
             "leave-one-out bands):"]
    for p, b in zip(pressures_kPa, bands, strict=True):
        bend, el, lat = b["bend_angle_deg"], b["elongation_mm"], b["tip_lateral_mm"]
        lines.append(f"  {p:6.4g} kPa: bend {bend[0]:.3f}..{bend[1]:.3f} deg, elongation "
                     f"{el[0]:.3f}..{el[1]:.3f} mm, tip lateral {lat[0]:.3f}..{lat[1]:.3f} mm")
    return lines


# ---------------------------------------------------------------------------------------------
# dasper design: the report's calibration section


def cad_geometry(lattice: LatticeGeometry, cal: Calibration | None, resin_key: str
                 ) -> LatticeGeometry:
    """The lattice to draw: the solved (as-printed) strands less the calibration's offset."""
    if not applies(cal, resin_key) or cal.diameter_offset_mm == 0.0:
        return lattice
    return dataclasses.replace(lattice, d1_mm=nominal_mm(lattice.d1_mm, cal, resin_key),
                               d2_mm=nominal_mm(lattice.d2_mm, cal, resin_key))


def design_section(design: Any) -> dict[str, Any]:
    """report.json's "calibration": the file, date and samples (or "uncalibrated" and the test
    that calibrates), the band of the solved stiffness and of every actuation state.

    `design`: a dasper.design_record.Design, untyped here because that module imports this
    one (a type import back would be an import cycle, tests/test_layers.py)."""
    cal = design.calibration
    resin_key = design.spec.get("materials", "resin")
    silicone_key = design.spec.get("materials", "silicone")
    section = calibration_section(cal, resin_key, silicone_key)
    section["stiffness_band"] = stiffness_band_dict(
        design.solution.stiffness.stiffness_N_per_m, cal, resin_key,
        max(design.lattice.d1_mm, design.lattice.d2_mm))
    if applies(cal, resin_key) and cal.diameter_offset_mm != 0.0:
        g = cad_geometry(design.lattice, cal, resin_key)
        section["cad_d_mm"] = [g.d1_mm, g.d2_mm]
    section["states_band"] = None
    if design.actuation is not None and cal is not None:
        from dasper.model.actuation import simulate

        pressures = [st.pressure_kPa for st in design.actuation.states]
        # the design's own actuation model (its lattice law, its model), the modulus moved
        problem = design.solution.problem
        bands = actuation_bands(
            lambda r, si: simulate(design.actuator, pressures, si, r,
                                   stiffness_scale=design.solution.stiffness_scale,
                                   model=problem.model, lattice_law=problem.lattice_law),
            design.resin, design.silicone, cal, resin_key, silicone_key)
        if bands is not None:
            section["states_band"] = [{"pressure_kPa": p, **b}
                                      for p, b in zip(pressures, bands, strict=True)]
    return section


def design_lines(section: dict[str, Any]) -> list[str]:
    """The calibration lines `dasper design` prints and report.md lists."""
    lines = calibration_lines(section)
    lines.append(band_line("stiffness", section["stiffness_band"]))
    if section.get("cad_d_mm"):
        d1, d2 = section["cad_d_mm"]
        lines.append(f"CAD strands drawn at d1 {d1:.4g} mm, d2 {d2:.4g} mm (the solved, "
                     "as-printed strands less the calibration's diameter offset)")
    for b in section.get("states_band") or []:
        bend, el = b["bend_angle_deg"], b["elongation_mm"]
        lines.append(f"band at {b['pressure_kPa']:g} kPa: bend {bend[0]:.4g}..{bend[1]:.4g} deg, "
                     f"elongation {el[0]:.4g}..{el[1]:.4g} mm")
    return lines


def design_markdown(section: dict[str, Any]) -> list[str]:
    return ["## Calibration", "", *[f"- {line}" for line in design_lines(section)], ""]


# ---------------------------------------------------------------------------------------------
# dasper solve / simulate: a few lines each call these


def annotate_stiffness(result: dict[str, Any], lines: list[str], cal: Calibration | None,
                       resin_key: str, silicone_key: str, solved: bool = False) -> None:
    """Add the calibration and the stiffness band to a solve/simulate result and its lines.

    `solved`: the diameters are the model's (as-printed) answer; with a diameter offset the
    CAD diameters to draw are added."""
    section = calibration_section(cal, resin_key, silicone_key)
    band = stiffness_band_dict(result["stiffness_N_per_m"], cal, resin_key,
                               max(result["d1_mm"], result["d2_mm"]))
    result["calibration"] = section
    result["stiffness_calibration_band"] = band
    lines.append(band_line("stiffness", band))
    if solved and applies(cal, resin_key) and cal.diameter_offset_mm != 0.0:
        cad = [nominal_mm(result[k], cal, resin_key) for k in ("d1_mm", "d2_mm")]
        result["cad_d_mm"] = cad
        lines.append(f"draw the CAD strands at d1 {cad[0]:.4g} mm, d2 {cad[1]:.4g} mm (the "
                     f"printer adds {cal.diameter_offset_mm:+.3f} mm, {cal.source})")
    lines.extend(calibration_lines(section))


def annotate_actuation(result: dict[str, Any], lines: list[str],
                       simulate: Callable[[Material, Silicone], Any], resin: Material,
                       silicone: Silicone, cal: Calibration | None, resin_key: str,
                       silicone_key: str, pressures_kPa: list[float]) -> None:
    """Add the band of every actuation state (over the calibration's corners)."""
    bands = actuation_bands(simulate, resin, silicone, cal, resin_key, silicone_key) \
        if cal is not None else None
    result["states_band"] = None if bands is None else [
        {"pressure_kPa": p, **b} for p, b in zip(pressures_kPa, bands, strict=True)]
    lines.extend(actuation_band_lines(pressures_kPa, bands, cal))


def spec_calibration_path(value: str | None, spec_source: str) -> str | None:
    """`[materials] calibration`: a relative path is relative to the spec file's folder (the
    command line's --calibration is made absolute before it reaches the spec)."""
    if value in (None, ""):
        return None
    if value == NO_CALIBRATION:
        return value
    from pathlib import Path

    p = Path(value)
    if p.is_absolute():
        return str(p)
    spec_file = Path(spec_source.split(" + ")[0])
    return str(spec_file.parent / p) if spec_file.is_file() else str(p)


def design_materials(spec: Spec, resin: Material, silicone: Silicone
                     ) -> tuple[Calibration | None, Material, Silicone]:
    """The design's calibration (`[materials] calibration`) and the materials it sets."""
    m = spec.values["materials"]
    path = spec_calibration_path(m.get("calibration"), spec.source)
    if path is None or path == NO_CALIBRATION:
        cal = default_calibration(path, m["resin"], m["resin_E_MPa"] is not None)
        if cal is None:
            return None, resin, silicone
    else:
        with user_parameters(prefix="[materials].calibration: "):
            cal = read_calibration(path)
    resin, silicone = calibrate_materials(
        cal, m["resin"], resin, m["silicone"], silicone,
        resin_overridden=m["resin_E_MPa"] is not None,
        silicone_overridden=m["silicone_C1_kPa"] is not None)
    return cal, resin, silicone
