"""What quad meshes and triangle surfaces share: checked vertex/face arrays, unique edges, and the
edge checks (manifold, consistently oriented) with messages naming the face."""
from __future__ import annotations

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
