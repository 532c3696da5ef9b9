"""``load_design(path)``: a quad base mesh from whatever mesh file a designer has.

- an OBJ (or PLY) whose faces are all quads is read as the base mesh as it is
  (:func:`kirigami_fab.io.obj.read_quad_obj`, with all its validation);
- a triangle or mixed mesh (STL, OBJ, PLY) is the reference surface of the base-mesh
  generator (:func:`kirigami_fab.basemesh.remesh.generate_base_mesh`), by default along the
  principal curvature directions (good for B and required for CB) with about 400 quads.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DesignError
from ..mesh.checks import check_quad_mesh
from ..mesh.quadmesh import QuadMesh
from ..mesh.validate import check_coordinate_range, check_enough_faces
from ..basemesh.remesh import generate_base_mesh
from .obj import obj_polylines, obj_text, parse_obj, quad_mesh_from_obj
from .trimesh_reader import SUFFIXES, read_polygons, read_tri_surface


def load_design(path, *, field: str = "principal", faces: int = 400, **options) -> QuadMesh:
    """A validated quad base mesh from an STL/OBJ/PLY file (see the module docstring).

    Extra keyword arguments go to :class:`kirigami_fab.basemesh.remesh.BaseMeshOptions`.
    Raises :class:`DesignError` (one line naming file and face/line) for unusable input.
    """
    return load_design_with_cuts(path, field=field, faces=faces, **options).mesh


def read_quad_design(path: Path):
    """(quad mesh, cuts) when every face of the file is a quad, else None -- the file read once."""
    if path.suffix.lower() not in SUFFIXES:
        raise DesignError(f"{path}: unsupported design file {path.suffix!r}; expected .obj (quads or triangles), .stl or .ply")
    if path.suffix.lower() == ".obj":
        text = obj_text(path)
        parsed = parse_obj(text, str(path))
        if not (parsed[1] and all(len(p) == 4 for p in parsed[1])):
            return None
        return quad_mesh_from_obj(parsed, path), obj_polylines(text, path)
    vertices, polys, _ = read_polygons(path)
    if not (polys and all(len(p) == 4 for p in polys)):
        return None
    return _quad_ply(path, vertices, polys), ()


def _quad_ply(path, vertices, polys) -> QuadMesh:
    if not np.isfinite(vertices).all():
        v = int(np.flatnonzero(~np.isfinite(vertices).all(axis=1))[0])
        raise DesignError(f"{path}: vertex {v} has a NaN or infinite coordinate")
    mesh = QuadMesh(vertices, np.array(polys, dtype=np.int64), name=path.stem, source=str(path))
    return check_quad_mesh(mesh)


@dataclass(frozen=True, eq=False)
class LoadedDesign:
    """A base mesh from a file, the surface it must stay near, and the cuts to open in M-bar."""

    mesh: QuadMesh
    reference: tuple                       # (vertices (n, 3), triangles (t, 3))
    cuts: tuple = ()                       # vertex polylines of ``mesh``


def scaled_mesh(mesh, units_per_mm: float):
    """``mesh`` (QuadMesh or TriSurface) with its coordinates multiplied by ``units_per_mm`` (mm per unit of the file).

    Checked again (a scale can push coordinates out of range).
    """
    if units_per_mm == 1.0:
        return mesh
    vertices = np.asarray(mesh.vertices, dtype=np.float64) * units_per_mm
    check_coordinate_range(vertices, mesh.source)
    return dataclasses.replace(mesh, vertices=vertices)


def read_tri_design(path, units_per_mm: float = 1.0):
    """A triangle surface to generate a base mesh on: validated, in mm, with enough faces."""
    surface = scaled_mesh(read_tri_surface(path), units_per_mm)
    check_enough_faces(surface.n_faces, str(path), minimum=2, what="triangles to make a base mesh on")
    return surface


def read_tri_design_repaired(path, units_per_mm: float = 1.0):
    """(triangle surface, repair notes): :func:`read_tri_design` after the repairs ``base`` makes.

    See :func:`~kirigami_fab.io.trimesh_reader.read_tri_surface_repaired`.
    """
    from ..mesh.validate import check_enough_faces
    from .trimesh_reader import read_tri_surface_repaired

    surface, notes = read_tri_surface_repaired(path)
    surface = scaled_mesh(surface, units_per_mm)
    check_enough_faces(surface.n_faces, str(path), minimum=2, what="triangles to make a base mesh on")
    return surface, notes


def load_design_with_cuts(path, *, field: str = "principal", faces: int = 400, units_per_mm: float = 1.0,
                          **options) -> LoadedDesign:
    """:func:`load_design_and_reference` plus the cuts.

    ``l`` lines of a quad OBJ (as ``kirigami-fab base`` writes them), or the cuts the
    generator chose for a triangle input. ``units_per_mm``: millimetres per unit of the
    file's coordinates.
    """
    path = Path(path)
    quads = read_quad_design(path)
    if quads is not None:
        mesh, cuts = quads
        mesh = scaled_mesh(mesh, units_per_mm)
        return LoadedDesign(mesh, (np.asarray(mesh.vertices), mesh.triangles()), cuts)
    surface = read_tri_design(path, units_per_mm)
    result = generate_base_mesh(surface, field=field, faces=faces, **options)
    return LoadedDesign(result.mesh, (np.asarray(surface.vertices), np.asarray(surface.faces)), result.cuts)


def load_design_and_reference(path, *, field: str = "principal", faces: int = 400, **options):
    """(base mesh, reference (vertices (n,3), triangles (t,3))) from a mesh file.

    For a triangle/mixed input the reference is the input surface itself, which extends past the
    generated base mesh's stepped boundary; pass it to the solver as the surface the base
    vertices must stay on (docs/decisions.md, the reference of a generated base mesh).
    For a quad input it is the quad mesh's own triangulation.
    """
    loaded = load_design_with_cuts(path, field=field, faces=faces, **options)
    return loaded.mesh, loaded.reference
