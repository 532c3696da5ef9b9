"""Closest points: one engine for every triangle mesh, and the references the solver stays near.

- :class:`TriangleProximity`: exact closest points on a triangle mesh. A first guess from the
  triangles with the nearest centroids (cKDTree), then every triangle whose centroid lies within
  (that distance + its centroid-to-corner radius) -- no other triangle can hold a closer point --
  with the exact point-triangle distance, vectorised. The triangles are grouped by radius (one
  tree per doubling), so that a few large triangles do not widen the search for all (an
  ellipsoid patch's reference in confocal coordinates: radii up to 17x the median);
- :class:`AnalyticReference`: a built-in :class:`~kirigami_fab.mesh.surfaces.DesignSurface`; the
  closest point is found by Gauss-Newton on the parametrisation, (u, v) kept in the patch's
  domain and warm-started from the previous call (the solver re-projects every evaluation);
- :class:`MeshReference`: a triangulated input, through :class:`TriangleProximity`.

A reference's ``closest(points)`` returns ``(foot (k, 3), direction (k, 3))``: the direction is
the unit gradient of the distance function at the points -- the surface normal at an interior
foot (so ``direction . (p - foot)`` is the signed distance) and ``(p - foot) / |p - foot|`` where
the foot lies on the patch boundary.
"""
from __future__ import annotations

from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from ..vectors import unit
from .surfaces import DesignSurface


class TriangleProximity:
    """Closest-point queries on ``(vertices (n, 3), triangles (t, 3))``; the tree is built once."""

    def __init__(self, vertices, triangles, candidates: int = 12):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self._k = int(min(candidates, len(self.triangles)))
        self._last = None      # (points, (feet, distances, triangles)) of the last query

    @cached_property
    def _corners(self) -> np.ndarray:
        return self.vertices[self.triangles]

    @cached_property
    def _centroids(self) -> np.ndarray:
        p = self._corners
        return (p[:, 0] + p[:, 1] + p[:, 2]) / 3.0         # = p.mean(axis=1), in the same order, without its overhead

    @cached_property
    def _tree(self):
        return cKDTree(self._centroids)

    @cached_property
    def triangle_normals(self) -> np.ndarray:
        p = self._corners
        return unit(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))

    @cached_property
    def _radius(self) -> float:
        return float(self._radii.max())

    @cached_property
    def _radii(self) -> np.ndarray:
        d = self._corners - self._centroids[:, None]
        return np.sqrt((d * d).sum(axis=2)).max(axis=1)        # np.linalg.norm's sum, in its order

    @cached_property
    def _radius_groups(self) -> list:
        """[(tree over the group's centroids or None for all, triangle ids, the group's largest radius)]."""
        r = self._radii
        median = float(np.median(r))
        if not median > 0 or r.max() <= 2.0 * median:
            return [(None, None, float(r.max()))]
        group = np.maximum(np.ceil(np.log2(np.maximum(r, median) / median)), 1).astype(np.int64)
        centroids = self._centroids
        out = []
        for g in np.unique(group):
            ids = np.flatnonzero(group == g)
            out.append((cKDTree(centroids[ids]), ids, float(r[ids].max())))
        return out

    @cached_property
    def bbox_diagonal(self) -> float:
        """Diagonal of the bounding box along the principal axes: the size Pr-Err is relative to.

        An axis-aligned box would change with the design's placement, and so would Pr-Err.
        """
        centred = self.vertices - self.vertices.mean(axis=0)
        axes = np.linalg.svd(centred, full_matrices=False)[2]
        local = centred @ axes.T
        return float(np.linalg.norm(local.max(axis=0) - local.min(axis=0)))

    def _nearest_of(self, q, cand):
        T = self.vertices[self.triangles[cand]]
        best = _closest_on_triangles(q, T[..., 0, :], T[..., 1, :], T[..., 2, :])
        return best, np.linalg.norm(best - q, axis=-1)

    def closest(self, points):
        """(feet (k, 3), distances (k,), triangle index (k,)).

        The last query's answer is kept: a solve asks for the same points twice (the last LM
        round's check and the verification).
        """
        q = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self._last is not None and self._last[0].shape == q.shape and np.array_equal(self._last[0], q):
            return tuple(a.copy() for a in self._last[1])
        foot, dist, tri = self._closest(q)
        self._last = (q.copy(), (foot.copy(), dist.copy(), tri.copy()))
        return foot, dist, tri

    def _closest(self, q):
        _, cand = self._tree.query(q, k=self._k)
        cand = np.asarray(cand).reshape(len(q), -1)
        best, d = self._nearest_of(q[:, None, :], cand)
        pick = np.argmin(d, axis=1)
        rows = np.arange(len(q))
        foot, dist, tri = best[rows, pick], d[rows, pick], cand[rows, pick]
        # exactness: any closer triangle has its centroid within dist + its radius
        owners, flats = [], []
        for tree, ids, radius in self._radius_groups:
            balls = (tree or self._tree).query_ball_point(q, dist + radius + 1e-12 * self.bbox_diagonal)
            counts = np.array([len(b) for b in balls])
            if counts.sum():
                owners.append(np.repeat(rows, counts))
                flat = np.concatenate([np.asarray(b, dtype=np.int64) for b in balls if len(b)])
                flats.append(flat if ids is None else ids[flat])
        if owners:
            owner, flat = np.concatenate(owners), np.concatenate(flats)
            fb, fd = self._nearest_of(q[owner], flat)
            order = np.lexsort((flat, fd, owner))              # per point, nearest first, then lowest index
            first = order[np.r_[True, owner[order][1:] != owner[order][:-1]]]
            better = fd[first] < dist[owner[first]]
            who = owner[first][better]
            foot[who], dist[who], tri[who] = fb[first][better], fd[first][better], flat[first][better]
        return foot, dist, tri


def as_proximity(reference) -> TriangleProximity:
    """Accept a TriangleProximity or a (vertices, triangles) pair."""
    return reference if isinstance(reference, TriangleProximity) else TriangleProximity(*reference)


class AnalyticReference:
    """Closest points on an analytic design surface (parameters clamped to its domain)."""

    def __init__(self, surface, uv0: np.ndarray, *, iterations: int = 12):
        self.surface = surface
        u0, u1, v0, v1 = surface.parameter_domain
        self.lo = np.array([u0, v0])
        self.hi = np.array([u1, v1])
        self.h = 1e-6 * (self.hi - self.lo)
        self.uv = np.array(uv0, dtype=np.float64)
        self.iterations = iterations

    def _frame(self, uv):
        s = self.surface
        f = s.points(uv[:, 0], uv[:, 1])
        fu = (s.points(uv[:, 0] + self.h[0], uv[:, 1]) - s.points(uv[:, 0] - self.h[0], uv[:, 1])) / (2 * self.h[0])
        fv = (s.points(uv[:, 0], uv[:, 1] + self.h[1]) - s.points(uv[:, 0], uv[:, 1] - self.h[1])) / (2 * self.h[1])
        return f, fu, fv

    def project(self, points: np.ndarray, uv: np.ndarray | None = None) -> np.ndarray:
        """(k, 2) parameters of the closest points (Gauss-Newton, clamped to the domain)."""
        uv = np.array(self.uv if uv is None else uv, dtype=np.float64)
        lo, hi = self.lo + self.h, self.hi - self.h
        for _ in range(self.iterations):
            f, fu, fv = self._frame(uv)
            d = points - f
            a = np.einsum("ij,ij->i", fu, fu)
            b = np.einsum("ij,ij->i", fu, fv)
            c = np.einsum("ij,ij->i", fv, fv)
            gu = np.einsum("ij,ij->i", fu, d)
            gv = np.einsum("ij,ij->i", fv, d)
            det = a * c - b * b
            step = np.column_stack([(c * gu - b * gv) / det, (a * gv - b * gu) / det])
            new = np.clip(uv + step, lo, hi)
            moved = np.abs(new - uv).max(axis=1)
            uv = new
            if moved.max() <= 1e-13 * float((self.hi - self.lo).max()):
                break
        return uv

    def closest(self, points: np.ndarray):
        points = np.asarray(points, dtype=np.float64)
        self.uv = self.project(points)
        f, fu, fv = self._frame(self.uv)
        normal = unit(np.cross(fu, fv))
        d = points - f
        on_edge = ((self.uv <= self.lo + 1.5 * self.h) | (self.uv >= self.hi - 1.5 * self.h)).any(axis=1)
        length = np.linalg.norm(d, axis=1)
        tangential = np.linalg.norm(d - np.einsum("ij,ij->i", d, normal)[:, None] * normal, axis=1)
        use_d = on_edge & (tangential > 1e-9 * np.maximum(length, 1e-300)) & (length > 0)
        direction = np.where(use_d[:, None], unit(d), normal)
        return f, direction

    def distance(self, points: np.ndarray) -> np.ndarray:
        foot, _ = self.closest(points)
        return np.linalg.norm(np.asarray(points) - foot, axis=1)


class MeshReference:
    """Closest points on a triangle mesh (the triangulated input)."""

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray):
        self.proximity = TriangleProximity(vertices, triangles)

    def closest(self, points: np.ndarray):
        points = np.asarray(points, dtype=np.float64)
        foot, _, tri = self.proximity.closest(points)
        normal = self.proximity.triangle_normals[tri]
        d = points - foot
        length = np.linalg.norm(d, axis=1)
        tangential = np.linalg.norm(d - np.einsum("ij,ij->i", d, normal)[:, None] * normal, axis=1)
        use_d = (tangential > 1e-6 * np.maximum(length, 1e-300)) & (length > 0)
        return foot, np.where(use_d[:, None], unit(d), normal)

    def distance(self, points: np.ndarray) -> np.ndarray:
        return self.proximity.closest(points)[1]


def reference_for(design, base, origin: np.ndarray | None = None):
    """The reference of a design: analytic for built-in surfaces, else the triangulated base mesh."""
    if isinstance(design, DesignSurface):
        u, v = design.parameters()
        uv = np.column_stack([u, v])
        if origin is not None:
            uv = uv[origin]
        return AnalyticReference(design, uv)
    vertices = np.asarray(base.vertices)
    return MeshReference(vertices, base.triangles())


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
