"""Speed of the actuation model, cold and warm, beside the baselines, in one run.

    python -m benchmarks.bench_actuation [--repeats 30] [--cold-repeats 5]

Every time is the least of its runs (benchmarks/timing.py). Per task three figures:
- cold: a fresh `dasper simulate` / `dasper solve` process, imports included, to exit (what a
  user waits for);
- first call: in process, the first call of the task (the model's caches; the import of
  scipy.optimize that an inverse's first call pays is timed apart);
- warm: in process, after the first call.

- sweep: DAS-PER B (d1 1.0, d2 2.0) at 0..80 kPa in 10 kPa steps (9 points), the default model
  (reduced law + strands) and the paper's (linear springs), by continuation with a tangent
  predictor and Newton on (lambda_c, theta) with the analytic Jacobian. The textbook
  alternative, scipy.optimize.fsolve on (R_b, psi) from a fixed start, is printed with its
  convergence count: where it converges at none of the pressures it is a failure, not a speed
  baseline, and no ratio is printed.
- inverse: d1 for a bend at 80 kPa with d2 2.0 fixed, by `inverse_design` (grid bracket + Brent
  with warm-started Newton); baseline, converging: Brent on d1 with a cold continuation per
  evaluation (`simulate`), the straightforward composition.
- section integrals: the measured order/error/time table (closed form vs Gauss-Chebyshev).
Aims (issue 3): sweep < 5 ms, inverse < 100 ms; issue 13: the default 9-point sweep < 10 ms.
"""

from __future__ import annotations

import argparse
import importlib
import math
import pathlib
import sys
import time
from typing import Any

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from benchmarks.naive_actuation import solve_naive
from benchmarks.timing import best_time, cold_time, dasper_command, stat, warm_time
from dasper.model.actuation import PAPER_PRESSURES_KPA, ActuationModel, simulate
from dasper.model.geometry import Actuator
from dasper.model.silicone import quadrature_error_table

D1_MM, D2_MM = 1.0, 2.0
PAPER: dict[str, Any] = {"lattice_law": "linear", "strand_model": "none"}
P_KPA = 80.0
#: the bend target at 80 kPa (the README's `dasper solve --bend-angle-deg 15 --pressure-kpa 80`)
TARGET_DEFAULT_DEG = TARGET_PAPER_DEG = 15.0
#: the in-process figures run the model's functions at the data-sheet modulus: the cold
#: commands ask for the same (`--calibration none`), so both time one computation
SWEEP_ARGS = ("simulate", "--d1", str(D1_MM), "--d2", str(D2_MM), "--pressure-kpa", "0:80:10",
              "--calibration", "none")
#: the cold commands, as a user types them (after `dasper`)
COLD = {
    "sweep_default": SWEEP_ARGS,
    "sweep_paper": (*SWEEP_ARGS, "--model", "paper"),
    "inverse_default": ("solve", "--bend-angle-deg", "15", "--pressure-kpa", "80",
                        "--calibration", "none"),
}


def figures(repeats: int = 30, cold_repeats: int = 5) -> dict[str, Any]:
    """All figures, in seconds. The in-process tasks run first, in this order, so that each
    task's first call is the first in the process to pay its lazy imports (the inverse's
    scipy.optimize comes after the sweeps, which do not import it)."""
    act = Actuator(d1_mm=D1_MM, d2_mm=D2_MM)
    out: dict[str, Any] = {"repeats": repeats, "cold_repeats": cold_repeats}
    w = warm_time(lambda: simulate(act, PAPER_PRESSURES_KPA), repeats)
    out["sweep_default"] = {"first_s": w.first_s, "warm_s": w.min_s,
                            "converged": sum(s.converged for s in w.result.states)}
    out["build_default_s"], _ = best_time(lambda: ActuationModel.of(act), repeats)
    w = warm_time(lambda: simulate(act, PAPER_PRESSURES_KPA, **PAPER), repeats)
    out["sweep_paper"] = {"first_s": w.first_s, "warm_s": w.min_s,
                          "converged": sum(s.converged for s in w.result.states)}

    from dasper.model.inverse import inverse_design  # after the sweeps: see the docstring

    # the inverse's first call in a process imports scipy.optimize (Brent, least squares):
    # timed apart, so the first call's own work shows beside it (nan: imported already)
    import_s = math.nan
    if "scipy.optimize" not in sys.modules:
        t0 = time.perf_counter()
        importlib.import_module("scipy.optimize")
        import_s = time.perf_counter() - t0
    w = warm_time(lambda: inverse_design(P_KPA, bend_angle_deg=TARGET_DEFAULT_DEG), repeats)
    out["inverse_default"] = {"first_s": w.first_s, "warm_s": w.min_s, "d1_mm": w.result.d1_mm,
                              "residual": w.result.residual, "import_scipy_optimize_s": import_s}
    w = warm_time(lambda: inverse_design(P_KPA, bend_angle_deg=TARGET_PAPER_DEG, **PAPER),
                  repeats)
    out["inverse_paper"] = {"first_s": w.first_s, "warm_s": w.min_s, "d1_mm": w.result.d1_mm,
                            "residual": w.result.residual}

    from scipy.optimize import brentq

    def baseline_inverse() -> float:
        def f(d1: float) -> float:
            return simulate(Actuator(d1_mm=d1, d2_mm=D2_MM), [P_KPA],
                            **PAPER).states[0].bend_angle_deg - TARGET_PAPER_DEG
        return float(brentq(f, 0.6, 1.999, xtol=1e-12))

    t, d_base = best_time(baseline_inverse, max(3, repeats // 3))
    out["inverse_baseline"] = {"warm_s": t, "d1_mm": d_base, "repeats": max(3, repeats // 3)}

    m = ActuationModel.of(act, **PAPER)
    t, nres = best_time(lambda: [solve_naive(m, p) for p in PAPER_PRESSURES_KPA],
                        max(3, repeats // 3))
    out["sweep_naive"] = {"warm_s": t, "converged": sum(s["converged"] for s in nres),
                          "repeats": max(3, repeats // 3)}
    for key, args in COLD.items():
        # exit 1: done, with a warning on a state (the 80 kPa radial strain of DAS-PER B)
        out[key]["cold_s"] = cold_time(dasper_command(*args), cold_repeats, ok_codes=(0, 1))
        out[key]["cold_command"] = "dasper " + " ".join(args)
    return out


def report(f: dict[str, Any]) -> str:
    n, nc = f["repeats"], f["cold_repeats"]
    ms = 1e3
    lines = [
        f"DAS-PER B (d1 {D1_MM}, d2 {D2_MM}); in process: {stat(n)} after the first call; "
        f"cold: {stat(nc)} fresh processes",
        "",
        "| task | method | cold, fresh process (ms) | first call (ms) | warm (ms) | converged / "
        "result |",
        "|---|---|---|---|---|---|",
    ]
    for key, label in (("sweep_default", "default: reduced law + strands"),
                       ("sweep_paper", "the paper's model (continuation + Newton)")):
        r = f[key]
        lines.append(f"| 9-point sweep | {label} | {r['cold_s'] * ms:.0f} (`{r['cold_command']}`)"
                     f" | {r['first_s'] * ms:.2f} | {r['warm_s'] * ms:.2f} | {r['converged']}/9 |")
    lines.append(f"| build the default model (law table interpolation) | | | | "
                 f"{f['build_default_s'] * ms:.2f} | |")
    r = f["sweep_naive"]
    verdict = ("fails: not a speed baseline" if r["converged"] == 0 else
               f"{r['warm_s'] / f['sweep_paper']['warm_s']:.1f} x ours")
    lines.append(f"| 9-point sweep | naive fsolve (R_b, psi), fixed start ({stat(r['repeats'])})"
                 f" | | | {r['warm_s'] * ms:.2f} | {r['converged']}/9 ({verdict}) |")
    r = f["inverse_default"]
    lines.append(f"| inverse {TARGET_DEFAULT_DEG:g} deg at {P_KPA:g} kPa | default model | "
                 f"{r['cold_s'] * ms:.0f} (`{r['cold_command']}`) | {r['first_s'] * ms:.2f}"
                 f" + {r['import_scipy_optimize_s'] * ms:.0f} importing scipy.optimize (once) | "
                 f"{r['warm_s'] * ms:.2f} | d1 {r['d1_mm']:.6f} mm |")
    r, b = f["inverse_paper"], f["inverse_baseline"]
    lines.append(f"| inverse {TARGET_PAPER_DEG:g} deg at {P_KPA:g} kPa | the paper's model | | "
                 f"{r['first_s'] * ms:.2f} | {r['warm_s'] * ms:.2f} | d1 {r['d1_mm']:.6f} mm, "
                 f"residual {r['residual']:.1e} |")
    lines.append(f"| inverse {TARGET_PAPER_DEG:g} deg at {P_KPA:g} kPa | baseline: Brent + cold "
                 f"continuation ({stat(b['repeats'])}) | | | {b['warm_s'] * ms:.2f} | d1 "
                 f"{b['d1_mm']:.6f} mm ({b['warm_s'] / r['warm_s']:.1f} x ours) |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--cold-repeats", type=int, default=5)
    args = ap.parse_args()
    t0 = time.perf_counter()
    print(report(figures(args.repeats, args.cold_repeats)))
    print(f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    print()
    print("section integrals (closed form vs Gauss-Chebyshev order n), max relative error over "
          "the error cases, time per case (us):")
    print("| method | order | max rel error, theta ro/lambda_c <= 0.1 | <= 0.9 | time (us) |")
    print("|---|---|---|---|---|")
    near = quadrature_error_table(max_eccentricity=0.1)
    far = quadrature_error_table(max_eccentricity=0.9)
    for a, b in zip(near, far, strict=True):
        print(f"| {a['method']} | {a['order'] or '-'} | {a['max_rel_error']:.1e} | "
              f"{b['max_rel_error']:.1e} | {a['time_us']:.2f} |")


if __name__ == "__main__":
    main()
