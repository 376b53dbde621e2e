"""Geometrically nonlinear frame of the quad-helix: corotational 3D beams, Newton under
displacement control with load stepping and cut-back. The free-coupon pull test built on it is
model/coupon_pull.py, the contact check between strands model/contact.py.

Public API
----------
FrameModel(nodes_m, elements, diameter_m, E_Pa, poisson, shear_flexible=True)
    A frame in its reference (stress-free) configuration. `FrameModel.from_mesh(mesh, material)`
    takes a dasper.model.frame.LatticeMesh. DOF k of node i is 6 i + k, k = ux, uy, uz, rx, ry, rz.
Boundary(fixed, prescribed, prescribed_per_unit, tied=(), radial_nodes=(), load_per_unit=None)
    Boundary conditions as data. At path parameter lam the DOFs `prescribed` are displaced by
    lam * prescribed_per_unit (m or rad); `fixed` DOFs stay at zero; each array in `tied` is a
    set of free DOFs that share one unknown (a rigid, non-rotating plate); `radial_nodes` are
    held on the cylinder of their reference radius about the z axis (they may slide along z
    and around it); `load_per_unit` is a dead nodal load lam * F (N, N m) on free DOFs.
solve_path(model, boundary, targets, ..., start=None) -> Path
    Newton equilibrium at every lam in `targets` (increasing), stepping with cut-back in
    between; `start` continues from a converged state (e.g. under another Boundary). Every
    state carries `converged` and `residual`; when cut-back is exhausted the path ends with a
    flagged state and NonlinearFrameError is raised unless raise_on_failure=False (then
    Path.completed is False).
FrameState: lam, converged, residual, iterations, positions_m, rotations, reaction (the force
    conjugate to lam: sum of prescribed_per_unit * internal force, N for a stroke in m),
    tangent (d reaction / d lam at the state), element axial force and strain fields.
element_forces(model, positions_m, rotations) -> (ne, 12) global element end forces.

Formulation (docs/model.md sec. 6.1): the consistent corotational element of Crisfield (1990)
in the form of Battini and Pacoste (2002): a corotated frame follows the chord and the mean
of the nodal triads; the local deformations (elongation, the two nodal rotation vectors
relative to that frame) drive the linear Timoshenko element of model/frame.py, whose 12x12
stiffness is reused here. Nodal rotations are stored as rotation matrices and updated by
spins (exponential map). Internal force and consistent tangent are analytic and vectorized
over the elements; the tangent is checked against central differences of the internal force
(`_element_tangent_fd`, tests/test_corotational.py), so Newton converges quadratically.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from dasper.model.constants import DEFAULT_RESIN, Material
from dasper.model.frame import LatticeMesh, element_stiffness_global
from dasper.model.progress import Step, emit
from dasper.model.stiffness import resolve_material

#: Equilibrium is accepted when the scaled free-DOF residual, relative to the scaled internal
#: forces at the supports plus the floor below, is below this: well under any physical effect,
#: and reached by the quadratic Newton phase (the coupons' states end at 1e-12..1e-11).
RESIDUAL_TOL = 1.0e-8

#: Round-off leaves ~1e-13 N of residual in a lattice at rest (lengths and rotation logs near
#: the identity); the reference force therefore never drops below the force that strains the
#: stiffest strand by this much (times its EA), so a state at a tiny stroke is not refused for
#: noise. It changes nothing once the support forces exceed it.
FORCE_FLOOR_STRAIN = 1.0e-6

#: Newton iterations per increment before the increment is called failed and cut back.
MAX_ITERATIONS = 25

#: Halvings of the increment allowed below its starting size before the path is given up.
MAX_CUTBACKS = 10

#: An increment is rejected if a local (deformational) rotation exceeds this (rad): the
#: rotation-vector logarithm is unique only below pi, and an element rotating that far
#: relative to its chord means the mesh is too coarse for the deformation.
MAX_LOCAL_ROTATION = 2.0

#: Relative central-difference step of the check tangent (translations: times the element
#: length).
_FD_STEP = 1.0e-6

#: local DOF order of dasper.model.frame.element_stiffness_global's 12x12 matrix that the natural
#: deformations (elongation; rotations rx, ry, rz at node 1; rx, ry, rz at node 2) map to
_NATURAL = np.array([6, 3, 4, 5, 9, 10, 11])


class NonlinearFrameError(ArithmeticError):
    """The path could not be continued: cut-back exhausted. `.path` holds the states so far."""

    def __init__(self, message: str, path: Path) -> None:
        super().__init__(message)
        self.path = path


# --------------------------------------------------------------------------------------------
# rotations


def _skew(w: NDArray) -> NDArray:
    z = np.zeros(w.shape[:-1])
    return np.stack(
        [
            np.stack([z, -w[..., 2], w[..., 1]], axis=-1),
            np.stack([w[..., 2], z, -w[..., 0]], axis=-1),
            np.stack([-w[..., 1], w[..., 0], z], axis=-1),
        ],
        axis=-2,
    )


def rotation_exp(w: NDArray) -> NDArray:
    """Rotation matrices exp(S(w)) of rotation vectors w (..., 3) (Rodrigues)."""
    t2 = np.einsum("...i,...i->...", w, w)
    t = np.sqrt(t2)
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1.0 - t2 / 6.0, np.sin(ts) / ts)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(ts)) / ts**2)
    S = _skew(w)
    eye = np.broadcast_to(np.eye(3), S.shape)
    return eye + a[..., None, None] * S + b[..., None, None] * (S @ S)


def rotation_log(R: NDArray) -> NDArray:
    """Rotation vectors (..., 3) of rotation matrices R (..., 3, 3), angle in [0, pi].

    Through the unit quaternion (Shepperd's choice of the largest component, so no branch loses
    precision), then theta = 2 atan2(|v|, w) v / |v|.
    """
    tr = np.trace(R, axis1=-2, axis2=-1)
    d = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], axis=-1)
    k = np.argmax(d, axis=-1)
    q = np.empty((*R.shape[:-2], 4))
    # w largest
    m = k == 0
    if np.any(m):
        r = R[m]
        w = 0.5 * np.sqrt(1.0 + tr[m])
        q[m] = np.stack(
            [w, (r[:, 2, 1] - r[:, 1, 2]) / (4 * w), (r[:, 0, 2] - r[:, 2, 0]) / (4 * w),
             (r[:, 1, 0] - r[:, 0, 1]) / (4 * w)], axis=-1)
    for i in range(3):
        m = k == i + 1
        if not np.any(m):
            continue
        r = R[m]
        j, l = (i + 1) % 3, (i + 2) % 3
        s = 0.5 * np.sqrt(1.0 + r[:, i, i] - r[:, j, j] - r[:, l, l])
        qq = np.empty((r.shape[0], 4))
        qq[:, 0] = (r[:, l, j] - r[:, j, l]) / (4 * s)
        qq[:, 1 + i] = s
        qq[:, 1 + j] = (r[:, j, i] + r[:, i, j]) / (4 * s)
        qq[:, 1 + l] = (r[:, l, i] + r[:, i, l]) / (4 * s)
        q[m] = qq
    q *= np.where(q[..., :1] < 0, -1.0, 1.0)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    small = s < 1e-8
    angle = 2.0 * np.arctan2(s, q[..., 0])
    factor = np.where(small, 2.0 / np.maximum(q[..., 0], 1e-300), angle / np.where(small, 1, s))
    return factor[..., None] * v


def _ts_inverse(theta: NDArray) -> NDArray:
    """Inverse of the left tangent operator: d(theta) = T_s^-1(theta) (spin of R), (..., 3, 3).

    .. math:: T_s^{-1} = I - \\tfrac12 S(\\theta) + \\eta S(\\theta)^2, \\quad
              \\eta = \\frac{2 \\sin t - t (1 + \\cos t)}{2 t^2 \\sin t}
    """
    eta = _eta(np.einsum("...i,...i->...", theta, theta))
    S = _skew(theta)
    return np.eye(3) - 0.5 * S + eta[..., None, None] * (S @ S)


def _eta(t2: NDArray) -> NDArray:
    """eta of T_s^-1 (see _ts_inverse) from t^2 = |theta|^2; its series below t = 1e-3.

    The callers form t^2 each their own way (einsum, sum of squares), as they always have:
    the two can differ in the last bit, and the solver's results are kept bit for bit.
    """
    t = np.sqrt(t2)
    small = t < 1e-3
    ts = np.where(small, 1.0, t)
    return np.where(
        small, 1.0 / 12.0 + t2 / 720.0,
        (2.0 * np.sin(ts) - ts * (1.0 + np.cos(ts))) / (2.0 * ts**2 * np.sin(ts)),
    )


# --------------------------------------------------------------------------------------------
# the model


def no_values() -> NDArray:
    """Default of a per-element or per-increment array the solver always fills in: empty."""
    return np.empty(0)


@dataclass(frozen=True)
class FrameModel:
    """A frame of straight circular beams in its stress-free reference configuration.

    Attributes
    ----------
    nodes_m : (nn, 3) float, m
    elements : (ne, 2) int
    diameter_m : (ne,) float, m
    E_Pa, poisson : float
    shear_flexible : bool        False: Euler-Bernoulli core (Phi = 0)
    """

    nodes_m: NDArray
    elements: NDArray
    diameter_m: NDArray
    E_Pa: float
    poisson: float
    shear_flexible: bool = True
    # derived in __post_init__
    length0_m: NDArray = field(init=False, repr=False)
    frame0: NDArray = field(init=False, repr=False)  # (ne, 3, 3), columns e1 e2 e3
    k_natural: NDArray = field(init=False, repr=False)  # (ne, 7, 7)
    dofs: NDArray = field(init=False, repr=False)  # (ne, 12)

    def __post_init__(self) -> None:
        nodes = np.asarray(self.nodes_m, dtype=float)
        el = np.asarray(self.elements, dtype=int)
        d = np.broadcast_to(np.asarray(self.diameter_m, dtype=float), (len(el),)).copy()
        if nodes.ndim != 2 or nodes.shape[1] != 3:
            raise ValueError(f"nodes_m must have shape (nn, 3) (got {nodes.shape})")
        if el.ndim != 2 or el.shape[1] != 2 or el.min() < 0 or el.max() >= len(nodes):
            raise ValueError("elements must be (ne, 2) indices into nodes_m")
        if not np.all(d > 0):
            raise ValueError("diameter_m must be > 0 for every element")
        if not self.E_Pa > 0:
            raise ValueError(f"E_Pa must be > 0 (got {self.E_Pa!r})")
        if not 0.0 <= self.poisson < 0.5:
            raise ValueError(f"poisson must be in [0, 0.5) (got {self.poisson!r})")
        dx = nodes[el[:, 1]] - nodes[el[:, 0]]
        L = np.linalg.norm(dx, axis=1)
        if not np.all(L > 0):
            raise ValueError("elements must have two distinct nodes")
        e1 = dx / L[:, None]
        # any perpendicular pair will do (circular section); same choice as model/frame.py
        ref = np.broadcast_to(np.array([0.0, 0.0, 1.0]), e1.shape).copy()
        ref[np.abs(e1[:, 2]) > 0.99] = (1.0, 0.0, 0.0)
        e2 = np.cross(ref, e1)
        e2 /= np.linalg.norm(e2, axis=1)[:, None]
        e3 = np.cross(e1, e2)
        # the linear element along the local x axis: its stiffness in local coordinates
        zero = np.zeros((len(el), 3))
        xl = np.column_stack([L, np.zeros(len(el)), np.zeros(len(el))])
        k12 = element_stiffness_global(
            zero, xl, d, self.E_Pa, self.poisson, shear_flexible=self.shear_flexible
        )
        set_ = object.__setattr__
        set_(self, "nodes_m", nodes)
        set_(self, "elements", el)
        set_(self, "diameter_m", d)
        set_(self, "length0_m", L)
        set_(self, "frame0", np.stack([e1, e2, e3], axis=-1))
        set_(self, "k_natural", k12[:, _NATURAL][:, :, _NATURAL])
        base = 6 * el[:, :, None] + np.arange(6)[None, None, :]
        set_(self, "dofs", base.reshape(len(el), 12))

    @property
    def n_nodes(self) -> int:
        return len(self.nodes_m)

    @property
    def n_dofs(self) -> int:
        return 6 * len(self.nodes_m)

    @classmethod
    def from_mesh(cls, mesh: LatticeMesh, material: Material | str = DEFAULT_RESIN,
                  shear_flexible: bool = True) -> FrameModel:
        mat = resolve_material(material)
        return cls(mesh.nodes, mesh.elements, mesh.diameter_m, mat.E_Pa, mat.poisson,
                   shear_flexible)


# --------------------------------------------------------------------------------------------
# the element


@dataclass(frozen=True)
class _ElementState:
    force: NDArray  # (ne, 12) global end forces (N, N m)
    natural_force: NDArray  # (ne, 7) axial force N, end moments (local x, y, z) at 1 and 2
    local_rotation: NDArray  # (ne, 2, 3) rad
    elongation_m: NDArray  # (ne,)


def _corotated_frame(x1: NDArray, x2: NDArray, R1: NDArray, R2: NDArray
                     ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, NDArray]:
    """The corotated frame of _element_state: chord length l_n, the triads' second axes q1, q2,
    their mean q, Rr = [e1 e2 e3] (columns) and Rr^T."""
    dx = x2 - x1
    ln = np.sqrt(np.sum(dx * dx, axis=-1))
    e1 = dx / ln[..., None]
    q1, q2 = R1[..., :, 1], R2[..., :, 1]
    q = 0.5 * (q1 + q2)
    e3 = np.cross(e1, q)
    e3 /= np.sqrt(np.sum(e3 * e3, axis=-1))[..., None]
    e2 = np.cross(e3, e1)
    Rr = np.stack([e1, e2, e3], axis=-1)
    RrT = np.swapaxes(Rr, -1, -2)
    return ln, q1, q2, q, Rr, RrT


def _element_state(
    x1: NDArray, x2: NDArray, R1: NDArray, R2: NDArray, L0: NDArray, k_nat: NDArray,
) -> _ElementState:
    r"""Internal forces of corotational elements; R1, R2 are the current nodal element triads.

    The corotated frame: e1 along the chord, e3 = e1 x q / |e1 x q|, e2 = e3 x e1, with q the
    mean of the triads' second axes (Crisfield). Local rotations theta_i = log(Rr^T R_i). The
    variation of the natural deformations is d(theta_i) = T_s^-1(theta_i) (dw_i - w_r) in
    local components, w_r the spin of the corotated frame (Battini and Pacoste 2002):

    .. math:: w_{r1} = \eta (dz_1 - dz_2) / l_n + \tfrac12 (\eta_{12} dw_{11}
              - \eta_{11} dw_{12} + \eta_{22} dw_{21} - \eta_{21} dw_{22}),
              \; w_{r2} = (dz_1 - dz_2) / l_n, \; w_{r3} = (dy_2 - dy_1) / l_n

    with eta = q.e1 / q.e2 and eta_ij = q_i.e_j / q.e2; f = B^T K_nat d is built from these
    rows directly (no 7 x 12 matrix).
    """
    ln, q1, q2, q, Rr, RrT = _corotated_frame(x1, x2, R1, R2)
    e1, e2 = Rr[..., :, 0], Rr[..., :, 1]
    th1 = _log_small(RrT @ R1)
    th2 = _log_small(RrT @ R2)
    u = ln - L0
    dnat = np.concatenate([u[..., None], th1, th2], axis=-1)
    fl = (k_nat @ dnat[..., None])[..., 0]

    qn = np.sum(q * e2, axis=-1)
    eta = np.sum(q * e1, axis=-1) / qn
    a1 = 0.5 * np.sum(q1 * e2, axis=-1) / qn  # eta_12 / 2
    b1 = 0.5 * np.sum(q1 * e1, axis=-1) / qn  # eta_11 / 2
    a2 = 0.5 * np.sum(q2 * e2, axis=-1) / qn
    b2 = 0.5 * np.sum(q2 * e1, axis=-1) / qn
    m1 = _ts_inverse_transpose_apply(th1, fl[..., 1:4])
    m2 = _ts_inverse_transpose_apply(th2, fl[..., 4:7])
    s = m1 + m2  # the moments the corotated frame's spin takes away
    N = fl[..., 0]
    shape = ln.shape
    fL = np.empty((*shape, 12))
    fL[..., 0] = -N
    fL[..., 6] = N
    fL[..., 1] = s[..., 2] / ln
    fL[..., 7] = -fL[..., 1]
    fL[..., 2] = -(eta * s[..., 0] + s[..., 1]) / ln
    fL[..., 8] = -fL[..., 2]
    fL[..., 3:6] = m1
    fL[..., 3] -= a1 * s[..., 0]
    fL[..., 4] += b1 * s[..., 0]
    fL[..., 9:12] = m2
    fL[..., 9] -= a2 * s[..., 0]
    fL[..., 10] += b2 * s[..., 0]
    f = (Rr[..., None, :, :] @ fL.reshape((*shape, 4, 3, 1)))[..., 0]
    return _ElementState(
        force=f.reshape((*shape, 12)),
        natural_force=fl,
        local_rotation=np.stack([th1, th2], axis=-2),
        elongation_m=u,
    )


def _log_small(R: NDArray) -> NDArray:
    """rotation_log for angles below ~2.5 rad (the local rotations), without branches.

    The quaternion's scalar part w = sqrt(1 + tr R) / 2 = cos(angle / 2) is then >= 0.3, so
    dividing by it loses nothing; an angle near pi gives w ~ 0 and an angle the caller rejects
    (MAX_LOCAL_ROTATION), never a silent wrong one.
    """
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    w = 0.5 * np.sqrt(np.maximum(1.0 + tr, 1e-30))
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                  R[..., 1, 0] - R[..., 0, 1]], axis=-1) / (4.0 * w[..., None])
    sv = np.sqrt(np.sum(v * v, axis=-1))
    small = sv < 1e-8
    angle = 2.0 * np.arctan2(sv, w)
    factor = np.where(small, 2.0 / w, angle / np.where(small, 1.0, sv))
    return factor[..., None] * v


def _ts_inverse_transpose_apply(theta: NDArray, m: NDArray) -> NDArray:
    """T_s^-T(theta) m = m + theta x m / 2 + eta theta x (theta x m), see _ts_inverse."""
    eta = _eta(np.sum(theta * theta, axis=-1))
    c = np.cross(theta, m)
    return m + 0.5 * c + eta[..., None] * np.cross(theta, c)


def _triads(model: FrameModel, rotations: NDArray) -> tuple[NDArray, NDArray]:
    el = model.elements
    return rotations[el[:, 0]] @ model.frame0, rotations[el[:, 1]] @ model.frame0


def element_forces(model: FrameModel, positions_m: NDArray, rotations: NDArray) -> NDArray:
    """(ne, 12) global end forces (N, N m) of every element at nodal positions and rotations."""
    el = model.elements
    R1, R2 = _triads(model, rotations)
    return _element_state(
        positions_m[el[:, 0]], positions_m[el[:, 1]], R1, R2, model.length0_m, model.k_natural
    ).force


def _element_tangent(model: FrameModel, x: NDArray, Q: NDArray) -> NDArray:
    """(ne, 12, 12) d(element force)/d(element DOF) for spin updates, analytic."""
    el = model.elements
    R1, R2 = _triads(model, Q)
    return _element_tangent_local(x[el[:, 0]], x[el[:, 1]], R1, R2, model.length0_m,
                                  model.k_natural)


def _element_tangent_fd(model: FrameModel, x: NDArray, Q: NDArray) -> NDArray:
    """(ne, 12, 12) the same by central differences of the internal force (the check).

    Translations are perturbed by h L0, rotations by spins h about the global axes (the
    variables Newton updates in), so this is the consistent tangent of the spin update.
    """
    el = model.elements
    ne = len(el)
    x1, x2 = x[el[:, 0]], x[el[:, 1]]
    R1, R2 = _triads(model, Q)
    L0 = model.length0_m
    h_t = _FD_STEP * L0
    h_r = _FD_STEP
    # batch (2 signs, 12 dofs, ne)
    X1 = np.broadcast_to(x1, (2, 12, ne, 3)).copy()
    X2 = np.broadcast_to(x2, (2, 12, ne, 3)).copy()
    T1 = np.broadcast_to(R1, (2, 12, ne, 3, 3)).copy()
    T2 = np.broadcast_to(R2, (2, 12, ne, 3, 3)).copy()
    for s, sign in enumerate((1.0, -1.0)):
        for k in range(3):
            X1[s, k, :, k] += sign * h_t
            X2[s, 6 + k, :, k] += sign * h_t
            w = np.zeros(3)
            w[k] = sign * h_r
            Rw = rotation_exp(w)
            T1[s, 3 + k] = Rw @ T1[s, 3 + k]
            T2[s, 9 + k] = Rw @ T2[s, 9 + k]
    k_nat = np.broadcast_to(model.k_natural, (2, 12, *model.k_natural.shape))
    st = _element_state(X1, X2, T1, T2, L0, k_nat)
    step = np.concatenate([np.tile(h_t[:, None], (1, 3)), np.full((ne, 3), h_r)] * 2, axis=1)
    d = (st.force[0] - st.force[1]) / (2.0 * step.T[:, :, None])  # (12 dofs, ne, 12 forces)
    return np.transpose(d, (1, 2, 0))


def _eta_and_derivative(theta: NDArray) -> tuple[NDArray, NDArray]:
    """eta(t) of T_s^-1 and eta'(t) / t, t = |theta| (series below 1e-2: no cancellation)."""
    t2 = np.sum(theta * theta, axis=-1)
    t = np.sqrt(t2)
    small = t < 1e-2
    ts = np.where(small, 1.0, t)
    sn, cs = np.sin(ts), np.cos(ts)
    num = 2.0 * sn - ts * (1.0 + cs)
    den = 2.0 * ts**2 * sn
    dnum = cs - 1.0 + ts * sn
    dden = 4.0 * ts * sn + 2.0 * ts**2 * cs
    eta = np.where(small, 1.0 / 12.0 + t2 / 720.0 + t2**2 / 30240.0, num / den)
    deta_over_t = np.where(small, 1.0 / 360.0 + t2 / 7560.0,
                           (dnum * den - num * dden) / den**2 / ts)
    return eta, deta_over_t


def _element_tangent_local(
    x1: NDArray, x2: NDArray, R1: NDArray, R2: NDArray, L0: NDArray, k_nat: NDArray,
) -> NDArray:
    """(ne, 12, 12) consistent tangent d f / d q of the corotational element, analytic.

    The variation of f = E f_L (E = blockdiag(Rr)) has three parts: the spin of the corotated
    frame turning f_L (-S(f_L,b) G per node block), the material part K_nat B, and the
    variation of the operators in B: T_s^-T (through eta(theta)), the frame's eta, eta_ij
    (through the nodal triads relative to the frame) and 1 / l_n. Same notation as
    _element_state; checked against central differences of the analytic internal force
    (tests/test_corotational.py).
    """
    ln, q1, q2, q, Rr, RrT = _corotated_frame(x1, x2, R1, R2)
    th = (_log_small(RrT @ R1), _log_small(RrT @ R2))
    dnat = np.concatenate([(ln - L0)[..., None], th[0], th[1]], axis=-1)
    fl = (k_nat @ dnat[..., None])[..., 0]
    ql = (RrT @ q[..., None])[..., 0]
    qil = ((RrT @ q1[..., None])[..., 0], (RrT @ q2[..., None])[..., 0])
    qn = ql[..., 1]
    eta = ql[..., 0] / qn
    a = [0.5 * qil[i][..., 1] / qn for i in range(2)]
    b = [0.5 * qil[i][..., 0] / qn for i in range(2)]
    shape = ln.shape
    G = np.zeros((*shape, 3, 12))  # spin of the corotated frame, local components
    G[..., 1, 2], G[..., 1, 8] = 1.0 / ln, -1.0 / ln
    G[..., 2, 1], G[..., 2, 7] = -1.0 / ln, 1.0 / ln
    G[..., 0, 2], G[..., 0, 8] = eta / ln, -eta / ln
    G[..., 0, 3], G[..., 0, 4] = a[0], -b[0]
    G[..., 0, 9], G[..., 0, 10] = a[1], -b[1]
    P = []
    for i in range(2):
        Pi = -G.copy()
        for k in range(3):
            Pi[..., k, 3 + 6 * i + k] += 1.0
        P.append(Pi)
    Tinv = [_ts_inverse(th[i]) for i in range(2)]
    Bth = [Tinv[i] @ P[i] for i in range(2)]
    r = np.zeros(12)
    r[0], r[6] = -1.0, 1.0
    B = np.concatenate([np.broadcast_to(r, (*shape, 1, 12)), Bth[0], Bth[1]], axis=-2)
    dfl = k_nat @ B  # (..., 7, 12)
    m, dm = [], []
    for i in range(2):
        t_, Mi = th[i], fl[..., 1 + 3 * i:4 + 3 * i]
        e_, de_t = _eta_and_derivative(t_)
        c = np.cross(t_, Mi)
        cc = np.cross(t_, c)
        m.append(Mi + 0.5 * c + e_[..., None] * cc)
        tM = np.sum(t_ * Mi, axis=-1)
        # d(T_s^-T(theta) M) / d theta at fixed M
        H = (-0.5 * _skew(Mi)
             + e_[..., None, None] * (tM[..., None, None] * np.eye(3)
                                      + t_[..., :, None] * Mi[..., None, :]
                                      - 2.0 * Mi[..., :, None] * t_[..., None, :])
             + de_t[..., None, None] * cc[..., :, None] * t_[..., None, :])
        dm.append(np.swapaxes(Tinv[i], -1, -2) @ dfl[..., 1 + 3 * i:4 + 3 * i, :]
                  + H @ Bth[i])
    s = m[0] + m[1]
    ds = dm[0] + dm[1]
    N, dN = fl[..., 0], dfl[..., 0, :]
    dln = np.broadcast_to(r, (*shape, 12))
    dqil = [-_skew(qil[i]) @ P[i] for i in range(2)]  # (..., 3, 12)
    dq0 = 0.5 * (dqil[0][..., 0, :] + dqil[1][..., 0, :])
    dqn = 0.5 * (dqil[0][..., 1, :] + dqil[1][..., 1, :])
    qn_ = qn[..., None]
    deta = (dq0 - eta[..., None] * dqn) / qn_
    da = [0.5 * dqil[i][..., 1, :] / qn_ - a[i][..., None] * dqn / qn_ for i in range(2)]
    db = [0.5 * dqil[i][..., 0, :] / qn_ - b[i][..., None] * dqn / qn_ for i in range(2)]
    fL = np.zeros((*shape, 12))
    J = np.zeros((*shape, 12, 12))  # d f_L / d q_local
    fL[..., 0], fL[..., 6] = -N, N
    J[..., 0, :], J[..., 6, :] = -dN, dN
    L = ln[..., None]
    fL[..., 1] = s[..., 2] / ln
    J[..., 1, :] = ds[..., 2, :] / L - (s[..., 2] / ln**2)[..., None] * dln
    fL[..., 7], J[..., 7, :] = -fL[..., 1], -J[..., 1, :]
    w = eta * s[..., 0] + s[..., 1]
    fL[..., 2] = -w / ln
    J[..., 2, :] = (-(deta * s[..., 0, None] + eta[..., None] * ds[..., 0, :] + ds[..., 1, :]) / L
                    + (w / ln**2)[..., None] * dln)
    fL[..., 8], J[..., 8, :] = -fL[..., 2], -J[..., 2, :]
    for i in range(2):
        o = 3 + 6 * i
        s0, ds0 = s[..., 0, None], ds[..., 0, :]
        fL[..., o] = m[i][..., 0] - a[i] * s[..., 0]
        J[..., o, :] = dm[i][..., 0, :] - da[i] * s0 - a[i][..., None] * ds0
        fL[..., o + 1] = m[i][..., 1] + b[i] * s[..., 0]
        J[..., o + 1, :] = dm[i][..., 1, :] + db[i] * s0 + b[i][..., None] * ds0
        fL[..., o + 2] = m[i][..., 2]
        J[..., o + 2, :] = dm[i][..., 2, :]
    # the corotated frame's spin turns f_L: -S(f_L of block b) G
    Sf = _skew(fL.reshape(*shape, 4, 3))  # (..., 4, 3, 3)
    Kl = -(Sf @ G[..., None, :, :]).reshape(*shape, 12, 12) + J
    # to global components: E Kl E^T, E = blockdiag(Rr)
    Kb = np.swapaxes(Kl.reshape(*shape, 4, 3, 4, 3), -3, -2)  # (..., 4, 4, 3, 3)
    Kg = Rr[..., None, None, :, :] @ Kb @ RrT[..., None, None, :, :]
    return np.swapaxes(Kg, -3, -2).reshape(*shape, 12, 12)


# --------------------------------------------------------------------------------------------
# boundary conditions


@dataclass(frozen=True)
class Boundary:
    """Boundary conditions as data (see the module docstring).

    Attributes
    ----------
    fixed : (nf,) int                 DOFs held at zero displacement/rotation
    prescribed : (np,) int            DOFs moved with the path parameter lam
    prescribed_per_unit : (np,) float their displacement (m) or rotation (rad) per unit lam
    tied : tuple of (k,) int arrays   free DOFs sharing one unknown each (rigid plate, no spin)
    radial_nodes : (nr,) int          nodes held at their reference distance from the z axis
    load_per_unit : (6 nn,) float     dead load (N, N m) per unit lam on free DOFs, or None
    """

    fixed: NDArray
    prescribed: NDArray
    prescribed_per_unit: NDArray
    tied: tuple[NDArray, ...] = ()
    radial_nodes: NDArray = field(default_factory=lambda: np.zeros(0, dtype=int))
    load_per_unit: NDArray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "fixed", np.asarray(self.fixed, dtype=int).ravel())
        set_(self, "prescribed", np.asarray(self.prescribed, dtype=int).ravel())
        set_(self, "prescribed_per_unit", np.broadcast_to(
            np.asarray(self.prescribed_per_unit, dtype=float), self.prescribed.shape).copy())
        set_(self, "tied", tuple(np.asarray(t, dtype=int).ravel() for t in self.tied))
        set_(self, "radial_nodes", np.asarray(self.radial_nodes, dtype=int).ravel())
        used = np.concatenate([self.fixed, self.prescribed, *self.tied])
        if len(np.unique(used)) != len(used):
            raise ValueError("a DOF is named twice among fixed, prescribed and tied")


class _Reduction:
    """u_full = T a + lam g: the map from the unknowns a to all DOFs, for one model + Boundary.

    Rows of radial nodes' x, y translations are re-pointed at every configuration: their two
    DOFs become one unknown along the current hoop direction (the radial one is held).
    """

    def __init__(self, model: FrameModel, bc: Boundary) -> None:
        n = model.n_dofs
        if len(bc.fixed) and (bc.fixed.min() < 0 or bc.fixed.max() >= n):
            raise ValueError("fixed DOF out of range")
        if len(bc.prescribed) and (bc.prescribed.min() < 0 or bc.prescribed.max() >= n):
            raise ValueError("prescribed DOF out of range")
        col = np.full(n, -1)
        taken = np.zeros(n, dtype=bool)
        taken[bc.fixed] = True
        taken[bc.prescribed] = True
        radial = bc.radial_nodes
        rx, ry = 6 * radial, 6 * radial + 1
        if np.any(taken[rx]) or np.any(taken[ry]):
            raise ValueError("a radial node's x or y DOF is also fixed or prescribed")
        m = 0
        for group in bc.tied:
            if np.any(taken[group]):
                raise ValueError("a tied DOF is also fixed or prescribed")
            col[group] = m
            taken[group] = True
            m += 1
        # radial nodes: one hoop unknown for ux, uy
        taken_r = np.zeros(n, dtype=bool)
        taken_r[rx] = taken_r[ry] = True
        col[rx] = m + np.arange(len(radial))
        col[ry] = col[rx]
        m += len(radial)
        free = np.flatnonzero(~taken & ~taken_r)
        col[free] = m + np.arange(len(free))
        m += len(free)
        self.n_unknowns = m
        self.rows = np.flatnonzero(col >= 0)
        self.cols = col[self.rows]
        self.radial = radial
        self.radial_row_x = np.searchsorted(self.rows, rx)
        self.radial_row_y = np.searchsorted(self.rows, ry)
        self.g = np.zeros(n)
        self.g[bc.prescribed] = bc.prescribed_per_unit
        self.constrained = np.concatenate([bc.fixed, bc.prescribed])
        self.load = None if bc.load_per_unit is None else np.asarray(bc.load_per_unit, float)
        self.n = n
        self.radius_m = np.hypot(model.nodes_m[radial, 0], model.nodes_m[radial, 1])

    def T(self, x: NDArray) -> sp.csr_matrix:
        vals = np.ones(len(self.rows))
        if len(self.radial):
            phi = np.arctan2(x[self.radial, 1], x[self.radial, 0])
            vals[self.radial_row_x] = -np.sin(phi)
            vals[self.radial_row_y] = np.cos(phi)
        return sp.csr_matrix((vals, (self.rows, self.cols)), shape=(self.n, self.n_unknowns))

    def project(self, x: NDArray) -> None:
        """Put radial nodes back on their cylinder (second-order drift of a hoop step)."""
        if len(self.radial):
            r = np.hypot(x[self.radial, 0], x[self.radial, 1])
            x[self.radial, :2] *= (self.radius_m / r)[:, None]


# --------------------------------------------------------------------------------------------
# states and the path


@dataclass(frozen=True)
class FrameState:
    """One equilibrium state (or the last attempt at one) on the path.

    Attributes
    ----------
    lam : float                     path parameter (the coupon: stroke in m)
    converged : bool                Newton reached RESIDUAL_TOL at this lam
    residual : float                scaled free-DOF residual / scaled support forces
    iterations : int                Newton iterations of the last increment
    positions_m : (nn, 3) float
    rotations : (nn, 3, 3) float    nodal rotation from the reference configuration
    reaction : float                sum over prescribed DOFs of prescribed_per_unit * internal
                                    force: the force conjugate to lam (N per m of lam)
    tangent : float                 d reaction / d lam with the free DOFs in equilibrium
    axial_force_N : (ne,) float
    axial_strain : (ne,) float      elongation / reference length
    surface_strain : (ne,) float    axial strain + largest bending strain at either end
                                    (|M| d / (2 E I)): the strand's peak fibre strain
    max_local_rotation_rad : float
    """

    lam: float
    converged: bool
    residual: float
    iterations: int
    positions_m: NDArray = field(repr=False)
    rotations: NDArray = field(repr=False)
    reaction: float = math.nan
    tangent: float = math.nan
    axial_force_N: NDArray = field(default_factory=no_values, repr=False)
    axial_strain: NDArray = field(default_factory=no_values, repr=False)
    surface_strain: NDArray = field(default_factory=no_values, repr=False)
    max_local_rotation_rad: float = math.nan


@dataclass(frozen=True)
class Path:
    """States at the requested lam values (`states`) and at every accepted increment (`all`)."""

    states: list[FrameState]
    all: list[FrameState]
    completed: bool
    increments: int
    cutbacks: int
    newton_iterations: int
    message: str = ""


class _Solver:
    def __init__(self, model: FrameModel, bc: Boundary) -> None:
        self.model = model
        self.red = _Reduction(model, bc)
        el = model.elements
        self.rows = np.repeat(model.dofs, 12, axis=1).ravel()
        self.cols = np.tile(model.dofs, (1, 12)).ravel()
        # moments are scaled by a length so N and N m weigh alike in the residual norm
        self.l_ref = float(np.mean(model.length0_m))
        self.weight = np.tile([1.0, 1.0, 1.0, 1 / self.l_ref, 1 / self.l_ref, 1 / self.l_ref],
                              model.n_nodes)
        self.el = el
        EA = model.E_Pa * math.pi * model.diameter_m**2 / 4.0
        self.force_floor = FORCE_FLOOR_STRAIN * float(np.max(EA))

    def internal(self, x: NDArray, Q: NDArray) -> tuple[NDArray, _ElementState]:
        m = self.model
        R1, R2 = _triads(m, Q)
        st = _element_state(x[self.el[:, 0]], x[self.el[:, 1]], R1, R2, m.length0_m,
                            m.k_natural)
        f = np.bincount(m.dofs.ravel(), weights=st.force.ravel(), minlength=m.n_dofs)
        return f, st

    def tangent(self, x: NDArray, Q: NDArray) -> sp.csr_matrix:
        ke = _element_tangent(self.model, x, Q)
        n = self.model.n_dofs
        return sp.coo_matrix((ke.ravel(), (self.rows, self.cols)), shape=(n, n)).tocsr()

    def residual(self, f: NDArray, lam: float) -> tuple[NDArray, float]:
        r = f.copy()
        if self.red.load is not None:
            r -= lam * self.red.load
        w = self.weight
        ref = np.linalg.norm(w[self.red.constrained] * f[self.red.constrained])
        if self.red.load is not None:
            ref = max(ref, np.linalg.norm(w * lam * self.red.load))
        return r, float(ref) + self.force_floor

    @staticmethod
    def update(x: NDArray, Q: NDArray, du: NDArray) -> tuple[NDArray, NDArray]:
        d = du.reshape(-1, 6)
        return x + d[:, :3], rotation_exp(d[:, 3:]) @ Q

    def solve_reduced(self, K: sp.csr_matrix, T: sp.csr_matrix, rhs: NDArray) -> NDArray:
        Kr = (T.T @ K @ T).tocsc()
        diag = np.abs(Kr.diagonal())
        if np.any(diag == 0) or not np.all(np.isfinite(diag)):
            raise np.linalg.LinAlgError("tangent has a zero diagonal: a free mechanism")
        s = 1.0 / np.sqrt(diag)
        S = sp.diags(s)
        # the tangent is symmetric at equilibrium and nearly so between: a symmetric ordering
        # halves the fill of COLAMD; the pivot threshold still guards the iterates between
        lu = spla.splu((S @ Kr @ S).tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                       options={"SymmetricMode": True})
        return s * lu.solve(s * rhs)

    def condensed_tangent(self, x: NDArray, Q: NDArray) -> float:
        """d reaction / d lam at equilibrium: g^T K g - g^T K T Kr^-1 T^T K g."""
        K = self.tangent(x, Q)
        T = self.red.T(x)
        g = self.red.g
        Kg = K @ g
        a = self.solve_reduced(K, T, -(T.T @ Kg))
        return float(g @ (Kg + K @ (T @ a)))


def _state(solver: _Solver, x: NDArray, Q: NDArray, lam: float, converged: bool,
           residual: float, iterations: int, with_tangent: bool) -> FrameState:
    f, st = solver.internal(x, Q)
    m = solver.model
    I = math.pi * m.diameter_m**4 / 64.0
    M1 = np.hypot(st.natural_force[:, 2], st.natural_force[:, 3])
    M2 = np.hypot(st.natural_force[:, 5], st.natural_force[:, 6])
    bending = np.maximum(M1, M2) * m.diameter_m / (2.0 * m.E_Pa * I)
    axial = st.elongation_m / m.length0_m
    tangent = math.nan
    if with_tangent and converged:
        try:
            tangent = solver.condensed_tangent(x, Q)
        except (np.linalg.LinAlgError, RuntimeError):
            tangent = math.nan
    return FrameState(
        lam=float(lam), converged=bool(converged), residual=float(residual),
        iterations=int(iterations), positions_m=x, rotations=Q,
        reaction=float(solver.red.g @ f), tangent=tangent,
        axial_force_N=st.natural_force[:, 0].copy(), axial_strain=axial,
        surface_strain=axial + bending,
        max_local_rotation_rad=float(np.max(np.linalg.norm(st.local_rotation, axis=-1))),
    )


def solve_path(
    model: FrameModel,
    boundary: Boundary,
    targets: Sequence[float],
    first_increment: float | None = None,
    max_increment: float | None = None,
    raise_on_failure: bool = True,
    progress: Callable[[float, float], None] | None = None,
    with_tangent: bool = True,
    start: FrameState | None = None,
) -> Path:
    """Equilibrium path under displacement (or load) control, from the reference state.

    Parameters
    ----------
    targets : increasing lam values (> 0) at which states are reported; lam = 0 is the
              reference configuration, reported first.
    first_increment : starting increment of lam (default: the first target / 4)
    max_increment : largest increment (default: the first target, or the spacing of targets)
    raise_on_failure : raise NonlinearFrameError when cut-back is exhausted (default), else
                       return the path with a last, flagged state and completed=False
    progress : called as progress(lam, lam_end) after every accepted increment
    with_tangent : compute each reported state's condensed tangent (one more factorization)
    start : continue from this converged state (of the same model) instead of the reference;
            targets must then exceed start.lam. The boundary may differ from the one that
            produced it (e.g. a load applied first, then a stroke): prescribed and fixed
            DOFs then move by (lam - start.lam) * prescribed_per_unit (resp. stay) from where
            the start state has them; a dead load stays lam * load_per_unit in total.

    Returns
    -------
    Path. Each increment starts from the tangent predictor at the last equilibrium; Newton
    iterates until the residual is below RESIDUAL_TOL. An increment that fails (MAX_ITERATIONS,
    a growing or non-finite residual, a singular tangent, or a local rotation above
    MAX_LOCAL_ROTATION) is halved, at most MAX_CUTBACKS times below its starting size; after
    an easy increment (<= 4 iterations) the next one doubles, up to max_increment.
    """
    targets = [float(t) for t in targets]
    lam0 = 0.0 if start is None else float(start.lam)
    if start is not None and not start.converged:
        raise ValueError("start must be a converged state")
    if not targets or any(not math.isfinite(t) for t in targets) or targets[0] <= lam0 or any(
        b <= a for a, b in itertools.pairwise(targets)
    ):
        raise ValueError(f"targets must be increasing finite values > {lam0:g} "
                         f"(got {targets!r})")
    solver = _Solver(model, boundary)
    spacing = min([targets[0] - lam0] + [b - a for a, b in itertools.pairwise(targets)])
    dl_max = float(max_increment) if max_increment else spacing
    dl = float(first_increment) if first_increment else min(dl_max, (targets[0] - lam0) / 4.0)
    dl_min = dl / 2.0**MAX_CUTBACKS
    if start is None:
        x = model.nodes_m.copy()
        Q = np.broadcast_to(np.eye(3), (model.n_nodes, 3, 3)).copy()
    else:
        x, Q = start.positions_m.copy(), start.rotations.copy()
    lam = lam0
    s0 = _state(solver, x, Q, lam0, True, 0.0 if start is None else start.residual, 0,
                with_tangent)
    states, accepted = [s0], [s0]
    increments = cutbacks = total_iter = 0
    end = targets[-1]
    ti = 0
    K = solver.tangent(x, Q)
    while ti < len(targets):
        target = targets[ti]
        step = min(dl, target - lam)
        ok, x_new, Q_new, res, iters, K_new, why = _increment(solver, x, Q, K, lam, step)
        total_iter += iters
        if not ok:
            cutbacks += 1
            dl = step / 2.0
            if dl < dl_min:
                failed = _state(solver, x_new, Q_new, lam + step, False, res, iters, False)
                states.append(failed)
                accepted.append(failed)
                msg = (f"cut-back exhausted at lam {lam + step:.6g} (last equilibrium at "
                       f"{lam:.6g}, increment {step:.3g} after {MAX_CUTBACKS} halvings): {why}")
                path = Path(states, accepted, False, increments, cutbacks, total_iter, msg)
                if raise_on_failure:
                    raise NonlinearFrameError(msg, path)
                return path
            continue
        increments += 1
        x, Q, lam, K = x_new, Q_new, lam + step, K_new
        at_target = abs(lam - target) <= 1e-12 * max(abs(target), 1.0)
        if at_target:
            lam = target
        st = _state(solver, x, Q, lam, True, res, iters, with_tangent and at_target)
        accepted.append(st)
        if at_target:
            states.append(st)
            ti += 1
        if progress is not None:
            progress(lam, end)
        else:  # the caller's bar, if it set one (dasper.model.progress.reporting)
            emit(None, Step("nonlinear frame: path", lam, end))
        if iters <= 4:
            dl = min(2.0 * step, dl_max) if step >= dl else dl
    return Path(states, accepted, True, increments, cutbacks, total_iter)


def _increment(
    solver: _Solver, x: NDArray, Q: NDArray, K: sp.csr_matrix, lam: float, step: float,
) -> tuple[bool, NDArray, NDArray, float, int, sp.csr_matrix, str]:
    """One increment: tangent predictor from (x, Q, K) at lam, then Newton at lam + step."""
    red = solver.red
    lam1 = lam + step
    res = math.inf
    try:
        T = red.T(x)
        rhs = -(T.T @ (K @ red.g)) * step
        if red.load is not None:
            rhs = rhs + (T.T @ red.load) * step
        a = solver.solve_reduced(K, T, rhs)
        du = T @ a + step * red.g
        x1, Q1 = solver.update(x, Q, du)
        red.project(x1)
        history = []
        for it in range(1, MAX_ITERATIONS + 1):
            f, st = solver.internal(x1, Q1)
            rot = float(np.max(np.linalg.norm(st.local_rotation, axis=-1)))
            if not math.isfinite(rot) or rot > MAX_LOCAL_ROTATION:
                return False, x1, Q1, res, it, K, (
                    f"a local rotation of {rot:.2f} rad exceeds {MAX_LOCAL_ROTATION} rad")
            r, ref = solver.residual(f, lam1)
            T = red.T(x1)
            wr = _weighted(T, solver.weight, r)
            res = float(np.linalg.norm(wr) / ref)
            if not math.isfinite(res):
                return False, x1, Q1, res, it, K, "non-finite residual"
            if res < RESIDUAL_TOL:
                K1 = solver.tangent(x1, Q1)
                return True, x1, Q1, res, it, K1, ""
            history.append(res)
            if len(history) >= 3 and res > 10.0 * history[0] and res > history[-2]:
                return False, x1, Q1, res, it, K, f"residual growing ({res:.1e})"
            K1 = solver.tangent(x1, Q1)
            a = solver.solve_reduced(K1, T, -(T.T @ r))
            x1, Q1 = solver.update(x1, Q1, T @ a)
            red.project(x1)
        return False, x1, Q1, res, MAX_ITERATIONS, K, (
            f"no convergence in {MAX_ITERATIONS} iterations (residual {res:.1e})")
    except (np.linalg.LinAlgError, RuntimeError) as exc:
        return False, x, Q, res, 0, K, f"singular tangent ({exc})"


def _weighted(T: sp.csr_matrix, w: NDArray, r: NDArray) -> NDArray:
    """Free-DOF residual with moments scaled by 1 / l_ref (units of N throughout)."""
    # T's columns are unit combinations of same-kind DOFs, so weighting then reducing is exact
    return T.T @ (w * r)
