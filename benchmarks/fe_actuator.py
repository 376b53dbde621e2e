"""The 3D finite-element reference of DAS-PER A and B (model/fe_actuator.py): a mesh study and
the closed-form tube check, written to JSON with wall time and peak memory per run.

    python -m benchmarks.fe_actuator [--design A|B|both] [--mesh coarse|medium|fine|all]
        [--pressures 20,40,60,80] [--E-scale 3] [--E-mpa E] [--tube] [--json out.json]

Each (design, mesh) runs in its own process, so the peak memory is that run's. Results merge
into the JSON by (design, mesh, E, cap, pressures): runs made one at a time accumulate in one
file. NGSolve runs on one thread.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dasper.model.constants import DEFAULT_RESIN, RESINS

DESIGNS = {"A": (1.5, 2.0), "B": (1.0, 2.0)}
DEFAULT_JSON = Path(__file__).parent / "results" / "fe_actuator.json"


def _say(item) -> None:
    if isinstance(item, str):
        print(item, file=sys.stderr, flush=True)


def run_one(design: str, mesh: str, pressures: list[float], E_MPa: float,
            cap_mm: float | None = None) -> dict:
    """One FE run in this process."""
    from dasper.model.fe_actuator import MESHES, solve_fe_actuator
    from dasper.model.geometry import Actuator

    d1, d2 = DESIGNS[design]
    m = MESHES[mesh]
    extra = {} if cap_mm is None else {"cap_mm": cap_mm}
    res = solve_fe_actuator(Actuator(d1_mm=d1, d2_mm=d2, **extra), pressures, E_MPa=E_MPa,
                            mesh_mm=m["maxh_mm"], corner_mm=m["corner_h_mm"], progress=_say)
    out = res.to_json()
    out.update(design=design, mesh_name=mesh, pressures_requested_kPa=pressures)
    return out


def run_tube(mesh: str) -> dict:
    from dasper.model.fe_actuator import MESHES, tube_check

    t0 = time.perf_counter()
    rows = tube_check((4.0, 8.0), mesh_mm=MESHES[mesh]["maxh_mm"], progress=_say)
    return {"mesh_name": mesh, "rows": rows, "wall_s": time.perf_counter() - t0}


def tables(data: dict) -> str:
    """The doc's tables (markdown) from a results JSON."""
    lines = ["| pressure kPa | mesh | DOFs | cavity radius FE mm | exact mm | error | error of the "
             "radius change | axial stretch FE | exact | error of the stretch - 1 |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for t in data.get("tube_check", []):
        for r in t["rows"]:
            lines.append(
                f"| {r['pressure_kPa']:g} | {t['mesh_name']} | {r['dofs']} | "
                f"{r['cavity_radius_fe_mm']:.4f} | {r['cavity_radius_exact_mm']:.4f} | "
                f"{(r['cavity_radius_fe_mm'] / r['cavity_radius_exact_mm'] - 1) * 100:+.2f} % | "
                f"{r['radius_error'] * 100:+.2f} % | {r['axial_stretch_fe']:.5f} | "
                f"{r['axial_stretch_exact']:.5f} | {r['stretch_error'] * 100:+.2f} % |")
    lines += ["", "| design | mesh | cap mm | tets | DOFs | P kPa | tip x mm | tip z mm | "
              "bend deg | cavity dV mm^3 | wall thinning | converged | run wall s | "
              "Newton s | peak MB | stopped |", "|" + "---|" * 16]
    for r in data.get("runs", []):
        stop = (f"after {r['stopped_kPa']:.4g} kPa: {r['reason'].split(': ', 1)[-1]}"
                if r["reason"] else "-")
        rows = r["states"] or [None]
        for st in rows:
            vals = ("-",) * 7 if st is None else (
                f"{st['pressure_kPa']:g}", f"{st['tip_x_mm']:.3f}", f"{st['tip_z_mm']:.3f}",
                f"{st['bend_deg']:.3f}", f"{st['cavity_volume_change_mm3']:.0f}",
                f"{st['max_wall_thinning']:.3f}", "yes" if st["converged"] else "no")
            lines.append(
                f"| {r['design']} | {r['mesh_name']} | {r['actuator']['cap_mm']:g} | "
                f"{r['mesh']['tets']} | {r['mesh']['dofs']} | " + " | ".join(vals) +
                f" | {r['wall_s']:.0f} | {r['newton_s_mean']:.2f} | "
                f"{r['peak_memory_MB']:.0f} | {stop} |")
    return "\n".join(lines)


def _load(path: Path) -> dict:
    if path.exists():
        return json.loads(path.read_text())
    return {"runs": [], "tube_check": []}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.fe_actuator", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--design", choices=["A", "B", "both"], default="both")
    ap.add_argument("--mesh", choices=["coarse", "medium", "fine", "all"], default="coarse")
    ap.add_argument("--pressures", default="20,40,60,80", help="kPa, comma separated")
    ap.add_argument("--E-scale", type=float, default=3.0,
                    help="resin E as a multiple of the data sheet's (the coupon calibration "
                    "gives ~3.2)")
    ap.add_argument("--E-mpa", type=float, default=None, help="resin E, MPa (overrides the scale)")
    ap.add_argument("--cap-mm", type=float, default=None,
                    help="distal cap thickness, mm (default the actuator's, 3)")
    ap.add_argument("--tube", action="store_true", help="run the closed-form tube check only")
    ap.add_argument("--json", type=Path, default=DEFAULT_JSON)
    ap.add_argument("--table", action="store_true", help="print the JSON's tables (markdown)")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)  # the child process
    args = ap.parse_args(argv)

    meshes = ["coarse", "medium", "fine"] if args.mesh == "all" else [args.mesh]
    designs = ["A", "B"] if args.design == "both" else [args.design]
    pressures = [float(p) for p in args.pressures.split(",")]
    E = args.E_mpa if args.E_mpa is not None else args.E_scale * RESINS[DEFAULT_RESIN].E_Pa * 1e-6

    if args.table:
        print(tables(_load(args.json)))
        return 0
    if args.one:  # child: one case, its result to --json
        out = (run_tube(meshes[0]) if args.tube
               else run_one(designs[0], meshes[0], pressures, E, args.cap_mm))
        args.json.write_text(json.dumps(out, indent=1))
        return 0

    cases = [(None, m) for m in meshes] if args.tube else [(d, m) for d in designs for m in meshes]
    data = _load(args.json)
    for design, mesh in cases:
        with tempfile.TemporaryDirectory() as tmp:
            part = Path(tmp) / "one.json"
            cmd = [sys.executable, "-m", "benchmarks.fe_actuator", "--one", "--mesh", mesh,
                   "--pressures", args.pressures, "--E-mpa", repr(E), "--json", str(part)]
            cmd += ["--tube"] if args.tube else ["--design", design]
            cmd += [] if args.cap_mm is None else ["--cap-mm", repr(args.cap_mm)]
            print(f"== {'tube' if args.tube else design} {mesh} E {E:.4g} MPa", flush=True)
            proc = subprocess.run(cmd, env={**os.environ, "OMP_NUM_THREADS": "1"}, check=False)
            if proc.returncode != 0 or not part.exists():
                print(f"   failed (exit {proc.returncode})", flush=True)
                continue
            out = json.loads(part.read_text())
        out["command"] = "python -m benchmarks.fe_actuator " + " ".join(argv or sys.argv[1:])
        if args.tube:
            data["tube_check"] = [r for r in data.get("tube_check", [])
                                  if r["mesh_name"] != mesh] + [out]
        else:
            def key(r):
                return (r["design"], r["mesh_name"], round(r["E_MPa"], 6),
                        r["actuator"]["cap_mm"], tuple(r.get("pressures_requested_kPa", ())))

            data["runs"] = [r for r in data.get("runs", []) if key(r) != key(out)]
            data["runs"].append(out)
            for st in out["states"]:
                print(f"   {st['pressure_kPa']:5.1f} kPa  tip x {st['tip_x_mm']:7.3f}  "
                      f"z {st['tip_z_mm']:7.3f} mm  bend {st['bend_deg']:7.3f} deg  "
                      f"{st['wall_s']:7.1f} s", flush=True)
            if out["reason"]:
                print(f"   stopped: {out['reason']}", flush=True)
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(data, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
