"""Closed-form vs frame-FE lattice stiffness: speed, side by side in one run, and the accuracy
tables of docs/model.md (sec. 2).

    python -m benchmarks.bench_stiffness               # speed: closed form vs frame, ratio
    python -m benchmarks.bench_stiffness --table       # frame vs closed form over alpha and n
    python -m benchmarks.bench_stiffness --convergence # one segment: chord error vs N
    python -m benchmarks.bench_stiffness --conditioning # where the frame solve becomes unreliable
    python -m benchmarks.bench_stiffness --points      # (method, discretization, runtime, K)
    python -m benchmarks.bench_stiffness --profile     # joint motion along a long lattice
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from benchmarks.timing import Warm, best_time, cold_time, python_code, stat, warm_time
from dasper.model.constants import DEFAULT_RESIN, RESINS
from dasper.model.frame import (
    DEFAULT_ELEMENTS_PER_SEGMENT,
    lattice_frame,
    richardson_stiffness,
    segment_frame,
)
from dasper.model.geometry import Actuator, LatticeGeometry, alpha_for_length_deg
from dasper.model.stiffness import (
    lattice_stiffness,
    lattice_stiffness_N_per_m,
    segment_compliance_m_per_N,
)

#: the frame benchmark case of issue 2: the paper's 25 N/m stiffness sample
CASE = {"d_mm": 1.11, "radius_mm": 5.0, "alpha_deg": 15.0, "layers": 10}
AIM_US_PER_DESIGN = 20.0
#: issue 2's aim, read since issue 12 as ONE design against one frame solve of the same design:
#: the vectorised batch's per-design figure is shown beside it, never in the ratio
AIM_SPEEDUP = 1.0e4
#: a fresh process that imports the closed form and evaluates the case once
COLD_CODE = ("from dasper.model.stiffness import lattice_stiffness_N_per_m as k; "
             f"k({CASE['d_mm']}, {CASE['radius_mm']}, {CASE['alpha_deg']}, {CASE['layers']})")


def _closed_form_one() -> float:
    c = CASE
    return float(lattice_stiffness_N_per_m(c["d_mm"], c["radius_mm"], c["alpha_deg"],
                                           c["layers"]))


def time_closed_form_one(repeat: int = 7, number: int = 2000) -> Warm:
    """One design per call (what `dasper solve`/`simulate` pay): first call, then the least of
    `repeat` rounds of `number` calls, per call."""
    return warm_time(_closed_form_one, repeat, number)


def time_closed_form(n_designs: int = 100_000, repeat: int = 7) -> tuple[float, np.ndarray]:
    """Seconds for one vectorized closed-form call over `n_designs` diameters (least of
    `repeat`), and its output. The designs differ only in d: a batch figure, not one design's."""
    d = np.linspace(0.6, 2.4, n_designs)
    c = CASE
    return best_time(
        lambda: lattice_stiffness_N_per_m(d, c["radius_mm"], c["alpha_deg"], c["layers"]), repeat
    )


def time_frame(
    elements_per_segment: int = DEFAULT_ELEMENTS_PER_SEGMENT, repeat: int = 5
) -> tuple[float, float]:
    """Seconds for one whole-lattice frame solve (with its condition estimate; least of
    `repeat`), and its K."""
    c = CASE
    geo = LatticeGeometry(c["radius_mm"], c["alpha_deg"], int(c["layers"]), c["d_mm"], c["d_mm"])

    def run() -> float:
        return lattice_frame(geo, elements_per_segment=elements_per_segment).checked() \
            .stiffness_N_per_m

    return best_time(run, repeat)


def speed_accuracy_points(
    elements: tuple[int, ...] = (2, 4, 8, 16, 32, 64), repeat: int = 3
) -> list[tuple[str, int, float, float]]:
    """(method, discretization, runtime in s, stiffness in N/m) for a speed/accuracy chart.

    The closed form is one point (discretization 0, runtime of one design per call); the frame
    model one point per elements_per_segment on the benchmark case.
    """
    one = time_closed_form_one(repeat)
    points = [("closed-form", 0, one.min_s, one.result)]
    for n in elements:
        tf, k = time_frame(n, repeat)
        points.append(("frame", n, tf, k))
    return points


def figures(repeat: int = 7, cold_repeat: int = 5) -> dict[str, Any]:
    """The speed figures, each the least of its runs: cold (a fresh process importing the
    closed form and evaluating one design), warm one design per call, the vectorised batch per
    design, one frame solve, and the one-design ratio frame / closed form."""
    n = 100_000
    one = time_closed_form_one(repeat)
    t_batch, _ = time_closed_form(n, repeat)
    t_fr, k_fr = time_frame(repeat=max(3, repeat // 2))
    return {
        "repeat": repeat, "cold_repeat": cold_repeat,
        "cold_s": cold_time(python_code(COLD_CODE), cold_repeat),
        "first_call_s": one.first_s, "one_design_s": one.min_s,
        "batch_designs": n, "batch_per_design_s": t_batch / n,
        "frame_s": t_fr, "frame_elements_per_segment": DEFAULT_ELEMENTS_PER_SEGMENT,
        "ratio_frame_to_one_design": t_fr / one.min_s,
        "stiffness_N_per_m": one.result, "frame_stiffness_N_per_m": k_fr,
    }


def speed_report(f: dict[str, Any] | None = None) -> str:
    f = figures() if f is None else f
    c = CASE
    one_us = f["one_design_s"] * 1e6
    ratio = f["ratio_frame_to_one_design"]
    lines = [
        f"case: d {c['d_mm']} mm, R {c['radius_mm']} mm, alpha {c['alpha_deg']} deg, "
        f"n {c['layers']}, Flexible Resin; every time the {stat(f['repeat'])} runs",
        f"cold, a fresh process importing dasper.model.stiffness and evaluating it once: "
        f"{f['cold_s'] * 1e3:.0f} ms ({stat(f['cold_repeat'])} processes)",
        f"closed form, one design per call: first call {f['first_call_s'] * 1e6:.1f} us, then "
        f"{one_us:.1f} us (aim < {AIM_US_PER_DESIGN:g} us: "
        f"{'met' if one_us < AIM_US_PER_DESIGN else 'MISSED'})",
        f"closed form, {f['batch_designs']} designs that differ only in d in one vectorised "
        f"call: {f['batch_per_design_s'] * 1e6:.4f} us per design (a batch figure: not the "
        "cost of one design)",
        f"frame FE, whole lattice, {f['frame_elements_per_segment']} elements per segment: "
        f"{f['frame_s'] * 1e3:.2f} ms per design",
        f"ratio frame / closed form, one design each: {ratio:.3g} (aim >= {AIM_SPEEDUP:g}: "
        f"{'met' if ratio >= AIM_SPEEDUP else 'MISSED'})",
        f"stiffness: closed form {f['stiffness_N_per_m']:.4f} N/m, frame "
        f"{f['frame_stiffness_N_per_m']:.4f} N/m "
        f"(frame / closed form {f['frame_stiffness_N_per_m'] / f['stiffness_N_per_m']:.4f})",
    ]
    return "\n".join(lines)


def _frame_pair(geo: LatticeGeometry, n_el: int, plate: str = "clamped") -> tuple[Any, float]:
    """Frame result at n_el and the Richardson-extrapolated stiffness from n_el and 2 n_el."""
    coarse = lattice_frame(geo, elements_per_segment=n_el, plate=plate).checked()
    fine = lattice_frame(geo, elements_per_segment=2 * n_el, plate=plate).checked()
    return fine, richardson_stiffness(coarse.stiffness_N_per_m, fine.stiffness_N_per_m)


def table(
    alphas: tuple[float, ...] = (10.0, 15.0, 25.0, 35.0, 45.0),
    layers: tuple[int, ...] = (2, 5, 10, 20),
    radius_mm: float = 5.0,
    d_mm: float = 1.11,
    n_el: int = DEFAULT_ELEMENTS_PER_SEGMENT,
) -> str:
    """Markdown table: symmetric lattice, frame (clamped plate) vs closed form K = 4 / (n c)."""
    head = (
        "| alpha deg | n | h mm | K closed N/m | K frame N/m | frame / closed | "
        "end effect n(1 - Kc/Kf) | cond est. |\n|---|---|---|---|---|---|---|---|"
    )
    rows = [head]
    for a in alphas:
        for n in layers:
            geo = LatticeGeometry(radius_mm, a, n, d_mm, d_mm)
            k_cf = float(lattice_stiffness_N_per_m(d_mm, radius_mm, a, n))
            fine, k_fr = _frame_pair(geo, n_el)
            rows.append(
                f"| {a:g} | {n} | {geo.layer_spacing_mm:.2f} | {k_cf:.4g} | {k_fr:.4g} | "
                f"{k_fr / k_cf:.4f} | {n * (1 - k_cf / k_fr):.3f} | "
                f"{fine.condition_estimate:.1e} |"
            )
    return "\n".join(rows)


def actuator_table(n_el: int = DEFAULT_ELEMENTS_PER_SEGMENT) -> str:
    """DAS-PER-like lattices (Ris 7.5 mm, L 50 mm): whole, halves, load line of action.

    The lever arm is the eccentricity the halves' difference explains, e K / (K1 - K2): where
    the two halves act if they are read as two axial springs at +-a.
    """
    head = (
        "| lattice | plate | K closed N/m | K frame N/m | ratio | half 1 closed / frame | "
        "half 2 closed / frame | side-1 share over gaps | eccentricity mm | lever arm mm |\n"
        "|---|---|---|---|---|---|---|---|---|---|"
    )
    rows = [head]
    cases = [
        ("sym 1.5", Actuator(d1_mm=1.5, d2_mm=1.5).lattice, ("clamped",)),
        ("DAS-PER A", Actuator().lattice, ("clamped", "guided")),  # dasper.model.constants.PAPER
        ("DAS-PER B", Actuator(d1_mm=1.0, d2_mm=2.0).lattice, ("clamped",)),
        # an odd layer count: the end joints sit on x = 0 and the plate wants to slide
        ("A, n 15", LatticeGeometry(7.5, alpha_for_length_deg(7.5, 15, 50.0), 15, 1.5, 2.0),
         ("clamped", "guided")),
    ]
    for name, geo, plates in cases:
        d1, d2 = geo.d1_mm, geo.d2_mm
        cf = lattice_stiffness(d1, d2, geo.radius_mm, geo.alpha_deg, geo.layers)
        for plate in plates:
            fine, k_fr = _frame_pair(geo, n_el, plate)
            h1, h2 = fine.half_stiffness_N_per_m
            lo, hi = fine.half_split_range
            e = fine.load_eccentricity_mm
            arm = f"{e * fine.stiffness_N_per_m / (h1 - h2):.3f}" if d1 != d2 else "-"
            rows.append(
                f"| {name} (R {geo.radius_mm:g}, alpha {geo.alpha_deg:.3f}, n {geo.layers}, "
                f"d {d1:g}/{d2:g}) | {plate} | {cf.stiffness_N_per_m:.4g} | {k_fr:.4g} | "
                f"{k_fr / cf.stiffness_N_per_m:.4f} | {cf.half_stiffness_N_per_m[0]:.4g} / "
                f"{h1:.4g} | {cf.half_stiffness_N_per_m[1]:.4g} / {h2:.4g} | "
                f"{lo:.4f}..{hi:.4f} | {e:+.3f} | {arm} |"
            )
    return "\n".join(rows)


def convergence(
    alphas: tuple[float, ...] = (5.0, 15.0, 45.0),
    cases: tuple[tuple[float, float], ...] = ((3.0, 2.5), (5.0, 1.11), (10.0, 0.5)),
    elements: tuple[int, ...] = (2, 4, 8, 16, 32, 64),
) -> str:
    """Markdown table: one segment, frame / closed form - 1 against elements, and N^2 x error."""
    mat = RESINS[DEFAULT_RESIN]
    head = "| alpha deg | R mm | d mm | " + " | ".join(f"N={n}" for n in elements)
    head += " | N^2 err at N=64 | rate 32->64 |\n|" + "---|" * (3 + len(elements) + 2)
    rows = [head]
    for a in alphas:
        for R, d in cases:
            ref = float(segment_compliance_m_per_N(d, R, a, mat.E_Pa, mat.poisson))
            err = [
                segment_frame(d, R, a, mat.E_Pa, mat.poisson, n).compliance_m_per_N / ref - 1
                for n in elements
            ]
            rate = math.log2(err[-2] / err[-1])
            rows.append(
                f"| {a:g} | {R:g} | {d:g} | " + " | ".join(f"{e:+.2e}" for e in err)
                + f" | {err[-1] * elements[-1] ** 2:+.3f} | {rate:.2f} |"
            )
    return "\n".join(rows)


def conditioning(
    diameters: tuple[float, ...] = (1.0, 0.1, 0.03, 0.01, 0.003, 0.001),
) -> str:
    """Markdown table: where the frame solve's reliability flag trips as strands get thin."""
    mat = RESINS[DEFAULT_RESIN]
    head = (
        "| model | terms | d mm | cond est. | residual | converged | error vs closed form |\n"
        "|---|---|---|---|---|---|---|"
    )
    rows = [head]
    for terms in ("full", "bending-torsion"):
        for d in diameters:
            seg = segment_frame(d, 10.0, 45.0, mat.E_Pa, mat.poisson, 16, terms)
            ref = float(segment_compliance_m_per_N(d, 10.0, 45.0, mat.E_Pa, mat.poisson, terms))
            rows.append(
                f"| segment R 10 alpha 45 N 16 | {terms} | {d:g} | "
                f"{seg.condition_estimate:.1e} | {seg.residual:.1e} | {seg.converged} | "
                f"{seg.compliance_m_per_N / ref - 1:+.3e} |"
            )
        for d in diameters:
            lat = lattice_frame(LatticeGeometry(5.0, 15.0, 20, d, d), terms=terms)
            ref = float(lattice_stiffness_N_per_m(d, 5.0, 15.0, 20, terms=terms))
            rows.append(
                f"| lattice R 5 alpha 15 n 20 N 16 | {terms} | {d:g} | "
                f"{lat.condition_estimate:.1e} | {lat.residual:.1e} | {lat.converged} | "
                f"{lat.stiffness_N_per_m / ref - 1:+.3e} |"
            )
    return "\n".join(rows)


def joint_profile(
    d_mm: float = 1.11, radius_mm: float = 5.0, alpha_deg: float = 15.0, layers: int = 20
) -> str:
    """Markdown table: how the joints of a long symmetric lattice move, layer by layer.

    Per newton of plate force: radial and tangential motion of joint 0 of each layer, the axial
    stretch of each gap against the closed form's per-layer compliance c_seg / 4, and the
    joint rotation. Shows where the closed form's interior-joint conditions hold.
    """
    mat = RESINS[DEFAULT_RESIN]
    res = lattice_frame(LatticeGeometry(radius_mm, alpha_deg, layers, d_mm, d_mm)).checked()
    c_layer = float(segment_compliance_m_per_N(d_mm, radius_mm, alpha_deg, mat.E_Pa,
                                               mat.poisson)) / 4 * 1e3  # mm/N
    if res.joint_translation_mm_per_N is None or res.joint_rotation_rad_per_N is None:
        raise ArithmeticError("the frame solve returned no joint motions")
    k = np.arange(layers + 1)
    phi = k * math.pi / 2
    t = res.joint_translation_mm_per_N[:, 0, :]
    radial = t[:, 0] * np.cos(phi) + t[:, 1] * np.sin(phi)
    tangential = -t[:, 0] * np.sin(phi) + t[:, 1] * np.cos(phi)
    rot = np.linalg.norm(res.joint_rotation_rad_per_N[:, 0, :], axis=1)
    rows = [
        f"d {d_mm} mm, R {radius_mm} mm, alpha {alpha_deg} deg, n {layers}, clamped plate, "
        f"N = {DEFAULT_ELEMENTS_PER_SEGMENT}; closed-form c_seg/4 = {c_layer:.4f} mm/N",
        "",
        "| layer k | radial mm/N | tangential mm/N | gap k-1..k stretch / (c_seg/4) | "
        "rotation rad/N |",
        "|---|---|---|---|---|",
    ]
    for i in k:
        stretch = "-" if i == 0 else f"{(t[i, 2] - t[i - 1, 2]) / c_layer:.4f}"
        rows.append(
            f"| {i} | {radial[i]:+.4f} | {tangential[i]:+.1e} | {stretch} | {rot[i]:.2e} |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--table", action="store_true", help="frame vs closed form over alpha, n")
    p.add_argument("--convergence", action="store_true", help="segment chord-error table")
    p.add_argument("--conditioning", action="store_true", help="reliability flag vs d")
    p.add_argument("--points", action="store_true", help="speed/accuracy points")
    p.add_argument("--profile", action="store_true", help="joint motion along a long lattice")
    args = p.parse_args(argv)
    if args.table:
        print(f"frame: Richardson from N = {DEFAULT_ELEMENTS_PER_SEGMENT} and "
              f"{2 * DEFAULT_ELEMENTS_PER_SEGMENT} elements per segment; Flexible Resin\n")
        print(table())
        print()
        print(actuator_table())
    if args.convergence:
        print(convergence())
    if args.conditioning:
        print(conditioning())
    if args.points:
        print("method, elements per segment, runtime s, stiffness N/m")
        for m, n, t, k in speed_accuracy_points():
            print(f"{m}, {n}, {t:.3e}, {k:.6g}")
    if args.profile:
        print(joint_profile())
    if not (args.table or args.convergence or args.conditioning or args.points or args.profile):
        print(speed_report())


if __name__ == "__main__":
    main()
