"""Index-array queries on quad meshes (vectorised; used by topology and energies)."""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, shortest_path

from .quadmesh import QuadMesh


def halfedge_lookup(mesh: QuadMesh):
    """Return ``find(i, j) -> halfedge index (or -1)`` for arrays of directed vertex pairs."""
    he = mesh.halfedges
    n = mesh.n_vertices
    keys = he[:, 0] * n + he[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]

    def find(i, j):
        q = np.asarray(i, dtype=np.int64) * n + np.asarray(j, dtype=np.int64)
        pos = np.searchsorted(sorted_keys, q)
        pos_c = np.minimum(pos, len(sorted_keys) - 1)
        hit = sorted_keys[pos_c] == q
        return np.where(hit, order[pos_c], -1)

    return find


def polyline_triples(mesh: QuadMesh) -> np.ndarray:
    """(t, 3) triples (a, v, b) of successive vertices along mesh polylines.

    Through an interior valence-4 vertex run two polylines (opposite edges); along the
    boundary, a boundary vertex of valence 3 continues the boundary polyline. Irregular
    vertices end polylines. Each triple appears once.
    """
    faces = mesh.faces
    find = halfedge_lookup(mesh)
    v = faces.ravel()
    nxt = np.roll(faces, -1, axis=1).ravel()
    prv = np.roll(faces, 1, axis=1).ravel()
    interior4 = (mesh.valence == 4) & ~mesh.boundary_vertices
    # across edge v-nxt lies the face g that runs nxt -> v; its next vertex after v is opposite prv
    twin = find(nxt, v)
    ok = interior4[v] & (twin >= 0)
    g_face, g_corner = np.divmod(twin[ok], 4)
    opposite = faces[g_face, (g_corner + 2) % 4]  # g runs nxt -> v -> opposite
    triples = [np.column_stack([prv[ok], v[ok], opposite])]
    # boundary: vertex with exactly two boundary edges and valence 3
    boundary_edges = mesh.edges[mesh.boundary_edges]
    bv = mesh.boundary_vertices & (mesh.valence == 3)
    ends = np.concatenate([boundary_edges, boundary_edges[:, ::-1]])
    ends = ends[np.argsort(ends[:, 0], kind="stable")]
    centre, start, count = np.unique(ends[:, 0], return_index=True, return_counts=True)
    pick = (count == 2) & bv[centre]
    s = start[pick]
    triples.append(np.column_stack([ends[s, 1], centre[pick], ends[s + 1, 1]]))
    t = np.concatenate(triples)
    canon = np.column_stack([np.minimum(t[:, 0], t[:, 2]), t[:, 1], np.maximum(t[:, 0], t[:, 2])])
    return np.unique(canon, axis=0)


def face_two_colouring(mesh: QuadMesh) -> np.ndarray:
    """(m,) 0/1 checkerboard colouring of faces across edges, or raise ValueError(face)."""
    ef = mesh.edge_faces
    inner = (ef >= 0).all(axis=1)
    a, b = ef[inner, 0], ef[inner, 1]
    m = mesh.n_faces
    adj = coo_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(m, m)).tocsr()
    _, labels = connected_components(adj, directed=False)
    _, roots = np.unique(labels, return_index=True)
    depth = shortest_path(adj, unweighted=True, indices=roots)  # (components, m), inf off-component
    colour = (np.nanmin(np.where(np.isfinite(depth), depth, np.nan), axis=0).astype(np.int64)) % 2
    conflict = colour[a] == colour[b]
    if conflict.any():
        k = int(np.flatnonzero(conflict)[0])
        raise ValueError(int(max(a[k], b[k])))
    return colour


def vertex_ring(mesh: QuadMesh, v: int) -> np.ndarray:
    """The neighbours of vertex ``v`` in turning order around it (the faces' orientation).

    A boundary vertex's ring starts at the boundary neighbour its first face leaves from.
    """
    faces = mesh.faces
    f, corner = np.nonzero(faces == v)
    after = dict(zip(faces[f, (corner + 1) % 4].tolist(), faces[f, (corner - 1) % 4].tolist(), strict=True))
    starts = set(after) - set(after.values())
    current = min(starts) if starts else min(after)
    ring = [current]
    while current in after and after[current] != ring[0]:
        current = after[current]
        ring.append(current)
    return np.asarray(ring, dtype=np.int64)


def straight_line(mesh: QuadMesh, start: int, towards: int, stop=()) -> tuple[np.ndarray, str]:
    """The mesh polyline from ``start`` through ``towards``.

    Straight on (the opposite edge) at every inner valence-4 vertex: (vertices, how it ended:
    "boundary", "stop" (a vertex of ``stop``), "irregular" (an inner vertex of valence != 4) or
    "loop" (it came back on itself)).
    """
    stop = set(int(s) for s in stop)
    line = [int(start), int(towards)]
    seen = set(line)
    while True:
        u = line[-1]
        if mesh.boundary_vertices[u]:
            return np.asarray(line), "boundary"
        if u in stop:
            return np.asarray(line), "stop"
        if mesh.valence[u] != 4:
            return np.asarray(line), "irregular"
        ring = vertex_ring(mesh, u).tolist()
        ahead = ring[(ring.index(line[-2]) + 2) % 4]
        if ahead in seen:
            return np.asarray(line), "loop"
        line.append(ahead)
        seen.add(ahead)
