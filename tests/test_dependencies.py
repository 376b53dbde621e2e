"""Every library dasper calls has a declared, tested range: a floor and a bound below its next
major, and the lock (constraints.txt) lies inside the ranges."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
#: the extras CI installs and tests (crosscheck is a hand-run benchmark's, outside CI)
TESTED_EXTRAS = ("test", "fem", "lint")


def next_major(v: Version) -> Version:
    """The release that may break v's API: the next major, or the next minor of a 0.x."""
    return Version(f"0.{v.minor + 1}") if v.major == 0 else Version(f"{v.major + 1}")


def range_problem(requirement: str, newest_tested: str) -> str | None:
    """Why a requirement is not a floor plus a bound no later than the next major of the newest
    version CI tests (the lock's)."""
    req = Requirement(requirement)
    floors = [Version(s.version) for s in req.specifier if s.operator == ">="]
    bounds = [Version(s.version) for s in req.specifier if s.operator == "<"]
    if len(floors) != 1 or len(bounds) != 1:
        return f"{requirement}: needs one '>=' floor and one '<' bound"
    newest = Version(newest_tested)
    if not floors[0] <= newest < bounds[0] <= next_major(newest):
        return (f"{requirement}: the bound {bounds[0]} is not above {newest} (tested) and at "
                f"most its next major {next_major(newest)}")
    return None


def locked() -> dict[str, str]:
    """constraints.txt: package name -> the version CI last passed with."""
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            pins[_key(name)] = version
    return pins


def _key(name: str) -> str:
    return Requirement(name).name.lower().replace("_", "-")


def requirements() -> list[str]:
    extras = PYPROJECT["project"]["optional-dependencies"]
    return [*PYPROJECT["project"]["dependencies"], *(r for e in TESTED_EXTRAS for r in extras[e])]


@pytest.mark.parametrize("requirement", requirements())
def test_every_dependency_has_a_floor_and_a_next_major_bound(requirement):
    pins = locked()
    name = _key(requirement)
    assert name in pins, f"constraints.txt pins no {name}"
    assert range_problem(requirement, pins[name]) is None


def test_the_range_rule_trips_on_an_open_or_late_bound():
    assert range_problem("manifold3d>=3.0,<5", "4.0.0") is None
    assert range_problem("tetgen>=0.8,<0.9", "0.8.4") is None
    assert range_problem("mypy>=2.4,<2.5", "2.4.1") is None
    assert "one '>=' floor" in range_problem("manifold3d>=3.0", "4.0.0")
    assert "one '>=' floor" in range_problem("manifold3d<5", "4.0.0")
    assert "next major" in range_problem("manifold3d>=3.0,<6", "4.0.0")  # 5 is untested
    assert "next major" in range_problem("tetgen>=0.8,<1", "0.8.4")
    assert "not above" in range_problem("trimesh>=4.0,<5", "5.2.5")  # the lock is outside
