"""Cross-check of model/corotational.py against an independent implementation: OpenSeesPy's
Corotational transformation (elasticBeamColumn elements) on the same lattice mesh, pulled as
the free coupon, over the whole stroke.

    pip install ".[crosscheck]"          # OpenSeesPy: research/education licence, never default
    python -m benchmarks.crosscheck_opensees [--d 1.11] [--radius-mm 5] [--layers 10]
                                             [--stroke-mm 30] [--step-mm 5]

Both sides use Euler-Bernoulli beams (OpenSees's elasticBeamColumn has no shear flexibility),
the same nodes and elements, the layer-0 joints clamped, the layer-n joints held in x, y and
rotation, tied in z (equalDOF) and moved by displacement control. Prints the force of each at
every step and the largest relative difference; exit status 1 above 2 %.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from dasper.model import corotational as cr
from dasper.model.constants import DEFAULT_RESIN
from dasper.model.coupon_pull import coupon_boundary
from dasper.model.frame import lattice_mesh
from dasper.model.stiffness import resolve_material
from dasper.model.units import MM

#: the issue's bar for an independent implementation over the whole stroke
TOLERANCE = 0.02


def opensees_coupon(mesh, material, strokes_mm: list[float], substeps: int = 20) -> np.ndarray:
    """Pull force (N) at each stroke by OpenSeesPy (units mm, N, MPa inside)."""
    import openseespy.opensees as ops

    mat = resolve_material(material)
    E = mat.E_Pa / 1e6
    G = E / (2 * (1 + mat.poisson))
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    x = mesh.nodes / MM
    for i, p in enumerate(x):
        ops.node(i + 1, *map(float, p))
    bottom, top = mesh.joints[0], mesh.joints[-1]
    for n in bottom:
        ops.fix(int(n) + 1, 1, 1, 1, 1, 1, 1)
    for n in top:
        ops.fix(int(n) + 1, 1, 1, 0, 1, 1, 1)
    ops.equalDOF(int(top[0]) + 1, int(top[1]) + 1, 3)
    for e, (i, j) in enumerate(mesh.elements):
        d = mesh.diameter_m[e] / MM
        A, I = math.pi * d**2 / 4, math.pi * d**4 / 64
        mid = 0.5 * (x[i] + x[j])
        axis = x[j] - x[i]
        vecxz = np.array([mid[0], mid[1], 0.0])  # radial: never along a strand
        if np.linalg.norm(np.cross(vecxz, axis)) < 1e-9 * np.linalg.norm(axis):
            vecxz = np.array([0.0, 0.0, 1.0])
        ops.geomTransf("Corotational", e + 1, *map(float, vecxz))
        ops.element("elasticBeamColumn", e + 1, int(i) + 1, int(j) + 1, A, E, G, 2 * I, I, I,
                    e + 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(int(top[0]) + 1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.test("NormUnbalance", 1e-10, 50)
    ops.algorithm("Newton")
    forces = []
    done = 0.0
    for s in strokes_mm:
        du = (s - done) / substeps
        ops.integrator("DisplacementControl", int(top[0]) + 1, 3, du)
        ops.analysis("Static")
        if ops.analyze(substeps) != 0:
            raise RuntimeError(f"OpenSees did not converge before {s:g} mm")
        done = s
        forces.append(ops.getLoadFactor(1))
    ops.wipe()
    return np.array(forces)


def ours(mesh, material, strokes_mm: list[float]) -> np.ndarray:
    mat = resolve_material(material)
    model = cr.FrameModel(mesh.nodes, mesh.elements, mesh.diameter_m, mat.E_Pa, mat.poisson,
                          shear_flexible=False)
    path = cr.solve_path(model, coupon_boundary(mesh), [s * MM for s in strokes_mm],
                         first_increment=0.2 * MM, max_increment=min(strokes_mm[0], 2.0) * MM)
    if not all(s.converged for s in path.states):
        raise RuntimeError(f"our solve did not converge: {path.message}")
    return np.array([s.reaction for s in path.states[1:]])


def crosscheck(d1_mm: float, d2_mm: float, radius_mm: float, alpha_deg: float, layers: int,
               stroke_mm: float, step_mm: float, elements_per_segment: int = 8,
               material: str = DEFAULT_RESIN) -> dict:
    mesh = lattice_mesh(d1_mm, d2_mm, radius_mm, alpha_deg, layers, elements_per_segment)
    strokes = [step_mm * (i + 1) for i in range(round(stroke_mm / step_mm))]
    t0 = time.perf_counter()
    f_ours = ours(mesh, material, strokes)
    t1 = time.perf_counter()
    f_ops = opensees_coupon(mesh, material, strokes)
    t2 = time.perf_counter()
    rel = np.abs(f_ours - f_ops) / np.abs(f_ops)
    return {"stroke_mm": strokes, "ours_N": f_ours, "opensees_N": f_ops, "rel_diff": rel,
            "max_rel_diff": float(rel.max()), "seconds_ours": t1 - t0,
            "seconds_opensees": t2 - t1, "elements": len(mesh.elements)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--d", type=float, default=1.11)
    ap.add_argument("--d2", type=float, default=None)
    ap.add_argument("--radius-mm", type=float, default=5.0)
    ap.add_argument("--angle-deg", type=float, default=15.0)
    ap.add_argument("--layers", type=int, default=10)
    ap.add_argument("--stroke-mm", type=float, default=30.0)
    ap.add_argument("--step-mm", type=float, default=5.0)
    ap.add_argument("--elements-per-segment", type=int, default=8)
    a = ap.parse_args(argv)
    try:
        import openseespy.opensees  # noqa: F401
    except ImportError:
        print("openseespy is not installed: pip install '.[crosscheck]'", file=sys.stderr)
        return 2
    r = crosscheck(a.d, a.d2 if a.d2 else a.d, a.radius_mm, a.angle_deg, a.layers,
                   a.stroke_mm, a.step_mm, a.elements_per_segment)
    print(f"lattice d {a.d:g}/{a.d2 or a.d:g} mm, R {a.radius_mm:g} mm, alpha {a.angle_deg:g} "
          f"deg, n {a.layers}, {r['elements']} elements (Euler-Bernoulli, clamped plate)")
    print(f"{'stroke_mm':>9} {'ours_N':>10} {'opensees_N':>11} {'rel_diff':>9}")
    for s, f1, f2, e in zip(r["stroke_mm"], r["ours_N"], r["opensees_N"], r["rel_diff"],
                            strict=True):
        print(f"{s:9.3g} {f1:10.5g} {f2:11.5g} {100 * e:8.3f}%")
    print(f"largest difference {100 * r['max_rel_diff']:.3f} % (bar {100 * TOLERANCE:g} %); "
          f"time ours {r['seconds_ours']:.1f} s, OpenSees {r['seconds_opensees']:.1f} s")
    return 0 if r["max_rel_diff"] <= TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
