"""A picture of triangle meshes without a display: orthographic projection, painter's order,
Lambert shading, drawn with matplotlib's PolyCollection (Agg). Enough to see what will print.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from dasper.model.geometry import Actuator
    from dasper.model.states import ActuationState


def _view_basis(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Rows: screen right, screen up, toward the viewer."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross([0.0, 0.0, 1.0], toward)
    right /= np.linalg.norm(right)
    up = np.cross(toward, right)
    return np.stack([right, up, toward])


def split_long(tri: np.ndarray, max_edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (m, 3, 3) split at the midpoint of their longest edge until no edge is longer
    than `max_edge`, and the index of the triangle each piece comes from: the painter's order
    sorts by a triangle's mean depth, which misplaces a long sliver (a cylinder's side) against
    the faces behind it (a bore showing through the pin)."""
    done, origin = [], []
    source = np.arange(len(tri))
    for _ in range(64):
        edges = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]],
                         axis=1)
        length = np.linalg.norm(edges, axis=2)
        longest = length.argmax(axis=1)
        long = length[np.arange(len(tri)), longest] > max_edge
        done.append(tri[~long])
        origin.append(source[~long])
        tri, k, source = tri[long], longest[long], source[long]
        if not len(tri):
            break
        # roll each triangle so that its longest edge runs from its vertex 0 to its vertex 1
        idx = (k[:, None] + np.arange(3)[None, :]) % 3
        t = np.take_along_axis(tri, idx[:, :, None], axis=1)
        mid = 0.5 * (t[:, 0] + t[:, 1])
        tri = np.concatenate([np.stack([t[:, 0], mid, t[:, 2]], axis=1),
                              np.stack([mid, t[:, 1], t[:, 2]], axis=1)])
        source = np.concatenate([source, source])
    return np.concatenate([*done, tri]), np.concatenate([*origin, source])


def nice_length(span: float) -> float:
    """A round length (1, 2 or 5 times a power of ten) at most a fifth of `span`, for a scale
    bar."""
    target = max(span / 5.0, 1e-9)
    power = 10.0 ** np.floor(np.log10(target))
    return float(max(m * power for m in (1.0, 2.0, 5.0) if m * power <= target))


def render_meshes_png(
    meshes: Sequence[tuple[np.ndarray, np.ndarray, str, str]],
    path: str,
    elevation_deg: float = 20.0,
    azimuth_deg: float = -60.0,
    title: str = "",
    offsets_mm: Sequence[Sequence[float]] | None = None,
    compress_level: int = 6,
) -> None:
    """Draw each (vertices (n,3) mm, faces (m,3), colour, label) side by side into a PNG
    (`parts_figure`; compress_level: the PNG's zlib level, 1 faster, the file larger)."""
    fig = parts_figure(meshes, elevation_deg, azimuth_deg, title, offsets_mm)
    fig.savefig(path, dpi=130, pil_kwargs={"compress_level": compress_level})


def parts_figure(
    meshes: Sequence[tuple[np.ndarray, np.ndarray, str, str]],
    elevation_deg: float = 20.0,
    azimuth_deg: float = -60.0,
    title: str = "",
    offsets_mm: Sequence[Sequence[float]] | None = None,
    max_edge_mm: float = 6.0,
) -> Figure:
    """The parts side by side in an orthographic view, a scale bar below them and the legend
    below the drawing (neither covers a part).

    Parameters
    ----------
    meshes : sequence of (vertices, faces, colour, label)
    offsets_mm : per mesh translation (mm) before projection; default: a row along x.
    max_edge_mm : longer triangles are split for the painter's order: a piece's depth error
        (a third of its height times the elevation's sine) stays below the thinnest wall that
        hides a face behind it (the pin's 3.5 mm around its bore).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgb
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    basis = _view_basis(elevation_deg, azimuth_deg)
    light = basis[2] * 0.6 + basis[1] * 0.5 + basis[0] * 0.2
    light /= np.linalg.norm(light)
    polys, colours, depths, handles = [], [], [], []
    cursor = 0.0
    for i, (v, f, colour, label) in enumerate(meshes):
        v = np.asarray(v, dtype=float)
        f = np.asarray(f, dtype=int)
        if offsets_mm is not None:
            shift = np.asarray(offsets_mm[i], dtype=float)
        else:
            width = v[:, 0].max() - v[:, 0].min()
            shift = np.array([cursor - v[:, 0].min(), 0.0, 0.0])
            cursor += width * 1.15 + 2.0
        tri = v[f] + shift
        normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        norm = np.linalg.norm(normals, axis=1)
        keep = norm > 0
        tri, normals = tri[keep], normals[keep] / norm[keep, None]
        facing = normals @ basis[2] > 0  # back faces are hidden by front ones of a closed mesh
        tri, normals = tri[facing], normals[facing]
        tri, origin = split_long(tri, max_edge_mm)  # each piece keeps its triangle's normal
        normals = normals[origin]
        shade = 0.35 + 0.65 * np.clip(normals @ light, 0.0, 1.0)
        screen = tri @ basis.T
        polys.append(screen[:, :, :2])
        depths.append(screen[:, :, 2].mean(axis=1))
        colours.append(np.clip(shade[:, None] * np.array(to_rgb(colour))[None, :], 0, 1))
        handles.append(Patch(color=colour, label=label))
    all_polys = np.concatenate(polys)
    order = np.argsort(np.concatenate(depths))  # far first
    xy = all_polys.reshape(-1, 2)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = hi - lo
    pad = 0.03 * span.max()
    bar = nice_length(min(span.max(), 5.0 * span[0]))  # a tall part: of its height
    band = 0.07 * span.max()  # below the parts: the scale bar's strip, in mm
    x0, x1 = lo[0] - pad, hi[0] + pad
    y0, y1 = lo[1] - pad - band, hi[1] + pad
    # the figure takes the drawing's proportions: fixed strips (inches) for the title above
    # and the legend below; the drawing is 7.6 in wide, between 2 and 6.5 in tall
    width_in, title_in, legend_in = 8.0, 0.45 if title else 0.15, 0.45
    draw_in = float(np.clip(7.6 * (y1 - y0) / (x1 - x0), 2.0, 6.5))
    height_in = draw_in + title_in + legend_in
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    # fixed axes: tight_layout measures every text extent, a third of the plot's time
    ax = fig.add_axes((0.025, legend_in / height_in, 0.95, draw_in / height_in))
    # matplotlib takes an (N, 3, 2) array as verts; its stubs only admit a Sequence
    verts: Any = all_polys[order]
    ax.add_collection(PolyCollection(verts, facecolors=np.concatenate(colours)[order],
                                     edgecolors="none", antialiased=False))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")  # orthographic: a length parallel to the picture is to scale
    ax.axis("off")
    # the scale bar in the strip below every part, at the left
    yb = lo[1] - pad - 0.45 * band
    ax.plot([lo[0], lo[0] + bar], [yb, yb], color="k", lw=2.5, solid_capstyle="butt")
    for x in (lo[0], lo[0] + bar):
        ax.plot([x, x], [yb - 0.12 * band, yb + 0.12 * band], color="k", lw=1.0)
    ax.text(lo[0] + bar + 0.02 * span[0], yb, f"{bar:g} mm (orthographic view, to scale in "
            "the picture plane)", fontsize=7, va="center", ha="left")
    if title:
        fig.text(0.5, 1.0 - 0.5 * title_in / height_in, title, fontsize=10, ha="center",
                 va="center")
    fig.legend(handles=handles, fontsize=8, loc="center", ncol=len(handles), frameon=False,
               bbox_to_anchor=(0.5, 0.5 * legend_in / height_in))
    return fig


# ---------------------------------------------------------------------------------------------
# the actuator's predicted shapes (moved from model/actuation.py: pictures live here)


def plot_shapes(states: Sequence[ActuationState], actuator: Actuator, path: str,
                compress_level: int = 6) -> None:
    """Draw the predicted shapes at the given states in the bending plane, to scale, with the
    undeformed robot (centreline and the side lines at +-ro), into a PNG at `path`
    (compress_level: the PNG's zlib level, 1 faster, the file larger)."""
    shapes_figure(states, actuator).savefig(path, dpi=150,
                                            pil_kwargs={"compress_level": compress_level})


def shapes_figure(states: Sequence[ActuationState], actuator: Actuator) -> Figure:
    """The figure of `plot_shapes`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from dasper.model.states import centreline_and_sides

    fig = Figure(figsize=(8.0, 6.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    L, ro = actuator.L_mm, actuator.ro_mm
    undeformed = draw_undeformed(ax, L, ro)
    cmap = _colormap(len(states))
    for i, st in enumerate(states):
        (cx, cz), (sx1, sz1), (sx2, sz2) = centreline_and_sides(st, actuator)
        c = cmap[i]
        label = (f"{st.pressure_kPa:g} kPa: {st.bend_angle_deg:.1f} deg, "
                 f"+{st.elongation_mm:.1f} mm" + ("" if st.valid else " (invalid)"))
        ax.plot(sx1, sz1, color=c, lw=1.4, label=label)
        ax.plot(sx2, sz2, color=c, lw=1.4)
        ax.plot(cx, cz, color=c, lw=0.8, ls="--")
        ax.plot([sx1[-1], sx2[-1]], [sz1[-1], sz2[-1]], color=c, lw=1.4)  # the distal cap
    ax.plot([-1.5 * ro, 1.5 * ro], [0, 0], color="k", lw=2)  # the base
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm), side 1 at x > 0")
    ax.set_ylabel("z (mm)")
    a = actuator
    # y given: where the automatic placement puts it (nothing is drawn above the axes), without
    # that placement measuring every tick label first (a fifth of the plot's time)
    ax.set_title(f"DAS-PER d1 {a.d1_mm:g} mm, d2 {a.d2_mm:g} mm (model)", fontsize=10, y=1.0)
    shapes_legend(ax, undeformed)
    ax.grid(True, lw=0.3)
    # fixed margins (the legend sits right of the axes): tight_layout measures every text
    fig.subplots_adjust(left=0.1, right=0.6, bottom=0.08, top=0.95)
    return fig


def draw_undeformed(ax: Any, L: float, ro: float) -> tuple[Any, Any]:
    """The undeformed robot (side lines at +-ro, the cap, the centreline) drawn above the
    predicted shapes, so the 0 kPa shape, which lies on it, cannot hide it: a wide pale band
    beneath them and a dark dashed line over them. Returns the legend handle (band, line)."""
    xs, zs = [-ro, -ro, ro, ro], [0.0, L, L, 0.0]
    (band,) = ax.plot(xs, zs, color="0.8", lw=6.0, solid_joinstyle="miter", zorder=1)
    ax.plot([0.0, 0.0], [0.0, L], color="0.8", lw=3.0, zorder=1)
    (line,) = ax.plot(xs, zs, color="k", lw=0.9, ls=(0, (4.0, 3.0)), zorder=5)
    ax.plot([0.0, 0.0], [0.0, L], color="k", lw=0.6, ls=(0, (1.0, 2.0)), zorder=5)
    return band, line


def shapes_legend(ax: Any, undeformed: tuple[Any, Any]) -> None:
    """The shapes' legend right of the axes, the undeformed outline first."""
    from matplotlib.legend_handler import HandlerTuple

    handles, labels = ax.get_legend_handles_labels()
    ax.legend([undeformed, *handles], ["undeformed (dashed, on top)", *labels], fontsize=7,
              loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0,
              handler_map={tuple: HandlerTuple(ndivide=1)})


def _colormap(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cm = colormaps["viridis"]
    return [cm(0.15 + 0.7 * i / max(n - 1, 1)) for i in range(n)]
