"""The quad base mesh B: vertices (n, 3) float64 and faces (m, 4) int64, read-only."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._arrays import frozen_array
from .polygon_arrays import SurfaceTopology, validated_polygon_arrays
from ..vectors import diagonal_cross, quad_normals, unit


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

    # ---- geometry (edges and topology: SurfaceTopology) ------------------------------------ -------------------------------------------------------------------------
    @cached_property
    def face_centroids(self) -> np.ndarray:
        return frozen_array(self.vertices[self.faces].mean(axis=1))

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) unit normals from the cross product of the diagonals."""
        return frozen_array(quad_normals(self.vertices[self.faces]))

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) vector area magnitude (exact for planar quads)."""
        return frozen_array(0.5 * np.linalg.norm(diagonal_cross(self.vertices[self.faces]), axis=1))

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted unit vertex normals."""
        n = diagonal_cross(self.vertices[self.faces])
        acc = np.zeros((self.n_vertices, 3))
        for k in range(4):
            np.add.at(acc, self.faces[:, k], n)
        return frozen_array(unit(acc))

    def with_vertices(self, vertices) -> "QuadMesh":
        """The same combinatorics with new vertex positions (e.g. an optimised base mesh)."""
        return QuadMesh(vertices, self.faces, grid_shape=self.grid_shape, name=self.name, source=self.source)

    def triangles(self) -> np.ndarray:
        """(2m, 3) a triangulation (each quad split along the diagonal 0-2)."""
        f = self.faces
        return np.concatenate([f[:, [0, 1, 2]], f[:, [0, 2, 3]]])
