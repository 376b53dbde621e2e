"""`dasper design` end to end for DAS-PER A, split by stage as the report records it.

    python -m benchmarks.bench_design [--repeats 5]

Prints the median time of each stage over the repeats (in-process, as report.json's
`timings_s` records them) and the wall time of the whole command in a fresh process
(imports included), side by side in one run. Aim: under 3 s wall on this machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def in_process(repeats: int) -> dict[str, float]:
    from dasper.pipeline import run_design
    from dasper.spec import parse

    per_stage: dict[str, list[float]] = {}
    totals = []
    for i in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            design = run_design(parse({}), Path(tmp) / f"a{i}")
            totals.append(time.perf_counter() - t0)
        for stage, t in design.timings_s.items():
            per_stage.setdefault(stage, []).append(t)
    out = {k: statistics.median(v) for k, v in per_stage.items()}
    out["total (in process)"] = statistics.median(totals)
    return out


def fresh_process(repeats: int) -> float:
    walls = []
    for i in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "from dasper.cli import main; main()",
                            "design", "-o", str(Path(tmp) / f"a{i}"), "--quiet"],
                           check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    stages = in_process(args.repeats)
    wall = fresh_process(args.repeats)
    if args.json:
        print(json.dumps({"stages_s": stages, "wall_s": wall}, indent=2))
        return
    print(f"dasper design (DAS-PER A, default tolerance), median of {args.repeats}:")
    print("| stage | seconds |")
    print("|---|---|")
    for k, v in stages.items():
        print(f"| {k} | {v:.3f} |")
    print(f"| wall, fresh process (imports included) | {wall:.3f} |")
    print(f"aim: wall under 3 s -> {'met' if wall < 3.0 else 'NOT met'}")


if __name__ == "__main__":
    main()
