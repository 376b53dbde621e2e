"""Geometry queries on a triangle mesh, the measurements behind the printability checks
(cad/checks.py): the first hit along rays, voxels by winding number and the cells that hold
liquid, triangles that cross each other, edge and shell topology, minima that start in mid-air
and the 2-D convex hull. Lengths in the mesh's unit (mm for ours).

Methods (docs/geometry.md states their measured errors):
- wall thickness: a ray from each sampled surface point along the inward normal to the first
  exit (trimesh's `thickness(method='ray')` definition, cast here with a uniform grid of
  triangles and a vectorized Moller-Trumbore test, ~100x faster than trimesh without embree);
- cups: the part is voxelized by winding number along z columns; a 3D "priority flood" then
  finds the outside cells from which liquid cannot drain without rising (bottom-up union-find
  over the per-layer connected components). Cups smaller than the voxel pitch are not seen;
- self-intersection: triangle pairs that share no vertex and whose boxes meet in a uniform
  grid are tested exactly (edge against triangle); each crossing pair is given the depth one
  triangle reaches behind the other's plane.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, TypeAlias

import numpy as np

# scipy (ndimage, sparse.csgraph: ~0.3 s to import) loads in the functions that call it, so
# that importing the checks' result type (CheckResult) costs a design's main process nothing
if TYPE_CHECKING:
    import trimesh

#: what the checks read a mesh from (dasper.cad.exchange.read_surface, as_trimesh); only its
#: attributes are read here, so this module needs no trimesh import of its own
Mesh: TypeAlias = "trimesh.Trimesh"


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
    # cells one median edge wide: fewer triangles per tested cell than two edges wide (the
    # default before), not yet so many cells per ray step that the lookups dominate (measured:
    # benchmarks/bench_checks.py, identical hits)
    h = float(cell_mm or max(np.median(edge), 1e-6))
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
    # one contiguous array per coordinate ("columns"): the gathers and the hand-written cross
    # and dot products below avoid np.cross / einsum on (m, 3) gathers, the loop's main cost
    ax, ay, az = (np.ascontiguousarray(tri[:, 0, k]) for k in range(3))
    e1x, e1y, e1z = (np.ascontiguousarray(tri[:, 1, k] - tri[:, 0, k]) for k in range(3))
    e2x, e2y, e2z = (np.ascontiguousarray(tri[:, 2, k] - tri[:, 0, k]) for k in range(3))
    ox, oy, oz = (np.ascontiguousarray(o[:, k]) for k in range(3))
    dx, dy, dz = (np.ascontiguousarray(d[:, k]) for k in range(3))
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
        cells = _cell_keys(base[:, None, :] + corners[None, :, :]).reshape(-1)  # (m * 8,)
        pos = np.clip(np.searchsorted(ukeys, cells), 0, ukeys.size - 1)
        n_in = np.where(ukeys[pos] == cells, stop[pos] - start[pos], 0)
        total = int(n_in.sum())
        if total:
            ray = np.repeat(np.repeat(todo, 8), n_in)
            offs = np.arange(total) - np.repeat(np.cumsum(n_in) - n_in, n_in)
            fid = tid[np.repeat(start[pos], n_in) + offs]
            rdx, rdy, rdz = dx[ray], dy[ray], dz[ray]
            fx, fy, fz = e2x[fid], e2y[fid], e2z[fid]
            gx, gy, gz = e1x[fid], e1y[fid], e1z[fid]
            px, py, pz = rdy * fz - rdz * fy, rdz * fx - rdx * fz, rdx * fy - rdy * fx
            det = gx * px + gy * py + gz * pz
            ok = np.abs(det) > 1e-14
            inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
            sx_, sy_, sz_ = ox[ray] - ax[fid], oy[ray] - ay[fid], oz[ray] - az[fid]
            u = (sx_ * px + sy_ * py + sz_ * pz) * inv
            qx, qy, qz = sy_ * gz - sz_ * gy, sz_ * gx - sx_ * gz, sx_ * gy - sy_ * gx
            v = (rdx * qx + rdy * qy + rdz * qz) * inv
            t = (fx * qx + fy * qy + fz * qz) * inv
            # a hit a rounding beyond hi still counts: a face on a cell boundary plane can
            # fall outside the next piece's cells (seen: a collar face at z 1.4 mm missed with
            # 0.1 mm cells on numpy 1.26, t 2.8000000000000034 against hi 2.8)
            hit = ok & (u >= -1e-12) & (v >= -1e-12) & (u + v <= 1 + 1e-12) & (t > 1e-5) \
                & (t <= hi + 1e-9 * max(1.0, hi))
            if np.any(hit):
                np.minimum.at(best, ray[hit], t[hit])
        lo = hi
    return best


def edge_stats(mesh: Mesh) -> tuple[int, int]:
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


def components(mesh: Mesh) -> tuple[np.ndarray, int]:
    """Face labels of the edge-connected shells."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nf = len(mesh.faces)
    adj = mesh.face_adjacency
    if len(adj) == 0:
        return np.arange(nf), nf
    g = coo_matrix((np.ones(len(adj)), (adj[:, 0], adj[:, 1])), shape=(nf, nf))
    n, labels = connected_components(g, directed=False)
    return labels, n


def signed_volumes(mesh: Mesh, labels: np.ndarray, n: int) -> np.ndarray:
    tri = mesh.triangles
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    return np.bincount(labels, weights=vol, minlength=n)


def voxelize(mesh: Mesh, pitch: float, pad: int = 1) -> tuple[np.ndarray, np.ndarray]:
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
    from scipy import ndimage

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


def closed_cells(occupied: np.ndarray) -> np.ndarray:
    """Outside cells with no path to the grid's boundary at all: closed cavities (6-connected
    through the faces of the cells, as the flood of `trapped_cells`)."""
    from scipy import ndimage

    lab, _ = ndimage.label(~occupied)
    border = np.unique(np.concatenate([
        lab[0].ravel(), lab[-1].ravel(), lab[:, 0].ravel(), lab[:, -1].ravel(),
        lab[:, :, 0].ravel(), lab[:, :, -1].ravel()]))
    return (lab > 0) & ~np.isin(lab, border)


def cups(mesh: Mesh, pitch: float) -> tuple[float, float, float]:
    """(cup volume with nothing below, cup volume with the base sealed by the platform, the
    volume of closed cavities, which both include), mm^3."""
    occ, _ = voxelize(mesh, pitch, pad=1)
    own = trapped_cells(occ, bottom_open=True)
    # on the platform: drop the padding layer under the part so its base seals the bottom
    plat = trapped_cells(occ[:, :, 1:], bottom_open=False)
    cell = pitch**3
    return (float(own.sum() * cell), float(plat.sum() * cell),
            float(closed_cells(occ).sum() * cell))


def unsupported_minima(mesh: Mesh, z_base: float, tol: float) -> int:
    """Count plateaus of vertices lower than all their neighbours, above the base: regions that
    start in mid-air when the part is printed bottom-up (PreForm's "unsupported minima")."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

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


def _box_pairs(lo: np.ndarray, hi: np.ndarray, cell_mm: float,
               faces: np.ndarray) -> np.ndarray:
    """Index pairs (i < j) of triangles whose boxes overlap and that share no vertex, found
    among those that share a cell of a uniform grid (each pair once)."""
    lo_c = np.floor(lo / cell_mm).astype(np.int64)
    hi_c = np.floor(hi / cell_mm).astype(np.int64)
    span = hi_c - lo_c + 1
    cnt = span.prod(axis=1)
    tid = np.repeat(np.arange(lo.shape[0]), cnt)
    local = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    sx, sy = span[tid, 0], span[tid, 1]
    keys = _cell_keys(lo_c[tid] + np.column_stack((local % sx, (local // sx) % sy,
                                                   local // (sx * sy))))
    order = np.argsort(keys, kind="stable")
    keys, tid = keys[order], tid[order]
    _, start, size = np.unique(keys, return_index=True, return_counts=True)
    # all pairs within each cell: member a with each later member b of the same cell
    member = np.arange(keys.size) - np.repeat(start, size)  # position inside its cell
    later = np.repeat(size, size) - member - 1
    a = np.repeat(np.arange(keys.size), later)
    b = a + 1 + (np.arange(later.sum()) - np.repeat(np.cumsum(later) - later, later))
    i, j = tid[a], tid[b]
    # most candidates are boxes that only share a cell or neighbours around a shared vertex:
    # drop them, one axis (a 1-D gather) at a time, before the (sorting) de-duplication
    for k in range(3):
        lo_k, hi_k = np.ascontiguousarray(lo[:, k]), np.ascontiguousarray(hi[:, k])
        keep = (lo_k[i] <= hi_k[j]) & (lo_k[j] <= hi_k[i])
        i, j = i[keep], j[keep]
    # a shared vertex: nine comparisons of 1-D gathers (a (m, 3, 3) broadcast cost 3x more)
    corner = [np.ascontiguousarray(faces[:, k]) for k in range(3)]
    fj = [c[j] for c in corner]
    shared = np.zeros(i.size, dtype=bool)
    for c in corner:
        fi = c[i]
        shared |= (fi == fj[0]) | (fi == fj[1]) | (fi == fj[2])
    i, j = i[~shared], j[~shared]
    pair = np.unique(np.minimum(i, j) * lo.shape[0] + np.maximum(i, j))
    return np.column_stack((pair // lo.shape[0], pair % lo.shape[0]))


def _edges_cross(tri_a: np.ndarray, tri_b: np.ndarray) -> np.ndarray:
    """Whether an edge of each triangle in `tri_a` crosses the matching triangle of `tri_b`
    (strictly: both ends off its plane on opposite sides, the crossing point inside)."""
    n = np.cross(tri_b[:, 1] - tri_b[:, 0], tri_b[:, 2] - tri_b[:, 0])
    s = np.einsum("ijk,ik->ij", tri_a - tri_b[:, None, 0], n)  # (m, 3) signed, x |n|
    hit = np.zeros(len(tri_a), bool)
    for e0, e1 in ((0, 1), (1, 2), (2, 0)):
        s0, s1 = s[:, e0], s[:, e1]
        cross = s0 * s1 < 0
        t = np.where(cross, s0 / np.where(cross, s0 - s1, 1.0), 0.0)
        x = tri_a[:, e0] + t[:, None] * (tri_a[:, e1] - tri_a[:, e0])
        # inside: x on the inner side of all three edges of b (same sense as n)
        inside = cross.copy()
        for k in range(3):
            p, q = tri_b[:, k], tri_b[:, (k + 1) % 3]
            inside &= np.einsum("ij,ij->i", np.cross(q - p, x - p), n) >= 0
        hit |= inside
    return hit


def self_intersections(mesh: Mesh) -> tuple[int, float]:
    """(faces that cross another face, deepest crossing in mm).

    Candidate pairs share a cell of a grid as fine as the typical triangle and no vertex (faces
    around a shared vertex meet by construction); their boxes must overlap; then two triangles
    cross when an edge of one passes through the other. The depth of a crossing pair is how far
    the shallower of the two reaches behind the other's plane: the size of the overlap a
    slicer sees (float32 rounding at a fused joint gives ~1e-6 mm).
    """
    tri = np.asarray(mesh.triangles, dtype=float)
    faces = np.asarray(mesh.faces)
    if len(tri) < 2:
        return 0, 0.0
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    # cells as large as the typical triangle's box: fewer cells per triangle than smaller
    # ones, fewer pairs per cell than larger ones (measured fastest on the lattice)
    cell = max(float(np.median(np.max(hi - lo, axis=1))), 1e-6)
    pairs = _box_pairs(lo, hi, cell, faces)
    i, j = pairs[:, 0], pairs[:, 1]
    if i.size == 0:
        return 0, 0.0
    a, b = tri[i], tri[j]
    crossing = _edges_cross(a, b) | _edges_cross(b, a)
    i, j = i[crossing], j[crossing]
    if i.size == 0:
        return 0, 0.0
    nrm = mesh.face_normals
    # depth of a behind b's plane (b's outward normal), and of b behind a's
    da = -np.einsum("ijk,ik->ij", tri[i] - tri[j][:, None, 0], nrm[j]).min(axis=1)
    db = -np.einsum("ijk,ik->ij", tri[j] - tri[i][:, None, 0], nrm[i]).min(axis=1)
    depth = np.minimum(np.maximum(da, 0.0), np.maximum(db, 0.0))
    depth = np.maximum(depth, 0.0)
    return int(np.unique(np.concatenate((i, j))).size), float(depth.max())


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Corners (k, 2) of the convex hull of 2-D points, counter-clockwise, without collinear
    points (Andrew's monotone chain; scipy.spatial's Qhull costs ~0.1 s to import, more than
    the check). Fewer than 3 corners: the points span no area."""
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)  # sorted by x, y
    if len(pts) < 3:
        return pts

    def chain(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])
