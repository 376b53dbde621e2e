"""The design spec: a TOML file naming the design, its target, geometry, materials, printer,
tolerance and parts. One schema (`SCHEMA`) drives the reader, the defaults and docs/spec.md.

Every error names the key's path: "[actuator].ro_mm must exceed ri_mm (got 4 <= 4.5)".
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dasper.errors import EnvError, InputError
from dasper.model.actuation import DEFAULT_LATTICE_LAW, LATTICE_LAWS
from dasper.model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    DEFAULT_TOLERANCE_MM,
    PAPER,
    PAPER_PRESSURES_KPA,
    RESINS,
    SILICONES,
)
from dasper.model.fidelity import DEFAULT_FIDELITY, FIDELITIES
from dasper.ranges import RANGES  # the table the schema's keys point into


class SpecError(InputError):
    """A spec value that breaks a rule; the message starts with the key's path (exit 2)."""



@dataclass(frozen=True)
class Key:
    """One spec key: its type, default, unit, rule and meaning."""

    kind: str  # "float", "int", "str", "bool", "floats" (list), "strs" (list), "raw" (a table)
    default: Any
    unit: str
    doc: str
    range: str | None = None  # the quantity's entry in RANGES (numbers, lists of numbers)
    choices: tuple[str, ...] | None = None
    length: int | None = None  # for lists of fixed length


#: The pressures of the actuation table and plot: the paper's 0..80 kPa test range in 10 kPa
#: steps. The one default list (spec, design, report).
DEFAULT_PRESSURES_KPA = PAPER_PRESSURES_KPA

#: bending profiles, each read whole by dasper.profile_spec (docs/model.md sec. 10)
PROFILE_KEYS: dict[str, Key] = {
    "profile": Key("raw", None, "kPa, deg", "Profile over pressure: [[pressure_kPa, "
                   "bend_angle_deg], ...] (a third entry: elongation_mm) or a list of tables "
                   "(pressure_kPa, bend_angle_deg, elongation_mm, tip_mm, weight); one design "
                   "fitted by least squares, fixed_side the stiffer."),
    "zones": Key("raw", None, "mm, deg", "Profile along the length at pressure_kPa: "
                 "[[target.zones]] tables from the base up (length_mm; bend_angle_deg or "
                 "curvature_per_mm, > 0 toward side 1; optional elongation_mm, name); "
                 "fixed_d_mm is the base diameter; the zones set [actuator].L_mm."),
    "centreline_mm": Key("raw", None, "mm", "Profile along the length: the target centreline "
                         "at pressure_kPa as [[x, z], ...] from the base, with "
                         "zone_lengths_mm."),
    "zone_lengths_mm": Key("floats", None, "mm", "With centreline_mm: each zone's undeformed "
                           "length, from the base.", range="length_mm"),
    "profile_tolerance_deg": Key("float", None, "deg", "Profiles: a bend within this of its "
                                 "target is met (default 1).", range="profile_tolerance_deg"),
    "profile_tolerance_mm": Key("float", None, "mm", "Profiles: an elongation or tip within "
                                "this of its target is met (default 1).",
                                range="profile_tolerance_mm"),
}

SCHEMA: dict[str, dict[str, Key]] = {
    "": {
        "name": Key("str", "das-per-a", "-",
                    "Design name: the output folder outputs/<name>/. Letters, digits, . _ -"),
    },
    "target": {
        "d1_mm": Key("float", None, "mm", "Strand diameter of side 1 (x > 0); when not given "
                     f"(and no other target is), DAS-PER A's {PAPER.d1_mm:g}.",
                     range="printable_d_mm"),
        "d2_mm": Key("float", None, "mm", "Strand diameter of side 2 (x < 0); when not given "
                     f"(and no other target is), DAS-PER A's {PAPER.d2_mm:g}.",
                     range="printable_d_mm"),
        "stiffness_N_per_m": Key("float", None, "N/m", "Target axial stiffness of the whole "
                                 "symmetric lattice: solves d1 = d2.", range="stiffness_N_per_m"),
        "half_stiffness_N_per_m": Key("floats", None, "N/m", "Target stiffness of side 1 and "
                                      "side 2: solves d1 and d2.", range="stiffness_N_per_m",
                                      length=2),
        "pressure_kPa": Key("float", None, "kPa", "Pressure (gauge) at which a bending target "
                            "holds.", range="target_pressure_kPa"),
        "bend_angle_deg": Key("float", None, "deg", "Bending target: bend angle toward the "
                              "stiffer side.", range="bend_angle_deg"),
        "bend_radius_mm": Key("float", None, "mm", "Bending target: centreline bend radius.",
                              range="bend_radius_mm"),
        "elongation_mm": Key("float", None, "mm", "With bend_angle_deg: centreline elongation "
                             "too (solves both diameters).", range="elongation_mm"),
        "tip_mm": Key("floats", None, "mm", "Bending target: tip position [lateral, axial] "
                      "(solves both diameters).", range="tip_mm", length=2),
        "fixed_side": Key("int", 2, "-", "For a single bend target: the side whose diameter "
                          "stays fixed (1 or 2).", range="fixed_side"),
        "fixed_d_mm": Key("float", PAPER.d2_mm, "mm", "For a single bend target: the fixed "
                          "side's diameter.", range="printable_d_mm"),
        **PROFILE_KEYS,
    },
    "actuator": {
        "Ris_mm": Key("float", PAPER.Ris_mm, "mm", "Radius of the internal structure (lattice).",
                      range="radius_mm"),
        "tis_mm": Key("float", PAPER.tis_mm, "mm", "Thickness of the silicone tube the lattice "
                      "displaces (paper assumption 5).", range="radius_mm"),
        "alpha_deg": Key("float", PAPER.alpha_deg, "deg", "Requested strand angle; the lattice "
                         "uses the nearest angle that spans L_mm with whole layers.",
                         range="alpha_deg"),
        "L_mm": Key("float", PAPER.L_mm, "mm", "Body (and lattice) length.", range="length_mm"),
        "ri_mm": Key("float", PAPER.ri_mm, "mm", "Air cavity radius.", range="radius_mm"),
        "ro_mm": Key("float", PAPER.ro_mm, "mm", "Outer radius of the body.", range="radius_mm"),
        "cap_mm": Key("float", PAPER.cap_mm, "mm", "Distal cap thickness (silicone beyond the "
                      "cavity).", range="length_mm"),
    },
    "lattice": {
        "radius_mm": Key("float", None, "mm", "Lattice-only designs: lattice radius (default "
                         "[actuator].Ris_mm).", range="radius_mm"),
        "alpha_deg": Key("float", None, "deg", "Lattice-only designs: strand angle, used as "
                         "given when layers is given.", range="alpha_deg"),
        "layers": Key("int", None, "-", "Lattice-only designs: n, segments in series; when "
                      "given the lattice is not fitted to [actuator].L_mm.", range="layers"),
        "end_rings": Key("bool", True, "-", "End rings that seat the lattice and let it stand."),
    },
    "materials": {
        "resin": Key("str", DEFAULT_RESIN, "-", "Lattice resin.", choices=tuple(sorted(RESINS))),
        "resin_E_MPa": Key("float", None, "MPa", "Override the resin's Young's modulus.",
                           range="E_MPa"),
        "resin_poisson": Key("float", None, "-", "Override the resin's Poisson ratio.",
                             range="poisson"),
        "silicone": Key("str", DEFAULT_SILICONE, "-", "Body silicone.",
                        choices=tuple(sorted(SILICONES))),
        "silicone_C1_kPa": Key("float", None, "kPa", "Override the neo-Hookean C1.",
                               range="C1_kPa"),
        "calibration": Key("str", None, "-", "A calibration file from dasper calibrate "
                           "(relative to this spec): fitted resin modulus, diameter offset, C1 "
                           "and the band every prediction carries (docs/calibration.md). "
                           "Default: the resin's built-in calibration (flexible-resin: the "
                           "paper's two coupons); \"none\": the data-sheet modulus."),
    },
    "printer": {
        "name": Key("str", "form3", "-", "Printer whose limits the checks use.",
                    choices=("form3",)),
        "tolerance_mm": Key("float", DEFAULT_TOLERANCE_MM, "mm", "Chordal tessellation "
                            "tolerance (default: the Form 3's 25 um XY resolution).",
                            range="tolerance_mm"),
    },
    "simulation": {
        "pressures_kPa": Key("floats", list(DEFAULT_PRESSURES_KPA), "kPa", "Pressures of the "
                             "actuation table and plot (at most the model's stated limit).",
                             range="pressure_kPa"),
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

#: the target keys of each target kind; fixed_side and fixed_d_mm qualify a bending target
TARGET_KINDS: dict[str, tuple[str, ...]] = {
    "diameters": ("d1_mm", "d2_mm"),
    "stiffness": ("stiffness_N_per_m",),
    "half-stiffness": ("half_stiffness_N_per_m",),
    "bending": ("pressure_kPa", "bend_angle_deg", "bend_radius_mm", "elongation_mm", "tip_mm"),
}
BENDING_OPTIONS = ("fixed_side", "fixed_d_mm")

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
    if key.range is not None:
        try:
            broken = RANGES[key.range].violation(value)
        except OverflowError:  # an integer too large for a float
            broken = f"must be finite (got {value!r})"
        if broken:
            raise SpecError(f"{path} {broken}")
    return int(value) if integer else float(value)


def _check_value(value: Any, path: str, key: Key) -> Any:
    if key.kind == "raw":  # a profile's table, checked whole by dasper.profile_spec
        return value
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
            item = Key("float", None, key.unit, key.doc, key.range)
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
    #: the path of a spec file that held no keys (empty, comments or empty tables only): the
    #: design is then the built-in default, which the design command says (`empty_note`)
    empty_file: str | None = None

    def empty_note(self) -> str | None:
        """The one line that says an empty spec file was read, or None."""
        if self.empty_file is None:
            return None
        with_overrides = " with the command-line overrides" if self.given else ""
        return (f"note: {self.empty_file} holds no keys: the built-in default (DAS-PER A) is "
                f"used{with_overrides}")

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
    if target_kind(spec) == "profile":  # the target's keys must make one target
        from dasper.profile_spec import profile_target_of

        try:
            profile_target_of(spec)
        except ValueError as exc:
            raise SpecError(str(exc)) from None
    return spec


def _kind_of(key: str) -> str | None:
    return next((kind for kind, keys in TARGET_KINDS.items() if key in keys), None)


def target_kind(spec: Spec) -> str:
    """Which target the spec gives: 'diameters', 'stiffness', 'half-stiffness', 'bending' or
    'profile'."""
    given = {k for k in spec.values["target"] if spec.is_given("target", k)}
    if given & {"profile", "zones", "centreline_mm"}:
        from dasper.profile_spec import TARGET_KEYS

        other = sorted(given - set(PROFILE_KEYS) - set(TARGET_KEYS))
        if other:
            raise SpecError(f"[target].{other[0]} cannot be combined with a profile target")
        return "profile"
    kinds = [kind for kind, keys in TARGET_KINDS.items() if set(keys) & given]
    if len(kinds) > 1:
        raise SpecError(f"[target] must give one target, not {' and '.join(kinds)}")
    if not kinds:
        return "diameters"  # the built-in DAS-PER A
    kind = kinds[0]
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
    except UnicodeDecodeError as exc:
        raise SpecError(f"spec file {p} is unreadable: {' '.join(str(exc).split())}") from None
    except OSError as exc:  # permissions, I/O: the environment's, not the spec's
        raise EnvError.of(exc, p) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"spec file {p} is not valid TOML: {exc}") from None
    spec = parse(data, source=str(p))
    return dataclasses.replace(spec, empty_file=str(p)) if not spec.given else spec


def _split_key(dotted: str) -> tuple[str, str]:
    """'target.d1_mm', '[target].d1_mm' or 'name' -> (section, key), both known to SCHEMA."""
    section, _, key = dotted.strip().strip("[").replace("].", ".").rpartition(".")
    if section not in SCHEMA or (section == "" and dotted.strip() != key):
        raise SpecError(f"unknown key {dotted!r}; known sections: "
                        f"{', '.join(s for s in SCHEMA if s)}")
    if key not in SCHEMA[section]:
        where = f"[{section}]" if section else "the top level"
        raise SpecError(f"unknown key {_path(section, key)}; known in {where}: "
                        f"{', '.join(SCHEMA[section])}")
    return section, key


def with_overrides(spec: Spec,
                   overrides: dict[str, Any] | Iterable[tuple[str, Any]]) -> Spec:
    """The spec with command-line overrides merged key by key, all at once, validated once.

    `overrides` maps "section.key" (or "[section].key", or "name") to a value, as a dict or
    as pairs (a key given twice with different values is refused). A target key of
    another kind than the spec's target replaces the spec's target (its keys go, with the
    bending options when the new kind is not bending); a key of the same kind replaces only
    itself, so `--d2 1.5` on a d1 = 1.0 spec builds 1.0 / 1.5.
    """
    data: dict[str, Any] = {}
    for section, keys in spec.values.items():
        for key, value in keys.items():
            if spec.is_given(section, key):
                table = data.setdefault(section, {}) if section else data
                table[key] = value
    merged: dict[tuple[str, str], Any] = {}
    pairs = overrides.items() if isinstance(overrides, dict) else overrides
    for dotted, value in pairs:
        where = _split_key(dotted)
        if where in merged and merged[where] != value:
            raise SpecError(f"{_path(*where)} is set twice on the command line "
                            f"({merged[where]!r} and {value!r}); give it once")
        merged[where] = value
    new_kinds = {_kind_of(key) for section, key in merged if section == "target"} - {None}
    old_kinds = {_kind_of(key) for key in data.get("target", {})} - {None}
    if len(new_kinds) == 1 and old_kinds and old_kinds != new_kinds:
        (new_kind,) = new_kinds
        data["target"] = {k: v for k, v in data["target"].items()
                          if _kind_of(k) == new_kind
                          or (k in BENDING_OPTIONS and new_kind == "bending")}
    for (section, key), value in merged.items():
        table = data.setdefault(section, {}) if section else data
        table[key] = value
    merged_spec = parse(data, source=spec.source + " + command-line overrides")
    return dataclasses.replace(merged_spec, empty_file=spec.empty_file)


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


def _range_notes() -> list[str]:
    """docs/spec.md "Ranges": which diameter range each command takes, and the narrower range
    of the reduced lattice law (numbers from the tables, so the text cannot drift)."""
    from dasper.law_range import law_angle_refusal
    from dasper.model.geometry import Actuator
    from dasper.model.reduced_law import law_range

    d, dp, a = RANGES["d_mm"], RANGES["printable_d_mm"], RANGES["alpha_deg"]
    (a_lo, a_hi), (u_lo, u_hi) = law_range("alpha_deg"), law_range("fill")
    built = Actuator(alpha_deg=a_hi).alpha_used_deg  # the paper's body at the table's end
    example = law_angle_refusal(Actuator(alpha_deg=5.0))
    assert example is not None  # 5 deg is outside the table
    words = f"error: {example.message}".split()
    cut = len(words) // 2
    return [
        "**Strand diameters.** The commands that write a print file take `printable_d_mm`, "
        f"{dp.low:g}..{dp.high:g} mm: `design`",
        "(`--d1`, `--d2` and the spec's `[target]` `d1_mm`, `d2_mm`, `fixed_d_mm`), `lattice`, "
        "`mold` and `coupon`",
        "(`--d`, `--d1`, `--d2`); the slit between layers (and, in `design` and `mold`, the fit "
        "in the body) is then",
        "checked with the geometry, exit 2 naming the diameter. The analysis-only `simulate` and "
        "`solve` take `d_mm`,",
        f"{d.low:g}..{d.high:g} mm (`solve` still answers with printable diameters only); there "
        "the solid FE reference",
        "(`--fidelity solid`) is built without the printable check, so it reaches past "
        f"{dp.high:g} mm (docs/solid.md).",
        "",
        "**The reduced lattice law.** The actuation's default half-lattice law "
        "(`--lattice-law reduced`,",
        "`[simulation].lattice_law = \"reduced\"`; docs/model.md sec. 7) is a table over the "
        "lattice's strand angle",
        f"{a_lo:g}..{a_hi:g} deg and the strand fill d / ((pi/2) R sin alpha) {u_lo:g}..{u_hi:g}, "
        f"narrower than `alpha_deg`'s {a.low:g}..{a.high:g}. The angle is",
        "the one the lattice is built with: whole layers span the length, so "
        f"`--angle-deg {a_hi:g}` on the {PAPER.L_mm:g} mm body",
        f"builds {built:.3g} deg. An actuation outside the table (`simulate` with `--pressure-kpa` "
        "or `--plot`, a `solve`",
        "bending or profile target, a `design` with an actuator) exits 2 in one line naming the "
        "option or key, the",
        "table's range and the value, e.g.",
        "`" + " ".join(words[:cut]),
        " ".join(words[cut:]) + "`.",
        "The linear law (`--lattice-law linear`, `[simulation].lattice_law = \"linear\"`) covers "
        "the whole `alpha_deg`",
        "range and every fill. Profile targets are solved with the reduced law only: for them "
        "the angle as built must",
        f"lie in {a_lo:g}..{a_hi:g} deg, and their diameters are searched where the table and "
        "the printer overlap.",
    ]


def markdown() -> str:
    """docs/spec.md, generated from SCHEMA and RANGES so the reference cannot drift."""
    lines = [
        "# The design spec (TOML)",
        "",
        "`dasper design SPEC.toml` reads a TOML file (Python's tomllib). Every key is optional; ",
        "a missing key takes the default below (the paper's DAS-PER A). Unknown keys, wrong "
        "types and",
        "out-of-range values are refused with the key's path and exit code 2, e.g.",
        "`[actuator].ro_mm must exceed ri_mm (got 4 <= 4.5)`.",
        "",
        "## Overrides",
        "",
        "Flags override the spec: `--d1`, `--d2`, `--tolerance-mm`, `--fidelity`, `--name`, and",
        "`--set section.key=VALUE` for any key (VALUE in TOML syntax, e.g. "
        "`--set actuator.L_mm=60`).",
        "All overrides are merged key by key and the result is validated once. A target key of",
        "the spec's own target kind replaces only that key (`examples/das-per-b.toml --d2 1.5`",
        "builds d1 1.0 / d2 1.5); a target key of another kind replaces the spec's whole "
        "target",
        "(`--d1 1.2` on a stiffness spec builds d1 1.2 and DAS-PER A's d2 2.0). A key set twice",
        "with different values is refused.",
        "",
        "## Target",
        "",
        "The target is one of: explicit diameters (`d1_mm`, `d2_mm`); a symmetric stiffness",
        "(`stiffness_N_per_m`); two half stiffnesses (`half_stiffness_N_per_m`); or a bending",
        "target at `pressure_kPa` (exactly one of `bend_angle_deg`, `bend_radius_mm`, `tip_mm`;",
        "`elongation_mm` may join `bend_angle_deg`). With no target the design is DAS-PER A",
        f"(d1 {PAPER.d1_mm:g} mm, d2 {PAPER.d2_mm:g} mm); a diameter not given keeps DAS-PER A's "
        f"value (`d1_mm = 1.0` alone builds 1.0 / {PAPER.d2_mm:g}). A spec file that holds no "
        "keys at all",
        "(empty, or comments and empty tables only) builds DAS-PER A too, and `dasper design` "
        "says so in one",
        "`note:` line on stderr (not under `--quiet`).",
        "",
        "## Bending profiles",
        "",
        "A profile target (docs/model.md sec. 10) replaces the single bend:",
        "- over pressure: `profile = [[20, 2.0], [80, 23.0]]` (pressure kPa, bend deg; a third",
        "  entry is the elongation, mm) or a list of tables `[[target.profile]]` with",
        "  `pressure_kPa`, `bend_angle_deg`, `elongation_mm`, `tip_mm`, `weight`. One design is",
        "  fitted by least squares (1 per deg, 1 per mm, times `weight`); `fixed_side` is the",
        "  stiffer; every point's residual is reported; a point further than",
        "  `profile_tolerance_deg` / `_mm` (default 1) is refused with the nearest reachable",
        "  curve (examples/profile-pressure.toml; on the CLI `dasper solve --profile 20:2,80:23`).",
        "- along the length, at `pressure_kPa`: zones from the base up,",
        "  `[[target.zones]]` with `length_mm`, `bend_angle_deg` (or `curvature_per_mm`; > 0",
        "  toward side 1, < 0 toward side 2, 0 straight), optional `elongation_mm` and `name`;",
        "  `fixed_d_mm` is the diameter straight zones keep (examples/hook.toml,",
        "  examples/three-zone.toml). Or a target centreline `centreline_mm = [[x, z], ...]` with",
        "  `zone_lengths_mm`. The zones set the body length (`[actuator].L_mm`, if given, must",
        "  agree); each holds whole layers; the lattice is graded zone by zone.",
        "Errors name the key, the zone or the point (`[target].zones[1]: unknown key ...`,",
        "`distal: bend 60 deg at 80 kPa is out of reach: ...`), exit 2.",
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
            if key.range is not None:
                rule.append(RANGES[key.range].text())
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
        "## Ranges",
        "",
        "Every number has one physical range, checked where it enters: the same for the spec "
        "key and",
        "the command-line option that sets it (`dasper.ranges.RANGES`). Inside the ranges every "
        "command",
        "answers in seconds; outside, it exits 2 naming the key or option, the rule and the "
        "value.",
        "",
        "| quantity | unit | rule | why |",
        "|---|---|---|---|",
    ]
    for name, rng in RANGES.items():
        lines.append(f"| `{name}` | {rng.unit} | {rng.text()} | {rng.why} |")
    lines += ["", *_range_notes(), "", "## Exit codes"]
    lines += [
        "",
        "The same in every command (`dasper/errors.py`):",
        "",
        "| code | meaning |",
        "|---|---|",
        "| 0 | done |",
        "| 1 | done, but a printability check failed or a model state is invalid (the output "
        "says which) |",
        "| 2 | bad input: a value out of range, a broken rule, an unreachable target; nothing "
        "is written |",
        "| 3 | numerical failure: a method did not converge on input inside the ranges (a limit "
        "of the model) |",
        "| 70 | a bug in dasper, reported in one line (`DASPER_DEBUG=1` shows the traceback) |",
        "| 74 | environment: a file or folder could not be written or read (read-only, disk "
        "full, name too long); the line names the path |",
        "| 130 | interrupted (Ctrl-C); nothing is left behind |",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    sys.stdout.write(markdown())
