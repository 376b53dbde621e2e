"""The single-pour casting mold of the DAS-PER: two rigid SLA halves split on the plane x = 0, a
center pin that forms the air cavity, seats for the lattice's end collars, a spout and vents.

Coordinates are the robot's (z = axis, z = 0 proximal); the mold is cast standing on its
proximal end. Design decisions and the casting steps: docs/molds.md.

This module builds the parts: `build_mold` turns the layout (dasper.molds.layout) into
`MoldParts`; dasper.molds.measure, dasper.molds.checks, dasper.molds.plates and dasper.molds.files
measure, check, lay out
and write them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from dasper.cad import kernel
from dasper.cad.tessellation import straddle_scale
from dasper.model.constants import (
    DEFAULT_SILICONE,
    DEFAULT_TOLERANCE_MM,
    MOLD,
    SILICONES,
    MoldRules,
)
from dasper.model.geometry import Actuator
from dasper.molds.layout import MoldLayout, concentricity_mm, mold_layout
from dasper.molds.primitives import M, annulus, box, cylinder, sides_for

#: names of the printed parts, in the order they are written and laid on the plate
PRINTED = ("mold_half_1", "mold_half_2", "center_pin")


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


def _collar(lattice_mesh) -> tuple[float, float, float]:
    """Inner and outer radius and height of the lattice's end collars (mm)."""
    rings = getattr(lattice_mesh, "rings", ())
    if rings:
        r = rings[0]
        return r.inner_radius_mm, r.outer_radius_mm, r.height_mm
    raise ValueError("lattice must have end rings: the mold seats the lattice by its collars")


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
    lattice : dasper.cad.lattice.LatticeMesh, optional
        The lattice already built for this actuator (built here if not given).
    silicone : str
        Key of dasper.model.constants.SILICONES: density and mix ratio of the pour.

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
        from dasper.cad.lattice import (
            build_lattice,  # the mold seats what the lattice module builds
        )

        lattice = build_lattice(actuator.lattice, tol, end_rings=True, actuator=actuator)
    collar = _collar(lattice)
    seat_out = collar[1] + MOLD.seat_clearance_mm.value
    ring_sides = int(getattr(lattice, "ring_sides", 0)) or sides_for(seat_out, tol)
    vent_sides = sides_for(0.5 * MOLD.vent_d_mm.value, tol)
    # the vents and the roof seat groove are both polygons: keep their crossing obtuse on the
    # polygons, not only on the circles (molds.layout.vent_axis_mm)
    lay = mold_layout(actuator, collar,
                      facet_turn_rad=math.pi / ring_sides + math.pi / vent_sides)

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


def key_gaps(parts: MoldParts) -> M:
    """The sockets of the registration keys in half 2 (keys with their clearance)."""
    return kernel.union(_key(parts.layout, MOLD.key_clearance_mm.value, parts.tolerance_mm))
