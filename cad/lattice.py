"""The printable quad-helix: four helical tubes swept along their exact centrelines, fused at
the joints and tied by end collars, unioned into one watertight manifold3d body.

Geometry and conventions: docs/model.md sec. 3.1; docs/geometry.md 'Construction'; shape
choices (joint bulge, boundary taper, collars) in dasper.model.constants.LATTICE_SHAPE, argued
in docs/geometry.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from dasper.cad import kernel
from dasper.cad.refine import split_edges_to_length
from dasper.cad.tessellation import (
    TubeTessellation,
    revolve_sides,
    straddle_scale,
    tube_tessellation,
)
from dasper.model.constants import (
    DEFAULT_TOLERANCE_MM,
    FORM3,
    LATTICE_SHAPE,
    MIN_SILICONE_COVER_MM,
    STRANDS,
    PrinterLimits,
)
from dasper.model.geometry import Actuator, LatticeGeometry

if TYPE_CHECKING:  # trimesh costs ~0.5 s to import and only the mesh checks need it
    import trimesh

QUARTER = 0.5 * math.pi

# (handedness chi, phase p): phi(z) = p + chi z / c. Right-handed strands carry the joint bulge.
STRANDS_4: tuple[tuple[int, float], ...] = ((1, 0.0), (1, math.pi), (-1, 0.0), (-1, math.pi))


# Without end rings: strand overrun past the end planes, in units of the bulged strand radius
# (> 1 / cos(alpha) for any alpha < 45 deg so the end caps lie wholly beyond the cut).
NO_RING_OVERRUN = 1.5


class LatticeBuildError(RuntimeError):
    """The union came out invalid: wrong genus, several bodies, or coincident vertices."""


@dataclass(frozen=True)
class Strand:
    """One helical strand and its radius profile along the plan angle u travelled (rad).

    u runs from `u_start` < 0 to `u_end` > n pi/2 (the overrun past the end joints); the
    centreline is C(u) = (R cos phi, R sin phi, c u), phi = phase + chi u.
    """

    chi: int
    phase: float
    geometry: LatticeGeometry
    u_start: float
    u_end: float
    side_radii: tuple[float, ...]  # radius of each of the n segments, mm
    taper_u: float  # half-width of the boundary taper, rad of u
    bulge: float  # relative swell at joints (0 for left-handed strands)
    bulge_u: tuple[float, ...]  # half-width of the bulge window at each joint, rad of u

    @property
    def pitch_mm(self) -> float:
        return self.geometry.pitch_mm

    @property
    def speed_mm(self) -> float:
        """ds/du = R / cos(alpha): arc length per radian of u."""
        return self.geometry.radius_mm / math.cos(math.radians(self.geometry.alpha_deg))

    def base_radius_mm(self, u: np.ndarray) -> np.ndarray:
        """Side radius with the smoothstep taper at boundary joints (no bulge)."""
        u = np.asarray(u, dtype=float)
        n = self.geometry.layers
        radii = np.asarray(self.side_radii)
        seg = np.clip(np.floor(u / QUARTER).astype(int), 0, n - 1)
        r = radii[seg]
        k = np.clip(np.rint(u / QUARTER).astype(int), 0, n)
        du = u - k * QUARTER
        inner = (k >= 1) & (k <= n - 1)
        kk = np.clip(k, 1, max(n - 1, 1))
        r_before = radii[np.clip(kk - 1, 0, n - 1)]
        r_after = radii[np.clip(kk, 0, n - 1)]
        boundary = inner & (r_before != r_after) & (np.abs(du) < self.taper_u)
        if np.any(boundary):
            x = (du[boundary] + self.taper_u) / (2.0 * self.taper_u)
            smooth = x * x * (3.0 - 2.0 * x)
            r = r.copy()
            r[boundary] = r_before[boundary] + (r_after[boundary] - r_before[boundary]) * smooth
        return r

    def radius_mm(self, u: np.ndarray) -> np.ndarray:
        """Tube radius at u: base radius times (1 + bulge cos^2) near every joint."""
        u = np.asarray(u, dtype=float)
        r = self.base_radius_mm(u)
        if self.bulge <= 0:
            return r
        n = self.geometry.layers
        k = np.clip(np.rint(u / QUARTER).astype(int), 0, n)
        du = np.abs(u - k * QUARTER)
        half = np.asarray(self.bulge_u)[k]
        w = np.where(du < half, np.cos(0.5 * math.pi * np.minimum(du / half, 1.0)) ** 2, 0.0)
        return r * (1.0 + self.bulge * w)

    def max_radius_mm(self) -> float:
        return max(self.side_radii) * (1.0 + self.bulge)

    def max_radius_curvature_per_mm(self) -> float:
        """Upper bound on |d^2 r / ds^2| from the taper and the bulge (mm^-1)."""
        g = self.speed_mm
        radii = np.asarray(self.side_radii)
        dr = float(np.max(np.abs(np.diff(radii)))) if radii.size > 1 else 0.0
        taper = 1.5 * dr / (self.taper_u * g) ** 2 if dr > 0 else 0.0
        bulge = 0.0
        if self.bulge > 0:
            sb = min(self.bulge_u) * g
            bulge = max(self.side_radii) * self.bulge * math.pi**2 / (2.0 * sb * sb)
        return (1.0 + self.bulge) * taper + bulge

    def centreline(self, u: np.ndarray, lift_mm: float = 0.0) -> np.ndarray:
        """(m, 3) mm: points of the helix of radius R + lift at u."""
        u = np.asarray(u, dtype=float)
        phi = self.phase + self.chi * u
        rr = self.geometry.radius_mm + lift_mm
        return np.column_stack((rr * np.cos(phi), rr * np.sin(phi), self.pitch_mm * u))

    def frame(self, u: np.ndarray, theta0: float = 0.0) -> tuple[np.ndarray, ...]:
        """Rotation-minimizing frame (T, U, V) along the helix, each (m, 3).

        For a helix the Frenet frame (T, N, B) turns about T at the torsion tau relative to a
        rotation-minimizing frame; U = cos(theta) N + sin(theta) B with theta = theta0 - tau s
        is rotation-minimizing exactly (dU/ds is parallel to T).
        """
        u = np.asarray(u, dtype=float)
        R, c = self.geometry.radius_mm, self.pitch_mm
        phi = self.phase + self.chi * u
        g = self.speed_mm
        sin, cos = np.sin(phi), np.cos(phi)
        T = np.column_stack((-R * self.chi * sin, R * self.chi * cos, np.full_like(u, c))) / g
        N = np.column_stack((-cos, -sin, np.zeros_like(u)))
        B = np.cross(T, N)
        tau = self.chi * c / (g * g)
        theta = theta0 - tau * g * u
        ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
        U = ct * N + st * B
        V = np.cross(T, U)
        return T, U, V


def lattice_strands(geometry: LatticeGeometry, end_rings: bool,
                    layer_diameters_mm: np.ndarray | None = None) -> list[Strand]:
    """The four strands; `layer_diameters_mm` (n, 2), if given, sets (d1, d2) layer by layer
    (a graded lattice, cad/graded.py) in place of the geometry's one pair."""
    n = geometry.layers
    r1, r2 = 0.5 * geometry.d1_mm, 0.5 * geometry.d2_mm
    rmax = max(r1, r2)
    g = geometry.radius_mm / math.cos(math.radians(geometry.alpha_deg))
    # windows of neighbouring joints must not overlap: keep each under 45 % of a quarter turn
    cap_u = 0.45 * QUARTER
    taper_u = min(LATTICE_SHAPE.taper_half_length.value * 2.0 * rmax / g, cap_u)
    if end_rings:
        overrun_mm = LATTICE_SHAPE.strand_overrun.value * rmax
    else:
        # without collars the strands run on past the end planes, where the union is cut flat:
        # the caps must clear the plane by more than a strand's half-height r (1 + bulge)
        overrun_mm = NO_RING_OVERRUN * rmax * (1.0 + LATTICE_SHAPE.joint_bulge.value)
    overrun_u = overrun_mm / geometry.pitch_mm
    out = []
    for chi, phase in STRANDS_4:
        mids = phase + chi * (np.arange(n) + 0.5) * QUARTER
        if layer_diameters_mm is None:
            radii = tuple(float(r1 if math.cos(m) > 0 else r2) for m in mids)
        else:
            radii = tuple(float(0.5 * layer_diameters_mm[i][0 if math.cos(m) > 0 else 1])
                          for i, m in enumerate(mids))
        strand_base = Strand(chi, phase, geometry, -overrun_u, n * QUARTER + overrun_u, radii,
                             taper_u, 0.0, (1.0,) * (n + 1))
        bulge = LATTICE_SHAPE.joint_bulge.value if chi > 0 else 0.0
        joint_r = strand_base.base_radius_mm(np.arange(n + 1) * QUARTER)
        bulge_u = tuple(
            float(min(LATTICE_SHAPE.joint_bulge_half_length.value * rj / g, cap_u))
            for rj in joint_r
        )
        out.append(Strand(chi, phase, geometry, -overrun_u, n * QUARTER + overrun_u, radii,
                          taper_u, bulge, bulge_u))
    return out


def tube_mesh(
    strand: Strand, tess: TubeTessellation, theta0: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Closed, outward-wound triangle mesh of one strand's tube with flat end caps.

    Returns
    -------
    vertices : (m, 3) float, mm
    faces : (k, 3) int
    """
    span = strand.u_end - strand.u_start
    steps = max(1, math.ceil(span / tess.dphi - 1e-9))
    u = np.linspace(strand.u_start, strand.u_end, steps + 1)
    centre = strand.centreline(u, tess.centre_lift_mm)
    _, U, V = strand.frame(u, theta0)
    r = strand.radius_mm(u) * tess.vertex_scale
    nside = tess.sides
    psi = 2.0 * math.pi * np.arange(nside) / nside
    offs = (np.cos(psi)[None, :, None] * U[:, None, :] + np.sin(psi)[None, :, None] * V[:, None, :])
    ring = centre[:, None, :] + r[:, None, None] * offs
    exact_ends = strand.centreline(np.array([strand.u_start, strand.u_end]))
    verts = np.vstack((ring.reshape(-1, 3), exact_ends))

    i = np.arange(steps)[:, None]
    j = np.arange(nside)[None, :]
    a = i * nside + j
    b = i * nside + (j + 1) % nside
    c = b + nside
    d = a + nside
    side = np.concatenate((np.stack((a, b, c), -1).reshape(-1, 3),
                           np.stack((a, c, d), -1).reshape(-1, 3)))
    c0, c1 = (steps + 1) * nside, (steps + 1) * nside + 1
    jj = np.arange(nside)
    cap0 = np.column_stack((np.full(nside, c0), (jj + 1) % nside, jj))
    last = steps * nside
    cap1 = np.column_stack((np.full(nside, c1), last + jj, last + (jj + 1) % nside))
    faces = np.vstack((side, cap0, cap1))
    return verts, faces


@dataclass(frozen=True)
class EndRing:
    """Flat annular collar centred on an end joint plane (dimensions in mm)."""

    inner_radius_mm: float
    outer_radius_mm: float
    height_mm: float
    z_centre_mm: float

    @property
    def z_min_mm(self) -> float:
        return self.z_centre_mm - 0.5 * self.height_mm

    @property
    def z_max_mm(self) -> float:
        return self.z_centre_mm + 0.5 * self.height_mm

    def volume_mm3(self) -> float:
        return math.pi * (self.outer_radius_mm**2 - self.inner_radius_mm**2) * self.height_mm


def end_rings_for(geometry: LatticeGeometry) -> tuple[EndRing, EndRing]:
    """The two collars: width and height LATTICE_SHAPE.end_ring_* times the largest d.

    On a dense lattice a collar that tall would close the windows of the first layer gap
    (they open below the next joint, h - (1 + bulge) d / (2 cos alpha)), changing the part's
    topology; the height is then cut so STRANDS.min_slit_mm stays open above the collar, and
    below twice FORM3.supported_wall_mm no collar fits: ValueError.
    """
    dmax = max(geometry.d1_mm, geometry.d2_mm)
    w = LATTICE_SHAPE.end_ring_width.value * dmax
    h = geometry.layer_spacing_mm
    slit = STRANDS.min_slit_mm.value
    joint_bottom = h - (1 + LATTICE_SHAPE.joint_bulge.value) * dmax / (
        2 * math.cos(math.radians(geometry.alpha_deg)))
    t = min(LATTICE_SHAPE.end_ring_height.value * dmax, 2 * (joint_bottom - slit),
            geometry.length_mm - slit)
    t_min = 2 * FORM3.supported_wall_mm.value
    if t < t_min:
        raise ValueError(
            f"layers {h:.3g} mm apart (radius_mm {geometry.radius_mm:g}, alpha_deg "
            f"{geometry.alpha_deg:.4g}, d {dmax:g} mm) leave room for an end collar only "
            f"{max(t, 0):.3g} mm tall, below the {t_min:g} mm minimum: use thinner strands or a "
            f"larger angle"
        )
    R = geometry.radius_mm
    return (EndRing(R - 0.5 * w, R + 0.5 * w, t, 0.0),
            EndRing(R - 0.5 * w, R + 0.5 * w, t, geometry.length_mm))


def _full_ring_height_mm(geometry: LatticeGeometry) -> float:
    return LATTICE_SHAPE.end_ring_height.value * max(geometry.d1_mm, geometry.d2_mm)


def end_planes_mm(geometry: LatticeGeometry, rings: tuple[EndRing, ...]) -> tuple[float, float]:
    """The planes that bound the part: the collar faces, or z = 0 and L without collars."""
    if rings:
        return rings[0].z_min_mm, rings[1].z_max_mm
    return 0.0, geometry.length_mm


def _ring_sides(ring: EndRing, strand_parts: list[kernel.Manifold], tol: float) -> int:
    """Sides of the collars: within `tol`, and enough that the straddled polygon's faces
    enclose the tessellated strands' radial reach. With few sides (coarse tolerance, thin
    strands) an edge midpoint of the outer face sits up to tol inside the exact radius, and an
    end joint's bulge could poke through it (measured 0.008 mm at d 1, R 7, alpha 12, tol 0.1):
    the collar would no longer be the part's face in the mold seat, and the seat gap would
    shrink below its clearance."""
    r_min, r_max = math.inf, 0.0
    for p in strand_parts:
        v = kernel.arrays(p)[0]
        r = np.hypot(v[:, 0], v[:, 1])
        r_min, r_max = min(r_min, float(r.min())), max(r_max, float(r.max()))
    sides = revolve_sides(ring.outer_radius_mm, tol)
    if r_max >= ring.outer_radius_mm or r_min <= ring.inner_radius_mm:
        return sides  # strands wider than the collar: no polygon can enclose them
    while sides < 4096:
        k = straddle_scale(sides)
        # outer face: edge midpoints at k r cos(pi/N); inner face: vertices at k r
        if (k * ring.outer_radius_mm * math.cos(math.pi / sides) > r_max
                and k * ring.inner_radius_mm < r_min):
            break
        sides += 1
    return sides


def _ring_manifold(ring: EndRing, sides: int) -> kernel.Manifold:
    k = straddle_scale(sides)
    cs = kernel.rectangle(k * (ring.outer_radius_mm - ring.inner_radius_mm), ring.height_mm)
    cs = cs.translate((k * ring.inner_radius_mm, ring.z_min_mm))
    return kernel.revolve(cs, sides)


def expected_genus(layers: int, end_rings: bool) -> int:
    """Genus of the fused lattice from its graph: cycle rank E - V + 1 of joints and segments.

    n layer gaps hold J = 2(n + 1) joints and E = 4n segments (each strand is a path through
    n + 1 joints), so g = 4n - 2(n + 1) + 1 = J - 4 + 1 = 2n - 1. Each end collar passes
    through the two end joints of its layer: two more edges (its two arcs), no new joint, +2.
    """
    joints = 2 * (layers + 1)
    segments = 4 * layers
    g = segments - joints + 1
    return g + (4 if end_rings else 0)


@dataclass
class LatticeMesh:
    """A built lattice: the manifold, its triangle mesh (mm) and how it was made."""

    manifold: kernel.Manifold
    vertices: np.ndarray
    faces: np.ndarray
    geometry: LatticeGeometry
    tolerance_mm: float
    end_rings: bool
    expected_genus: int
    strands: list[Strand] = field(repr=False)
    tube_tessellations: list[TubeTessellation] = field(repr=False)
    rings: tuple[EndRing, ...]
    ring_sides: int

    @property
    def triangles(self) -> int:
        return int(self.faces.shape[0])

    @property
    def volume_mm3(self) -> float:
        return float(self.manifold.volume())

    @property
    def predicted_deviation_mm(self) -> float:
        """The tessellation's bound on the distance to the exact surface (away from creases)."""
        from dasper.cad.tessellation import polygon_deviation_mm

        devs = [t.predicted_deviation_mm for t in self.tube_tessellations]
        if self.rings:
            devs.append(polygon_deviation_mm(self.rings[0].outer_radius_mm, self.ring_sides))
        return max(devs)

    @property
    def z_range_mm(self) -> tuple[float, float]:
        return float(self.vertices[:, 2].min()), float(self.vertices[:, 2].max())

    def to_trimesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False)

    def metadata(self) -> dict[str, str]:
        """Design parameters for the 3MF metadata and reports."""
        g = self.geometry
        meta = {
            "dasper:radius_mm": f"{g.radius_mm:.6g}",
            "dasper:alpha_deg": f"{g.alpha_deg:.6g}",
            "dasper:layers": str(g.layers),
            "dasper:length_mm": f"{g.length_mm:.6g}",
            "dasper:d1_mm": f"{g.d1_mm:.6g}",
            "dasper:d2_mm": f"{g.d2_mm:.6g}",
            "dasper:tolerance_mm": f"{self.tolerance_mm:.6g}",
            "dasper:end_rings": str(self.end_rings).lower(),
            "dasper:genus": str(self.expected_genus),
        }
        if self.rings:
            r = self.rings[0]
            meta["dasper:ring_inner_radius_mm"] = f"{r.inner_radius_mm:.6g}"
            meta["dasper:ring_outer_radius_mm"] = f"{r.outer_radius_mm:.6g}"
            meta["dasper:ring_height_mm"] = f"{r.height_mm:.6g}"
        return meta


def part_extent_mm(geometry: LatticeGeometry, end_rings: bool = True) -> dict[str, float]:
    """Bounds of the printed part before building it: radial and axial extremes, mm."""
    strands = lattice_strands(geometry, end_rings)
    rbulge = max(s.max_radius_mm() for s in strands)
    R = geometry.radius_mm
    inner, outer = R - rbulge, R + rbulge
    zlo, zhi = 0.0, geometry.length_mm
    if end_rings:
        rings = end_rings_for(geometry)
        inner = min(inner, rings[0].inner_radius_mm)
        outer = max(outer, rings[0].outer_radius_mm)
        zlo, zhi = rings[0].z_min_mm, rings[1].z_max_mm
    return {"inner_radius_mm": inner, "outer_radius_mm": outer, "z_min_mm": zlo,
            "z_max_mm": zhi}


def check_printable(
    geometry: LatticeGeometry, end_rings: bool = True, printer: PrinterLimits = FORM3
) -> None:
    """Refuse a lattice that would not print as designed (ValueError naming the parameter)."""
    dmin, dmax = STRANDS.min_diameter_mm.value, STRANDS.max_diameter_mm.value
    for name, d in (("d1_mm", geometry.d1_mm), ("d2_mm", geometry.d2_mm)):
        if d < dmin:
            raise ValueError(
                f"{name} must be >= {dmin:g} mm, the resin's minimum strand "
                f"(STRANDS.min_diameter_mm {STRANDS.min_diameter_mm.source}) (got {d:g})"
            )
        if d > dmax:
            raise ValueError(
                f"{name} must be <= {dmax:g} mm, the printable maximum strand "
                f"(STRANDS.max_diameter_mm {STRANDS.max_diameter_mm.source}) (got {d:g})"
            )
    smin = STRANDS.merge_slit_mm.value
    for name, d in (("d1_mm", geometry.d1_mm), ("d2_mm", geometry.d2_mm)):
        slit = geometry.slit_mm(d)
        if slit < smin:
            raise ValueError(
                f"{name} {d:g} leaves a slit h - d/cos(alpha) = {slit:.3g} mm between layers "
                f"(h = {geometry.layer_spacing_mm:.3g} mm at radius_mm {geometry.radius_mm:g}, "
                f"alpha_deg {geometry.alpha_deg:.4g}): must be >= {smin:g} mm "
                f"(STRANDS.merge_slit_mm, the laser spot) or the strands merge; use thinner "
                f"strands, fewer layers or a larger angle"
            )
    ext = part_extent_mm(geometry, end_rings)
    height = ext["z_max_mm"] - ext["z_min_mm"]
    if height > printer.build_z_mm.value:
        raise ValueError(
            f"layers {geometry.layers} make the part {height:.4g} mm tall, above the "
            f"{printer.name} build height {printer.build_z_mm.value:g} mm "
            f"({printer.build_z_mm.source})"
        )
    width = 2.0 * ext["outer_radius_mm"]
    limit = min(printer.build_x_mm.value, printer.build_y_mm.value)
    if width > limit:
        raise ValueError(
            f"radius_mm {geometry.radius_mm:g} makes the part {width:.4g} mm wide, above the "
            f"{printer.name} build width {limit:g} mm ({printer.build_x_mm.source})"
        )


def check_fits_actuator(geometry: LatticeGeometry, actuator: Actuator,
                        end_rings: bool = True) -> None:
    """Refuse a lattice that would hit the center tube or break through the silicone.

    Radially the printed part (strands with their joint bulge, and the collars) must leave
    MIN_SILICONE_COVER_MM on both sides: inner >= ri + cover, outer <= ro - cover.
    """
    cover = MIN_SILICONE_COVER_MM.value
    ext = part_extent_mm(geometry, end_rings)
    if ext["inner_radius_mm"] < actuator.ri_mm + cover:
        raise ValueError(
            f"Ris_mm {geometry.radius_mm:g}: the lattice reaches in to radius "
            f"{ext['inner_radius_mm']:.3g} mm and would hit the center tube: it must stay "
            f">= ri_mm + cover = {actuator.ri_mm:g} + {cover:g} mm (MIN_SILICONE_COVER_MM)"
        )
    if ext["outer_radius_mm"] > actuator.ro_mm - cover:
        raise ValueError(
            f"Ris_mm {geometry.radius_mm:g}: the lattice reaches out to radius "
            f"{ext['outer_radius_mm']:.3g} mm and would break through the silicone: it must "
            f"stay <= ro_mm - cover = {actuator.ro_mm:g} - {cover:g} mm (MIN_SILICONE_COVER_MM)"
        )


def build_lattice(
    geometry: LatticeGeometry,
    tolerance_mm: float = DEFAULT_TOLERANCE_MM,
    end_rings: bool = True,
    actuator: Actuator | None = None,
    refuse_unprintable: bool = True,
    layer_diameters_mm: np.ndarray | None = None,
) -> LatticeMesh:
    """Build the quad-helix lattice as one watertight manifold3d body.

    Parameters
    ----------
    geometry : LatticeGeometry
        R, alpha, n and the per-side strand diameters (mm, deg).
    tolerance_mm : float, mm
        Chordal tolerance: the mesh stays within this distance of the exact surface (away from
        the creases where strands fuse). Default: the Form 3 XY resolution.
    end_rings : bool
        Add the flat end collars (LATTICE_SHAPE.end_ring_*), centred on z = 0 and z = L.
    actuator : Actuator, optional
        If given, also refuse a lattice that does not fit in its silicone wall.
    refuse_unprintable : bool
        Apply `check_printable` (default). Off only for scaling studies beyond the printer.
    layer_diameters_mm : (n, 2) float, mm, optional
        (d1, d2) of every layer, for a graded lattice (cad/graded.py, which checks it); the
        geometry's d1, d2 must then be the largest of each side.

    Raises
    ------
    ValueError
        Geometry that would not print as designed (names the parameter).
    LatticeBuildError
        The union is invalid (not one body, wrong genus, vertices that an STL would merge).
    """
    t = float(tolerance_mm)
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"tolerance_mm must be > 0 (got {tolerance_mm!r})")
    if refuse_unprintable:
        check_printable(geometry, end_rings)
    if actuator is not None:
        check_fits_actuator(geometry, actuator, end_rings)

    strands = lattice_strands(geometry, end_rings, layer_diameters_mm)
    parts, tess = [], []
    for k, s in enumerate(strands):
        tt = tube_tessellation(geometry.radius_mm, geometry.alpha_deg, s.max_radius_mm(), t,
                               s.max_radius_curvature_per_mm(), span_rad=s.u_end - s.u_start)
        # start each polygon half a side off the frame so no vertex of a right- and a
        # left-handed ring can coincide where the strands cross
        v, f = tube_mesh(s, tt, theta0=(k + 0.5) * math.pi / tt.sides)
        try:
            parts.append(kernel.from_arrays(v, f))
        except kernel.KernelError as exc:
            raise LatticeBuildError(f"a lattice strand is not a valid manifold: {exc}") from None
        tess.append(tt)
    rings: tuple[EndRing, ...] = ()
    ring_sides = 0
    if end_rings:
        rings = end_rings_for(geometry)
        ring_sides = _ring_sides(rings[0], parts, t)
        parts.extend(_ring_manifold(r, ring_sides) for r in rings)
    for p in parts:
        if not kernel.is_valid(p):
            raise LatticeBuildError(f"a lattice part is not a valid manifold: "
                                    f"{kernel.status_text(p)}")

    body = kernel.union(parts)
    z_lo, z_hi = end_planes_mm(geometry, rings)
    if not end_rings or rings[0].height_mm < _full_ring_height_mm(geometry):
        # flat feet: without collars cut the overrun off at z = 0 and z = L; with a collar cut
        # short on a dense lattice, the end joints reach past its faces (measured: 0.39 mm at
        # d 1.66, R 5, alpha 15) and are cut flush with them, so the part stands and clamps
        # on the whole collar face
        body = body.trim_by_plane((0.0, 0.0, 1.0), z_lo).trim_by_plane((0.0, 0.0, -1.0), -z_hi)
    if not kernel.is_valid(body):
        raise LatticeBuildError(f"lattice union failed: {kernel.status_text(body)}")
    bodies = len(body.decompose())
    if bodies != 1:
        raise LatticeBuildError(f"lattice union has {bodies} bodies, expected 1")
    g_exp = expected_genus(geometry.layers, end_rings)
    if body.genus() != g_exp:
        raise LatticeBuildError(
            f"lattice genus {body.genus()} differs from the {g_exp} its loops imply "
            f"(layers {geometry.layers}, end_rings {end_rings})"
        )
    body, verts, faces = _float32_distinct(body)
    return LatticeMesh(body, verts, faces, geometry, t, end_rings, g_exp, strands, tess, rings,
                       ring_sides)


#: edges shorter than this are collapsed when two vertices would coincide in float32: 1e-5 mm
#: is 1/2500 of the Form 3's 25 um XY resolution, so the printed part cannot differ
FLOAT32_MERGE_MM = 1e-5


def _float32_distinct(body: kernel.Manifold
                      ) -> tuple[kernel.Manifold, np.ndarray, np.ndarray]:
    """The body's vertices (float64 mm) and faces, with no two vertices equal in float32.

    An STL stores float32 and readers merge equal positions: two distinct vertices there
    become a non-manifold edge after the round trip. The union leaves such a pair now and
    then where strands cross (d 1.25/1.75, 4 layers: 2 vertices 1e-7 mm apart);
    manifold's simplify collapses the edge between them and keeps the body manifold, moving
    no surface by more than FLOAT32_MERGE_MM. Only a body that needs it pays for it.
    """
    for attempt in range(2):
        verts, faces = kernel.arrays(body)
        n_unique = np.unique(verts.astype(np.float32), axis=0).shape[0]
        if n_unique == verts.shape[0]:
            return body, verts, faces
        if attempt == 0:
            genus = body.genus()
            # as_original: simplify keeps the seams between the union's input meshes, and
            # the short edge lies on such a seam (measured: no collapse up to 1e-3 mm without)
            body = kernel.simplified(body, FLOAT32_MERGE_MM)
            if not kernel.is_valid(body) or body.genus() != genus:
                break
    raise LatticeBuildError(
        f"{verts.shape[0] - n_unique} vertices coincide in float32 and merging them within "
        f"{FLOAT32_MERGE_MM:g} mm failed: the STL would not be manifold after a round trip")


# ---------------------------------------------------------------------------------------------
# The surface the solid finite elements mesh (dasper.model.solid takes it as arrays)


def refined_surface(manifold: kernel.Manifold,
                    mesh_size_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """A manifold's triangles with every edge split to at most mesh_size_mm (flat splits: the
    geometry is unchanged), so TetGen's quality refinement leaves no long surface edge. The
    split is dasper.cad.refine's, so the FE mesh does not change with manifold3d's release.

    Returns vertices (nv, 3) float mm and faces (nf, 3) int64, outward-wound.
    """
    if not mesh_size_mm > 0:
        raise ValueError(f"mesh_size_mm must be > 0 (got {mesh_size_mm!r})")
    return split_edges_to_length(*kernel.arrays(manifold), mesh_size_mm)


def solid_surface(geometry: LatticeGeometry, mesh_size_mm: float,
                  tolerance_mm: float = DEFAULT_TOLERANCE_MM,
                  end_rings: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The printed lattice's closed surface (end rings included), split to mesh_size_mm: what
    `dasper.model.solid.solid_stiffness_N_per_m` meshes (its `surface` argument).

    refuse_unprintable is off: the reference must reach the solid reference's design space
    (docs/solid.md; d up to 2.5 mm), beyond the printable range the CAD checks guard.
    """
    lattice = build_lattice(geometry, tolerance_mm, end_rings=end_rings,
                            refuse_unprintable=False)
    return refined_surface(lattice.manifold, mesh_size_mm)


# ---------------------------------------------------------------------------------------------
# The exact surface, for measuring the tessellation


def _strand_signed_distance(strand: Strand, pts: np.ndarray, iters: int = 8) -> np.ndarray:
    """Signed distance (mm, < 0 inside) from points to one strand's exact capped tube.

    The exact tube is the normal-section sweep {C(s) + r(s) n : n . T(s) = 0}; for a point the
    closest centreline parameter is found by Newton from the plan angle. The radial term
    |p - C(u*)| - r(u*) is exact on the surface and first-order exact near it.
    """
    R, c = strand.geometry.radius_mm, strand.pitch_mm
    chi, p0 = strand.chi, strand.phase
    ang = np.arctan2(pts[:, 1], pts[:, 0])
    u_z = pts[:, 2] / c
    # u with phase + chi u == ang (mod 2 pi), the branch nearest the height guess
    base = chi * (ang - p0)
    u = base + 2 * math.pi * np.rint((u_z - base) / (2 * math.pi))
    for _ in range(iters):
        phi = p0 + chi * u
        cph, sph = np.cos(phi), np.sin(phi)
        d = np.column_stack((pts[:, 0] - R * cph, pts[:, 1] - R * sph, pts[:, 2] - c * u))
        dc = np.column_stack((-R * chi * sph, R * chi * cph, np.full_like(u, c)))
        ddc = np.column_stack((-R * cph, -R * sph, np.zeros_like(u)))
        g1 = -np.einsum("ij,ij->i", d, dc)
        g2 = np.einsum("ij,ij->i", dc, dc) - np.einsum("ij,ij->i", d, ddc)
        u = u - g1 / np.where(g2 > 1e-12, g2, 1e-12)
    inside = (u > strand.u_start) & (u < strand.u_end)
    uc = np.clip(u, strand.u_start, strand.u_end)
    cpt = strand.centreline(uc)
    r = strand.radius_mm(uc)
    tube = np.linalg.norm(pts - cpt, axis=1) - r
    # the flat end caps: half-spaces beyond the end planes (outward positive)
    ends = np.array([strand.u_start, strand.u_end])
    ce = strand.centreline(ends)
    te = strand.frame(ends)[0]
    # an end plane matters only near its cap (elsewhere it would cut other turns)
    near = 2.0 * strand.max_radius_mm()
    b0 = np.where(np.linalg.norm(pts - ce[0], axis=1) < near, -(pts - ce[0]) @ te[0], -np.inf)
    b1 = np.where(np.linalg.norm(pts - ce[1], axis=1) < near, (pts - ce[1]) @ te[1], -np.inf)
    out = np.maximum(tube, np.maximum(b0, b1))
    if not np.all(inside):
        # foot point past an end: distance to the flat-capped cylinder end
        T, _, _ = strand.frame(uc)
        sgn = np.where(uc <= strand.u_start, -1.0, 1.0)
        rel = pts - cpt
        ax = sgn * np.einsum("ij,ij->i", rel, T)
        rad = np.linalg.norm(rel - (ax / sgn)[:, None] * T, axis=1)
        qx, qy = rad - r, ax
        capd = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(
            np.maximum(qx, qy), 0)
        out = np.where(inside, out, capd)
    return out


def _ring_signed_distance(ring: EndRing, pts: np.ndarray) -> np.ndarray:
    rho = np.hypot(pts[:, 0], pts[:, 1])
    rc = 0.5 * (ring.inner_radius_mm + ring.outer_radius_mm)
    hw = 0.5 * (ring.outer_radius_mm - ring.inner_radius_mm)
    qx = np.abs(rho - rc) - hw
    qy = np.abs(pts[:, 2] - ring.z_centre_mm) - 0.5 * ring.height_mm
    return np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)


def exact_signed_distance_mm(lattice: LatticeMesh, points: np.ndarray) -> np.ndarray:
    """Signed distance of points to the exact (untessellated) lattice, min over its parts.

    Exact outside the solid; inside it the union of part distances can only underestimate
    the depth, so |value| on mesh points is the deviation wherever one part's surface is
    nearest (everywhere but inside the reentrant creases where strands fuse).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    dist = np.full(pts.shape[0], np.inf)
    for s in lattice.strands:
        dist = np.minimum(dist, _strand_signed_distance(s, pts))
    for r in lattice.rings:
        dist = np.minimum(dist, _ring_signed_distance(r, pts))
    return np.maximum(dist, _cut_signed_distance(lattice, pts))


def _cut_signed_distance(lattice: LatticeMesh, pts: np.ndarray) -> np.ndarray:
    """The part is cut flat at its end planes (nothing reaches past a full-height collar)."""
    z_lo, z_hi = end_planes_mm(lattice.geometry, lattice.rings)
    return np.maximum(z_lo - pts[:, 2], pts[:, 2] - z_hi)


@dataclass(frozen=True)
class DeviationReport:
    """Distances between the mesh and the exact surface, mm."""

    max_mm: float  # over mesh points away from fused creases
    p999_mm: float
    rms_mm: float
    max_with_creases_mm: float  # over all mesh points, creases included
    samples: int


def measure_deviation(lattice: LatticeMesh, samples: int = 50_000, seed: int = 0,
                      crease_margin_mm: float | None = None) -> DeviationReport:
    """Sample the mesh (vertices, edge midpoints, face centres, random surface points) and
    measure the distance to the exact surface.

    Points within `crease_margin_mm` (default 2 x tolerance) of two parts at once lie where
    strands fuse: there the mesh's crease follows the intersection of two faceted surfaces and
    the union distance is not the distance to one surface; they are reported separately.
    """
    mesh = lattice.to_trimesh()
    rng = np.random.default_rng(seed)
    tri = mesh.triangles
    pick = rng.integers(0, tri.shape[0], samples)
    w = rng.dirichlet((1.0, 1.0, 1.0), samples)
    rand = np.einsum("ij,ijk->ik", w, tri[pick])
    edges = mesh.vertices[mesh.edges_unique].mean(axis=1)
    pts = np.vstack((mesh.vertices, edges, mesh.triangles_center, rand))
    per_part = [_strand_signed_distance(s, pts) for s in lattice.strands]
    per_part += [_ring_signed_distance(r, pts) for r in lattice.rings]
    stack = np.vstack(per_part)
    union = stack.min(axis=0)
    margin = 2.0 * lattice.tolerance_mm if crease_margin_mm is None else crease_margin_mm
    near = (np.abs(stack) < margin).sum(axis=0)
    cut = _cut_signed_distance(lattice, pts)
    union = np.maximum(union, cut)
    near = near + (np.abs(cut) < margin)
    dist = np.abs(union)
    clean = dist[near <= 1]
    return DeviationReport(
        max_mm=float(clean.max()),
        p999_mm=float(np.quantile(clean, 0.999)),
        rms_mm=float(np.sqrt(np.mean(clean**2))),
        max_with_creases_mm=float(dist.max()),
        samples=int(pts.shape[0]),
    )
