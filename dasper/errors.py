"""How the CLI reports bad input: one line on stderr, exit code 2, never a traceback."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import Any

import click

EXIT_OK = 0
EXIT_CHECK_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 70  # EX_SOFTWARE: a bug in dasper, reported in one line


class InputError(click.ClickException):
    """Bad input or an unreachable target: reported as one line, exit code 2."""

    exit_code = EXIT_BAD_INPUT

    def show(self, file: Any = None) -> None:
        click.echo(f"error: {self.format_message()}", err=True)


def one_line(message: str) -> str:
    return " ".join(str(message).split())


def reports_bad_input(option_of: dict[str, str] | None = None) -> Callable:
    """Decorate a click command so a ValueError from the library becomes an InputError.

    `option_of` maps a library parameter name (as the ValueError text starts) to the CLI option
    that sets it, so the message names what the user typed: "--d1: d1_mm must be > 0 (got -1)".
    """
    names = option_of or {}

    def wrap(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def run(*args: Any, **kwargs: Any) -> Any:
            try:
                return fn(*args, **kwargs)
            except InputError:
                raise
            except (ValueError, OSError) as exc:
                text = one_line(str(exc))
                for param, option in names.items():
                    if text.startswith(param):
                        text = f"{option}: {text}"
                        break
                raise InputError(text) from None

        return run

    return wrap


class OneLineGroup(click.Group):
    """A click group whose errors print one line (click prints usage + hint + error).

    Usage errors and InputError exit 2; a bug exits 70 with one line, or re-raises with its
    traceback when DASPER_DEBUG is set.
    """

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.exceptions.Abort:
            click.echo("error: aborted", err=True)
            sys.exit(EXIT_BAD_INPUT)
        except InputError as exc:
            exc.show()
            sys.exit(EXIT_BAD_INPUT)
        except click.ClickException as exc:
            click.echo(f"error: {one_line(exc.format_message())}", err=True)
            sys.exit(EXIT_BAD_INPUT)
        except Exception as exc:
            if os.environ.get("DASPER_DEBUG"):
                raise
            click.echo(f"internal error: {type(exc).__name__}: {one_line(str(exc))} "
                       "(set DASPER_DEBUG=1 for the traceback)", err=True)
            sys.exit(EXIT_INTERNAL)
        sys.exit(rv if isinstance(rv, int) else EXIT_OK)
