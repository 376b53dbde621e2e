"""The README's step table quotes figures; each is re-derived here from the command it names,
so a model change that moves a figure fails until the README says the new one."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from dasper.cli import main

README = (Path(__file__).parent.parent / "README.md").read_text()

# (the command as the README's table shows it, the JSON keys whose values it quotes, digits)
ROWS = [
    ("dasper solve --stiffness 25 --radius-mm 5 --layers 10", ["d1_mm"], 4),
    ("dasper solve --bend-angle-deg 15 --pressure-kpa 80", ["d1_mm"], 4),
    ("dasper simulate --d1 1.5 --d2 2.0", ["stiffness_N_per_m"], 4),
    ("dasper solve --profile 20:4,40:10,60:17,80:25", ["d1_mm", "d2_mm"], 4),
]


def _row(command: str) -> str:
    for line in README.splitlines():
        if line.startswith(f"| `{command}`"):
            return line
    raise AssertionError(f"README has no table row for `{command}`")


@pytest.mark.parametrize(("command", "keys", "digits"), ROWS)
def test_readme_figure_is_what_the_command_gives(command, keys, digits):
    res = CliRunner().invoke(main, [*command.split()[1:], "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    quoted = re.findall(r"\d+\.\d+", _row(command).split("|")[2])
    for key in keys:
        assert f"{out[key]:.{digits}g}" in quoted, (command, key, out[key], quoted)
