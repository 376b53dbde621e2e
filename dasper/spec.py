"""The design spec: a TOML file naming the design, its target, geometry, materials, printer,
tolerance and parts. One schema (`SCHEMA`) drives the reader, the defaults and docs/spec.md.

Every error names the key's path: "[actuator].ro_mm must exceed ri_mm (got 4 <= 4.5)".
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from model.actuation import DEFAULT_LATTICE_LAW, LATTICE_LAWS
from model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    DEFAULT_TOLERANCE_MM,
    MAX_PRESSURE_KPA,
    PAPER,
    RESINS,
    SILICONES,
)
from model.fidelity import DEFAULT_FIDELITY, FIDELITIES


class SpecError(ValueError):
    """A spec value that breaks a rule; the message starts with the key's path."""


@dataclass(frozen=True)
class Key:
    """One spec key: its type, default, unit, rule and meaning."""

    kind: str  # "float", "int", "str", "bool", "floats" (list), "strs" (list)
    default: Any
    unit: str
    doc: str
    low: float | None = None  # inclusive unless low_open
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None  # for lists of fixed length


DEFAULT_PRESSURES_KPA = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0]

SCHEMA: dict[str, dict[str, Key]] = {
    "": {
        "name": Key("str", "das-per-a", "-",
                    "Design name: the output folder outputs/<name>/. Letters, digits, . _ -"),
    },
    "target": {
        "d1_mm": Key("float", None, "mm", "Explicit strand diameter of side 1 (x > 0).",
                     low=0, low_open=True),
        "d2_mm": Key("float", None, "mm", "Explicit strand diameter of side 2 (x < 0); default "
                     "d1_mm when d1_mm is given.", low=0, low_open=True),
        "stiffness_N_per_m": Key("float", None, "N/m", "Target axial stiffness of the whole "
                                 "symmetric lattice: solves d1 = d2.", low=0, low_open=True),
        "half_stiffness_N_per_m": Key("floats", None, "N/m", "Target stiffness of side 1 and "
                                      "side 2: solves d1 and d2.", low=0, low_open=True,
                                      length=2),
        "pressure_kPa": Key("float", None, "kPa", "Pressure (gauge) at which a bending target "
                            "holds.", low=0, low_open=True, high=MAX_PRESSURE_KPA.value),
        "bend_angle_deg": Key("float", None, "deg", "Bending target: bend angle toward the "
                              "stiffer side.", low=0),
        "bend_radius_mm": Key("float", None, "mm", "Bending target: centreline bend radius.",
                              low=0, low_open=True),
        "elongation_mm": Key("float", None, "mm", "With bend_angle_deg: centreline elongation "
                             "too (solves both diameters)."),
        "tip_mm": Key("floats", None, "mm", "Bending target: tip position [lateral, axial] "
                      "(solves both diameters).", length=2),
        "fixed_side": Key("int", 2, "-", "For a single bend target: the side whose diameter "
                          "stays fixed (1 or 2).", low=1, high=2),
        "fixed_d_mm": Key("float", PAPER.d2_mm, "mm", "For a single bend target: the fixed "
                          "side's diameter.", low=0, low_open=True),
    },
    "actuator": {
        "Ris_mm": Key("float", PAPER.Ris_mm, "mm", "Radius of the internal structure (lattice).",
                      low=0, low_open=True),
        "tis_mm": Key("float", PAPER.tis_mm, "mm", "Thickness of the silicone tube the lattice "
                      "displaces (paper assumption 5).", low=0, low_open=True),
        "alpha_deg": Key("float", PAPER.alpha_deg, "deg", "Requested strand angle; the lattice "
                         "uses the nearest angle that spans L_mm with whole layers.",
                         low=0, high=90, low_open=True, high_open=True),
        "L_mm": Key("float", PAPER.L_mm, "mm", "Body (and lattice) length.", low=0,
                    low_open=True),
        "ri_mm": Key("float", PAPER.ri_mm, "mm", "Air cavity radius.", low=0, low_open=True),
        "ro_mm": Key("float", PAPER.ro_mm, "mm", "Outer radius of the body.", low=0,
                     low_open=True),
        "cap_mm": Key("float", PAPER.cap_mm, "mm", "Distal cap thickness (silicone beyond the "
                      "cavity).", low=0, low_open=True),
    },
    "lattice": {
        "radius_mm": Key("float", None, "mm", "Lattice-only designs: lattice radius (default "
                         "[actuator].Ris_mm).", low=0, low_open=True),
        "alpha_deg": Key("float", None, "deg", "Lattice-only designs: strand angle, used as "
                         "given when layers is given.", low=0, high=90, low_open=True,
                         high_open=True),
        "layers": Key("int", None, "-", "Lattice-only designs: n, segments in series; when "
                      "given the lattice is not fitted to [actuator].L_mm.", low=1, high=1000),
        "end_rings": Key("bool", True, "-", "End rings that seat the lattice and let it stand."),
    },
    "materials": {
        "resin": Key("str", DEFAULT_RESIN, "-", "Lattice resin.", choices=tuple(sorted(RESINS))),
        "resin_E_MPa": Key("float", None, "MPa", "Override the resin's Young's modulus.",
                           low=0, low_open=True),
        "resin_poisson": Key("float", None, "-", "Override the resin's Poisson ratio.", low=0,
                             high=0.4999),
        "silicone": Key("str", DEFAULT_SILICONE, "-", "Body silicone.",
                        choices=tuple(sorted(SILICONES))),
        "silicone_C1_kPa": Key("float", None, "kPa", "Override the neo-Hookean C1.", low=0,
                               low_open=True),
    },
    "printer": {
        "name": Key("str", "form3", "-", "Printer whose limits the checks use.",
                    choices=("form3",)),
        "tolerance_mm": Key("float", DEFAULT_TOLERANCE_MM, "mm", "Chordal tessellation "
                            "tolerance (default: the Form 3's 25 um XY resolution).",
                            low=0.005, high=0.5),
    },
    "simulation": {
        "pressures_kPa": Key("floats", DEFAULT_PRESSURES_KPA, "kPa", "Pressures of the "
                             "actuation table and plot (at most the model's stated limit).",
                             low=0, high=MAX_PRESSURE_KPA.value),
        "fidelity": Key("str", DEFAULT_FIDELITY, "-", "Stiffness method: the closed form, the "
                        "closed form with rigid joint cores, the frame model, or the solid FE "
                        "(needs the fem extra; minutes).",
                        choices=FIDELITIES),
        "lattice_law": Key("str", DEFAULT_LATTICE_LAW, "-", "Half-lattice force law of the "
                           "actuation: the nonlinear frame's reduced law, or the paper's "
                           "linear spring.", choices=LATTICE_LAWS),
    },
    "output": {
        "parts": Key("strs", ["lattice", "mold"], "-", "Parts to make: lattice, mold.",
                     choices=("lattice", "mold")),
    },
}

NAME_RULE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


def _show(key: str) -> str:
    """A key as typed when it is a plain name, else quoted (a key may hold any character)."""
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else repr(key)


def _path(section: str, key: str) -> str:
    return f"[{_show(section)}].{_show(key)}" if section else _show(key)


def _number(value: Any, path: str, key: Key, integer: bool) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        kind = "an integer" if integer else "a number"
        raise SpecError(f"{path} must be {kind} (got {value!r})")
    if integer and not isinstance(value, int):
        raise SpecError(f"{path} must be an integer (got {value!r})")
    if not math.isfinite(value):
        raise SpecError(f"{path} must be finite (got {value!r})")
    if key.low is not None:
        if key.low_open and not value > key.low:
            raise SpecError(f"{path} must be > {key.low:g} (got {value:g})")
        if not key.low_open and not value >= key.low:
            raise SpecError(f"{path} must be >= {key.low:g} (got {value:g})")
    if key.high is not None:
        if key.high_open and not value < key.high:
            raise SpecError(f"{path} must be < {key.high:g} (got {value:g})")
        if not key.high_open and not value <= key.high:
            raise SpecError(f"{path} must be <= {key.high:g} (got {value:g})")
    return int(value) if integer else float(value)


def _check_value(value: Any, path: str, key: Key) -> Any:
    if key.kind == "float":
        return _number(value, path, key, integer=False)
    if key.kind == "int":
        return _number(value, path, key, integer=True)
    if key.kind == "bool":
        if not isinstance(value, bool):
            raise SpecError(f"{path} must be true or false (got {value!r})")
        return value
    if key.kind == "str":
        if not isinstance(value, str):
            raise SpecError(f"{path} must be a string (got {value!r})")
        if key.choices and value not in key.choices:
            raise SpecError(f"{path} must be one of {', '.join(key.choices)} (got {value!r})")
        return value
    if key.kind in ("floats", "strs"):
        if not isinstance(value, list):
            raise SpecError(f"{path} must be a list (got {value!r})")
        if key.length is not None and len(value) != key.length:
            raise SpecError(f"{path} must have {key.length} entries (got {len(value)})")
        if not value:
            raise SpecError(f"{path} must not be empty")
        if len(value) > 1000:
            raise SpecError(f"{path} must have at most 1000 entries (got {len(value)})")
        if key.kind == "floats":
            item = Key("float", None, key.unit, key.doc, key.low, key.high, key.low_open)
        else:
            item = Key("str", None, key.unit, key.doc, choices=key.choices)
        out = [_check_value(v, f"{path}[{i}]", item) for i, v in enumerate(value)]
        if key.kind == "strs" and len(set(out)) != len(out):
            raise SpecError(f"{path} must not repeat entries (got {value!r})")
        return out
    raise AssertionError(key.kind)  # a schema bug, not user input


@dataclass(frozen=True)
class Spec:
    """A validated spec: every key present, defaults filled in, `given` the keys the user set."""

    values: dict[str, dict[str, Any]]
    given: frozenset[str] = field(default_factory=frozenset)
    source: str = "built-in default (DAS-PER A)"

    def get(self, section: str, key: str) -> Any:
        return self.values[section][key]

    @property
    def name(self) -> str:
        return self.values[""]["name"]

    def is_given(self, section: str, key: str) -> bool:
        return _path(section, key) in self.given


def parse(data: Any, source: str = "<spec>") -> Spec:
    """Validate a spec mapping (as tomllib returns it) against SCHEMA and fill the defaults."""
    if not isinstance(data, dict):
        raise SpecError(f"spec must be a TOML table (got {type(data).__name__})")
    values: dict[str, dict[str, Any]] = {s: {} for s in SCHEMA}
    given: set[str] = set()
    for top_key, top_value in data.items():
        if top_key in SCHEMA[""]:
            values[""][top_key] = _check_value(top_value, top_key, SCHEMA[""][top_key])
            given.add(top_key)
            continue
        if top_key not in SCHEMA or top_key == "":
            raise SpecError(f"unknown key {_show(top_key)!r}; known: "
                            f"{', '.join(['name'] + [f'[{s}]' for s in SCHEMA if s])}")
        if not isinstance(top_value, dict):
            raise SpecError(f"[{_show(top_key)}] must be a table (got {top_value!r})")
        for key, value in top_value.items():
            if key not in SCHEMA[top_key]:
                raise SpecError(f"unknown key {_path(top_key, key)}; known in [{top_key}]: "
                                f"{', '.join(SCHEMA[top_key])}")
            path = _path(top_key, key)
            values[top_key][key] = _check_value(value, path, SCHEMA[top_key][key])
            given.add(path)
    for section, keys in SCHEMA.items():
        for key, spec_key in keys.items():
            values[section].setdefault(key, spec_key.default)
    if not NAME_RULE.match(values[""]["name"]):
        raise SpecError(f"name must be 1-64 letters, digits, '.', '_' or '-' starting with a "
                        f"letter or digit (got {values['']['name']!r})")
    spec = Spec(values, frozenset(given), source)
    target_kind(spec)  # the target's keys must make one target
    return spec


def target_kind(spec: Spec) -> str:
    """Which target the spec gives: 'diameters', 'stiffness', 'half-stiffness' or 'bending'."""
    t = spec.values["target"]
    given = {k for k in t if spec.is_given("target", k)}
    kinds = []
    if {"d1_mm", "d2_mm"} & given:
        kinds.append("diameters")
    if "stiffness_N_per_m" in given:
        kinds.append("stiffness")
    if "half_stiffness_N_per_m" in given:
        kinds.append("half-stiffness")
    bending = {"bend_angle_deg", "bend_radius_mm", "tip_mm", "elongation_mm"} & given
    if bending or "pressure_kPa" in given:
        kinds.append("bending")
    if len(kinds) > 1:
        raise SpecError(f"[target] must give one target, not {' and '.join(kinds)}")
    if not kinds:
        return "diameters"  # the built-in DAS-PER A
    kind = kinds[0]
    if kind == "diameters" and "d1_mm" not in given:
        raise SpecError("[target].d2_mm needs [target].d1_mm")
    if kind == "bending":
        if "pressure_kPa" not in given:
            raise SpecError("[target] bending targets need [target].pressure_kPa")
        shapes = {"bend_angle_deg", "bend_radius_mm", "tip_mm"} & given
        if len(shapes) != 1:
            raise SpecError("[target] needs exactly one of bend_angle_deg, bend_radius_mm, "
                            f"tip_mm at pressure_kPa (got {', '.join(sorted(shapes)) or 'none'})")
        if "elongation_mm" in given and "bend_angle_deg" not in given:
            raise SpecError("[target].elongation_mm goes with [target].bend_angle_deg")
    return kind


def read(path: str | Path) -> Spec:
    """Read and validate a spec file; unreadable or malformed files raise SpecError."""
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise SpecError(f"spec file not found: {p}") from None
    except IsADirectoryError:
        raise SpecError(f"spec file is a directory: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"spec file {p} is unreadable: {' '.join(str(exc).split())}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"spec file {p} is not valid TOML: {exc}") from None
    return parse(data, source=str(p))


def with_overrides(spec: Spec, overrides: dict[str, Any]) -> Spec:
    """Apply CLI overrides given as {"[section].key" or "section.key": value}; re-validate."""
    data: dict[str, Any] = {}
    for section, keys in spec.values.items():
        for key, value in keys.items():
            if spec.is_given(section, key):
                if section:
                    data.setdefault(section, {})[key] = value
                else:
                    data[key] = value
    for dotted, value in overrides.items():
        section, _, key = dotted.strip("[").replace("].", ".").rpartition(".")
        if section:
            if section not in SCHEMA:
                raise SpecError(f"unknown key [{section}].{key}")
            if section == "target" and key in ("d1_mm", "d2_mm", "stiffness_N_per_m",
                                                "half_stiffness_N_per_m", "pressure_kPa"):
                # a new target replaces the spec's target
                data.pop("target", None)
            data.setdefault(section, {})[key] = value
        else:
            data[key] = value
    return parse(data, source=spec.source + " + command-line overrides")


def parse_assignment(text: str) -> tuple[str, Any]:
    """`section.key=VALUE` from --set, VALUE read as a TOML value (bare words as strings)."""
    if "=" not in text:
        raise SpecError(f"--set must be section.key=VALUE (got {text!r})")
    dotted, _, raw = text.partition("=")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return dotted.strip(), value


def markdown() -> str:
    """docs/spec.md, generated from SCHEMA so the reference cannot drift from the reader."""
    lines = [
        "# The design spec (TOML)",
        "",
        "`dasper design SPEC.toml` reads a TOML file (Python's tomllib). Every key is optional; ",
        "a missing key takes the default below (the paper's DAS-PER A). Unknown keys, wrong "
        "types and",
        "out-of-range values are refused with the key's path and exit code 2, e.g.",
        "`[actuator].ro_mm must exceed ri_mm (got 4 <= 4.5)`.",
        "Flags override the spec: `--d1`, `--d2`, `--tolerance-mm`, `--fidelity`, `--name`, and",
        "`--set section.key=VALUE` for any key (VALUE in TOML syntax, e.g. "
        "`--set actuator.L_mm=60`).",
        "",
        "The target is one of: explicit diameters (`d1_mm`, `d2_mm`); a symmetric stiffness",
        "(`stiffness_N_per_m`); two half stiffnesses (`half_stiffness_N_per_m`); or a bending",
        "target at `pressure_kPa` (exactly one of `bend_angle_deg`, `bend_radius_mm`, `tip_mm`;",
        "`elongation_mm` may join `bend_angle_deg`). With no target the design is DAS-PER A",
        "(d1 1.5 mm, d2 2.0 mm).",
        "",
        "Generated by `python -m dasper.spec` from the schema in `dasper/spec.py`.",
        "",
    ]
    for section, keys in SCHEMA.items():
        lines.append(f"## {'[' + section + ']' if section else 'top level'}")
        lines.append("")
        lines.append("| key | type | unit | default | rule | meaning |")
        lines.append("|---|---|---|---|---|---|")
        for name, key in keys.items():
            rule = []
            if key.low is not None:
                rule.append(f"{'>' if key.low_open else '>='} {key.low:g}")
            if key.high is not None:
                rule.append(f"{'<' if key.high_open else '<='} {key.high:g}")
            if key.choices:
                rule.append("one of " + ", ".join(f"`{c}`" for c in key.choices))
            if key.length:
                rule.append(f"{key.length} entries")
            if name == "name":
                rule.append("letters, digits, . _ -; at most 64")
            default = "(none)" if key.default is None else f"`{key.default!r}`".replace(
                "'", '"')
            lines.append(f"| `{name}` | {key.kind} | {key.unit} | {default} | "
                         f"{'; '.join(rule) or '-'} | {key.doc} |")
        lines.append("")
    lines += [
        "Cross-key rules (checked after the table rules): `[actuator]` ro_mm > ri_mm; "
        "Ris_mm +- tis_mm/2 inside ri_mm..ro_mm;",
        "cap_mm < L_mm; L_mm holds at least one layer; the lattice fits the actuator and the "
        "printer (cad/ and molds/ checks);",
        "a target must be reachable with printable diameters (0.6..2.4 mm).",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    sys.stdout.write(markdown())
