"""The frame finite-element model: element exactness, agreement with the closed form on one
segment, chord convergence, and the whole lattice's invariants and reliability flags."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper.model.constants import RESINS
from dasper.model.frame import (
    DEFAULT_ELEMENTS_PER_SEGMENT,
    FrameSolveError,
    element_stiffness_global,
    lattice_frame,
    lattice_mesh,
    richardson_stiffness,
    segment_frame,
)
from dasper.model.geometry import LatticeGeometry
from dasper.model.stiffness import (
    lattice_stiffness,
    lattice_stiffness_N_per_m,
    segment_compliance_m_per_N,
    shear_coefficient,
)

RESIN = RESINS["flexible-resin"]
E, NU = RESIN.E_Pa, RESIN.poisson


def lat(d1_mm, d2_mm, radius_mm, alpha_deg, layers):
    """The lattice in the closed form's argument order (d1, d2, R, alpha, n)."""
    return LatticeGeometry(radius_mm, alpha_deg, layers, d1_mm, d2_mm)


# ---------------------------------------------------------------------------------- elements


def _random_element(rng):
    x1 = rng.normal(size=(1, 3)) * 1e-3
    x2 = x1 + rng.normal(size=(1, 3)) * 2e-3
    return x1, x2


def test_element_matrix_symmetric_with_six_rigid_modes():
    rng = np.random.default_rng(7)
    for _ in range(5):
        x1, x2 = _random_element(rng)
        k = element_stiffness_global(x1, x2, np.array([1e-3]), E, NU)[0]
        np.testing.assert_allclose(k, k.T, rtol=0, atol=1e-12 * np.abs(k).max())
        # a rigid translation and a rigid rotation about x1 must cost no energy
        t = rng.normal(size=3)
        w = rng.normal(size=3)
        u = np.concatenate([t, w, t + np.cross(w, (x2 - x1)[0]), w])
        assert np.abs(k @ u).max() < 1e-9 * np.abs(k).max() * np.abs(u).max()
        eig = np.linalg.eigvalsh(k / np.abs(k).max())
        assert np.sum(eig < 1e-9) == 6 and np.all(eig > -1e-9)


def test_cantilever_tip_deflection_is_exact_timoshenko():
    # one straight element, clamped at node 1, transverse tip load: PL^3/3EI + PL/(kappa G A),
    # exact for the Przemieniecki element whatever the direction of the beam
    d, L = 1e-3, 5e-3
    A, I = math.pi * d**2 / 4, math.pi * d**4 / 64
    G = E / (2 * (1 + NU))
    direction = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    load_dir = np.cross(direction, [0.0, 0.0, 1.0])
    load_dir /= np.linalg.norm(load_dir)
    k = element_stiffness_global(np.zeros((1, 3)), (L * direction)[None], np.array([d]), E, NU)[0]
    u = np.linalg.solve(k[6:, 6:], np.concatenate([load_dir, np.zeros(3)]))
    expected = L**3 / (3 * E * I) + L / (float(shear_coefficient(NU)) * G * A)
    assert u[:3] @ load_dir == pytest.approx(expected, rel=1e-10)
    # and the axial one: PL / EA
    u = np.linalg.solve(k[6:, 6:], np.concatenate([direction, np.zeros(3)]))
    assert u[:3] @ direction == pytest.approx(L / (E * A), rel=1e-10)


# ------------------------------------------------------------------- one segment vs closed form


GRID = [(a, R, d) for a in (5, 15, 25, 35, 45) for R in (3, 6.5, 10) for d in (0.5, 1.5, 2.5)]


@pytest.mark.parametrize("terms", ["full", "bending-torsion"])
def test_segment_matches_closed_form_within_1pct_on_grid(terms):
    err = [
        segment_frame(d, R, a, E, NU, terms=terms).checked().compliance_m_per_N
        / float(segment_compliance_m_per_N(d, R, a, E, NU, terms))
        - 1
        for a, R, d in GRID
    ]
    assert max(abs(e) for e in err) < 0.01
    # the chord error: at the default N it is the measured -0.70/N^2 or less, never a sign flip
    assert all(-0.75 / DEFAULT_ELEMENTS_PER_SEGMENT**2 < e < 0 for e in err)


@settings(max_examples=30, deadline=None)
@given(
    alpha=st.floats(5, 45),
    R=st.floats(3, 10),
    d=st.floats(0.5, 2.5),
    nu=st.floats(0.0, 0.49),
)
def test_segment_matches_closed_form_within_1pct_anywhere(alpha, R, d, nu):
    frame = segment_frame(d, R, alpha, E, nu).checked().compliance_m_per_N
    closed = float(segment_compliance_m_per_N(d, R, alpha, E, nu))
    assert frame == pytest.approx(closed, rel=0.01)


@pytest.mark.parametrize("alpha,R,d", [(5, 10, 0.5), (45, 3, 2.5), (15, 5, 1.11)])
def test_segment_converges_at_second_order_to_the_closed_form(alpha, R, d):
    closed = float(segment_compliance_m_per_N(d, R, alpha, E, NU))
    err = np.array(
        [segment_frame(d, R, alpha, E, NU, n).compliance_m_per_N / closed - 1
         for n in (8, 16, 32, 64)]
    )
    assert np.all(np.diff(np.abs(err)) < 0)
    rates = np.log2(err[:-1] / err[1:])
    np.testing.assert_allclose(rates, 2.0, atol=0.05)
    # Richardson on the pair (32, 64) leaves an error far below the raw one
    k32, k64 = (1 / ((1 + e) * closed) for e in err[2:])
    assert abs(richardson_stiffness(k32, k64) * closed - 1) < 1e-2 * abs(err[-1])


def test_segment_result_reports_diagnostics():
    res = segment_frame(1.11, 5, 15, E, NU)
    assert res.converged and res.residual < 1e-10 and 1 < res.condition_estimate < 1e9
    assert res.stiffness_N_per_m == pytest.approx(1 / res.compliance_m_per_N)
    assert res.elements == DEFAULT_ELEMENTS_PER_SEGMENT


# --------------------------------------------------------------------------- the whole lattice


def test_mesh_joints_are_shared_and_segments_split_by_side():
    n = 4
    mesh = lattice_mesh(1.0, 2.0, 5, 15, n, 4)
    # every interior joint joins four segment ends, every end joint two
    counts = np.bincount(mesh.elements.ravel(), minlength=len(mesh.nodes))
    assert np.all(counts[mesh.joints[1:-1]] == 4)
    assert np.all(counts[mesh.joints[[0, -1]]] == 2)
    # four segments per gap, two on each side, diameters by side
    for k in range(n):
        sides = mesh.segment_side[mesh.segment_gap == k]
        assert sorted(sides) == [1, 1, 2, 2]
    mid = mesh.nodes[mesh.elements].mean(axis=1)
    d_side = np.where(mid[:, 0] > 0, 1e-3, 2e-3)
    np.testing.assert_allclose(mesh.diameter_m, d_side)
    # joints lie on the helices: radius R, layer heights k h
    h = 0.5 * math.pi * 5e-3 * math.tan(math.radians(15))
    jxyz = mesh.nodes[mesh.joints]
    np.testing.assert_allclose(np.hypot(jxyz[..., 0], jxyz[..., 1]), 5e-3)
    np.testing.assert_allclose(jxyz[..., 2], np.arange(n + 1)[:, None] * h * np.ones(2))


def test_symmetric_lattice_positive_and_compliance_linear_in_n():
    c_seg = float(segment_compliance_m_per_N(1.11, 5, 15, E, NU))
    comp = {
        n: 1 / lattice_frame(lat(1.11, 1.11, 5, 15, n)).checked().stiffness_N_per_m
        for n in (5, 10, 20)
    }
    assert all(c > 0 for c in comp.values())
    # each added layer adds the closed-form compliance of four segments in parallel: the
    # closed form's interior-joint boundary conditions are what the lattice does far from ends
    slope = (comp[20] - comp[10]) / 10
    assert slope == pytest.approx(c_seg / 4, rel=0.01)
    assert (comp[10] - comp[5]) / 5 == pytest.approx(slope, rel=2e-3)
    # the clamped ends make the frame stiffer than the closed form, by a fixed end correction
    for n, c in comp.items():
        assert c < n * c_seg / 4


def test_interior_joints_do_what_the_closed_form_assumes():
    # far from the ends a joint does not rotate and each gap stretches by c_seg / 4 per newton;
    # the end disturbance decays layer by layer
    n = 12
    res = lattice_frame(lat(1.11, 1.11, 5, 15, n))
    rot = np.linalg.norm(res.joint_rotation_rad_per_N, axis=2).max(axis=1)
    assert rot[n // 2] < 1e-3 * rot[1]
    assert np.all(np.diff(rot[1 : n // 2 + 1]) < 0)
    stretch = np.diff(res.joint_translation_mm_per_N[:, 0, 2]) * 1e-3  # m/N per gap
    c_seg = float(segment_compliance_m_per_N(1.11, 5, 15, E, NU))
    assert stretch[n // 2] == pytest.approx(c_seg / 4, rel=0.004)
    # under tension the lattice contracts radially, uniformly in the interior, not at the ends
    xyz = res.joint_translation_mm_per_N
    phi = np.arange(n + 1) * math.pi / 2
    radial = xyz[:, 0, 0] * np.cos(phi) + xyz[:, 0, 1] * np.sin(phi)
    assert np.all(radial[1:-1] < 0) and radial[0] == radial[-1] == 0
    assert np.ptp(radial[5:8]) < 0.01 * np.abs(radial[5:8]).max()


def test_mirror_d1_d2_gives_same_whole_and_swapped_halves():
    a = lattice_frame(lat(1.0, 2.0, 7.5, 15, 5))
    b = lattice_frame(lat(2.0, 1.0, 7.5, 15, 5))
    assert a.stiffness_N_per_m == pytest.approx(b.stiffness_N_per_m, rel=1e-9)
    assert a.half_stiffness_N_per_m == pytest.approx(b.half_stiffness_N_per_m[::-1], rel=1e-6)
    assert a.load_eccentricity_mm == pytest.approx(-b.load_eccentricity_mm, rel=1e-6)
    # the stiffer side 2 pulls the resultant toward x < 0
    assert a.load_eccentricity_mm < 0
    assert sum(a.half_stiffness_N_per_m) == pytest.approx(a.stiffness_N_per_m, rel=1e-9)


def test_halves_track_the_closed_form_halves():
    geo = (1.5, 2.0, 7.5, 15, 16)
    frame = lattice_frame(lat(*geo))
    closed = lattice_stiffness(*geo)
    for f, c in zip(frame.half_stiffness_N_per_m, closed.half_stiffness_N_per_m, strict=True):
        assert f == pytest.approx(c, rel=0.03)
    assert frame.stiffness_N_per_m == pytest.approx(closed.stiffness_N_per_m, rel=0.03)


def test_symmetric_lattice_has_no_eccentricity_and_even_split():
    res = lattice_frame(lat(1.11, 1.11, 5, 15, 5))
    assert abs(res.load_eccentricity_mm) < 1e-9
    assert res.half_split_range == pytest.approx((0.5, 0.5), abs=1e-9)


def test_guided_plate_differs_only_when_the_lattice_can_shear():
    # symmetric: the two-fold symmetry about z forbids lateral plate motion, plates agree
    sym = [lattice_frame(lat(1.11, 1.11, 5, 15, 3), plate=p).stiffness_N_per_m
           for p in ("clamped", "guided")]
    assert sym[0] == pytest.approx(sym[1], rel=1e-9)
    # asymmetric with an odd layer count: the plate wants to slide, the guided one is softer
    asym = [lattice_frame(lat(1.0, 2.0, 5, 15, 3), plate=p).stiffness_N_per_m
            for p in ("clamped", "guided")]
    assert asym[1] < asym[0] * (1 - 1e-4)


def test_stiffness_scales_nearly_as_d4():
    k = [lattice_frame(lat(d, d, 5, 15, 5)).checked().stiffness_N_per_m for d in (0.8, 1.6)]
    exponent = math.log(k[1] / k[0]) / math.log(2)
    closed = np.log(lattice_stiffness_N_per_m(np.array([1.6, 0.8]), 5, 15, 5))
    assert 3.6 < exponent < 4.0
    assert exponent == pytest.approx((closed[0] - closed[1]) / math.log(2), abs=0.02)
    bt = [lattice_frame(lat(d, d, 5, 15, 5), terms="bending-torsion").checked()
          .stiffness_N_per_m for d in (0.8, 1.6)]
    assert math.log(bt[1] / bt[0]) / math.log(2) == pytest.approx(4.0, abs=1e-3)


def test_lattice_converges_with_elements():
    k = [lattice_frame(lat(1.11, 1.11, 5, 15, 5), elements_per_segment=n).stiffness_N_per_m
         for n in (8, 16, 32)]
    assert k[0] > k[1] > k[2]  # chords are stiffer than the helix they replace
    assert (k[0] - k[1]) / (k[1] - k[2]) == pytest.approx(4.0, rel=0.05)


# ------------------------------------------------------------------- reliability and input


def test_thin_strands_are_flagged_not_returned():
    res = lattice_frame(lat(1e-3, 1e-3, 5, 15, 20), terms="bending-torsion")
    assert not res.converged
    with pytest.raises(FrameSolveError):
        lattice_frame(lat(1e-3, 1e-3, 5, 15, 20), terms="bending-torsion").checked()
    with pytest.raises(FrameSolveError):
        segment_frame(1e-3, 10, 45, E, NU, terms="bending-torsion").checked()
    # the printable range is far from it
    fine = lattice_frame(lat(0.6, 0.6, 10, 45, 20), terms="bending-torsion")
    assert fine.converged and fine.checked() is fine


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"d1_mm": -1.0}, "d1_mm"),
        ({"alpha_deg": 90.0}, "alpha_deg"),
        ({"radius_mm": 0.0}, "radius_mm"),
        ({"layers": 0}, "layers"),
        ({"elements_per_segment": 0}, "elements_per_segment"),
        ({"terms": "axial"}, "terms"),
        ({"plate": "free"}, "plate"),
        ({"material": "steel"}, "material"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, match):
    geometry = {"d1_mm": 1.0, "d2_mm": 1.0, "radius_mm": 5.0, "alpha_deg": 15.0, "layers": 2}
    options = {k: v for k, v in kwargs.items() if k not in geometry}
    geometry.update((k, v) for k, v in kwargs.items() if k not in options)
    with pytest.raises(ValueError, match=match):
        lattice_frame(LatticeGeometry(**geometry), **options)
