"""Cutting a quad base mesh open along vertex polylines (paper Fig. 12).

The copies of a vertex on a cut keep its original index in ``origin``; the kirigami closes them
again in M (closing pairs), so a cut is invisible in M and visible in M-bar.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import DesignError
from .quadmesh import QuadMesh


def cut_edges_from_polylines(base: QuadMesh, polylines) -> np.ndarray:
    """(e,) bool mask of base edges on the given vertex polylines (each a sequence of indices)."""
    n = base.n_vertices
    edges = base.edges
    keys = edges[:, 0] * n + edges[:, 1]
    order = np.argsort(keys)
    mask = np.zeros(len(edges), dtype=bool)
    for number, line in enumerate(polylines):
        line = np.asarray(line)
        if line.ndim != 1 or len(line) < 2 or not np.issubdtype(line.dtype, np.integer):
            raise DesignError(f"cut {number}: expected at least two vertex indices, got {line.tolist()}")
        bad = np.flatnonzero((line < 0) | (line >= n))
        if len(bad):
            raise DesignError(f"cut {number}: vertex {int(line[bad[0]])} is out of range 0..{n - 1}")
        a, b = np.minimum(line[:-1], line[1:]), np.maximum(line[:-1], line[1:])
        q = a * n + b
        pos = np.minimum(np.searchsorted(keys[order], q), len(keys) - 1)
        found = keys[order][pos] == q
        if not found.all():
            k = int(np.flatnonzero(~found)[0])
            raise DesignError(f"cut {number}: vertices {int(line[k])} and {int(line[k + 1])} are not joined by a "
                              "base-mesh edge")
        e = order[pos]
        boundary = base.boundary_edges[e]
        if boundary.any():
            k = int(np.flatnonzero(boundary)[0])
            raise DesignError(f"cut {number}: edge {int(line[k])}-{int(line[k + 1])} is on the boundary already")
        mask[e] = True
    return mask


def cut_base_mesh(base: QuadMesh, polylines) -> tuple[QuadMesh, np.ndarray]:
    """Cut ``base`` open along vertex polylines: returns (cut mesh, origin (n_cut,) original vertex).

    Face corners at a vertex stay one vertex when they are joined across an edge that is not cut;
    a vertex on a cut (except the tip of a slit) is split into one copy per wedge.
    """
    cut = cut_edges_from_polylines(base, polylines)
    faces = base.faces
    m = base.n_faces
    ef = base.edge_faces
    joined = ~cut & (ef >= 0).all(axis=1)
    e = np.flatnonzero(joined)
    f, g = ef[e, 0], ef[e, 1]
    corner = np.arange(4 * m).reshape(m, 4)
    rows, cols = [], []
    for end in (0, 1):
        v = base.edges[e, end]
        cf = corner[f, np.argmax(faces[f] == v[:, None], axis=1)]
        cg = corner[g, np.argmax(faces[g] == v[:, None], axis=1)]
        rows.append(cf)
        cols.append(cg)
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(4 * m, 4 * m))
    _, label = connected_components(graph, directed=False)
    classes, first, new_faces = np.unique(label, return_index=True, return_inverse=True)
    origin = faces.ravel()[first]
    # number the copies in the order of their original vertex (the first copy first)
    order = np.lexsort((first, origin))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    new_faces = rank[new_faces.reshape(m, 4)]
    origin = origin[order]
    vertices = np.asarray(base.vertices)[origin]
    mesh = QuadMesh(vertices, new_faces, name=base.name + "-cut", source=base.source)
    return mesh, origin
