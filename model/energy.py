"""The actuator by its total potential: silicone + lattice - pressure x cavity volume, minimised
over the centre stretch, the curvature and the lattice ring's hoop stretch (docs/model.md sec. 1
and 9).

Unknowns per design, u = (lambda_c, theta ro, h0, h1):

- the axial stretch is lambda(x) = lambda_c - theta x over the section (plane sections,
  constant curvature: a constant-curvature arc over the whole length);
- the lattice ring stays one ring: at angle phi its hoop stretch is h(phi) = h0 + h1 cos(phi),
  i.e. a circle of radius h0 Ris whose centre moved by h1 Ris toward side 1. The thin side gains
  arc length and shifts the centre; it does not grow a one-sided radius.

What the potential holds, each term counted once:

- the silicone, incompressible neo-Hookean, with its section's in-plane field: each angular
  sector is an incompressible tube whose radius at the lattice is h(phi) Ris, so the cavity's
  radius and the wall's radial thinning follow from the lattice and the axial stretch (the
  assumption that the lattice holds the circumference at its reference, A1, is gone);
- the cavity's volume, exact for that field and plane sections: the pressure's work is
  p (V - V0), which carries the cap load, the pressure the incompressible wall passes on to
  the lattice, and the moment of an off-centre cavity, with nothing put in by hand;
- the lattice, by default as strands held on their helix by the silicone around them
  (`lattice="helix"`): each half's strands stretch as the helix on the ring does,
  (1 + eps)^2 = lambda^2 sin^2(alpha) + h^2 cos^2(alpha), with their tensile stiffness
  (`tensile_E_MPa`, its own modulus, not the flexure's), and the joints' flexure adds the
  small-strain spring K L (lambda - 1)^2 / 2 of each half. Why held: to leave the helix a
  strand between two joints must cut ~2 mm through the silicone, whose foundation stiffness
  (~2-3 E_silicone per unit length) is several times the strand's own bending stiffness
  over a segment (docs/model.md sec. 1). `lattice="frame"` is the other end: the reduced law
  of the nonlinear frame (joints held on the cylinder, strands free between them), with the
  strands stretched only by the hoop beyond the law's h = 1;
- the end collars hold the ring at its reference radius over their height: that share of the
  length has h = 1.

Newton on the potential with a backtracking line search, and continuation in the pressure with
a secant predictor. The potential's minimum can be lost (the soft wall balloons, or the
pressure passes a limit point): then the tangent stops being positive definite or no nearby
minimum exists, and every state from that pressure on is reported as not converged, naming the
pressure, never as a number past it.

Units inside: mm, N, MPa (N/mm^2); pressures in kPa gauge at the interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.balance import ARC_COS, ARC_WEIGHTS, ActuationModel
from dasper.model.constants import LATTICE_SHAPE
from dasper.model.strands import strand_area_mm2
from dasper.model.units import KPA_TO_MPA

#: Gauss-Legendre nodes across each silicone annulus (inside and outside the lattice layer);
#: the bend of DAS-PER A and B at 80 kPa moves by < 1e-6 relative from 6 to 12 (tested)
RADIAL_NODES = 6
_RHO_XI, _RHO_W = np.polynomial.legendre.leggauss(RADIAL_NODES)
#: how the lattice stores energy (EnergyModel.lattice; docs/model.md sec. 1)
LATTICES = ("helix", "frame")
#: the unknowns' names, in order (theta is scaled by the outer radius, so all four are O(1))
UNKNOWNS = ("stretch_centre", "theta_ro", "hoop_mean", "hoop_shift")
#: the gradient's norm relative to the load scale below which a state is converged
GRADIENT_TOL = 1e-9
MAX_NEWTON = 30
#: largest pressure step of the continuation, and the smallest a failed step is halved to
MAX_STEP_KPA = 10.0
MIN_STEP_KPA = 0.05
#: complex step for the gradient (exact to round-off) and real step for the Hessian columns
_CSTEP = 1e-30
_HSTEP = 1e-7


@dataclass(frozen=True)
class EnergyModel:
    """The potential's constants for one actuator geometry and a flat batch of designs.

    Built from an `ActuationModel` (its geometry, silicone section, the halves' small-strain
    springs, and for `lattice="frame"` its reduced laws); `tensile_E_MPa` is the strands'
    tensile modulus, per design (default: the resin's, the flexure's).
    """

    base: ActuationModel
    tensile_E_MPa: NDArray
    end_fraction: float  # share of the length the collars hold at h = 1
    #: "frame": the reduced law's flexure and the strands' stretch beyond it;
    #: "helix" (the default): the strands stay on their helix, held there by the silicone
    #: around them, and stretch with it; the joints' flexure adds the small-strain spring
    lattice: str = "helix"

    @classmethod
    def of(cls, base: ActuationModel, tensile_E_MPa: ArrayLike | None = None,
           lattice: str = "helix") -> EnergyModel:
        if lattice not in LATTICES:
            raise ValueError(f"lattice must be one of {list(LATTICES)} (got {lattice!r})")
        if lattice == "frame" and base.laws is None:
            raise ValueError("the frame lattice needs the reduced law (lattice_law='reduced')")
        flat = base.flat()
        n = flat.d1_mm.size
        E_t = np.broadcast_to(np.asarray(base.E_MPa if tensile_E_MPa is None else tensile_E_MPa,
                                         dtype=float), (n,)).copy()
        if not np.all(np.isfinite(E_t) & (E_t > 0)):
            raise ValueError(f"tensile_E_MPa must be > 0 (got {E_t[~(E_t > 0)][0]!r})")
        act = base.actuator
        d_max = np.maximum(flat.d1_mm, flat.d2_mm).max()
        ring_mm = LATTICE_SHAPE.end_ring_height.value * float(d_max)
        return cls(base=flat, tensile_E_MPa=E_t,
                   end_fraction=min(2.0 * ring_mm / act.L_mm, 0.5), lattice=lattice)

    @property
    def n(self) -> int:
        return int(self.base.d1_mm.size)

    def take(self, idx: NDArray) -> EnergyModel:
        return EnergyModel(self.base.take(idx), self.tensile_E_MPa[idx], self.end_fraction,
                           self.lattice)

    # ------------------------------------------------------------------------------------
    # the potential

    def potential(self, u: NDArray, P_kPa: NDArray) -> NDArray:
        """Pi per unit undeformed length (N) at unknowns u (designs, 4), pressures (designs,).

        Real or complex u (the gradient is taken by complex step). nan outside the domain.
        """
        free = self._section_energy(u, u[:, 2], u[:, 3], P_kPa)
        if self.end_fraction == 0.0:
            return free
        one = np.ones_like(u[:, 2])
        held = self._section_energy(u, one, 0.0 * one, P_kPa)
        return (1.0 - self.end_fraction) * free + self.end_fraction * held

    def _section_energy(self, u: NDArray, h0: NDArray, h1: NDArray, P_kPa: NDArray) -> NDArray:
        m = self.base
        act = m.actuator
        a = u[:, 0:1]
        b = u[:, 1:2] / act.ro_mm
        R, t = act.Ris_mm, act.tis_mm
        R_in, R_out = R - t / 2.0, R + t / 2.0
        # the angular nodes: side 1's arc (cos > 0), then side 2's; each half spans pi
        c = np.concatenate([ARC_COS, -ARC_COS])[None, :]
        w_phi = math.pi * np.concatenate([ARC_WEIGHTS, ARC_WEIGHTS])
        h = h0[:, None] + h1[:, None] * c
        lam_phi = a - b * R * c  # the sector's axial stretch at the lattice
        C1 = m.C1_MPa
        U = 0.0
        # the two silicone annuli, each sector an incompressible tube held at h Ris by the
        # lattice layer's faces: r^2 = (R_face h)^2 + (rho^2 - R_face^2) / lambda_phi
        for lo, hi, face in ((act.ri_mm, R_in, R_in), (R_out, act.ro_mm, R_out)):
            rho = 0.5 * (hi - lo) * _RHO_XI + 0.5 * (hi + lo)
            w_rho = 0.5 * (hi - lo) * _RHO_W * rho  # rho d rho
            r2 = (face * h[..., None]) ** 2 + (rho**2 - face**2) / lam_phi[..., None]
            lt2 = r2 / rho**2
            lz = a[..., None] - b[..., None] * rho * c[..., None]
            W = C1 * (lz * lz + lt2 + 1.0 / (lz * lz * lt2) - 3.0)
            U = U + np.sum(W * w_rho, axis=-1) @ w_phi
        # the cavity: radius rc(phi); its volume per unit length under lambda = a - b x with x
        # the current position (plane sections): integral of (a rc^2 / 2 - b cos rc^3 / 3)
        rc2 = (R_in * h) ** 2 - (R_in**2 - act.ri_mm**2) / lam_phi
        rc = np.sqrt(rc2)
        V = (0.5 * a * rc2 - b * c * rc2 * rc / 3.0) @ w_phi
        V0 = math.pi * act.ri_mm**2
        # the lattice: each half's flexure at its local stretch, and its strands' extra stretch
        n = ARC_COS.size
        lam = lam_phi
        al = math.radians(m.alpha_deg)
        s2, c2 = math.sin(al) ** 2, math.cos(al) ** 2
        if self.lattice == "frame":
            flex = _law_energy(m, lam)
            eps = np.sqrt(lam * lam * s2 + h * h * c2) / np.sqrt(lam * lam * s2 + c2) - 1.0
        else:
            kL = np.concatenate([np.repeat(m.k1L_N[:, None], n, 1),
                                 np.repeat(m.k2L_N[:, None], n, 1)], axis=1)
            flex = 0.5 * kL * (lam - 1.0) ** 2
            eps = np.sqrt(lam * lam * s2 + h * h * c2) - 1.0
        EA = self.tensile_E_MPa[:, None] * np.concatenate(
            [np.repeat(strand_area_mm2(m.d1_mm)[:, None], n, 1),
             np.repeat(strand_area_mm2(m.d2_mm)[:, None], n, 1)], axis=1)
        # two strands' length per unit axial length on each half: 2 / sin(alpha)
        stretch_energy = (2.0 / math.sin(al)) * 0.5 * EA * eps * eps
        w_mean = np.concatenate([ARC_WEIGHTS, ARC_WEIGHTS])
        U_lat = (flex + stretch_energy) @ w_mean
        P = np.asarray(P_kPa, dtype=float) * KPA_TO_MPA
        return U + U_lat - P * (V - V0)

    # ------------------------------------------------------------------------------------
    # derivatives

    def gradient(self, u: NDArray, P_kPa: NDArray) -> NDArray:
        """dPi/du (designs, 4), exact to round-off (complex step)."""
        g = np.empty(u.shape)
        for k in range(4):
            uc = u.astype(complex)
            uc[:, k] += 1j * _CSTEP
            g[:, k] = self.potential(uc, P_kPa).imag / _CSTEP
        return g

    def hessian(self, u: NDArray, P_kPa: NDArray) -> NDArray:
        """d2Pi/du2 (designs, 4, 4): forward differences of the exact gradient, symmetrised
        (~1e-7 relative: Newton's steps only; the gradient decides convergence)."""
        H = np.empty((*u.shape, 4))
        g0 = self.gradient(u, P_kPa)
        for k in range(4):
            up = u.copy()
            up[:, k] += _HSTEP
            H[:, :, k] = (self.gradient(up, P_kPa) - g0) / _HSTEP
        return 0.5 * (H + np.swapaxes(H, 1, 2))

    def load_scale_N(self, P_kPa: NDArray) -> NDArray:
        """The residual's reference force: the pressure on the lattice's inner face plus the
        body's axial stiffness per unit stretch (N)."""
        act = self.base.actuator
        R_in = act.Ris_mm - act.tis_mm / 2.0
        return (np.asarray(P_kPa, float) * KPA_TO_MPA * math.pi * R_in**2
                + self.base.axial_stiffness_N)


def _law_energy(m: ActuationModel, lam: NDArray) -> NDArray:
    """Integral from 1 to lambda of each half's reduced-law force (N), at the arc nodes
    (designs, 2 ARC_NODES: side 1's, then side 2's). Real or complex lambda: the cubic Hermite
    pieces are integrated exactly; beyond the table the force goes straight on."""
    laws = m.laws
    assert laws is not None
    n = ARC_COS.size
    nd = lam.shape[0]
    stacked = np.concatenate([lam[:, :n], lam[:, n:]])  # side 1's rows, then side 2's
    nodes = laws.nodes
    h = float(nodes[1] - nodes[0])
    n_int = nodes.size - 1
    C = laws._coef.reshape(2 * nd, n_int, 4)
    # each interval's full integral, cumulated from the first node
    full = h * (C[..., 0] + C[..., 1] / 2 + C[..., 2] / 3 + C[..., 3] / 4)
    cum = np.concatenate([np.zeros((2 * nd, 1)), np.cumsum(full, axis=1)], axis=1)
    j1 = round((1.0 - nodes[0]) / h)  # lambda = 1 is a node (tested in reduced_law)
    re = stacked.real
    j = np.clip(np.floor((re - nodes[0]) / h + 1e-9).astype(int), 0, n_int - 1)
    t = (stacked - nodes[j]) / h
    rows = np.arange(2 * nd)[:, None]
    c = C[rows, j]
    # inside an interval the cubic's own t (complex with the step), at its ends the end
    inside = (t.real >= 0.0) & (t.real <= 1.0)
    tc = np.where(inside, t, np.clip(t.real, 0.0, 1.0))
    part = h * tc * (c[..., 0] + tc * (c[..., 1] / 2 + tc * (c[..., 2] / 3 + tc * c[..., 3] / 4)))
    # beyond the table: F(end) + F'(end) (lambda - end), integrated
    F_end = ((c[..., 3] * tc + c[..., 2]) * tc + c[..., 1]) * tc + c[..., 0]
    dF_end = ((3.0 * c[..., 3] * tc + 2.0 * c[..., 2]) * tc + c[..., 1]) / h
    dx = (t - tc) * h
    E = cum[rows, j] + part + F_end * dx + 0.5 * dF_end * dx * dx - cum[:, j1:j1 + 1]
    return np.concatenate([E[:nd], E[nd:]], axis=1)


# ---------------------------------------------------------------------------------------------
# the minimum: Newton on the potential, continued in the pressure


def _fixed(H: NDArray, fix: NDArray) -> NDArray:
    """H with the fixed unknowns' rows and columns replaced by those of a unit matrix scaled
    to H's largest entry (they do not move, and do not count in the smallest eigenvalue)."""
    if not fix.any():
        return H
    H = H.copy()
    top = np.abs(H).max(axis=(1, 2))
    H[:, fix, :] = 0.0
    H[:, :, fix] = 0.0
    for k in np.nonzero(fix)[0]:
        H[:, k, k] = top
    return H


def _descent_step(H: NDArray, g: NDArray) -> NDArray:
    """-H^-1 g where H is positive definite; where it is not, the eigenvalues below a floor of
    1e-3 of the largest are raised to it, so the step still descends (never a singular solve)."""
    ev, V = np.linalg.eigh(H)
    top = np.abs(ev).max(axis=1, keepdims=True)
    ev = np.where(ev > 1e-8 * top, ev, np.maximum(1e-3 * top, np.abs(ev)))
    return -np.einsum("nij,nj->ni", V, np.einsum("nji,nj->ni", V, g) / ev)


def newton(em: EnergyModel, u: NDArray, P_kPa: NDArray, tol: float = GRADIENT_TOL,
           free: NDArray | None = None) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Newton with a backtracking line search on the potential, vectorized over designs.

    Returns u, the relative gradient, the iterations, the Hessian at the result and its
    smallest eigenvalue (relative to its largest). `free` (4,) bool: the unknowns that move
    (default all); the others stay where `u` has them. Where the Hessian is not positive definite
    the step is taken along a shifted Hessian (a descent direction all the same); a state is a
    minimum only if its gradient is below `tol` and its Hessian is positive definite.
    """
    u = u.copy()
    fix = np.zeros(4, bool) if free is None else ~np.asarray(free, bool)
    scale = em.load_scale_N(P_kPa)
    iters = np.zeros(em.n, dtype=int)
    res = np.full(em.n, np.inf)
    H = np.zeros((em.n, 4, 4))
    for _ in range(MAX_NEWTON):
        with np.errstate(invalid="ignore", divide="ignore"):
            g = em.gradient(u, P_kPa)
        g[:, fix] = 0.0
        res = np.where(np.all(np.isfinite(g), axis=1), np.max(np.abs(g), axis=1) / scale,
                       np.inf)
        active = ~(res < tol)
        if not active.any():
            break
        idx = np.nonzero(active & np.isfinite(res))[0]
        if idx.size == 0:
            break
        sub = em.take(idx) if idx.size < em.n else em
        with np.errstate(invalid="ignore", divide="ignore"):
            Hs = sub.hessian(u[idx], P_kPa[idx])
        ok_H = np.all(np.isfinite(Hs), axis=(1, 2))
        Hs = np.where(ok_H[:, None, None], Hs, np.eye(4)[None] * scale[idx, None, None])
        Hs = _fixed(Hs, fix)
        H[idx] = Hs
        du = _descent_step(Hs, g[idx])
        with np.errstate(invalid="ignore", divide="ignore"):
            pi0 = sub.potential(u[idx], P_kPa[idx])
        slope = np.sum(g[idx] * du, axis=1)
        t = np.ones(idx.size)
        # near the minimum the full step is taken (quadratic range); far from it, backtrack
        for _ in range(40):
            with np.errstate(invalid="ignore", divide="ignore"):
                pit = sub.potential(u[idx] + t[:, None] * du, P_kPa[idx])
            ok = np.isfinite(pit) & (pit <= pi0 + 1e-4 * t * slope + 1e-13 * np.abs(pi0))
            if ok.all():
                break
            t = np.where(ok, t, 0.5 * t)
        u[idx] = u[idx] + t[:, None] * du
        iters[idx] += 1
    ev_rel = np.full(em.n, np.nan)
    done = np.isfinite(res)
    if done.any():
        idx = np.nonzero(done)[0]
        sub = em.take(idx) if idx.size < em.n else em
        with np.errstate(invalid="ignore", divide="ignore"):
            Hs = sub.hessian(u[idx], P_kPa[idx])
        fin = np.all(np.isfinite(Hs), axis=(1, 2))
        Hs = _fixed(np.where(fin[:, None, None], Hs, np.nan_to_num(Hs)), fix)
        ev = np.linalg.eigvalsh(Hs)
        ev_rel[idx] = np.where(fin, ev[:, 0] / np.abs(ev).max(axis=1), np.nan)
        H[idx] = Hs
    return u, res, iters, H, ev_rel


def _pressure_gradient(em: EnergyModel, u: NDArray) -> NDArray:
    """d(gradient)/dP per kPa: Pi is linear in P, so it is a difference of two gradients."""
    n = em.n
    return em.gradient(u, np.ones(n)) - em.gradient(u, np.zeros(n))


def _stable(res: NDArray, ev_rel: NDArray) -> NDArray:
    return (res < GRADIENT_TOL) & (ev_rel > 1e-9)


def solve_energy(em: EnergyModel, pressures_kPa: NDArray) -> dict[str, NDArray]:
    """The potential's minimum at each pressure for every design, continued from P = 0.

    Steps of at most MAX_STEP_KPA with a tangent predictor; a step whose Newton fails (or
    lands on a state that is no minimum) is halved down to MIN_STEP_KPA. A design that cannot
    go on has lost its minimum: its `lost_kPa` is the last pressure it held, and its states
    past it are nan and not converged. Returns arrays (n_pressures, designs) in the order the
    pressures were given: the UNKNOWNS (theta_per_mm for theta), ``residual``,
    ``iterations``, ``converged``, ``min_eigenvalue`` (relative), and ``lost_kPa`` (designs,)
    (inf where the minimum was never lost).
    """
    p = np.asarray(pressures_kPa, dtype=float)
    n = em.n
    u = np.zeros((n, 4))
    u[:, 0] = 1.0
    u[:, 2] = 1.0
    P = np.zeros(n)
    lost = np.full(n, np.inf)
    alive = np.ones(n, dtype=bool)
    out: dict[str, NDArray] = {
        k: np.full((p.size, n), np.nan) for k in (*UNKNOWNS, "residual", "min_eigenvalue")}
    out["iterations"] = np.zeros((p.size, n), dtype=int)
    H = em.hessian(u, P)
    for j in np.argsort(p, kind="stable"):
        target = float(p[j])
        its = np.zeros(n, dtype=int)
        res = np.zeros(n)
        ev = np.linalg.eigvalsh(H)[:, 0] / np.abs(np.linalg.eigvalsh(H)).max(axis=1)
        step = np.full(n, MAX_STEP_KPA)
        while True:
            go = alive & (P < target)
            if not go.any():
                break
            idx = np.nonzero(go)[0]
            sub = em.take(idx)
            P1 = np.minimum(P[idx] + step[idx], target)
            dP = P1 - P[idx]
            # tangent predictor: H du/dP = -d(gradient)/dP
            rhs = _pressure_gradient(sub, u[idx]) * dP[:, None]
            du = _descent_step(H[idx], rhs)
            pred = u[idx] + np.where(np.isfinite(du), du, 0.0)
            with np.errstate(invalid="ignore", divide="ignore"):
                bad_pred = ~np.isfinite(sub.potential(pred, P1))
            pred[bad_pred] = u[idx][bad_pred]
            un, rn, itn, Hn, evn = newton(sub, pred, P1)
            ok = _stable(rn, evn)
            its[idx] += itn
            k_ok, k_bad = idx[ok], idx[~ok]
            u[k_ok], P[k_ok], H[k_ok] = un[ok], P1[ok], Hn[ok]
            res[k_ok], ev[k_ok] = rn[ok], evn[ok]
            step[k_ok] = np.minimum(step[k_ok] * 2.0, MAX_STEP_KPA)
            step[k_bad] = 0.5 * step[k_bad]
            gone = k_bad[step[k_bad] < MIN_STEP_KPA]
            lost[gone] = P[gone]
            alive[gone] = False
        if target == 0.0:
            un, res, _, H, ev = newton(em, u, np.zeros(n))
            u = un
        hold = alive & (P >= target)
        for k, name in enumerate(UNKNOWNS):
            out[name][j] = np.where(hold, u[:, k], np.nan)
        out["residual"][j] = np.where(hold, res, np.inf)
        out["min_eigenvalue"][j] = np.where(hold, ev, np.nan)
        out["iterations"][j] = its
    out["converged"] = out["residual"] < GRADIENT_TOL
    out["theta_per_mm"] = out["theta_ro"] / em.base.actuator.ro_mm
    out["lost_kPa"] = lost
    return out


# ---------------------------------------------------------------------------------------------
# the two tests of the strands' tensile stiffness: a straight symmetric robot's blocked force
# and its outer diameter against pressure


def blocked_force_N(em: EnergyModel, pressures_kPa: ArrayLike) -> dict[str, NDArray]:
    """The axial force a straight robot pushes with when held at its length (lambda_c = 1,
    theta = 0), at each pressure: the reaction dPi/d(lambda_c) with the ring free.

    Returns ``force_N``, ``hoop_mean``, ``residual``, ``converged`` (n_pressures, designs).
    The load a blocked robot puts on a kitchen scale under its cap.
    """
    p = np.sort(np.atleast_1d(np.asarray(pressures_kPa, float)))
    n = em.n
    free = np.array([False, False, True, True])
    u = np.tile(np.array([1.0, 0.0, 1.0, 0.0]), (n, 1))
    out: dict[str, NDArray] = {
        k: np.empty((p.size, n)) for k in ("force_N", "hoop_mean", "residual")}
    for j, P in enumerate(p):
        Pn = np.full(n, P)
        u, res, _, _, _ = newton(em, u, Pn, free=free)
        g = em.gradient(u, Pn)
        out["force_N"][j] = -g[:, 0]  # the cap pushes on the support: -dPi/d lambda_c
        out["hoop_mean"][j] = u[:, 2]
        out["residual"][j] = res
    out["converged"] = out["residual"] < GRADIENT_TOL
    out["pressure_kPa"] = p
    return out


def outer_diameter_mm(em: EnergyModel, sol: dict[str, NDArray]) -> NDArray:
    """The body's outer diameter at mid-length in the bending plane's normal, from the
    incompressible map of each sector (the free robot's states `sol` of `solve_energy`):
    r_o^2 = (R_out h)^2 + (ro^2 - R_out^2) / lambda, at phi = +-90 deg (cos phi = 0, where
    the bend does not change the stretch): what calipers across the body read."""
    act = em.base.actuator
    R_out = act.Ris_mm + act.tis_mm / 2.0
    h = sol["hoop_mean"]  # at cos(phi) = 0 the ring's shift adds nothing
    lam = sol["stretch_centre"]
    with np.errstate(invalid="ignore"):
        return 2.0 * np.sqrt((R_out * h) ** 2 + (act.ro_mm**2 - R_out**2) / lam)


# ---------------------------------------------------------------------------------------------
# what a state of the energy model reports


def _side_values(em: EnergyModel, u: NDArray) -> dict[str, NDArray]:
    """Per side (1, 2) at the states u (designs, 4): the largest hoop strain h - 1 over the
    half's arc (the radial growth the silicone sees: one quantity), the strands' largest
    stretch strain and tension, and the local axial stretch at the arc's ends."""
    m = em.base
    act = m.actuator
    a, b = u[:, 0:1], u[:, 1:2] / act.ro_mm
    al = math.radians(m.alpha_deg)
    s2, c2 = math.sin(al) ** 2, math.cos(al) ** 2
    out: dict[str, NDArray] = {}
    for side, d in ((1, m.d1_mm), (2, m.d2_mm)):
        c = (1.0 if side == 1 else -1.0) * np.concatenate([ARC_COS, [0.0, 1.0]])[None, :]
        h = u[:, 2:3] + u[:, 3:4] * c
        lam = a - b * act.Ris_mm * c
        if em.lattice == "frame":
            eps = np.sqrt(lam * lam * s2 + h * h * c2) / np.sqrt(lam * lam * s2 + c2) - 1.0
        else:
            eps = np.sqrt(lam * lam * s2 + h * h * c2) - 1.0
        EA = em.tensile_E_MPa * strand_area_mm2(d)
        out[f"radial_strain_{side}"] = np.max(h - 1.0, axis=1)
        out[f"strand_strain_{side}"] = np.max(eps, axis=1)
        out[f"strand_tension_N_{side}"] = EA * np.maximum(np.max(eps, axis=1), 0.0)
        gain = (m.resin_gain1 if side == 1 else m.resin_gain2)
        out[f"flex_strain_{side}"] = gain * np.max(np.abs(lam - 1.0), axis=1)
    return out


def energy_states(em: EnergyModel, p: NDArray, sol: dict[str, NDArray]) -> list:
    """The ActuationStates of design 0 of `em` at the pressures `p` (the order of `sol`),
    with the warnings of model/states.py and, past a lost minimum, what happened there."""
    from dasper.model.states import (
        ActuationState,
        StateWarning,
        shape_quantities,
        state_warnings,
    )

    m = em.base
    act = m.actuator
    lost = float(sol["lost_kPa"][0])
    states = []
    for j, P in enumerate(p):
        u = np.array([[sol[k][j, 0] for k in UNKNOWNS]])
        conv = bool(sol["converged"][j, 0])
        res = float(sol["residual"][j, 0])
        shp = shape_quantities(u[:, 0], u[:, 1] / act.ro_mm, act.L_mm)
        ro = act.ro_mm
        lam1, lam2 = float(u[0, 0] - u[0, 1]), float(u[0, 0] + u[0, 1])  # b ro = theta_ro
        sv = _side_values(em, u) if conv else {}

        def pair(key: str, sv: dict[str, NDArray] = sv) -> tuple[float, float]:
            if not sv:
                return (math.nan, math.nan)
            return (float(sv[key + "_1"][0]), float(sv[key + "_2"][0]))

        radial = pair("radial_strain")
        strand = pair("strand_strain")
        flex = pair("flex_strain")
        resin = max(strand[0] + flex[0], strand[1] + flex[1]) if sv else math.nan
        max_strain = max(abs(lam1 - 1.0), abs(lam2 - 1.0)) if conv else math.nan
        if conv:
            found = state_warnings(m, float(P), True, res, lam1, lam2, max_strain, resin,
                                   max(radial), (1.0, 1.0))
            # the hoop strain is an output of the energy model, not an assumption it steps
            # past: its caution (the paper's A1) does not apply
            found = [f for f in found if not f.kind.startswith("radial strain")]
        else:
            why = (f"no minimum of the potential past {lost:g} kPa: the wall balloons or the "
                   "pressure passed a limit point, so there is no state here")
            found = [StateWarning("lost minimum", lost, f"{why}", reason=why)]
        tip_x = float(shp["tip_x_mm"][0]) if conv else math.nan
        radius = float(shp["bend_radius_mm"][0]) if conv else math.nan
        states.append(ActuationState(
            pressure_kPa=float(P),
            stretch_centre=float(u[0, 0]),
            theta_per_mm=float(u[0, 1] / ro),
            bend_angle_deg=float(shp["bend_angle_deg"][0]),
            bend_angle_signed_deg=float(shp["bend_angle_signed_deg"][0]),
            bend_radius_mm=None if not math.isfinite(radius) else radius,
            elongation_mm=float(shp["elongation_mm"][0]),
            tip_mm=(abs(tip_x), float(shp["tip_z_mm"][0])),
            tip_x_mm=tip_x,
            side_stretch=(lam1, lam2),
            max_strain=max_strain,
            resin_strain=resin,
            converged=conv,
            residual=res,
            iterations=int(sol["iterations"][j, 0]),
            warnings=tuple(f.text for f in found),
            strand_tension_N=pair("strand_tension_N"),
            strand_strain=strand,
            radial_strain=radial,
            findings=tuple(found),
        ))
    return states
