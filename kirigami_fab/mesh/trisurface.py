"""A triangle mesh used as a reference surface (from STL/OBJ/PLY or sampled), read-only.

Derived quantities (edges, adjacency, per-face frames, cotangent Laplacian) are cached
properties over the two source arrays. Construction checks shapes and index ranges only;
:func:`check_tri_surface` does the geometric and manifold checks (called by the readers).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.sparse import coo_matrix, diags

from .._arrays import frozen_array
from ..errors import DesignError
from ..linalg import spd_factor
from ..tolerances import DEFAULT_TOLERANCES
from .polygon_arrays import SurfaceTopology, check_edges, validated_polygon_arrays
from .validate import check_coordinate_range, check_zero_length_edges, nonmanifold_vertex, safe_norm


@dataclass(frozen=True, eq=False)
class TriSurface(SurfaceTopology):
    """vertices (n, 3) float64, faces (m, 3) int64 (counter-clockwise seen from the normal side)."""

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "surface"
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self):
        vertices, faces = validated_polygon_arrays(self.vertices, self.faces, 3, self.source, "triangles")
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)

    # ---- geometry ---------------------------------------------------------------------------
    @cached_property
    def _face_cross(self) -> np.ndarray:
        p = self.vertices[self.faces]
        return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])

    @cached_property
    def face_areas(self) -> np.ndarray:
        return frozen_array(0.5 * np.linalg.norm(self._face_cross, axis=1))

    @cached_property
    def face_normals(self) -> np.ndarray:
        n = self._face_cross
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return frozen_array(n / np.where(length > 0, length, 1.0))

    @cached_property
    def face_centroids(self) -> np.ndarray:
        return frozen_array(self.vertices[self.faces].mean(axis=1))

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted unit vertex normals."""
        acc = np.zeros((self.n_vertices, 3))
        for k in range(3):
            np.add.at(acc, self.faces[:, k], self._face_cross)
        length = np.linalg.norm(acc, axis=1, keepdims=True)
        return frozen_array(acc / np.where(length > 0, length, 1.0))

    @cached_property
    def face_frames(self) -> np.ndarray:
        """(m, 2, 3) orthonormal tangent frame (e1, e2) per face; e1 along edge 0->1, e2 = n x e1."""
        p = self.vertices[self.faces]
        e1 = p[:, 1] - p[:, 0]
        e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
        e2 = np.cross(self.face_normals, e1)
        return frozen_array(np.stack([e1, e2], axis=1))

    @cached_property
    def area(self) -> float:
        return float(self.face_areas.sum())

    @cached_property
    def cotangent_laplacian(self):
        """(n, n) csr, positive semi-definite: sum over edges of w_ij (x_i - x_j)^2 with cot weights."""
        p = self.vertices[self.faces]
        rows, cols, vals = [], [], []
        for k in range(3):
            i, j = self.faces[:, (k + 1) % 3], self.faces[:, (k + 2) % 3]
            a = p[:, (k + 1) % 3] - p[:, k]
            b = p[:, (k + 2) % 3] - p[:, k]
            cot = (a * b).sum(axis=1) / np.maximum(np.linalg.norm(np.cross(a, b), axis=1), 1e-300)
            w = 0.5 * cot
            rows += [i, j, i, j]
            cols += [j, i, i, j]
            vals += [-w, -w, w, w]
        n = self.n_vertices
        return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()

    @cached_property
    def gradient_operator(self):
        """(3m, n) csr: the per-face gradient (rows 3f..3f+2 = x, y, z of face f) of a P1 function."""
        p = self.vertices[self.faces]
        n = self.face_normals
        twice_area = np.maximum(2 * self.face_areas, 1e-300)[:, None]
        rows, cols, vals = [], [], []
        base = 3 * np.arange(self.n_faces)
        for k in range(3):
            opposite = p[:, (k + 2) % 3] - p[:, (k + 1) % 3]
            g = np.cross(n, opposite) / twice_area       # gradient of the hat function of corner k
            for c in range(3):
                rows.append(base + c)
                cols.append(self.faces[:, k])
                vals.append(g[:, c])
        return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(3 * self.n_faces, self.n_vertices)).tocsr()

    def with_vertices(self, vertices) -> "TriSurface":
        return TriSurface(vertices, self.faces, name=self.name, source=self.source)


def canonical_order(vertices, triangles) -> tuple[np.ndarray, np.ndarray]:
    """Vertices sorted by position and triangles by their vertices (each keeps its orientation).

    OpenCASCADE lists the faces of a shape in an order that changes from run to run; sorting makes
    a tessellated part, and so the base mesh built from it, the same in every run.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    order = np.lexsort(np.round(vertices, 9).T[::-1])
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    triangles = rank[np.asarray(triangles)]
    first = np.argmin(triangles, axis=1)
    triangles = np.take_along_axis(triangles, (first[:, None] + np.arange(3)) % 3, axis=1)
    triangles = triangles[np.lexsort(triangles.T[::-1])]
    return vertices[order], triangles


def check_tri_surface(surface: TriSurface, *, face_name=None) -> TriSurface:
    """Raise :class:`DesignError` for the first problem, naming the face.

    ``face_name(f)`` names triangle f in messages (e.g. "face 3 (line 12)" of the source file).

    Checks: finite coordinates, repeated corners, zero-area faces, non-manifold edges,
    inconsistent orientation, non-manifold vertices (two fans meeting in one vertex).
    """
    where = surface.source

    def at(face: int) -> str:
        return f"{where}: {face_name(face) if face_name is not None else f'face {face}'}"

    check_coordinate_range(surface.vertices, where)
    f = surface.faces
    s = np.sort(f, axis=1)
    repeated = (s[:, 1:] == s[:, :-1]).any(axis=1)
    if repeated.any():
        raise DesignError(f"{at(int(np.flatnonzero(repeated)[0]))} uses a vertex twice")
    check_zero_length_edges(surface.vertices, f, at)
    # areas at a unit diagonal: large coordinates would overflow squared
    lowest = surface.vertices.min(axis=0)
    scale = max(safe_norm(surface.vertices.max(axis=0) - lowest), 1e-300)
    p = (surface.vertices[f] - lowest) / scale
    areas = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    degenerate = areas <= DEFAULT_TOLERANCES.zero_area
    if degenerate.any():
        raise DesignError(f"{at(int(np.flatnonzero(degenerate)[0]))} is degenerate (zero area)")
    check_edges(surface.halfedges, surface.halfedge_edge, surface.edges, 3, at)
    bad_vertex = nonmanifold_vertex(surface)
    if bad_vertex >= 0:
        raise DesignError(f"{where}: vertex {bad_vertex} is non-manifold (two separate fans of faces meet there)")
    return surface




def smooth_surface(surface: TriSurface, length: float, weights: str = "cotan", keep_shape: bool = False,
                   order: int = 1) -> TriSurface:
    """A denoised copy (same faces).

    One implicit smoothing step (M + t L) x' = M x, t = length^2/2, so features much smaller than
    ``length`` are removed.

    ``weights="cotan"``: L the cotangent Laplacian, M the lumped mass (mean curvature flow:
    vertices move mostly along the normal; used for the reference of a noisy scan).
    ``weights="uniform"``: L the graph Laplacian over the squared mean edge length, M = I (robust
    on very noisy triangles, but drifts tangentially; used only to estimate directions).
    ``keep_shape``: return 2 S(x) - S(S(x)) instead of S(x): the same noise removal with the
    shrinkage cancelled to first order (filter response 1 - O((t lambda)^2) at low frequencies).
    ``order`` k: the residual smoothed k times, x_k = x_{k-1} + S(x - x_{k-1}) (x_1 = S(x);
    ``keep_shape`` is k = 2): response 1 - (1 - s)^k, shrinkage O((t lambda)^k), noise gain k s.
    """
    if length <= 0:
        return surface
    if weights == "cotan":
        mass = np.zeros(surface.n_vertices)
        for k in range(3):
            np.add.at(mass, surface.faces[:, k], surface.face_areas / 3.0)
        L = surface.cotangent_laplacian
    elif weights == "uniform":
        e = surface.edges
        n = surface.n_vertices
        W = coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
        L = (diags(np.asarray(W.sum(axis=1)).ravel()) - W) / surface.mean_edge_length**2
        mass = np.ones(n)
    else:
        raise ValueError(f"weights must be 'cotan' or 'uniform', got {weights!r}")
    solve = spd_factor((diags(mass) + 0.5 * length**2 * L).tocsc())
    order = max(int(order), 2 if keep_shape else 1)
    X = np.asarray(surface.vertices)
    V = np.zeros_like(X)
    for _ in range(order):
        residual = X - V
        V = V + np.column_stack([solve(mass * residual[:, c]) for c in range(3)])
    return TriSurface(V, surface.faces, name=surface.name, source=surface.source)
