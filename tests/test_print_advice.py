"""The printing and casting advice agrees with the checks: `dasper check` reads a 3MF plate part
by part, each against its resin's rules (dasper.model.constants.PRINT_RESINS), and report.md's
"Printing" section gives, for every part of every plate, the advice `dasper check` gives for it;
report.md carries the casting steps itself and cites no path the user does not have; every
check row says which way its limit works."""

from __future__ import annotations

import json
import re
from pathlib import Path

import manifold3d
import numpy as np
import pytest
import trimesh
from click.testing import CliRunner

from dasper.cad.checks import COMPARISONS, check_mesh, format_results, print_advice
from dasper.cad.exchange import (
    MeshFileError,
    PrintPart,
    as_trimesh,
    pack_plate,
    read_plate,
    threemf_bytes,
    write_file_atomic,
)
from dasper.cli import main
from dasper.model.constants import MOLD, PRINT_RESINS, RESINS, SILICONES


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _mesh(m: manifold3d.Manifold) -> trimesh.Trimesh:
    mesh = m.to_mesh64()
    return as_trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts))


def _cup() -> trimesh.Trimesh:
    """A 10 mm block with a 6 x 6 x 8 mm pocket open at the top."""
    return _mesh(manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (6.0, 6.0, 8.0)).translate((2, 2, 4)))


def _hollow() -> trimesh.Trimesh:
    """A 10 mm block with a closed 4 mm cavity inside."""
    return _mesh(manifold3d.Manifold.cube((10, 10, 10)) - manifold3d.Manifold.cube(
        (4.0, 4.0, 4.0)).translate((3, 3, 3)))


def _by_name(results):
    return {r.name: r for r in results}


@pytest.fixture(scope="module")
def design(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("advice") / "a"
    res = CliRunner().invoke(main, ["design", "-o", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    return out


@pytest.fixture(scope="module")
def plate_checks(design) -> dict[str, dict]:
    """`dasper check PLATE --json` of every plate the design wrote, by file name."""
    out = {}
    for plate in sorted(design.glob("plate_*.3mf")):
        res = CliRunner().invoke(main, ["check", str(plate), "--json"])
        assert res.exit_code in (0, 1), res.output
        out[plate.name] = json.loads(res.stdout)
    return out


# --- dasper check reads a plate as its parts


@pytest.mark.slow
def test_check_reads_the_mold_plate_as_its_parts_each_against_its_resin(plate_checks):
    data = plate_checks["plate_grey-resin.3mf"]
    assert data["overall"] != "fail"  # was: 3 bodies, and 61 mm3 of cups against 1 mm3
    parts = {p["name"]: p for p in data["parts"]}
    assert sorted(parts) == ["center_pin", "mold_half_1", "mold_half_2"]
    for name, part in parts.items():
        assert part["resin_rules"] == "grey-resin"
        assert part["resin_from"] == "the plate's base material"
        rows = {c["name"]: c for c in data["checks"] if c["part"] == name}
        assert rows["one body"]["value"] == 1 and rows["one body"]["status"] == "pass"
        assert rows["closed cavities"]["status"] == "pass"
    # the key sockets of half 2 open toward the tank: a cup, harmless in a rigid resin
    cups = next(c for c in data["checks"] if c["part"] == "mold_half_2" and c["name"] == "cups")
    assert cups["value"] > 1.0 and cups["status"] == "warn"
    assert any("harmless in a rigid part" in line for line in parts["mold_half_2"]["advice"])
    lattice = plate_checks["plate_flexible-resin.3mf"]
    assert [p["name"] for p in lattice["parts"]] == ["internal_structure"]
    assert lattice["parts"][0]["resin_rules"] == "flexible-resin"


@pytest.mark.slow
def test_check_text_names_each_part_and_its_rules(design):
    res = _run("check", design / "plate_grey-resin.3mf")
    assert res.exit_code == 0, res.output
    for name in ("mold_half_1", "mold_half_2", "center_pin"):
        assert f"part {name}: {MOLD.resin} (grey-resin rules" in res.output
    assert res.output.count("how to print it:") == 3
    assert res.output.rstrip().endswith("overall: warn (3 parts)")


# --- the advice and the check agree


@pytest.mark.slow
def test_the_report_and_the_check_give_the_same_advice_for_every_part(design, plate_checks):
    report = json.loads((design / "report.json").read_text())
    md = (design / "report.md").read_text()
    printing = md.split("## Printing")[1].split("\n## ")[0]
    seen = 0
    for plate in report["plates"]:
        checked = {p["name"]: p for p in plate_checks[plate["file"]]["parts"]}
        assert sorted(checked) == sorted(plate["parts"])
        for name in plate["parts"]:
            ours, theirs = plate["advice"][name], checked[name]
            assert ours["resin"] == theirs["resin"] == theirs["resin_rules"]
            assert ours["supports"] is theirs["supports"]
            assert ours["advice"] == theirs["advice"], name
            for line in ours["advice"]:
                assert f"- {line}" in printing, line
            # the orientation the plate states says the same about supports
            stated = plate["orientation"][name]
            assert ("no supports" in stated) is (not ours["supports"]), (name, stated)
            seen += 1
    assert seen == 4  # the lattice, two halves and the pin
    # the report's check rows of each part are the check's own (same status for each row)
    for plate in report["plates"]:
        for name in plate["parts"]:
            ours = {c["name"]: c["status"] for c in report["checks"] if c["part"] == name}
            theirs = {c["name"]: c["status"] for c in plate_checks[plate["file"]]["checks"]
                      if c["part"] == name}
            for row in ("overhangs", "unsupported minima", "cups", "cups on the platform",
                        "closed cavities", "one body", "stands upright"):
                assert ours[row] == theirs[row], (name, row)


def test_a_cup_is_harmless_in_a_rigid_part_and_fails_in_a_flexible_one():
    cup = _cup()
    flexible = _by_name(check_mesh(cup, material="flexible-resin", voxel_pitch_mm=0.25))
    rigid = _by_name(check_mesh(cup, material="grey-resin", voxel_pitch_mm=0.25))
    assert flexible["cups"].status == "fail" and rigid["cups"].status == "warn"
    assert flexible["cups"].value == rigid["cups"].value > 200.0
    assert rigid["closed cavities"].status == "pass"
    advice = print_advice("cup", rigid.values(), "grey-resin")
    assert not advice.supports  # a rigid part on a flat base prints flat on the platform
    assert any(line.startswith("Cups:") and "harmless in a rigid part" in line
               for line in advice.lines)
    advice = print_advice("cup", flexible.values(), "flexible-resin")
    assert advice.supports
    assert any("fails in a flexible resin" in line for line in advice.lines)


def test_a_closed_cavity_needs_a_drain_in_every_resin():
    for resin in PRINT_RESINS:
        rows = _by_name(check_mesh(_hollow(), material=resin, voxel_pitch_mm=0.25))
        assert rows["closed cavities"].status == "fail", resin
        assert abs(rows["closed cavities"].value - 64.0) <= 0.25 * 6 * 16
        assert rows["cups"].status == "fail", resin
        advice = print_advice("hollow", rows.values(), resin)
        assert any(line.startswith("Drain:") for line in advice.lines), resin


def test_an_island_in_mid_air_needs_supports_even_in_a_rigid_resin():
    post = manifold3d.Manifold.cube((2, 2, 12))
    arm = manifold3d.Manifold.cube((20, 2, 2)).translate((0, 0, 10))
    drop = manifold3d.Manifold.cube((2, 2, 4)).translate((18, 0, 7))  # hangs from the arm
    base = manifold3d.Manifold.cube((24, 6, 1)).translate((-2, -2, -1))
    rows = _by_name(check_mesh(_mesh(post + arm + drop + base), material="grey-resin"))
    assert rows["unsupported minima"].value >= 1 and rows["unsupported minima"].status == "warn"
    advice = print_advice("hook", rows.values(), "grey-resin")
    assert advice.supports and "in mid-air" in advice.lines[0]


def test_check_takes_a_resin_and_the_old_material_name(tmp_path):
    from dasper.cad.exchange import stl_bytes

    cup = _cup()
    path = write_file_atomic(tmp_path / "cup.stl", stl_bytes(cup.vertices, cup.faces))
    assert _run("check", path).exit_code == 1  # the default resin is flexible: the cup fails
    res = _run("check", path, "--resin", "grey-resin")
    assert res.exit_code == 0, res.output
    assert "grey-resin rules; resin from --resin" in res.output
    res = _run("check", path, "--material", "grey-resin")
    assert res.exit_code == 0 and "--material is renamed --resin" in res.stderr
    assert _run("check", path, "--resin", "unobtainium").exit_code == 2


# --- reading plates


def test_a_plate_of_two_resins_reads_back_part_by_part(tmp_path):
    a = _mesh(manifold3d.Manifold.cube((10, 10, 10)))
    turned = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])
    parts = [PrintPart("box", a.vertices, a.faces, MOLD.resin, rotation=turned),
             PrintPart("cup", _cup().vertices, _cup().faces, RESINS["flexible-80a"].name)]
    plate = pack_plate(parts)
    path = write_file_atomic(tmp_path / "two.3mf", threemf_bytes(plate, "two"))
    back = read_plate(path)
    assert [(p.name, p.resin) for p in back] == [("box", MOLD.resin),
                                                 ("cup", RESINS["flexible-80a"].name)]
    for item, part in zip(plate.items, back, strict=True):
        expect = np.unique(item.plate_vertices().round(6), axis=0)
        assert np.allclose(np.unique(part.mesh.vertices.round(6), axis=0), expect, atol=1e-6)
    res = _run("check", path, "--json")
    assert res.exit_code == 1  # the cup, printed in a flexible resin
    data = json.loads(res.stdout)
    rules = {p["name"]: p["resin_rules"] for p in data["parts"]}
    assert rules == {"box": "grey-resin", "cup": "flexible-80a"}
    assert {p["name"]: p["overall"] for p in data["parts"]} == {"box": "pass", "cup": "fail"}


def test_a_plate_with_components_and_units_reads_in_mm(tmp_path):
    import zipfile

    model = (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<model unit="centimeter" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/'
        '2015/02"><resources><object id="1" type="model"><mesh><vertices>'
        '<vertex x="0" y="0" z="0"/><vertex x="1" y="0" z="0"/><vertex x="0" y="1" z="0"/>'
        '<vertex x="0" y="0" z="1"/></vertices><triangles><triangle v1="0" v2="2" v3="1"/>'
        '<triangle v1="0" v2="1" v3="3"/><triangle v1="0" v2="3" v3="2"/>'
        '<triangle v1="1" v2="2" v3="3"/></triangles></mesh></object>'
        '<object id="2" name="pair" type="model"><components><component objectid="1"/>'
        '<component objectid="1" transform="1 0 0 0 1 0 0 0 1 2 0 0"/></components></object>'
        '</resources><build><item objectid="2" transform="1 0 0 0 1 0 0 0 1 0 0 1"/></build>'
        '</model>')
    path = tmp_path / "pair.3mf"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("3D/3dmodel.model", model)
    (part,) = read_plate(path)
    assert part.name == "pair" and part.resin is None
    assert part.mesh.vertices.min(axis=0) == pytest.approx([0.0, 0.0, 10.0])
    assert part.mesh.vertices.max(axis=0) == pytest.approx([30.0, 10.0, 20.0])
    assert len(part.mesh.faces) == 8
    res = _run("check", path)
    assert "none named: the default; --resin sets it" in res.output
    assert "one body" in res.output and res.exit_code == 1  # two tetrahedra: two bodies
    bad = tmp_path / "bad.3mf"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("3D/3dmodel.model", model.replace('objectid="1"/>', 'objectid="9"/>', 1))
    with pytest.raises(MeshFileError, match="object '9'"):
        read_plate(bad)
    res = _run("check", bad)
    assert res.exit_code == 2 and res.output.count("\n") == 1


# --- the casting steps and the paths the report cites


@pytest.mark.slow
def test_the_report_carries_this_designs_casting_steps(design):
    md = (design / "report.md").read_text()
    mold = json.loads((design / "mold.json").read_text())
    casting = md.split("## Casting")[1].split("\n## ")[0]
    assert f"{mold['mix_mass_g']:.2f} g" in casting
    assert f"{mold['part_a_g']:.2f} g part A" in casting
    assert f"{mold['part_b_g']:.2f} g part B" in casting
    sil = SILICONES[mold["silicone"]]
    assert f"{sil.pot_life_min:g} min" in casting and f"{sil.cure_min:g} min" in casting
    for step in ("**Post-cure.**", "**Mix**", "**Degas**", "**Pour**", "**Cure**",
                 "**Demold with the pin.**", "**Trim.**"):
        assert step in casting, step
    assert f"{mold['metal_rod_mm']:.3g} mm metal rod" in casting


#: a reference to a file: a link or image target, a backticked name, or a bare word ending in
#: a file suffix (with or without folders)
_SUFFIX = r"\.(?:md|json|png|stl|3mf|toml|py|csv|txt|html)"
_BARE = re.compile(r"(?<![\w./-])((?:[\w.-]+/)*[\w-]+" + _SUFFIX + r")(?![\w/])")
_LINK = re.compile(r"\]\(([^)\s]+)\)")
_TICKS = re.compile(r"`([^`\s]+)`")


@pytest.mark.slow
def test_every_path_in_the_report_resolves_in_its_folder_or_is_a_url(design):
    md = (design / "report.md").read_text()
    refs = []
    for line in md.splitlines():
        found = set(_LINK.findall(line)) | set(_BARE.findall(line))
        found |= {t for t in _TICKS.findall(line) if "/" in t or re.search(_SUFFIX + "$", t)}
        refs += [(ref, line) for ref in found]
    assert any(ref == "mold.json" for ref, _ in refs)  # the test sees what it must
    for ref, line in refs:
        if ref.startswith(("http://", "https://")):
            continue
        first = ref.split("/")[0]
        # a folder named by a capital placeholder (DIR) is the one the command quoted on the
        # same line writes (`dasper coupon ... -o DIR`)
        if "/" in ref and first.isupper() and f"-o {first}" in line:
            continue
        assert (design / ref).exists(), f"{ref!r} does not exist in the output folder: {line}"


# --- every row says which way its limit works


@pytest.mark.slow
def test_every_check_row_states_its_comparison(design, plate_checks):
    report = json.loads((design / "report.json").read_text())
    stable = ["name", "status", "value", "limit", "unit", "source", "detail", "axis", "passed"]
    for c in report["checks"]:
        assert list(c)[1:10] == stable, c  # "part" first, the old keys kept in their order
        assert c["comparison"] in COMPARISONS, c
        assert bool(c["comparison"]) is (c["limit"] is not None), c
    rows = {(c["part"], c["name"]): c for c in report["checks"]}
    assert rows[("internal_structure", "wall thickness")]["comparison"] == ">="
    assert rows[("internal_structure", "overhangs")]["comparison"] == "<="
    seat = rows[("mold", "collar seat gap floor_inner")]
    assert seat["comparison"] == "within" and 0 < seat["tolerance"] < seat["limit"]
    md = (design / "report.md").read_text()
    table = md.split("## Printability checks")[1].split("\n## ")[0]
    assert "| part | check | status | value | rule | limit | source |" in table
    assert re.search(r"\| internal_structure \| slit between layers \| pass \| [\d.]+ mm \| >= "
                     r"\| 0\.5 mm \|", table)
    assert re.search(r"\| mold \| collar seat gap floor_inner \| pass \| [\d.]+ mm \| within "
                     r"\+-[\d.e-]+ \| 0\.15 mm \|", table)
    for data in plate_checks.values():
        assert all(c["comparison"] in COMPARISONS for c in data["checks"])


def test_the_text_table_shows_the_comparison():
    text = format_results(check_mesh(_cup(), material="grey-resin", voxel_pitch_mm=0.25))
    header, *rows = text.splitlines()
    assert header.split()[:6] == ["check", "status", "value", "rule", "limit", "unit"]
    wall = next(r for r in rows if r.startswith("wall thickness"))
    assert wall.split()[4:6] == [">=", "0.4"]  # name (two words), status, value, rule, limit
    cups = next(r for r in rows if r.startswith("cups "))
    assert cups.split()[3:5] == ["<=", "1"]
