"""The single-pour casting mold of the DAS-PER: two rigid SLA halves split on the plane x = 0, a
center pin that forms the air cavity, seats for the lattice's end collars, a spout and vents.

Coordinates are the robot's (z = axis, z = 0 proximal); the mold is cast standing on its
proximal end. Design decisions and the casting steps: docs/molds.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TypeAlias

import numpy as np

from cad import kernel
from cad.checks import (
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
from cad.exchange import (
    OutputExistsError,
    Plate,
    PrintPart,
    add_to_manifest,
    foreign_entries,
    pack_plate,
    plate_file_name,
    staged_folder,
    stl_bytes,
    stl_round_trip_surface,
    threemf_bytes,
    write_file_atomic,
    write_manifest,
)
from cad.mesh import TriangleMesh
from cad.tessellation import circle_sides, straddle_scale
from model.constants import (
    DEFAULT_SILICONE,
    DEFAULT_TOLERANCE_MM,
    FORM3,
    MIN_SILICONE_COVER_MM,
    MOLD,
    SILICONES,
    MoldRules,
)
from model.geometry import Actuator

M: TypeAlias = kernel.Manifold

#: names of the printed parts, in the order they are written and laid on the plate
PRINTED = ("mold_half_1", "mold_half_2", "center_pin")


@dataclass(frozen=True)
class MoldLayout:
    """Every dimension of the mold derived from the actuator (mm; z in robot coordinates)."""

    ri: float
    ro: float
    L: float
    cap: float
    half_width: float  # block spans x, y in [-half_width, half_width]
    z_bottom: float
    z_top: float  # top face of the block = fill level of the spout and vents
    pin_top: float  # = L - cap: where the air cavity ends
    socket_r: float
    socket_depth: float
    channel_r: float
    tip_vent_r: float
    ring_in: float  # lattice collar radii and height (from the lattice)
    ring_out: float
    ring_h: float
    seat_in: float  # seat groove radii (collar +- clearance)
    seat_out: float
    floor_seat_depth: float
    roof_seat_depth: float
    neck_r: float
    neck_len: float
    cup_r: float
    vent_r: float
    vent_radius_at: float  # radial position of the vent axes
    vent_angles_deg: tuple[float, ...]
    key_r: float
    key_h: float
    key_y: float
    key_z: tuple[float, ...]
    notch_z: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class MoldParts:
    """The built mold: the printed parts, the pin envelope, the placed lattice and the casting.

    Volumes in mm^3, masses in g, lengths in mm.
    """

    actuator: Actuator
    tolerance_mm: float
    layout: MoldLayout
    parts: dict[str, M]  # printed parts by name (PRINTED)
    pin_envelope: M  # the pin without its air channel: what silicone meets
    lattice: M  # the lattice as seated in the mold
    casting: M  # silicone: body, seat/socket gaps and sprues to the fill level
    lattice_volume_mm3: float
    body_volume_mm3: float  # silicone of the robot itself (z in 0..L)
    sprue_volume_mm3: float  # silicone in the spout and vents, cut off after curing
    silicone_volume_mm3: float  # everything the pour fills
    silicone: str
    density_g_per_cm3: float
    pour_margin: float
    mix_mass_g: float  # to mix, margin included
    part_a_g: float
    part_b_g: float
    clearances_mm: dict[str, float]
    cover_mm: dict[str, float]  # nominal silicone cover over the lattice
    concentricity_mm: dict[str, float]
    rules: MoldRules = field(default=MOLD, repr=False)

    def metadata(self) -> dict[str, str]:
        a = self.actuator
        meta = {f"dasper:{k}": f"{getattr(a, k):.6g}" for k in (
            "Ris_mm", "tis_mm", "alpha_deg", "L_mm", "ri_mm", "ro_mm", "d1_mm", "d2_mm",
            "cap_mm")}
        meta["dasper:tolerance_mm"] = f"{self.tolerance_mm:.6g}"
        meta["dasper:mold_resin"] = self.rules.resin
        meta["dasper:silicone_volume_mm3"] = f"{self.silicone_volume_mm3:.1f}"
        meta["dasper:mix_part_a_g"] = f"{self.part_a_g:.2f}"
        meta["dasper:mix_part_b_g"] = f"{self.part_b_g:.2f}"
        return meta


# ---------------------------------------------------------------------------------------------
# Primitives: straddled polygons (cad.tessellation) so every circle is within the tolerance


def sides_for(radius_mm: float, tolerance_mm: float) -> int:
    """Sides of a circle within `tolerance_mm`, rounded up to a multiple of 4 so the split
    plane x = 0 and the plane y = 0 run through vertices."""
    n = circle_sides(radius_mm, tolerance_mm)
    return 4 * math.ceil(n / 4)


def cylinder(r: float, z0: float, z1: float, sides: int, r_top: float | None = None) -> M:
    """A z-axis cylinder (or frustum) from z0 to z1 whose polygons straddle the exact radius."""
    k = straddle_scale(sides)
    rt = r if r_top is None else r_top
    return kernel.cylinder(z1 - z0, k * r, k * rt, sides).translate((0, 0, z0))


def annulus(r_in: float, r_out: float, z0: float, z1: float, sides: int) -> M:
    k = straddle_scale(sides)
    cs = kernel.rectangle(k * (r_out - r_in), z1 - z0).translate((k * r_in, z0))
    return kernel.revolve(cs, sides)


def box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> M:
    return kernel.cube((x1 - x0, y1 - y0, z1 - z0)).translate((x0, y0, z0))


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


# ---------------------------------------------------------------------------------------------
# Layout and validation


def _collar(lattice_mesh) -> tuple[float, float, float]:
    """Inner and outer radius and height of the lattice's end collars (mm)."""
    rings = getattr(lattice_mesh, "rings", ())
    if rings:
        r = rings[0]
        return r.inner_radius_mm, r.outer_radius_mm, r.height_mm
    raise ValueError("lattice must have end rings: the mold seats the lattice by its collars")


def mold_layout(actuator: Actuator, collar: tuple[float, float, float],
                rules: MoldRules = MOLD) -> MoldLayout:
    """Dimension the mold; refuse geometry it cannot cast (ValueError naming the parameter)."""
    a = actuator
    cover = MIN_SILICONE_COVER_MM.value
    ring_in, ring_out, ring_h = collar
    if a.cap_mm < rules.min_cap_mm.value:
        raise ValueError(
            f"cap_mm must be >= {rules.min_cap_mm.value:g} mm, the thinnest distal cap "
            f"(MOLD.min_cap_mm {rules.min_cap_mm.source}) (got {a.cap_mm:g})"
        )
    if a.cap_mm >= a.L_mm - rules.min_cap_mm.value:
        raise ValueError(
            f"cap_mm must leave an air cavity: cap_mm < L_mm - {rules.min_cap_mm.value:g} "
            f"(got {a.cap_mm:g} with L_mm {a.L_mm:g})"
        )
    if ring_in < a.ri_mm + cover:
        raise ValueError(
            f"ri_mm {a.ri_mm:g}: the lattice reaches in to radius {ring_in:.3g} mm (Ris_mm "
            f"{a.Ris_mm:g}, d {max(a.d1_mm, a.d2_mm):g}); the tube needs ri_mm + cover "
            f"{cover:g} mm <= {ring_in:.3g} (MIN_SILICONE_COVER_MM)"
        )
    if ring_out > a.ro_mm - cover:
        raise ValueError(
            f"ro_mm {a.ro_mm:g}: the lattice reaches out to radius {ring_out:.3g} mm (Ris_mm "
            f"{a.Ris_mm:g}, d {max(a.d1_mm, a.d2_mm):g}); the wall needs ro_mm - cover "
            f"{cover:g} mm >= {ring_out:.3g} (MIN_SILICONE_COVER_MM)"
        )
    channel_r = 0.5 * rules.pin_channel_d_mm.value
    if a.ri_mm < channel_r + rules.min_pin_wall_mm.value:
        raise ValueError(
            f"ri_mm must be >= {channel_r + rules.min_pin_wall_mm.value:g} mm for a center pin "
            f"with its {rules.pin_channel_d_mm.value:g} mm air channel (got {a.ri_mm:g})"
        )
    c_seat = rules.seat_clearance_mm.value
    c_pin = rules.pin_clearance_mm.value
    seat_in, seat_out = ring_in - c_seat, ring_out + c_seat
    web = seat_in - (a.ri_mm + c_pin)
    if web < rules.min_seat_web_mm.value:
        raise ValueError(
            f"ri_mm {a.ri_mm:g}: the seat groove of the lattice collar (from radius "
            f"{seat_in:.3g} mm) leaves a {web:.3g} mm web to the pin socket, below "
            f"MOLD.min_seat_web_mm {rules.min_seat_web_mm.value:g} mm"
        )
    neck_r = 0.5 * rules.spout_neck_d_mm.value
    cup_r = 0.5 * rules.spout_cup_d_mm.value
    vent_r = 0.5 * rules.vent_d_mm.value
    vent_at = a.ro_mm - vent_r - rules.vent_inset_mm.value
    if neck_r > seat_in - 0.5 or neck_r > a.ri_mm:
        raise ValueError(
            f"ri_mm {a.ri_mm:g}: the {rules.spout_neck_d_mm.value:g} mm spout neck does not "
            f"fit over the cavity inside the lattice collar"
        )
    if cup_r + 1.0 > vent_at - vent_r:
        cup_r = max(neck_r, vent_at - vent_r - 1.0)
    key_r = rules.key_radius_mm.value
    wall = rules.wall_mm.value
    if 2 * key_r + 2.0 > wall:
        raise ValueError("MOLD.wall_mm must hold a key with 1 mm each side")
    half_width = a.ro_mm + wall
    depth = rules.pin_socket_depth_mm.value
    z_bottom = -(depth + rules.floor_mm.value)
    z_top = a.L_mm + rules.top_mm.value
    if ring_h / 2 + c_seat >= rules.spout_neck_len_mm.value + 0.5 * rules.top_mm.value:
        raise ValueError("MOLD.top_mm is too thin for the roof seat of the lattice collar")
    notch = rules.pry_notch_mm.value
    key_z = (z_bottom + key_r + 3.0, 0.5 * a.L_mm, z_top - key_r - 2.0)
    notch_z = (0.25 * a.L_mm, 0.75 * a.L_mm)
    for zn in notch_z:
        for zk in key_z:
            if abs(zn - zk) < 3.0 + key_r + notch:
                raise ValueError(f"L_mm {a.L_mm:g} is too short to place keys and pry notches")
    return MoldLayout(
        ri=a.ri_mm, ro=a.ro_mm, L=a.L_mm, cap=a.cap_mm, half_width=half_width,
        z_bottom=z_bottom, z_top=z_top, pin_top=a.L_mm - a.cap_mm,
        socket_r=a.ri_mm + c_pin, socket_depth=depth, channel_r=channel_r,
        tip_vent_r=0.5 * rules.pin_tip_vent_d_mm.value,
        ring_in=ring_in, ring_out=ring_out, ring_h=ring_h, seat_in=seat_in, seat_out=seat_out,
        floor_seat_depth=0.5 * ring_h, roof_seat_depth=0.5 * ring_h + c_seat,
        neck_r=neck_r, neck_len=rules.spout_neck_len_mm.value, cup_r=cup_r,
        vent_r=vent_r, vent_radius_at=vent_at,
        vent_angles_deg=tuple(360.0 * i / rules.vent_count for i in range(rules.vent_count)),
        key_r=key_r, key_h=rules.key_height_mm.value, key_y=a.ro_mm + 0.5 * wall,
        key_z=key_z, notch_z=notch_z,
    )


# ---------------------------------------------------------------------------------------------
# Geometry


def _cavity(lay: MoldLayout, tol: float, ring_sides: int) -> M:
    """Everything inside the mold the silicone, the pin and the lattice occupy."""
    e = 0.5  # overlap so unioned volumes share no face
    s_ro = sides_for(lay.ro, tol)
    s_pin = sides_for(lay.socket_r, tol)
    s_cup = sides_for(lay.cup_r, tol)
    s_vent = sides_for(lay.vent_r, tol)
    parts = [
        cylinder(lay.ro, 0.0, lay.L, s_ro),
        annulus(lay.seat_in, lay.seat_out, -lay.floor_seat_depth, e, ring_sides),
        annulus(lay.seat_in, lay.seat_out, lay.L - e, lay.L + lay.roof_seat_depth, ring_sides),
        cylinder(lay.socket_r, -lay.socket_depth, e, s_pin),
    ]
    parts += _sprues(lay, s_cup, s_vent, e)
    return kernel.union(parts)


def _sprues(lay: MoldLayout, s_cup: int, s_vent: int, e: float) -> list[M]:
    z_neck = lay.L + lay.neck_len
    over = 1.0  # run the openings through the top face
    slope = (lay.cup_r - lay.neck_r) / (lay.z_top - z_neck)
    out = [
        cylinder(lay.neck_r, lay.L - e, z_neck + 1e-3, s_cup),
        cylinder(lay.neck_r, z_neck, lay.z_top + over, s_cup,
                 r_top=lay.cup_r + slope * over),
    ]
    for ang in lay.vent_angles_deg:
        c = math.radians(ang)
        out.append(cylinder(lay.vent_r, lay.L - e, lay.z_top + over, s_vent).translate(
            (lay.vent_radius_at * math.cos(c), lay.vent_radius_at * math.sin(c), 0.0)))
    return out


def _key(lay: MoldLayout, grow: float, tol: float) -> list[M]:
    """Conical keys standing on the split plane into x < 0 (grown by `grow` for sockets)."""
    r0 = lay.key_r + grow
    h = lay.key_h + grow
    r1 = lay.key_r - lay.key_h * math.tan(math.radians(MOLD.draft_deg.value)) + grow
    n = sides_for(lay.key_r + MOLD.key_clearance_mm.value, tol)  # same facets: uniform gap
    # base sits half a millimetre inside half 1 so the union shares no face
    base = kernel.cylinder(h + 0.5, straddle_scale(n) * (r0 + 0.5 * (r0 - r1) / h),
                           straddle_scale(n) * r1, n).translate((0, 0, -0.5))
    cone = base.rotate((0.0, -90.0, 0.0))  # axis +z -> -x
    return [cone.translate((0.0, sy * lay.key_y, z)) for sy in (-1.0, 1.0) for z in lay.key_z]


def _notches(lay: MoldLayout) -> M:
    n = MOLD.pry_notch_mm.value
    w = lay.half_width
    parts = []
    for z in lay.notch_z:
        for sy in (-1.0, 1.0):
            y0, y1 = (w - n, w + 1.0) if sy > 0 else (-w - 1.0, -w + n)
            parts.append(box(-0.5 * n, 0.5 * n, y0, y1, z - 3.0, z + 3.0))
    return kernel.union(parts)


def _pin(lay: MoldLayout, tol: float) -> tuple[M, M]:
    """The center pin and its envelope (the pin without the air channel)."""
    n = sides_for(lay.socket_r, tol)  # same sides as the socket: the gap is uniform
    env = cylinder(lay.ri, -lay.socket_depth, lay.pin_top, n)
    nc = sides_for(lay.channel_r, tol)
    tip = lay.pin_top - MOLD.pin_tip_mm.value
    channel = kernel.union([
        cylinder(lay.channel_r, -lay.socket_depth - 1.0, tip + 1e-3, nc),
        cylinder(lay.tip_vent_r, tip, lay.pin_top + 1.0, sides_for(lay.tip_vent_r, tol)),
    ])
    return env - channel, env


def build_mold(actuator: Actuator, tolerance_mm: float = DEFAULT_TOLERANCE_MM,
               lattice=None, silicone: str = DEFAULT_SILICONE) -> MoldParts:
    """Build the two mold halves, the center pin, the seated lattice and the casting.

    Parameters
    ----------
    actuator : Actuator
        The robot to cast (mm, deg).
    tolerance_mm : float, mm
        Chordal tolerance of every curved surface (straddled polygons).
    lattice : cad.lattice.LatticeMesh, optional
        The lattice already built for this actuator (built here if not given).
    silicone : str
        Key of model.constants.SILICONES: density and mix ratio of the pour.

    Raises
    ------
    ValueError
        Geometry the mold cannot cast: cap too thin, a lattice that does not fit between the
        tube and the wall, a tube too thin for its pin (the message names the parameter).
    """
    tol = float(tolerance_mm)
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tolerance_mm must be > 0 (got {tolerance_mm!r})")
    if silicone not in SILICONES:
        raise ValueError(f"silicone must be one of {sorted(SILICONES)} (got {silicone!r})")
    if lattice is None:
        from cad.lattice import build_lattice  # the mold seats what the lattice module builds

        lattice = build_lattice(actuator.lattice, tol, end_rings=True, actuator=actuator)
    lay = mold_layout(actuator, _collar(lattice))
    ring_sides = int(getattr(lattice, "ring_sides", 0)) or sides_for(lay.seat_out, tol)

    cavity = _cavity(lay, tol, ring_sides)
    w = lay.half_width
    block = box(-w, w, -w, w, lay.z_bottom, lay.z_top)
    shell = block - cavity
    half1, half2 = shell.split_by_plane((1.0, 0.0, 0.0), 0.0)
    notches = _notches(lay)
    half1 = kernel.union([half1, *_key(lay, 0.0, tol)]) - notches
    half2 = half2 - kernel.union(_key(lay, MOLD.key_clearance_mm.value, tol)) - notches
    pin, pin_env = _pin(lay, tol)
    lat = lattice.manifold
    casting = (cavity ^ block) - pin_env - lat
    for name, part in (("mold_half_1", half1), ("mold_half_2", half2), ("center_pin", pin),
                       ("casting", casting)):
        if not kernel.is_valid(part):
            raise RuntimeError(f"{name} boolean failed: {kernel.status_text(part)}")

    body = casting ^ box(-w, w, -w, w, 0.0, lay.L)
    v_cast = casting.volume()
    v_body = body.volume()
    mat = SILICONES[silicone]
    rho = mat.density_kg_per_m3 / 1000.0  # g/cm^3
    margin = MOLD.pour_margin.value
    mix = v_cast / 1000.0 * rho * (1.0 + margin)
    ra, rb = mat.mix_ratio_by_mass
    clear = {
        "pin_in_socket": MOLD.pin_clearance_mm.value,
        "collar_in_seat_radial": MOLD.seat_clearance_mm.value,
        "collar_in_roof_seat_axial": MOLD.seat_clearance_mm.value,
        "key_in_socket": MOLD.key_clearance_mm.value,
    }
    cover = {
        "inner": lay.ring_in - lay.ri,  # lattice to air cavity (the collar reaches furthest)
        "outer": lay.ro - lay.ring_out,  # lattice to the outer surface
    }
    return MoldParts(
        actuator=actuator, tolerance_mm=tol, layout=lay,
        parts={"mold_half_1": half1, "mold_half_2": half2, "center_pin": pin},
        pin_envelope=pin_env, lattice=lat, casting=casting,
        lattice_volume_mm3=lat.volume(), body_volume_mm3=v_body,
        sprue_volume_mm3=(casting ^ box(-w, w, -w, w, lay.L, lay.z_top + 1)).volume(),
        silicone_volume_mm3=v_cast, silicone=silicone, density_g_per_cm3=rho,
        pour_margin=margin, mix_mass_g=mix, part_a_g=mix * ra / (ra + rb),
        part_b_g=mix * rb / (ra + rb), clearances_mm=clear, cover_mm=cover,
        concentricity_mm=concentricity_mm(lay),
    )


def concentricity_mm(lay: MoldLayout, rules: MoldRules = MOLD) -> dict[str, float]:
    """Worst-case radial offsets (mm) the fits and the printer allow.

    The pin and the cavity are both formed by the two halves, so a shift of one half against
    the other (key clearance) moves both centres by half of it and leaves them concentric;
    it shows as a step of the key clearance on the parting line. What moves the pin off the
    cavity axis is its fit: the radial clearance c at the floor and its tilt in the socket of
    depth b, 2 c / b, over the free length H above the floor:

    .. math:: e_{tip} = c + 2 c H / b + e_{print}

    with e_print the printer's feature accuracy. The lattice collars sit in seats of the same
    halves with clearance c_s: e_lattice = c_s + e_print at both ends.
    """
    c = rules.pin_clearance_mm.value
    b = lay.socket_depth
    H = lay.pin_top
    acc = rules.print_accuracy_mm.value
    return {
        "pin_at_floor": c + acc,
        "pin_at_tip": c + 2.0 * c * H / b + acc,
        "lattice": rules.seat_clearance_mm.value + acc,
        "parting_step": rules.key_clearance_mm.value + acc,
    }


# ---------------------------------------------------------------------------------------------
# Analytic volume, for checking the booleans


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


def stl_round_trip(m: M) -> TriangleMesh:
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


def fits_build_volume(extent_mm, printer=FORM3) -> bool:
    """Whether a box of these extents fits the build volume in some axis-aligned orientation."""
    return build_volume_check("", extent_mm, printer).status is not FAIL


def key_gaps(parts: MoldParts) -> M:
    """The sockets of the registration keys in half 2 (keys with their clearance)."""
    return kernel.union(_key(parts.layout, MOLD.key_clearance_mm.value, parts.tolerance_mm))


class MoldContext:
    """A built mold and what several checks share (the assembled void, the wall, sections)."""

    def __init__(self, parts: MoldParts) -> None:
        self.parts = parts
        self.lay = parts.layout
        self.tol = parts.tolerance_mm
        self.cover_min = MIN_SILICONE_COVER_MM.value

    def gap_search_mm(self, nominal_mm: float) -> float:
        """How far a min_gap search must reach to find a gap of nominal size: twice it, plus
        the straddled facets of both surfaces (2 x tolerance each). A search of 10 mm found
        the same gaps at ~5x the cost (issue 12); a gap beyond the bound reads as the bound."""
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


@mold_check
def printed_parts(c: MoldContext) -> list[CheckResult]:
    """Each printed part: watertight and one body as its STL reads back, within the printer."""
    out = []
    for name, part in c.parts.parts.items():
        mesh = stl_round_trip(part)
        ok = bool(mesh.is_watertight and mesh.is_volume)
        out.append(CheckResult(
            f"{name}: watertight volume after STL round trip", _ok(ok), float(ok), 1.0, "-",
            "[guide] a printable solid is closed and outward-wound (checked on the file, "
            "as a printer reads it, not on the in-memory manifold)",
            "is_watertight and is_volume (trimesh's definitions, cad.mesh) on the re-read "
            "STL (1 = yes)", comparison=EQ))
        out.append(CheckResult(
            f"{name}: one body", _ok(mesh.body_count == 1), mesh.body_count, 1, "bodies",
            "[choice] each printed part is one piece",
            "connected components of the re-read STL", comparison=EQ))
        ext = np.ptp(np.asarray(part.bounding_box()).reshape(2, 3), axis=0)
        out.append(build_volume_check(f"{name}: fits the {FORM3.name} build volume", ext))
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
    src = f"model.constants.MIN_SILICONE_COVER_MM {MIN_SILICONE_COVER_MM.source}"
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
    polygons of the same sides and phase, straddling radii r and r + c (cad.tessellation), so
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
            "mm", f"model.constants.MOLD.seat_clearance_mm {MOLD.seat_clearance_mm.source}",
            f"stated clearance {c_seat:g} mm within {b_seat:.2g} mm (c x tolerance / r: "
            "collar and seat polygons share sides and phase)", "radial", WITHIN, b_seat))
    c_pin = p.clearances_mm["pin_in_socket"]
    b_pin = _fit_bound_mm(c_pin, tol, lay.ri)
    gap = pin_socket_gap_mm(p)
    out.append(CheckResult(
        "pin to socket gap", _ok(abs(gap - c_pin) <= b_pin), gap, c_pin, "mm",
        f"model.constants.MOLD.pin_clearance_mm {MOLD.pin_clearance_mm.source}",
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
    # void then holds a key's 2 mm3 clearance gap (issue 11). Take the sockets out of it;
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
        f"model.constants.FORM3.supported_wall_mm {wall.source}",
        "min gap from the silicone to a key socket: the wall between them must print",
        comparison=GE)]


@mold_check
def worst_case_cover(c: MoldContext) -> list[CheckResult]:
    p, cmin = c.parts, c.cover_min
    e = p.concentricity_mm
    worst_in = p.cover_mm["inner"] - e["pin_at_tip"] - e["lattice"]
    worst_out = p.cover_mm["outer"] - e["lattice"] - e["parting_step"]
    src = f"model.constants.MIN_SILICONE_COVER_MM {MIN_SILICONE_COVER_MM.source}"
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


def check_mold(parts: MoldParts) -> list[CheckResult]:
    """Every check of docs/molds.md on the built geometry (MOLD_CHECKS, in order).

    Watertight single bodies (after an STL round trip) within the Form 3 volume; no two parts
    of the assembly overlapping; the cavity's radii and lengths measured on sections; the
    lattice's cover, the seat and pin gaps; the silicone volume against its closed form; and
    the worst-case eccentricities against the silicone cover.
    """
    ctx = MoldContext(parts)
    return [r for check in MOLD_CHECKS.values() for r in check(ctx)]


# ---------------------------------------------------------------------------------------------
# The build plate


#: print orientation of each printed part, as a rotation of its assembly coordinates: the
#: halves lie on their outer face with the split face up (the sealing face and the cavity print
#: without support marks); the pin stands on its base (round in the XY plane, where the Form 3
#: is most accurate)
PRINT_ROTATION = {
    "mold_half_1": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),  # -x -> +z
    "mold_half_2": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),  # +x -> +z
    "center_pin": np.eye(3),
}
PRINT_ORIENTATION = {
    "mold_half_1": "on its outer face, split face up; flat on the platform, no supports",
    "mold_half_2": "on its outer face, split face up; flat on the platform, no supports",
    "center_pin": "standing on its base (foot down); flat on the platform, no supports",
}


def print_part(name: str, part: M, resin: str = MOLD.resin) -> PrintPart:
    """A printed part of the mold with its print orientation, for the plate and the picture."""
    verts, faces = kernel.arrays(part)
    return PrintPart(name, verts, faces, resin, PRINT_ROTATION[name], PRINT_ORIENTATION[name])


def print_parts(parts: MoldParts) -> list[PrintPart]:
    return [print_part(n, parts.parts[n], parts.rules.resin) for n in PRINTED]


def plate_layout(parts: MoldParts, gap_mm: float = 5.0, printer=FORM3) -> Plate:
    """The printed parts side by side on one build plate (cad.exchange.pack_plate)."""
    return pack_plate(print_parts(parts), gap_mm, printer)


# ---------------------------------------------------------------------------------------------
# Files


def summary(parts: MoldParts, checks: list[CheckResult] | None = None) -> dict:
    """What a user needs beside the files: volumes, masses, fits, concentricity, checks."""
    out = {
        "actuator": {k: getattr(parts.actuator, k) for k in (
            "Ris_mm", "tis_mm", "alpha_deg", "L_mm", "ri_mm", "ro_mm", "d1_mm", "d2_mm",
            "cap_mm")},
        "tolerance_mm": parts.tolerance_mm,
        "mold_resin": parts.rules.resin,
        "silicone": parts.silicone,
        "silicone_volume_mm3": parts.silicone_volume_mm3,
        "body_volume_mm3": parts.body_volume_mm3,
        "sprue_volume_mm3": parts.sprue_volume_mm3,
        "lattice_volume_mm3": parts.lattice_volume_mm3,
        "density_g_per_cm3": parts.density_g_per_cm3,
        "pour_margin": parts.pour_margin,
        "mix_mass_g": parts.mix_mass_g,
        "part_a_g": parts.part_a_g,
        "part_b_g": parts.part_b_g,
        "clearances_mm": parts.clearances_mm,
        "cover_mm": parts.cover_mm,
        "concentricity_mm": parts.concentricity_mm,
        "metal_rod_mm": 2.0 * parts.actuator.ri_mm,
        # chosen design (docs/molds.md): the collars' outer halves, seated in the mold, stand
        # proud of the cast body's end faces by this much
        "collar_proud_of_end_faces_mm": 0.5 * parts.layout.ring_h,
    }
    if checks is not None:
        out["checks"] = [c.to_dict() for c in checks]
    return out


def write_mold(parts: MoldParts, out_dir, checks: list[CheckResult] | None = None,
               plate: bool = True, section: bool = True) -> dict:
    """Write each printed part as STL, the build plate of the mold resin as 3MF (if `plate`
    and the parts fit), the section PNG (if `section`; else mold.json still names it and the
    caller draws it: `dasper design` does so in parallel) and mold.json into `out_dir`.

    A new `out_dir` appears whole (written in a temporary folder, then renamed); in an existing
    one each file is replaced atomically and other files are left alone.
    Returns a dict: paths by name, `plate_fits` and `plate_message`.

    Raises
    ------
    ValueError
        `out_dir` exists and is not a folder.
    OSError
        The folder cannot be written; the message names the path.
    """
    import json
    from pathlib import Path

    from molds.render import section_png

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output must be a directory (got {str(out)!r})")
    laid = plate_layout(parts)
    meta = parts.metadata()
    data: dict[str, bytes] = {}
    files: dict[str, str] = {}
    for name in PRINTED:
        verts, faces = kernel.arrays(parts.parts[name])
        desc = f"{name} mm " + " ".join(f"{k.split(':')[-1]}={v}" for k, v in meta.items())
        files[name] = f"{name}.stl"
        data[files[name]] = stl_bytes(verts, faces, desc)
    if plate and laid.fits:
        files["plate"] = plate_file_name(parts.rules.resin)
        data[files["plate"]] = threemf_bytes(
            laid, f"DAS-PER casting mold ({parts.rules.resin})",
            {"Description": "print as placed: " + "; ".join(
                f"{n}: {PRINT_ORIENTATION[n]}" for n in PRINTED), **meta})
    files["section"] = "mold_section.png"
    if section:
        data[files["section"]] = section_png(parts)
    info = summary(parts, checks)
    info["plate_fits"] = laid.fits
    info["plate_message"] = laid.message
    info["files"] = files
    files["summary"] = "mold.json"
    data["mold.json"] = (json.dumps(info, indent=2, default=float) + "\n").encode()
    if out.exists():
        empty = not any(out.iterdir())
        # never overwrite what dasper did not write: a file of the same name is replaced only
        # if the folder's manifest lists it unedited
        foreign = set(foreign_entries(out))
        clash = [f for f in data if f in foreign or f"{f} (edited)" in foreign]
        if clash:
            raise OutputExistsError(
                f"output folder {out} holds {', '.join(clash[:5])}, which dasper did not write "
                "(or which was edited since); nothing was written: choose another folder")
        for fname, blob in data.items():
            write_file_atomic(out / fname, blob)
        # keep a manifest true to what dasper wrote (what a later --force may replace): a
        # folder that was empty gets one, a folder dasper wrote has its own brought up to date
        if empty:
            write_manifest(out)
        else:
            add_to_manifest(out, list(data))
    else:
        with staged_folder(out) as work:
            for fname, blob in data.items():
                (work / fname).write_bytes(blob)
    return {"paths": {k: str(out / v) for k, v in files.items()}, "plate_fits": laid.fits,
            "plate_message": laid.message}
