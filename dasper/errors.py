"""dasper's errors and how the CLI reports them: one line on stderr, an exit code per kind.

Exit codes (README "Exit codes", docs/spec.md):

====  =============================================================================
0     done
1     done, but a printability check failed or a model state is invalid (printed)
2     bad input: a value outside its range, a broken rule, an unreachable target
3     numerical failure: a method did not converge on input inside the ranges
70    a bug in dasper (EX_SOFTWARE); DASPER_DEBUG=1 shows the traceback
74    the environment: a file or folder could not be read or written (EX_IOERR)
130   interrupted (Ctrl-C); nothing is left behind
143   terminated (SIGTERM), 129 hung up (SIGHUP): as Ctrl-C, 128 + the signal's number
====  =============================================================================

Only dasper's own error kinds map to 2, 3 and 74. Library errors are classified where they are
raised from what the user typed (`user_parameters`), where a file is written (`writing`), or
where a numerical method runs (`numerical`); anything else is a bug.
"""

from __future__ import annotations

import _thread
import contextlib
import errno
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import click

EXIT_OK = 0
EXIT_CHECK_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_NUMERICAL = 3
EXIT_INTERNAL = 70  # EX_SOFTWARE
EXIT_IOERR = 74  # EX_IOERR
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it
#: the signals a command stops on as on Ctrl-C: the partial output removed, one line, exit
#: 128 + the signal's number (names: SIGHUP does not exist on Windows)
STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


class DasperError(Exception):
    """Base of the errors dasper reports as themselves; `exit_code` says which kind."""

    exit_code = EXIT_INTERNAL
    label = "error"

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message))

    @property
    def message(self) -> str:
        return str(self)


class InputError(DasperError, ValueError):
    """Bad input or an unreachable target: exit 2. A ValueError too, so library callers that
    catch ValueError from parameter validation keep working."""

    exit_code = EXIT_BAD_INPUT


class EnvError(DasperError):
    """The environment refused: a file or folder could not be read or written (exit 74)."""

    exit_code = EXIT_IOERR

    @classmethod
    def of(cls, exc: OSError, path: Any = None) -> EnvError:
        """From an OSError: names the path and what the system said."""
        reason = exc.strerror or errno.errorcode.get(exc.errno or 0) or str(exc)
        if exc.filename is not None:
            return cls(f"cannot write or read {exc.filename}: {reason}")
        if path is not None and str(path) not in reason:
            return cls(f"{path}: {reason}")
        return cls(reason)


class NumericalError(DasperError, ArithmeticError):
    """A numerical method failed on input inside the documented ranges (exit 3): a limit of the
    model, not of the input. The message says which method and why."""

    exit_code = EXIT_NUMERICAL


def one_line(message: Any) -> str:
    return " ".join(str(message).split())


def _prefixed(text: str, option_of: dict[str, str]) -> str:
    for param, option in option_of.items():
        if text.startswith(param):
            return f"{option}: {text}"
    return text


@contextlib.contextmanager
def user_parameters(option_of: dict[str, str] | None = None, prefix: str = "") -> Iterator[None]:
    """Around the construction of model parameters from what the user typed: their
    ValueError (the dataclasses' self-validation) is bad input, named by the CLI option.

    `option_of` maps a library parameter name (as the message starts) to the option that sets
    it, so the message names what the user typed: "--d1: d1_mm must be > 0 (got -1)".
    """
    try:
        yield
    except DasperError:
        raise
    except ValueError as exc:
        raise InputError(prefix + _prefixed(one_line(exc), option_of or {})) from None


@contextlib.contextmanager
def writing(path: Any) -> Iterator[None]:
    """Around writing the outputs at `path`: an OSError is the environment's (exit 74)."""
    try:
        yield
    except OSError as exc:
        raise EnvError.of(exc, path) from None


@contextlib.contextmanager
def numerical(method: str, *kinds: type[BaseException]) -> Iterator[None]:
    """Around a numerical method whose own failure types are `kinds`: they become a
    NumericalError naming the method."""
    try:
        yield
    except DasperError:
        raise
    except kinds as exc:
        raise NumericalError(f"{method}: {one_line(exc)}") from None


#: the model's and cad's own error types, by module, and the kind each is: an UnreachableTarget
#: is a target no printable design meets (bad input); the rest are numerical failures
_FOREIGN_KINDS = {
    ("model.stiffness", "UnreachableTarget"): InputError,
    ("model.frame", "FrameSolveError"): NumericalError,
    ("model.solid", "SolidSolveError"): NumericalError,
    ("model.solid", "SolidMeshError"): NumericalError,
    ("cad.lattice", "LatticeBuildError"): NumericalError,
    ("cad.exchange", "MeshFileError"): InputError,
    ("cad.exchange", "OutputExistsError"): InputError,
}


def classify(exc: BaseException) -> DasperError | None:
    """dasper's kind of `exc`, when it is dasper's or one of the project's own error types."""
    if isinstance(exc, DasperError):
        return exc
    for (module, name), kind in _FOREIGN_KINDS.items():
        mod = sys.modules.get(module)  # not imported: exc cannot be of its types
        cls = getattr(mod, name, None) if mod is not None else None
        if cls is not None and isinstance(exc, cls):
            return kind(one_line(exc))
    return None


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
                raise type(kind)(_prefixed(kind.message, names)) from None

        return run

    return wrap


class InterruptState:
    """Ctrl-C's state (and SIGTERM's and SIGHUP's, which stop a command the same way). Some
    libraries swallow a KeyboardInterrupt (trimesh wraps any BaseException of its optional
    imports), so inside a stage (`interruptible`) the interrupt is raised again every REPEAT_S
    until it gets out, and once more at the stage's end."""

    REPEAT_S = 0.25
    requested = False
    armed = 0  # depth of `interruptible` blocks running
    repeater: threading.Thread | None = None
    # the first signal the command in the main thread got (only there are signals handled);
    # kept after it ends, for its report, until the next command starts
    signum: int | None = None


def _repeat_interrupt() -> None:
    # only while the interrupt is pending: the handler clears it when the command ends, and a
    # process that runs more than one command (a test runner, a script) must not get
    # interrupts meant for an earlier one
    try:
        while InterruptState.requested:
            time.sleep(InterruptState.REPEAT_S)
            if InterruptState.armed and InterruptState.requested:
                _thread.interrupt_main()  # runs _on_signal in the main thread
    finally:
        InterruptState.repeater = None


def _on_signal(signum: int, frame: Any) -> None:
    first = not InterruptState.requested
    InterruptState.requested = True
    if first:  # a repeat (the repeater's, or a second signal) does not change what stopped it
        InterruptState.signum = signum
    if InterruptState.armed:
        if InterruptState.repeater is None:
            InterruptState.repeater = threading.Thread(target=_repeat_interrupt, daemon=True)
            InterruptState.repeater.start()
        raise KeyboardInterrupt
    if first:
        raise KeyboardInterrupt
    # a repeat outside a stage: the first interrupt is being cleaned up after; let it finish


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """A block that Ctrl-C stops within REPEAT_S even if a library swallows the interrupt.
    Keep clean-up code (removing partial output) outside it."""
    InterruptState.armed += 1
    try:
        yield
        if InterruptState.requested:  # swallowed inside and never raised again: honour it now
            raise KeyboardInterrupt
    finally:
        InterruptState.armed -= 1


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
