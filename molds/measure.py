"""Measurements of a built mold, for the checks and the picture: the silicone volume from
closed forms, a part as its STL reads back, the cavity the assembled mold leaves with its
radii and lengths on sections, and the fit gaps of the collars and the pin (mm, mm^3)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from dasper.cad import kernel
from dasper.cad.exchange import stl_round_trip_surface
from dasper.model.constants import MOLD
from dasper.molds.mold import MoldParts
from dasper.molds.primitives import M, box, cylinder, sides_for

if TYPE_CHECKING:
    import trimesh

# ---------------------------------------------------------------------------------------------
# Analytic volume, for checking the booleans


def _lens_area(a: float, R: float, d: float) -> float:
    """Area of a disc of radius a centred at distance d from the origin, inside radius R."""
    if d + a <= R:
        return math.pi * a * a
    if d >= a + R or R <= 0:
        return 0.0
    if d + R <= a:
        return math.pi * R * R
    c1 = (d * d + a * a - R * R) / (2 * d * a)
    c2 = (d * d + R * R - a * a) / (2 * d * R)
    return (a * a * math.acos(c1) + R * R * math.acos(c2)
            - 0.5 * math.sqrt((-d + a + R) * (d + a - R) * (d - a + R) * (d + a + R)))


def analytic_casting_volume_mm3(parts: MoldParts) -> float:
    """Silicone volume from the layout's closed forms and the lattice's own mesh volume.

    Body cylinder + both collar seats + socket + spout (neck and frustum) + vents - their
    overlap with the roof seat (lens areas) - pin envelope - lattice.
    """
    lay = parts.layout
    pi = math.pi
    v = pi * lay.ro**2 * lay.L
    ann = pi * (lay.seat_out**2 - lay.seat_in**2)
    v += ann * (lay.floor_seat_depth + lay.roof_seat_depth)
    v += pi * lay.socket_r**2 * lay.socket_depth
    v += pi * lay.neck_r**2 * lay.neck_len
    h = lay.z_top - lay.L - lay.neck_len
    v += pi * h / 3.0 * (lay.neck_r**2 + lay.neck_r * lay.cup_r + lay.cup_r**2)
    lens = (_lens_area(lay.vent_r, lay.seat_out, lay.vent_radius_at)
            - _lens_area(lay.vent_r, lay.seat_in, lay.vent_radius_at))
    n_v = len(lay.vent_angles_deg)
    v += n_v * (pi * lay.vent_r**2 * (lay.z_top - lay.L) - lens * lay.roof_seat_depth)
    v -= pi * lay.ri**2 * (lay.pin_top + lay.socket_depth)
    v -= parts.lattice_volume_mm3
    return v


# ---------------------------------------------------------------------------------------------
# Meshes


def stl_round_trip(m: M) -> trimesh.Trimesh:
    """The part as a printer reads its STL: float32 vertices, equal positions merged."""
    return stl_round_trip_surface(*kernel.arrays(m))


# ---------------------------------------------------------------------------------------------
# The assembly, as the checks and the picture see it


def assembled_void(parts: MoldParts) -> M:
    """The space the closed mold (halves + pin) leaves inside its block: the cavity component."""
    lay = parts.layout
    w = lay.half_width
    block = box(-w, w, -w, w, lay.z_bottom, lay.z_top)
    solid = kernel.union([parts.parts["mold_half_1"], parts.parts["mold_half_2"],
                             parts.pin_envelope])
    comps = (block - solid).decompose()
    if not comps:
        raise RuntimeError("the assembled mold leaves no cavity")
    return max(comps, key=lambda c: c.volume())


def _section_area(m: M, z: float) -> float:
    return float(m.slice(z).area())


def _bisect(fn, lo: float, hi: float, tol: float) -> float:
    """Where the boolean `fn` flips from its value at `lo` (to `tol`)."""
    f_lo = fn(lo)
    if fn(hi) == f_lo:
        raise RuntimeError(f"no transition between z = {lo:g} and {hi:g}")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if fn(mid) == f_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def measure_cavity(parts: MoldParts, void: M | None = None, samples: int = 5) -> dict[str, float]:
    """Radii and lengths of the silicone body measured on cross-sections of the assembly.

    Radii are area-equivalent (sqrt(A / pi)) of the outer contour and of the pin's hole at
    `samples` heights; the floor, the roof and the end of the air cavity are where the section
    area jumps, found by bisection to a tenth of the tolerance.
    """
    lay = parts.layout
    void = assembled_void(parts) if void is None else void
    r_out, r_in = [], []
    for z in np.linspace(0.1 * lay.pin_top, 0.9 * lay.pin_top, samples):
        polys = void.slice(float(z)).to_polygons()
        areas = []
        for p in polys:
            x, y = np.asarray(p)[:, 0], np.asarray(p)[:, 1]
            areas.append(0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        outer = max(areas)
        holes = [a for a in areas if a < 0]
        r_out.append(math.sqrt(outer / math.pi))
        r_in.append(math.sqrt(-min(holes) / math.pi) if holes else 0.0)
    full = math.pi * lay.ro**2
    annulus_area = math.pi * (lay.ro**2 - lay.ri**2)
    step = 0.1 * parts.tolerance_mm
    # below the floor and above the roof only the collar seats, the socket gap and the
    # openings remain: the threshold sits midway between those areas and the body's
    seat = math.pi * (lay.seat_out**2 - lay.seat_in**2)
    below = seat + math.pi * (lay.socket_r**2 - lay.ri**2)
    above = seat + math.pi * (lay.neck_r**2 + len(lay.vent_angles_deg) * lay.vent_r**2)
    floor = _bisect(lambda z: _section_area(void, z) > 0.5 * (annulus_area + below),
                    -1.0, 1.0, step)
    roof = _bisect(lambda z: _section_area(void, z) > 0.5 * (full + above),
                   lay.L - 1.0, lay.L + 1.0, step)
    tube_top = _bisect(lambda z: _section_area(void, z) > full - 0.5 * math.pi * lay.ri**2,
                       lay.pin_top - 1.0, lay.pin_top + 1.0, step)
    return {
        "ro_mm": float(np.mean(r_out)), "ro_spread_mm": float(np.ptp(r_out)),
        "ri_mm": float(np.mean(r_in)), "ri_spread_mm": float(np.ptp(r_in)),
        "floor_z_mm": floor, "roof_z_mm": roof, "cavity_end_z_mm": tube_top,
        "L_mm": roof - floor, "cap_mm": roof - tube_top,
    }


def seat_gaps_mm(parts: MoldParts) -> dict[str, float]:
    """Radial gaps of each end collar in its seat groove (mm), by manifold min_gap.

    The collar rests on the floor of its seat (an intended contact), so the gaps are measured
    on a slab through the middle of each seat, against the groove's inner and outer wall.
    """
    lay = parts.layout
    w = lay.half_width
    halves = parts.parts["mold_half_1"] + parts.parts["mold_half_2"]
    mid = 0.5 * (lay.ring_in + lay.ring_out)
    n = sides_for(mid, parts.tolerance_mm)
    inner = cylinder(mid, lay.z_bottom - 1, lay.z_top + 1, n)
    outer = box(-w - 1, w + 1, -w - 1, w + 1, lay.z_bottom - 1, lay.z_top + 1) - inner
    h = 0.25 * lay.ring_h
    out = {}
    for name, zc in (("floor", -0.5 * lay.floor_seat_depth), ("roof", lay.L + 0.25 * lay.ring_h)):
        slab = box(-w, w, -w, w, zc - 0.5 * h, zc + 0.5 * h)
        lat, wall = parts.lattice ^ slab, halves ^ slab
        search = 2.0 * (lay.ring_out - lay.ring_in)
        out[f"{name}_inner"] = lat.min_gap(wall ^ inner, search)
        out[f"{name}_outer"] = lat.min_gap(wall ^ outer, search)
    return out


def pin_socket_gap_mm(parts: MoldParts) -> float:
    """Radial gap of the center pin in its socket (mm), by manifold min_gap.

    The pin stands on the socket floor (an intended contact), so the gap is measured on a slab
    through the middle of the socket depth, against the halves.
    """
    lay = parts.layout
    w = lay.half_width
    slab = box(-w, w, -w, w, -0.75 * lay.socket_depth, -0.25 * lay.socket_depth)
    halves = parts.parts["mold_half_1"] + parts.parts["mold_half_2"]
    search = 2.0 * MOLD.pin_clearance_mm.value + 4.0 * parts.tolerance_mm
    return (parts.parts["center_pin"] ^ slab).min_gap(halves ^ slab, search)
