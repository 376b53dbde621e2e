"""The strands' tensile modulus, fitted to a cast robot: its outer diameter against pressure, or
its blocked force (held at its length, pressurised), predicted by the energy model
(model/energy.py).

A coupon pull measures the lattice's flexure; the ring's growth under pressure is held by the
strands' tension, a different load on the same resin. The two moduli are fitted apart: the
flexural one from coupons (model/calibration.py), the tensile one here, as a scale on the
flexural one. Where no robot is measured the tensile scale is 1 (the flexural modulus), and the
outputs say so. No I/O here; units mm, N, kPa, MPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dasper.model.calibration import CalibrationError
from dasper.model.constants import Material
from dasper.model.geometry import Actuator

#: what a robot test measures: "diameter" (outer diameter at mid-length, mm, calipers) or
#: "blocked_force" (N: the robot held at its length pushes its cap on a kitchen scale)
ROBOT_KINDS = ("diameter", "blocked_force")
#: the tensile scale is searched in this range (a factor on the flexural modulus)
SCALE_RANGE = (0.05, 50.0)
#: below this |d ln(prediction) / d ln(scale)| the test hardly sees the tensile modulus: a
#: 1 % measurement error then moves the fitted scale by more than 1 / this percent
WEAK_SENSITIVITY = 0.02


@dataclass(frozen=True)
class RobotTest:
    """A cast, straight, symmetric robot (d1 = d2 = `actuator.d1_mm`) measured at pressures."""

    name: str
    kind: str
    actuator: Actuator
    resin: str
    pressures_kPa: tuple[float, ...]
    values: tuple[float, ...]  # mm (diameter) or N (blocked force), one per pressure

    def __post_init__(self) -> None:
        where = f"robot {self.name!r}"
        if self.kind not in ROBOT_KINDS:
            raise CalibrationError(f"{where}: kind must be one of {list(ROBOT_KINDS)} "
                                   f"(got {self.kind!r})")
        if abs(self.actuator.d1_mm - self.actuator.d2_mm) > 1e-12:
            raise CalibrationError(f"{where}: the tensile test needs a symmetric robot "
                                   f"(d1 {self.actuator.d1_mm:g} != d2 {self.actuator.d2_mm:g})")
        if not self.pressures_kPa or len(self.pressures_kPa) != len(self.values):
            raise CalibrationError(f"{where}: pressures_kPa and values must be equally long "
                                   f"and not empty (got {len(self.pressures_kPa)} and "
                                   f"{len(self.values)})")
        for p in self.pressures_kPa:
            if not (math.isfinite(p) and p > 0):
                raise CalibrationError(f"{where}: pressures_kPa must be > 0 (got {p!r})")
        for v in self.values:
            if not (math.isfinite(v) and v > 0):
                raise CalibrationError(f"{where}: values must be > 0 (got {v!r})")

    @property
    def unit(self) -> str:
        return "mm" if self.kind == "diameter" else "N"


@dataclass(frozen=True)
class RobotFit:
    """One robot test against the fitted tensile modulus."""

    name: str
    kind: str
    d_mm: float
    pressures_kPa: tuple[float, ...]
    measured: tuple[float, ...]
    fitted: tuple[float, ...]
    rms_error: float  # relative, over the pressures
    sensitivity: float  # d ln(prediction) / d ln(scale) at the fit, mean over the pressures
    loo_scale: float | None  # the scale fitted without this test (None: it is the only one)


@dataclass(frozen=True)
class TensileFit:
    """The strands' tensile modulus: E_t = scale x the flexural E_eff."""

    resin: str
    E_flexural_Pa: float
    scale: float
    band: float | None  # RMS of the leave-one-out scales' relative spread (None: one test)
    robots: tuple[RobotFit, ...]
    warnings: tuple[str, ...] = ()
    fitted: bool = True  # False: no robot was measured, the scale is 1 (the flexural modulus)

    @property
    def E_tensile_Pa(self) -> float:
        return self.scale * self.E_flexural_Pa


#: what every output says when no robot was fitted
NOT_FITTED = ("no robot test: the strands' tensile modulus is taken equal to the flexural one "
              "(a diameter-vs-pressure or blocked-force [[robot]] sample fits it)")


def flexural_default(resin: Material, resin_key: str) -> TensileFit:
    """The tensile 'fit' of a calibration with coupons and no robot: scale 1, said so."""
    return TensileFit(resin_key, resin.E_Pa, 1.0, None, (), (NOT_FITTED,), fitted=False)


def predict_robot(test: RobotTest, resin: Material, tensile_scale: float) -> NDArray:
    """The test's reading at each of its pressures (nan past a lost minimum)."""
    from dasper.model.balance import ActuationModel
    from dasper.model.energy import EnergyModel, blocked_force_N, outer_diameter_mm, solve_energy

    base = ActuationModel.of(test.actuator, resin=resin, lattice_law="linear",
                             strand_model="none")
    em = EnergyModel.of(base, tensile_E_MPa=base.E_MPa * tensile_scale)
    p = np.asarray(test.pressures_kPa, dtype=float)
    if test.kind == "blocked_force":
        out = blocked_force_N(em, p)
        order = np.argsort(p, kind="stable")
        values = np.empty(p.size)
        values[order] = np.where(out["converged"][:, 0], out["force_N"][:, 0], np.nan)
        return values
    sol = solve_energy(em, p)
    return np.where(sol["converged"][:, 0], outer_diameter_mm(em, sol)[:, 0], np.nan)


def _misfit(tests: list[RobotTest], resin: Material, log_scale: float) -> float:
    total = 0.0
    for t in tests:
        pred = predict_robot(t, resin, math.exp(log_scale))
        if not np.all(np.isfinite(pred)):
            return math.inf  # a lost minimum at a measured pressure: not this scale
        total += float(np.sum((pred / np.asarray(t.values) - 1.0) ** 2))
    return total


def _fit_scale(tests: list[RobotTest], resin: Material) -> float:
    from scipy.optimize import minimize_scalar

    lo, hi = (math.log(v) for v in SCALE_RANGE)
    # a coarse scan first: the misfit is not convex where a low scale loses the minimum
    grid = np.linspace(lo, hi, 11)
    costs = [_misfit(tests, resin, g) for g in grid]
    k = int(np.argmin(costs))
    if not math.isfinite(costs[k]):
        raise CalibrationError("robot tests: no tensile scale in "
                               f"{SCALE_RANGE[0]:g}..{SCALE_RANGE[1]:g} x the flexural modulus "
                               "holds the robots at the measured pressures (each loses its "
                               "equilibrium): check the pressures and the geometry")
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    res = minimize_scalar(lambda x: _misfit(tests, resin, x), bounds=(a, b), method="bounded",
                          options={"xatol": 1e-5})
    return float(math.exp(res.x))


def fit_tensile(tests: list[RobotTest], resin: Material, resin_key: str,
                flexural_source: str) -> TensileFit:
    """Fit the tensile scale (on `resin`'s modulus, the flexural one) to the robot tests by
    least squares on the relative errors; the band is the leave-one-out scales' spread.

    `flexural_source` says where `resin`'s modulus came from (named in a warning when it is
    the data sheet's)."""
    if not tests:
        raise CalibrationError("no [[robot]] tests to fit the tensile modulus to")
    keys = {t.resin for t in tests}
    if len(keys) != 1 or resin_key not in keys:
        raise CalibrationError(f"robot tests: one resin per samples file, the coupons' "
                               f"({resin_key}) (got {sorted(keys)})")
    scale = _fit_scale(tests, resin)
    warnings = []
    if flexural_source:
        warnings.append(flexural_source)
    robots = []
    loo = []
    for i, t in enumerate(tests):
        pred = predict_robot(t, resin, scale)
        up = predict_robot(t, resin, scale * 1.05)
        with np.errstate(invalid="ignore", divide="ignore"):
            sens = float(np.nanmean(np.log(up / pred) / math.log(1.05)))
        rest = tests[:i] + tests[i + 1:]
        s_loo = _fit_scale(rest, resin) if rest else None
        if s_loo is not None:
            loo.append(s_loo / scale - 1.0)
        rms = float(np.sqrt(np.mean((pred / np.asarray(t.values) - 1.0) ** 2)))
        robots.append(RobotFit(t.name, t.kind, t.actuator.d1_mm, t.pressures_kPa, t.values,
                               tuple(float(v) for v in pred), rms, sens, s_loo))
        if abs(sens) < WEAK_SENSITIVITY:
            warnings.append(
                f"robot {t.name!r} hardly sees the tensile modulus (its {t.kind} moves by "
                f"{abs(sens):.3g} % per % of it): a 1 % reading error moves the scale by "
                f"{1 / max(abs(sens), 1e-9):.0f} %")
    band = float(np.sqrt(np.mean(np.square(loo)))) if loo else None
    if band is None:
        warnings.append("one robot test: no leave-one-out band (two or more make one)")
    return TensileFit(resin_key, resin.E_Pa, scale, band, tuple(robots), tuple(warnings))

