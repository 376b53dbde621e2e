"""Files out and in (dasper.cad.exchange): every 3MF the project writes loads in lib3mf's strict
mode
with unit mm, a title, named parts on the plate (z min = 0), one resin per plate; the STL
reader names the file and its defect; folders appear whole and are never silently replaced."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import lib3mf
import manifold3d
import numpy as np
import pytest
import trimesh
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from dasper.cad.exchange import (
    MeshFileError,
    OutputExistsError,
    PrintPart,
    pack_plate,
    read_mesh,
    staged_folder,
    stl_bytes,
    threemf_bytes,
    write_file_atomic,
)
from dasper.cad.lattice import build_lattice
from dasper.cli import main
from dasper.model.constants import FORM3, MOLD, PAPER, RESINS
from dasper.model.geometry import LatticeGeometry

SMALL = LatticeGeometry(radius_mm=7.5, alpha_deg=15.0, layers=3, d1_mm=1.5, d2_mm=2.0)
LATTICE_ONLY = ["--set", "lattice.layers=3", "--set", 'output.parts=["lattice"]',
                "--tolerance-mm", "0.2", "--quiet"]


def read_3mf_strict(path: Path) -> dict:
    """A 3MF as lib3mf reads it in strict mode (any spec violation raises): unit, metadata,
    and per build item its object name, resin and vertices on the plate."""
    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    reader = model.QueryReader("3mf")
    reader.SetStrictModeActive(True)
    reader.ReadFromFile(str(path))
    assert reader.GetWarningCount() == 0
    group = model.GetMetaDataGroup()
    meta = {}
    for i in range(group.GetMetaDataCount()):
        md = group.GetMetaData(i)
        meta[md.GetName()] = md.GetValue()
    items = []
    it = model.GetBuildItems()
    while it.MoveNext():
        item = it.GetCurrent()
        res = item.GetObjectResource()
        mesh = model.GetMeshObjectByID(res.GetResourceID())
        v = np.array([list(p.Coordinates) for p in mesh.GetVertices()])
        t = item.GetObjectTransform()
        # 3MF transforms act on row vectors: p' = [x y z 1] M (3MF core specification)
        m = np.array([[t.Fields[i][j] for j in range(3)] for i in range(4)])
        on_plate = np.hstack([v, np.ones((len(v), 1))]) @ m
        group_id, prop_id, has = mesh.GetObjectLevelProperty()
        resin = model.GetBaseMaterialGroupByID(group_id).GetName(prop_id) if has else None
        items.append({"name": res.GetName(), "resin": resin, "vertices": v,
                      "plate": on_plate, "triangles": mesh.GetTriangleCount()})
    return {"unit": model.GetUnit(), "meta": meta, "items": items}


def assert_on_the_plate(doc: dict) -> None:
    assert doc["unit"] == lib3mf.ModelUnit.MilliMeter
    assert doc["meta"].get("Title")
    lo = np.min([i["plate"].min(axis=0) for i in doc["items"]], axis=0)
    hi = np.max([i["plate"].max(axis=0) for i in doc["items"]], axis=0)
    assert lo[2] == pytest.approx(0.0, abs=1e-6)  # on the plate, nothing below it
    assert np.all(lo >= -1e-6)
    assert hi[0] <= FORM3.build_x_mm.value and hi[1] <= FORM3.build_y_mm.value
    assert hi[2] <= FORM3.build_z_mm.value
    boxes = [(i["plate"].min(axis=0), i["plate"].max(axis=0)) for i in doc["items"]]
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            (alo, ahi), (blo, bhi) = boxes[a], boxes[b]
            assert np.any(ahi[:2] <= blo[:2]) or np.any(bhi[:2] <= alo[:2])  # footprints apart


@pytest.fixture(scope="module")
def design_a(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("design") / "a"
    res = CliRunner().invoke(main, ["design", "-o", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    return out


# --- 3MF


@pytest.mark.slow
def test_design_writes_one_strict_plate_per_resin(design_a):
    names = sorted(p.name for p in design_a.glob("*.3mf"))
    assert names == ["plate_flexible-resin.3mf", "plate_grey-resin.3mf"]
    lattice = read_3mf_strict(design_a / "plate_flexible-resin.3mf")
    mold = read_3mf_strict(design_a / "plate_grey-resin.3mf")
    for doc in (lattice, mold):
        assert_on_the_plate(doc)
        assert len({i["resin"] for i in doc["items"]}) == 1  # one resin per print job
    assert [i["name"] for i in lattice["items"]] == ["internal_structure"]
    assert lattice["items"][0]["resin"] == RESINS["flexible-resin"].name
    assert sorted(i["name"] for i in mold["items"]) == ["center_pin", "mold_half_1",
                                                         "mold_half_2"]
    assert mold["items"][0]["resin"] == MOLD.resin
    report = json.loads((design_a / "report.json").read_text())
    assert report["file_resins"]["plate_flexible-resin.3mf"] == RESINS["flexible-resin"].name
    assert report["file_resins"]["mold_half_1.stl"] == MOLD.resin
    # a second, independent reader (trimesh applies the build transforms itself) agrees
    scene = trimesh.load(design_a / "plate_grey-resin.3mf")
    assert scene.bounds[0][2] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.slow
def test_plates_hold_the_print_orientation_the_checks_assume(design_a):
    lattice = read_3mf_strict(design_a / "plate_flexible-resin.3mf")["items"][0]
    stl = trimesh.load(design_a / "internal_structure.stl", process=False)
    # the lattice stands as built (z up, proximal collar down): on the plate every vertex keeps
    # its height above the lowest one (at most a turn about the vertical axis)
    assert np.allclose(lattice["plate"][:, 2], lattice["vertices"][:, 2]
                       - lattice["vertices"][:, 2].min(), atol=1e-5)
    assert np.ptp(lattice["plate"][:, 2]) == pytest.approx(np.ptp(stl.vertices[:, 2]),
                                                           abs=1e-4)
    mold = {i["name"]: i for i in read_3mf_strict(design_a / "plate_grey-resin.3mf")["items"]}
    for name in ("mold_half_1", "mold_half_2"):
        v, plate = mold[name]["vertices"], mold[name]["plate"]
        split = np.abs(v[:, 0]) < 1e-9  # the split face x = 0 of the assembly
        assert split.sum() > 10
        # split face up: flat, and above it only the keys of half 1
        top = plate[split, 2]
        assert np.ptp(top) < 1e-6
        assert plate[:, 2].max() <= top[0] + MOLD.key_height_mm.value + 1e-6
        assert plate[:, 2].min() == pytest.approx(top[0] - (MOLD.wall_mm.value + PAPER.ro_mm))
    pin = mold["center_pin"]
    assert np.ptp(pin["plate"][:, 2]) == pytest.approx(np.ptp(pin["vertices"][:, 2]))


def test_lattice_command_3mf_is_strict_and_on_the_plate(tmp_path):
    out = tmp_path / "x.3mf"
    res = CliRunner().invoke(main, ["lattice", "--layers", "3", "--tolerance-mm", "0.1",
                                    "-o", str(out)])
    assert res.exit_code in (0, 1), res.output
    doc = read_3mf_strict(out)
    assert_on_the_plate(doc)
    assert [i["name"] for i in doc["items"]] == ["internal_structure"]
    assert doc["meta"]["d2_mm"] == "2"  # the design parameters, under the dasper namespace
    model = __import__("zipfile").ZipFile(out).read("3D/3dmodel.model").decode()
    assert "example.invalid" not in model


@pytest.mark.slow
def test_mold_command_plate_is_strict(tmp_path):
    out = tmp_path / "m"
    res = CliRunner().invoke(main, ["mold", "--tolerance-mm", "0.1", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert not (out / "mold_plate.3mf").exists()
    doc = read_3mf_strict(out / "plate_grey-resin.3mf")
    assert_on_the_plate(doc)
    assert {i["resin"] for i in doc["items"]} == {MOLD.resin}


def test_threemf_plate_round_trips_mesh_and_escapes_names(tmp_path):
    lm = build_lattice(SMALL, tolerance_mm=0.2)
    parts = [PrintPart('a "lattice" <1>', lm.vertices, lm.faces, "Resin & Co"),
             PrintPart("box", np.array([[0, 0, 0], [9, 0, 0], [0, 9, 0], [0, 0, 9.0]]),
                       np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]), "Resin & Co",
                       rotation=np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]))]
    plate = pack_plate(parts)
    path = write_file_atomic(tmp_path / "p.3mf", threemf_bytes(plate, "T & <t>",
                                                               {"dasper:k": "v<"}))
    doc = read_3mf_strict(path)
    assert_on_the_plate(doc)
    assert [i["name"] for i in doc["items"]] == ['a "lattice" <1>', "box"]
    assert doc["meta"]["Title"] == "T & <t>" and doc["meta"]["k"] == "v<"
    assert doc["items"][0]["triangles"] == len(lm.faces)
    # the writer's own placement equals what lib3mf computes from the file
    for item, placed in zip(doc["items"], plate.items, strict=True):
        assert np.allclose(item["plate"], placed.plate_vertices(), atol=1e-5)
    for bad in ("other:k", "Colour"):
        with pytest.raises(ValueError, match="metadata key"):
            threemf_bytes(plate, "t", {bad: "v"})


QUARTER_TURNS = [np.eye(3), np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
                 np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
                 np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])]


@pytest.mark.slow
@given(boxes=st.lists(st.tuples(st.floats(0.5, 40.0), st.floats(0.5, 40.0),
                                st.floats(0.5, 60.0), st.floats(-100.0, 100.0),
                                st.integers(0, 3), st.sampled_from(["r1", "r2"])),
                      min_size=1, max_size=5))
@settings(max_examples=25, deadline=None)
def test_any_plate_the_writer_packs_loads_strict_and_sits_on_the_plate(boxes, tmp_path_factory):
    parts = []
    for i, (w, d, h, z0, turn, resin) in enumerate(boxes):
        m = manifold3d.Manifold.cube((w, d, h)).translate((z0, -z0, z0)).to_mesh64()
        parts.append(PrintPart(f"box{i}", np.asarray(m.vert_properties)[:, :3],
                               np.asarray(m.tri_verts), resin, QUARTER_TURNS[turn]))
    plate = pack_plate(parts)
    path = tmp_path_factory.mktemp("plate") / "p.3mf"
    path.write_bytes(threemf_bytes(plate, "boxes"))
    doc = read_3mf_strict(path)
    assert [i["name"] for i in doc["items"]] == [p.name for p in parts]
    assert [i["resin"] for i in doc["items"]] == [p.resin for p in parts]
    lo = np.min([i["plate"].min(axis=0) for i in doc["items"]], axis=0)
    assert lo[2] == pytest.approx(0.0, abs=1e-6)
    for item, placed in zip(doc["items"], plate.items, strict=True):
        assert np.allclose(item["plate"], placed.plate_vertices(), atol=1e-5)
        assert item["plate"][:, 2].min() == pytest.approx(0.0, abs=1e-6)  # each on the plate
    if plate.fits:
        assert_on_the_plate(doc)


@given(tri=hnp.arrays(np.float32, hnp.array_shapes(min_dims=3, max_dims=3, min_side=3,
                                                   max_side=3).map(lambda s: (s[0] * 4, 3, 3)),
                      elements=st.floats(-1e3, 1e3, width=32)))
@settings(max_examples=25, deadline=None)
def test_stl_reader_returns_the_written_triangles(tri, tmp_path_factory):
    v = tri.reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    path = tmp_path_factory.mktemp("stl") / "t.stl"
    path.write_bytes(stl_bytes(v, f))
    rv, rf = read_mesh(path)
    assert np.array_equal(rv[rf], tri.astype(np.float64) + 0.0)
    assert len(rv) == len(np.unique(v + np.float32(0.0), axis=0))  # exact duplicates merged


def test_parts_too_large_for_the_plate_are_reported():
    big = PrintPart("bar", np.array([[0, 0, 0], [200.0, 0, 0], [0, 10, 0], [0, 0, 10]]),
                    np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]), "r")
    plate = pack_plate([big])
    assert not plate.fits and "do not fit" in plate.message


# --- reading meshes


@pytest.fixture
def good_stl(tmp_path) -> Path:
    lm = build_lattice(SMALL, tolerance_mm=0.2)
    path = tmp_path / "good.stl"
    path.write_bytes(stl_bytes(lm.vertices, lm.faces))
    return path


def test_reader_matches_trimesh_on_binary_and_ascii(good_stl, tmp_path):
    v, f = read_mesh(good_stl)
    ref = trimesh.load(good_stl, process=False)
    ref.merge_vertices(digits_vertex=None)
    assert len(v) == len(ref.vertices) and len(f) == len(ref.faces)
    mesh = trimesh.Trimesh(v, f, process=False)
    assert mesh.is_watertight and mesh.volume == pytest.approx(ref.volume, rel=1e-9)
    ascii_path = tmp_path / "ascii.stl"
    ascii_path.write_bytes(trimesh.exchange.stl.export_stl_ascii(ref).encode())
    va, fa = read_mesh(ascii_path)
    assert len(va) == len(v) and trimesh.Trimesh(va, fa).volume == pytest.approx(
        mesh.volume, rel=1e-6)


def _nan_stl(good: Path, tmp: Path) -> Path:
    data = bytearray(good.read_bytes())
    data[84 + 12:84 + 16] = np.float32(np.nan).tobytes()  # triangle 0, first vertex x
    path = tmp / "nan.stl"
    path.write_bytes(bytes(data))
    return path


BROKEN = {
    "truncated": (lambda good, tmp: (tmp / "cut.stl", good.read_bytes()[:-70]), "truncated"),
    "png": (lambda good, tmp: (tmp / "img.stl", b"\x89PNG\r\n\x1a\n" + bytes(200)), "PNG"),
    "tiny": (lambda good, tmp: (tmp / "tiny.stl", b"solid x\n"), "not an STL"),
    "ascii-broken": (lambda good, tmp: (tmp / "a.stl", b"solid x\nfacet normal 0 0 1\n"
                                        b"outer loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n"
                                        b"endfacet\nendsolid x\n"), "ASCII STL"),
}


@pytest.mark.parametrize("kind", [*BROKEN, "nan"])
def test_check_names_the_file_and_its_defect_exit_2(kind, good_stl, tmp_path):
    if kind == "nan":
        path, needle = _nan_stl(good_stl, tmp_path), "non-finite"
    else:
        make, needle = BROKEN[kind]
        path, data = make(good_stl, tmp_path)
        path.write_bytes(data)
    with pytest.raises(MeshFileError, match=needle):
        read_mesh(path)
    res = CliRunner().invoke(main, ["check", str(path)])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and needle in lines[0], lines
    for noise in ("charset_normalizer", "Probabilities", "Traceback"):
        assert noise not in res.output


# --- atomic files and folders


def test_write_file_atomic_names_the_path_on_failure(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OSError, match=str(blocker / "out.stl")):
        write_file_atomic(blocker / "out.stl", b"data")
    assert [p.name for p in tmp_path.iterdir()] == ["file"]


def test_concurrent_staged_folders_one_wins_nothing_replaced(tmp_path):
    out = tmp_path / "same"
    n = 6
    barrier = threading.Barrier(n)
    results: dict[int, str] = {}

    def run(i: int) -> None:
        try:
            with staged_folder(out) as work:
                (work / "who").write_text(str(i))
                barrier.wait()  # every run has passed its start check: all finish at once
            results[i] = "ok"
        except OutputExistsError as exc:
            results[i] = str(exc)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    winners = [i for i, r in results.items() if r == "ok"]
    assert len(winners) == 1
    assert (out / "who").read_text() == str(winners[0])
    assert all("nothing was replaced" in r for i, r in results.items() if i not in winners)
    assert [p.name for p in tmp_path.iterdir()] == ["same"]


def test_two_design_runs_into_one_folder_the_loser_is_told(tmp_path, monkeypatch):
    """run_design itself: two threads past the start check; without --force the folder the
    first one finished is not replaced by the second."""
    from dasper import pipeline
    from dasper.spec import parse

    barrier = threading.Barrier(2)

    def fake_stages(spec, work, say):
        (work / "who").write_text(threading.current_thread().name)
        barrier.wait()
        return "design"

    monkeypatch.setattr(pipeline, "_run_stages", fake_stages)
    out = tmp_path / "same"
    errors: list[str] = []

    def run() -> None:
        try:
            pipeline.run_design(parse({}), out)
        except pipeline.DesignError as exc:
            errors.append(str(exc))

    threads = [threading.Thread(target=run, name=f"run{i}") for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(errors) == 1 and "nothing was replaced" in errors[0]
    assert (out / "who").read_text() in ("run0", "run1")
    assert [p.name for p in tmp_path.iterdir()] == ["same"]
    # with --force both replace; the folder is always one whole result
    barrier.reset()
    errors.clear()
    threads = [threading.Thread(target=lambda: pipeline.run_design(parse({}), out, force=True),
                                name=f"forced{i}") for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert (out / "who").read_text() in ("forced0", "forced1")
    assert [p.name for p in tmp_path.iterdir()] == ["same"]


def test_a_255_character_output_name_has_room_for_its_temporary_folder(tmp_path, monkeypatch):
    from dasper import pipeline
    from dasper.spec import parse

    monkeypatch.setattr(pipeline, "_run_stages",
                        lambda spec, work, say: (work / "f").write_text("x"))
    out = tmp_path / ("n" * 255)
    pipeline.run_design(parse({}), out)
    assert (out / "f").read_text() == "x"


@pytest.mark.slow
def test_two_dasper_processes_at_once(tmp_path):
    """End to end: two `dasper design -o same` started together; one writes, one is told."""
    out = tmp_path / "same"
    cmd = [sys.executable, "-c", "from dasper.cli import main; main()", "design", "-o",
           str(out), *LATTICE_ONLY]
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=env) for _ in range(2)]
    done = [(p.wait(timeout=120), p.stdout.read(), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    codes = sorted(c for c, _, _ in done)
    assert codes == [0, 2], done
    loser = next(err for c, _, err in done if c == 2)
    assert "nothing was replaced" in loser or "exists" in loser
    assert sum("wrote" in o for _, o, _ in done) == 1
    assert json.loads((out / "report.json").read_text())["solved"]["d1_mm"] == 1.5
    assert [p.name for p in tmp_path.iterdir()] == ["same"]


# --- no global state on import


@pytest.mark.slow
def test_importing_the_renderers_changes_no_global_state():
    code = ("import sys, matplotlib; before = dict.__getitem__(matplotlib.rcParams, 'backend');"
            "import dasper.molds.render, dasper.molds.mold, dasper.molds.files;"
            "import dasper.render, dasper.report;"
            "after = dict.__getitem__(matplotlib.rcParams, 'backend');"
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported';"
            "assert before == after, (before, after)")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr


@pytest.mark.slow
def test_a_designs_main_process_loads_neither_trimesh_nor_matplotlib(tmp_path):
    # the mesh checks and the pictures run in forked children (dasper/design_checks.py,
    # dasper/report.py pictures): their ~0.7 s of imports stay off the main process
    from dasper.background import parallel_possible

    env = {k: v for k, v in os.environ.items() if k != "DASPER_SERIAL"}
    if not parallel_possible():  # one CPU: the children's jobs run in the main process
        pytest.skip("no parallel children on this machine")
    code = ("import atexit, sys\n"
            "atexit.register(lambda: print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'trimesh', 'scipy', 'networkx', 'matplotlib'})))\n"
            "from dasper.cli import main\n"
            f"main(['design', '-o', {str(tmp_path / 'a')!r}, '--quiet'])\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]"


# --- the report


@pytest.mark.slow
def test_report_cites_what_ships_and_formats_the_mold(design_a):
    md = (design_a / "report.md").read_text()
    assert "fabrication.md" not in md
    # docs/ does not ship with `pip install`: the report carries the casting steps itself
    assert "docs/" not in md and "## Casting" in md
    mold = md.split("## Mold and casting")[1].split("\n## ")[0]
    assert "{" not in mold and "99999" not in mold and "00000" not in mold
    assert "| silicone to pour, sprues included | 11.14 cm3 |" in mold
    checks = md.split("## Printability checks")[1].split("\n## ")[0]
    assert "e-1" not in checks  # overlaps of 1e-16 mm^3 read 0 within the stated rounding
    assert "do not overlap | pass | 0 mm^3" in checks
    timings = md.split("## Timings")[1]
    assert "| report | " in timings and "being written" not in timings
    report = json.loads((design_a / "report.json").read_text())
    assert set(report["timings_s"]) >= {"solve", "lattice", "mold", "checks", "report"}
    printing = md.split("## Printing")[1].split("\n## ")[0]
    for needle in ("plate_flexible-resin.3mf", "plate_grey-resin.3mf", "supports",
                   "cups on the platform", "drain holes", "proximal collar"):
        assert needle in printing, needle
