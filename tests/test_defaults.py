"""Defaults have one source: the default resin is named in model/constants.py only.

Every signature, benchmark and command takes `dasper.model.constants.DEFAULT_RESIN` (and
`RESINS[DEFAULT_RESIN]`); a hand-spelled "flexible-resin" elsewhere would stay behind when the
default changes. Checked on the source with `ast`, so strings in comments and prose do not count
and a literal inside a function does.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from dasper.model.constants import DEFAULT_RESIN, PAPER_PRESSURES_KPA, RESINS

ROOT = Path(__file__).resolve().parents[1]
#: project code the rule covers (tests name resins as inputs on purpose)
FOLDERS = ("model", "cad", "molds", "dasper", "benchmarks", "examples")
#: the one home of the name
HOME = Path("model/constants.py")
#: places where the name is a table's key for that resin, not a default: file -> how many.
#: Exact, so a new literal in the same file fails the test too.
TABLE_KEYS = {
    # the 3MF colour of each resin, keyed like RESINS
    Path("cad/exchange.py"): 1,
}


def resin_literals(source: str, name: str = DEFAULT_RESIN) -> list[int]:
    """Line of every string constant in `source` that is exactly `name` (f-string parts too)."""
    return [node.lineno for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.Constant) and node.value == name]


def project_files() -> list[Path]:
    return sorted(p.relative_to(ROOT) for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


@pytest.mark.slow
def test_the_default_resin_is_spelled_out_only_in_model_constants():
    found = {}
    for rel in project_files():
        if rel == HOME:
            continue
        lines = resin_literals((ROOT / rel).read_text(encoding="utf-8"))
        if lines and len(lines) != TABLE_KEYS.get(rel):
            found[str(rel)] = lines
    assert not found, (f"use dasper.model.constants.DEFAULT_RESIN instead of {DEFAULT_RESIN!r}: "
                       f"{found}")
    # the listed table keys are still there (else their entries must go)
    for rel, count in TABLE_KEYS.items():
        assert len(resin_literals((ROOT / rel).read_text(encoding="utf-8"))) == count, rel


def test_the_check_trips_on_a_spelled_out_default():
    source = (
        "def stiffness(d_mm, material='flexible-resin'):\n"
        "    # 'flexible-resin' in a comment is prose\n"
        "    return RESINS[f'flexible-resin'], 'flexible-resin (poisson 0.45)'\n"
    )
    assert resin_literals(source) == [1, 3]
    assert resin_literals(
        "from dasper.model.constants import DEFAULT_RESIN\nm = DEFAULT_RESIN\n") == []


def test_the_home_defines_the_default_and_the_check_finds_it_there():
    # the scan reads the real tree: constants.py holds the literal (RESINS key, DEFAULT_RESIN)
    assert len(resin_literals((ROOT / HOME).read_text(encoding="utf-8"))) == 2
    assert DEFAULT_RESIN in RESINS
    assert len(project_files()) > 40


def test_one_default_pressure_list():
    from dasper.model import actuation
    from dasper.spec import DEFAULT_PRESSURES_KPA

    assert actuation.PAPER_PRESSURES_KPA is PAPER_PRESSURES_KPA
    assert DEFAULT_PRESSURES_KPA is PAPER_PRESSURES_KPA
    assert PAPER_PRESSURES_KPA == (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)


def test_the_lattice_defaults_are_the_papers_actuator():
    from dasper.model.constants import PAPER
    from dasper.model.geometry import Actuator, LatticeGeometry

    g, a = LatticeGeometry(), Actuator()
    assert (g.radius_mm, g.alpha_deg, g.d1_mm, g.d2_mm) == (
        PAPER.Ris_mm, PAPER.alpha_deg, PAPER.d1_mm, PAPER.d2_mm)
    assert g.layers == a.layers == a.lattice.layers
