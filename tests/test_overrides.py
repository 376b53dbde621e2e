"""`dasper design` builds the design that was asked for: every override honoured (spec keys
merged key by key, validated once), checked in report.json AND in the written STL, whose strand
size is measured on a section of each side (d1 on x > 0, d2 on x < 0: quad-helix.md sec. 2)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from click.testing import CliRunner
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from dasper.cli import main
from dasper.spec import parse, read, target_kind, with_overrides

EXAMPLES = Path(__file__).parent.parent / "examples"
# lattice-only and short: a design in about a second
QUICK = ["--set", "lattice.layers=4", "--set", 'output.parts=["lattice"]', "--quiet"]
# the section measures a strand to within the tessellation (25 um chordal) and float32
STRAND_TOL_MM = 0.05


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_the_float32_coincidence_case_builds(tmp_path):
    """Found by the property tests below: d1 1.25 / d2 1.75 on 4 layers left two vertices
    1.4e-7 mm apart (one float32 position) and the build exited 3. It builds now; the written
    STL is measured in tests/test_cad_lattice.py."""
    res = run("lattice", "--d1", 1.25, "--d2", 1.75, "--layers", 4, "-o", tmp_path / "x.stl")
    assert res.exit_code == 0, res.output


def strand_sizes_mm(stl: Path) -> tuple[float, float]:
    """Strand diameter of side 1 and side 2 as printed: the half-plane through the axis at
    plan angle pi/4 (and its opposite at 5 pi/4) cuts every layer gap's segment mid-way
    between joints; the radial extent of each cut is the strand diameter (the radial direction
    is normal to the helix). The end collars' cuts (those reaching the part's ends) are left
    out; the median over the rest."""
    mesh = trimesh.load(str(stl), force="mesh")
    z_min, z_max = mesh.bounds[:, 2]
    phi = math.pi / 4
    normal = np.array([-math.sin(phi), math.cos(phi), 0.0])
    radial = np.array([math.cos(phi), math.sin(phi), 0.0])
    section = mesh.section(plane_origin=[0.0, 0.0, 0.0], plane_normal=normal)
    sizes: dict[int, list[float]] = {1: [], 2: []}
    for loop in section.discrete:
        if loop[:, 2].min() < z_min + 1e-3 or loop[:, 2].max() > z_max - 1e-3:
            continue  # a collar
        s = loop @ radial
        r = np.abs(s)
        sizes[1 if s.mean() > 0 else 2].append(float(r.max() - r.min()))
    assert len(sizes[1]) >= 2 and len(sizes[2]) >= 2, sizes
    return float(np.median(sizes[1])), float(np.median(sizes[2]))


def built(out: Path) -> tuple[dict, tuple[float, float]]:
    report = json.loads((out / "report.json").read_text())
    return report, strand_sizes_mm(out / "internal_structure.stl")


def assert_built(out: Path, d1: float, d2: float) -> dict:
    report, (m1, m2) = built(out)
    assert (report["solved"]["d1_mm"], report["solved"]["d2_mm"]) == pytest.approx((d1, d2))
    assert m1 == pytest.approx(d1, abs=STRAND_TOL_MM), ("side 1 (x > 0)", m1, d1)
    assert m2 == pytest.approx(d2, abs=STRAND_TOL_MM), ("side 2 (x < 0)", m2, d2)
    return report


@pytest.mark.slow
def test_strand_measure_trips_on_a_mirrored_lattice(tmp_path):
    # the measure must tell the sides apart: a d1 = 1.0 / d2 = 2.0 lattice rotated half a turn
    # (the sides swapped) must fail the assertion
    out = tmp_path / "b"
    assert run("design", "--d1", 1.0, "-o", out, *QUICK).exit_code == 0
    mesh = trimesh.load(str(out / "internal_structure.stl"), force="mesh")
    mesh.apply_transform(trimesh.transformations.rotation_matrix(math.pi, [0, 0, 1]))
    mesh.export(out / "internal_structure.stl")
    with pytest.raises(AssertionError):
        assert_built(out, 1.0, 2.0)


# --- the reproductions of issue 11, each checked in the report and the STL


@pytest.mark.slow
@pytest.mark.parametrize("args,d1,d2", [
    (["--d2", 1.0], 1.5, 1.0),  # the default's d1 kept
    (["--d1", 1.0], 1.0, 2.0),  # the default's d2 kept: DAS-PER B
    (["--d1", 1.5, "--d2", 1.0], 1.5, 1.0),
    ([EXAMPLES / "das-per-b.toml", "--d2", 1.5], 1.0, 1.5),
    (["--set", "target.d1_mm=1", "--set", "target.d2_mm=2"], 1.0, 2.0),
    (["--set", "target.d2_mm=1.2"], 1.5, 1.2),
    # the kind changes; DAS-PER A's d2 2.0 needs the wider lattice to print
    ([EXAMPLES / "stiffness-target.toml", "--d1", 1.2, "--set", "lattice.radius_mm=7.5"],
     1.2, 2.0),
    ([EXAMPLES / "table2-1.11mm.toml", "--d1", 1.4], 1.4, 1.11),
])
def test_overrides_build_what_was_asked(args, d1, d2, tmp_path):
    out = tmp_path / "out"
    res = run("design", *args, "-o", out, *QUICK)
    assert res.exit_code == 0, res.output
    assert_built(out, d1, d2)


@pytest.mark.slow
def test_bending_target_by_overrides_alone(tmp_path):
    # two bending keys at once on the default (no target): one bending target, solved (3 deg
    # at 40 kPa: within the default model's reach, docs/model.md sec. 8.3)
    out = tmp_path / "bend"
    res = run("design", "--set", "target.bend_angle_deg=3", "--set", "target.pressure_kPa=40",
              "-o", out, "--quiet", "--set", 'output.parts=["lattice"]')
    assert res.exit_code == 0, res.output
    report, (m1, m2) = built(out)
    assert report["solved"]["target"] == "bending"
    assert report["solved"]["inverse"]["bend_angle_deg"] == pytest.approx(3, abs=1e-3)
    assert report["solved"]["d2_mm"] == 2.0  # fixed_side 2 at its default
    assert m1 == pytest.approx(report["solved"]["d1_mm"], abs=STRAND_TOL_MM)
    assert m2 == pytest.approx(2.0, abs=STRAND_TOL_MM)


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "-inf", "0", "1e308"])
def test_bad_diameter_flag_exits_2_and_writes_nothing(value, tmp_path):
    res = run("design", "--d2", value, "-o", tmp_path / "out", "--quiet")
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("error: --d2 must be")
    assert list(tmp_path.iterdir()) == []


def test_the_same_key_twice_is_refused(tmp_path):
    res = run("design", "--d1", 1.0, "--set", "target.d1_mm=1.2", "-o", tmp_path / "o")
    assert res.exit_code == 2
    assert "[target].d1_mm is set twice" in res.stderr
    assert list(tmp_path.iterdir()) == []


# --- end to end: the default, a spec and an override design, full pipeline


@pytest.mark.slow
@pytest.mark.parametrize("args,d1,d2", [
    ([], 1.5, 2.0),
    ([EXAMPLES / "das-per-b.toml"], 1.0, 2.0),
    ([EXAMPLES / "das-per-a.toml", "--d1", 1.2, "--d2", 1.8], 1.2, 1.8),
], ids=["default", "spec", "override"])
def test_end_to_end_strands_per_side(args, d1, d2, tmp_path):
    out = tmp_path / "out"
    res = run("design", *args, "-o", out, "--quiet")
    assert res.exit_code in (0, 1), res.output
    report = assert_built(out, d1, d2)
    assert report["actuator"]["d1_mm"] == d1 and report["actuator"]["d2_mm"] == d2


# --- the merge rule, on the spec alone (fast)


def test_merge_keeps_the_other_keys_of_the_same_kind():
    b = read(EXAMPLES / "das-per-b.toml")
    over = with_overrides(b, {"target.d2_mm": 1.5})
    assert (over.get("target", "d1_mm"), over.get("target", "d2_mm")) == (1.0, 1.5)
    stiff = read(EXAMPLES / "stiffness-target.toml")
    over = with_overrides(stiff, {"target.d1_mm": 1.2})
    assert target_kind(over) == "diameters"
    assert not over.is_given("target", "stiffness_N_per_m")
    bend = read(EXAMPLES / "bend-target.toml")
    over = with_overrides(bend, {"target.bend_angle_deg": 20.0})
    assert target_kind(over) == "bending"
    assert over.get("target", "pressure_kPa") == 80.0  # same kind: only the key changes
    over = with_overrides(bend, [("target.stiffness_N_per_m", 25.0)])
    assert target_kind(over) == "stiffness"
    assert not over.is_given("target", "fixed_side")  # a bending option goes with bending


# --- property: every combination of --d1, --d2, --set target.* and a spec file

BASES = {
    "default": None,
    "das-per-b": EXAMPLES / "das-per-b.toml",
    "table2": EXAMPLES / "table2-1.11mm.toml",
    "stiffness": EXAMPLES / "stiffness-target.toml",
}
diameters = st.one_of(st.none(), st.sampled_from([0.8, 1.0, 1.25, 1.5, 1.75]))


def expected(base: str, d1_flag, d2_flag, d1_set, d2_set) -> tuple[float, float] | None:
    """What the rule of docs/spec.md "Overrides" builds; None: a solved symmetric d."""
    spec = parse({}) if BASES[base] is None else read(BASES[base])
    d1_over = d1_flag if d1_flag is not None else d1_set
    d2_over = d2_flag if d2_flag is not None else d2_set
    if target_kind(spec) == "diameters":
        t = spec.values["target"]
        d1 = t["d1_mm"] if t["d1_mm"] is not None else 1.5
        d2 = t["d2_mm"] if t["d2_mm"] is not None else 2.0
    elif d1_over is None and d2_over is None:
        return None
    else:  # the kind changes: a diameter not given is DAS-PER A's
        d1, d2 = 1.5, 2.0
    return (d1 if d1_over is None else d1_over, d2 if d2_over is None else d2_over)


@pytest.mark.slow
@given(base=st.sampled_from(sorted(BASES)), d1_flag=diameters, d2_flag=diameters,
       d1_set=diameters, d2_set=diameters)
@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_every_override_combination_builds_what_was_asked(base, d1_flag, d2_flag, d1_set,
                                                           d2_set, tmp_path_factory):
    root = tmp_path_factory.mktemp("combo")
    args = ["design"] + ([BASES[base]] if BASES[base] else [])
    args += ["--d1", d1_flag] if d1_flag is not None else []
    args += ["--d2", d2_flag] if d2_flag is not None else []
    args += ["--set", f"target.d1_mm={d1_set}"] if d1_set is not None else []
    args += ["--set", f"target.d2_mm={d2_set}"] if d2_set is not None else []
    res = run(*args, "-o", root / "out", *QUICK, "--set", "lattice.radius_mm=7.5")
    clash = any(f is not None and s is not None and f != s
                for f, s in ((d1_flag, d1_set), (d2_flag, d2_set)))
    if clash:
        assert res.exit_code == 2 and "set twice" in res.stderr, res.output
        assert not (root / "out").exists()
        return
    assert res.exit_code in (0, 1), res.output
    want = expected(base, d1_flag, d2_flag, d1_set, d2_set)
    report, (m1, m2) = built(root / "out")
    d1, d2 = report["solved"]["d1_mm"], report["solved"]["d2_mm"]
    if want is None:
        assert d1 == d2  # the stiffness target solves a symmetric lattice
    else:
        assert (d1, d2) == pytest.approx(want)
    assert m1 == pytest.approx(d1, abs=STRAND_TOL_MM)
    assert m2 == pytest.approx(d2, abs=STRAND_TOL_MM)


# --- fuzz: random spec files, --d1/--d2/--set overrides and bad values through `design`

SPEC_TEXTS = {
    "lattice-only": 'name = "fz"\n[lattice]\nlayers = 3\n[output]\nparts = ["lattice"]\n',
    "table2": (EXAMPLES / "table2-1.11mm.toml").read_text(),
    "stiffness": (EXAMPLES / "stiffness-target.toml").read_text(),
    "broken": '[target]\nd1_mm = "thick"\n',
    "not toml": "[lattice\nlayers = ",
}
good_d = st.sampled_from(["0.8", "1.0", "1.2"])
bad_d = st.sampled_from(["-1", "0", "nan", "inf", "-inf", "1e308", "0.3", "x", "", "1e-320"])
good_sets = st.sampled_from([
    "target.d1_mm=0.9", "target.d2_mm=1.1", "target.stiffness_N_per_m=20", "lattice.layers=2",
    "printer.tolerance_mm=0.2", "lattice.radius_mm=6", "lattice.end_rings=false"])
bad_sets = st.sampled_from([
    "target.d1_mm=nan", "target.d2_mm=-2", "target.stiffness_N_per_m=1e9", "lattice.layers=0",
    "lattice.layers=1e400", "printer.tolerance_mm=1e308", "target.bend_angle_deg=15",
    "target.zz=1", "nope=1", "lattice.radius_mm=1e308", 'output.parts=["lattice", "mold"]'])
# good values more often than bad ones, so designs get built, not only refused
diameter_flag = st.one_of(st.none(), good_d, good_d, bad_d)
set_pairs = st.one_of(good_sets, good_sets, bad_sets)


@pytest.mark.slow
@given(spec=st.sampled_from(["lattice-only", "lattice-only", "table2", "stiffness", "broken",
                             "not toml"]),
       d1=diameter_flag, d2=diameter_flag, sets=st.lists(set_pairs, max_size=2, unique=True))
@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_fuzz_design_exit_codes_and_what_is_built(spec, d1, d2, sets, tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    spec_file = root / "spec.toml"
    spec_file.write_text(SPEC_TEXTS[spec])
    args = ["design", spec_file, "-o", root / "out", "--quiet", "--tolerance-mm", "0.1"]
    args += ["--d1", d1] if d1 is not None else []
    args += ["--d2", d2] if d2 is not None else []
    for pair in sets:
        args += ["--set", pair]
    res = run(*args)
    event(f"exit {res.exit_code}")  # --hypothesis-show-statistics: how often each code came
    assert res.exit_code in (0, 1, 2, 74, 130), (args, res.output)
    assert "internal error" not in res.output and "Traceback" not in res.output, args
    written = sorted(p.name for p in root.iterdir() if p.name != "spec.toml")
    if res.exit_code == 2:
        assert written == [], (args, written)
        assert len(res.stderr.strip().splitlines()) == 1, res.stderr
        return
    if res.exit_code not in (0, 1):
        return
    assert written == ["out"]
    solved = json.loads((root / "out" / "report.json").read_text())["solved"]
    asked = dict(p.split("=", 1) for p in sets)
    for flag, key in ((d1, "d1_mm"), (d2, "d2_mm")):
        want = flag if flag is not None else asked.get(f"target.{key}")
        if want is not None:
            assert solved[key] == float(want), (args, solved[key])
