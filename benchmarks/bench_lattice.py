"""Speed and scale of the printable lattice: build + export (+ checks) of DAS-PER A at the
default tolerance, and how time, triangles and file size go with tolerance and length.

Run from the repository root:  python -m benchmarks.bench_lattice [--quick]

Every time is the least of its runs (benchmarks/timing.py). DAS-PER A's build + STL is given
cold (a fresh process importing cad and writing the STL, to exit) and warm (in process, after
a first call); --quick prints only that.
"""

from __future__ import annotations

import functools
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.timing import best_time, cold_time, python_code, stat
from dasper.cad.checks import check_mesh
from dasper.cad.exchange import export_lattice, load_mesh
from dasper.cad.lattice import build_lattice, measure_deviation
from dasper.model.constants import DEFAULT_TOLERANCE_MM
from dasper.model.geometry import Actuator, LatticeGeometry

DASPER_A = Actuator(Ris_mm=7.5, alpha_deg=15.0, L_mm=50.0, d1_mm=1.5, d2_mm=2.0).lattice





def tolerance_sweep(
    tolerances_mm=(0.01, 0.0175, 0.025, 0.05, 0.1, 0.2),
    geometry: LatticeGeometry = DASPER_A,
    repeat: int = 3,
    deviation_samples: int = 50_000,
) -> list[dict]:
    """Per tolerance: triangles, build and export time (s, least of `repeat`), STL size
    (bytes) and the deviation measured against the exact surface (mm). For speed/accuracy
    charts."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for tol in tolerances_mm:
            t_build, lm = best_time(
                functools.partial(build_lattice, geometry, tolerance_mm=tol), repeat)
            path = Path(tmp) / "l.stl"
            t_export, _ = best_time(functools.partial(export_lattice, path, lm), repeat)
            dev = measure_deviation(lm, samples=deviation_samples)
            rows.append({
                "tolerance_mm": tol, "triangles": lm.triangles, "build_s": t_build,
                "export_s": t_export, "stl_bytes": path.stat().st_size,
                "deviation_max_mm": dev.max_mm, "deviation_rms_mm": dev.rms_mm,
                "deviation_with_creases_mm": dev.max_with_creases_mm,
                "predicted_mm": lm.predicted_deviation_mm,
            })
    return rows


def layer_sweep(layers=(5, 10, 20, 50, 100, 200), repeat: int = 3) -> list[dict]:
    """Build + export time and triangles against the number of layers (R 7.5, alpha 15,
    DAS-PER A diameters). Past ~56 layers the part outgrows the Form 3, so printability
    refusals are off for this study."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in layers:
            g = LatticeGeometry(7.5, 15.0, n, 1.5, 2.0)
            t_build, lm = best_time(
                functools.partial(build_lattice, g, refuse_unprintable=False), repeat)
            path = Path(tmp) / "l.stl"
            t_export, _ = best_time(functools.partial(export_lattice, path, lm), repeat)
            rows.append({"layers": n, "triangles": lm.triangles, "build_s": t_build,
                         "export_s": t_export, "stl_bytes": path.stat().st_size})
    return rows


#: a fresh process that builds DAS-PER A at the default tolerance and writes its STL
COLD_CODE = (
    "import sys, tempfile, pathlib; from dasper.cad.exchange import export_lattice; "
    "from dasper.cad.lattice import build_lattice; from dasper.model.geometry import Actuator; "
    "g = Actuator(Ris_mm=7.5, alpha_deg=15.0, L_mm=50.0, d1_mm=1.5, d2_mm=2.0).lattice; "
    "d = tempfile.mkdtemp(); export_lattice(pathlib.Path(d) / 'a.stl', build_lattice(g))"
)


def dasper_a(repeat: int = 5, cold_repeat: int = 5, quick: bool = False) -> dict:
    """DAS-PER A at the default tolerance: build + STL cold and warm; unless `quick`, build,
    export (STL and 3MF) and read back + checks apart. Times in s, each the least of its
    runs."""
    with tempfile.TemporaryDirectory() as tmp:
        stl, tmf = Path(tmp) / "a.stl", Path(tmp) / "a.3mf"

        def build_then_stl() -> tuple[float, float, Any]:
            t0 = time.perf_counter()
            lm = build_lattice(DASPER_A)
            t1 = time.perf_counter()
            export_lattice(stl, lm)
            return t1 - t0, time.perf_counter() - t1, lm

        # the build's share is read from the least disturbed run itself, so the parts add up
        first = sum(build_then_stl()[:2])
        t_build, t_stl, lm = min((build_then_stl() for _ in range(max(1, repeat))),
                                 key=lambda r: r[0] + r[1])
        out = {"geometry": DASPER_A, "tolerance_mm": DEFAULT_TOLERANCE_MM, "repeat": repeat,
               "cold_repeat": cold_repeat, "build_plus_stl_first_s": first,
               "build_plus_stl_s": t_build + t_stl, "build_s": t_build,
               "stl_bytes": stl.stat().st_size, "triangles": lm.triangles,
               "genus": lm.expected_genus,
               "build_plus_stl_cold_s": cold_time(python_code(COLD_CODE), cold_repeat)}
        if quick:
            return out
        t_stl, _ = best_time(lambda: export_lattice(stl, lm), repeat)
        t_3mf, _ = best_time(lambda: export_lattice(tmf, lm), repeat)
        t_check, _ = best_time(lambda: check_mesh(load_mesh(stl)), max(1, repeat // 2))
        out.update(export_stl_s=t_stl, export_3mf_s=t_3mf, check_s=t_check,
                   **{"3mf_bytes": tmf.stat().st_size})
        return out


def dasper_a_lines(a: dict) -> list[str]:
    g = a["geometry"]
    lines = [
        f"DAS-PER A: R {g.radius_mm} mm, alpha {g.alpha_deg:.3f} deg, n {g.layers}, "
        f"d1 {g.d1_mm}, d2 {g.d2_mm}, tolerance {a['tolerance_mm']} mm, genus {a['genus']}; "
        f"in process {stat(a['repeat'])} after a first call, cold {stat(a['cold_repeat'])} "
        "fresh processes",
        f"  build+STL: cold {a['build_plus_stl_cold_s']:.3f} s (fresh process, imports "
        f"included), first call {a['build_plus_stl_first_s']:.3f} s, warm "
        f"{a['build_plus_stl_s']:.3f} s (aim < 0.5 s warm: "
        f"{'met' if a['build_plus_stl_s'] < 0.5 else 'MISSED'})",
        f"  triangles {a['triangles']}, build {a['build_s']:.3f} s, STL "
        f"{a['stl_bytes'] / 1e6:.2f} MB",
    ]
    if "export_stl_s" in a:
        lines.append(f"  STL export {a['export_stl_s']:.3f} s, 3MF export "
                     f"{a['export_3mf_s']:.3f} s ({a['3mf_bytes'] / 1e6:.2f} MB), read back + "
                     f"checks {a['check_s']:.3f} s")
    return lines


def thickness_error(diameters=(0.6, 1.0, 1.5, 2.0), samples: int = 4000) -> list[dict]:
    """Ray wall-thickness reading on known strands: a straight rod faceted as the lattice facets
    it (straddled polygon at half the default tolerance), and the symmetric lattice's strands."""
    import trimesh

    from dasper.cad import kernel
    from dasper.cad.tessellation import circle_sides, straddle_scale

    rows = []
    for d in diameters:
        n = circle_sides(d / 2, DEFAULT_TOLERANCE_MM / 2)
        rod = kernel.cylinder(10.0, d / 2 * straddle_scale(n), segments=n)
        mesh = trimesh.Trimesh(*kernel.arrays(rod), process=False)
        rod_t = {r.name: r for r in check_mesh(mesh, samples=samples)}["wall thickness"].value
        lm = build_lattice(LatticeGeometry(7.5, 15.0, 4, d, d))
        lat_t = {r.name: r for r in check_mesh(lm.to_trimesh(), samples=samples)}[
            "wall thickness"].value
        rows.append({"d_mm": d, "sides": n, "rod_mm": rod_t, "lattice_mm": lat_t})
    return rows


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="DAS-PER A build + STL only")
    args = ap.parse_args()
    a = dasper_a(quick=args.quick)
    print("\n".join(dasper_a_lines(a)))
    if args.quick:
        return
    print()
    print("tolerance sweep (DAS-PER A)")
    print(f"{'tol um':>7} {'triangles':>9} {'build s':>8} {'export s':>8} {'STL MB':>7} "
          f"{'dev max um':>10} {'dev rms um':>10} {'w/ creases um':>13}")
    for r in tolerance_sweep():
        print(f"{r['tolerance_mm'] * 1e3:7.1f} {r['triangles']:9d} {r['build_s']:8.3f} "
              f"{r['export_s']:8.3f} {r['stl_bytes'] / 1e6:7.2f} "
              f"{r['deviation_max_mm'] * 1e3:10.1f} {r['deviation_rms_mm'] * 1e3:10.1f} "
              f"{r['deviation_with_creases_mm'] * 1e3:13.1f}")
    print()
    print("layer sweep (R 7.5, alpha 15, d1 1.5, d2 2.0, tolerance 25 um)")
    print(f"{'layers':>6} {'triangles':>9} {'build s':>8} {'export s':>8} {'STL MB':>7} "
          f"{'us/triangle':>11}")
    rows = layer_sweep()
    for r in rows:
        per = (r["build_s"] + r["export_s"]) / r["triangles"] * 1e6
        print(f"{r['layers']:6d} {r['triangles']:9d} {r['build_s']:8.3f} {r['export_s']:8.3f} "
              f"{r['stl_bytes'] / 1e6:7.2f} {per:11.2f}")
    n = np.array([r["layers"] for r in rows], float)
    t = np.array([r["build_s"] + r["export_s"] for r in rows])
    slope = np.polyfit(np.log(n[1:]), np.log(t[1:]), 1)[0]
    print(f"build+export time ~ layers^{slope:.2f} (10..{int(n[-1])} layers; 1.00 = linear)")
    print()
    print("ray wall thickness on known strands (min over 4000 rays)")
    print(f"{'d mm':>5} {'sides':>5} {'rod mm':>7} {'err %':>6} {'lattice mm':>10} {'err %':>6}")
    for r in thickness_error():
        print(f"{r['d_mm']:5.2f} {r['sides']:5d} {r['rod_mm']:7.3f} "
              f"{(r['rod_mm'] / r['d_mm'] - 1) * 100:6.1f} {r['lattice_mm']:10.3f} "
              f"{(r['lattice_mm'] / r['d_mm'] - 1) * 100:6.1f}")


if __name__ == "__main__":
    main()
