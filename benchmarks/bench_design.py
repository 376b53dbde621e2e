"""`dasper design` and `dasper solve` as a user runs them, against a bare interpreter, in one run.

    python -m benchmarks.bench_design [--repeats 5] [--json]

Three commands run in fresh processes, interleaved so that they share the machine's load:
the baseline `python -c "import numpy, manifold3d"` (the least any command of this package
costs), `dasper design` on the default spec (DAS-PER A) and `dasper solve --stiffness 25`.
For each: wall time (min and median over the repeats), peak resident memory (the child's
ru_maxrss, which for `design` is the largest of the parent and its two forked children, the
pictures' and the checks'), and the ratio to the baseline of the same round (median over
rounds). Then the import-time breakdown of each command by top-level package (`python -X
importtime`, one run: self time summed per package; for `design` the parent's and its
children's imports together: matplotlib is the pictures' child's, trimesh and scipy the
checks' child's) and the in-process time of each design stage as report.json's `timings_s`
records it (median over the repeats; `pictures` and `checks` are the children's own times,
beside the parent's lattice, mold and report, so they are not part of the sum).

The project's goals (on a quiet machine): design 1.5 s wall (stretch 1.0 s) and at most 10x
the baseline, solve 0.3 s, peak memory under 250 MiB. The verdict reads the minimum over the
repeats, the run least disturbed by other work; on a shared machine the ratios say how much of
a slow figure is load, and the load average printed with them says how shared the machine
was. With one CPU free the children cannot run beside the parent: compare with
DASPER_SERIAL=1 in the environment.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BASELINE = ("baseline", [sys.executable, "-c", "import numpy, manifold3d"])
CLI = [sys.executable, "-c", "from dasper.cli import main; main()"]
#: (name, wall goal s): the commands measured besides the baseline
GOALS_S = {"design": 1.5, "solve": 0.3}
#: measured beside them, no goal: `dasper design` with its pictures and checks in the same
#: process (DASPER_SERIAL=1), what the parallel children save
SERIAL = "design, serial"
STRETCH_DESIGN_S = 1.0
MEMORY_GOAL_MIB = 250.0
#: `dasper design`'s wall time at most this many times the baseline's (median over rounds)
RATIO_GOAL = 10.0


def command(name: str, tmp: Path, i: int) -> list[str]:
    if name == "design":
        return [*CLI, "design", "-o", str(tmp / f"design{i}"), "--quiet"]
    if name == "solve":
        return [*CLI, "solve", "--stiffness", "25"]
    raise ValueError(f"unknown command {name!r}")


def run_measured(argv: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """Wall time (s) and peak resident memory (MiB) of one child process."""
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err,
                                env=None if env is None else {**os.environ, **env})
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode not in (0, 1):  # 1: done, a printability check failed
            err.seek(0)
            raise RuntimeError(f"{' '.join(argv[3:])} exited {proc.returncode}: "
                               f"{err.read().decode(errors='replace')[-500:]}")
    return wall, usage.ru_maxrss / 1024.0  # Linux: KiB


def side_by_side(repeats: int) -> dict[str, dict[str, float]]:
    walls: dict[str, list[float]] = {}
    mems: dict[str, list[float]] = {}
    ratios: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for i in range(repeats):
            base_wall, base_mem = run_measured(BASELINE[1])
            walls.setdefault("baseline", []).append(base_wall)
            mems.setdefault("baseline", []).append(base_mem)
            for name in [*GOALS_S, SERIAL]:
                if name == SERIAL:
                    wall, mem = run_measured(command("design", tmp, repeats + i),
                                             {"DASPER_SERIAL": "1"})
                else:
                    wall, mem = run_measured(command(name, tmp, i))
                walls.setdefault(name, []).append(wall)
                mems.setdefault(name, []).append(mem)
                ratios.setdefault(name, []).append(wall / base_wall)
    out = {}
    for name, w in walls.items():
        out[name] = {"wall_min_s": min(w), "wall_median_s": statistics.median(w),
                     "peak_rss_max_MiB": max(mems[name])}
        if name in ratios:
            out[name]["wall_ratio_median"] = statistics.median(ratios[name])
            out[name]["rss_ratio"] = max(mems[name]) / max(mems["baseline"])
    return out


def import_breakdown(argv: list[str]) -> dict[str, float]:
    """Self import time (s) per top-level package, one run of `python -X importtime`."""
    res = subprocess.run([argv[0], "-X", "importtime", *argv[1:]], capture_output=True,
                         text=True, check=False)
    per_package: dict[str, float] = {}
    for line in res.stderr.splitlines():
        if not line.startswith("import time:"):
            continue
        self_us, _cumulative_us, name = line[len("import time:"):].split("|")
        if not self_us.strip().isdigit():  # the header line
            continue
        top = name.strip().split(".")[0]
        per_package[top] = per_package.get(top, 0.0) + int(self_us) / 1e6
    return dict(sorted(per_package.items(), key=lambda kv: -kv[1]))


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


def verdicts(runs: dict[str, dict[str, float]]) -> list[str]:
    lines = []
    for name, goal in GOALS_S.items():
        t = runs[name]["wall_min_s"]
        extra = ""
        if name == "design":
            met = "met" if t <= STRETCH_DESIGN_S else "not met"
            ratio = runs[name]["wall_ratio_median"]
            extra = (f"; stretch {STRETCH_DESIGN_S:g} s {met}; ratio {ratio:.1f}x against "
                     f"{RATIO_GOAL:g}x: {'met' if ratio <= RATIO_GOAL else 'NOT met'}")
        lines.append(f"{name}: {t:.3f} s (min), {runs[name]['wall_ratio_median']:.1f}x the "
                     f"baseline (median), against {goal:g} s: "
                     f"{'met' if t <= goal else 'NOT met'}{extra}")
    worst = max(r["peak_rss_max_MiB"] for r in runs.values())
    lines.append(f"peak memory: {worst:.0f} MiB against {MEMORY_GOAL_MIB:g} MiB: "
                 f"{'met' if worst < MEMORY_GOAL_MIB else 'NOT met'}")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--top", type=int, default=12, help="packages listed per import breakdown")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    # without cached bytecode every fresh process compiles the project's modules again
    # (~0.15 s of a design): an installed or once-run dasper does not, so say it when it is so
    bytecode_cached = not os.environ.get("PYTHONDONTWRITEBYTECODE")
    if not bytecode_cached:
        print("bench_design: PYTHONDONTWRITEBYTECODE is set, so every fresh process compiles "
              "the project's modules: the walls include that (unset it to measure what a user "
              "sees)", file=sys.stderr)
    load_before = os.getloadavg()
    runs = side_by_side(args.repeats)
    load_after = os.getloadavg()
    with tempfile.TemporaryDirectory() as d:
        imports = {name: import_breakdown(command(name, Path(d), 0)) for name in GOALS_S}
    stages = in_process(args.repeats)
    if args.json:
        print(json.dumps({"runs": runs, "imports_s": imports, "stages_s": stages,
                          "load_average_1min": [load_before[0], load_after[0]],
                          "bytecode_cached": bytecode_cached,
                          "verdicts": verdicts(runs)}, indent=2))
        return
    print(f"fresh processes, interleaved, {args.repeats} rounds (ratio: to the baseline of the "
          f"same round, median); 1-minute load average {load_before[0]:.2f} before, "
          f"{load_after[0]:.2f} after, on {os.cpu_count()} CPUs:")
    print("| command | wall min s | wall median s | ratio to baseline | peak RSS MiB | RSS ratio |")
    print("|---|---|---|---|---|---|")
    for name, r in runs.items():
        ratio = f"{r['wall_ratio_median']:.2f}" if "wall_ratio_median" in r else "1"
        rss = f"{r['rss_ratio']:.2f}" if "rss_ratio" in r else "1"
        label = {"baseline": 'python -c "import numpy, manifold3d"', "design": "dasper design",
                 "solve": "dasper solve --stiffness 25",
                 SERIAL: "DASPER_SERIAL=1 dasper design"}[name]
        print(f"| {label} | {r['wall_min_s']:.3f} | {r['wall_median_s']:.3f} | {ratio} | "
              f"{r['peak_rss_max_MiB']:.0f} | {rss} |")
    for name, per in imports.items():
        total = sum(per.values())
        top = list(per.items())[: args.top]
        both = " (parent and children)" if name == "design" else ""
        print(f"\nimports of `dasper {name}`{both} (python -X importtime, one run, self time by "
              f"package): {total:.3f} s in all")
        print("| package | s |")
        print("|---|---|")
        for pkg, t in top:
            print(f"| {pkg} | {t:.3f} |")
    print(f"\n`dasper design` stages in process, median of {args.repeats} (pictures, checks: "
          "the forked children's own times, beside lattice, mold and report):")
    print("| stage | s |")
    print("|---|---|")
    for k, v in stages.items():
        print(f"| {k} | {v:.3f} |")
    print()
    for line in verdicts(runs):
        print(line)


if __name__ == "__main__":
    main()
