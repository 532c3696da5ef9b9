"""Triangle and mixed polygon meshes (STL, OBJ, PLY) as reference surfaces, validated.

STL and PLY are parsed with trimesh's format loaders (raw arrays, no processing); OBJ with our
own parser (keeps polygons and line numbers). Polygons are fan-triangulated. STL's triangle
soup is welded at 1e-9 of the bounding-box diagonal. Every problem raises a one-line
:class:`DesignError` naming the file and the face (and the line for OBJ).
"""
from __future__ import annotations

import io
import struct
from pathlib import Path

import numpy as np

from ..errors import DesignError
from ..mesh.trisurface import TriSurface, check_tri_surface
from .obj import parse_obj, read_input_file

SUFFIXES = (".stl", ".obj", ".ply")
# what trimesh's loaders raise on malformed files (they have no exception type of their own)
_PARSE_ERRORS = (ValueError, IndexError, KeyError, TypeError, AttributeError, struct.error, UnicodeDecodeError, EOFError)


def read_polygons(path):
    """(vertices (n,3), polygons list[np.ndarray], face_label) of an STL/OBJ/PLY file.

    ``face_label(i)`` gives the location text of polygon i (e.g. " (line 12)") for messages.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise DesignError(f"{path}: unsupported mesh format {path.suffix!r}; expected one of {', '.join(SUFFIXES)}")
    data = read_input_file(path, what="a mesh file")
    if not data.strip():
        raise DesignError(f"{path}: empty file")
    if suffix == ".obj":
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise DesignError(f"{path}: not a text OBJ file") from None
        vertices, polygons, lines = parse_obj(text, str(path))
        polys = [np.asarray(p, dtype=np.int64) for p in polygons]
        return vertices, polys, (lambda i: f" (line {int(lines[i])})")
    from trimesh.exchange import ply, stl   # trimesh loads only when a PLY or STL is read

    if suffix == ".stl" and not _is_binary_stl(data):
        try:
            data.decode("ascii")
        except UnicodeDecodeError:
            raise DesignError(f"{path}: not an STL file (neither binary -- the size does not match its triangle "
                              "count -- nor ASCII text)") from None
    try:
        if suffix == ".stl":
            raw = stl.load_stl(io.BytesIO(data))
            vertices = np.asarray(raw["vertices"], dtype=np.float64).reshape(-1, 3)
            faces = np.asarray(raw["faces"], dtype=np.int64).reshape(-1, 3)
            polys = list(faces)
        else:
            raw = ply.load_ply(io.BytesIO(data))
            vertices = np.asarray(raw["vertices"], dtype=np.float64).reshape(-1, 3)
            polys = _ply_polygons(raw)
    except _PARSE_ERRORS as exc:
        raise DesignError(f"{path}: cannot parse {suffix[1:].upper()} ({type(exc).__name__}: {str(exc)[:80]})") from None
    return vertices, polys, (lambda i: "")


def _is_binary_stl(data: bytes) -> bool:
    if len(data) < 84:
        return False
    count = struct.unpack("<I", data[80:84])[0]
    return len(data) == 84 + 50 * count


def _ply_polygons(raw) -> list:
    """The PLY's own polygons (trimesh already triangulated ``faces``; its raw element keeps them)."""
    face = raw.get("metadata", {}).get("_ply_raw", {}).get("face")
    lists = None
    if face is not None:
        data = face.get("data")
        names = data.dtype.names if isinstance(data, np.ndarray) and data.dtype.names else \
            (tuple(data) if isinstance(data, dict) else ())
        for key in ("vertex_indices", "vertex_index"):
            if key in names:
                lists = data[key]
                break
    if lists is None:
        faces = raw.get("faces")
        return [] if faces is None else list(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    if isinstance(lists, np.ndarray) and lists.dtype.names:      # binary fixed-size lists: (count, indices)
        lists = lists[lists.dtype.names[-1]]
    if isinstance(lists, np.ndarray) and lists.dtype != object:
        return list(np.asarray(lists, dtype=np.int64).reshape(len(lists), -1))
    return [np.asarray(p, dtype=np.int64).ravel() for p in lists]


def _validate_polygons(path, vertices, polys, label):
    if len(vertices) == 0:
        raise DesignError(f"{path}: no vertices (empty or unreadable mesh)")
    if not polys:
        raise DesignError(f"{path}: no faces (empty or vertex-only file)")
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        raise DesignError(f"{path}: vertex {int(np.flatnonzero(~finite)[0])} has a NaN or infinite coordinate")
    sizes = np.fromiter((len(p) for p in polys), dtype=np.int64, count=len(polys))
    small = np.flatnonzero(sizes < 3)
    if len(small):
        raise DesignError(f"{path}: face {int(small[0])}{label(int(small[0]))} has {int(sizes[small[0]])} vertices")
    flat = np.concatenate(polys)
    if flat.min() < 0 or flat.max() >= len(vertices):
        owner = np.repeat(np.arange(len(polys)), sizes)
        k = int(owner[np.flatnonzero((flat < 0) | (flat >= len(vertices)))[0]])
        raise DesignError(f"{path}: face {k}{label(k)} has a vertex index out of range 0..{len(vertices) - 1}")
    return sizes


def _weld(vertices, faces):
    """Merge coincident vertices (STL soup) at 1e-9 of the bounding-box diagonal."""
    scale = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))) or 1.0
    q = np.round((vertices - vertices.min(axis=0)) / (1e-9 * scale)).astype(np.int64)
    _, first, inverse = np.unique(q, axis=0, return_index=True, return_inverse=True)
    return vertices[first], inverse.reshape(-1)[faces]


def _triangles(path: Path):
    """(vertices, triangles, face_name) of a mesh file: polygons fan-triangulated, STL welded, unused vertices dropped."""
    vertices, polys, label = read_polygons(path)
    sizes = _validate_polygons(path, vertices, polys, label)
    # fan triangulation, vectorised per polygon size
    tris, owner = [], []
    for k in np.unique(sizes):
        idx = np.flatnonzero(sizes == k)
        block = np.array([polys[i] for i in idx], dtype=np.int64)
        for j in range(1, k - 1):
            tris.append(block[:, [0, j, j + 1]])
            owner.append(idx)
    order = np.argsort(np.concatenate(owner), kind="stable")
    faces = np.concatenate(tris)[order]
    owner = np.concatenate(owner)[order]
    if path.suffix.lower() == ".stl":
        vertices, faces = _weld(vertices, faces)
    used = np.unique(faces)
    if len(used) < len(vertices):  # drop unused vertices (common in OBJ exports), keep order
        remap = np.full(len(vertices), -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        vertices, faces = vertices[used], remap[faces]

    def face_name(tri: int) -> str:
        k = int(owner[tri])
        return f"face {k}{label(k)}"

    return vertices, faces, face_name


def read_tri_surface(path) -> TriSurface:
    """Read STL/OBJ/PLY as a validated triangle surface (polygons fan-triangulated)."""
    path = Path(path)
    vertices, faces, face_name = _triangles(path)
    return check_tri_surface(TriSurface(vertices, faces, name=path.stem, source=str(path)), face_name=face_name)


def read_tri_surface_repaired(path) -> tuple[TriSurface, tuple]:
    """(validated triangle surface, notes): :func:`read_tri_surface` after the repairs.

    Those of :mod:`kirigami_fab.mesh.repair` (collapsed triangles dropped, non-manifold vertices
    split, small separate pieces dropped), each said in a note.
    """
    from ..mesh.repair import repair_triangles

    path = Path(path)
    vertices, faces, face_name = _triangles(path)
    return repair_triangles(vertices, faces, name=path.stem, source=str(path), face_name=face_name)
