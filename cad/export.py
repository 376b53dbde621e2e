"""Write a triangle mesh for the printer: binary STL (millimetres by convention) or 3MF (unit
millimetre, design parameters as metadata), chosen by the file suffix; never a partial file.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import trimesh

SUFFIXES = (".stl", ".3mf")

_STL_DTYPE = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])

_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" '
    'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" '
    'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>"
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
    "</Relationships>"
)


def _face_normals(tri: np.ndarray) -> np.ndarray:
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def stl_bytes(vertices: np.ndarray, faces: np.ndarray, header: str = "") -> bytes:
    """Binary STL of a mesh in mm (STL carries no unit; the header says mm)."""
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    rec = np.zeros(tri.shape[0], dtype=_STL_DTYPE)
    rec["normal"] = _face_normals(tri)
    rec["v"] = tri
    head = (f"binary STL, units mm; {header}".encode("ascii", "replace") + b" " * 80)[:80]
    return head + np.uint32(tri.shape[0]).tobytes() + rec.tobytes()


def threemf_bytes(vertices: np.ndarray, faces: np.ndarray,
                  metadata: Mapping[str, str] | None = None) -> bytes:
    """3MF core-spec package, unit millimetre, with `metadata` as <metadata> entries."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    meta = "".join(
        f"<metadata name={quoteattr(str(k))}>{escape(str(val))}</metadata>"
        for k, val in (metadata or {}).items()
    )
    verts = "".join(f'<vertex x="{x:.7g}" y="{y:.7g}" z="{z:.7g}"/>' for x, y, z in v.tolist())
    tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in f.tolist())
    model = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<model unit="millimeter" xml:lang="en-US" '
        'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02" '
        'xmlns:dasper="https://example.invalid/dasper">'
        f"{meta}<resources><object id=\"1\" type=\"model\"><mesh><vertices>{verts}</vertices>"
        f"<triangles>{tris}</triangles></mesh></object></resources>"
        '<build><item objectid="1"/></build></model>'
    )
    import io

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=5) as z:
        z.writestr("[Content_Types].xml", _CONTENT_TYPES)
        z.writestr("_rels/.rels", _RELS)
        z.writestr("3D/3dmodel.model", model)
    return buf.getvalue()


def write_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write bytes to a temp file in the target directory, then rename over `path`."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        # mkstemp makes the file private; give it the permissions a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def export_mesh(path: str | os.PathLike, vertices: np.ndarray, faces: np.ndarray,
                metadata: Mapping[str, str] | None = None) -> Path:
    """Write a mesh (mm) as binary STL or 3MF by the suffix of `path`.

    Raises
    ------
    ValueError
        Unknown suffix or a directory that does not exist.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"output must end in .stl or .3mf (got {str(path)!r})")
    if not path.parent.exists():
        raise ValueError(f"output directory does not exist (got {str(path.parent)!r})")
    if suffix == ".stl":
        desc = " ".join(f"{k.split(':')[-1]}={v}" for k, v in (metadata or {}).items())
        data = stl_bytes(vertices, faces, desc)
    else:
        data = threemf_bytes(vertices, faces, metadata)
    return write_atomic(path, data)


def export_lattice(path: str | os.PathLike, lattice) -> Path:
    """Write a built `LatticeMesh` with its design parameters."""
    return export_mesh(path, lattice.vertices, lattice.faces, lattice.metadata())


def load_mesh(path: str | os.PathLike) -> trimesh.Trimesh:
    """Read an STL/3MF/OBJ/PLY as a printer would: exact-duplicate vertices merged, nothing else
    repaired (trimesh processing can hide or create defects).

    Raises
    ------
    ValueError
        Missing, unreadable or empty file, or no triangles in it.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"mesh file not found (got {str(path)!r})")
    try:
        loaded = trimesh.load(str(path), process=False, force="mesh")
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise ValueError(f"mesh file unreadable: {type(exc).__name__}: {exc} "
                         f"(got {str(path)!r})") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(f"mesh file holds no triangles (got {str(path)!r})")
    mesh = trimesh.Trimesh(loaded.vertices, loaded.faces, process=False)
    # merge only exactly coincident positions, as slicers do; no tolerance merging
    mesh.merge_vertices(digits_vertex=None)
    return mesh
