"""The printable pull-test coupon: a symmetric lattice (cad/lattice.py) with a grip block fused
to each end collar, for a fixed clamp at one end and a linear stage with a force gauge at the
other (the paper's test bench, Sec. IV-A-1). Dimensions and reasons: GRIPS, docs/calibration.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from dasper.cad import kernel
from dasper.cad.lattice import LatticeBuildError, build_lattice, end_planes_mm
from dasper.cad.tessellation import circle_sides, straddle_scale
from dasper.model.constants import DEFAULT_TOLERANCE_MM, Limit
from dasper.model.geometry import LatticeGeometry


class GripRules:
    """The grip blocks at the coupon's ends (mm). The blocks are printed in the coupon's own
    resin, one piece with the lattice: nothing to glue, and the lattice's end joints are held
    as the model's clamped end plates hold them."""

    margin_mm = Limit(
        1.0, "mm", "[choice] the square block reaches this far past the end collar's outer "
        "radius, so the whole collar face sits on the block (no collar overhangs its edge)")
    height_mm = Limit(
        12.0, "mm", "[choice] axial length of a block: 8 mm of clamp-jaw engagement on its "
        "plain faces plus 4 mm so the jaws stay clear of the collar and the strands")
    pin_hole_d_mm = Limit(
        3.4, "mm", "[choice] transverse hole through each block (M3 clearance, ISO 273 "
        "medium): a pin or the force gauge's hook instead of jaws; it also drains the vent")
    vent_d_mm = Limit(
        2.0, "mm", "[choice] axial vent from the lattice bore into the pin hole: lets resin "
        "drain and air in (a closed bore is a cup: cad/checks.py's cups); above the 0.5 mm "
        "closing-hole rule [guide]")
    overlap_mm = Limit(
        0.3, "mm", "[choice] the block reaches this far into the collar, so the union has no "
        "coplanar faces to resolve")
    compliance_note = (
        "a solid block of the resin, 14-16 mm square and 12 mm long, stretches by F L / (E A): "
        "about 1e5 N/m at the data-sheet modulus, over 1000x the stiffest paper coupon")


GRIPS = GripRules()


@dataclass
class CouponMesh:
    """The built coupon: mesh (mm, z up, standing on the bottom block), its parts' sizes."""

    vertices: np.ndarray
    faces: np.ndarray
    geometry: LatticeGeometry
    block_side_mm: float
    block_height_mm: float
    gauge_planes_mm: tuple[float, float]  # the collar faces the blocks hold: the gauge length
    expected_genus: int
    genus: int
    tolerance_mm: float

    @property
    def gauge_length_mm(self) -> float:
        return self.gauge_planes_mm[1] - self.gauge_planes_mm[0]

    @property
    def height_mm(self) -> float:
        return float(self.vertices[:, 2].max() - self.vertices[:, 2].min())

    def to_trimesh(self) -> trimesh.Trimesh:
        return trimesh.Trimesh(self.vertices, self.faces, process=False)

    def metadata(self) -> dict[str, str]:
        g = self.geometry
        return {
            "dasper:part": "pull-test coupon",
            "dasper:d1_mm": f"{g.d1_mm:.6g}",
            "dasper:d2_mm": f"{g.d2_mm:.6g}",
            "dasper:radius_mm": f"{g.radius_mm:.6g}",
            "dasper:alpha_deg": f"{g.alpha_deg:.6g}",
            "dasper:layers": str(g.layers),
            "dasper:lattice_length_mm": f"{g.length_mm:.6g}",
            "dasper:block_side_mm": f"{self.block_side_mm:.6g}",
            "dasper:block_height_mm": f"{self.block_height_mm:.6g}",
            "dasper:tolerance_mm": f"{self.tolerance_mm:.6g}",
        }


def coupon_expected_genus(layers: int) -> int:
    """Genus of the coupon from its loops: the lattice graph's cycle rank with each end layer's
    two joints and collar merged into one solid block (4n segments, 2n joint nodes: 2n + 1),
    plus two tunnels per block (the pin hole through it, and the vent joining the bore to it)."""
    return 2 * layers + 1 + 4


def build_coupon(geometry: LatticeGeometry, tolerance_mm: float = DEFAULT_TOLERANCE_MM
                 ) -> CouponMesh:
    """Build the coupon of a lattice (R, alpha, n, d1, d2) as one watertight body, standing on
    its bottom block at z = 0.

    Raises
    ------
    ValueError
        A lattice that would not print (dasper.cad.lattice.check_printable), named parameter.
    LatticeBuildError
        The union is not one body of the expected genus.
    """
    lattice = build_lattice(geometry, tolerance_mm=tolerance_mm, end_rings=True)
    ring = lattice.rings[0]
    z_lo, z_hi = end_planes_mm(geometry, lattice.rings)
    side = 2.0 * (ring.outer_radius_mm + GRIPS.margin_mm.value)
    H = GRIPS.height_mm.value
    ov = GRIPS.overlap_mm.value
    r_pin = 0.5 * GRIPS.pin_hole_d_mm.value
    r_vent = 0.5 * GRIPS.vent_d_mm.value
    if not r_vent < ring.inner_radius_mm - 0.5:
        raise ValueError(f"the lattice bore (collar inner radius {ring.inner_radius_mm:.3g} mm)"
                         f" is too narrow for the {GRIPS.vent_d_mm.value:g} mm vent")
    pin_sides = circle_sides(r_pin, tolerance_mm)
    vent_sides = circle_sides(r_vent, tolerance_mm)
    # straddled polygons: the mesh lies within the tolerance of the true hole, on both sides
    k_pin, k_vent = straddle_scale(pin_sides), straddle_scale(vent_sides)

    def block(z0: float, z1: float, z_pin: float, vent_from: float, vent_to: float
              ) -> kernel.Manifold:
        body = kernel.cube((side, side, z1 - z0)).translate(
            (-side / 2, -side / 2, z0))
        # the pin runs along y (jaws grip the plain x faces)
        pin = kernel.cylinder(side + 2.0, k_pin * r_pin, segments=pin_sides,
                              center=True).rotate((90.0, 0.0, 0.0))
        pin = pin.translate((0.0, 0.0, z_pin))
        lo, hi = min(vent_from, vent_to), max(vent_from, vent_to)
        vent = kernel.cylinder(hi - lo, k_vent * r_vent,
                               segments=vent_sides).translate((0, 0, lo))
        return body - pin - vent

    z_pin_lo = z_lo - H / 2
    z_pin_hi = z_hi + H / 2
    bottom = block(z_lo - H, z_lo + ov, z_pin_lo, z_pin_lo, z_lo + ov + 0.5)
    top = block(z_hi - ov, z_hi + H, z_pin_hi, z_hi - ov - 0.5, z_pin_hi)
    body = kernel.union([lattice.manifold, bottom, top])
    body = body.translate((0.0, 0.0, H - z_lo))
    if not kernel.is_valid(body):
        raise LatticeBuildError(f"coupon union failed: {kernel.status_text(body)}")
    bodies = len(body.decompose())
    if bodies != 1:
        raise LatticeBuildError(f"coupon union has {bodies} bodies, expected 1")
    g_exp = coupon_expected_genus(geometry.layers)
    if body.genus() != g_exp:
        raise LatticeBuildError(f"coupon genus {body.genus()} differs from the {g_exp} its "
                                f"loops imply (layers {geometry.layers})")
    verts, faces = kernel.arrays(body)
    n_unique = np.unique(verts.astype(np.float32), axis=0).shape[0]
    if n_unique != verts.shape[0]:
        raise LatticeBuildError(f"{verts.shape[0] - n_unique} coupon vertices coincide in "
                                "float32: the STL would not be manifold after a round trip")
    return CouponMesh(verts, faces, geometry, side, H, (H, H + z_hi - z_lo), g_exp,
                      body.genus(), float(tolerance_mm))


def block_compliance_ratio(coupon: CouponMesh, lattice_N_per_m: float, E_Pa: float) -> float:
    """Stiffness of the lattice over that of the two blocks in series (F L / (E A) each, the
    part below the pin hole): how much of the measured elongation is the grips'."""
    A = (coupon.block_side_mm * 1e-3) ** 2 - GRIPS.pin_hole_d_mm.value * 1e-3 * \
        coupon.block_side_mm * 1e-3
    L = coupon.block_height_mm / 2 * 1e-3
    k_block = E_Pa * A / L / 2.0
    return lattice_N_per_m / k_block if math.isfinite(k_block) and k_block > 0 else math.inf
