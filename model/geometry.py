"""Parameters of the quad-helix lattice and of the actuator, as frozen dataclasses that check
themselves, and the helix relations every module shares (docs/model.md sec. 3.1; docs/geometry.md
'Construction').
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dasper.model.constants import MAX_LAYERS, PAPER, STRANDS


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number (got {value!r})") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite (got {value!r})")
    return v


def layer_spacing_mm(radius_mm: float, alpha_deg: float) -> float:
    """Axial distance between joint layers, h = (pi/2) R tan(alpha)."""
    return 0.5 * math.pi * radius_mm * math.tan(math.radians(alpha_deg))


def segment_arc_mm(radius_mm: float, alpha_deg: float) -> float:
    """Arc length of one strand between joint layers (a quarter turn of the helix),
    (pi/2) R / cos(alpha): what a straightened strand spans per layer."""
    return 0.5 * math.pi * radius_mm / math.cos(math.radians(alpha_deg))


def alpha_for_length_deg(radius_mm: float, layers: int, length_mm: float) -> float:
    """Strand angle that makes `layers` segments span exactly `length_mm`."""
    return math.degrees(math.atan(length_mm / (layers * 0.5 * math.pi * radius_mm)))


def printable_diameter_range_mm(radius_mm: float, alpha_deg: float) -> tuple[float, float]:
    """Strand diameters the printer and the lattice geometry allow at (R, alpha).

    Below: the resin's minimum strand. Above: the resin's maximum strand, and the diameter at
    which strands of adjacent layers close the slit between them, h - d / cos(alpha), to less
    than the laser spot (they would print merged).
    """
    h = layer_spacing_mm(radius_mm, alpha_deg)
    merge = (h - STRANDS.merge_slit_mm.value) * math.cos(math.radians(alpha_deg))
    return STRANDS.min_diameter_mm.value, min(STRANDS.max_diameter_mm.value, merge, radius_mm)


def lattice_for_length(radius_mm: float, alpha_deg: float, length_mm: float, d1_mm: float,
                       d2_mm: float) -> LatticeGeometry:
    """The lattice of whole layers nearest `length_mm` at the requested angle, with the angle
    then adjusted so that n h equals the length exactly (the model and the CAD use the same n
    and alpha; the report states both)."""
    # validate radius, angle and diameters first, so the error names what the user typed
    LatticeGeometry(radius_mm=radius_mm, alpha_deg=alpha_deg, layers=1, d1_mm=d1_mm,
                    d2_mm=d2_mm)
    L = _finite("L_mm", length_mm)
    if not L > 0:
        raise ValueError(f"L_mm must be > 0 (got {L:g})")
    h = layer_spacing_mm(radius_mm, alpha_deg)
    n = round(L / h)
    if n < 1:
        raise ValueError(f"L_mm must hold at least one layer gap h = {h:.4g} mm (got {L:g})")
    return LatticeGeometry(radius_mm=radius_mm, alpha_deg=alpha_for_length_deg(radius_mm, n, L),
                           layers=n, d1_mm=d1_mm, d2_mm=d2_mm)


@dataclass(frozen=True)
class LatticeGeometry:
    """The quad-helix lattice: four strands on radius R at strand angle alpha, n layer gaps.

    Side 1 (x > 0) has strand diameter d1_mm, side 2 (x < 0) d2_mm.

    Parameters
    ----------
    radius_mm : float, default 7.5
        Radius R of the strands' centrelines, mm (> d/2).
    alpha_deg : float, default 15
        Strand angle to the horizontal, deg (0 < alpha < 90).
    layers : int, default 16
        Layer gaps n in series (1..MAX_LAYERS); the length is n h, h = (pi/2) R tan(alpha).
    d1_mm : float, default 1.5
        Strand diameter of side 1 (x > 0), mm (> 0).
    d2_mm : float, default 2.0
        Strand diameter of side 2 (x < 0), mm (> 0).

    Raises
    ------
    ValueError
        A value outside its rule, named ("d1_mm must be > 0 (got -1)").
    """

    radius_mm: float = PAPER.Ris_mm
    alpha_deg: float = PAPER.alpha_deg
    # the whole layers nearest the paper's body length at its spacing (16)
    layers: int = round(PAPER.L_mm / layer_spacing_mm(PAPER.Ris_mm, PAPER.alpha_deg))
    d1_mm: float = PAPER.d1_mm
    d2_mm: float = PAPER.d2_mm

    def __post_init__(self) -> None:
        r = _finite("radius_mm", self.radius_mm)
        a = _finite("alpha_deg", self.alpha_deg)
        d1 = _finite("d1_mm", self.d1_mm)
        d2 = _finite("d2_mm", self.d2_mm)
        for name, d in (("d1_mm", d1), ("d2_mm", d2)):
            if not d > 0:
                raise ValueError(f"{name} must be > 0 (got {d:g})")
        if not 0.0 < a < 90.0:
            raise ValueError(f"alpha_deg must be in (0, 90) (got {a:g})")
        dmax = max(d1, d2)
        if not r > dmax / 2:
            raise ValueError(f"radius_mm must exceed d/2 = {dmax / 2:g} (got {r:g})")
        if isinstance(self.layers, bool) or int(self.layers) != self.layers:
            raise ValueError(f"layers must be a whole number (got {self.layers!r})")
        if not 1 <= int(self.layers) <= MAX_LAYERS:
            raise ValueError(f"layers must be in 1..{MAX_LAYERS} (got {self.layers})")
        object.__setattr__(self, "layers", int(self.layers))
        for name, v in (("radius_mm", r), ("alpha_deg", a), ("d1_mm", d1), ("d2_mm", d2)):
            object.__setattr__(self, name, v)

    @property
    def pitch_mm(self) -> float:
        """c = R tan(alpha): axial rise per radian of strand."""
        return self.radius_mm * math.tan(math.radians(self.alpha_deg))

    @property
    def layer_spacing_mm(self) -> float:
        return layer_spacing_mm(self.radius_mm, self.alpha_deg)

    @property
    def length_mm(self) -> float:
        return self.layers * self.layer_spacing_mm

    @property
    def symmetric(self) -> bool:
        return self.d1_mm == self.d2_mm

    def slit_mm(self, d_mm: float | None = None) -> float:
        """Vertical gap between strands midway between joints: h - d / cos(alpha)."""
        d = max(self.d1_mm, self.d2_mm) if d_mm is None else d_mm
        return self.layer_spacing_mm - d / math.cos(math.radians(self.alpha_deg))


@dataclass(frozen=True)
class Actuator:
    """The DAS-PER body and its embedded lattice (paper Sec. IV-A-2; defaults: DAS-PER A).

    The lattice sits on radius Ris_mm and spans the body length L_mm with a whole number of
    layers; `alpha_deg` is the requested strand angle, `lattice` uses the angle that makes the
    rounded layer count span L exactly (the report states both).

    Parameters
    ----------
    Ris_mm : float, default 7.5
        Radius of the embedded lattice, mm.
    tis_mm : float, default 2.0
        Thickness of the silicone tube the lattice displaces, mm (paper assumption 5;
        Ris_mm +- tis_mm/2 inside ri_mm..ro_mm).
    alpha_deg : float, default 15
        Requested strand angle to the horizontal, deg (0 < alpha < 90).
    L_mm : float, default 50
        Body length, mm.
    ri_mm : float, default 4.5
        Inner radius of the silicone body (the air cavity), mm.
    ro_mm : float, default 10
        Outer radius of the body, mm (> ri_mm).
    d1_mm : float, default 1.5
        Strand diameter of side 1 (x > 0), mm (DAS-PER A 1.5, DAS-PER B 1.0).
    d2_mm : float, default 2.0
        Strand diameter of side 2 (x < 0), mm.
    cap_mm : float, default 3.0
        Thickness of the distal cap, mm (< L_mm).

    Raises
    ------
    ValueError
        A value outside its rule, named ("ro_mm must exceed ri_mm (got 4 <= 4.5)").
    """

    Ris_mm: float = PAPER.Ris_mm
    tis_mm: float = PAPER.tis_mm
    alpha_deg: float = PAPER.alpha_deg
    L_mm: float = PAPER.L_mm
    ri_mm: float = PAPER.ri_mm
    ro_mm: float = PAPER.ro_mm
    d1_mm: float = PAPER.d1_mm
    d2_mm: float = PAPER.d2_mm
    cap_mm: float = PAPER.cap_mm

    def __post_init__(self) -> None:
        for name in ("Ris_mm", "tis_mm", "alpha_deg", "L_mm", "ri_mm", "ro_mm", "d1_mm",
                     "d2_mm", "cap_mm"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        for name in ("Ris_mm", "tis_mm", "L_mm", "ri_mm", "ro_mm", "d1_mm", "d2_mm", "cap_mm"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0 (got {getattr(self, name):g})")
        if not 0.0 < self.alpha_deg < 90.0:
            raise ValueError(f"alpha_deg must be in (0, 90) (got {self.alpha_deg:g})")
        if not self.ro_mm > self.ri_mm:
            raise ValueError(f"ro_mm must exceed ri_mm (got {self.ro_mm:g} <= {self.ri_mm:g})")
        lo, hi = self.Ris_mm - self.tis_mm / 2, self.Ris_mm + self.tis_mm / 2
        if not (lo > self.ri_mm and hi < self.ro_mm):
            raise ValueError(
                f"Ris_mm +- tis_mm/2 must lie inside ri_mm..ro_mm "
                f"(got {lo:g}..{hi:g} outside {self.ri_mm:g}..{self.ro_mm:g})"
            )
        if not self.cap_mm < self.L_mm:
            raise ValueError(
                f"cap_mm must be less than L_mm (got {self.cap_mm:g} >= {self.L_mm:g})"
            )
        if self.layers < 1:
            raise ValueError(
                f"L_mm must hold at least one layer gap h = {self.nominal_spacing_mm:g} mm "
                f"(got {self.L_mm:g})"
            )

    @property
    def nominal_spacing_mm(self) -> float:
        return layer_spacing_mm(self.Ris_mm, self.alpha_deg)

    @property
    def layers(self) -> int:
        """n: the layer count whose spacing at the requested alpha is nearest L."""
        return round(self.L_mm / self.nominal_spacing_mm)

    @property
    def alpha_used_deg(self) -> float:
        return alpha_for_length_deg(self.Ris_mm, max(self.layers, 1), self.L_mm)

    @property
    def lattice(self) -> LatticeGeometry:
        return lattice_for_length(self.Ris_mm, self.alpha_deg, self.L_mm, self.d1_mm,
                                  self.d2_mm)
