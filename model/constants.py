"""Every number the pipeline rests on that is not a user input: printer limits, design-rule
limits, material data and the paper's default geometry, each with its source tag.

Source tags: [paper] the DAS-PER paper; [vendor] a manufacturer's published figure; [guide] a
design guide restating the vendor; [measured] measured here with the installed libraries;
[unverified] commonly quoted, source not at hand; [choice] a project decision, argued in docs/.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TypeVar

_T = TypeVar("_T")


@dataclass(frozen=True)
class Limit:
    """A number with its unit and where it comes from."""

    value: float
    unit: str
    source: str


@dataclass(frozen=True)
class PrinterLimits:
    """Formlabs Form 3 (SLA) and the Formlabs design rules."""

    name: str = "Formlabs Form 3"
    build_x_mm: Limit = Limit(145.0, "mm", "[guide] Form 3 build volume 145 x 145 x 185 mm")
    build_y_mm: Limit = Limit(145.0, "mm", "[guide] Form 3 build volume 145 x 145 x 185 mm")
    build_z_mm: Limit = Limit(185.0, "mm", "[guide] Form 3 build volume 145 x 145 x 185 mm")
    xy_resolution_mm: Limit = Limit(0.025, "mm", "[guide] Form 3 XY resolution 25 um")
    laser_spot_mm: Limit = Limit(0.085, "mm", "[guide] Form 3 laser spot 85 um")
    supported_wall_mm: Limit = Limit(0.4, "mm", "[guide] Formlabs design guide: supported wall")
    unsupported_wall_mm: Limit = Limit(0.6, "mm", "[guide] Formlabs design guide: unsupported wall")
    overhang_min_angle_deg: Limit = Limit(
        19.0, "deg", "[guide] unsupported overhang >= 19 deg from level"
    )
    overhang_max_length_mm: Limit = Limit(1.0, "mm", "[guide] unsupported overhang < 1.0 mm long")
    min_hole_mm: Limit = Limit(0.5, "mm", "[guide] holes < 0.5 mm may close")
    mating_clearance_mm: Limit = Limit(
        0.5, "mm", "[guide] clearance between printed mating parts 0.5 mm"
    )
    max_bridge_mm: Limit = Limit(21.0, "mm", "[guide] horizontal bridge < 21 mm")


FORM3 = PrinterLimits()


@dataclass(frozen=True)
class StrandLimits:
    """Printable strand diameters for the quad-helix in a flexible resin.

    The lower bound is the smallest strand the paper printed (0.74 mm) rounded down to 0.6 mm,
    the Formlabs unsupported-wall rule; strands below ~1 mm need care in a soft resin [guide].
    The upper bound keeps a vertical slit between strands at the paper's actuator geometry
    (Ris 7.5 mm, alpha 15 deg: h = 3.16 mm, a 2.4 mm strand is 2.48 mm tall -> 0.67 mm slit,
    above the 0.5 mm closing-hole rule); the CAD checks the slit for the actual geometry.
    """

    min_diameter_mm: Limit = Limit(
        0.6, "mm", "[guide] unsupported wall >= 0.6 mm; [paper] printed 0.74 mm strands"
    )
    max_diameter_mm: Limit = Limit(
        2.4, "mm", "[choice] keeps a >= 0.5 mm slit between strands at Ris 7.5, alpha 15"
    )
    min_slit_mm: Limit = Limit(
        0.5, "mm", "[guide] holes < 0.5 mm may close (slit between strands of adjacent layers)"
    )
    merge_slit_mm: Limit = Limit(
        0.085, "mm", "[guide] a gap narrower than the Form 3's 85 um laser spot prints fused: "
        "strands of adjacent layers merge"
    )


STRANDS = StrandLimits()


@dataclass(frozen=True)
class Material:
    """An isotropic linear-elastic printed resin (the internal structure)."""

    name: str
    E_Pa: float
    poisson: float
    tensile_strength_Pa: float
    elongation_at_break: float  # engineering strain, 0.6 = 60 %
    shore: str
    E_source: str
    poisson_source: str
    density_kg_per_m3: float = 1100.0
    density_source: str = "[unverified] typical cured photopolymer"

    def __post_init__(self) -> None:
        if not self.E_Pa > 0:
            raise ValueError(f"material E_Pa must be > 0 (got {self.E_Pa})")
        if not 0.0 <= self.poisson < 0.5:
            raise ValueError(f"material poisson must be in [0, 0.5) (got {self.poisson})")

    @property
    def G_Pa(self) -> float:
        return self.E_Pa / (2.0 * (1.0 + self.poisson))


@dataclass(frozen=True)
class Silicone:
    """An incompressible neo-Hookean elastomer (the body), W = C1 (I1 - 3)."""

    name: str
    C1_Pa: float
    C1_source: str
    tensile_strength_Pa: float
    elongation_at_break: float  # engineering strain, 9.0 = 900 %
    density_kg_per_m3: float
    density_source: str
    mix_ratio_by_mass: tuple[float, float] = (1.0, 1.0)
    pot_life_min: float = 2.5
    cure_min: float = 5.0
    handling_source: str = "[unverified] Smooth-On Ecoflex 00-35 FAST data sheet, as quoted"

    def __post_init__(self) -> None:
        if not self.C1_Pa > 0:
            raise ValueError(f"silicone C1_Pa must be > 0 (got {self.C1_Pa})")


_FLEXIBLE_RESIN = Material(
    name="Formlabs Flexible Resin FLFLGR02",
    E_Pa=10.05e6,
    poisson=0.45,
    tensile_strength_Pa=7.68e6,
    elongation_at_break=0.60,
    shore="A-85",
    E_source="[paper] Table I, MTS Criterion 40 test by the paper's authors",
    poisson_source="[choice] flexible photopolymers are near 0.45; not given by the paper; "
    "docs/model.md shows the stiffness moves by under 2 % over 0.40..0.49",
)

RESINS: dict[str, Material] = {
    "flexible-resin": _FLEXIBLE_RESIN,
    # the same resin at its data-sheet modulus, uncalibrated: "flexible-resin" itself is
    # calibrated by default (the paper's coupons, dasper/calibration_use.py)
    "flexible-resin-datasheet": dataclasses.replace(
        _FLEXIBLE_RESIN, name="Formlabs Flexible Resin FLFLGR02 (data-sheet modulus)"),
    "flexible-80a": Material(
        name="Formlabs Flexible 80A",
        # Formlabs quotes no tensile modulus for 80A; a Shore 80A elastomer is near 8 MPa
        # (Gent's Shore A relation, E = 0.0981 (56 + 7.62336 S) / (0.137505 (254 - 2.54 S)) MPa
        # gives 8.6 MPa at S = 80).
        E_Pa=8.6e6,
        poisson=0.45,
        tensile_strength_Pa=8.9e6,
        elongation_at_break=1.20,
        shore="80A",
        E_source="[unverified] Gent's Shore-A-to-modulus relation at Shore 80A; strength and "
        "elongation [vendor, as quoted in a peer-reviewed table]",
        poisson_source="[choice] flexible photopolymers are near 0.45",
    ),
}

SILICONES: dict[str, Silicone] = {
    "ecoflex-00-35": Silicone(
        name="Smooth-On Ecoflex 00-35 FAST",
        C1_Pa=10.6e3,
        C1_source="[paper] uniaxial test, R^2 = 0.998",
        tensile_strength_Pa=1.38e6,
        elongation_at_break=9.0,
        density_kg_per_m3=1070.0,
        density_source="[unverified] specific gravity ~1.07 g/cm3",
    ),
}

DEFAULT_RESIN = "flexible-resin"
DEFAULT_SILICONE = "ecoflex-00-35"


def by_name(table: Mapping[str, _T], name: object, what: str) -> _T:
    """``table[name]``, or a ValueError that names `what`, the choices and the value given.

    The one lookup of a key in RESINS, SILICONES and the like, so every such error reads alike.
    """
    if not isinstance(name, str) or name not in table:
        raise ValueError(f"{what} must be one of {', '.join(sorted(table))} (got {name!r})")
    return table[name]


@dataclass(frozen=True)
class ActuatorDefaults:
    """The paper's actuator geometry (Sec. IV-A-2): the one set of defaults everywhere."""

    Ris_mm: float = 7.5
    tis_mm: float = 2.0
    alpha_deg: float = 15.0
    L_mm: float = 50.0
    ri_mm: float = 4.5
    ro_mm: float = 10.0
    d1_mm: float = 1.5  # DAS-PER A
    d2_mm: float = 2.0
    cap_mm: float = 3.0  # [choice] distal cap thickness; the paper does not state it
    source: str = field(default="[paper] Sec. IV-A-2, DAS-PER A and B", compare=False)


PAPER = ActuatorDefaults()

# Pressure range the model is stated for: the paper tested 0..80 kPa gauge; beyond 120 kPa the
# silicone strains in our designs pass the range the C1 fit was made on.
MAX_PRESSURE_KPA = Limit(120.0, "kPa", "[choice] 1.5 x the paper's 80 kPa test range")

#: the paper's test pressures, 0..80 kPa gauge in 10 kPa steps (Sec. IV-A-2): the one default
#: list of the actuation table and plot (model, spec, design, report)
PAPER_PRESSURES_KPA = tuple(float(p) for p in range(0, 81, 10))

# Below this axial stretch on the inner (compressed) side of the bend, the silicone and lattice
# would buckle rather than shorten uniformly: the constant-curvature model no longer holds.
MIN_SIDE_STRETCH = Limit(0.9, "-", "[choice] 10 % axial compression: wrinkling/buckling onset")

# Cover of silicone the mold must leave on each side of the lattice.
MIN_SILICONE_COVER_MM = Limit(0.5, "mm", "[choice] Ecoflex tears below ~0.5 mm films")

# Most layer gaps a lattice may have: the Form 3's 185 mm build height holds 88 gaps of the
# paper's h = 2.10 mm (R 5 mm, alpha 15 deg); 1000 leaves room for finer lattices and keeps the
# frame model's matrix small.
MAX_LAYERS = 1000

# Geometry tolerance for tessellation: default chordal tolerance tied to the printer.
DEFAULT_TOLERANCE_MM = FORM3.xy_resolution_mm.value


@dataclass(frozen=True)
class LatticeShape:
    """Shape choices of the printed quad-helix beyond (R, alpha, n, d1, d2), argued in
    docs/geometry.md. Lengths are relative to a strand radius r or the largest strand
    diameter d_max, so they scale with the design.
    """

    joint_bulge: Limit = Limit(
        0.15, "x r", "[choice] right-handed strands swell by 15 % at joints so crossing tubes "
        "of equal radius are never tangent (tangent surfaces break tools)"
    )
    joint_bulge_half_length: Limit = Limit(
        4.0, "x r", "[choice] arc length over which the joint bulge fades (cos^2 window)"
    )
    taper_half_length: Limit = Limit(
        1.0, "x d_max", "[choice] arc length each side of a boundary joint over which the "
        "strand tapers from d1 to d2 (smoothstep): inside the fused zone of the joint"
    )
    end_ring_width: Limit = Limit(
        1.4, "x d_max", "[choice] end collar radial width: wider than the strand and its "
        "bulge so no strand surface is tangent to the collar walls"
    )
    end_ring_height: Limit = Limit(
        1.4, "x d_max", "[choice] end collar height, centred on the end joint plane: flat base "
        "to stand on and seat in the mold"
    )
    strand_overrun: Limit = Limit(
        0.1, "x r", "[choice] strands run this far past the end joints, ending inside the "
        "collar, so no two strand end caps share a vertex"
    )


LATTICE_SHAPE = LatticeShape()


# ---- casting mold (molds/) ------------------------------------------------------------------
@dataclass(frozen=True)
class MoldRules:
    """The casting mold: walls, fits, spout and vents for two rigid SLA halves and a center pin,
    argued in docs/molds.md. Radial clearances are per side (gap between the mating surfaces).
    """

    resin: str = "Formlabs Grey Resin (Standard, rigid)"
    resin_source: str = (
        "[choice] any rigid Formlabs resin; its stiffness does not enter the model"
    )
    wall_mm: Limit = Limit(
        5.0, "mm", "[choice] radial wall outside the cavity: holds the keys (3 mm) with 1 mm "
        "each side and stays stiff under clamps; far above the 0.4 mm supported-wall rule [guide]"
    )
    floor_mm: Limit = Limit(3.0, "mm", "[choice] solid under the pin socket")
    print_accuracy_mm: Limit = Limit(
        0.1, "mm", "[unverified] typical Form 3 deviation of a small printed feature from CAD "
        "(users report ~0.1 mm / ~1 %); enters the stated concentricity"
    )
    pin_clearance_mm: Limit = Limit(
        0.05, "mm", "[choice] radial gap of the pin in its socket: a sliding location fit, "
        "2 x the 25 um XY resolution; far below the 0.5 mm guide figure, which is for parts "
        "printed already assembled"
    )
    pin_socket_depth_mm: Limit = Limit(
        15.0, "mm", "[choice] engagement of the pin in the floor: tilt = 2 x clearance / depth"
    )
    pin_channel_d_mm: Limit = Limit(
        2.0, "mm", "[choice] air channel along the pin: breaks suction when the pin is pulled; "
        "wide enough to drain uncured resin"
    )
    pin_tip_vent_d_mm: Limit = Limit(
        1.0, "mm", "[choice] hole through the pin tip: Bond number rho g r^2 / sigma ~ 0.13 "
        "(Ecoflex ~1.07 g/cm3, sigma ~0.02 N/m [unverified]) keeps silicone out of the "
        "closed channel; above the 0.5 mm closing-hole rule [guide]"
    )
    pin_tip_mm: Limit = Limit(1.0, "mm", "[choice] solid pin tip the vent hole runs through")
    min_pin_wall_mm: Limit = Limit(
        1.0, "mm", "[choice] pin wall around its air channel: above the 0.6 mm unsupported-wall "
        "rule [guide] with margin for pulling"
    )
    seat_clearance_mm: Limit = Limit(
        0.15, "mm", "[choice] radial and axial gap of the lattice's end collars in their seat "
        "grooves: locates the lattice within 0.15 mm yet lets a flexible print drop in"
    )
    min_seat_web_mm: Limit = Limit(
        1.0, "mm", "[choice] rigid web left between the pin socket and the floor seat groove"
    )
    key_radius_mm: Limit = Limit(1.5, "mm", "[choice] base radius of a conical registration key")
    key_height_mm: Limit = Limit(1.5, "mm", "[choice] key protrusion across the split plane")
    key_clearance_mm: Limit = Limit(
        0.1, "mm", "[choice] radial gap of a key in its socket; sets the half-to-half shift"
    )
    draft_deg: Limit = Limit(
        10.0, "deg", "[choice] draft on the keys (self-centring, release); silicone-forming "
        "surfaces stay straight so the body keeps its radii ([guide] silicone tolerates "
        "straight walls)"
    )
    spout_neck_d_mm: Limit = Limit(
        4.0, "mm", "[choice] pour spout neck over the cavity centre: a thin stream of a "
        "~3000 cP mix passes; the sprue snaps off here"
    )
    spout_neck_len_mm: Limit = Limit(2.0, "mm", "[choice] straight neck above the roof")
    spout_cup_d_mm: Limit = Limit(10.0, "mm", "[choice] pour cup diameter at the top face")
    top_mm: Limit = Limit(
        8.0, "mm", "[choice] mold block above the cavity roof: neck + pour cup; the vents "
        "open on the same top face, which sets the fill level"
    )
    vent_d_mm: Limit = Limit(
        1.8, "mm", "[choice] vent diameter: above the 0.5 mm closing-hole rule [guide], fits "
        "in the silicone outside the lattice so rising silicone shows in it"
    )
    vent_count: int = 4
    vent_inset_mm: Limit = Limit(0.1, "mm", "[choice] vent edge inside the cavity wall")
    pry_notch_mm: Limit = Limit(
        2.0, "mm", "[choice] depth and width of the screwdriver notches on the split line"
    )
    min_cap_mm: Limit = Limit(
        1.0, "mm", "[choice] thinnest distal cap: twice the 0.5 mm film Ecoflex tears below"
    )
    pour_margin: Limit = Limit(
        0.25, "-", "[choice] extra mix for what wets the cup and stirrer and fills the sprues "
        "unevenly; small batches lose a few grams"
    )


MOLD = MoldRules()
# ---- end casting mold -----------------------------------------------------------------------


@dataclass(frozen=True)
class PrintChecks:
    """Thresholds of the printability checks (cad/checks.py) that are not printer rules."""

    base_tolerance_mm: Limit = Limit(
        0.01, "mm", "[choice] faces within this height of the lowest point form the base"
    )
    max_cup_volume_mm3: Limit = Limit(
        1.0, "mm3", "[choice] pockets that hold more resin than this cause suction/trapped "
        "resin (PreForm flags cups) [vendor: API]"
    )
    degenerate_area_mm2: Limit = Limit(
        1e-9, "mm2", "[choice] a triangle below this area has no defined normal"
    )
    thickness_ray_cap_mm: Limit = Limit(
        6.0, "mm", "[choice] wall-thickness rays stop here: thicker walls pass any rule"
    )


PRINT_CHECKS = PrintChecks()


@dataclass(frozen=True)
class ResinRules:
    """What the printability checks need to know of a resin a part prints in: whether the
    part is rigid, which decides what a cup (resin held in a pocket in the print orientation)
    means for it, and whether a part with a flat base may print directly on the platform.

    The decisions (dasper.cad.checks.print_advice): a closed cavity (no opening) fails in every
    resin, it fills with resin that never drains; an open cup fails in a flexible part and is
    a warning in a rigid one (`cups_source`); a part that may not print flat, or has islands
    that start in mid-air, prints on supports.
    """

    name: str  # as the report and a 3MF base material name it
    rigid: bool
    flat_on_platform: bool
    density_kg_per_m3: float
    density_source: str
    cups_source: str
    platform_source: str


_FLEXIBLE_CUPS = (
    "[choice] a cup (a pocket open toward the tank, up in the print orientation) seals on the "
    "tank's film at every layer and pulls on each peel; a flexible part gives under that "
    "suction and prints distorted or tears: its cups must be vented or oriented away")
_RIGID_CUPS = (
    "[choice] a rigid wall does not give under a cup's peel suction, and the part hangs from "
    "the platform with the cup's opening down, so the cup runs empty as the platform lifts it "
    "out of the tank: an open cup is harmless once washed out; a closed cavity is not")
_FLEXIBLE_PLATFORM = (
    "[choice] a soft first layer squashes on the platform, and a base sealed on it holds resin "
    "under suction: flexible parts print raised on supports")
_RIGID_PLATFORM = (
    "[choice] a rigid part with a flat base prints directly on the platform without supports "
    "(PreForm offers it for rigid resins [unverified])")

#: the rules of every resin the project prints in: the lattice resins (RESINS) and the mold's
#: rigid resin (MOLD.resin), by the key `dasper check --resin` takes
PRINT_RESINS: dict[str, ResinRules] = {
    **{key: ResinRules(m.name, False, False, m.density_kg_per_m3, m.density_source,
                       _FLEXIBLE_CUPS, _FLEXIBLE_PLATFORM) for key, m in RESINS.items()},
    "grey-resin": ResinRules(MOLD.resin, True, True, 1100.0,
                             "[unverified] typical cured photopolymer", _RIGID_CUPS,
                             _RIGID_PLATFORM),
}


def print_resin_key(name: str | None) -> str | None:
    """The PRINT_RESINS key of a resin given by its key or its name (a 3MF base material's),
    or None if it is neither."""
    if name is None:
        return None
    if name in PRINT_RESINS:
        return name
    return next((k for k, r in PRINT_RESINS.items() if r.name == name), None)
