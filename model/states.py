"""What a solved state means: the shape (bend, elongation, tip), the strains, the warnings that
make a state physically invalid, and the state and sweep records simulate returns.

A state is valid when it carries no warning but a caution (`StateWarning.invalid` False): a
caution is a mild step past an assumption, an invalid state is one far outside what the model
describes (docs/model.md sec. 8, sec. 9.4).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dasper.model.balance import (
    DEFAULT_LATTICE_LAW,
    ActuationModel,
    arc_mean,
    arc_x,
    half_terms,
)
from dasper.model.constants import MAX_PRESSURE_KPA, MIN_SIDE_STRETCH
from dasper.model.geometry import Actuator
from dasper.model.strands import INVALID_RADIAL_STRAIN, MAX_RADIAL_STRAIN
from dasper.model.units import KPA_TO_MPA


def shape_quantities(a: NDArray, b: NDArray, L: float) -> dict[str, NDArray]:
    """Bend angle psi = theta L, the centreline arc of length lambda_c L, its tip (series at 0)."""
    psi = b * L
    s = a * L  # centreline length
    small = np.abs(psi) < 1e-4
    ps = np.where(small, 1.0, psi)
    p2 = psi * psi
    tip_x = np.where(small, s * psi * (0.5 - p2 / 24.0), s * (1.0 - np.cos(ps)) / ps)
    tip_z = np.where(small, s * (1.0 - p2 / 6.0 + p2 * p2 / 120.0), s * np.sin(ps) / ps)
    # a bend of a denormal angle (a pressure of 1e-302 kPa) has a radius past the largest
    # float: inf, the straight limit, is the answer, not an error
    with np.errstate(divide="ignore", over="ignore"):
        radius = np.where(psi == 0.0, np.inf, s / np.abs(np.where(psi == 0, 1, psi)))
    return {
        "bend_angle_signed_deg": np.degrees(psi),
        "bend_angle_deg": np.degrees(np.abs(psi)),
        "bend_radius_mm": radius,
        "elongation_mm": (a - 1.0) * L,
        "tip_x_mm": tip_x,
        "tip_z_mm": tip_z,
    }


def strains(m: ActuationModel, a: NDArray, b: NDArray, P_kPa: NDArray | float = 0.0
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
    flat = m.flat()
    out["min_law_stretch"][:] = np.inf
    out["max_law_stretch"][:] = -np.inf
    # every (pressure, design) pair as one design of a tiled model: one evaluation for all
    tiled = flat.take(np.tile(np.arange(nd), A.shape[0]))
    Af, Bf, Pf = A.ravel(), B.ravel(), P.ravel()
    F = np.zeros(Af.shape)
    for side in (1, 2):
        # the arc nodes and both ends of the arc (x = 0 and x = +-Ris) where |lambda - 1|
        # of a linear field is largest
        x = np.concatenate([arc_x(m, side), [0.0, (1 if side == 1 else -1) * m.Ris_mm]])
        lam = Af[:, None] - Bf[:, None] * x
        t = half_terms(tiled, side, lam, Pf)
        F = F + arc_mean(t["g"])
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


@dataclass(frozen=True)
class StateWarning:
    """One warning of one state, as data: `text` is what the state's `warnings` hold; `kind`
    (without the state's value) and `where` (a zone's name, or "") group the same warning over
    pressures (`group_warnings`). `invalid` False: a caution, the state stays valid."""

    kind: str  # e.g. "radial strain of the strands above 0.05"
    value: float  # the state's value of the checked quantity
    text: str
    invalid: bool = True
    reason: str = ""  # why it matters ("" when the kind says it all)
    lowest: bool = False  # a lower limit: a group's extreme is its smallest value
    where: str = ""


#: the reason a state's strands past INVALID_RADIAL_STRAIN make it invalid (docs/model.md sec. 8)
INVALID_RADIAL_REASON = ("far outside the model: the section the pressure acts on has doubled "
                         "its area while the model holds it at its reference radius, and the "
                         "hoop load on the grown cavity would stretch the strands to their "
                         "break (the paper's assumption 1 fails far)")


def state_warnings(
    m: ActuationModel, pressure_kPa: float, converged: bool, residual: float,
    lam1: float, lam2: float, max_strain: float, resin_strain: float,
    radial: float = 0.0, law_stretch: tuple[float, float] = (1.0, 1.0),
) -> list[StateWarning]:
    """Every warning of one state, invalidating ones and cautions, in a fixed order."""
    w: list[StateWarning] = []
    if not converged:
        w.append(StateWarning(
            "not converged", residual,
            f"not converged (relative residual {residual:.2g}): the state is not an answer",
            reason="the state is not an answer"))
    inner = min(lam1, lam2)
    if inner < MIN_SIDE_STRETCH.value:
        why = "the body would buckle rather than shorten evenly (constant curvature fails)"
        w.append(StateWarning(
            f"inner-side stretch below {MIN_SIDE_STRETCH.value:g}", inner,
            f"inner-side stretch {inner:.3g} is below {MIN_SIDE_STRETCH.value:g}: {why}",
            reason=why, lowest=True))
    if max_strain > m.silicone.elongation_at_break:
        w.append(StateWarning(
            f"silicone strain past its elongation at break {m.silicone.elongation_at_break:g}",
            max_strain, f"silicone strain {max_strain:.3g} is past its elongation at break "
            f"{m.silicone.elongation_at_break:g}"))
    if resin_strain > m.resin.elongation_at_break:
        w.append(StateWarning(
            "resin strain (strand tension + bending) past its elongation at break "
            f"{m.resin.elongation_at_break:g}", resin_strain,
            f"resin strain {resin_strain:.3g} (strand tension + bending) is past its "
            f"elongation at break {m.resin.elongation_at_break:g}"))
    if radial > INVALID_RADIAL_STRAIN.value:
        limit = f"{INVALID_RADIAL_STRAIN.value:.3g}"
        w.append(StateWarning(
            f"radial strain of the strands above {limit}", radial,
            f"radial strain {radial:.3g} of the strands is above {limit}, "
            f"{INVALID_RADIAL_REASON}", reason=INVALID_RADIAL_REASON))
    elif radial > MAX_RADIAL_STRAIN.value:
        why = ("the hoop tension stretches them so far that they bulge between the joints "
               "(the paper's assumption 1 fails)")
        w.append(StateWarning(
            f"radial strain of the strands above {MAX_RADIAL_STRAIN.value:g}", radial,
            f"radial strain {radial:.3g} of the strands is above "
            f"{MAX_RADIAL_STRAIN.value:g}: {why}", invalid=False, reason=why))
    lo, hi = _law_range(m)
    if law_stretch[0] < lo - 1e-9 or law_stretch[1] > hi + 1e-9:
        below = law_stretch[0] < lo - 1e-9
        w.append(StateWarning(
            f"a half's flexure stretch outside the reduced law's range {lo:g}..{hi:g}",
            law_stretch[0] if below else law_stretch[1],
            f"a half's flexure stretch {law_stretch[0]:.3g}..{law_stretch[1]:.3g} leaves "
            f"the reduced law's range {lo:g}..{hi:g} (extrapolated linearly)",
            reason="extrapolated linearly", lowest=below))
    if pressure_kPa > MAX_PRESSURE_KPA.value:
        w.append(StateWarning(
            f"pressure above the model's stated limit {MAX_PRESSURE_KPA.value:g} kPa",
            pressure_kPa, f"pressure {pressure_kPa:g} kPa is above the model's stated limit "
            f"{MAX_PRESSURE_KPA.value:g} kPa"))
    return w


def invalidating(state: Any) -> list[str]:
    """The warnings that make `state` invalid (its cautions left out): what a refusal names."""
    found = getattr(state, "findings", ())
    if len(found) != len(state.warnings):
        return list(state.warnings)
    return [f.text for f in found if f.invalid]


@dataclass(frozen=True)
class WarningGroup:
    """One kind of warning over the pressures where a sweep's states carry it."""

    kind: str
    where: str
    invalid: bool
    reason: str
    pressures_kPa: tuple[float, ...]
    extreme: float  # the largest value (the smallest for a lower limit)
    lowest: bool = False

    @property
    def count(self) -> int:
        return len(self.pressures_kPa)

    def line(self) -> str:
        """One line: "radial strain of the strands above 0.05 at 2 pressures (70..80 kPa, up to
        0.0699): the hoop tension ..."."""
        p = self.pressures_kPa
        lo, hi = min(p), max(p)
        at = f"{lo:g} kPa" if lo == hi else f"{lo:g}..{hi:g} kPa"
        extreme = f"{'down' if self.lowest else 'up'} to {self.extreme:.3g}" if len(p) > 1 \
            else f"{self.extreme:.3g}"
        head = f"{self.where}: " if self.where else ""
        tail = f": {self.reason}" if self.reason else ""
        return (f"{head}{self.kind} at {len(p)} pressure{'s' if len(p) != 1 else ''} "
                f"({at}, {extreme}){tail}")

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "zone": self.where or None, "invalid": self.invalid,
                "count": self.count, "pressures_kPa": list(self.pressures_kPa),
                "extreme": self.extreme, "reason": self.reason, "text": self.line()}


def model_state(states: Any) -> dict[str, Any]:
    """The JSON of a sweep's validity (`dasper simulate --json`, report.json): `valid` false
    when a state is invalid, and each kind of warning once, invalidating ones and cautions
    apart."""
    states = tuple(states)
    groups = group_warnings(states)
    invalid = [g.to_dict() for g in groups if g.invalid]
    return {"valid": all(st.valid for st in states), "invalid": invalid,
            "cautions": [g.to_dict() for g in groups if not g.invalid]}


def group_warnings(states: Any) -> list[WarningGroup]:
    """The warnings of a sweep's states, one group per (zone, kind), in order of first
    appearance: what a report prints once instead of once per pressure. `states` hold
    `pressure_kPa` and `findings` (ActuationState, or a graded body's state)."""
    groups: dict[tuple[str, str, bool], list[tuple[float, StateWarning]]] = {}
    for st in states:
        for f in st.findings:
            groups.setdefault((f.where, f.kind, f.invalid), []).append((st.pressure_kPa, f))
    out = []
    for (where, kind, invalid), rows in groups.items():
        first = rows[0][1]
        values = [f.value for _, f in rows]
        out.append(WarningGroup(kind, where, invalid, first.reason,
                                tuple(p for p, _ in rows),
                                min(values) if first.lowest else max(values), first.lowest))
    return out


#: the reduced law's strand fill u = d / ((pi/2) R sin alpha) below which its error against
#: fresh frame solves rose from at most 1.98 % to 9.16 % (embedded case; docs/model.md sec. 7,
#: `python -m dasper.model.reduced_law --validate`): a design there gets a caution, not a refusal
REDUCED_LAW_ACCURATE_FILL = 0.15


def reduced_law_cautions(m: ActuationModel) -> list[str]:
    """A caution for each side whose strands are thinner than the reduced law is accurate for
    (nothing on the linear springs). One design."""
    if m.law1 is None:
        return []
    from dasper.model.reduced_law import fill_fraction

    out = []
    for side, d in ((1, m.d1_mm), (2, m.d2_mm)):
        u = float(fill_fraction(float(np.ravel(d)[0]), m.Ris_mm, m.alpha_deg))
        if u < REDUCED_LAW_ACCURATE_FILL:
            out.append(f"reduced law accuracy: side {side}'s strand fill {u:.3g} is below "
                       f"{REDUCED_LAW_ACCURATE_FILL:g}, where the law was measured up to 9.2 % "
                       "off the frame it reduces (2 % above; docs/model.md sec. 7)")
    return out


#: A design's own warnings (ActuationResult.warnings, not a state's) that caution rather than
#: invalidate: the reduced law's accuracy on thin strands. A state's cautions are the
#: StateWarnings with `invalid` False (the strands' radial strain above MAX_RADIAL_STRAIN and
#: up to INVALID_RADIAL_STRAIN).
CAUTION_PREFIXES = ("reduced law accuracy",)


def validity(m: ActuationModel, P: NDArray, d: dict[str, NDArray]) -> NDArray:
    """Vectorized: True where a state would carry no warning but a caution."""
    lo, hi = _law_range(m)
    return (
        d["converged"]
        & (np.minimum(d["side_stretch_1"], d["side_stretch_2"]) >= MIN_SIDE_STRETCH.value)
        & (d["max_strain"] <= m.silicone.elongation_at_break)
        & (d["resin_strain"] <= m.resin.elongation_at_break)
        & (d["radial_strain"] <= INVALID_RADIAL_STRAIN.value)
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
    #: the warnings as data (`warnings` holds their text); not part of the state's value
    findings: tuple[StateWarning, ...] = field(default=(), compare=False, repr=False)

    @property
    def valid(self) -> bool:
        """No warning that makes the state physically invalid. A caution (the strands' radial
        strain above MAX_RADIAL_STRAIN, up to INVALID_RADIAL_STRAIN: the paper's assumption 1
        stepped past) stays in `warnings` and in every output, but it says the model is less
        sure there, not that it fails: the paper's own robots run at 80 kPa with radial strain
        above 0.05 by this model. A warning without its data counts as invalidating."""
        if len(self.findings) != len(self.warnings):
            return not self.warnings
        return not any(f.invalid for f in self.findings)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        del d["findings"]
        d["valid"] = self.valid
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
    model: str = "balance"  # one of dasper.model.actuation.MODELS
    #: the energy model's predictions of the tensile tests at the same pressures (a robot of
    #: this design held at its length: `blocked_force_N`; free: `outer_diameter_mm`), and the
    #: `tensile_scale` they used; None for the other models
    lab_tests: dict[str, Any] | None = None

    @property
    def converged(self) -> bool:
        return all(s.converged for s in self.states)


def states_from(m: ActuationModel, p: NDArray, sol: dict[str, NDArray]) -> list[ActuationState]:
    a, b = sol["stretch_centre"], sol["theta_per_mm"]
    shp = shape_quantities(a, b, m.L_mm)
    st = strains(m, a, b, p)
    states = []
    for j, P in enumerate(p):
        signed = float(shp["bend_angle_signed_deg"][j])
        tip_x = float(shp["tip_x_mm"][j])
        conv = bool(sol["converged"][j])
        res = float(sol["residual"][j])
        lam1, lam2 = float(st["side_stretch_1"][j]), float(st["side_stretch_2"][j])
        radius = float(shp["bend_radius_mm"][j])
        found = state_warnings(
            m, float(P), conv, res, lam1, lam2, float(st["max_strain"][j]),
            float(st["resin_strain"][j]), float(st["radial_strain"][j]),
            (float(st["min_law_stretch"][j]), float(st["max_law_stretch"][j])))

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
            warnings=tuple(f.text for f in found),
            lattice_share=float(st["lattice_share"][j]),
            strand_tension_N=pair("strand_tension_N"),
            strand_strain=pair("strand_strain"),
            radial_strain=pair("radial_strain"),
            findings=tuple(found),
        ))
    return states


#: a polyline of the bending plane: (x, z) in mm
Polyline = tuple[NDArray, NDArray]


def centreline_and_sides(state: ActuationState, actuator: Actuator, samples: int = 80
                         ) -> tuple[Polyline, Polyline, Polyline]:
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

