"""Degenerate-geometry checks run where a mesh is accepted, before any factorisation.

Each check raises a one-line :class:`~kirigami_fab.errors.DesignError` naming the file and the
vertex or face. They guard the numerical stages after the readers: an unused vertex gives an
empty row in the LSCM / Laplacian systems (METIS divides by zero on it), two faces meeting in a
single vertex make the normal equations singular, coincident corners break the SVDs, and
coordinates beyond :data:`COORDINATE_LIMIT` overflow in the squared areas.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import DesignError

#: largest coordinate magnitude accepted (mm): the 4th powers the verification and the report
#: form (squared norms of cross products) stay finite in float64 (1e308)
COORDINATE_LIMIT = 1e75
#: an edge shorter than this fraction of the bounding-box diagonal has coincident corners
ZERO_EDGE = 1e-9


def safe_norm(vector: np.ndarray) -> float:
    """Euclidean norm of a vector without overflow or underflow of the squares."""
    vector = np.asarray(vector, dtype=np.float64)
    largest = float(np.abs(vector).max()) if vector.size else 0.0
    return largest * float(np.linalg.norm(vector / largest)) if largest > 0 else 0.0


def check_coordinate_range(vertices: np.ndarray, where: str) -> None:
    """DesignError for a non-finite coordinate or one beyond COORDINATE_LIMIT (float64 overflows)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        raise DesignError(f"{where}: vertex {int(np.flatnonzero(~finite)[0])} has a NaN or infinite coordinate")
    if len(vertices) == 0:
        return
    magnitude = np.abs(vertices).max(axis=1)
    if magnitude.max() > COORDINATE_LIMIT:
        v = int(np.argmax(magnitude))
        raise DesignError(f"{where}: vertex {v} has a coordinate of {magnitude[v]:.3g}, beyond the computable "
                          f"range (|x| <= {COORDINATE_LIMIT:.0e}); rescale the design or check --units")


def check_unreferenced(n_vertices: int, faces: np.ndarray, where: str) -> None:
    """DesignError naming the first vertex no face uses."""
    used = np.zeros(n_vertices, dtype=bool)
    used[np.asarray(faces, dtype=np.int64).ravel()] = True
    if not used.all():
        v = int(np.flatnonzero(~used)[0])
        raise DesignError(f"{where}: vertex {v} is not used by any face ({int((~used).sum())} unused vertex(es)); "
                          "remove it")


def check_zero_length_edges(vertices: np.ndarray, faces: np.ndarray, at) -> None:
    """DesignError for a face with two corners at one point (edge shorter than 1e-9 of the diagonal)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    scale = safe_norm(vertices.max(axis=0) - vertices.min(axis=0))
    if scale == 0.0:
        raise DesignError(f"{at(0)}: all vertices are at one point")
    p = vertices[faces]
    length = np.linalg.norm((p - np.roll(p, -1, axis=1)) / scale, axis=2)
    short = length <= ZERO_EDGE
    if short.any():
        f, k = (int(i) for i in np.argwhere(short)[0])
        i, j = int(faces[f, k]), int(faces[f, (k + 1) % faces.shape[1]])
        raise DesignError(f"{at(f)}: corners {i} and {j} are at one point (zero-length edge)")


def corner_fans(mesh) -> np.ndarray:
    """(m, k) fan label of every face corner: corners at one vertex joined across inner edges share a label.

    A vertex whose corners carry more than one label is non-manifold (faces meeting there in a
    single vertex only). ``mesh`` has ``faces`` (m, k), ``edges``, ``edge_faces``, ``n_vertices``
    (QuadMesh, TriSurface) and manifold edges.
    """
    faces = np.asarray(mesh.faces)
    m, k = faces.shape
    corner_v = faces.ravel()
    corner_f = np.repeat(np.arange(m), k)
    ef = np.asarray(mesh.edge_faces)
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    key = corner_f * mesh.n_vertices + corner_v
    order = np.argsort(key)
    sorted_key = key[order]

    def corner(face, vertex):
        return order[np.searchsorted(sorted_key, face * mesh.n_vertices + vertex)]

    rows, cols = [], []
    for end in (0, 1):
        v = np.asarray(mesh.edges)[inner, end]
        rows.append(corner(ef[inner, 0], v))
        cols.append(corner(ef[inner, 1], v))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(k * m, k * m))
    return connected_components(graph, directed=False)[1].reshape(m, k)


def nonmanifold_vertex(mesh) -> int:
    """First vertex whose incident faces form more than one edge-connected fan, or -1.

    Such fans are faces meeting only in that vertex (see :func:`corner_fans`).
    """
    corner_v = np.asarray(mesh.faces).ravel()
    labels = corner_fans(mesh).ravel()
    fans = np.zeros(mesh.n_vertices, dtype=np.int64)
    np.add.at(fans, np.unique(np.column_stack([corner_v, labels]), axis=0)[:, 0], 1)
    bad = np.flatnonzero(fans > 1)
    return int(bad[0]) if len(bad) else -1


def check_single_vertex_contacts(mesh, where: str) -> None:
    """DesignError when faces meet in a vertex only (two fans at one vertex)."""
    v = nonmanifold_vertex(mesh)
    if v >= 0:
        raise DesignError(f"{where}: vertex {v} is non-manifold (faces meet there in a single vertex only, "
                          "not along an edge)")


def check_enough_faces(n_faces: int, where: str, *, minimum: int = 2, what: str = "triangles") -> None:
    """DesignError for a mesh too small to make a base mesh or kirigami from."""
    if n_faces < minimum:
        raise DesignError(f"{where}: {n_faces} face(s); a design needs at least {minimum} {what}")
