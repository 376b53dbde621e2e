"""The corotational frame (model/corotational.py): linear limit, objectivity, the elastica,
consistency of force and energy, boundary conditions as data, and failure reporting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc

from dasper.model import corotational as cr
from dasper.model import coupon_pull as cp
from dasper.model.frame import lattice_frame, lattice_mesh
from dasper.model.geometry import LatticeGeometry


def _assembled(model: cr.FrameModel, x: np.ndarray, Q: np.ndarray) -> np.ndarray:
    f = cr.element_forces(model, x, Q)
    return np.bincount(model.dofs.ravel(), weights=f.ravel(), minlength=model.n_dofs)


def _identity(model: cr.FrameModel) -> np.ndarray:
    return np.broadcast_to(np.eye(3), (model.n_nodes, 3, 3)).copy()


@pytest.fixture(scope="module")
def coupon_111() -> cp.CouponCurve:
    return cp.coupon_test(1.11, 1.11, 5.0, 15.0, 10, stroke_mm=10.0, step_mm=5.0,
                          elements_per_segment=4)


# --------------------------------------------------------------------------------------------
# the linear limit


@pytest.mark.parametrize(("d1", "d2", "plate"), [(1.11, 1.11, "clamped"), (1.5, 2.0, "clamped"),
                                                 (0.74, 1.66, "guided")])
def test_small_displacement_equals_linear_frame(d1: float, d2: float, plate: str) -> None:
    """A 1 um pull of the coupon: force / stroke equals model/frame.py's stiffness (0.5 %)."""
    n = 6
    mesh = lattice_mesh(d1, d2, 5.0, 15.0, n, 8)
    model = cr.FrameModel.from_mesh(mesh)
    path = cr.solve_path(model, cp.coupon_boundary(mesh, plate), [1e-6])
    linear = lattice_frame(LatticeGeometry(5.0, 15.0, n, d1, d2), elements_per_segment=8,
                           plate=plate)
    secant = path.states[-1].reaction / 1e-6
    assert path.states[-1].converged
    assert secant == pytest.approx(linear.stiffness_N_per_m, rel=5e-3)
    # the tangent at rest is the linear stiffness itself (to round-off of the FD tangent)
    assert path.states[0].tangent == pytest.approx(linear.stiffness_N_per_m, rel=1e-6)


def test_small_displacement_field_equals_linear_frame() -> None:
    """Not only the force: every joint's displacement per newton matches the linear frame."""
    mesh = lattice_mesh(1.5, 2.0, 5.0, 15.0, 4, 8)
    model = cr.FrameModel.from_mesh(mesh)
    stroke = 1e-6
    st = cr.solve_path(model, cp.coupon_boundary(mesh), [stroke]).states[-1]
    linear = lattice_frame(LatticeGeometry(5.0, 15.0, 4, 1.5, 2.0), elements_per_segment=8)
    u_mm_per_N = (st.positions_m - mesh.nodes)[mesh.joints] / 1e-3 / st.reaction
    scale = np.abs(linear.joint_translation_mm_per_N).max()
    assert np.abs(u_mm_per_N - linear.joint_translation_mm_per_N).max() < 5e-3 * scale


# --------------------------------------------------------------------------------------------
# objectivity and consistency


def _rigid(rotvec: tuple[float, float, float]) -> np.ndarray:
    return cr.rotation_exp(np.array(rotvec, dtype=float))


def test_rigid_motion_of_reference_has_no_internal_force() -> None:
    mesh = lattice_mesh(1.11, 1.11, 5.0, 15.0, 3, 6)
    model = cr.FrameModel.from_mesh(mesh)
    R = _rigid((0.9, -2.1, 1.3))  # 2.6 rad: far from small
    x = mesh.nodes @ R.T + np.array([0.01, -0.02, 0.5])
    Q = np.broadcast_to(R, (model.n_nodes, 3, 3)).copy()
    f = _assembled(model, x, Q)
    # against the forces of a 1 % stretch of the same lattice, a scale the noise must sit under
    x_str = mesh.nodes * np.array([1.0, 1.0, 1.01])
    f_ref = np.abs(_assembled(model, x_str, _identity(model))).max()
    assert np.abs(f).max() < 1e-9 * f_ref


def test_rigid_rotation_of_deformed_state_rotates_its_forces(coupon_111: cp.CouponCurve) -> None:
    """Objectivity: a rigid rotation of a deformed state changes no local force; its global
    forces and moments rotate with it (and the support reactions stay in equilibrium)."""
    st = coupon_111.path.states[-1]
    mesh = lattice_mesh(1.11, 1.11, 5.0, 15.0, 10, 4)
    model = cr.FrameModel.from_mesh(mesh)
    R = _rigid((-1.7, 0.4, 2.2))
    f0 = _assembled(model, st.positions_m, st.rotations).reshape(-1, 2, 3)
    x1 = st.positions_m @ R.T + np.array([0.3, 0.1, -0.2])
    Q1 = R @ st.rotations
    f1 = _assembled(model, x1, Q1).reshape(-1, 2, 3)
    scale = np.abs(f0).max()
    assert scale > 0.01  # the state is loaded (a 10 mm pull)
    assert np.abs(f1 - f0 @ R.T).max() < 1e-8 * scale
    # and the free nodes are still in equilibrium after the rotation
    free = np.setdiff1d(np.arange(model.n_nodes), mesh.joints[[0, -1]].ravel())
    assert np.abs(f1[free]).max() < 1e-6 * scale


def test_internal_force_is_the_energy_gradient() -> None:
    """f = dU/dq for spin variations, on a random state far from the reference."""
    rng = np.random.default_rng(3)
    mesh = lattice_mesh(1.0, 2.0, 5.0, 15.0, 2, 4)
    model = cr.FrameModel.from_mesh(mesh)
    x = mesh.nodes + rng.normal(scale=3e-4, size=mesh.nodes.shape)
    Q = cr.rotation_exp(rng.normal(scale=0.4, size=(model.n_nodes, 3)))

    def energy(x: np.ndarray, Q: np.ndarray) -> float:
        el = model.elements
        R1, R2 = cr._triads(model, Q)
        st = cr._element_state(x[el[:, 0]], x[el[:, 1]], R1, R2, model.length0_m,
                               model.k_natural)
        d = np.concatenate([st.elongation_m[:, None], st.local_rotation.reshape(-1, 6)], 1)
        return 0.5 * float(np.einsum("ei,eij,ej->", d, model.k_natural, d))

    f = _assembled(model, x, Q)
    for dof in rng.choice(model.n_dofs, 12, replace=False):
        h = 1e-7 if dof % 6 < 3 else 1e-6
        du = np.zeros(model.n_dofs)
        du[dof] = h
        xp, Qp = cr._Solver.update(x, Q, du)
        xm, Qm = cr._Solver.update(x, Q, -du)
        fd = (energy(xp, Qp) - energy(xm, Qm)) / (2 * h)
        assert fd == pytest.approx(f[dof], rel=1e-5, abs=1e-9 * np.abs(f).max())


def test_rotation_log_inverts_exp() -> None:
    rng = np.random.default_rng(0)
    axis = rng.normal(size=(200, 3))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    angle = np.concatenate([rng.uniform(0, 3.1, 196), [0.0, 1e-9, 1e-5, math.pi - 1e-6]])
    w = axis * angle[:, None]
    assert np.abs(cr.rotation_log(cr.rotation_exp(w)) - w).max() < 1e-8


# --------------------------------------------------------------------------------------------
# the elastica (large deflection of a cantilever under a dead end load)


def _elastica_tip(alpha2: float) -> tuple[float, float]:
    """Exact tip deflection (vertical, horizontal position) / L of a cantilever under a dead
    end load P perpendicular to its axis, alpha2 = P L^2 / (E I) (Bisshopp and Drucker 1945):

    alpha = K(k) - F(phi0, k),  sin(phi0) = 1 / (k sqrt 2),
    v / L = 1 - (2 / alpha) (E(k) - E(phi0, k)),  x / L = sqrt(2 sin theta0) / alpha,
    sin(theta0) = 2 k^2 - 1.
    """
    a = math.sqrt(alpha2)

    def gap(k: float) -> float:
        return ellipk(k * k) - ellipkinc(math.asin(1 / (k * math.sqrt(2))), k * k) - a

    k = brentq(gap, 1 / math.sqrt(2) + 1e-12, 1 - 1e-15)
    phi0 = math.asin(1 / (k * math.sqrt(2)))
    v = 1 - 2 / a * (ellipe(k * k) - ellipeinc(phi0, k * k))
    return float(v), math.sqrt(2 * (2 * k * k - 1)) / a


def test_elastica_reference_matches_bisshopp_drucker_table() -> None:
    # Bisshopp & Drucker (1945), Table 1: P L^2 / EI = 1 -> v / L = 0.30172, and 10 -> 0.81061
    assert _elastica_tip(1.0)[0] == pytest.approx(0.30172, abs=2e-5)
    assert _elastica_tip(10.0)[0] == pytest.approx(0.81061, abs=2e-5)


@pytest.mark.parametrize("alpha2", [1.0, 3.0, 10.0])
def test_cantilever_large_end_load_matches_elastica(alpha2: float) -> None:
    """20 elements, load control up to P L^2/EI = 10 (tip rotation 82 deg): within 1 %."""
    n, L, d, E = 20, 0.1, 1e-3, 1e9  # slender (L/d = 100) so axial strain stays ~1e-5
    nodes = np.column_stack([np.linspace(0, L, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    el = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    model = cr.FrameModel(nodes, el, np.full(n, d), E, 0.3, shear_flexible=False)
    EI = E * math.pi * d**4 / 64
    load = np.zeros(model.n_dofs)
    load[6 * n + 1] = -EI / L**2  # per unit lam: lam = P L^2 / EI
    bc = cr.Boundary(fixed=np.arange(6), prescribed=[], prescribed_per_unit=[],
                     load_per_unit=load)
    st = cr.solve_path(model, bc, [alpha2], max_increment=1.0).states[-1]
    assert st.converged and st.residual < cr.RESIDUAL_TOL
    v, x = _elastica_tip(alpha2)
    tip = st.positions_m[n]
    assert -tip[1] / L == pytest.approx(v, rel=1e-2)
    assert tip[0] / L == pytest.approx(x, rel=1e-2)


def test_cantilever_in_displacement_control_gives_the_elastica_load() -> None:
    """The same beam with the tip's vertical displacement prescribed: the reaction is P."""
    n, L, d, E = 20, 0.1, 1e-3, 1e9
    nodes = np.column_stack([np.linspace(0, L, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    el = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    model = cr.FrameModel(nodes, el, np.full(n, d), E, 0.3, shear_flexible=False)
    EI = E * math.pi * d**4 / 64
    v, _ = _elastica_tip(5.0)
    bc = cr.Boundary(fixed=np.arange(6), prescribed=[6 * n + 1], prescribed_per_unit=[-L])
    st = cr.solve_path(model, bc, [v], max_increment=0.1).states[-1]
    assert st.converged
    # reaction conjugate to lam is -L * F_y; the tip needs F_y = -P
    assert st.reaction / L / (EI / L**2) == pytest.approx(5.0, rel=1e-2)


def test_45_degree_bend_out_of_plane_load() -> None:
    """The 3D benchmark of Bathe and Bolourchi (1979): a 45 deg circular bend (radius 100) in
    a plane, clamped at one end, a dead load of 600 normal to its plane at the other; bending
    and torsion couple. E 1e7, G = E / 2 (nu 0), I = 1/12, J = 1/6, 8 elements. Simo and
    Vu-Quoc (1986) report the tip at (47.23, 15.79, 53.37); Bathe and Bolourchi (47.2, 15.9,
    53.4). The circular section with I = 1/12 has A = 1.03 instead of 1 (axial strain is
    negligible here)."""
    n = 8
    phi = np.linspace(0.0, math.pi / 4, n + 1)
    nodes = np.column_stack([100 * np.sin(phi), 100 * (1 - np.cos(phi)), 0 * phi])
    el = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    d = (64 / (12 * math.pi)) ** 0.25  # I = pi d^4 / 64 = 1/12, J = 2 I = 1/6
    model = cr.FrameModel(nodes, el, np.full(n, d), 1e7, 0.0, shear_flexible=False)
    load = np.zeros(model.n_dofs)
    load[6 * n + 2] = 1.0
    bc = cr.Boundary(fixed=np.arange(6), prescribed=[], prescribed_per_unit=[],
                     load_per_unit=load)
    st = cr.solve_path(model, bc, [600.0], max_increment=50.0).states[-1]
    assert st.converged
    assert st.positions_m[n] == pytest.approx([47.23, 15.79, 53.37], rel=1e-2)


# --------------------------------------------------------------------------------------------
# boundary conditions as data


def test_radial_nodes_stay_on_their_cylinder() -> None:
    """The embedded case's constraint: joints held on the cylinder while the lattice is
    stretched; a free lattice's joints move inward under the same stretch."""
    mesh = lattice_mesh(1.11, 1.11, 5.0, 15.0, 4, 4)
    model = cr.FrameModel.from_mesh(mesh)
    free_bc = cp.coupon_boundary(mesh)
    inner = mesh.joints[1:-1].ravel()
    held = cr.Boundary(free_bc.fixed, free_bc.prescribed, free_bc.prescribed_per_unit,
                       radial_nodes=inner)
    stroke = 3e-3
    a = cr.solve_path(model, free_bc, [stroke]).states[-1]
    b = cr.solve_path(model, held, [stroke]).states[-1]
    r_free = np.hypot(*a.positions_m[inner, :2].T)
    r_held = np.hypot(*b.positions_m[inner, :2].T)
    assert np.all(r_free < 4.95e-3)  # the radius shrinks when free
    assert np.abs(r_held - 5e-3).max() < 1e-12
    assert b.converged and b.reaction > a.reaction  # holding the radius stiffens the pull


def test_boundary_rejects_a_dof_named_twice() -> None:
    with pytest.raises(ValueError, match="named twice"):
        cr.Boundary(fixed=[0, 1], prescribed=[1], prescribed_per_unit=[1.0])


def test_solve_path_rejects_bad_targets() -> None:
    mesh = lattice_mesh(1.11, 1.11, 5.0, 15.0, 2, 2)
    model = cr.FrameModel.from_mesh(mesh)
    with pytest.raises(ValueError, match="targets"):
        cr.solve_path(model, cp.coupon_boundary(mesh), [2e-3, 1e-3])


# --------------------------------------------------------------------------------------------
# the coupon


def test_coupon_stiffens_with_stroke_and_reports_every_state(coupon_111: cp.CouponCurve) -> None:
    c = coupon_111
    assert c.completed and np.all(c.converged) and np.all(c.residual < cr.RESIDUAL_TOL)
    assert list(c.stroke_mm) == pytest.approx([0.0, 5.0, 10.0])
    assert np.all(np.diff(c.force_N) > 0)
    assert np.all(np.diff(c.tangent_N_per_m) > 0)  # the helix straightens: it stiffens
    assert c.small_strain_stiffness_N_per_m == pytest.approx(
        lattice_frame(LatticeGeometry(5.0, 15.0, 10, 1.11, 1.11),
                      elements_per_segment=4).stiffness_N_per_m,
        rel=1e-6)
    assert np.all(np.diff(c.max_surface_strain) > 0)


def test_coupon_force_scales_as_d4_at_small_stroke() -> None:
    """Bending-dominated: at a small stroke F grows as d^4 (within the axial/shear share)."""
    a = cp.coupon_test(0.8, 0.8, 5.0, 15.0, 4, stroke_mm=0.1, step_mm=0.1,
                       elements_per_segment=4)
    b = cp.coupon_test(1.6, 1.6, 5.0, 15.0, 4, stroke_mm=0.1, step_mm=0.1,
                       elements_per_segment=4)
    assert b.force_N[-1] / a.force_N[-1] == pytest.approx(16.0, rel=0.1)


def test_contact_check_trips_when_strands_are_pressed_together() -> None:
    """Thick strands on a small radius: the coupon's strands touch before 12 mm of pull, and a
    thin one does not."""
    thick = cp.coupon_test(1.4, 1.4, 2.5, 30.0, 4, stroke_mm=12.0, step_mm=2.0,
                           elements_per_segment=4, raise_on_failure=False)
    thin = cp.coupon_test(0.3, 0.3, 5.0, 15.0, 4, stroke_mm=1.0, step_mm=1.0,
                          elements_per_segment=4)
    assert math.isnan(thin.contact_stroke_mm) and thin.contact_gap_mm[-1] > 0
    assert 4.0 < thick.contact_stroke_mm < 12.0
    assert thick.contact_gap_mm[-1] < 0


# --------------------------------------------------------------------------------------------
# failure is reported, never quiet


def test_cutback_exhausted_is_flagged_and_raised() -> None:
    """Two elements can not follow a tip twisted and bent through 3 rad: local rotations pass
    MAX_LOCAL_ROTATION, every cut-back fails, and the path says so."""
    n, L = 2, 0.1
    nodes = np.column_stack([np.linspace(0, L, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    el = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    model = cr.FrameModel(nodes, el, np.full(n, 1e-3), 1e9, 0.3)
    bc = cr.Boundary(fixed=np.r_[np.arange(6), 6 * n + np.arange(5)], prescribed=[6 * n + 5],
                     prescribed_per_unit=[1.0])
    with pytest.raises(cr.NonlinearFrameError, match="cut-back exhausted") as info:
        cr.solve_path(model, bc, [6.0], max_increment=0.5)
    path = info.value.path
    assert not path.completed and not path.states[-1].converged
    assert all(s.converged for s in path.states[:-1])
    flagged = cr.solve_path(model, bc, [6.0], max_increment=0.5, raise_on_failure=False)
    assert not flagged.completed and not flagged.states[-1].converged
    assert "cut-back exhausted" in flagged.message


def test_a_mechanism_is_flagged() -> None:
    """A frame with an unsupported node (rigid-body mode) can not be solved: flagged."""
    nodes = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.05, 0.05, 0.05]])
    el = np.array([[0, 1]])
    model = cr.FrameModel(nodes, el, [1e-3], 1e9, 0.3)
    bc = cr.Boundary(fixed=np.arange(6), prescribed=[6], prescribed_per_unit=[1.0])
    path = cr.solve_path(model, bc, [1e-3], raise_on_failure=False)
    assert not path.completed and "singular" in path.message


# --------------------------------------------------------------------------------------------
# an independent implementation (optional: the crosscheck extra)


def _opensees_available() -> bool:
    try:
        import openseespy.opensees  # noqa: F401
    except (ImportError, RuntimeError):  # RuntimeError: installed but its libraries missing
        return False
    return True


@pytest.mark.skipif(not _opensees_available(), reason="openseespy not installed (crosscheck)")
def test_opensees_corotational_agrees_over_the_stroke() -> None:
    """OpenSeesPy's Corotational transformation on the same mesh: within 2 % at every step of
    a pull to 2.3 x the coupon's length (benchmarks/crosscheck_opensees.py runs the full one)."""
    from benchmarks.crosscheck_opensees import TOLERANCE, crosscheck

    r = crosscheck(1.11, 1.11, 5.0, 15.0, 4, stroke_mm=12.0, step_mm=3.0,
                   elements_per_segment=4)
    assert r["max_rel_diff"] < TOLERANCE
    assert np.all(np.diff(r["opensees_N"]) > 0)


def test_analytic_tangent_equals_finite_differences() -> None:
    """The consistent tangent Newton uses, against central differences of the internal force,
    on a state far from the reference (local rotations ~0.5 rad)."""
    rng = np.random.default_rng(7)
    mesh = lattice_mesh(1.0, 2.0, 5.0, 15.0, 3, 4)
    model = cr.FrameModel.from_mesh(mesh)
    x = mesh.nodes + rng.normal(scale=3e-4, size=mesh.nodes.shape)
    Q = cr.rotation_exp(rng.normal(scale=0.5, size=(model.n_nodes, 3)))
    K = cr._element_tangent(model, x, Q)
    K_fd = cr._element_tangent_fd(model, x, Q)
    assert np.abs(K - K_fd).max() < 1e-7 * np.abs(K_fd).max()


# --------------------------------------------------------------------------------------------
# over the design space


@pytest.mark.slow
@settings(max_examples=12, deadline=None)
@given(
    d1=st.floats(0.5, 2.0), d2=st.floats(0.5, 2.0), radius=st.floats(3.0, 10.0),
    alpha=st.floats(8.0, 40.0), layers=st.integers(2, 4),
)
def test_coupon_over_the_design_space(d1: float, d2: float, radius: float, alpha: float,
                                      layers: int) -> None:
    """Any printable lattice pulled by a fifth of its length: converged at every step, the
    start equal to the linear frame, the force rising and stiffening, strains positive."""
    h = 0.5 * math.pi * radius * math.tan(math.radians(alpha))
    stroke = 0.2 * layers * h
    c = cp.coupon_test(d1, d2, radius, alpha, layers, stroke_mm=stroke, step_mm=stroke / 2,
                       elements_per_segment=4)
    assert c.completed and np.all(c.converged)
    linear = lattice_frame(LatticeGeometry(radius, alpha, layers, d1, d2), elements_per_segment=4)
    assert c.small_strain_stiffness_N_per_m == pytest.approx(linear.stiffness_N_per_m, rel=1e-5)
    assert np.all(np.diff(c.force_N) > 0)
    assert c.tangent_N_per_m[-1] > c.tangent_N_per_m[0]
    assert np.all(c.max_surface_strain[1:] > 0)


def test_continuing_from_a_state_equals_one_path() -> None:
    mesh = lattice_mesh(1.11, 1.11, 5.0, 15.0, 3, 4)
    model = cr.FrameModel.from_mesh(mesh)
    bc = cp.coupon_boundary(mesh)
    direct = cr.solve_path(model, bc, [2e-3, 4e-3]).states[-1]
    half = cr.solve_path(model, bc, [2e-3]).states[-1]
    cont = cr.solve_path(model, bc, [4e-3], start=half).states[-1]
    assert cont.lam == pytest.approx(4e-3)
    assert cont.reaction == pytest.approx(direct.reaction, rel=1e-8)
    assert np.abs(cont.positions_m - direct.positions_m).max() < 1e-12
    with pytest.raises(ValueError, match="targets"):
        cr.solve_path(model, bc, [1e-3], start=half)
