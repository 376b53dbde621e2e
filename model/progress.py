"""How a long computation tells its caller how far it is: a `Step` (done of total, with an
estimate), passed to the same `progress` callback that hears the stage lines (text).

The model layer only emits; what a user sees (a bar on stderr, nothing under --quiet/--json)
is the command line's to decide (dasper/cli/console.py).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass


@dataclass(frozen=True)
class Step:
    """`done` of `total` units of the task `task` (e.g. CG decades, coupon mm, coupons).

    `estimate_s`, when known before the task starts, is the expected wall time of the whole
    task (a cost model's, e.g. TetGen's from the surface size), shown beside the bar."""

    task: str
    done: float
    total: float
    estimate_s: float | None = None

    @property
    def fraction(self) -> float:
        if not self.total > 0:
            return 1.0
        return min(max(self.done / self.total, 0.0), 1.0)


#: what a long computation calls: a stage line (str) or a Step
Progress = Callable[[str | Step], None]


# the caller's callback for code that cannot take one as an argument (a cached estimate: a
# callback among its arguments would defeat the cache)
_CURRENT: ContextVar[Progress | None] = ContextVar("dasper_progress", default=None)


@contextlib.contextmanager
def reporting(progress: Progress | None) -> Iterator[None]:
    """Within the block, `emit(None, ...)` reaches `progress`."""
    token = _CURRENT.set(progress)
    try:
        yield
    finally:
        _CURRENT.reset(token)


def emit(progress: Progress | None, item: str | Step) -> None:
    """Tell `progress` of a stage line or a step; without one, the block's (`reporting`)."""
    target = progress if progress is not None else _CURRENT.get()
    if target is not None:
        target(item)
