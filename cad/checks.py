"""Printability checks on any triangle mesh (ours or a user's STL): topology, self-intersection,
build volume, wall thickness, overhangs and standing, cups and closed cavities, resin volume;
each with its limit, which way the limit works and its source. One result type (`CheckResult`)
serves these and the mold's checks (molds/checks.py). `print_advice` turns a part's rows and its
resin's rules (dasper.model.constants.PRINT_RESINS) into how to print it: the one source of the
advice
of `dasper check` and of report.md's "Printing" section.

Adding a check: write a function of a `MeshContext` returning one `CheckResult` (or a list),
decorate it with `@mesh_check("its name")`; `check_mesh` runs every registered check in
registration order, and the report, the CLI table and report.json pick it up from there.

The geometry the checks measure with (rays, voxels, crossing triangles) is in
cad/mesh_queries.py, whose docstring gives the methods.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property

import numpy as np

from dasper.cad import mesh_queries
from dasper.cad.mesh_queries import Mesh
from dasper.model.constants import (
    DEFAULT_RESIN,
    FORM3,
    PRINT_CHECKS,
    PRINT_RESINS,
    STRANDS,
    PrinterLimits,
    ResinRules,
)
from dasper.model.geometry import LatticeGeometry


class Status(StrEnum):
    """Outcome of a check. A str, so `status == "fail"` and JSON keep working as before."""

    PASS = "pass"
    WARN = "warn"  # prints, but needs the user's attention (supports, orientation, a risk)
    FAIL = "fail"  # would not print or cast as designed



PASS, WARN, FAIL = Status.PASS, Status.WARN, Status.FAIL
_ORDER = {PASS: 0, WARN: 1, FAIL: 2}

#: how a row's value is held to its limit (CheckResult.comparison): the row passes when
#: `value <op> limit` holds, or, for WITHIN, when |value - limit| <= its tolerance
GE, LE, GT, EQ, WITHIN = ">=", "<=", ">", "==", "within"
COMPARISONS = (GE, LE, GT, EQ, WITHIN, "")


def rule_text(comparison: str, tolerance: float | None = None) -> str:
    """A row's comparison as the tables show it: ">=", "<=", ... or "within +-0.025"."""
    if comparison == WITHIN:
        return f"within +-{tolerance:.2g}" if tolerance is not None else WITHIN
    return comparison or "-"


@dataclass(frozen=True)
class CheckResult:
    """One check: its status, the measured value, the limit it was held to and its source.

    `axis` names what the value is measured along when that is not obvious ("x", "y", "z",
    "radial", ...); `detail` says what was measured and why it passed or not; `comparison`
    which way the limit works (GE: the value must be at least the limit, LE: at most, ...;
    WITHIN: within `tolerance` of it; "" for a row without a limit). `to_dict` gives the
    report.json row: the keys name, status, value, limit, unit, source (stable) plus detail,
    axis, passed (the key mold.json rows had before) and comparison, tolerance.
    """

    name: str
    status: Status
    value: float | None
    limit: float | None
    unit: str
    source: str
    detail: str = ""
    axis: str = ""
    comparison: str = ""
    tolerance: float | None = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "status", Status(self.status))
        except ValueError:
            raise ValueError(
                f"status must be pass, warn or fail (got {self.status!r})") from None
        if self.comparison not in COMPARISONS:
            raise ValueError(f"comparison must be one of {', '.join(COMPARISONS[:-1])} or "
                             f"empty (got {self.comparison!r})")

    @property
    def passed(self) -> bool:
        """Not a failure (a warning passes: the part prints, with care)."""
        return self.status is not FAIL

    def to_dict(self) -> dict:
        return {"name": self.name, "status": self.status.value, "value": self.value,
                "limit": self.limit, "unit": self.unit, "source": self.source,
                "detail": self.detail, "axis": self.axis, "passed": self.passed,
                "comparison": self.comparison, "tolerance": self.tolerance}


def worst_status(results: Iterable[CheckResult]) -> Status:
    return max((r.status for r in results), key=_ORDER.__getitem__, default=PASS)


def slit_check(geometry: LatticeGeometry) -> CheckResult:
    """The narrowest slit between adjacent layers, h - d / cos(alpha), against the 0.5 mm
    closing-hole rule: a design-time check, as no mesh check can tell a slit from the notch
    at a joint. dasper.cad.lattice.check_printable refuses slits below the laser spot (the strands
    would merge); between that and STRANDS.min_slit_mm the part prints but may fuse in places,
    and the lattice is closer to a slotted tube than to slender beams: a warning."""
    slit = geometry.slit_mm()
    limit = STRANDS.min_slit_mm.value
    height = max(geometry.d1_mm, geometry.d2_mm) / math.cos(math.radians(geometry.alpha_deg))
    return CheckResult(
        name="slit between layers", status=PASS if slit >= limit else WARN, value=slit,
        limit=limit, unit="mm",
        source=f"dasper.model.constants.STRANDS.min_slit_mm {STRANDS.min_slit_mm.source}",
        detail=f"h {geometry.layer_spacing_mm:.3g} mm less the strand height "
        f"d / cos(alpha) {height:.3g} mm", axis="z", comparison=GE,
    )


AXES = ("x", "y", "z")


def build_volume_check(name: str, extents_mm, printer: PrinterLimits = FORM3) -> CheckResult:
    """Whether a part of these extents (x, y, z as it stands) fits the build volume.

    The row names the binding axis: as it stands, the axis whose extent is nearest (or most
    over) its limit; when it fits only turned (longest extent on the tallest axis) a warning
    saying so; when no axis-aligned turn fits, the axis that cannot take its extent even sorted
    longest-to-tallest: a failure.
    """
    ext = np.asarray(extents_mm, dtype=float)
    box = np.array([printer.build_x_mm.value, printer.build_y_mm.value,
                    printer.build_z_mm.value])
    src = (f"dasper.model.constants.FORM3.build_x/y/z_mm {box[0]:g} x {box[1]:g} x {box[2]:g} mm "
           f"{printer.build_z_mm.source}")
    dims = f"extents {ext[0]:.2f} x {ext[1]:.2f} x {ext[2]:.2f} mm (x, y, z)"
    k = int(np.argmax(ext / box))
    if np.all(ext <= box):
        return CheckResult(name, PASS, float(ext[k]), float(box[k]), "mm", src,
                           f"{dims}; nearest its limit on {AXES[k]}", AXES[k], LE)
    e_sorted, b_order = np.sort(ext), np.argsort(box)
    if np.all(e_sorted <= box[b_order]):
        turned = ", ".join(f"{e:.1f} mm on {AXES[b]}" for e, b in zip(
            e_sorted, b_order, strict=True))
        return CheckResult(name, WARN, float(ext[k]), float(box[k]), "mm", src,
                           f"{dims}: over the {AXES[k]} limit as it stands; fits turned "
                           f"({turned})", AXES[k], LE)
    j = int(np.argmax(e_sorted / box[b_order]))
    return CheckResult(name, FAIL, float(e_sorted[j]), float(box[b_order[j]]), "mm", src,
                       f"{dims}: no axis-aligned orientation fits; even turned, "
                       f"{e_sorted[j]:.1f} mm exceeds the {AXES[b_order[j]]} limit",
                       AXES[b_order[j]], LE)


# ---------------------------------------------------------------------------------------------
# The registry: each check a small named function of the mesh's context


class MeshContext:
    """A mesh with its check settings, and the quantities several checks share (each computed
    once, on first use)."""

    def __init__(self, mesh: Mesh, material: str, printer: PrinterLimits,
                 samples: int, seed: int, voxel_pitch_mm: float | None) -> None:
        self.mesh, self.material, self.printer = mesh, material, printer
        self.samples, self.seed, self.voxel_pitch_mm = samples, seed, voxel_pitch_mm

    @property
    def rules(self) -> ResinRules:
        """The rules of the resin the part prints in (dasper.model.constants.PRINT_RESINS)."""
        return PRINT_RESINS[self.material]

    @cached_property
    def triangles(self) -> np.ndarray:
        return self.mesh.triangles

    @cached_property
    def areas(self) -> np.ndarray:
        t = self.triangles
        return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)

    @cached_property
    def edge_stats(self) -> tuple[int, int]:
        return mesh_queries.edge_stats(self.mesh)

    @property
    def closed(self) -> bool:
        return self.edge_stats[0] == 0

    @cached_property
    def shell_volumes(self) -> np.ndarray:
        labels, n = mesh_queries.components(self.mesh)
        return mesh_queries.signed_volumes(self.mesh, labels, n)

    @cached_property
    def extents(self) -> np.ndarray:
        return np.asarray(self.mesh.extents, dtype=float)

    @cached_property
    def volume_eps(self) -> float:
        # a shell smaller than 1e-9 of the bounding cube is round-off, not a body
        return 1e-9 * max(float(np.max(self.extents)), 1e-9) ** 3

    @property
    def volume(self) -> float:
        return float(self.shell_volumes.sum())

    @cached_property
    def base(self) -> tuple[float, np.ndarray]:
        """(lowest z, faces that form the flat base the part stands on)."""
        z = self.mesh.vertices[:, 2]
        zb = float(z.min())
        fz = z[self.mesh.faces]
        flat = (self.mesh.face_normals[:, 2] < -0.999) & np.all(
            fz <= zb + PRINT_CHECKS.base_tolerance_mm.value, axis=1)
        return zb, flat


MeshCheck = Callable[[MeshContext], "CheckResult | list[CheckResult]"]
#: every mesh check, by name, in the order check_mesh runs them and the report lists them
MESH_CHECKS: dict[str, MeshCheck] = {}


def mesh_check(name: str) -> Callable[[MeshCheck], MeshCheck]:
    """Register a check under `name` (the name of the row it returns first)."""
    def register(fn: MeshCheck) -> MeshCheck:
        if name in MESH_CHECKS:
            raise ValueError(f"a mesh check named {name!r} is already registered")
        MESH_CHECKS[name] = fn
        return fn
    return register


CM = "dasper.model.constants"


def _edge_rule(name: str, edges: int, rule: str, counted: str) -> CheckResult:
    """A topology rule no edge may break: fails on the first."""
    return CheckResult(name, PASS if edges == 0 else FAIL, edges, 0, "edges",
                       f"[guide] {rule}", counted, comparison=LE)


@mesh_check("watertight")
def watertight(c: MeshContext) -> CheckResult:
    return _edge_rule("watertight", c.edge_stats[0],
                      "a printable solid is closed: every edge shared by exactly two faces",
                      "edges with other than two faces (holes, non-manifold)")


@mesh_check("consistent winding")
def consistent_winding(c: MeshContext) -> CheckResult:
    return _edge_rule("consistent winding", c.edge_stats[1],
                      "faces of a solid are all wound outward",
                      "edges traversed twice in the same direction (flipped faces)")


@mesh_check("one body")
def one_body(c: MeshContext) -> CheckResult:
    vols = c.shell_volumes
    bodies = int(np.sum(vols > c.volume_eps))
    voids = int(np.sum(vols < -c.volume_eps))
    return CheckResult(
        "one body", PASS if bodies == 1 else FAIL, bodies, 1, "bodies",
        "[choice] each printed part is one piece; separate shells print as loose pieces",
        f"{len(vols)} shells, {voids} with inward orientation (cavities or flipped shells)",
        comparison=EQ)


@mesh_check("positive volume")
def positive_volume(c: MeshContext) -> CheckResult:
    ok = c.closed and c.volume > c.volume_eps
    return CheckResult(
        "positive volume", PASS if ok else FAIL, c.volume, 0.0, "mm3",
        "[guide] a closed outward-wound surface encloses positive volume",
        "" if c.closed else "not closed: the enclosed volume is undefined", comparison=GT)


@mesh_check("degenerate faces")
def degenerate_faces(c: MeshContext) -> CheckResult:
    lim = PRINT_CHECKS.degenerate_area_mm2
    n = int(np.sum(c.areas < lim.value))
    return CheckResult(
        "degenerate faces", PASS if n == 0 else WARN, n, 0, "faces",
        f"{CM}.PRINT_CHECKS.degenerate_area_mm2 {lim.source}",
        f"faces with area below {lim.value:g} mm2", comparison=LE)


@mesh_check("self-intersection")
def self_intersection(c: MeshContext) -> CheckResult:
    res = c.printer.xy_resolution_mm
    n, depth = mesh_queries.self_intersections(c.mesh)
    return CheckResult(
        "self-intersection", PASS if depth <= res.value else FAIL, depth, res.value, "mm",
        f"{CM}.FORM3.xy_resolution_mm {res.source}: a crossing shallower than the printer "
        "resolves cannot change the print (float32 rounding at fused joints: ~1e-6 mm); a "
        "deeper one is an overlap of surfaces the slicer must guess at",
        f"{n} faces cross another; value: the deepest crossing", comparison=LE)


@mesh_check("build volume")
def build_volume(c: MeshContext) -> CheckResult:
    return build_volume_check("build volume", c.extents, c.printer)


@mesh_check("wall thickness")
def wall_thickness(c: MeshContext) -> CheckResult:
    """Inward rays from area-weighted surface samples to the first exit."""
    rng = np.random.default_rng(c.seed)
    tri, areas, fn = c.triangles, c.areas, c.mesh.face_normals
    prob = np.where(areas >= PRINT_CHECKS.degenerate_area_mm2.value, areas, 0.0)
    pick = rng.choice(len(areas), size=c.samples, p=prob / prob.sum())
    w = rng.dirichlet((1.0, 1.0, 1.0), c.samples)
    pts = np.einsum("ij,ijk->ik", w, tri[pick])
    cap = PRINT_CHECKS.thickness_ray_cap_mm.value
    th = mesh_queries.first_hits(tri, pts, -fn[pick], cap)
    hits = th[np.isfinite(th)]
    tmin = float(hits.min()) if hits.size else cap
    fail_lim = c.printer.supported_wall_mm
    warn_val = max(c.printer.unsupported_wall_mm.value, STRANDS.min_diameter_mm.value)
    status = FAIL if tmin < fail_lim.value else (WARN if tmin < warn_val else PASS)
    q01 = np.quantile(hits, 0.01) if hits.size else cap
    return CheckResult(
        "wall thickness", status, tmin, fail_lim.value, "mm",
        f"{CM}.FORM3.supported_wall_mm {fail_lim.source}; warn below {warn_val:g} mm "
        f"(FORM3.unsupported_wall_mm, STRANDS.min_diameter_mm)",
        f"min over {c.samples} inward rays (1 % quantile {q01:.3f} mm; "
        f"{int(np.sum(~np.isfinite(th)))} rays still inside after {cap:g} mm: thicker)",
        "inward normal", GE)


@mesh_check("stands upright")
def stands_upright(c: MeshContext) -> CheckResult:
    """The centre of mass over the convex hull of the flat base, in the orientation given."""
    mesh = c.mesh
    zb, base_face = c.base
    btol = PRINT_CHECKS.base_tolerance_mm.value
    base_pts = mesh.vertices[np.unique(mesh.faces[base_face])][:, :2] if base_face.any() \
        else mesh.vertices[mesh.vertices[:, 2] <= zb + btol][:, :2]
    com = mesh.center_mass if c.closed and c.volume > c.volume_eps else mesh.centroid
    margin, foot = -np.inf, 0.0
    hull = mesh_queries.convex_hull_2d(base_pts)
    if len(hull) >= 3:
        # signed distance of the centre of mass inside the footprint: the least over the
        # hull's edges of its distance to the edge's line (inside: positive)
        edge = np.roll(hull, -1, axis=0) - hull
        inward = np.column_stack((-edge[:, 1], edge[:, 0])) / np.linalg.norm(
            edge, axis=1)[:, None]  # counter-clockwise hull: the left normal points in
        margin = float(np.min(np.einsum("ij,ij->i", com[:2] - hull, inward)))
        foot = float(0.5 * np.sum(hull[:, 0] * np.roll(hull[:, 1], -1)
                                  - np.roll(hull[:, 0], -1) * hull[:, 1]))
    return CheckResult(
        "stands upright", PASS if margin > 0 else WARN, margin if np.isfinite(margin) else None,
        0.0, "mm", "[paper] the structure must stand on its own for single-step molding",
        f"centre of mass {'inside' if margin > 0 else 'outside'} the base footprint "
        f"({foot:.3g} mm2 at z = {zb:.3g} mm); value: distance inside its edge", "xy", GT)


@mesh_check("overhangs")
def overhangs(c: MeshContext) -> list[CheckResult]:
    """The down-facing area flatter than the printer's self-supporting angle, and the
    islands that start in mid-air (a row each: print_advice reads both)."""
    ang = c.printer.overhang_min_angle_deg
    zb, base_face = c.base
    over = (c.mesh.face_normals[:, 2] < -math.cos(math.radians(ang.value))) & ~base_face
    area = float(c.areas[over].sum())
    minima = mesh_queries.unsupported_minima(c.mesh, zb, PRINT_CHECKS.base_tolerance_mm.value)
    return [
        CheckResult(
            "overhangs", PASS if area == 0 and minima == 0 else WARN, area, 0.0, "mm2",
            f"{CM}.FORM3.overhang_min_angle_deg {ang.source}",
            f"down-facing area flatter than {ang.value:g} deg from level, the base excluded; "
            f"{minima} unsupported minima (row 'unsupported minima')", "z (print direction)",
            LE),
        CheckResult(
            "unsupported minima", PASS if minima == 0 else WARN, minima, 0, "islands",
            "[guide] a region that starts in mid-air has nothing to be built on: it needs a "
            "support (PreForm's unsupported minima)",
            "down-facing vertex plateaus lower than all their neighbours, above the base: "
            "islands that start in mid-air", "z (print direction)", LE),
    ]


@mesh_check("cups")
def cups(c: MeshContext) -> list[CheckResult]:
    lim = PRINT_CHECKS.max_cup_volume_mm3
    src = f"{CM}.PRINT_CHECKS.max_cup_volume_mm3 {lim.source}"
    if not c.closed:
        return [CheckResult("cups", FAIL, None, lim.value, "mm3", src,
                            "not evaluated: the mesh is not closed", "z (print direction)",
                            LE)]
    pitch = c.voxel_pitch_mm or max(0.2, float(c.extents.max()) / 200.0)
    own, plat, closed = mesh_queries.cups(c.mesh, pitch)
    rules, key = c.rules, f"{CM}.PRINT_RESINS[{c.material!r}]"
    held = (f"pockets and closed cavities that hold liquid in the print orientation (voxels "
            f"of {pitch:.3g} mm), {closed:.3g} mm3 of it closed")
    if rules.rigid:
        status = FAIL if closed > lim.value else WARN if own > lim.value else PASS
        held += ("; in a rigid resin an open cup is a warning (harmless once washed out), a "
                 "closed cavity fails")
    else:
        status = FAIL if own > lim.value else PASS
        held += "; in a flexible resin a cup fails"
    on_platform = ("liquid held when the base is sealed by the build platform or a mold seat, "
                   "the cups above included: ")
    on_platform += ("printed flat, a rigid part holds it until it comes off the platform: "
                    "flush it out" if rules.flat_on_platform else
                    "print on supports, or it seals and suctions")
    return [
        CheckResult("cups", status, own, lim.value, "mm3",
                    f"{src}; {key}.cups_source {rules.cups_source}", held,
                    "z (print direction)", LE),
        CheckResult("cups on the platform", WARN if plat > lim.value else PASS, plat,
                    lim.value, "mm3", f"{src}; {key}.platform_source {rules.platform_source}",
                    on_platform, "z (print direction)", LE),
        CheckResult("closed cavities", FAIL if closed > lim.value else PASS, closed, lim.value,
                    "mm3", f"{src}; [guide] a cavity with no opening fills with resin that "
                    "never drains (in any resin): it needs a drain hole",
                    "voids with no opening to the outside", "", LE),
    ]


@mesh_check("resin volume")
def resin_volume(c: MeshContext) -> CheckResult:
    resin = c.rules
    ml = c.volume / 1000.0
    return CheckResult(
        "resin volume", PASS if c.volume > 0 else FAIL, ml, None, "mL",
        f"{CM}.PRINT_RESINS[{c.material!r}] density {resin.density_source}",
        f"{resin.name}: {ml * resin.density_kg_per_m3 / 1000.0:.3g} g "
        f"at {resin.density_kg_per_m3:g} kg/m3")


def check_mesh(
    mesh: Mesh,
    material: str = DEFAULT_RESIN,
    printer: PrinterLimits = FORM3,
    samples: int = 4000,
    seed: int = 0,
    voxel_pitch_mm: float | None = None,
    only: Iterable[str] | None = None,
) -> list[CheckResult]:
    """Run every registered printability check (MESH_CHECKS) on a mesh in mm (z up, as it
    stands or is printed).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The part, vertices merged as a slicer would and nothing else processed
        (dasper.cad.exchange.read_surface, as_trimesh).
    material : str
        Key of dasper.model.constants.PRINT_RESINS (the lattice resins of RESINS and the mold's
        grey-resin): the resin it is printed in, whose rules the cup checks apply.
    printer : PrinterLimits
        Build volume and design rules.
    samples : int
        Surface points for the wall-thickness rays.
    voxel_pitch_mm : float, mm, optional
        Cup-detection voxel size; default the larger of 0.2 mm and 1/200 of the largest extent.
    only : names of MESH_CHECKS, optional
        Run just these (default: all).

    Returns
    -------
    list of CheckResult
    """
    if material not in PRINT_RESINS:
        raise ValueError(f"material must be one of {', '.join(PRINT_RESINS)} (got "
                         f"{material!r})")
    if len(mesh.faces) == 0:
        raise ValueError("mesh must have triangles (got none)")
    names = list(MESH_CHECKS) if only is None else list(only)
    unknown = [n for n in names if n not in MESH_CHECKS]
    if unknown:
        raise ValueError(f"unknown check {unknown[0]!r}: one of {', '.join(MESH_CHECKS)}")
    ctx = MeshContext(mesh, material, printer, samples, seed, voxel_pitch_mm)
    out: list[CheckResult] = []
    for name in names:
        got = MESH_CHECKS[name](ctx)
        out.extend(got if isinstance(got, list) else [got])
    return out


def format_results(results: list[CheckResult], overall: bool = True) -> str:
    """A fixed-width table of the checks for the terminal; `rule` says how the value is held to
    the limit (value >= limit, value <= limit, ...; see CheckResult.comparison)."""
    rules = [rule_text(r.comparison, r.tolerance) for r in results]
    rw = max([4, *map(len, rules)])
    lines = [f"{'check':<22} {'status':<6} {'value':>12} {'rule':<{rw}} {'limit':>10} "
             f"{'unit':<7} axis"]
    for r, rule in zip(results, rules, strict=True):
        val = "-" if r.value is None else f"{r.value:.4g}"
        lim = "-" if r.limit is None else f"{r.limit:.4g}"
        lines.append(f"{r.name:<22} {r.status.value:<6} {val:>12} {rule:<{rw}} {lim:>10} "
                     f"{r.unit:<7} {r.axis}".rstrip())
        if r.detail:
            lines.append(f"{'':<22} {r.detail}")
    if overall:
        lines.append(f"overall: {worst_status(results).value}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# What to do in the slicer, from the checks: the one source of the advice `dasper check` prints
# for each part and report.md's "Printing" section gives


@dataclass(frozen=True)
class PrintAdvice:
    """How to print one part, decided from its check rows and its resin's rules
    (dasper.model.constants.PRINT_RESINS): on supports or flat on the platform, and what its
    overhangs and cups mean in this orientation, one sentence each in `lines`."""

    part: str
    resin: str  # key of PRINT_RESINS
    supports: bool
    lines: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"part": self.part, "resin": self.resin, "supports": self.supports,
                "advice": list(self.lines)}


def _mm(v: float) -> str:
    return f"{v:.3g}"


def print_advice(part: str, results: Iterable[CheckResult],
                 material: str = DEFAULT_RESIN) -> PrintAdvice:
    """The printing advice for a part from its rows of `check_mesh` (in its print orientation)
    and the rules of its resin `material` (a key of PRINT_RESINS).

    Supports: a part prints flat on the platform when its resin allows it (ResinRules.
    flat_on_platform), it stands on a flat base ('stands upright') and no island starts in
    mid-air ('unsupported minima'); else on supports. Cups: where it prints (raised: 'cups';
    flat: 'cups on the platform'), a closed cavity needs a drain hole in any resin, an open
    cup must go in a flexible part and is harmless, once washed out, in a rigid one.
    """
    if material not in PRINT_RESINS:
        raise ValueError(f"material must be one of {', '.join(PRINT_RESINS)} (got "
                         f"{material!r})")
    rules = PRINT_RESINS[material]
    r = {row.name: row for row in results}

    def value(name: str) -> float:
        row = r.get(name)
        return float(row.value) if row is not None and row.value is not None else 0.0

    lim = PRINT_CHECKS.max_cup_volume_mm3.value
    minima = int(value("unsupported minima"))
    stands = "stands upright" not in r or r["stands upright"].status is PASS
    supports = minima > 0 or not rules.flat_on_platform or not stands
    lines = []
    if supports:
        why = []
        if not rules.flat_on_platform:
            why.append(f"{rules.name} parts print raised on supports (the resin's rule: a soft "
                       "first layer squashes on the platform, a base sealed on it suctions)")
        if minima:
            islands = "1 island starts" if minima == 1 else f"{minima} islands start"
            why.append(f"{islands} in mid-air (check 'unsupported minima')")
        if not stands:
            why.append("it does not stand on a flat base (check 'stands upright')")
        lines.append("Supports: print it raised on supports (PreForm: auto-generate, raft on): "
                     + "; ".join(why) + ".")
    else:
        lines.append(f"Supports: none; it prints flat on the platform as placed: {rules.name} "
                     "parts with a flat base may (the resin's rule), it stands on its base and "
                     "no island starts in mid-air (checks 'stands upright', 'unsupported "
                     "minima').")
    area = value("overhangs")
    ang = FORM3.overhang_min_angle_deg.value
    if "overhangs" in r and area > 0:
        if supports:
            lines.append(f"Overhangs: {_mm(area)} mm2 of its surface faces down flatter than "
                         f"{ang:g} deg from level (check 'overhangs'): give it support touch "
                         "points.")
        else:
            lines.append(f"Overhangs: {_mm(area)} mm2 of its surface faces down flatter than "
                         f"{ang:g} deg from level (check 'overhangs'); all of it grows sideways "
                         "out of the part "
                         "(no island starts in mid-air), so it prints without supports, maybe "
                         "rougher there: look at it in PreForm's layer view.")
    if "cups" not in r or r["cups"].value is None:
        lines.append("Cups: not evaluated (check 'cups').")
        return PrintAdvice(part, material, supports, tuple(lines))
    own, plat, closed = value("cups"), value("cups on the platform"), value("closed cavities")
    said = False
    if closed > lim:
        lines.append(f"Drain: {_mm(closed)} mm3 is sealed inside the part (check 'closed "
                     "cavities'): it fills with resin that never drains; add a drain hole "
                     "(dasper does not add one).")
        said = True
    pockets = own - closed
    if pockets > lim:
        if rules.rigid:
            lines.append(f"Cups: {_mm(pockets)} mm3 of pockets open toward the tank in this "
                         "orientation (check 'cups', a warning in a rigid resin): harmless in a "
                         "rigid part; its walls take the peel's suction and the pockets run "
                         "empty as the platform lifts the part out; wash them out.")
        else:
            lines.append(f"Cups: {_mm(pockets)} mm3 of pockets open toward the tank in this "
                         "orientation (check 'cups' fails in a flexible resin): the peel's "
                         "suction distorts a soft part; vent them or turn the part (the checks "
                         "hold for this orientation only).")
        said = True
    sealed = plat - own
    if sealed > lim and not supports:
        lines.append(f"On the platform: it seals {_mm(sealed)} mm3 under the base (check 'cups "
                     "on the platform'), held until the part comes off the platform: "
                     "harmless in a rigid part; flush it out (IPA from a syringe) before "
                     "post-curing, so that none cures inside.")
        said = True
    elif sealed > lim:
        lines.append(f"On the platform it would seal {_mm(sealed)} mm3 under the base (check "
                     "'cups on the platform'): a suction cup on every peel that traps uncured "
                     "resin. Raised on supports it is open below and drains; if it must sit on "
                     "the platform, cut drain holes through the wall that seals it (dasper does "
                     "not add them).")
        said = True
    if not said:
        lines.append("Cups: none in this orientation (checks 'cups', 'cups on the platform', "
                     "'closed cavities').")
    return PrintAdvice(part, material, supports, tuple(lines))
