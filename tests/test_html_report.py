"""report.html: one self-contained page (no network), its viewer shipped as package data, its
meshes the print meshes; in headless Chromium it loads without a console error and shows the
lattice, and the pixel check that says so trips on a page without mesh data."""

from __future__ import annotations

import base64
import fnmatch
import io
import json
import re
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from chromium_page import chromium_binary, open_page
from click.testing import CliRunner

from dasper.cli import main
from dasper.html_report import thin, viewer_script

ROOT = Path(__file__).parent.parent
NO_CHROMIUM = ("no chromium binary (Debian/Ubuntu: apt-get install -y chromium; or set "
               "CHROMIUM to one)")
needs_chromium = pytest.mark.skipif(chromium_binary() is None, reason=NO_CHROMIUM)

#: the viewer's background (dasper/viewer/viewer.js BACKGROUND), 0..255
BACKGROUND = np.array([245, 246, 249])


@pytest.fixture(scope="module")
def design_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("html") / "out"
    res = CliRunner().invoke(main, ["design", "-o", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    return out


def _parts_json(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="dasper-parts">(.*?)</script>', page,
                  re.S)
    assert m, "no parts data in the page"
    return json.loads(m.group(1))


def _decoded(part: dict) -> tuple[np.ndarray, np.ndarray]:
    q = np.frombuffer(base64.b64decode(part["positions"]), dtype="<u2").reshape(-1, 3)
    kind = "<u4" if part["index_bytes"] == 4 else "<u2"
    idx = np.frombuffer(base64.b64decode(part["indices"]), dtype=kind).reshape(-1, 3)
    return np.asarray(part["lo"]) + q * np.asarray(part["step"]), idx.astype(np.int64)


def test_viewer_ships_as_package_data():
    js = resources.files("dasper").joinpath("viewer").joinpath("viewer.js")
    assert js.is_file()
    text = viewer_script()
    assert text == js.read_text(encoding="utf-8")
    assert "DasperViewer" in text
    assert "</script" not in text.lower()  # it is inlined into a <script> element
    # `pip install .` takes it: pyproject's package data names it
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert any(fnmatch.fnmatch("viewer/viewer.js", g) for g in data["package-data"]["dasper"])


@pytest.mark.slow
def test_report_html_is_written_and_listed(design_dir):
    report = json.loads((design_dir / "report.json").read_text())
    assert "report.html" in report["files"]
    assert "| `report.html` |" in (design_dir / "report.md").read_text()
    page = (design_dir / "report.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>")
    # what it shows: the parts, the actuation shapes, the checks table
    assert 'id="dasper-view"' in page
    assert 'alt="actuation.png" src="data:image/png;base64,' in page
    assert "<h2>Printability checks</h2>" in page
    rows = page.split("<h2>Printability checks</h2>", 1)[1].split("</table>", 1)[0]
    assert rows.count("<tr>") == len(report["checks"]) + 1
    # a reasonable size (the default design: about 0.8 MB, most of it the lattice)
    assert (design_dir / "report.html").stat().st_size < 2_000_000


@pytest.mark.slow
def test_page_needs_no_network(design_dir):
    page = (design_dir / "report.html").read_text(encoding="utf-8")
    for attr, value in re.findall(r'\b(src|href)\s*=\s*"([^"]*)"', page):
        # inlined data, or a file beside the page (the files list)
        assert value.startswith("data:") or re.fullmatch(r"[\w.+-]+", value), (attr, value)
    assert not re.search(r"<script[^>]*\bsrc=", page)
    assert not re.search(r"<link[^>]*stylesheet", page)
    assert not re.search(r"@import|url\(\s*['\"]?(https?:)?//", page)
    js = viewer_script()
    for call in ("fetch(", "XMLHttpRequest", "import(", "WebSocket", "http://", "https://"):
        assert call not in js, call


@pytest.mark.slow
def test_view_meshes_are_the_print_meshes(design_dir):
    import trimesh

    view = _parts_json((design_dir / "report.html").read_text(encoding="utf-8"))
    names = [p["name"] for p in view["parts"]]
    assert names == ["internal_structure", "mold_half_1", "mold_half_2", "center_pin"]
    assert [k for k, _ in view["layouts"]] == ["print", "apart", "assembled"]
    for part in view["parts"]:
        v, f = _decoded(part)
        assert f.min() >= 0 and f.max() < len(v)
        stl = trimesh.load(design_dir / f"{part['name']}.stl", force="mesh", process=False)
        assert len(f) == part["triangles"] == len(stl.faces)  # none thinned at this size
        # the same solid to the quantization step (the STL holds each part as modelled)
        step = np.asarray(part["step"])
        assert np.allclose(v.min(axis=0), stl.bounds[0], atol=2 * step.max() + 1e-4)
        assert np.allclose(v.max(axis=0), stl.bounds[1], atol=2 * step.max() + 1e-4)
        assert step.max() < 2e-3  # 16 bits over the part's box: under 2 um here
        # the print layout stands every part on the floor
        m = np.asarray(part["placements"]["print"]).reshape(4, 4).T
        z = (v @ m[:3, :3].T + m[:3, 3])[:, 2]
        assert z.min() == pytest.approx(0.0, abs=1e-6)


def test_thin_meets_the_budget_and_keeps_the_shape():
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=5, radius=10.0)  # 20 480 faces
    v, f = thin(sphere.vertices, sphere.faces, max_triangles=3000)
    assert 500 < len(f) <= 3000
    assert f.min() >= 0 and f.max() < len(v)
    assert np.all(f[:, 0] != f[:, 1]) and np.all(f[:, 1] != f[:, 2])
    r = np.linalg.norm(v, axis=1)
    assert r.min() > 9.0 and r.max() < 10.0 + 1e-9
    same_v, same_f = thin(sphere.vertices, sphere.faces, max_triangles=30_000)
    assert len(same_f) == len(sphere.faces) and np.array_equal(same_v, sphere.vertices)


# ---------------------------------------------------------------------------------------------
# in a browser


READY = "window.dasperViewer && (window.dasperViewer.frames > 0 || window.dasperViewer.error)"
STATE = {"state": "window.dasperViewer",
         "canvas": "(() => { const r = document.querySelector('#dasper-view canvas')"
                   ".getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; })()"}


def view_pixels(png: bytes, canvas: list[float]) -> dict[str, float]:
    """Shares of the canvas region of a screenshot: pixels not the background, and pixels of
    the lattice's orange (shaded; neither the pin's red nor the grid's grey)."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    x0, y0, x1, y1 = (int(np.ceil(canvas[0])), int(np.ceil(canvas[1])), int(canvas[2]),
                      int(canvas[3]))
    c = img[y0:y1, x0:x1]
    assert c.size, f"the canvas {canvas} is not in the screenshot {img.shape}"
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    orange = (r > 120) & (g > 0.3 * r) & (g < 0.7 * r) & (b < 0.3 * r)
    return {"drawn": float((np.abs(c - BACKGROUND).max(axis=-1) > 30).mean()),
            "lattice": float(orange.mean())}


def shows_lattice(pixels: dict[str, float]) -> bool:
    """The view is not blank and the lattice is in it (the default design's: some 14 % drawn
    and 1 % lattice orange, at 1000 x 800)."""
    return pixels["drawn"] > 0.04 and pixels["lattice"] > 0.003


def _click(selector: str) -> str:
    return f"document.querySelector({json.dumps(selector)}).click()"


@pytest.mark.slow
@needs_chromium
def test_page_loads_without_errors_and_shows_the_lattice(design_dir):
    view = _parts_json((design_dir / "report.html").read_text(encoding="utf-8"))
    layout = ("(() => { const s = document.querySelector('.dv-layout'); s.value = 'apart';"
              " s.dispatchEvent(new Event('change')); })()")
    run = open_page((design_dir / "report.html").as_uri(), wait_for=READY, evaluate=STATE,
                    actions={"no lattice": _click('input[data-part="internal_structure"]'),
                             "apart": _click('input[data-part="internal_structure"]') + ";"
                             + layout})
    assert run.errors == [], run.messages
    state = run.values["state"]
    assert state["error"] is None and state["frames"] >= 1
    assert state["parts"] == [p["name"] for p in view["parts"]]
    assert state["triangles"] == sum(p["triangles"] for p in view["parts"])
    pixels = view_pixels(run.screenshot, run.values["canvas"])
    assert shows_lattice(pixels), pixels
    # the per-part toggle: without the lattice the other parts stay, its orange goes
    hidden = view_pixels(run.shots["no lattice"], run.values["canvas"])
    assert hidden["lattice"] < 0.1 * pixels["lattice"] and hidden["drawn"] > 0.03, hidden
    # assembled with the halves apart: the seated lattice between them
    assert shows_lattice(view_pixels(run.shots["apart"], run.values["canvas"]))


@pytest.mark.slow
@needs_chromium
def test_the_checks_trip_on_a_page_without_mesh_data_or_with_a_script_error(design_dir,
                                                                              tmp_path):
    page = (design_dir / "report.html").read_text(encoding="utf-8")
    head, rest = page.split('<script type="application/json" id="dasper-parts">', 1)
    empty = tmp_path / "no-meshes.html"
    empty.write_text(head + '<script type="application/json" id="dasper-parts">'
                     '{"parts": []}</script>' + rest.split("</script>", 1)[1], encoding="utf-8")
    run = open_page(empty.as_uri(), wait_for=READY, evaluate=STATE)
    assert run.values["state"]["error"] == "no parts"
    pixels = view_pixels(run.screenshot, run.values["canvas"])
    assert not shows_lattice(pixels), pixels
    broken = tmp_path / "broken.html"
    broken.write_text(page.replace("DasperViewer.start(", "DasperViewer.begin("),
                      encoding="utf-8")
    run = open_page(broken.as_uri())
    assert any("DasperViewer.begin is not a function" in e for e in run.errors), run.messages


def _mouse(kind: str, x: float, y: float, **extra) -> tuple[str, dict]:
    return ("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": "left",
                                         "buttons": 1 if kind != "mouseReleased" else 0,
                                         "clickCount": 1, **extra})


@pytest.mark.slow
@needs_chromium
def test_the_view_rotates_and_zooms_with_the_mouse(design_dir):
    cx, cy = 500, 450  # inside the canvas (it spans about x 17..983, y 168..728)
    drag = [_mouse("mousePressed", cx, cy), _mouse("mouseMoved", cx + 60, cy + 20),
            _mouse("mouseMoved", cx + 120, cy + 40), _mouse("mouseReleased", cx + 120, cy + 40)]
    wheel = [("Input.dispatchMouseEvent", {"type": "mouseWheel", "x": cx, "y": cy,
                                            "deltaX": 0, "deltaY": 300})]
    camera = "window.dasperViewer.camera"
    run = open_page((design_dir / "report.html").as_uri(), wait_for=READY,
                    evaluate={"camera": camera, **STATE}, actions={"drag": drag,
                                                                    "wheel": wheel},
                    probe=camera)
    assert run.errors == [], run.messages
    before, dragged, wheeled = run.values["camera"], run.probed["drag"], run.probed["wheel"]
    assert dragged["az"] == pytest.approx(before["az"] - 120 * 0.01)  # 0.01 rad per pixel
    assert dragged["el"] == pytest.approx(before["el"] + 40 * 0.01)
    assert wheeled["dist"] > dragged["dist"] * 1.3  # the wheel down: farther
    assert run.shots["drag"] != run.screenshot
    assert shows_lattice(view_pixels(run.shots["wheel"], run.values["canvas"]))
