"""Long work shows progress on stderr (a click bar with an estimate per task), silent under
--quiet/--json; the model layer only emits steps (dasper.model.progress)."""

from __future__ import annotations

import io
import math

import pytest
from click.testing import CliRunner

from dasper.cli import main
from dasper.cli.console import Console
from dasper.model.progress import Step, emit, reporting


def test_a_step_is_its_fraction_clamped():
    assert Step("t", 1, 4).fraction == 0.25
    assert Step("t", 5, 4).fraction == 1.0 and Step("t", -1, 4).fraction == 0.0
    assert Step("t", 0, 0).fraction == 1.0  # an empty task is done


def test_emit_reaches_the_blocks_callback_and_an_explicit_one_first():
    seen, mine = [], []
    emit(None, "nobody listens")  # no callback: nothing happens, no error
    with reporting(seen.append):
        emit(None, Step("a", 1, 2))
        emit(mine.append, "line")
    emit(None, "after the block")
    assert seen == [Step("a", 1, 2)] and mine == ["line"]


def _console_output(quiet: bool, monkeypatch) -> str:
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    import click

    monkeypatch.setattr(click.utils, "_default_text_stderr", lambda: err)
    with Console(quiet) as say:
        say("[1/2] stage")
        for k in range(11):
            say(Step("solid FE: CG solve", k, 10, estimate_s=3.0))
        say("[2/2] next")
    return err.getvalue()


def test_console_draws_each_task_once_in_a_log_and_nothing_when_quiet(monkeypatch):
    text = _console_output(False, monkeypatch)
    assert "[1/2] stage" in text and "[2/2] next" in text
    # not a terminal: click prints the bar's label (with the estimate) once, no bar frames
    assert text.count("solid FE: CG solve (estimate 3 s)") == 1
    assert text.index("[1/2] stage") < text.index("solid FE: CG solve") < text.index("[2/2]")
    assert _console_output(True, monkeypatch) == ""


@pytest.mark.slow
def test_the_solid_fe_reports_its_stages_as_steps():
    pytest.importorskip("skfem")
    pytest.importorskip("tetgen")
    from dasper.cad import kernel
    from dasper.cad.refine import split_edges_to_length
    from dasper.model import solid

    v, f = split_edges_to_length(*kernel.arrays(kernel.cylinder(4.0, 0.5, segments=12)), 0.5)
    steps: list = []
    res = solid.solid_stiffness_of_surface(v, f, mesh_size_mm=0.5, order=1, progress=steps.append)
    assert math.isfinite(res.stiffness_N_per_m) and res.converged
    tasks = [s.task for s in steps if isinstance(s, Step)]
    assert tasks[:2] == ["solid FE: TetGen mesh"] * 2
    assert "solid FE: assemble" in tasks
    mesh_steps = [s for s in steps if s.task == "solid FE: TetGen mesh"]
    assert mesh_steps[0].estimate_s is not None and mesh_steps[0].estimate_s > 0
    assert [s.fraction for s in mesh_steps] == [0.0, 1.0]


def test_a_coupon_pull_names_its_task_on_stderr_and_json_is_silent():
    args = ["coupon", "--d", "1.11", "--radius-mm", "5", "--layers", "4", "--stroke-mm", "2",
            "--step-mm", "1"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert res.stderr.count("coupon pull to 2 mm") == 1
    res = CliRunner().invoke(main, [*args, "--json"])
    assert res.exit_code == 0 and res.stderr == ""
