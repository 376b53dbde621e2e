"""Timing helpers shared by the benchmarks, with ONE statistic: the least of N runs.

The machine is shared and noisy: the least of a few runs is the one least disturbed by other
work, so every benchmark that feeds the README reports the minimum, and says of how many runs
(`stat(n)`). Two figures per task:
- cold: a fresh Python process that imports what it needs and does the task once, wall clock
  from start to exit, as a user running the command sees it (`cold_time`);
- warm: in one process, after a first call that pays the lazy imports and caches
  (`warm_time` reports that first call too).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

#: the statistic every README figure reports, over `n` runs
STATISTIC = "min"


def stat(n: int) -> str:
    """How a figure was reduced, as the tables say it: 'min of 5'."""
    return f"{STATISTIC} of {n}"


def best_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Least wall time (s) of `repeat` calls, and the last call's result."""
    best, out = math.inf, None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


@dataclass(frozen=True)
class Warm:
    """One task timed in process: the first call (s, lazy imports and caches included) and the
    least of `repeat` calls after it (s), with the last call's result."""

    first_s: float
    min_s: float
    repeat: int
    result: Any


def warm_time(fn: Callable[[], Any], repeat: int, number: int = 1) -> Warm:
    """Time the first call alone, then the least of `repeat` rounds of `number` calls each,
    per call: `number` > 1 for tasks of microseconds, where one call is below the clock's
    resolution and its overhead."""
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    best = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        for _ in range(max(1, number)):
            out = fn()
        best = min(best, (time.perf_counter() - t0) / max(1, number))
    return Warm(first, best, max(1, repeat), out)


def python_code(code: str) -> list[str]:
    """The argv of a fresh interpreter (this one's) running `code`."""
    return [sys.executable, "-c", code]


def dasper_command(*args: str) -> list[str]:
    """The argv of a fresh `dasper ARGS` process, through this interpreter (no console-script
    wrapper, so the venv need not be on PATH)."""
    return python_code("from dasper.cli import main; main()") + list(args)


def cold_time(argv: Sequence[str], repeat: int, ok_codes: tuple[int, ...] = (0,)) -> float:
    """Least wall time (s) of `repeat` fresh processes running `argv` to exit. A process that
    exits with a code outside `ok_codes` raises RuntimeError with the end of its stderr: a
    failed run is not a time."""
    best = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        proc = subprocess.run(list(argv), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              check=False)
        wall = time.perf_counter() - t0
        if proc.returncode not in ok_codes:
            raise RuntimeError(f"{' '.join(argv)} exited {proc.returncode}: "
                               f"{proc.stderr.decode(errors='replace')[-500:]}")
        best = min(best, wall)
    return best


def load_average() -> float:
    """The machine's 1-minute load average (what else was running), for the tables."""
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except OSError:  # not Linux: the table says "n/a"
        return math.nan


def cold_line(imports: str, call: str, repeat: int) -> str:
    """'cold: X s ...': the least wall time of `repeat` fresh processes running `imports; call`,
    as a benchmark prints it beside its warm table (benchmarks.readme_figures reads it back)."""
    t = cold_time(python_code(f"{imports}; {call}"), repeat)
    return f"cold: {t:.2f} s ({stat(repeat)} fresh processes: {imports}; {call})"
