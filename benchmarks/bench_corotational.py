"""The nonlinear (corotational) frame: its cost beside the linear frame, and its element-count
convergence at working stretch (docs/speed-accuracy.md, "Nonlinear frame").

    python -m benchmarks.bench_corotational --cost         # coupon solves, Table II + DAS-PER A
    python -m benchmarks.bench_corotational --convergence  # force vs elements per segment
    python -m benchmarks.bench_corotational --scaling      # cost vs element count (layers)
    python -m benchmarks.bench_corotational --sweep        # random printable designs, pulled
                                                           # to stretch 2 (at most 30 mm)
    python -m benchmarks.bench_corotational --convergence --plot docs
                      # also the charts docs/speed_accuracy_nonlinear.png, docs/coupon_curves.png

Times are the least of `--repeat` runs (the machine is shared; benchmarks/timing.py), wall
clock; CPU time is printed beside it.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from benchmarks.timing import best_time, cold_line
from dasper.model import coupon_pull as cp
from dasper.model.frame import lattice_frame
from dasper.model.geometry import LatticeGeometry, lattice_for_length

#: the paper's Table II coupons (R 5, alpha 15, n 10) and DAS-PER A's lattice (L 50)
CASES = {
    "Table II d 0.74": (0.74, 0.74, 5.0, 15.0, 10),
    "Table II d 1.11": (1.11, 1.11, 5.0, 15.0, 10),
    "Table II d 1.66": (1.66, 1.66, 5.0, 15.0, 10),
}


def _das_per_a() -> tuple[float, float, float, float, int]:
    g = lattice_for_length(7.5, 15.0, 50.0, 1.5, 2.0)
    return (g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers)


def _cpu_and_wall(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c0, time.perf_counter() - w0, out


def cost(repeat: int) -> None:
    cases = dict(CASES)
    cases["DAS-PER A 1.5/2.0"] = _das_per_a()
    print("| lattice | elements | nonlinear 30 mm coupon, s (CPU s) | increments | Newton "
          "iterations | linear frame, s | ratio |")
    print("|---|---|---|---|---|---|---|")
    for name, (d1, d2, R, a, n) in cases.items():
        runs = []
        for _ in range(repeat):
            runs.append(_cpu_and_wall(lambda d1=d1, d2=d2, R=R, a=a, n=n: cp.coupon_test(
                d1, d2, R, a, n)))
        cpu, wall, curve = min(runs, key=lambda r: r[1])
        geo = LatticeGeometry(R, a, n, d1, d2)
        t_lin, _ = best_time(lambda geo=geo: lattice_frame(
            geo, elements_per_segment=cp.DEFAULT_COUPON_ELEMENTS, estimate_condition=False),
            repeat)
        p = curve.path
        print(f"| {name} | {curve.elements} | {wall:.2f} ({cpu:.2f}) | {p.increments} | "
              f"{p.newton_iterations} | {t_lin:.4f} | {wall / t_lin:.0f} |")
    print("\n" + cold_line("from dasper.model.coupon_pull import coupon_test",
                            "coupon_test(1.11, 1.11, 5.0, 15.0, 10)", repeat))


def convergence(N_list: list[int]) -> dict:
    """Force at the stretch the coupon works at, against elements per segment."""
    data = {}
    for name, (d1, d2, R, a, n) in {"Table II d 1.11": CASES["Table II d 1.11"],
                                    "DAS-PER A 1.5/2.0": _das_per_a()}.items():
        h = 0.5 * math.pi * R * math.tan(math.radians(a))
        L = n * h
        strokes = [0.5 * L, 30.0]  # stretch 1.5 (the actuator's working range) and 30 mm
        rows = []
        for N in N_list:
            t0 = time.perf_counter()
            c = cp.coupon_test(d1, d2, R, a, n, stroke_mm=30.0, step_mm=30.0,
                               elements_per_segment=N)
            mid = cp.coupon_test(d1, d2, R, a, n, stroke_mm=strokes[0], step_mm=strokes[0],
                                 elements_per_segment=N)
            rows.append((N, c.elements, c.small_strain_stiffness_N_per_m, mid.force_N[-1],
                         c.force_N[-1], c.max_surface_strain[-1], time.perf_counter() - t0))
        ref = rows[-1]
        data[name] = rows
        print(f"\n{name}: L {L:.2f} mm; stroke {strokes[0]:.2f} mm (stretch 1.5) and 30 mm "
              f"(stretch {1 + 30 / L:.2f}); error against N = {ref[0]}")
        print("| N per segment | elements | K0 N/m | F(stretch 1.5) N | error | F(30 mm) N | "
              "error | peak strand strain | s (both solves) |")
        print("|---|---|---|---|---|---|---|---|---|")
        for N, ne, k0, f15, f30, eps, s in rows:
            print(f"| {N} | {ne} | {k0:.4g} | {f15:.5g} | {100 * (f15 / ref[3] - 1):+.2f} % | "
                  f"{f30:.5g} | {100 * (f30 / ref[4] - 1):+.2f} % | {100 * eps:.2f} % | "
                  f"{s:.1f} |")
    return data


def plot_convergence(data: dict, out_dir: str) -> None:
    """Runtime against error at stretch 1.5 (against the finest mesh), one line per lattice."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, rows in data.items():
        ref = rows[-1][3]
        pts = [(r[6], abs(r[3] / ref - 1)) for r in rows[:-1]]
        ax.loglog([p[0] for p in pts], [100 * p[1] for p in pts], "o-", label=name)
        for r, p in zip(rows[:-1], pts, strict=True):
            ax.annotate(f"N={r[0]}", (p[0], 100 * p[1]), fontsize=7,
                        textcoords="offset points", xytext=(4, 4))
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    ax.set_xlabel("wall time of two coupon solves (s, shared machine)")
    ax.set_ylabel("|F / F(N=32) - 1| at stretch 1.5 (%)")
    ax.set_title("nonlinear frame: elements per segment N")
    ax.legend()
    fig.tight_layout()
    fig.savefig(f"{out_dir}/speed_accuracy_nonlinear.png", dpi=120)
    plt.close(fig)


def plot_curves(out_dir: str) -> None:
    """Force-elongation of the Table II coupons and DAS-PER A's lattice, with their
    small-strain lines: how far from linear the protocol's 30 mm goes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = dict(CASES)
    cases["DAS-PER A 1.5/2.0"] = _das_per_a()
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, (d1, d2, R, a, n) in cases.items():
        c = cp.coupon_test(d1, d2, R, a, n, stroke_mm=30.0, step_mm=2.5)
        line, = ax.semilogy(c.stroke_mm[1:], c.force_N[1:], "o-", ms=3, label=name)
        ax.semilogy(c.stroke_mm[1:], c.small_strain_stiffness_N_per_m * c.stroke_mm[1:] * 1e-3,
                    "--", color=line.get_color(), lw=0.8)
    ax.set_xlabel("elongation (mm)")
    ax.set_ylabel("force (N)")
    ax.set_title("coupon pull, nonlinear frame (dashed: small-strain stiffness)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/coupon_curves.png", dpi=120)
    plt.close(fig)


def sweep(count: int = 24, seed: int = 11) -> None:
    """Where the path-following fails: random printable lattices (R 3..10 mm, alpha 10..45 deg,
    n 4..15, d1 and d2 anywhere in the printable range) pulled to twice their length or 30 mm,
    in six steps, default mesh. Prints each design and the count of failures, cut-backs,
    contacts and strains past the resin's elongation at break."""
    from dasper.model.constants import DEFAULT_RESIN, RESINS
    from dasper.model.geometry import printable_diameter_range_mm

    rng = np.random.default_rng(seed)
    limit = RESINS[DEFAULT_RESIN].elongation_at_break
    fails = cutbacks = contacts = broken = 0
    for _ in range(count):
        R, a, n = rng.uniform(3, 10), rng.uniform(10, 45), int(rng.integers(4, 16))
        lo, hi = printable_diameter_range_mm(R, a)
        d1, d2 = rng.uniform(lo, hi), rng.uniform(lo, hi)
        L = n * 0.5 * math.pi * R * math.tan(math.radians(a))
        stroke = min(30.0, L)
        t0 = time.process_time()
        c = cp.coupon_test(d1, d2, R, a, n, stroke_mm=stroke, step_mm=stroke / 6,
                           raise_on_failure=False)
        fails += not c.completed
        cutbacks += c.path.cutbacks > 0
        contacts += not math.isnan(c.contact_stroke_mm)
        broken += bool(c.max_surface_strain[-1] > limit)
        print(f"R {R:.2f} alpha {a:.1f} n {n} d {d1:.2f}/{d2:.2f} L {L:.1f} stroke {stroke:.1f}: "
              f"completed {c.completed}, {c.path.increments} increments, {c.path.cutbacks} "
              f"cut-backs, {time.process_time() - t0:.1f} s CPU, F {c.force_N[-1]:.3g} N, "
              f"strain {c.max_surface_strain[-1]:.3f}, contact {c.contact_stroke_mm:.3g} mm "
              f"{c.message}", flush=True)
    print(f"{count} designs: {fails} failed, {cutbacks} needed a cut-back, {contacts} reached "
          f"contact, {broken} passed the elongation at break ({100 * limit:.0f} %)")


def scaling(layers_list: list[int]) -> None:
    """Cost of a 30 mm pull (d 1.11, R 5, alpha 15) against the element count."""
    print("| layers | elements | DOFs | s (CPU s) | s per increment | Newton iterations |")
    print("|---|---|---|---|---|---|")
    for n in layers_list:
        cpu, wall, c = _cpu_and_wall(lambda n=n: cp.coupon_test(1.11, 1.11, 5.0, 15.0, n,
                                                                 stroke_mm=30.0, step_mm=5.0))
        nodes = c.path.states[0].positions_m.shape[0]
        print(f"| {n} | {c.elements} | {6 * nodes} | {wall:.2f} ({cpu:.2f}) | "
              f"{wall / c.path.increments:.3f} | {c.path.newton_iterations} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cost", action="store_true")
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--scaling", action="store_true")
    ap.add_argument("--sweep", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plot", metavar="DIR", default=None,
                    help="with --convergence: write the charts into DIR")
    a = ap.parse_args()
    if not (a.cost or a.convergence or a.scaling or a.sweep):
        a.cost = True
    if a.cost:
        cost(a.repeat)
    if a.convergence:
        data = convergence([2, 4, 8, 16, 32])
        if a.plot:
            plot_convergence(data, a.plot)
            plot_curves(a.plot)
    if a.scaling:
        scaling([5, 10, 20, 40])
    if a.sweep:
        sweep()


if __name__ == "__main__":
    main()
