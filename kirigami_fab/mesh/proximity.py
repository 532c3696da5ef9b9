"""Closest points on a triangle mesh: candidate triangles by the nearest centroids (cKDTree), then the
exact point-triangle distance to each, vectorised. Exact whenever the true closest triangle is
among the candidates, which holds on smooth meshes for points near the surface (the use here)."""
from __future__ import annotations

from functools import cached_property

import numpy as np


class TriangleProximity:
    """Closest-point queries on ``(vertices (n, 3), triangles (t, 3))``; the tree is built once."""

    def __init__(self, vertices, triangles, candidates: int = 12):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self._k = int(min(candidates, len(self.triangles)))

    @cached_property
    def _tree(self):
        from scipy.spatial import cKDTree

        return cKDTree(self.vertices[self.triangles].mean(axis=1))

    @cached_property
    def triangle_normals(self) -> np.ndarray:
        p = self.vertices[self.triangles]
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)

    @cached_property
    def bbox_diagonal(self) -> float:
        return float(np.linalg.norm(self.vertices.max(axis=0) - self.vertices.min(axis=0)))

    def closest(self, points):
        """(feet (k, 3), distances (k,), triangle index (k,))."""
        q = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        _, cand = self._tree.query(q, k=self._k)
        cand = np.asarray(cand).reshape(len(q), -1)
        T = self.vertices[self.triangles[cand]]                      # (k, c, 3, 3)
        P = q[:, None, :]
        best = _closest_on_triangles(P, T[:, :, 0], T[:, :, 1], T[:, :, 2])
        d = np.linalg.norm(best - P, axis=2)
        pick = np.argmin(d, axis=1)
        rows = np.arange(len(q))
        return best[rows, pick], d[rows, pick], cand[rows, pick]


def as_proximity(reference) -> TriangleProximity:
    """Accept a TriangleProximity or a (vertices, triangles) pair."""
    return reference if isinstance(reference, TriangleProximity) else TriangleProximity(*reference)


def _closest_on_segment(P, A, B):
    ab = B - A
    t = np.clip(((P - A) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    return A + t[..., None] * ab


def _closest_on_triangles(P, A, B, C):
    """Closest points on triangles ABC (broadcast, (..., 3)) to points P."""
    n = np.cross(B - A, C - A)
    nn = np.maximum((n * n).sum(-1), 1e-300)
    proj = P - (((P - A) * n).sum(-1) / nn)[..., None] * n
    # barycentric signs of the projection
    inside = ((np.cross(B - A, proj - A) * n).sum(-1) >= 0) & ((np.cross(C - B, proj - B) * n).sum(-1) >= 0) & \
        ((np.cross(A - C, proj - C) * n).sum(-1) >= 0)
    e = [_closest_on_segment(P, A, B), _closest_on_segment(P, B, C), _closest_on_segment(P, C, A)]
    d = np.stack([np.linalg.norm(x - P, axis=-1) for x in e], axis=-1)
    k = np.argmin(d, axis=-1)
    edge_best = np.where((k == 0)[..., None], e[0], np.where((k == 1)[..., None], e[1], e[2]))
    return np.where(inside[..., None], proj, edge_best)


