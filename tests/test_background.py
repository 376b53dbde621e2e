"""The background job of `dasper design` (dasper/background.py): its answer or its error comes
back as itself, in a forked child and in the serial fallback alike; an error in the child is
the command's one-line error with its exit code; nothing is left behind."""

from __future__ import annotations

import errno
import os
import time

import pytest
from click.testing import CliRunner

from dasper.background import Background, parallel_possible
from dasper.cli import main
from dasper.errors import EnvError

MODES = [False, pytest.param(True, marks=pytest.mark.skipif(
    not parallel_possible(), reason="no fork or one CPU"))]


def _echo(inbox):
    first, second = inbox(), inbox()
    return {"pid": os.getpid(), "got": [first, second]}


@pytest.mark.parametrize("parallel", MODES)
def test_the_answer_comes_back_with_what_was_sent_in_order(parallel):
    bg = Background(_echo, parallel=parallel)
    bg.send([1.5, "two"])
    bg.send({"three": 3})
    answer = bg.result()
    assert answer["got"] == [[1.5, "two"], {"three": 3}]
    assert (answer["pid"] != os.getpid()) == parallel


def _all(inbox):
    return [inbox() for _ in range(12)]


@pytest.mark.parametrize("parallel", MODES)
def test_large_and_small_messages_arrive_whole_and_in_order(parallel):
    # each message is written by its own thread; a large one fills the pipe many times over,
    # so a small one sent after it must wait for it (`dasper design` sends a path, then meshes)
    import numpy as np

    bg = Background(_all, parallel=parallel)
    sent = [np.arange(300_000.0) * i if i % 3 == 0 else f"small {i}" for i in range(12)]
    for obj in sent:
        bg.send(obj)
    got = bg.result()
    assert [type(g) for g in got] == [type(x) for x in sent]
    assert all(np.array_equal(g, x) if isinstance(x, np.ndarray) else g == x
               for g, x in zip(got, sent, strict=True))


def _fails(inbox):
    raise EnvError(f"cannot write or read {inbox()}: No space left on device")


@pytest.mark.parametrize("parallel", MODES)
def test_an_error_comes_back_as_itself(parallel):
    bg = Background(_fails, parallel=parallel)
    bg.send("/some/where.png")
    with pytest.raises(EnvError, match=r"cannot write or read /some/where\.png: No space"):
        bg.result()


def _unpicklable_error(inbox):
    class Local(Exception):  # a class pickle cannot find by name
        pass

    raise Local("made inside")


def test_an_error_that_does_not_pickle_is_still_named():
    if not parallel_possible():
        pytest.skip("no fork or one CPU")
    bg = Background(_unpicklable_error, parallel=True)
    with pytest.raises(RuntimeError, match="Local: made inside"):
        bg.result()


def _sleeps(inbox):
    time.sleep(60)


def test_cancel_stops_the_child_at_once():
    if not parallel_possible():
        pytest.skip("no fork or one CPU")
    bg = Background(_sleeps, parallel=True)
    pid = bg.pid
    t0 = time.monotonic()
    bg.cancel()
    assert time.monotonic() - t0 < 5.0
    with pytest.raises(ChildProcessError):  # reaped: no zombie left
        os.waitpid(pid, os.WNOHANG)


@pytest.mark.slow
def test_a_picture_that_cannot_be_written_fails_the_design_as_one_line_74(tmp_path, monkeypatch):
    # the section picture is drawn in the child: its error must be the command's, named path,
    # exit 74, and the staged folder gone
    import dasper.report

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp_path / "x.png"))

    monkeypatch.setattr(dasper.report, "render_meshes_png", full_disk, raising=False)
    monkeypatch.setattr("dasper.render.render_meshes_png", full_disk)
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["design", "--tolerance-mm", "0.2", "-o", str(out),
                                    "--quiet"])
    assert res.exit_code == 74, res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("error")]
    assert len(lines) == 1 and "No space left on device" in lines[0], res.output
    assert str(tmp_path) in lines[0]
    assert "Traceback" not in res.output
    assert list(tmp_path.iterdir()) == []
