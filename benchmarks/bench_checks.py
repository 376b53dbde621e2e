"""Cost of the printability and mold checks on DAS-PER A at the default tolerance (issue 12).

    python -m benchmarks.bench_checks            # best of 5, each check separately
    python -m benchmarks.bench_checks --repeat 3

Prints the least wall time of `--repeat` runs of: check_mesh on the lattice read back from its
STL, each mesh check alone (by name in dasper.cad.checks.MESH_CHECKS, when that registry exists),
and check_mold on the built mold; then each check's value, so a change in speed can be seen
not to change a result.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from benchmarks.timing import best_time
from dasper.cad.exchange import export_lattice, read_surface
from dasper.cad.lattice import build_lattice
from dasper.model.constants import DEFAULT_TOLERANCE_MM
from dasper.model.geometry import Actuator
from dasper.molds.checks import check_mold
from dasper.molds.mold import build_mold


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    from dasper.cad import checks, mesh_queries

    act = Actuator()
    lat = build_lattice(act.lattice, DEFAULT_TOLERANCE_MM, actuator=act)
    with tempfile.TemporaryDirectory() as tmp:
        mesh = read_surface(export_lattice(Path(tmp) / "a.stl", lat))  # as the design reads it
    t_mesh, res = best_time(lambda: checks.check_mesh(mesh), args.repeat)
    print(f"DAS-PER A lattice, {len(mesh.faces)} triangles, tolerance {DEFAULT_TOLERANCE_MM} mm, "
          f"best of {args.repeat}")
    print(f"check_mesh {t_mesh:.3f} s")
    # the wall-thickness rays alone, as check_mesh casts them (same samples on both trees)
    import numpy as np

    rng = np.random.default_rng(0)
    areas = mesh.area_faces
    pick = rng.choice(len(areas), size=4000, p=areas / areas.sum())
    pts = np.einsum("ij,ijk->ik", rng.dirichlet((1.0, 1.0, 1.0), 4000), mesh.triangles[pick])
    t_ray, hits = best_time(lambda: mesh_queries.first_hits(mesh.triangles, pts,
                                                            -mesh.face_normals[pick], 6.0),
                            args.repeat)
    print(f"first_hits (4000 wall-thickness rays) {t_ray:.3f} s, min {np.min(hits):.6f} mm")
    registry = getattr(checks, "MESH_CHECKS", None)
    if registry:
        for name in registry:
            t, _ = best_time(lambda n=name: checks.check_mesh(mesh, only=(n,)), args.repeat)
            print(f"  {name:<24s} {t:.3f} s")
    parts = build_mold(act, DEFAULT_TOLERANCE_MM, lattice=lat)
    t_mold, mres = best_time(lambda: check_mold(parts), args.repeat)
    print(f"check_mold {t_mold:.3f} s")
    for r in [*res, *mres]:
        print(f"  {r.name:<58s} {r.status if hasattr(r, 'status') else r.passed!s:<5} "
              f"{r.value!r}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
