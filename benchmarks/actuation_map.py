"""Where the actuation solvers fail: convergence and residual of our continuation-Newton solver and
of the naive fsolve on (bend radius, bend angle) over a (d1, d2, pressure) grid.

    python -m benchmarks.actuation_map [--n 40] [--pressures 9] [--out docs/actuation_map.png]

Prints a markdown table (one row per pressure) and writes the figure.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from benchmarks.naive_actuation import convergence_map
from dasper.model.constants import STRANDS


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=40, help="diameters per axis")
    ap.add_argument("--pressures", type=int, default=9, help="pressures over 0..80 kPa")
    ap.add_argument("--out", default="docs/actuation_map.png")
    args = ap.parse_args()
    d = np.linspace(STRANDS.min_diameter_mm.value, STRANDS.max_diameter_mm.value, args.n)
    p = np.linspace(0.0, 80.0, args.pressures)
    t0 = time.perf_counter()
    r = convergence_map(d, d, p)
    elapsed = time.perf_counter() - t0
    n = d.size**2
    diag = np.eye(d.size, dtype=bool)
    print(f"grid {d.size} x {d.size} diameters {d[0]:g}..{d[-1]:g} mm x {p.size} pressures "
          f"0..80 kPa ({n * p.size} points), {elapsed:.1f} s")
    print()
    print("| P (kPa) | ours converged | ours valid | ours max residual | ours max Newton its "
          "| naive converged | naive = ours | naive converged on d1 = d2 |")
    print("|---|---|---|---|---|---|---|---|")
    for j, P in enumerate(p):
        oc = int(r["ours_converged"][j].sum())
        ov = int(r["valid"][j].sum())
        orr = float(r["ours_residual"][j].max())
        oi = int(r["ours_iterations"][j].max())
        nc = int(r["naive_converged"][j].sum())
        na = int(r["naive_agrees"][j].sum())
        nd = int(r["naive_converged"][j][diag].sum())
        print(f"| {P:g} | {oc}/{n} | {ov}/{n} | {orr:.1e} | {oi} | {nc}/{n} | {na}/{n} | "
              f"{nd}/{d.size} |")
    bad = np.argwhere(~r["ours_converged"])
    print()
    print(f"our solver failed at {len(bad)} points" + (":" if len(bad) else ""))
    for j, i1, i2 in bad[:20]:
        print(f"  P {p[j]:g} kPa, d1 {d[i1]:.3g} mm, d2 {d[i2]:.3g} mm, "
              f"residual {r['ours_residual'][j, i1, i2]:.2e}")
    plot(r, d, p, args.out)
    print(f"wrote {args.out}")


def plot(r, d, p, path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    show = [j for j, P in enumerate(p) if P in (10.0, 40.0, 80.0)] or [1, len(p) // 2, -1]
    fig = Figure(figsize=(11, 7))
    FigureCanvasAgg(fig)
    ext = (float(d[0]), float(d[-1]), float(d[0]), float(d[-1]))
    status_cmap = ListedColormap(["#c0392b", "#f39c12", "#27ae60"])
    for col, j in enumerate(show):
        ax = fig.add_subplot(2, len(show), col + 1)
        lr = np.log10(np.maximum(r["ours_residual"][j], 1e-18))
        im = ax.imshow(lr.T, origin="lower", extent=ext, vmin=-18, vmax=-8, cmap="viridis")
        ax.set_title(f"ours, {p[j]:g} kPa: log10 residual\n"
                     f"{int(r['ours_converged'][j].sum())}/{r['ours_converged'][j].size} "
                     "converged", fontsize=9)
        ax.set_xlabel("d1 (mm)")
        ax.set_ylabel("d2 (mm)")
        fig.colorbar(im, ax=ax, shrink=0.8)
        ax = fig.add_subplot(2, len(show), len(show) + col + 1)
        status = np.where(r["naive_agrees"][j], 2, np.where(r["naive_converged"][j], 1, 0))
        ax.imshow(status.T, origin="lower", extent=ext, vmin=0, vmax=2, cmap=status_cmap)
        ax.set_title(f"naive fsolve (R_b, psi), {p[j]:g} kPa\n"
                     "green: = ours, orange: other root, red: failed", fontsize=9)
        ax.set_xlabel("d1 (mm)")
        ax.set_ylabel("d2 (mm)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
