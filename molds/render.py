"""The picture a user checks before printing: the assembled mold cut in half on the plane y = 0,
with the lattice and the silicone inside, drawn from manifold cross-sections (matplotlib, Agg).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dasper.cad.kernel import Manifold

if TYPE_CHECKING:  # matplotlib loads only when a picture is drawn (`import molds` stays light)
    from matplotlib.figure import Figure
    from matplotlib.patches import PathPatch

#: fill colours of the section, by layer drawn bottom to top
COLOURS = {
    "mold_half_1": "#8da0cb",
    "mold_half_2": "#66c2a5",
    "center_pin": "#fc8d62",
    "silicone": "#f2e6a6",
    "lattice": "#d62728",
}
LABELS = {
    "mold_half_1": "mold half 1 (x > 0, keys)",
    "mold_half_2": "mold half 2 (x < 0, key sockets)",
    "center_pin": "center pin (air channel)",
    "silicone": "silicone (Ecoflex), sprues included",
    "lattice": "lattice (flexible resin)",
}


def section_xz(m: Manifold) -> list[np.ndarray]:
    """Contours (x, z) of the section of `m` by the plane y = 0."""
    # rotate about x by +90 deg: new z = old y, new y = -old z
    polys = m.rotate((90.0, 0.0, 0.0)).slice(0.0).to_polygons()
    return [np.column_stack((np.asarray(p)[:, 0], -np.asarray(p)[:, 1])) for p in polys]


def _patch(contours: list[np.ndarray], **kw) -> PathPatch | None:
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    if not contours:
        return None
    verts, codes = [], []
    for c in contours:
        verts.extend([*c.tolist(), c[0].tolist()])
        codes.extend([Path.MOVETO] + [Path.LINETO] * (len(c) - 1) + [Path.CLOSEPOLY])
    return PathPatch(Path(verts, codes), **kw)


def _label_bore(ax: Any, lay: Any) -> None:
    """Name the pin's bore where the picture shows it, the labels on mold half 2 (x < 0) with
    a leader to the axis: the air channel in the pin's foot (in the floor's socket) and the
    hole through its tip (the label on the block's wall, outside the cavity)."""
    box = {"boxstyle": "square,pad=0.2", "fc": "white", "lw": 0}
    line = {"arrowstyle": "-", "linewidth": 0.5}
    left = -lay.half_width + 0.4
    z_foot = -0.5 * lay.socket_depth
    ax.annotate(f"bore Ø{2 * lay.channel_r:.2g} mm:\nair channel,\nopen at the foot",
                xy=(0.0, z_foot), xytext=(left, z_foot), fontsize=5, va="center", ha="left",
                bbox=box, arrowprops=line)
    ax.annotate(f"Ø{2 * lay.tip_vent_r:.2g} mm\ntip hole", xy=(0.0, lay.pin_top - 0.2),
                xytext=(left, lay.pin_top - 0.2), fontsize=5, va="center", ha="left",
                bbox=box, arrowprops=line)


@dataclass(frozen=True)
class Section:
    """What the section picture shows, as plain data: the contours (x, z) of each layer and
    the numbers it prints. Made where the manifolds are (`section_of`); drawn anywhere, also
    in a forked process that must not call manifold3d (dasper/background.py)."""

    contours: dict[str, list[np.ndarray]]
    layout: Any  # a dasper.molds.layout.MoldLayout: the mold's dimensions, mm
    actuator: Any  # dasper.model.geometry.Actuator
    silicone_volume_mm3: float
    part_a_g: float
    part_b_g: float


def section_of(parts) -> Section:
    """The section y = 0 of the assembled mold (a dasper.molds.mold.MoldParts)."""
    layers = {
        "mold_half_1": parts.parts["mold_half_1"],
        "mold_half_2": parts.parts["mold_half_2"],
        "center_pin": parts.parts["center_pin"],
        "silicone": parts.casting,
        "lattice": parts.lattice,
    }
    return Section({name: section_xz(m) for name, m in layers.items()}, parts.layout,
                   parts.actuator, parts.silicone_volume_mm3, parts.part_a_g, parts.part_b_g)


def section_png(parts, title: str | None = None, compress_level: int = 6) -> bytes:
    """PNG bytes of the half section of the assembled mold (a dasper.molds.mold.MoldParts)."""
    return draw_section(section_of(parts), title, compress_level)


def draw_section(sec: Section, title: str | None = None, compress_level: int = 6) -> bytes:
    """PNG bytes of a `Section` (zlib `compress_level`: 1 is faster, the file larger)."""
    buf = io.BytesIO()
    section_figure(sec, title).savefig(buf, format="png", bbox_inches="tight",
                                       pil_kwargs={"compress_level": compress_level})
    return buf.getvalue()


def section_figure(sec: Section, title: str | None = None) -> Figure:
    """The figure of `draw_section`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    lay = sec.layout
    # a Figure on its own Agg canvas: no pyplot, no global backend switched on import
    fig = Figure(figsize=(6.0, 8.0), dpi=150)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for name, contours in sec.contours.items():
        p = _patch(contours, facecolor=COLOURS[name], edgecolor="k", linewidth=0.3)
        if p is not None:
            ax.add_patch(p)
    # the chosen design (docs/molds.md, "Lattice seats"): the collars stand proud of the cast
    # body's end faces by half their height; say so where the picture shows it
    proud = 0.5 * lay.ring_h
    for z_face, dz in ((0.0, -4.0), (lay.L, 4.0)):
        ax.annotate(f"collar {proud:.2g} mm\nproud of end face", xy=(lay.ring_out, z_face),
                    xytext=(lay.ring_out + 0.8, z_face + dz), fontsize=5, va="center",
                    bbox={"boxstyle": "square,pad=0.2", "fc": "white", "lw": 0},
                    arrowprops={"arrowstyle": "-", "linewidth": 0.5})
    w = lay.half_width
    _label_bore(ax, lay)
    ax.set_xlim(-w - 2, w + 2)
    ax.set_ylim(lay.z_bottom - 2, lay.z_top + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)  - split plane at x = 0")
    ax.set_ylabel("z (mm)  - robot axis, proximal end z = 0 down")
    a = sec.actuator
    default = (f"mold section y = 0: ri {a.ri_mm:g}, ro {a.ro_mm:g}, L {a.L_mm:g}, "
               f"cap {a.cap_mm:g}, d1 {a.d1_mm:g} / d2 {a.d2_mm:g} mm")
    # y given: where the automatic placement puts it (nothing is drawn above the axes), without
    # that placement measuring every tick label first (a fifth of the plot's time)
    ax.set_title("\n" + (title or default), fontsize=9, pad=12, y=1.0)
    ax.legend(handles=[Patch(facecolor=COLOURS[n], edgecolor="k", label=LABELS[n])
                       for n in sec.contours],
              loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=7)
    ax.text(0.5, 1.0, f"silicone {sec.silicone_volume_mm3 / 1000:.2f} cm3; mix "
            f"{sec.part_a_g:.1f} g A + {sec.part_b_g:.1f} g B",
            transform=ax.transAxes, ha="center", va="bottom", fontsize=7)
    return fig
