"""Ctrl-C inside a stage whose library swallows the KeyboardInterrupt (trimesh wraps any
BaseException of its optional imports): dasper.errors raises it again every REPEAT_S until it
gets out, so the stage stops at once instead of running to its end."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from dasper.cli.exits import interrupt_handler
from dasper.errors import InterruptState, interruptible

#: how long the swallowing "library" would run if nobody raised the interrupt again: far past
#: REPEAT_S (0.25 s) so a loaded machine cannot blur the two outcomes
LIBRARY_RUN_S = 20.0


def swallowing_library(stop: threading.Event) -> int:
    """Work that catches the first KeyboardInterrupt and carries on, as a careless library
    does; returns how many it swallowed."""
    swallowed = 0
    deadline = time.monotonic() + LIBRARY_RUN_S
    while time.monotonic() < deadline and not stop.is_set():
        try:
            time.sleep(0.01)
        except KeyboardInterrupt:
            swallowed += 1
            if swallowed > 1:
                raise
    return swallowed


def interrupted_stage() -> float:
    """Ctrl-C 0.2 s into a command whose stage runs the swallowing library; the seconds until
    the KeyboardInterrupt got out (it must get out)."""
    stop = threading.Event()
    threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
    t0 = time.monotonic()
    try:
        with interrupt_handler(), pytest.raises(KeyboardInterrupt):
            with interruptible():
                swallowing_library(stop)
    finally:
        stop.set()
    return time.monotonic() - t0


def test_a_swallowed_ctrl_c_is_raised_again_within_the_stage():
    elapsed_s = interrupted_stage()
    # the first interrupt was swallowed, the repeat got out: well before the library's end
    assert elapsed_s < LIBRARY_RUN_S / 2, elapsed_s
    assert InterruptState.armed == 0


@pytest.mark.slow
def test_the_repeater_stops_when_the_command_ends():
    """After the interrupted command the repeater must not go on interrupting the next one
    in the same process (CliRunner tests, scripts): it stops once the interrupt is handled."""
    interrupted_stage()
    deadline = time.monotonic() + 10 * InterruptState.REPEAT_S
    while InterruptState.repeater is not None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert InterruptState.repeater is None
    # a later stage runs undisturbed
    with interrupt_handler(), interruptible():
        time.sleep(3 * InterruptState.REPEAT_S)
