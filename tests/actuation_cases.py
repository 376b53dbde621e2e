"""The design space the actuation tests draw from (tests/test_actuation*.py): printable strand
diameters, and the paper's actuator with a given pair of them."""

from hypothesis import strategies as st

from dasper.model.constants import STRANDS
from dasper.model.geometry import Actuator

DMIN, DMAX = STRANDS.min_diameter_mm.value, STRANDS.max_diameter_mm.value
diam = st.floats(DMIN, DMAX)


def act(d1: float, d2: float) -> Actuator:
    """The paper's DAS-PER with strands d1 (side 1) and d2 (side 2), mm."""
    return Actuator(d1_mm=d1, d2_mm=d2)
