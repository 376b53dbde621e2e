"""The command line of the benchmarks that tabulate states at one pressure:
`[--pressure-kpa 80] [--json]`. With --json the rows are printed as JSON; otherwise the
benchmark prints its own table of them."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable


def rows_unless_json(doc: str, rows: Callable[[float], list[dict]]
                     ) -> tuple[float, list[dict]] | None:
    """Parse the command line and compute the rows at its pressure (kPa). With --json, print
    them and return None; otherwise return (pressure_kPa, rows) for the caller's table."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--pressure-kpa", type=float, default=80.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    r = rows(args.pressure_kpa)
    if args.json:
        print(json.dumps(r, indent=2))
        return None
    return args.pressure_kpa, r
