"""Bending and elongation of the DAS-PER under pressure (paper Sec. III-B/C), a pressure sweep by
continuation, the inverse design of strand diameters from bending targets, and shape plots.

By default each half lattice follows the nonlinear frame's reduced law (model/reduced_law.py)
at its own local stretch, and the strands carry the pressure's hoop load (model/strands.py);
the paper's model (linear springs, no strand load) stays available. Units inside: mm, N, MPa
(N/mm^2); interfaces: mm, kPa gauge, deg. docs/model.md sec. 4 derives the paper's model,
sec. 6-8 the strand load and the default; the benchmark-only solvers are in
benchmarks/naive_actuation.py.
"""

from __future__ import annotations

import dataclasses
import functools
import math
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
    PAPER_PRESSURES_KPA,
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
from model.strands import (
    MAX_RADIAL_STRAIN,
    strand_area_mm2,
)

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

#: how a half lattice's flexure carries force: "reduced" (the nonlinear frame's embedded law,
#: model/reduced_law.py, the default: the linear spring is outside its range at working
#: stretch, docs/model.md sec. 8) or "linear" (the small-strain Castigliano spring, the paper's)
LATTICE_LAWS = ("reduced", "linear")
DEFAULT_LATTICE_LAW = "reduced"
#: the pressure's load on the strands (docs/model.md sec. 6): "full" (hoop tension, its axial
#: pull and the strands' stretch), "inextensible" (tension and pull, no stretch) or "none"
#: (the paper's model). Not a user option: "full" is the physics; the others exist to measure
#: what each effect contributes (benchmarks/effect_contributions.py).
STRAND_MODELS = ("full", "inextensible", "none")
#: Gauss-Legendre nodes over each half's arc when the half's law is not linear; the bend angle
#: of DAS-PER A and B at 80 kPa moves by < 1e-6 relative from 16 to 64 nodes (tested)
ARC_NODES = 16
_ARC_PHI, _ARC_W = np.polynomial.legendre.leggauss(ARC_NODES)
_ARC_COS = np.cos(0.5 * math.pi * _ARC_PHI)
_ARC_W = 0.5 * _ARC_W  # mean over the arc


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
    d1_mm: NDArray | None = None
    d2_mm: NDArray | None = None
    ri_mm: float = 4.5
    alpha_deg: float = 15.0  # the lattice's angle as built (alpha_used)
    E_MPa: float = 10.05
    lattice_law: str = "linear"
    strand_model: str = "none"
    law1: Any = None  # model.reduced_law.HalfLaw of side 1 (flat designs), or None (linear)
    law2: Any = None

    @functools.cached_property
    def arc_EA_N(self) -> NDArray:
        """E A of the strands at every arc node of both halves, (designs, 2 ARC_NODES)."""
        n = ARC_NODES
        ea1 = self.E_MPa * strand_area_mm2(np.ravel(self.d1_mm))[:, None]
        ea2 = self.E_MPa * strand_area_mm2(np.ravel(self.d2_mm))[:, None]
        return np.concatenate([np.repeat(ea1, n, 1), np.repeat(ea2, n, 1)], axis=1)

    @functools.cached_property
    def laws(self):
        """Both halves' laws as one (2 designs) law: side 1's rows, then side 2's."""
        if self.law1 is None:
            return None
        return type(self.law1)(self.law1.nodes,
                               np.concatenate([self.law1.value, self.law2.value]),
                               np.concatenate([self.law1.slope, self.law2.slope]),
                               np.concatenate([self.law1.strain, self.law2.strain]))

    @property
    def closed_form(self) -> bool:
        """The paper's model: linear springs, no strand load; its balance has a closed form."""
        return self.lattice_law == "linear" and self.strand_model == "none"

    @classmethod
    def of(
        cls,
        actuator: Actuator | None = None,
        d1_mm: ArrayLike | None = None,
        d2_mm: ArrayLike | None = None,
        silicone: Silicone | str = DEFAULT_SILICONE,
        resin: Material | str = DEFAULT_RESIN,
        stiffness_scale: tuple[float, float] = (1.0, 1.0),
        lattice_law: str = DEFAULT_LATTICE_LAW,
        strand_model: str = "full",
    ) -> ActuationModel:
        """Build for `actuator` (default: the paper's DAS-PER A), designs d1, d2 (broadcast).

        `stiffness_scale` multiplies the half lattices' force (closed-form spring or reduced
        law): the defect correction that carries a finer method's stiffness
        (model/fidelity.py) into the balance. `lattice_law` in LATTICE_LAWS, `strand_model`
        in STRAND_MODELS.
        """
        if lattice_law not in LATTICE_LAWS:
            raise ValueError(f"lattice_law must be one of {list(LATTICE_LAWS)} "
                             f"(got {lattice_law!r})")
        if strand_model not in STRAND_MODELS:
            raise ValueError(f"strand_model must be one of {list(STRAND_MODELS)} "
                             f"(got {strand_model!r})")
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
        law1 = law2 = None
        if lattice_law == "reduced":
            from model.reduced_law import half_law

            law1, law2 = (half_law("embedded", d, lat.radius_mm, lat.alpha_deg,
                                   mat.E_Pa * 1e-6, s) for d, s in ((d1, s1), (d2, s2)))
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
            d1_mm=d1, d2_mm=d2, ri_mm=act.ri_mm, alpha_deg=lat.alpha_deg,
            E_MPa=mat.E_Pa * 1e-6, lattice_law=lattice_law, strand_model=strand_model,
            law1=law1, law2=law2,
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


#: passes of the fixed point radius -> tension -> strand stretch -> radius; the strands' fit
#: to their helix is then within 1e-4 relative for 0.6 mm strands at 120 kPa (tested)
STRAND_FIXED_POINT = 4

def _strand_core(strand_model: str, lam: NDArray, P_kPa: NDArray, EA_N: NDArray, ri: float,
                 R: float, alpha_deg: float, with_slope: bool = False) -> dict[str, NDArray]:
    """Tension, stretch, held radius and axial pull of the strands (arrays broadcast), and
    d(pull)/d(lambda) if asked. docs/model.md sec. 6.

    With u = tan(alpha') = lambda tan(alpha) / lambda_theta the hoop balance reads
    T = c lambda t sqrt(1 + u^2), c = pi p ri R / 2, t = tan(alpha), and the pull
    2 T sin(alpha') = 2 c (lambda t)^2 / lambda_theta. The FREE kinematics
    lambda_theta^2 cos^2(alpha) = (1 + T / EA)^2 - lambda^2 sin^2(alpha) close the loop,
    solved by STRAND_FIXED_POINT passes from lambda_theta = 1; the slope is the implicit
    derivative at the result.
    """
    al = math.radians(alpha_deg)
    t, s2, c2 = math.tan(al), math.sin(al) ** 2, math.cos(al) ** 2
    c = math.pi * P_kPa * 1e-3 * ri * R / 2.0
    lt = lam * t
    zero = np.zeros(np.broadcast(lam, P_kPa, EA_N).shape)
    c1 = math.pi * 1e-3 * ri * R / 2.0  # c per kPa
    if strand_model == "none":
        out = {"T": zero, "eps": zero, "hoop": 1.0 + zero, "pull": zero}
        if with_slope:
            out["dpull"] = out["dpull_dP"] = zero
        return out
    if strand_model == "inextensible":
        T = c * lt * np.sqrt(1.0 + lt * lt) + zero
        out = {"T": T, "eps": zero, "hoop": 1.0 + zero, "pull": 2.0 * c * lt * lt + zero}
        if with_slope:
            out["dpull"] = 4.0 * c * lt * t + zero
            out["dpull_dP"] = 2.0 * c1 * lt * lt + zero
        return out
    hoop = 1.0 + zero
    for _ in range(STRAND_FIXED_POINT):
        q = np.sqrt(1.0 + (lt / hoop) ** 2)
        T = c * lt * q
        e1 = 1.0 + T / EA_N
        hoop = np.maximum(np.sqrt(np.maximum(e1 * e1 - lam * lam * s2, 0.0) / c2), 0.5)
    q = np.sqrt(1.0 + (lt / hoop) ** 2)
    T = c * lt * q
    out = {"T": T, "eps": T / EA_N, "hoop": hoop, "pull": 2.0 * c * lt * lt / hoop}
    if with_slope:
        e1 = 1.0 + T / EA_N
        T_lam = c * t * (q + (lt / hoop) ** 2 / q)
        T_h = -c * lt * (lt * lt / hoop**3) / q
        F_h = 2.0 * hoop * c2 - 2.0 * e1 * T_h / EA_N
        F_l = -2.0 * e1 * T_lam / EA_N + 2.0 * lam * s2
        dh = -F_l / F_h
        out["dpull"] = 2.0 * c * t * t * (2.0 * lam / hoop - lam * lam * dh / hoop**2)
        # d/dP: T is proportional to P at a fixed radius, so P dF/dP = -2 e1 T / EA
        P_dh = 2.0 * e1 * (T / EA_N) / F_h
        out["dpull_dP"] = 2.0 * c1 * lt * lt / hoop * (1.0 - P_dh / hoop)
    return out


def _EA(m: ActuationModel, side: int, ndim: int) -> NDArray:
    d = (m.d1_mm if side == 1 else m.d2_mm).ravel()
    return (m.E_MPa * strand_area_mm2(d)).reshape((-1,) + (1,) * (ndim - 1))


def _strand_state(m: ActuationModel, side: int, lam: NDArray, P: NDArray) -> dict[str, NDArray]:
    """The strands of half `side` at local axial stretch `lam` under the pressure P (kPa)."""
    return _strand_core(m.strand_model, lam, P, _EA(m, side, lam.ndim), m.ri_mm, m.Ris_mm,
                        m.alpha_deg, with_slope=True)


def half_terms(m: ActuationModel, side: int, lam: NDArray, P_kPa: NDArray) -> dict[str, NDArray]:
    """Axial force of half `side` (1 or 2) per its local stretch `lam` (flat designs first,
    then any axes), with the strands' state there (docs/model.md sec. 6 and 8).

    The half pulls on the cap with its flexure law at lambda plus the strands' axial pull,
    the axial component of their hoop tension on the radius they hold:

    .. math:: g(\\lambda) = F_{flex}(\\lambda) + \\pi p r_i R \\lambda^2 \tan^2\alpha /
              \\lambda_\theta

    The thinner the strands, the more the tension stretches them, the larger the radius they
    hold and the less they pull: the thin side lengthens more, the robot bends toward the
    stiffer side. Returns ``g`` (N, as if the whole half were at lam), ``dg`` (d g / d lam),
    ``mu`` (the flexure's stretch), ``tension_N``, ``strand_strain`` (tension only),
    ``radial_strain`` (lambda_theta - 1), ``flex_strain`` (the strands' bending surface
    strain), ``flex_N`` and ``pull_N``.
    """
    lam = np.asarray(lam, dtype=float)
    P = np.asarray(P_kPa, dtype=float).reshape((-1,) + (1,) * (lam.ndim - 1))
    st = _strand_state(m, side, lam, P)
    dpull = st["dpull"]
    law = m.law1 if side == 1 else m.law2
    shape = (-1,) + (1,) * (lam.ndim - 1)
    if law is None:
        kL = (m.k1L_N if side == 1 else m.k2L_N).ravel().reshape(shape)
        Ff, dFf = kL * (lam - 1.0), kL + np.zeros(lam.shape)
        gain = (m.resin_gain1 if side == 1 else m.resin_gain2).ravel().reshape(shape)
        flex_strain = gain * np.abs(lam - 1.0)
    else:
        Ff, dFf = law.force(lam)
        flex_strain = law.surface_strain(lam)
    return {"g": Ff + st["pull"], "dg": dFf + dpull, "mu": lam, "tension_N": st["T"],
            "strand_strain": st["eps"], "radial_strain": st["hoop"] - 1.0,
            "flex_strain": flex_strain, "flex_N": Ff, "pull_N": st["pull"]}


def _arc_x(m: ActuationModel, side: int) -> NDArray:
    """x of the arc nodes of half `side` (side 1 at x > 0)."""
    return (1.0 if side == 1 else -1.0) * m.Ris_mm * _ARC_COS


def lattice_force_moment(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray,
                         with_dP: bool = False):
    """F, M of both halves on the cap and their derivatives in (lambda_c, theta), by Gauss
    quadrature over each half's arc (flat designs). Returns F, M, dFa, dFb, dMa, dMb.

    The lean path of `half_terms` (the same g and dg, tested equal): both halves' arc nodes in
    one array, since the solver calls this some fifty times per pressure sweep.
    """
    x = m.Ris_mm * _ARC_COS
    x2 = np.concatenate([x, -x])  # side 1's nodes, then side 2's
    lam = a[:, None] - b[:, None] * x2
    P = np.asarray(P_kPa, dtype=float)[:, None]
    n = ARC_NODES
    st = _strand_core(m.strand_model, lam, P, m.arc_EA_N, m.ri_mm, m.Ris_mm, m.alpha_deg, True)
    if m.law1 is None:
        kL = np.concatenate([np.broadcast_to(m.k1L_N.ravel()[:, None], (a.size, n)),
                             np.broadcast_to(m.k2L_N.ravel()[:, None], (a.size, n))], axis=1)
        Ff, dFf = kL * (lam - 1.0), kL
    else:
        F, dF = m.laws.force(np.concatenate([lam[:, :n], lam[:, n:]]))
        Ff = np.concatenate([F[:a.size], F[a.size:]], axis=1)
        dFf = np.concatenate([dF[:a.size], dF[a.size:]], axis=1)
    g = Ff + st["pull"]
    dg = dFf + st["dpull"]
    # side 2's nodes mirror side 1's (x -> -x): sums and differences of the halves keep the
    # symmetric robot's moment exactly zero
    gs, gd = g[:, :n] + g[:, n:], g[:, :n] - g[:, n:]
    dgs, dgd = dg[:, :n] + dg[:, n:], dg[:, :n] - dg[:, n:]
    wx = _ARC_W * x
    out = (gs @ _ARC_W, gd @ wx, dgs @ _ARC_W, -(dgd @ wx), dgd @ wx, -(dgs @ (wx * x)))
    if with_dP:  # d(F, M)/dP (N per kPa) for the continuation's predictor
        q = st["dpull_dP"]
        out = (*out, (q[:, :n] + q[:, n:]) @ _ARC_W, (q[:, :n] - q[:, n:]) @ wx)
    return out


def _balance(m: ActuationModel, a: NDArray, b: NDArray, P_MPa: NDArray, with_dP: bool = False):
    """Force and moment residuals on the cap, their Jacobian in (lambda_c, theta), the scale.

    R_F = F_s + F_1 + F_2 - P pi ri^2, R_M = M_s + M_1 + M_2. With the paper's model
    (`closed_form`) F_i = K_i L (lambda_c - 1 - theta x_i),
    M_i = K_i L [(lambda_c - 1) x_i - theta Ris^2 / 2]; otherwise `lattice_force_moment`.
    """
    s = section_force_moment(a, b, m.section, m.C1_MPa)
    Fp = P_MPa * m.cap_area_mm2
    scale = Fp + m.axial_stiffness_N
    if not m.closed_form:
        F, M, Fa, Fb, Ma, Mb, *dP = lattice_force_moment(
            m, np.atleast_1d(a), np.atleast_1d(b), np.atleast_1d(P_MPa / KPA_TO_MPA), with_dP)
        RF = s.force_N + F - Fp
        RM = s.moment_Nmm + M
        out = (RF, RM, s.dF_da + Fa, s.dF_db + Fb, s.dM_da + Ma, s.dM_db + Mb, scale)
        if with_dP:  # d(R_F, R_M)/dP, per kPa
            out = (*out, dP[0] - KPA_TO_MPA * m.cap_area_mm2, dP[1])
        return out
    ksum = m.k1L_N + m.k2L_N
    kdif = m.k1L_N - m.k2L_N
    x1 = m.lever_mm
    half_R2 = 0.5 * m.Ris_mm**2
    e = a - 1.0
    RF = s.force_N + ksum * e - kdif * x1 * b - Fp
    RM = s.moment_Nmm + kdif * x1 * e - ksum * half_R2 * b
    J11 = s.dF_da + ksum
    J12 = s.dF_db - kdif * x1
    J21 = s.dM_da + kdif * x1
    J22 = s.dM_db - ksum * half_R2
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
        RF, RM, J11, J12, J21, J22, scale, *dRdP = _balance(m, a, b, P, not m.closed_form)
        res = np.where(_in_domain(m, a, b), _relative_residual(RF, RM, scale, ro), np.inf)
        # one more step after reaching tol: quadratic convergence takes it to round-off (the
        # paper's model; the strand-loaded one stops at tol, its evaluation costs 4x more)
        met = res < tol
        active = ~met | (~polished if m.closed_form else False)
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
        if need.any() and m.closed_form:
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
        elif need.any():
            # no potential for the strand-loaded halves: backtrack on the residual's square,
            # for which the Newton step is a descent direction (slope -2 merit)
            merit0 = res * res
            for _ in range(30):
                at, bt = a + t * da, b + t * db
                with np.errstate(invalid="ignore"):
                    inside = _in_domain(m, at, bt)
                    RFt, RMt, *_j, sc = _balance(m, np.where(inside, at, a),
                                                 np.where(inside, bt, b), P)
                    rt = _relative_residual(RFt, RMt, sc, ro)
                    ok = inside & (rt * rt <= (1.0 - 2e-4 * t) * merit0)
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
    # the residuals ride along: the strand-loaded predictor differences them in P
    # d(R_F, R_M)/dP ride along: the strand-loaded predictor needs them
    return a, b, res, iters, (J11, J12, J21, J22, *dRdP)


def _tangent(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray, dP_kPa: NDArray,
             J=None):
    """Predictor: d(a, b)/dP dP from J d(a, b) = -dR/dP dP; dR/dP = (-pi ri^2, 0) for the
    paper's model, analytic through the strands' pull when they carry the pressure too."""
    if J is None:
        J = _balance(m, a, b, P_kPa * KPA_TO_MPA)[2:6]
    J11, J12, J21, J22 = J[:4]
    det = J11 * J22 - J12 * J21
    if m.closed_form:
        dF = dP_kPa * KPA_TO_MPA * m.cap_area_mm2
        return J22 * dF / det, -J21 * dF / det
    dRF, dRM = J[4:6] if len(J) == 6 else _balance(m, a, b, P_kPa * KPA_TO_MPA, True)[7:9]
    gF, gM = -dRF * dP_kPa, -dRM * dP_kPa
    return (gF * J22 - gM * J12) / det, (gM * J11 - gF * J21) / det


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


_DESIGN_FIELDS = ("k1L_N", "k2L_N", "resin_gain1", "resin_gain2", "axial_stiffness_N",
                  "d1_mm", "d2_mm")


def _take(m: ActuationModel, idx: NDArray) -> ActuationModel:
    """The designs `idx` of a flat model (the laws are flat already)."""
    laws = {}
    for k in ("law1", "law2"):
        law = getattr(m, k)
        if law is not None:
            laws[k] = dataclasses.replace(law, value=law.value[idx], slope=law.slope[idx],
                                          strain=law.strain[idx])
    return dataclasses.replace(m, **{k: getattr(m, k)[idx] for k in _DESIGN_FIELDS}, **laws)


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


def _strains(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray | float = 0.0
             ) -> dict[str, NDArray]:
    """Silicone and strand strains, the strands' state and the lattice's share of the load.

    a, b: (n_pressures, *designs) or (*designs,) with P_kPa of the leading axis (or one).
    """
    ro = m.section.outer_mm
    lam1, lam2 = a - b * ro, a + b * ro  # the outer surface on side 1 (x = +ro) and side 2
    a = np.asarray(a, float)
    dshape = np.shape(m.k1L_N)
    nd = int(np.prod(dshape)) if dshape else 1
    A = a.reshape(-1, nd)
    B = np.asarray(b, float).reshape(-1, nd)
    P = np.broadcast_to(np.asarray(P_kPa, float).reshape(-1, 1), A.shape)
    out = {k: np.zeros(A.shape) for k in (
        "resin_strain", "lattice_force_N", "lattice_share", "min_law_stretch",
        "max_law_stretch")}
    for k in ("strand_tension_N", "strand_strain", "radial_strain"):
        out[k + "_1"] = np.zeros(A.shape)
        out[k + "_2"] = np.zeros(A.shape)
    flat = dataclasses.replace(
        m, **{k: np.atleast_1d(np.ravel(getattr(m, k))) for k in _DESIGN_FIELDS})
    out["min_law_stretch"][:] = np.inf
    out["max_law_stretch"][:] = -np.inf
    # every (pressure, design) pair as one design of a tiled model: one evaluation for all
    tiled = _take(flat, np.tile(np.arange(nd), A.shape[0]))
    Af, Bf, Pf = A.ravel(), B.ravel(), P.ravel()
    F = 0.0
    for side in (1, 2):
        # the arc nodes and both ends of the arc (x = 0 and x = +-Ris) where |lambda - 1|
        # of a linear field is largest
        x = np.concatenate([_arc_x(m, side), [0.0, (1 if side == 1 else -1) * m.Ris_mm]])
        lam = Af[:, None] - Bf[:, None] * x
        t = half_terms(tiled, side, lam, Pf)
        F = F + t["g"][:, :ARC_NODES] @ _ARC_W
        total = t["strand_strain"] + t["flex_strain"]
        out["resin_strain"] = np.maximum(out["resin_strain"], total.max(1).reshape(A.shape))
        out[f"strand_tension_N_{side}"] = t["tension_N"].max(1).reshape(A.shape)
        out[f"strand_strain_{side}"] = t["strand_strain"].max(1).reshape(A.shape)
        out[f"radial_strain_{side}"] = np.maximum(t["radial_strain"].max(1), 0.0).reshape(
            A.shape)
        out["min_law_stretch"] = np.minimum(out["min_law_stretch"], t["mu"].min(1).reshape(
            A.shape))
        out["max_law_stretch"] = np.maximum(out["max_law_stretch"], t["mu"].max(1).reshape(
            A.shape))
    out["lattice_force_N"] = F.reshape(A.shape)
    Fp = P * KPA_TO_MPA * m.cap_area_mm2
    with np.errstate(invalid="ignore", divide="ignore"):
        out["lattice_share"] = np.where(Fp > 0, out["lattice_force_N"] / np.where(Fp > 0, Fp, 1.0),
                                        0.0)
    shape = np.shape(a)
    res = {k: v.reshape(shape) for k, v in out.items()}
    res.update({
        "side_stretch_1": lam1,
        "side_stretch_2": lam2,
        "max_strain": np.maximum(np.abs(lam1 - 1.0), np.abs(lam2 - 1.0)),
        "radial_strain": np.maximum(res["radial_strain_1"], res["radial_strain_2"]),
    })
    return res


def _law_range(m: ActuationModel) -> tuple[float, float]:
    if m.law1 is None:
        return (-math.inf, math.inf)
    return (m.law1.lo, m.law1.hi)


def _state_warnings(
    m: ActuationModel, pressure_kPa: float, converged: bool, residual: float,
    lam1: float, lam2: float, max_strain: float, resin_strain: float,
    radial: float = 0.0, law_stretch: tuple[float, float] = (1.0, 1.0),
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
        w.append(f"resin strain {resin_strain:.3g} (strand tension + bending) is past its "
                 f"elongation at break {m.resin.elongation_at_break:g}")
    if radial > MAX_RADIAL_STRAIN.value:
        w.append(f"radial strain {radial:.3g} of the strands is above "
                 f"{MAX_RADIAL_STRAIN.value:g}: the hoop tension stretches them so far that "
                 "they bulge between the joints (the paper's assumption 1 fails)")
    lo, hi = _law_range(m)
    if law_stretch[0] < lo - 1e-9 or law_stretch[1] > hi + 1e-9:
        w.append(f"a half's flexure stretch {law_stretch[0]:.3g}..{law_stretch[1]:.3g} leaves "
                 f"the reduced law's range {lo:g}..{hi:g} (extrapolated linearly)")
    if pressure_kPa > MAX_PRESSURE_KPA.value:
        w.append(f"pressure {pressure_kPa:g} kPa is above the model's stated limit "
                 f"{MAX_PRESSURE_KPA.value:g} kPa")
    return w


#: Warnings that caution rather than invalidate (ActuationState.valid): the radial-strain check
#: of the paper's assumption 1.
CAUTION_PREFIXES = ("radial strain",)


def _validity(m: ActuationModel, P: NDArray, d: dict[str, NDArray]) -> NDArray:
    """Vectorized: True where a state would carry no warning but a caution."""
    lo, hi = _law_range(m)
    return (
        d["converged"]
        & (np.minimum(d["side_stretch_1"], d["side_stretch_2"]) >= MIN_SIDE_STRETCH.value)
        & (d["max_strain"] <= m.silicone.elongation_at_break)
        & (d["resin_strain"] <= m.resin.elongation_at_break)
        & (d["min_law_stretch"] >= lo - 1e-9) & (d["max_law_stretch"] <= hi + 1e-9)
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
    resin_strain: float  # largest strand strain: hoop tension + flexure bending (estimate)
    converged: bool
    residual: float
    iterations: int
    warnings: tuple[str, ...] = ()
    lattice_share: float = 0.0  # the lattice's share of the cap's axial load P pi ri^2
    strand_tension_N: tuple[float, float] = (0.0, 0.0)  # hoop tension of a strand, per side
    strand_strain: tuple[float, float] = (0.0, 0.0)  # its stretch under that tension
    radial_strain: tuple[float, float] = (0.0, 0.0)  # the strands' bulge, per side (A1 check)

    @property
    def valid(self) -> bool:
        """No warning that makes the state physically invalid. A caution (the strands' radial
        strain above its limit: the paper's assumption 1 checked) stays in `warnings` and in
        every output, but it says the model is less sure there, not that the robot fails: the
        paper's own robots run at 80 kPa with radial strain above the limit by this model."""
        return not [w for w in self.warnings if not w.startswith(CAUTION_PREFIXES)]

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["tip_mm"] = list(self.tip_mm)
        d["side_stretch"] = list(self.side_stretch)
        d["warnings"] = list(self.warnings)
        d["pressure_kPa"] = self.pressure_kPa
        for k in ("strand_tension_N", "strand_strain", "radial_strain"):
            d[k] = list(getattr(self, k))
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
    lattice_law: str = DEFAULT_LATTICE_LAW
    strand_model: str = "full"

    @property
    def converged(self) -> bool:
        return all(s.converged for s in self.states)


def _states_from(m: ActuationModel, p: NDArray, sol: dict[str, NDArray]) -> list[ActuationState]:
    a, b = sol["stretch_centre"], sol["theta_per_mm"]
    shp = _shape_quantities(a, b, m.L_mm)
    st = _strains(m, a, b, p)
    states = []
    for j, P in enumerate(p):
        signed = float(shp["bend_angle_signed_deg"][j])
        tip_x = float(shp["tip_x_mm"][j])
        conv = bool(sol["converged"][j])
        res = float(sol["residual"][j])
        lam1, lam2 = float(st["side_stretch_1"][j]), float(st["side_stretch_2"][j])
        radius = float(shp["bend_radius_mm"][j])

        def pair(key: str, j: int = j) -> tuple[float, float]:
            return (float(st[key + "_1"][j]), float(st[key + "_2"][j]))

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
            warnings=tuple(_state_warnings(
                m, float(P), conv, res, lam1, lam2, float(st["max_strain"][j]),
                float(st["resin_strain"][j]), float(st["radial_strain"][j]),
                (float(st["min_law_stretch"][j]), float(st["max_law_stretch"][j])))),
            lattice_share=float(st["lattice_share"][j]),
            strand_tension_N=pair("strand_tension_N"),
            strand_strain=pair("strand_strain"),
            radial_strain=pair("radial_strain"),
        ))
    return states


def simulate(
    actuator: Actuator | None = None,
    pressures_kPa: ArrayLike = PAPER_PRESSURES_KPA,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
    lattice_law: str = DEFAULT_LATTICE_LAW,
    strand_model: str = "full",
) -> ActuationResult:
    """Bend and elongation of one design at each pressure (default: DAS-PER A at 0..80 kPa).

    Parameters
    ----------
    actuator : Actuator        geometry and strand diameters (mm); default the paper's A
    pressures_kPa : (n,) float, kPa gauge, >= 0, any order
    silicone, resin : material table keys or objects
    lattice_law : "reduced" (default, the nonlinear frame's embedded law) or "linear"
    strand_model : "full" (default), "inextensible" or "none" (see STRAND_MODELS)

    Returns
    -------
    ActuationResult whose `states` follow the order of `pressures_kPa`; every state carries
    its convergence flag, residual and the warnings that make it physically invalid.
    """
    act = actuator if actuator is not None else Actuator()
    p = _check_pressures(pressures_kPa)
    m = ActuationModel.of(act, silicone=silicone, resin=resin, stiffness_scale=stiffness_scale,
                          lattice_law=lattice_law, strand_model=strand_model)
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
        lattice_law=lattice_law,
        strand_model=strand_model,
    )


def sweep(
    d1_mm: ArrayLike,
    d2_mm: ArrayLike,
    pressures_kPa: ArrayLike = PAPER_PRESSURES_KPA,
    actuator: Actuator | None = None,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
    lattice_law: str = DEFAULT_LATTICE_LAW,
    strand_model: str = "full",
) -> dict[str, NDArray]:
    """The model vectorized over designs: every quantity as an array (n_pressures, *designs).

    d1_mm, d2_mm broadcast to the design shape; the rest of the geometry is `actuator`'s.
    Keys: those of `solve_equilibrium`, of the shape (bend_angle_deg, bend_angle_signed_deg,
    bend_radius_mm (inf when straight), elongation_mm, tip_x_mm, tip_z_mm), the strains
    (side_stretch_1/2, max_strain, resin_strain), ``valid`` (no warning), ``pressure_kPa``.
    """
    p = _check_pressures(pressures_kPa)
    m = ActuationModel.of(actuator, d1_mm, d2_mm, silicone, resin, stiffness_scale,
                          lattice_law, strand_model)
    sol = solve_equilibrium(m, p)
    out = dict(sol)
    out.update(_shape_quantities(sol["stretch_centre"], sol["theta_per_mm"], m.L_mm))
    out.update(_strains(m, sol["stretch_centre"], sol["theta_per_mm"], p))
    Pb = p.reshape((-1,) + (1,) * m.k1L_N.ndim)
    out["valid"] = _validity(m, Pb, out)
    out["pressure_kPa"] = p
    return out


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


# the inverse design lives in model/inverse.py (issue 12: one module per job); its public names
# stay importable from here, where the CLI and the pipeline import them (lazily: model.inverse
# imports this module)
_INVERSE_NAMES = ("inverse_design", "InverseResult", "GRID_1D", "GRID_2D")


def __getattr__(name: str) -> Any:
    if name in _INVERSE_NAMES:
        from model import inverse

        return getattr(inverse, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
