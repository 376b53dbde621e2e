"""Independent check of the Castigliano closed form (model/stiffness.py): a 3D Timoshenko frame
finite-element model of the quad-helix centrelines, one segment or the whole fused lattice.

Straight two-node, 12-DOF shear-flexible beam elements (Przemieniecki, *Theory of Matrix
Structural Analysis*, sec. 5.6) are laid as chords on the helical centrelines; the element
stiffness is exact for a straight prismatic beam, so the only discretization error is the chord
approximation of the curve, which falls as O(1/N^2) in the elements per segment N
(docs/model.md (sec. 4) measures it). Assembly is vectorized (one einsum over all elements, one COO
matrix); the plate and the clamps are imposed by a sparse master-slave transformation, and the
solve is Jacobi-scaled, checked by its residual and by a 1-norm condition estimate.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from dasper.model.constants import DEFAULT_RESIN, Material
from dasper.model.geometry import LatticeGeometry
from dasper.model.stiffness import energy_terms, resolve_material, shear_coefficient
from dasper.model.units import MM

#: Elements per quarter-turn segment by default. docs/model.md (sec. 4.2) measures the chord error
#: of one segment against the closed form: it is -0.42..-0.70 / N^2 over alpha 5..45 deg,
#: R 3..10 mm, d 0.5..2.5 mm (the chords make the segment stiffer), so N = 16 gives at most
#: 0.28 %, leaving the 1 % check most of its margin for the model differences it is
#: meant to find; `richardson_stiffness` removes the O(1/N^2) term when more is needed.
DEFAULT_ELEMENTS_PER_SEGMENT = 16

#: terms="bending-torsion" stiffens EA by this factor (and drops shear flexibility) instead of
#: imposing inextensibility as a constraint: the axial compliance left over is 1e-3 of an axial
#: term that is itself O((d/R)^2) of the bending term (at most 7.5 % of the total in the
#: tested range), far below the chord error, while the Jacobi-scaled condition number grows
#: by the same factor (docs/model.md (sec. 4.4), conditioning).
RIGID_AXIAL_FACTOR = 1.0e3

#: The solve is called reliable when the relative residual of the Jacobi-scaled reduced system
#: is below MAX_RESIDUAL and cond_1(K_scaled) * machine epsilon, the forward-error bound of a
#: backward-stable solve, is below MAX_ERROR_BOUND. In docs/model.md (sec. 4.4)'s conditioning table
#: the stiffness of every solve passing both checks is right to better than 1e-5 relative, and
#: the flag trips before the error reaches 1e-4.
MAX_RESIDUAL = 1.0e-6
MAX_ERROR_BOUND = 1.0e-3

_DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")

#: the plate at the lattice's free end: "clamped" translates in z only (the paper's test bench,
#: both ends held); "guided" may also translate in x and y, never rotate (the closed form's
#: joint B condition applied to the whole end).
PLATES = {"clamped": ("uz",), "guided": ("ux", "uy", "uz")}


class FrameSolveError(ArithmeticError):
    """The frame solve is numerically unreliable (residual or condition estimate too large)."""


@dataclass(frozen=True)
class FrameResult:
    """Outcome of one frame solve, with the diagnostics that say whether to trust it.

    Attributes
    ----------
    stiffness_N_per_m : float
        Axial force / axial displacement of the loaded end (whole lattice, or one segment).
    compliance_m_per_N : float
        Its inverse.
    residual : float
        ||K u - f|| / ||f|| of the reduced (constrained) system after Jacobi scaling (a unit
        diagonal, so rotations and translations weigh alike), after one refinement step.
    condition_estimate : float
        1-norm condition estimate of the Jacobi-scaled reduced stiffness (scipy onenormest).
    converged : bool
        residual < MAX_RESIDUAL and condition_estimate * eps < MAX_ERROR_BOUND.
    dofs : int
        Unknowns of the reduced system.
    elements : int
        Beam elements in the model.
    half_stiffness_N_per_m : tuple[float, float]
        Lattice only: axial force carried by the side-1 (x > 0) and side-2 (x < 0) segments of
        the middle layer gap, per unit end displacement. They sum to the whole; joints on x = 0
        pass load between the sides, so the split depends on the gap (see `half_split_range`).
    half_split_range : tuple[float, float]
        Lattice only: min and max over all gaps of the side-1 share of the axial force.
    load_eccentricity_mm : float
        Lattice only: x of the line of action of the plate's axial reaction (the resultant of
        the lattice's pull), positive toward side 1. Zero for a symmetric lattice.
    joint_translation_mm_per_N : (layers + 1, 2, 3) float, mm/N, or None
        Lattice only: displacement (x, y, z) of each joint per newton of plate force.
    joint_rotation_rad_per_N : (layers + 1, 2, 3) float, rad/N, or None
        Lattice only: rotation of each joint per newton of plate force.
    """

    stiffness_N_per_m: float
    compliance_m_per_N: float
    residual: float
    condition_estimate: float
    converged: bool
    dofs: int
    elements: int
    half_stiffness_N_per_m: tuple[float, float] = (math.nan, math.nan)
    half_split_range: tuple[float, float] = (math.nan, math.nan)
    load_eccentricity_mm: float = math.nan
    joint_translation_mm_per_N: NDArray | None = field(default=None, repr=False, compare=False)
    joint_rotation_rad_per_N: NDArray | None = field(default=None, repr=False, compare=False)

    def checked(self) -> FrameResult:
        """This result, or FrameSolveError if the solve is flagged unreliable (`converged`)."""
        if not self.converged:
            raise FrameSolveError(
                f"frame solve unreliable: residual {self.residual:.1e}, condition estimate "
                f"{self.condition_estimate:.1e} ({self.dofs} unknowns)"
            )
        return self


# --------------------------------------------------------------------------------------------
# elements and assembly


def element_stiffness_global(
    x1: NDArray,
    x2: NDArray,
    d_m: NDArray,
    E_Pa: float,
    poisson: float,
    axial_factor: float = 1.0,
    shear_flexible: bool = True,
) -> NDArray:
    """Global 12x12 stiffness matrices of straight circular Timoshenko beam elements.

    Parameters
    ----------
    x1, x2 : (ne, 3) float, m      end node positions
    d_m : (ne,) float, m           strand diameter of each element
    E_Pa, poisson : float          resin modulus and Poisson ratio
    axial_factor : float           multiplies EA (RIGID_AXIAL_FACTOR for "bending-torsion")
    shear_flexible : bool          False sets Phi = 0 (Euler-Bernoulli bending)

    Returns
    -------
    (ne, 12, 12) float, SI (N/m, N, N m), DOF order per node ux, uy, uz, rx, ry, rz.

    Notes
    -----
    Local x along the chord; the section is circular (I_y = I_z), so any perpendicular pair of
    local axes gives the same matrix. With A = pi d^2/4, I = pi d^4/64, J = 2 I,
    G = E / (2 (1 + nu)), kappa = 6 (1 + nu) / (7 + 6 nu):

    .. math:: \\Phi = 12 E I / (\\kappa G A L^2), \\quad
              k_{vv} = 12 E I / ((1 + \\Phi) L^3), \\quad
              k_{\\theta\\theta} = (4 + \\Phi) E I / ((1 + \\Phi) L)
    """
    dx = x2 - x1
    L = np.linalg.norm(dx, axis=1)
    e1 = dx / L[:, None]
    # Any perpendicular frame will do (circular section); z x e1 is never zero for a strand
    # angle below 90 deg, the rest is a fallback for a vertical chord.
    ref = np.broadcast_to(np.array([0.0, 0.0, 1.0]), e1.shape).copy()
    vertical = np.abs(e1[:, 2]) > 0.99
    ref[vertical] = (1.0, 0.0, 0.0)
    e2 = np.cross(ref, e1)
    e2 /= np.linalg.norm(e2, axis=1)[:, None]
    e3 = np.cross(e1, e2)
    lam = np.stack([e1, e2, e3], axis=1)  # (ne, 3, 3), rows = local axes in global coordinates

    A = math.pi * d_m**2 / 4.0
    I = math.pi * d_m**4 / 64.0
    G = E_Pa / (2.0 * (1.0 + poisson))
    J = 2.0 * I
    if shear_flexible:
        phi = 12.0 * E_Pa * I / (float(shear_coefficient(poisson)) * G * A * L**2)
    else:
        phi = np.zeros_like(L)
    ka = axial_factor * E_Pa * A / L
    kt = G * J / L
    b = E_Pa * I / ((1.0 + phi) * L**3)
    k12, k6 = 12.0 * b, 6.0 * L * b
    k4, k2 = (4.0 + phi) * L**2 * b, (2.0 - phi) * L**2 * b

    ne = L.size
    K = np.zeros((ne, 12, 12))

    # (row, column, value) of the upper triangle; the matrix is symmetric
    entries = (
        (0, 0, ka), (6, 6, ka), (0, 6, -ka),
        (3, 3, kt), (9, 9, kt), (3, 9, -kt),
        # bending in the local x-y plane: v (1, 7) with theta_z (5, 11)
        (1, 1, k12), (7, 7, k12), (1, 7, -k12),
        (1, 5, k6), (1, 11, k6), (7, 5, -k6), (7, 11, -k6),
        (5, 5, k4), (11, 11, k4), (5, 11, k2),
        # bending in the local x-z plane: w (2, 8) with theta_y (4, 10); opposite coupling sign
        (2, 2, k12), (8, 8, k12), (2, 8, -k12),
        (2, 4, -k6), (2, 10, -k6), (8, 4, k6), (8, 10, k6),
        (4, 4, k4), (10, 10, k4), (4, 10, k2),
    )
    for i, j, v in entries:
        K[:, i, j] = v
        K[:, j, i] = v

    # K_global = T^T K_local T with T = blockdiag(lam x 4), done 3x3 block by block.
    Kb = K.reshape(ne, 4, 3, 4, 3)
    Kg = np.einsum("eji,eajbk,ekl->eaibl", lam, Kb, lam, optimize=True)
    return Kg.reshape(ne, 12, 12)


def _element_dofs(elements: NDArray) -> NDArray:
    """(ne, 12) global DOF indices of two-node elements, 6 DOF per node."""
    base = 6 * elements[:, :, None] + np.arange(6)[None, None, :]
    return base.reshape(len(elements), 12)


def assemble(n_nodes: int, elements: NDArray, ke: NDArray) -> sp.csr_matrix:
    """Sum element matrices (ne, 12, 12) into the global sparse stiffness (6 n_nodes square)."""
    dofs = _element_dofs(elements)
    rows = np.repeat(dofs, 12, axis=1).ravel()
    cols = np.tile(dofs, (1, 12)).ravel()
    n = 6 * n_nodes
    return sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(n, n)).tocsr()


# --------------------------------------------------------------------------------------------
# constraints and solve


@dataclass(frozen=True)
class _Solution:
    K: sp.csr_matrix  # assembled, unconstrained stiffness
    u: NDArray  # full nodal displacement vector, SI
    plate_u: NDArray  # (6,) plate reference displacement/rotation
    residual: float
    condition: float
    dofs: int

    def result(self, elements: int) -> FrameResult:
        """The solve's FrameResult: the plate's axial motion under a 1 N pull, and its checks."""
        compliance = float(self.plate_u[2])
        return FrameResult(
            stiffness_N_per_m=1.0 / compliance,
            compliance_m_per_N=compliance,
            residual=self.residual,
            condition_estimate=self.condition,
            converged=_converged(self.residual, self.condition),
            dofs=self.dofs,
            elements=elements,
        )


def _constraint_map(
    nodes: NDArray, clamped: NDArray, plate_nodes: NDArray, plate_ref: NDArray,
    plate_free: tuple[str, ...],
) -> tuple[sp.csr_matrix, dict[str, int]]:
    """T with u_full = T u_reduced: clamped nodes zero, plate nodes slaved to a rigid plate.

    A plate node at offset r from the plate reference moves as u = u_p + theta_p x r,
    theta = theta_p; only the plate DOFs named in `plate_free` are unknowns, the rest are zero.
    """
    n = 6 * len(nodes)
    status = np.zeros(n, dtype=np.int8)  # 0 free, 1 clamped, 2 slave
    status[(6 * clamped[:, None] + np.arange(6)).ravel()] = 1
    status[(6 * plate_nodes[:, None] + np.arange(6)).ravel()] = 2
    free = np.flatnonzero(status == 0)
    nfree = free.size
    master = {name: nfree + i for i, name in enumerate(plate_free)}

    rows = [free]
    cols = [np.arange(nfree)]
    vals = [np.ones(nfree)]
    r = nodes[plate_nodes] - plate_ref  # (np, 3)
    base = 6 * plate_nodes
    # theta x r, component by component: (theta_y rz - theta_z ry, theta_z rx - theta_x rz,
    # theta_x ry - theta_y rx)
    coupling = {
        ("ux", "ux"): 1.0, ("uy", "uy"): 1.0, ("uz", "uz"): 1.0,
        ("rx", "rx"): 1.0, ("ry", "ry"): 1.0, ("rz", "rz"): 1.0,
        ("ux", "ry"): r[:, 2], ("ux", "rz"): -r[:, 1],
        ("uy", "rz"): r[:, 0], ("uy", "rx"): -r[:, 2],
        ("uz", "rx"): r[:, 1], ("uz", "ry"): -r[:, 0],
    }
    for (slave, mast), v in coupling.items():
        if mast not in master:
            continue
        rows.append(base + _DOF_NAMES.index(slave))
        cols.append(np.full(len(plate_nodes), master[mast]))
        vals.append(np.broadcast_to(v, (len(plate_nodes),)).astype(float))
    T = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n, nfree + len(plate_free)),
    ).tocsr()
    return T, master


def _solve(
    nodes: NDArray, elements: NDArray, ke: NDArray, clamped: NDArray, plate_nodes: NDArray,
    plate_ref: NDArray, plate_free: tuple[str, ...], force_N: float,
    estimate_condition: bool,
) -> _Solution:
    K = assemble(len(nodes), elements, ke)
    T, master = _constraint_map(nodes, clamped, plate_nodes, plate_ref, plate_free)
    Kr = (T.T @ K @ T).tocsc()
    f = np.zeros(Kr.shape[0])
    f[master["uz"]] = force_N
    # Jacobi scaling: rotations (rad) and translations (m) differ by ~1e7 in stiffness; scaling
    # to a unit diagonal keeps the factorization and the condition estimate meaningful.
    diag = Kr.diagonal()
    if np.any(diag <= 0):
        raise FrameSolveError("frame stiffness has a zero or negative diagonal: a free mechanism")
    s = 1.0 / np.sqrt(diag)
    S = sp.diags(s)
    Ks = (S @ Kr @ S).tocsc()
    try:
        lu = spla.splu(
            Ks, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError as exc:  # SuperLU reports an exactly singular matrix this way
        raise FrameSolveError(f"frame stiffness is singular ({exc})") from exc
    y = lu.solve(s * f)
    # one step of iterative refinement: cheap, and it tightens the residual check's meaning
    y += lu.solve(s * f - Ks @ y)
    ur = s * y
    residual = float(np.linalg.norm(Ks @ y - s * f) / np.linalg.norm(s * f))
    cond = math.nan
    if estimate_condition:
        inv = spla.LinearOperator(Ks.shape, matvec=lu.solve, rmatvec=lu.solve, dtype=float)
        cond = float(spla.onenormest(Ks) * spla.onenormest(inv))
    plate_u = np.zeros(6)
    for name, idx in master.items():
        plate_u[_DOF_NAMES.index(name)] = ur[idx]
    return _Solution(K, T @ ur, plate_u, residual, cond, Kr.shape[0])


def _converged(residual: float, cond: float) -> bool:
    ok = bool(residual < MAX_RESIDUAL and math.isfinite(residual))
    if not math.isnan(cond):
        ok = ok and bool(cond * np.finfo(float).eps < MAX_ERROR_BOUND)
    return ok


def _terms_options(terms: str) -> tuple[float, bool]:
    energy_terms(terms)  # a known name, or ValueError
    return (1.0, True) if terms == "full" else (RIGID_AXIAL_FACTOR, False)


def _check_positive(**values: float) -> None:
    for name, v in values.items():
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0 (got {v!r})")


def _check_geometry(radius_mm: float, alpha_deg: float, elements: int, *d_mm: float) -> None:
    _check_positive(radius_mm=radius_mm, **{f"d{i + 1}_mm": d for i, d in enumerate(d_mm)})
    if not radius_mm > max(d_mm) / 2:
        raise ValueError(f"radius_mm must exceed d/2 = {max(d_mm) / 2:g} (got {radius_mm:g})")
    if not 0.0 < alpha_deg < 90.0:
        raise ValueError(f"alpha_deg must be in (0, 90) (got {alpha_deg:g})")
    _check_elements(elements)


def _check_elements(elements: int) -> None:
    if isinstance(elements, bool) or int(elements) != elements or elements < 1:
        raise ValueError(f"elements_per_segment must be a whole number >= 1 (got {elements!r})")


# --------------------------------------------------------------------------------------------
# one segment


def segment_frame(
    d_mm: float,
    radius_mm: float,
    alpha_deg: float,
    E_Pa: float,
    poisson: float,
    elements: int = DEFAULT_ELEMENTS_PER_SEGMENT,
    terms: str = "full",
    estimate_condition: bool = True,
) -> FrameResult:
    """One quarter-turn segment under the closed form's boundary conditions, by frame FE.

    Centreline (R cos phi, R sin phi, R tan(alpha) phi), phi in [0, pi/2], `elements` chords.
    Joint A (phi = 0) clamped; joint B (phi = pi/2) may not rotate, translates freely in x and
    y with no force, and carries the axial force P in z (model/stiffness.py's conditions).

    Returns
    -------
    FrameResult; its compliance_m_per_N is Delta / P, comparable to
    dasper.model.stiffness.segment_compliance_m_per_N with the same `terms`.
    """
    _check_geometry(radius_mm, alpha_deg, elements, d_mm)
    _check_positive(E_Pa=E_Pa)
    if not 0.0 <= poisson < 0.5:
        raise ValueError(f"poisson must be in [0, 0.5) (got {poisson!r})")
    axial_factor, shear = _terms_options(terms)
    R = radius_mm * MM
    c = R * math.tan(math.radians(alpha_deg))
    phi = np.linspace(0.0, math.pi / 2, int(elements) + 1)
    nodes = np.column_stack([R * np.cos(phi), R * np.sin(phi), c * phi])
    el = np.column_stack([np.arange(elements), np.arange(1, elements + 1)])
    ke = element_stiffness_global(
        nodes[el[:, 0]], nodes[el[:, 1]], np.full(int(elements), d_mm * MM), E_Pa, poisson,
        axial_factor, shear,
    )
    sol = _solve(
        nodes, el, ke, np.array([0]), np.array([int(elements)]), nodes[-1],
        ("ux", "uy", "uz"), 1.0, estimate_condition,
    )
    return sol.result(int(elements))


# --------------------------------------------------------------------------------------------
# the whole lattice


@dataclass(frozen=True)
class LatticeMesh:
    """Frame mesh of the quad-helix: nodes, chord elements, and what each element belongs to.

    Attributes
    ----------
    nodes : (nn, 3) float, m
    elements : (ne, 2) int           node indices, node 2 above node 1 (z increases)
    diameter_m : (ne,) float, m
    segment : (ne,) int              segment index of each element
    segment_gap : (ns,) int          layer gap k of each segment (between z = k h and (k+1) h)
    segment_side : (ns,) int         1 for x > 0, 2 for x < 0
    joints : (layers + 1, 2) int     node index of the two joints of each layer
    """

    nodes: NDArray
    elements: NDArray
    diameter_m: NDArray
    segment: NDArray
    segment_gap: NDArray
    segment_side: NDArray
    joints: NDArray


#: the four strands as (hand, phase): phi(z) = phase + hand * z / c
STRAND_SET = ((1, 0.0), (1, math.pi), (-1, 0.0), (-1, math.pi))


def lattice_mesh(
    d1_mm: float,
    d2_mm: float,
    radius_mm: float,
    alpha_deg: float,
    layers: int,
    elements_per_segment: int = DEFAULT_ELEMENTS_PER_SEGMENT,
) -> LatticeMesh:
    """Chord mesh of all four strands with fused joints (shared nodes) at every crossing.

    Layer k (z = k h, h = (pi/2) R tan alpha) holds two joints, at phi = k pi/2 and
    k pi/2 + pi; each joins one right- and one left-handed strand. The end layers (k = 0 and
    k = n) are where the strands start and stop: their two joints join two segment ends each
    instead of four. Segments with cos(phi_mid) > 0 lie in x > 0 and get d1, the others d2.
    """
    R = radius_mm * MM
    c = R * math.tan(math.radians(alpha_deg))
    h = 0.5 * math.pi * c
    n, N = int(layers), int(elements_per_segment)
    # joint nodes first: index 2 k + j for layer k, joint j (phi = k pi/2 + j pi)
    k = np.arange(n + 1)
    jphi = np.stack([k * math.pi / 2, k * math.pi / 2 + math.pi], axis=1)
    joint_xyz = np.stack(
        [R * np.cos(jphi), R * np.sin(jphi), np.broadcast_to((k * h)[:, None], jphi.shape)],
        axis=-1,
    ).reshape(-1, 3)
    joints = np.arange(2 * (n + 1)).reshape(n + 1, 2)

    hand = np.array([s[0] for s in STRAND_SET], dtype=float)
    phase = np.array([s[1] for s in STRAND_SET])
    # segments indexed (gap k, strand s) -> 4 k + s
    gap_grid, strand_grid = np.meshgrid(np.arange(n), np.arange(4), indexing="ij")
    gk, st = gap_grid.ravel(), strand_grid.ravel()
    ns = gk.size

    def joint_of(layer: NDArray, phi: NDArray) -> NDArray:
        j = np.rint(np.mod(phi - layer * math.pi / 2, 2 * math.pi) / math.pi).astype(int) % 2
        return joints[layer, j]

    phi0 = phase[st] + hand[st] * gk * math.pi / 2
    phi1 = phi0 + hand[st] * math.pi / 2
    start = joint_of(gk, phi0)
    end = joint_of(gk + 1, phi1)

    # interior nodes of each segment, N - 1 of them, after the joints
    t = np.arange(1, N) / N
    iphi = phi0[:, None] + (phi1 - phi0)[:, None] * t[None, :]
    iz = (gk[:, None] + t[None, :]) * h
    inner_xyz = np.stack([R * np.cos(iphi), R * np.sin(iphi), iz], axis=-1).reshape(-1, 3)
    first_inner = joint_xyz.shape[0]
    inner = first_inner + np.arange(ns * (N - 1)).reshape(ns, N - 1)
    chain = np.concatenate([start[:, None], inner, end[:, None]], axis=1)  # (ns, N + 1)
    elements = np.stack([chain[:, :-1], chain[:, 1:]], axis=-1).reshape(-1, 2)
    segment = np.repeat(np.arange(ns), N)
    side = np.where(np.cos(0.5 * (phi0 + phi1)) > 0, 1, 2)
    diameter = np.where(side == 1, d1_mm, d2_mm)[segment] * MM
    return LatticeMesh(
        nodes=np.concatenate([joint_xyz, inner_xyz]),
        elements=elements,
        diameter_m=diameter,
        segment=segment,
        segment_gap=gk,
        segment_side=side,
        joints=joints,
    )


def lattice_frame(
    geometry: LatticeGeometry,
    material: Material | str = DEFAULT_RESIN,
    elements_per_segment: int = DEFAULT_ELEMENTS_PER_SEGMENT,
    terms: str = "full",
    plate: str = "clamped",
    estimate_condition: bool = True,
) -> FrameResult:
    """Axial stiffness of the whole quad-helix lattice by frame FE, with its diagnostics.

    Boundary conditions: the two joints of layer 0 (z = 0) are clamped (all six DOF). The two
    joints of layer n (z = n h) are rigidly attached to a plate; with plate="clamped" the plate
    translates in z only (the paper's test bench, which grips both ends), with plate="guided"
    it may also translate in x and y but never rotate. The plate is pulled by an axial force;
    the stiffness is force / plate displacement. Every strand end sits in an end joint, so the
    strands start and stop at the clamp and at the plate: no free strand ends.

    Parameters
    ----------
    geometry : LatticeGeometry   d1 (side 1, x > 0), d2 (side 2, x < 0), R, alpha, n layer gaps
    material : Material or name  resin (E, Poisson ratio)
    elements_per_segment : int   chords per quarter-turn segment
    terms : "full" or "bending-torsion"  as dasper.model.stiffness; the latter stiffens EA by
                                 RIGID_AXIAL_FACTOR and drops shear flexibility
    plate : "clamped" or "guided"

    Returns
    -------
    FrameResult with stiffness, half split, load eccentricity, residual, condition estimate.
    """
    g = geometry  # checked itself (LatticeGeometry)
    _check_elements(elements_per_segment)
    if plate not in PLATES:
        raise ValueError(f"plate must be one of {sorted(PLATES)} (got {plate!r})")
    mat = resolve_material(material)
    axial_factor, shear = _terms_options(terms)
    mesh = lattice_mesh(g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers,
                        elements_per_segment)
    el = mesh.elements
    ke = element_stiffness_global(
        mesh.nodes[el[:, 0]], mesh.nodes[el[:, 1]], mesh.diameter_m, mat.E_Pa, mat.poisson,
        axial_factor, shear,
    )
    n = g.layers
    top = mesh.joints[n]
    z_top = mesh.nodes[top[0], 2]
    sol = _solve(
        mesh.nodes, el, ke, mesh.joints[0], top, np.array([0.0, 0.0, z_top]), PLATES[plate],
        1.0, estimate_condition,
    )
    uz = float(sol.plate_u[2])

    # Axial force carried by each segment: element end forces f_e = K_e u_e; node 2 is the
    # upper end, so f_e[8] is the tension's z-component. Interior nodes are unloaded, so it is
    # the same for every element of a segment: take the first.
    first = np.flatnonzero(np.r_[True, mesh.segment[1:] != mesh.segment[:-1]])
    dofs = _element_dofs(el[first])
    fz = np.einsum("ej,ej->e", ke[first, 8, :], sol.u[dofs])
    side1 = np.bincount(
        mesh.segment_gap, weights=np.where(mesh.segment_side == 1, fz, 0.0), minlength=n
    )
    total = np.bincount(mesh.segment_gap, weights=fz, minlength=n)
    share = side1 / total
    mid = n // 2
    halves = (float(side1[mid] / uz), float((total[mid] - side1[mid]) / uz))

    # Plate reaction: forces and moments the top joints need, summed about the plate centre.
    reac = (sol.K @ sol.u).reshape(-1, 6)[top]
    arm = mesh.nodes[top] - np.array([0.0, 0.0, z_top])
    force = reac[:, :3].sum(axis=0)
    moment = (np.cross(arm, reac[:, :3]) + reac[:, 3:]).sum(axis=0)
    eccentricity_mm = float(-moment[1] / force[2]) / MM
    joint_u = sol.u.reshape(-1, 6)[mesh.joints]  # (n + 1, 2, 6) per newton of plate force

    return dataclasses.replace(
        sol.result(len(el)),
        half_stiffness_N_per_m=halves,
        half_split_range=(float(share.min()), float(share.max())),
        load_eccentricity_mm=eccentricity_mm,
        joint_translation_mm_per_N=joint_u[..., :3] / MM,
        joint_rotation_rad_per_N=joint_u[..., 3:],
    )


def richardson_stiffness(k_coarse: float, k_fine: float, refinement: float = 2.0) -> float:
    """Remove the O(1/N^2) chord error from two frame stiffnesses at N and refinement * N.

    The chord error of the compliance is c / N^2 to leading order (docs/model.md (sec. 4.2)), so

    .. math:: C_\\infty \\approx (r^2 C_{rN} - C_N) / (r^2 - 1), \\quad K = 1 / C
    """
    r2 = refinement**2
    return 1.0 / ((r2 / k_fine - 1.0 / k_coarse) / (r2 - 1.0))
