"""Reference-surface proximity of base vertices.

Distance to the tangent plane of the reference, r = n . (p - p0) / s, linear in the unknowns
(tangential sliding is free).
"""
from __future__ import annotations

import numpy as np

from ..blocks import LinearBlock, linear_block
from ..unknowns import Unknowns
from ...vectors import unit


def proximity_block(unknowns: Unknowns, base_vertex_class: np.ndarray, foot_points: np.ndarray,
                    normals: np.ndarray, scale: float, weight) -> LinearBlock:
    """``weight`` one number, or one per base vertex (the hold on vertices left off the reference)."""
    n = len(base_vertex_class)
    w = np.broadcast_to(np.sqrt(np.asarray(weight, dtype=np.float64)) / scale, (n,))
    cols = unknowns.columns("M", base_vertex_class)               # (n, 3)
    rows = np.repeat(np.arange(n)[:, None], 3, axis=1)
    b = w * np.einsum("ij,ij->i", normals, foot_points)
    return linear_block("proximity", rows, cols, w[:, None] * normals, b, n, unknowns.size, decays=False)


#: the boundary term's weight relative to the tangent-plane term's
BOUNDARY_WEIGHT_SHARE = 1.0


def boundary_edges_of(base, original=None, origin=None) -> np.ndarray:
    """(k, 2) boundary edges of ``base`` that are boundary edges of the design itself.

    With cuts (``origin`` maps a vertex of the cut base mesh to ``original``'s), the slits are
    left out.
    """
    edges, edge_faces = np.asarray(base.edges), np.asarray(base.edge_faces)
    boundary = edges[(edge_faces < 0).any(axis=1)]
    if original is None or origin is None:
        return boundary
    origin = np.asarray(origin)
    kept = np.sort(np.asarray(original.edges)[(np.asarray(original.edge_faces) < 0).any(axis=1)], axis=1)
    mapped = np.sort(origin[boundary], axis=1)
    keys = lambda e: e[:, 0].astype(np.int64) * (int(origin.max()) + 1) + e[:, 1]
    return boundary[np.isin(keys(mapped), keys(kept))]


def boundary_proximity_block(unknowns: Unknowns, base_vertex_class: np.ndarray, vertices: np.ndarray,
                             normals: np.ndarray, boundary_edges: np.ndarray, scale: float,
                             weight: float) -> LinearBlock:
    """The tangential counterpart of :func:`proximity_block` on the boundary.

    Both ends of every boundary edge stay on the line through their start perpendicular to the edge
    within the surface, r = m . (p - p0) / s with m = edge direction x surface normal. The
    tangent-plane term alone lets boundary vertices slide off the design (docs/decisions.md, boundary
    proximity); along the boundary they stay free.
    """
    if len(boundary_edges) == 0:
        return linear_block("boundary_proximity", np.zeros((0, 3), int), np.zeros((0, 3), int), np.zeros((0, 3)),
                            np.zeros(0), 0, unknowns.size, decays=False)
    a, b = boundary_edges[:, 0], boundary_edges[:, 1]
    direction = vertices[b] - vertices[a]
    m = unit(np.cross(direction, normals[a] + normals[b]))
    ends = np.concatenate([a, b])
    m = np.concatenate([m, m])
    n = len(ends)
    w = np.sqrt(weight * BOUNDARY_WEIGHT_SHARE) / scale
    cols = unknowns.columns("M", base_vertex_class[ends])
    rows = np.repeat(np.arange(n)[:, None], 3, axis=1)
    return linear_block("boundary_proximity", rows, cols, w * m, w * np.einsum("ij,ij->i", m, vertices[ends]), n,
                        unknowns.size, decays=False)
