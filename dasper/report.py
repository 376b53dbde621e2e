"""The design's report: report.json (for programs), report.md (for people), the plots, the
rendered parts and one 3MF build plate per resin."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cad.exchange import PrintPart, pack_plate, plate_file_name, threemf_bytes, write_file_atomic
from dasper.design_record import Design, report_dict, write_json
from model.geometry import printable_diameter_range_mm
from model.stiffness import lattice_stiffness_N_per_m


def plot_stiffness(design: Design, path: Path) -> None:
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
    fig.savefig(path, dpi=130, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})


#: the lattice's print orientation: the one cad.checks evaluates (z up as built)
LATTICE_ORIENTATION = ("upright as modelled: axis vertical, proximal collar (the z = 0 end) "
                       "down, raised on supports")


def printed_parts(design: Design) -> list[PrintPart]:
    """Every printed part of the design with its resin and print orientation."""
    parts = []
    if design.lattice_mesh is not None:
        m = design.lattice_mesh
        parts.append(PrintPart("internal_structure", m.vertices, m.faces, design.resin.name,
                               orientation=LATTICE_ORIENTATION))
    if design.mold is not None:
        from molds.mold import print_parts

        parts += print_parts(design.mold)
    return parts


#: zlib level of the report's own PNGs: 1 writes them in a fraction of the default 6's time
#: for slightly larger files (benchmarks/bench_design.py times the stages)
PNG_COMPRESS_LEVEL = 1


def picture_inputs(design: Design) -> dict[str, Any]:
    """What the parts picture and the mold section need, as plain arrays: made in the parent
    after the mold stage, drawn by `draw_pictures` (in the forked child, which must not call
    manifold3d: dasper/background.py)."""
    colours = {"mold_half_1": "tab:blue", "mold_half_2": "tab:green", "center_pin": "tab:red"}
    parts = printed_parts(design)
    meshes = []
    for part in parts:
        v = part.posed()
        if part.name != "internal_structure":
            v[:, 2] -= v[:, 2].min()  # on the plate, as printed
        # the lattice as built, not a coarser rebuild: drawing its extra facets costs less
        # than building a second mesh
        meshes.append((v, part.faces, colours.get(part.name, "tab:orange"),
                       part.name.replace("_", " ")))
    section = None
    if design.mold is not None:
        from molds.render import section_of

        section = section_of(design.mold)
    return {"meshes": meshes, "section": section}


def draw_plots(design: Design, work: Path) -> None:
    """The pictures of the solved design: stiffness.png, actuation.png (and a profile's)."""
    if design.profile is not None:
        from dasper.profile_design import profile_pictures

        profile_pictures(design, work)  # for zones also actuation.png, the graded body
    if (design.actuation is not None and design.actuator is not None
            and not (design.profile and design.profile.length)):
        from dasper.render import plot_shapes

        plot_shapes(design.actuation.states, design.actuator, str(work / "actuation.png"))
    plot_stiffness(design, work / "stiffness.png")


def draw_pictures(design: Design, work: Path, inputs: dict[str, Any]) -> None:
    """parts.png and mold_section.png from `picture_inputs`."""
    from dasper.render import render_meshes_png

    if inputs["meshes"]:
        render_meshes_png(inputs["meshes"], str(work / "parts.png"),
                          title=f"{design.spec.name}: printed parts (print orientation)",
                          compress_level=PNG_COMPRESS_LEVEL)
    if inputs["section"] is not None:
        from molds.render import draw_section

        write_file_atomic(work / "mold_section.png",
                          draw_section(inputs["section"], compress_level=PNG_COMPRESS_LEVEL))


def pictures(design: Design, work: Path, inbox: Callable[[], Any]) -> float:
    """The report's pictures, as the background job of `dasper design`: the plots at once,
    the parts and the section when the parent sends `picture_inputs` through `inbox`.
    Returns the job's own time (s: its wall time less the wait for the inputs)."""
    t0 = time.perf_counter()
    draw_plots(design, work)
    seconds = time.perf_counter() - t0
    inputs = inbox()  # waits for the mold stage: not the job's own time
    t0 = time.perf_counter()
    draw_pictures(design, work, inputs)
    return seconds + time.perf_counter() - t0


def write_plates(design: Design, work: Path) -> list[dict[str, Any]]:
    """One 3MF build plate per resin (a Form 3 prints one resin per job), each named for its
    resin; a plate whose parts do not fit is not written (a note says so)."""
    by_resin: dict[str, list[PrintPart]] = {}
    for part in printed_parts(design):
        by_resin.setdefault(part.resin, []).append(part)
    meta = {"dasper:design": design.spec.name, "dasper:d1_mm": f"{design.lattice.d1_mm:.6g}",
            "dasper:d2_mm": f"{design.lattice.d2_mm:.6g}"}
    plates = []
    for resin, resin_parts in by_resin.items():
        plate = pack_plate(resin_parts)
        name = plate_file_name(resin)
        names = [p.name for p in resin_parts]
        record: dict[str, Any] = {"file": name if plate.fits else None, "resin": resin,
                  "parts": names, "fits": plate.fits,
                  "message": plate.message,
                  "orientation": {p.name: p.orientation for p in resin_parts}}
        if plate.fits:
            write_file_atomic(work / name, threemf_bytes(
                plate, f"{design.spec.name}: {', '.join(names)} in {resin}",
                {"Description": "print as placed: " + "; ".join(
                    f"{p.name}: {p.orientation}" for p in resin_parts), **meta}))
        else:
            design.notes.append(f"3MF: {name} not written: {plate.message}")
        plates.append(record)
    return plates


def write_report(design: Design, work: Path, plates: list[dict[str, Any]] | None = None
                 ) -> dict[str, Any]:
    """report.md and report.json into `work` (and, without `plates`, the pictures and plates
    first, here); returns the report's data (the caller writes it again with the report
    stage's own time, `write_report_files`)."""
    if plates is None:
        draw_plots(design, work)
        draw_pictures(design, work, picture_inputs(design))
        plates = write_plates(design, work)
    files = {p.name for p in work.iterdir()} | {"report.md", "report.json"}
    data = report_dict(design)
    data["files"] = sorted(files)
    data["plates"] = plates
    data["file_resins"] = _file_resins(design, plates)
    write_report_files(design, work, data)
    return data


def write_report_files(design: Design, work: Path, data: dict[str, Any]) -> None:

    write_file_atomic(work / "report.md", markdown(design, data).encode())
    write_json(work / "report.json", data)


def _file_resins(design: Design, plates: list[dict[str, Any]]) -> dict[str, str]:
    """The resin each print file is printed in."""
    out = {}
    if design.lattice_file is not None:
        out[Path(design.lattice_file).name] = design.resin.name
    if design.mold is not None:
        from molds.mold import PRINTED

        out.update({f"{n}.stl": design.mold.rules.resin for n in PRINTED})
    out.update({p["file"]: p["resin"] for p in plates if p["file"]})
    return out


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


#: what a measured value is rounded to in the checks table, by unit: below it a value shows as
#: 0 (an overlap of -1e-16 mm^3 is float rounding of a boolean, not a volume)
ROUNDING = {"mm^3": 1e-3, "mm3": 1e-3, "mm^2": 1e-3, "mm2": 1e-3, "mm": 1e-4}


def _fmt_measured(v: Any, unit: str) -> str:
    """4 significant digits; a magnitude below the unit's ROUNDING shows as 0."""
    if isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < ROUNDING.get(unit, 0):
        return "0"
    return _fmt(v)


def _mold_table(m: dict[str, Any]) -> list[str]:
    """The mold summary (molds.mold.summary) as a table of what a user reads before casting."""
    c, cov, e = m["clearances_mm"], m["cover_mm"], m["concentricity_mm"]
    rows = [
        ("mold resin (halves and pin)", m["mold_resin"]),
        ("silicone", m["silicone"]),
        ("silicone to pour, sprues included", f"{m['silicone_volume_mm3'] / 1000:.2f} cm3"),
        ("of it: robot body / sprues (cut off)",
         f"{m['body_volume_mm3'] / 1000:.2f} / {m['sprue_volume_mm3'] / 1000:.2f} cm3"),
        ("lattice inside the mold", f"{m['lattice_volume_mm3'] / 1000:.2f} cm3"),
        ("mix (pour margin included)",
         f"{m['mix_mass_g']:.1f} g = {m['part_a_g']:.1f} g part A + {m['part_b_g']:.1f} g "
         f"part B at {m['density_g_per_cm3']:g} g/cm3, {m['pour_margin']:.0%} margin"),
        ("clearance: pin in socket / key in socket",
         f"{c['pin_in_socket']:.3g} / {c['key_in_socket']:.3g} mm"),
        ("clearance: collar in seat, radial / axial (roof)",
         f"{c['collar_in_seat_radial']:.3g} / {c['collar_in_roof_seat_axial']:.3g} mm"),
        ("nominal silicone cover over the lattice, inside / outside",
         f"{cov['inner']:.3g} / {cov['outer']:.3g} mm"),
        ("worst-case offset: pin at floor / at tip", f"{e['pin_at_floor']:.3g} / "
         f"{e['pin_at_tip']:.3g} mm"),
        ("worst-case offset: lattice seat / parting step",
         f"{e['lattice']:.3g} / {e['parting_step']:.3g} mm"),
        ("metal rod to use instead of the printed pin", f"{m['metal_rod_mm']:.3g} mm diameter"),
        ("mesh tolerance", f"{m['tolerance_mm']:g} mm"),
    ]
    return (["| quantity | value |", "|---|---|"] + [f"| {k} | {v} |" for k, v in rows]
            + ["", "Section of the assembled mold: `mold_section.png`; every number: "
               "`mold.json` and report.json `mold`; the casting steps: docs/molds.md.", ""])


def _check_value(data: dict[str, Any], name: str) -> Any:
    return next((c.get("value") for c in data["checks"]
                 if c.get("part") == "internal_structure" and c.get("name") == name), None)


def _printing(design: Design, data: dict[str, Any]) -> list[str]:
    """What the user does in the slicer (PreForm), plate by plate."""
    lines = ["## Printing", "",
             "A Form 3 prints one resin per job: one plate file per resin. Open each in "
             "PreForm, keep the orientation it is placed in, and print it in its resin.", "",
             "| plate file | resin | parts | orientation on the plate |", "|---|---|---|---|"]
    for p in data["plates"]:
        shown = f"`{p['file']}`" if p["file"] else "not written (does not fit)"
        lines.append(f"| {shown} | "
                     f"{p['resin']} | {', '.join(p['parts'])} | "
                     f"{'; '.join(f'{k}: {v}' for k, v in p['orientation'].items())} |")
    lines.append("")
    if design.lattice_mesh is not None:
        over = _check_value(data, "overhangs")
        cups = _check_value(data, "cups")
        plat = _check_value(data, "cups on the platform")
        g = design.lattice
        lines += [
            "The lattice, as the printability checks evaluated it:",
            "",
            "- **Orientation**: upright, axis vertical, the proximal collar (z = 0 end) "
            "down. Do not let PreForm re-orient it: the overhang, cup and standing checks "
            "hold for this orientation only.",
            f"- **Supports**: generate them (PreForm auto-generate, raft on). The strands run "
            f"at {g.alpha_deg:.3g} deg from level, flatter than the "
            f"{design_overhang_limit_deg():g} deg a resin print holds unsupported, so their "
            f"undersides ({_fmt_measured(over, 'mm2')} mm2, check 'overhangs') need support "
            "touch points; the lower collar's end face rests on supports, not on the platform.",
            f"- **Why the 'cups on the platform' warning**: standing flat on the platform, "
            f"the lower collar's bore is closed by the platform and holds "
            f"{_fmt_measured(plat, 'mm3')} mm3 of resin inside the ring: a suction cup "
            "that pulls on every peel and traps uncured resin. Raised on supports the bore "
            f"is open below and drains ({_fmt_measured(cups, 'mm3')} mm3 held, check 'cups'). "
            "So: print on supports. If it must sit on the platform, cut drain holes through "
            "the lower collar (dasper does not add them) or tilt it in PreForm "
            "(the checks then no longer describe the print); a collar of separate lugs "
            "instead of a closed ring would remove the cup but is not what the mold seats.",
            "",
        ]
    if design.mold is not None:
        lines += ["The mold parts lie flat on the platform without supports: the halves on "
                  "their outer face with the split face up (the sealing face and the cavity "
                  "print without support marks), the pin standing on its foot (round in the "
                  "XY plane, where the Form 3 is most accurate). Wash and post-cure them "
                  "fully before casting (below).", ""]
    return lines


def design_overhang_limit_deg() -> float:
    from model.constants import FORM3

    return FORM3.overhang_min_angle_deg.value


def markdown(design: Design, data: dict[str, Any]) -> str:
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
    if design.profile is not None:
        from dasper.profile_design import profile_markdown

        lines += profile_markdown(design)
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
    if data.get("calibration"):
        from dasper.calibration_use import design_markdown

        lines += design_markdown(data["calibration"])
    if "parts.png" in data["files"]:
        lines += ["## Printed parts", "", "![parts](parts.png)", ""]
    if data.get("mold"):
        lines += ["## Mold and casting", "", *_mold_table(data["mold"])]
    if data["checks"]:
        lines += ["## Printability checks", "",
                  "Values to 4 significant digits; volumes below 0.001 mm3, areas below "
                  "0.001 mm2 and lengths below 0.0001 mm show as 0.", "",
                  "| part | check | status | value | limit | source |", "|---|---|---|---|---|---|"]
        for c in data["checks"]:
            unit = c.get("unit") or ""
            lines.append(f"| {c.get('part')} | {c.get('name')} | {c.get('status')} | "
                         f"{_fmt_measured(c.get('value'), unit)} {unit} | "
                         f"{_fmt_measured(c.get('limit'), unit)} {unit} | "
                         f"{c.get('source', '')} |")
        lines.append("")
    if data.get("plates"):
        lines += _printing(design, data)
    if data["notes"]:
        lines += ["## Notes", ""] + [f"- {n}" for n in data["notes"]] + [""]
    if design.mold is not None:
        lines += ["## Before you cast", "",
                  "- SLA prints can inhibit the cure of platinum silicones such as Ecoflex: "
                  "fully post-cure the prints and cast a test coupon first (docs/molds.md, "
                  "Casting steps; [guide]).", ""]
    resins = data.get("file_resins", {})
    lines += ["## Files", "", "| file | resin it prints in |", "|---|---|"]
    lines += [f"| `{f}` | {resins.get(f, '-')} |" for f in data["files"]] + [""]
    lines += ["## Timings", "", "| stage | seconds |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in data["timings_s"].items()]
    if "report" not in data["timings_s"]:
        lines.append("| report | (this report is being written) |")
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in data["versions"].items()), ""]
    return "\n".join(lines)
