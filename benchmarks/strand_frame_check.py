"""The strands' pressure model (model/strands.py, `half_terms`) against the nonlinear frame with
the pressure's hoop load on every strand node.

    python -m benchmarks.strand_frame_check [--pressure-kpa 80] [--json]

A symmetric lattice of DAS-PER's geometry (Ris 7.5 mm, alpha 14.856 deg, 6 layer gaps, 8
elements per segment) with strands of 1.0 and 2.0 mm (DAS-PER B's two sides). Every joint's
axial place is imposed (z = lambda z0); the hoop load p ri per deformed axial length is put
on the strand nodes as radial dead loads (each segment's quarter of a gap carries
p ri lambda h pi / 2). Two joint conditions:
- free: the joints may move radially (the FREE picture: the strands alone hold the hoop load);
- held: the joints stay on their cylinder (the embedded case of the reduced law, which the
  silicone would have to provide against the hoop load).
For each, the half's axial force (middle gap) and the radial strain of the strands beside the
model's: the embedded law at lambda (flexure, no pressure) + the strands' pull on the radius
they hold, and its radial strain.
"""

from __future__ import annotations

import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.pressure_table import print_table_unless_json
from dasper.model.balance import ActuationModel, half_terms
from dasper.model.corotational import Boundary, FrameModel, solve_path
from dasper.model.frame import lattice_mesh
from dasper.model.geometry import Actuator
from dasper.model.reduced_law import gap_force_N

LAYERS, ELEMENTS = 6, 8
STRETCH = (1.2, 1.5, 2.0)
DIAMETERS_MM = (1.0, 2.0)


def frame_with_pressure(d_mm: float, lam: float, P_kPa: float, held: bool) -> dict:
    act = Actuator()
    R, al, ri = act.Ris_mm, act.lattice.alpha_deg, act.ri_mm
    mesh = lattice_mesh(d_mm, d_mm, R, al, LAYERS, ELEMENTS)
    model = FrameModel.from_mesh(mesh)
    J = mesh.joints
    bottom, upper = J[0], J[1:].ravel()
    h = 0.5 * math.pi * R * math.tan(math.radians(al))
    load = np.zeros(6 * len(mesh.nodes))
    per_segment = P_kPa * 1e-3 * ri * lam * h * math.pi / 2  # N
    ends = mesh.nodes[mesh.elements]  # (ne, 2, 3)
    phi = np.arctan2(ends[..., 1], ends[..., 0])
    share = per_segment / ELEMENTS / 2  # each element's load, half to each end
    for k in (0, 1):
        nd = mesh.elements[:, k]
        np.add.at(load, 6 * nd, share * np.cos(phi[:, k]))
        np.add.at(load, 6 * nd + 1, share * np.sin(phi[:, k]))
    fixed = [(6 * bottom[:, None] + np.arange(3)).ravel()]
    if held:
        fixed.append((6 * upper[:, None] + np.arange(2)).ravel())
    bc = Boundary(np.concatenate(fixed), 6 * upper + 2, mesh.nodes[upper, 2] * (lam - 1),
                  load_per_unit=load)
    path = solve_path(model, bc, [1.0], first_increment=0.02, max_increment=0.05,
                      with_tangent=False)
    st = path.states[-1]
    gap = LAYERS // 2
    segs = np.flatnonzero(mesh.segment_gap == gap)
    nodes = np.unique(mesh.elements[np.isin(mesh.segment, segs)].ravel())
    r = np.hypot(st.positions_m[nodes, 0], st.positions_m[nodes, 1]) / 1e-3 / R - 1
    return {"force_N": 0.5 * gap_force_N(mesh, model, st, gap),
            "radial_strain_max": float(r.max()), "converged": bool(st.converged)}


def rows(P_kPa: float) -> list[dict]:
    out = []
    for d in DIAMETERS_MM:
        m = ActuationModel.of(Actuator(d1_mm=d, d2_mm=d))
        for lam in STRETCH:
            t = half_terms(m, 1, np.array([[lam]]), np.array([P_kPa]))
            row = {"d_mm": d, "stretch": lam, "model_N": float(t["g"][0, 0]),
                   "model_flex_N": float(t["flex_N"][0, 0]),
                   "model_pull_N": float(t["pull_N"][0, 0]),
                   "model_radial": float(t["radial_strain"][0, 0])}
            for held in (False, True):
                f = frame_with_pressure(d, lam, P_kPa, held)
                key = "held" if held else "free"
                row[f"frame_{key}_N"] = f["force_N"]
                row[f"frame_{key}_radial"] = f["radial_strain_max"]
                row[f"frame_{key}_converged"] = f["converged"]
            out.append(row)
            print(f"  d {d:g} mm, stretch {lam:g} done", file=sys.stderr, flush=True)
    return out


TITLE = "half-lattice force under {:g} kPa: model vs frame with the hoop load"
COLUMNS = ("d mm", "stretch", "model N (flex + pull)", "frame, free joints N", "model/frame",
           "frame, held joints N", "model radial", "frame free radial", "frame held bulge")


def cells(x: dict) -> list[str]:
    return [f"{x['d_mm']:g}", f"{x['stretch']:g}",
            f"{x['model_N']:.3f} ({x['model_flex_N']:.3f} + {x['model_pull_N']:.3f})",
            f"{x['frame_free_N']:.3f}", f"{x['model_N'] / x['frame_free_N']:.3f}",
            f"{x['frame_held_N']:.3f}", f"{x['model_radial']:+.4f}",
            f"{x['frame_free_radial']:+.4f}", f"{x['frame_held_radial']:+.4f}"]


def main() -> None:
    print_table_unless_json(__doc__, rows, TITLE.format, COLUMNS, cells)


if __name__ == "__main__":
    main()
