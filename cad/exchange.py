"""Files in and out, written once for the whole project: binary STL, 3MF (one part or a build
plate of parts), the plate packer, the atomic file and folder writes, and a mesh reader that
says in one line what is wrong with a file it cannot use.

3MF is written to the core specification (3MF Consortium, core 1.3): one `3D/3dmodel.model`
with unit millimeter, a Title, one named object per part (its mesh in the part's own
coordinates), one base material per resin, and one build item per part whose transform puts it
in its print orientation on the plate (lowest point at z = 0). lib3mf reads every file in its
strict mode (tests/test_exchange.py).
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import io
import json
import os
import re
import shutil
import socket
import sys
import tempfile
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from dasper.model.constants import FORM3, PrinterLimits

if TYPE_CHECKING:
    import trimesh

SUFFIXES = (".stl", ".3mf")

#: namespace of the project's own 3MF metadata (`dasper:d1_mm` ...): a URN names it without
#: pretending to be a web address
METADATA_NAMESPACE = "urn:dasper:3mf:metadata:1"
CORE_NAMESPACE = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"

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

#: display colours of the base materials, by resin slug (anything else: grey)
_COLOURS = {"flexible-resin": "#E8E4D8", "flexible-80a": "#2B2B2B", "grey-resin": "#8C8C8C"}


class MeshFileError(ValueError):
    """A mesh file that cannot be read or holds no usable solid (bad input: exit 2)."""


class OutputExistsError(ValueError):
    """The output folder exists (or another run wrote it meanwhile) and --force was not given."""


# ---------------------------------------------------------------------------------------------
# STL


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


_MAGIC = {b"\x89PNG": "a PNG image", b"\xff\xd8\xff": "a JPEG image", b"PK\x03\x04": "a zip "
          "archive (a 3MF? name it .3mf)", b"%PDF": "a PDF document", b"GIF8": "a GIF image"}
_ASCII_VERTEX = re.compile(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)")


def _stl_triangles(path: Path, data: bytes) -> np.ndarray:
    """(m, 3, 3) float32 corner positions of a binary or ASCII STL."""
    if len(data) >= 84:
        count = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if len(data) == 84 + 50 * count:
            return np.frombuffer(data, _STL_DTYPE, count, 84)["v"]
    if data.lstrip()[:5].lower() == b"solid" and b"facet" in data[:4096]:
        found = _ASCII_VERTEX.findall(data)
        facets = data.count(b"endfacet")
        if not found and not facets:
            raise MeshFileError(f"{path}: the ASCII STL holds no triangles")
        if not found or len(found) != 3 * facets:
            raise MeshFileError(f"{path}: not a valid ASCII STL ({len(found)} vertices for "
                                f"{facets} facets; each facet needs 3)")
        try:
            xyz = np.array(found, dtype=np.float64)
        except ValueError:
            bad = next(v for v in found if not all(_is_float(c) for c in v))
            text = b" ".join(bad).decode(errors="replace")
            raise MeshFileError(f"{path}: ASCII STL vertex {text!r} is not three numbers"
                                ) from None
        return xyz.reshape(-1, 3, 3)
    for magic, what in _MAGIC.items():
        if data.startswith(magic):
            raise MeshFileError(f"{path}: not an STL file: it is {what}")
    if len(data) < 84:
        raise MeshFileError(f"{path}: not an STL file: {len(data)} bytes, shorter than the "
                            "84-byte header of a binary STL")
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    raise MeshFileError(f"{path}: not a valid binary STL: its header announces {count} "
                        f"triangles ({84 + 50 * count} bytes) but the file has {len(data)} bytes "
                        "(truncated or not an STL)")


def _is_float(token: bytes) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def merge_exact(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a triangle soup, merging only exactly equal positions (as a slicer
    does: no tolerance, which could hide or create defects). -0.0 and 0.0 are one position."""
    corners = np.ascontiguousarray(np.asarray(triangles).reshape(-1, 3)) + 0.0
    rows = corners.view(np.dtype((np.void, corners.dtype.itemsize * 3))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return corners[first].astype(np.float64), inverse.reshape(-1, 3).astype(np.int64)


def read_mesh(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) mm, faces (m, 3)) of an STL (binary or ASCII, read here) or a 3MF, OBJ
    or PLY (read by trimesh), exact-duplicate vertices merged and nothing else repaired.

    Raises
    ------
    MeshFileError
        Missing or unreadable file, a file that is not the mesh its name says (the message
        names the file and what is wrong with it), no triangles, or a non-finite coordinate.
    """
    path = Path(path)
    if not path.is_file():
        raise MeshFileError(f"{path}: mesh file not found")
    if path.suffix.lower() == ".stl":
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise MeshFileError(f"{path}: cannot read the file: {exc.strerror}") from None
        tri = _stl_triangles(path, data)
        where = "triangle"
    else:
        import trimesh

        try:
            loaded = trimesh.load(str(path), process=False, force="mesh")
        except Exception as exc:  # trimesh raises many types for corrupt files
            raise MeshFileError(f"{path}: mesh file unreadable ({type(exc).__name__}: "
                                f"{' '.join(str(exc).split())})") from None
        if not isinstance(loaded, trimesh.Trimesh):
            raise MeshFileError(f"{path}: the file holds no triangles")
        tri = np.asarray(loaded.vertices, dtype=np.float64)[np.asarray(loaded.faces)]
        where = "triangle"
    if tri.shape[0] == 0:
        raise MeshFileError(f"{path}: the file holds no triangles")
    finite = np.isfinite(tri).reshape(tri.shape[0], -1).all(axis=1)
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        raise MeshFileError(f"{path}: {where} {bad} of {tri.shape[0]} has a non-finite vertex "
                            f"coordinate ({', '.join(f'{c:g}' for c in tri[bad].ravel())}); "
                            "a mesh needs finite positions in mm")
    return merge_exact(tri)


def as_trimesh(vertices: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """A trimesh.Trimesh of these vertices (n, 3) mm and faces (m, 3), used as given: nothing
    merged, dropped or reordered (trimesh's processing would merge vertices a slicer keeps
    apart and hide the open edges between them); merge exactly equal positions first, as
    `read_mesh` does."""
    # imported here: trimesh costs ~0.4 s to import, which `dasper solve` and the design's
    # stages before the checks need not pay
    import trimesh

    return trimesh.Trimesh(np.asarray(vertices, dtype=np.float64).reshape(-1, 3),
                           np.asarray(faces, dtype=np.int64).reshape(-1, 3),
                           process=False, validate=False)


def read_surface(path: str | os.PathLike) -> trimesh.Trimesh:
    """The mesh of a file as a printer reads it (`read_mesh`), as the checks read it (a
    trimesh.Trimesh, nothing processed)."""
    return as_trimesh(*read_mesh(path))


#: the same reader under the name its older callers use
load_mesh = read_surface


def stl_round_trip_surface(vertices: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """A mesh as a printer reads its STL: float32 vertices, exactly equal positions merged."""
    data = stl_bytes(vertices, faces)
    return as_trimesh(*merge_exact(_stl_triangles(Path("<in memory>"), data)))


# ---------------------------------------------------------------------------------------------
# parts and the build plate


def resin_slug(name: str) -> str:
    """A file-name form of a resin: 'Formlabs Grey Resin (Standard, rigid)' -> 'grey-resin'."""
    s = re.sub(r"\(.*?\)", "", name)
    s = re.sub(r"^\s*formlabs\s+", "", s, flags=re.IGNORECASE)
    return re.sub(r"[^a-z0-9]+", "-", s.lower()).strip("-") or "resin"


def plate_file_name(resin: str) -> str:
    """One plate per resin (a Form 3 prints one resin per job), named for its resin: the
    project's resin key where the name is one of dasper.model.constants.RESINS, else a slug of
    it."""
    from dasper.model.constants import RESINS

    key = next((k for k, m in RESINS.items() if m.name == resin), None)
    return f"plate_{key or resin_slug(resin)}.3mf"


@dataclass(frozen=True, eq=False)
class PrintPart:
    """A part to print: its mesh in its own coordinates (mm), the resin it is printed in and
    the rotation that turns it into its print orientation (z up on the printer)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    resin: str  # the resin's name, as the report and the 3MF base material show it
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    orientation: str = "as modelled"  # how it stands on the plate, in words

    def posed(self) -> np.ndarray:
        """Vertices in the print orientation (not yet placed)."""
        return np.asarray(self.vertices, dtype=np.float64) @ np.asarray(self.rotation).T


@dataclass(frozen=True, eq=False)
class PlateItem:
    """A part on the plate: plate position = rotation @ v + translation (mm)."""

    part: PrintPart
    rotation: np.ndarray
    translation: np.ndarray

    def plate_vertices(self) -> np.ndarray:
        v = np.asarray(self.part.vertices, dtype=np.float64)
        return v @ self.rotation.T + self.translation


@dataclass(frozen=True)
class Plate:
    """Parts packed on one build plate; `fits` whether they fit the printer's build volume."""

    items: tuple[PlateItem, ...]
    used_mm: tuple[float, float, float]
    fits: bool
    message: str

    @property
    def resins(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(i.part.resin for i in self.items))


_QUARTER_TURN_Z = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def pack_plate(parts: Sequence[PrintPart], gap_mm: float = 5.0,
               printer: PrinterLimits = FORM3) -> Plate:
    """Shelf-pack the parts, each in its print orientation with its long side along y, in rows
    along x from the plate corner, `gap_mm` apart; each part's lowest point at z = 0."""
    px, py, pz = (printer.build_x_mm.value, printer.build_y_mm.value, printer.build_z_mm.value)
    items = []
    x, y, row = gap_mm, gap_mm, 0.0
    hi = np.zeros(3)
    for part in parts:
        rot = np.asarray(part.rotation, dtype=np.float64)
        v = part.posed()
        lo_b, hi_b = v.min(axis=0), v.max(axis=0)
        dx, dy = hi_b[:2] - lo_b[:2]
        if dx > dy:  # long side along y: rows stay short
            rot = _QUARTER_TURN_Z @ rot
            v = v @ _QUARTER_TURN_Z.T
            lo_b, hi_b = v.min(axis=0), v.max(axis=0)
            dx, dy = dy, dx
        if x + dx > px - gap_mm and x > gap_mm:
            x, y, row = gap_mm, y + row + gap_mm, 0.0
        shift = np.array([x, y, 0.0]) - lo_b
        items.append(PlateItem(part, rot, shift))
        hi = np.maximum(hi, hi_b + shift)
        x += dx + gap_mm
        row = max(row, dy)
    fits = bool(hi[0] <= px and hi[1] <= py and hi[2] <= pz)
    resins = ", ".join(dict.fromkeys(p.resin for p in parts))
    msg = (f"{len(items)} parts ({resins}) on the {px:g} x {py:g} mm plate, "
           f"{hi[0]:.0f} x {hi[1]:.0f} x {hi[2]:.0f} mm used")
    if not fits:
        msg = (f"the parts ({resins}) do not fit one {printer.name} plate ({px:g} x {py:g} x "
               f"{pz:g} mm): they need {hi[0]:.0f} x {hi[1]:.0f} x {hi[2]:.0f} mm; print them "
               "one at a time from the STL files")
    return Plate(tuple(items), (float(hi[0]), float(hi[1]), float(hi[2])), fits, msg)


def centred_on_plate(part: PrintPart, printer: PrinterLimits = FORM3) -> Plate:
    """One part in its print orientation in the middle of the plate, lowest point at z = 0."""
    v = part.posed()
    lo_b, hi_b = v.min(axis=0), v.max(axis=0)
    centre = np.array([0.5 * printer.build_x_mm.value, 0.5 * printer.build_y_mm.value, 0.0])
    shift = centre - np.array([0.5 * (lo_b[0] + hi_b[0]), 0.5 * (lo_b[1] + hi_b[1]), lo_b[2]])
    ext = hi_b - lo_b
    box = np.array([printer.build_x_mm.value, printer.build_y_mm.value,
                    printer.build_z_mm.value])
    fits = bool(np.all(ext <= box))
    msg = (f"{part.name} ({part.resin}) in the middle of the plate, {ext[0]:.0f} x {ext[1]:.0f}"
           f" x {ext[2]:.0f} mm")
    return Plate((PlateItem(part, np.asarray(part.rotation, float), shift),),
                 (float(ext[0]), float(ext[1]), float(ext[2])), fits, msg)


# ---------------------------------------------------------------------------------------------
# 3MF


def _num(values: np.ndarray) -> list[str]:
    # 9 significant digits: a float32 position round-trips exactly (the STL's precision)
    return [f"{v:.9g}" for v in values]


#: metadata names the 3MF core specification defines without a namespace
_WELL_KNOWN = ("Title", "Designer", "Description", "Copyright", "LicenseTerms", "Rating",
               "CreationDate", "ModificationDate", "Application")


def threemf_bytes(plate: Plate, title: str, metadata: Mapping[str, str] | None = None) -> bytes:
    """A 3MF core package of the plate: unit millimeter, `title`, one named object per part
    with its resin as base material, one build item per part with its plate transform.

    `metadata` keys are well-known 3MF names (Description, Designer, ...) or `dasper:<key>`.
    """
    resins = list(plate.resins)
    meta = {"Title": title, "Application": "dasper", **(metadata or {})}
    for key in meta:
        if not (key in _WELL_KNOWN or (key.startswith("dasper:") and len(key) > 7)):
            raise ValueError(f"3MF metadata key {key!r}: only dasper:<name> or one of "
                             f"{', '.join(_WELL_KNOWN)} (the 3MF core names)")
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{CORE_NAMESPACE}" '
        f'xmlns:dasper="{METADATA_NAMESPACE}">'
    ]
    out += [f"<metadata name={quoteattr(str(k))}>{escape(str(v))}</metadata>"
            for k, v in meta.items()]
    out.append('<resources><basematerials id="1">')
    out += [f"<base name={quoteattr(r)} displaycolor=\"{_COLOURS.get(resin_slug(r), '#A0A0A0')}\"/>"
            for r in resins]
    out.append("</basematerials>")
    for i, item in enumerate(plate.items):
        p = item.part
        v = np.asarray(p.vertices, dtype=np.float64)
        f = np.asarray(p.faces, dtype=np.int64)
        out.append(f'<object id="{i + 2}" type="model" name={quoteattr(p.name)} pid="1" '
                   f'pindex="{resins.index(p.resin)}"><mesh><vertices>')
        out.append(('<vertex x="%.9g" y="%.9g" z="%.9g"/>' * len(v)) % tuple(v.ravel()))
        out.append("</vertices><triangles>")
        out.append(('<triangle v1="%d" v2="%d" v3="%d"/>' * len(f)) % tuple(f.ravel()))
        out.append("</triangles></mesh></object>")
    out.append("</resources><build>")
    for i, item in enumerate(plate.items):
        # 3MF transforms act on row vectors: p' = [x y z 1] M, so M's first three rows are the
        # rotation's columns and its last row the translation
        m = np.vstack([item.rotation.T, item.translation])
        out.append(f'<item objectid="{i + 2}" transform="{" ".join(_num(m.ravel()))}"/>')
    out.append("</build></model>")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=5) as z:
        z.writestr("[Content_Types].xml", _CONTENT_TYPES)
        z.writestr("_rels/.rels", _RELS)
        z.writestr("3D/3dmodel.model", "".join(out))
    return buf.getvalue()


@dataclass(frozen=True, eq=False)
class PlatePart:
    """A part read back from a 3MF plate: its object's name, the resin its base material names
    (None without one) and its mesh where the plate puts it (mm, print orientation)."""

    name: str
    resin: str | None
    mesh: trimesh.Trimesh


#: millimetres per unit of a 3MF model's `unit` attribute (core specification)
_UNIT_MM = {"micron": 1e-3, "millimeter": 1.0, "centimeter": 10.0, "inch": 25.4,
            "foot": 304.8, "meter": 1000.0}


def _transform(text: str | None, path: Path) -> np.ndarray:
    """A 3MF transform as a 4 x 3 matrix M: p' = [x y z 1] M (identity when absent)."""
    if text is None:
        return np.vstack([np.eye(3), np.zeros(3)])
    try:
        m = np.array([float(t) for t in text.split()], dtype=np.float64)
    except ValueError:
        m = np.zeros(0)
    if m.size != 12 or not np.all(np.isfinite(m)):
        raise MeshFileError(f"{path}: a 3MF transform must be 12 finite numbers (got {text!r})")
    return m.reshape(4, 3)


def read_plate(path: str | os.PathLike) -> list[PlatePart]:
    """The parts of a 3MF build plate, one per build item, each in its plate position (the
    item's transform, and those of its components, applied; exactly equal positions merged,
    as `read_mesh` does), named by its object and resinned by its base material.

    Raises
    ------
    MeshFileError
        Not a 3MF package, no model, a malformed model, a part with no triangles or a
        non-finite coordinate (the message names the file and what is wrong).
    """
    import xml.etree.ElementTree as ET

    path = Path(path)
    if not path.is_file():
        raise MeshFileError(f"{path}: mesh file not found")
    ns = "{" + CORE_NAMESPACE + "}"
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            model_name = next((n for n in names if n.lower() == "3d/3dmodel.model"),
                              next((n for n in names if n.lower().endswith(".model")), None))
            if model_name is None:
                raise MeshFileError(f"{path}: the 3MF package holds no 3D model")
            root = ET.fromstring(z.read(model_name))
    except (zipfile.BadZipFile, OSError) as exc:
        raise MeshFileError(f"{path}: not a 3MF package (a zip archive): "
                            f"{getattr(exc, 'strerror', None) or exc}") from None
    except ET.ParseError as exc:
        raise MeshFileError(f"{path}: the 3MF model is not well-formed XML ({exc})") from None
    scale = _UNIT_MM.get(root.get("unit", "millimeter"))
    if scale is None:
        raise MeshFileError(f"{path}: unknown 3MF unit {root.get('unit')!r}")
    materials = {g.get("id"): [b.get("name") for b in g.findall(f"{ns}base")]
                 for g in root.iter(f"{ns}basematerials")}
    objects = {o.get("id"): o for o in root.iter(f"{ns}object")}

    def triangles(obj_id: str | None, m: np.ndarray, depth: int = 0) -> list[np.ndarray]:
        obj = objects.get(obj_id)
        if obj is None or depth > 32:
            raise MeshFileError(f"{path}: a build item or component names object {obj_id!r}, "
                                "which the model does not define (or components nest in a loop)")
        out = []
        mesh = obj.find(f"{ns}mesh")
        if mesh is not None:
            try:
                v = np.array([[float(e.get(k, "nan")) for k in "xyz"]
                              for e in mesh.iter(f"{ns}vertex")], dtype=np.float64)
                f = np.array([[int(e.get(k, "-1")) for k in ("v1", "v2", "v3")]
                              for e in mesh.iter(f"{ns}triangle")], dtype=np.int64)
            except ValueError as exc:
                raise MeshFileError(f"{path}: object {obj.get('name') or obj_id}: a vertex or "
                                    f"triangle is not numbers ({exc})") from None
            if len(f):
                if v.ndim != 2 or f.min() < 0 or f.max() >= len(v):
                    raise MeshFileError(f"{path}: object {obj.get('name') or obj_id}: a "
                                        "triangle names a vertex that does not exist")
                out.append(v[f] @ m[:3] + m[3])
        for comp in obj.iter(f"{ns}component"):
            c = _transform(comp.get("transform"), path)
            inner = np.vstack([c[:3] @ m[:3], c[3] @ m[:3] + m[3]])
            out += triangles(comp.get("objectid"), inner, depth + 1)
        return out

    parts = []
    for item in root.iter(f"{ns}item"):
        obj = objects.get(item.get("objectid"))
        found = triangles(item.get("objectid"), _transform(item.get("transform"), path))
        # the model's unit scales every length: its vertices and its translations
        tri = scale * np.concatenate(found) if found else np.zeros((0, 3, 3))
        name = (obj.get("name") if obj is not None else None) or f"object {item.get('objectid')}"
        if tri.shape[0] == 0:
            raise MeshFileError(f"{path}: part {name!r} holds no triangles")
        if not np.all(np.isfinite(tri)):
            raise MeshFileError(f"{path}: part {name!r} has a non-finite vertex coordinate; a "
                                "mesh needs finite positions in mm")
        resin = None
        if obj is not None and obj.get("pid") in materials:
            group, index = materials[obj.get("pid")], int(obj.get("pindex", "0") or 0)
            resin = group[index] if 0 <= index < len(group) else None
        parts.append(PlatePart(name, resin, as_trimesh(*merge_exact(tri))))
    if not parts:
        raise MeshFileError(f"{path}: the 3MF model has no build items (nothing to print)")
    return parts


# ---------------------------------------------------------------------------------------------
# atomic writes


def write_file_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write bytes to a temporary file beside `path`, then rename it over `path`: a reader sees
    the old file or the new one, never a part.

    Raises
    ------
    OSError
        The folder cannot be written (read-only, full, name too long): the message names `path`.
    """
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:32]}.", suffix=".part", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        # mkstemp makes the file private; give it the permissions a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise OSError(exc.errno, f"cannot write {path}: {exc.strerror}") from None
    except BaseException:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def export_mesh(path: str | os.PathLike, vertices: np.ndarray, faces: np.ndarray,
                metadata: Mapping[str, str] | None = None, name: str = "part",
                resin: str = "resin", title: str | None = None) -> Path:
    """Write one part (mm) as binary STL (its own coordinates) or 3MF (placed upright as
    modelled, in the middle of the plate, lowest point at z = 0), by the suffix of `path`.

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
        plate = centred_on_plate(PrintPart(name, vertices, faces, resin))
        data = threemf_bytes(plate, title or name, metadata)
    return write_file_atomic(path, data)


def export_lattice(path: str | os.PathLike, lattice, resin: str | None = None) -> Path:
    """Write a built `LatticeMesh` with its design parameters (a 3MF stands it upright on its
    proximal collar, the orientation dasper.cad.checks evaluates)."""
    from dasper.model.constants import DEFAULT_RESIN, RESINS

    g = lattice.geometry
    meta = lattice.metadata()
    if Path(path).suffix.lower() == ".3mf":
        meta = {"Description": "print as placed: upright, proximal collar down, on supports "
                "(the orientation the printability checks evaluate)", **meta}
    return export_mesh(path, lattice.vertices, lattice.faces, meta,
                       name="internal_structure", resin=resin or RESINS[DEFAULT_RESIN].name,
                       title=f"DAS-PER lattice d1 {g.d1_mm:g} mm, d2 {g.d2_mm:g} mm")


# ---------------------------------------------------------------------------------------------
# output folders: staged, moved into place whole, replaced only when dasper wrote them

#: the list of the files dasper wrote into a folder (size and sha256 of each), written last
#: into a staged folder: --force replaces a folder only if it holds these files and nothing else
MANIFEST = ".dasper-manifest.json"
#: who is writing a temporary folder (pid and host), so a later run tells a folder whose run
#: was killed (SIGKILL cannot be caught) from one still being written
OWNER_FILE = ".dasper-run.json"
#: dasper's own files in its folders, which no list of the outputs names
BOOKKEEPING = frozenset({MANIFEST, OWNER_FILE})
#: how many of the files a refused --force names (the line stays one line)
_NAMED_MAX = 5


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _entry(path: Path) -> dict[str, Any]:
    return {"size": path.stat().st_size, "sha256": _sha256(path)}


def _files_below(folder: Path) -> Iterator[tuple[str, Path]]:
    """(path relative to `folder` with / separators, path) of every file below `folder`, but
    the bookkeeping files at its top."""
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        rel_root = Path(root).relative_to(folder)
        for name in sorted(files):
            rel = (rel_root / name).as_posix()
            if rel not in BOOKKEEPING:
                yield rel, Path(root) / name


def _manifest_bytes(listed: Mapping[str, Any]) -> bytes:
    data = {"written_by": "dasper", "files": dict(sorted(listed.items()))}
    return (json.dumps(data, indent=1) + "\n").encode()


def write_manifest(folder: str | os.PathLike) -> Path:
    """List every file below `folder` with its size and sha256 in its MANIFEST."""
    folder = Path(folder)
    listed = {rel: _entry(path) for rel, path in _files_below(folder)}
    path = folder / MANIFEST
    with open(path, "wb") as fh:  # a staged folder is moved into place whole: no temp file
        fh.write(_manifest_bytes(listed))
    return path


def _read_manifest(folder: Path) -> dict[str, Any] | None:
    """The files the MANIFEST of `folder` lists; None without a readable one."""
    try:
        files = json.loads((folder / MANIFEST).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not (isinstance(files, dict) and all(isinstance(v, dict) for v in files.values())):
        return None
    return files


def add_to_manifest(folder: str | os.PathLike, names: Sequence[str]) -> None:
    """List the files `names` just written into `folder` in its MANIFEST, if it has one (a
    folder dasper wrote): the manifest stays true to what dasper wrote there."""
    folder = Path(folder)
    listed = _read_manifest(folder)
    if listed is None:
        return
    listed.update({name: _entry(folder / name) for name in names})
    write_file_atomic(folder / MANIFEST, _manifest_bytes(listed))


def _unchanged(path: Path, listed: Mapping[str, Any]) -> bool:
    size = path.stat().st_size
    return size == listed.get("size") and _sha256(path) == listed.get("sha256")


def _foreign_in(folder: Path, prefix: str, listed: Mapping[str, Any], found: list[str],
                skip: str = "") -> None:
    with os.scandir(folder) as it:
        entries = sorted((e for e in it if e.name != skip), key=lambda e: e.name)
    for e in entries:
        rel = prefix + e.name
        if e.is_dir(follow_symlinks=False):
            if any(k.startswith(rel + "/") for k in listed):
                _foreign_in(Path(e.path), rel + "/", listed, found)
            else:
                found.append(rel + "/")
        elif not (e.is_file(follow_symlinks=False) and rel in listed):
            found.append(rel)
        elif not _unchanged(Path(e.path), listed[rel]):
            found.append(f"{rel} (edited)")


def foreign_entries(folder: str | os.PathLike) -> list[str]:
    """What --force must not remove from `folder`: every entry its MANIFEST does not list (a
    subfolder as `name/`) and every listed file whose size or sha256 changed (`name (edited)`).
    Empty for an empty folder and for one that holds just what dasper wrote."""
    folder = Path(folder)
    listed = _read_manifest(folder)
    found: list[str] = []
    # a readable manifest is dasper's own; an unreadable one is named like any other file
    _foreign_in(folder, "", listed or {}, found, skip=MANIFEST if listed is not None else "")
    return found


def check_replaceable(out_dir: str | os.PathLike, shown: str | os.PathLike | None = None
                      ) -> None:
    """Raise OutputExistsError unless --force may replace the folder `out_dir` (named `shown`
    in the message): it is empty or holds only the files dasper wrote there, unedited."""
    found = foreign_entries(out_dir)
    if not found:
        return
    named = ", ".join(found[:_NAMED_MAX])
    if len(found) > _NAMED_MAX:
        named += f" and {len(found) - _NAMED_MAX} more"
    raise OutputExistsError(f"--force: output folder {shown or out_dir} holds files dasper did "
                            f"not write ({named}); nothing was replaced")


def _pid_alive(pid: int) -> bool:
    if os.name == "nt":  # os.kill there terminates the process: never call it to look
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it runs, as another user
        return True
    return True


def _owner_gone(folder: Path) -> bool:
    """Whether `folder` holds an OWNER_FILE naming a process on this host that has ended; a
    folder without one is never dasper's to remove."""
    try:
        owner = json.loads((folder / OWNER_FILE).read_text())
        pid, host = owner["pid"], owner["host"]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    if type(pid) is not int or pid <= 0 or host != socket.gethostname():
        return False
    return not _pid_alive(pid)


def remove_partial(folder: str | os.PathLike) -> None:
    """Remove a temporary folder, its OWNER_FILE last: a run killed while removing it leaves a
    folder the next run still recognises as stale."""
    folder = Path(folder)
    with contextlib.suppress(OSError):
        with os.scandir(folder) as it:
            entries = [e for e in it if e.name != OWNER_FILE]
        for e in entries:
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    os.unlink(e.path)
    shutil.rmtree(folder, ignore_errors=True)


def remove_stale_partials(parent: str | os.PathLike) -> list[str]:
    """Remove the `.*.partial` folders in `parent` that a dasper run made (its OWNER_FILE) and
    left when it was killed (that process is gone); say so in one note on stderr. Returns
    their names."""
    parent = Path(parent)
    try:
        with os.scandir(parent) as it:
            stale = sorted(e.name for e in it if e.name.startswith(".")
                           and e.name.endswith(".partial") and e.is_dir(follow_symlinks=False)
                           and _owner_gone(Path(e.path)))
    except OSError:
        return []
    for name in stale:
        remove_partial(parent / name)
    if stale:
        sys.stderr.write(f"note: removed {len(stale)} temporary folder(s) of killed dasper "
                         f"runs in {parent}: {', '.join(stale)}\n")
    return stale


def _new_partial(parent: Path, name: str) -> Path:
    """A new `.NAME.*.partial` folder in `parent` holding its OWNER_FILE."""
    work = Path(tempfile.mkdtemp(prefix=f".{name[:32]}.", suffix=".partial", dir=parent))
    try:
        work.chmod(0o755)  # mkdtemp makes it private; the result is an ordinary folder
        owner = {"pid": os.getpid(), "host": socket.gethostname()}
        with open(work / OWNER_FILE, "w") as fh:
            fh.write(json.dumps(owner) + "\n")
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return work


def new_work_folder(out_dir: str | os.PathLike) -> Path:
    """A private temporary folder beside `out_dir` (same file system: the final move is a
    rename). Its name is short, so any legal `out_dir` name has one. The stale temporary
    folders of killed runs in the same parent are removed first (`remove_stale_partials`)."""
    out_dir = Path(out_dir)
    parent = out_dir.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_partials(parent)
        work = _new_partial(parent, out_dir.name)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot create a folder in {parent}: {exc.strerror}") from None
    return work


@contextlib.contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    """An exclusive lock on `folder` (flock on its descriptor), held for the few milliseconds
    of a move, so two runs never both see the target missing. No lock file is left behind."""
    try:
        import fcntl
    except ImportError:  # no flock (Windows): rename there refuses an existing target anyway
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def _set_aside(out_dir: Path) -> Path:
    """Move the existing `out_dir` (checked replaceable) into a new temporary folder and check
    it again there, where nothing can write into it by name any more; put it back and raise if
    it changed meanwhile. Returns the temporary folder."""
    check_replaceable(out_dir)
    trash = _new_partial(out_dir.parent, out_dir.name)
    try:
        os.rename(out_dir, trash / "old")
        check_replaceable(trash / "old", shown=out_dir)
    except BaseException:
        _put_back(trash, out_dir)
        raise
    return trash


def _put_back(trash: Path, out_dir: Path) -> None:
    """Return a folder `_set_aside` moved into `trash` to `out_dir` and remove `trash`. If it
    cannot go back, it stays in `trash`, named in the error and without the owner file, so
    that no later run removes it as stale."""
    if os.path.lexists(trash / "old"):
        try:
            os.rename(trash / "old", out_dir)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.unlink(trash / OWNER_FILE)
            raise OSError(exc.errno, f"cannot put {out_dir} back: it is now {trash / 'old'} "
                          f"({exc.strerror})") from None
    remove_partial(trash)


def move_folder_into_place(work: Path, out_dir: Path, force: bool = False) -> None:
    """Rename the finished `work` folder to `out_dir`, atomically and exclusively.

    Without `force` an existing `out_dir` is never replaced (OutputExistsError): of two runs
    writing the same folder at once, the second to finish gets that error. With `force` only
    a folder dasper wrote is replaced (`check_replaceable`): the old folder is moved aside,
    the new one renamed in, and only then the old one removed.
    """
    work, out_dir = Path(work), Path(out_dir)
    trash = None
    with _folder_lock(out_dir.parent):
        if os.path.lexists(out_dir):
            if not force:
                raise OutputExistsError(
                    f"output folder {out_dir} was created while this run worked (by another "
                    "run?); nothing was replaced; use --force to replace it")
            if not out_dir.is_dir():
                raise OutputExistsError(f"output path {out_dir} exists and is not a folder")
            trash = _set_aside(out_dir)
        try:
            # the finished folder is no temporary one any more: it goes without its owner file
            with contextlib.suppress(FileNotFoundError):
                os.unlink(work / OWNER_FILE)
            os.rename(work, out_dir)
        except BaseException as exc:  # an OSError, or a signal between the two renames
            if trash is not None:
                if os.path.lexists(work):  # not moved: the old folder goes back
                    _put_back(trash, out_dir)
                else:  # a signal just after the rename: the move is done
                    remove_partial(trash)
                trash = None
            if not isinstance(exc, OSError):
                raise
            if exc.errno in (errno.EEXIST, errno.ENOTEMPTY):  # made outside dasper meanwhile
                raise OutputExistsError(f"output folder {out_dir} appeared while this run "
                                        "wrote; nothing was replaced") from None
            raise OSError(exc.errno, f"cannot move the result to {out_dir}: {exc.strerror}"
                          ) from None
    if trash is not None:
        remove_partial(trash)


@contextlib.contextmanager
def staged_folder(out_dir: str | os.PathLike, force: bool = False) -> Iterator[Path]:
    """Write a folder all at once: yields a temporary folder beside `out_dir`, moved into
    place (`move_folder_into_place`) when the block ends without an error, removed otherwise.
    Its MANIFEST, written last, lists what it holds: what a later --force may replace.

    Raises OutputExistsError at once if `out_dir` exists and not `force`, or if `force` may
    not replace it (`check_replaceable`): before the work, so a refusal costs nothing.
    """
    out_dir = Path(out_dir)
    if os.path.lexists(out_dir) and not force:
        raise OutputExistsError(f"output folder {out_dir} exists; use --force to replace it")
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputExistsError(f"output path {out_dir} exists and is not a folder")
    if force and out_dir.is_dir():
        check_replaceable(out_dir)
    work = new_work_folder(out_dir)
    try:
        yield work
        write_manifest(work)
        move_folder_into_place(work, out_dir, force)
    except BaseException:
        remove_partial(work)
        raise
