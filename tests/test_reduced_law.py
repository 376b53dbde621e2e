"""The reduced force-stretch law (model/reduced_law.py): its table, interpolation, evaluation,
the embedded boundary case, and one fresh frame solve off the grid."""

import json
import math

import numpy as np
import pytest

from dasper.model import reduced_law as RL

TABLE = json.loads(RL.DATA_PATH.read_text())


def test_table_is_shipped_with_its_command_and_grid():
    assert TABLE["command"] == RL.REGENERATE
    assert TABLE["stretch"] == list(RL.STRETCH_NODES)
    assert TABLE["alpha_deg"] == list(RL.ALPHA_NODES)
    assert TABLE["fill"] == list(RL.FILL_NODES)
    assert "embedded" in TABLE["cases"]
    # package data, so an installed copy finds it
    import tomllib
    from pathlib import Path

    py = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert "data/*.json" in py["tool"]["setuptools"]["package-data"]["dasper.model"]


@pytest.mark.parametrize("case", sorted(TABLE["cases"]))
def test_every_table_curve_passes_zero_and_rises(case):
    f = np.array(TABLE["cases"][case]["f"])
    k1 = RL.STRETCH_NODES.index(1.0)
    assert np.all(f[..., k1] == 0.0)
    assert np.all(np.diff(f, axis=-1) > 0), "a law that is not monotonic in stretch"


@pytest.mark.parametrize("case", sorted(TABLE["cases"]))
def test_interpolation_passes_through_the_grid(case):
    f = np.array(TABLE["cases"][case]["f"])
    for i in (0, 3, len(RL.ALPHA_NODES) - 1):
        for j in (0, 4, len(RL.FILL_NODES) - 1):
            got, _ = RL.dimensionless_law(case, RL.ALPHA_NODES[i], RL.FILL_NODES[j])
            assert got[0] == pytest.approx(f[i, j], rel=1e-9, abs=1e-12)


def test_half_law_force_slope_and_extrapolation():
    law = RL.half_law("embedded", np.array([1.0, 2.0]), 7.5, 14.856, 10.05)
    lam = np.array([[0.7, 0.95, 1.0, 1.333, 2.2, 2.5]] * 2)
    F, dF = law.force(lam)
    assert F[:, 2] == pytest.approx([0.0, 0.0], abs=1e-15)  # a node: exactly no force at rest
    h = 1e-6
    Fp, _ = law.force(lam + h)
    Fm, _ = law.force(lam - h)
    assert dF[:, 1:5] == pytest.approx(((Fp - Fm) / (2 * h))[:, 1:5], rel=1e-5)
    # beyond the table: straight on with the end slope
    assert F[:, 0] == pytest.approx(law.value[:, 0] + law.slope[:, 0] * (0.7 - 0.8), rel=1e-12)
    assert F[:, 5] == pytest.approx(law.value[:, -1] + law.slope[:, -1] * 0.3, rel=1e-12)
    # stiffer strands carry more, roughly as d^4 at small stretch
    ratio = F[1, 1] / F[0, 1]
    assert 10 < ratio < 20


def test_out_of_range_geometry_is_refused():
    with pytest.raises(ValueError, match="alpha_deg must be in the reduced law's range"):
        RL.dimensionless_law("embedded", 45.0, 0.3)
    with pytest.raises(ValueError, match="strand fill"):
        RL.dimensionless_law("embedded", 15.0, 1.5)
    with pytest.raises(ValueError, match="case must be one of"):
        RL.dimensionless_law("clamped", 15.0, 0.3)


def test_the_held_hoop_does_not_change_the_symmetric_path():
    """The default embedded boundary also holds the joints' hoop place; by the mirror symmetry
    of the strands the hoop-free path (where it can be followed) is the same."""
    from dasper.model.corotational import FrameModel, solve_path
    from dasper.model.frame import lattice_mesh

    mesh = lattice_mesh(1.5, 1.5, 7.5, 14.856, 4, 6)
    model = FrameModel.from_mesh(mesh)
    got = []
    for free in (False, True):
        p = solve_path(model, RL.embedded_boundary(mesh, hoop_free=free), [0.3],
                       first_increment=0.02, max_increment=0.05, with_tangent=False)
        got.append(RL.gap_force_N(mesh, model, p.states[-1], 2))
    assert got[0] == pytest.approx(got[1], rel=1e-6)


@pytest.mark.slow
def test_law_agrees_with_a_fresh_frame_solve_off_the_grid():
    alpha, fill = 16.0, 0.42  # between the grid's nodes
    lam = (0.9, 1.27, 1.66, 2.1)
    c = RL.frame_curve("embedded", alpha, fill, lam)
    assert c["converged"].all()
    f, _ = RL.dimensionless_law("embedded", alpha, fill)
    nodes = np.array(RL.STRETCH_NODES)
    law = RL.HalfLaw(nodes, f, RL.node_slopes(nodes, f), np.zeros_like(f))
    got, _ = law.force(np.array([lam]))
    assert got[0] == pytest.approx(c["f"], rel=0.02)


def test_force_scale_and_fill():
    assert RL.force_scale_N(2.0, 7.5, 10.05) == pytest.approx(10.05 * math.pi * 16 / 64 / 56.25)
    u = RL.fill_fraction(2.0, 7.5, 15.0)
    h = 0.5 * math.pi * 7.5 * math.tan(math.radians(15.0))
    assert u == pytest.approx(2.0 / math.cos(math.radians(15.0)) / h)
