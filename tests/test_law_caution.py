"""The reduced law says where it is less accurate: a design whose strands fill less than
REDUCED_LAW_ACCURATE_FILL of the layer spacing (where its validation error rose from 2 % to
9 %) carries a caution naming the side, and only on the reduced law."""

from __future__ import annotations

import math

import pytest

from dasper.model.actuation import simulate
from dasper.model.geometry import Actuator
from dasper.model.reduced_law import fill_fraction
from dasper.model.states import REDUCED_LAW_ACCURATE_FILL

PRESSURES_KPA = [0.0, 20.0]


def diameter_at_fill_mm(fill: float, act: Actuator) -> float:
    lat = act.lattice
    return fill * 0.5 * math.pi * lat.radius_mm * math.sin(math.radians(lat.alpha_deg))


def cautions(result) -> list[str]:
    return [w for w in result.warnings if w.startswith("reduced law accuracy")]


@pytest.mark.parametrize("side", [1, 2])
def test_a_thin_side_below_the_accurate_fill_is_cautioned(side):
    base = Actuator()
    d = diameter_at_fill_mm(0.98 * REDUCED_LAW_ACCURATE_FILL, base)
    act = Actuator(d1_mm=d) if side == 1 else Actuator(d1_mm=2.0, d2_mm=d)
    u = float(fill_fraction(d, act.lattice.radius_mm, act.lattice.alpha_deg))
    assert u < REDUCED_LAW_ACCURATE_FILL
    res = simulate(act, PRESSURES_KPA)
    found = cautions(res)
    assert len(found) == 1 and f"side {side}'s strand fill" in found[0], res.warnings
    # a caution, not an invalid state
    assert all(s.valid for s in res.states if s.converged and s.pressure_kPa == 0.0)


def test_strands_above_the_accurate_fill_carry_no_caution():
    base = Actuator()
    d = diameter_at_fill_mm(1.02 * REDUCED_LAW_ACCURATE_FILL, base)
    assert cautions(simulate(Actuator(d1_mm=d), PRESSURES_KPA)) == []
    assert cautions(simulate(Actuator(), PRESSURES_KPA)) == []  # DAS-PER A


def test_the_linear_springs_carry_no_reduced_law_caution():
    d = diameter_at_fill_mm(0.9 * REDUCED_LAW_ACCURATE_FILL, Actuator())
    assert cautions(simulate(Actuator(d1_mm=d), PRESSURES_KPA, lattice_law="linear")) == []


def test_simulate_exits_1_for_an_invalid_state_and_0_for_cautions_alone():
    """Exit 1 means a state the model does not stand behind; a caution (the reduced law's
    accuracy, the strands' radial strain) is printed but leaves the exit code 0."""
    from click.testing import CliRunner

    from dasper.cli import main

    def run(*args: str):
        # the data-sheet modulus: the thin strands break there (the calibrated resin is stiffer)
        return CliRunner().invoke(main, ["simulate", *args, "--calibration", "none"])

    caution_only = run("--d1", "0.45", "--d2", "2.0", "--pressure-kpa", "20")
    assert caution_only.exit_code == 0, caution_only.output
    assert "caution: reduced law accuracy: side 1's" in caution_only.output
    broken = run("--d1", "0.45", "--d2", "0.45", "--pressure-kpa", "80")
    assert broken.exit_code == 1, broken.output
    assert "past its elongation at break" in broken.output
