"""What quad meshes and triangle surfaces share: checked vertex/face arrays, unique edges, and the
edge checks (manifold, consistently oriented) with messages naming the face."""
from __future__ import annotations

from functools import cached_property
from typing import Callable

import numpy as np

from .._arrays import frozen_array
from ..errors import DesignError


def validated_polygon_arrays(vertices, faces, corners: int, source: str, what: str = "faces"):
    """Read-only (vertices (n, 3) float64, faces (m, corners) int64); DesignError on bad shapes or indices."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise DesignError(f"{source}: vertices must have shape (n, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != corners:
        raise DesignError(f"{source}: {what} must have shape (m, {corners}), got {faces.shape}")
    if len(faces) == 0:
        raise DesignError(f"{source}: the mesh has no faces")
    if not np.issubdtype(faces.dtype, np.integer):
        raise DesignError(f"{source}: face indices must be integers")
    bad = np.flatnonzero(((faces < 0) | (faces >= len(vertices))).any(axis=1))
    if len(bad):
        raise DesignError(f"{source}: face {bad[0]} has a vertex index out of range 0..{len(vertices) - 1}")
    return frozen_array(vertices), frozen_array(faces, dtype=np.int64)


def face_halfedges(faces: np.ndarray) -> np.ndarray:
    """(corners*m, 2) directed edges, face-major: halfedge c*f+k runs faces[f,k] -> faces[f,k+1]."""
    return frozen_array(np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2))


def unique_edges(halfedges: np.ndarray):
    """(edges (e, 2) sorted i < j, halfedge -> edge index, halfedges per edge)."""
    edges, inverse, counts = np.unique(np.sort(halfedges, axis=1), axis=0, return_inverse=True, return_counts=True)
    return edges, inverse.reshape(-1), counts


def check_edges(halfedges: np.ndarray, halfedge_edge: np.ndarray, edges: np.ndarray, corners: int,
                at: Callable[[int], str]) -> None:
    """DesignError for an edge shared by more than two faces or used twice in one direction."""
    face_of_he = np.repeat(np.arange(len(halfedges) // corners), corners)
    counts = np.bincount(halfedge_edge, minlength=len(edges))
    if (counts > 2).any():
        e = int(np.flatnonzero(counts > 2)[0])
        faces = np.unique(face_of_he[halfedge_edge == e])
        i, j = edges[e]
        raise DesignError(f"{at(int(faces[-1]))}: edge ({i}, {j}) is non-manifold (shared by faces {faces.tolist()})")
    directed, dcounts = np.unique(halfedges, axis=0, return_counts=True)
    if (dcounts > 1).any():
        i, j = directed[int(np.flatnonzero(dcounts > 1)[0])]
        faces = face_of_he[(halfedges[:, 0] == i) & (halfedges[:, 1] == j)]
        raise DesignError(f"{at(int(faces[-1]))}: orientation inconsistent with face {int(faces[0])} along edge ({i}, {j})")


class SurfaceTopology:
    """Topology and angle defects of a polygon surface, for any class with ``vertices``, ``faces``,
    ``edges``, ``edge_faces``, ``boundary_edges``, ``boundary_vertices``, ``n_vertices`` and
    ``n_faces`` (QuadMesh and TriSurface), so cutting and field code runs on either."""

    @cached_property
    def euler_characteristic(self) -> int:
        used = np.unique(self.faces).size
        return int(used - len(self.edges) + self.n_faces)

    @cached_property
    def n_boundary_loops(self) -> int:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        b = self.edges[self.boundary_edges]
        if len(b) == 0:
            return 0
        verts, inv = np.unique(b, return_inverse=True)
        inv = inv.reshape(-1, 2)
        g = coo_matrix((np.ones(len(b)), (inv[:, 0], inv[:, 1])), shape=(len(verts), len(verts)))
        return int(connected_components(g, directed=False)[0])

    @cached_property
    def face_adjacency_matrix(self):
        from scipy.sparse import coo_matrix

        ef = self.edge_faces
        inner = (ef >= 0).all(axis=1)
        a, b = ef[inner, 0], ef[inner, 1]
        m = self.n_faces
        return coo_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(m, m)).tocsr()

    @cached_property
    def n_components(self) -> int:
        from scipy.sparse.csgraph import connected_components

        return int(connected_components(self.face_adjacency_matrix, directed=False)[0])

    @cached_property
    def genus(self) -> int:
        """Genus of a connected surface: chi = 2 - 2g - b."""
        return int((2 - self.euler_characteristic - self.n_boundary_loops) // 2)

    @cached_property
    def is_disk(self) -> bool:
        return self.n_components == 1 and self.n_boundary_loops == 1 and self.euler_characteristic == 1

    @cached_property
    def angle_defect(self) -> np.ndarray:
        """(n,) 2pi - sum of corner angles (pi - sum at boundary vertices): discrete Gauss curvature."""
        p = self.vertices[self.faces]
        k_corners = self.faces.shape[1]
        total = np.zeros(self.n_vertices)
        for k in range(k_corners):
            a = p[:, (k + 1) % k_corners] - p[:, k]
            b = p[:, (k - 1) % k_corners] - p[:, k]
            ang = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), (a * b).sum(axis=1))
            np.add.at(total, self.faces[:, k], ang)
        return frozen_array(np.where(self.boundary_vertices, np.pi, 2 * np.pi) - total)
