"""The report's pictures say what they show: parts.png keeps its legend and its scale bar off
the parts, actuation.png draws the undeformed outline over the shapes (the 0 kPa shape lies on
it), mold_section.png names the pin's bore."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.path import Path as MplPath
from matplotlib.transforms import Bbox

from dasper.model.actuation import simulate
from dasper.model.geometry import Actuator
from dasper.render import nice_length, parts_figure, shapes_figure, split_long


def _box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = np.array([[x, y, z] for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)], float)
    f = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                  [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    return v, f


def _tube(r_out, r_in, h, n=48):
    """A tube standing on z = 0 (a pin with its bore): long slivers on its sides."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rings = [np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n, z)])
             for r, z in ((r_out, 0), (r_out, h), (r_in, h), (r_in, 0))]
    v = np.concatenate(rings)
    faces = []
    for k in range(4):  # outer side, top annulus, inner side, bottom annulus
        s, t = k * n, ((k + 1) % 4) * n
        for i in range(n):
            j = (i + 1) % n
            faces += [[s + i, s + j, t + j], [s + i, t + j, t + i]]
    return v, np.array(faces)


MESHES = [(*_box((0, 0, 0), (18, 18, 52)), "tab:orange", "internal structure"),
          (*_box((0, 0, 0), (76, 30, 16)), "tab:blue", "mold half 1"),
          (*_box((0, 0, 0), (76, 30, 15)), "tab:green", "mold half 2"),
          (*_tube(4.5, 1.0, 62.0), "tab:red", "center pin")]


def test_parts_legend_and_scale_bar_are_clear_of_every_part():
    fig = parts_figure(MESHES, title="a: printed parts")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    ax = fig.axes[0]
    xy = np.concatenate([p.vertices for p in ax.collections[0].get_paths()])
    drawn = Bbox.null()
    drawn.update_from_data_xy(ax.transData.transform(xy))
    assert drawn.width > 100 and drawn.height > 50
    legend = fig.legends[0].get_window_extent(renderer)
    assert not drawn.overlaps(legend)
    assert fig.bbox.contains(legend.x0, legend.y0) and fig.bbox.contains(legend.x1, legend.y1)
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [m[3] for m in MESHES]
    # the scale bar: a line of a round length in mm (the axes are to scale) and its label,
    # both below every part
    (label,) = [t for t in ax.texts if " mm " in t.get_text()]
    bar_mm = float(label.get_text().split()[0])
    bar = max(ax.lines, key=lambda line: line.get_linewidth())
    assert np.ptp(bar.get_xdata()) == pytest.approx(bar_mm)
    assert ax.get_aspect() == 1.0
    for artist in (bar, label):
        box = artist.get_window_extent(renderer)
        assert box.y1 < drawn.y0 + 1e-6, artist


@pytest.mark.parametrize(("span", "bar"), [(230.0, 20.0), (60.0, 10.0), (25.0, 5.0),
                                            (18.0, 2.0), (1000.0, 200.0), (0.5, 0.1)])
def test_scale_bar_is_a_round_length_up_to_a_fifth_of_the_drawing(span, bar):
    assert nice_length(span) == pytest.approx(bar)


def test_long_slivers_are_split_for_the_painters_order():
    v, f = _tube(4.5, 1.0, 62.0)
    tri = v[f]
    pieces, origin = split_long(tri, 6.0)
    edges = np.linalg.norm(pieces - np.roll(pieces, 1, axis=1), axis=2)
    assert edges.max() <= 6.0
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    part = np.linalg.norm(np.cross(pieces[:, 1] - pieces[:, 0], pieces[:, 2] - pieces[:, 0]),
                          axis=1)
    assert np.bincount(origin, weights=part, minlength=len(tri)) == pytest.approx(area)
    # each piece lies in its triangle's plane, so it keeps the triangle's normal
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[origin]
    assert np.abs(np.einsum("ij,ij->i", pieces[:, 1] - tri[origin, 0], n)).max() < 1e-9


def test_undeformed_outline_is_drawn_over_every_shape():
    act = Actuator()
    states = simulate(act, [0.0, 40.0, 80.0]).states
    fig = shapes_figure(states, act)
    ax = fig.axes[0]
    ro, L = act.ro_mm, act.L_mm
    outline = [ln for ln in ax.lines if list(ln.get_xdata()) == [-ro, -ro, ro, ro]
               and list(ln.get_ydata()) == [0.0, L, L, 0.0]]
    top = max(outline, key=lambda ln: ln.get_zorder())
    assert top.get_linestyle() != "-"  # dashed: the shape under it shows between the dashes
    shapes = [ln for ln in ax.lines if "kPa" in str(ln.get_label())]
    assert len(shapes) == len(states)
    assert top.get_zorder() > max(ln.get_zorder() for ln in shapes)
    # and a wider pale band under the shapes, seen on both sides of the 0 kPa lines
    band = min(outline, key=lambda ln: ln.get_zorder())
    assert band.get_zorder() < min(ln.get_zorder() for ln in shapes)
    assert band.get_linewidth() > 2 * max(ln.get_linewidth() for ln in shapes)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0].startswith("undeformed") and labels[1].startswith("0 kPa")


@pytest.fixture(scope="module")
def section():
    from dasper.molds.mold import build_mold
    from dasper.molds.render import section_of

    return section_of(build_mold(Actuator(), tolerance_mm=0.1))


def test_mold_section_names_the_pins_bore_where_it_is(section):
    from dasper.molds.render import section_figure

    fig = section_figure(section)
    fig.canvas.draw()
    ax = fig.axes[0]
    notes = {t.get_text(): t for t in ax.texts}
    lay = section.layout
    bore = next(t for s, t in notes.items() if s.startswith("bore Ø"))
    assert f"Ø{2 * lay.channel_r:.2g} mm" in bore.get_text()
    assert f"Ø{2 * lay.tip_vent_r:.2g} mm\ntip hole" in notes
    # the bore label points into the bore: inside the pin's radius, outside every solid
    x, z = bore.xy
    assert abs(x) < lay.channel_r
    for contours in section.contours.values():
        for c in contours:
            assert not MplPath(c).contains_point((x, z))
    pin = np.concatenate(section.contours["center_pin"])
    at = pin[np.abs(pin[:, 1] - z) < lay.socket_depth]
    assert at[:, 0].min() < -lay.channel_r and at[:, 0].max() > lay.channel_r
    # no label covers another
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    boxes = [t.get_window_extent(renderer) for t in ax.texts if t.get_text().strip()]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b)
