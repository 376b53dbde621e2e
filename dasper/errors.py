"""dasper's errors: a kind per failure, each with its exit code (the CLI, dasper.cli.exits, reports
them in one line on stderr).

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
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

EXIT_OK = 0
EXIT_CHECK_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_NUMERICAL = 3
EXIT_INTERNAL = 70  # EX_SOFTWARE
EXIT_IOERR = 74  # EX_IOERR
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it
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


def prefixed(text: str, option_of: dict[str, str]) -> str:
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
        raise InputError(prefix + prefixed(one_line(exc), option_of or {})) from None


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
    ("dasper.model.stiffness", "UnreachableTarget"): InputError,
    ("dasper.model.frame", "FrameSolveError"): NumericalError,
    ("dasper.model.solid", "SolidSolveError"): NumericalError,
    ("dasper.model.solid", "SolidMeshError"): NumericalError,
    ("dasper.cad.lattice", "LatticeBuildError"): NumericalError,
    ("dasper.cad.exchange", "MeshFileError"): InputError,
    ("dasper.cad.exchange", "OutputExistsError"): InputError,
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


def repeat_interrupt() -> None:
    # only while the interrupt is pending: the handler clears it when the command ends, and a
    # process that runs more than one command (a test runner, a script) must not get
    # interrupts meant for an earlier one
    try:
        while InterruptState.requested:
            time.sleep(InterruptState.REPEAT_S)
            if InterruptState.armed and InterruptState.requested:
                _thread.interrupt_main()  # runs the handler (dasper.cli.exits) in the main thread
    finally:
        InterruptState.repeater = None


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
