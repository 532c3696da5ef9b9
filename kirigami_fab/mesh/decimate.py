"""Decimation of a dense triangle surface (a scan) to what a base mesh of a given size needs.

A 3D scan has 10^5 - 10^6 triangles, a base mesh a few hundred quads. The cross field and the
parametrisation resolve nothing finer than a fraction of a quad edge, so the base-mesh
pipeline works on a quadric-error decimation of the input (``fast-simplification``, the
Fast-Quadric-Mesh-Simplification library) with about :data:`TRIANGLES_PER_QUAD` triangles per
asked quad, boundary vertices kept. The input stays the reference that results are measured
against; :func:`onto_surface` moves the final vertices back onto it where the pipeline does not
denoise (a noisy scan's vertices stay on its smoothed reference, as without decimation).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trisurface import TriSurface
from .proximity import TriangleProximity
from scipy.sparse import coo_matrix, diags

#: working triangles per asked quad: a quad edge spans about five triangle edges
TRIANGLES_PER_QUAD = 48
#: never decimate below this many triangles (small base meshes on detailed surfaces)
MIN_TRIANGLES = 12_000
#: Taubin smoothing steps tried in turn before decimating (noise at the triangle scale can fold
#: the quadric decimation over; the first attempt that keeps the topology is used)
SMOOTHING_ATTEMPTS = (0, 8, 16, 32)
#: decimate only inputs this much larger than the working size (smaller gains are not worth it)
MIN_REDUCTION = 1.5


@dataclass(frozen=True, eq=False)
class Decimation:
    """The working surface and the input it was decimated from (the same object when not decimated)."""

    surface: TriSurface
    input: TriSurface

    @property
    def decimated(self) -> bool:
        return self.surface is not self.input

    def note(self) -> str:
        return (f"the input's {self.input.n_faces} triangles were decimated to {self.surface.n_faces} for the field "
                "and the parametrisation (quadric error); the surface error is measured on the input")


def working_triangles(faces: int) -> int:
    """Triangles the base-mesh pipeline works on for ``faces`` asked quads."""
    return max(MIN_TRIANGLES, TRIANGLES_PER_QUAD * int(faces))


def for_base_mesh(surface: TriSurface, faces: int) -> Decimation:
    """``surface`` decimated to :func:`working_triangles` (unchanged when it is not much larger).

    The boundary is kept vertex for vertex, so the base mesh's lattice boundary follows the input's.
    Noise at the scale of the triangles (a scan) can fold the quadric decimation over: a decimation
    that changes the topology (non-manifold edges, Euler characteristic, boundary loops,
    components) is not used, and the next attempt first smooths the interior
    (:data:`SMOOTHING_ATTEMPTS` Taubin steps, over a few triangle edges, far below a quad edge).
    When none keeps the topology, the input is worked on as it is.
    """
    target = working_triangles(faces)
    if surface.n_faces < MIN_REDUCTION * target:
        return Decimation(surface, surface)
    for steps in SMOOTHING_ATTEMPTS:
        vertices = _smoothed_interior(surface, steps) if steps else np.array(surface.vertices, dtype=np.float64)
        work = _decimated(surface, vertices, target)
        if work is not None:
            return Decimation(work, surface)
    return Decimation(surface, surface)


def _decimated(surface: TriSurface, vertices: np.ndarray, target: int) -> TriSurface | None:
    """Quadric decimation of (vertices, surface.faces) to ``target`` triangles; None if the topology changed."""
    import fast_simplification

    points, triangles = fast_simplification.simplify(vertices, np.array(surface.faces, dtype=np.int32),
                                                     target_count=target, preserve_border=True)
    points, triangles = _compact(np.asarray(points, dtype=np.float64), np.asarray(triangles, dtype=np.int64))
    try:
        work = TriSurface(points, triangles, name=surface.name, source=surface.source)
    except ValueError:
        return None
    same_topology = (_edges_manifold(work.faces) and work.euler_characteristic == surface.euler_characteristic
                     and work.n_boundary_loops == surface.n_boundary_loops
                     and work.n_components == surface.n_components)
    return work if same_topology else None


def _edges_manifold(triangles: np.ndarray) -> bool:
    """Every edge has at most two triangles, each direction at most once (consistent orientation)."""
    directed = np.stack([triangles, np.roll(triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    if len(np.unique(directed, axis=0)) != len(directed):
        return False
    undirected = np.sort(directed, axis=1)
    _, counts = np.unique(undirected, axis=0, return_counts=True)
    return bool(counts.max() <= 2)


def _compact(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop collapsed triangles and unreferenced vertices."""
    t = triangles
    keep = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
    t = t[keep]
    used = np.unique(t)
    index = np.full(len(points), -1, dtype=np.int64)
    index[used] = np.arange(len(used))
    return points[used], index[t]


def onto_surface(vertices: np.ndarray, surface: TriSurface) -> np.ndarray:
    """The closest points of ``surface`` to ``vertices`` (n, 3)."""
    feet, _, _ = TriangleProximity(surface.vertices, surface.faces).closest(vertices)
    return feet


def surface_errors(vertices: np.ndarray, surface: TriSurface) -> dict:
    """The NetQuality fields surface_err_max and surface_err_avg of ``vertices`` on ``surface``.

    Distances to ``surface`` over its bounding-box diagonal.
    """
    _, d, _ = TriangleProximity(surface.vertices, surface.faces).closest(vertices)
    d = d / surface.bbox_diagonal
    return {"surface_err_max": float(d.max()), "surface_err_avg": float(d.mean())}


def _smoothed_interior(surface: TriSurface, steps: int) -> np.ndarray:
    """Vertices after ``steps`` Taubin steps (boundary fixed), a new array.

    Alternately toward the 1-ring mean (0.5) and away from it (-0.53): the triangle-scale noise
    goes, the shape does not shrink (a plain Laplacian would flatten a dome by its curvature).
    """
    e, n = surface.edges, surface.n_vertices
    ring = coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
    mean = diags(1.0 / np.maximum(np.asarray(ring.sum(axis=1)).ravel(), 1)) @ ring
    V = np.array(surface.vertices, dtype=np.float64)
    fixed = surface.boundary_vertices
    for step in range(steps):
        weight = 0.5 if step % 2 == 0 else -0.53
        moved = V + weight * (mean @ V - V)
        moved[fixed] = V[fixed]
        V = moved
    return V
