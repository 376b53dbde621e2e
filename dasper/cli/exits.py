"""How the `dasper` command reports an error and a stop: one line on stderr, the exit code of
its kind (dasper.errors), Ctrl-C, SIGTERM and SIGHUP handled alike (the partial output removed,
128 + the signal's number)."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any

import click

from dasper.errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_OK,
    DasperError,
    InterruptState,
    classify,
    one_line,
    prefixed,
    repeat_interrupt,
)

#: the signals a command stops on as on Ctrl-C: the partial output removed, one line, exit
#: 128 + the signal's number (names: SIGHUP does not exist on Windows)
STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")



def reports_bad_input(option_of: dict[str, str] | None = None) -> Callable:
    """Decorate a click command so the project's own error types (`classify`) are reported by
    kind, the message naming the CLI option: "--stiffness: out of reach ..."."""
    names = option_of or {}

    def wrap(fn: Callable) -> Callable:
        import functools

        @functools.wraps(fn)
        def run(*args: Any, **kwargs: Any) -> Any:
            try:
                return fn(*args, **kwargs)
            except DasperError:
                raise
            except Exception as exc:
                kind = classify(exc)
                if kind is None:
                    raise
                raise type(kind)(prefixed(kind.message, names)) from None

        return run

    return wrap


def _on_signal(signum: int, frame: Any) -> None:
    first = not InterruptState.requested
    InterruptState.requested = True
    if first:  # a repeat (the repeater's, or a second signal) does not change what stopped it
        InterruptState.signum = signum
    if InterruptState.armed:
        if InterruptState.repeater is None:
            InterruptState.repeater = threading.Thread(target=repeat_interrupt, daemon=True)
            InterruptState.repeater.start()
        raise KeyboardInterrupt
    if first:
        raise KeyboardInterrupt
    # a repeat outside a stage: the first interrupt is being cleaned up after; let it finish



def _stop_signals() -> list[int]:
    """The STOP_SIGNALS this platform has and the caller does not ignore: a run started under
    nohup (SIGHUP ignored) or in the background of a script (SIGINT ignored) keeps running."""
    found = [getattr(signal, name) for name in STOP_SIGNALS if hasattr(signal, name)]
    return [s for s in found if signal.getsignal(s) is not signal.SIG_IGN]


@contextlib.contextmanager
def interrupt_handler() -> Iterator[None]:
    """Ctrl-C, SIGTERM and SIGHUP handled by `_on_signal` while a command runs (main thread
    only); the previous handlers are restored after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _on_signal) for s in _stop_signals()}
    InterruptState.requested = False
    InterruptState.signum = None
    try:
        yield
    finally:
        for s, handler in previous.items():
            if handler is not None:  # None: set outside Python, cannot be restored
                signal.signal(s, handler)
        InterruptState.requested = False  # handled: stops the repeater


def _signal_received() -> int | None:
    """The signal that stopped this thread's command, if one did."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return InterruptState.signum


def _stopped() -> int:
    """Say in one line which signal stopped the command; its exit code, 128 + the signal's
    number (Ctrl-C: "interrupted", 130)."""
    signum = _signal_received() or signal.SIGINT
    text = ("error: interrupted" if signum == signal.SIGINT
            else f"error: terminated ({signal.Signals(signum).name})")
    with contextlib.suppress(OSError):  # after SIGHUP the terminal may be gone
        click.echo(text, err=True)
    return 128 + signum


class OneLineGroup(click.Group):
    """A click group whose errors print one line (click prints usage + hint + error) and exit
    with the code of their kind (module docstring)."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        code = self._run(args, kwargs)
        sys.exit(code)

    def _run(self, args: Any, kwargs: Any) -> int:
        try:
            with interrupt_handler():
                rv = super().main(*args, **kwargs)
                if InterruptState.requested:  # swallowed by a library and never raised again
                    raise KeyboardInterrupt
        except click.exceptions.Exit as exc:
            return exc.exit_code
        except (click.exceptions.Abort, KeyboardInterrupt):
            return _stopped()
        except click.ClickException as exc:
            click.echo(f"error: {one_line(exc.format_message())}", err=True)
            return EXIT_BAD_INPUT
        except Exception as exc:
            if _signal_received() is not None:  # an error of the stop itself (a child
                return _stopped()  # killed by the same signal): the signal is the news
            kind = classify(exc)
            if kind is not None:
                click.echo(f"error: {kind.message}", err=True)
                return kind.exit_code
            if os.environ.get("DASPER_DEBUG"):
                raise
            click.echo(f"internal error: {type(exc).__name__}: {one_line(exc)} "
                       "(set DASPER_DEBUG=1 for the traceback)", err=True)
            return EXIT_INTERNAL
        return rv if isinstance(rv, int) else EXIT_OK
