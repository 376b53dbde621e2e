"""A triangle mesh with the derived quantities the printability checks read, in numpy alone.

`TriangleMesh` holds the attributes of `trimesh.Trimesh` that dasper.cad.checks and the mold's STL
round trip use, with trimesh's definitions (face normals, angle-weighted vertex normals, face
adjacency over edges shared by exactly two faces, the centre of mass by the same surface
integral), so a check gives the same value on either. Why not trimesh itself: importing it
costs ~0.4 s (scipy.spatial, networkx, PIL), a quarter of `dasper design` (issue 12);
trimesh stays the reader of OBJ/PLY files and is welcome as input to `check_mesh`.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np


def _unit_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit rows of v and which rows had a length (zero rows stay zero)."""
    # as trimesh.util.unitize computes it, so the results agree to the last bit
    norm = np.sqrt(np.dot(v * v, [1.0, 1.0, 1.0]))
    ok = norm > 1e-13  # trimesh's tol.zero: below it a row has no direction
    norm[ok] **= -1
    out = v * norm.reshape((-1, 1))
    out[~ok] = 0.0
    return out, ok


class TriangleMesh:
    """Vertices (n, 3) float64 mm and faces (m, 3) int64, used as given (nothing merged or
    repaired: read files with dasper.cad.exchange.read_surface, which merges as a slicer does)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        self.vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)

    @cached_property
    def triangles(self) -> np.ndarray:
        return self.vertices[self.faces]

    @cached_property
    def _cross(self) -> np.ndarray:
        t = self.triangles
        e = t[:, 1:, :] - t[:, :2, :]  # (v1 - v0, v2 - v1), as trimesh.triangles.cross
        return np.cross(e[:, 0], e[:, 1])

    @cached_property
    def face_normals(self) -> np.ndarray:
        """Unit normals by the right-hand rule; zero for a degenerate face."""
        return _unit_rows(self._cross)[0]

    @cached_property
    def area_faces(self) -> np.ndarray:
        return 0.5 * np.sqrt(np.einsum("ij,ij->i", self._cross, self._cross))

    @cached_property
    def face_angles(self) -> np.ndarray:
        """The corner angles (m, 3), rad; all zero on a face with a vanishing angle."""
        t = self.triangles
        u = _unit_rows(t[:, 1] - t[:, 0])[0]
        v = _unit_rows(t[:, 2] - t[:, 0])[0]
        w = _unit_rows(t[:, 2] - t[:, 1])[0]
        out = np.zeros((len(t), 3))
        out[:, 0] = np.arccos(np.clip(np.einsum("ij,ij->i", u, v), -1, 1))
        out[:, 1] = np.arccos(np.clip(np.einsum("ij,ij->i", -u, w), -1, 1))
        out[:, 2] = np.pi - out[:, 0] - out[:, 1]
        out[(out < 1e-8).any(axis=1), :] = 0.0
        return out

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """Unit vertex normals: the face normals around each vertex weighted by its corner
        angle in each face (Thuerrner & Wuethrich 1998, trimesh's default)."""
        fn = self.face_normals
        ok = np.einsum("ij,ij->i", fn, fn) > 0.5
        faces, fn, ang = self.faces[ok], fn[ok], self.face_angles[ok]
        summed = np.zeros((len(self.vertices), 3))
        for k in range(3):
            np.add.at(summed, faces[:, k], fn * ang[:, k, None])
        return _unit_rows(summed)[0]

    @cached_property
    def _edges_sorted(self) -> np.ndarray:
        # face-major: face i's edges (0, 1), (1, 2), (2, 0) are rows 3i..3i+2
        return np.sort(self.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)

    @cached_property
    def _edge_groups(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(unique sorted edges, index of each face edge's unique edge, count per unique)."""
        e = self._edges_sorted
        key = e[:, 0] * max(len(self.vertices), 1) + e[:, 1]
        _, first, inverse, count = np.unique(key, return_index=True, return_inverse=True,
                                             return_counts=True)
        return e[first], inverse, count

    @property
    def edges_unique(self) -> np.ndarray:
        return self._edge_groups[0]

    @cached_property
    def face_adjacency(self) -> np.ndarray:
        """(k, 2) faces that share an edge, over the edges shared by exactly two faces."""
        _, inverse, count = self._edge_groups
        edge_face = np.repeat(np.arange(len(self.faces)), 3)  # face edges are face-major
        shared = np.flatnonzero(count[inverse] == 2)
        order = shared[np.argsort(inverse[shared], kind="stable")]
        return edge_face[order].reshape(-1, 2)

    @property
    def bounds(self) -> np.ndarray:
        used = self.vertices[np.unique(self.faces)] if len(self.faces) else self.vertices
        return np.array([used.min(axis=0), used.max(axis=0)])

    @property
    def extents(self) -> np.ndarray:
        b = self.bounds
        return b[1] - b[0]

    @cached_property
    def _mass(self) -> tuple[float, np.ndarray]:
        """(volume, centre of mass) by the divergence theorem (trimesh.triangles.
        mass_properties: the same polynomial integrals about the same offset)."""
        tri = self.triangles
        if len(tri) == 0:
            return 0.0, np.zeros(3)
        sample = tri[:: len(tri) // 10 + 1].reshape((-1, 3))
        offset = (sample.min(axis=0) + sample.max(axis=0)) / 2.0
        tri = tri - offset
        e = tri[:, 1:, :] - tri[:, :2, :]
        crosses = np.cross(e[:, 0], e[:, 1])
        f1 = tri[:, 0, :] + tri[:, 1, :] + tri[:, 2, :]
        f2 = tri[:, 0, :] ** 2 + tri[:, 1, :] ** 2 + tri[:, 0, :] * tri[:, 1, :] \
            + tri[:, 2, :] * f1
        volume = float((crosses[:, 0] * f1[:, 0]).sum() / 6.0)
        first = np.ascontiguousarray((crosses * f2).T).sum(axis=1) / 24.0  # trimesh's order
        with np.errstate(divide="ignore", invalid="ignore"):
            return volume, first / volume + offset

    @property
    def volume(self) -> float:
        return self._mass[0]

    @property
    def center_mass(self) -> np.ndarray:
        return self._mass[1]

    @property
    def centroid(self) -> np.ndarray:
        """The area-weighted mean of the face centres."""
        centres = self.triangles.mean(axis=1)
        area = self.area_faces
        return np.average(centres, weights=area, axis=0) if area.sum() > 0 \
            else centres.mean(axis=0)

    @property
    def is_watertight(self) -> bool:
        """Every edge shared by exactly two faces."""
        return bool(len(self.faces)) and bool(np.all(self._edge_groups[2] == 2))

    @property
    def is_winding_consistent(self) -> bool:
        """No edge traversed twice in the same direction."""
        f = self.faces
        directed = np.column_stack((f.reshape(-1), np.roll(f, -1, axis=1).reshape(-1)))
        key = directed[:, 0] * max(len(self.vertices), 1) + directed[:, 1]
        return bool(np.unique(key).size == key.size)

    @property
    def is_volume(self) -> bool:
        """Closed, consistently wound, outward (trimesh's is_volume)."""
        return bool(self.is_watertight and self.is_winding_consistent
                    and np.isfinite(self.center_mass).all() and self.volume > 0.0)

    @property
    def body_count(self) -> int:
        """Connected pieces: vertices joined by edges (a lone vertex counts, as in trimesh)."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        e = self.edges_unique
        nv = len(self.vertices)
        g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(nv, nv))
        return int(connected_components(g, directed=False)[0])
