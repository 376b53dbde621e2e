"""`dasper mold` through click's CliRunner."""

import json

import pytest
from click.testing import CliRunner

from dasper.cli import main


def run(*args):
    return CliRunner().invoke(main, ["mold", *args])


@pytest.mark.slow
@pytest.mark.parametrize(("d1", "d2"), [("1.5", "2.0"), ("1.0", "2.0")])
def test_mold_writes_the_paper_designs(tmp_path, d1, d2):
    out = tmp_path / "m"
    res = run("--d1", d1, "--d2", d2, "--tolerance-mm", "0.1", "-o", str(out))
    assert res.exit_code == 0, res.output
    for f in ("mold_half_1.stl", "mold_half_2.stl", "center_pin.stl", "plate_grey-resin.3mf",
              "mold_section.png", "mold.json"):
        assert (out / f).is_file(), f
    info = json.loads((out / "mold.json").read_text())
    assert all(c["passed"] for c in info["checks"])
    assert info["actuator"]["d1_mm"] == float(d1)
    assert f"{info['part_a_g']:.1f} g part A" in res.stdout
    assert "checks: " in res.stdout and "passed" in res.stdout


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--ri-mm", "10.5"], "--ro-mm"),
        (["--cap-mm", "0.5"], "--cap-mm"),
        (["--ri-mm", "6"], "--radius-mm"),
        (["--tolerance-mm", "-1"], "--tolerance-mm"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, option):
    res = run(*args, "-o", str(tmp_path / "x"))
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {option}")
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_failed_check_exits_1_and_names_it(tmp_path):
    res = run("--ro-mm", "9.5", "--tolerance-mm", "0.2", "-o", str(tmp_path / "x"))
    assert res.exit_code == 1
    assert "check failed: worst-case cover outside" in res.stderr
