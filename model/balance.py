"""The forward model's balance on the cap (paper Sec. III-B/C, docs/model.md sec. 8, 9 (11 for
the paper's model)): the constants of a batch of designs, each half's axial force, the
residuals and their Jacobian.

By default each half lattice follows the nonlinear frame's reduced law (model/reduced_law.py)
at its own local stretch, and the strands carry the pressure's hoop load (model/strands.py);
the paper's model (linear springs, no strand load) stays available. Units inside: mm, N, MPa
(N/mm^2). model/equilibrium.py solves the balance; model/actuation.py is the public entry.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import DEFAULT_RESIN, DEFAULT_SILICONE, Material, Silicone
from dasper.model.geometry import Actuator
from dasper.model.silicone import (
    SiliconeSection,
    resolve_silicone,
    section_energy_Nmm_per_mm,
    section_force_moment,
)
from dasper.model.stiffness import (
    lattice_stiffness_N_per_m,
    resolve_material,
    segment_compliance_m_per_N,
)
from dasper.model.strands import strand_area_mm2
from dasper.model.units import KPA_TO_MPA

if TYPE_CHECKING:
    from dasper.model.reduced_law import HalfLaw

#: how a half lattice's flexure carries force: "reduced" (the nonlinear frame's embedded law,
#: model/reduced_law.py, the default: the linear spring is outside its range at working
#: stretch, docs/model.md sec. 1 and 7) or "linear" (the small-strain Castigliano spring, the
#: paper's)
LATTICE_LAWS = ("reduced", "linear")
DEFAULT_LATTICE_LAW = "reduced"
#: the pressure's load on the strands (docs/model.md sec. 8): "full" (hoop tension, its axial
#: pull and the strands' stretch), "inextensible" (tension and pull, no stretch) or "none"
#: (the paper's model). Not a user option: "full" is the physics; the others exist to measure
#: what each effect contributes (benchmarks/effect_contributions.py).
STRAND_MODELS = ("full", "inextensible", "none")
#: Gauss-Legendre nodes over each half's arc when the half's law is not linear; the bend angle
#: of DAS-PER A and B at 80 kPa moves by < 1e-6 relative from 16 to 64 nodes (tested)
ARC_NODES = 16
_ARC_PHI, _ARC_GAUSS_W = np.polynomial.legendre.leggauss(ARC_NODES)
#: the nodes' x / Ris on side 1's arc, and the weights of the mean over the arc
ARC_COS = np.cos(0.5 * math.pi * _ARC_PHI)
ARC_WEIGHTS = 0.5 * _ARC_GAUSS_W


# ---------------------------------------------------------------------------------------------
# the keywords that choose the model, for the functions that pass them on to ActuationModel.of


class LawOptions(TypedDict, total=False):
    """How the halves carry load, keywords of `ActuationModel.of` for the functions that pass
    them on (`dasper.model.actuation.simulate`); the defaults are `of`'s."""

    lattice_law: str
    strand_model: str


class ModelOptions(LawOptions, total=False):
    """Every keyword of `ActuationModel.of` besides the geometry and the designs, for the
    functions that pass them on (`dasper.model.actuation.sweep`); the defaults are `of`'s."""

    silicone: Silicone | str
    resin: Material | str
    stiffness_scale: tuple[float, float]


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
    d1_mm: NDArray  # the strand diameters of side 1 and 2, the design shape
    d2_mm: NDArray
    ri_mm: float = 4.5
    alpha_deg: float = 15.0  # the lattice's angle as built (alpha_used)
    E_MPa: float = 10.05
    lattice_law: str = "linear"
    strand_model: str = "none"
    law1: HalfLaw | None = None  # the reduced law of side 1 (flat designs), or None (linear)
    law2: HalfLaw | None = None

    @functools.cached_property
    def arc_EA_N(self) -> NDArray:
        """E A of the strands at every arc node of both halves, (designs, 2 ARC_NODES)."""
        n = ARC_NODES
        ea1 = self.E_MPa * strand_area_mm2(np.ravel(self.d1_mm))[:, None]
        ea2 = self.E_MPa * strand_area_mm2(np.ravel(self.d2_mm))[:, None]
        return np.concatenate([np.repeat(ea1, n, 1), np.repeat(ea2, n, 1)], axis=1)

    @functools.cached_property
    def laws(self) -> HalfLaw | None:
        """Both halves' laws as one (2 designs) law: side 1's rows, then side 2's."""
        if self.law1 is None or self.law2 is None:
            return None
        return type(self.law1)(self.law1.nodes,
                               np.concatenate([self.law1.value, self.law2.value]),
                               np.concatenate([self.law1.slope, self.law2.slope]),
                               np.concatenate([self.law1.strain, self.law2.strain]))

    @property
    def closed_form(self) -> bool:
        """The paper's model: linear springs, no strand load; its balance has a closed form."""
        return self.lattice_law == "linear" and self.strand_model == "none"

    def with_designs(self, pick: Callable[[NDArray], NDArray]) -> ActuationModel:
        """The same model with `pick` applied to every per-design array (the laws excepted:
        they are flat already, one row a design, and `take` picks their rows)."""
        return dataclasses.replace(
            self, k1L_N=pick(self.k1L_N), k2L_N=pick(self.k2L_N),
            resin_gain1=pick(self.resin_gain1), resin_gain2=pick(self.resin_gain2),
            axial_stiffness_N=pick(self.axial_stiffness_N),
            d1_mm=pick(self.d1_mm), d2_mm=pick(self.d2_mm))

    def flat(self) -> ActuationModel:
        """The designs as one flat axis, the shape the solver works on."""
        return self.with_designs(lambda v: np.atleast_1d(v).ravel())

    def take(self, idx: NDArray) -> ActuationModel:
        """The designs `idx` of a flat model, laws included."""
        def rows(law: HalfLaw | None) -> HalfLaw | None:
            if law is None:
                return None
            return dataclasses.replace(law, value=law.value[idx], slope=law.slope[idx],
                                       strain=law.strain[idx])

        return dataclasses.replace(self.with_designs(lambda v: v[idx]),
                                   law1=rows(self.law1), law2=rows(self.law2))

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
            from dasper.model.reduced_law import half_law

            law1, law2 = (half_law("embedded", d, lat.radius_mm, lat.alpha_deg,
                                   mat.E_Pa * 1e-6, s) for d, s in ((d1, s1), (d2, s2)))
        gain1, gain2 = (_resin_gain(d, lat.radius_mm, lat.alpha_deg, lat.layer_spacing_mm, mat)
                        for d in (d1, d2))
        return cls(
            actuator=act, section=section, silicone=sil, resin=mat, C1_MPa=C1,
            k1L_N=k1L, k2L_N=k2L, resin_gain1=gain1, resin_gain2=gain2,
            lever_mm=2.0 * act.Ris_mm / math.pi, Ris_mm=act.Ris_mm, L_mm=act.L_mm,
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
    d(pull)/d(lambda) if asked. docs/model.md sec. 8.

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
    then any axes), with the strands' state there (docs/model.md sec. 8 and 9.1).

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


def arc_x(m: ActuationModel, side: int) -> NDArray:
    """x of the arc nodes of half `side` (side 1 at x > 0)."""
    return (1.0 if side == 1 else -1.0) * m.Ris_mm * ARC_COS


def arc_mean(values: NDArray) -> NDArray:
    """The mean over a half's arc of `values` (designs, nodes), by the arc quadrature; columns
    past the arc nodes (other points of the half) are left out."""
    return values[:, :ARC_NODES] @ ARC_WEIGHTS


def lattice_force_moment(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray,
                         with_dP: bool = False) -> tuple[NDArray, ...]:
    """F, M of both halves on the cap and their derivatives in (lambda_c, theta), by Gauss
    quadrature over each half's arc (flat designs). Returns F, M, dFa, dFb, dMa, dMb.

    The lean path of `half_terms` (the same g and dg, tested equal): both halves' arc nodes in
    one array, since the solver calls this some fifty times per pressure sweep.
    """
    x = m.Ris_mm * ARC_COS
    x2 = np.concatenate([x, -x])  # side 1's nodes, then side 2's
    lam = a[:, None] - b[:, None] * x2
    P = np.asarray(P_kPa, dtype=float)[:, None]
    n = ARC_NODES
    st = _strand_core(m.strand_model, lam, P, m.arc_EA_N, m.ri_mm, m.Ris_mm, m.alpha_deg, True)
    laws = m.laws
    if laws is None:
        kL = np.concatenate([np.broadcast_to(m.k1L_N.ravel()[:, None], (a.size, n)),
                             np.broadcast_to(m.k2L_N.ravel()[:, None], (a.size, n))], axis=1)
        Ff, dFf = kL * (lam - 1.0), kL
    else:
        F, dF = laws.force(np.concatenate([lam[:, :n], lam[:, n:]]))
        Ff = np.concatenate([F[:a.size], F[a.size:]], axis=1)
        dFf = np.concatenate([dF[:a.size], dF[a.size:]], axis=1)
    g = Ff + st["pull"]
    dg = dFf + st["dpull"]
    # side 2's nodes mirror side 1's (x -> -x): sums and differences of the halves keep the
    # symmetric robot's moment exactly zero
    gs, gd = g[:, :n] + g[:, n:], g[:, :n] - g[:, n:]
    dgs, dgd = dg[:, :n] + dg[:, n:], dg[:, :n] - dg[:, n:]
    wx = ARC_WEIGHTS * x
    w = ARC_WEIGHTS
    out: tuple[NDArray, ...] = (gs @ w, gd @ wx, dgs @ w, -(dgd @ wx), dgd @ wx,
                                -(dgs @ (wx * x)))
    if with_dP:  # d(F, M)/dP (N per kPa) for the continuation's predictor
        q = st["dpull_dP"]
        out = (*out, (q[:, :n] + q[:, n:]) @ w, (q[:, :n] - q[:, n:]) @ wx)
    return out


def balance(m: ActuationModel, a: NDArray, b: NDArray, P_MPa: NDArray,
            with_dP: bool = False) -> tuple[NDArray, ...]:
    """Force and moment residuals on the cap, their Jacobian in (lambda_c, theta), the scale.

    R_F = F_s + F_1 + F_2 - P pi ri^2, R_M = M_s + M_1 + M_2. With the paper's model
    (`closed_form`) F_i = K_i L (lambda_c - 1 - theta x_i),
    M_i = K_i L [(lambda_c - 1) x_i - theta Ris^2 / 2]; otherwise `lattice_force_moment`.
    Returns R_F, R_M, J11, J12, J21, J22, the scale F_ref of `relative_residual` and, if
    `with_dP` (strand-loaded models only), d(R_F, R_M)/dP per kPa.
    """
    s = section_force_moment(a, b, m.section, m.C1_MPa)
    Fp = P_MPa * m.cap_area_mm2
    scale = Fp + m.axial_stiffness_N
    if not m.closed_form:
        F, M, Fa, Fb, Ma, Mb, *dP = lattice_force_moment(
            m, np.atleast_1d(a), np.atleast_1d(b), np.atleast_1d(P_MPa / KPA_TO_MPA), with_dP)
        RF = s.force_N + F - Fp
        RM = s.moment_Nmm + M
        out: tuple[NDArray, ...] = (RF, RM, s.dF_da + Fa, s.dF_db + Fb, s.dM_da + Ma,
                                    s.dM_db + Mb, scale)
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


def relative_residual(RF: NDArray, RM: NDArray, scale: NDArray, ro: float) -> NDArray:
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


def in_domain(m: ActuationModel, a: NDArray, b: NDArray) -> NDArray:
    """Where (lambda_c, theta) is a body: finite, every fibre of the section stretched > 0."""
    return np.isfinite(a) & np.isfinite(b) & (a > np.abs(b) * m.section.outer_mm)

