"""A bending profile along the length: a graded body of zones, each a constant-curvature
piece with its own strand diameters, solved for target bends (and elongations) or for a
target centreline at one working pressure, and chained into the body's centreline.

The zones share one lattice (whole layers of one strand angle) and do not interact: the
pressure force on the cap is the same axial force at every section and no moment is applied.
The model is reached through dasper.model.profile_forward.ForwardModel only (docs/model.md sec. 10).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dasper.model.geometry import Actuator, alpha_for_length_deg
from dasper.model.profile_forward import (
    BISECTIONS,
    TOLERANCE_DEG,
    TOLERANCE_MM,
    WEIGHT_PER_DEG,
    WEIGHT_PER_MM,
    ForwardModel,
    ProfileUnreachable,
    check_pressure,
    design_diameter_range_mm,
)
from dasper.model.states import invalidating

#: points on the diameter path the zone inverse brackets on
PATH_POINTS = 17


@dataclass(frozen=True)
class Zone:
    """A target piece of the body, from the base up: its undeformed length and its bend at
    the working pressure, as an angle (deg) or a centreline curvature (1/mm, of the deformed
    piece), signed: > 0 bends toward side 1 (x > 0), < 0 toward side 2, 0 straight; and
    optionally its elongation (mm)."""

    length_mm: float
    bend_angle_deg: float | None = None
    curvature_per_mm: float | None = None
    elongation_mm: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        label = self.name or "zone"
        if not (math.isfinite(self.length_mm) and self.length_mm > 0):
            raise ValueError(f"{label}: length_mm must be > 0 (got {self.length_mm:g})")
        given = [v for v in (self.bend_angle_deg, self.curvature_per_mm) if v is not None]
        if len(given) != 1:
            raise ValueError(f"{label}: give exactly one of bend_angle_deg, curvature_per_mm")
        if not math.isfinite(given[0]):
            raise ValueError(f"{label}: the bend must be finite (got {given[0]!r})")
        if self.elongation_mm is not None and not math.isfinite(self.elongation_mm):
            raise ValueError(f"{label}: elongation_mm must be finite (got {self.elongation_mm!r})")

    @property
    def signed(self) -> float:
        """The bend target's value, angle or curvature."""
        value = self.bend_angle_deg if self.bend_angle_deg is not None else self.curvature_per_mm
        if value is None:  # the checks on construction ask for exactly one of the two
            raise ValueError("a zone needs a bend angle or a curvature")
        return value

    def describe(self) -> str:
        b = (f"bend {self.bend_angle_deg:g} deg" if self.bend_angle_deg is not None else
             f"curvature {self.curvature_per_mm:g} 1/mm")
        e = "" if self.elongation_mm is None else f", elongation {self.elongation_mm:g} mm"
        return f"{b}{e}"


@dataclass(frozen=True)
class ZoneLayout:
    """Zones in whole layers of one lattice: the layer spacing, the angle that gives it."""

    layers: tuple[int, ...]
    alpha_used_deg: float
    layer_spacing_mm: float

    @property
    def lengths_mm(self) -> tuple[float, ...]:
        return tuple(n * self.layer_spacing_mm for n in self.layers)

    @property
    def boundaries_mm(self) -> tuple[float, ...]:
        """z of each zone's start and of the body's end (len = zones + 1), undeformed."""
        return tuple(float(v) for v in np.concatenate([[0.0], np.cumsum(self.lengths_mm)]))


def zone_layout(lengths_mm: Sequence[float], actuator: Actuator,
                names: Sequence[str] | None = None) -> ZoneLayout:
    """Round each zone to whole layers at the requested strand angle, then adjust the angle so
    the layers span the total length exactly (as `dasper.model.geometry.lattice_for_length` does for
    one zone). Refuses a zone shorter than one layer, naming it and the layer spacing."""
    names = list(names) if names is not None else [f"zone {i + 1}" for i in range(len(lengths_mm))]
    h0 = actuator.nominal_spacing_mm
    layers = []
    for name, L in zip(names, lengths_mm, strict=True):
        if not L >= h0 * (1 - 1e-9):
            raise ValueError(f"{name}: length_mm {L:g} is shorter than one layer: h = {h0:.4g} mm "
                             f"at Ris_mm {actuator.Ris_mm:g}, alpha_deg {actuator.alpha_deg:g} "
                             f"(each zone holds whole layers of one lattice)")
        layers.append(max(1, round(L / h0)))
    total = float(np.sum(lengths_mm))
    alpha = alpha_for_length_deg(actuator.Ris_mm, sum(layers), total)
    return ZoneLayout(tuple(layers), alpha, total / sum(layers))


@dataclass(frozen=True)
class ZoneDesign:
    """One solved zone: its diameters and the model's state of the piece at the pressure."""

    name: str
    zone: Zone
    layers: int
    length_mm: float  # used (whole layers)
    d1_mm: float
    d2_mm: float
    state: Any

    @property
    def angle_deg(self) -> float:
        """Predicted signed bend of the zone, > 0 toward side 1."""
        return float(self.state.bend_angle_signed_deg)

    @property
    def curvature_per_mm(self) -> float:
        return float(self.state.theta_per_mm / self.state.stretch_centre)

    @property
    def deviation(self) -> float:
        """Predicted minus target bend, in the target's unit (deg or 1/mm)."""
        got = self.angle_deg if self.zone.bend_angle_deg is not None else self.curvature_per_mm
        return got - self.zone.signed

    def to_dict(self) -> dict[str, Any]:
        s = self.state
        return {"name": self.name, "layers": self.layers, "length_mm": self.length_mm,
                "requested_length_mm": self.zone.length_mm, "d1_mm": self.d1_mm,
                "d2_mm": self.d2_mm, "target": self.zone.describe(),
                "target_bend_angle_deg": self.zone.bend_angle_deg,
                "target_curvature_per_mm": self.zone.curvature_per_mm,
                "target_elongation_mm": self.zone.elongation_mm,
                "bend_angle_deg": self.angle_deg, "curvature_per_mm": self.curvature_per_mm,
                "elongation_mm": float(s.elongation_mm), "deviation": self.deviation,
                "stretch_centre": float(s.stretch_centre), "warnings": list(s.warnings)}


def _zone_value(zone: Zone, state: Any) -> float:
    if zone.bend_angle_deg is not None:
        return float(state.bend_angle_signed_deg)
    return float(state.theta_per_mm / state.stretch_centre)


def _path_diameters(t: float, base: float, dmin: float, dmax: float) -> tuple[float, float]:
    """A path through the printable designs from (base, base) at t = 0: for t in (0, 1] side
    2 thins from base to dmin, for t in (1, 2] side 1 then thickens to dmax (side 1 the
    stiffer); t < 0 mirrors it (side 2 the stiffer). The bend grows along it either way."""
    u = abs(t)
    soft = base - min(u, 1.0) * (base - dmin)
    stiff = base + max(u - 1.0, 0.0) * (dmax - base)
    return (stiff, soft) if t >= 0 else (soft, stiff)


def _valid_path_values(state_at: Callable[[float], Any], ts: NDArray, sts: Sequence,
                       value_of: Callable[[Any], float]) -> list[float]:
    """The values of the valid states sampled at path parameters `ts`, and of the last valid
    state at every valid/invalid change between samples (found by bisection): the reach ends
    at a strain limit, which a coarse sampling would miss by up to a sample's step."""
    vals = [value_of(s) for s in sts if s.valid]
    for k in range(len(ts) - 1):
        if sts[k].valid == sts[k + 1].valid:
            continue
        good, _ = _bisect_validity(state_at, *((ts[k], ts[k + 1]) if sts[k].valid
                                               else (ts[k + 1], ts[k])))
        vals.append(value_of(state_at(good)))
    return vals


def _just_beyond_reach(state_at: Callable[[float], Any], ts: NDArray, sts: Sequence
                       ) -> Any | None:
    """The first invalid state past the valid/invalid change nearest the base design (t = 0),
    refined by bisection: what ends the reach there. None if every state is valid."""
    changes = [k for k in range(len(ts) - 1) if sts[k].valid != sts[k + 1].valid]
    if not changes:
        bad = [s for s in sts if not s.valid]
        return bad[0] if bad else None
    k = min(changes, key=lambda k: abs(ts[k] + ts[k + 1]))
    _, bad_t = _bisect_validity(state_at, *((ts[k], ts[k + 1]) if sts[k].valid
                                            else (ts[k + 1], ts[k])))
    return state_at(bad_t)


def _bisect_validity(state_at: Callable[[float], Any], good: float, bad: float
                     ) -> tuple[float, float]:
    """(valid, invalid) path parameters BISECTIONS halvings apart, from a valid `good` and an
    invalid `bad`: where the states turn invalid."""
    for _ in range(BISECTIONS):
        mid = 0.5 * (good + bad)
        if state_at(mid).valid:
            good = mid
        else:
            bad = mid
    return good, bad


def zone_reach_deg(forward: ForwardModel, pressure_kPa: float, length_mm: float,
                   base_diameter_mm: float, d_range_mm: tuple[float, float] | None = None
                   ) -> tuple[float, float]:
    """The signed bend (deg, > 0 toward side 1) a zone of `length_mm` reaches at a pressure
    along the zone inverse's diameter path: (most toward side 2, most toward side 1) over
    its valid states, up to where a state turns invalid; (nan, nan) if none is valid."""
    act = forward.actuator
    dmin, dmax = d_range_mm or design_diameter_range_mm(act.Ris_mm, act.lattice.alpha_deg)

    def state_at(t: float) -> Any:
        return forward.states(*_path_diameters(t, base_diameter_mm, dmin, dmax),
                              [pressure_kPa], length_mm)[0]

    ts = np.linspace(-2.0, 2.0, 2 * PATH_POINTS - 1)
    vals = _valid_path_values(state_at, ts, [state_at(t) for t in ts],
                              lambda s: float(s.bend_angle_signed_deg))
    return (min(vals), max(vals)) if vals else (math.nan, math.nan)


def _solve_zone(zone: Zone, name: str, length: float, forward: ForwardModel, P: float,
                base: float, dmin: float, dmax: float, tolerance_deg: float,
                tolerance_mm: float, start: tuple[float, float] | None = None,
                ) -> tuple[float, float, Any]:
    from scipy.optimize import brentq, least_squares

    def state(d1: float, d2: float) -> Any:
        return forward.states(d1, d2, [P], length)[0]

    def value(t: float) -> float:
        return _zone_value(zone, state(*_path_diameters(t, base, dmin, dmax))) - target

    target = zone.signed
    if start is not None and zone.elongation_mm is not None:
        d1, d2 = start  # a warm start for the least squares below
    elif target == 0:
        d1 = d2 = base
    else:
        # Both halves of the path, since which side must be the stiffer for a bend toward +x
        # is the model's to say (the linear law: the stiffer side is the inside of the bend).
        ts = np.linspace(-2.0, 2.0, 2 * PATH_POINTS - 1)
        sts = [state(*_path_diameters(t, base, dmin, dmax)) for t in ts]
        f = np.array([_zone_value(zone, s) - target for s in sts])
        # every crossing of the target, nearest the base design first; the first whose
        # state is valid is the answer (validity can change between samples, so it is
        # checked at the root, not at the bracket's ends)
        ks = sorted(range(len(ts) - 1), key=lambda k: abs(ts[k] + ts[k + 1]))
        root, invalid_root = None, None
        for k in ks:
            if np.isfinite(f[k]) and np.isfinite(f[k + 1]) and f[k] * f[k + 1] <= 0 and (
                    f[k] != 0 or f[k + 1] != 0):
                t = brentq(value, ts[k], ts[k + 1], xtol=1e-12, rtol=1e-12)
                if state(*_path_diameters(t, base, dmin, dmax)).valid:
                    root = t
                    break
                invalid_root = invalid_root if invalid_root is not None else t
        if root is None and invalid_root is not None:
            s = state(*_path_diameters(invalid_root, base, dmin, dmax))
            raise ProfileUnreachable(
                f"{name}: {zone.describe()} at {P:g} kPa is reached only by a physically "
                f"invalid state: {'; '.join(invalidating(s))}")
        if root is None:
            vals = _valid_path_values(lambda t: state(*_path_diameters(t, base, dmin, dmax)),
                                      ts, sts, lambda s: _zone_value(zone, s))
            unit = "deg" if zone.bend_angle_deg is not None else "1/mm"
            what = "bend angle" if zone.bend_angle_deg is not None else "curvature"
            reach = (f"{what} {min(vals):.4g}..{max(vals):.4g} {unit} (> 0 toward side 1)"
                     if vals else "no valid state")
            beyond = _just_beyond_reach(
                lambda t: state(*_path_diameters(t, base, dmin, dmax)), ts, sts)
            note = f"; beyond it: {invalidating(beyond)[0]}" if beyond is not None else ""
            raise ProfileUnreachable(
                f"{name}: {zone.describe()} at {P:g} kPa is out of reach: a piece "
                f"{length:.4g} mm long with printable d {dmin:g}..{dmax:g} mm (base "
                f"{base:g} mm) reaches {reach}{note}")
        d1, d2 = _path_diameters(float(root), base, dmin, dmax)
    if zone.elongation_mm is not None:
        scale = 1.0 if zone.bend_angle_deg is not None else length  # curvature -> angle-like
        w_b = WEIGHT_PER_DEG * scale
        elongation_mm = zone.elongation_mm

        def resid(x: NDArray) -> NDArray:
            s = state(x[0], x[1])
            return np.array([(_zone_value(zone, s) - target) * w_b,
                             (float(s.elongation_mm) - elongation_mm) * WEIGHT_PER_MM])

        sol = least_squares(resid, np.array([d1, d2]), bounds=([dmin, dmin], [dmax, dmax]),
                            x_scale=0.1, diff_step=1e-6, xtol=1e-12, ftol=1e-12, gtol=1e-12)
        x0 = np.array([d1, d2])
        d1, d2 = float(sol.x[0]), float(sol.x[1])
        s = state(d1, d2)
        if not s.valid and state(*x0).valid:
            # the least squares does not see validity: the nearest valid design is the last
            # valid one on the way from the start to its optimum (bisection)
            good, bad = 0.0, 1.0
            for _ in range(BISECTIONS):
                mid = 0.5 * (good + bad)
                if state(*(x0 + mid * (sol.x - x0))).valid:
                    good = mid
                else:
                    bad = mid
            d1, d2 = (float(v) for v in x0 + good * (sol.x - x0))
            s = state(d1, d2)
        miss_b = abs(_zone_value(zone, s) - target) * scale
        miss_e = abs(float(s.elongation_mm) - zone.elongation_mm)
        if miss_b > tolerance_deg or miss_e > tolerance_mm:
            raise ProfileUnreachable(
                f"{name}: {zone.describe()} at {P:g} kPa is out of reach within the tolerance "
                f"({tolerance_deg:g} deg, {tolerance_mm:g} mm): the nearest is "
                f"{_zone_value(zone, s):.4g} with elongation {float(s.elongation_mm):.4g} mm at "
                f"d1 {d1:.3g} mm, d2 {d2:.3g} mm (printable {dmin:g}..{dmax:g} mm)")
    s = state(d1, d2)
    if not s.valid:
        raise ProfileUnreachable(f"{name}: {zone.describe()} at {P:g} kPa is reached only by a "
                                 f"physically invalid state: {'; '.join(invalidating(s))}")
    return float(d1), float(d2), s


@dataclass(frozen=True)
class LengthProfile:
    """A solved profile along the length: every zone's design, at the working pressure."""

    pressure_kPa: float
    layout: ZoneLayout
    zones: tuple[ZoneDesign, ...]
    forward: ForwardModel
    target_points_mm: NDArray | None = None  # a target centreline given as points, (m, 2)

    @property
    def actuator(self) -> Actuator:
        """The whole body: its angle is the layout's, so its lattice has the zones' layers."""
        a = self.forward.actuator
        return dataclasses.replace(a, alpha_deg=self.layout.alpha_used_deg,
                                   L_mm=float(sum(self.layout.lengths_mm)),
                                   d1_mm=max(z.d1_mm for z in self.zones),
                                   d2_mm=max(z.d2_mm for z in self.zones))

    def shape_at(self, pressure_kPa: float) -> ChainedShape:
        """The predicted centreline at another pressure (same diameters)."""
        return self.body_states([pressure_kPa])[0].shape

    def body_states(self, pressures_kPa: Sequence[float]) -> list[BodyState]:
        """The whole graded body at each pressure: its zones' states chained."""
        per_zone = [self.forward.states(z.d1_mm, z.d2_mm, pressures_kPa, z.length_mm)
                    for z in self.zones]
        out = []
        for j, P in enumerate(pressures_kPa):
            st = [zs[j] for zs in per_zone]
            shape = chain_arcs([s.stretch_centre for s in st], [s.theta_per_mm for s in st],
                               [z.length_mm for z in self.zones])
            out.append(BodyState(float(P), tuple(st), tuple(z.name for z in self.zones),
                                 shape, float(sum(z.length_mm for z in self.zones))))
        return out

    @property
    def predicted(self) -> ChainedShape:
        return chain_arcs([z.state.stretch_centre for z in self.zones],
                          [z.state.theta_per_mm for z in self.zones],
                          [z.length_mm for z in self.zones])

    @property
    def target(self) -> NDArray:
        """Target centreline points (m, 2) in (x, z), mm: the given points, or the zones'
        arcs with their target bend and the target elongation (the predicted one where the
        zone has none: the user left the length free)."""
        if self.target_points_mm is not None:
            return self.target_points_mm
        stretch, theta = [], []
        for z in self.zones:
            L = z.length_mm
            a = (1.0 + z.zone.elongation_mm / L if z.zone.elongation_mm is not None
                 else float(z.state.stretch_centre))
            if z.zone.bend_angle_deg is not None:
                b = math.radians(z.zone.bend_angle_deg) / L
            else:
                b = z.zone.signed * a  # the curvature: no bend angle given
            stretch.append(a)
            theta.append(b)
        return chain_arcs(stretch, theta, [z.length_mm for z in self.zones]).points_mm

    def deviation(self) -> dict[str, float]:
        """Largest distance of a target point to the predicted centreline, and the tip error."""
        pred = self.predicted.points_mm
        tgt = self.target
        d = _distance_to_polyline(tgt, pred)
        return {"max_deviation_mm": float(d.max()),
                "tip_error_mm": float(np.linalg.norm(tgt[-1] - pred[-1]))}

    def to_dict(self) -> dict[str, Any]:
        dev = self.deviation()
        tip = self.predicted.points_mm[-1]
        return {"pressure_kPa": self.pressure_kPa,
                "alpha_used_deg": self.layout.alpha_used_deg,
                "layer_spacing_mm": self.layout.layer_spacing_mm,
                "zones": [z.to_dict() for z in self.zones],
                "tip_mm": [float(tip[0]), float(tip[1])],
                "tip_angle_deg": math.degrees(self.predicted.headings_rad[-1]), **dev}


@dataclass(frozen=True)
class BodyState:
    """A graded body at one pressure: each zone's model state and the chained centreline; the
    fields a report's actuation table reads (`to_dict`), for the whole body."""

    pressure_kPa: float
    zone_states: tuple
    zone_names: tuple[str, ...]
    shape: ChainedShape
    length_mm: float

    @property
    def tip_mm(self) -> tuple[float, float]:
        x, z = self.shape.points_mm[-1]
        return float(x), float(z)

    @property
    def bend_angle_signed_deg(self) -> float:
        """The tip's heading from +z, > 0 toward side 1: the sum of the zones' bends."""
        return math.degrees(self.shape.headings_rad[-1])

    @property
    def elongation_mm(self) -> float:
        """Of the whole centreline: the zones' elongations added."""
        return float(sum(s.elongation_mm for s in self.zone_states))

    @property
    def warnings(self) -> tuple[str, ...]:
        return tuple(f"{n}: {w}" for n, s in zip(self.zone_names, self.zone_states, strict=True)
                     for w in s.warnings)

    @property
    def findings(self) -> tuple:
        """The zones' warnings as data (dasper.model.states.StateWarning), each naming its zone."""
        return tuple(dataclasses.replace(f, where=n, text=f"{n}: {f.text}")
                     for n, s in zip(self.zone_names, self.zone_states, strict=True)
                     for f in s.findings)

    @property
    def converged(self) -> bool:
        return all(s.converged for s in self.zone_states)

    @property
    def valid(self) -> bool:
        """Every zone's state valid (a caution, such as a mild radial strain, is not a
        refusal: dasper.model.states.ActuationState.valid)."""
        return all(s.valid for s in self.zone_states)

    def to_dict(self) -> dict[str, Any]:
        tip = self.tip_mm
        return {"pressure_kPa": self.pressure_kPa,
                "bend_angle_deg": abs(self.bend_angle_signed_deg),
                "bend_angle_signed_deg": self.bend_angle_signed_deg,
                "bend_radius_mm": None,  # not one arc
                "elongation_mm": self.elongation_mm,
                "tip_mm": [abs(tip[0]), tip[1]], "tip_x_mm": tip[0],
                "max_strain": max(float(s.max_strain) for s in self.zone_states),
                "converged": self.converged,
                "residual": max(float(s.residual) for s in self.zone_states),
                "warnings": list(self.warnings),
                "valid": self.valid,
                "zones": [{"name": n, "bend_angle_deg": float(s.bend_angle_signed_deg),
                           "elongation_mm": float(s.elongation_mm)}
                          for n, s in zip(self.zone_names, self.zone_states, strict=True)]}


@dataclass(frozen=True)
class ChainedShape:
    """A planar centreline of constant-curvature arcs, base at the origin pointing along +z."""

    points_mm: NDArray  # (m, 2): (x, z)
    zone_ends: tuple[int, ...]  # index in points_mm of each zone's end
    headings_rad: tuple[float, ...]  # tangent angle from +z toward +x at each zone's end


def chain_arcs(stretch: Sequence[float], theta_per_mm: Sequence[float],
               lengths_mm: Sequence[float], samples_per_zone: int = 60) -> ChainedShape:
    """Chain the arcs: zone k starts where k-1 ends, tangent to it.

    An arc of undeformed length L, stretch lambda and bend theta per mm turns by
    psi = theta L over the arc length lambda L; from heading phi0 at (x0, z0),

    .. math:: x = x_0 + \\rho (\\cos\\varphi_0 - \\cos\\varphi), \\quad
              z = z_0 + \\rho (\\sin\\varphi - \\sin\\varphi_0), \\quad \\rho = \\lambda / \\theta

    which for one zone is `dasper.model.states.centreline_and_sides`'s centreline.
    """
    pts = [np.zeros((1, 2))]
    ends, heads = [], []
    x0 = z0 = phi0 = 0.0
    count = 1
    for a, b, L in zip(stretch, theta_per_mm, lengths_mm, strict=True):
        s = np.linspace(0.0, 1.0, samples_per_zone + 1)[1:]
        psi = b * L
        phi = phi0 + psi * s
        if abs(psi) < 1e-12:
            x = x0 + a * L * s * math.sin(phi0)
            z = z0 + a * L * s * math.cos(phi0)
        else:
            rho = a / b
            x = x0 + rho * (math.cos(phi0) - np.cos(phi))
            z = z0 + rho * (np.sin(phi) - math.sin(phi0))
        pts.append(np.column_stack((x, z)))
        count += len(s)
        ends.append(count - 1)
        x0, z0, phi0 = float(x[-1]), float(z[-1]), float(phi[-1])
        heads.append(phi0)
    return ChainedShape(np.vstack(pts), tuple(ends), tuple(heads))


def _resample(points: NDArray, n: int) -> NDArray:
    """n + 1 points evenly spaced by arc length along a polyline, ends kept."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    t = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack((np.interp(t, s, points[:, 0]), np.interp(t, s, points[:, 1])))


def _distance_to_polyline(points: NDArray, line: NDArray) -> NDArray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.einsum("mkj,kj->mk", points[:, None, :] - a[None], ab) / np.maximum(
        np.einsum("kj,kj->k", ab, ab), 1e-300)
    t = np.clip(t, 0.0, 1.0)
    foot = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - foot, axis=-1).min(axis=1)


def zones_from_centreline(points_mm: Sequence[Sequence[float]],
                          lengths_mm: Sequence[float],
                          split_mm: Sequence[float] | NDArray | None = None) -> list[Zone]:
    """Zones (bend angle and elongation) for a target centreline given as (x, z) points at the
    working pressure, from the base (0, 0) pointing along +z.

    The polyline is split by arc length in proportion to `split_mm` (the zones' deformed
    lengths if known, default their undeformed lengths); each piece becomes the arc through
    its end points tangent to the previous one: with heading phi0 and chord direction gamma it
    turns by psi = 2 (gamma - phi0), and its arc length is c psi / (2 sin(psi / 2)) for a chord
    c. A target made of such arcs, split where its arcs meet, is recovered exactly.
    """
    pts = np.asarray(points_mm, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ValueError(f"centreline must be a list of at least two (x, z) points (got shape "
                         f"{pts.shape})")
    if not np.all(np.isfinite(pts)):
        raise ValueError("centreline points must be finite")
    if np.linalg.norm(pts[0]) > 1e-9:
        pts = np.vstack([[0.0, 0.0], pts])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.any(seg <= 0):
        raise ValueError("centreline points must be distinct, in order from the base")
    s = np.concatenate([[0.0], np.cumsum(seg)])
    split = np.asarray(lengths_mm if split_mm is None else split_mm, dtype=float)
    frac = np.cumsum(split) / np.sum(split)
    cuts = [pts[0]] + [np.array([np.interp(f * s[-1], s, pts[:, 0]),
                                 np.interp(f * s[-1], s, pts[:, 1])]) for f in frac]
    zones, phi0 = [], 0.0
    for k, L in enumerate(lengths_mm):
        chord = cuts[k + 1] - cuts[k]
        c = float(np.linalg.norm(chord))
        gamma = math.atan2(chord[0], chord[1])
        psi = 2.0 * (math.atan2(math.sin(gamma - phi0), math.cos(gamma - phi0)))
        arc = c if abs(psi) < 1e-12 else c * psi / (2.0 * math.sin(0.5 * psi))
        zones.append(Zone(length_mm=float(L), bend_angle_deg=math.degrees(psi),
                          elongation_mm=arc - float(L), name=f"zone {k + 1}"))
        phi0 += psi
    return zones


def design_zones(
    zones: Sequence[Zone],
    pressure_kPa: float,
    forward: ForwardModel,
    base_diameter_mm: float | None = None,
    tolerance_deg: float = TOLERANCE_DEG,
    tolerance_mm: float = TOLERANCE_MM,
    target_points_mm: Sequence[Sequence[float]] | None = None,
    progress: Callable[[str], None] | None = None,
    start: Sequence[tuple[float, float]] | None = None,
) -> LengthProfile:
    """Strand diameters of every zone so the body takes the target shape at `pressure_kPa`.

    Each zone is solved on its own with the single-segment balance (docs/model.md,
    sec. 10.2): the pressure force on the cap is the same axial force at every section and no
    moment is applied, so the zones do not interact. A straight zone, and one side of a
    bending zone, keep `base_diameter_mm` (default: the actuator's d2); the other side thins,
    and past the thinnest printable strand the first side thickens (`_path_diameters`; of the
    two ways, the one nearest the base design that meets the target). A zone may bend either
    way (the sign of its target); all bend in the x-z plane, side 1 on +x.

    Raises ProfileUnreachable naming the zone and what it can reach, ValueError for a zone
    shorter than one layer or a base diameter outside the printable range. `start`: (d1, d2)
    per zone to start the least squares of zones with an elongation from.
    """
    P = check_pressure("pressure_kPa", pressure_kPa)
    zones = list(zones)
    if not zones:
        raise ValueError("zones must hold at least one zone (got none)")
    names = [z.name or f"zone {i + 1}" for i, z in enumerate(zones)]
    layout = zone_layout([z.length_mm for z in zones], forward.actuator, names)
    dmin, dmax = design_diameter_range_mm(forward.actuator.Ris_mm, layout.alpha_used_deg)
    base = float(forward.actuator.d2_mm if base_diameter_mm is None else base_diameter_mm)
    if not (math.isfinite(base) and dmin <= base <= dmax):
        raise ValueError(f"base_diameter_mm must be a printable diameter in {dmin:g}..{dmax:.3g} "
                         f"mm (got {base:g})")
    body = dataclasses.replace(forward.actuator, alpha_deg=layout.alpha_used_deg,
                               L_mm=float(sum(layout.lengths_mm)))
    fwd = dataclasses.replace(forward, actuator=body)
    out = []
    starts = list(start) if start is not None else [None] * len(zones)
    for name, zone, n, L, x0 in zip(names, zones, layout.layers, layout.lengths_mm, starts,
                                    strict=True):
        if progress:
            progress(f"{name}: {zone.describe()} over {n} layers ({L:.3g} mm)")
        d1, d2, s = _solve_zone(zone, name, L, fwd, P, base, dmin, dmax, tolerance_deg,
                                tolerance_mm, x0)
        out.append(ZoneDesign(name, zone, n, L, d1, d2, s))
    pts = None if target_points_mm is None else np.asarray(target_points_mm, dtype=float)
    if pts is not None and np.linalg.norm(pts[0]) > 1e-9:
        pts = np.vstack([[0.0, 0.0], pts])
    return LengthProfile(P, layout, tuple(out), fwd, pts)


#: target points per zone the centreline's shape fit measures the distance at
CENTRELINE_SAMPLES = 12
#: evaluations of the shape fit (each solves every zone once); it stops there and keeps
#: its best, which the reported deviation measures
MAX_SHAPE_EVALUATIONS = 100
#: what the shape fit adds to its residual for a zone whose state carries a warning, mm
INVALID_PENALTY_MM = 100.0
#: the centreline split is re-done from the solved zones' lengths until it moves less than this
SPLIT_TOL_MM = 1e-6
MAX_SPLITS = 12


def design_centreline(
    points_mm: Sequence[Sequence[float]],
    lengths_mm: Sequence[float],
    pressure_kPa: float,
    forward: ForwardModel,
    base_diameter_mm: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> LengthProfile:
    """Zones for a target centreline of (x, z) points, in two steps.

    1. Bends only: split the curve into zones and take each piece's turning as the zone's
       bend (`zones_from_centreline`), solve the zones (`design_zones`), split again where the
       solved zones end (their deformed lengths lambda L), until the split moves less than
       SPLIT_TOL_MM (ArithmeticError if not after MAX_SPLITS passes).
    2. The shape: from there, bounded least squares over every zone's (d1, d2) on the
       distance of each target point to the predicted centreline and on the tip's position
       (mm each, weight WEIGHT_PER_MM): the zones' lengths then follow the target as far as
       the diameters can move them (the silicone sets most of the elongation).
    """
    from scipy.optimize import least_squares

    lay = zone_layout(lengths_mm, forward.actuator)
    split = None
    moved = math.inf
    for it in range(MAX_SPLITS):
        zones = [Zone(z.length_mm, bend_angle_deg=z.bend_angle_deg, name=z.name)
                 for z in zones_from_centreline(points_mm, lay.lengths_mm, split)]
        prof = design_zones(zones, pressure_kPa, forward, base_diameter_mm,
                            target_points_mm=points_mm, progress=progress)
        new = np.array([z.state.stretch_centre * z.length_mm for z in prof.zones])
        if split is not None:
            moved = float(np.max(np.abs(np.cumsum(new) - np.cumsum(split))))
        if progress:
            progress(f"centreline split {it + 1}: zone ends moved {moved:.3g} mm")
        if moved < SPLIT_TOL_MM:
            break
        split = new
    else:
        raise ArithmeticError(f"the centreline split did not settle in {MAX_SPLITS} passes "
                              f"(last move {moved:.3g} mm)")
    tgt = _resample(prof.target, CENTRELINE_SAMPLES * len(prof.zones))
    fwd, P = prof.forward, prof.pressure_kPa
    lengths = [z.length_mm for z in prof.zones]
    dmin, dmax = design_diameter_range_mm(fwd.actuator.Ris_mm, lay.alpha_used_deg)

    def states(x: NDArray) -> list:
        return [fwd.states(x[2 * k], x[2 * k + 1], [P], L)[0] for k, L in enumerate(lengths)]

    def resid(x: NDArray) -> NDArray:
        st = states(x)
        pred = chain_arcs([s.stretch_centre for s in st], [s.theta_per_mm for s in st],
                          lengths).points_mm
        # an invalid zone state costs INVALID_PENALTY_MM: the trust region then keeps the
        # fit among valid designs (it starts at one)
        bad = [0.0 if s.valid else INVALID_PENALTY_MM for s in st]
        return WEIGHT_PER_MM * np.concatenate([_distance_to_polyline(tgt, pred),
                                               pred[-1] - tgt[-1], bad])

    x0 = np.array([d for z in prof.zones for d in (z.d1_mm, z.d2_mm)])
    if progress:
        progress(f"centreline shape: least squares over {x0.size} diameters")
    sol = least_squares(resid, x0, bounds=(dmin, dmax), x_scale=0.1, diff_step=1e-6,
                        xtol=1e-5, ftol=1e-6, gtol=1e-8, max_nfev=MAX_SHAPE_EVALUATIONS)
    if progress:
        progress(f"centreline shape: {sol.nfev} evaluations, {sol.message}")
    if not np.sum(sol.fun**2) < np.sum(resid(x0) ** 2):
        return prof
    st = states(sol.x)
    if not all(s.valid for s in st):
        # the shape fit left the valid designs: keep step 1's (valid, bends met); the reported
        # deviation says how far that is from the target
        if progress:
            bad = next(s for s in st if not s.valid)
            progress(f"centreline shape: its best design is invalid ({invalidating(bad)[0]}); the "
                     "bends-only design is kept")
        return prof
    out = [dataclasses.replace(z, d1_mm=float(sol.x[2 * k]), d2_mm=float(sol.x[2 * k + 1]),
                               state=s)
           for k, (z, s) in enumerate(zip(prof.zones, st, strict=True))]
    return dataclasses.replace(prof, zones=tuple(out))
