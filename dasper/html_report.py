"""report.html: the design on one page that opens offline in any browser with WebGL. The
printed parts in 3D (a small hand-written viewer, dasper/viewer/viewer.js, shipped as package
data and inlined), the actuation shapes and the mold section (the report's PNGs, inlined as
base64), the solved design, the checks table and the notes: one self-contained file.

The meshes of the view are the print meshes quantized to 16 bits per coordinate over each
part's box (under 2 um for a 100 mm part); a part of more than `MAX_VIEW_TRIANGLES` triangles
is thinned for the view by vertex clustering. The print files are not touched.
"""

from __future__ import annotations

import base64
import html
import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from dasper.cad.exchange import write_file_atomic

# the same parts and the same rounding as report.md's
from dasper.report import fmt_measured, fmt_number, printed_parts

#: more triangles than this in one part are thinned for the view (the default lattice has
#: some 40 000; the finest tolerance gives a few 100 000)
MAX_VIEW_TRIANGLES = 120_000

#: the colours of parts.png (matplotlib's tab: colours), as sRGB 0..1
COLOURS = {"internal_structure": "#ff7f0e", "mold_half_1": "#1f77b4",
           "mold_half_2": "#2ca02c", "center_pin": "#d62728"}

#: the layouts the view offers: key, label (the first is shown first)
LAYOUTS = (("print", "print orientation, side by side"), ("apart", "assembled, halves apart"),
           ("assembled", "assembled, as cast"))

#: gap between the parts laid side by side (mm)
GAP_MM = 8.0

#: pictures the page inlines, with their headings, in this order
PICTURES = (("actuation.png", "Actuation (model)"), ("mold_section.png", "Mold section y = 0"))


def viewer_script() -> str:
    """The viewer's JavaScript (package data: dasper/viewer/viewer.js)."""
    return (resources.files("dasper").joinpath("viewer").joinpath("viewer.js")
            .read_text(encoding="utf-8"))


def _rgb(colour: str) -> list[float]:
    return [round(int(colour[i:i + 2], 16) / 255.0, 4) for i in (1, 3, 5)]


def _matrix(rotation: np.ndarray, translation: np.ndarray) -> list[float]:
    """A 4x4 rigid motion, column-major (WebGL's order)."""
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = translation
    return [round(float(x), 5) for x in m.T.ravel()]


def thin(vertices: np.ndarray, faces: np.ndarray, max_triangles: int = MAX_VIEW_TRIANGLES
         ) -> tuple[np.ndarray, np.ndarray]:
    """The mesh itself if it has at most `max_triangles` faces, else a coarser one for the
    view: vertices clustered on a grid (each cell's mean), collapsed faces dropped; the cell
    grows until the count fits."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if len(f) <= max_triangles:
        return v, f
    span = float(np.ptp(v, axis=0).max())
    area = float(np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]),
                                axis=1).sum()) / 2
    cell = max(np.sqrt(2.0 * area / max_triangles), 1e-6 * span)
    lo = v.min(axis=0)
    while True:
        key = np.floor((v - lo) / cell).astype(np.int64)
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        n = int(inverse.max()) + 1
        merged = np.zeros((n, 3))
        np.add.at(merged, inverse, v)
        merged /= np.bincount(inverse, minlength=n)[:, None]
        g = inverse[f]
        g = g[(g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])]
        if len(g) <= max_triangles:
            return merged, g
        cell *= 1.3


def _encoded(vertices: np.ndarray, faces: np.ndarray) -> dict[str, Any]:
    """Positions as 16-bit steps over the part's box and the faces' indices, base64."""
    lo = vertices.min(axis=0)
    span = vertices.max(axis=0) - lo
    step = np.where(span > 0, span / 65535.0, 1.0)
    q = np.rint((vertices - lo) / step).astype("<u2")
    wide = len(vertices) > 65536
    idx = faces.astype("<u4" if wide else "<u2")
    return {"lo": [float(x) for x in lo], "step": [float(x) for x in step],
            "positions": base64.b64encode(q.tobytes()).decode("ascii"),
            "indices": base64.b64encode(idx.tobytes()).decode("ascii"),
            "index_bytes": 4 if wide else 2}


def view_parts(design: Any) -> dict[str, Any]:
    """The viewer's data: every printed part (dasper.report.printed_parts) quantized, with
    its placement in each layout."""

    parts = printed_parts(design)
    mold = design.mold
    # the halves moved apart along x (their split plane), far enough to see the seated lattice
    apart = 0.0 if mold is None else float(mold.layout.half_width) + 10.0
    out, cursor = [], 0.0
    for part in parts:
        v, f = thin(part.vertices, part.faces)
        rotation = np.asarray(part.rotation, dtype=np.float64)
        posed = v @ rotation.T
        lo, hi = posed.min(axis=0), posed.max(axis=0)
        shift = np.array([cursor - lo[0], -0.5 * (lo[1] + hi[1]), -lo[2]])
        cursor += float(hi[0] - lo[0]) + GAP_MM
        side = {"mold_half_1": apart, "mold_half_2": -apart}.get(part.name, 0.0)
        placements = {"print": _matrix(rotation, shift),
                      "assembled": _matrix(np.eye(3), np.zeros(3)),
                      "apart": _matrix(np.eye(3), np.array([side, 0.0, 0.0]))}
        out.append({"name": part.name, "label": part.name.replace("_", " "),
                    "colour": _rgb(COLOURS.get(part.name, "#ff7f0e")), "resin": part.resin,
                    "triangles": len(f), "print_triangles": len(part.faces),
                    **_encoded(v, f), "placements": placements})
    layouts = [list(x) for x in LAYOUTS] if mold is not None else [list(LAYOUTS[0])]
    return {"parts": out, "layouts": layouts, "grid_mm": 10}


def _script_json(value: Any) -> str:
    """JSON safe inside a <script> element."""
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/")


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _table(head: list[str], rows: list[list[str]], cls: str = "") -> str:
    """An HTML table; the cells are HTML already."""
    attr = f' class="{cls}"' if cls else ""
    lines = [f"<table{attr}><thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head)
             + "</tr></thead><tbody>"]
    lines += ["<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows]
    return "\n".join([*lines, "</tbody></table>"])


def _solved(data: dict[str, Any]) -> str:
    s = data["solved"]
    k1, k2 = s["half_stiffness_N_per_m"]
    rows = [["strand diameter side 1 (x &gt; 0), d1", f"{fmt_number(s['d1_mm'])} mm"],
            ["strand diameter side 2 (x &lt; 0), d2", f"{fmt_number(s['d2_mm'])} mm"],
            ["lattice stiffness, whole", f"{fmt_number(s['stiffness_N_per_m'])} N/m"],
            ["half stiffness, side 1 / side 2", f"{fmt_number(k1)} / {fmt_number(k2)} N/m"],
            ["layers, strand angle", f"{s['layers']}, {fmt_number(s['alpha_used_deg'])} deg"],
            ["stiffness method", _e(s["stiffness_method"])]]
    return _table(["quantity", "value"], rows)


def _states(data: dict[str, Any]) -> str:
    rows = []
    for st in data["states"]:
        tip = st.get("tip_mm") or [None, None]
        rows.append([fmt_number(st["pressure_kPa"]), fmt_number(st["bend_angle_deg"]),
                     fmt_number(st["elongation_mm"]), f"{fmt_number(tip[0])}, {fmt_number(tip[1])}",
                     _e(st.get("converged")), _e("; ".join(st.get("warnings", [])) or "-")])
    return _table(["pressure kPa", "bend deg", "elongation mm", "tip lateral, axial mm",
                   "converged", "warnings"], rows)


def _checks(data: dict[str, Any]) -> str:

    def shown(v: Any, unit: str) -> str:
        return _e(f"{fmt_measured(v, unit)} {unit if unit != '-' else ''}".strip())

    rows = []
    for c in data["checks"]:
        unit = c.get("unit") or ""
        status = str(c.get("status"))
        about = _e(c.get("detail") or "")
        if c.get("source"):
            about += f'<div class="src">{_e(c["source"])}</div>'
        rows.append([_e(c.get("part")), _e(c.get("name")),
                     f'<span class="st st-{_e(status)}">{_e(status)}</span>',
                     shown(c.get("value"), unit), shown(c.get("limit"), unit), about])
    counts = {k: sum(1 for c in data["checks"] if c.get("status") == k)
              for k in ("pass", "warn", "fail")}
    summary = ", ".join(f"{n} {k}" for k, n in counts.items())
    return (f"<p>{_e(summary)}. Values to 4 significant digits, as in report.md.</p>\n"
            + _table(["part", "check", "status", "value", "limit", "detail and source"], rows,
                     "checks"))


def _picture(work: Path, name: str, heading: str) -> str:
    path = work / name
    if not path.exists():
        return ""
    b64 = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<section><h2>{_e(heading)}</h2><img class="pic" alt="{_e(name)}" '
            f'src="data:image/png;base64,{b64}"></section>')


STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 0 auto; max-width: 1100px;
  padding: 0 16px 40px; color: #1d2228; background: #fff; }
h1 { font-size: 22px; margin: 18px 0 4px; } h2 { font-size: 17px; margin: 26px 0 8px; }
.sub { color: #555; margin: 0 0 10px; }
table { border-collapse: collapse; margin: 6px 0; font-size: 13px; }
th, td { border: 1px solid #d5d9de; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f1f3f5; }
table.checks { width: 100%; }
table.checks td:nth-child(6) { color: #444; font-size: 12px; }
table.checks .src { color: #777; margin-top: 2px; }
td:nth-child(4), td:nth-child(5) { white-space: nowrap; }
.st { font-weight: 600; padding: 0 5px; border-radius: 3px; }
.st-pass { background: #dff3e3; color: #1e6b31; } .st-warn { background: #fff1cc; color: #7a5600; }
.st-fail { background: #fbdcdc; color: #9b1c1c; }
#dasper-view { border: 1px solid #d5d9de; border-radius: 4px; background: #f5f6f8; }
.dv-bar { display: flex; flex-wrap: wrap; gap: 6px 14px; align-items: center; padding: 6px 8px;
  border-bottom: 1px solid #d5d9de; background: #fff; border-radius: 4px 4px 0 0; }
.dv-part { display: inline-flex; align-items: center; gap: 4px; cursor: pointer; }
.dv-swatch { display: inline-block; width: 12px; height: 12px; border-radius: 2px; }
.dv-canvas { display: block; width: 100%; height: 560px; touch-action: none; cursor: grab; }
.dv-note { padding: 4px 8px; color: #555; font-size: 12px; }
img.pic { max-width: 100%; height: auto; border: 1px solid #eceef0; }
code { background: #f1f3f5; padding: 0 3px; border-radius: 3px; }
"""


def html_page(design: Any, work: Path, data: dict[str, Any],
              view: dict[str, Any] | None = None) -> str:
    """The page's text (`view`: `view_parts(design)`, made here if not given)."""
    view = view_parts(design) if view is None else view
    name = design.spec.name
    parts = [f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
             f'<meta name="viewport" content="width=device-width, initial-scale=1">'
             f'<title>dasper design {_e(name)}</title><link rel="icon" href="data:,">'
             f"<style>{STYLE}</style></head><body>",
             f"<h1>DAS-PER design <code>{_e(name)}</code></h1>",
             f'<p class="sub">Spec: {_e(design.spec.source)}. Target: '
             f"{_e(data['solved'].get('target'))}. Beside this page: report.md (the full "
             "report), the print files and the plates.</p>",
             "<section><h2>Printed parts in 3D</h2>"
             '<div id="dasper-view"></div></section>',
             f"<section><h2>Solved design</h2>{_solved(data)}</section>"]
    for file, heading in PICTURES:
        parts.append(_picture(work, file, heading))
    if data["states"]:
        parts.append(f"<section><h2>Actuation states</h2>{_states(data)}</section>")
    if data["checks"]:
        parts.append(f"<section><h2>Printability checks</h2>{_checks(data)}</section>")
    if data["notes"]:
        parts.append("<section><h2>Notes</h2><ul>"
                     + "".join(f"<li>{_e(n)}</li>" for n in data["notes"]) + "</ul></section>")
    parts.append("<section><h2>Files</h2><ul>" + "".join(
        f'<li><a href="{_e(f)}">{_e(f)}</a></li>' for f in data["files"]) + "</ul></section>")
    parts.append(f'<script type="application/json" id="dasper-parts">{_script_json(view)}'
                 "</script>")
    parts.append(f"<script>{viewer_script()}</script>")  # it holds no "</script" (a test)
    parts.append('<script>DasperViewer.start(document.getElementById("dasper-view"));</script>')
    parts.append("</body></html>\n")
    return "\n".join(parts)


def write_html(design: Any, work: Path, data: dict[str, Any],
               view: dict[str, Any] | None = None) -> Path:
    """Write report.html into `work` (after the pictures it inlines); returns its path."""
    path = Path(work) / "report.html"
    write_file_atomic(path, html_page(design, Path(work), data, view).encode("utf-8"))
    return path
