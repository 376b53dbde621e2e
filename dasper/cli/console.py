"""What a command shows on stderr while it works: stage lines, and a progress bar with an
estimate (click's) for each long task that reports `dasper.model.progress.Step`s. Silent under
--quiet and --json. click draws the bar only on a terminal; in a log it prints the task's
label once, so a piped run still says what it is doing."""

from __future__ import annotations

import sys
from typing import Any

import click

from dasper.model.progress import Step

#: the bar's resolution (click counts whole items)
_UNITS = 1000


class Console:
    """A `dasper.model.progress.Progress` callback that writes to stderr: call it with a line or a
    Step. Use as a context manager so an open bar is closed when the command ends."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self._bar: Any = None
        self._task: str | None = None
        self._shown = 0

    def __call__(self, item: str | Step) -> None:
        if self.quiet:
            return
        if isinstance(item, Step):
            self._step(item)
        else:
            self.close()
            click.echo(item, err=True)

    def _step(self, step: Step) -> None:
        if step.task != self._task:
            self.close()
            label = step.task
            if step.estimate_s is not None:
                label += f" (estimate {step.estimate_s:.0f} s)"
            self._bar = click.progressbar(length=_UNITS, label=label, file=sys.stderr,
                                          show_eta=True, show_percent=True)
            self._bar.__enter__()
            self._task, self._shown = step.task, 0
        target = round(step.fraction * _UNITS)
        if target > self._shown:
            self._bar.update(target - self._shown)
            self._shown = target
        if self._shown >= _UNITS:
            self.close()

    def close(self) -> None:
        """Finish and close the open bar, if any."""
        if self._bar is not None:
            self._bar.__exit__(None, None, None)
            self._bar, self._task = None, None

    def __enter__(self) -> Console:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
