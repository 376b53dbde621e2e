"""No data loss: `--force` replaces only a folder dasper wrote (its manifest lists every file,
unedited), and the temporary folder of a killed run is removed by the next run beside it,
never a folder dasper did not make (cad/exchange.py)."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from dasper.cad.exchange import (
    MANIFEST,
    OWNER_FILE,
    OutputExistsError,
    check_replaceable,
    foreign_entries,
    staged_folder,
)
from dasper.cli import main

QUICK_DESIGN = ["design", "--quiet", "--set", "lattice.layers=3", "--set",
                'output.parts=["lattice"]', "--tolerance-mm", "0.2"]
MOLD = ["mold", "--tolerance-mm", "0.2"]
COUPON = ["coupon", "--d", "1.11", "--radius-mm", "5", "--layers", "3"]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def tree(root: Path) -> dict[str, bytes | None]:
    """Every entry below `root`: a file's bytes, None for a folder (its listing is the keys)."""
    return {p.relative_to(root).as_posix(): (None if p.is_dir() else p.read_bytes())
            for p in sorted(root.rglob("*"))}


def one_line_error(res) -> str:
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.output
    return lines[0]


def listed(folder: Path) -> dict[str, dict]:
    return json.loads((folder / MANIFEST).read_text())["files"]


def assert_manifest_is_exact(folder: Path) -> None:
    """The manifest lists every file below `folder` (but itself), with its size and sha256."""
    files = {p.relative_to(folder).as_posix(): p for p in folder.rglob("*")
             if p.is_file() and p.name != MANIFEST}
    entries = listed(folder)
    assert set(entries) == set(files)
    for rel, path in files.items():
        data = path.read_bytes()
        assert entries[rel] == {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def dasper_folder(path: Path) -> Path:
    """A folder dasper wrote: a mold (the quickest command that writes a folder)."""
    res = run(*MOLD, "-o", path)
    assert res.exit_code == 0, res.output
    return path


# --- --force replaces only what dasper wrote


@pytest.mark.parametrize("command", ["design", "coupon"])
def test_a_foreign_file_survives_force_byte_for_byte(command, tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("\\chapter{Results}\n")
    (out / "figure.pdf").write_bytes(b"%PDF-1.5 \x00\x01")
    before = tree(tmp_path)
    args = QUICK_DESIGN if command == "design" else COUPON
    res = run(*args, "-o", out, "--force")
    assert res.exit_code == 2, res.output
    line = one_line_error(res)
    assert line.startswith("error: --force: output folder ") and str(out) in line
    assert "(figure.pdf, thesis.tex)" in line and "nothing was replaced" in line
    assert tree(tmp_path) == before  # every byte, and no temporary folder beside it


@pytest.mark.slow
def test_a_foreign_subfolder_in_a_dasper_folder_survives_force(tmp_path):
    out = dasper_folder(tmp_path / "m")
    (out / "notes").mkdir()
    (out / "notes" / "casting.txt").write_text("poured 11 cm3, 2 bubbles\n")
    (out / "notes" / "empty").mkdir()
    before = tree(tmp_path)
    res = run(*QUICK_DESIGN, "-o", out, "--force")
    assert res.exit_code == 2, res.output
    assert "did not write (notes/)" in one_line_error(res)
    assert tree(tmp_path) == before


def test_an_edited_dasper_file_refuses_force(tmp_path):
    out = dasper_folder(tmp_path / "m")
    info = json.loads((out / "mold.json").read_text())
    info["note"] = "the pin was sanded down 0.1 mm"
    (out / "mold.json").write_text(json.dumps(info))
    before = tree(tmp_path)
    res = run(*QUICK_DESIGN, "-o", out, "--force")
    assert res.exit_code == 2, res.output
    assert "(mold.json (edited))" in one_line_error(res)
    assert tree(tmp_path) == before


@pytest.mark.slow
def test_force_replaces_a_folder_dasper_wrote(tmp_path):
    """End to end: a mold folder, replaced by a design with --force; the new folder's manifest
    lists exactly what is in it."""
    out = dasper_folder(tmp_path / "out")
    assert_manifest_is_exact(out)
    res = run(*QUICK_DESIGN, "-o", out, "--force")
    assert res.exit_code == 0, res.output
    names = {p.name for p in out.iterdir()}
    assert "internal_structure.stl" in names and "mold_half_1.stl" not in names
    assert MANIFEST in names and OWNER_FILE not in names
    assert_manifest_is_exact(out)
    assert MANIFEST not in json.loads((out / "report.json").read_text())["files"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_staged_folders_list_subfolders_and_are_replaced_whole(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as work:
        (work / "a.txt").write_text("a")
        (work / "sub").mkdir()
        (work / "sub" / "b.bin").write_bytes(b"\x00" * 10)
    assert set(listed(out)) == {"a.txt", "sub/b.bin"}
    assert_manifest_is_exact(out)
    assert foreign_entries(out) == []
    with staged_folder(out, force=True) as work:
        (work / "c.txt").write_text("c")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "c.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_file_added_to_a_dasper_subfolder_is_named(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as work:
        (work / "sub").mkdir()
        (work / "sub" / "b.txt").write_text("b")
    (out / "sub" / "mine.txt").write_text("mine")
    before = tree(tmp_path)
    with pytest.raises(OutputExistsError, match=r"did not write \(sub/mine.txt\)"):
        with staged_folder(out, force=True) as work:
            (work / "new").write_text("never moved in")
    assert tree(tmp_path) == before


def test_a_file_added_while_the_run_works_refuses_the_move(tmp_path):
    """The start check passed; a file the user saves into the old folder meanwhile makes the
    move refuse: the old folder stays whole, the new one is removed."""
    out = tmp_path / "out"
    with staged_folder(out) as work:
        (work / "a.txt").write_text("a")
    with pytest.raises(OutputExistsError, match=r"did not write \(late.txt\)"):
        with staged_folder(out, force=True) as work:
            (work / "a.txt").write_text("new a")
            (out / "late.txt").write_text("saved while dasper ran")
    assert (out / "a.txt").read_text() == "a" and (out / "late.txt").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_failed_move_puts_the_old_folder_back(tmp_path, monkeypatch):
    """The old folder is set aside before the new one moves in: if that move fails, the old
    one goes back whole and nothing temporary is left."""
    out = tmp_path / "out"
    with staged_folder(out) as work:
        (work / "a.txt").write_text("a")
    before = tree(tmp_path)
    rename = os.rename

    def full_disk_for_the_new_folder(src, dst):
        if Path(src).name.endswith(".partial") and Path(dst) == out:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        rename(src, dst)

    monkeypatch.setattr(os, "rename", full_disk_for_the_new_folder)
    with pytest.raises(OSError, match="No space left"):
        with staged_folder(out, force=True) as work:
            (work / "b.txt").write_text("b")
    assert tree(tmp_path) == before


def test_an_empty_folder_is_replaced_and_a_foreign_manifest_is_not_trusted(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with staged_folder(out, force=True) as work:
        (work / "a.txt").write_text("a")
    assert_manifest_is_exact(out)
    (out / MANIFEST).write_text("not json")  # unreadable: it is named as any file
    with pytest.raises(OutputExistsError, match=f"did not write \\({MANIFEST}, a.txt\\)"):
        check_replaceable(out)


def test_the_refusal_names_five_files_in_one_line(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for i in range(8):
        (out / f"f{i}.txt").write_text(str(i))
    with pytest.raises(OutputExistsError) as caught:
        check_replaceable(out)
    assert "(f0.txt, f1.txt, f2.txt, f3.txt, f4.txt and 3 more)" in str(caught.value)
    assert "\n" not in str(caught.value)


@pytest.mark.slow
def test_mold_into_an_existing_folder_keeps_its_manifest_true(tmp_path):
    out = dasper_folder(tmp_path / "m")
    res = run(*MOLD, "--cap-mm", "4", "-o", out)  # other parts, written over the old
    assert res.exit_code == 0, res.output
    assert_manifest_is_exact(out)
    assert foreign_entries(out) == []
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "keep.txt").write_text("keep")
    assert run(*MOLD, "-o", mine).exit_code == 0
    # a folder dasper did not make gets no manifest: --force replaces none of it
    assert not (mine / MANIFEST).exists()
    assert set(foreign_entries(mine)) == {p.name for p in mine.iterdir()}


# --- the temporary folder of a killed run


def dead_pid() -> int:
    """The pid of a process that has ended (and was reaped)."""
    res = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                         capture_output=True, text=True, check=True)
    return int(res.stdout)


def partial(parent: Path, name: str, owner: dict | None) -> Path:
    folder = parent / name
    folder.mkdir()
    (folder / "internal_structure.stl").write_bytes(b"half written")
    if owner is not None:
        (folder / OWNER_FILE).write_text(json.dumps(owner))
    return folder


@pytest.mark.slow
def test_a_stale_partial_is_removed_and_noted_a_foreign_one_is_kept(tmp_path):
    host = socket.gethostname()
    stale = partial(tmp_path, ".out.k1ll3d.partial", {"pid": dead_pid(), "host": host})
    unmarked = partial(tmp_path, ".x.partial", None)
    running = partial(tmp_path, ".out.run.partial", {"pid": os.getpid(), "host": host})
    elsewhere = partial(tmp_path, ".out.far.partial", {"pid": dead_pid(), "host": host + "-x"})
    kept = {p: tree(p) for p in (unmarked, running, elsewhere)}
    res = run(*MOLD, "-o", tmp_path / "m")
    assert res.exit_code == 0, res.output
    assert not stale.exists()
    notes = [line for line in res.stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and ".out.k1ll3d.partial" in notes[0] and str(tmp_path) in notes[0]
    for folder, before in kept.items():
        assert tree(folder) == before, folder
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [".out.far.partial", ".out.run.partial", ".x.partial", "m"])


@pytest.mark.slow
def test_the_partial_of_a_sigkilled_design_is_removed_by_the_next_run(tmp_path):
    out = tmp_path / "out"
    with subprocess.Popen([sys.executable, "-c", "from dasper.cli import main; main()",
                           "design", "-o", str(out)], stderr=subprocess.PIPE,
                          stdout=subprocess.DEVNULL, text=True) as proc:
        assert proc.stderr is not None
        seen = ""
        while "[2/6] simulate ..." not in seen:  # before the pictures' child is forked
            line = proc.stderr.readline()
            assert line, seen
            seen += line
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".out.") and left[0].endswith(".partial")
    res = run(*MOLD, "-o", tmp_path / "m")
    assert res.exit_code == 0, res.output
    assert left[0] in res.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["m"]


@pytest.mark.slow
def test_mold_into_a_folder_never_overwrites_a_file_dasper_did_not_write(tmp_path):
    """`dasper mold -o DIR` writes into an existing folder, but a user's file of one of its
    names (here mold.json) stays byte for byte, and nothing is written (exit 2)."""
    from click.testing import CliRunner

    from dasper.cli import main

    out = tmp_path / "mine"
    out.mkdir()
    (out / "mold.json").write_bytes(b'{"mine": true}\n')
    (out / "notes.txt").write_bytes(b"keep\n")
    res = CliRunner().invoke(main, ["mold", "-o", str(out), "--tolerance-mm", "0.2"])
    assert res.exit_code == 2, res.output
    assert "mold.json" in res.stderr and "dasper did not write" in res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["mold.json", "notes.txt"]
    assert (out / "mold.json").read_bytes() == b'{"mine": true}\n'
    # without a clash the files join the user's folder, which keeps its own
    (out / "mold.json").unlink()
    res = CliRunner().invoke(main, ["mold", "-o", str(out), "--tolerance-mm", "0.2"])
    assert res.exit_code == 0, res.output
    assert (out / "notes.txt").read_bytes() == b"keep\n" and (out / "mold.json").is_file()
