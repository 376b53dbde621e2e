"""dasper's folders model/, cad/ and molds/ install as dasper.model, dasper.cad and dasper.molds:
no generic top-level name, so a user's own model.py or cad.py beside their script breaks
nothing. Run against the installed package where there is one (CI installs it), else the
checkout."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: names a user's own files commonly take, and that dasper must not install at the top level
GENERIC = ("model", "cad", "molds")


def _installed(tmp: Path) -> bool:
    """Whether `import dasper` works outside the checkout (an install, not the source tree)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-c", "import dasper"], cwd=tmp, env=env,
                          capture_output=True).returncode == 0


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if not _installed(cwd):
        env["PYTHONPATH"] = str(ROOT)  # the checkout: dasper/model etc. link to the folders
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def generic_top_levels(files: list[str]) -> list[str]:
    """The generic top-level packages among a distribution's installed files."""
    return sorted({f.split("/")[0] for f in files if "/" in f} & set(GENERIC))


def _users_folder(tmp_path: Path) -> Path:
    for name in GENERIC:  # each announces itself if anything imports it
        (tmp_path / f"{name}.py").write_text(
            f"raise ImportError('the user\\'s own {name}.py was imported')\n")
    return tmp_path


def test_a_users_model_py_and_cad_py_break_nothing(tmp_path):
    folder = _users_folder(tmp_path)
    res = _run("import dasper.solve, dasper.pipeline, dasper.cli, dasper.molds.mold\n"
               "from dasper.cli import main\n"
               "main(['solve', '--stiffness', '25', '--json'])\n", folder)
    assert res.returncode == 0, res.stderr
    assert '"d1_mm"' in res.stdout


def test_the_users_folder_check_trips_on_a_generic_import(tmp_path):
    folder = _users_folder(tmp_path)
    res = _run("import model\n", folder)
    assert res.returncode != 0 and "the user's own model.py" in res.stderr


def test_the_installed_package_has_no_generic_top_level(tmp_path):
    if not _installed(tmp_path):
        pytest.skip("dasper is not installed (run from the checkout)")
    # read in a fresh process outside the checkout: a build leaves dasper.egg-info in the
    # checkout, and that lists the source tree, not what was installed
    listed = _run("from importlib import metadata\n"
                  "print('\\n'.join(str(f) for f in metadata.files('dasper') or []))\n", tmp_path)
    assert listed.returncode == 0, listed.stderr
    files = listed.stdout.split()
    assert files, "the installed dasper lists no files"
    assert generic_top_levels(files) == []
    assert any(f.startswith("dasper/model/") for f in files)
    assert any(f.startswith("dasper/model/data/") for f in files)  # the law's table ships
    # the check trips on the old layout
    assert generic_top_levels(["model/solid.py", "cad/lattice.py", "dasper/cli/__init__.py"]) \
        == ["cad", "model"]
