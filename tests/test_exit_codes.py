"""Exit codes by error kind, the same in every command (dasper/errors.py): 2 bad input, 3 a
numerical failure, 74 the environment, 130 Ctrl-C (143 SIGTERM, 129 SIGHUP), 70 only a bug;
every number checked at the boundary against one table of ranges shared by the spec and the
CLI."""

from __future__ import annotations

import errno
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from dasper import errors
from dasper.cli import all_commands, exits, main
from dasper.cli.options import Quantity
from dasper.spec import RANGES, SCHEMA, SpecError, parse

EXAMPLES = Path(__file__).parent.parent / "examples"
QUICK_DESIGN = ["design", "--quiet", "--set", "lattice.layers=3",
                "--set", 'output.parts=["lattice"]']


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line_error(res) -> str:
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.output
    return lines[0]


# --- the kinds


def test_the_kinds_and_their_codes():
    assert errors.InputError("x").exit_code == 2
    assert errors.NumericalError("x").exit_code == 3
    assert errors.EnvError("x").exit_code == 74
    assert isinstance(errors.InputError("x"), ValueError)  # library callers keep working
    assert isinstance(SpecError("x"), errors.InputError)
    assert errors.classify(KeyError("x")) is None  # not ours: a bug


def test_a_library_value_error_that_is_not_input_is_a_bug(tmp_path, monkeypatch):
    # before: every ValueError became "bad input" (exit 2)
    import dasper.cad.lattice

    def broken(*args, **kwargs):
        raise ValueError("an internal inconsistency")

    monkeypatch.setattr(dasper.cad.lattice, "build_lattice", broken)
    res = run("lattice", "--layers", 2, "-o", tmp_path / "a.stl")
    assert res.exit_code == 70
    assert one_line_error(res).startswith("internal error: ValueError")
    monkeypatch.setattr("dasper.pipeline.stage_simulate", broken)
    res = run("design", "-o", tmp_path / "d", "--quiet")
    assert res.exit_code == 70
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize("command", ["simulate", "design"])
def test_numerical_failure_exits_3(command, tmp_path, monkeypatch):
    from dasper.model.frame import FrameSolveError

    def singular(*args, **kwargs):
        raise FrameSolveError("frame stiffness is singular")

    monkeypatch.setattr("dasper.solve.estimate_stiffness", singular)
    args = (["simulate", "--d1", "1.0"] if command == "simulate"
            else [*QUICK_DESIGN, "-o", tmp_path / "d"])
    res = run(*args, "--fidelity", "frame")
    assert res.exit_code == 3, res.output
    assert "frame stiffness is singular" in one_line_error(res)
    assert list(tmp_path.iterdir()) == []


# --- the environment: exit 74 and a line naming the path, in every command


def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(args[0]) if args else None)


@pytest.mark.parametrize("command", ["design", "lattice",
                                     pytest.param("mold", marks=pytest.mark.slow)])
def test_full_disk_exits_74_naming_the_path(command, tmp_path, monkeypatch):
    # every command moves its files (os.replace) or its folder (os.rename) into place
    monkeypatch.setattr(os, "replace", _no_space)
    monkeypatch.setattr(os, "rename", _no_space)
    out = tmp_path / "out"
    args = {"design": [*QUICK_DESIGN, "-o", out],
            "lattice": ["lattice", "--layers", 2, "--tolerance-mm", 0.2, "-o", out / "x.stl"],
            "mold": ["mold", "--tolerance-mm", 0.2, "-o", out]}[command]
    if command == "lattice":
        out.mkdir()
    res = run(*args)
    assert res.exit_code == 74, res.output
    line = one_line_error(res)
    assert "No space left on device" in line and str(tmp_path) in line
    leftovers = [p for p in tmp_path.rglob("*") if p != out]
    assert leftovers == [], leftovers


@pytest.mark.slow
def test_full_disk_while_writing_a_file_exits_74(tmp_path, monkeypatch):
    monkeypatch.setattr(Path, "write_bytes", lambda self, data: _no_space(self))
    res = run("mold", "--tolerance-mm", 0.2, "-o", tmp_path / "m")
    assert res.exit_code == 74, res.output
    assert "mold_half_1.stl" in one_line_error(res)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["design", "lattice",
                                     pytest.param("mold", marks=pytest.mark.slow), "simulate"])
def test_unwritable_folder_exits_74(command, tmp_path):
    # /sys refuses new entries even to root (a read-only folder cannot be made so for root)
    where = Path("/sys/dasper-test-output")
    args = {"design": [*QUICK_DESIGN, "-o", where],
            "lattice": ["lattice", "--layers", 2, "-o", "/sys/dasper-test.stl"],
            "mold": ["mold", "--tolerance-mm", 0.2, "-o", where],
            "simulate": ["simulate", "--d1", 1.0, "--plot", where / "p.png"]}[command]
    res = run(*args)
    assert res.exit_code == 74, res.output
    assert "/sys" in one_line_error(res)


def test_a_name_too_long_exits_74_naming_it(tmp_path):
    out = tmp_path / ("n" * 256)  # one past NAME_MAX
    res = run(*QUICK_DESIGN, "-o", out)
    assert res.exit_code == 74, res.output
    assert "nnnn" in one_line_error(res)
    assert list(tmp_path.iterdir()) == []


# --- Ctrl-C: within a second, nothing left, exit 130


def _interrupt_at(marker: str, tmp_path: Path, signum: int = signal.SIGINT
                  ) -> tuple[int, float, str]:
    out = tmp_path / "out"
    with subprocess.Popen(
            [sys.executable, "-c", "from dasper.cli import main; main()", "design", "-o",
             str(out)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True) as proc:
        assert proc.stderr is not None
        seen = ""
        while marker not in seen:
            line = proc.stderr.readline()
            assert line, f"ended before {marker!r}: {seen}"
            seen += line
        t0 = time.monotonic()
        proc.send_signal(signum)
        rest = proc.stderr.read()
        proc.wait(timeout=60)
    return proc.returncode, time.monotonic() - t0, seen + rest


# from the lattice stage on, the pictures are drawn in a forked child (dasper/background.py):
# it must be stopped too, before the staged folder is removed
@pytest.mark.slow
@pytest.mark.parametrize("marker", ["[1/6] solve ...", "[3/6] lattice ...", "[4/6] mold ...",
                                    "[5/6] checks ..."])
def test_ctrl_c_stops_at_once_leaves_nothing_exits_130(marker, tmp_path):
    # the lattice stage's first import (trimesh) swallowed the interrupt before
    code, seconds, stderr = _interrupt_at(marker, tmp_path)
    assert code == 130, stderr
    assert stderr.strip().endswith("error: interrupted")
    assert "Traceback" not in stderr
    assert list(tmp_path.iterdir()) == []
    # a second on a quiet machine (the repeat interval is 0.25 s); loaded CI machines are
    # slower, so only a hang or a run to the end fails here
    assert seconds < 5.0, seconds


# SIGTERM (kill, a service manager, a batch system) and SIGHUP (the terminal closed) stop a run
# as Ctrl-C does; the exit code is a shell's for that signal: 128 + its number
@pytest.mark.slow
@pytest.mark.parametrize(("signum", "marker"), [
    (signal.SIGTERM, "[1/6] solve ..."), (signal.SIGTERM, "[4/6] mold ..."),
    (signal.SIGHUP, "[3/6] lattice ..."), (signal.SIGHUP, "[5/6] checks ...")],
    ids=lambda v: v.name if isinstance(v, signal.Signals) else v.split()[1])
def test_sigterm_and_sighup_stop_leave_nothing_exit_128_plus_signum(signum, marker, tmp_path):
    code, seconds, stderr = _interrupt_at(marker, tmp_path, signum)
    assert code == 128 + signum, stderr
    assert stderr.strip().splitlines()[-1] == f"error: terminated ({signum.name})"
    assert "Traceback" not in stderr
    assert list(tmp_path.iterdir()) == []
    assert seconds < 5.0, seconds


def test_a_signal_the_caller_ignores_stays_ignored():
    """nohup ignores SIGHUP so the run outlives the terminal: dasper must not undo that."""
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        with exits.interrupt_handler():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            assert callable(signal.getsignal(signal.SIGTERM))  # handled
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored
    finally:
        signal.signal(signal.SIGHUP, previous)


# --- ranges: one table, the same in the spec and the CLI, checked at the boundary


# CLI option -> the spec key it stands for
SAME_QUANTITY = {
    ("lattice", "d1_mm"): ("target", "d1_mm"),
    ("lattice", "radius_mm"): ("lattice", "radius_mm"),
    ("lattice", "angle_deg"): ("lattice", "alpha_deg"),
    ("lattice", "layers"): ("lattice", "layers"),
    ("lattice", "length_mm"): ("actuator", "L_mm"),
    ("lattice", "tolerance_mm"): ("printer", "tolerance_mm"),
    ("mold", "ri_mm"): ("actuator", "ri_mm"),
    ("mold", "ro_mm"): ("actuator", "ro_mm"),
    ("mold", "cap_mm"): ("actuator", "cap_mm"),
    ("simulate", "E_mpa"): ("materials", "resin_E_MPa"),
    ("simulate", "poisson"): ("materials", "resin_poisson"),
    ("solve", "bend_angle_deg"): ("target", "bend_angle_deg"),
    ("solve", "bend_radius_mm"): ("target", "bend_radius_mm"),
    ("solve", "stiffness"): ("target", "stiffness_N_per_m"),
    ("design", "d2_mm"): ("target", "d2_mm"),
    ("design", "tolerance_mm"): ("printer", "tolerance_mm"),
}


def test_every_numeric_option_has_a_range_and_shares_the_specs():
    for name, cmd in all_commands().items():
        for p in cmd.params:
            if isinstance(p, click.Option) and p.type in (click.FLOAT, click.INT):
                pytest.fail(f"{name} {p.opts[0]} is an unbounded number")
    for (cmd, param), (section, key) in SAME_QUANTITY.items():
        p = next(p for p in all_commands()[cmd].params if p.name == param)
        assert isinstance(p.type, Quantity), (cmd, param)
        assert p.type.range is RANGES[SCHEMA[section][key].range], (cmd, param, section, key)


@pytest.mark.parametrize("name", sorted(RANGES))
def test_each_range_bounds_the_spec_at_its_ends(name):
    rng = RANGES[name]
    keys = [(s, k) for s, keys in SCHEMA.items() for k, key in keys.items() if key.range == name]
    if not keys:
        pytest.skip(f"{name}: a CLI-only quantity")
    section, key = keys[0]
    kind = SCHEMA[section][key].kind

    def spec_of(v):
        value = [v, v] if kind == "floats" else (int(v) if kind == "int" else v)
        return {section: {key: value}} if section else {key: value}

    for outside in [rng.low - 1e-6 if rng.low is not None else None,
                    rng.high + 1e-6 if rng.high is not None else None,
                    rng.low if rng.low_open else None, rng.high if rng.high_open else None]:
        if outside is None or (kind == "int" and outside != int(outside)):
            continue
        with pytest.raises(SpecError, match=r"must be"):
            parse(spec_of(outside))
    assert rng.violation(float("nan")) and rng.violation(float("inf"))


@pytest.mark.parametrize("args,option", [
    (["simulate", "--d1", 1, "--pressure-kpa", "1e9"], "--pressure-kpa must be <= 120"),
    (["simulate", "--d1", 1, "--pressure-kpa", "1e308"], "--pressure-kpa must be <= 120"),
    (["simulate", "--d1", 1, "--pressure-kpa", "0:1e9:1"], "--pressure-kpa must be <= 120"),
    (["simulate", "--d1", 1, "--E-mpa", "1e308"], "--E-mpa must be <= 5000"),
    (["simulate", "--d1", 1, "--ro-mm", "1e308", "--pressure-kpa", 80], "--ro-mm must be <="),
    (["solve", "--stiffness", 25, "--ro-mm", "1e308"], "--ro-mm must be <="),
    (["solve", "--pressure-kpa", 80, "--bend-radius-mm", "1e308"], "--bend-radius-mm must be"),
    (["solve", "--pressure-kpa", 80, "--tip-mm", "1e308,50"], "--tip-mm must be <= 1000"),
    (["solve", "--half-stiffness", "nan,2"], "--half-stiffness must be finite"),
    (["lattice", "--tolerance-mm", "1e308", "-o", "x.stl"], "--tolerance-mm must be <= 0.5"),
    (["lattice", "--length-mm", "1e308", "-o", "x.stl"], "--length-mm must be <= 185"),
    (["lattice", "--layers", "10001", "-o", "x.stl"], "--layers must be <= 1000"),
    (["mold", "--tolerance-mm", "1e308", "-o", "m"], "--tolerance-mm must be <= 0.5"),
    (["design", "--tolerance-mm", "1e308"], "--tolerance-mm must be <= 0.5"),
])
def test_out_of_range_is_refused_at_the_boundary_naming_the_option(args, option, tmp_path,
                                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)
    t0 = time.monotonic()
    res = run(*args)
    assert res.exit_code == 2, res.output
    assert one_line_error(res).startswith(f"error: {option}")
    assert time.monotonic() - t0 < 30  # a hang guard only: before, some ran for minutes
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [
    ["simulate", "--d1", 1, "--d2", 2, "--pressure-kpa", 120, "--E-mpa", 5000],
    ["simulate", "--d1", 1, "--d2", 2, "--pressure-kpa", 120, "--E-mpa", 0.1],
    ["solve", "--pressure-kpa", 80, "--bend-radius-mm", 1e5],
    ["solve", "--pressure-kpa", 120, "--bend-angle-deg", 360],
    ["simulate", "--d1", 1, "--pressure-kpa", 120, "--ro-mm", 72.5],
])
def test_inside_the_ranges_every_answer_comes_in_seconds(args):
    t0 = time.monotonic()
    res = run(*args)
    assert res.exit_code in (0, 1, 2), res.output  # 2: an unreachable target, said so
    assert "internal error" not in res.output
    assert time.monotonic() - t0 < 30  # a hang guard only (each is ~1 s on a quiet machine)


# --- smaller things


def test_lattice_length_error_blames_the_length(tmp_path):
    # before: --length-mm 1e308 blamed --angle-deg; now the range names the length, and a
    # length of too many layers names both
    res = run("lattice", "--length-mm", "1e308", "-o", tmp_path / "x.stl")
    assert one_line_error(res).startswith("error: --length-mm must be <= 185")
    res = run("lattice", "--length-mm", 184, "--angle-deg", 1, "--radius-mm", 5, "--d1", 0.6,
              "--d2", 0.6, "-o", tmp_path / "x.stl")
    assert res.exit_code == 2
    assert one_line_error(res).startswith("error: --length-mm/--angle-deg: layers must be")


@pytest.mark.slow
def test_renamed_options_still_work_and_warn(tmp_path):
    res = run("mold", "--ris-mm", 7.5, "--tolerance-mm", 0.2, "--out", tmp_path / "m")
    assert res.exit_code == 0, res.output
    assert "warning: --ris-mm is renamed --radius-mm" in res.stderr
    assert "warning: --out is renamed -o/--output" in res.stderr
    assert (tmp_path / "m" / "mold.json").is_file()
    res = run("mold", "--ris-mm", 6.0, "--tolerance-mm", 0.2, "-o", tmp_path / "n")
    assert res.exit_code == 2 and "--radius-mm" in res.stderr  # the alias sets the same value
    res = run("mold", "--ris-mm", "1e308", "-o", tmp_path / "p")
    assert res.exit_code == 2 and "--ris-mm must be <= 72.5" in res.stderr  # and its range


def test_examples_quote_what_the_model_predicts():
    # the comments of the paper designs' examples say what `dasper simulate` gives at 80 kPa
    for name, d1 in (("das-per-a", 1.5), ("das-per-b", 1.0)):
        text = (EXAMPLES / f"{name}.toml").read_text()
        quoted = re.search(r"([\d.]+) deg and ([\d.]+) mm elongation at 80 kPa", text)
        assert quoted, name
        assert f"--d1 {d1} --d2 2.0 --pressure-kpa 80" in text
        res = run("simulate", "--d1", d1, "--d2", 2.0, "--pressure-kpa", 80, "--json")
        state = json.loads(res.stdout)["states"][0]
        assert (f"{state['bend_angle_deg']:.1f}", f"{state['elongation_mm']:.1f}") == (
            quoted[1], quoted[2]), name
        assert "model predicts" in text or "so does our" in text  # model and paper both said


def test_unreadable_spec_is_the_environments(tmp_path, monkeypatch):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "x"\n')

    def denied(self):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(self))

    monkeypatch.setattr(Path, "read_bytes", denied)
    res = run("design", spec, "-o", tmp_path / "o")
    assert res.exit_code == 74
    assert str(spec) in one_line_error(res)
