"""Profile targets as the spec and the CLI give them: the spec's `[target] profile`,
`[[target.zones]]` or `centreline_mm` keys (or `--profile`) read into a typed ProfileTarget,
with errors that name the key.

It imports only the model: dasper/spec.py imports it (lazily) to check a profile target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from dasper.model.constants import MAX_PRESSURE_KPA, PAPER
from dasper.model.profile_fit import ProfilePoint
from dasper.model.profile_forward import TOLERANCE_DEG, TOLERANCE_MM
from dasper.model.zones import Zone, zones_from_centreline

#: the [target] keys that make a profile target, and the keys a profile target may also use
PROFILE_KEYS = ("profile", "zones", "centreline_mm")
PROFILE_OPTIONS = ("zone_lengths_mm", "profile_tolerance_deg", "profile_tolerance_mm")
#: the other [target] keys a profile target reads: its working pressure (zones), the stiffer
#: side (over pressure) and the base diameter (zones)
TARGET_KEYS = ("pressure_kPa", "fixed_side", "fixed_d_mm")
ZONE_KEYS = ("length_mm", "bend_angle_deg", "curvature_per_mm", "elongation_mm", "name")
POINT_KEYS = ("pressure_kPa", "bend_angle_deg", "elongation_mm", "tip_mm", "weight")


@dataclass(frozen=True)
class ProfileTarget:
    """A parsed profile target. kind "pressure": `points`; kind "zones": `zones` at
    `pressure_kPa` (from `centreline_mm` when `centreline` is set)."""

    kind: str
    points: tuple[ProfilePoint, ...] = ()
    zones: tuple[Zone, ...] = ()
    pressure_kPa: float | None = None
    centreline: tuple[tuple[float, float], ...] | None = None
    stiffer_side: int = 2
    base_diameter_mm: float = PAPER.d2_mm
    tolerance_deg: float = TOLERANCE_DEG
    tolerance_mm: float = TOLERANCE_MM

    @property
    def length_mm(self) -> float | None:
        return float(sum(z.length_mm for z in self.zones)) if self.zones else None


def profile_kind(target: dict[str, Any]) -> str | None:
    """"pressure", "zones" or None (not a profile target) from a raw [target] table."""
    if "profile" in target:
        return "pressure"
    if "zones" in target or "centreline_mm" in target:
        return "zones"
    return None


def _number(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{where} must be a finite number (got {v!r})")
    return float(v)


def _point(where: str, row: Any) -> ProfilePoint:
    if isinstance(row, dict):
        bad = sorted(set(row) - set(POINT_KEYS))
        if bad:
            raise ValueError(f"{where}: unknown key {bad[0]!r} (known: {', '.join(POINT_KEYS)})")
        if "pressure_kPa" not in row:
            raise ValueError(f"{where}: pressure_kPa is required")
        kw: dict[str, Any] = {}
        for k in POINT_KEYS:
            if k in row:
                kw[k] = (tuple(_number(f"{where}.{k}", x) for x in row[k]) if k == "tip_mm"
                         else _number(f"{where}.{k}", row[k]))
        if "tip_mm" in kw and len(kw["tip_mm"]) != 2:
            raise ValueError(f"{where}.tip_mm must be [lateral, axial] (got {row['tip_mm']!r})")
    elif isinstance(row, (list, tuple)) and len(row) in (2, 3):
        vals = [_number(f"{where}[{i}]", x) for i, x in enumerate(row)]
        kw = {"pressure_kPa": vals[0], "bend_angle_deg": vals[1]}
        if len(vals) == 3:
            kw["elongation_mm"] = vals[2]
    else:
        raise ValueError(f"{where} must be [pressure_kPa, bend_angle_deg] or "
                         f"[pressure_kPa, bend_angle_deg, elongation_mm] or a table "
                         f"(got {row!r})")
    try:
        return ProfilePoint(**kw)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _zone(where: str, row: Any, index: int) -> Zone:
    if not isinstance(row, dict):
        raise ValueError(f"{where} must be a table with length_mm and bend_angle_deg or "
                         f"curvature_per_mm (got {row!r})")
    bad = sorted(set(row) - set(ZONE_KEYS))
    if bad:
        raise ValueError(f"{where}: unknown key {bad[0]!r} (known: {', '.join(ZONE_KEYS)})")
    if "length_mm" not in row:
        raise ValueError(f"{where}: length_mm is required")
    kw: dict[str, Any] = {k: _number(f"{where}.{k}", row[k]) for k in ZONE_KEYS
                          if k in row and k != "name"}
    name = row.get("name", f"zone {index + 1}")
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"{where}.name must be a non-empty string (got {name!r})")
    try:
        return Zone(name=name, **kw)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def parse_profile_target(target: dict[str, Any], where: str = "[target]") -> ProfileTarget:
    """Read a profile target from a raw [target] table; ValueError naming the key."""
    kind = profile_kind(target)
    if kind is None:
        raise ValueError(f"{where} has none of {', '.join(PROFILE_KEYS)}")
    given = [k for k in PROFILE_KEYS if k in target]
    if len(given) != 1:
        raise ValueError(f"{where}: give one of {', '.join(PROFILE_KEYS)} (got "
                         f"{', '.join(given)})")
    clash = [k for k in ("bend_angle_deg", "bend_radius_mm", "elongation_mm", "tip_mm",
                         "d1_mm", "d2_mm", "stiffness_N_per_m", "half_stiffness_N_per_m")
             if target.get(k) is not None]
    if clash:
        raise ValueError(f"{where}.{clash[0]} cannot be combined with {given[0]} (a profile "
                         "target sets the bend itself)")
    common: dict[str, Any] = {}
    for key, name in (("profile_tolerance_deg", "tolerance_deg"),
                      ("profile_tolerance_mm", "tolerance_mm")):
        if target.get(key) is not None:
            v = _number(f"{where}.{key}", target[key])
            if not v > 0:
                raise ValueError(f"{where}.{key} must be > 0 (got {v:g})")
            common[name] = v
    side = target.get("fixed_side", 2)
    if side not in (1, 2) or isinstance(side, bool):
        raise ValueError(f"{where}.fixed_side must be 1 or 2 (got {side!r})")
    base = target.get("fixed_d_mm")
    base = PAPER.d2_mm if base is None else _number(f"{where}.fixed_d_mm", base)
    common.update(stiffer_side=int(side), base_diameter_mm=base)
    if kind == "pressure":
        rows = target["profile"]
        if not isinstance(rows, list) or not rows:
            raise ValueError(f"{where}.profile must be a non-empty list of points "
                             f"(got {rows!r})")
        if target.get("pressure_kPa") is not None:
            raise ValueError(f"{where}.pressure_kPa cannot be combined with profile (each "
                             "point has its pressure)")
        pts = tuple(_point(f"{where}.profile[{i}]", r) for i, r in enumerate(rows))
        if len({p.pressure_kPa for p in pts}) != len(pts):
            raise ValueError(f"{where}.profile: two points have the same pressure_kPa")
        return ProfileTarget("pressure", points=pts, **common)
    if target.get("pressure_kPa") is None:
        raise ValueError(f"{where}.pressure_kPa is required with {given[0]} (the working "
                         "pressure of the shape)")
    P = _number(f"{where}.pressure_kPa", target["pressure_kPa"])
    if not 0 < P <= MAX_PRESSURE_KPA.value:
        raise ValueError(f"{where}.pressure_kPa must be in (0, {MAX_PRESSURE_KPA.value:g}] "
                         f"kPa (got {P:g})")
    if "zones" in target:
        rows = target["zones"]
        if not isinstance(rows, list) or not rows:
            raise ValueError(f"{where}.zones must be a non-empty list of tables (got {rows!r})")
        zones = tuple(_zone(f"{where}.zones[{i}]", r, i) for i, r in enumerate(rows))
        return ProfileTarget("zones", zones=zones, pressure_kPa=P, **common)
    pts = target["centreline_mm"]
    lengths = target.get("zone_lengths_mm")
    if not isinstance(lengths, list) or not lengths:
        raise ValueError(f"{where}.zone_lengths_mm is required with centreline_mm: the "
                         "undeformed length of each zone, mm")
    lengths = [_number(f"{where}.zone_lengths_mm[{i}]", v) for i, v in enumerate(lengths)]
    if not isinstance(pts, list) or not all(isinstance(p, list) and len(p) == 2 for p in pts):
        raise ValueError(f"{where}.centreline_mm must be a list of [x, z] points (got {pts!r})")
    cl = tuple((_number(f"{where}.centreline_mm[{i}]", p[0]),
                _number(f"{where}.centreline_mm[{i}]", p[1])) for i, p in enumerate(pts))
    try:
        zones = tuple(zones_from_centreline(cl, lengths))
    except ValueError as exc:
        raise ValueError(f"{where}.centreline_mm: {exc}") from None
    return ProfileTarget("zones", zones=zones, pressure_kPa=P, centreline=cl, **common)


def parse_profile_option(text: str) -> tuple[ProfilePoint, ...]:
    """`--profile 20:5,80:40` (pressure kPa : bend deg [: elongation mm], comma separated)."""
    pts = []
    for i, item in enumerate(str(text).split(",")):
        parts = item.strip().split(":")
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            raise ValueError(f"--profile point {i + 1} {item.strip()!r} must be "
                             "pressure:angle[:elongation] numbers, e.g. 20:5,80:40") from None
        if len(vals) not in (2, 3):
            raise ValueError(f"--profile point {i + 1} {item.strip()!r} must be "
                             "pressure:angle[:elongation], e.g. 20:5,80:40")
        try:
            pts.append(ProfilePoint(vals[0], vals[1], vals[2] if len(vals) == 3 else None))
        except ValueError as exc:
            raise ValueError(f"--profile point {i + 1}: {exc}") from None
    if len({p.pressure_kPa for p in pts}) != len(pts):
        raise ValueError("--profile: two points have the same pressure")
    return tuple(pts)


def profile_target_of(spec: Any) -> ProfileTarget:
    """The spec's profile target (ValueError naming the key)."""
    raw = {k: v for k, v in spec.values["target"].items()
           if v is not None and (spec.is_given("target", k) or k in ("fixed_side",
                                                                   "fixed_d_mm"))}
    return parse_profile_target(raw)
