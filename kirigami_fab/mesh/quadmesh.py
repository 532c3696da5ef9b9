"""The quad base mesh B: vertices (n, 3) float64 and faces (m, 4) int64, read-only."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._arrays import frozen_array
from .polygon_arrays import SurfaceTopology, face_halfedges, unique_edges, validated_polygon_arrays


@dataclass(frozen=True, eq=False)
class QuadMesh(SurfaceTopology):
    """A quad mesh. Derived combinatorics are cached properties (arrays, read-only).

    Construction checks shapes and index ranges only; geometric and manifold checks
    live in :func:`kirigami_fab.mesh.checks.check_quad_mesh` (called by the readers).
    """

    vertices: np.ndarray
    faces: np.ndarray
    # parametric (i, j) index of every vertex when the mesh is a structured grid, else None
    grid_shape: tuple[int, int] | None = None
    name: str = "mesh"
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self):
        vertices, faces = validated_polygon_arrays(self.vertices, self.faces, 4, self.source)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)

    # ---- counts ---------------------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    # ---- edges ----------------------------------------------------------------------------
    @cached_property
    def halfedges(self) -> np.ndarray:
        """(4m, 2) directed edges, face-major: halfedge 4f+k goes faces[f,k] -> faces[f,k+1]."""
        return face_halfedges(self.faces)

    @cached_property
    def _edge_data(self):
        return unique_edges(self.halfedges)

    @cached_property
    def edges(self) -> np.ndarray:
        """(e, 2) unique undirected edges, sorted (i < j)."""
        return frozen_array(self._edge_data[0])

    @cached_property
    def halfedge_edge(self) -> np.ndarray:
        """(4m,) index into :attr:`edges` of every halfedge."""
        return frozen_array(self._edge_data[1])

    @cached_property
    def edge_faces(self) -> np.ndarray:
        """(e, 2) the faces on either side of each edge; -1 where there is none (boundary).

        Column 0 is the face in which the edge runs from edges[:,0] to edges[:,1] when that
        face exists; for manifold, consistently oriented meshes each column holds one face.
        """
        edges = self.edges
        out = np.full((len(edges), 2), -1, dtype=np.int64)
        he = self.halfedges
        face_of_he = np.repeat(np.arange(self.n_faces), 4)
        forward = he[:, 0] < he[:, 1]
        e = self.halfedge_edge
        out[e[forward], 0] = face_of_he[forward]
        out[e[~forward], 1] = face_of_he[~forward]
        return frozen_array(out)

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

    @cached_property
    def valence(self) -> np.ndarray:
        """(n,) number of edges at each vertex."""
        return frozen_array(np.bincount(self.edges.ravel(), minlength=self.n_vertices))

    # ---- geometry -------------------------------------------------------------------------
    @cached_property
    def face_centroids(self) -> np.ndarray:
        return frozen_array(self.vertices[self.faces].mean(axis=1))

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) unit normals from the cross product of the diagonals."""
        p = self.vertices[self.faces]
        n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return frozen_array(n / np.where(length > 0, length, 1.0))

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) vector area magnitude (exact for planar quads)."""
        p = self.vertices[self.faces]
        return frozen_array(0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1))

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted unit vertex normals."""
        p = self.vertices[self.faces]
        n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        acc = np.zeros((self.n_vertices, 3))
        for k in range(4):
            np.add.at(acc, self.faces[:, k], n)
        length = np.linalg.norm(acc, axis=1, keepdims=True)
        return frozen_array(acc / np.where(length > 0, length, 1.0))

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        e = self.edges
        return frozen_array(np.linalg.norm(self.vertices[e[:, 1]] - self.vertices[e[:, 0]], axis=1))

    @cached_property
    def mean_edge_length(self) -> float:
        return float(self.edge_lengths.mean())

    @cached_property
    def bbox_diagonal(self) -> float:
        return float(np.linalg.norm(self.vertices.max(axis=0) - self.vertices.min(axis=0)))

    def with_vertices(self, vertices) -> "QuadMesh":
        """The same combinatorics with new vertex positions (e.g. an optimised base mesh)."""
        return QuadMesh(vertices, self.faces, grid_shape=self.grid_shape, name=self.name, source=self.source)

    def triangles(self) -> np.ndarray:
        """(2m, 3) a triangulation (each quad split along the diagonal 0-2)."""
        f = self.faces
        return np.concatenate([f[:, [0, 1, 2]], f[:, [0, 2, 3]]])
