"""Solid finite-element reference for the lattice's axial stiffness (docs/solid.md).

Linear-elastic tetrahedra (P1 or P2, scikit-fem) on a TetGen mesh of the printed solid, loaded
as on the paper's test bench: the z = z_min face clamped, the z = z_max face moved by a rigid
plate (one axial displacement, no lateral motion). The solid's surface comes in as arrays from
the caller (a `SurfaceBuilder`, e.g. `dasper.cad.lattice.solid_surface`): model knows no geometry
library. Needs the optional extra ``fem``; every heavy import is inside a function, so
``import model`` works without it.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import DEFAULT_RESIN, Material
from dasper.model.geometry import LatticeGeometry
from dasper.model.progress import Progress, Step, emit
from dasper.model.stiffness import lattice_stiffness_N_per_m, resolve_material

#: Builds a lattice's closed, outward-wound surface with no edge longer than the mesh size:
#: (geometry, mesh_size_mm) -> (vertices (nv, 3) float mm, faces (nf, 3) int). The layer above
#: model supplies it (dasper.cad.lattice.solid_surface), so model imports no geometry library.
SurfaceBuilder = Callable[[LatticeGeometry, float], tuple[NDArray, NDArray]]

#: regular-tetrahedron volume per cubed edge, 1 / (6 sqrt 2): turns a target edge length into
#: TetGen's maximum-volume constraint
_TET_VOLUME_PER_EDGE3 = 1.0 / (6.0 * math.sqrt(2.0))
#: elements per assembly chunk: bounds the COO triplets scikit-fem builds (P2 vector tets have
#: 30 x 30 entries each, so 20k elements ~ 18 M triplets ~ 0.4 GB) independent of mesh size
_ASSEMBLY_CHUNK = 20_000
#: below this many free dofs a sparse direct solve is faster than building an AMG hierarchy
_DIRECT_SOLVE_MAX_DOFS = 30_000
#: up to this many free dofs a failed AMG-CG solve is retried directly (SuperLU: ~60 s and a
#: few GB at 130k dofs, measured); beyond it the failure is reported (converged=False)
_DIRECT_FALLBACK_MAX_DOFS = 200_000
#: CG iterations before AMG counts as failed: converged solves took 24..105 (docs/solid.md)
_CG_MAXITER = 500


class SolidMeshError(RuntimeError):
    """TetGen could not mesh the solid (self-intersecting or tangent surfaces, slivers)."""


class SolidSolveError(ArithmeticError):
    """The linear solve did not reach its residual tolerance."""


@dataclass(frozen=True)
class SolidResult:
    """Axial stiffness of one solid FE solve, with what it cost and whether it is trustworthy.

    Attributes
    ----------
    stiffness_N_per_m : float, N/m     reaction force on the moving plate over its displacement
    dofs : int                         unknowns of the assembled system (before the BCs)
    runtime_s : float, s               wall time: meshing + assembly + solve
    peak_memory_MB : float, MB         peak resident set size of the process during the call
    converged : bool                   residual below tolerance and the two end reactions balance
    residual : float                   relative residual |b - A x| / |b| of the reduced system
    reaction_balance : float           |F_top + F_bottom| / |F_top|: equilibrium of the solution
    order : int                        element order, 1 or 2
    mesh_size_mm : float, mm           target tetrahedron edge length
    elements, nodes : int              mesh size actually produced by TetGen
    solver : str                       "direct", "amg-cg" or "amg-cg failed, direct"
    iterations : int                   CG iterations (0 for the direct solve)
    timings_s : dict                   wall time per phase: "mesh", "assemble", "solve"
    layer_compliance_m_per_N : tuple   compliance of each layer gap between the joint planes
                                       z = k h (k = 0..n): 2 U_k / F^2 from the strain energy
                                       U_k of the elements whose centroids lie in the gap
    plate_force_N : float, N           the plate's reaction for a 1 mm plate motion
    mesher : str                       TetGen's switches: "-pq", or "-pqY (retry)" where the
                                       first try failed (kept surface: ~2.5 % stiffer)
    """

    stiffness_N_per_m: float
    dofs: int
    runtime_s: float
    peak_memory_MB: float
    converged: bool
    residual: float
    reaction_balance: float
    order: int
    mesh_size_mm: float
    elements: int
    nodes: int
    solver: str
    iterations: int
    timings_s: dict[str, float] = field(default_factory=dict)
    layer_compliance_m_per_N: tuple[float, ...] = ()
    plate_force_N: float = math.nan
    mesher: str = "tetgen -pq"

    def interior_segment_compliance_m_per_N(self, period: int = 1) -> float:
        """Per-segment compliance of the middle layer gap(s): see interior_segment_compliance."""
        return interior_segment_compliance_m_per_N(self.layer_compliance_m_per_N, period)


def interior_segment_compliance_m_per_N(layer_compliance_m_per_N: Sequence[float],
                                        period: int = 1) -> float:
    """Per-segment compliance (4 x the layer's: four segments share a layer's load) of the
    middle layer gap(s), the ones farthest from the collars' end effects.

    With d1 = d2 interior gaps are congruent (a quarter-turn screw maps each onto the next)
    and hold equal energy away from the ends: the middle gap, or the middle two (period 1).
    With d1 != d2 the thick side alternates between the gaps' two strand pairs, so only pairs
    of gaps repeat (period 2; measured on DAS-PER A at 7 layers: middle gaps 0.00555, 0.00522,
    0.00557 m/N): the middle pair, or for an odd count the mean of the two overlapping middle
    pairs.
    """
    c = np.asarray(layer_compliance_m_per_N, dtype=float)
    if c.size == 0:
        return math.nan
    if period not in (1, 2):
        raise ValueError(f"period must be 1 or 2 gaps (got {period!r})")
    m = c.size // 2
    if period == 2 and c.size % 2 == 1 and c.size >= 3:
        return float(4.0 * (c[m - 1] + 2.0 * c[m] + c[m + 1]) / 4.0)
    mid = c[(c.size - 1) // 2: c.size // 2 + 1]
    return float(4.0 * mid.mean())


# --------------------------------------------------------------------------------------------
# measuring


class _PeakRSS:
    """Samples the process's resident set size in a thread: the peak during a `with` block.

    TetGen and the sparse solvers allocate outside Python, so tracemalloc would miss most of it.
    """

    def __init__(self, interval_s: float = 0.02) -> None:
        self.interval_s = interval_s
        self.peak_bytes = 0
        self._stop = threading.Event()
        self._page = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096

    def _rss(self) -> int:
        try:
            with open("/proc/self/statm") as fh:
                return int(fh.read().split()[1]) * self._page
        except OSError:  # not Linux: fall back on the lifetime peak
            import resource

            return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            self.peak_bytes = max(self.peak_bytes, self._rss())

    def __enter__(self) -> _PeakRSS:
        self.peak_bytes = self._rss()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak_bytes = max(self.peak_bytes, self._rss())


# --------------------------------------------------------------------------------------------
# meshing


def _weld(vertices: NDArray, faces: NDArray, tol: float) -> tuple[NDArray, NDArray]:
    """Merge coincident vertices and drop faces that collapse.

    manifold keeps geometrically coincident vertices topologically distinct;
    TetGen sees them as duplicate points of a piecewise-linear complex and refuses or slivers.
    """
    key = np.round(vertices / tol).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    v = vertices[first]
    f = inverse.reshape(-1)[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    return v, f[keep]


def tet_mesh(
    vertices: ArrayLike,
    faces: ArrayLike,
    mesh_size_mm: float,
    label: str = "solid",
    min_ratio: float = 2.0,
    report: dict | None = None,
) -> tuple[NDArray, NDArray]:
    """Tetrahedralize a closed triangle surface with TetGen (constrained Delaunay + quality).

    Parameters
    ----------
    vertices : (nv, 3) float, mm    surface vertices
    faces : (nf, 3) int             outward-wound triangles
    mesh_size_mm : float, mm        target edge length; the surface should already be split to it
    label : str                     names the geometry in error messages
    min_ratio : float               TetGen's radius-edge quality bound (its -q switch)
    report : dict, optional         receives "mesher": the TetGen switches that succeeded

    Returns
    -------
    nodes : (nn, 3) float, mm; tets : (ne, 4) int

    Raises
    ------
    SolidMeshError
        TetGen failed (typically self-intersecting or tangent input faces, such as
        tangent joint spheres), or returned an empty or inverted mesh.
    """
    import tetgen

    if not mesh_size_mm > 0:
        raise ValueError(f"mesh_size_mm must be > 0 (got {mesh_size_mm!r})")
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    scale = float(np.ptp(v, axis=0).max()) if len(v) else 1.0
    v, f = _weld(v, f, 1e-7 * scale)
    nodes = tets = None
    errors = []
    # TetGen's quality refinement may split boundary segments, and it fails inside
    # split_segment where strands cross at a shallow angle (measured: alpha 7..8 deg, d 0.6..0.8,
    # R 10). The surface is already split to the mesh size, so a retry that keeps it as it is
    # (-Y) loses little (measured +2.5 % in K, below); the first attempt stays the plain one so
    # earlier meshes are unchanged.
    for preserve_surface in (False, True):
        try:
            tg = tetgen.TetGen(v, f.astype(np.int32))
            # TetGen writes _skipped.node/.face into the working directory when it finds
            # intersecting faces: keep them out of the user's tree
            with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
                nodes, tets, *_ = tg.tetrahedralize(
                    quality=True,
                    minratio=min_ratio,
                    maxvolume=_TET_VOLUME_PER_EDGE3 * mesh_size_mm**3,
                    steinerleft=-1,
                    nobisect=preserve_surface,
                    quiet=True,
                    nowarning=True,
                )
            if report is not None:
                # measured on a 2-layer lattice: the -Y mesh is coarser at the surface and
                # 2.5 % stiffer (P2, h 0.4 mm), so the result says which mesher it had
                report["mesher"] = "tetgen -pqY (retry)" if preserve_surface else "tetgen -pq"
            break
        except Exception as exc:  # TetGen raises RuntimeError with its own code per failure
            errors.append(f"{'-Y retry' if preserve_surface else 'first try'}: {exc}")
            if "split_segment" not in str(exc):
                # only that failure is the refinement's; -Y on self-intersecting input
                # crashes TetGen (a segfault, measured on two overlapping cubes)
                break
    if nodes is None:
        raise SolidMeshError(
            f"TetGen could not mesh {label} at mesh_size_mm {mesh_size_mm:g} "
            f"({'; '.join(errors)}). Self-intersecting or tangent surfaces (e.g. joint spheres "
            "tangent to strands) or strands thinner than the mesh can resolve are the usual "
            "causes."
        )
    nodes = np.asarray(nodes, dtype=float)
    tets = np.asarray(tets, dtype=np.int64)
    if len(tets) == 0:
        raise SolidMeshError(f"TetGen returned no tetrahedra for {label}")
    vol = _tet_volumes(nodes, tets)
    if np.any(vol <= 0):
        raise SolidMeshError(
            f"TetGen returned {int(np.sum(vol <= 0))} inverted or flat tetrahedra for {label}"
        )
    return nodes, tets


def _tet_volumes(nodes: NDArray, tets: NDArray) -> NDArray:
    a, b, c, d = (nodes[tets[:, i]] for i in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


# --------------------------------------------------------------------------------------------
# FE solve


def _component_of_dofs(basis) -> NDArray:
    """Displacement component (0, 1, 2) of every dof of a vector Lagrange basis."""
    comp = np.empty(basis.N, dtype=np.int64)
    for dofs in (basis.nodal_dofs, basis.edge_dofs, basis.facet_dofs, basis.interior_dofs):
        if dofs.size:
            for i in range(3):
                comp[dofs[i]] = i
    return comp


def _rigid_body_modes(xyz: NDArray, comp: NDArray) -> NDArray:
    """The six rigid-body displacement fields at the dofs: AMG's near-nullspace for elasticity."""
    x = xyz - xyz.mean(axis=1, keepdims=True)
    B = np.zeros((len(comp), 6))
    for i in range(3):
        B[comp == i, i] = 1.0
    # rotations about z, x, y: (-y, x, 0), (0, -z, y), (z, 0, -x)
    for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        B[comp == i, 3 + k] = -x[j, comp == i]
        B[comp == j, 3 + k] = x[i, comp == j]
    return B


def _element_matrices(mesh, element, E_MPa: float, poisson: float, order: int):
    """Yield (basis, element dofs (ndofs_local, ne_chunk), element matrices (ne_chunk, nl, nl))
    per chunk of _ASSEMBLY_CHUNK elements, for isotropic linear elasticity.

    scikit-fem numbers the dofs and evaluates the shape-function gradients; the element
    matrices are then one batched product per chunk,
    K_e[i, j] = sum_q w_q (lambda tr(eps_i) tr(eps_j) + 2 mu eps_i : eps_j), which is ~10x faster
    than evaluating a BilinearForm per dof pair (measured on P2: docs/solid.md) and gives the
    same matrix (tests/test_solid.py checks it against skfem.asm); chunking bounds the memory.
    """
    from skfem import Basis

    lam = E_MPa * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson))
    mu = E_MPa / (2.0 * (1.0 + poisson))
    # gradients are of degree order-1, so the stiffness integrand is of degree 2(order-1):
    # exact on affine tetrahedra with this quadrature
    intorder = max(1, 2 * (order - 1))
    basis = Basis(mesh, element, intorder=intorder)
    ne = mesh.t.shape[1]
    for start in range(0, ne, _ASSEMBLY_CHUNK):
        idx = np.arange(start, min(start + _ASSEMBLY_CHUNK, ne))
        part = Basis(mesh, element, intorder=intorder, elements=idx)
        # (ndofs_local, 3, 3, ne, nq): displacement gradient of every local shape function
        g = np.stack([phi[0].grad for phi in part.basis])
        w = np.sqrt(part.dx)[None]  # (1, ne, nq): sqrt of quadrature weight times |J|
        r2 = math.sqrt(2.0)
        # strains in Voigt form scaled so that a plain dot product is eps_i : eps_j
        voigt = np.stack([
            g[:, 0, 0], g[:, 1, 1], g[:, 2, 2],
            (g[:, 0, 1] + g[:, 1, 0]) / r2, (g[:, 1, 2] + g[:, 2, 1]) / r2,
            (g[:, 0, 2] + g[:, 2, 0]) / r2,
        ], axis=1) * w[:, None]  # (ndofs_local, 6, ne, nq)
        tr = voigt[:, 0] + voigt[:, 1] + voigt[:, 2]  # (ndofs_local, ne, nq)
        X = voigt.transpose(2, 0, 1, 3).reshape(len(idx), g.shape[0], -1)
        T = tr.transpose(1, 0, 2)
        ke = 2.0 * mu * (X @ X.transpose(0, 2, 1)) + lam * (T @ T.transpose(0, 2, 1))
        yield basis, part.element_dofs, ke


def _assemble(mesh, element, E_MPa: float, poisson: float, order: int):
    """Global stiffness (CSR, N/mm with E in MPa and lengths in mm) and the basis."""
    from scipy.sparse import coo_matrix

    K = None
    for basis, dofs, ke in _element_matrices(mesh, element, E_MPa, poisson, order):
        rows = np.broadcast_to(dofs.T[:, :, None], ke.shape).ravel()
        cols = np.broadcast_to(dofs.T[:, None, :], ke.shape).ravel()
        chunk = coo_matrix((ke.ravel(), (rows, cols)), shape=(basis.N, basis.N)).tocsr()
        K = chunk if K is None else K + chunk
    return basis, K


def _element_energies(mesh, element, E_MPa: float, poisson: float, order: int,
                      u: NDArray) -> NDArray:
    """Strain energy 0.5 u_e . K_e u_e of every element (N mm for u in mm)."""
    parts = []
    for _basis, dofs, ke in _element_matrices(mesh, element, E_MPa, poisson, order):
        ue = u[dofs.T]  # (ne_chunk, nl)
        parts.append(0.5 * np.einsum("ei,eij,ej->e", ue, ke, ue))
    return np.concatenate(parts)


def _assemble_reference(mesh, element, E_MPa: float, poisson: float, order: int):
    """The same matrix by scikit-fem's own BilinearForm (slow; for the tests)."""
    from skfem import Basis, asm
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    basis = Basis(mesh, element, intorder=max(1, 2 * (order - 1)))
    return basis, asm(linear_elasticity(*lame_parameters(E_MPa, poisson)), basis).tocsr()


def _amg_cg(A, b, xyz, comp, rtol: float, smooth: str, blocks: bool = True,
            progress: Progress | None = None) -> tuple[NDArray, int, bool, bool]:
    """CG preconditioned by smoothed-aggregation AMG.

    Returns (x, iterations, reached tolerance, matrix found indefinite). CG aborts when it
    meets p.A p < 0: the reduced stiffness of a valid, fully supported mesh is positive
    definite, so that means a rigid-body mode the supports leave free (round-off then gives
    either sign) or degenerate elements; no solve of that matrix can be trusted.
    """
    import warnings

    import pyamg

    B = _rigid_body_modes(xyz, comp)
    # 3x3 node blocks (skfem interleaves x, y, z per node and per edge; the BCs remove
    # whole blocks) let aggregation see nodes; energy-minimizing prolongation halves the CG
    # iterations on a strand (measured: docs/solid.md)
    blocked = blocks and bool(np.all(comp == np.arange(comp.size) % 3))
    ml = pyamg.smoothed_aggregation_solver(
        A.tobsr(blocksize=(3, 3)) if blocked else A,
        B=B,
        symmetry="hermitian",
        smooth=smooth,
        max_coarse=500,
        coarse_solver="splu" if blocked else "pinv",
    )
    residuals: list[float] = []
    with warnings.catch_warnings(record=True) as caught:
        # pyamg warns and stops when CG meets p.A p < 0: recorded, and reported as a failure
        warnings.simplefilter("always", UserWarning)
        x = ml.solve(b, tol=rtol, accel="cg", maxiter=_CG_MAXITER, residuals=residuals,
                     callback=None if progress is None else
                     lambda _x: _cg_step(progress, residuals, rtol))
    indefinite = any("Indefinite matrix" in str(w.message) for w in caught)
    bn = float(np.linalg.norm(b))
    ok = bn == 0 or float(np.linalg.norm(b - A @ x)) <= 10 * rtol * bn
    return x, len(residuals) - 1, ok, indefinite


def _cg_step(progress: Progress, residuals: list[float], rtol: float) -> None:
    """CG's progress as the decades of its residual won: log(r0 / r) of log(1 / rtol)
    (CG's iteration count is not known ahead, its convergence about geometric)."""
    if len(residuals) >= 2 and residuals[0] > 0 and residuals[-1] > 0:
        decades = math.log10(residuals[0] / residuals[-1])
        progress(Step("solid FE: CG solve", decades, -math.log10(rtol)))


def axial_stiffness_of_tets(
    nodes: ArrayLike,
    tets: ArrayLike,
    E_Pa: float,
    poisson: float,
    order: int = 2,
    rtol: float = 1e-8,
    end_tol_mm: float | None = None,
    plate_motion: ArrayLike = (0.0, 0.0, 1.0),
    planes_z_mm: ArrayLike = (),
    progress: Progress | None = None,
) -> dict:
    """Clamp the z_min face, move the z_max face by a rigid plate, return the reaction.

    The plate moves by delta in z and not at all in x, y (a rigid plate guided in z, as on the
    paper's test bench), so prescribing u = (0, 0, delta) on every dof of the face is exact for
    it; the plate's force is the sum of the z-reactions there, K = F / delta. `plate_motion`
    (unit vector) moves the plate in another direction instead, K = F . m / delta (a sideways
    plate makes a guided cantilever: the bending check in tests/test_solid.py).

    `planes_z_mm` (ascending): also return the compliance 2 U_k / F^2 of the solid between
    consecutive planes ("layer_compliance_m_per_N"), U_k the strain energy of the elements
    whose centroids lie between them: the layers are in series, so the interior ones give the
    lattice's compliance away from its ends.

    Returns a dict: stiffness_N_per_m, dofs, residual, reaction_balance, solver, iterations,
    timings_s (assemble, solve), converged, layer_compliance_m_per_N, plate_force_N.
    """
    from scipy.sparse.linalg import spsolve
    from skfem import ElementTetP1, ElementTetP2, ElementVector, MeshTet

    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2 (got {order!r})")
    p = np.asarray(nodes, dtype=float)
    t = np.asarray(tets, dtype=np.int64)
    z_lo, z_hi = float(p[:, 2].min()), float(p[:, 2].max())
    tol = 1e-6 * (z_hi - z_lo) if end_tol_mm is None else end_tol_mm
    mesh = MeshTet(p.T.copy(), t.T.copy())
    element = ElementVector(ElementTetP1() if order == 1 else ElementTetP2())
    E_MPa = E_Pa * 1e-6  # mm, N, MPa inside: K in N/mm

    t0 = time.perf_counter()
    emit(progress, Step("solid FE: assemble", 0, 1))
    basis, K = _assemble(mesh, element, E_MPa, poisson, order)
    emit(progress, Step("solid FE: assemble", 1, 1))
    t_asm = time.perf_counter() - t0

    xyz = basis.doflocs
    comp = _component_of_dofs(basis)
    bottom = np.flatnonzero(xyz[2] <= z_lo + tol)
    top = np.flatnonzero(xyz[2] >= z_hi - tol)
    if bottom.size == 0 or top.size == 0:
        raise ValueError("the solid has no end faces at z_min and z_max to clamp and load")
    for name, dofs in (("z_min", bottom), ("z_max", top)):
        # a face that is only a point or a line leaves a rigid-body rotation free: a singular
        # matrix (measured: strand tips that reached past a shortened collar, now cut flush)
        xy = xyz[:2, dofs] - xyz[:2, dofs].mean(axis=1, keepdims=True)
        spread = np.linalg.svd(xy, compute_uv=False) / math.sqrt(dofs.size)
        if spread.size < 2 or spread[1] < 1e-3 * (z_hi - z_lo):
            raise ValueError(
                f"the solid's {name} face is a point or a line (in-plane spread "
                f"{spread[-1]:.2g} mm): clamping it leaves a rigid-body mode"
            )
    delta = 1.0  # mm; the problem is linear, so any value gives the same K
    motion = np.asarray(plate_motion, dtype=float)
    if motion.shape != (3,) or not np.isclose(np.linalg.norm(motion), 1.0):
        raise ValueError(f"plate_motion must be a unit 3-vector (got {plate_motion!r})")
    u = np.zeros(basis.N)
    for i in range(3):
        u[top[comp[top] == i]] = motion[i] * delta
    fixed = np.zeros(basis.N, dtype=bool)
    fixed[bottom] = True
    fixed[top] = True
    free = np.flatnonzero(~fixed)

    t0 = time.perf_counter()
    A = K[free][:, free].tocsr()
    b = -(K[free] @ u)
    iterations = 0
    if free.size <= _DIRECT_SOLVE_MAX_DOFS:
        solver = "direct"
        x = spsolve(A.tocsc(), b)
    else:
        solver = "amg-cg"
        x, iterations, ok, indefinite = _amg_cg(A, b, xyz[:, free], comp[free], rtol,
                                                smooth="energy", progress=progress)
        if not ok and not indefinite:
            # retry with a plainer hierarchy: point (not block) smoothing, Jacobi prolongation
            solver = "amg-cg (point, jacobi)"
            x, more, ok, indefinite = _amg_cg(A, b, xyz[:, free], comp[free], rtol,
                                              smooth="jacobi", blocks=False, progress=progress)
            iterations += more
        if indefinite:
            # met on the d 1.66 mm Table II lattice and on R 10, alpha 10, d 2 while their
            # strand tips reached past the collars: a result that balances its reactions but
            # comes from a matrix that is not positive definite
            solver += " (stiffness matrix indefinite: a free rigid-body mode or bad elements)"
            ok = False
        if not ok and not indefinite and free.size <= _DIRECT_FALLBACK_MAX_DOFS:
            # aggregation can fail on a strand only a few elements thick (measured: an
            # 8-sided strand stalled at residual 6e-2); a direct solve is still affordable
            solver = "amg-cg failed, direct"
            x = spsolve(A.tocsc(), b)
    u[free] = x
    t_solve = time.perf_counter() - t0

    bnorm = float(np.linalg.norm(b))
    residual = float(np.linalg.norm(b - A @ x) / bnorm) if bnorm > 0 else 0.0
    f = K @ u  # reactions live on the prescribed dofs; the free rows are the residual
    f_top = float(sum(motion[i] * f[top[comp[top] == i]].sum() for i in range(3)))
    f_bottom = float(sum(motion[i] * f[bottom[comp[bottom] == i]].sum() for i in range(3)))
    balance = abs(f_top + f_bottom) / abs(f_top) if f_top != 0 else math.inf
    # the end reactions balance to ~ residual * sqrt(dofs); 1e-4 is far inside the 1 % target
    converged = bool(residual <= 10 * rtol and balance <= 1e-4 and f_top > 0
                     and "indefinite" not in solver)
    layers: tuple[float, ...] = ()
    planes = np.asarray(planes_z_mm, dtype=float).ravel()
    if planes.size >= 2 and f_top > 0:
        energy = _element_energies(mesh, element, E_MPa, poisson, order, u)
        centroid_z = p[t, 2].mean(axis=1)
        gap = np.searchsorted(planes, centroid_z, side="right") - 1
        inside = (gap >= 0) & (gap < planes.size - 1)
        per_gap = np.bincount(gap[inside], weights=energy[inside], minlength=planes.size - 1)
        # U in N mm, F in N: 2 U / F^2 in mm/N
        layers = tuple(float(v) for v in 2.0 * per_gap / f_top**2 * 1e-3)
    return {
        "layer_compliance_m_per_N": layers,
        "plate_force_N": f_top,
        "stiffness_N_per_m": f_top / delta * 1e3,  # N/mm -> N/m
        "dofs": int(basis.N),
        "residual": residual,
        "reaction_balance": balance,
        "solver": solver,
        "iterations": iterations,
        "timings_s": {"assemble": t_asm, "solve": t_solve},
        "converged": converged,
    }


#: TetGen's wall time per surface triangle, s, at the default quality bound: 1.30 s for the
#: 2-layer test lattice (R 3, alpha 30, d 0.8, h 0.4 mm: 10.9k surface triangles, 44k tets) on
#: a 2-core machine at load 2; only the progress bar's estimate uses it
TETGEN_S_PER_SURFACE_TRIANGLE = 1.2e-4


def tetgen_estimate_s(surface_triangles: int) -> float:
    """TetGen's expected wall time for a surface of this many triangles (the surface is split
    to the mesh size, so its triangle count already carries the mesh size)."""
    return TETGEN_S_PER_SURFACE_TRIANGLE * surface_triangles


def solid_stiffness_of_surface(
    vertices: ArrayLike,
    faces: ArrayLike,
    material: Material | str = DEFAULT_RESIN,
    mesh_size_mm: float = 0.3,
    order: int = 2,
    rtol: float = 1e-8,
    label: str = "solid",
    check: bool = False,
    planes_z_mm: ArrayLike = (),
    progress: Progress | None = None,
) -> SolidResult:
    """Axial stiffness (clamped base, rigid plate on top) of a closed surface, in N/m.

    The surface should be split so that no edge is much longer than mesh_size_mm (TetGen's
    quality refinement would otherwise leave long surface edges; `solid_stiffness_N_per_m`
    does this). With check=True a non-converged solve raises SolidSolveError.
    """
    mat = resolve_material(material)
    with _PeakRSS() as mem:
        start = time.perf_counter()
        t0 = time.perf_counter()
        meshed: dict = {}
        # TetGen reports nothing while it works: the bar says how long it should take
        estimate = tetgen_estimate_s(int(np.shape(faces)[0]))
        emit(progress, Step("solid FE: TetGen mesh", 0, 1, estimate))
        nodes, tets = tet_mesh(vertices, faces, mesh_size_mm, label=label, report=meshed)
        emit(progress, Step("solid FE: TetGen mesh", 1, 1, estimate))
        t_mesh = time.perf_counter() - t0
        out = axial_stiffness_of_tets(nodes, tets, mat.E_Pa, mat.poisson, order, rtol,
                                      planes_z_mm=planes_z_mm, progress=progress)
        runtime = time.perf_counter() - start
    result = SolidResult(
        stiffness_N_per_m=out["stiffness_N_per_m"],
        dofs=out["dofs"],
        runtime_s=runtime,
        peak_memory_MB=mem.peak_bytes / 2**20,
        converged=out["converged"],
        residual=out["residual"],
        reaction_balance=out["reaction_balance"],
        order=order,
        mesh_size_mm=mesh_size_mm,
        elements=len(tets),
        nodes=len(nodes),
        solver=out["solver"],
        iterations=out["iterations"],
        timings_s={"mesh": t_mesh, **out["timings_s"]},
        layer_compliance_m_per_N=out["layer_compliance_m_per_N"],
        mesher=meshed["mesher"],
        plate_force_N=out["plate_force_N"],
    )
    if check and not result.converged:
        raise SolidSolveError(
            f"solid FE of {label} did not converge: residual {result.residual:.2e}, reaction "
            f"balance {result.reaction_balance:.2e}"
        )
    return result


def default_mesh_size_mm(geometry: LatticeGeometry, order: int = 2) -> float:
    """Target edge length from the convergence study (docs/solid.md).

    P2: d/2 (refining to d/3 moved K by 0.67 % on the Table II d 1.11 mm lattice). P1: d/4,
    but P1 locks in bending and is still ~30 % stiff there: use it only for quick looks.
    """
    d = min(geometry.d1_mm, geometry.d2_mm)
    return d / (2.0 if order == 2 else 4.0)


def _describe(geometry: LatticeGeometry) -> str:
    g = geometry
    return (
        f"lattice R {g.radius_mm:g} mm, alpha {g.alpha_deg:g} deg, n {g.layers}, "
        f"d1 {g.d1_mm:g} mm, d2 {g.d2_mm:g} mm"
    )


def solid_stiffness_N_per_m(
    geometry: LatticeGeometry,
    material: Material | str = DEFAULT_RESIN,
    mesh_size_mm: float | None = None,
    order: int = 2,
    *,
    surface: SurfaceBuilder,
    rtol: float = 1e-8,
    check: bool = False,
    layer_compliances: bool = True,
    progress: Progress | None = None,
) -> SolidResult:
    """Solid FE axial stiffness of the printed lattice (the surface `surface` builds for it).

    Parameters
    ----------
    geometry : LatticeGeometry
    material : Material or resin name
    mesh_size_mm : float, mm, optional   target tet edge; default `default_mesh_size_mm`
    order : 1 or 2                       P1 or P2 tetrahedra (P1 locks in bending: docs/solid.md)
    surface : SurfaceBuilder             the lattice's closed surface split to the mesh size
                                         (dasper.cad.lattice.solid_surface: end rings included; bind
                                         its tolerance_mm or end_rings with functools.partial)
    rtol : float                         relative residual tolerance of the CG solve
    check : bool                         raise SolidSolveError instead of returning converged=False
    layer_compliances : bool             also partition the strain energy by layer gap: a second
                                         pass over the element matrices, about the assembly's
                                         cost (the assembly took 4..14 % of the six-layer solves)
    progress : Progress, optional        hears a Step per stage (mesh, assemble, CG decades)

    Returns
    -------
    SolidResult
    """
    h = default_mesh_size_mm(geometry, order) if mesh_size_mm is None else float(mesh_size_mm)
    if not h > 0:
        raise ValueError(f"mesh_size_mm must be > 0 (got {mesh_size_mm!r})")
    start = time.perf_counter()
    emit(progress, f"solid FE of {_describe(geometry)}, mesh size {h:g} mm, P{order}")
    v, f = surface(geometry, h)
    t_cad = time.perf_counter() - start
    # the joint planes z = k h bound the layer gaps; the collars' outer halves lie outside
    planes = geometry.layer_spacing_mm * np.arange(geometry.layers + 1) if layer_compliances else ()
    res = solid_stiffness_of_surface(
        v, f, material, h, order, rtol, label=_describe(geometry), check=check,
        planes_z_mm=planes, progress=progress,
    )
    timings = {"cad": t_cad, **res.timings_s}
    return SolidResult(**{**res.__dict__, "runtime_s": res.runtime_s + t_cad, "timings_s": timings})


# --------------------------------------------------------------------------------------------
# studies


@dataclass(frozen=True)
class StudyPoint:
    """One method on the speed/accuracy chart: label, cost and answer."""

    method: str
    runtime_s: float
    stiffness_N_per_m: float
    dofs: int = 0
    peak_memory_MB: float = 0.0
    converged: bool = True


def solid_study(
    geometry: LatticeGeometry,
    material: Material | str = DEFAULT_RESIN,
    mesh_sizes_mm: Sequence[float] | None = None,
    orders: Sequence[int] = (1, 2),
    include_closed_form: bool = True,
    *,
    surface: SurfaceBuilder,
) -> list[StudyPoint]:
    """Run the solid FE at each (order, mesh size) and the closed form: chart points.

    Default mesh sizes: d/2, d/3 of the thinner strand (d/4 in P2 needs ~1.5 M dofs). Each
    point's label says its method ("solid P2 h=0.370mm", "closed form").
    """
    d = min(geometry.d1_mm, geometry.d2_mm)
    sizes = [d / 2, d / 3] if mesh_sizes_mm is None else list(mesh_sizes_mm)
    points = []
    if include_closed_form:
        t0 = time.perf_counter()
        k = _closed_form(geometry, material)
        points.append(StudyPoint("closed form", time.perf_counter() - t0, k))
    for order in orders:
        for h in sizes:
            r = solid_stiffness_N_per_m(geometry, material, h, order, surface=surface)
            points.append(
                StudyPoint(
                    f"solid P{order} h={h:.3f}mm",
                    r.runtime_s,
                    r.stiffness_N_per_m,
                    r.dofs,
                    r.peak_memory_MB,
                    r.converged,
                )
            )
    return points


def _closed_form(geometry: LatticeGeometry, material: Material | str) -> float:
    """Whole-lattice closed-form stiffness: q = 2 per half, halves in parallel."""
    g = geometry
    return float(
        sum(
            lattice_stiffness_N_per_m(d, g.radius_mm, g.alpha_deg, g.layers, material, q=2)
            for d in (g.d1_mm, g.d2_mm)
        )
    )


@dataclass(frozen=True)
class LayerFit:
    """Fit 1/K(n) = a + b n over a few layer counts: end compliance a, per-layer compliance b.

    Attributes
    ----------
    layers : tuple of int
    stiffness_N_per_m : tuple of float          solid K at each n
    end_compliance_m_per_N : float              a: end rings and the clamped end layers
    layer_compliance_m_per_N : float            b: one layer of four segments in parallel
    segment_compliance_m_per_N : float          4 b (symmetric lattice): compare with c_seg
    max_fit_residual : float                    worst |1 - fit / (1/K)| over the points
    """

    layers: tuple[int, ...]
    stiffness_N_per_m: tuple[float, ...]
    end_compliance_m_per_N: float
    layer_compliance_m_per_N: float
    segment_compliance_m_per_N: float
    max_fit_residual: float


def fit_layers(layers: Sequence[int], stiffness_N_per_m: Sequence[float]) -> LayerFit:
    """Least-squares fit of 1/K = a + b n (see LayerFit)."""
    n = np.asarray(layers, dtype=float)
    k = np.asarray(stiffness_N_per_m, dtype=float)
    if n.size < 2 or np.unique(n).size < 2:
        raise ValueError(f"layers must hold at least two different counts (got {list(layers)})")
    A = np.column_stack([np.ones_like(n), n])
    (a, b), *_ = np.linalg.lstsq(A, 1.0 / k, rcond=None)
    fit = A @ np.array([a, b])
    return LayerFit(
        tuple(int(v) for v in n),
        tuple(float(v) for v in k),
        float(a),
        float(b),
        float(4 * b),
        float(np.max(np.abs(1.0 - fit * k))),
    )
