"""What quad meshes and triangle surfaces share.

Checked vertex/face arrays, unique edges, and the edge checks (manifold, consistently oriented)
with messages naming the face.
"""
from __future__ import annotations

from functools import cached_property
from typing import Callable

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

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


def kept_halfedges(faces: np.ndarray, subset: np.ndarray | None = None):
    """(h, 2) directed halfedges of the faces in ``subset`` (all by default) and (h,) their faces.

    Face-major like :func:`face_halfedges`; collapsed edges (both ends one vertex, e.g. a pyramid
    apex) are no halfedges and are dropped.
    """
    idx = np.arange(len(faces)) if subset is None else np.asarray(subset, dtype=np.int64)
    f = faces[idx]
    he = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)
    face_of = np.repeat(idx, f.shape[1])
    keep = he[:, 0] != he[:, 1]
    return he[keep], face_of[keep]


def halfedge_twins(halfedges: np.ndarray, halfedge_edge: np.ndarray) -> np.ndarray:
    """(h,) the halfedge running the other way along the same edge; -1 where there is none.

    An edge with one halfedge (boundary), two in the same direction or more than two has no twins.
    """
    twins = np.full(len(halfedges), -1, dtype=np.int64)
    order = np.argsort(halfedge_edge, kind="stable")
    counts = np.bincount(halfedge_edge)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])[counts == 2]
    h1, h2 = order[first], order[first + 1]
    opposite = halfedges[h1, 0] == halfedges[h2, 1]
    twins[h1[opposite]], twins[h2[opposite]] = h2[opposite], h1[opposite]
    return twins


def _pair_keys(pairs: np.ndarray) -> tuple[np.ndarray, int]:
    """One int64 per (i, j) pair ordered as the pairs are lexicographically (i * n + j), and n."""
    n = int(pairs.max()) + 1 if len(pairs) else 1
    return pairs[:, 0].astype(np.int64) * n + pairs[:, 1], n


def face_adjacency_graph(halfedges: np.ndarray, face_of_halfedge: np.ndarray, n_faces: int):
    """(n_faces, n_faces) CSR graph of faces that share an edge, for a breadth-first walk.

    An entry a -> b for each two halfedges in a row along one undirected edge (a's halfedge first).
    """
    n = int(halfedges.max(initial=-1)) + 1
    key = np.minimum(halfedges[:, 0], halfedges[:, 1]) * n + np.maximum(halfedges[:, 0], halfedges[:, 1])
    order = np.argsort(key, kind="stable")
    same = key[order][1:] == key[order][:-1]
    a, b = face_of_halfedge[order][:-1][same], face_of_halfedge[order][1:][same]
    return coo_matrix((np.ones(len(a)), (a, b)), shape=(n_faces, n_faces)).tocsr()


def unique_edges(halfedges: np.ndarray):
    """(edges (e, 2) sorted i < j, halfedge -> edge index, halfedges per edge)."""
    # 1-D keys: the same result as np.unique(axis=0), several times faster on large meshes
    keys, n = _pair_keys(np.sort(halfedges, axis=1))
    unique, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    edges = np.column_stack([unique // n, unique % n]).astype(halfedges.dtype, copy=False)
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
    keys, n = _pair_keys(halfedges)
    directed, dcounts = np.unique(keys, return_counts=True)
    if (dcounts > 1).any():
        key = int(directed[int(np.flatnonzero(dcounts > 1)[0])])
        i, j = key // n, key % n
        faces = face_of_he[(halfedges[:, 0] == i) & (halfedges[:, 1] == j)]
        raise DesignError(f"{at(int(faces[-1]))}: orientation inconsistent with face {int(faces[0])} along edge ({i}, {j})")


def edge_faces_of(halfedges: np.ndarray, halfedge_edge: np.ndarray, face_of_halfedge: np.ndarray,
                  n_edges: int) -> np.ndarray:
    """Return (e, 2) the faces on either side of each edge, -1 where there is none.

    Column 0 is the face in which the edge runs from its lower to its higher vertex.
    """
    out = np.full((n_edges, 2), -1, dtype=np.int64)
    forward = halfedges[:, 0] < halfedges[:, 1]
    out[halfedge_edge[forward], 0] = face_of_halfedge[forward]
    out[halfedge_edge[~forward], 1] = face_of_halfedge[~forward]
    return out


class PolygonEdges:
    """Unique edges and the faces beside them (QuadMesh, TriSurface, KirigamiTopology).

    For any class with ``faces``, ``_edge_halfedges`` (h, 2) directed edges and ``_halfedge_faces``
    (h,) the face of each.
    """

    @property
    def n_faces(self) -> int:
        """Number of faces."""
        return len(self.faces)

    @cached_property
    def _edge_data(self):
        return unique_edges(self._edge_halfedges)

    @cached_property
    def edges(self) -> np.ndarray:
        """(e, 2) unique undirected edges, sorted (i < j)."""
        return frozen_array(self._edge_data[0])

    @cached_property
    def edge_faces(self) -> np.ndarray:
        """(e, 2) the faces on either side of each edge; -1 where there is none (boundary).

        Column 0 is the face in which the edge runs from edges[:,0] to edges[:,1] when that
        face exists; for manifold, consistently oriented meshes each column holds one face.
        """
        return frozen_array(edge_faces_of(self._edge_halfedges, self._edge_data[1], self._halfedge_faces,
                                          len(self.edges)))

    @cached_property
    def halfedge_twins(self) -> np.ndarray:
        """(h,) for every halfedge of the edges (in ``_edge_halfedges`` order) its twin, -1 if none."""
        return frozen_array(halfedge_twins(self._edge_halfedges, self._edge_data[1]))


class SurfaceTopology(PolygonEdges):
    """Edges, topology, lengths and angle defects of a polygon surface.

    For any class with ``vertices`` (n, 3) and ``faces`` (m, corners) (QuadMesh and TriSurface), so
    cutting and field code runs on either.
    """

    @property
    def n_vertices(self) -> int:
        """Number of vertices."""
        return len(self.vertices)

    # ---- edges ----------------------------------------------------------------------------
    @cached_property
    def halfedges(self) -> np.ndarray:
        """(corners*m, 2) directed edges, face-major: halfedge c*f+k goes faces[f,k] -> faces[f,k+1]."""
        return face_halfedges(self.faces)

    @property
    def _edge_halfedges(self) -> np.ndarray:
        return self.halfedges

    @cached_property
    def _halfedge_faces(self) -> np.ndarray:
        return np.repeat(np.arange(self.n_faces), self.faces.shape[1])

    @cached_property
    def valence(self) -> np.ndarray:
        """(n,) number of edges at each vertex."""
        return frozen_array(np.bincount(self.edges.ravel(), minlength=self.n_vertices))

    @cached_property
    def halfedge_edge(self) -> np.ndarray:
        """(corners*m,) index into :attr:`edges` of every halfedge."""
        return frozen_array(self._edge_data[1])

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """(e,) bool: the edge has a face on one side only."""
        return frozen_array((self.edge_faces < 0).any(axis=1))

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        """(n,) bool: the vertex lies on a boundary edge."""
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[self.edges[self.boundary_edges].ravel()] = True
        return frozen_array(mask)

    # ---- lengths --------------------------------------------------------------------------
    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """(e,) length of every edge."""
        e = self.edges
        return frozen_array(np.linalg.norm(self.vertices[e[:, 1]] - self.vertices[e[:, 0]], axis=1))

    @cached_property
    def mean_edge_length(self) -> float:
        """Mean of :attr:`edge_lengths`."""
        return float(self.edge_lengths.mean())

    @cached_property
    def bbox_diagonal(self) -> float:
        """Length of the diagonal of the axis-aligned bounding box."""
        return float(np.linalg.norm(self.vertices.max(axis=0) - self.vertices.min(axis=0)))

    # ---- topology -------------------------------------------------------------------------

    @cached_property
    def euler_characteristic(self) -> int:
        used = np.unique(self.faces).size
        return int(used - len(self.edges) + self.n_faces)

    @cached_property
    def n_boundary_loops(self) -> int:
        b = self.edges[self.boundary_edges]
        if len(b) == 0:
            return 0
        verts, inv = np.unique(b, return_inverse=True)
        inv = inv.reshape(-1, 2)
        g = coo_matrix((np.ones(len(b)), (inv[:, 0], inv[:, 1])), shape=(len(verts), len(verts)))
        return int(connected_components(g, directed=False)[0])

    @cached_property
    def face_adjacency_matrix(self):
        ef = self.edge_faces
        inner = (ef >= 0).all(axis=1)
        a, b = ef[inner, 0], ef[inner, 1]
        m = self.n_faces
        return coo_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(m, m)).tocsr()

    @cached_property
    def n_components(self) -> int:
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
