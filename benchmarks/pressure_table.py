"""The command line of the benchmarks that tabulate states at one pressure:
`[--pressure-kpa 80] [--json]`. With --json the rows are printed as JSON; otherwise as the
benchmark's markdown table (a title line, its columns, one line of cells per row)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Sequence


def rows_unless_json(doc: str, rows: Callable[[float], list[dict]],
                     argv: Sequence[str] | None = None) -> tuple[float, list[dict]] | None:
    """Parse the command line and compute the rows at its pressure (kPa). With --json, print
    them and return None; otherwise return (pressure_kPa, rows) for the caller's table."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--pressure-kpa", type=float, default=80.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    r = rows(args.pressure_kpa)
    if args.json:
        print(json.dumps(r, indent=2))
        return None
    return args.pressure_kpa, r


def markdown_table(columns: Sequence[str], cells: Sequence[Sequence[str]]) -> str:
    """A markdown table: the header row, the rule, one line per row of cells."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(c) + " |" for c in cells]
    return "\n".join(lines)


def print_table_unless_json(doc: str, rows: Callable[[float], list[dict]],
                            title: Callable[[float], str], columns: Sequence[str],
                            cells: Callable[[dict], Sequence[str]],
                            argv: Sequence[str] | None = None) -> None:
    """The whole main() of such a benchmark: rows at the command line's pressure, printed as
    JSON (--json) or as `title(pressure_kPa)` over the table of `cells(row)` per row."""
    got = rows_unless_json(doc, rows, argv)
    if got is None:
        return
    pressure_kPa, r = got
    print(title(pressure_kPa))
    print(markdown_table(columns, [cells(x) for x in r]))
