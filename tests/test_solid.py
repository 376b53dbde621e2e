"""Solid FE reference (dasper.model.solid) and the joint-corrected closed form
(dasper.model.correction).

The FE is checked where closed forms exist (a straight strand in tension and as a guided
cantilever), its assembly against scikit-fem's own, and a coarse lattice against the closed forms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dasper.cad.lattice import refined_surface, solid_surface
from dasper.model.constants import RESINS
from dasper.model.correction import (
    corrected_segment_compliance_m_per_N,
    joint_cores_meet,
    rigid_joint_half_length_mm,
    segment_compliance_with_cores,
)
from dasper.model.geometry import LatticeGeometry
from dasper.model.stiffness import lattice_stiffness_N_per_m, segment_compliance_m_per_N

MAT = RESINS["flexible-resin"]


# ---- closed-form correction (no extra needed) ----------------------------------------------


@pytest.mark.parametrize("terms", ["full", "bending-torsion"])
@pytest.mark.parametrize("d, R, a", [(0.74, 5, 15), (1.66, 5, 15), (1.0, 7.5, 30), (2, 3, 45)])
def test_correction_without_rigid_zone_is_the_closed_form(terms, d, R, a):
    from dasper.model.stiffness import TERMS

    c0 = float(segment_compliance_m_per_N(d, R, a, MAT.E_Pa, MAT.poisson, terms))
    c = segment_compliance_with_cores(d * 1e-3, R * 1e-3, math.radians(a), MAT.E_Pa, MAT.poisson,
                                0.0, 0.0, 1.0, TERMS[terms])
    assert c == pytest.approx(c0, rel=1e-12)


def test_rigid_zone_is_where_the_centreline_leaves_the_partner():
    # at 2 alpha = 30 deg the centreline leaves a strand of radius r after r / sin 30 = 2 r
    assert float(rigid_joint_half_length_mm(1.0, 15.0)) == pytest.approx(1.0)
    assert float(rigid_joint_half_length_mm(1.0, 15.0, 0.15)) == pytest.approx(1.15)
    assert float(rigid_joint_half_length_mm(2.0, 45.0)) == pytest.approx(1.0)


def test_corrected_compliance_is_smaller_and_grows_towards_plain_for_thin_strands():
    d = np.array([0.5, 1.0, 1.5, 2.0])
    c0 = segment_compliance_m_per_N(d, 7.5, 20.0, MAT.E_Pa, MAT.poisson)
    c1 = corrected_segment_compliance_m_per_N(d, 7.5, 20.0, MAT.E_Pa, MAT.poisson)
    ratio = c1 / c0
    assert np.all(ratio < 1.0)
    assert np.all(np.diff(ratio) < 0)  # thicker strands: larger share of the segment is joint


def test_correction_flags_meeting_joint_cores():
    # R 3, alpha 5, d 2.5: the cores (2 x 7.2 mm) exceed the 4.7 mm quarter turn
    assert bool(joint_cores_meet(2.5, 3.0, 5.0))
    assert math.isnan(float(corrected_segment_compliance_m_per_N(2.5, 3.0, 5.0, MAT.E_Pa, 0.45)))
    assert not bool(joint_cores_meet(1.11, 5.0, 15.0))


# ---- solid FE (needs the fem extra) ----------------------------------------------------------


def _fem():
    pytest.importorskip("skfem")
    pytest.importorskip("tetgen")
    pytest.importorskip("pyamg")
    from dasper.model import solid

    return solid


@pytest.mark.parametrize("order", [1, 2])
def test_assembly_matches_scikit_fem(order):
    solid = _fem()
    from skfem import ElementTetP1, ElementTetP2, ElementVector, MeshTet

    mesh = MeshTet().refined(2)
    el = ElementVector(ElementTetP1() if order == 1 else ElementTetP2())
    _, K = solid._assemble(mesh, el, 10.05, 0.45, order)
    _, K_ref = solid._assemble_reference(mesh, el, 10.05, 0.45, order)
    assert abs(K - K_ref).max() <= 1e-12 * abs(K_ref).max()


def _polygon_strand(solid, d, L, h):
    from dasper.cad import kernel

    sides = max(8, math.ceil(math.pi * d / h))
    v, f = refined_surface(kernel.cylinder(L, d / 2, d / 2, sides), h)
    r = d / 2 * 1e-3
    area = 0.5 * sides * r**2 * math.sin(2 * math.pi / sides)
    th = 2 * math.pi / sides
    inertia = sides * r**4 / 24 * math.sin(th) * (2 + math.cos(th))  # regular polygon
    return v, f, area, inertia


@pytest.mark.slow
def test_straight_strand_tension_and_bending_against_beam_theory():
    """P2 matches EA/L and the Timoshenko guided cantilever of the strand's own polygon section
    (within the few % that clamped faces add to a beam 8 diameters long: 3D end zones of order
    d, measured 1.046 at h 0.4 mm and 1.040 at h 0.25 mm); P1 on the same mesh is far too stiff
    in bending (shear locking: 1.44, then 1.27)."""
    solid = _fem()
    d, L, h = 1.0, 8.0, 0.4
    v, f, A, I = _polygon_strand(solid, d, L, h)
    nodes, tets = solid.tet_mesh(v, f, h, label="strand")
    E, nu, Lm = MAT.E_Pa, MAT.poisson, L * 1e-3
    kap = 6 * (1 + nu) / (7 + 6 * nu)
    k_axial = E * A / Lm
    k_bend = 1 / (Lm**3 / (12 * E * I) + Lm / (kap * MAT.G_Pa * A))
    ax = solid.axial_stiffness_of_tets(nodes, tets, E, nu, 2)
    be = solid.axial_stiffness_of_tets(nodes, tets, E, nu, 2, plate_motion=(1.0, 0.0, 0.0))
    assert ax["converged"] and be["converged"]
    # clamped ends stop the Poisson contraction there: slightly stiffer than EA/L, never softer
    assert 1.0 <= ax["stiffness_N_per_m"] / k_axial <= 1.04
    assert 1.0 <= be["stiffness_N_per_m"] / k_bend <= 1.07
    p1 = solid.axial_stiffness_of_tets(nodes, tets, E, nu, 1, plate_motion=(1.0, 0.0, 0.0))
    assert p1["stiffness_N_per_m"] > 1.2 * be["stiffness_N_per_m"]


def test_mesh_failure_names_the_geometry():
    solid = _fem()
    import manifold3d as m3d

    a = m3d.Manifold.cube((1, 1, 1)).to_mesh64()
    va = np.asarray(a.vert_properties)[:, :3]
    fa = np.asarray(a.tri_verts, dtype=np.int64)
    # two copies overlapping by half a cube, not unioned: self-intersecting faces
    v = np.vstack([va, va + 0.5])
    f = np.vstack([fa, fa + len(va)])
    with pytest.raises(solid.SolidMeshError, match="two cubes"):
        solid.tet_mesh(v, f, 0.3, label="two cubes")


def test_fit_layers_recovers_end_and_layer_compliance():
    from dasper.model.solid import fit_layers

    a, b = 2e-3, 5e-3
    n = [3, 4, 5]
    fit = fit_layers(n, [1 / (a + b * k) for k in n])
    assert fit.end_compliance_m_per_N == pytest.approx(a)
    assert fit.segment_compliance_m_per_N == pytest.approx(4 * b)
    assert fit.max_fit_residual < 1e-12
    with pytest.raises(ValueError, match="layers"):
        fit_layers([3, 3], [1.0, 1.0])


@pytest.fixture(scope="module")
def coarse_solid():
    """One coarse solve shared by the tests below (it is the suite's most expensive step)."""
    solid = _fem()
    g = LatticeGeometry(radius_mm=3.0, alpha_deg=30.0, layers=2, d1_mm=0.8, d2_mm=0.8)
    return g, solid.solid_stiffness_N_per_m(g, mesh_size_mm=0.4, order=2, check=True,
                                         surface=solid_surface)


@pytest.mark.slow
def test_coarse_lattice_solid_against_closed_forms(coarse_solid):
    """A two-layer lattice with its end collars, coarse P2 mesh: the solve converges, and the
    solid is stiffer than the joint-corrected closed form, itself stiffer than the plain one
    (rigid joint cores, then the end collars and clamps, only add stiffness: docs/solid.md)."""
    _g, r = coarse_solid
    assert r.converged and r.residual < 1e-7 and r.reaction_balance < 1e-5
    k_plain = float(lattice_stiffness_N_per_m(0.8, 3.0, 30.0, 2))
    c1 = float(corrected_segment_compliance_m_per_N(0.8, 3.0, 30.0, MAT.E_Pa, MAT.poisson))
    k_corr = 4 / (2 * c1)
    assert k_plain < k_corr < r.stiffness_N_per_m


@pytest.mark.slow
def test_coarse_solid_exceeds_the_bound_exactly_where_the_closed_form_says_so(coarse_solid):
    """The closed form's self-diagnosis against the solid reference: on a coarse two-layer
    lattice the plain closed form is off by more than CLOSED_FORM_BOUND, and
    closed_form_warnings flags the design (it may not stay silent where it is wrong)."""
    from dasper.model.fidelity import CLOSED_FORM_BOUND, closed_form_warnings

    g, r = coarse_solid
    k_plain = float(lattice_stiffness_N_per_m(0.8, 3.0, 30.0, 2))
    error = abs(k_plain / r.stiffness_N_per_m - 1)
    assert error > CLOSED_FORM_BOUND.value
    assert closed_form_warnings(g), f"closed form off by {error:.0%} but no warning"


def test_indefinite_matrix_in_cg_is_reported_not_retried(monkeypatch):
    """pyamg's CG aborts with a warning when p.A p < 0 (a matrix that is not positive definite:
    invalid elements). That must come back as a failure flag, not be retried into an answer."""
    import warnings

    import numpy as np
    import scipy.sparse as sp

    pytest.importorskip("pyamg")
    import pyamg

    from dasper.model import solid

    class Aborting:
        def solve(self, b, **kwargs):
            warnings.warn("\nIndefinite matrix detected in CG, aborting\n", UserWarning,
                          stacklevel=1)
            return np.zeros_like(b)

    monkeypatch.setattr(pyamg, "smoothed_aggregation_solver", lambda *a, **k: Aborting())
    n = 30
    A = sp.identity(n, format="csr")
    xyz = np.repeat(np.arange(n // 3, dtype=float)[None, :], 3, axis=0).repeat(3, axis=1)
    _x, _, ok, indefinite = solid._amg_cg(A, np.ones(n), xyz, np.arange(n) % 3, 1e-8, "energy")
    assert indefinite and not ok


def test_clamping_a_line_is_refused_not_solved():
    """A part that touches its z_min plane only along an edge (a cube on its edge) cannot be
    clamped there: the rotation about that edge stays free and the matrix is singular. The
    bench refuses it (the dense-lattice strand tips that once did this are now cut flush)."""
    solid = _fem()
    import manifold3d as m3d

    cube = m3d.Manifold.cube((2, 2, 2), center=True).rotate((45.0, 0.0, 0.0)).to_mesh64()
    v = np.asarray(cube.vert_properties)[:, :3]
    f = np.asarray(cube.tri_verts, dtype=np.int64)
    nodes, tets = solid.tet_mesh(v, f, 0.5, label="cube on its edge")
    with pytest.raises(ValueError, match="z_min face is a point or a line"):
        solid.axial_stiffness_of_tets(nodes, tets, MAT.E_Pa, MAT.poisson, 1)


@pytest.mark.slow
def test_element_energies_sum_to_the_work_of_the_plate():
    """The per-element strain energies behind the layer compliances add up to 0.5 u.K u."""
    solid = _fem()
    from skfem import ElementTetP2, ElementVector, MeshTet

    v, f, _A, _I = _polygon_strand(solid, 1.0, 4.0, 0.5)
    nodes, tets = solid.tet_mesh(v, f, 0.5, label="strand")
    mesh = MeshTet(nodes.T.copy(), tets.T.copy())
    el = ElementVector(ElementTetP2())
    _, K = solid._assemble(mesh, el, 10.05, 0.45, 2)
    u = np.random.default_rng(1).normal(size=K.shape[0])
    energy = solid._element_energies(mesh, el, 10.05, 0.45, 2, u)
    assert energy.min() >= -1e-12 * energy.max()  # each element matrix is semidefinite
    assert energy.sum() == pytest.approx(0.5 * u @ (K @ u), rel=1e-12)


@pytest.mark.slow
def test_layer_compliances_partition_the_lattice(coarse_solid):
    """The layers are in series: their energy compliances add up to nearly 1/K (the rest is in
    the collars' outer halves, beyond the end joint planes), and the two gaps of the
    symmetric two-layer lattice hold the same energy (it is symmetric end to end)."""
    _g, r = coarse_solid
    c = np.asarray(r.layer_compliance_m_per_N)
    assert c.size == 2 and np.all(c > 0)
    assert 0.95 < c.sum() * r.stiffness_N_per_m <= 1.0 + 1e-9
    assert c[0] == pytest.approx(c[1], rel=0.03)
    assert r.interior_segment_compliance_m_per_N() == pytest.approx(2 * c.sum())


@pytest.mark.slow
def test_shallow_crossing_is_meshed_by_the_surface_keeping_retry():
    """At alpha 8 deg TetGen's refinement fails inside split_segment; the retry that keeps the
    (already split) surface meshes it, and says so."""
    solid = _fem()
    g = LatticeGeometry(radius_mm=10.0, alpha_deg=8.0, layers=2, d1_mm=0.8, d2_mm=0.8)
    v, f = solid_surface(g, 0.4)
    report: dict = {}
    nodes, tets = solid.tet_mesh(v, f, 0.4, label="shallow", report=report)
    assert report["mesher"] == "tetgen -pqY (retry)"
    assert len(tets) > 0 and solid._tet_volumes(nodes, tets).min() > 0


def test_interior_of_unequal_halves_averages_whole_pairs_of_gaps():
    """With d1 != d2 only pairs of gaps repeat: an odd count is read as the mean of the two
    overlapping middle pairs, which cancels the alternation; with d1 = d2 the middle gap."""
    from dasper.model.solid import SolidResult

    gaps = (1e-4, 5.0e-3, 5.4e-3, 4.6e-3, 5.4e-3, 5.0e-3, 1e-4)  # alternating about 5e-3
    r = SolidResult(1.0, 1, 1.0, 1.0, True, 0.0, 0.0, 2, 0.5, 1, 1, "direct", 0,
                    layer_compliance_m_per_N=gaps)
    assert r.interior_segment_compliance_m_per_N(2) == pytest.approx(4 * 5.0e-3)
    assert r.interior_segment_compliance_m_per_N(1) == pytest.approx(4 * 4.6e-3)
    even = SolidResult(1.0, 1, 1.0, 1.0, True, 0.0, 0.0, 2, 0.5, 1, 1, "direct", 0,
                       layer_compliance_m_per_N=gaps[1:])
    assert even.interior_segment_compliance_m_per_N(2) == pytest.approx(4 * 5.0e-3)
    with pytest.raises(ValueError, match="period"):
        r.interior_segment_compliance_m_per_N(3)
