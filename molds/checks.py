"""The mold's checks: each a function of a `MoldContext` returning dasper.cad.checks.CheckResult
rows, registered in `MOLD_CHECKS` with @mold_check; `check_mold` runs them in order. Their
limits and why: docs/molds.md."""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np

from dasper.cad import kernel
from dasper.cad.checks import (
    EQ,
    FAIL,
    GE,
    LE,
    PASS,
    WITHIN,
    CheckResult,
    Status,
    build_volume_check,
)
from dasper.cad.exchange import stl_round_trip_surface
from dasper.model.constants import FORM3, MIN_SILICONE_COVER_MM, MOLD
from dasper.molds.measure import (
    analytic_casting_volume_mm3,
    assembled_void,
    measure_cavity,
    pin_socket_gap_mm,
    seat_gaps_mm,
)
from dasper.molds.mold import MoldParts, key_gaps
from dasper.molds.primitives import M, box


class MoldContext:
    """A built mold and what several checks share (the assembled void, the wall, sections)."""

    def __init__(self, parts: MoldParts, round_trip: bool = True) -> None:
        self.parts = parts
        self.round_trip = round_trip
        self.lay = parts.layout
        self.tol = parts.tolerance_mm
        self.cover_min = MIN_SILICONE_COVER_MM.value

    def gap_search_mm(self, nominal_mm: float) -> float:
        """How far a min_gap search must reach to find a gap of nominal size: twice it, plus
        the straddled facets of both surfaces (2 x tolerance each). A search of 10 mm found
        the same gaps at ~5x the cost; a gap beyond the bound reads as the bound."""
        return 2.0 * nominal_mm + 4.0 * self.tol

    @cached_property
    def void(self) -> M:
        return assembled_void(self.parts)

    @cached_property
    def halves(self) -> M:
        return self.parts.parts["mold_half_1"] + self.parts.parts["mold_half_2"]


MoldCheck = Callable[[MoldContext], list[CheckResult]]
#: every mold check in the order check_mold runs them; add one with @mold_check
MOLD_CHECKS: dict[str, MoldCheck] = {}


def mold_check(fn: MoldCheck) -> MoldCheck:
    MOLD_CHECKS[fn.__name__] = fn
    return fn


def _ok(passed: bool) -> Status:
    return PASS if passed else FAIL


def round_trip_rows(name: str, vertices: np.ndarray, faces: np.ndarray) -> list[CheckResult]:
    """A printed part's rows as its STL reads back: watertight, outward-wound, one body. From
    the part's arrays alone (no manifold3d call), so a forked process can run them: `dasper
    design` does, beside the mold's other checks (dasper/pipeline.py)."""
    mesh = stl_round_trip_surface(vertices, faces)
    ok = bool(mesh.is_watertight and mesh.is_volume)
    bodies = int(mesh.body_count)
    return [
        CheckResult(
            f"{name}: watertight volume after STL round trip", _ok(ok), float(ok), 1.0, "-",
            "[guide] a printable solid is closed and outward-wound (checked on the file, "
            "as a printer reads it, not on the in-memory manifold)",
            "trimesh's is_watertight and is_volume on the re-read STL (1 = yes)",
            comparison=EQ),
        CheckResult(
            f"{name}: one body", _ok(bodies == 1), bodies, 1, "bodies",
            "[choice] each printed part is one piece",
            "connected components of the re-read STL", comparison=EQ),
    ]


def _fits_name(part: str) -> str:
    return f"{part}: fits the {FORM3.name} build volume"


@mold_check
def printed_parts(c: MoldContext) -> list[CheckResult]:
    """Each printed part: watertight and one body as its STL reads back (unless the caller
    runs `round_trip_rows` itself: `check_mold`), within the printer."""
    out = []
    for name, part in c.parts.parts.items():
        if c.round_trip:
            out += round_trip_rows(name, *kernel.arrays(part))
        ext = np.ptp(np.asarray(part.bounding_box()).reshape(2, 3), axis=0)
        out.append(build_volume_check(_fits_name(name), ext))
    return out


def with_round_trip(rows: list[CheckResult], round_trip: dict[str, list[CheckResult]]
                    ) -> list[CheckResult]:
    """The rows of `check_mold(parts, round_trip=False)` with each part's `round_trip_rows`
    in their place (before the part's build-volume row): the rows `check_mold(parts)` gives."""
    out = []
    for row in rows:
        out += next((round_trip[n] for n in round_trip if row.name == _fits_name(n)), [])
        out.append(row)
    return out


@mold_check
def no_overlaps(c: MoldContext) -> list[CheckResult]:
    named = [*c.parts.parts.items(), ("lattice", c.parts.lattice)]
    # the parts meet in contacts (split plane, collar on its seat floor): their intersection is
    # zero up to float64 boolean round-off, ~1e-16 relative; 1e-6 of the lattice's volume
    # is far above that and far below any real interference (a 0.01 mm skin over 1 mm2)
    eps = 1e-6 * c.parts.lattice_volume_mm3
    out = []
    for i, (na, a) in enumerate(named):
        for nb, b in named[i + 1:]:
            v = max((a ^ b).volume(), 0.0)  # round-off can make an empty one -1e-16
            out.append(CheckResult(
                f"{na} and {nb} do not overlap", _ok(v <= eps), v, eps, "mm^3",
                "[choice] assembled parts touch but never interpenetrate",
                "intersection volume of the assembled parts; limit: 1e-6 x lattice volume "
                "(boolean round-off is ~1e-16 relative)", comparison=LE))
    return out


@mold_check
def cavity_dimensions(c: MoldContext) -> list[CheckResult]:
    cav = measure_cavity(c.parts, c.void)
    out = []
    for key, spec, axis in (("ro_mm", c.lay.ro, "radial"), ("ri_mm", c.lay.ri, "radial"),
                            ("L_mm", c.lay.L, "z"), ("cap_mm", c.lay.cap, "z")):
        err = abs(cav[key] - spec)
        out.append(CheckResult(
            f"cavity {key} measured on sections", _ok(err <= c.tol), cav[key], spec, "mm",
            "[choice] the cast body has the actuator's dimensions within the chordal tolerance",
            f"spec {spec:g} mm, |error| {err:.4f} <= tolerance {c.tol:g} mm", axis, WITHIN,
            c.tol))
    return out


@mold_check
def silicone_cover(c: MoldContext) -> list[CheckResult]:
    p, lay = c.parts, c.lay
    w = lay.half_width
    wall = c.halves ^ box(-w, w, -w, w, 0.0, lay.L)
    s_in, s_out = c.gap_search_mm(p.cover_mm["inner"]), c.gap_search_mm(p.cover_mm["outer"])
    g_in = p.lattice.min_gap(p.pin_envelope, s_in)
    g_out = p.lattice.min_gap(wall, s_out)
    src = f"dasper.model.constants.MIN_SILICONE_COVER_MM {MIN_SILICONE_COVER_MM.source}"
    bound = "searched to 2 x nominal + 4 x tolerance"
    return [
        CheckResult("silicone cover lattice to air cavity", _ok(g_in >= c.cover_min), g_in,
                    c.cover_min, "mm", src, f"min gap lattice to center pin; nominal "
                    f"{p.cover_mm['inner']:.3g} mm ({bound}, {s_in:.3g} mm)", "radial, inward",
                    GE),
        CheckResult("silicone cover lattice to outer surface", _ok(g_out >= c.cover_min),
                    g_out, c.cover_min, "mm", src, f"min gap lattice to cavity wall; nominal "
                    f"{p.cover_mm['outer']:.3g} mm ({bound}, {s_out:.3g} mm)",
                    "radial, outward", GE),
    ]


def _fit_bound_mm(clearance_mm: float, tol: float, radius_mm: float) -> float:
    """How far a measured fit gap may sit from its stated clearance: the two walls are
    polygons of the same sides and phase, straddling radii r and r + c (dasper.cad.tessellation), so
    the narrowest gap is k c cos(pi / n), off c by c (1 - cos) / (1 + cos) = c delta / r <=
    c tol / r (delta: the polygons' chordal deviation), plus boolean round-off. Tighter than
    the 2 x tolerance used before, which at a coarse tolerance exceeded the clearance itself
    and let a pin with no clearance pass."""
    return clearance_mm * tol / radius_mm + 1e-6


@mold_check
def fits(c: MoldContext) -> list[CheckResult]:
    """The collar in its seats and the pin in its socket, each against its stated clearance."""
    p, tol, lay = c.parts, c.tol, c.lay
    out = []
    c_seat = p.clearances_mm["collar_in_seat_radial"]
    b_seat = _fit_bound_mm(c_seat, tol, lay.seat_in)
    for key, gap in seat_gaps_mm(p).items():
        out.append(CheckResult(
            f"collar seat gap {key}", _ok(abs(gap - c_seat) <= b_seat), gap, c_seat,
            "mm", f"dasper.model.constants.MOLD.seat_clearance_mm {MOLD.seat_clearance_mm.source}",
            f"stated clearance {c_seat:g} mm within {b_seat:.2g} mm (c x tolerance / r: "
            "collar and seat polygons share sides and phase)", "radial", WITHIN, b_seat))
    c_pin = p.clearances_mm["pin_in_socket"]
    b_pin = _fit_bound_mm(c_pin, tol, lay.ri)
    gap = pin_socket_gap_mm(p)
    out.append(CheckResult(
        "pin to socket gap", _ok(abs(gap - c_pin) <= b_pin), gap, c_pin, "mm",
        f"dasper.model.constants.MOLD.pin_clearance_mm {MOLD.pin_clearance_mm.source}",
        f"stated clearance {c_pin:g} mm within {b_pin:.2g} mm (c x tolerance / r: pin and "
        "socket polygons share sides and phase)", "radial", WITHIN, b_pin))
    return out


@mold_check
def silicone_volume(c: MoldContext) -> list[CheckResult]:
    p = c.parts
    v_ana = analytic_casting_volume_mm3(p)
    bound = p.casting.surface_area() * c.tol
    # The key sockets are sealed by the halves' contact on the split plane, a zero-thickness
    # interface that a boolean may read as open: at some designs (d 0.8-1.4 mm) the assembled
    # void then holds a key's 2 mm3 clearance gap. Take the sockets out of it;
    # the next check holds them away from the casting, so a socket that breaks into the
    # cavity still fails.
    sealed = c.void - key_gaps(p)
    v_sealed = sealed.volume() - p.lattice_volume_mm3
    v_geo = v_sealed
    # both sides come from booleans on the same polygons: they agree to float64 round-off
    # (measured 0 to 2e-16 relative over DAS-PER A, B and d 0.8-1.4 mm); 1e-9 leaves room
    rel = 1e-9
    diff = abs(p.silicone_volume_mm3 - v_sealed)
    return [
        CheckResult(
            "silicone volume: assembly vs closed form", _ok(abs(v_geo - v_ana) <= bound),
            v_geo, v_ana, "mm^3", "[choice] booleans checked against the layout's closed forms",
            f"|difference| {abs(v_geo - v_ana):.1f} <= surface area x tolerance {bound:.1f} "
            "mm3 (every surface within the tolerance of the exact one)", comparison=WITHIN,
            tolerance=bound),
        CheckResult(
            "silicone volume: casting vs assembly", _ok(diff <= rel * v_sealed),
            p.silicone_volume_mm3, v_sealed, "mm^3",
            "[choice] the casting the masses come from equals the closed mold's cavity less "
            "the lattice", f"|difference| {diff:.3g} mm3 <= 1e-9 relative (boolean round-off;"
            " key sockets, sealed by the split-plane contact, excluded)", comparison=WITHIN,
            tolerance=rel * v_sealed),
    ]


@mold_check
def key_sockets_sealed(c: MoldContext) -> list[CheckResult]:
    wall = FORM3.supported_wall_mm
    gap = c.parts.casting.min_gap(key_gaps(c.parts), c.gap_search_mm(wall.value))
    return [CheckResult(
        "key sockets sealed from the cavity", _ok(gap >= wall.value), gap, wall.value, "mm",
        f"dasper.model.constants.FORM3.supported_wall_mm {wall.source}",
        "min gap from the silicone to a key socket: the wall between them must print",
        comparison=GE)]


@mold_check
def worst_case_cover(c: MoldContext) -> list[CheckResult]:
    p, cmin = c.parts, c.cover_min
    e = p.concentricity_mm
    worst_in = p.cover_mm["inner"] - e["pin_at_tip"] - e["lattice"]
    worst_out = p.cover_mm["outer"] - e["lattice"] - e["parting_step"]
    src = f"dasper.model.constants.MIN_SILICONE_COVER_MM {MIN_SILICONE_COVER_MM.source}"
    return [
        CheckResult("worst-case cover inside (pin tilt + lattice seat)", _ok(worst_in >= cmin),
                    worst_in, cmin, "mm", src,
                    "nominal cover less the worst-case offsets of pin and lattice",
                    "radial, inward", GE),
        CheckResult("worst-case cover outside (lattice seat + parting step)",
                    _ok(worst_out >= cmin), worst_out, cmin, "mm", src,
                    "nominal cover less the lattice offset and half shift", "radial, outward",
                    GE),
    ]


def check_mold(parts: MoldParts, round_trip: bool = True) -> list[CheckResult]:
    """Every check of docs/molds.md on the built geometry (MOLD_CHECKS, in order).

    Watertight single bodies (after an STL round trip) within the Form 3 volume; no two parts
    of the assembly overlapping; the cavity's radii and lengths measured on sections; the
    lattice's cover, the seat and pin gaps; the silicone volume against its closed form; and
    the worst-case eccentricities against the silicone cover. `round_trip` False leaves out
    the STL round trip's rows, for a caller that runs `round_trip_rows` apart and puts them
    in with `with_round_trip`.
    """
    ctx = MoldContext(parts, round_trip)
    return [r for check in MOLD_CHECKS.values() for r in check(ctx)]
