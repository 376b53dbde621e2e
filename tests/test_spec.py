"""The spec reader: defaults, every rule with the key's path, and a fuzz of the reader."""

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper.spec import SCHEMA, SpecError, markdown, parse, read, target_kind, with_overrides

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))


def test_empty_spec_is_das_per_a():
    spec = parse({})
    assert spec.name == "das-per-a"
    assert target_kind(spec) == "diameters"
    assert spec.get("actuator", "Ris_mm") == 7.5
    assert spec.get("simulation", "pressures_kPa")[-1] == 80.0


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_parse(path):
    spec = read(path)
    assert spec.name


@pytest.mark.parametrize("data,message", [
    ({"actuator": {"ro_mm": "x"}}, "[actuator].ro_mm must be a number (got 'x')"),
    ({"actuator": {"ro_mm": -1.0}}, "[actuator].ro_mm must be >= 0.1 (got -1)"),
    ({"actuator": {"alpha_deg": 90}}, "[actuator].alpha_deg must be <= 89 (got 90)"),
    ({"actuator": {"zz": 1}}, "unknown key [actuator].zz"),
    ({"zz": 1}, "unknown key 'zz'"),
    ({"actuator": 3}, "[actuator] must be a table"),
    ({"lattice": {"layers": 2.5}}, "[lattice].layers must be an integer (got 2.5)"),
    ({"lattice": {"layers": True}}, "[lattice].layers must be an integer (got True)"),
    ({"lattice": {"end_rings": 1}}, "[lattice].end_rings must be true or false"),
    ({"materials": {"resin": "steel"}}, "[materials].resin must be one of"),
    ({"printer": {"tolerance_mm": 0.0001}}, "[printer].tolerance_mm must be >= 0.005"),
    ({"simulation": {"pressures_kPa": []}}, "[simulation].pressures_kPa must not be empty"),
    ({"simulation": {"pressures_kPa": [1, math.inf]}},
     "[simulation].pressures_kPa[1] must be finite"),
    ({"output": {"parts": ["lattice", "lattice"]}}, "[output].parts must not repeat"),
    ({"target": {"tip_mm": [1.0]}}, "[target].tip_mm must have 2 entries"),
    ({"target": {"d1_mm": 1.0, "stiffness_N_per_m": 5.0}}, "must give one target"),
    ({"target": {"bend_angle_deg": 30.0}}, "need [target].pressure_kPa"),
    ({"target": {"pressure_kPa": 30.0}}, "needs exactly one of bend_angle_deg"),
    ({"target": {"pressure_kPa": 30.0, "tip_mm": [1.0, 50.0], "elongation_mm": 2.0}},
     "elongation_mm goes with"),
    ({"target": {"pressure_kPa": 0.0, "bend_angle_deg": 10.0}},
     "[target].pressure_kPa must be >= 0.1 (got 0)"),
    ({"target": {"bend_angle_deg": 0.0, "pressure_kPa": 80.0}},
     "[target].bend_angle_deg must be >= 0.01 (got 0)"),
    ({"lattice": {"layers": 1001}}, "[lattice].layers must be <= 1000 (got 1001)"),
    ({"printer": {"tolerance_mm": 1e308}}, "[printer].tolerance_mm must be <= 0.5"),
    ({"lattice": {"layers": 10**400}}, "[lattice].layers must be finite"),
    ({"name": "../evil"}, "name must be 1-64 letters"),
    ({"name": 5}, "name must be a string"),
])
def test_rule_violations_name_the_key(data, message):
    with pytest.raises(SpecError) as info:
        parse(data)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(SpecError, match="not found"):
        read(tmp_path / "missing.toml")
    with pytest.raises(SpecError, match="is a directory"):
        read(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(SpecError, match="unreadable"):
        read(bad)
    bad.write_text("[actuator\nro_mm = ")
    with pytest.raises(SpecError, match="not valid TOML"):
        read(bad)


def test_overrides_replace_values_and_targets():
    spec = parse({"target": {"stiffness_N_per_m": 25.0}, "lattice": {"layers": 10}})
    over = with_overrides(spec, {"target.d1_mm": 1.2, "printer.tolerance_mm": 0.05})
    assert target_kind(over) == "diameters"
    assert over.get("target", "d1_mm") == 1.2
    assert over.get("lattice", "layers") == 10
    with pytest.raises(SpecError, match=r"\[actuator\].L_mm must be >= 0.1"):
        with_overrides(spec, {"actuator.L_mm": -3.0})


def test_docs_spec_md_is_generated_from_the_schema():
    doc = (Path(__file__).parent.parent / "docs" / "spec.md").read_text()
    assert doc == markdown(), "regenerate: python -m dasper.spec > docs/spec.md"
    for section, keys in SCHEMA.items():
        for key in keys:
            assert f"`{key}`" in doc, (section, key)


# --- fuzz: whatever the mapping, the reader returns a Spec or raises SpecError, nothing else

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**20, 10**20),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=6)
known_sections = st.sampled_from([s for s in SCHEMA if s])


@st.composite
def spec_like(draw):
    data = {}
    for _ in range(draw(st.integers(0, 4))):
        section = draw(st.one_of(known_sections, st.text(max_size=6)))
        keys = list(SCHEMA.get(section, {})) or ["x"]
        table = {}
        for _ in range(draw(st.integers(0, 4))):
            key = draw(st.one_of(st.sampled_from(keys), st.text(max_size=6)))
            table[key] = draw(values)
        data[section] = draw(st.one_of(st.just(table), values))
    if draw(st.booleans()):
        data["name"] = draw(values)
    return data


@pytest.mark.slow
@given(spec_like())
@settings(max_examples=400, deadline=None)
def test_fuzz_reader_never_raises_anything_else(data):
    try:
        spec = parse(data)
    except SpecError as exc:
        assert "\n" not in str(exc)
    else:
        assert target_kind(spec) in ("diameters", "stiffness", "half-stiffness", "bending")
