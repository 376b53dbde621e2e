"""The equilibrium of the balance (model/balance.py) at a list of pressures: damped Newton,
continued from P = 0 with a tangent predictor, a failed step halved (docs/model.md sec. 9.2).

Every state carries its relative residual; `converged` means it is below RESIDUAL_TOL.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.balance import (
    ActuationModel,
    balance,
    in_domain,
    potential_N,
    relative_residual,
)
from dasper.model.units import KPA_TO_MPA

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


#: the Jacobian of the balance at a state (J11, J12, J21, J22), with d(R_F, R_M)/dP after it
#: when the strands carry the pressure
Jacobian = tuple[NDArray, ...]


def newton(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray, tol: float = RESIDUAL_TOL
           ) -> tuple[NDArray, NDArray, NDArray, NDArray, Jacobian]:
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
        RF, RM, J11, J12, J21, J22, scale, *dRdP = balance(m, a, b, P, not m.closed_form)
        res = np.where(in_domain(m, a, b), relative_residual(RF, RM, scale, ro), np.inf)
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
                    ok = in_domain(m, at, bt) & (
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
                    inside = in_domain(m, at, bt)
                    RFt, RMt, *_j, sc = balance(m, np.where(inside, at, a),
                                                 np.where(inside, bt, b), P)
                    rt = relative_residual(RFt, RMt, sc, ro)
                    ok = inside & (rt * rt <= (1.0 - 2e-4 * t) * merit0)
                bad = need & ~ok
                if not bad.any():
                    break
                t = np.where(bad, 0.5 * t, t)
        else:
            # in domain is still required: halve until it holds
            for _ in range(30):
                bad = active & ~in_domain(m, a + t * da, b + t * db)
                if not bad.any():
                    break
                t = np.where(bad, 0.5 * t, t)
        a = a + t * da
        b = b + t * db
        iters = iters + active
    # d(R_F, R_M)/dP ride along: the strand-loaded predictor needs them
    return a, b, res, iters, (J11, J12, J21, J22, *dRdP)


def _tangent(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray, dP_kPa: NDArray,
             J: Jacobian | None = None) -> tuple[NDArray, NDArray]:
    """Predictor: d(a, b)/dP dP from J d(a, b) = -dR/dP dP; dR/dP = (-pi ri^2, 0) for the
    paper's model, analytic through the strands' pull when they carry the pressure too."""
    if J is None:
        J = balance(m, a, b, P_kPa * KPA_TO_MPA)[2:6]
    J11, J12, J21, J22 = J[:4]
    det = J11 * J22 - J12 * J21
    if m.closed_form:
        dF = dP_kPa * KPA_TO_MPA * m.cap_area_mm2
        return J22 * dF / det, -J21 * dF / det
    dRF, dRM = J[4:6] if len(J) == 6 else balance(m, a, b, P_kPa * KPA_TO_MPA, True)[7:9]
    gF, gM = -dRF * dP_kPa, -dRM * dP_kPa
    return (gF * J22 - gM * J12) / det, (gM * J11 - gF * J21) / det


def _advance(m: ActuationModel, a: NDArray, b: NDArray, P0: NDArray, P1: NDArray,
             depth: int = 0, J: Jacobian | None = None
             ) -> tuple[NDArray, NDArray, NDArray, NDArray, Jacobian | None]:
    """Continue the converged states (a, b) at P0 to P1 (arrays); halve the step where needed.

    J: the Jacobian at (a, b, P0) if known. Returns a, b, residual, iterations, and the
    Jacobian at the new states (None after a halving).
    """
    da, db = _tangent(m, a, b, P0, P1 - P0, J)
    ap, bp = a + da, b + db
    # a predictor outside the domain falls back to the last converged state
    keep = in_domain(m, ap, bp)
    ap, bp = np.where(keep, ap, a), np.where(keep, bp, b)
    an, bn, res, it, Jn = newton(m, ap, bp, P1)
    failed = ~(res < RESIDUAL_TOL)
    if failed.any() and depth < MAX_HALVINGS:
        idx = np.nonzero(failed)[0]
        sub = m.take(idx)
        P0s, P1s = P0[idx], P1[idx]
        Pm = 0.5 * (P0s + P1s)
        a2, b2, _, i2, _ = _advance(sub, a[idx], b[idx], P0s, Pm, depth + 1)
        a3, b3, r3, i3, _ = _advance(sub, a2, b2, Pm, P1s, depth + 1)
        an[idx], bn[idx], res[idx] = a3, b3, r3
        it[idx] += i2 + i3
        return an, bn, res, it, None
    return an, bn, res, it, Jn


def check_pressures(pressures_kPa: ArrayLike) -> NDArray:
    """The pressures as a 1-d float array; ValueError naming the rule for any other input."""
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
    p = check_pressures(pressures_kPa)
    shape = m.k1L_N.shape
    # the solver works on flat design arrays; the results take the design shape again
    flat = m.flat()
    n = flat.k1L_N.shape
    a = np.ones(n)
    b = np.zeros(n)
    P = 0.0
    order = np.argsort(p, kind="stable")
    out = {k: np.empty((p.size, *n)) for k in ("stretch_centre", "theta_per_mm", "residual")}
    out["iterations"] = np.zeros((p.size, *n), dtype=int)
    res = np.zeros(n)  # the exact unloaded state: lambda = 1, theta = 0
    J: Jacobian | None = None  # the Jacobian at the current states, reused by the next predictor
    for j in order:
        target = p[j]
        its = np.zeros(n, dtype=int)
        while P < target:
            step = min(MAX_STEP_KPA, target - P)
            a, b, res_new, it, J = _advance(flat, a, b, np.full(n, P), np.full(n, P + step), 0, J)
            res, its = res_new, its + it
            P = P + step if P + step < target else target
        if target == 0.0:
            a, b, res, _, J = newton(flat, a, b, np.zeros(n))
        out["stretch_centre"][j] = a
        out["theta_per_mm"][j] = b
        out["residual"][j] = res
        out["iterations"][j] = its
    out["converged"] = out["residual"] < RESIDUAL_TOL
    return {k: v.reshape((p.size, *shape)) for k, v in out.items()}

