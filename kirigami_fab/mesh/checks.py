"""Validation of a base mesh at the boundary (readers, API entry). Raises DesignError."""
from __future__ import annotations

import numpy as np

from ..errors import DesignError
from ..tolerances import DEFAULT_TOLERANCES
from .polygon_arrays import check_edges
from .quadmesh import QuadMesh
from .validate import (check_coordinate_range, check_single_vertex_contacts, check_unreferenced,
                       check_zero_length_edges, safe_norm)


def check_quad_mesh(mesh: QuadMesh, *, face_lines: np.ndarray | None = None) -> QuadMesh:
    """Raise :class:`DesignError` for the first problem found, naming the face (and line).

    Checks: finite and computable coordinates, unused vertices, repeated corners (by index and by
    position), zero-area faces, non-manifold edges (more than two faces, or a face pair using an
    edge twice), inconsistent orientation, faces meeting in a single vertex only.
    ``face_lines`` maps face index -> source line for messages.
    """
    where = mesh.source

    def at(face: int) -> str:
        line = f" (line {int(face_lines[face])})" if face_lines is not None else ""
        return f"{where}: face {face}{line}"

    check_coordinate_range(mesh.vertices, where)
    f = mesh.faces
    repeated = (np.sort(f, axis=1)[:, 1:] == np.sort(f, axis=1)[:, :-1]).any(axis=1)
    if repeated.any():
        raise DesignError(f"{at(int(np.flatnonzero(repeated)[0]))} uses a vertex twice")
    check_unreferenced(mesh.n_vertices, f, where)
    check_zero_length_edges(mesh.vertices, f, at)
    # areas of the design scaled to a unit diagonal: large coordinates would overflow squared
    lowest = mesh.vertices.min(axis=0)
    scale = max(safe_norm(mesh.vertices.max(axis=0) - lowest), 1e-300)
    p = (mesh.vertices[f] - lowest) / scale
    # area of both triangulations: a bow-tie or a collapsed quad has a tiny one
    tri_a = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) + \
        0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]), axis=1)
    tri_b = 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 1], p[:, 3] - p[:, 1]), axis=1) + \
        0.5 * np.linalg.norm(np.cross(p[:, 0] - p[:, 1], p[:, 3] - p[:, 1]), axis=1)
    degenerate = np.minimum(tri_a, tri_b) <= DEFAULT_TOLERANCES.zero_area
    if degenerate.any():
        raise DesignError(f"{at(int(np.flatnonzero(degenerate)[0]))} is degenerate (zero area)")

    check_edges(mesh.halfedges, mesh.halfedge_edge, mesh.edges, 4, at)
    check_single_vertex_contacts(mesh, where)
    return mesh
