"""Flat edge splitting of a closed triangle surface: every edge cut to at most a length, the
geometry unchanged, for the solid finite-element mesher.

This is dasper's own and not manifold3d's `refine_to_length`, because the FE mesh must not
change with the geometry library's release: manifold3d 4.0 re-triangulates refined faces
differently from 3.x (3290 against 3356 vertices on the 2-layer test lattice at 0.4 mm) and
TetGen then failed inside `split_subface` on the new surface. Longest-edge style bisection
keeps the triangles' shape instead: an edge longer than the limit is halved at its midpoint
in both faces that share it (so the surface stays conforming and watertight), and each face is
re-cut by the standard patterns for one, two or three halved edges. Angles stay bounded below
by a fixed fraction of the input's, which is what TetGen's quality refinement needs.
"""

from __future__ import annotations

import numpy as np

#: a guard: each pass halves every long edge, so 2**40 times the limit is never reached
MAX_PASSES = 40


def _edge_ids(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges (ne, 2) and, per face, the ids of edges (v0 v1, v1 v2, v2 v0)."""
    directed = faces[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)
    edges, inverse = np.unique(np.sort(directed, axis=1), axis=0, return_inverse=True)
    return edges, inverse.reshape(-1, 3)


def split_edges_to_length(vertices: np.ndarray, faces: np.ndarray, max_edge_mm: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """The surface with every edge at most `max_edge_mm` long, by midpoint bisection.

    Parameters
    ----------
    vertices : (nv, 3) float, mm
    faces : (nf, 3) int, outward-wound (the winding is kept)
    max_edge_mm : float, mm, > 0

    Returns
    -------
    vertices (nv', 3) float64 mm (the input's first, new midpoints after) and faces (nf', 3)
    int64. The union of the faces is the input surface exactly (up to the midpoints' rounding).
    """
    if not max_edge_mm > 0:
        raise ValueError(f"max_edge_mm must be > 0 (got {max_edge_mm!r})")
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    for _ in range(MAX_PASSES):
        edges, eid = _edge_ids(f)
        length = np.linalg.norm(v[edges[:, 1]] - v[edges[:, 0]], axis=1)
        long = length > max_edge_mm
        if not long.any():
            return v, f
        mid = np.full(len(edges), -1, dtype=np.int64)
        mid[long] = len(v) + np.arange(int(long.sum()))
        v = np.vstack([v, 0.5 * (v[edges[long, 0]] + v[edges[long, 1]])])
        f = _recut(v, f, mid[eid])
    raise RuntimeError(f"edge splitting did not reach {max_edge_mm:g} mm in {MAX_PASSES} passes")


def _recut(v: np.ndarray, f: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Faces re-cut where their edges have midpoints: m (nf, 3) holds, per face, the midpoint
    vertex of edge k (v_k v_k+1) or -1."""
    split = m >= 0
    count = split.sum(axis=1)
    out = [f[count == 0]]

    # three halved edges: four similar triangles
    s = count == 3
    a, b, c = f[s].T
    ab, bc, ca = m[s].T
    out += [np.column_stack(t) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]

    # one halved edge: roll it to position 0 (a b), then cut from the opposite corner
    s = count == 1
    r = np.argmax(split[s], axis=1)
    a, b, c = _rolled(f[s], r)
    ab = m[s][np.arange(len(r)), r]
    out += [np.column_stack((a, ab, c)), np.column_stack((ab, b, c))]

    # two halved edges: roll the whole one to position 2 (c a); the halved ones are a b and b c.
    # The corner triangle (ab, b, bc) is cut off; the quad a ab bc c is cut along its shorter
    # diagonal, which keeps the smallest angle larger
    s = count == 2
    r = (np.argmin(split[s], axis=1) + 1) % 3  # the whole edge at position 2 after rolling
    a, b, c = _rolled(f[s], r)
    mr = _rolled(m[s], r)
    ab, bc = mr[0], mr[1]
    out.append(np.column_stack((ab, b, bc)))
    short_a = (np.linalg.norm(v[a] - v[bc], axis=1) <= np.linalg.norm(v[ab] - v[c], axis=1))
    out.append(np.where(short_a[:, None], np.column_stack((a, ab, bc)),
                        np.column_stack((a, ab, c))))
    out.append(np.where(short_a[:, None], np.column_stack((a, bc, c)),
                        np.column_stack((ab, bc, c))))
    return np.vstack(out)


def _rolled(rows: np.ndarray, shift: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Columns of each row rolled left by its shift: (x_s, x_s+1, x_s+2), the cyclic order kept."""
    i = np.arange(len(rows))
    return (rows[i, shift % 3], rows[i, (shift + 1) % 3], rows[i, (shift + 2) % 3])
