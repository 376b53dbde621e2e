"""Mold generation for DAS-PER A and B beside the lattice build, in one run (issue 5).

    python -m benchmarks.bench_mold            # default tolerance (Form 3 XY resolution)
    python -m benchmarks.bench_mold --tolerance-mm 0.1

Reports the best of `--repeat` runs of build_lattice, of build_mold given that lattice, and of
check_mold; the aim is build_mold under AIM_S seconds for each design.
"""

from __future__ import annotations

import argparse

from benchmarks.timing import best_time
from dasper.cad.lattice import build_lattice
from dasper.model.constants import DEFAULT_TOLERANCE_MM
from dasper.model.geometry import Actuator
from dasper.molds.checks import check_mold
from dasper.molds.mold import build_mold

DESIGNS = {"DAS-PER A": (1.5, 2.0), "DAS-PER B": (1.0, 2.0)}
AIM_S = 1.0





def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--tolerance-mm", type=float, default=DEFAULT_TOLERANCE_MM)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    tol = args.tolerance_mm
    ok = True
    print(f"tolerance {tol:g} mm, best of {args.repeat}")
    print(f"{'design':10s} {'lattice s':>10s} {'mold s':>8s} {'checks s':>9s} "
          f"{'mold/lattice':>12s} {'triangles':>10s} {'silicone cm3':>12s}")
    for name, (d1, d2) in DESIGNS.items():
        act = Actuator(d1_mm=d1, d2_mm=d2)
        t_lat, lat = best_time(lambda a=act: build_lattice(a.lattice, tol, actuator=a), args.repeat)
        t_mold, parts = best_time(lambda a=act, la=lat: build_mold(a, tol, lattice=la), args.repeat)
        t_chk, checks = best_time(lambda p=parts: check_mold(p), 1)
        tris = sum(p.num_tri() for p in parts.parts.values())
        print(f"{name:10s} {t_lat:10.3f} {t_mold:8.3f} {t_chk:9.3f} {t_mold / t_lat:12.2f} "
              f"{tris:10d} {parts.silicone_volume_mm3 / 1000:12.2f}")
        ok &= t_mold < AIM_S and all(c.passed for c in checks)
    print(f"aim: build_mold < {AIM_S:g} s per design and all checks pass: "
          f"{'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
