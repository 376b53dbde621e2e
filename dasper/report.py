"""The design's report: report.json (for programs), report.md (for people), the plots, the
rendered parts and one 3MF with every printed part."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from model.geometry import printable_diameter_range_mm
from model.stiffness import lattice_stiffness_N_per_m


def plot_stiffness(design: Any, path: Path) -> None:
    """Stiffness against strand diameter at the design's lattice geometry, the design marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    g = design.lattice
    lo, hi = printable_diameter_range_mm(g.radius_mm, g.alpha_deg)
    d = np.linspace(0.4, max(2.6, hi + 0.2), 200)
    args = (g.radius_mm, g.alpha_deg, g.layers, design.resin)
    whole = lattice_stiffness_N_per_m(d, *args, q=4)
    half = lattice_stiffness_N_per_m(d, *args, q=2)
    fig = Figure(figsize=(6.0, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.semilogy(d, whole, color="tab:blue", label="whole lattice, d1 = d2 (q = 4)")
    ax.semilogy(d, half, color="tab:green", label="one half (q = 2)")
    # the band: the joint-core corrected closed form (docs/solid.md), where its cores stay apart
    from model.correction import corrected_lattice_stiffness_N_per_m, joint_cores_meet

    dc = np.linspace(d[0], d[-1], 15)  # smooth; each point is a 48-point quadrature
    dc = dc[~np.asarray(joint_cores_meet(dc, g.radius_mm, g.alpha_deg), dtype=bool)]
    if dc.size:
        kc = [float(corrected_lattice_stiffness_N_per_m(v, g.radius_mm, g.alpha_deg, g.layers,
                                                        design.resin.E_Pa, design.resin.poisson))
              for v in dc]
        ax.semilogy(dc, kc, color="tab:blue", ls="--", lw=1,
                    label="whole, joint-core corrected (band)")
    ax.axvspan(lo, hi, color="0.92", label=f"printable {lo:.2g}..{hi:.3g} mm")
    k1, k2 = design.solved["half_stiffness_N_per_m"]
    ax.plot([g.d1_mm], [k1], "o", color="tab:red", label=f"side 1: d1 {g.d1_mm:.3g} mm, "
            f"{k1:.3g} N/m")
    ax.plot([g.d2_mm], [k2], "s", color="tab:purple", label=f"side 2: d2 {g.d2_mm:.3g} mm, "
            f"{k2:.3g} N/m")
    if g.d1_mm == g.d2_mm:
        ax.plot([g.d1_mm], [k1 + k2], "*", color="k", ms=10,
                label=f"whole: {k1 + k2:.3g} N/m")
    ax.set_xlabel("strand diameter d (mm)")
    ax.set_ylabel("axial stiffness (N/m)")
    ax.set_title(f"Closed-form stiffness: R {g.radius_mm:g} mm, alpha {g.alpha_deg:.4g} deg, "
                 f"n {g.layers}, {design.resin.name}", fontsize=8)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    # fixed margins: tight_layout measures every text extent, a third of the plot's time
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.12, top=0.92)
    fig.savefig(path, dpi=130)


def _meshes_for_picture(design: Any) -> list[tuple[np.ndarray, np.ndarray, str, str]]:
    """The printed parts, coarsely tessellated: a picture needs no 25 um facets."""
    from cad.lattice import build_lattice

    meshes = []
    if design.lattice_mesh is not None:
        coarse = build_lattice(design.lattice, 0.15, design.lattice_mesh.end_rings)
        meshes.append((coarse.vertices, coarse.faces, "tab:orange", "internal structure"))
    if design.mold is not None:
        from molds.mold import PRINTED, print_pose, to_trimesh

        colours = {"mold_half_1": "tab:blue", "mold_half_2": "tab:green",
                   "center_pin": "tab:red"}
        for name in PRINTED:
            m = to_trimesh(print_pose(name, design.mold.parts[name]))
            meshes.append((m.vertices, m.faces, colours.get(name, "0.6"),
                           name.replace("_", " ")))
    return meshes


def printed_parts(design: Any) -> list[tuple[str, Any]]:
    """(name, trimesh in print pose, resting on z = 0) for every printed part."""
    parts = []
    if design.lattice_mesh is not None:
        m = design.lattice_mesh.to_trimesh()
        m.apply_translation(-m.bounds[0])
        parts.append(("internal_structure", m))
    if design.mold is not None:
        from molds.mold import PRINTED, print_pose, to_trimesh

        for name in PRINTED:
            parts.append((name, to_trimesh(print_pose(name, design.mold.parts[name]))))
    return parts


def place_on_plate(parts: list[tuple[str, Any]], gap_mm: float = 5.0
                   ) -> tuple[list[tuple[str, Any]], bool]:
    """Shelf-pack the parts' footprints on the Form 3 plate; whether all fit the build volume."""
    from model.constants import FORM3

    px, py, pz = (FORM3.build_x_mm.value, FORM3.build_y_mm.value, FORM3.build_z_mm.value)
    order = sorted(parts, key=lambda p: -(p[1].bounds[1][1] - p[1].bounds[0][1]))
    x = y = gap_mm
    row = 0.0
    fits = True
    placed = []
    for name, mesh in order:
        w, d, h = mesh.bounds[1] - mesh.bounds[0]
        if x + w > px - gap_mm and x > gap_mm:
            x, y, row = gap_mm, y + row + gap_mm, 0.0
        m = mesh.copy()
        m.apply_translation([x - m.bounds[0][0], y - m.bounds[0][1], -m.bounds[0][2]])
        fits &= bool(x + w <= px and y + d <= py and h <= pz)
        placed.append((name, m))
        x += w + gap_mm
        row = max(row, d)
    return placed, fits


def write_parts_3mf(design: Any, path: Path) -> bool:
    """One 3MF with every printed part placed on the build plate; False if none to write."""
    import trimesh

    parts = printed_parts(design)
    if not parts:
        return False
    placed, fits = place_on_plate(parts)
    if not fits:
        design.notes.append("3MF: the parts do not fit on one Form 3 build plate together; "
                            "all_parts.3mf holds them side by side beyond the plate")
    scene = trimesh.Scene()
    for name, mesh in placed:
        scene.add_geometry(mesh, geom_name=name, node_name=name)
    scene.metadata.update({"dasper:design": design.spec.name,
                           "dasper:d1_mm": f"{design.lattice.d1_mm:.6g}",
                           "dasper:d2_mm": f"{design.lattice.d2_mm:.6g}"})
    path.write_bytes(trimesh.exchange.threemf.export_3MF(scene))
    return True


def write_report(design: Any, work: Path) -> None:
    from dasper.pipeline import report_dict, write_json
    from dasper.render import render_meshes_png

    if design.actuation is not None:
        from model.actuation import plot_shapes

        plot_shapes(design.actuation.states, design.actuator, str(work / "actuation.png"))
    plot_stiffness(design, work / "stiffness.png")
    meshes = _meshes_for_picture(design)
    if meshes:
        render_meshes_png(meshes, str(work / "parts.png"),
                          title=f"{design.spec.name}: printed parts")
    write_parts_3mf(design, work / "all_parts.3mf")
    files = {p.name: p.stat().st_size for p in sorted(work.iterdir())}
    files["report.md"] = 0  # written below
    files["report.json"] = 0
    data = report_dict(design)
    data["files"] = sorted(files)
    (work / "report.md").write_text(markdown(design, data))
    write_json(work / "report.json", data)


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def markdown(design: Any, data: dict[str, Any]) -> str:
    s = data["solved"]
    g = design.lattice
    lines = [f"# DAS-PER design `{design.spec.name}`", "",
             f"Spec: {design.spec.source}. Target: {s['target']}.", ""]
    lines += ["## Solved design", "",
              "| quantity | value |", "|---|---|",
              f"| strand diameter side 1 (x > 0), d1 | {_fmt(s['d1_mm'])} mm |",
              f"| strand diameter side 2 (x < 0), d2 | {_fmt(s['d2_mm'])} mm |",
              f"| lattice stiffness, whole | {_fmt(s['stiffness_N_per_m'])} N/m |",
              f"| half stiffness, side 1 / side 2 | {_fmt(s['half_stiffness_N_per_m'][0])} / "
              f"{_fmt(s['half_stiffness_N_per_m'][1])} N/m |",
              f"| lattice radius R | {_fmt(g.radius_mm)} mm |",
              f"| layers n | {g.layers} |",
              f"| strand angle: requested / used (n h = length) | "
              f"{_fmt(s['alpha_requested_deg'])} / {_fmt(s['alpha_used_deg'])} deg |",
              f"| layer spacing h, lattice length | {_fmt(g.layer_spacing_mm)} mm, "
              f"{_fmt(g.length_mm)} mm |",
              f"| slit between layers, h - d/cos(alpha) | {_fmt(s['slit_mm'])} mm |",
              f"| stiffness method | {s['stiffness_method']} |",
              f"| band: closed form / joint-core corrected (whole) | "
              f"{_fmt(s['stiffness_band_N_per_m']['closed_form_N_per_m'])} / "
              f"{_fmt(s['stiffness_band_N_per_m']['corrected_N_per_m'])} N/m |",
              f"| resin | {design.resin.name}, E {design.resin.E_Pa / 1e6:g} MPa, "
              f"nu {design.resin.poisson:g} |", ""]
    if "inverse" in s:
        inv = s["inverse"]
        lines += [f"Inverse design at {inv['pressure_kPa']:g} kPa: targets {inv['targets']}, "
                  f"achieved bend {_fmt(inv['bend_angle_deg'])} deg, elongation "
                  f"{_fmt(inv['elongation_mm'])} mm, relative residual {inv['residual']:.2e}.",
                  ""]
    if data["states"]:
        lines += ["## Actuation (constant-curvature model)", "", "![actuation](actuation.png)", "",
                  "| pressure kPa | bend deg | bend radius mm | elongation mm | tip lateral, axial "
                  "mm | max silicone strain | converged | residual | warnings |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for st in data["states"]:
            tip = st["tip_mm"]
            lines.append(
                f"| {st['pressure_kPa']:g} | {_fmt(st['bend_angle_deg'])} | "
                f"{_fmt(st['bend_radius_mm'])} | {_fmt(st['elongation_mm'])} | "
                f"{_fmt(tip[0])}, {_fmt(tip[1])} | {_fmt(st['max_strain'])} | "
                f"{st['converged']} | {st['residual']:.1e} | {'; '.join(st['warnings']) or '-'} |")
        lines.append("")
    lines += ["## Stiffness", "", "![stiffness](stiffness.png)", ""]
    if "parts.png" in data["files"]:
        lines += ["## Printed parts", "", "![parts](parts.png)", ""]
    if data.get("mold"):
        lines += ["## Mold and casting", ""]
        for k, v in data["mold"].items():
            lines.append(f"- {k}: {_fmt(v) if not isinstance(v, (dict, list)) else v}")
        lines.append("")
    if data["checks"]:
        lines += ["## Printability checks", "",
                  "| part | check | status | value | limit | source |", "|---|---|---|---|---|---|"]
        for c in data["checks"]:
            unit = c.get("unit") or ""
            lines.append(f"| {c.get('part')} | {c.get('name')} | {c.get('status')} | "
                         f"{_fmt(c.get('value'))} {unit} | {_fmt(c.get('limit'))} {unit} | "
                         f"{c.get('source', '')} |")
        lines.append("")
    if data["notes"]:
        lines += ["## Notes", ""] + [f"- {n}" for n in data["notes"]] + [""]
    lines += ["## Before you print", "",
              "- SLA prints can inhibit the cure of platinum silicones such as Ecoflex: fully "
              "post-cure the prints and test a coupon first (fabrication.md, [guide]).", "",
              "## Files", ""] + [f"- `{f}`" for f in data["files"]] + [""]
    lines += ["## Timings", "", "| stage | seconds |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in data["timings_s"].items()]
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in data["versions"].items()), ""]
    return "\n".join(lines)
