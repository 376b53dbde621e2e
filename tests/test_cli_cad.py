"""`dasper lattice` and `dasper check` through click's runner."""

from __future__ import annotations

import json

import pytest
import trimesh
from click.testing import CliRunner

from dasper.cli import main


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_lattice_writes_stl_and_prints_checks(tmp_path):
    out = tmp_path / "a.stl"
    res = _run("lattice", "--d1", 1.5, "--d2", 2.0, "--layers", 3, "--tolerance-mm", 0.05,
               "-o", out)
    assert res.exit_code == 0, res.output
    assert "n 3" in res.output and "overall:" in res.output
    mesh = trimesh.load(out)
    assert mesh.is_volume


@pytest.mark.slow
def test_lattice_default_is_the_paper_actuator(tmp_path):
    out = tmp_path / "a.3mf"
    res = _run("lattice", "-o", out)
    assert res.exit_code == 0, res.output
    assert "n 16" in res.output and "L 50 mm" in res.output
    assert out.stat().st_size > 0


def test_lattice_bad_input_is_one_line_exit_2(tmp_path):
    for args, needle in (
        (("--d1", 0.3), "--d1"),
        (("--layers", 3, "--length-mm", 20), "--layers"),
        (("--tolerance-mm", 0), "--tolerance-mm"),
        (("--d2", 2.3, "--radius-mm", 5, "--layers", 4), "--d2"),
    ):
        res = _run("lattice", *args, "-o", tmp_path / "x.stl")
        assert res.exit_code == 2, res.output
        assert res.output.count("\n") == 1 and needle in res.output
    res = _run("lattice", "--layers", 2, "-o", tmp_path / "x.obj")
    assert res.exit_code == 2 and res.output.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_check_good_file_json(tmp_path):
    out = tmp_path / "a.stl"
    assert _run("lattice", "--layers", 2, "--tolerance-mm", 0.1, "-o", out).exit_code == 0
    res = _run("check", out, "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    names = {c["name"] for c in data["checks"]}
    assert {"watertight", "one body", "wall thickness", "cups", "resin volume"} <= names
    assert all(set(c) >= {"status", "value", "limit", "unit", "source"} for c in data["checks"])


def test_check_broken_file_exits_1(tmp_path):
    box = trimesh.creation.box((10, 10, 10))
    holed = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    path = tmp_path / "holed.stl"
    holed.export(path)
    res = _run("check", path)
    assert res.exit_code == 1
    assert "watertight" in res.output and "fail" in res.output


def test_check_missing_or_unreadable_file_exits_2(tmp_path):
    res = _run("check", tmp_path / "nope.stl")
    assert res.exit_code == 2 and res.output.count("\n") == 1
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"\x00\x01garbage" * 3)
    res = _run("check", junk)
    assert res.exit_code == 2 and res.output.count("\n") == 1
    res = _run("check", tmp_path / "a.stl", "--material", "unobtainium")
    assert res.exit_code == 2
