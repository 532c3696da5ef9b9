"""The combinatorial model shared by M (folded) and M-bar (unfolded)."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._arrays import frozen_array
from ..mesh.polygon_arrays import PolygonEdges, kept_halfedges
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

FACE_KINDS = ("top", "side", "flat")
TOP, SIDE, FLAT = 0, 1, 2


@dataclass(frozen=True, eq=False)
class KirigamiTopology(PolygonEdges):
    """Combinatorics of a box kirigami over a base mesh B.

    All index arrays refer to the vertices of M, which are the vertices of M-bar too.

    faces          (F, 4) int   quads, oriented like the base faces (M-bar counter-clockwise)
    face_kind      (F,) int8    index into FACE_KINDS
    face_base      (F,) int     base face the M face belongs to
    face_base_edge (F,) int     base edge under a side face, -1 for top/flat faces
    base_vertex    (V,) int     base vertex a vertex copies, -1 for box-top corners
    top_face       (V,) int     base face whose box-top corner a vertex is, -1 otherwise
    top_corner     (V,) int     corner (0..3) of that base face, -1 otherwise
    closing_pairs  (P, 2) int   vertex pairs that coincide in M (the paper's G)
    box_faces      (b,) int     base faces that carry a box
    base_boundary_edge (e,) bool base edges on the boundary of B (indexing QuadMesh.edges)
    """

    kind: str
    n_base_vertices: int
    n_base_faces: int
    faces: np.ndarray
    face_kind: np.ndarray
    face_base: np.ndarray
    face_base_edge: np.ndarray
    base_vertex: np.ndarray
    top_face: np.ndarray
    top_corner: np.ndarray
    closing_pairs: np.ndarray
    box_faces: np.ndarray
    base_boundary_edge: np.ndarray
    options: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("faces", "face_kind", "face_base", "face_base_edge", "base_vertex",
                     "top_face", "top_corner", "closing_pairs", "box_faces", "base_boundary_edge"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))

    @property
    def n_vertices(self) -> int:
        return len(self.base_vertex)

    def standing_vertex(self, base_faces: np.ndarray) -> np.ndarray:
        """(V,) the base vertex every vertex copies, or stands over (a box-top corner)."""
        out = np.array(self.base_vertex)
        tops = self.top_face >= 0
        out[tops] = np.asarray(base_faces)[self.top_face[tops], self.top_corner[tops]]
        return out

    @cached_property
    def face_kind_names(self) -> list[str]:
        return [FACE_KINDS[k] for k in self.face_kind]

    # ---- edges of M-bar (edges, edge_faces: PolygonEdges, over the halfedges kept) ----------
    @cached_property
    def _halfedge_kept(self) -> tuple[np.ndarray, np.ndarray]:
        return kept_halfedges(self.faces)   # collapsed edges (pyramid apex) are not edges

    @property
    def _edge_halfedges(self) -> np.ndarray:
        return self._halfedge_kept[0]

    @property
    def _halfedge_faces(self) -> np.ndarray:
        return self._halfedge_kept[1]

    @cached_property
    def fold_edges(self) -> np.ndarray:
        """(E,) bool: interior edges of M-bar (two faces): folded, not cut."""
        return frozen_array((self.edge_faces >= 0).all(axis=1))

    @cached_property
    def cut_edges(self) -> np.ndarray:
        """(E,) bool: boundary edges of M-bar (hole or outline): cut."""
        return frozen_array(~self.fold_edges)

    @cached_property
    def boundary_loops(self) -> tuple[np.ndarray, ...]:
        """Closed loops of M-bar's boundary, each (k,) vertex indices in halfedge order.

        Hole loops run clockwise and the outline counter-clockwise in M-bar (faces are CCW). The
        successor of a boundary halfedge a -> b is found by turning around b through the faces
        (not by any boundary edge leaving b), so loops that touch at a vertex (pyramid apexes)
        stay apart.
        """
        f = self.faces
        F = len(f)
        start, end = f, np.roll(f, -1, axis=1)
        valid = start != end                                        # collapsed edges are no halfedges
        # next halfedge within the face: the following corner whose edge is not collapsed
        nxt = np.full((F, 4), -1, dtype=np.int64)
        for offset in (3, 2, 1):                                    # the nearest valid one wins
            k2 = (np.arange(4) + offset) % 4
            nxt = np.where(valid[:, k2], k2[None, :], nxt)
        ids = np.arange(F * 4).reshape(F, 4)
        next_he = np.where(valid, ids - np.arange(4) + nxt, -1).ravel()
        a, b = start.ravel(), end.ravel()
        halfedges = np.flatnonzero(valid.ravel())                   # the kept halfedges, in their order
        twin_of = np.full(F * 4, -1, dtype=np.int64)
        kept_twin = self.halfedge_twins
        twin_of[halfedges] = np.where(kept_twin >= 0, halfedges[np.maximum(kept_twin, 0)], -1)

        def twin(h):
            return twin_of[h]

        boundary = halfedges[twin(halfedges) < 0]
        # turn around the end vertex until the next boundary halfedge
        succ = next_he[boundary]
        t = twin(succ)
        while (t >= 0).any():
            succ = np.where(t >= 0, next_he[np.maximum(t, 0)], succ)
            t = np.where(t >= 0, twin(succ), -1)
        # at a pinch vertex (a pyramid apex, where several holes touch) the fan can lead to the
        # wrong hole: a hole's loop keeps to the copies of one base vertex, so take the boundary
        # halfedge leaving that vertex whose end copies the same base vertex as our start
        bv = self.base_vertex
        wrong = (bv[a[boundary]] >= 0) & (bv[b[succ]] >= 0) & (bv[b[succ]] != bv[a[boundary]])
        if wrong.any():
            leaving: dict[int, list[int]] = {}
            for h in boundary.tolist():
                leaving.setdefault(int(a[h]), []).append(h)
            for i in np.flatnonzero(wrong):
                match = [c for c in leaving[int(b[boundary[i]])] if bv[b[c]] == bv[a[boundary[i]]]]
                if match:
                    succ[i] = match[0]
        successor = dict(zip(boundary.tolist(), succ.tolist(), strict=True))
        loops, seen = [], set()
        for h0 in boundary.tolist():
            if h0 in seen:
                continue
            loop, h = [], h0
            while h not in seen:
                seen.add(h)
                loop.append(int(a[h]))
                h = successor[h]
            loops.append(np.array(loop, dtype=np.int64))
        return tuple(frozen_array(x) for x in loops)

    @cached_property
    def holes(self) -> tuple[np.ndarray, ...]:
        """Loops that close into one interior base vertex (the M-bar holes), see hole_base_vertex."""
        return tuple(loop for loop, v in zip(self.boundary_loops, self._loop_vertex, strict=True) if v >= 0)

    @cached_property
    def hole_base_vertex(self) -> np.ndarray:
        return frozen_array([v for v in self._loop_vertex if v >= 0])

    @cached_property
    def outlines(self) -> tuple[np.ndarray, ...]:
        """Loops that are the outline of the sheet (not holes)."""
        return tuple(loop for loop, v in zip(self.boundary_loops, self._loop_vertex, strict=True) if v < 0)

    @cached_property
    def _loop_vertex(self) -> list[int]:
        out = []
        for loop in self.boundary_loops:
            bv = np.unique(self.base_vertex[loop])
            bv = bv[bv >= 0]
            out.append(int(bv[0]) if len(bv) == 1 else -1)
        return out

    # ---- unknown classes -------------------------------------------------------------------
    @cached_property
    def closing_classes(self) -> np.ndarray:
        """(V,) class id per vertex: vertices joined by closing pairs share one class."""
        n = self.n_vertices
        p = self.closing_pairs
        graph = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n, n))
        _, labels = connected_components(graph, directed=False)
        return frozen_array(labels)

    @cached_property
    def base_vertex_class(self) -> np.ndarray:
        """(n_base_vertices,) a representative M vertex copying each base vertex."""
        rep = np.full(self.n_base_vertices, -1, dtype=np.int64)
        copies = np.flatnonzero(self.base_vertex >= 0)
        rep[self.base_vertex[copies[::-1]]] = copies[::-1]
        return frozen_array(rep)
