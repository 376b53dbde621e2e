"""The casting mold (molds/): parts, assembly, cavity, lattice fit, silicone volume, refusals."""

import dataclasses
import math

import manifold3d
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from cad.lattice import build_lattice
from model.constants import FORM3, MIN_SILICONE_COVER_MM, MOLD, SILICONES
from model.geometry import Actuator
from molds.mold import (
    PRINTED,
    analytic_casting_volume_mm3,
    build_mold,
    check_mold,
    cylinder,
    measure_cavity,
    mold_layout,
    plate_layout,
    seat_gaps_mm,
    stl_round_trip,
    write_mold,
)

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
    for key, gap in seat_gaps_mm(mold).items():
        assert gap == pytest.approx(MOLD.seat_clearance_mm.value, abs=2 * TOL), key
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


@settings(max_examples=4, deadline=None)
@given(ri=st.floats(3.5, 4.7), ro=st.floats(10.0, 12.0), cap=st.floats(1.5, 6.0))
def test_mold_checks_hold_over_the_design_space(ri, ro, cap):
    p = build_mold(Actuator(ri_mm=ri, ro_mm=ro, cap_mm=cap), 0.2)
    failed = [c.name for c in check_mold(p) if not c.passed]
    assert not failed


def test_write_mold_writes_parts_plate_and_picture(mold_a, tmp_path):
    out = tmp_path / "mold"
    info = write_mold(mold_a, out)
    assert info["plate_fits"]
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["center_pin.stl", "mold_half_1.stl", "mold_half_2.stl",
                            "plate_grey-resin.3mf", "mold_section.png", "mold.json"])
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


def test_a_mold_too_long_for_the_plate_says_so(tmp_path):
    p = build_mold(Actuator(L_mm=130.0), 0.2)
    plate = plate_layout(p)
    assert not plate.fits and "do not fit" in plate.message
    info = write_mold(p, tmp_path / "long")
    assert not info["plate_fits"] and not list((tmp_path / "long").glob("*.3mf"))
