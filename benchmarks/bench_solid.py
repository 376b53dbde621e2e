"""Solid FE reference of the lattice's axial stiffness: verification, convergence, layer fits and
the closed forms against it (docs/solid.md). Needs the `fem` extra.

    python -m benchmarks.bench_solid --out outputs/solid [--part beam|convergence|fit|all]

Writes results.json (one record per solve) and the PNGs into --out; prints the tables.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import json
import math
import time
from pathlib import Path

import numpy as np

from dasper.cad.lattice import refined_surface, solid_surface
from dasper.model.constants import DEFAULT_RESIN, DEFAULT_TOLERANCE_MM, RESINS
from dasper.model.correction import corrected_segment_compliance_m_per_N, joint_cores_meet
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.model.solid import (
    axial_stiffness_of_tets,
    fit_layers,
    interior_segment_compliance_m_per_N,
    solid_stiffness_N_per_m,
    tet_mesh,
)
from dasper.model.stiffness import segment_compliance_m_per_N

MAT = RESINS[DEFAULT_RESIN]
TABLE_II = [LatticeGeometry(5.0, 15.0, 10, d, d) for d in (0.74, 1.11, 1.66)]
# a spread over the design space (d 0.6..2.5, R 3..10, alpha 7..45), each with an open slit;
# the corner R 10 / alpha 5 / d 0.5 is kept to record the CAD's refusal (no room for a collar)
SPREAD = [
    LatticeGeometry(R, a, 10, d, d) for R, a, d in (
        (3.0, 30.0, 0.6), (7.5, 15.0, 1.5), (10.0, 10.0, 2.0), (5.0, 45.0, 2.5),
        (10.0, 5.0, 0.5), (3.0, 15.0, 0.6), (10.0, 30.0, 1.0), (7.5, 35.0, 2.0),
        (7.5, 10.0, 1.0), (10.0, 8.0, 0.8), (3.0, 45.0, 1.5), (5.0, 25.0, 1.0),
        (10.0, 20.0, 1.5), (7.5, 45.0, 1.0), (10.0, 12.0, 1.2), (3.0, 20.0, 1.0),
        (7.5, 20.0, 0.6), (10.0, 15.0, 2.5), (10.0, 7.0, 0.6), (7.5, 25.0, 2.5),
    )
]
#: the two paper designs' lattices (d1 != d2), solved at INTERIOR_LAYERS: the closed forms'
#: treatment of unequal halves against the solid
ASYMMETRIC = [Actuator(d1_mm=d1).lattice for d1 in (1.5, 1.0)]
#: layer counts the validation table reports whole-lattice errors at (the issue's n 5..30)
TABLE_LAYERS = (5, 10, 30)
#: the interior solves: the middle two of six gaps lie two gaps from either collar
INTERIOR_LAYERS = 6


def record(g: LatticeGeometry, r, **extra) -> dict:
    return {
        "R_mm": g.radius_mm, "alpha_deg": g.alpha_deg, "layers": g.layers, "d_mm": g.d1_mm,
        "d2_mm": g.d2_mm, "order": r.order, "mesh_size_mm": r.mesh_size_mm, "stiffness_N_per_m":
        r.stiffness_N_per_m, "dofs": r.dofs, "elements": r.elements, "runtime_s": r.runtime_s,
        "peak_memory_MB": r.peak_memory_MB, "converged": r.converged, "residual": r.residual,
        "reaction_balance": r.reaction_balance, "solver": r.solver, "iterations": r.iterations,
        "timings_s": r.timings_s, "layer_compliance_m_per_N": list(r.layer_compliance_m_per_N),
        "interior_segment_compliance_m_per_N": r.interior_segment_compliance_m_per_N(),
        "mesher": r.mesher,
        **extra,
    }


def beam_check(out: list[dict]) -> None:
    """A straight strand (d 1 mm, L 8 mm), ends clamped: tension, and sideways as a guided
    cantilever, against beam theory with the polygon's own A and I."""
    import manifold3d as m3d

    d, L = 1.0, 8.0
    G = MAT.G_Pa
    kap = 6 * (1 + MAT.poisson) / (7 + 6 * MAT.poisson)
    print("\n== straight strand, d 1 mm, L 8 mm: FE / beam theory ==")
    print("order  h_mm  sides  dofs     axial   bending  time_s")
    for order in (1, 2):
        for h in (0.5, 0.33, 0.25):
            sides = max(8, math.ceil(math.pi * d / h))
            cyl = m3d.Manifold.cylinder(L, d / 2, d / 2, sides)
            r = d / 2 * 1e-3
            A = 0.5 * sides * r**2 * math.sin(2 * math.pi / sides)
            th = 2 * math.pi / sides
            I = sides * r**4 / 24 * math.sin(th) * (2 + math.cos(th))
            Lm = L * 1e-3
            k_ax = MAT.E_Pa * A / Lm
            k_b = 1 / (Lm**3 / (12 * MAT.E_Pa * I) + Lm / (kap * G * A))
            t0 = time.perf_counter()
            v, f = refined_surface(cyl, h)
            nodes, tets = tet_mesh(v, f, h, label="cylinder")
            ax = axial_stiffness_of_tets(nodes, tets, MAT.E_Pa, MAT.poisson, order)
            be = axial_stiffness_of_tets(nodes, tets, MAT.E_Pa, MAT.poisson, order,
                                         plate_motion=(1.0, 0.0, 0.0))
            dt = time.perf_counter() - t0
            print(f"P{order}    {h:.2f}  {sides:5d}  {ax['dofs']:7d}  "
                  f"{ax['stiffness_N_per_m'] / k_ax:.4f}  {be['stiffness_N_per_m'] / k_b:.4f}   "
                  f"{dt:.1f}")
            out.append({"part": "beam", "order": order, "mesh_size_mm": h, "sides": sides,
                        "dofs": ax["dofs"], "axial_ratio": ax["stiffness_N_per_m"] / k_ax,
                        "bending_ratio": be["stiffness_N_per_m"] / k_b, "runtime_s": dt})


def convergence(out: list[dict], g: LatticeGeometry, fractions, orders, tolerances) -> None:
    print(f"\n== convergence: R {g.radius_mm} alpha {g.alpha_deg} n {g.layers} d {g.d1_mm} ==")
    print("order  h_mm   tol_mm  dofs      K_N_per_m   time_s  mem_MB  iters")
    for tol in tolerances:
        for order in orders:
            for fr in fractions:
                surface = functools.partial(solid_surface,
                                            tolerance_mm=tol or DEFAULT_TOLERANCE_MM)
                r = solid_stiffness_N_per_m(g, MAT, g.d1_mm / fr, order, surface=surface)
                print(f"P{order}    {r.mesh_size_mm:.3f}  {tol or DEFAULT_TOLERANCE_MM:.3f}  "
                      f"{r.dofs:8d}  {r.stiffness_N_per_m:10.3f}  {r.runtime_s:6.1f}  "
                      f"{r.peak_memory_MB:6.0f}  {r.iterations}")
                out.append(record(g, r, part="convergence", tolerance_mm=tol, fraction=fr))
                flush(out)


def _solve_recorded(out: list[dict], g: LatticeGeometry, layers: int, fraction: float,
                    order: int, part: str):
    """Solve g at `layers` and append its record; a failure is recorded, not raised (the map
    of where the reference fails is part of the result). Returns the SolidResult or None."""
    gn = LatticeGeometry(g.radius_mm, g.alpha_deg, layers, g.d1_mm, g.d2_mm)
    try:
        r = solid_stiffness_N_per_m(gn, MAT, g.d1_mm / fraction, order, surface=solid_surface)
    except (ValueError, RuntimeError, ArithmeticError) as exc:
        out.append({"part": part, "R_mm": g.radius_mm, "alpha_deg": g.alpha_deg,
                    "layers": layers, "d_mm": g.d1_mm, "error": f"{type(exc).__name__}: {exc}"})
        print(f"  n {layers}: {out[-1]['error']}")
        r = None
    else:
        out.append(record(gn, r, part=part))
    flush(out)
    return r


def layer_fit(out: list[dict], g: LatticeGeometry, layers, fraction: float, order: int) -> None:
    """Solve g at each layer count."""
    for n in layers:
        r = _solve_recorded(out, g, n, fraction, order, "fit")
        if r is not None:
            print(f"  n {n}: K {r.stiffness_N_per_m:.4g} N/m  dofs {r.dofs}  "
                  f"{r.runtime_s:.1f} s  {r.peak_memory_MB:.0f} MB  converged {r.converged}")


def interior(out: list[dict], g: LatticeGeometry, layers: int, fraction: float,
             order: int, part: str = "interior") -> None:
    """One solve long enough that its middle layer gaps are clear of the collars' end
    effects (measured on P1 out to n 12: docs/solid.md); their strain energy gives the
    interior segment's compliance."""
    r = _solve_recorded(out, g, layers, fraction, order, part)
    if r is not None:
        c = 4 * np.asarray(r.layer_compliance_m_per_N)
        print(f"  n {layers}: K {r.stiffness_N_per_m:.4g} N/m, per-segment compliance by gap "
              + " ".join(f"{v:.4g}" for v in c) + f" m/N; dofs {r.dofs} {r.runtime_s:.0f} s "
              f"{r.peak_memory_MB:.0f} MB converged {r.converged}")


#: designs spanning the joint fraction (0.06..0.41) for the check of the interior estimate
INTERIOR_CHECK = [LatticeGeometry(R, a, 10, d, d) for R, a, d in (
    (10.0, 30.0, 1.0), (3.0, 30.0, 0.6), (5.0, 25.0, 1.0), (5.0, 15.0, 0.74),
    (5.0, 15.0, 1.11), (10.0, 15.0, 2.5), (5.0, 15.0, 1.66))]


def interior_check(out: list[dict], layers=(6, 12), fraction: float = 2.0) -> None:
    """How far the middle gaps of a six-layer solve are from the interior of a long lattice:
    P1 (cheap; it locks, but the end effects it shows are the geometry's) at 6 and 12 layers,
    the middle gaps' per-segment compliance of each."""
    print("\n== interior estimate: middle gaps at n 6 against n 12 (P1) ==")
    for g in INTERIOR_CHECK:
        cs = []
        for n in layers:
            gn = LatticeGeometry(g.radius_mm, g.alpha_deg, n, g.d1_mm, g.d2_mm)
            r = solid_stiffness_N_per_m(gn, MAT, g.d1_mm / fraction, 1, surface=solid_surface)
            out.append(record(gn, r, part="interior-check"))
            cs.append(r.interior_segment_compliance_m_per_N())
            flush(out)
        print(f"  R {g.radius_mm:g} alpha {g.alpha_deg:g} d {g.d1_mm:g}: "
              + ", ".join(f"n {n}: {c:.4g}" for n, c in zip(layers, cs, strict=True))
              + f" m/N; n {layers[0]} / n {layers[-1]} = {cs[0] / cs[-1]:.3f}")


def asymmetric_table(out: list[dict]) -> str:
    """Per-layer interior compliance of the whole lattice with unequal halves: the solid's
    middle gaps against 1 / (2 / c_seg(d1) + 2 / c_seg(d2)) of each closed form (the halves
    in parallel, each as q = 2)."""
    lines = ["| R mm | alpha deg | d1, d2 mm | n | solid c_layer m/N | closed | err | corrected | "
             "err |", "|---|---|---|---|---|---|---|---|---|"]
    for r in out:
        if r.get("part") != "asymmetric" or r.get("error") or not r.get("converged"):
            continue
        R, a, d1, d2 = r["R_mm"], r["alpha_deg"], r["d_mm"], r["d2_mm"]
        # pairs of gaps repeat when d1 != d2 (period 2)
        c_solid = interior_segment_compliance_m_per_N(r["layer_compliance_m_per_N"], 2) / 4
        cells = []
        for fn in (segment_compliance_m_per_N, corrected_segment_compliance_m_per_N):
            c = [float(fn(d, R, a, MAT.E_Pa, MAT.poisson)) for d in (d1, d2)]
            c_layer = 1 / (2 / c[0] + 2 / c[1])
            cells.append(f"{c_layer:.4g} | {c_layer / c_solid - 1:+.0%}")
        lines.append(f"| {R:g} | {a:.4g} | {d1:g}, {d2:g} | {r['layers']} | {c_solid:.4g} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def summarize(out: list[dict]) -> None:
    """(Re)build the fit-summary records from the converged "fit" solves in `out`, per design
    with at least two layer counts, the same computation as `layer_fit`."""
    out[:] = [r for r in out if r.get("part") != "fit-summary"]
    groups: dict[tuple, dict[int, float]] = {}
    for r in out:
        if r.get("part") == "fit" and r.get("converged") and not r.get("error"):
            key = (r["R_mm"], r["alpha_deg"], r["d_mm"])
            groups.setdefault(key, {})[r["layers"]] = r["stiffness_N_per_m"]
    for (R, a, d), by_n in groups.items():
        if len(by_n) < 2:
            continue
        layers = sorted(by_n)
        ks = [by_n[n] for n in layers]
        fit = fit_layers(layers[-3:], ks[-3:])
        c0 = float(segment_compliance_m_per_N(d, R, a, MAT.E_Pa, MAT.poisson))
        c1 = float(corrected_segment_compliance_m_per_N(d, R, a, MAT.E_Pa, MAT.poisson))
        out.append({"part": "fit-summary", "R_mm": R, "alpha_deg": a, "d_mm": d,
                    "layers": layers, "stiffness_N_per_m": ks,
                    "segment_compliance_solid": fit.segment_compliance_m_per_N,
                    "end_compliance_solid": fit.end_compliance_m_per_N,
                    "fit_residual": fit.max_fit_residual, "segment_compliance_closed": c0,
                    "segment_compliance_corrected": c1,
                    "cores_meet": bool(joint_cores_meet(d, R, a))})


def _last_step(r: dict) -> tuple[float, float]:
    """End compliance a and per-layer compliance b of 1/K = a + b n from the last two layer
    counts, where the collars' influence has decayed the most."""
    n, k = r["layers"][-2:], r["stiffness_N_per_m"][-2:]
    b = (1 / k[1] - 1 / k[0]) / (n[1] - n[0])
    return 1 / k[1] - b * n[1], b


def interior_records(out: list[dict]) -> dict[tuple, dict]:
    """The converged interior solve per design (R, alpha, d), the longest if several."""
    best: dict[tuple, dict] = {}
    for r in out:
        if r.get("part") == "interior" and r.get("converged") and not r.get("error"):
            key = (r["R_mm"], r["alpha_deg"], r["d_mm"])
            if key not in best or r["layers"] > best[key]["layers"]:
                best[key] = r
    return best


def solid_reference(r_fit: dict | None, r_int: dict | None):
    """The solid's interior per-segment compliance and its whole-lattice compliance 1/K(n):
    from the interior solve where there is one (its middle gaps; other lengths by adding or
    removing interior layers), else from the last step of the short layer fits."""
    if r_int is not None:
        cs = r_int["interior_segment_compliance_m_per_N"]
        n0, k0 = r_int["layers"], r_int["stiffness_N_per_m"]
        return cs, (lambda n: 1 / k0 + (n - n0) * cs / 4), f"gaps of n {n0}"
    if r_fit is None:
        raise ValueError("no interior solve and no layer fit to read the reference from")
    a, b = _last_step(r_fit)
    return 4 * b, (lambda n: a + b * n), "last step"


def stiffness_falls_with_layers(r: dict | None) -> bool:
    k = r["stiffness_N_per_m"] if r else []
    return all(k1 < k0 for k0, k1 in itertools.pairwise(k))


def validation_table(out: list[dict]) -> str:
    """The closed forms against the solid reference, per design and over the design space:
    per-segment compliance, and whole-lattice K at TABLE_LAYERS (collars included in the
    solid, absent from the closed forms). Markdown, with the failures listed under it."""
    from dasper.model.fidelity import joint_fraction

    fits = {(r["R_mm"], r["alpha_deg"], r["d_mm"]): r for r in out
            if r.get("part") == "fit-summary"}
    ints = interior_records(out)
    cols = " | ".join(f"K err n {n}: closed, corr." for n in TABLE_LAYERS)
    lines = [
        "| R mm | alpha deg | d mm | joint fraction | K(n) N/m, n = | c_seg solid m/N (from) | "
        f"closed | err | corrected | err | {cols} |",
        "|" + "---|" * (10 + len(TABLE_LAYERS)),
    ]
    seg: dict[str, list[float]] = {"closed": [], "corrected": []}
    whole: dict[int, dict[str, list[float]]] = {n: {"closed": [], "corrected": []}
                                                for n in TABLE_LAYERS}
    untrusted = []
    for key in sorted(set(fits) | set(ints)):
        R, alpha, d = key
        r_fit, r_int = fits.get(key), ints.get(key)
        pts: dict[int, float] = {}
        if r_fit:
            pts.update(zip(r_fit["layers"], r_fit["stiffness_N_per_m"], strict=True))
        if r_int:
            pts[r_int["layers"]] = r_int["stiffness_N_per_m"]
        ns = sorted(pts)
        ks = ", ".join(f"{pts[n]:.4g}" for n in ns) + " (" + ", ".join(map(str, ns)) + ")"
        if not stiffness_falls_with_layers({"stiffness_N_per_m": [pts[n] for n in ns]}):
            # a longer lattice cannot be stiffer: the reference itself is wrong here
            untrusted.append(f"R {R:g} / alpha {alpha:g} / d {d:g}: K(n) = {ks} rises with "
                             "n, not used")
            continue
        if r_int is None and (r_fit is None or len(r_fit["layers"]) < 2):
            continue
        g = LatticeGeometry(R, alpha, 10, d, d)
        cs, compliance_at, source = solid_reference(r_fit, r_int)
        c0 = float(segment_compliance_m_per_N(d, R, alpha, MAT.E_Pa, MAT.poisson))
        c1 = float(corrected_segment_compliance_m_per_N(d, R, alpha, MAT.E_Pa, MAT.poisson))
        e0, e1 = c0 / cs - 1, c1 / cs - 1
        seg["closed"].append(e0)
        seg["corrected"].append(e1)
        cells = []
        for n in TABLE_LAYERS:
            k_solid = 1 / compliance_at(n)
            w0, w1 = 4 / (n * c0) / k_solid - 1, 4 / (n * c1) / k_solid - 1
            whole[n]["closed"].append(w0)
            whole[n]["corrected"].append(w1)
            cells.append(f"{w0:+.0%}, {w1:+.0%}")
        lines.append(
            f"| {R:g} | {alpha:g} | {d:g} | {joint_fraction(g):.3f} | {ks} | {cs:.4g} "
            f"({source}) | {c0:.4g} | {e0:+.0%} | {c1:.4g} | {e1:+.0%} | "
            + " | ".join(cells) + " |")

    def stats(errs: list[float]) -> str:
        e = np.abs(errs)
        i = int(np.argmax(e))
        return (f"worst {errs[i]:+.0%}, mean {e.mean():.0%}, within 10 % on "
                f"{int(np.sum(e <= 0.10))} of {e.size}")

    lines.append("")
    m = len(seg["closed"])
    lines.append(f"Per-segment compliance over {m} designs:")
    for name in ("closed", "corrected"):
        lines.append(f"- {name}: {stats(seg[name])}")
    for n in TABLE_LAYERS:
        lines.append(f"Whole lattice at n = {n} (collars in the solid only):")
        for name in ("closed", "corrected"):
            lines.append(f"- {name}: {stats(whole[n][name])}")
    failures = untrusted + sorted({
        f"R {r['R_mm']:g} / alpha {r['alpha_deg']:g} / d {r['d_mm']:g}, n {r['layers']} "
        f"({r['part']}): " + (r.get("error") or f"not converged ({r.get('solver')})")
        for r in out if r.get("part") in ("fit", "interior")
        and (r.get("error") or not r.get("converged"))
    })
    if failures:
        lines.append("")
        lines.append("Not used (the reference failed or the CAD refused):")
        lines.extend(f"- {f}" for f in failures)
    return "\n".join(lines) + "\n"


def plots(out: list[dict]) -> None:
    """solid_convergence.png (K against dofs per order), solid_layer_fit.png (1/K against n)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conv = [r for r in out if r.get("part") == "convergence"]
    if conv:
        fig, ax = plt.subplots(figsize=(6, 4))
        for order in (1, 2):
            pts = sorted((r["dofs"], r["stiffness_N_per_m"], r["mesh_size_mm"]) for r in conv
                         if r["order"] == order and r.get("tolerance_mm") is None)
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"P{order}")
                for p in pts:
                    ax.annotate(f"h {p[2]:.2f}", (p[0], p[1]), fontsize=7)
        ax.set_xscale("log")
        ax.set_xlabel("dofs")
        ax.set_ylabel("K (N/m)")
        r0 = conv[0]
        ax.set_title(f"solid FE, R {r0['R_mm']} alpha {r0['alpha_deg']} n {r0['layers']} "
                     f"d {r0['d_mm']} mm, collars on", fontsize=9)
        ax.legend()
        fig.tight_layout()
        fig.savefig(OUT / "solid_convergence.png", dpi=120)
        plt.close(fig)
    fits = [r for r in out if r.get("part") == "fit-summary"]
    if fits:
        table = validation_table(out)
        if any(r.get("part") == "asymmetric" for r in out):
            table += ("\nThe paper designs' lattices, unequal halves (interior per layer, whole "
                      "lattice):\n\n" + asymmetric_table(out))
        print("\n" + table)
        (OUT / "solid_validation.md").write_text(table)
        from dasper.model.fidelity import joint_fraction

        fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
        ints = interior_records(out)
        for r in fits:
            k_of_n = dict(zip(r["layers"], r["stiffness_N_per_m"], strict=True))
            ri = ints.get((r["R_mm"], r["alpha_deg"], r["d_mm"]))
            if ri:
                k_of_n[ri["layers"]] = ri["stiffness_N_per_m"]
            n = np.array(sorted(k_of_n))
            ax.plot(n, [1e3 / k_of_n[k] for k in n], "o-", lw=0.8, ms=3)
        ax.set_xlabel("layers n")
        ax.set_ylabel("1/K (mm/N)")
        ax.set_yscale("log")
        ax.set_title(f"solid FE compliance against layer count, {len(fits)} designs (P2)",
                     fontsize=9)
        for key, label, mark in (("segment_compliance_closed", "closed form", "o"),
                                 ("segment_compliance_corrected", "corrected", "s")):
            xs, ys = [], []
            for r in fits:
                if not stiffness_falls_with_layers(r):
                    continue
                cs, _, _ = solid_reference(r, ints.get((r["R_mm"], r["alpha_deg"], r["d_mm"])))
                g = LatticeGeometry(r["R_mm"], r["alpha_deg"], 10, r["d_mm"], r["d_mm"])
                xs.append(joint_fraction(g))
                ys.append(r[key] / cs)
            bx.semilogy(xs, ys, mark, label=label, mfc="none")
        bx.axhspan(0.9, 1.1, color="0.85", label="10 % bound")
        bx.axvline(0.03, color="0.5", ls=":", lw=0.8)
        bx.set_xlabel("joint fraction d / sin(2 alpha) / arc")
        bx.set_ylabel("per-segment compliance: closed form / solid")
        bx.set_title("closed forms against the solid reference", fontsize=9)
        bx.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(OUT / "solid_layer_fit.png", dpi=120)
        plt.close(fig)


OUT: Path = Path(".")


def flush(out: list[dict]) -> None:
    (OUT / "results.json").write_text(json.dumps(out, indent=1))


def main() -> None:
    global OUT
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("outputs/solid"))
    ap.add_argument("--part", choices=["beam", "convergence", "fit", "interior",
                                       "interior-check", "asymmetric", "plot", "all"],
                    default="all")
    ap.add_argument("--fraction", type=float, default=2.0, help="fit mesh size: h = d / fraction")
    ap.add_argument("--layers", type=int, nargs="+", default=[3, 4, 5, 6])
    ap.add_argument("--designs", choices=["table2", "spread", "all"], default="all")
    ap.add_argument("--only", default="", help="'R,alpha,d;R,alpha,d...': just these designs")
    ap.add_argument("--interior-layers", type=int, default=INTERIOR_LAYERS,
                    help="layer count of the interior solves (part interior)")
    args = ap.parse_args()
    OUT = args.out
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "results.json"
    out: list[dict] = json.loads(path.read_text()) if path.exists() else []
    if args.part in ("beam", "all"):
        beam_check(out)
        flush(out)
    if args.part in ("convergence", "all"):
        g = LatticeGeometry(5.0, 15.0, 3, 1.11, 1.11)
        convergence(out, g, (2.0, 3.0), (1, 2), (None,))
        convergence(out, g, (1.5, 2.0), (2,), (0.05, 0.0125))
    designs = {"table2": TABLE_II, "spread": SPREAD, "all": TABLE_II + SPREAD}[args.designs]
    if args.only:
        wanted = {tuple(float(v) for v in item.split(",")) for item in args.only.split(";")}
        designs = [g for g in designs if (g.radius_mm, g.alpha_deg, g.d1_mm) in wanted]
    if args.part in ("fit", "all"):
        for g in designs:
            print(f"\n== layer fit: R {g.radius_mm} alpha {g.alpha_deg} d {g.d1_mm} ==")
            layer_fit(out, g, args.layers, args.fraction, 2)
    if args.part in ("asymmetric", "all"):
        for g in ASYMMETRIC:
            print(f"\n== asymmetric: R {g.radius_mm} alpha {g.alpha_deg:.4g} d {g.d1_mm}, "
                  f"{g.d2_mm} ==")
            interior(out, g, args.interior_layers, args.fraction, 2, part="asymmetric")
    if args.part in ("interior-check", "all"):
        interior_check(out)
    if args.part in ("interior", "all"):
        for g in designs:
            print(f"\n== interior: R {g.radius_mm} alpha {g.alpha_deg} d {g.d1_mm} ==")
            interior(out, g, args.interior_layers, args.fraction, 2)
    summarize(out)
    flush(out)
    plots(out)


if __name__ == "__main__":
    main()
