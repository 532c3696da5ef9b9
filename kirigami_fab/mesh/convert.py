"""Quad meshes from what CAD programs hand over, and planar quads for CAD display.

* :func:`quad_mesh_from_grid`       a sampled (rows, cols) grid of points (a surface patch)
* :func:`quad_mesh_from_corners`    loose quads, e.g. the faces of a CAD shell (merged corners)
* :func:`quad_mesh_from_triangles`  a triangle mesh made from quads (each quad split in two),
                                    e.g. a quad OBJ imported by FreeCAD's Mesh module
* :func:`planar_quads`              every quad projected onto its least-squares plane, with
                                    that plane, so a CAD kernel accepts it as a planar face

All results are validated with :func:`kirigami_fab.mesh.checks.check_quad_mesh`; problems
raise :class:`~kirigami_fab.errors.DesignError` naming the face, triangle or grid size.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..errors import DesignError
from ..vectors import diagonal_cross
from .checks import check_quad_mesh
from .quadmesh import QuadMesh


def quad_mesh_from_grid(points, *, name: str = "grid", source: str = "sampled grid") -> QuadMesh:
    """A quad mesh from a (rows, cols, 3) grid of points; face normals along d/dcol x d/drow."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 3 or p.shape[0] < 2 or p.shape[1] < 2:
        raise DesignError(f"{source}: grid points must have shape (rows >= 2, cols >= 2, 3), got {p.shape}")
    rows, cols = p.shape[:2]
    i, j = np.meshgrid(np.arange(cols - 1), np.arange(rows - 1), indexing="xy")
    k = (j * cols + i).ravel()
    faces = np.column_stack([k, k + 1, k + cols + 1, k + cols])
    mesh = QuadMesh(p.reshape(-1, 3), faces, grid_shape=(rows, cols), name=name, source=source)
    return check_quad_mesh(mesh)


def quad_mesh_from_corners(corners, normals=None, *, tolerance: float = 1e-7, name: str = "quads",
                           source: str = "quads") -> QuadMesh:
    """A quad mesh from loose quads, merging corners closer than ``tolerance`` x bbox diagonal.

    corners  (m, 4, 3) the corners of each quad in boundary order
    normals  (m, 3) optional normals saying which side is "up"

    Loose CAD faces run either way round, so the quads are then oriented consistently across
    their shared edges (:func:`orient_consistently`); each connected piece is finally turned
    to agree with the majority of ``normals`` (or, without normals, with its first quad).
    A non-orientable piece (a Moebius strip) raises DesignError.
    """
    c = np.asarray(corners, dtype=np.float64)
    if c.ndim != 3 or c.shape[1:] != (4, 3) or len(c) == 0:
        raise DesignError(f"{source}: quad corners must have shape (m > 0, 4, 3), got {c.shape}")
    if not np.isfinite(c).all():
        raise DesignError(f"{source}: a corner coordinate is NaN or infinite")
    if normals is not None and np.shape(normals) != (len(c), 3):
        raise DesignError(f"{source}: normals must have shape ({len(c)}, 3), got {np.shape(normals)}")
    flat = c.reshape(-1, 3)
    diagonal = float(np.linalg.norm(flat.max(axis=0) - flat.min(axis=0)))
    step = max(tolerance * diagonal, 1e-300)
    n_pts = len(flat)
    pairs = cKDTree(flat).query_pairs(step, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n_pts, n_pts))
    _, label = connected_components(graph, directed=False)
    vertex_label, index = np.unique(label, return_inverse=True)
    # vertex order: by first appearance, so the result does not depend on hashing
    first_seen = np.full(len(vertex_label), n_pts)
    np.minimum.at(first_seen, index.reshape(-1), np.arange(n_pts))
    order = np.argsort(first_seen)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    index = rank[index.reshape(-1)]
    vertices = np.zeros((len(order), 3))
    np.add.at(vertices, index, flat)
    vertices /= np.bincount(index)[:, None]
    faces = orient_consistently(index.reshape(-1, 4), source=source)
    if normals is not None:
        faces = _agree_with_normals(vertices, faces, np.asarray(normals, dtype=np.float64))
    mesh = QuadMesh(vertices, faces, name=name, source=source)
    return check_quad_mesh(mesh)


def _edge_pairs(faces: np.ndarray):
    """(face a, face b, same direction?) for every edge shared by exactly two faces."""
    m = len(faces)
    he = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    face_of = np.repeat(np.arange(m), 4)
    n = int(faces.max()) + 1
    key = np.minimum(he[:, 0], he[:, 1]) * n + np.maximum(he[:, 0], he[:, 1])
    order = np.argsort(key, kind="stable")
    k = key[order]
    pair = np.flatnonzero(k[1:] == k[:-1])
    a, b = order[pair], order[pair + 1]
    return face_of[a], face_of[b], he[a, 0] == he[b, 0]


def orient_consistently(faces, *, source: str = "quads") -> np.ndarray:
    """(m, 4) the faces, some reversed, so that neighbours run their shared edges oppositely.

    Each connected piece keeps the orientation of its lowest-numbered face.
    """
    faces = np.asarray(faces, dtype=np.int64)
    m = len(faces)
    fa, fb, same = _edge_pairs(faces)
    # node 2f: face f as given, 2f + 1: reversed; same direction -> one of the two must flip
    rows = np.concatenate([2 * fa, 2 * fa + 1])
    cols = np.concatenate([2 * fb + same, 2 * fb + 1 - same])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * m, 2 * m))
    _, label = connected_components(graph, directed=False)
    keep, flip = label[0::2], label[1::2]
    bad = np.flatnonzero(keep == flip)
    if len(bad):
        raise DesignError(f"{source}: face {bad[0]} lies on a non-orientable piece (no consistent up side)")
    reverse = keep > flip
    return np.where(reverse[:, None], faces[:, ::-1], faces)


def _agree_with_normals(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Reverse whole connected pieces whose quads mostly disagree with ``normals``."""
    m = len(faces)
    fa, fb, _ = _edge_pairs(faces)
    _, piece = connected_components(coo_matrix((np.ones(len(fa)), (fa, fb)), shape=(m, m)), directed=False)
    own = diagonal_cross(vertices[faces])
    vote = np.bincount(piece, weights=np.sign(np.einsum("ij,ij->i", own, normals)))
    reverse = vote[piece] < 0
    return np.where(reverse[:, None], faces[:, ::-1], faces)


def quad_mesh_from_triangles(vertices, triangles, *, name: str = "mesh", source: str = "triangle mesh") -> QuadMesh:
    """Rejoin a triangle mesh made by splitting every quad into two triangles.

    Triangles 2k and 2k + 1 must share an edge (FreeCAD, Blender and most OBJ readers split
    (a, b, c, d) into (a, b, c), (c, d, a)); otherwise every triangle is paired with the
    neighbour across its longest edge (the quad's diagonal), which must be mutual.
    """
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles)
    if v.ndim != 2 or v.shape[1] != 3:
        raise DesignError(f"{source}: vertices must have shape (n, 3), got {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3 or len(t) == 0 or not np.issubdtype(t.dtype, np.integer):
        raise DesignError(f"{source}: triangles must be integers of shape (m > 0, 3), got {t.shape}")
    if t.min() < 0 or t.max() >= len(v):
        raise DesignError(f"{source}: a triangle has a vertex index out of range 0..{len(v) - 1}")
    if len(t) % 2:
        raise DesignError(f"{source}: {len(t)} triangles; a mesh of split quads has an even number")
    quads = _join_pairs(t, np.arange(0, len(t), 2), np.arange(1, len(t), 2))
    if quads is None:
        partner = _longest_edge_partner(v, t)
        first = np.flatnonzero(partner > np.arange(len(t)))
        bad = np.flatnonzero((partner < 0) | (partner[np.maximum(partner, 0)] != np.arange(len(t))))
        if len(bad):
            raise DesignError(f"{source}: triangle {bad[0]} has no partner across its longest edge; "
                              "the mesh is not a triangulated quad mesh")
        quads = _join_pairs(t, first, partner[first])
        if quads is None:
            raise DesignError(f"{source}: the triangles do not pair into quads")
    return check_quad_mesh(QuadMesh(v, quads, name=name, source=source))


def _join_pairs(t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray | None:
    """(k, 4) quads joining triangles i and j across the edge they share reversed, or None."""
    a, b = t[i], t[j]
    # in triangle a the shared edge is a[s] -> a[s+1]; in b it runs a[s+1] -> a[s]
    out = np.zeros((len(i), 4), dtype=np.int64)
    found = np.zeros(len(i), dtype=bool)
    for s in range(3):
        x, y = a[:, s], a[:, (s + 1) % 3]
        for r in range(3):
            hit = ~found & (b[:, r] == y) & (b[:, (r + 1) % 3] == x)
            other = b[:, (r + 2) % 3]
            quad = np.stack([x, other, y, a[:, (s + 2) % 3]], axis=1)
            out[hit] = quad[hit]
            found |= hit
    if not found.all():
        return None
    # the opposite corners must differ (two triangles on the same three vertices are no quad)
    if (out[:, 1] == out[:, 3]).any():
        return None
    return out


def _longest_edge_partner(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(m,) the triangle across each triangle's longest edge, -1 where there is none."""
    m = len(t)
    a, b = t, np.roll(t, -1, axis=1)
    length = np.linalg.norm(v[b] - v[a], axis=2)
    k = np.argmax(length, axis=1)
    rows = np.arange(m)
    x, y = a[rows, k], b[rows, k]
    n = len(v)
    own = np.minimum(x, y) * n + np.maximum(x, y)
    key = np.minimum(a, b) * n + np.maximum(a, b)           # every edge of every triangle
    order = np.argsort(key.ravel(), kind="stable")
    sorted_keys = key.ravel()[order]
    owner = np.repeat(rows, 3)[order]
    lo = np.searchsorted(sorted_keys, own, side="left")
    hi = np.searchsorted(sorted_keys, own, side="right")
    partner = np.full(m, -1, dtype=np.int64)
    two = (hi - lo) == 2
    first, second = owner[np.minimum(lo, len(order) - 1)], owner[np.minimum(lo + 1, len(order) - 1)]
    partner[two] = np.where(first[two] == rows[two], second[two], first[two])
    return partner


def planar_quads(points, faces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every quad projected onto its least-squares plane.

    points (V, 3), faces (F, 4) -> corners (F, 4, 3), plane points (F, 3) (the centroids),
    unit plane normals (F, 3) oriented like the quads. Moves each corner by at most the quad's
    planarity error; a CAD kernel then accepts the quad as a planar face.
    """
    c = np.asarray(points, dtype=np.float64)[np.asarray(faces)]
    centre = c.mean(axis=1)
    _, _, vt = np.linalg.svd(c - centre[:, None, :])
    normal = vt[:, 2]
    own = diagonal_cross(c)
    normal = np.where((np.einsum("ij,ij->i", own, normal) < 0)[:, None], -normal, normal)
    offset = np.einsum("fkj,fj->fk", c - centre[:, None, :], normal)
    return c - offset[..., None] * normal[:, None, :], centre, normal
