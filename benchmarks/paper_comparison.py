"""Our closed form beside the paper's Table II design points (R 5 mm, alpha 15 deg, n 10).

    python -m benchmarks.paper_comparison

Prints the stiffness at the paper's diameters, the diameters for the paper's targets, and the
same segment under other boundary conditions at the loaded joint (docs/model.md explains).
`--coupon` adds the coupon protocol simulated by the nonlinear frame (docs/model.md sec. 5):
small-strain, protocol and whole-stroke stiffness beside the paper's design points.
"""

from __future__ import annotations

import sys

import numpy as np

from dasper.model.castigliano_quadrature import segment_compliance_quadrature_m_per_N
from dasper.model.constants import DEFAULT_RESIN, RESINS
from dasper.model.fidelity import defect_correction, estimate_stiffness
from dasper.model.geometry import LatticeGeometry, layer_spacing_mm, printable_diameter_range_mm
from dasper.model.stiffness import (
    diameter_for_stiffness_mm,
    lattice_stiffness_N_per_m,
    segment_compliance_parts_m_per_N,
)

TABLE_II = [(5.0, 0.74), (25.0, 1.11), (125.0, 1.66)]  # (kd N/m, Dm mm), the paper's model
R_MM, ALPHA_DEG, LAYERS = 5.0, 15.0, 10


def rows() -> list[dict]:
    out = []
    for kd, dm in TABLE_II:
        out.append({
            "paper_kd": kd,
            "paper_Dm": dm,
            "K_full": float(lattice_stiffness_N_per_m(dm, R_MM, ALPHA_DEG, LAYERS)),
            "K_bending_torsion": float(lattice_stiffness_N_per_m(
                dm, R_MM, ALPHA_DEG, LAYERS, terms="bending-torsion")),
            # solved without the printable upper limit, so the table shows what our model
            # asks for even where the strands would merge (flagged beside it)
            "d_full": float(diameter_for_stiffness_mm(kd, R_MM, ALPHA_DEG, LAYERS,
                                                      d_max_mm=R_MM)),
            "d_bending_torsion": float(diameter_for_stiffness_mm(
                kd, R_MM, ALPHA_DEG, LAYERS, terms="bending-torsion", d_max_mm=R_MM)),
        })
    return out


def boundary_rows() -> list[tuple[str, list[float]]]:
    resin = RESINS[DEFAULT_RESIN]
    out = []
    for bc in ("guided", "clamped", "pinned", "pinned-guided"):
        ks = []
        for _, dm in TABLE_II:
            c = segment_compliance_quadrature_m_per_N(dm, R_MM, ALPHA_DEG, resin.E_Pa,
                                                      resin.poisson, bc)
            ks.append(4.0 / (LAYERS * c))
        out.append((bc, ks))
    return out


def main() -> None:
    print(f"Table II geometry: R {R_MM} mm, alpha {ALPHA_DEG} deg, n {LAYERS}, "
          "Flexible Resin E 10.05 MPa, nu 0.45")
    print("| paper kd (N/m) | paper Dm (mm) | our K at Dm, full (N/m) | our K at Dm, "
          "bending+torsion (N/m) | paper kd / our K (full) | our d for kd, full (mm) | "
          "our d for kd, bending+torsion (mm) |")
    print("|---|---|---|---|---|---|---|")
    d_max = printable_diameter_range_mm(R_MM, ALPHA_DEG)[1]

    def flag(d: float) -> str:
        return f"{d:.3f}" + (" (merges)" if d > d_max else "")

    for r in rows():
        print(f"| {r['paper_kd']:g} | {r['paper_Dm']:.2f} | {r['K_full']:.3f} | "
              f"{r['K_bending_torsion']:.3f} | {r['paper_kd'] / r['K_full']:.2f} | "
              f"{flag(r['d_full'])} | {flag(r['d_bending_torsion'])} |")
    print(f"(merges: above {d_max:.3f} mm adjacent layers at h = "
          f"{layer_spacing_mm(R_MM, ALPHA_DEG):.3f} mm close to less than the laser spot)")
    print()
    print("Boundary condition at the loaded joint (closed form's = guided), K in N/m:")
    print("| loaded joint | K at 0.74 | K at 1.11 | K at 1.66 | paper kd / K at 1.11 |")
    print("|---|---|---|---|---|")
    for bc, ks in boundary_rows():
        print(f"| {bc} | {ks[0]:.3f} | {ks[1]:.3f} | {ks[2]:.3f} | {25.0 / ks[1]:.2f} |")
    resin = RESINS[DEFAULT_RESIN]
    c = segment_compliance_quadrature_m_per_N(1.11, R_MM, ALPHA_DEG, resin.E_Pa, resin.poisson,
                                              "guided", span_rad=3.141592653589793 / 4)
    print(f"| guided, integrated over phi 0..pi/4 only | | {4.0 / (LAYERS * c):.3f} | | "
          f"{25.0 / (4.0 / (LAYERS * c)):.2f} |")
    print()
    print("The same points with the joint-core corrected closed form (model/correction.py):")
    print("| paper kd (N/m) | paper Dm (mm) | corrected K at Dm (N/m) | paper kd / corrected K | "
          "corrected d for kd (mm) |")
    print("|---|---|---|---|---|")
    for kd, dm in TABLE_II:
        g = LatticeGeometry(R_MM, ALPHA_DEG, LAYERS, dm, dm)
        k = estimate_stiffness(g, resin, "corrected").stiffness_N_per_m

        def inverse(scale, kd=kd):
            d = float(diameter_for_stiffness_mm(kd / (0.5 * sum(scale)), R_MM, ALPHA_DEG, LAYERS,
                                                d_max_mm=R_MM))
            return d, d

        d = defect_correction(inverse, lambda a, b: LatticeGeometry(R_MM, ALPHA_DEG, LAYERS, a, b),
                              resin, "corrected").d1_mm
        print(f"| {kd:g} | {dm:.2f} | {k:.3f} | {kd / k:.2f} | {d:.3f} |")
    print_details()
    if "--coupon" in sys.argv[1:]:
        print_coupon()


def coupon_rows() -> list[dict]:
    """The paper's protocol (5 mm steps to 30 mm) on the nonlinear frame, at the paper's Dm."""
    from dasper.cli.cmd_coupon import DEFAULT_LINEARITY_TOL, linear_region
    from dasper.model.coupon_pull import coupon_test

    out = []
    for kd, dm in TABLE_II:
        c = coupon_test(dm, dm, R_MM, ALPHA_DEG, LAYERS)
        slopes = list(np.diff(c.force_N) / 5e-3)
        k, _ = linear_region(slopes, "auto", DEFAULT_LINEARITY_TOL)
        out.append({"paper_kd": kd, "paper_Dm": dm, "closed_form": float(
            lattice_stiffness_N_per_m(dm, R_MM, ALPHA_DEG, LAYERS)),
            "small_strain": c.small_strain_stiffness_N_per_m,
            "protocol": float(np.mean(slopes[:k])), "region_mm": 5.0 * k,
            "secant_30": float(c.force_N[-1] / 30e-3)})
    return out


def print_coupon() -> None:
    print()
    print("The coupon protocol on the nonlinear frame (dasper coupon; 8 elements per segment, "
          "clamped plate), N/m:")
    print("| paper kd | paper Dm (mm) | closed form | small-strain (frame) | protocol, auto | "
          "linear region | secant 0-30 mm |")
    print("|---|---|---|---|---|---|---|")
    for r in coupon_rows():
        print(f"| {r['paper_kd']:g} | {r['paper_Dm']:.2f} | {r['closed_form']:.3f} | "
              f"{r['small_strain']:.3f} | {r['protocol']:.3f} | 0-{r['region_mm']:g} mm | "
              f"{r['secant_30']:.3f} |")


def energy_split_rows() -> list[tuple[str, dict[str, float]]]:
    """Share of each energy term in the segment compliance, paper points and design corners."""
    resin = RESINS[DEFAULT_RESIN]
    cases = [(f"Table II d {dm}", dm, R_MM, ALPHA_DEG) for _, dm in TABLE_II]
    cases += [("DAS-PER side d 1.5, R 7.5", 1.5, 7.5, 15.0), ("d 2.0, R 7.5", 2.0, 7.5, 15.0),
              ("corner d 0.5, R 10, alpha 5", 0.5, 10.0, 5.0),
              ("corner d 2.5, R 3, alpha 45", 2.5, 3.0, 45.0),
              ("corner d 2.5, R 3, alpha 5", 2.5, 3.0, 5.0)]
    out = []
    for label, d, R, a in cases:
        parts = segment_compliance_parts_m_per_N(d, R, a, resin.E_Pa, resin.poisson)
        total = sum(float(v) for v in parts.values())
        out.append((label, {k: float(v) / total for k, v in parts.items()}))
    return out


def poisson_rows() -> list[tuple[float, float]]:
    import dataclasses

    resin = RESINS[DEFAULT_RESIN]
    return [(nu, float(lattice_stiffness_N_per_m(1.11, R_MM, ALPHA_DEG, LAYERS,
                                                   dataclasses.replace(resin, poisson=nu))))
            for nu in (0.40, 0.45, 0.49)]


def print_details() -> None:
    print()
    print("Share of the segment compliance by energy term (full model):")
    print("| case | bending + torsion | shear | axial |")
    print("|---|---|---|---|")
    for label, share in energy_split_rows():
        print(f"| {label} | {share['bending_torsion']:.1%} | {share['shear']:.1%} | "
              f"{share['axial']:.2%} |")
    print()
    print("Poisson ratio of the resin, K at d 1.11 mm (N/m):")
    for nu, k in poisson_rows():
        print(f"  nu {nu:.2f}: K {k:.3f}")


if __name__ == "__main__":
    main()
