"""Printability checks on any triangle mesh (ours or a user's STL): topology, build volume,
wall thickness, overhangs and standing, cups, resin volume; each with its limit and source.

Methods (docs/geometry.md states their measured errors):
- wall thickness: a ray from each sampled surface point along the inward normal to the first
  exit (trimesh's `thickness(method='ray')` definition, cast here with a k-d tree of triangle
  centroids and a vectorized Moller-Trumbore test, ~100x faster than trimesh without embree);
- cups: the part is voxelized by winding number along z columns; a 3D "priority flood" then
  finds the outside cells from which liquid cannot drain without rising (bottom-up union-find
  over the per-layer connected components). Cups smaller than the voxel pitch are not seen.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import trimesh
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError

from model.constants import DEFAULT_RESIN, FORM3, PRINT_CHECKS, RESINS, STRANDS, PrinterLimits
from model.geometry import LatticeGeometry

PASS, WARN, FAIL = "pass", "warn", "fail"


@dataclass(frozen=True)
class CheckResult:
    """One check: its status, the measured value, the limit it was held to and its source."""

    name: str
    status: str  # "pass" | "warn" | "fail"
    value: float | None
    limit: float | None
    unit: str
    source: str
    detail: str = ""

    def __post_init__(self) -> None:
        if self.status not in (PASS, WARN, FAIL):
            raise ValueError(f"status must be pass, warn or fail (got {self.status!r})")

    def to_dict(self) -> dict:
        return asdict(self)


def slit_check(geometry: LatticeGeometry) -> CheckResult:
    """The narrowest slit between adjacent layers, h - d / cos(alpha), against the 0.5 mm
    closing-hole rule: a design-time check, as no mesh check can tell a slit from the notch
    at a joint. cad.lattice.check_printable refuses slits below the laser spot (the strands
    would merge); between that and STRANDS.min_slit_mm the part prints but may fuse in places,
    and the lattice is closer to a slotted tube than to slender beams: a warning."""
    slit = geometry.slit_mm()
    limit = STRANDS.min_slit_mm.value
    height = max(geometry.d1_mm, geometry.d2_mm) / math.cos(math.radians(geometry.alpha_deg))
    return CheckResult(
        name="slit between layers", status=PASS if slit >= limit else WARN, value=slit,
        limit=limit, unit="mm",
        source=f"model.constants.STRANDS.min_slit_mm {STRANDS.min_slit_mm.source}",
        detail=f"h {geometry.layer_spacing_mm:.3g} mm less the strand height "
        f"d / cos(alpha) {height:.3g} mm",
    )


def worst_status(results: list[CheckResult]) -> str:
    order = {PASS: 0, WARN: 1, FAIL: 2}
    return max((r.status for r in results), key=order.__getitem__, default=PASS)


# ---------------------------------------------------------------------------------------------
# geometry helpers


def _cell_keys(ijk: np.ndarray) -> np.ndarray:
    # 21 bits per axis: a grid of 2e6 cells per side is far beyond any printable part
    ijk = ijk + (1 << 20)
    return (ijk[..., 0] << 42) | (ijk[..., 1] << 21) | ijk[..., 2]


def first_hits(triangles: np.ndarray, origins: np.ndarray, directions: np.ndarray,
               max_length: float, cell_mm: float | None = None) -> np.ndarray:
    """Distance along each unit ray to the first triangle hit within `max_length` (inf if none).

    Triangles are binned in a uniform grid (each in every cell its bounding box touches); a ray
    is walked one cell length at a time and tested (Moller-Trumbore) only against the triangles
    of the <= 8 cells around that piece, so the cost follows the local triangle density.
    """
    tri = np.asarray(triangles, dtype=float)
    o = np.asarray(origins, dtype=float)
    d = np.asarray(directions, dtype=float)
    best = np.full(o.shape[0], np.inf)
    if tri.shape[0] == 0 or o.shape[0] == 0:
        return best
    edge = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2)
    h = float(cell_mm or max(np.median(edge) * 2.0, 1e-6))
    lo_c = np.floor(tri.min(axis=1) / h).astype(np.int64)
    hi_c = np.floor(tri.max(axis=1) / h).astype(np.int64)
    span = hi_c - lo_c + 1
    cnt = span.prod(axis=1)
    tid = np.repeat(np.arange(tri.shape[0]), cnt)
    local = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    sx, sy = span[tid, 0], span[tid, 1]
    ijk = lo_c[tid] + np.column_stack((local % sx, (local // sx) % sy, local // (sx * sy)))
    keys = _cell_keys(ijk)
    order = np.argsort(keys, kind="stable")
    keys, tid = keys[order], tid[order]
    ukeys, start = np.unique(keys, return_index=True)
    stop = np.append(start[1:], keys.size)
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    corners = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])

    lo = 0.0
    while lo < max_length:
        hi = min(lo + h, max_length)
        todo = np.flatnonzero(best > hi)
        if todo.size == 0:
            break
        pa = o[todo] + d[todo] * lo
        pb = o[todo] + d[todo] * hi
        base = np.floor(np.minimum(pa, pb) / h).astype(np.int64)
        cells = _cell_keys(base[:, None, :] + corners[None, :, :])  # (m, 8)
        pos = np.searchsorted(ukeys, cells)
        pos = np.clip(pos, 0, ukeys.size - 1)
        found = ukeys[pos] == cells
        n_in = np.where(found, stop[pos] - start[pos], 0)
        total = int(n_in.sum())
        if total:
            ray = np.repeat(np.repeat(todo, 8), n_in.reshape(-1))
            first = np.repeat(start[pos].reshape(-1), n_in.reshape(-1))
            offs = np.arange(total) - np.repeat(np.cumsum(n_in.reshape(-1)) - n_in.reshape(-1),
                                                n_in.reshape(-1))
            fid = tid[first + offs]
            dd, oo = d[ray], o[ray]
            p = np.cross(dd, e2[fid])
            det = np.einsum("ij,ij->i", e1[fid], p)
            ok = np.abs(det) > 1e-14
            inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
            s = oo - tri[fid, 0]
            u = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1[fid])
            v = np.einsum("ij,ij->i", dd, q) * inv
            t = np.einsum("ij,ij->i", e2[fid], q) * inv
            hit = ok & (u >= -1e-12) & (v >= -1e-12) & (u + v <= 1 + 1e-12) & (t > 1e-5) \
                & (t <= hi)
            if np.any(hit):
                np.minimum.at(best, ray[hit], t[hit])
        lo = hi
    return best


def _edge_stats(mesh: trimesh.Trimesh) -> tuple[int, int]:
    """(edges not shared by exactly two faces, edges traversed twice in the same direction)."""
    nv = max(len(mesh.vertices), 1)
    f = np.asarray(mesh.faces, dtype=np.int64)
    a = f.reshape(-1)
    b = np.roll(f, -1, axis=1).reshape(-1)
    und = np.minimum(a, b) * nv + np.maximum(a, b)
    _, cnt = np.unique(und, return_counts=True)
    bad_edges = int(np.sum(cnt != 2))
    _, dcnt = np.unique(a * nv + b, return_counts=True)
    same_dir = int(np.sum(dcnt > 1))
    return bad_edges, same_dir


def _components(mesh: trimesh.Trimesh) -> tuple[np.ndarray, int]:
    """Face labels of the edge-connected shells."""
    nf = len(mesh.faces)
    adj = mesh.face_adjacency
    if len(adj) == 0:
        return np.arange(nf), nf
    g = coo_matrix((np.ones(len(adj)), (adj[:, 0], adj[:, 1])), shape=(nf, nf))
    n, labels = connected_components(g, directed=False)
    return labels, n


def _signed_volumes(mesh: trimesh.Trimesh, labels: np.ndarray, n: int) -> np.ndarray:
    tri = mesh.triangles
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    return np.bincount(labels, weights=vol, minlength=n)


def voxelize(mesh: trimesh.Trimesh, pitch: float, pad: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Occupancy grid by winding number along z: a cell is solid when the faces crossed below
    its centre sum to a positive count (entering through down-facing faces, leaving through
    up-facing ones). Returns (occupancy (nx, ny, nz) bool, origin of cell (0,0,0) centre).

    The grid is offset by an irrational fraction of the pitch so column rays miss vertices and
    edges of axis-aligned meshes.
    """
    lo, hi = mesh.bounds
    jitter = np.array([0.5 + 1 / math.pi, 0.5 + 1 / math.e, 0.5]) * pitch * 1e-3
    origin = lo - pad * pitch + jitter
    shape = np.ceil((hi - origin) / pitch).astype(int) + pad + 1
    nx, ny, nz = (int(s) for s in shape)
    tri = mesh.triangles
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    keep = np.abs(nrm[:, 2]) > 1e-14
    tri, nz_sign = tri[keep], np.sign(nrm[keep, 2])
    tmin = tri[:, :, :2].min(axis=1)
    tmax = tri[:, :, :2].max(axis=1)
    i0 = np.ceil((tmin - origin[:2]) / pitch).astype(int)
    i1 = np.floor((tmax - origin[:2]) / pitch).astype(int)
    ni = np.maximum(i1[:, 0] - i0[:, 0] + 1, 0)
    nj = np.maximum(i1[:, 1] - i0[:, 1] + 1, 0)
    delta = np.zeros((nx, ny, nz + 1), dtype=np.int32)
    total = ni * nj
    # process in chunks of candidate (triangle, column) pairs to bound memory
    order = np.cumsum(total)
    start = 0
    limit = 4_000_000
    while start < len(tri):
        base = order[start - 1] if start > 0 else 0
        stop = int(np.searchsorted(order, base + limit, side="right"))
        stop = max(stop, start + 1)
        sl = slice(start, stop)
        cnt = total[sl]
        if cnt.sum() > 0:
            t_idx = np.repeat(np.arange(start, stop), cnt)
            local = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
            nj_t = nj[t_idx]
            ci = i0[t_idx, 0] + local // np.maximum(nj_t, 1)
            cj = i0[t_idx, 1] + local % np.maximum(nj_t, 1)
            px = origin[0] + ci * pitch
            py = origin[1] + cj * pitch
            a, b, c = tri[t_idx, 0], tri[t_idx, 1], tri[t_idx, 2]
            den = ((b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0])
                   + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1]))
            w0 = ((b[:, 1] - c[:, 1]) * (px - c[:, 0]) + (c[:, 0] - b[:, 0]) * (py - c[:, 1])) / den
            w1 = ((c[:, 1] - a[:, 1]) * (px - c[:, 0]) + (a[:, 0] - c[:, 0]) * (py - c[:, 1])) / den
            w2 = 1.0 - w0 - w1
            inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
            z = w0 * a[:, 2] + w1 * b[:, 2] + w2 * c[:, 2]
            kk = np.clip(np.ceil((z - origin[2]) / pitch).astype(int), 0, nz)
            sgn = -nz_sign[t_idx]  # crossing a down-facing face going up: entering
            m = inside
            np.add.at(delta, (ci[m], cj[m], kk[m]), sgn[m].astype(np.int32))
        start = stop
    winding = np.cumsum(delta, axis=2)[:, :, :nz]
    return winding > 0, origin


def trapped_cells(occupied: np.ndarray, bottom_open: bool) -> np.ndarray:
    """Outside cells that hold liquid: no path to the grid's side (or open bottom) boundary
    that stays at or below the cell's own height.

    Union-find over per-layer 2D components, built bottom-up: a layer's component drains if it
    touches the side boundary or joins, through the cells below, a component that drains.
    """
    nx, ny, nz = occupied.shape
    parent: list[int] = []
    drains: list[bool] = []

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    trapped = np.zeros_like(occupied)
    prev_lab = None
    prev_off = 0
    structure = ndimage.generate_binary_structure(2, 1)
    for k in range(nz):
        free = ~occupied[:, :, k]
        lab, n = ndimage.label(free, structure)
        off = len(parent)
        parent.extend(range(off, off + n))
        edge = np.zeros((nx, ny), bool)
        edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = True
        touch = np.zeros(n + 1, bool)
        touch[lab[edge & free]] = True
        if k == 0 and bottom_open:
            touch[:] = True
        drains.extend(bool(x) for x in touch[1:])
        if prev_lab is not None:
            both = (lab > 0) & (prev_lab > 0)
            if np.any(both):
                key = np.unique(lab[both].astype(np.int64) * (nx * ny + 1) + prev_lab[both])
                for cur, below in zip(key // (nx * ny + 1), key % (nx * ny + 1), strict=True):
                    ra, rb = find(off + cur - 1), find(prev_off + below - 1)
                    if ra != rb:
                        parent[ra] = rb
                        drains[rb] = drains[rb] or drains[ra]
        roots = np.array([find(off + i) for i in range(n)], dtype=np.int64)
        dr = np.array([drains[r] for r in roots], dtype=bool)
        held = np.concatenate(([False], ~dr))
        trapped[:, :, k] = held[lab]
        prev_lab, prev_off = lab, off
    return trapped


def _cups(mesh: trimesh.Trimesh, pitch: float) -> tuple[float, float]:
    """(cup volume with nothing below, cup volume with the base sealed by the platform), mm^3."""
    occ, _ = voxelize(mesh, pitch, pad=1)
    own = trapped_cells(occ, bottom_open=True)
    # on the platform: drop the padding layer under the part so its base seals the bottom
    plat = trapped_cells(occ[:, :, 1:], bottom_open=False)
    cell = pitch**3
    return float(own.sum() * cell), float(plat.sum() * cell)


def _unsupported_minima(mesh: trimesh.Trimesh, z_base: float, tol: float) -> int:
    """Count plateaus of vertices lower than all their neighbours, above the base: regions that
    start in mid-air when the part is printed bottom-up (PreForm's "unsupported minima")."""
    v = mesh.vertices
    e = mesh.edges_unique
    if len(e) == 0:
        return 0
    z = v[:, 2]
    flat = np.abs(z[e[:, 0]] - z[e[:, 1]]) <= 1e-9
    nv = len(v)
    g = coo_matrix((np.ones(int(flat.sum())), (e[flat, 0], e[flat, 1])), shape=(nv, nv))
    n, lab = connected_components(g, directed=False)
    lower = np.zeros(n, bool)
    za, zb = z[e[:, 0]], z[e[:, 1]]
    la, lb = lab[e[:, 0]], lab[e[:, 1]]
    lower[la[zb < za - 1e-9]] = True
    lower[lb[za < zb - 1e-9]] = True
    zmin = np.full(n, np.inf)
    np.minimum.at(zmin, lab, z)
    used = np.zeros(n, bool)
    used[lab[np.unique(mesh.faces)]] = True
    # only where the surface faces down is a minimum unsupported; an upward-facing dimple (the
    # notch above a joint) rests on the material below it
    down = np.zeros(n, bool)
    np.logical_or.at(down, lab, mesh.vertex_normals[:, 2] < 0)
    minima = used & ~lower & down & (zmin > z_base + tol)
    return int(minima.sum())


# ---------------------------------------------------------------------------------------------


def check_mesh(
    mesh: trimesh.Trimesh,
    material: str = DEFAULT_RESIN,
    printer: PrinterLimits = FORM3,
    samples: int = 4000,
    seed: int = 0,
    voxel_pitch_mm: float | None = None,
) -> list[CheckResult]:
    """Run every printability check on a mesh in mm (z up, as it stands or is printed).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The part, vertices merged as a slicer would (see cad.export.load_mesh).
    material : str
        Key of model.constants.RESINS: the resin it is printed in.
    printer : PrinterLimits
        Build volume and design rules.
    samples : int
        Surface points for the wall-thickness rays.
    voxel_pitch_mm : float, mm, optional
        Cup-detection voxel size; default the larger of 0.2 mm and 1/200 of the largest extent.

    Returns
    -------
    list of CheckResult
    """
    if material not in RESINS:
        raise ValueError(f"material must be one of {', '.join(RESINS)} (got {material!r})")
    resin = RESINS[material]
    if len(mesh.faces) == 0:
        raise ValueError("mesh must have triangles (got none)")
    out: list[CheckResult] = []
    cm = "model.constants"

    bad_edges, same_dir = _edge_stats(mesh)
    out.append(CheckResult(
        "watertight", PASS if bad_edges == 0 else FAIL, bad_edges, 0, "edges",
        "[guide] a printable solid is closed: every edge shared by exactly two faces",
        "edges with other than two faces (holes, non-manifold)"))
    out.append(CheckResult(
        "consistent winding", PASS if same_dir == 0 else FAIL, same_dir, 0, "edges",
        "[guide] faces of a solid are all wound outward",
        "edges traversed twice in the same direction (flipped faces)"))

    labels, ncomp = _components(mesh)
    vols = _signed_volumes(mesh, labels, ncomp)
    scale = max(float(np.max(mesh.extents)), 1e-9)
    eps = 1e-9 * scale**3
    bodies = int(np.sum(vols > eps))
    voids = int(np.sum(vols < -eps))
    out.append(CheckResult(
        "one body", PASS if bodies == 1 else FAIL, bodies, 1, "bodies",
        "[choice] the lattice is one printed part; separate shells print as loose pieces",
        f"{ncomp} shells, {voids} with inward orientation (cavities or flipped shells)"))

    volume = float(vols.sum())
    closed = bad_edges == 0
    out.append(CheckResult(
        "positive volume", PASS if (closed and volume > eps) else FAIL, volume, 0.0, "mm3",
        "[guide] a closed outward-wound surface encloses positive volume",
        "" if closed else "not closed: the enclosed volume is undefined"))

    tri = mesh.triangles
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    deg_lim = PRINT_CHECKS.degenerate_area_mm2
    ndeg = int(np.sum(areas < deg_lim.value))
    out.append(CheckResult(
        "degenerate faces", PASS if ndeg == 0 else WARN, ndeg, 0, "faces",
        f"{cm}.PRINT_CHECKS.degenerate_area_mm2 {deg_lim.source}",
        f"faces with area below {deg_lim.value:g} mm2"))

    ext = np.asarray(mesh.extents, dtype=float)
    box = np.array([printer.build_x_mm.value, printer.build_y_mm.value,
                    printer.build_z_mm.value])
    as_is = bool(np.all(ext <= box))
    rotated = bool(np.all(np.sort(ext) <= np.sort(box)))
    status = PASS if as_is else (WARN if rotated else FAIL)
    out.append(CheckResult(
        "build volume", status, float(ext.max()), float(box.max()), "mm",
        f"{cm}.FORM3.build_*_mm {printer.build_z_mm.source}",
        f"extents {ext[0]:.2f} x {ext[1]:.2f} x {ext[2]:.2f} mm in {box[0]:g} x {box[1]:g} x "
        f"{box[2]:g} mm" + ("" if as_is else " (fits only rotated)" if rotated else "")))

    # wall thickness: inward rays from area-weighted surface samples
    rng = np.random.default_rng(seed)
    fn = mesh.face_normals
    good = areas >= deg_lim.value
    prob = np.where(good, areas, 0.0)
    pick = rng.choice(len(areas), size=samples, p=prob / prob.sum())
    w = rng.dirichlet((1.0, 1.0, 1.0), samples)
    pts = np.einsum("ij,ijk->ik", w, tri[pick])
    cap = PRINT_CHECKS.thickness_ray_cap_mm.value
    th = first_hits(tri, pts, -fn[pick], cap)
    hits = th[np.isfinite(th)]
    tmin = float(hits.min()) if hits.size else cap
    fail_lim = printer.supported_wall_mm
    warn_val = max(printer.unsupported_wall_mm.value, STRANDS.min_diameter_mm.value)
    status = FAIL if tmin < fail_lim.value else (WARN if tmin < warn_val else PASS)
    out.append(CheckResult(
        "wall thickness", status, tmin, fail_lim.value, "mm",
        f"{cm}.FORM3.supported_wall_mm {fail_lim.source}; warn below {warn_val:g} mm "
        f"(FORM3.unsupported_wall_mm, STRANDS.min_diameter_mm)",
        f"min over {samples} inward rays (1 % quantile "
        f"{np.quantile(hits, 0.01) if hits.size else cap:.3f} mm; "
        f"{int(np.sum(~np.isfinite(th)))} rays still inside after {cap:g} mm: thicker)"))

    # standing and overhangs, in the orientation given (z up)
    z = mesh.vertices[:, 2]
    zb = float(z.min())
    btol = PRINT_CHECKS.base_tolerance_mm.value
    fz = z[mesh.faces]
    base_face = (fn[:, 2] < -0.999) & np.all(fz <= zb + btol, axis=1)
    base_pts = mesh.vertices[np.unique(mesh.faces[base_face])][:, :2] if base_face.any() \
        else mesh.vertices[z <= zb + btol][:, :2]
    com = mesh.center_mass if closed and volume > eps else mesh.centroid
    margin = -np.inf
    try:
        hull = ConvexHull(base_pts)
        # signed distance of the centre of mass inside the footprint (hull facets a.x + b <= 0)
        margin = float(-np.max(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2]))
        foot = float(hull.volume)
    except (QhullError, ValueError):
        foot = 0.0
    out.append(CheckResult(
        "stands upright", PASS if margin > 0 else WARN, margin if np.isfinite(margin) else None,
        0.0, "mm", "[paper] the structure must stand on its own for single-step molding",
        f"centre of mass {'inside' if margin > 0 else 'outside'} the base footprint "
        f"({foot:.3g} mm2 at z = {zb:.3g} mm); value: distance inside its edge"))

    ang = printer.overhang_min_angle_deg
    over = (fn[:, 2] < -math.cos(math.radians(ang.value))) & ~base_face
    over_area = float(areas[over].sum())
    minima = _unsupported_minima(mesh, zb, btol)
    out.append(CheckResult(
        "overhangs", PASS if over_area == 0 and minima == 0 else WARN, over_area, 0.0, "mm2",
        f"{cm}.FORM3.overhang_min_angle_deg {ang.source}",
        f"down-facing area flatter than {ang.value:g} deg from level; {minima} unsupported "
        f"minima (islands that start in mid-air): print on supports"))

    # cups and trapped volumes
    cup_lim = PRINT_CHECKS.max_cup_volume_mm3
    if closed:
        pitch = voxel_pitch_mm or max(0.2, float(ext.max()) / 200.0)
        own, plat = _cups(mesh, pitch)
        out.append(CheckResult(
            "cups", FAIL if own > cup_lim.value else PASS, own, cup_lim.value, "mm3",
            f"{cm}.PRINT_CHECKS.max_cup_volume_mm3 {cup_lim.source}",
            f"pockets and closed cavities that hold liquid (voxels of {pitch:.3g} mm)"))
        out.append(CheckResult(
            "cups on the platform", WARN if plat > cup_lim.value else PASS, plat,
            cup_lim.value, "mm3", f"{cm}.PRINT_CHECKS.max_cup_volume_mm3 {cup_lim.source}",
            "liquid held when the base is sealed by the build platform or a mold seat: "
            "print on supports, or it seals and suctions"))
    else:
        out.append(CheckResult("cups", FAIL, None, cup_lim.value, "mm3",
                               f"{cm}.PRINT_CHECKS.max_cup_volume_mm3 {cup_lim.source}",
                               "not evaluated: the mesh is not closed"))

    ml = volume / 1000.0
    out.append(CheckResult(
        "resin volume", PASS if volume > 0 else FAIL, ml, None, "mL",
        f"{cm}.RESINS[{material!r}] density {resin.density_source}",
        f"{resin.name}: {ml * resin.density_kg_per_m3 / 1000.0:.3g} g "
        f"at {resin.density_kg_per_m3:g} kg/m3"))
    return out


def format_results(results: list[CheckResult]) -> str:
    """A fixed-width table of the checks for the terminal."""
    lines = [f"{'check':<22} {'status':<6} {'value':>12} {'limit':>10} unit"]
    for r in results:
        val = "-" if r.value is None else f"{r.value:.4g}"
        lim = "-" if r.limit is None else f"{r.limit:.4g}"
        lines.append(f"{r.name:<22} {r.status:<6} {val:>12} {lim:>10} {r.unit}")
        if r.detail:
            lines.append(f"{'':<22} {r.detail}")
    lines.append(f"overall: {worst_status(results)}")
    return "\n".join(lines)
