"""Files of the calibration loop: the samples file (TOML, with one CSV per trial) that
`dasper calibrate` reads, and the calibration file it writes and every prediction reads.

Formats: docs/calibration.md. Paths inside a samples file are relative to that file.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as dt
import hashlib
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from dasper.model.calibration import (
    Calibration,
    CalibrationError,
    Coupon,
    CouponTest,
    Curve,
    CylinderTest,
    Protocol,
    ResinFit,
    SiliconeFit,
)
from dasper.model.constants import DEFAULT_RESIN, DEFAULT_SILICONE, RESINS, SILICONES
from dasper.model.geometry import Actuator
from dasper.model.tensile import RobotTest, TensileFit

CALIBRATION_FORMAT = 1

#: column headers a trial CSV may carry (no header: elongation mm, force N)
ELONGATION_HEADERS = ("elongation_mm", "elongation", "x_mm", "displacement_mm")
FORCE_HEADERS = ("force_n", "force", "f_n")

_COUPON_KEYS = {"name", "d_mm", "radius_mm", "alpha_deg", "layers", "resin", "stiffness_N_per_m",
                "curves", "calipered_d_mm", "protocol"}
_CYLINDER_KEYS = {"name", "silicone", "area_mm2", "length_mm", "curves"}
_PROTOCOL_KEYS = {"step_mm", "stroke_mm", "trials", "region"}
_ROBOT_KEYS = {"name", "kind", "d_mm", "resin", "pressures_kPa", "values", "Ris_mm", "tis_mm",
               "alpha_deg", "L_mm", "ri_mm", "ro_mm", "cap_mm"}
_TOP_KEYS = {"samples", "coupon", "cylinder", "robot", "fit"}


def _read_toml(path: Path, kind: str, where: str, error: type[ValueError]) -> dict[str, Any]:
    """A TOML file's top table; `error` ("{kind} not found", "{where}: not valid TOML") if the
    file is missing or not TOML."""
    if not path.is_file():
        raise error(f"{kind} not found (got {str(path)!r})")
    try:
        return tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{where}: not valid TOML: {exc}") from None


def read_curve(path: Path) -> Curve:
    """A trial's CSV: two columns, elongation (mm) and force (N), an optional header row that
    must name those units; '#' lines are comments."""
    if not path.is_file():
        raise CalibrationError(f"curve file not found (got {str(path)!r})")
    rows: list[tuple[float, float]] = []
    with path.open(newline="") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    for i, rec in enumerate(csv.reader(lines)):
        cells = [c.strip() for c in rec if c.strip() != ""]
        if len(cells) != 2:
            raise CalibrationError(f"{path}: row {i + 1} must have two columns, elongation_mm "
                                   f"and force_N (got {len(cells)})")
        try:
            rows.append((float(cells[0]), float(cells[1])))
        except ValueError:
            if i != 0:
                raise CalibrationError(f"{path}: row {i + 1} is not two numbers "
                                       f"(got {rec!r})") from None
            head = [c.lower() for c in cells]
            if head[0] not in ELONGATION_HEADERS or head[1] not in FORCE_HEADERS:
                raise CalibrationError(
                    f"{path}: units look wrong: the header {','.join(cells)!r} must be "
                    "elongation_mm,force_N (elongation in mm, force in N)") from None
    if not rows:
        raise CalibrationError(f"{path}: no data rows")
    a = np.asarray(rows, dtype=float)
    return Curve(a[:, 0], a[:, 1], source=str(path))


def _check_keys(where: str, table: dict, allowed: set[str]) -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise CalibrationError(f"{where}: unknown key {extra[0]!r} (allowed: "
                               f"{', '.join(sorted(allowed))})")


def _number(where: str, table: dict, key: str, default: Any = None) -> Any:
    v = table.get(key, default)
    if v is None:
        raise CalibrationError(f"{where}: {key} is required")
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise CalibrationError(f"{where}: {key} must be a number (got {v!r})")
    return v


def _numbers(where: str, table: dict, key: str) -> tuple[float, ...]:
    v = table.get(key)
    if v is None:
        return ()
    vals = v if isinstance(v, list) else [v]
    for x in vals:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise CalibrationError(f"{where}: {key} must be a number or a list of numbers "
                                   f"(got {v!r})")
    return tuple(float(x) for x in vals)


def _protocol(where: str, table: dict | None) -> Protocol:
    table = table or {}
    if not isinstance(table, dict):
        raise CalibrationError(f"{where}.protocol must be a table (got {table!r})")
    _check_keys(f"{where}.protocol", table, _PROTOCOL_KEYS)
    region = table.get("region", "auto")
    try:
        return Protocol(step_mm=table.get("step_mm", 5.0), stroke_mm=table.get("stroke_mm", 30.0),
                        trials=table.get("trials", 5), region=region)
    except ValueError as exc:
        raise CalibrationError(f"{where}: {exc}") from None


def _curves(where: str, table: dict, base: Path) -> tuple[Curve, ...]:
    files = table.get("curves", [])
    if isinstance(files, str):
        files = [files]
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise CalibrationError(f"{where}: curves must be a list of CSV paths (got {files!r})")
    return tuple(read_curve(base / f) for f in files)


def read_samples(path: str | Path
                 ) -> tuple[list[CouponTest], list[CylinderTest], list[RobotTest], dict]:
    """Parse a samples file: its coupons, its cylinders, its robots and its [fit] options."""
    path = Path(path)
    data = _read_toml(path, "samples file", str(path), CalibrationError)
    _check_keys(str(path), data, _TOP_KEYS)
    base = path.parent
    head = data.get("samples", {})
    default_resin = head.get("resin", DEFAULT_RESIN)
    coupons = []
    for i, c in enumerate(data.get("coupon", [])):
        where = f"coupon {i + 1}"
        _check_keys(where, c, _COUPON_KEYS)
        name = str(c.get("name", f"coupon-{i + 1}"))
        where = f"coupon {name!r}"
        resin = c.get("resin", default_resin)
        if resin not in RESINS:
            raise CalibrationError(f"{where}: resin must be one of {', '.join(sorted(RESINS))} "
                                   f"(got {resin!r})")
        try:
            coupon = Coupon(d_mm=float(_number(where, c, "d_mm")),
                            radius_mm=float(_number(where, c, "radius_mm", 5.0)),
                            alpha_deg=float(_number(where, c, "alpha_deg", 15.0)),
                            layers=_number(where, c, "layers", 10))
            coupon.geometry()
        except ValueError as exc:
            raise CalibrationError(f"{where}: {exc}") from None
        coupons.append(CouponTest(
            name=name, coupon=coupon, resin=resin, protocol=_protocol(where, c.get("protocol")),
            curves=_curves(where, c, base), stiffness_N_per_m=_numbers(where, c,
                                                                       "stiffness_N_per_m"),
            calipered_d_mm=_numbers(where, c, "calipered_d_mm")))
    cylinders = []
    for i, c in enumerate(data.get("cylinder", [])):
        _check_keys(f"cylinder {i + 1}", c, _CYLINDER_KEYS)
        name = str(c.get("name", f"cylinder-{i + 1}"))
        where = f"cylinder {name!r}"
        sil = c.get("silicone", head.get("silicone", DEFAULT_SILICONE))
        if sil not in SILICONES:
            raise CalibrationError(f"{where}: silicone must be one of "
                                   f"{', '.join(sorted(SILICONES))} (got {sil!r})")
        cylinders.append(CylinderTest(name=name, silicone=sil,
                                      area_mm2=float(_number(where, c, "area_mm2")),
                                      length_mm=float(_number(where, c, "length_mm")),
                                      curves=_curves(where, c, base)))
    robots = [_robot(i, r, head.get("resin", DEFAULT_RESIN))
              for i, r in enumerate(data.get("robot", []))]
    if not coupons and not cylinders and not robots:
        raise CalibrationError(f"{path}: no [[coupon]], [[cylinder]] or [[robot]] tests to fit")
    fit = data.get("fit", {})
    _check_keys(f"{path} [fit]", fit, {"diameter_offset", "allow_wide_band"})
    if not isinstance(fit.get("allow_wide_band", False), bool):
        raise CalibrationError(f"{path} [fit]: allow_wide_band must be true or false (got "
                               f"{fit['allow_wide_band']!r})")
    return coupons, cylinders, robots, fit


def _robot(i: int, r: dict, default_resin: str) -> RobotTest:
    """One [[robot]] table: a cast symmetric robot's diameter or blocked force at pressures."""
    _check_keys(f"robot {i + 1}", r, _ROBOT_KEYS)
    name = str(r.get("name", f"robot-{i + 1}"))
    where = f"robot {name!r}"
    resin = r.get("resin", default_resin)
    if resin not in RESINS:
        raise CalibrationError(f"{where}: resin must be one of {', '.join(sorted(RESINS))} "
                               f"(got {resin!r})")
    d = float(_number(where, r, "d_mm"))
    body = {k: float(_number(where, r, k)) for k in ("Ris_mm", "tis_mm", "alpha_deg", "L_mm",
                                                       "ri_mm", "ro_mm", "cap_mm") if k in r}
    try:
        act = Actuator(d1_mm=d, d2_mm=d, **body)
    except ValueError as exc:
        raise CalibrationError(f"{where}: {exc}") from None
    return RobotTest(name=name, kind=str(r.get("kind", "")), actuator=act, resin=resin,
                     pressures_kPa=_numbers(where, r, "pressures_kPa"),
                     values=_numbers(where, r, "values"))


# ---------------------------------------------------------------------------------------------
# the calibration file


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            raise ValueError(f"cannot write {v!r} to TOML")
        return repr(float(v))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _table(lines: list[str], header: str, values: dict[str, Any]) -> None:
    lines.append(f"\n{header}")
    for k, v in values.items():
        if v is not None:
            lines.append(f"{k} = {_toml_value(v)}")


def resin_fit_fields(resin: ResinFit) -> dict[str, Any]:
    """The resin fit's numbers, in the order the calibration file and `--json` both list them."""
    return {
        "resin": resin.resin, "predictor": resin.predictor,
        "E_nominal_MPa": resin.E_nominal_Pa / 1e6, "scale": resin.scale,
        "E_effective_MPa": resin.E_effective_Pa / 1e6,
        "diameter_offset_mm": resin.diameter_offset_mm,
        "diameter_offset_fitted": resin.offset_fitted,
        "diameter_offset_std_mm": resin.offset_std_mm, "band": resin.band,
        "d_range_mm": list(resin.d_range_mm), "diameters_mm": list(resin.diameters_mm)}


def silicone_fit_fields(silicone: SiliconeFit) -> dict[str, Any]:
    """The silicone fit's numbers, in the order the calibration file and `--json` both list them."""
    return {
        "silicone": silicone.silicone, "C1_nominal_kPa": silicone.C1_nominal_Pa / 1e3,
        "C1_kPa": silicone.C1_Pa / 1e3, "r_squared": silicone.r_squared,
        "band": silicone.band}


def tensile_fit_fields(tensile: TensileFit) -> dict[str, Any]:
    """The tensile fit's numbers, in the order the calibration file and `--json` list them."""
    return {"resin": tensile.resin, "fitted": tensile.fitted,
            "E_flexural_MPa": tensile.E_flexural_Pa / 1e6, "scale": tensile.scale,
            "E_tensile_MPa": tensile.E_tensile_Pa / 1e6, "band": tensile.band}


def calibration_toml(samples_path: Path, resin: ResinFit | None, silicone: SiliconeFit | None,
                     command: str, date: str | None = None,
                     tensile: TensileFit | None = None) -> str:
    """The calibration file's text (TOML; `None` entries are left out)."""
    date = date or dt.datetime.now(dt.UTC).replace(microsecond=0).isoformat()
    digest = hashlib.sha256(samples_path.read_bytes()).hexdigest()
    names = [c.name for c in (resin.coupons if resin else ())] + \
        [c.name for c in (silicone.cylinders if silicone else ())] + \
        [r.name for r in (tensile.robots if tensile else ())]
    lines = [f"# written by: {command}", "# every number below was fitted from the samples file;"
             " docs/calibration.md says how"]
    _table(lines, "[calibration]", {
        "format": CALIBRATION_FORMAT, "date": date, "samples_file": str(samples_path),
        "samples_sha256": digest, "samples": names})
    if resin is not None:
        _table(lines, "[resin]", {**resin_fit_fields(resin), "warnings": list(resin.warnings)})
        for coupon in resin.coupons:
            _table(lines, "[[resin.coupon]]", dataclasses.asdict(coupon))
    if silicone is not None:
        _table(lines, "[silicone]", {**silicone_fit_fields(silicone),
                                     "warnings": list(silicone.warnings)})
        for cylinder in silicone.cylinders:
            _table(lines, "[[silicone.cylinder]]", dataclasses.asdict(cylinder))
    if tensile is not None:
        _table(lines, "[tensile]", {**tensile_fit_fields(tensile),
                                    "warnings": list(tensile.warnings)})
        for robot in tensile.robots:
            _table(lines, "[[tensile.robot]]", dataclasses.asdict(robot))
    return "\n".join(lines) + "\n"


def read_calibration(path: str | Path) -> Calibration:
    """Read a calibration file written by `dasper calibrate` (ValueError naming what is wrong)."""
    path = Path(path)
    data = _read_toml(path, "calibration file", f"calibration file {path}", ValueError)
    return _calibration(data, str(path))


def read_calibration_text(text: str, source: str) -> Calibration:
    """A calibration from its TOML text (a packaged one), `source` naming it in reports."""
    return _calibration(tomllib.loads(text), source)


def _calibration(data: dict[str, Any], path: str) -> Calibration:
    head = data.get("calibration")
    if not isinstance(head, dict) or head.get("format") != CALIBRATION_FORMAT:
        raise ValueError(f"calibration file {path}: [calibration] format must be "
                         f"{CALIBRATION_FORMAT} (got {head.get('format') if head else None!r}); "
                         "write it with dasper calibrate")
    resin = data.get("resin", {})
    sil = data.get("silicone", {})
    tens = data.get("tensile", {})
    try:
        return Calibration(
            source=str(path), date=str(head.get("date", "")),
            samples=str(head.get("samples_file", "")),
            sample_names=tuple(str(s) for s in head.get("samples", [])),
            predictor=str(resin.get("predictor", "")),
            resin=resin.get("resin"), resin_scale=resin.get("scale"),
            E_nominal_Pa=resin["E_nominal_MPa"] * 1e6 if "E_nominal_MPa" in resin else None,
            diameter_offset_mm=float(resin.get("diameter_offset_mm", 0.0)),
            resin_band=resin.get("band"),
            d_range_mm=tuple(resin["d_range_mm"]) if "d_range_mm" in resin else None,
            silicone=sil.get("silicone"),
            C1_Pa=sil["C1_kPa"] * 1e3 if "C1_kPa" in sil else None,
            silicone_band=sil.get("band"),
            tensile_scale=tens.get("scale"), tensile_band=tens.get("band"),
            tensile_fitted=bool(tens.get("fitted", False)), tensile_resin=tens.get("resin"),
            warnings=tuple(resin.get("warnings", [])) + tuple(sil.get("warnings", []))
            + tuple(tens.get("warnings", [])))
    except (TypeError, KeyError, ValueError) as exc:
        raise ValueError(f"calibration file {path}: {exc}") from None


def fit_dict(resin: ResinFit | None, silicone: SiliconeFit | None,
             tensile: TensileFit | None = None) -> dict[str, Any]:
    """`dasper calibrate --json`'s fits (and `dasper.calibrate`'s): the numbers per
    material, each sample's, and the warnings."""
    out: dict[str, Any] = {}
    if resin is not None:
        out["resin"] = {**resin_fit_fields(resin),
                        "coupons": [dataclasses.asdict(c) for c in resin.coupons],
                        "warnings": list(resin.warnings)}
    if silicone is not None:
        out["silicone"] = {**silicone_fit_fields(silicone),
                           "cylinders": [dataclasses.asdict(c) for c in silicone.cylinders],
                           "warnings": list(silicone.warnings)}
    if tensile is not None:
        out["tensile"] = {**tensile_fit_fields(tensile),
                          "robots": [dataclasses.asdict(r) for r in tensile.robots],
                          "warnings": list(tensile.warnings)}
    return out


def fit_tensile_samples(robots: list[RobotTest], resin: ResinFit | None,
                        coupon_resin: str | None = None) -> TensileFit | None:
    """The tensile scale of a samples file: fitted to its robots on the flexural modulus its
    coupons gave (the data sheet's, said so, without coupons); scale 1, said so, when it has
    coupons and no robot; None when it has neither."""
    from dasper.model.stiffness import resolve_material
    from dasper.model.tensile import fit_tensile, flexural_default

    key = resin.resin if resin is not None else (
        robots[0].resin if robots else coupon_resin or DEFAULT_RESIN)
    material = resolve_material(key)
    source = ""
    if resin is not None:
        material = dataclasses.replace(material, E_Pa=resin.E_effective_Pa)
    elif robots:
        source = (f"flexural modulus: {key}'s data sheet ({material.E_Pa / 1e6:g} MPa): no "
                  "coupon in the samples file to fit it")
    if robots:
        return fit_tensile(robots, material, key, source)
    return flexural_default(material, key) if resin is not None else None
