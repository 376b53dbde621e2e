"""The graded lattice: one continuous quad-helix whose strand diameters change from zone to
zone (a bending profile along the length, model/zones.py), built and checked as one body.

Each zone holds whole layers; at a zone boundary a strand's radius changes along the same
smoothstep taper the uniform lattice uses where a strand passes from side 1 to side 2
(dasper.cad.lattice.Strand.base_radius_mm), so a transition spans less than one layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from dasper.cad.lattice import (
    QUARTER,
    LatticeMesh,
    build_lattice,
    check_fits_actuator,
    check_printable,
    lattice_strands,
)
from dasper.model.constants import DEFAULT_TOLERANCE_MM, FORM3, Limit
from dasper.model.geometry import Actuator, LatticeGeometry

#: at a joint the crossing tubes' radii must differ by at least this, or their surfaces are
#: near tangent: closer than the printer resolves they print as one, with a
#: knife-edge crease. The uniform lattice keeps 0.15 r >= 0.045 mm there (the joint bulge).
JOINT_RADIUS_GAP = Limit(FORM3.xy_resolution_mm.value, "mm",
                         f"FORM3.xy_resolution_mm {FORM3.xy_resolution_mm.source}")


@dataclass(frozen=True)
class GradedLattice:
    """Zones of whole layers on one helix (R, alpha): zone k has `zone_layers[k]` layers and
    strand diameters (zone_d1_mm[k], zone_d2_mm[k]) (side 1 at x > 0), from z = 0 up."""

    radius_mm: float
    alpha_deg: float
    zone_layers: tuple[int, ...]
    zone_d1_mm: tuple[float, ...]
    zone_d2_mm: tuple[float, ...]
    zone_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        k = len(self.zone_layers)
        if k == 0 or len(self.zone_d1_mm) != k or len(self.zone_d2_mm) != k:
            raise ValueError(f"zone_layers, zone_d1_mm and zone_d2_mm must have one entry per "
                             f"zone (got {len(self.zone_layers)}, {len(self.zone_d1_mm)}, "
                             f"{len(self.zone_d2_mm)})")
        names = self.zone_names or tuple(f"zone {i + 1}" for i in range(k))
        if len(names) != k:
            raise ValueError(f"zone_names must have {k} entries (got {len(names)})")
        object.__setattr__(self, "zone_names", tuple(names))
        for name, n in zip(names, self.zone_layers, strict=True):
            if isinstance(n, bool) or int(n) != n or n < 1:
                raise ValueError(f"{name}: layers must be a whole number >= 1 (got {n!r}): a "
                                 "zone shorter than one layer cannot change the strands")
        object.__setattr__(self, "zone_layers", tuple(int(n) for n in self.zone_layers))
        object.__setattr__(self, "zone_d1_mm", tuple(float(d) for d in self.zone_d1_mm))
        object.__setattr__(self, "zone_d2_mm", tuple(float(d) for d in self.zone_d2_mm))
        self.geometry  # noqa: B018  (validates R, alpha and the diameters)

    @property
    def geometry(self) -> LatticeGeometry:
        """The whole lattice with each side's largest diameter (what collars, overrun and
        facet counts are sized for)."""
        return LatticeGeometry(radius_mm=self.radius_mm, alpha_deg=self.alpha_deg,
                               layers=sum(self.zone_layers), d1_mm=max(self.zone_d1_mm),
                               d2_mm=max(self.zone_d2_mm))

    @property
    def uniform(self) -> bool:
        return len(set(self.zone_d1_mm)) == 1 and len(set(self.zone_d2_mm)) == 1

    def layer_diameters_mm(self) -> np.ndarray:
        """(n, 2): (d1, d2) of every layer from the base."""
        return np.array([(d1, d2) for n, d1, d2 in zip(self.zone_layers, self.zone_d1_mm,
                                                       self.zone_d2_mm, strict=True)
                         for _ in range(n)], dtype=float)

    def boundaries_mm(self) -> tuple[float, ...]:
        h = self.geometry.layer_spacing_mm
        return tuple(float(v) * h for v in np.cumsum(self.zone_layers)[:-1])

    def metadata(self) -> dict[str, str]:
        return {"dasper:zones": str(len(self.zone_layers)),
                "dasper:zone_layers": " ".join(str(n) for n in self.zone_layers),
                "dasper:zone_d1_mm": " ".join(f"{d:.6g}" for d in self.zone_d1_mm),
                "dasper:zone_d2_mm": " ".join(f"{d:.6g}" for d in self.zone_d2_mm)}


def transitions(graded: GradedLattice, end_rings: bool = True) -> list[dict]:
    """Each zone boundary: its height, the length of the taper along the strand (mm and in
    layers), its steepest wall |dr/ds| (smoothstep: 1.5 dr / length), and the smallest
    difference of the crossing tubes' radii at its joints, mm."""
    strands = lattice_strands(graded.geometry, end_rings, graded.layer_diameters_mm())
    gaps = {j["layer"]: j["gap_mm"] for j in joint_gaps(graded, strands)}
    out = []
    h = graded.geometry.layer_spacing_mm
    for k, j in enumerate(np.cumsum(graded.zone_layers)[:-1]):
        length = 2.0 * strands[0].taper_u * strands[0].speed_mm
        slope = max(1.5 * abs(s.side_radii[j] - s.side_radii[j - 1]) / length for s in strands)
        out.append({"between": [graded.zone_names[k], graded.zone_names[k + 1]],
                    "z_mm": float(j * h), "length_mm": length,
                    "layers": 2.0 * strands[0].taper_u / QUARTER, "slope": slope,
                    "joint_gap_mm": gaps[int(j)]})
    return out


def joint_gaps(graded: GradedLattice, strands: list | None = None) -> list[dict]:
    """At every joint (layer plane k, where a right- and a left-handed strand cross), the
    difference of the two tubes' radii there, mm; the smallest per layer plane."""
    if strands is None:
        strands = lattice_strands(graded.geometry, True, graded.layer_diameters_mm())
    right = [s for s in strands if s.chi > 0]
    left = [s for s in strands if s.chi < 0]
    out = []
    for k in range(graded.geometry.layers + 1):
        u = np.array([k * QUARTER])
        gap = np.inf
        for r in right:
            for lft in left:
                d = (r.phase + k * QUARTER) - (lft.phase - k * QUARTER)
                if abs(math.remainder(d, 2 * math.pi)) < 1e-9:
                    gap = min(gap, abs(float(r.radius_mm(u)[0] - lft.radius_mm(u)[0])))
        out.append({"layer": k, "z_mm": k * graded.geometry.layer_spacing_mm, "gap_mm": gap})
    return out


def check_graded_printable(graded: GradedLattice, end_rings: bool = True) -> None:
    """Refuse a graded lattice that would not print: every zone's strands as for a uniform
    lattice (minimum strand, slit between layers, build volume), and at every transition no
    joint whose crossing tubes are near tangent (JOINT_RADIUS_GAP). Messages name the zone."""
    geo = graded.geometry
    for name, d1, d2 in zip(graded.zone_names, graded.zone_d1_mm, graded.zone_d2_mm,
                            strict=True):
        try:
            check_printable(LatticeGeometry(radius_mm=geo.radius_mm, alpha_deg=geo.alpha_deg,
                                            layers=geo.layers, d1_mm=d1, d2_mm=d2), end_rings)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    limit = JOINT_RADIUS_GAP.value
    for t in transitions(graded, end_rings):
        a, b = t["between"]
        if t["joint_gap_mm"] < limit:
            raise ValueError(
                f"transition {a} -> {b} at z {t['z_mm']:.4g} mm: the strands crossing at its "
                f"joint differ in radius by {t['joint_gap_mm']:.3g} mm there, under "
                f"{limit:.3g} mm (JOINT_RADIUS_GAP {JOINT_RADIUS_GAP.source}): their surfaces "
                f"are near tangent, a knife edge; change one zone's diameter by a little")


@dataclass
class GradedLatticeMesh(LatticeMesh):
    """A built graded lattice: a LatticeMesh (its geometry holds each side's largest
    diameter) that also knows its zones and says them in its metadata."""

    graded: GradedLattice | None = None

    def metadata(self) -> dict[str, str]:
        meta = super().metadata()
        if self.graded is not None:
            meta.update(self.graded.metadata())
        return meta


def build_graded_lattice(
    graded: GradedLattice,
    tolerance_mm: float = DEFAULT_TOLERANCE_MM,
    end_rings: bool = True,
    actuator: Actuator | None = None,
) -> GradedLatticeMesh:
    """Build the graded lattice as one watertight body (dasper.cad.lattice.build_lattice with the
    per-layer diameters). A graded lattice of one zone is today's uniform lattice, built by
    the same call; facets are sized for the largest strand."""
    check_graded_printable(graded, end_rings)
    if actuator is not None:
        check_fits_actuator(graded.geometry, actuator, end_rings)
    layers = None if graded.uniform else graded.layer_diameters_mm()
    mesh = build_lattice(graded.geometry, tolerance_mm, end_rings, refuse_unprintable=False,
                         layer_diameters_mm=layers)
    return GradedLatticeMesh(**{f.name: getattr(mesh, f.name) for f in fields(LatticeMesh)},
                             graded=graded)

