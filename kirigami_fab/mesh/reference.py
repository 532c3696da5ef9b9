"""The reference surface a kirigami approximates, with closest points.

- :class:`AnalyticReference`: a built-in :class:`~kirigami_fab.mesh.surfaces.DesignSurface`; the
  closest point is found by Gauss-Newton on the parametrisation, (u, v) kept in the patch's
  domain and warm-started from the previous call (the solver re-projects every evaluation);
- :class:`MeshReference`: a triangulated input; the closest point on its triangles.

``closest(points)`` returns ``(foot (k, 3), direction (k, 3))``: the direction is the unit
gradient of the distance function at the points -- the surface normal at an interior foot (so
``direction . (p - foot)`` is the signed distance) and ``(p - foot) / |p - foot|`` where the foot
lies on the patch boundary.
"""
from __future__ import annotations

import numpy as np

from .surfaces import DesignSurface


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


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
        normal = _unit(np.cross(fu, fv))
        d = points - f
        on_edge = ((self.uv <= self.lo + 1.5 * self.h) | (self.uv >= self.hi - 1.5 * self.h)).any(axis=1)
        length = np.linalg.norm(d, axis=1)
        tangential = np.linalg.norm(d - np.einsum("ij,ij->i", d, normal)[:, None] * normal, axis=1)
        use_d = on_edge & (tangential > 1e-9 * np.maximum(length, 1e-300)) & (length > 0)
        direction = np.where(use_d[:, None], _unit(d), normal)
        return f, direction

    def distance(self, points: np.ndarray) -> np.ndarray:
        foot, _ = self.closest(points)
        return np.linalg.norm(np.asarray(points) - foot, axis=1)


class MeshReference:
    """Closest points on a triangle mesh (the triangulated input)."""

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray):
        import trimesh

        self.mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(triangles), process=False)
        self.normals = np.asarray(self.mesh.face_normals)

    def closest(self, points: np.ndarray):
        import trimesh

        points = np.asarray(points, dtype=np.float64)
        foot, _, tri = trimesh.proximity.closest_point(self.mesh, points)
        normal = self.normals[tri]
        d = points - foot
        length = np.linalg.norm(d, axis=1)
        tangential = np.linalg.norm(d - np.einsum("ij,ij->i", d, normal)[:, None] * normal, axis=1)
        use_d = (tangential > 1e-6 * np.maximum(length, 1e-300)) & (length > 0)
        return np.asarray(foot), np.where(use_d[:, None], _unit(d), normal)

    def distance(self, points: np.ndarray) -> np.ndarray:
        foot, _ = self.closest(points)
        return np.linalg.norm(np.asarray(points) - foot, axis=1)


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
