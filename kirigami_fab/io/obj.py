"""Wavefront OBJ for quad meshes (millimetres). Vertex and face order are kept."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..errors import DesignError
from ..mesh.checks import check_quad_mesh
from ..mesh.quadmesh import QuadMesh
from .atomic import write_text


_FLOAT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")
_INDEX = re.compile(r"-?[0-9]{1,18}")
#: characters of a bad token shown in an error message
TOKEN_SHOWN = 40


def _shown(token: str) -> str:
    """``token`` for a message: quoted, cut to TOKEN_SHOWN characters."""
    return repr(token if len(token) <= TOKEN_SHOWN else token[:TOKEN_SHOWN] + "...")


def obj_lines(text: str):
    r"""(line number, line) of OBJ text.

    A leading UTF-8 BOM dropped, lines split at ``\n`` only (so form feeds, U+2028 or U+0085
    inside a line do not shift the numbers), ``\r`` stripped.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    for lineno, raw in enumerate(text.split("\n"), start=1):
        yield lineno, raw.rstrip("\r")


def _index(token: str) -> int | None:
    """An OBJ index token (``i``, ``i/t``, ``i/t/n``, ``i//n``) as int, or None when malformed.

    ``+1``, ``1_0``, ``0x1`` and 19+ digit numbers are refused, unlike Python's int().
    """
    head = token.split("/", 1)[0]
    return int(head) if _INDEX.fullmatch(head) else None


def parse_obj(text: str, source: str = "<text>"):
    """Parse OBJ text into (vertices (n,3), polygons list[list[int]] 0-based, face_lines).

    Accepts ``v``, ``f`` (``i``, ``i/t``, ``i/t/n``, ``i//n``, negative indices), and ignores
    ``vt vn vp o g s usemtl mtllib l`` and comments. Anything else is an error naming the line.
    """
    vertices: list[tuple[float, float, float]] = []
    polygons: list[list[int]] = []
    face_lines: list[int] = []
    ignored = {"vt", "vn", "vp", "o", "g", "s", "usemtl", "mtllib", "l", "cstype", "deg", "curv", "parm", "end"}
    for lineno, raw in obj_lines(text):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tag, *rest = line.split()
        if tag == "v":
            if len(rest) < 3:
                raise DesignError(f"{source}: line {lineno}: a vertex needs 3 coordinates")
            bad = [t for t in rest[:3] if not _FLOAT.fullmatch(t)]
            if any(t.lower().lstrip("+-") in ("nan", "inf", "infinity") for t in bad):
                raise DesignError(f"{source}: line {lineno}: vertex has a NaN or infinite coordinate")
            if bad:
                raise DesignError(f"{source}: line {lineno}: cannot parse vertex coordinate {_shown(bad[0])}")
            xyz = tuple(float(t) for t in rest[:3])
            if not all(math.isfinite(c) for c in xyz):
                raise DesignError(f"{source}: line {lineno}: vertex has a NaN or infinite coordinate")
            vertices.append(xyz)
        elif tag == "f":
            if len(rest) < 3:
                raise DesignError(f"{source}: line {lineno}: a face needs at least 3 vertices")
            poly = []
            for token in rest:
                index = _index(token)
                if index is None:
                    raise DesignError(f"{source}: line {lineno}: cannot parse face index {_shown(token)}")
                if index == 0:
                    raise DesignError(f"{source}: line {lineno}: OBJ indices start at 1, got 0")
                given = index
                index = index - 1 if index > 0 else len(vertices) + index
                if not 0 <= index < len(vertices):
                    raise DesignError(f"{source}: line {lineno}: face index {given} out of range (only {len(vertices)} vertices so far)")
                poly.append(index)
            polygons.append(poly)
            face_lines.append(lineno)
        elif tag in ignored:
            continue
        else:
            hint = " (this is an STL file; name it .stl)" if lineno == 1 and tag.lower() == "solid" else ""
            raise DesignError(f"{source}: line {lineno}: unknown OBJ statement {_shown(tag)}{hint}")
    return np.array(vertices, dtype=np.float64).reshape(-1, 3), polygons, np.array(face_lines, dtype=np.int64)


def read_input_file(path, *, what: str, text: bool = False, missing: str | None = None,
                    not_utf8: str = "not UTF-8 text (byte {byte})"):
    """Return the bytes (or UTF-8 text) of an input file, or a DesignError naming the file.

    The error says the file is missing, a folder, unreadable or (text) not UTF-8. ``what`` names
    the expected file ("a mesh file"), ``missing`` replaces the "file not found" message and
    ``not_utf8`` is formatted with ``{byte}``.
    """
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8", errors="strict") if text else path.read_bytes()
    except FileNotFoundError:
        raise DesignError(missing or f"{path}: file not found") from None
    except IsADirectoryError:
        raise DesignError(f"{path}: is a folder, not {what}") from None
    except UnicodeDecodeError as exc:
        raise DesignError(f"{path}: " + not_utf8.format(byte=exc.start)) from None
    except OSError as exc:
        raise DesignError(f"{path}: cannot read ({exc.strerror})") from None


def obj_text(path) -> str:
    """The text of an OBJ file; DesignError (naming the file) when it cannot be read as text."""
    return read_input_file(path, what="a mesh file", text=True,
                           not_utf8="not a text OBJ file (byte {byte} is not UTF-8)")


def quad_mesh_from_obj(parsed, path) -> QuadMesh:
    """Validate the output of :func:`parse_obj` as a quad mesh. Raises DesignError naming file, line or face."""
    vertices, polygons, face_lines = parsed
    if not polygons:
        raise DesignError(f"{path}: no faces (empty or vertex-only file)")
    for face, poly in enumerate(polygons):
        if len(poly) != 4:
            raise DesignError(f"{path}: face {face} (line {face_lines[face]}) has {len(poly)} vertices; a base mesh needs quads")
    mesh = QuadMesh(vertices, np.array(polygons, dtype=np.int64), name=Path(path).stem, source=str(path))
    return check_quad_mesh(mesh, face_lines=face_lines)


def read_quad_obj(path) -> QuadMesh:
    """Read and validate a quad mesh. Raises DesignError naming file, line or face."""
    return quad_mesh_from_obj(parse_obj(obj_text(path), str(path)), path)


def format_obj(vertices, faces, header: str = "", polylines=()) -> str:
    """OBJ text; 2D vertices get z = 0.

    Fixed %.10g formatting so output is byte-stable. ``polylines`` (vertex index sequences,
    e.g. the cuts of a base mesh) become ``l`` lines.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.shape[1] == 2:
        vertices = np.column_stack([vertices, np.zeros(len(vertices))])
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    lines += [f"v {x:.10g} {y:.10g} {z:.10g}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(int(i) + 1) for i in face) for face in np.asarray(faces)]
    lines += ["l " + " ".join(str(int(i) + 1) for i in line) for line in polylines]
    return "\n".join(lines) + "\n"


def write_obj(path, vertices, faces, header: str = "", polylines=()) -> None:
    """Write a polygon mesh (and polylines as ``l`` lines) atomically."""
    write_text(path, format_obj(vertices, faces, header, polylines))


def read_obj_polylines(path) -> tuple[np.ndarray, ...]:
    """The ``l`` (polyline) statements of an OBJ file, 0-based: a base mesh's cuts.

    Raises DesignError naming the file and line for indices that are not vertices.
    """
    try:
        text = obj_text(path)
    except DesignError:
        return ()                      # the mesh reader reports unreadable files
    return obj_polylines(text, path)


def obj_polylines(text: str, path) -> tuple[np.ndarray, ...]:
    """:func:`read_obj_polylines` of OBJ text already read (``path`` names it in errors)."""
    n_vertices = 0
    out = []
    for lineno, raw in obj_lines(text):
        line = raw.split("#", 1)[0].split()
        if not line:
            continue
        if line[0] == "v":
            n_vertices += 1
        elif line[0] == "l":
            idx = [_index(token) for token in line[1:]]
            if None in idx or 0 in idx:
                raise DesignError(f"{path}: line {lineno}: cannot parse polyline indices {_shown(' '.join(line[1:]))}")
            idx = [i - 1 if i > 0 else n_vertices + i for i in idx]
            if len(idx) < 2:
                raise DesignError(f"{path}: line {lineno}: a polyline needs at least 2 vertices")
            bad = [i for i in idx if not 0 <= i < n_vertices]
            if bad:
                raise DesignError(f"{path}: line {lineno}: polyline index {bad[0] + 1} out of range "
                                  f"(only {n_vertices} vertices so far)")
            out.append(np.asarray(idx, dtype=np.int64))
    return tuple(out)
