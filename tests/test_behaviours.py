"""Behaviours no other test pinned ("Behaviours no test pins"): each test states what the
product must do and checks it from its definition, so it fails for any wrong implementation of
that behaviour, not only for the hand-made mutant `python -m benchmarks.mutations -k <name>`
keeps for it (benchmarks/mutations.py names this file for each).

1. the coupon's stroke at a strand strain: the path's own linear interpolation, first crossing
2. a graded body: elongation, bend and tip are its zones' added and its arcs composed
3. the plate packer: rows that wrap never overlap, and what fits lies on the plate
4. the coupon's grip blocks: compliances in series with the lattice
5. the solve service's stiffness scale: each side its own fine / closed ratio
6. the CAD lattice of a calibration with a diameter offset: both sides less the offset
7. `dasper design` with that calibration: the STL's strands measured at solved - offset
8. an atomic write: the target is the old file or the new one, whole, whatever kills it
9. the calibrated actuation band: the C1 factor over 1 -+ the silicone band
"""

from __future__ import annotations

import builtins
import cmath
import dataclasses
import errno
import io
import itertools
import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper import calibration_use as cu
from dasper.cad.coupon import GRIPS, block_compliance_ratio, build_coupon
from dasper.cad.exchange import PrintPart, pack_plate, write_file_atomic
from dasper.cli import main
from dasper.model.actuation import simulate as model_simulate
from dasper.model.calibration import Calibration
from dasper.model.constants import FORM3, RESINS, SILICONES
from dasper.model.correction import corrected_lattice_stiffness_N_per_m
from dasper.model.coupon_pull import CouponCurve, coupon_test
from dasper.model.fidelity import estimate_stiffness
from dasper.model.frame import lattice_frame
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.model.profile_forward import ForwardModel
from dasper.model.stiffness import lattice_stiffness
from dasper.model.zones import LengthProfile, Zone, ZoneDesign, zone_layout
from dasper.solve import Problem, Target, solve
from tests.test_overrides import STRAND_TOL_MM, strand_sizes_mm

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
CAL_EXAMPLE = ROOT / "tests" / "data" / "paper-coupons-linear.cal.toml"
RESIN = "flexible-resin"
SILICONE = "ecoflex-00-35"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


# ---------------------------------------------------------------------------------------------
# 1. model/coupon_pull.py CouponCurve.stroke_at_strain_mm


def curve_of(stroke_mm, strain) -> CouponCurve:
    """A coupon curve whose increments are these (the other fields do not enter)."""
    s = np.asarray(stroke_mm, dtype=float)
    e = np.asarray(strain, dtype=float)
    z = np.zeros(len(s))
    return CouponCurve(stroke_mm=s, force_N=z, tangent_N_per_m=z, converged=z == 0,
                       residual=z, small_strain_stiffness_N_per_m=1.0, max_surface_strain=e,
                       max_axial_strain=e, contact_stroke_mm=math.nan, contact_gap_mm=z + 1.0,
                       length_mm=10.0, elements=1, completed=True, message="", path=None,
                       stroke_all_mm=s, surface_strain_all=e)


def first_reach(s, e, target: float) -> float:
    """The definition, walked segment by segment: the least stroke of the piecewise-linear
    path (s, e) at which the strain is >= target; nan if none."""
    if e[0] >= target:
        return float(s[0])
    for k in range(1, len(s)):
        if e[k] >= target:  # e[k-1] < target <= e[k]: the crossing inside this segment
            return float(s[k - 1] + (target - e[k - 1]) / (e[k] - e[k - 1]) * (s[k] - s[k - 1]))
    return math.nan


increments = st.lists(st.floats(0.01, 5.0), min_size=2, max_size=12)


@given(ds=increments, c=st.floats(1e-3, 0.5), frac=st.floats(0.0, 1.0))
@settings(max_examples=60, deadline=None)
def test_stroke_at_strain_inverts_a_linear_path_exactly(ds, c, frac):
    """Strain proportional to stroke over non-uniform increments: the stroke at strain t is
    t / c, wherever t falls (the first increment and the last included)."""
    s = np.concatenate([[0.0], np.cumsum(ds)])
    e = c * s
    t = frac * e[-1]
    assert curve_of(s, e).stroke_at_strain_mm(t) == pytest.approx(t / c, rel=1e-9, abs=1e-12)


def test_stroke_at_strain_in_the_first_increment_and_never_reached():
    cur = curve_of([0.0, 0.5, 2.0, 6.0], [0.0, 0.01, 0.02, 0.08])
    assert cur.stroke_at_strain_mm(0.0) == 0.0  # reached at the start
    assert cur.stroke_at_strain_mm(0.004) == pytest.approx(0.2, rel=1e-12)  # first increment
    assert cur.stroke_at_strain_mm(0.01) == pytest.approx(0.5, rel=1e-12)  # on an increment
    assert cur.stroke_at_strain_mm(0.015) == pytest.approx(1.25, rel=1e-12)
    assert cur.stroke_at_strain_mm(0.05) == pytest.approx(4.0, rel=1e-12)  # wide last step
    assert cur.stroke_at_strain_mm(0.08) == pytest.approx(6.0, rel=1e-12)  # the very end
    assert math.isnan(cur.stroke_at_strain_mm(0.0800001))
    assert math.isnan(cur.stroke_at_strain_mm(1.0))


@given(ds=increments, de=st.lists(st.floats(-0.02, 0.05), min_size=12, max_size=12),
       frac=st.floats(0.0, 1.0))
@settings(max_examples=60, deadline=None)
def test_stroke_at_strain_is_the_first_crossing_of_any_path(ds, de, frac):
    """Any path, also one whose strain dips: the first stroke where the path's linear
    interpolation reaches the strain, nothing earlier reaches it."""
    s = np.concatenate([[0.0], np.cumsum(ds)])
    e = np.concatenate([[0.0], np.cumsum(de[: len(ds)])])
    t = frac * max(e.max(), 1e-6) * 1.2  # also past the largest: never reached
    got = curve_of(s, e).stroke_at_strain_mm(t)
    want = first_reach(s, e, t)
    if math.isnan(want):
        assert math.isnan(got)
        return
    assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert np.interp(got, s, e) == pytest.approx(t, rel=1e-9, abs=1e-12)
    assert np.all(e[s < got - 1e-12] < t)  # no increment before it reached the strain


def test_stroke_at_strain_on_a_real_coupon_path():
    """A coupon pulled by the frame (non-uniform increments: the path's own cut-backs and the
    step ends): each strain between two increments maps to the interpolated stroke."""
    cur = coupon_test(1.11, 1.11, 5.0, 15.0, 3, stroke_mm=6.0, step_mm=2.0,
                      elements_per_segment=4)
    s, e = cur.stroke_all_mm, cur.surface_strain_all
    assert len(s) >= 4 and len(np.unique(np.round(np.diff(s), 9))) > 1  # non-uniform
    assert np.all(np.diff(e) > 0)
    for k in range(1, len(s)):
        for w in (0.25, 0.5, 0.9):
            t = e[k - 1] + w * (e[k] - e[k - 1])
            assert cur.stroke_at_strain_mm(t) == pytest.approx(
                s[k - 1] + w * (s[k] - s[k - 1]), rel=1e-9)
    assert math.isnan(cur.stroke_at_strain_mm(e[-1] * 1.01))


# ---------------------------------------------------------------------------------------------
# 2. model/zones.py: a graded body is its zones chained


def example_zones(name: str) -> list[Zone]:
    """The zones (lengths, names) of an example spec."""
    import tomllib

    rows = tomllib.loads((EXAMPLES / name).read_text())["target"]["zones"]
    return [Zone(float(r["length_mm"]), bend_angle_deg=float(r.get("bend_angle_deg", 0.0)),
                 name=r["name"]) for r in rows]


def graded_body(zones: list[Zone], diameters: list[tuple[float, float]]) -> LengthProfile:
    """A graded body of these zones with these (d1, d2) per zone, as design_zones lays it out
    (whole layers of one lattice), without solving for a target."""
    fwd = ForwardModel(Actuator())
    lay = zone_layout([z.length_mm for z in zones], fwd.actuator, [z.name for z in zones])
    body = dataclasses.replace(fwd.actuator, alpha_deg=lay.alpha_used_deg,
                               L_mm=float(sum(lay.lengths_mm)))
    fwd = dataclasses.replace(fwd, actuator=body)
    designs = tuple(ZoneDesign(z.name, z, n, L, d1, d2, fwd.states(d1, d2, [80.0], L)[0])
                    for z, n, L, (d1, d2) in zip(zones, lay.layers, lay.lengths_mm, diameters,
                                                 strict=True))
    return LengthProfile(80.0, lay, designs, fwd)


def composed_tip(states, lengths) -> tuple[complex, float]:
    """Tip (x + i z) and heading of arcs chained tangent to each other, in complex numbers:
    an arc turning by psi over the length lambda L has the chord lambda L sinc(psi / 2) at
    half its turn."""
    tip, heading = 0j, 0.0
    for s, L in zip(states, lengths, strict=True):
        psi = s.theta_per_mm * L
        arc = s.stretch_centre * L
        chord = arc if abs(psi) < 1e-12 else arc * math.sin(psi / 2) / (psi / 2)
        # heading from +z toward +x: the direction (sin phi, cos phi) is i exp(-i phi)
        tip += chord * 1j * cmath.exp(-1j * (heading + psi / 2))
        heading += psi
    return tip, heading


@pytest.mark.parametrize("example,diameters", [
    ("hook.toml", [(2.0, 2.0), (2.0, 1.0)]),
    ("hook.toml", [(1.4, 2.0), (2.0, 1.2)]),
    ("three-zone.toml", [(2.0, 1.4), (1.8, 1.8), (1.2, 2.0)]),
    ("three-zone.toml", [(1.0, 2.0), (2.0, 2.0), (2.0, 0.9)]),
], ids=["hook", "hook-both-ways", "three-zone", "three-zone-strong"])
def test_a_graded_body_is_its_zones_added(example, diameters):
    """Elongation: the zones' added (every zone, the last one too); bend: the zones' bends
    added; tip: the zones' arcs composed; at several pressures, for 2 and 3 zones."""
    prof = graded_body(example_zones(example), diameters)
    lengths = [z.length_mm for z in prof.zones]
    pressures = [20.0, 50.0, 80.0]
    for P, body in zip(pressures, prof.body_states(pressures), strict=True):
        zs = body.zone_states
        assert len(zs) == len(lengths)
        # each zone's own state is that zone's piece at that pressure
        for z, s in zip(prof.zones, zs, strict=True):
            alone = prof.forward.states(z.d1_mm, z.d2_mm, [P], z.length_mm)[0]
            assert s.elongation_mm == pytest.approx(alone.elongation_mm, rel=1e-12)
        el = [(s.stretch_centre - 1.0) * L for s, L in zip(zs, lengths, strict=True)]
        assert all(abs(v) > 1e-3 for v in el)  # every zone, the last too, adds something
        assert body.elongation_mm == pytest.approx(sum(el), rel=1e-9)
        assert body.elongation_mm == pytest.approx(sum(s.elongation_mm for s in zs), rel=1e-12)
        assert body.to_dict()["elongation_mm"] == pytest.approx(sum(el), rel=1e-9)
        # the centreline's length is the body's plus that elongation
        pts = body.shape.points_mm
        arc = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        assert arc == pytest.approx(sum(lengths) + sum(el), rel=2e-4)
        bends = [math.degrees(s.theta_per_mm * L) for s, L in zip(zs, lengths, strict=True)]
        assert body.bend_angle_signed_deg == pytest.approx(sum(bends), rel=1e-9, abs=1e-9)
        assert body.bend_angle_signed_deg == pytest.approx(
            sum(s.bend_angle_signed_deg for s in zs), rel=1e-9, abs=1e-9)
        assert body.to_dict()["bend_angle_deg"] == pytest.approx(abs(sum(bends)), rel=1e-9)
        tip, heading = composed_tip(zs, lengths)
        assert math.degrees(heading) == pytest.approx(sum(bends), rel=1e-9, abs=1e-9)
        assert body.tip_mm == pytest.approx((tip.real, tip.imag), rel=1e-9, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# 3. cad/exchange.py pack_plate: rows


def box_part(name: str, w: float, d: float, h: float, turn: int = 0) -> PrintPart:
    v = np.array(list(itertools.product((0.0, w), (0.0, d), (0.0, h))))
    f = np.array([[0, 1, 2]])  # the packer reads the vertices only
    rot = np.eye(3)
    if turn == 1:  # laid on its side: y and z swapped
        rot = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    return PrintPart(name, v, f, "r", rot)


def footprints(plate) -> np.ndarray:
    """(n, 2, 3): each placed part's bounding box on the plate, min and max."""
    out = []
    for item in plate.items:
        v = item.plate_vertices()
        out.append([v.min(axis=0), v.max(axis=0)])
    return np.array(out)


def assert_packed(plate, gap: float) -> None:
    boxes = footprints(plate)
    px, py, pz = FORM3.build_x_mm.value, FORM3.build_y_mm.value, FORM3.build_z_mm.value
    for (lo_a, hi_a), (lo_b, hi_b) in itertools.combinations(boxes, 2):
        sep_x = max(lo_b[0] - hi_a[0], lo_a[0] - hi_b[0])
        sep_y = max(lo_b[1] - hi_a[1], lo_a[1] - hi_b[1])
        assert max(sep_x, sep_y) >= gap - 1e-9, ("footprints overlap or touch", lo_a, hi_a,
                                                  lo_b, hi_b)
    assert np.allclose(boxes[:, 0, 2], 0.0, atol=1e-9)  # each stands on the plate
    inside = bool(np.all(boxes[:, 0, :2] >= -1e-9) and np.all(boxes[:, 1, 0] <= px + 1e-9)
                  and np.all(boxes[:, 1, 1] <= py + 1e-9) and np.all(boxes[:, 1, 2] <= pz + 1e-9))
    assert plate.fits == inside, (plate.fits, plate.message)
    assert plate.used_mm == pytest.approx(tuple(boxes[:, 1].max(axis=0)), abs=1e-9)


def test_packing_wraps_into_three_rows_without_overlap():
    parts = [box_part(f"p{i}", 30.0, 40.0, 10.0) for i in range(12)]
    plate = pack_plate(parts, gap_mm=5.0)
    rows = np.unique(np.round(footprints(plate)[:, 0, 1], 6))
    assert len(rows) == 3, rows
    assert plate.fits
    assert_packed(plate, 5.0)


@given(sizes=st.lists(st.tuples(st.floats(3.0, 70.0), st.floats(3.0, 70.0), st.floats(1.0, 60.0),
                                st.integers(0, 1)), min_size=1, max_size=30),
       gap=st.sampled_from([0.5, 2.0, 5.0]))
@settings(max_examples=80, deadline=None)
def test_any_packing_keeps_parts_apart_and_on_the_plate(sizes, gap):
    parts = [box_part(f"p{i}", w, d, h, t) for i, (w, d, h, t) in enumerate(sizes)]
    plate = pack_plate(parts, gap_mm=gap)
    assert [i.part for i in plate.items] == parts
    assert_packed(plate, gap)


# ---------------------------------------------------------------------------------------------
# 4. cad/coupon.py block_compliance_ratio: in series


@pytest.mark.parametrize("geometry", [LatticeGeometry(5.0, 15.0, 2, 1.11, 1.11),
                                      LatticeGeometry(7.5, 15.0, 2, 1.5, 1.5)],
                         ids=["R5", "R7.5"])
def test_grip_blocks_are_in_series_with_the_lattice(geometry):
    """The pulled coupon is lattice and two blocks in series: its compliance is the lattice's
    plus each block's L / (E A) (L: the block below the pin hole, half its height; A: its
    square section less the pin hole's); the ratio is the blocks' compliance over the
    lattice's, so the measured stiffness is k / (1 + ratio)."""
    c = build_coupon(geometry, tolerance_mm=0.2)
    ext = c.vertices.max(axis=0) - c.vertices.min(axis=0)
    assert ext[:2] == pytest.approx([c.block_side_mm] * 2, abs=1e-9)  # the blocks, widest
    assert c.gauge_planes_mm[0] == pytest.approx(c.block_height_mm, abs=1e-9)
    side, height = c.block_side_mm * 1e-3, c.block_height_mm * 1e-3
    area = side * side - GRIPS.pin_hole_d_mm.value * 1e-3 * side
    for E in (2e6, 10.05e6, 40e6):
        one_block = (height / 2) / (E * area)  # m/N
        for k in (1.0, 25.0, 120.0, 5e3):
            lattice = 1.0 / k
            measured = lattice + one_block + one_block
            ratio = block_compliance_ratio(c, k, E)
            assert ratio == pytest.approx((measured - lattice) / lattice, rel=1e-12)
            assert k / (1.0 + ratio) == pytest.approx(1.0 / measured, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# 5. dasper/solve.py Solution.stiffness_scale: each side its own ratio


def closed_half(d: float, g: LatticeGeometry, resin) -> float:
    """The closed form's half stiffness of a side of diameter d: half a symmetric lattice's."""
    return lattice_stiffness(d, d, g.radius_mm, g.alpha_deg, g.layers, resin) \
        .half_stiffness_N_per_m[0]


def own_ratios(fidelity: str, g: LatticeGeometry, resin) -> tuple[float, float]:
    """Per side, the fine half stiffness over the closed form's, computed side by side."""
    if fidelity == "closed-form":
        return (1.0, 1.0)
    if fidelity == "corrected":
        out = []
        for d in (g.d1_mm, g.d2_mm):
            fine = float(corrected_lattice_stiffness_N_per_m(
                d, g.radius_mm, g.alpha_deg, g.layers, resin.E_Pa, resin.poisson, q=2))
            sym = dataclasses.replace(g, d1_mm=d, d2_mm=d)
            assert estimate_stiffness(sym, resin, "corrected").half_stiffness_N_per_m[0] == \
                pytest.approx(fine, rel=1e-12)
            out.append(fine / closed_half(d, g, resin))
        return out[0], out[1]
    # the frame model's halves are the share of the axial force each side carries
    h1, h2 = lattice_frame(g, resin).checked().half_stiffness_N_per_m
    return h1 / closed_half(g.d1_mm, g, resin), h2 / closed_half(g.d2_mm, g, resin)


@pytest.mark.parametrize("fidelity", ["closed-form", "corrected", "frame"])
@pytest.mark.parametrize("d1,d2", [(1.5, 2.0), (2.0, 1.0)])
def test_each_side_is_scaled_by_its_own_ratio(fidelity, d1, d2):
    act = Actuator(d1_mm=d1, d2_mm=d2)
    pressures = (40.0, 80.0)
    sol = solve(Problem(Target("diameters", d1_mm=d1, d2_mm=d2), act, fidelity=fidelity,
                        pressures_kPa=pressures))
    want = own_ratios(fidelity, sol.lattice, sol.resin)
    assert sol.stiffness_scale == pytest.approx(want, rel=1e-9)
    assert sol.report_json()["stiffness_scale"] == pytest.approx(want, rel=1e-9)
    # the actuation solve and simulate report is the model's with those scales
    ref = model_simulate(sol.actuator, list(pressures), sol.silicone, sol.resin,
                         stiffness_scale=want, lattice_law=sol.problem.lattice_law).states
    for got, exp in zip(sol.actuation.states, ref, strict=True):
        assert got.bend_angle_signed_deg == pytest.approx(exp.bend_angle_signed_deg, rel=1e-9)
        assert got.elongation_mm == pytest.approx(exp.elongation_mm, rel=1e-9)
    if fidelity != "closed-form":
        assert want[0] != pytest.approx(want[1], rel=1e-4)  # the sides differ: a real test


@pytest.mark.parametrize("fidelity", ["corrected", "frame"])
def test_simulate_command_bends_with_each_sides_ratio(fidelity):
    res = run("simulate", "--d1", 1.5, "--d2", 2.0, "--pressure-kpa", "80", "--fidelity",
              fidelity, "--json", "--calibration", "none")  # the table's resin, as `ref`
    assert res.exit_code in (0, 1), res.output
    out = json.loads(res.stdout)
    act = Actuator(d1_mm=1.5, d2_mm=2.0)
    resin = RESINS[RESIN]
    want = own_ratios(fidelity, act.lattice, resin)
    ref = model_simulate(act, [80.0], SILICONES[SILICONE], resin, stiffness_scale=want,
                         lattice_law=out["lattice_law"]).states[0]
    assert out["states"][0]["bend_angle_deg"] == pytest.approx(ref.bend_angle_deg, rel=1e-9)


# ---------------------------------------------------------------------------------------------
# 6. dasper/calibration_use.py cad_geometry: both sides


def calibration(**changes) -> Calibration:
    base = {"source": "cal.toml", "date": "2026-01-01", "samples": "s.toml",
            "sample_names": ("a", "b"), "resin": RESIN, "resin_scale": 1.2,
            "E_nominal_Pa": 10.05e6, "diameter_offset_mm": 0.0, "resin_band": 0.1,
            "d_range_mm": (0.7, 2.0)}
    return Calibration(**{**base, **changes})


@pytest.mark.parametrize("offset", [0.15, -0.08, 0.3])
@pytest.mark.parametrize("d1,d2", [(1.5, 2.0), (2.0, 1.0), (1.2, 1.2)])
def test_the_cad_lattice_is_both_sides_less_the_offset(offset, d1, d2):
    cal = calibration(diameter_offset_mm=offset)
    g = LatticeGeometry(7.5, 15.0, 10, d1, d2)
    cad = cu.cad_geometry(g, cal, RESIN)
    assert (cad.d1_mm, cad.d2_mm) == pytest.approx((d1 - offset, d2 - offset), abs=1e-12)
    assert dataclasses.replace(cad, d1_mm=d1, d2_mm=d2) == g  # nothing else moves
    # what the printer then makes is the solved strand, on each side
    assert cu.printed_mm(cad.d1_mm, cal, RESIN) == pytest.approx(d1, abs=1e-12)
    assert cu.printed_mm(cad.d2_mm, cal, RESIN) == pytest.approx(d2, abs=1e-12)
    # a calibration of another resin, or none, draws the solved strands
    assert cu.cad_geometry(g, cal, "flexible-80a") == g
    assert cu.cad_geometry(g, None, RESIN) == g
    assert cu.cad_geometry(g, calibration(), RESIN) == g


# ---------------------------------------------------------------------------------------------
# 7. dasper design with an offset calibration: measured in the STL

OFFSET_MM = 0.2


def offset_calibration_file(folder: Path, offset: float) -> Path:
    """The paper coupons' calibration (tests/data) with a diameter offset."""
    text = CAL_EXAMPLE.read_text()
    assert text.count("diameter_offset_mm = 0.0\n") == 1
    path = folder / "offset.cal.toml"
    path.write_text(text.replace("diameter_offset_mm = 0.0\n",
                                 f"diameter_offset_mm = {offset!r}\n"))
    return path


@pytest.fixture(scope="module")
def offset_design(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("offset-design")
    cal = offset_calibration_file(tmp, OFFSET_MM)
    out = tmp / "out"
    res = run("design", "--d1", 1.5, "--d2", 2.0, "--calibration", cal, "-o", out,
              "--set", "lattice.layers=4", "--set", 'output.parts=["lattice"]', "--quiet")
    assert res.exit_code in (0, 1), res.output
    return out


@pytest.mark.slow
def test_design_draws_the_strands_less_the_calibrations_offset(offset_design):
    report = json.loads((offset_design / "report.json").read_text())
    assert (report["solved"]["d1_mm"], report["solved"]["d2_mm"]) == pytest.approx((1.5, 2.0))
    assert report["calibration"]["cad_d_mm"] == pytest.approx([1.5 - OFFSET_MM,
                                                               2.0 - OFFSET_MM])
    m1, m2 = strand_sizes_mm(offset_design / "internal_structure.stl")
    assert m1 == pytest.approx(1.5 - OFFSET_MM, abs=STRAND_TOL_MM), ("side 1 (x > 0)", m1)
    assert m2 == pytest.approx(2.0 - OFFSET_MM, abs=STRAND_TOL_MM), ("side 2 (x < 0)", m2)


# ---------------------------------------------------------------------------------------------
# 8. cad/exchange.py write_file_atomic: old or new, whole

OLD = b"old:" + bytes(range(256)) * 4096  # ~1 MB
NEW = b"new:" + bytes(reversed(range(256))) * 12288  # ~3 MB: a different length too

#: the calls that reach the file system: os's, and a file object's write and close
FAULT_POINTS = ("open", "write", "close", "replace", "rename", "renames", "link", "symlink",
                "unlink", "remove", "chmod", "fchmod", "umask", "fsync", "fdatasync",
                "ftruncate", "truncate", "sendfile", "copy_file_range", "splice", "mkdir",
                "makedirs", "rmdir", "utime")


class Faults:
    """Counts the fault points passed while armed; the `fail_at`-th raises ENOSPC (a file
    object's write writes half its bytes first: a full disk)."""

    def __init__(self) -> None:
        self.armed = False
        self.fail_at = 0
        self.passed = 0
        self.fired = ""

    def point(self, name: str) -> bool:
        if not self.armed:
            return False
        self.passed += 1
        if self.passed == self.fail_at:
            self.fired = name
            return True
        return False

    @staticmethod
    def error(name: str) -> OSError:
        return OSError(errno.ENOSPC, f"injected at {name}: {os.strerror(errno.ENOSPC)}")


class FaultyFile:
    def __init__(self, fh, faults: Faults) -> None:
        self._fh, self._faults = fh, faults

    def write(self, data) -> int:
        if self._faults.point("file.write"):
            self._fh.write(bytes(data)[: len(data) // 2])
            self._fh.flush()
            raise Faults.error("file.write")
        return self._fh.write(data)

    def close(self) -> None:
        self._fh.close()
        if self._faults.point("file.close"):
            raise Faults.error("file.close")

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __getattr__(self, name):
        return getattr(self._fh, name)

    def __iter__(self):
        return iter(self._fh)


def install_faults(monkeypatch, faults: Faults) -> None:
    def wrap(name, fn):
        def wrapped(*args, **kwargs):
            if faults.point(f"os.{name}"):
                raise Faults.error(f"os.{name}")
            return fn(*args, **kwargs)
        return wrapped

    for name in FAULT_POINTS:
        if callable(getattr(os, name, None)):
            monkeypatch.setattr(os, name, wrap(name, getattr(os, name)))
    real_open = io.open

    def opened(*args, **kwargs):
        if faults.point("open"):
            raise Faults.error("open")
        return FaultyFile(real_open(*args, **kwargs), faults)

    monkeypatch.setattr(io, "open", opened)
    monkeypatch.setattr(builtins, "open", opened)


def test_an_atomic_write_that_fails_at_any_call_leaves_the_old_file(tmp_path, monkeypatch):
    """A fault at every file-system call the write makes, one at a time: the target is then
    the old file, byte for byte (or the new one, if it failed after the rename); without a
    fault, the new one."""
    target = tmp_path / "part.stl"
    umask = os.umask(0o022)
    os.umask(umask)
    faults = Faults()
    install_faults(monkeypatch, faults)
    fired = []
    for k in itertools.count(1):
        assert k < 200, "the write never completes"
        target.write_bytes(OLD)  # disarmed: the wrappers pass every call through
        faults.passed, faults.fail_at, faults.fired = 0, k, ""
        faults.armed = True
        try:
            write_file_atomic(target, NEW)
        except OSError:
            pass
        finally:
            faults.armed = False
            os.umask(umask)  # a fault between the two umask calls leaves it at 0
        got = target.read_bytes() if target.exists() else None
        if not faults.fired:  # every call passed: done
            assert got == NEW
            break
        fired.append(faults.fired)
        assert got in (OLD, NEW), (f"after a fault at {faults.fired} (call {k}) the target is "
                                   f"{'missing' if got is None else f'{len(got)} bytes, partial'}")
    assert len(fired) >= 3, fired  # it did pass fault points: the harness sees the write


CHILD = textwrap.dedent("""
    import os, random, signal, sys, time
    sys.path.insert(0, sys.argv[1])
    from dasper.cad.exchange import write_file_atomic

    target, old, new, kills = sys.argv[2], open(sys.argv[3], "rb").read(), \\
        open(sys.argv[4], "rb").read(), int(sys.argv[5])
    rng = random.Random(20240611)
    bad = []
    for i in range(kills):
        with open(target, "wb") as fh:
            fh.write(old)
        pid = os.fork()
        if pid == 0:  # the writer: the new file and the old one in turn until killed
            try:
                while True:
                    write_file_atomic(target, new)
                    write_file_atomic(target, old)
            finally:
                os._exit(0)
        time.sleep(rng.uniform(0.0, 0.04))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        try:
            got = open(target, "rb").read()
        except FileNotFoundError:
            got = None
        if got not in (old, new):
            bad.append(i)
        for name in os.listdir(os.path.dirname(target)):
            if name.endswith(".part"):
                os.unlink(os.path.join(os.path.dirname(target), name))
    print(len(bad))
""")


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_an_atomic_write_killed_at_any_moment_leaves_a_whole_file(tmp_path):
    """Killed (SIGKILL) at random moments while it writes, again and again: the target is
    always the old file or the new one, whole, never partial or missing. The writer is a fresh
    process that forks a writer per kill (no fork of the test process and its threads)."""
    (tmp_path / "old").write_bytes(OLD)
    (tmp_path / "new").write_bytes(NEW)
    folder = tmp_path / "out"
    folder.mkdir()
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    res = subprocess.run([sys.executable, str(script), str(ROOT), str(folder / "part.stl"),
                          str(tmp_path / "old"), str(tmp_path / "new"), "60"],
                         capture_output=True, text=True, timeout=120, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "0", f"{res.stdout.strip()} of 60 kills left a partial file"


# ---------------------------------------------------------------------------------------------
# 9. dasper/calibration_use.py actuation_bands: the C1 factor


class FakeState:
    def __init__(self, E: float, C1: float, P: float) -> None:
        # distinct, non-monotone uses of E and C1: a band is only right at the right corners
        self.bend_angle_deg = P * (E / 1e7) / (C1 / 1e4) ** 2
        self.elongation_mm = P * (C1 / 1e4) - (E / 1e7)
        self.tip_mm = (math.sin(E / 1e7 + C1 / 1e4), P * (E / 1e7) * (C1 / 1e4))


def same_corners(got, want) -> None:
    """The same (E, C1) pairs, in any order."""
    assert len(got) == len(want), (got, want)
    np.testing.assert_allclose(sorted(got), sorted(want), rtol=1e-12)


def test_the_actuation_band_runs_c1_over_one_minus_plus_the_silicone_band():
    """Definition (dasper.model.calibration.corner_band): each state's band is the min and max over
    the corners resin modulus x (1 -+ resin band), C1 x (1 -+ silicone band), the calibrated
    materials the centre."""
    resin = dataclasses.replace(RESINS[RESIN], E_Pa=12.0e6)
    sil = dataclasses.replace(SILICONES[SILICONE], C1_Pa=14.0e3)
    rb, sb = 0.1, 0.07
    cal = calibration(resin_band=rb, silicone=SILICONE, C1_Pa=14.0e3, silicone_band=sb)
    pressures = [40.0, 80.0]
    calls = []

    class Result:
        def __init__(self, r, s):
            calls.append((r.E_Pa, s.C1_Pa))
            self.states = [FakeState(r.E_Pa, s.C1_Pa, P) for P in pressures]

    bands = cu.actuation_bands(Result, resin, sil, cal, RESIN, SILICONE)
    corners = [(resin.E_Pa * a, sil.C1_Pa * c) for a in (1 - rb, 1 + rb) for c in (1 - sb, 1 + sb)]
    same_corners(calls, corners)
    assert len(bands) == len(pressures)
    for P, band in zip(pressures, bands, strict=True):
        states = [FakeState(E, C1, P) for E, C1 in corners]
        for key, fn in (("bend_angle_deg", lambda s: s.bend_angle_deg),
                        ("elongation_mm", lambda s: s.elongation_mm),
                        ("tip_lateral_mm", lambda s: s.tip_mm[0]),
                        ("tip_axial_mm", lambda s: s.tip_mm[1])):
            vals = [fn(s) for s in states]
            assert band[key] == pytest.approx([min(vals), max(vals)], rel=1e-12), key
    # a calibration of another silicone moves no C1; none of the resin moves no modulus
    calls.clear()
    cu.actuation_bands(Result, resin, sil, cal, RESIN, "another-silicone")
    same_corners(calls, [(resin.E_Pa * a, sil.C1_Pa) for a in (1 - rb, 1 + rb)])
    calls.clear()
    cu.actuation_bands(Result, resin, sil, cal, "flexible-80a", SILICONE)
    same_corners(calls, [(resin.E_Pa, sil.C1_Pa * c) for c in (1 - sb, 1 + sb)])


def test_simulate_command_band_is_the_model_at_the_c1_corners(tmp_path):
    """End to end: `dasper simulate --calibration` with a silicone fit; its band of each state
    is the model's at C1 x (1 -+ band) and the calibrated modulus x (1 -+ its band)."""
    C1_kPa, sb = 13.5, 0.08
    cal_path = tmp_path / "sil.cal.toml"
    cal_path.write_text(CAL_EXAMPLE.read_text() + textwrap.dedent(f"""
        [silicone]
        silicone = "{SILICONE}"
        C1_nominal_kPa = {SILICONES[SILICONE].C1_Pa / 1e3!r}
        C1_kPa = {C1_kPa!r}
        r_squared = 0.99
        band = {sb!r}
        """))
    res = run("simulate", "--d1", 1.0, "--d2", 2.0, "--pressure-kpa", "40,80", "--json",
              "--calibration", cal_path)
    assert res.exit_code in (0, 1), res.output
    out = json.loads(res.stdout)
    cal = cu.load(str(cal_path))
    resin, sil = cu.calibrate_materials(cal, RESIN, RESINS[RESIN], SILICONE, SILICONES[SILICONE])
    assert sil.C1_Pa == pytest.approx(C1_kPa * 1e3)
    act = Actuator(d1_mm=1.0, d2_mm=2.0)
    rb = cal.resin_band
    corners = [model_simulate(act, [40.0, 80.0], dataclasses.replace(sil, C1_Pa=sil.C1_Pa * c),
                              dataclasses.replace(resin, E_Pa=resin.E_Pa * a)).states
               for a in (1 - rb, 1 + rb) for c in (1 - sb, 1 + sb)]
    assert len(out["states_band"]) == 2
    for j, band in enumerate(out["states_band"]):
        for key in ("bend_angle_deg", "elongation_mm"):
            vals = [getattr(states[j], key) for states in corners]
            assert band[key] == pytest.approx([min(vals), max(vals)], rel=1e-9), key
