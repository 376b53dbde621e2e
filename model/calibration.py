"""Calibration from the lab's own tests: the resin's effective modulus (one scale) and the
as-printed strand-diameter offset from pulled lattice coupons, the silicone's C1 from a pulled
cylinder, with residuals, leave-one-out errors and the band they imply (docs/calibration.md).

No file I/O here: dasper/calibration_io.py reads the samples and writes the calibration file.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol as TypingProtocol
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import Limit, Material, Silicone
from dasper.model.geometry import LatticeGeometry
from dasper.model.stiffness import lattice_stiffness_N_per_m, resolve_material
from dasper.model.units import MM

#: Region rules for the protocol stiffness ("the average gradient in the linear region",
#: paper Sec. IV-A-1), the same as `dasper coupon --linear-region`: see `linear_region`.
REGIONS = ("auto", "all", "first-N")

#: rule "auto": every increment's slope in the region stays within this fraction of the
#: region's mean slope (dasper coupon's DEFAULT_LINEARITY_TOL, the same reasoning)
LINEAR_REGION_TOLERANCE = Limit(
    0.10, "-", "[choice] a reader of a force-elongation plot calls a part linear while its "
    "slope changes by less than ~10 % (dasper/cli/cmd_coupon.py DEFAULT_LINEARITY_TOL)")


def check_region(region: str) -> str:
    """A region rule's name, or ValueError naming the rule."""
    m = re.fullmatch(r"first-(\d+)", str(region))
    if region in ("auto", "all") or (m and int(m.group(1)) >= 1):
        return region
    raise ValueError(f"region must be auto, all or first-N with N >= 1 (got {region!r})")


#: A force may fall between two successive points by this fraction of the curve's force range
#: before the curve is called not monotonic (measurement noise, the gauge's resolution).
MONOTONIC_TOLERANCE = Limit(
    0.05, "-", "[choice] 5 % of the force range: the paper's trial deviation (<= 0.02 N) is "
    "~10 % of the softest coupon's range only at its first increments")

#: A fitted scale outside this range means the data are in other units than the file says
#: (N/mm for N/m, mN for N, m for mm), not that the resin differs: refused.
SCALE_RANGE = Limit(
    10.0, "x", "[choice] the raw models stay within 4x of the paper's coupons; a factor 1000 "
    "(a unit prefix) lies far outside a factor 10 either way")

#: C1 outside this range (kPa) is not a casting silicone: refused as a unit error.
C1_RANGE_KPA = (1.0, 1000.0)
C1_RANGE_SOURCE = ("[choice] Ecoflex 00-10 to Dragon Skin 30 span ~5..150 kPa; a factor of "
                   "~1000 outside means kPa/MPa or mm2/m2 mixed up")

#: Elongations that reach less than this fraction of the protocol's stroke, or more than its
#: inverse times it, are in other units than mm.
STROKE_MISMATCH = 3.0

#: A band (RMS of the leave-one-out errors) wider than this is refused unless allowed
#: (`allow_wide_band`): the fit is kept only when asked for.
WIDE_BAND = Limit(
    0.50, "-", "[choice] at +-50 % the band's low end is half the prediction and its high end "
    "three times the low: the band cannot tell a lattice from one with strands ~16 % thinner "
    "(stiffness ~ d^4), so it does not serve choosing a design")

#: A band at or above this is refused always, allowed or not: 1 - band, the low end of every
#: prediction and the low corner of the modulus (or C1) in every actuation band, would be zero
#: or negative (not a limit chosen, the arithmetic of a relative band).
MAX_BAND = 1.0


class CalibrationError(ValueError):
    """A fit that cannot be made or would mislead: the message says why and what to do."""


# ---------------------------------------------------------------------------------------------
# the test protocol and the protocol stiffness of a curve


@dataclass(frozen=True)
class Protocol:
    """How a coupon was pulled: increments of step_mm to stroke_mm, `trials` times, and the rule
    that turns a force-elongation curve into one stiffness (`region`)."""

    step_mm: float = 5.0
    stroke_mm: float = 30.0
    trials: int = 5
    region: str = "auto"

    def __post_init__(self) -> None:
        for name in ("step_mm", "stroke_mm"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"protocol {name} must be a number > 0 (got {v!r})")
        if self.step_mm > self.stroke_mm:
            raise ValueError(f"protocol step_mm must not exceed stroke_mm "
                             f"(got {self.step_mm:g} > {self.stroke_mm:g})")
        if isinstance(self.trials, bool) or int(self.trials) != self.trials or self.trials < 1:
            raise ValueError(f"protocol trials must be a whole number >= 1 (got {self.trials!r})")
        check_region(self.region)

    @property
    def elongations_mm(self) -> NDArray:
        """The increments 0, step, 2 step, ... up to the stroke (the stroke included)."""
        n = math.floor(self.stroke_mm / self.step_mm + 1e-9)
        x = self.step_mm * np.arange(n + 1)
        if x[-1] < self.stroke_mm - 1e-9:
            x = np.append(x, self.stroke_mm)
        return x


@dataclass(frozen=True)
class Region:
    """The increments a protocol stiffness averages: indices first..last (inclusive)."""

    stiffness_N_per_m: float
    first: int
    last: int
    slopes_N_per_m: tuple[float, ...]


def region_increments(slopes_N_per_m: ArrayLike, region: str = "auto",
                      tolerance: float = LINEAR_REGION_TOLERANCE.value) -> int:
    """How many increments, from the first, the region rule takes (the rules: `linear_region`);
    ValueError for a rule that is not one, or first-N past the curve's increments."""
    check_region(region)
    n = np.asarray(slopes_N_per_m, dtype=float).size
    if region == "all":
        return n
    if region == "auto":
        return linear_run_length(slopes_N_per_m, tolerance)
    k = int(region.split("-")[1])
    if k > n:
        raise ValueError(f"region {region} needs {k} increments; the curve has {n}")
    return k


def region_how(region: str, increments: int, tolerance: float) -> str:
    """In words, how the region rule chose its increments."""
    if region == "all":
        return "all increments"
    if region == "auto":
        return (f"auto: the longest run from the start whose increment slopes stay within "
                f"{100 * tolerance:g} % of their mean")
    return f"the first {increments} increment(s), as asked"


def linear_run_length(slopes_N_per_m: ArrayLike,
                      tolerance: float = LINEAR_REGION_TOLERANCE.value) -> int:
    """Rule "auto": how many increments, from the first, make the longest run in which every
    increment's slope lies within `tolerance` of the run's mean slope (at least 1)."""
    slopes = np.asarray(slopes_N_per_m, dtype=float)
    k = 1
    for j in range(2, slopes.size + 1):
        run = slopes[:j]
        if np.all(np.abs(run - run.mean()) <= tolerance * abs(run.mean())):
            k = j
        else:
            break
    return k


def linear_region(elongation_mm: ArrayLike, force_N: ArrayLike, region: str = "auto"
                  ) -> Region:
    """The average gradient of a curve's linear region, and which increments that is.

    The rules of `dasper coupon --linear-region` (dasper/cli/cmd_coupon.py), so a measured curve
    and a simulated one are read alike:
    - "auto": the longest run of increments from the first in which every increment's slope
      lies within LINEAR_REGION_TOLERANCE of the run's mean slope (at least the first
      increment). A helix lattice stiffens as it straightens, so its straightest part is
      the start.
    - "all": every increment (on equal steps, the secant over the whole stroke).
    - "first-N": the first N increments.
    The stiffness is the mean of the region's increment slopes. A curve that does not start
    at zero elongation gets the point (0, 0) first: elongation is measured from the unloaded
    coupon.
    """
    check_region(region)
    x = np.asarray(elongation_mm, dtype=float)
    f = np.asarray(force_N, dtype=float)
    if x.size and x[0] > 0:
        x, f = np.concatenate([[0.0], x]), np.concatenate([[0.0], f])
    if x.size < 2:
        raise ValueError("a curve needs at least one increment (two points)")
    slopes = np.diff(f) / (np.diff(x) * MM)
    k = region_increments(slopes, region)
    return Region(float(np.mean(slopes[:k])), 0, k - 1, tuple(float(v) for v in slopes))


@dataclass(frozen=True)
class ProtocolReading:
    """A simulated pull read as the paper's protocol reads a measured one: the mean slope of
    the linear region's increments (only converged increments count) and where that is."""

    stiffness_N_per_m: float
    increments: int
    stroke_mm: tuple[float, float]
    how: str


def read_protocol(stroke_mm: ArrayLike, force_N: ArrayLike, converged: ArrayLike,
                  region: str = "auto", tolerance: float = LINEAR_REGION_TOLERANCE.value
                  ) -> ProtocolReading | None:
    """The protocol stiffness of a simulated curve (points from stroke 0), None when no
    increment converged."""
    x = np.asarray(stroke_mm, dtype=float)
    slopes = np.diff(np.asarray(force_N, dtype=float)) / (np.diff(x) * MM)
    good = slopes[np.asarray(converged, dtype=bool)[1:]]
    if good.size == 0:
        return None
    k = region_increments(good, region, tolerance)
    return ProtocolReading(float(np.mean(good[:k])), k, (0.0, float(x[k])),
                           region_how(region, k, tolerance))


def protocol_stiffness_N_per_m(elongation_mm: ArrayLike, force_N: ArrayLike,
                               region: str = "auto") -> float:
    """One curve's protocol stiffness (N/m) by the named region rule (`linear_region`)."""
    return linear_region(elongation_mm, force_N, region).stiffness_N_per_m


# ---------------------------------------------------------------------------------------------
# what the model predicts for a coupon


@dataclass(frozen=True)
class Coupon:
    """A pull-test coupon's design: a symmetric lattice of strand diameter d_mm."""

    d_mm: float
    radius_mm: float = 5.0
    alpha_deg: float = 15.0
    layers: int = 10

    def geometry(self, offset_mm: float = 0.0) -> LatticeGeometry:
        d = self.d_mm + offset_mm
        return LatticeGeometry(radius_mm=self.radius_mm, alpha_deg=self.alpha_deg,
                               layers=self.layers, d1_mm=d, d2_mm=d)


class CouponPredictor(TypingProtocol):
    """The model behind a calibration: coupon and resin -> the predicted pull test.

    Force must scale exactly with the resin's modulus at fixed geometry (true of elastic beams,
    linear or geometrically nonlinear): the fit then needs one model run per coupon.
    """

    @property
    def name(self) -> str:
        """What the model is, as the calibration file records it (read-only)."""
        ...

    def curve_N(self, coupon: Coupon, material: Material, elongation_mm: NDArray,
                offset_mm: float = 0.0) -> NDArray: ...

    def protocol_stiffness_N_per_m(self, coupon: Coupon, material: Material,
                                   protocol: Protocol, offset_mm: float = 0.0) -> float: ...


@dataclass(frozen=True)
class LinearPredictor:
    """The linear closed form (model/stiffness.py): F = K x at every elongation, so every
    region rule gives K."""

    name: str = "linear closed form (Castigliano)"

    def stiffness_N_per_m(self, coupon: Coupon, material: Material,
                          offset_mm: float = 0.0) -> float:
        g = coupon.geometry(offset_mm)
        return float(lattice_stiffness_N_per_m(g.d1_mm, g.radius_mm, g.alpha_deg, g.layers,
                                               material))

    def curve_N(self, coupon: Coupon, material: Material, elongation_mm: NDArray,
                offset_mm: float = 0.0) -> NDArray:
        k = self.stiffness_N_per_m(coupon, material, offset_mm)
        return k * np.asarray(elongation_mm, dtype=float) * MM

    def protocol_stiffness_N_per_m(self, coupon: Coupon, material: Material,
                                   protocol: Protocol, offset_mm: float = 0.0) -> float:
        return self.stiffness_N_per_m(coupon, material, offset_mm)


class FramePredictor:
    """The geometrically nonlinear frame (model/coupon_pull.py coupon_test): the free coupon,
    one end plate clamped, the other pulled, as `dasper coupon` simulates it.

    The path under displacement control does not depend on E (every beam stiffness is
    proportional to it), so each coupon geometry is solved once, at the data sheet's modulus,
    and its force scaled by E / E_solved: a fit of the scale costs one solve per coupon and
    diameter. Forces between the solved increments are interpolated monotonically (PCHIP).
    """

    name = "nonlinear frame (corotational coupon test)"

    def __init__(self, progress: Callable[[str], None] | None = None,
                 elements_per_segment: int | None = None) -> None:
        self._cache: dict[tuple, tuple[NDArray, NDArray, float]] = {}
        self._say = progress or (lambda _m: None)
        self._elements = elements_per_segment

    def _solve(self, coupon: Coupon, material: Material, stroke_mm: float, step_mm: float,
               offset_mm: float) -> tuple[NDArray, NDArray]:
        from dasper.model.coupon_pull import DEFAULT_COUPON_ELEMENTS, coupon_test

        g = coupon.geometry(offset_mm)
        key = (round(g.d1_mm, 9), g.radius_mm, g.alpha_deg, g.layers, material.poisson,
               float(stroke_mm), float(step_mm))
        if key not in self._cache:
            self._say(f"nonlinear frame: coupon d {g.d1_mm:.4g} mm to {stroke_mm:g} mm")
            curve = coupon_test(g.d1_mm, g.d2_mm, g.radius_mm, g.alpha_deg, g.layers,
                                stroke_mm, step_mm, material,
                                self._elements or DEFAULT_COUPON_ELEMENTS)
            if not (curve.completed and np.all(curve.converged)):
                raise ArithmeticError(f"nonlinear frame did not reach {stroke_mm:g} mm on the "
                                      f"d {g.d1_mm:.4g} mm coupon: {curve.message}")
            self._cache[key] = (curve.stroke_mm, curve.force_N / material.E_Pa, material.E_Pa)
        x, f_per_E, _ = self._cache[key]
        return x, f_per_E * material.E_Pa

    def curve_N(self, coupon: Coupon, material: Material, elongation_mm: NDArray,
                offset_mm: float = 0.0) -> NDArray:
        from scipy.interpolate import PchipInterpolator

        e = np.asarray(elongation_mm, dtype=float)
        reach = float(e.max()) if e.size else 0.0
        # solve in the paper's 5 mm increments (finer when the curve is short) to the reach
        stroke = max(reach, 1e-3)
        x, f = self._solve(coupon, material, stroke, min(5.0, stroke), offset_mm)
        return PchipInterpolator(x, f)(e)

    def protocol_stiffness_N_per_m(self, coupon: Coupon, material: Material,
                                   protocol: Protocol, offset_mm: float = 0.0) -> float:
        x, f = self._solve(coupon, material, protocol.stroke_mm, protocol.step_mm, offset_mm)
        return linear_region(x, f, protocol.region).stiffness_N_per_m


#: the coupon models a calibration can be fitted with, by name
PREDICTORS: dict[str, Callable[..., CouponPredictor]] = {
    "linear": lambda progress=None: LinearPredictor(),
    "frame": lambda progress=None: FramePredictor(progress),
}
DEFAULT_PREDICTOR = "frame"


def predictor_named(name: str, progress: Callable[[str], None] | None = None) -> CouponPredictor:
    if name not in PREDICTORS:
        raise ValueError(f"model must be one of {', '.join(sorted(PREDICTORS))} (got {name!r})")
    return PREDICTORS[name](progress=progress)


# ---------------------------------------------------------------------------------------------
# the tests


@dataclass(frozen=True)
class Curve:
    """One trial: elongation (mm) and force (N), as read from its file (`source`)."""

    elongation_mm: NDArray
    force_N: NDArray
    source: str = ""

    def __post_init__(self) -> None:
        x = np.asarray(self.elongation_mm, dtype=float)
        f = np.asarray(self.force_N, dtype=float)
        where = f" in {self.source}" if self.source else ""
        if x.ndim != 1 or x.shape != f.shape or x.size < 2:
            raise CalibrationError(f"a curve needs two equally long columns of at least 2 rows"
                                   f"{where} (got {x.size} and {f.size} values)")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
            raise CalibrationError(f"curve{where}: every elongation and force must be a finite "
                                   "number")
        if np.any(x < 0) or np.any(f < -MONOTONIC_TOLERANCE.value * max(np.ptp(f), 1e-300)):
            raise CalibrationError(f"curve{where}: elongation and force must be >= 0 in a pull "
                                   f"test (got min elongation {x.min():g} mm, min force "
                                   f"{f.min():g} N)")
        dx = np.diff(x)
        if np.any(dx <= 0):
            i = int(np.argmax(dx <= 0))
            raise CalibrationError(
                f"curve{where} is not monotonic: elongation must increase row by row (row "
                f"{i + 2}: {x[i + 1]:g} mm after {x[i]:g} mm); give the loading branch only")
        drop = -np.diff(f)
        tol = MONOTONIC_TOLERANCE.value * np.ptp(f)
        if np.any(drop > tol):
            i = int(np.argmax(drop > tol))
            raise CalibrationError(
                f"curve{where} is not monotonic: force falls from {f[i]:g} N to {f[i + 1]:g} N "
                f"at {x[i + 1]:g} mm, more than {MONOTONIC_TOLERANCE.value:.0%} of its range "
                "(a slipping grip or a broken strand: drop that trial)")
        object.__setattr__(self, "elongation_mm", x)
        object.__setattr__(self, "force_N", f)


@dataclass(frozen=True)
class CouponTest:
    """A pulled lattice coupon: its design, resin, protocol, and either one curve per trial or
    the stiffness (per trial, or their mean) taken by that protocol; optionally the calipered
    as-printed strand diameters (mm, any number of readings)."""

    name: str
    coupon: Coupon
    resin: str
    protocol: Protocol
    curves: tuple[Curve, ...] = ()
    stiffness_N_per_m: tuple[float, ...] = ()
    calipered_d_mm: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if bool(self.curves) == bool(self.stiffness_N_per_m):
            raise CalibrationError(f"coupon {self.name!r}: give either curves (one CSV per "
                                   "trial) or stiffness_N_per_m, not both and not neither")
        for k in self.stiffness_N_per_m:
            if not (math.isfinite(k) and k > 0):
                raise CalibrationError(f"coupon {self.name!r}: stiffness_N_per_m must be > 0 "
                                       f"(got {k!r})")
        for d in self.calipered_d_mm:
            if not (math.isfinite(d) and d > 0):
                raise CalibrationError(f"coupon {self.name!r}: calipered_d_mm must be > 0 "
                                       f"(got {d!r})")
        stroke = self.protocol.stroke_mm
        for c in self.curves:
            reach = float(c.elongation_mm.max())
            if not stroke / STROKE_MISMATCH <= reach <= stroke * STROKE_MISMATCH:
                raise CalibrationError(
                    f"coupon {self.name!r}: units look wrong: {c.source or 'a curve'} reaches "
                    f"{reach:g} mm of elongation but the protocol's stroke is {stroke:g} mm "
                    "(elongation must be in mm)")

    @property
    def trial_stiffness_N_per_m(self) -> NDArray:
        """The measured protocol stiffness of every trial (N/m)."""
        if self.stiffness_N_per_m:
            return np.asarray(self.stiffness_N_per_m, dtype=float)
        return np.array([protocol_stiffness_N_per_m(c.elongation_mm, c.force_N,
                                                    self.protocol.region) for c in self.curves])

    @property
    def measured_N_per_m(self) -> float:
        return float(self.trial_stiffness_N_per_m.mean())

    @property
    def calipered_mean_mm(self) -> float | None:
        return float(np.mean(self.calipered_d_mm)) if self.calipered_d_mm else None


@dataclass(frozen=True)
class CylinderTest:
    """A pulled silicone cylinder (the paper's test: 250 mm2, 42 mm)."""

    name: str
    silicone: str
    area_mm2: float
    length_mm: float
    curves: tuple[Curve, ...]

    def __post_init__(self) -> None:
        for n in ("area_mm2", "length_mm"):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CalibrationError(f"cylinder {self.name!r}: {n} must be > 0 (got {v!r})")
        if not self.curves:
            raise CalibrationError(f"cylinder {self.name!r}: give at least one curve")


# ---------------------------------------------------------------------------------------------
# the silicone: free uniaxial neo-Hookean law


def uniaxial_nominal_stress_MPa(stretch: ArrayLike, C1_MPa: float) -> NDArray:
    """Nominal stress of a free incompressible neo-Hookean bar pulled along its axis.

    The cylinder is free to thin (lambda_2 = lambda_3 = lambda^-1/2), unlike the body in the
    actuator, which the lattice holds at lambda_theta = 1 (model/silicone.py's
    `nominal_stress_MPa`, 2 C1 (lambda - lambda^-3)). With W = C1 (I1 - 3),
    I1 = lambda^2 + 2 / lambda:

    .. math:: s = \\frac{dW}{d\\lambda} = 2 C_1 (\\lambda - \\lambda^{-2})
    """
    lam = np.asarray(stretch, dtype=float)
    return 2.0 * C1_MPa * (lam - lam**-2)


# ---------------------------------------------------------------------------------------------
# the fits


@dataclass(frozen=True)
class CouponFit:
    """One coupon in the resin fit (stiffnesses in N/m, errors relative to the measurement)."""

    name: str
    d_mm: float
    d_used_mm: float  # as-printed diameter the fit used (calipered, or nominal + offset)
    trials: int
    measured_N_per_m: float
    trial_scatter: float  # std of the trials / their mean
    raw_N_per_m: float  # the model at the data-sheet modulus and nominal d
    fitted_N_per_m: float  # the model at the fitted scale and d_used
    residual: float  # 1 - fitted scale / this coupon's own best scale ((k - k_fit) / k)
    curve_residual: float | None  # RMS of (F - F_fit) / F_max over the trials' points
    loo_N_per_m: float | None  # predicted from the other coupons (nominal d + their offset)
    loo_error: float | None  # relative error of the prediction from the others (fit_resin)


@dataclass(frozen=True)
class ResinFit:
    """The resin's calibration: E_eff = scale E_data-sheet; as-printed d = nominal + offset."""

    resin: str
    predictor: str
    E_nominal_Pa: float
    scale: float
    diameter_offset_mm: float
    offset_fitted: bool
    offset_std_mm: float | None
    band: float | None  # RMS of the leave-one-out errors: the relative band of a new design
    d_range_mm: tuple[float, float]  # the smallest and largest distinct nominal diameter
    coupons: tuple[CouponFit, ...]
    warnings: tuple[str, ...] = ()

    @property
    def E_effective_Pa(self) -> float:
        return self.scale * self.E_nominal_Pa

    @property
    def diameters_mm(self) -> tuple[float, ...]:
        """The distinct nominal diameters of the coupons, ascending."""
        return distinct_diameters_mm(c.d_mm for c in self.coupons)

    @property
    def single_diameter(self) -> bool:
        """Every coupon of one diameter: the band is the spread of the repeats (fit_resin)."""
        return len(self.diameters_mm) == 1


@dataclass(frozen=True)
class CylinderFit:
    name: str
    C1_alone_kPa: float  # fitted to this cylinder alone
    residual_rms: float  # RMS of (F - F_fit) / F_max at the pooled C1
    max_stretch: float
    loo_error: float | None  # (C1 from the others) / (C1 alone) - 1: the force error predicted


@dataclass(frozen=True)
class SiliconeFit:
    silicone: str
    C1_nominal_Pa: float
    C1_Pa: float
    r_squared: float
    band: float | None
    cylinders: tuple[CylinderFit, ...]
    warnings: tuple[str, ...] = ()


def _material_of(keys: set[str], none: str, several: str) -> str:
    """The one material (key) a fit's tests are all of: CalibrationError `none` without tests,
    `several` (its {} filled with the keys) when they are of more than one."""
    if not keys:
        raise CalibrationError(none)
    if len(keys) > 1:
        raise CalibrationError(several.format(", ".join(sorted(keys))))
    return next(iter(keys))


def _normal_terms(t: CouponTest, predictor: CouponPredictor, material: Material,
                  offset_mm: float) -> tuple[float, float]:
    """A coupon's share (sum w p m, sum w p^2) of the least-squares scale s = sum / sum.

    Curves: every point's force, p the model's force at the measured elongation (fitting the
    points, not their region rule, keeps noise from shifting which increments a rule picks);
    stiffnesses: every trial, p the model's protocol stiffness. Weights 1 / (points m_max^2):
    relative residuals, and every coupon counts alike (the 5 N/m coupon as much as the
    110 N/m one; a specimen is the unit that varies).
    """
    if t.curves:
        pm = pp = 0.0
        n = sum(c.force_N.size for c in t.curves)
        for c in t.curves:
            p = predictor.curve_N(t.coupon, material, c.elongation_mm, offset_mm)
            w = 1.0 / (n * max(float(c.force_N.max()), 1e-300) ** 2)
            pm += w * float(np.dot(p, c.force_N))
            pp += w * float(np.dot(p, p))
        return pm, pp
    k = t.trial_stiffness_N_per_m
    p_k = predictor.protocol_stiffness_N_per_m(t.coupon, material, t.protocol, offset_mm)
    w = 1.0 / (k.size * float(k.mean()) ** 2)
    return w * p_k * float(k.sum()), w * p_k * p_k * k.size


def scale_offset_correlation(tests: Sequence[CouponTest], predictor: CouponPredictor,
                             material: Material, step_mm: float = 0.01) -> float:
    """Correlation of scale and diameter offset in a joint fit to the stiffness data alone.

    Jacobian of the relative residuals: d/ds -> k_c / K_c, d/d(delta) -> (dk_c/dd) / K_c
    (central difference in d); correlation from (J^T J)^-1. Near -1: the two parameters
    trade off (a thicker strand and a softer resin give the same stiffness).
    """
    rows = []
    for t in tests:
        k = predictor.protocol_stiffness_N_per_m(t.coupon, material, t.protocol)
        kp = predictor.protocol_stiffness_N_per_m(t.coupon, material, t.protocol, step_mm)
        km = predictor.protocol_stiffness_N_per_m(t.coupon, material, t.protocol, -step_mm)
        rows.append([k / t.measured_N_per_m, (kp - km) / (2 * step_mm) / t.measured_N_per_m])
    J = np.asarray(rows)
    cov = np.linalg.pinv(J.T @ J)
    return float(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1]))


def _offset(tests: Sequence[CouponTest]) -> tuple[float, float | None, int]:
    """Least-squares offset from the calipered coupons: the mean of (calipered - nominal) per
    coupon (each coupon one observation of the printer's bias); its standard error."""
    diffs = np.array([mean - t.coupon.d_mm for t in tests
                      if (mean := t.calipered_mean_mm) is not None])
    if diffs.size == 0:
        return 0.0, None, 0
    std = float(np.std(diffs, ddof=1) / math.sqrt(diffs.size)) if diffs.size > 1 else None
    return float(diffs.mean()), std, int(diffs.size)


def distinct_diameters_mm(diameters_mm: Iterable[float]) -> tuple[float, ...]:
    """The distinct diameters, ascending (equal to 1e-6 mm: one nominal diameter)."""
    return tuple(sorted({round(float(d), 6) for d in diameters_mm}))


def _design_key(t: CouponTest) -> tuple:
    """What a coupon's stiffness depends on besides d and the resin: its design and protocol."""
    c, p = t.coupon, t.protocol
    return (c.radius_mm, c.alpha_deg, c.layers, p.step_mm, p.stroke_mm, p.region)


def _tests_text(tests: Sequence[CouponTest], d_mm: float) -> str:
    k = float(np.mean([t.measured_N_per_m for t in tests]))
    names = ", ".join(repr(t.name) for t in tests)
    if len(tests) == 1:
        return f"coupon {names} (d {d_mm:g} mm, {k:.4g} N/m)"
    return f"coupons {names} (d {d_mm:g} mm, mean {k:.4g} N/m)"


def check_rises_with_diameter(tests: Sequence[CouponTest]) -> None:
    """CalibrationError unless the measured stiffness rises with the nominal strand diameter.

    At a fixed design (radius, angle, layers) and protocol the lattice's stiffness grows about
    as d^4, so a thicker coupon that is not stiffer is not a property of the resin: names or
    curve files swapped, one coupon in other units, a broken strand. Coupons of one diameter
    are repeats and compared by their mean; coupons of another design or protocol are not
    compared with each other (the model, not this rule, relates them).
    """
    groups: dict[tuple, dict[float, list[CouponTest]]] = {}
    for t in tests:
        d = distinct_diameters_mm([t.coupon.d_mm])[0]
        groups.setdefault(_design_key(t), {}).setdefault(d, []).append(t)
    for by_d in groups.values():
        ds = sorted(by_d)
        for thin, thick in itertools.pairwise(ds):
            k_thin = np.mean([t.measured_N_per_m for t in by_d[thin]])
            k_thick = np.mean([t.measured_N_per_m for t in by_d[thick]])
            if k_thick <= k_thin:
                raise CalibrationError(
                    f"stiffness must rise with the strand diameter: "
                    f"{_tests_text(by_d[thick], thick)} is not stiffer than "
                    f"{_tests_text(by_d[thin], thin)} of the same design and protocol (the "
                    "stiffness grows about as d^4); check for swapped names or curve files, a "
                    "coupon in other units, a broken strand")


def check_band(band: float, what: str, own: Mapping[str, float], allow_wide: bool
               ) -> str | None:
    """A leave-one-out band as a fit may keep it: CalibrationError at MAX_BAND or more, and
    above WIDE_BAND unless `allow_wide`; the warning of an allowed wide band, else None.

    `what` names the tests ("coupons", "cylinders"); `own` is each test's own fitted value
    relative to the pooled one, which the message lists (how far they disagree)."""
    if band <= WIDE_BAND.value:
        return None
    each = ", ".join(f"{name!r} {v:.3g}" for name, v in own.items())
    head = (f"the leave-one-out band +-{band:.1%} over the {what} {each} (each alone, "
            "relative to the pooled fit)")
    if band >= MAX_BAND:
        raise CalibrationError(
            f"{head} is {MAX_BAND:.0%} or more: the low end of every prediction would be "
            f"zero or negative; the {what} cannot be of one material, check them")
    if not allow_wide:
        raise CalibrationError(
            f"{head} is wider than +-{WIDE_BAND.value:.0%}, more than a prediction can serve; "
            f"check the {what} for a mix-up, or keep it with --allow-wide-band (samples file: "
            "[fit] allow_wide_band = true)")
    return (f"band +-{band:.1%} is wider than +-{WIDE_BAND.value:.0%}: kept as asked "
            "(allow_wide_band)")


def fit_resin(tests: Sequence[CouponTest], predictor: CouponPredictor | None = None,
              diameter_offset: str | bool = "auto",
              materials: Mapping[str, Material] | None = None,
              allow_wide_band: bool = False) -> ResinFit:
    """Fit the resin's modulus scale (and, from calipered diameters, the diameter offset).

    Parameters
    ----------
    tests : CouponTest, at least one; all of one resin
    predictor : the model (default LinearPredictor)
    diameter_offset : "auto" (fitted when any coupon has calipered diameters), True (must be
        fitted: refused without calipers, since from stiffness alone it trades off with the
        scale) or False (not fitted; calipered diameters still set each coupon's own d).
    allow_wide_band : keep a band above WIDE_BAND (with a warning) instead of refusing it.

    The offset comes from the calipers alone: in the stiffness data it is nearly collinear
    with the scale (`scale_offset_correlation`). The scale is then linear least squares in
    relative residuals, one model run per coupon (force is proportional to E).
    Leave-one-out: each coupon predicted from the others' scale and offset at its nominal d,
    as a new design would be; the band is the RMS of those errors. Coupons of one diameter
    only are repeats: the band is then their spread as a prediction error (each repeat from
    the others), valid at that diameter; it says nothing of how the model scales with d.

    Refused (CalibrationError): stiffness that does not rise with d
    (`check_rises_with_diameter`), a band of MAX_BAND or more, a band above WIDE_BAND unless
    `allow_wide_band` (`check_band`).
    """
    if predictor is None:
        predictor = LinearPredictor()
    resin = _material_of({t.resin for t in tests}, "no lattice coupons to fit",
                         "coupons of more than one resin ({}): one calibration fits one "
                         "resin's modulus; use one samples file each")
    mat = (materials or {}).get(resin) or resolve_material(resin)
    names = [t.name for t in tests]
    if len(set(names)) != len(names):
        raise CalibrationError(f"coupon names must be unique (got {names})")
    points = sum(len(t.trial_stiffness_N_per_m) for t in tests)
    if points < 2:
        raise CalibrationError(
            f"one measurement ({tests[0].name!r}, one stiffness) cannot calibrate: it fixes the "
            "scale exactly and leaves no residual and no leave-one-out error; give every trial "
            "(the protocol's trials) and a second coupon, ideally of another diameter")
    check_rises_with_diameter(tests)
    has_calipers = any(t.calipered_d_mm for t in tests)
    if diameter_offset not in ("auto", True, False):
        raise CalibrationError(f"diameter_offset must be \"auto\", true or false "
                               f"(got {diameter_offset!r})")
    if diameter_offset is True and not has_calipers:
        detail = ""
        if len(tests) >= 2:
            detail = (f" (correlation {scale_offset_correlation(tests, predictor, mat):+.3f} "
                      f"over these {len(tests)} coupons")
            detail += "; two parameters from two coupons leave no residual)" \
                if len(tests) == 2 else ")"
        raise CalibrationError(
            "diameter_offset = true needs calipered_d_mm: from the stiffness alone the "
            f"as-printed diameter offset trades off with the modulus scale{detail}; caliper "
            "the strands or set diameter_offset = \"auto\"")
    fit_offset = has_calipers and diameter_offset is not False
    warnings: list[str] = []
    for t in tests:
        if t.curves and len(t.curves) != t.protocol.trials:
            warnings.append(f"coupon {t.name!r}: {len(t.curves)} curves for a protocol of "
                            f"{t.protocol.trials} trials")

    def solve(subset: Sequence[CouponTest]) -> tuple[float, float, float | None, int]:
        delta, std, m = _offset(subset) if fit_offset else (0.0, None, 0)
        terms = [_normal_terms(t, predictor, mat, _d_used(t, delta) - t.coupon.d_mm)
                 for t in subset]
        return sum(a for a, _ in terms) / sum(b for _, b in terms), delta, std, m

    def own_scale(t: CouponTest, offset_mm: float) -> float:
        a, b = _normal_terms(t, predictor, mat, offset_mm)
        return a / b

    scale, delta, delta_std, n_cal = solve(tests)
    lo, hi = 1.0 / SCALE_RANGE.value, SCALE_RANGE.value
    if not lo <= scale <= hi:
        raise CalibrationError(
            f"units look wrong: the fitted modulus scale is {scale:.4g}, outside "
            f"{lo:g}..{hi:g} of the data sheet's {mat.E_Pa / 1e6:g} MPa; stiffness must be in "
            "N/m (not N/mm), force in N (not mN), elongation in mm")
    if fit_offset and n_cal == 1:
        warnings.append("diameter offset from one calipered coupon: its uncertainty is not "
                        "estimated; caliper every coupon")
    if fit_offset and abs(delta) > 0.5:
        warnings.append(f"diameter offset {delta:+.3g} mm is large for an SLA print (Form 3 "
                        "features deviate ~0.1 mm): check the calipered readings")

    # leave-one-out: coupon i from the others' scale and offset at its nominal d, as a new
    # design would be predicted; its error is the ratio of that scale to the coupon's own
    # best one on the same model curve (for a stiffness, exactly (predicted - measured) /
    # measured; for curves, the least-squares error of the predicted force curve)
    loo: dict[str, tuple[float, float]] = {}
    if len(tests) >= 2:
        for i, t in enumerate(tests):
            s_i, d_i, _, _ = solve([u for j, u in enumerate(tests) if j != i])
            k_i = s_i * predictor.protocol_stiffness_N_per_m(t.coupon, mat, t.protocol, d_i)
            loo[t.name] = (k_i, s_i / own_scale(t, d_i) - 1.0)
    else:
        warnings.append("one coupon: no leave-one-out error, so no band for a new design; "
                        "print and pull a second coupon of another diameter")

    rows = []
    for t in tests:
        used = _d_used(t, delta)
        trials = t.trial_stiffness_N_per_m
        meas = float(trials.mean())
        raw = predictor.protocol_stiffness_N_per_m(t.coupon, mat, t.protocol)
        fitted = scale * predictor.protocol_stiffness_N_per_m(t.coupon, mat, t.protocol,
                                                              used - t.coupon.d_mm)
        curve_res = None
        if t.curves:
            sq, n = 0.0, 0
            for c in t.curves:
                model = scale * predictor.curve_N(t.coupon, mat, c.elongation_mm,
                                                  used - t.coupon.d_mm)
                sq += float(np.sum(((c.force_N - model) / max(c.force_N.max(), 1e-300)) ** 2))
                n += c.force_N.size
            curve_res = math.sqrt(sq / n)
        lv, le = loo.get(t.name, (None, None))
        rows.append(CouponFit(
            name=t.name, d_mm=t.coupon.d_mm, d_used_mm=used, trials=int(trials.size),
            measured_N_per_m=meas,
            trial_scatter=float(trials.std(ddof=1) / meas) if trials.size > 1 else 0.0,
            raw_N_per_m=raw, fitted_N_per_m=fitted,
            residual=1.0 - scale / own_scale(t, used - t.coupon.d_mm),
            curve_residual=curve_res, loo_N_per_m=lv, loo_error=le))
    ds = distinct_diameters_mm(t.coupon.d_mm for t in tests)
    band = None
    if loo:
        band = math.sqrt(float(np.mean([err**2 for _, err in loo.values()])))
        own = {t.name: own_scale(t, _d_used(t, delta) - t.coupon.d_mm) / scale for t in tests}
        wide = check_band(band, "coupons", own, allow_wide_band)
        if wide:
            warnings.append(wide)
        if len(ds) == 1:
            warnings.append(
                f"one diameter (d {ds[0]:g} mm) over {len(tests)} coupons: the band is the "
                "spread of these repeats, valid at that diameter; it does not test how the "
                "model scales with d: pull a coupon of another diameter")
        if len(tests) < 5:
            warnings.append(f"band from {len(tests)} coupons: the band itself is uncertain "
                            "(five or more coupons over the diameters in use make it firm)")
    return ResinFit(resin=resin, predictor=predictor.name, E_nominal_Pa=mat.E_Pa,
                    scale=scale, diameter_offset_mm=delta, offset_fitted=fit_offset,
                    offset_std_mm=delta_std, band=band, d_range_mm=(ds[0], ds[-1]),
                    coupons=tuple(rows), warnings=tuple(warnings))


def _d_used(t: CouponTest, delta: float) -> float:
    """A coupon's own calipered mean if it has one, else nominal + the fitted offset."""
    mean = t.calipered_mean_mm
    return mean if mean is not None else t.coupon.d_mm + delta


def _cylinder_basis(t: CylinderTest) -> list[tuple[NDArray, NDArray]]:
    """Per curve (g, F) with F = C1_MPa g: g = 2 A0 (lambda - lambda^-2), A0 in mm2."""
    out = []
    for c in t.curves:
        lam = 1.0 + c.elongation_mm / t.length_mm
        out.append((2.0 * t.area_mm2 * (lam - lam**-2), c.force_N))
    return out


def _c1_MPa(parts: Sequence[tuple[NDArray, NDArray]], weights: Sequence[float]) -> float:
    num = sum(w * float(np.dot(g, f)) for (g, f), w in zip(parts, weights, strict=True))
    den = sum(w * float(np.dot(g, g)) for (g, _), w in zip(parts, weights, strict=True))
    return num / den


def fit_silicone(tests: Sequence[CylinderTest],
                 silicones: Mapping[str, Silicone] | None = None,
                 allow_wide_band: bool = False) -> SiliconeFit:
    """C1 by least squares of F = A0 2 C1 (lambda - lambda^-2) over every curve of every
    cylinder, each cylinder weighted alike (its points by 1 / (n F_max^2)); R^2 pooled over
    the points as the paper reports it; leave-one-out over cylinders. The band is refused as
    the resin's is (`check_band`; `allow_wide_band` keeps one above WIDE_BAND)."""
    from dasper.model.silicone import resolve_silicone

    silicone = _material_of({t.silicone for t in tests}, "no silicone cylinders to fit",
                            "cylinders of more than one silicone ({}): one calibration fits "
                            "one C1")
    sil = (silicones or {}).get(silicone) or resolve_silicone(silicone)
    parts_of = {t.name: _cylinder_basis(t) for t in tests}
    # the zero point carries no information on C1 (F = 0 there at any C1)
    npts = sum(int(np.sum(c.elongation_mm > 0)) for t in tests for c in t.curves)
    if npts < 2:
        raise CalibrationError("one point cannot fit C1: give the whole force-elongation curve")

    def weights(ts: Sequence[CylinderTest]
                ) -> tuple[list[tuple[NDArray, NDArray]], list[float]]:
        parts: list[tuple[NDArray, NDArray]] = []
        w: list[float] = []
        for t in ts:
            n = sum(f.size for _, f in parts_of[t.name])
            for g, f in parts_of[t.name]:
                parts.append((g, f))
                w.append(1.0 / (n * max(f.max(), 1e-300) ** 2))
        return parts, w

    C1 = _c1_MPa(*weights(tests))
    lo, hi = C1_RANGE_KPA
    if not lo <= C1 * 1e3 <= hi:
        raise CalibrationError(
            f"units look wrong: the fitted C1 is {C1 * 1e3:.4g} kPa, outside {lo:g}..{hi:g} kPa "
            "for a casting silicone; force must be in N, area in mm2, elongation and length "
            "in mm")
    f_all = np.concatenate([f for t in tests for _, f in parts_of[t.name]])
    g_all = np.concatenate([g for t in tests for g, _ in parts_of[t.name]])
    ss_res = float(np.sum((f_all - C1 * g_all) ** 2))
    ss_tot = float(np.sum((f_all - f_all.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    warnings: list[str] = []
    rows = []
    loo_errors: list[float] = []
    for i, t in enumerate(tests):
        alone = _c1_MPa(*weights([t]))
        sq = sum(float(np.sum(((f - C1 * g) / max(f.max(), 1e-300)) ** 2))
                 for g, f in parts_of[t.name])
        n = sum(f.size for _, f in parts_of[t.name])
        loo = None
        if len(tests) >= 2:
            loo = _c1_MPa(*weights([u for j, u in enumerate(tests) if j != i])) / alone - 1.0
            loo_errors.append(loo)
        lam_max = max(float(1 + c.elongation_mm.max() / t.length_mm) for c in t.curves)
        rows.append(CylinderFit(t.name, alone * 1e3, math.sqrt(sq / n), lam_max, loo))
        if lam_max - 1.0 > sil.elongation_at_break:
            warnings.append(f"cylinder {t.name!r} reaches stretch {lam_max:.3g}, beyond the "
                            f"silicone's elongation at break")
    band = None
    if loo_errors:
        band = math.sqrt(float(np.mean([e**2 for e in loo_errors])))
        wide = check_band(band, "cylinders", {c.name: c.C1_alone_kPa / (C1 * 1e3) for c in rows},
                          allow_wide_band)
        if wide:
            warnings.append(wide)
    else:
        warnings.append("one cylinder: no leave-one-out error, so no band on C1; cast and pull "
                        "a second cylinder from another mix")
    if r2 < 0.98:
        warnings.append(f"R^2 {r2:.4f}: the neo-Hookean law fits these curves poorly (the paper "
                        "reports 0.998); check the stretch range or use a smaller one")
    return SiliconeFit(silicone=silicone, C1_nominal_Pa=sil.C1_Pa, C1_Pa=C1 * 1e6,
                       r_squared=r2, band=band, cylinders=tuple(rows), warnings=tuple(warnings))


# ---------------------------------------------------------------------------------------------
# using a calibration


@dataclass(frozen=True)
class Calibration:
    """A calibration as the predictions use it (read from a calibration file by dasper)."""

    source: str  # the file it was read from
    date: str  # when it was fitted (ISO 8601)
    samples: str  # the samples file it was fitted from
    sample_names: tuple[str, ...]
    predictor: str = ""
    resin: str | None = None
    resin_scale: float | None = None
    E_nominal_Pa: float | None = None
    diameter_offset_mm: float = 0.0
    resin_band: float | None = None
    d_range_mm: tuple[float, float] | None = None
    silicone: str | None = None
    C1_Pa: float | None = None
    silicone_band: float | None = None
    tensile_scale: float | None = None  # E_tensile / E_flexural of the strands (None: 1)
    tensile_band: float | None = None
    tensile_fitted: bool = False
    tensile_resin: str | None = None
    warnings: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.resin_scale is not None and not (math.isfinite(self.resin_scale)
                                                 and self.resin_scale > 0):
            raise ValueError(f"calibration resin scale must be > 0 (got {self.resin_scale!r})")
        if self.tensile_scale is not None and not (math.isfinite(self.tensile_scale)
                                                   and self.tensile_scale > 0):
            raise ValueError(f"calibration tensile scale must be > 0 "
                             f"(got {self.tensile_scale!r})")
        if self.C1_Pa is not None and not (math.isfinite(self.C1_Pa) and self.C1_Pa > 0):
            raise ValueError(f"calibration C1_Pa must be > 0 (got {self.C1_Pa!r})")
        for name in ("resin_band", "silicone_band"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and 0 <= v < MAX_BAND):
                raise ValueError(f"calibration {name} must be >= 0 and < {MAX_BAND:g} "
                                 f"(got {v!r}): 1 - band scales the low end of every "
                                 "prediction")

    @property
    def label(self) -> str:
        return f"{self.source} ({self.date}; {len(self.sample_names)} samples: " \
               f"{', '.join(self.sample_names)})"


def calibrated_material(material: Material, cal: Calibration | None, resin_key: str
                        ) -> Material:
    """The resin with the calibrated effective modulus (unchanged without a resin fit, or when
    the calibration is of another resin)."""
    if cal is None or cal.resin_scale is None or cal.resin != resin_key:
        return material
    # the scale multiplies the modulus it was fitted against, recorded in the file
    E_fit = cal.E_nominal_Pa if cal.E_nominal_Pa is not None else material.E_Pa
    return dataclasses.replace(material, E_Pa=E_fit * cal.resin_scale,
                               E_source=f"calibrated: {cal.resin_scale:.4g} x the data sheet, "
                               f"{cal.source} ({cal.date})")


def calibrated_silicone(silicone: Silicone, cal: Calibration | None, silicone_key: str
                        ) -> Silicone:
    """The silicone with the calibrated C1 (unchanged without a silicone fit of that key)."""
    if cal is None or cal.C1_Pa is None or cal.silicone != silicone_key:
        return silicone
    return dataclasses.replace(silicone, C1_Pa=cal.C1_Pa,
                               C1_source=f"calibrated: {cal.source} ({cal.date})")


def as_printed_mm(d_nominal_mm: float, cal: Calibration | None) -> float:
    """The strand the printer makes for a nominal (CAD) diameter."""
    return d_nominal_mm + (cal.diameter_offset_mm if cal else 0.0)


def nominal_for_mm(d_as_printed_mm: float, cal: Calibration | None) -> float:
    """The CAD diameter to draw for a wanted as-printed strand."""
    return d_as_printed_mm - (cal.diameter_offset_mm if cal else 0.0)


@dataclass(frozen=True)
class Band:
    """A prediction and its calibration band (same unit)."""

    value: float
    low: float | None
    high: float | None
    unit: str
    note: str

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def text(self, fmt: str = ".4g") -> str:
        if self.low is None or self.high is None:
            return f"{format(self.value, fmt)} {self.unit} ({self.note})"
        return (f"{format(self.value, fmt)} {self.unit}, band {format(self.low, fmt)}.."
                f"{format(self.high, fmt)} {self.unit} ({self.note})")


#: what calibrates an uncalibrated prediction
RESIN_TEST = ("print a pull-test coupon (dasper coupon --d D --radius-mm 5 --layers 10 -o DIR), "
              "pull it per DIR/protocol.md and fit it with dasper calibrate")
SILICONE_TEST = ("cast a silicone cylinder (the paper's: 250 mm2, 42 mm), pull it and fit it "
                 "with dasper calibrate")


def uncalibrated_note(what: str = "resin") -> str:
    test = RESIN_TEST if what == "resin" else SILICONE_TEST
    return f"uncalibrated ({what} from the data sheet): {test}"


def stiffness_band(value: float, cal: Calibration | None, d_mm: float | None = None) -> Band:
    """A stiffness-like prediction (proportional to the resin's modulus) and its band."""
    if cal is None or cal.resin_scale is None:
        return Band(value, None, None, "N/m", uncalibrated_note("resin"))
    if cal.resin_band is None:
        return Band(value, None, None, "N/m", f"calibrated by {cal.source}; band not estimated "
                    "(one coupon)")
    b = cal.resin_band
    note = f"calibration band +-{b:.1%}: leave-one-out RMS of {cal.source} ({cal.date})"
    if d_mm is not None and cal.d_range_mm is not None:
        lo, hi = cal.d_range_mm
        if not lo - 1e-9 <= d_mm <= hi + 1e-9:
            where = f"{lo:g}..{hi:g} mm" if hi > lo else f"d {lo:g} mm (one diameter)"
            note += f"; d {d_mm:.3g} mm lies outside the calibrated {where}"
    return Band(value, value * (1 - b), value * (1 + b), "N/m", note)


#: what names a number in a band: a quantity, or (pressure index, quantity)
BandKey = TypeVar("BandKey", bound=Hashable)


def corner_band(predict: Callable[[float, float], Mapping[BandKey, float]],
                cal: Calibration | None) -> dict[BandKey, tuple[float, float]] | None:
    """Band of any prediction over the calibration's corners.

    `predict(resin_factor, C1_factor)` returns numbers by key (a name, or a tuple such as
    (pressure index, quantity)) at the resin modulus and C1
    multiplied by those factors (1, 1 is the calibrated prediction). Each factor runs over
    1 -+ its band (1 when that material has no band); the band of each quantity is its min and
    max over the corners. None when the calibration carries no band at all.
    """
    if cal is None:
        return None
    rb = cal.resin_band if cal.resin_scale is not None else None
    sb = cal.silicone_band if cal.C1_Pa is not None else None
    if rb is None and sb is None:
        return None
    rf = (1.0,) if rb is None else (1.0 - rb, 1.0 + rb)
    sf = (1.0,) if sb is None else (1.0 - sb, 1.0 + sb)
    out: dict[BandKey, list[float]] = {}
    for a in rf:
        for c in sf:
            for k, v in predict(a, c).items():
                out.setdefault(k, []).append(float(v))
    return {k: (min(v), max(v)) for k, v in out.items()}
