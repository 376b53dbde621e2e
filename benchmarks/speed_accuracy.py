"""Speed against accuracy for every method the pipeline ships: charts and tables.

    python -m benchmarks.speed_accuracy [--out docs] [--quick]

Three charts (PNG in --out) and the tables of docs/speed-accuracy.md, printed as markdown:
1. stiffness: runtime against error relative to the solid FE reference for the closed form,
   the joint-core corrected closed form, the frame model at 2..32 elements per segment and the
   solid FE at several orders and mesh sizes. The solid solves take minutes each, so they are
   read from benchmarks/results/results.json, which `python -m benchmarks.bench_solid
   --out benchmarks/results --part convergence|fit` writes (each solve's K, runtime and
   convergence flags); every cheaper method is run here, live, on the same lattices.
2. geometry: chordal tolerance against triangles, build time, file size and the deviation
   measured against the exact surface (cad/, DAS-PER A).
3. actuation: the silicone section integrals by Gauss quadrature of rising order against the
   exact closed form: time and error.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from benchmarks.pressure_table import markdown_table
from benchmarks.timing import best_time
from dasper.model.constants import DEFAULT_RESIN, RESINS
from dasper.model.fidelity import estimate_stiffness_uncached
from dasper.model.frame import lattice_frame
from dasper.model.geometry import LatticeGeometry

RECORDS = Path(__file__).parent / "results" / "results.json"
MAT = RESINS[DEFAULT_RESIN]
FRAME_ELEMENTS = (2, 4, 8, 16, 32)





def solid_references(records: list[dict]) -> dict[tuple, dict]:
    """The solid reference per lattice (R, alpha, n, d): the finest converged P2 solve."""
    refs: dict[tuple, dict] = {}
    for r in records:
        if r.get("part") not in ("fit", "convergence", "interior") or r.get("order") != 2:
            continue
        if not r.get("converged") or r.get("error"):
            continue
        key = (r["R_mm"], r["alpha_deg"], r["layers"], r["d_mm"])
        if key not in refs or r["mesh_size_mm"] < refs[key]["mesh_size_mm"]:
            refs[key] = r
    return refs


def stiffness_points(records: list[dict], quick: bool = False) -> list[dict]:
    """One row per (lattice, method): runtime (s), K (N/m), error vs the solid reference."""
    refs = solid_references(records)
    keys = sorted(refs)
    if quick:
        keys = keys[:2]
    rows = []
    for key in keys:
        R, a, n, d = key
        ref = refs[key]
        k_ref = ref["stiffness_N_per_m"]
        g = LatticeGeometry(R, a, n, d, d)
        label = f"R {R:g}, alpha {a:g}, n {n}, d {d:g}"

        def add(method, runtime, k, label=label, k_ref=k_ref, key=key):
            rows.append({"lattice": label, "key": list(key), "method": method,
                         "runtime_s": runtime, "stiffness_N_per_m": k,
                         "error": k / k_ref - 1.0, "reference_N_per_m": k_ref})

        for fid in ("closed-form", "corrected"):
            t, est = best_time(lambda fid=fid, g=g: estimate_stiffness_uncached(g, MAT, fid), 20)
            add(fid, t, est.stiffness_N_per_m)
        for ne in FRAME_ELEMENTS:
            t, res = best_time(lambda ne=ne, g=g: lattice_frame(
                g, MAT,
                elements_per_segment=ne, estimate_condition=False), 1 if quick else 3)
            add(f"frame N={ne}", t, res.stiffness_N_per_m)
        for r in records:
            if (r.get("R_mm"), r.get("alpha_deg"), r.get("layers"), r.get("d_mm")) != key:
                continue
            if r is ref or not r.get("converged") or r.get("tolerance_mm") not in (None, 0.025):
                continue
            add(f"solid P{r['order']} h={r['mesh_size_mm']:.3g}", r["runtime_s"],
                r["stiffness_N_per_m"])
        add(f"solid P2 h={ref['mesh_size_mm']:.3g} (reference)", ref["runtime_s"], k_ref)
    return rows


def method_summary(rows: list[dict]) -> list[tuple[str, list[dict]]]:
    """Rows grouped by method family (the solid's non-reference solves by order and mesh
    fraction are too few per lattice to summarize, so they are left to the full table)."""
    groups: dict[str, list[dict]] = {}
    for r in rows:
        m = r["method"]
        if m.startswith("solid"):
            continue
        groups.setdefault(m, []).append(r)
    return list(groups.items())


def _figure(width_in: float, height_in: float):
    """A matplotlib figure on the Agg canvas (no display, no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def _finish(fig, ax, xlabel: str, ylabel: str, title: str, path: Path) -> None:
    """Label a one-panel chart the way every chart here is labelled, and write it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def plot_stiffness(rows: list[dict], path: Path) -> None:
    fig = _figure(7.5, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    styles = {"closed-form": ("o", "tab:blue"), "corrected": ("s", "tab:green"),
              "frame": ("^", "tab:orange"), "solid P1": ("v", "tab:red"),
              "solid P2": ("D", "tab:purple")}
    seen = set()
    for r in rows:
        if "(reference)" in r["method"]:
            continue
        fam = next(f for f in styles if r["method"].startswith(f))
        marker, colour = styles[fam]
        err = max(abs(r["error"]), 1e-4)
        ax.loglog(r["runtime_s"], err, marker, color=colour, ms=6, alpha=0.8,
                  label=None if fam in seen else fam)
        seen.add(fam)
    ax.axhline(0.10, color="0.4", ls="--", lw=0.8)
    ax.text(1e-5, 0.11, "10 % bound", fontsize=7, color="0.3")
    _finish(fig, ax, "runtime per lattice (s)", "|K / K_solid - 1|",
            "Lattice stiffness: runtime against error vs the solid FE reference", path)


def geometry_points(quick: bool = False) -> list[dict]:
    from benchmarks.bench_lattice import tolerance_sweep

    tols = (0.025, 0.1) if quick else (0.01, 0.0175, 0.025, 0.05, 0.1, 0.2)
    return tolerance_sweep(tols, repeat=1 if quick else 3,
                           deviation_samples=10_000 if quick else 50_000)


def plot_geometry(rows: list[dict], path: Path) -> None:
    tol = np.array([r["tolerance_mm"] for r in rows]) * 1e3
    fig = _figure(7.5, 5.0)
    axes = fig.subplots(2, 2)
    series = [("triangles", "triangles", 1.0), ("build_s", "build time (s)", 1.0),
              ("stl_bytes", "STL size (MB)", 1e-6), ("deviation_max_mm", "max deviation (um)",
                                                      1e3)]
    for ax, (key, label, scale) in zip(axes.ravel(), series, strict=True):
        ax.loglog(tol, np.array([r[key] for r in rows]) * scale, "o-")
        if key == "deviation_max_mm":
            ax.loglog(tol, tol, "k--", lw=0.8, label="= tolerance")
            ax.legend(fontsize=7)
        ax.axvline(25, color="tab:red", lw=0.8)
        ax.set_xlabel("chordal tolerance (um)", fontsize=8)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, which="both", lw=0.3)
    fig.suptitle("DAS-PER A lattice: tessellation cost and accuracy (red: the default, 25 um)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def actuation_points() -> list[dict]:
    from dasper.model.silicone import quadrature_error_table

    return quadrature_error_table()


def plot_actuation(rows: list[dict], path: Path) -> None:
    fig = _figure(6.0, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    gauss = [r for r in rows if r["method"] == "gauss"]
    closed = [r for r in rows if r["method"] == "closed"]
    ax.loglog([r["time_us"] for r in gauss], [max(r["max_rel_error"], 1e-17) for r in gauss],
              "o-", label="Gauss quadrature, order marked")
    for r in gauss:
        ax.annotate(str(r["order"]), (r["time_us"], max(r["max_rel_error"], 1e-17)), fontsize=7)
    for r in closed:
        ax.loglog(r["time_us"], 1e-16, "*", ms=12, color="tab:green",
                  label="exact closed form (error at round-off, drawn at 1e-16)")
    _finish(fig, ax, "time per section evaluation (us)", "max relative error of force and moment",
            "Silicone section integrals: cost against error", path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs")
    ap.add_argument("--quick", action="store_true", help="fewer points (a smoke run)")
    ap.add_argument("--records", default=str(RECORDS))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    records = json.loads(Path(args.records).read_text())

    stiff = stiffness_points(records, args.quick)
    plot_stiffness(stiff, out / "speed_accuracy_stiffness.png")
    print("## Stiffness: each method over the lattices (error vs the solid at the same "
          "lattice)\n")
    print("| method | lattices | median runtime s | worst error | mean abs error | "
          "within 10 % |")
    print("|---|---|---|---|---|---|")
    for method, group in method_summary(stiff):
        errs = np.array([r["error"] for r in group])
        worst = errs[np.argmax(np.abs(errs))]
        print(f"| {method} | {len(group)} | {np.median([r['runtime_s'] for r in group]):.3g} "
              f"| {worst:+.0%} | {np.mean(np.abs(errs)):.0%} | "
              f"{int(np.sum(np.abs(errs) <= 0.10))} |")
    print("\n## Stiffness (error vs the solid reference at the same lattice)\n")
    print("| lattice | method | runtime s | K N/m | error |")
    print("|---|---|---|---|---|")
    for r in stiff:
        print(f"| {r['lattice']} | {r['method']} | {r['runtime_s']:.3g} | "
              f"{r['stiffness_N_per_m']:.4g} | {r['error']:+.1%} |")

    geo = geometry_points(args.quick)
    plot_geometry(geo, out / "speed_accuracy_geometry.png")
    print("\n## Geometry (DAS-PER A lattice)\n")
    print(markdown_table(
        ("tolerance um", "triangles", "build s", "STL MB", "max deviation um", "predicted um"),
        [(f"{r['tolerance_mm'] * 1e3:g}", str(r["triangles"]), f"{r['build_s']:.3f}",
          f"{r['stl_bytes'] / 1e6:.2f}", f"{r['deviation_max_mm'] * 1e3:.1f}",
          f"{r['predicted_mm'] * 1e3:.1f}") for r in geo]))

    act = actuation_points()
    plot_actuation(act, out / "speed_accuracy_actuation.png")
    print("\n## Actuation: section integrals\n")
    print(markdown_table(
        ("method", "order", "max relative error", "time per evaluation us"),
        [(r["method"], str(r["order"]), f"{r['max_rel_error']:.2e}", f"{r['time_us']:.3f}")
         for r in act]))

if __name__ == "__main__":
    main()
