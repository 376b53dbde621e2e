"""The bending profiles' pictures: bend over pressure (target points, predicted curve), the
centreline target against the predicted one, and a graded body's shapes over pressure.

matplotlib is imported inside the functions, so importing this module loads no plotting.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dasper.model.constants import MAX_PRESSURE_KPA
from dasper.model.profile_fit import PressureProfileFit
from dasper.model.profile_forward import ForwardModel
from dasper.model.zones import LengthProfile


def _figure(size: tuple[float, float]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def plot_pressure_profile(fit: PressureProfileFit, forward: ForwardModel, path: Path,
                          pressures_kPa: Sequence[float] = ()) -> None:
    """Bend angle (and elongation, when targeted) over pressure: the target points and the
    fitted design's predicted curve."""
    top = max([p.pressure_kPa for p in fit.points] + list(pressures_kPa) + [10.0])
    grid = np.linspace(0.0, min(top, MAX_PRESSURE_KPA.value), 41)
    states = fit.curve(forward, [float(p) for p in grid])
    with_elong = any(p.elongation_mm is not None for p in fit.points)
    fig = _figure((9.0 if with_elong else 6.0, 4.5))
    axes = [fig.add_subplot(1, 2 if with_elong else 1, k + 1) for k in range(2 if with_elong
                                                                              else 1)]
    panels = [("bend_angle_deg", "bend angle (deg), toward the stiffer side",
               [s.bend_angle_deg for s in states])]
    if with_elong:
        panels.append(("elongation_mm", "elongation (mm)", [s.elongation_mm for s in states]))
    for ax, (q, label, ys) in zip(axes, panels, strict=True):
        ax.plot(grid, ys, color="C0", lw=1.6,
                label=f"predicted, d1 {fit.d1_mm:.3g} mm, d2 {fit.d2_mm:.3g} mm")
        rs = [r for r in fit.residuals if r.quantity == q]
        ax.plot([r.pressure_kPa for r in rs], [r.target for r in rs], "o", mfc="none",
                color="C3", ms=8, label="target")
        for r in rs:
            ax.annotate(f"{r.residual:+.2g}", (r.pressure_kPa, r.target), fontsize=7,
                        xytext=(5, -10), textcoords="offset points")
        ax.set_xlabel("pressure (kPa gauge)")
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_title("bend over pressure: target points, predicted curve (residuals)",
                      fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def plot_centreline(length: LengthProfile, path: Path, pressures_kPa: Sequence[float]) -> None:
    """Left: target and predicted centreline at the working pressure, zone ends marked.
    Right: the predicted centreline at each of `pressures_kPa`."""
    from matplotlib import colormaps

    fig = _figure((10.0, 6.4))
    ax, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    L = sum(z.length_mm for z in length.zones)
    pred = length.predicted
    tgt = length.target
    dev = length.deviation()
    for a in (ax, ax2):
        a.plot([0, 0], [0, L], color="0.6", lw=1.0, ls=":", label="undeformed")
        ro = length.forward.actuator.ro_mm
        a.plot([-1.5 * ro, 1.5 * ro], [0, 0], color="k", lw=2)  # the base
    ax.plot(tgt[:, 0], tgt[:, 1], color="k", lw=1.2, ls="--", label="target")
    start = 0
    for k, (z, end) in enumerate(zip(length.zones, pred.zone_ends, strict=True)):
        seg = pred.points_mm[start:end + 1]
        ax.plot(seg[:, 0], seg[:, 1], color=f"C{k % 10}", lw=2.2,
                label=f"{z.name}: d1 {z.d1_mm:.3g}, d2 {z.d2_mm:.3g} mm, {z.angle_deg:.1f} deg")
        ax.plot(*seg[-1], "o", color=f"C{k % 10}", ms=4)
        start = end
    ax.set_title(f"at {length.pressure_kPa:g} kPa: largest deviation "
                 f"{dev['max_deviation_mm']:.2g} mm, tip error {dev['tip_error_mm']:.2g} mm",
                 fontsize=9)
    cm = colormaps["viridis"]
    ps = sorted(set(pressures_kPa) | {length.pressure_kPa})
    for i, P in enumerate(ps):
        shape = length.shape_at(P) if P > 0 else None
        pts = shape.points_mm if shape is not None else np.array([[0.0, 0.0], [0.0, L]])
        ax2.plot(pts[:, 0], pts[:, 1], color=cm(0.1 + 0.8 * i / max(len(ps) - 1, 1)),
                 lw=2.0 if P == length.pressure_kPa else 1.0, label=f"{P:g} kPa")
    ax2.set_title("predicted centreline over pressure", fontsize=9)
    for a in (ax, ax2):
        a.set_aspect("equal")
        a.set_xlabel("x (mm), side 1 at x > 0")
        a.set_ylabel("z (mm)")
        a.grid(True, lw=0.3)
        a.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.93, bottom=0.24, wspace=0.3)
    fig.savefig(path, dpi=130)


def plot_body_shapes(length: LengthProfile, states: Sequence[Any], path: Path) -> None:
    """The graded body's shapes over pressure, to scale, in the bending plane: centreline and
    the side lines at x0 = +-ro (each zone's arc offset along its normal), zone ends marked."""
    from matplotlib import colormaps

    from dasper.render import draw_undeformed, shapes_legend

    fig = _figure((8.0, 6.5))
    ax = fig.add_subplot(1, 1, 1)
    act = length.forward.actuator
    L, ro = sum(z.length_mm for z in length.zones), act.ro_mm
    undeformed = draw_undeformed(ax, L, ro)
    cm = colormaps["viridis"]
    for i, st in enumerate(states):
        c = cm(0.15 + 0.7 * i / max(len(states) - 1, 1))
        pts = st.shape.points_mm
        # headings along the chain: the tangent of each polyline step
        d = np.diff(pts, axis=0)
        phi = np.concatenate([[0.0], np.arctan2(d[:, 0], d[:, 1])])
        nx, nz = np.cos(phi), -np.sin(phi)
        label = (f"{st.pressure_kPa:g} kPa: tip {st.bend_angle_signed_deg:+.1f} deg, "
                 f"+{st.elongation_mm:.1f} mm" + ("" if st.valid else " (invalid)"))
        ax.plot(pts[:, 0] + ro * nx, pts[:, 1] + ro * nz, color=c, lw=1.4, label=label)
        ax.plot(pts[:, 0] - ro * nx, pts[:, 1] - ro * nz, color=c, lw=1.4)
        ax.plot(pts[:, 0], pts[:, 1], color=c, lw=0.8, ls="--")
        ends = pts[list(st.shape.zone_ends[:-1])]
        ax.plot(ends[:, 0], ends[:, 1], "o", color=c, ms=3)
    ax.plot([-1.5 * ro, 1.5 * ro], [0, 0], color="k", lw=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm), side 1 at x > 0")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"graded DAS-PER, {len(length.zones)} zones (model; dots: zone ends)",
                 fontsize=10)
    shapes_legend(ax, undeformed)
    ax.grid(True, lw=0.3)
    fig.subplots_adjust(left=0.1, right=0.6, bottom=0.08, top=0.95)
    fig.savefig(path, dpi=150)
