"""The mold's dimensions: `mold_layout` derives a `MoldLayout` from the actuator and the
lattice's end collars and refuses geometry the mold cannot cast; `concentricity_mm` gives
the worst-case offsets its fits allow (mm; z in robot coordinates)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dasper.model.constants import FORM3, MIN_SILICONE_COVER_MM, MOLD, MoldRules
from dasper.model.geometry import Actuator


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


def vent_axis_mm(rim_mm: float, vent_r: float, seat_in: float, seat_out: float,
                 facet_turn_rad: float = 0.0) -> float:
    """Radius of the vent axes: at the rim (`rim_mm`) unless the vent would leave a knife edge
    of mold against the roof seat groove, which it crosses on most designs.

    A vent of radius r on an axis at radius D crossing the groove's outer wall (radius R)
    leaves between the two walls a wedge of mold of angle phi with
    cos(phi) = (D^2 - R^2 - r^2) / (2 R r). Below 90 deg the wedge's edge is thinner than any
    wall that prints (d_max 1.808 mm: D 9.0, R 8.92 mm, phi 87.5 deg, ~81 deg on the polygons;
    the wall-thickness rays read 0.07 mm there). So the vent either clears the outer wall by
    FORM3.supported_wall_mm or moves in until phi >= 90 deg plus `facet_turn_rad`, how far
    the two polygon walls may turn off their circles (pi / sides each). The vent must then
    clear the inner wall (seat_in) by the supported wall too, or cross it: mold inside that
    wall meets the vent at an obtuse angle once D^2 >= R_in^2 + r^2 + 2 R_in r sin(turn).
    """
    wall = FORM3.supported_wall_mm.value
    s = math.sin(facet_turn_rad)
    d_out = math.sqrt(seat_out**2 + vent_r**2 - 2.0 * seat_out * vent_r * s)
    d_in = math.sqrt(seat_in**2 + vent_r**2 + 2.0 * seat_in * vent_r * s)
    d = rim_mm
    if d - vent_r < seat_out + wall:
        d = min(d, d_out)
    if seat_in < d - vent_r < seat_in + wall:
        # too close to the inner wall to leave it a wall: cross it, midway in the range
        # where both crossings are obtuse
        d = 0.5 * (d_in + min(d_out, seat_in + vent_r))
    if d - vent_r <= seat_in and not d_in <= d <= d_out:
        raise ValueError(
            f"the {2 * vent_r:g} mm vents (MOLD.vent_d_mm) cannot cross the roof seat groove "
            f"(radius {seat_in:.3g}..{seat_out:.3g} mm) without a knife edge of mold; "
            "use a wider collar (larger d) or narrower vents")
    return d


def mold_layout(actuator: Actuator, collar: tuple[float, float, float],
                rules: MoldRules = MOLD, facet_turn_rad: float = 0.0) -> MoldLayout:
    """Dimension the mold; refuse geometry it cannot cast (ValueError naming the parameter).

    `facet_turn_rad`: how far the polygon walls of a vent and of the roof seat groove may turn
    off their circles together (pi / sides of each); the vents keep that margin from a knife
    edge (`vent_axis_mm`)."""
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
    vent_at = vent_axis_mm(a.ro_mm - vent_r - rules.vent_inset_mm.value, vent_r, seat_in,
                           seat_out, facet_turn_rad)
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
