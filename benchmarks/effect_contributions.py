"""What each effect contributes to the bend and the elongation of the paper's two robots.

    python -m benchmarks.effect_contributions [--pressure-kpa 80] [--json]

Adds the physics one effect at a time, for DAS-PER A (d1 1.5 / d2 2.0 mm) and B (1.0 / 2.0):
1. silicone only (the lattice's force scaled to 1e-12: its radial hold stays, A1);
2. + the beam-bending spring: the linear Castigliano half lattices (the paper's model);
3. + nonlinear geometry: the half lattices follow the embedded reduced law instead;
4. + the strands' hoop tension, inextensible (its axial pull on the cap);
5. + the strands' stretch under that tension (the default model);
and, to separate them the other way, 2 with the strands' tension and stretch (linear + strands).
Each row: bend angle (deg, > 0 toward side 1, the softer side here), tip lateral and axial
(mm), elongation (mm), lateral / elongation, bend radius (mm), the lattice's share of the cap
load, the largest radial strain (the paper's assumption 1), valid (no warning but cautions).
"""

from __future__ import annotations

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from benchmarks.pressure_table import print_table_unless_json
from dasper.model.actuation import simulate
from dasper.model.geometry import Actuator

ROBOTS = {"A": (1.5, 2.0), "B": (1.0, 2.0)}
STEPS = (
    ("silicone only", "linear", "none", 1e-12),
    ("+ beam-bending spring (linear, the paper's)", "linear", "none", 1.0),
    ("+ nonlinear geometry (reduced law)", "reduced", "none", 1.0),
    ("+ strand hoop tension (inextensible)", "reduced", "inextensible", 1.0),
    ("+ strand stretch under hoop tension (default)", "reduced", "full", 1.0),
    ("linear spring + strand tension and stretch", "linear", "full", 1.0),
)


def rows(pressure_kPa: float) -> list[dict]:
    out = []
    for robot, (d1, d2) in ROBOTS.items():
        act = Actuator(d1_mm=d1, d2_mm=d2)
        for name, law, strands, scale in STEPS:
            s = simulate(act, [pressure_kPa], lattice_law=law, strand_model=strands,
                         stiffness_scale=(scale, scale)).states[0]
            lat, ax = s.tip_mm
            out.append({
                "robot": robot, "model": name, "lattice_law": law, "strand_model": strands,
                "bend_deg": s.bend_angle_signed_deg, "tip_lateral_mm": lat, "tip_axial_mm": ax,
                "elongation_mm": s.elongation_mm,
                "lateral_over_elongation": lat / s.elongation_mm if s.elongation_mm else 0.0,
                "bend_radius_mm": s.bend_radius_mm, "lattice_share": s.lattice_share,
                "radial_strain": max(s.radial_strain), "valid": s.valid,
                "converged": s.converged,
            })
    return out


TITLE = "effects at {:g} kPa (bend > 0 toward side 1, the thinner strands)"
COLUMNS = ("robot", "model", "bend deg", "tip lat mm", "elong mm", "lat/elong", "radius mm",
           "lattice share", "radial strain", "valid")


def cells(x: dict) -> list[str]:
    rad = ("straight" if x["bend_radius_mm"] is None or abs(x["bend_deg"]) < 1e-6
           else f"{x['bend_radius_mm']:.0f}")
    return [x["robot"], x["model"], f"{x['bend_deg']:+.2f}", f"{x['tip_lateral_mm']:.2f}",
            f"{x['elongation_mm']:.2f}", f"{x['lateral_over_elongation']:.3f}", rad,
            f"{x['lattice_share']:.3f}", f"{x['radial_strain']:.3f}",
            "yes" if x["valid"] else "no"]


def main() -> None:
    print_table_unless_json(__doc__, rows, TITLE.format, COLUMNS, cells)


if __name__ == "__main__":
    main()
