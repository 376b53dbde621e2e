"""Why the linear spring is not the default: a half lattice's force over stretch 1.0..2.0 by the
linear Castigliano spring, the reduced law and a fresh nonlinear frame solve (embedded case).

    python -m benchmarks.law_chart [--out docs/lattice_law.png] [--json]

DAS-PER's lattice (Ris 7.5 mm, alpha as built 14.856 deg) with the paper's strands 1.0, 1.5
and 2.0 mm. Prints the forces and their ratios to the frame; draws them.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import numpy as np

from dasper.model.constants import DEFAULT_RESIN
from dasper.model.geometry import Actuator
from dasper.model.reduced_law import fill_fraction, frame_curve, half_law
from dasper.model.stiffness import lattice_stiffness_N_per_m, resolve_material

STRETCH = tuple(round(1.0 + 0.1 * i, 2) for i in range(11))
DIAMETERS_MM = (1.0, 1.5, 2.0)


def curves() -> list[dict]:
    act = Actuator()
    lat = act.lattice
    mat = resolve_material(DEFAULT_RESIN)
    lam = np.array(STRETCH)
    out = []
    for d in DIAMETERS_MM:
        kL = float(lattice_stiffness_N_per_m(d, lat.radius_mm, lat.alpha_deg, lat.layers, mat,
                                             q=2)) * 1e-3 * act.L_mm
        t0 = time.perf_counter()
        law = half_law("embedded", d, lat.radius_mm, lat.alpha_deg, mat.E_Pa * 1e-6)
        F_law = law.force(lam[None, :])[0][0]
        t_law = time.perf_counter() - t0
        t0 = time.perf_counter()
        c = frame_curve("embedded", lat.alpha_deg, float(fill_fraction(d, lat.radius_mm,
                                                                       lat.alpha_deg)), lam)
        t_frame = time.perf_counter() - t0
        scale = mat.E_Pa * 1e-6 * np.pi * d**4 / 64 / lat.radius_mm**2
        out.append({"d_mm": d, "stretch": lam.tolist(), "linear_N": (kL * (lam - 1)).tolist(),
                    "reduced_N": F_law.tolist(), "frame_N": (c["f"] * scale).tolist(),
                    "time_reduced_s": t_law, "time_frame_s": t_frame})
    return out


def draw(cs: list[dict], path: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 3.6))
    FigureCanvasAgg(fig)
    for k, c in enumerate(cs):
        ax = fig.add_subplot(1, len(cs), k + 1)
        ax.plot(c["stretch"], c["linear_N"], "k--", lw=1, label="linear spring (paper)")
        ax.plot(c["stretch"], c["reduced_N"], "C0-", lw=1.5, label="reduced law")
        ax.plot(c["stretch"], c["frame_N"], "C3o", ms=4, label="nonlinear frame")
        ax.set_title(f"half lattice, d {c['d_mm']:g} mm (embedded)", fontsize=9)
        ax.set_xlabel("stretch")
        ax.set_ylabel("force (N)")
        ax.grid(True, lw=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=None, help="PNG to draw (e.g. docs/lattice_law.png)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    cs = curves()
    if args.json:
        print(json.dumps(cs, indent=2))
    else:
        print("| d mm | stretch | linear N | reduced N | frame N | linear/frame | reduced/frame |")
        print("|---|---|---|---|---|---|---|")
        for c in cs:
            for i, lam in enumerate(c["stretch"]):
                if lam == 1.0:
                    continue
                fr = c["frame_N"][i]
                print(f"| {c['d_mm']:g} | {lam:.1f} | {c['linear_N'][i]:.4f} | "
                      f"{c['reduced_N'][i]:.4f} | {fr:.4f} | {c['linear_N'][i] / fr:.3f} | "
                      f"{c['reduced_N'][i] / fr:.4f} |")
        for c in cs:
            print(f"d {c['d_mm']:g} mm: reduced law {1e3 * c['time_reduced_s']:.2f} ms (incl. "
                  f"table interpolation), frame {c['time_frame_s']:.2f} s")
    if args.out:
        draw(cs, args.out)
        print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
