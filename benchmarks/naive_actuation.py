"""The naive alternatives to the actuation solver, for the benchmarks only: fsolve on the
paper's (R_b, psi) from a fixed start, and the convergence map of both solvers over a grid.

Moved out of model/actuation.py (issue 12): nothing in the shipped pipeline uses them.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike

from dasper.model.actuation import ActuationModel, sweep
from dasper.model.balance import balance
from dasper.model.equilibrium import (
    RESIDUAL_TOL,  # noqa: F401  (the tolerance the map's "converged" refers to)
    check_pressures,
)
from dasper.model.geometry import Actuator
from dasper.model.units import KPA_TO_MPA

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

    sub = m if index is None else m.take(np.array([index]))
    P = np.array([pressure_kPa * KPA_TO_MPA])
    ro, L = sub.section.outer_mm, sub.L_mm

    def f(x):
        a = np.array([x[0] * x[1] / L])
        b = np.array([x[1] / L])
        RF, RM, *_rest, scale = balance(sub, a, b, P)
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
# where methods fail


def convergence_map(
    d1_mm: ArrayLike,
    d2_mm: ArrayLike,
    pressures_kPa: ArrayLike,
    actuator: Actuator | None = None,
    naive: bool = True,
    naive_start: tuple[float, float] = (100.0, 0.5),
    model: dict | None = None,
) -> dict[str, np.ndarray]:
    """Convergence and residual of our solver and of the naive one over a (d1, d2, P) grid.

    Returns arrays of shape (n_pressures, n_d1, n_d2): ``ours_converged``, ``ours_residual``,
    ``ours_iterations``, ``valid`` (our state carries no warning), and with `naive`:
    ``naive_converged`` (fsolve's flag and residual < 1e-8), ``naive_residual``,
    ``naive_agrees`` (converged to our state: |d lambda_c| < 1e-6 and |d theta| L < 1e-6 rad).
    `model`: keyword arguments of `ActuationModel.of` (lattice_law, strand_model).
    """
    d1 = np.asarray(d1_mm, dtype=float)
    d2 = np.asarray(d2_mm, dtype=float)
    p = check_pressures(pressures_kPa)
    D1, D2 = np.meshgrid(d1, d2, indexing="ij")
    kw = dict(model or {})
    out = sweep(D1, D2, p, actuator, **kw)
    res = {
        "d1_mm": d1, "d2_mm": d2, "pressure_kPa": p,
        "ours_converged": out["converged"], "ours_residual": out["residual"],
        "ours_iterations": out["iterations"], "valid": out["valid"],
    }
    if naive:
        m = ActuationModel.of(actuator, D1.ravel(), D2.ravel(), **kw)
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
