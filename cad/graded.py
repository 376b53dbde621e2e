"""The graded lattice: one continuous quad-helix whose strand diameters change from zone to
zone (a bending profile along the length, model/profile.py), built and checked as one body.

Each zone holds whole layers; at a zone boundary a strand's radius changes along the same
smoothstep taper the uniform lattice uses where a strand passes from side 1 to side 2
(cad.lattice.Strand.base_radius_mm), so a transition spans less than one layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad.lattice import (
    QUARTER,
    LatticeMesh,
    _strands,
    build_lattice,
    check_fits_actuator,
    check_printable,
)
from model.constants import DEFAULT_TOLERANCE_MM, Limit
from model.geometry import Actuator, LatticeGeometry

#: steepest wall of a zone transition, |dr/ds| of the taper: a 45 deg shoulder prints without
#: support (the Formlabs guide allows unsupported overhangs down to 19 deg from level)
MAX_TRANSITION_SLOPE = Limit(1.0, "-", "[choice] 45 deg shoulder; [guide] overhang >= 19 deg "
                             "from level")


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


def transition_slopes(graded: GradedLattice, end_rings: bool = True) -> list[dict]:
    """Each zone boundary's steepest taper wall |dr/ds| (smoothstep: 1.5 dr / taper length)
    and its length along the strand, mm; the taper is centred on the boundary joint."""
    strands = _strands(graded.geometry, end_rings, graded.layer_diameters_mm())
    out = []
    ends = np.cumsum(graded.zone_layers)[:-1]
    for k, j in enumerate(ends):
        worst, length = 0.0, 0.0
        for s in strands:
            dr = abs(s.side_radii[j] - s.side_radii[j - 1])
            length = 2.0 * s.taper_u * s.speed_mm
            worst = max(worst, 1.5 * dr / length)
        out.append({"between": (graded.zone_names[k], graded.zone_names[k + 1]),
                    "z_mm": float(j * graded.geometry.layer_spacing_mm),
                    "slope": worst, "length_mm": length,
                    "layers": 2.0 * strands[0].taper_u / QUARTER})
    return out


def check_graded_printable(graded: GradedLattice, end_rings: bool = True) -> None:
    """Refuse a graded lattice that would not print: every zone's strands as for a uniform
    lattice (minimum strand, slit between layers, build volume), and every transition no
    steeper than MAX_TRANSITION_SLOPE and within one layer. Messages name the zone."""
    geo = graded.geometry
    for name, d1, d2 in zip(graded.zone_names, graded.zone_d1_mm, graded.zone_d2_mm,
                            strict=True):
        try:
            check_printable(LatticeGeometry(radius_mm=geo.radius_mm, alpha_deg=geo.alpha_deg,
                                            layers=geo.layers, d1_mm=d1, d2_mm=d2), end_rings)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    limit = MAX_TRANSITION_SLOPE.value
    for t in transition_slopes(graded, end_rings):
        a, b = t["between"]
        if t["slope"] > limit:
            raise ValueError(
                f"transition {a} -> {b} at z {t['z_mm']:.4g} mm: the strand tapers with a wall "
                f"slope {t['slope']:.3g} over {t['length_mm']:.3g} mm, steeper than "
                f"{limit:g} (MAX_TRANSITION_SLOPE {MAX_TRANSITION_SLOPE.source}): bring the "
                f"zones' diameters closer")
        if t["layers"] > 1.0:  # the cap in cad.lattice keeps it under 0.9; be sure
            raise ValueError(f"transition {a} -> {b} spans {t['layers']:.3g} layers, over one")


def build_graded_lattice(
    graded: GradedLattice,
    tolerance_mm: float = DEFAULT_TOLERANCE_MM,
    end_rings: bool = True,
    actuator: Actuator | None = None,
) -> LatticeMesh:
    """Build the graded lattice as one watertight body (cad.lattice.build_lattice with the
    per-layer diameters). A graded lattice of one zone is today's uniform lattice, built by
    the same call; facets are sized for the largest strand."""
    check_graded_printable(graded, end_rings)
    if actuator is not None:
        check_fits_actuator(graded.geometry, actuator, end_rings)
    layers = None if graded.uniform else graded.layer_diameters_mm()
    return build_lattice(graded.geometry, tolerance_mm, end_rings, refuse_unprintable=False,
                         layer_diameters_mm=layers)

