"""The casting mold (molds/): parts, assembly, cavity, lattice fit, silicone volume, refusals."""

import dataclasses
import math

import manifold3d
import numpy as np
import pytest
import trimesh
from hypothesis import example, given, settings
from hypothesis import strategies as st

from dasper.cad.lattice import build_lattice
from dasper.model.constants import (
    DEFAULT_TOLERANCE_MM,
    FORM3,
    MIN_SILICONE_COVER_MM,
    MOLD,
    SILICONES,
)
from dasper.model.geometry import Actuator
from dasper.molds.checks import MOLD_CHECKS, check_mold
from dasper.molds.files import write_mold
from dasper.molds.layout import mold_layout
from dasper.molds.measure import (
    analytic_casting_volume_mm3,
    measure_cavity,
    pin_socket_gap_mm,
    seat_gaps_mm,
    stl_round_trip,
)
from dasper.molds.mold import PRINTED, build_mold
from dasper.molds.plates import plate_layout
from dasper.molds.primitives import cylinder

TOL = 0.1  # coarse tessellation keeps the suite fast; every check scales with it
DESIGNS = {"A": (1.5, 2.0), "B": (1.0, 2.0)}  # the paper's DAS-PER A and B


@pytest.fixture(scope="module", params=sorted(DESIGNS))
def mold(request):
    d1, d2 = DESIGNS[request.param]
    return build_mold(Actuator(d1_mm=d1, d2_mm=d2), TOL)


@pytest.fixture(scope="module")
def mold_a():
    return build_mold(Actuator(), TOL)


def test_every_printed_part_is_one_watertight_body_in_the_build_volume(mold):
    lim = sorted((FORM3.build_x_mm.value, FORM3.build_y_mm.value, FORM3.build_z_mm.value))
    for name in PRINTED:
        mesh = stl_round_trip(mold.parts[name])
        assert mesh.is_watertight and mesh.is_volume, name
        assert mesh.body_count == 1, name
        assert np.all(np.sort(mesh.extents) <= lim), name


def test_assembled_parts_do_not_intersect(mold):
    named = [*mold.parts.items(), ("lattice", mold.lattice)]
    for i, (na, a) in enumerate(named):
        for nb, b in named[i + 1:]:
            assert (a ^ b).volume() < 1e-9 * a.volume(), (na, nb)


def test_overlap_check_catches_a_pin_too_fat_for_its_socket(mold_a):
    lay = mold_a.layout
    fat = cylinder(lay.socket_r + 0.2, -lay.socket_depth, lay.pin_top, 64)
    bad = dataclasses.replace(mold_a, parts={**mold_a.parts, "center_pin": fat})
    failed = {c.name for c in check_mold(bad) if not c.passed}
    assert "mold_half_1 and center_pin do not overlap" in failed


def test_cavity_on_sections_has_the_spec_radii_and_lengths(mold):
    a = mold.actuator
    cav = measure_cavity(mold)
    assert cav["ro_mm"] == pytest.approx(a.ro_mm, abs=TOL)
    assert cav["ri_mm"] == pytest.approx(a.ri_mm, abs=TOL)
    assert cav["ro_spread_mm"] < 1e-6 and cav["ri_spread_mm"] < 1e-6  # straight, no draft
    assert cav["floor_z_mm"] == pytest.approx(0.0, abs=TOL)
    assert cav["L_mm"] == pytest.approx(a.L_mm, abs=TOL)
    assert cav["cap_mm"] == pytest.approx(a.cap_mm, abs=TOL)


@pytest.mark.slow
def test_cavity_radius_error_shrinks_with_the_tolerance():
    a = Actuator()
    lat = build_lattice(a.lattice, 0.1, actuator=a)
    errs = []
    for tol in (0.1, 0.025):
        p = build_mold(a, tol, lattice=lat) if tol == 0.1 else build_mold(a, tol)
        errs.append(abs(measure_cavity(p, samples=2)["ro_mm"] - a.ro_mm))
    assert errs[1] < 0.5 * errs[0]


def test_lattice_has_cover_on_both_sides_and_sits_in_its_seats(mold):
    cover = MIN_SILICONE_COVER_MM.value
    assert mold.lattice.min_gap(mold.pin_envelope, 5.0) >= cover
    lay = mold.layout
    w = lay.half_width
    wall = (mold.parts["mold_half_1"] + mold.parts["mold_half_2"]) ^ manifold3d.Manifold.cube(
        (2 * w, 2 * w, lay.L)).translate((-w, -w, 0.0))
    assert mold.lattice.min_gap(wall, 5.0) >= cover
    c = MOLD.seat_clearance_mm.value
    for key, gap in seat_gaps_mm(mold).items():
        # same-sided polygons: off the clearance by at most c x tolerance / r
        # (dasper.molds.checks._fit_bound_mm)
        assert gap == pytest.approx(c, abs=c * TOL / lay.seat_in + 1e-6), key
    # the collars rest on the floor of their seat and clear the roof seat by the clearance
    zmin, zmax = mold.lattice.bounding_box()[2], mold.lattice.bounding_box()[5]
    assert zmin == pytest.approx(-lay.floor_seat_depth, abs=1e-9)
    assert lay.L + lay.roof_seat_depth - zmax == pytest.approx(MOLD.seat_clearance_mm.value)


def test_silicone_volume_matches_the_closed_form(mold):
    v_ana = analytic_casting_volume_mm3(mold)
    bound = mold.casting.surface_area() * TOL
    assert abs(mold.silicone_volume_mm3 - v_ana) <= bound
    assert abs(mold.silicone_volume_mm3 - v_ana) < 0.01 * v_ana
    a = mold.actuator
    # the body alone: pi ro^2 L - tube - the lattice less the collar halves in the seats
    lay = mold.layout
    body = math.pi * a.ro_mm**2 * a.L_mm - math.pi * a.ri_mm**2 * (a.L_mm - a.cap_mm)
    seated = math.pi * (lay.ring_out**2 - lay.ring_in**2) * lay.ring_h  # two half collars
    lattice_in_body = mold.lattice_volume_mm3 - seated
    assert mold.body_volume_mm3 == pytest.approx(body - lattice_in_body, rel=0.01)
    assert mold.silicone_volume_mm3 == pytest.approx(
        mold.body_volume_mm3 + mold.sprue_volume_mm3, rel=0.02)


def test_mix_masses_are_one_to_one_with_the_margin(mold):
    rho = SILICONES[mold.silicone].density_kg_per_m3 / 1000.0
    total = mold.silicone_volume_mm3 / 1000.0 * rho * (1.0 + MOLD.pour_margin.value)
    assert mold.mix_mass_g == pytest.approx(total)
    assert mold.part_a_g == pytest.approx(mold.part_b_g)
    assert mold.part_a_g + mold.part_b_g == pytest.approx(total)


def test_all_checks_pass_for_the_paper_designs(mold):
    failed = [c for c in check_mold(mold) if not c.passed]
    assert not failed, failed


def test_a_thin_outer_wall_fails_the_worst_case_cover_check():
    # ro 9.5: nominal cover 0.6 mm passes, but the seat and parting offsets eat it
    p = build_mold(Actuator(ro_mm=9.5), TOL)
    failed = {c.name for c in check_mold(p) if not c.passed}
    assert "worst-case cover outside (lattice seat + parting step)" in failed
    assert "worst-case cover inside (pin tilt + lattice seat)" not in failed


def test_concentricity_follows_the_pin_fit(mold_a):
    e = mold_a.concentricity_mm
    c, b = MOLD.pin_clearance_mm.value, MOLD.pin_socket_depth_mm.value
    h = mold_a.actuator.L_mm - mold_a.actuator.cap_mm
    assert e["pin_at_tip"] - e["pin_at_floor"] == pytest.approx(2 * c * h / b)
    assert e["pin_at_tip"] < mold_a.cover_mm["inner"] - MIN_SILICONE_COVER_MM.value


@pytest.mark.parametrize(
    ("kwargs", "param"),
    [
        ({"ri_mm": 10.5}, "ro_mm"),  # ri >= ro
        ({"ri_mm": 6.0}, "Ris_mm"),  # the lattice hits the tube (refused by the lattice)
        ({"cap_mm": 0.5}, "cap_mm"),  # thinner than the minimum wall
        ({"cap_mm": 49.5}, "cap_mm"),  # no cavity left
    ],
)
def test_bad_actuator_geometry_is_refused_naming_the_parameter(kwargs, param):
    with pytest.raises(ValueError, match=param):
        build_mold(Actuator(**kwargs), TOL)


@pytest.mark.parametrize(
    ("collar", "param"),
    [((4.8, 8.9, 2.8), "ri_mm"), ((6.1, 9.8, 2.8), "ro_mm")],
)
def test_mold_refuses_a_collar_without_cover(collar, param):
    with pytest.raises(ValueError, match=rf"^{param}"):
        mold_layout(Actuator(), collar)


def test_thin_tube_is_refused_for_its_pin():
    with pytest.raises(ValueError, match=r"^ri_mm"):
        mold_layout(Actuator(ri_mm=1.5, Ris_mm=4.0, ro_mm=7.0, tis_mm=1.0), (2.6, 5.4, 2.8))


@pytest.mark.slow
@settings(max_examples=4, deadline=None)
@given(ri=st.floats(3.5, 4.7), ro=st.floats(10.0, 12.0), cap=st.floats(1.5, 6.0))
def test_mold_checks_hold_over_the_design_space(ri, ro, cap):
    p = build_mold(Actuator(ri_mm=ri, ro_mm=ro, cap_mm=cap), 0.2)
    failed = [c.name for c in check_mold(p) if not c.passed]
    assert not failed


WORST_CASE = ("worst-case cover inside (pin tilt + lattice seat)",
              "worst-case cover outside (lattice seat + parting step)")


@pytest.mark.slow
@settings(max_examples=4, deadline=None)
@given(d1=st.floats(0.6, 2.0), d2=st.floats(0.6, 2.0), R=st.floats(6.5, 8.5),
       alpha=st.floats(12.0, 30.0), L=st.floats(30.0, 80.0))
# 14-sided collars at tol 0.1: an end joint poked 0.008 mm through the outer face's edge
# midpoint, and "collar seat gap roof_outer" read 0.140 mm against 0.15 +- 0.0024
@example(d1=1.0, d2=1.0, R=7.0, alpha=12.0, L=30.0)
def test_no_check_fails_on_an_accepted_design(d1, d2, R, alpha, L):
    """Issue 11: a design the lattice and the mold accept fails no check, except the
    worst-case cover, which fails exactly when its stack-up (recomputed here from the layout)
    leaves less than the minimum cover. The wider sweep: benchmarks/sweep_checks.py."""
    from dasper.cad.checks import check_mesh

    try:
        act = Actuator(d1_mm=d1, d2_mm=d2, Ris_mm=R, alpha_deg=alpha, L_mm=L)
        lat = build_lattice(act.lattice, 0.1, actuator=act)
        p = build_mold(act, 0.1, lattice=lat)
    except ValueError:
        return  # refused, naming its parameter: not a design to check
    failed = {c.name for c in [*check_mesh(lat.to_trimesh()), *check_mold(p)] if not c.passed}
    lay, e = p.layout, p.concentricity_mm
    worst = {WORST_CASE[0]: lay.ring_in - lay.ri - e["pin_at_tip"] - e["lattice"],
             WORST_CASE[1]: lay.ro - lay.ring_out - e["lattice"] - e["parting_step"]}
    expected = {n for n, v in worst.items() if v < MIN_SILICONE_COVER_MM.value}
    assert failed == expected


@pytest.mark.slow
@pytest.mark.parametrize("d", [0.8, 1.0])
def test_symmetric_thin_designs_pass_at_the_default_tolerance(d):
    # issue 11: at d 0.8-1.4 mm the assembled void took in a key's sealed 2 mm3 clearance gap
    # and "casting vs assembly" failed (2 mm3 in 12 456 against 1e-6 relative)
    p = build_mold(Actuator(d1_mm=d, d2_mm=d), DEFAULT_TOLERANCE_MM)
    rows = {c.name: c for c in check_mold(p)}
    vol = rows["silicone volume: casting vs assembly"]
    assert vol.passed and abs(vol.value - vol.limit) <= 1e-9 * vol.limit
    assert all(c.passed for c in rows.values()), [c for c in rows.values() if not c.passed]



def test_vents_leave_no_knife_edge_of_mold_against_the_roof_seat():
    # d_max 1.808 mm: the vents (axes at 9.0 mm, radius 0.9 mm) crossed the roof seat groove's
    # outer wall (8.92 mm) at 87.5 deg, ~81 deg on the polygons; the wedge of mold between
    # them read 0.071 mm in `dasper design`'s wall-thickness check (limit 0.4 mm), and 0.03 mm
    # on half 2 with ten times the rays. The vents now meet the groove at an obtuse angle.
    from dasper.cad.checks import check_mesh
    from dasper.cad.exchange import as_trimesh
    from dasper.model.constants import print_resin_key
    from dasper.molds.plates import print_parts

    p = build_mold(Actuator(d1_mm=0.7335, d2_mm=1.808), DEFAULT_TOLERANCE_MM)
    for part in print_parts(p)[:2]:  # the halves, as posed on the plate
        mesh = as_trimesh(part.posed(), part.faces)
        for samples in (4000, 40000):  # as `dasper design` checks it, and ten times denser
            row, = check_mesh(mesh, material=print_resin_key(part.resin),
                              samples=samples, only=["wall thickness"])
            assert row.value >= FORM3.supported_wall_mm.value, (part.name, samples, row.detail)

def test_every_mold_row_has_value_limit_unit_and_source(mold_a):
    from dasper.cad.checks import CheckResult

    rows = check_mold(mold_a)
    assert len(MOLD_CHECKS) >= 8
    for r in rows:
        assert isinstance(r, CheckResult) and r.unit and r.source and r.limit is not None
    fits = [r for r in rows if "build volume" in r.name]
    assert len(fits) == len(PRINTED) and all(r.axis in ("x", "y", "z") for r in fits)


def test_the_round_trip_rows_run_apart_join_in_their_place(mold_a):
    # `dasper design` runs the STL round trip in its checks' child (dasper/design_checks.py)
    from dasper.cad import kernel
    from dasper.molds.checks import round_trip_rows, with_round_trip

    apart = {n: round_trip_rows(n, *kernel.arrays(mold_a.parts[n])) for n in PRINTED}
    without = check_mold(mold_a, round_trip=False)
    assert not any("round trip" in r.name for r in without)
    assert with_round_trip(without, apart) == check_mold(mold_a)


def test_bounded_gap_searches_find_the_same_gaps(mold_a):
    rows = {c.name: c for c in check_mold(mold_a)}
    w = mold_a.layout.half_width
    wall = (mold_a.parts["mold_half_1"] + mold_a.parts["mold_half_2"]) ^ manifold3d.Manifold.cube(
        (2 * w, 2 * w, mold_a.layout.L)).translate((-w, -w, 0.0))
    assert rows["silicone cover lattice to air cavity"].value == mold_a.lattice.min_gap(
        mold_a.pin_envelope, 10.0)
    assert rows["silicone cover lattice to outer surface"].value == mold_a.lattice.min_gap(
        wall, 10.0)


def _failed(parts) -> set[str]:
    return {c.name for c in check_mold(parts) if not c.passed}


def test_pin_socket_gap_is_its_stated_clearance_and_a_tight_pin_fails(mold_a):
    lay = mold_a.layout
    c = MOLD.pin_clearance_mm.value
    assert pin_socket_gap_mm(mold_a) == pytest.approx(c, abs=c * TOL / lay.ri + 1e-6)
    n = 4 * math.ceil(64 / 4)
    tight = cylinder(lay.socket_r - 0.01, -lay.socket_depth, lay.pin_top, n)
    bad = dataclasses.replace(mold_a, parts={**mold_a.parts, "center_pin": tight})
    assert "pin to socket gap" in _failed(bad)


def test_cover_checks_trip_on_a_pin_envelope_that_reaches_the_lattice(mold_a):
    lay = mold_a.layout
    fat = cylinder(lay.ring_in - 0.3, -lay.socket_depth, lay.pin_top, 64)
    assert "silicone cover lattice to air cavity" in _failed(
        dataclasses.replace(mold_a, pin_envelope=fat))


def test_volume_and_seat_checks_trip_on_a_wrong_casting_or_clearance(mold_a):
    # 1e-3 mm3 in 11 138: 1e-7 relative, far above the boolean round-off (~1e-16)
    more = dataclasses.replace(mold_a, silicone_volume_mm3=mold_a.silicone_volume_mm3 + 1e-3)
    assert "silicone volume: casting vs assembly" in _failed(more)
    stated = dataclasses.replace(mold_a, clearances_mm={
        **mold_a.clearances_mm, "collar_in_seat_radial": MOLD.seat_clearance_mm.value + 0.3})
    assert {f"collar seat gap {k}" for k in ("floor_inner", "roof_outer")} <= _failed(stated)


def test_cavity_check_trips_on_a_layout_that_differs_from_the_mold(mold_a):
    # the layout says the body is 0.5 mm longer than the mold the parts form
    wrong = dataclasses.replace(mold_a, layout=dataclasses.replace(
        mold_a.layout, L=mold_a.layout.L + 0.5))
    assert "cavity L_mm measured on sections" in _failed(wrong)


def test_key_socket_breaking_into_the_cavity_fails(mold_a):
    lay = mold_a.layout
    # a channel of silicone from the body out to the middle key socket on +y
    leak = manifold3d.Manifold.cube((0.5, lay.key_y - lay.ro + 1.0, 1.0)).translate(
        (-0.6, lay.ro - 0.5, lay.key_z[1] - 0.5))
    bad = dataclasses.replace(mold_a, casting=mold_a.casting + leak)
    assert "key sockets sealed from the cavity" in _failed(bad)


def test_a_part_too_large_for_the_printer_fails_naming_its_axis(mold_a):
    big = manifold3d.Manifold.cube((150.0, 150.0, 190.0))
    rows = {c.name: c for c in check_mold(dataclasses.replace(
        mold_a, parts={**mold_a.parts, "center_pin": big}))}
    r = rows["center_pin: fits the Formlabs Form 3 build volume"]
    assert r.status == "fail" and r.axis in ("x", "y", "z") and r.value > r.limit


def test_write_mold_writes_parts_plate_and_picture(mold_a, tmp_path):
    out = tmp_path / "mold"
    info = write_mold(mold_a, out)
    assert info["plate_fits"]
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["center_pin.stl", "mold_half_1.stl", "mold_half_2.stl",
                            "plate_grey-resin.3mf", "mold_section.png", "mold.json",
                            ".dasper-manifest.json"])  # what --force may replace
    assert [p.name for p in tmp_path.iterdir()] == ["mold"]  # no temporary folder left
    for name in PRINTED:
        mesh = trimesh.load(out / f"{name}.stl", process=False)
        mesh.merge_vertices()
        assert mesh.is_watertight and mesh.body_count == 1
    scene = trimesh.load(out / "plate_grey-resin.3mf")
    assert sorted(scene.geometry) == sorted(PRINTED)
    lo, hi = scene.bounds
    assert lo[2] >= -1e-9 and hi[0] <= FORM3.build_x_mm.value and hi[1] <= FORM3.build_y_mm.value
    boxes = [g.bounds for g in scene.dump()]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            assert np.any(a[1] <= b[0]) or np.any(b[1] <= a[0])  # footprints apart
    assert (out / "mold_section.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_a_mold_too_long_for_the_plate_says_so(tmp_path):
    p = build_mold(Actuator(L_mm=130.0), 0.2)
    plate = plate_layout(p)
    assert not plate.fits and "do not fit" in plate.message
    info = write_mold(p, tmp_path / "long")
    assert not info["plate_fits"] and not list((tmp_path / "long").glob("*.3mf"))
