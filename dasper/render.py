"""A picture of triangle meshes without a display: orthographic projection, painter's order,
Lambert shading, drawn with matplotlib's PolyCollection (Agg). Enough to see what will print.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from model.geometry import Actuator
    from model.states import ActuationState


def _view_basis(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Rows: screen right, screen up, toward the viewer."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross([0.0, 0.0, 1.0], toward)
    right /= np.linalg.norm(right)
    up = np.cross(toward, right)
    return np.stack([right, up, toward])


def render_meshes_png(
    meshes: Sequence[tuple[np.ndarray, np.ndarray, str, str]],
    path: str,
    elevation_deg: float = 20.0,
    azimuth_deg: float = -60.0,
    title: str = "",
    offsets_mm: Sequence[Sequence[float]] | None = None,
    compress_level: int = 6,
) -> None:
    """Draw each (vertices (n,3) mm, faces (m,3), colour, label) side by side into a PNG.

    Parameters
    ----------
    meshes : sequence of (vertices, faces, colour, label)
    offsets_mm : per mesh translation (mm) before projection; default: a row along x.
    compress_level : the PNG's zlib level (1: faster, the file larger).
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
        shade = 0.35 + 0.65 * np.clip(normals @ light, 0.0, 1.0)
        screen = tri @ basis.T
        polys.append(screen[:, :, :2])
        depths.append(screen[:, :, 2].mean(axis=1))
        colours.append(np.clip(shade[:, None] * np.array(to_rgb(colour))[None, :], 0, 1))
        handles.append(Patch(color=colour, label=label))
    all_polys = np.concatenate(polys)
    order = np.argsort(np.concatenate(depths))  # far first
    fig = Figure(figsize=(7.0, 6.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    # matplotlib takes an (N, 3, 2) array as verts; its stubs only admit a Sequence
    verts: Any = all_polys[order]
    ax.add_collection(PolyCollection(verts, facecolors=np.concatenate(colours)[order],
                                     edgecolors="none", antialiased=False))
    xy = all_polys.reshape(-1, 2)
    pad = 0.03 * np.ptp(xy, axis=0).max()
    ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.axis("off")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(handles=handles, fontsize=8, loc="lower right")
    # fixed margins: tight_layout measures every text extent, a third of the plot's time
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.94)
    fig.savefig(path, dpi=130, pil_kwargs={"compress_level": compress_level})


# ---------------------------------------------------------------------------------------------
# the actuator's predicted shapes (moved from model/actuation.py: pictures live here)


def plot_shapes(states: Sequence[ActuationState], actuator: Actuator, path: str) -> None:
    """Draw the predicted shapes at the given states in the bending plane, to scale, with the
    undeformed robot (centreline and the side lines at +-ro), into a PNG at `path`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from model.states import centreline_and_sides

    fig = Figure(figsize=(8.0, 6.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    L, ro = actuator.L_mm, actuator.ro_mm
    ax.plot([-ro, -ro, ro, ro], [0, L, L, 0], color="0.45", lw=2.5, alpha=0.5,
            label="undeformed", zorder=0)
    ax.plot([0, 0], [0, L], color="0.45", lw=1.0, ls=":", zorder=0)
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
    ax.set_title(f"DAS-PER d1 {a.d1_mm:g} mm, d2 {a.d2_mm:g} mm (model)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    ax.grid(True, lw=0.3)
    # fixed margins (the legend sits right of the axes): tight_layout measures every text
    fig.subplots_adjust(left=0.1, right=0.6, bottom=0.08, top=0.95)
    fig.savefig(path, dpi=150)


def _colormap(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cm = colormaps["viridis"]
    return [cm(0.15 + 0.7 * i / max(n - 1, 1)) for i in range(n)]
