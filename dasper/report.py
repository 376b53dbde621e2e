"""The design's report: report.json (for programs), report.md (for people), the plots, the
rendered parts and one 3MF build plate per resin."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dasper.cad.exchange import (
    BOOKKEEPING,
    PrintPart,
    pack_plate,
    plate_file_name,
    threemf_bytes,
    write_file_atomic,
)
from dasper.design_record import Design, graded_zones, report_dict, write_json
from dasper.model.geometry import printable_diameter_range_mm
from dasper.model.stiffness import lattice_stiffness_N_per_m


def plot_stiffness(design: Design, path: Path) -> None:
    """Stiffness against strand diameter at the design's lattice geometry, the design marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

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
    from dasper.model.correction import corrected_lattice_stiffness_N_per_m, joint_cores_meet

    dc = np.linspace(d[0], d[-1], 15)  # smooth; each point is a 48-point quadrature
    dc = dc[~np.asarray(joint_cores_meet(dc, g.radius_mm, g.alpha_deg), dtype=bool)]
    if dc.size:
        kc = [float(corrected_lattice_stiffness_N_per_m(v, g.radius_mm, g.alpha_deg, g.layers,
                                                        design.resin.E_Pa, design.resin.poisson))
              for v in dc]
        ax.semilogy(dc, kc, color="tab:blue", ls="--", lw=1,
                    label="whole, joint-core corrected (band)")
    ax.axvspan(lo, hi, color="0.92", label=f"printable {lo:.2g}..{hi:.3g} mm")
    assert design.solution is not None
    k1, k2 = design.solution.stiffness.half_stiffness_N_per_m
    ax.plot([g.d1_mm], [k1], "o", color="tab:red", label=f"side 1: d1 {g.d1_mm:.3g} mm, "
            f"{k1:.3g} N/m")
    ax.plot([g.d2_mm], [k2], "s", color="tab:purple", label=f"side 2: d2 {g.d2_mm:.3g} mm, "
            f"{k2:.3g} N/m")
    if g.d1_mm == g.d2_mm:
        ax.plot([g.d1_mm], [k1 + k2], "*", color="k", ms=10,
                label=f"whole: {k1 + k2:.3g} N/m")
    ax.set_xlabel("strand diameter d (mm)")
    ax.set_ylabel("axial stiffness (N/m)")
    # y given: where the automatic placement puts it (nothing is drawn above the axes), without
    # that placement measuring every tick label first (a fifth of the plot's time)
    ax.set_title(f"Closed-form stiffness: R {g.radius_mm:g} mm, alpha {g.alpha_deg:.4g} deg, "
                 f"n {g.layers}, {design.resin.name}", fontsize=8, y=1.0)
    # the decades as plain text (10⁻¹, 10⁰, ...), as the default's look: its mathtext
    # labels build matplotlib's TeX parser, a tenth of a second of the pictures' time
    ax.yaxis.set_major_formatter(FuncFormatter(_power_of_ten))
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    # fixed margins: tight_layout measures every text extent, a third of the plot's time
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.12, top=0.92)
    fig.savefig(path, dpi=130, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _power_of_ten(value: float, _position: Any = None) -> str:
    """A log axis' tick label: 10 and the exponent as superscript digits ("10⁻²")."""
    if not (value > 0 and math.isfinite(value)):
        return ""
    exponent = math.log10(value)
    if abs(exponent - round(exponent)) > 1e-9:  # not a decade: as a number
        return f"{value:g}"
    return "10" + str(round(exponent)).translate(_SUPERSCRIPT)


#: the lattice's print orientation: the one dasper.cad.checks evaluates (z up as built)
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
        from dasper.molds.plates import print_parts

        parts += print_parts(design.mold)
    return parts


#: zlib level of the report's own PNGs: 1 writes them in a fraction of the default 6's time
#: for slightly larger files (benchmarks/bench_design.py times the stages)
PNG_COMPRESS_LEVEL = 1


def picture_inputs(design: Design, lattice: Any = None) -> dict[str, Any]:
    """What the parts picture and the mold section need, as plain arrays: made in the parent
    after the mold stage, drawn by `draw_pictures` (in the forked child, which must not call
    manifold3d: dasper/background.py). `lattice`: the lattice mesh to draw (a coarser build,
    dasper.pipeline.picture_lattice), default the printed one."""
    colours = {"mold_half_1": "tab:blue", "mold_half_2": "tab:green", "center_pin": "tab:red"}
    parts = printed_parts(design)
    meshes = []
    for part in parts:
        v, faces = part.posed(), part.faces
        if part.name == "internal_structure" and lattice is not None:
            v, faces = np.array(lattice.vertices, dtype=float), lattice.faces
        if part.name != "internal_structure":
            v[:, 2] -= v[:, 2].min()  # on the plate, as printed
        meshes.append((v, faces, colours.get(part.name, "tab:orange"),
                       part.name.replace("_", " ")))
    section = None
    if design.mold is not None:
        from dasper.molds.render import section_of

        section = section_of(design.mold)
    return {"meshes": meshes, "section": section}


def draw_plots(design: Design, work: Path) -> None:
    """The pictures of the solved design: stiffness.png, actuation.png (and a profile's)."""
    if design.profile is not None:
        from dasper.profile_report import profile_pictures

        profile_pictures(design, work)  # for zones also actuation.png, the graded body
    if (design.actuation is not None and design.actuator is not None
            and not (design.profile and design.profile.length)):
        from dasper.render import plot_shapes

        plot_shapes(design.actuation.states, design.actuator, str(work / "actuation.png"),
                    compress_level=PNG_COMPRESS_LEVEL)
    plot_stiffness(design, work / "stiffness.png")


def draw_pictures(design: Design, work: Path, inputs: dict[str, Any]) -> None:
    """parts.png and mold_section.png from `picture_inputs`."""
    from dasper.render import render_meshes_png

    if inputs["meshes"]:
        render_meshes_png(inputs["meshes"], str(work / "parts.png"),
                          title=f"{design.spec.name}: printed parts (print orientation)",
                          compress_level=PNG_COMPRESS_LEVEL)
    if inputs["section"] is not None:
        from dasper.molds.render import draw_section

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
        record["advice"] = plate_advice(design, resin_parts)
        plates.append(record)
    return plates


def plate_advice(design: Design, parts: list[PrintPart]) -> dict[str, dict[str, Any]]:
    """How to print each part of a plate (dasper.cad.checks.print_advice), by part name: from the
    checks `dasper check` runs on the plate, part by part, against the part's resin's rules.

    The lattice's checks ran on its STL read back (stage 'checks'); every other part is
    checked as posed for the plate, the mesh the plate's file holds (reading the file back,
    as `dasper check` does, gives the same rows: the tests hold the two to each other; it cost
    a third of a second per design): by the checks' job beside the mold stage
    (dasper/design_checks.py), else here. Its rows join the design's checks."""
    from dasper.cad.checks import check_mesh, print_advice
    from dasper.cad.exchange import as_trimesh
    from dasper.design_checks import LATTICE, resin_key

    out = {}
    for part in parts:
        key = resin_key(design, part)
        results = design.mesh_checks.get(part.name)
        if results is None:  # not checked beside the mold stage (`write_report` alone)
            results = check_mesh(as_trimesh(part.posed(), part.faces), material=key)
            design.mesh_checks[part.name] = results
        if part.name != LATTICE:  # the lattice's rows joined the checks in stage 'checks'
            design.checks += [{"part": part.name, **r.to_dict()} for r in results]
        out[part.name] = print_advice(part.name, results, key).to_dict()
    return out


def write_report(design: Design, work: Path, plates: list[dict[str, Any]] | None = None
                 ) -> dict[str, Any]:
    """report.md and report.json into `work` (and, without `plates`, the pictures and plates
    first, here); returns the report's data (the caller writes it again with the report
    stage's own time, `write_report_files`, and report.html from it,
    `dasper.html_report.write_html`)."""
    if plates is None:
        draw_plots(design, work)
        draw_pictures(design, work, picture_inputs(design))
        plates = write_plates(design, work)
    files = {p.name for p in work.iterdir() if p.name not in BOOKKEEPING}
    files |= {"report.md", "report.json", "report.html"}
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
        from dasper.molds.mold import PRINTED

        out.update({f"{n}.stl": design.mold.rules.resin for n in PRINTED})
    out.update({p["file"]: p["resin"] for p in plates if p["file"]})
    return out


def fmt_number(v: Any, digits: int = 4) -> str:
    """A table cell: "-" for none, a float to `digits` significant digits, else as is."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


#: what a measured value is rounded to in the checks table, by unit: below it a value shows as
#: 0 (an overlap of -1e-16 mm^3 is float rounding of a boolean, not a volume)
ROUNDING = {"mm^3": 1e-3, "mm3": 1e-3, "mm^2": 1e-3, "mm2": 1e-3, "mm": 1e-4}


def fmt_measured(v: Any, unit: str) -> str:
    """4 significant digits; a magnitude below the unit's ROUNDING shows as 0."""
    if isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < ROUNDING.get(unit, 0):
        return "0"
    return fmt_number(v)


def _mold_table(m: dict[str, Any]) -> list[str]:
    """The mold summary (dasper.molds.files.summary) as a table of what a user reads before
    casting."""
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
               "`mold.json` and report.json `mold`; the casting steps: Casting, below.", ""])


def _printing(design: Design, data: dict[str, Any]) -> list[str]:
    """What the user does in the slicer (PreForm), plate by plate and part by part: the advice
    `dasper check` gives for each part of the plate (report.json plates[].advice)."""
    lines = ["## Printing", "",
             "A Form 3 prints one resin per job: one plate file per resin. Open each in "
             "PreForm, keep the orientation it is placed in (the checks and the advice below "
             "hold for that orientation only), and print it in its resin.", "",
             "| plate file | resin | parts | orientation on the plate |", "|---|---|---|---|"]
    for p in data["plates"]:
        shown = f"`{p['file']}`" if p["file"] else "not written (does not fit)"
        lines.append(f"| {shown} | "
                     f"{p['resin']} | {', '.join(p['parts'])} | "
                     f"{'; '.join(f'{k}: {v}' for k, v in p['orientation'].items())} |")
    lines += ["", "Each part, from its checks in this orientation against its resin's rules "
              "(the same advice `dasper check` prints for each part of the plate file):", ""]
    for p in data["plates"]:
        for name in p["parts"]:
            advice = p.get("advice", {}).get(name)
            if advice is None:
                continue
            lines += [f"**{name}** ({p['resin']}; {advice['resin']} rules):", ""]
            lines += [f"- {line}" for line in advice["advice"]] + [""]
    return lines


def _casting(design: Design, data: dict[str, Any]) -> list[str]:
    """This design's casting steps, with its own masses and dimensions (mold.json)."""
    from dasper.model.constants import SILICONES

    if design.mold is None or not data.get("mold"):
        return []
    m, rules, lay = data["mold"], design.mold.rules, design.mold.layout
    sil = SILICONES[m["silicone"]]
    ra, rb = sil.mix_ratio_by_mass
    keys = 2 * len(lay.key_z)
    return [
        "## Casting", "",
        "The numbers are this design's (`mold.json`); the silicone's pot life and cure time: "
        f"{sil.handling_source}.", "",
        "1. **Post-cure.** Wash the mold parts, flush the pin's air channel and the key "
        "sockets, and fully post-cure them: an SLA print that is not fully cured can inhibit "
        f"the cure of a platinum silicone such as {sil.name} [guide]. Before the first robot, "
        "cast a small test piece against a post-cured print.",
        "2. **Release.** Spray or brush mold release on the cavity, the split faces, the pin "
        "and the collar seats.",
        "3. **Assemble.** Lay mold_half_1 split face up, put center_pin in its half socket "
        "and the lattice (internal_structure) around it, each end collar in its half groove "
        "(side 1, the d1 strands, toward half 1 if the split line is to mark it). Close "
        f"mold_half_2 over it on the {keys} keys, clamp the two outer flats with binder clips "
        "or rubber bands, and stand the mold on its floor (proximal end down).",
        f"4. **Mix** {m['mix_mass_g']:.2f} g of {sil.name}: {m['part_a_g']:.2f} g part A and "
        f"{m['part_b_g']:.2f} g part B ({ra:g}:{rb:g} by mass): the "
        f"{m['silicone_volume_mm3'] / 1000:.2f} cm3 the mold takes (of it the robot's body "
        f"{m['body_volume_mm3'] / 1000:.2f} cm3, the sprues {m['sprue_volume_mm3'] / 1000:.2f} "
        f"cm3) and a {m['pour_margin']:.0%} pour margin.",
        f"5. **Degas** under vacuum only if you can pour within the pot life of about "
        f"{sil.pot_life_min:g} min; without a vacuum chamber, pour from a little height in a "
        "thin stream, which breaks most bubbles.",
        f"6. **Pour** at once, in a thin stream into the {rules.spout_cup_d_mm.value:g} mm "
        f"pour cup, until silicone stands in all {rules.vent_count} vents.",
        f"7. **Cure** about {sil.cure_min:g} min at room temperature, the mold standing; "
        "leave it longer for a first try.",
        "8. **Demold with the pin.** Unclip and pry the halves apart at the notches (a "
        "screwdriver in a notch, twisted): they come off sideways, the sprues with the "
        f"casting. The pin's foot sticks out {lay.socket_depth:g} mm below the proximal end: "
        "hold the casting, twist the pin to break its adhesion and pull it straight out; air "
        "flows up its channel to the tip hole, so the cap is not sucked in. With a "
        f"{m['metal_rod_mm']:.3g} mm metal rod in place of the printed pin, pull it slowly "
        "while sliding a blunt needle along it to let air in.",
        f"9. **Trim.** Cut the sprues flush with the distal face (the "
        f"{rules.spout_neck_d_mm.value:g} mm neck and the {rules.vent_d_mm.value:g} mm vents) "
        "and trim the flash on the split line. Leave the lattice's end collars standing "
        f"{m['collar_proud_of_end_faces_mm']:.3g} mm proud of the end faces: they locate the "
        "lattice, and a cut there would run through its end joints.",
        "",
    ]


def invalid_line(invalid: list[dict[str, Any]]) -> str:
    """report.md's first line when a model state is invalid: which kinds, where and why."""
    # the reasons travel in the line itself: the docs are not installed beside the report
    return "**Invalid model state** (exit code 1): " + "; ".join(g["text"] for g in invalid) + "."


def _diameters(d_mm: float, zones: list[tuple[str, float, float]], side: int) -> str:
    """A side's diameter, or a graded side's per zone (and its largest)."""
    if not zones:
        return f"{fmt_number(d_mm)} mm"
    per_zone = ", ".join(f"{name} {fmt_number(z[side - 1])}" for name, *z in zones)
    return f"graded: {per_zone} mm (largest {fmt_number(d_mm)} mm)"


def _state_warnings(design: Design, index: int, state: dict[str, Any]) -> str:
    """The actuation table's warnings cell: each warning short (kind and value), marked
    caution or invalid; the reasons are said once, in the notes or the first line."""
    states = design.actuation.states if design.actuation is not None else ()
    found = getattr(states[index], "findings", ()) if index < len(states) else ()
    if len(found) != len(state["warnings"]):
        return "; ".join(state["warnings"]) or "-"
    return "; ".join(f"{'invalid' if f.invalid else 'caution'}: "
                     f"{f.where + ': ' if f.where else ''}{f.kind} ({f.value:.3g})"
                     for f in found) or "-"


def markdown(design: Design, data: dict[str, Any]) -> str:
    s = data["solved"]
    g = design.lattice
    # an invalid model state is the first thing the report says (exit code 1)
    invalid = data.get("model_state", {}).get("invalid") or []
    lines = [invalid_line(invalid), ""] if invalid else []
    lines += [f"# DAS-PER design `{design.spec.name}`", "",
              f"Spec: {design.spec.source}. Target: {s['target']}.", ""]
    zones = graded_zones(design)
    largest = " (each side's largest strands)" if zones else ""
    lines += ["## Solved design", "",
              "| quantity | value |", "|---|---|",
              f"| strand diameter side 1 (x > 0), d1 | {_diameters(s['d1_mm'], zones, 1)} |",
              f"| strand diameter side 2 (x < 0), d2 | {_diameters(s['d2_mm'], zones, 2)} |",
              f"| lattice stiffness, whole{largest} | {fmt_number(s['stiffness_N_per_m'])} N/m |",
              f"| half stiffness, side 1 / side 2 | {fmt_number(s['half_stiffness_N_per_m'][0])} / "
              f"{fmt_number(s['half_stiffness_N_per_m'][1])} N/m |",
              f"| lattice radius R | {fmt_number(g.radius_mm)} mm |",
              f"| layers n | {g.layers} |",
              f"| strand angle: requested / used (n h = length) | "
              f"{fmt_number(s['alpha_requested_deg'])} / {fmt_number(s['alpha_used_deg'])} deg |",
              f"| layer spacing h, lattice length | {fmt_number(g.layer_spacing_mm)} mm, "
              f"{fmt_number(g.length_mm)} mm |",
              f"| slit between layers, h - d/cos(alpha) | {fmt_number(s['slit_mm'])} mm |",
              f"| stiffness method | {s['stiffness_method']} |",
              f"| band: closed form / joint-core corrected (whole) | "
              f"{fmt_number(s['stiffness_band_N_per_m']['closed_form_N_per_m'])} / "
              f"{fmt_number(s['stiffness_band_N_per_m']['corrected_N_per_m'])} N/m |",
              f"| resin | {design.resin.name}, E {design.resin.E_Pa / 1e6:g} MPa, "
              f"nu {design.resin.poisson:g} |", ""]
    if "inverse" in s:
        inv = s["inverse"]
        lines += [f"Inverse design at {inv['pressure_kPa']:g} kPa: targets {inv['targets']}, "
                  f"achieved bend {fmt_number(inv['bend_angle_deg'])} deg, elongation "
                  f"{fmt_number(inv['elongation_mm'])} mm, relative residual "
                  f"{inv['residual']:.2e}.",
                  ""]
    if design.profile is not None:
        from dasper.profile_report import profile_markdown

        lines += profile_markdown(design)
    if data["states"]:
        lines += ["## Actuation (constant-curvature model)", "", "![actuation](actuation.png)", "",
                  "| pressure kPa | bend deg | bend radius mm | elongation mm | tip lateral, axial "
                  "mm | max silicone strain | converged | residual | warnings |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for i, st in enumerate(data["states"]):
            tip = st["tip_mm"]
            lines.append(
                f"| {st['pressure_kPa']:g} | {fmt_number(st['bend_angle_deg'])} | "
                f"{fmt_number(st['bend_radius_mm'])} | {fmt_number(st['elongation_mm'])} | "
                f"{fmt_number(tip[0])}, {fmt_number(tip[1])} | {fmt_number(st['max_strain'])} | "
                f"{st['converged']} | {st['residual']:.1e} | {_state_warnings(design, i, st)} |")
        lines.append("")
    lines += ["## Stiffness", "", "![stiffness](stiffness.png)", ""]
    if data.get("calibration"):
        from dasper.calibration_use import design_markdown

        lines += design_markdown(data["calibration"])
    if "parts.png" in data["files"]:
        lines += ["## Printed parts", "", "![parts](parts.png)", "",
                  "In 3D (rotate, zoom, each part on or off): `report.html`, one file that "
                  "opens offline in a browser.", ""]
    if data.get("mold"):
        lines += ["## Mold and casting", "", *_mold_table(data["mold"])]
    if data["checks"]:
        from dasper.cad.checks import rule_text

        lines += ["## Printability checks", "",
                  "Values to 4 significant digits; volumes below 0.001 mm3, areas below "
                  "0.001 mm2 and lengths below 0.0001 mm show as 0.", "",
                  "The rule says which way a limit works: the check passes when its value "
                  "is >= (at least) or <= (at most) the limit, or within the tolerance shown "
                  "of it.", "",
                  "| part | check | status | value | rule | limit | source |",
                  "|---|---|---|---|---|---|---|"]
        for c in data["checks"]:
            unit = c.get("unit") or ""
            lines.append(f"| {c.get('part')} | {c.get('name')} | {c.get('status')} | "
                         f"{fmt_measured(c.get('value'), unit)} {unit} | "
                         f"{rule_text(c.get('comparison', ''), c.get('tolerance'))} | "
                         f"{fmt_measured(c.get('limit'), unit)} {unit} | "
                         f"{c.get('source', '')} |")
        lines.append("")
    if data.get("plates"):
        lines += _printing(design, data)
    lines += _casting(design, data)
    if data["notes"]:
        lines += ["## Notes", ""] + [f"- {n}" for n in data["notes"]] + [""]
    resins = data.get("file_resins", {})
    lines += ["## Files", "", "| file | resin it prints in |", "|---|---|"]
    lines += [f"| `{f}` | {resins.get(f, '-')} |" for f in data["files"]] + [""]
    lines += ["## Timings", "", "| stage | seconds |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in data["timings_s"].items()]
    if "report" not in data["timings_s"]:
        lines.append("| report | (this report is being written) |")
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in data["versions"].items()), ""]
    return "\n".join(lines)
