"""A 3D finite-element reference of the whole actuator (NGSolve), to test the reduced model's
assumptions: the pressure acting on the cap only, constant curvature, plane sections, the ends
(docs/fe-reference.md). It is a reference, not a design tool: minutes per design.

The body is the tube ri..ro of length L closed by a distal cap; the proximal end face (z = 0)
is clamped. Half of it is meshed (y >= 0): the two lattice halves are x > 0 and x < 0, so the
bend lies in the x-z plane. The silicone is incompressible neo-Hookean, mixed u-p with P2
displacement and a P0 pressure condensed per element (the mean-dilatation penalty), so Newton
minimizes one energy and a line search on it is possible. The lattice is smeared in its layer
Ris +- tis/2: two families of tension-only fibres at +-alpha per side (the strands' EA spread
over their share of the circumference) and an axial spring per side (the half lattice's own
flexural stiffness, model/stiffness.py, spread over the half layer). The pressure is a follower
load: the work p V_cavity in the energy, V_cavity from the deformed cavity surface (cap face
included).

Units inside: mm, N, MPa (N/mm^2); at the interface mm, kPa, deg. ngsolve is an optional extra
(`pip install 'dasper[fe3d]'`), imported only when a solve starts.
"""

from __future__ import annotations

import math
import resource
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from dasper.model.constants import DEFAULT_RESIN, DEFAULT_SILICONE, RESINS, SILICONES
from dasper.model.geometry import Actuator
from dasper.model.progress import Progress, Step, emit
from dasper.model.stiffness import lattice_stiffness_N_per_m
from dasper.model.strands import strand_area_mm2

#: strands of one helix hand around the whole circumference (docs/geometry.md: RH phases 0 and
#: pi, LH phases 0 and pi)
STRANDS_PER_HAND = 2

#: mesh presets: global size, size at the cavity/cap corner edge (mm)
MESHES: dict[str, dict[str, float]] = {
    "coarse": {"maxh_mm": 2.5, "corner_h_mm": 2.5},
    "medium": {"maxh_mm": 2.0, "corner_h_mm": 0.6},
    "fine": {"maxh_mm": 1.5, "corner_h_mm": 0.3},
}

#: bulk modulus of the condensed pressure over the shear modulus: J - 1 ~ p / kappa stays
#: below 1e-3 at 80 kPa while the condensed tangent keeps a direct solver accurate
KAPPA_OVER_MU = 5000.0

#: width of the fibres' tension-only switch in fibre strain: the fibre's stiffness rises from 0
#: at e = 0 to its EA at e = delta along a smoothstep. The energy stays convex (a switch on the
#: energy itself, K/2 e^2 s(e), is not: it made the tangent indefinite just below e = 0), C2,
#: and exactly zero in compression, so the lattice carries no prestress at rest.
FIBRE_SWITCH_STRAIN = 0.01

#: the largest load step (kPa); a failed step is halved down to MIN_STEP_KPA
MAX_STEP_KPA = 5.0
MIN_STEP_KPA = 0.3125

#: Newton stops when |dPi along the step| (the increment's energy norm, N mm) falls below this
#: times mu x the body's volume
NEWTON_TOL = 1e-10
_DEBUG = False


def _ngsolve():
    try:
        import ngsolve
        from netgen import occ
    except ImportError as exc:  # the solver is an optional extra
        raise ImportError(
            "the 3D finite-element reference needs NGSolve: pip install 'dasper[fe3d]'"
        ) from exc
    return ngsolve, occ


@dataclass
class FEState:
    """The body at one pressure (or where the stepping stopped)."""

    pressure_kPa: float
    converged: bool
    newton_steps: int  # Newton iterations since the previous state (every load step and retry)
    tip_x_mm: float  # the cap centre's sideways displacement (> 0 toward side 1, x > 0)
    tip_z_mm: float  # its axial displacement: the elongation at the axis
    bend_deg: float  # angle of the cap's outer face normal to z, signed as tip_x
    cavity_volume_change_mm3: float  # the whole cavity (both halves)
    max_wall_thinning: float  # 1 - least (deformed / reference) wall thickness, cap excluded
    wall_s: float  # wall time from the start of the solve
    reason: str = ""  # why a state did not converge

    def to_json(self) -> dict:
        return asdict(self)


@dataclass
class FEResult:
    """Every requested pressure that was reached, the mesh and the cost."""

    actuator: dict
    E_MPa: float
    C1_kPa: float
    mesh: dict  # maxh_mm, corner_h_mm, tets, dofs
    states: list[FEState] = field(default_factory=list)
    stopped_kPa: float | None = None  # the last converged pressure when the stepping stopped
    reason: str = ""  # why it stopped: "" when every pressure was reached
    tangent: dict | None = None  # lowest tangent eigenvalue and where its mode sits (on failure)
    # every converged load step: pressure_kPa, tip_x_mm, tip_z_mm, cavity_volume_change_mm3,
    # newton_steps (the pressure-volume curve flattens before a limit point)
    path: list[dict] = field(default_factory=list)
    wall_s: float = 0.0
    peak_memory_MB: float = 0.0
    newton_steps: int = 0
    newton_s_mean: float = 0.0
    fields: list = field(default_factory=list, repr=False)  # displacements (keep_field)

    def to_json(self) -> dict:
        fields, self.fields = self.fields, []
        out = asdict(self)
        self.fields = fields
        out.pop("fields")
        out["states"] = [s.to_json() for s in self.states]
        return out


def _tension_only(e, delta: float, IfPos):
    """h(e) with h'' the smoothstep from 0 (e <= 0) to 1 (e >= delta): K h(e) is the energy of
    a fibre of stiffness K that carries tension only."""
    u = e / delta
    mid = delta * delta * (u ** 4 / 4 - u ** 5 / 10)
    high = (e - delta / 2) ** 2 / 2 + 0.025 * delta * delta
    return IfPos(e - delta, high, IfPos(e, mid, 0.0))


def _peak_memory_MB() -> float:
    # ru_maxrss is in KiB on Linux: the process's peak, the mesh and factor included
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def build_mesh(actuator: Actuator, *, maxh_mm: float, corner_h_mm: float, lattice: bool = True,
               quarter: bool = False, length_mm: float | None = None):
    """The half body (y >= 0; also x >= 0 with `quarter`) with the materials "sil", "lat1"
    (x > 0), "lat2" (x < 0), and the boundaries "base" (z = 0), "symy" (y = 0), "symx"
    (x = 0, quarter only), "cavity" (the cavity wall and the cap's inner face), "top" (the cap's
    outer face) and "outer"."""
    ngsolve, occ = _ngsolve()
    a = actuator
    L = a.L_mm if length_mm is None else length_mm
    zc = L - a.cap_mm
    Z = occ.Z
    origin = occ.Pnt(0, 0, 0)
    big = 4 * a.ro_mm
    body = occ.Cylinder(origin, Z, r=a.ro_mm, h=L) - occ.Cylinder(origin, Z, r=a.ri_mm, h=zc)
    keep = occ.Box(occ.Pnt(0 if quarter else -big, 0, -1), occ.Pnt(big, big, L + 1))
    body = body * keep
    parts = []
    if lattice:
        ring = (occ.Cylinder(origin, Z, r=a.Ris_mm + a.tis_mm / 2, h=L)
                - occ.Cylinder(origin, Z, r=a.Ris_mm - a.tis_mm / 2, h=L)) * keep
        xpos = occ.Box(occ.Pnt(0, -big, -1), occ.Pnt(big, big, L + 1))
        sil = body - ring
        sil.mat("sil")
        lat1 = ring * xpos
        lat1.mat("lat1")
        parts = [sil, lat1]
        if not quarter:
            lat2 = ring - xpos
            lat2.mat("lat2")
            parts.append(lat2)
        shape = occ.Glue(parts)
    else:
        body.mat("sil")
        shape = body
    eps = 1e-6
    for f in shape.faces:
        bb = f.bounding_box
        (x0, y0, z0), (x1, y1, z1) = (tuple(bb[0]), tuple(bb[1]))
        # the box of a face inside the cavity's radius (corners are not on the circle)
        r1 = max(abs(x0), abs(x1), abs(y0), abs(y1))
        if z1 < eps:
            f.name = "base"
        elif abs(y0) < eps and abs(y1) < eps:
            f.name = "symy"
        elif abs(x0) < eps and abs(x1) < eps:
            # x = 0: a symmetry plane in the quarter model, the lat1/lat2 interface otherwise
            f.name = "symx" if quarter else "inner"
        elif z0 > L - eps:
            f.name = "top"
        elif r1 < a.ri_mm + 1e-3 and z1 < zc + 1e-3:
            f.name = "cavity"
        else:
            f.name = "outer"
    for e in shape.edges:
        bb = e.bounding_box
        (x0, y0, z0), (x1, y1, z1) = (tuple(bb[0]), tuple(bb[1]))
        # the cavity/cap corner: the circle r = ri at z = L - cap, where the strain peaks
        if abs(z0 - zc) < eps and abs(z1 - zc) < eps and max(abs(x0), abs(x1), y1) < a.ri_mm + 1e-3:
            e.maxh = corner_h_mm
    geo = occ.OCCGeometry(shape)
    mesh = ngsolve.Mesh(geo.GenerateMesh(maxh=maxh_mm))
    # second-order geometry: the cylinders' facets would otherwise sit h^2/(8 r) inside
    mesh.Curve(2)
    return mesh


def _fibre_moduli_MPa(actuator: Actuator, E_MPa: float) -> tuple[tuple[float, float],
                                                                  tuple[float, float]]:
    """Per side (1, 2): the fibre modulus of one hand smeared over the layer, and the axial
    flexure modulus of the half lattice smeared over the half layer."""
    a = actuator
    lat = a.lattice
    alpha = math.radians(lat.alpha_used_deg if hasattr(lat, "alpha_used_deg")
                         else lat.alpha_deg)
    # strands of one hand lie 2 pi R sin(alpha) / n apart measured across them
    spacing_mm = 2 * math.pi * a.Ris_mm * math.sin(alpha) / STRANDS_PER_HAND
    resin = RESINS[DEFAULT_RESIN]
    scale = E_MPa / (resin.E_Pa * 1e-6)
    fibre, flex = [], []
    for d in (a.d1_mm, a.d2_mm):
        EA_N = E_MPa * float(strand_area_mm2(d))
        fibre.append(EA_N / (spacing_mm * a.tis_mm))
        # the half's spring k (N/m, linear in E) as a bar of length L over the half layer
        k_N_per_mm = scale * float(lattice_stiffness_N_per_m(
            d, a.Ris_mm, lat.alpha_deg, lat.layers, resin, q=2)) / 1000.0
        flex.append(k_N_per_mm * a.L_mm / (math.pi * a.Ris_mm * a.tis_mm))
    return (fibre[0], fibre[1]), (flex[0], flex[1])


def solve_fe_actuator(actuator: Actuator, pressures_kPa, *, E_MPa: float | None = None,
                      mesh_mm: float = 2.5, corner_mm: float | None = None,
                      lattice: bool = True, base: str = "clamped", quarter: bool = False,
                      length_mm: float | None = None, max_step_kPa: float = MAX_STEP_KPA,
                      newton_max: int = 16, eigen_on_failure: bool = True,
                      keep_field: bool = False,
                      progress: Progress | None = None) -> FEResult:
    """Load the actuator through `pressures_kPa` (increasing, kPa gauge) and return a state at
    each one reached.

    E_MPa: the resin's modulus (default: the data sheet's, `RESINS["flexible-resin"]`).
    mesh_mm / corner_mm: the global element size and the size on the cavity/cap corner edge.
    lattice=False: silicone only. base: "clamped" (the end face z = 0 held) or "sliding"
    (u_z = 0 only; for the closed-form tube check). quarter: also x >= 0 (symmetric designs
    and the tube check). length_mm: another body length (the tube check). keep_field: also
    return the displacement at each state (`FEResult.fields`, not serialized).
    """
    ngsolve, _ = _ngsolve()
    from ngsolve import (
        CF,
        Cof,
        Det,
        Grad,
        Id,
        IfPos,
        InnerProduct,
        Integrate,
        Trace,
        ds,
        dx,
        log,
        sqrt,
        x,
        y,
    )

    t0 = time.perf_counter()
    ngsolve.SetNumThreads(1)
    a = actuator
    L = a.L_mm if length_mm is None else length_mm
    silicone = SILICONES[DEFAULT_SILICONE]
    E = RESINS[DEFAULT_RESIN].E_Pa * 1e-6 if E_MPa is None else float(E_MPa)
    mu = 2.0 * silicone.C1_Pa * 1e-6  # MPa
    kappa = KAPPA_OVER_MU * mu
    corner = mesh_mm if corner_mm is None else corner_mm
    if base not in ("clamped", "sliding"):
        raise ValueError(f"base must be 'clamped' or 'sliding' (got {base!r})")
    if quarter and lattice and a.d1_mm != a.d2_mm:
        raise ValueError("quarter=True needs a symmetric design (d1_mm == d2_mm)")

    emit(progress, "fe3d: meshing")
    mesh = build_mesh(a, maxh_mm=mesh_mm, corner_h_mm=corner, lattice=lattice,
                      quarter=quarter, length_mm=length_mm)
    dirichlet_x = "base|symx" if base == "clamped" else "symx"
    dirichlet_y = "base|symy" if base == "clamped" else "symy"
    V = ngsolve.VectorH1(mesh, order=2, dirichletx=dirichlet_x, dirichlety=dirichlet_y,
                         dirichletz="base")
    if base == "sliding" and not quarter:
        raise ValueError("base='sliding' needs quarter=True (x = 0 holds the rigid motion)")
    Q = ngsolve.L2(mesh, order=0)
    X = V * Q
    (u, p) = X.TrialFunction()

    I3 = Id(3)
    F = I3 + Grad(u)
    C = F.trans * F
    J = Det(F)
    # neo-Hookean W = mu/2 (I1 - 3) - mu ln J, held to J = 1 by the condensed pressure
    W_sil = mu / 2 * (Trace(C) - 3) - mu * log(J) + p * (J - 1) - p * p / (2 * kappa)
    energy = W_sil * dx

    # reference frame of the lattice layer
    r = sqrt(x * x + y * y)
    e_theta = CF((-y / r, x / r, 0))
    e_z = CF((0, 0, 1))
    alpha = math.radians(a.lattice.alpha_deg)
    if lattice:
        (k_f1, k_f2), (k_a1, k_a2) = _fibre_moduli_MPa(a, E)
        for mat, k_f, k_a in (("lat1", k_f1, k_a1), ("lat2", k_f2, k_a2)):
            if quarter and mat == "lat2":
                continue
            for sign in (1, -1):
                fib = math.cos(alpha) * e_theta + sign * math.sin(alpha) * e_z
                lam = sqrt(InnerProduct(C * fib, fib))
                energy += (k_f * _tension_only(lam - 1, FIBRE_SWITCH_STRAIN, IfPos)) * dx(mat)
            lam_z = sqrt(InnerProduct(C * e_z, e_z))
            energy += (k_a / 2 * (lam_z - 1) ** 2) * dx(mat)

    # the follower pressure: -P V_half, V from the deformed cavity surface (its normal N points
    # out of the solid, into the cavity; the closing planes z = 0 and y = 0 add nothing since
    # x.n = 0 on them). Only tangential derivatives enter cof(F) N: the surface gradient will do.
    P = ngsolve.Parameter(0.0)
    N = ngsolve.specialcf.normal(3)
    Fs = I3 + Grad(u).Trace()
    pos = CF((x, y, ngsolve.z)) + u
    vol_half = -1.0 / 3.0 * InnerProduct(pos, Cof(Fs) * N)
    energy += (-P * vol_half) * ds("cavity")

    form = ngsolve.BilinearForm(X, symmetric=True, condense=True)
    form += ngsolve.Variation(energy)

    w = ngsolve.GridFunction(X)
    gu, gp = w.components
    free = X.FreeDofs(True)
    ndof_u = V.ndof
    res = w.vec.CreateVector()
    du = w.vec.CreateVector()
    trial = w.vec.CreateVector()

    # quantities evaluated from u alone
    uu = gu
    vol_cf = -1.0 / 3.0 * InnerProduct(CF((x, y, ngsolve.z)) + uu,
                                       Cof(I3 + Grad(uu).Trace()) * N)
    ones = ngsolve.CF(1.0)
    elem_vol = Integrate(ones, mesh, element_wise=True)
    elem_vol_np = np.array(elem_vol)

    # The P0 pressure that maximizes the energy for the current u: kappa times the element mean
    # of J - 1. With it the mixed energy is the displacement-only (reduced) energy and the
    # condensed Newton step is the reduced energy's. It is read off the form's own pressure
    # residual, r_p(p) = int (J - 1 - p / kappa) q, linear in p with the constant slope
    # -int q^2 / kappa, so it uses exactly the form's quadrature (a projection with Set did
    # not: on curved elements it left r_p != 0 and Newton lost its descent).
    p_rows = slice(ndof_u, X.ndof)
    tmp = w.vec.CreateVector()
    form.Apply(w.vec, tmp)
    r_p0 = tmp.FV().NumPy()[p_rows].copy()
    gp.vec.FV().NumPy()[:] = 1.0
    form.Apply(w.vec, tmp)
    dr_dp = tmp.FV().NumPy()[p_rows] - r_p0
    gp.vec.FV().NumPy()[:] = 0.0

    def set_pressure_field() -> None:
        gp.vec.FV().NumPy()[:] = 0.0
        form.Apply(w.vec, tmp)
        gp.vec.FV().NumPy()[:] = -tmp.FV().NumPy()[p_rows] / dr_dp

    def cavity_volume_mm3() -> float:
        return (2 if not quarter else 4) * Integrate(vol_cf, mesh, definedon=mesh.Boundaries(
            "cavity"), order=6)

    def reduced_energy() -> float:
        set_pressure_field()
        return form.Energy(w.vec)

    def evaluate(pressure_kPa: float, converged: bool, steps: int, reason: str) -> FEState:
        tip = uu(mesh(0.0, 0.0, L))
        nvec = Integrate(Cof(I3 + Grad(uu).Trace()) * N, mesh,
                         definedon=mesh.Boundaries("top"), order=4)
        bend = math.degrees(math.atan2(nvec[0], nvec[2]))
        return FEState(
            pressure_kPa=float(pressure_kPa), converged=converged, newton_steps=steps,
            tip_x_mm=float(tip[0]), tip_z_mm=float(tip[2]), bend_deg=bend,
            cavity_volume_change_mm3=cavity_volume_mm3() - V0,
            max_wall_thinning=wall_thinning(), wall_s=time.perf_counter() - t0, reason=reason)

    # wall thickness on radial lines from the cavity to the outer surface, below the cap
    th = np.linspace(0.02, math.pi - 0.02, 13) if not quarter else np.linspace(0.02, 1.55, 7)
    zz = np.linspace(1.0, L - a.cap_mm - 0.5, 15)
    TH, ZZ = np.meshgrid(th, zz)
    TH, ZZ = TH.ravel(), ZZ.ravel()  # type: ignore[assignment]

    def deformed(rad: float) -> np.ndarray:
        px, py = rad * np.cos(TH), rad * np.sin(TH)
        pts = mesh(px, py, ZZ)
        return np.column_stack([px, py, ZZ]) + np.asarray(uu(pts))

    def wall_thinning() -> float:
        # points just inside the surfaces (the point search needs them inside an element)
        inset = 0.02
        t_def = np.linalg.norm(deformed(a.ro_mm - inset) - deformed(a.ri_mm + inset), axis=1)
        return float(1.0 - np.min(t_def) / (a.ro_mm - a.ri_mm - 2 * inset))

    V0 = cavity_volume_mm3()
    energy_scale = mu * float(np.sum(elem_vol_np))  # N mm
    info = {"maxh_mm": mesh_mm, "corner_h_mm": corner, "tets": mesh.ne, "dofs": X.ndof,
            "dofs_condensed": sum(1 for i in range(X.ndof) if free[i])}
    result = FEResult(actuator=asdict(a), E_MPa=E, C1_kPa=silicone.C1_Pa * 1e-3, mesh=info)
    emit(progress, f"fe3d: {mesh.ne} tets, {X.ndof} dofs")

    newton_times: list[float] = []

    free_all = np.array([X.FreeDofs()[i] for i in range(X.ndof)])
    u_rows = np.arange(X.ndof) < ndof_u

    # the merit of the line search: the force residual (N) of the free displacement dofs; the
    # pressure rows (mm^3) would mix units and are solved exactly by the Newton step anyway
    merit_rows = free_all & u_rows

    def residual_norm() -> float:
        form.Apply(w.vec, tmp)
        return float(np.linalg.norm(tmp.FV().NumPy()[merit_rows]))

    def newton(pressure_kPa: float) -> tuple[bool, int, str]:
        """Newton on the mixed (u, p) system, the pressure condensed per element. The
        line search backtracks on the residual norm: on the reduced (displacement-only)
        energy it stalled, since a Newton step leaves J = 1 to second order and the
        kappa-sized penalty then rejects it."""
        P.Set(pressure_kPa * 1e-3)
        r_first = None
        for it in range(1, newton_max + 1):
            t_it = time.perf_counter()
            form.AssembleLinearization(w.vec)
            form.Apply(w.vec, res)
            rnorm = float(np.linalg.norm(res.FV().NumPy()[merit_rows]))
            r_first = rnorm if r_first is None else r_first
            try:
                inv = form.mat.Inverse(free, inverse="sparsecholesky")
            except Exception as exc:  # a zero pivot: the tangent is singular
                return False, it, f"tangent factorization failed ({exc})"
            res.data += form.harmonic_extension_trans * res
            du.data = inv * res
            du.data += form.harmonic_extension * du
            du.data += form.inner_solve * res
            du.data *= -1.0
            # the increment's energy norm (N mm): -r . du
            slope = float(np.dot(res.FV().NumPy()[u_rows & free_all],
                                 du.FV().NumPy()[u_rows & free_all]))
            if _DEBUG:
                print("newton", it, slope, rnorm)  # noqa: T201
            # converged: the increment's energy norm at round-off of the body's energy scale
            if abs(slope) < NEWTON_TOL * energy_scale:
                newton_times.append(time.perf_counter() - t_it)
                return True, it, ""
            trial.data = w.vec
            s, ok, best = 1.0, False, (math.inf, 0.0)
            while s > 1.0 / 256:
                w.vec.data = trial + s * du
                r1 = residual_norm()  # NaN where an element turned inside out: rejected
                if r1 < (1.0 - 1e-4 * s) * rnorm:
                    ok = True
                    break
                if r1 < best[0]:
                    best = (r1, s)
                s *= 0.5
            newton_times.append(time.perf_counter() - t_it)
            if not ok:
                # no decrease: take the least-residual step once in a while (a full Newton step
                # often raises the residual before it falls); never a step that inverts elements
                if not math.isfinite(best[0]) or it == newton_max or best[0] > 10 * rnorm:
                    w.vec.data = trial
                    return False, it, "line search failed (the residual grows along the step)"
                w.vec.data = trial + best[1] * du
        return False, newton_max, f"no convergence in {newton_max} Newton steps"

    def lowest_mode(pressure_kPa: float) -> dict:
        """The lowest eigenvalues of the condensed tangent (against the displacement mass
        matrix) at the current u, and where the lowest mode's amplitude sits: near the
        cavity/cap corner (mesh distortion suspected) or spread in the wall (an instability)."""
        import scipy.sparse as sp
        from scipy.sparse.linalg import eigsh

        t_e = time.perf_counter()
        P.Set(pressure_kPa * 1e-3)
        set_pressure_field()
        form.AssembleLinearization(w.vec)
        rows = np.array([i for i in range(ndof_u) if free[i]])
        K = sp.csr_matrix(form.mat.CSR()) if hasattr(form.mat, "CSR") else None
        if K is None:
            return {"error": "matrix export unavailable"}
        K = K[rows][:, rows]
        (uu_t, _), (vv_t, _) = X.TnT()
        mass = ngsolve.BilinearForm(X)
        mass += InnerProduct(uu_t, vv_t) * dx
        mass.Assemble()
        M = sp.csr_matrix(mass.mat.CSR())[rows][:, rows]
        K = 0.5 * (K + K.T)
        try:
            vals, vecs = eigsh(K, k=4, M=M, sigma=-1e-9, which="LM")
        except Exception as exc:  # ARPACK may not converge; say so rather than guess
            return {"error": f"eigsh failed: {exc}"}
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
        mode = ngsolve.GridFunction(X)
        arr = np.zeros(X.ndof)
        arr[rows] = vecs[:, 0]
        mode.vec.FV().NumPy()[:] = arr
        mu_ = mode.components[0]
        # amplitude at points of the reference body: where is the mode?
        pts = mesh.vertices
        xyz = np.array([v.point for v in pts])
        amp = np.linalg.norm(np.asarray(mu_(mesh(xyz[:, 0], xyz[:, 1], xyz[:, 2]))), axis=1)
        rad = np.hypot(xyz[:, 0], xyz[:, 1])
        zc_ = L - a.cap_mm
        near = np.hypot(rad - a.ri_mm, xyz[:, 2] - zc_) < 2.0
        k_max = int(np.argmax(amp))
        share = float(np.sum(amp[near] ** 2) / np.sum(amp ** 2))
        # the mode's shape at a few points: the cap centre, the cavity's top corner, and the
        # outer wall at mid-length on either side (a sideways mode moves all of them alike)
        probes = {"cap_centre": (0.0, 0.0, L - 0.05), "cap_inner_centre": (0.0, 0.0, zc_ - 0.05),
                  "wall_mid_side1": (a.ro_mm - 0.1, 0.1, L / 2),
                  "wall_mid_side2": (-a.ro_mm + 0.1, 0.1, L / 2),
                  "corner_side1": (a.ri_mm + 0.1, 0.1, zc_ - 0.1)}
        scale = float(np.max(amp))
        shape = {}
        for k, xyz_p in probes.items():
            try:
                shape[k] = [float(c) / scale for c in mu_(mesh(*xyz_p))]
            except Exception:  # a probe outside the (curved) mesh: leave it out
                continue
        return {
            "pressure_kPa": pressure_kPa,
            "eigenvalues": [float(v) for v in vals],
            "negative": int(np.sum(vals < 0)),
            "mode_peak_xyz_mm": [float(c) for c in xyz[k_max]],
            "mode_peak_r_mm": float(rad[k_max]),
            "mode_share_within_2mm_of_corner": share,
            "corner_vertex_share": float(np.mean(near)),
            "mode_shape_at": shape,
            "eigen_s": time.perf_counter() - t_e,
        }

    targets = sorted(float(p) for p in pressures_kPa)
    last_P, prev_P = 0.0, None
    u_last = w.vec.CreateVector()
    u_last.data = w.vec
    u_prev = w.vec.CreateVector()
    u_prev.data = w.vec
    step = max_step_kPa
    total_steps = 0
    for target in targets:
        while last_P < target - 1e-9:
            new_P = min(last_P + step, target)
            # secant predictor from the last two converged states
            w.vec.data = u_last
            if prev_P is not None and last_P > prev_P:
                w.vec.data += (new_P - last_P) / (last_P - prev_P) * (u_last - u_prev)
            ok, steps, why = newton(new_P)
            total_steps += steps
            emit(progress, f"fe3d: {new_P:.4g} kPa: {steps} Newton steps" + (
                "" if ok else f", {why}"))
            if ok:
                tip_now = uu(mesh(0.0, 0.0, L))
                result.path.append({"pressure_kPa": new_P, "tip_x_mm": float(tip_now[0]),
                                    "tip_z_mm": float(tip_now[2]),
                                    "cavity_volume_change_mm3": cavity_volume_mm3() - V0,
                                    "newton_steps": steps})
                u_prev.data = u_last
                u_last.data = w.vec
                prev_P, last_P = last_P, new_P
                emit(progress, Step("fe3d kPa", last_P, targets[-1]))
                step = min(max_step_kPa, step * 1.5) if steps <= 6 else step
                continue
            if step / 2 >= MIN_STEP_KPA:
                emit(progress, f"fe3d: step to {new_P:.4g} kPa failed ({why}); halving")
                step /= 2
                continue
            # stepping failed: report where and why
            w.vec.data = u_last
            result.stopped_kPa = last_P
            result.reason = f"at {new_P:.4g} kPa: {why}"
            emit(progress, f"fe3d: stopped after {last_P:.4g} kPa ({why})")
            if eigen_on_failure:
                w.vec.data = trial if "indefinite" in why else u_last
                try:
                    result.tangent = lowest_mode(new_P)
                except Exception as exc:  # the diagnosis must not lose the run
                    result.tangent = {"error": str(exc)}
                w.vec.data = u_last
            break
        if result.reason:
            break
        result.states.append(evaluate(target, True, total_steps, ""))
        if keep_field:
            kept = ngsolve.GridFunction(V)
            kept.vec.data = gu.vec
            result.fields.append(kept)
        total_steps = 0
        emit(progress, f"fe3d: {target:g} kPa, tip x {result.states[-1].tip_x_mm:.3f} mm")

    result.wall_s = time.perf_counter() - t0
    result.peak_memory_MB = _peak_memory_MB()
    result.newton_steps = len(newton_times)
    result.newton_s_mean = float(np.mean(newton_times)) if newton_times else 0.0
    return result


def tube_exact(pressure_kPa: float, ri_mm: float, ro_mm: float, C1_kPa: float
               ) -> tuple[float, float]:
    """Deformed cavity radius (mm) and axial stretch of an infinitely long, closed-ended,
    thick-walled incompressible neo-Hookean tube (W = C1 (I1 - 3)) under internal pressure.

    A reference radius R goes to r with r^2 = a^2 + (R^2 - ri^2) / lambda_z (incompressible);
    lambda_theta = r / R, lambda_r = R / (r lambda_z). The unknowns a and lambda_z satisfy
    radial equilibrium, P = int_a^b (sigma_theta - sigma_r) / r dr, and the axial balance of
    the closed ends, int_a^b sigma_z 2 pi r dr = P pi a^2, with
    sigma_r(r) = -P + int_a^r (sigma_theta - sigma_r) / s ds and
    sigma_z - sigma_r = mu (lambda_z^2 - lambda_r^2), mu = 2 C1.
    """
    from scipy.integrate import quad
    from scipy.optimize import fsolve

    mu = 2.0 * C1_kPa
    P = pressure_kPa
    A, B = ri_mm, ro_mm

    def radius(R, a, lz):
        return math.sqrt(a * a + (R * R - A * A) / lz)

    def hoop_minus_radial(R, a, lz):  # (sigma_theta - sigma_r) / r * dr/dR, integrand in R
        r = radius(R, a, lz)
        lt, lr = r / R, R / (r * lz)
        return mu * (lt * lt - lr * lr) / r * (R / (r * lz))

    def sigma_r(R, a, lz):
        return -P + quad(hoop_minus_radial, A, R, args=(a, lz), epsabs=1e-12)[0]

    def residual(v):
        a, lz = v
        radial = quad(hoop_minus_radial, A, B, args=(a, lz), epsabs=1e-12)[0] - P

        def axial_integrand(R):
            r = radius(R, a, lz)
            lr = R / (r * lz)
            sz = sigma_r(R, a, lz) + mu * (lz * lz - lr * lr)
            return sz * 2 * math.pi * r * (R / (r * lz))

        axial = quad(axial_integrand, A, B, epsabs=1e-10)[0] - P * math.pi * a * a
        return [radial / mu, axial / (mu * B * B)]

    a, lz = fsolve(residual, [A * (1 + 0.2 * P / mu), 1 + 0.05 * P / mu], xtol=1e-12)
    return float(a), float(lz)


def tube_check(pressures_kPa=(4.0, 8.0), *, mesh_mm: float = 2.5, length_mm: float = 50.0,
               cap_mm: float = 3.0, progress: Progress | None = None) -> list[dict]:
    """The FE against `tube_exact`: a silicone-only quarter tube (ri, ro of the actuator) with
    a sliding base (a symmetry plane: the tube is in effect twice as long, capped at both
    ends), read at the base, the farthest section from the cap: the cavity radius there, and
    the axial stretch as u_z(10 mm) / 10 mm + 1."""
    ngsolve, _ = _ngsolve()
    a = Actuator(cap_mm=cap_mm, L_mm=length_mm)
    rows: list[dict] = []
    res = solve_fe_actuator(a, pressures_kPa, mesh_mm=mesh_mm, lattice=False, base="sliding",
                            quarter=True, progress=progress, keep_field=True)
    for st, u in zip(res.states, res.fields, strict=True):
        mesh = u.space.mesh
        ur = u(mesh(a.ri_mm + 1e-3, 1e-3, 0.0))[0]
        uz = u(mesh(0.5 * (a.ri_mm + a.ro_mm), 1e-3, 10.0))[2]
        a_fe, lz_fe = a.ri_mm + ur, 1.0 + uz / 10.0
        a_ex, lz_ex = tube_exact(st.pressure_kPa, a.ri_mm, a.ro_mm, res.C1_kPa)
        rows.append({"pressure_kPa": st.pressure_kPa, "cavity_radius_fe_mm": a_fe,
                     "cavity_radius_exact_mm": a_ex,
                     "radius_error": (a_fe - a_ex) / (a_ex - a.ri_mm),
                     "axial_stretch_fe": lz_fe, "axial_stretch_exact": lz_ex,
                     "stretch_error": (lz_fe - lz_ex) / (lz_ex - 1.0),
                     "dofs": res.mesh["dofs"], "wall_s": res.wall_s})
    del ngsolve
    return rows
