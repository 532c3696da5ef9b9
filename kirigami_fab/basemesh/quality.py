"""How close a quad mesh is to an orthogonal net and to a principal net of a reference surface.

- orthogonality: per face, the deviation from 90 degrees of the angle between the face's two
  midlines (p1 + p2 - p0 - p3 and p2 + p3 - p0 - p1); zero exactly when the diagonals are
  equally long -- the discrete orthogonal net of the geometrylab family;
- planarity: distance between the diagonals / mean edge length (the solver's Pl-Err): a
  planar-quad mesh is a discrete conjugate net;
- conjugacy: for the unit midlines m_u, m_v (projected to the reference's tangent plane) and
  the reference's smoothed shape operator II at the face centre, the angle
  psi = asin(min(1, 2 |II(m_u, m_v)| / (k1 - k2))) / 2 in degrees: zero when the midlines are
  conjugate, and for orthogonal midlines exactly their angle to the principal directions.
  Measured only where the surface is clearly anisotropic ((k1 - k2) / max|k| > 0.3); at
  umbilics and on flat parts every orthogonal net is principal, so orthogonality says it all;
- surface distance: vertex distance to the reference / its bounding-box diagonal (Pr-Err).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..mesh.quadmesh import QuadMesh
from ..mesh.proximity import TriangleProximity
from ..mesh.trisurface import TriSurface
from ..vectors import unit


@dataclass(frozen=True)
class NetQuality:
    angle_dev_max: float     # degrees
    angle_dev_mean: float
    angle_dev_p95: float
    planarity_max: float     # / mean edge length
    planarity_avg: float
    conjugacy_max: float     # degrees, see module docstring (nan: no anisotropic face / no reference)
    conjugacy_avg: float
    conjugacy_p95: float
    conjugacy_coverage: float  # fraction of faces where conjugacy is measured
    surface_err_max: float   # / bbox diagonal of the reference
    surface_err_avg: float
    n_faces: int
    n_vertices: int
    irregular_vertices: int  # interior vertices of valence != 4
    odd_valence_vertices: int

    def as_dict(self) -> dict:
        return {k: (float(v) if isinstance(v, float) else int(v)) for k, v in asdict(self).items()}

    def summary(self) -> str:
        return (f"{self.n_faces} quads, {self.n_vertices} vertices; orthogonality dev max {self.angle_dev_max:.2f} deg, "
                f"mean {self.angle_dev_mean:.2f} deg; planarity max {self.planarity_max:.2e}, avg {self.planarity_avg:.2e}; "
                f"conjugacy max {self.conjugacy_max:.2f} deg, avg {self.conjugacy_avg:.2f} deg on {100 * self.conjugacy_coverage:.0f}% of faces; "
                f"surface err max {self.surface_err_max:.2e}; irregular {self.irregular_vertices}, "
                f"odd {self.odd_valence_vertices}")


def midlines(vertices: np.ndarray, faces: np.ndarray):
    p = vertices[faces]
    mu = 0.5 * (p[:, 1] + p[:, 2] - p[:, 0] - p[:, 3])
    mv = 0.5 * (p[:, 2] + p[:, 3] - p[:, 0] - p[:, 1])
    return mu, mv


def angle_deviation(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) |90 - angle(midlines)| in degrees."""
    mu, mv = midlines(vertices, faces)
    c = (mu * mv).sum(1) / np.maximum(np.linalg.norm(mu, axis=1) * np.linalg.norm(mv, axis=1), 1e-300)
    return np.degrees(np.abs(np.arcsin(np.clip(c, -1, 1))))


def planarity(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) distance between the diagonals (absolute length)."""
    p = vertices[faces]
    d1, d2 = p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]
    n = np.cross(d1, d2)
    return np.abs(((p[:, 1] - p[:, 0]) * n).sum(1)) / np.maximum(np.linalg.norm(n, axis=1), 1e-300)


def torus_misalignment(mesh) -> np.ndarray:
    """(m,) degrees between a torus quad mesh's face midlines and the torus's principal directions.

    The torus is about the z axis; its exact principal directions are its parallels and meridians.
    The angle is 0 for a principal net.
    """
    V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    mu, mv = midlines(V, F)
    c = V[F].mean(axis=1)
    par = np.column_stack([-c[:, 1], c[:, 0], np.zeros(len(c))])
    par /= np.linalg.norm(par, axis=1, keepdims=True)

    def angle(m):
        m = m / np.linalg.norm(m, axis=1, keepdims=True)
        a = np.degrees(np.arccos(np.clip(np.abs((m * par).sum(1)), 0, 1)))
        return np.minimum(a, 90 - a)

    return np.maximum(angle(mu), angle(mv))


class Reference:
    """A reference surface with closest-point queries and a smoothed curvature tensor.

    Closest points: :class:`~kirigami_fab.mesh.proximity.TriangleProximity` (exact; ``candidates``
    is the size of its first guess).
    """

    def __init__(self, surface: TriSurface, curvature_smoothing: int = 2, curvature_surface: TriSurface | None = None,
                 candidates: int = 8):
        self.surface = surface
        self._proximity = TriangleProximity(surface.vertices, surface.faces, candidates)
        self._curv_surface = curvature_surface if curvature_surface is not None else surface
        self._smoothing = curvature_smoothing
        self._tensor = None

    @property
    def tensor(self):
        if self._tensor is None:
            from .fields import curvature_tensor

            self._tensor = curvature_tensor(self._curv_surface, self._smoothing)
        return self._tensor

    def smooth_normals(self, points: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """(k, 3) unit normals at points on the given faces, interpolated from the vertex normals."""
        T = self.surface.vertices[self.surface.faces[faces]]
        a, b, c = T[:, 0], T[:, 1], T[:, 2]
        n = np.cross(b - a, c - a)
        nn = np.maximum((n * n).sum(1), 1e-300)
        w1 = (np.cross(points - a, c - a) * n).sum(1) / nn
        w2 = (np.cross(b - a, points - a) * n).sum(1) / nn
        w = np.clip(np.column_stack([1 - w1 - w2, w1, w2]), 0.0, 1.0)
        vn = self.surface.vertex_normals[self.surface.faces[faces]]
        out = (w[:, :, None] * vn).sum(1)
        return unit(out)

    def closest(self, points: np.ndarray):
        """(closest (k,3), distance (k,), face (k,))."""
        return self._proximity.closest(points)


def conjugacy(mesh_vertices: np.ndarray, faces: np.ndarray, reference: Reference):
    """(m,) conjugacy angle psi in degrees per face and (m,) bool: faces where it is defined."""
    mu, mv = midlines(mesh_vertices, faces)
    centre = mesh_vertices[faces].mean(axis=1)
    _, _, f = reference.closest(centre)
    T = reference.tensor
    k1, k2, _ = T.principal
    k1, k2 = k1[f], k2[f]
    kappa = np.maximum(np.abs(k1), np.abs(k2))
    n = reference.surface.face_normals[f]
    mu = mu - (mu * n).sum(1, keepdims=True) * n
    mv = mv - (mv * n).sum(1, keepdims=True) * n
    mu, mv = unit(mu), unit(mv)
    gap = np.maximum(k1 - k2, 1e-300)
    psi = 0.5 * np.degrees(np.arcsin(np.clip(2 * np.abs(T.second_form(mu, mv, f)) / gap, 0.0, 1.0)))
    defined = (k1 - k2) > 0.3 * (kappa + 1.0 / reference.surface.bbox_diagonal)
    return psi, defined


def net_quality(mesh: QuadMesh, reference: Reference | None = None) -> NetQuality:
    V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    ang = angle_deviation(V, F)
    pl = planarity(V, F) / mesh.mean_edge_length
    if reference is not None:
        conj, ok = conjugacy(V, F, reference)
        coverage = float(ok.mean())
        if ok.any():
            cmax, cavg, cp95 = float(conj[ok].max()), float(conj[ok].mean()), float(np.percentile(conj[ok], 95))
        else:
            cmax = cavg = cp95 = float("nan")
        _, d, _ = reference.closest(V)
        d = d / reference.surface.bbox_diagonal
        smax, savg = float(d.max()), float(d.mean())
    else:
        cmax = cavg = cp95 = smax = savg = float("nan")
        coverage = 0.0
    interior = ~mesh.boundary_vertices
    val = mesh.valence[interior]
    return NetQuality(float(ang.max()), float(ang.mean()), float(np.percentile(ang, 95)), float(pl.max()), float(pl.mean()),
                      cmax, cavg, cp95, coverage, smax, savg, mesh.n_faces, mesh.n_vertices, int((val != 4).sum()), int((val % 2 == 1).sum()))
