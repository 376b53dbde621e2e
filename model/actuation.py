"""Bending and elongation of the DAS-PER under pressure (paper Sec. III-B/C), a pressure sweep by
continuation, the inverse design of strand diameters from bending targets, and shape plots.

Units inside: mm, N, MPa (N/mm^2); interfaces: mm, kPa gauge, deg. docs/model.md (sec. 4)
derives every equation and ties it to the paper's assumptions 1-5.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    MAX_PRESSURE_KPA,
    MIN_SIDE_STRETCH,
    STRANDS,
    Material,
    Silicone,
)
from model.geometry import Actuator
from model.silicone import (
    KPA_TO_MPA,
    SiliconeSection,
    resolve_silicone,
    section_energy_Nmm_per_mm,
    section_force_moment,
)
from model.stiffness import (
    lattice_stiffness_N_per_m,
    resolve_material,
    segment_compliance_m_per_N,
)

#: the paper's test pressures, 0..80 kPa gauge in 10 kPa steps (Sec. IV-A-2)
PAPER_PRESSURES_KPA = tuple(float(p) for p in range(0, 81, 10))

#: Newton stops when the relative residual (see `ActuationState.residual`) is below this;
#: a state is `converged` only if it is; double precision reaches ~1e-15 on this problem.
RESIDUAL_TOL = 1e-10
#: largest pressure step of the continuation; the tangent predictor makes 20 kPa steps land
#: within Newton's quadratic range everywhere in the design space (benchmarks/actuation_map.py)
MAX_STEP_KPA = 20.0
MAX_NEWTON = 40
#: below this relative residual Newton takes full steps (quadratic range); above it, it
#: backtracks on the potential, which guarantees convergence from any start
NEAR_RESIDUAL = 1e-2
#: at most this many halvings of a continuation step that failed to converge
MAX_HALVINGS = 12


# ---------------------------------------------------------------------------------------------
# the model's constants for one geometry and a batch of designs


@dataclass(frozen=True)
class ActuationModel:
    """Everything the balance needs for one actuator geometry and a batch of (d1, d2) designs.

    `k1L_N`, `k2L_N` are K_i L (N per unit stretch) of each half lattice, arrays of the design
    shape; `resin_gain1/2` map a local lattice stretch - 1 to the estimated strand surface strain.
    """

    actuator: Actuator
    section: SiliconeSection
    silicone: Silicone
    resin: Material
    C1_MPa: float
    k1L_N: NDArray
    k2L_N: NDArray
    resin_gain1: NDArray
    resin_gain2: NDArray
    lever_mm: float  # x_1 = -x_2 = 2 Ris / pi, the lever arm of each half's force resultant
    Ris_mm: float
    L_mm: float
    cap_area_mm2: float  # pi ri^2
    axial_stiffness_N: NDArray  # 8 C1 A + K1 L + K2 L, the force per unit stretch at rest

    @classmethod
    def of(
        cls,
        actuator: Actuator | None = None,
        d1_mm: ArrayLike | None = None,
        d2_mm: ArrayLike | None = None,
        silicone: Silicone | str = DEFAULT_SILICONE,
        resin: Material | str = DEFAULT_RESIN,
        stiffness_scale: tuple[float, float] = (1.0, 1.0),
    ) -> ActuationModel:
        """Build for `actuator` (default: the paper's DAS-PER A), designs d1, d2 (broadcast).

        `stiffness_scale` multiplies the closed-form half stiffnesses: the defect correction
        that carries a finer method's stiffness (model/fidelity.py) into the balance.
        """
        act = actuator if actuator is not None else Actuator()
        d1 = np.asarray(act.d1_mm if d1_mm is None else d1_mm, dtype=float)
        d2 = np.asarray(act.d2_mm if d2_mm is None else d2_mm, dtype=float)
        d1, d2 = np.broadcast_arrays(d1, d2)
        for name, d in (("d1_mm", d1), ("d2_mm", d2)):
            bad = ~(np.isfinite(d) & (d > 0) & (d < 2 * act.Ris_mm))
            if np.any(bad):
                raise ValueError(
                    f"{name} must be a finite number in (0, 2 Ris) = (0, {2 * act.Ris_mm:g}) mm "
                    f"(got {d[bad].ravel()[0]:g})"
                )
        sil = resolve_silicone(silicone)
        mat = resolve_material(resin)
        lat = act.lattice  # n and alpha_used so that n h == L
        K1, K2 = (
            lattice_stiffness_N_per_m(d, lat.radius_mm, lat.alpha_deg, lat.layers, mat, q=2)
            for d in (d1, d2)
        )
        section = SiliconeSection.of(act)
        C1 = sil.C1_Pa * 1e-6
        s1, s2 = (float(v) for v in stiffness_scale)
        if not (math.isfinite(s1) and math.isfinite(s2) and s1 > 0 and s2 > 0):
            raise ValueError(f"stiffness_scale must be two numbers > 0 (got {stiffness_scale!r})")
        k1L = s1 * K1 * 1e-3 * act.L_mm  # N/m -> N/mm, times L: N per unit stretch
        k2L = s2 * K2 * 1e-3 * act.L_mm
        return cls(
            actuator=act,
            section=section,
            silicone=sil,
            resin=mat,
            C1_MPa=C1,
            k1L_N=k1L,
            k2L_N=k2L,
            resin_gain1=_resin_gain(d1, lat.radius_mm, lat.alpha_deg, lat.layer_spacing_mm, mat),
            resin_gain2=_resin_gain(d2, lat.radius_mm, lat.alpha_deg, lat.layer_spacing_mm, mat),
            lever_mm=2.0 * act.Ris_mm / math.pi,
            Ris_mm=act.Ris_mm,
            L_mm=act.L_mm,
            cap_area_mm2=math.pi * act.ri_mm**2,
            axial_stiffness_N=8.0 * C1 * section.area_mm2 + k1L + k2L,
        )


def _resin_gain(
    d_mm: NDArray, R_mm: float, alpha_deg: float, h_mm: float, mat: Material
) -> NDArray:
    """Strand surface strain per unit (lambda - 1) of the lattice, an estimate.

    A segment of the half lattice stretched by lambda spans h (lambda - 1); it carries
    P = h (lambda - 1) / c (c: the Castigliano segment compliance), and its largest bending
    moment is taken as P R (the lever of the axial load about the segment's far end), so the
    surface strain is eps = P R (d / 2) / (E I).
    """
    c = segment_compliance_m_per_N(d_mm, R_mm, alpha_deg, mat.E_Pa, mat.poisson)
    d = d_mm * 1e-3
    I = math.pi * d**4 / 64.0
    return (h_mm * 1e-3) / c * (R_mm * 1e-3) * (d / 2) / (mat.E_Pa * I)


# ---------------------------------------------------------------------------------------------
# the balance, its Jacobian and its potential


def _balance(m: ActuationModel, a: NDArray, b: NDArray, P_MPa: NDArray):
    """Force and moment residuals on the cap, their Jacobian in (lambda_c, theta), the scale.

    R_F = F_s + F_1 + F_2 - P pi ri^2, R_M = M_s + M_1 + M_2 with
    F_i = K_i L (lambda_c - 1 - theta x_i), M_i = K_i L [(lambda_c - 1) x_i - theta Ris^2 / 2].
    """
    s = section_force_moment(a, b, m.section, m.C1_MPa)
    ksum = m.k1L_N + m.k2L_N
    kdif = m.k1L_N - m.k2L_N
    x1 = m.lever_mm
    half_R2 = 0.5 * m.Ris_mm**2
    e = a - 1.0
    Fp = P_MPa * m.cap_area_mm2
    RF = s.force_N + ksum * e - kdif * x1 * b - Fp
    RM = s.moment_Nmm + kdif * x1 * e - ksum * half_R2 * b
    J11 = s.dF_da + ksum
    J12 = s.dF_db - kdif * x1
    J21 = s.dM_da + kdif * x1
    J22 = s.dM_db - ksum * half_R2
    scale = Fp + m.axial_stiffness_N
    return RF, RM, J11, J12, J21, J22, scale


def _relative_residual(RF: NDArray, RM: NDArray, scale: NDArray, ro: float) -> NDArray:
    """max(|R_F| / F_ref, |R_M| / (F_ref ro)), F_ref = P pi ri^2 + axial stiffness (N)."""
    return np.maximum(np.abs(RF) / scale, np.abs(RM) / (scale * ro))


def potential_N(m: ActuationModel, a: ArrayLike, b: ArrayLike, pressure_kPa: ArrayLike) -> NDArray:
    """Total potential per unit undeformed length (N): silicone + lattice energy - pressure work.

    Its gradient is (R_F, -R_M); it is strictly convex in (lambda_c, theta) because W is convex
    in lambda (W'' = 2 C1 (1 + 3 lambda^-4) > 0) and lambda is linear in the unknowns, so the
    balance has one solution and Newton with backtracking on it converges from any start.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    e = a - 1.0
    x1 = m.lever_mm
    quad = 0.5 * (m.k1L_N + m.k2L_N) * (e * e + 0.5 * (b * m.Ris_mm) ** 2)
    cross = -(m.k1L_N - m.k2L_N) * e * b * x1
    work = np.asarray(pressure_kPa, dtype=float) * KPA_TO_MPA * m.cap_area_mm2 * e
    return section_energy_Nmm_per_mm(a, b, m.section, m.C1_MPa) + quad + cross - work


def _in_domain(m: ActuationModel, a: NDArray, b: NDArray) -> NDArray:
    return np.isfinite(a) & np.isfinite(b) & (a > np.abs(b) * m.section.outer_mm)


def _newton(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray, tol: float = RESIDUAL_TOL):
    """Damped Newton from (a, b), vectorized; returns a, b, residual, iterations, Jacobian.

    The Jacobian (J11, J12, J21, J22) is the one last evaluated: at the returned point when
    every entry converged, which the next continuation step reuses for its predictor.
    """
    P = P_kPa * KPA_TO_MPA
    ro = m.section.outer_mm
    a, b = a.copy(), b.copy()
    iters = np.zeros(a.shape, dtype=int)
    res = np.full(a.shape, np.inf)
    polished = np.zeros(a.shape, dtype=bool)
    for _ in range(MAX_NEWTON):
        RF, RM, J11, J12, J21, J22, scale = _balance(m, a, b, P)
        res = np.where(_in_domain(m, a, b), _relative_residual(RF, RM, scale, ro), np.inf)
        # one more step after reaching tol: quadratic convergence takes it to round-off
        met = res < tol
        active = ~met | ~polished
        polished = polished | met
        if not active.any():
            break
        det = J11 * J22 - J12 * J21
        da = (-RF * J22 + RM * J12) / det
        db = (-RM * J11 + RF * J21) / det
        da = np.where(active, da, 0.0)
        db = np.where(active, db, 0.0)
        # Backtrack on the convex potential far from the solution; near it (the continuation's
        # predictor lands there) the full Newton step is taken, only kept inside the domain.
        t = np.ones(a.shape)
        need = active & (res > NEAR_RESIDUAL)
        if need.any():
            pi0 = potential_N(m, a, b, P_kPa)
            slope = RF * da - RM * db  # gradient . step, < 0 for the Newton direction
            for _ in range(30):
                at, bt = a + t * da, b + t * db
                with np.errstate(invalid="ignore"):
                    ok = _in_domain(m, at, bt) & (
                        potential_N(m, at, bt, P_kPa) <= pi0 + 1e-4 * t * slope
                    )
                bad = need & ~ok
                if not bad.any():
                    break
                t = np.where(bad, 0.5 * t, t)
        else:
            # in domain is still required: halve until it holds
            for _ in range(30):
                bad = active & ~_in_domain(m, a + t * da, b + t * db)
                if not bad.any():
                    break
                t = np.where(bad, 0.5 * t, t)
        a = a + t * da
        b = b + t * db
        iters = iters + active
    return a, b, res, iters, (J11, J12, J21, J22)


def _tangent(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray, dP_kPa: NDArray,
             J=None):
    """Predictor: d(a, b)/dP dP from J d(a, b) = (pi ri^2 dP, 0)."""
    if J is None:
        J = _balance(m, a, b, P_kPa * KPA_TO_MPA)[2:6]
    J11, J12, J21, J22 = J
    det = J11 * J22 - J12 * J21
    dF = dP_kPa * KPA_TO_MPA * m.cap_area_mm2
    return J22 * dF / det, -J21 * dF / det


def _advance(m: ActuationModel, a, b, P0, P1, depth=0, J=None):
    """Continue the converged states (a, b) at P0 to P1 (arrays); halve the step where needed.

    J: the Jacobian at (a, b, P0) if known. Returns a, b, residual, iterations, and the
    Jacobian at the new states (None after a halving).
    """
    da, db = _tangent(m, a, b, P0, P1 - P0, J)
    ap, bp = a + da, b + db
    # a predictor outside the domain falls back to the last converged state
    keep = _in_domain(m, ap, bp)
    ap, bp = np.where(keep, ap, a), np.where(keep, bp, b)
    an, bn, res, it, Jn = _newton(m, ap, bp, P1)
    failed = ~(res < RESIDUAL_TOL)
    if failed.any() and depth < MAX_HALVINGS:
        idx = np.nonzero(failed)[0]
        sub = _take(m, idx)
        P0s, P1s = P0[idx], P1[idx]
        Pm = 0.5 * (P0s + P1s)
        a2, b2, _, i2, _ = _advance(sub, a[idx], b[idx], P0s, Pm, depth + 1)
        a3, b3, r3, i3, _ = _advance(sub, a2, b2, Pm, P1s, depth + 1)
        an[idx], bn[idx], res[idx] = a3, b3, r3
        it[idx] += i2 + i3
        Jn = None
    return an, bn, res, it, Jn


_DESIGN_FIELDS = ("k1L_N", "k2L_N", "resin_gain1", "resin_gain2", "axial_stiffness_N")


def _take(m: ActuationModel, idx: NDArray) -> ActuationModel:
    return dataclasses.replace(m, **{k: getattr(m, k)[idx] for k in _DESIGN_FIELDS})


def _check_pressures(pressures_kPa: ArrayLike) -> NDArray:
    p = np.atleast_1d(np.asarray(pressures_kPa, dtype=float))
    if p.ndim != 1 or p.size == 0:
        raise ValueError(f"pressure_kPa must be one number or a list of numbers (got {p!r})")
    bad = ~(np.isfinite(p) & (p >= 0))
    if bad.any():
        raise ValueError(f"pressure_kPa must be finite and >= 0 kPa gauge (got {p[bad][0]:g})")
    return p


def solve_equilibrium(m: ActuationModel, pressures_kPa: ArrayLike) -> dict[str, NDArray]:
    """(lambda_c, theta) at each pressure for every design of `m`, by continuation from P = 0.

    The states are continued through the sorted pressures, in steps of at most MAX_STEP_KPA
    with a tangent predictor and damped Newton; a step that does not converge is halved (up to
    MAX_HALVINGS times). Returns arrays of shape (n_pressures, *design_shape), in the order the
    pressures were given: ``stretch_centre``, ``theta_per_mm``, ``residual``, ``iterations``,
    ``converged``.
    """
    p = _check_pressures(pressures_kPa)
    shape = m.k1L_N.shape
    # the solver works on flat design arrays; the results take the design shape again
    flat_fields: dict[str, Any] = {k: np.atleast_1d(getattr(m, k)).ravel()
                                   for k in _DESIGN_FIELDS}
    flat = dataclasses.replace(m, **flat_fields)
    n = flat.k1L_N.shape
    a = np.ones(n)
    b = np.zeros(n)
    P = 0.0
    order = np.argsort(p, kind="stable")
    out = {k: np.empty((p.size, *n)) for k in ("stretch_centre", "theta_per_mm", "residual")}
    out["iterations"] = np.zeros((p.size, *n), dtype=int)
    res = np.zeros(n)  # the exact unloaded state: lambda = 1, theta = 0
    J = None  # the Jacobian at the current states, reused by the next predictor
    for j in order:
        target = p[j]
        its = np.zeros(n, dtype=int)
        while P < target:
            step = min(MAX_STEP_KPA, target - P)
            a, b, res_new, it, J = _advance(flat, a, b, np.full(n, P), np.full(n, P + step), 0, J)
            res, its = res_new, its + it
            P = P + step if P + step < target else target
        if target == 0.0:
            a, b, res, _, J = _newton(flat, a, b, np.zeros(n))
        out["stretch_centre"][j] = a
        out["theta_per_mm"][j] = b
        out["residual"][j] = res
        out["iterations"][j] = its
    out["converged"] = out["residual"] < RESIDUAL_TOL
    return {k: v.reshape((p.size, *shape)) for k, v in out.items()}


# ---------------------------------------------------------------------------------------------
# what a state means: shape, strains, validity


def _shape_quantities(a: NDArray, b: NDArray, L: float) -> dict[str, NDArray]:
    """Bend angle psi = theta L, the centreline arc of length lambda_c L, its tip (series at 0)."""
    psi = b * L
    s = a * L  # centreline length
    small = np.abs(psi) < 1e-4
    ps = np.where(small, 1.0, psi)
    p2 = psi * psi
    tip_x = np.where(small, s * psi * (0.5 - p2 / 24.0), s * (1.0 - np.cos(ps)) / ps)
    tip_z = np.where(small, s * (1.0 - p2 / 6.0 + p2 * p2 / 120.0), s * np.sin(ps) / ps)
    with np.errstate(divide="ignore"):
        radius = np.where(psi == 0.0, np.inf, s / np.abs(np.where(psi == 0, 1, psi)))
    return {
        "bend_angle_signed_deg": np.degrees(psi),
        "bend_angle_deg": np.degrees(np.abs(psi)),
        "bend_radius_mm": radius,
        "elongation_mm": (a - 1.0) * L,
        "tip_x_mm": tip_x,
        "tip_z_mm": tip_z,
    }


def _strains(m: ActuationModel, a: NDArray, b: NDArray) -> dict[str, NDArray]:
    ro = m.section.outer_mm
    lam1, lam2 = a - b * ro, a + b * ro  # the outer surface on side 1 (x = +ro) and side 2
    # lattice of side 1 spans x in [0, Ris]: its stretch is extreme at x = 0 or x = Ris
    e1 = np.maximum(np.abs(a - 1.0), np.abs(a - b * m.Ris_mm - 1.0))
    e2 = np.maximum(np.abs(a - 1.0), np.abs(a + b * m.Ris_mm - 1.0))
    return {
        "side_stretch_1": lam1,
        "side_stretch_2": lam2,
        "max_strain": np.maximum(np.abs(lam1 - 1.0), np.abs(lam2 - 1.0)),
        "resin_strain": np.maximum(m.resin_gain1 * e1, m.resin_gain2 * e2),
    }


def _state_warnings(
    m: ActuationModel, pressure_kPa: float, converged: bool, residual: float,
    lam1: float, lam2: float, max_strain: float, resin_strain: float,
) -> list[str]:
    w: list[str] = []
    if not converged:
        w.append(f"not converged (relative residual {residual:.2g}): the state is not an answer")
    inner = min(lam1, lam2)
    if inner < MIN_SIDE_STRETCH.value:
        w.append(f"inner-side stretch {inner:.3g} is below {MIN_SIDE_STRETCH.value:g}: the body "
                 "would buckle rather than shorten evenly (constant curvature fails)")
    if max_strain > m.silicone.elongation_at_break:
        w.append(f"silicone strain {max_strain:.3g} is past its elongation at break "
                 f"{m.silicone.elongation_at_break:g}")
    if resin_strain > m.resin.elongation_at_break:
        w.append(f"resin strain {resin_strain:.3g} (strand surface estimate) is past its "
                 f"elongation at break {m.resin.elongation_at_break:g}")
    if pressure_kPa > MAX_PRESSURE_KPA.value:
        w.append(f"pressure {pressure_kPa:g} kPa is above the model's stated limit "
                 f"{MAX_PRESSURE_KPA.value:g} kPa")
    return w


def _validity(m: ActuationModel, P: NDArray, d: dict[str, NDArray]) -> NDArray:
    """Vectorized: True where a state would carry no warning."""
    return (
        d["converged"]
        & (np.minimum(d["side_stretch_1"], d["side_stretch_2"]) >= MIN_SIDE_STRETCH.value)
        & (d["max_strain"] <= m.silicone.elongation_at_break)
        & (d["resin_strain"] <= m.resin.elongation_at_break)
        & (P <= MAX_PRESSURE_KPA.value)
    )


@dataclass(frozen=True)
class ActuationState:
    """The robot at one pressure (constant curvature, paper assumption 2).

    residual: max(|R_F| / F_ref, |R_M| / (F_ref ro)), F_ref = P pi ri^2 + the section's axial
    stiffness per unit stretch (N), i.e. roughly the error in stretch.
    """

    pressure_kPa: float
    stretch_centre: float
    theta_per_mm: float  # bend angle per unit undeformed length, > 0 bends toward side 1
    bend_angle_deg: float  # >= 0, toward the stiffer side
    bend_angle_signed_deg: float  # > 0 toward side 1 (x > 0)
    bend_radius_mm: float | None  # None when straight
    elongation_mm: float  # of the centreline
    tip_mm: tuple[float, float]  # (lateral toward the stiffer side >= 0, axial)
    tip_x_mm: float  # signed lateral tip position, side 1 = +x
    side_stretch: tuple[float, float]  # lambda at x = +ro (side 1) and x = -ro (side 2)
    max_strain: float  # largest |lambda - 1| of the silicone
    resin_strain: float  # estimated largest strand surface strain
    converged: bool
    residual: float
    iterations: int
    warnings: tuple[str, ...] = ()

    @property
    def valid(self) -> bool:
        return not self.warnings

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["tip_mm"] = list(self.tip_mm)
        d["side_stretch"] = list(self.side_stretch)
        d["warnings"] = list(self.warnings)
        d["pressure_kPa"] = self.pressure_kPa
        return d


@dataclass(frozen=True)
class ActuationResult:
    """A pressure sweep of one design."""

    actuator: Actuator
    half_stiffness_N_per_m: tuple[float, float]
    states: tuple[ActuationState, ...]
    layers: int
    alpha_used_deg: float
    warnings: tuple[str, ...] = field(default=())

    @property
    def converged(self) -> bool:
        return all(s.converged for s in self.states)


def _states_from(m: ActuationModel, p: NDArray, sol: dict[str, NDArray]) -> list[ActuationState]:
    a, b = sol["stretch_centre"], sol["theta_per_mm"]
    shp = _shape_quantities(a, b, m.L_mm)
    st = _strains(m, a, b)
    states = []
    for j, P in enumerate(p):
        signed = float(shp["bend_angle_signed_deg"][j])
        tip_x = float(shp["tip_x_mm"][j])
        conv = bool(sol["converged"][j])
        res = float(sol["residual"][j])
        lam1, lam2 = float(st["side_stretch_1"][j]), float(st["side_stretch_2"][j])
        radius = float(shp["bend_radius_mm"][j])
        states.append(ActuationState(
            pressure_kPa=float(P),
            stretch_centre=float(a[j]),
            theta_per_mm=float(b[j]),
            bend_angle_deg=float(shp["bend_angle_deg"][j]),
            bend_angle_signed_deg=signed,
            bend_radius_mm=None if not math.isfinite(radius) else radius,
            elongation_mm=float(shp["elongation_mm"][j]),
            tip_mm=(abs(tip_x), float(shp["tip_z_mm"][j])),
            tip_x_mm=tip_x,
            side_stretch=(lam1, lam2),
            max_strain=float(st["max_strain"][j]),
            resin_strain=float(st["resin_strain"][j]),
            converged=conv,
            residual=res,
            iterations=int(sol["iterations"][j]),
            warnings=tuple(_state_warnings(m, float(P), conv, res, lam1, lam2,
                                           float(st["max_strain"][j]),
                                           float(st["resin_strain"][j]))),
        ))
    return states


def simulate(
    actuator: Actuator | None = None,
    pressures_kPa: ArrayLike = PAPER_PRESSURES_KPA,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
) -> ActuationResult:
    """Bend and elongation of one design at each pressure (default: DAS-PER A at 0..80 kPa).

    Parameters
    ----------
    actuator : Actuator        geometry and strand diameters (mm); default the paper's A
    pressures_kPa : (n,) float, kPa gauge, >= 0, any order
    silicone, resin : material table keys or objects

    Returns
    -------
    ActuationResult whose `states` follow the order of `pressures_kPa`; every state carries
    its convergence flag, residual and the warnings that make it physically invalid.
    """
    act = actuator if actuator is not None else Actuator()
    p = _check_pressures(pressures_kPa)
    m = ActuationModel.of(act, silicone=silicone, resin=resin, stiffness_scale=stiffness_scale)
    sol = solve_equilibrium(m, p)
    states = _states_from(m, p, sol)
    lat = act.lattice
    notes = tuple(dict.fromkeys(
        f"{s.pressure_kPa:g} kPa: {w}" for s in states for w in s.warnings
    ))
    return ActuationResult(
        actuator=act,
        half_stiffness_N_per_m=(float(m.k1L_N / act.L_mm * 1e3), float(m.k2L_N / act.L_mm * 1e3)),
        states=tuple(states),
        layers=lat.layers,
        alpha_used_deg=lat.alpha_deg,
        warnings=notes,
    )


def sweep(
    d1_mm: ArrayLike,
    d2_mm: ArrayLike,
    pressures_kPa: ArrayLike = PAPER_PRESSURES_KPA,
    actuator: Actuator | None = None,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
) -> dict[str, NDArray]:
    """The model vectorized over designs: every quantity as an array (n_pressures, *designs).

    d1_mm, d2_mm broadcast to the design shape; the rest of the geometry is `actuator`'s.
    Keys: those of `solve_equilibrium`, of the shape (bend_angle_deg, bend_angle_signed_deg,
    bend_radius_mm (inf when straight), elongation_mm, tip_x_mm, tip_z_mm), the strains
    (side_stretch_1/2, max_strain, resin_strain), ``valid`` (no warning), ``pressure_kPa``.
    """
    p = _check_pressures(pressures_kPa)
    m = ActuationModel.of(actuator, d1_mm, d2_mm, silicone, resin, stiffness_scale)
    sol = solve_equilibrium(m, p)
    out = dict(sol)
    out.update(_shape_quantities(sol["stretch_centre"], sol["theta_per_mm"], m.L_mm))
    out.update(_strains(m, sol["stretch_centre"], sol["theta_per_mm"]))
    Pb = p.reshape((-1,) + (1,) * m.k1L_N.ndim)
    out["valid"] = _validity(m, Pb, out)
    out["pressure_kPa"] = p
    return out


# ---------------------------------------------------------------------------------------------
# the naive alternative: fsolve on (bend radius, bend angle) from a fixed start


def solve_naive(
    m: ActuationModel, pressure_kPa: float, start: tuple[float, float] = (100.0, 0.5),
    index: int | None = None,
) -> dict[str, float]:
    """The textbook route, for comparison only: scipy.optimize.fsolve on (R_b mm, psi rad).

    lambda_c = R_b psi / L and theta = psi / L: singular at psi = 0 (straight, R_b infinite),
    and started from a fixed guess rather than continued. Returns stretch_centre,
    theta_per_mm, residual (same measure as ours), converged (fsolve's flag and residual <
    RESIDUAL_TOL ... relaxed to 1e-8, since fsolve's own tolerance is 1.5e-8 in x).
    """
    from scipy.optimize import fsolve

    sub = m if index is None else _take(m, np.array([index]))
    P = np.array([pressure_kPa * KPA_TO_MPA])
    ro, L = sub.section.outer_mm, sub.L_mm

    def f(x):
        a = np.array([x[0] * x[1] / L])
        b = np.array([x[1] / L])
        RF, RM, *_rest, scale = _balance(sub, a, b, P)
        return [float(RF[0] / scale[0]), float(RM[0] / (scale[0] * ro))]

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        x, _info, ier, _msg = fsolve(f, start, full_output=True)
        a, b = x[0] * x[1] / L, x[1] / L
        r = np.abs(f(x))
    res = float(np.max(r)) if np.all(np.isfinite(r)) and a > abs(b) * ro else math.inf
    return {"stretch_centre": float(a), "theta_per_mm": float(b), "residual": res,
            "converged": bool(ier == 1 and res < 1e-8)}


# ---------------------------------------------------------------------------------------------
# inverse design


class _Forward:
    """Forward evaluations at one pressure, warm-started from the nearest solved design."""

    def __init__(self, actuator: Actuator, pressure_kPa: float, silicone, resin,
                 stiffness_scale: tuple[float, float] = (1.0, 1.0)):
        self.act, self.P, self.silicone, self.resin = actuator, pressure_kPa, silicone, resin
        self.scale = stiffness_scale
        self._seed: tuple[NDArray, NDArray, NDArray, NDArray] | None = None

    def grid(self, d1: NDArray, d2: NDArray) -> dict[str, NDArray]:
        out = sweep(d1, d2, [self.P], self.act, self.silicone, self.resin, self.scale)
        out = {k: (v[0] if k != "pressure_kPa" else v) for k, v in out.items()}
        self._seed = (np.ravel(np.broadcast_to(d1, out["stretch_centre"].shape)),
                      np.ravel(np.broadcast_to(d2, out["stretch_centre"].shape)),
                      out["stretch_centre"].ravel(), out["theta_per_mm"].ravel())
        return out

    def at(self, d1: float, d2: float) -> dict[str, float]:
        m = ActuationModel.of(self.act, np.array([d1]), np.array([d2]), self.silicone,
                              self.resin, self.scale)
        a0, b0 = np.ones(1), np.zeros(1)
        if self._seed is not None:
            s1, s2, sa, sb = self._seed
            k = int(np.argmin((s1 - d1) ** 2 + (s2 - d2) ** 2))
            a0, b0 = sa[k:k + 1], sb[k:k + 1]
        a, b, res, _, _ = _newton(m, a0, b0, np.array([self.P]))
        if not res[0] < RESIDUAL_TOL:  # the warm start is always safe, but be sure
            sol = solve_equilibrium(m, [self.P])
            a, b, res = sol["stretch_centre"][0], sol["theta_per_mm"][0], sol["residual"][0]
        out = {"stretch_centre": a, "theta_per_mm": b, "residual": res,
               "converged": res < RESIDUAL_TOL}
        out.update(_shape_quantities(a, b, m.L_mm))
        out.update(_strains(m, a, b))
        out["valid"] = _validity(m, np.array([self.P]), out)
        return {k: (float(v[0]) if np.ndim(v) else float(v)) for k, v in out.items()}


@dataclass(frozen=True)
class InverseResult:
    """Strand diameters that reach the targets, and what they achieve."""

    d1_mm: float
    d2_mm: float
    pressure_kPa: float
    targets: dict[str, Any]
    state: ActuationState
    residual: float  # largest relative mismatch of an achieved value to its target

    def to_dict(self) -> dict[str, Any]:
        s = self.state
        return {
            "d1_mm": self.d1_mm, "d2_mm": self.d2_mm, "pressure_kPa": self.pressure_kPa,
            "targets": dict(self.targets),
            "bend_angle_deg": s.bend_angle_deg, "bend_radius_mm": s.bend_radius_mm,
            "elongation_mm": s.elongation_mm, "tip_mm": list(s.tip_mm),
            "residual": self.residual, "model_residual": s.residual,
            "converged": s.converged, "warnings": list(s.warnings),
        }


def _positive(name: str, v: float | None, allow_zero: bool = False) -> None:
    if v is None:
        return
    ok = math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        raise ValueError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0 "
                         f"(got {v:g})")


def _fmt_range(lo: float, hi: float, unit: str) -> str:
    return f"{lo:.3g}..{hi:.3g} {unit}"


def inverse_design(
    pressure_kPa: float,
    *,
    bend_angle_deg: float | None = None,
    bend_radius_mm: float | None = None,
    elongation_mm: float | None = None,
    tip_mm: Sequence[float] | None = None,
    d1_mm: float | None = None,
    d2_mm: float | None = None,
    actuator: Actuator | None = None,
    stiffer_side: int = 2,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    d_min_mm: float = STRANDS.min_diameter_mm.value,
    d_max_mm: float = STRANDS.max_diameter_mm.value,
    rtol: float = 1e-9,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
) -> InverseResult:
    """Strand diameters (d1, d2) in d_min..d_max that reach bending targets at `pressure_kPa`.

    - bend_angle_deg or bend_radius_mm alone: one diameter is fixed (d2 by default, or the one
      given, at the actuator's value when neither is given) and the other is found. The branch
      where the free side is the softer one (bending toward the fixed side) is tried first.
    - bend_angle_deg or bend_radius_mm with elongation_mm, or tip_mm = (lateral, axial): both
      diameters are found, with `stiffer_side` (default 2, as the paper's d1 < d2) the stiffer.

    Raises UnreachableTarget (a ValueError) naming what printable diameters reach at this
    pressure when no valid state meets the targets, ValueError for inconsistent input.
    """
    from model.stiffness import UnreachableTarget

    act = actuator if actuator is not None else Actuator()
    P = float(_check_pressures(pressure_kPa)[0])
    if P <= 0:
        raise ValueError(f"pressure_kPa must be > 0 for a bending target (got {P:g})")
    if P > MAX_PRESSURE_KPA.value:
        raise ValueError(f"pressure_kPa must be <= the model's limit {MAX_PRESSURE_KPA.value:g} "
                         f"kPa (got {P:g})")
    _positive("bend_angle_deg", bend_angle_deg)
    _positive("bend_radius_mm", bend_radius_mm)
    _positive("elongation_mm", elongation_mm)
    if stiffer_side not in (1, 2):
        raise ValueError(f"stiffer_side must be 1 or 2 (got {stiffer_side!r})")
    if not 0 < d_min_mm < d_max_mm:
        raise ValueError(f"d_min_mm must be in (0, d_max_mm) (got {d_min_mm:g}, {d_max_mm:g})")
    shape_targets = [t for t in (bend_angle_deg, bend_radius_mm, tip_mm) if t is not None]
    if len(shape_targets) != 1:
        raise ValueError("give exactly one of bend_angle_deg, bend_radius_mm, tip_mm")
    if tip_mm is not None:
        if elongation_mm is not None:
            raise ValueError("elongation_mm cannot be combined with tip_mm (the tip fixes it)")
        tip = tuple(float(v) for v in tip_mm)
        if len(tip) != 2 or not all(math.isfinite(v) for v in tip) or tip[0] < 0 or tip[1] <= 0:
            raise ValueError(f"tip_mm must be (lateral >= 0, axial > 0) mm (got {tip_mm!r})")
    for name, d in (("d1_mm", d1_mm), ("d2_mm", d2_mm)):
        if d is not None and not (math.isfinite(d) and d_min_mm <= d <= d_max_mm):
            raise ValueError(f"{name} must be a printable diameter in {d_min_mm:g}..{d_max_mm:g}"
                             f" mm (got {d:g})")
    two_d = tip_mm is not None or elongation_mm is not None
    if d1_mm is not None and d2_mm is not None:
        raise ValueError("d1_mm and d2_mm are both fixed: nothing to solve (give at most one)")
    if two_d and (d1_mm is not None or d2_mm is not None):
        raise ValueError("two targets need both diameters free: do not fix d1_mm or d2_mm")

    fwd = _Forward(act, P, silicone, resin, stiffness_scale)
    targets: dict[str, Any] = {}
    if bend_angle_deg is not None:
        targets["bend_angle_deg"] = bend_angle_deg
    if bend_radius_mm is not None:
        targets["bend_radius_mm"] = bend_radius_mm
    if elongation_mm is not None:
        targets["elongation_mm"] = elongation_mm
    if tip_mm is not None:
        targets["tip_mm"] = list(tip)

    if not two_d:
        d1, d2 = _inverse_1d(fwd, bend_angle_deg, bend_radius_mm, d1_mm, d2_mm, act,
                             d_min_mm, d_max_mm, rtol, UnreachableTarget)
    else:
        d1, d2 = _inverse_2d(fwd, targets, stiffer_side, d_min_mm, d_max_mm, rtol,
                             UnreachableTarget)
    result = simulate(dataclasses.replace(act, d1_mm=d1, d2_mm=d2), [P], silicone, resin,
                      stiffness_scale)
    state = result.states[0]
    mism = []
    for k, v in targets.items():
        if k == "tip_mm":
            scale = max(abs(v[0]), abs(v[1]))
            mism.append(max(abs(state.tip_mm[0] - v[0]), abs(state.tip_mm[1] - v[1])) / scale)
        else:
            got = getattr(state, k)
            mism.append(abs(got - v) / abs(v))
    if not state.valid:
        raise UnreachableTarget(
            f"{_describe(targets, P)} is reached only by a physically invalid state "
            f"(d1 {d1:.4g} mm, d2 {d2:.4g} mm): {'; '.join(state.warnings)}"
        )
    return InverseResult(d1, d2, P, targets, state, float(max(mism)))


def _describe(targets: dict[str, Any], P: float) -> str:
    parts = []
    for k, v in targets.items():
        if k == "tip_mm":
            parts.append(f"tip ({v[0]:g}, {v[1]:g}) mm")
        else:
            parts.append(f"{k.replace('_deg', '').replace('_mm', '').replace('_', ' ')} "
                         f"{v:g} {'deg' if k.endswith('_deg') else 'mm'}")
    return f"{' and '.join(parts)} at {P:g} kPa"


#: grid of the free diameter(s) the inverse brackets its roots on
GRID_1D = 49
GRID_2D = 25


def _inverse_1d(fwd, angle, radius, d1_fixed, d2_fixed, act, dmin, dmax, rtol, Unreachable):
    """One free diameter: bracket on a grid, then Brent on the bend angle or the curvature."""
    from scipy.optimize import brentq

    free = 2 if d1_fixed is not None else 1  # d2 is fixed unless d1 is given
    fixed_value = (d2_fixed if d2_fixed is not None else act.d2_mm) if free == 1 else d1_fixed
    if not dmin <= fixed_value <= dmax:
        raise ValueError(f"d{3 - free}_mm must be a printable diameter in {dmin:g}..{dmax:g} mm "
                         f"(got {fixed_value:g})")
    grid = np.linspace(dmin, dmax, GRID_1D)
    grid = np.unique(np.concatenate([grid, [fixed_value]]))
    pair = (grid, np.full_like(grid, fixed_value)) if free == 1 else (
        np.full_like(grid, fixed_value), grid)
    g = fwd.grid(*pair)

    if angle is not None:
        def value(o):  # deg
            return o["bend_angle_deg"]
        target = angle
    else:
        def value(o):  # centreline curvature 1/mm, regular through straight
            return np.abs(o["theta_per_mm"]) / o["stretch_centre"]
        target = 1.0 / radius
    vals = value(g)
    valid = g["valid"]

    def at(d):
        o = fwd.at(*((d, fixed_value) if free == 1 else (fixed_value, d)))
        return value(o) - target

    # branch order: free side softer first (free < fixed), then stiffer
    branches = [grid <= fixed_value, grid >= fixed_value]
    for mask in branches:
        idx = np.nonzero(mask & valid)[0]
        f = vals[idx] - target
        # a grid point on the target within round-off (e.g. the printable bound) is the answer
        hit = np.nonzero(np.abs(f) <= 1e-10 * abs(target))[0]
        if hit.size:
            d = float(grid[idx[hit[0]]])
            return (d, fixed_value) if free == 1 else (fixed_value, d)
        for k in range(len(idx) - 1):
            if idx[k + 1] != idx[k] + 1:
                continue
            if f[k] * f[k + 1] < 0:
                d = brentq(at, grid[idx[k]], grid[idx[k + 1]], xtol=1e-12, rtol=rtol * 1e-3)
                return (float(d), fixed_value) if free == 1 else (fixed_value, float(d))
    fixed_name = f"d{3 - free}"
    if valid.any():
        lo, hi = float(vals[valid].min()), float(vals[valid].max())
        if angle is not None:
            reach = _fmt_range(lo, hi, "deg")
        else:
            rmin = 1.0 / hi if hi > 0 else math.inf
            rmax = 1.0 / lo if lo > 0 else math.inf
            reach = "bend radius " + (f"{rmin:.3g} mm..straight" if not math.isfinite(rmax)
                                      else _fmt_range(rmin, rmax, "mm"))
    else:
        reach = "no valid state"
    what = (f"bend angle {angle:g} deg" if angle is not None else f"bend radius {radius:g} mm")
    raise Unreachable(
        f"{what} at {fwd.P:g} kPa is out of reach: with {fixed_name} {fixed_value:g} mm fixed, "
        f"printable d{free} {dmin:g}..{dmax:g} mm reach {reach}"
    )


def _inverse_2d(fwd, targets, stiffer_side, dmin, dmax, rtol, Unreachable):
    """Both diameters: nearest grid point, then bounded least squares in (d_soft, d_stiff)."""
    from scipy.optimize import least_squares

    g1 = np.linspace(dmin, dmax, GRID_2D)
    soft, stiff = np.meshgrid(g1, g1, indexing="ij")
    keep = soft <= stiff
    soft, stiff = soft[keep], stiff[keep]

    def pair(s, t):
        return (s, t) if stiffer_side == 2 else (t, s)

    g = fwd.grid(*pair(soft, stiff))

    def outputs(o) -> NDArray:
        vals = []
        for k in targets:
            if k == "bend_angle_deg":
                vals.append(np.asarray(o["bend_angle_deg"]))
            elif k == "bend_radius_mm":
                # curvature keeps the straight designs finite
                vals.append(np.asarray(np.abs(o["theta_per_mm"]) / o["stretch_centre"]))
            elif k == "elongation_mm":
                vals.append(np.asarray(o["elongation_mm"]))
            else:
                vals.append(np.asarray(np.abs(o["tip_x_mm"])))
                vals.append(np.asarray(o["tip_z_mm"]))
        return np.stack(vals, axis=-1)

    tvec = []
    for k, v in targets.items():
        if k == "bend_radius_mm":
            tvec.append(1.0 / v)
        elif k == "tip_mm":
            tvec.extend(v)
        else:
            tvec.append(v)
    tvec = np.array(tvec)
    G = outputs(g)
    span = np.ptp(G[g["valid"]], axis=0) if g["valid"].any() else np.ones(len(tvec))
    span = np.where(span > 0, span, 1.0)
    dist = np.where(g["valid"], np.linalg.norm((G - tvec) / span, axis=-1), np.inf)
    k0 = int(np.argmin(dist))

    def resid(x):
        o = fwd.at(*pair(x[0], x[1]))
        return (outputs({k: np.array(v) for k, v in o.items()}) - tvec) / span

    x0 = np.array([soft[k0], stiff[k0]])
    sol = least_squares(resid, x0, bounds=([dmin, dmin], [dmax, dmax]), x_scale=0.1,
                        xtol=1e-14, ftol=1e-14, gtol=1e-14, diff_step=1e-7)
    mism = np.abs(sol.fun) * span / np.maximum(np.abs(tvec), 1e-12)
    if np.all(np.isfinite(mism)) and mism.max() < 1e3 * rtol:
        s, t = float(sol.x[0]), float(sol.x[1])
        return pair(s, t)
    # say what is reachable, per target, over the valid printable designs
    names = []
    for k in targets:
        if k == "tip_mm":
            names += [("tip lateral", "mm"), ("tip axial", "mm")]
        elif k == "bend_radius_mm":
            names.append(("curvature", "1/mm"))
        else:
            names.append((k.replace("_deg", "").replace("_mm", "").replace("_", " "),
                          "deg" if k.endswith("_deg") else "mm"))
    if g["valid"].any():
        Gv = G[g["valid"]]
        ranges = ", ".join(f"{n} {_fmt_range(Gv[:, i].min(), Gv[:, i].max(), u)}"
                           for i, (n, u) in enumerate(names))
    else:
        ranges = "no valid state"
    near = resid(sol.x) * span + tvec
    nearest = ", ".join(f"{n} {near[i]:.3g} {u}" for i, (n, u) in enumerate(names))
    raise Unreachable(
        f"{_describe(targets, fwd.P)} is out of reach: printable diameters {dmin:g}..{dmax:g} mm"
        f" reach {ranges} (not every combination); the nearest is {nearest} at "
        f"d1 {pair(*sol.x)[0]:.3g} mm, d2 {pair(*sol.x)[1]:.3g} mm"
    )


# ---------------------------------------------------------------------------------------------
# shapes


def centreline_and_sides(state: ActuationState, actuator: Actuator, samples: int = 80):
    """Points (x, z) in mm of the centreline and the two side lines at x0 = +ro, -ro.

    A fibre at reference offset x0 follows c(s) + x0 n(s), with c the centreline arc of length
    lambda_c L and n = (cos phi, -sin phi) its normal; its length is L (lambda_c - theta x0),
    as the kinematics require.
    """
    L, ro = actuator.L_mm, actuator.ro_mm
    s = np.linspace(0.0, 1.0, samples)
    psi = state.theta_per_mm * L
    phi = psi * s
    arc = state.stretch_centre * L * s
    small = abs(psi) < 1e-9
    if small:
        cx, cz = np.zeros_like(s), arc
    else:
        rho = state.stretch_centre * L / psi
        cx, cz = rho * (1 - np.cos(phi)), rho * np.sin(phi)
    nx, nz = np.cos(phi), -np.sin(phi)
    return (cx, cz), (cx + ro * nx, cz + ro * nz), (cx - ro * nx, cz - ro * nz)


def plot_shapes(states: Sequence[ActuationState], actuator: Actuator, path: str) -> None:
    """Draw the predicted shapes at the given states in the bending plane, to scale, with the
    undeformed robot (centreline and the side lines at +-ro), into a PNG at `path`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 6.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    L, ro = actuator.L_mm, actuator.ro_mm
    ax.plot([-ro, -ro, ro, ro], [0, L, L, 0], color="0.45", lw=2.5, alpha=0.5,
            label="undeformed", zorder=0)
    ax.plot([0, 0], [0, L], color="0.45", lw=1.0, ls=":", zorder=0)
    cmap = _colormap(len(states))
    for i, st in enumerate(states):
        (cx, cz), (sx1, sz1), (sx2, sz2) = centreline_and_sides(st, actuator)
        c = cmap[i]
        label = (f"{st.pressure_kPa:g} kPa: {st.bend_angle_deg:.1f} deg, "
                 f"+{st.elongation_mm:.1f} mm" + ("" if st.valid else " (invalid)"))
        ax.plot(sx1, sz1, color=c, lw=1.4, label=label)
        ax.plot(sx2, sz2, color=c, lw=1.4)
        ax.plot(cx, cz, color=c, lw=0.8, ls="--")
        ax.plot([sx1[-1], sx2[-1]], [sz1[-1], sz2[-1]], color=c, lw=1.4)  # the distal cap
    ax.plot([-1.5 * ro, 1.5 * ro], [0, 0], color="k", lw=2)  # the base
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm), side 1 at x > 0")
    ax.set_ylabel("z (mm)")
    a = actuator
    ax.set_title(f"DAS-PER d1 {a.d1_mm:g} mm, d2 {a.d2_mm:g} mm (model)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    ax.grid(True, lw=0.3)
    # fixed margins (the legend sits right of the axes): tight_layout measures every text
    fig.subplots_adjust(left=0.1, right=0.6, bottom=0.08, top=0.95)
    fig.savefig(path, dpi=150)


def _colormap(n: int) -> list:
    from matplotlib import colormaps

    cm = colormaps["viridis"]
    return [cm(0.15 + 0.7 * i / max(n - 1, 1)) for i in range(n)]


# ---------------------------------------------------------------------------------------------
# where methods fail


def convergence_map(
    d1_mm: ArrayLike,
    d2_mm: ArrayLike,
    pressures_kPa: ArrayLike,
    actuator: Actuator | None = None,
    naive: bool = True,
    naive_start: tuple[float, float] = (100.0, 0.5),
) -> dict[str, NDArray]:
    """Convergence and residual of our solver and of the naive one over a (d1, d2, P) grid.

    Returns arrays of shape (n_pressures, n_d1, n_d2): ``ours_converged``, ``ours_residual``,
    ``ours_iterations``, ``valid`` (our state carries no warning), and with `naive`:
    ``naive_converged`` (fsolve's flag and residual < 1e-8), ``naive_residual``,
    ``naive_agrees`` (converged to our state: |d lambda_c| < 1e-6 and |d theta| L < 1e-6 rad).
    """
    d1 = np.asarray(d1_mm, dtype=float)
    d2 = np.asarray(d2_mm, dtype=float)
    p = _check_pressures(pressures_kPa)
    D1, D2 = np.meshgrid(d1, d2, indexing="ij")
    out = sweep(D1, D2, p, actuator)
    res = {
        "d1_mm": d1, "d2_mm": d2, "pressure_kPa": p,
        "ours_converged": out["converged"], "ours_residual": out["residual"],
        "ours_iterations": out["iterations"], "valid": out["valid"],
    }
    if naive:
        m = ActuationModel.of(actuator, D1.ravel(), D2.ravel())
        nc = np.zeros(out["converged"].shape, dtype=bool)
        nr = np.full(out["converged"].shape, np.inf)
        agree = np.zeros(out["converged"].shape, dtype=bool)
        L = m.L_mm
        for j, P in enumerate(p):
            for k in range(D1.size):
                i1, i2 = np.unravel_index(k, D1.shape)
                s = solve_naive(m, float(P), naive_start, index=k)
                nc[j, i1, i2] = s["converged"]
                nr[j, i1, i2] = s["residual"]
                agree[j, i1, i2] = s["converged"] and (
                    abs(s["stretch_centre"] - out["stretch_centre"][j, i1, i2]) < 1e-6
                    and abs(s["theta_per_mm"] - out["theta_per_mm"][j, i1, i2]) * L < 1e-6
                )
        res.update(naive_converged=nc, naive_residual=nr, naive_agrees=agree)
    return res
