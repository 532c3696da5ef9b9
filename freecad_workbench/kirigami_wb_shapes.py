"""Adapters between FreeCAD objects and kirigami_fab arrays.

No geometry of its own:

* FreeCAD inputs -> a design for :func:`kirigami_fab.solve` (a built-in surface string, a
  Mesh feature made of split quads, a Part face sampled on its parameter grid, or a Part
  shell of four-sided faces), through :mod:`kirigami_fab.mesh.convert`; or, for a kind that
  needs a principal net, a Part face's tessellation or a mesh's triangles remeshed by the
  library's generator (:func:`kirigami_fab.kinds.kind_check.base_mesh_from_triangles`, what
  ``kirigami-fab base --field principal --for KIND`` does);
* arrays -> Part shapes: every quad one planar Part face (corners from
  :func:`kirigami_fab.mesh.convert.planar_quads`), collected in a compound in face order, so
  face i of the shape is face i of the kirigami.
"""
from __future__ import annotations

import numpy as np

import FreeCAD
import Part

# face colours by kind (top, side, flat), as RGB tuples for ViewObject.DiffuseColor
KIND_COLORS = ((0.33, 0.60, 0.86), (0.96, 0.72, 0.35), (0.80, 0.80, 0.78))


from kirigami_fab.errors import DesignError


class InputError(DesignError):
    """The Kirigami object's input (Base / Surface) is unusable; the message says why."""


def _vector(p) -> FreeCAD.Vector:
    return FreeCAD.Vector(float(p[0]), float(p[1]), float(p[2]))


def design_from_inputs(base, subelements, surface: str, samples: tuple[int, int]):
    """(design, description): a QuadMesh or DesignSurface for the solver.

    base         a document object or None; subelements: names such as ("Face2",) or ()
    surface      built-in surface text (``enneper:n=8``), used when base is None
    samples      (u, v) faces of the grid on which a single curved face is sampled
    """
    from kirigami_fab.mesh.surfaces import parse_surface

    if base is None:
        if not surface.strip():
            raise InputError("no input: select a quad mesh or a face, or set Surface (e.g. enneper:n=8)")
        return parse_surface(surface), f"surface {surface.strip()}"
    label = base.Label
    if hasattr(base, "Mesh") and base.isDerivedFrom("Mesh::Feature"):
        return mesh_design(base.Mesh, label), f"mesh {label}"
    shape = getattr(base, "Shape", None)
    if shape is None or shape.isNull():
        raise InputError(f"{label}: neither a mesh nor a shape with faces")
    faces = [shape.getElement(s) for s in subelements if s.startswith("Face")] if subelements else shape.Faces
    if not faces:
        raise InputError(f"{label}: has no faces")
    where = f"{label}.{','.join(subelements)}" if subelements else label
    if len(faces) == 1 and not (len(faces[0].Vertexes) == 4 and _is_planar(faces[0])):
        return face_design(faces[0], samples, where), f"face {where} sampled {samples[0]}x{samples[1]}"
    return shell_design(faces, where), f"shell {where} ({len(faces)} quads)"


def remeshable(base, subelements) -> bool:
    """Whether principal remeshing applies to this input: one curved Part face, or a mesh."""
    if base is None:
        return False
    if hasattr(base, "Mesh") and base.isDerivedFrom("Mesh::Feature"):
        return True
    shape = getattr(base, "Shape", None)
    if shape is None or shape.isNull():
        return False
    faces = [shape.getElement(s) for s in subelements if s.startswith("Face")] if subelements else shape.Faces
    return len(faces) == 1 and not (len(faces[0].Vertexes) == 4 and _is_planar(faces[0]))


def remeshed_design(base, subelements, kind: str, faces: int):
    """(base mesh, description, cut polylines, notes): the input remeshed along its principal field.

    By the library, for ``kind``; a Part face is tessellated at 1/1000 of its size first.
    """
    from kirigami_fab.kinds.kind_check import base_mesh_from_triangles

    label = base.Label
    if hasattr(base, "Mesh") and base.isDerivedFrom("Mesh::Feature"):
        points, facets = base.Mesh.Topology
        if not facets:
            raise InputError(f"{label}: the mesh is empty")
        where, what = label, f"mesh {label}"
    else:
        shape = base.Shape
        face = shape.getElement(subelements[0]) if subelements else shape.Faces[0]
        where = f"{label}.{subelements[0]}" if subelements else label
        points, facets = face.tessellate(1e-3 * face.BoundBox.DiagonalLength)
        what = f"face {where}"
    vertices = np.array([(p.x, p.y, p.z) for p in points], dtype=np.float64)
    result, notes = base_mesh_from_triangles(vertices, np.array(facets, dtype=np.int64), kind, faces,
                                             name=where, source=what)
    text = f"{what} remeshed along its principal curvature lines ({result.mesh.n_faces} quads for {kind})"
    return result.mesh, text, tuple(result.cuts), notes


def _is_planar(face) -> bool:
    return face.Surface.__class__.__name__ == "Plane"


def mesh_design(mesh, label: str):
    """A quad mesh from a FreeCAD mesh whose triangles are split quads."""
    from kirigami_fab.mesh.convert import quad_mesh_from_triangles

    points, facets = mesh.Topology
    if not facets:
        raise InputError(f"{label}: the mesh is empty")
    vertices = np.array([(p.x, p.y, p.z) for p in points], dtype=np.float64)
    return quad_mesh_from_triangles(vertices, np.array(facets, dtype=np.int64), name=label, source=f"mesh {label}")


def face_design(face, samples: tuple[int, int], where: str):
    """A quad grid sampled on the face's parameter rectangle (nu x nv faces)."""
    from kirigami_fab.mesh.convert import quad_mesh_from_grid

    nu, nv = (int(s) for s in samples)
    u0, u1, v0, v1 = face.ParameterRange
    full = face.Surface.toShape(u0, u1, v0, v1).Area
    if full > 0 and face.Area < (1 - 1e-3) * full:
        FreeCAD.Console.PrintWarning(
            f"{where}: the face is trimmed ({100 * face.Area / full:.0f} % of its parameter rectangle); "
            "the kirigami covers the whole rectangle -- select an untrimmed face or a shell of quads\n")
    us, vs = np.linspace(u0, u1, nu + 1), np.linspace(v0, v1, nv + 1)
    grid = np.array([[tuple(face.valueAt(float(u), float(v))) for u in us] for v in vs], dtype=np.float64)
    if face.Orientation == "Reversed":
        grid = grid[:, ::-1]
    return quad_mesh_from_grid(grid, name=where, source=f"face {where}")


def shell_design(faces, where: str):
    """A quad mesh from four-sided faces (corners in wire order, oriented by the face normals)."""
    from kirigami_fab.mesh.convert import quad_mesh_from_corners

    corners, normals = [], []
    for i, face in enumerate(faces):
        vertexes = face.OuterWire.OrderedVertexes
        if len(vertexes) != 4:
            raise InputError(f"{where}: face {i + 1} has {len(vertexes)} corners; a kirigami base needs quads")
        corners.append([tuple(v.Point) for v in vertexes])
        u0, u1, v0, v1 = face.ParameterRange
        normals.append(tuple(face.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))))
    return quad_mesh_from_corners(np.array(corners), np.array(normals), name=where, source=f"shell {where}")


def quads_shape(points, faces) -> Part.Shape:
    """A compound of planar faces, one per quad (a repeated corner makes a triangle)."""
    from kirigami_fab.mesh.convert import planar_quads

    faces = np.asarray(faces)
    corners, centres, normals = planar_quads(points, faces)
    same = faces == np.roll(faces, -1, axis=1)       # corner k equals corner k+1: drop it
    out = []
    for f in range(len(faces)):
        pts = [_vector(corners[f, k]) for k in range(4) if not same[f, k]]
        wire = Part.makePolygon(pts + [pts[0]])
        out.append(Part.Face(Part.Plane(_vector(centres[f]), _vector(normals[f])), wire))
    return Part.Compound(out)


def face_colors(face_kind) -> list[tuple[float, float, float]]:
    """DiffuseColor list (one per face) by face kind."""
    return [KIND_COLORS[int(k)] for k in np.asarray(face_kind)]
