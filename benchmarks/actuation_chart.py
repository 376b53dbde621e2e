"""The actuation speed/accuracy chart: every actuation model's tip and bend of DAS-PER A and B
at 20/40/60/80 kPa against its wall time, beside the 3D reference where one was run, and the
energy model's convergence map over the design space.

    python -m benchmarks.actuation_chart [--E-mpa 36.09] [--fe benchmarks/results/fe_actuator.json]
                                         [--out docs/speed_accuracy_actuation_models.png]
                                         [--json benchmarks/results/actuation_chart.json]

Methods (all at one resin modulus, `--E-mpa`, default the default resin's built-in calibration):
the paper's model (linear springs on the cap), the balance on the cap (the default of every
command), the energy model (`--model energy`, its helix lattice) and its frame lattice variant,
and the 3D finite-element reference (model/fe_actuator.py) at each mesh it was run on, read from
its results file (`python -m benchmarks.fe_actuator` writes it; the FE is too slow to rerun
here). Wall time: the least of `--repeats` runs of the four-pressure sweep, in this process.
Accuracy: the tip's distance from the finest FE mesh's tip, over that tip's displacement from
the rest position. The map: where the energy model holds a minimum to 80 kPa over
d1, d2 in 0.6..2.4 mm, at the data-sheet modulus and at `--E-mpa`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from dasper.model.actuation import simulate
from dasper.model.balance import ActuationModel
from dasper.model.constants import DEFAULT_RESIN, RESINS
from dasper.model.energy import EnergyModel, energy_states, solve_energy
from dasper.model.geometry import Actuator

ROOT = Path(__file__).resolve().parents[1]
PRESSURES_KPA = (20.0, 40.0, 60.0, 80.0)
DESIGNS = {"A": (1.5, 2.0), "B": (1.0, 2.0)}
#: the reduced models' error against the FE above which the chart marks a point as failed
FE_TOLERANCE = 0.10


def default_modulus_MPa() -> float:
    from dasper.calibration_use import builtin_calibration

    cal = builtin_calibration(DEFAULT_RESIN, "linear")
    assert cal is not None and cal.resin_scale is not None and cal.E_nominal_Pa is not None
    return cal.E_nominal_Pa * cal.resin_scale * 1e-6


def _resin(E_MPa: float):
    return dataclasses.replace(RESINS[DEFAULT_RESIN], E_Pa=E_MPa * 1e6)


def _energy_frame(act: Actuator, E_MPa: float) -> list[dict[str, Any]]:
    """The energy model with the frame lattice (the reduced law), API only."""
    base = ActuationModel.of(act, resin=_resin(E_MPa), lattice_law="reduced",
                             strand_model="none")
    em = EnergyModel.of(base, lattice="frame")
    p = np.array(PRESSURES_KPA)
    return [_row(s) for s in energy_states(em, p, solve_energy(em, p))]


def _row(s: Any) -> dict[str, Any]:
    ok = bool(s.converged)
    return {"pressure_kPa": s.pressure_kPa, "converged": ok,
            "bend_deg": s.bend_angle_deg if ok else None,
            "tip_x_mm": abs(s.tip_x_mm) if ok else None,
            "tip_z_mm": s.tip_mm[1] if ok else None}


METHODS = {
    "paper model": lambda act, E: [_row(s) for s in simulate(
        act, PRESSURES_KPA, resin=_resin(E), model="paper").states],
    "balance (default)": lambda act, E: [_row(s) for s in simulate(
        act, PRESSURES_KPA, resin=_resin(E)).states],
    "energy, helix lattice": lambda act, E: [_row(s) for s in simulate(
        act, PRESSURES_KPA, resin=_resin(E), model="energy").states],
    "energy, frame lattice": _energy_frame,
}


def run_methods(E_MPa: float, repeats: int) -> list[dict[str, Any]]:
    out = []
    for name, (d1, d2) in DESIGNS.items():
        act = Actuator(d1_mm=d1, d2_mm=d2)
        for method, fn in METHODS.items():
            best = math.inf
            rows: list[dict[str, Any]] = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                rows = fn(act, E_MPa)
                best = min(best, time.perf_counter() - t0)
            out.append({"design": name, "method": method, "wall_s": best, "states": rows})
    return out


def read_fe(path: Path) -> list[dict[str, Any]]:
    """The FE runs of `path` as method rows: one per (design, mesh), states at our pressures.

    The results file holds a list of runs (or {"runs": [...]}), each with `design`, `mesh`
    (its name, or a table with `dofs` beside `mesh_name`), `wall_s` (or `wall_time_s`), `E_MPa`
    and `states` (pressure_kPa, tip_x_mm, tip_z_mm, bend_deg, converged)."""
    if not path.exists():
        return []
    data = json.loads(path.read_text())
    runs = data.get("runs", data) if isinstance(data, dict) else data
    rows = []
    for r in runs:
        states = {float(s["pressure_kPa"]): s for s in r.get("states", [])}
        # the reference's own file gives the cap centre's displacement and its actuator:
        # the tip's axial position is then L plus it
        body = r.get("actuator")
        z0 = float(body["L_mm"]) if isinstance(body, dict) else 0.0
        cap = float(body.get("cap_mm", Actuator().cap_mm)) if isinstance(body, dict) else None
        picked = []
        for p in PRESSURES_KPA:
            s = states.get(p)
            ok = bool(s and s.get("converged"))
            picked.append({"pressure_kPa": p, "converged": ok,
                           "bend_deg": s.get("bend_deg") if ok else None,
                           "tip_x_mm": abs(s["tip_x_mm"]) if ok else None,
                           "tip_z_mm": s["tip_z_mm"] + z0 if ok else None})
        mesh = r.get("mesh")
        name = r.get("mesh_name") or (mesh if isinstance(mesh, str) else "?")
        dofs = mesh.get("dofs") if isinstance(mesh, dict) else r.get("dofs")
        label = f"3D FE, {name} mesh" + (
            f", {cap:g} mm cap" if cap is not None and cap != Actuator().cap_mm else "")
        rows.append({"design": r["design"], "method": label, "cap_mm": cap,
                     "mesh": name, "dofs": dofs,
                     "E_MPa": r.get("E_MPa"),
                     "wall_s": r.get("wall_s", r.get("wall_time_s")), "states": picked})
    return rows


def errors_against(rows: list[dict[str, Any]], ref: dict[str, dict[str, Any]],
                   L_mm: float) -> None:
    """Each row's states gain `tip_error` (relative to the reference's tip displacement) where
    both converged; `ref` maps a design to its reference row."""
    for row in rows:
        r = ref.get(row["design"])
        if r is None:
            continue
        for s, q in zip(row["states"], r["states"], strict=True):
            if not (s["converged"] and q["converged"]):
                s["tip_error"] = None
                continue
            dx = s["tip_x_mm"] - q["tip_x_mm"]
            dz = s["tip_z_mm"] - q["tip_z_mm"]
            disp = math.hypot(q["tip_x_mm"], q["tip_z_mm"] - L_mm)
            s["tip_error"] = math.hypot(dx, dz) / disp if disp > 0 else None


def convergence_map(E_MPa: float, n: int = 10) -> dict[str, Any]:
    """Where the energy model holds a minimum to 80 kPa, over d1, d2 in 0.6..2.4 mm: the last
    pressure held per design (80 where it never lost it)."""
    d = np.linspace(0.6, 2.4, n)
    D1, D2 = np.meshgrid(d, d, indexing="ij")
    base = ActuationModel.of(Actuator(), D1.ravel(), D2.ravel(), resin=_resin(E_MPa),
                             lattice_law="linear", strand_model="none")
    em = EnergyModel.of(base)
    sol = solve_energy(em, np.array([80.0]))
    held = np.where(sol["converged"][0], 80.0, sol["lost_kPa"])
    return {"E_MPa": E_MPa, "d_mm": d.tolist(), "held_kPa": held.reshape(n, n).tolist()}


def chart(rows: list[dict[str, Any]], maps: list[dict[str, Any]], out: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 8.0), dpi=100)
    FigureCanvasAgg(fig)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    colors = {m: f"C{i}" for i, m in enumerate(methods)}
    for k, design in enumerate(DESIGNS):
        ax = fig.add_subplot(2, 3, 1 + k)
        for r in rows:
            if r["design"] != design:
                continue
            xs = [s["tip_x_mm"] for s in r["states"] if s["converged"]]
            zs = [s["tip_z_mm"] - 50.0 for s in r["states"] if s["converged"]]
            ax.plot(xs, zs, "o-", color=colors[r["method"]], label=r["method"], ms=4)
        ax.set_title(f"DAS-PER {design}: tip at 20/40/60/80 kPa", fontsize=9)
        ax.set_xlabel("tip sideways (mm)")
        ax.set_ylabel("tip up (mm)")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7)
    ax = fig.add_subplot(2, 3, 3)
    for r in rows:
        errs = [s.get("tip_error") for s in r["states"]]
        errs = [e for e in errs if e is not None]
        if errs and r["wall_s"]:
            ax.loglog([r["wall_s"]], [max(max(errs), 1e-4)], "o" if r["design"] == "A" else "s",
                      color=colors[r["method"]])
    ax.axhline(FE_TOLERANCE, color="k", lw=0.8, ls="--")
    ax.set_xlabel("wall time of the 4-pressure sweep (s)")
    ax.set_ylabel("largest tip error vs finest FE")
    ax.set_title("speed / accuracy (o A, s B)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    for k, mp in enumerate(maps):
        ax = fig.add_subplot(2, 3, 4 + k)
        d = mp["d_mm"]
        im = ax.imshow(np.array(mp["held_kPa"]).T, origin="lower", vmin=0, vmax=80,
                       extent=(d[0], d[-1], d[0], d[-1]), cmap="viridis", aspect="auto")
        ax.set_xlabel("d1 (mm)")
        ax.set_ylabel("d2 (mm)")
        ax.set_title(f"energy model: pressure held (kPa), E {mp['E_MPa']:.4g} MPa", fontsize=9)
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--E-mpa", type=float, default=None)
    ap.add_argument("--fe", default=str(ROOT / "benchmarks" / "results" / "fe_actuator.json"))
    ap.add_argument("--out", default=str(ROOT / "docs" / "speed_accuracy_actuation_models.png"))
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" /
                                          "actuation_chart.json"))
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    E = args.E_mpa if args.E_mpa is not None else default_modulus_MPa()
    fe = read_fe(Path(args.fe))
    fe_E = {r["E_MPa"] for r in fe if r.get("E_MPa")}
    if fe_E and args.E_mpa is None:
        E = float(sorted(fe_E)[0])  # the reduced models at the modulus the FE was run at
    rows = run_methods(E, args.repeats) + [r for r in fe if not r.get("E_MPa")
                                           or abs(r["E_MPa"] - E) < 1e-6 * E]
    finest: dict[str, dict[str, Any]] = {}
    for r in rows:
        if (r["method"].startswith("3D FE") and r.get("dofs")
                and r.get("cap_mm") in (None, Actuator().cap_mm)):
            if r["design"] not in finest or r["dofs"] > finest[r["design"]]["dofs"]:
                finest[r["design"]] = r
    errors_against(rows, finest, Actuator().L_mm)
    maps = [convergence_map(RESINS[DEFAULT_RESIN].E_Pa * 1e-6), convergence_map(E)]
    chart(rows, maps, Path(args.out))
    Path(args.json).write_text(json.dumps({"E_MPa": E, "rows": rows, "maps": maps}, indent=1))
    for r in rows:
        cells = []
        for s in r["states"]:
            if not s["converged"]:
                cells.append(f"{s['pressure_kPa']:g}: lost")
                continue
            err = s.get("tip_error")
            tail = f" ({err:+.1%})" if err is not None else ""
            cells.append(f"{s['pressure_kPa']:g}: {s['bend_deg']:.1f} deg "
                         f"({s['tip_x_mm']:.1f}, {s['tip_z_mm'] - 50:.1f}){tail}")
        wall = f"{r['wall_s']:.3g} s" if r["wall_s"] else "?"
        print(f"{r['design']} | {r['method']} | {wall} | " + "; ".join(cells))
    for mp in maps:
        held = np.array(mp["held_kPa"])
        print(f"map E {mp['E_MPa']:.4g} MPa: {int((held >= 80).sum())}/{held.size} designs "
              f"hold 80 kPa; lowest held {held.min():.1f} kPa")
    print(f"wrote {args.out} and {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
