"""Speed of the actuation model, beside the naive methods, in one run (medians of repeats).

    python -m benchmarks.bench_actuation [--repeats 30]

- sweep: DAS-PER B (d1 1.0, d2 2.0) at 0..80 kPa in 10 kPa steps (9 points). Ours: continuation
  with a tangent predictor and Newton on (lambda_c, theta) with the analytic Jacobian. Naive:
  scipy.optimize.fsolve on (R_b, psi) from a fixed start at each pressure.
- inverse: d1 for a 15 deg bend at 80 kPa with d2 2.0 fixed. Ours: `inverse_design` (grid
  bracket + Brent with warm-started Newton). Naive: Brent on d1 with a cold continuation per
  evaluation (`simulate`), the straightforward composition.
- section integrals: the measured order/error/time table (closed form vs Gauss-Chebyshev).
- the default model (reduced law + strand load) beside the paper's (linear springs): the same
  9-point sweep, and the cost of building the model (the law's table interpolation).
Aims (issue 3): sweep < 5 ms, inverse < 100 ms; issue 13: the default 9-point sweep < 10 ms.
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from scipy.optimize import brentq

from benchmarks.naive_actuation import solve_naive
from model.actuation import (
    PAPER_PRESSURES_KPA,
    ActuationModel,
    simulate,
)
from model.geometry import Actuator
from model.inverse import inverse_design
from model.silicone import quadrature_error_table


def median_ms(fn, repeats: int) -> tuple[float, object]:
    out = fn()  # warm-up (imports, caches)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples) * 1e3, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args()
    act = Actuator(d1_mm=1.0, d2_mm=2.0)

    paper = {"lattice_law": "linear", "strand_model": "none"}
    t_default, dres = median_ms(lambda: simulate(act, PAPER_PRESSURES_KPA), args.repeats)
    t_build, _ = median_ms(lambda: ActuationModel.of(act), args.repeats)
    t_ours, res = median_ms(lambda: simulate(act, PAPER_PRESSURES_KPA, **paper), args.repeats)
    m = ActuationModel.of(act, **paper)

    def naive_sweep():
        return [solve_naive(m, p) for p in PAPER_PRESSURES_KPA]

    t_naive, nres = median_ms(naive_sweep, args.repeats)
    ok_ours = sum(s.converged for s in res.states)
    ok_naive = sum(s["converged"] for s in nres)
    print("| task | method | median (ms) | converged | ratio naive/ours |")
    print("|---|---|---|---|---|")
    ok_def = sum(s.converged for s in dres.states)
    print(f"| 9-point sweep | default: reduced law + strands | {t_default:.2f} | {ok_def}/9 | "
          f"|")
    print(f"| build the default model (law table interpolation) | | {t_build:.2f} | | |")
    print(f"| 9-point sweep | ours, paper's model (continuation + Newton) | {t_ours:.2f} | "
          f"{ok_ours}/9 | |")
    print(f"| 9-point sweep | naive fsolve (R_b, psi) | {t_naive:.2f} | {ok_naive}/9 "
          f"| {t_naive / t_ours:.1f} |")

    target, P = 15.0, 80.0
    t_inv, inv = median_ms(lambda: inverse_design(P, bend_angle_deg=target, **paper),
                           args.repeats)

    def naive_inverse():
        def f(d1):
            return simulate(Actuator(d1_mm=d1, d2_mm=2.0), [P],
                            **paper).states[0].bend_angle_deg - target
        return brentq(f, 0.6, 1.999, xtol=1e-12)

    t_ninv, d_naive = median_ms(naive_inverse, max(3, args.repeats // 3))
    t_dinv, dinv = median_ms(lambda: inverse_design(P, bend_angle_deg=5.0), args.repeats)
    print(f"| inverse 5 deg at 80 kPa (default model) | ours | {t_dinv:.2f} | d1 "
          f"{dinv.d1_mm:.6f} mm | |")
    print(f"| inverse 15 deg at 80 kPa (paper's model) | ours | {t_inv:.2f} | "
          f"d1 {inv.d1_mm:.6f} mm, "
          f"residual {inv.residual:.1e} | |")
    print(f"| inverse 15 deg at 80 kPa | naive Brent + cold continuation | {t_ninv:.2f} | "
          f"d1 {d_naive:.6f} mm | {t_ninv / t_inv:.1f} |")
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
