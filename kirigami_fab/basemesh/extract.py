"""Quad mesh from the integer grid of a parametrisation (u, v) of a triangle surface.

Every lattice point (i, j) is located in the triangles of the (u, v) image (per-triangle
bounding boxes, vectorised), lifted to 3D by barycentric interpolation, and every lattice cell
whose four corners exist becomes a quad. Lattice points hit by far-apart sheets (a fold or a
cut of the parametrisation) are dropped. The cell image is then cleaned with 2D image
operations: vertex-only contacts (bow-ties) and dangling cells are removed and the largest
edge-connected piece is kept. The quads inherit the orientation of (u, v).
"""
from __future__ import annotations

import numpy as np

from ..errors import DesignError
from ..mesh.quadmesh import QuadMesh
from scipy import ndimage
from scipy.spatial import cKDTree
from .seamless import ROTATIONS
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def locate_lattice(uv: np.ndarray, triangles: np.ndarray, points3d: np.ndarray, offset=(0.0, 0.0), tol: float = 1e-9):
    """(ij (k, 2) int, xyz (k, 3), tri (k,)) of the lattice points inside the (u, v) triangles.

    Inside means barycentric coordinates >= -tol.
    """
    t = uv[triangles]                                   # (m, 3, 2)
    slack = max(tol, 1e-9)
    lo = np.ceil(t.min(axis=1) - offset - slack).astype(np.int64)
    hi = np.floor(t.max(axis=1) - offset + slack).astype(np.int64)
    cnt = np.maximum(hi - lo + 1, 0)
    total = cnt[:, 0] * cnt[:, 1]
    tri = np.repeat(np.arange(len(triangles)), total)
    if len(tri) == 0:
        return np.zeros((0, 2), np.int64), np.zeros((0, 3)), np.zeros(0, np.int64)
    start = np.repeat(np.cumsum(total) - total, total)
    local = np.arange(len(tri)) - start
    i = lo[tri, 0] + local % cnt[tri, 0]
    j = lo[tri, 1] + local // cnt[tri, 0]
    p = np.column_stack([i + offset[0], j + offset[1]])
    a, b, c = t[tri, 0], t[tri, 1], t[tri, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ok = np.abs(det) > 1e-300
    det = np.where(ok, det, 1.0)
    l1 = ((p[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (p[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / det
    l2 = ((b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])) / det
    l0 = 1 - l1 - l2
    inside = ok & (l0 >= -tol) & (l1 >= -tol) & (l2 >= -tol)
    tri, l0, l1, l2, i, j = tri[inside], l0[inside], l1[inside], l2[inside], i[inside], j[inside]
    P = points3d[triangles[tri]]
    xyz = l0[:, None] * P[:, 0] + l1[:, None] * P[:, 1] + l2[:, None] * P[:, 2]
    return np.column_stack([i, j]), xyz, tri


def extract_quads(uv: np.ndarray, triangles: np.ndarray, points3d: np.ndarray, *, spacing3d: float,
                  offset=(0.0, 0.0), name: str = "base", source: str = "<generated>",
                  min_cells: int = 1, boundary: str = "lattice") -> QuadMesh:
    """The quad mesh of the unit lattice of ``uv`` (see the module docstring).

    ``spacing3d`` is the expected 3D edge length; cells with an edge over 3x it are dropped.
    ``boundary``: "lattice" keeps every full cell (a staircase boundary along the surface's
    edge); "rectangle" keeps the largest rectangle of cells (a structured grid, 4 corners).
    """
    ij, xyz, _ = locate_lattice(uv, triangles, points3d, offset)
    if len(ij) == 0:
        raise DesignError(f"{source}: the parametrisation covers no lattice point; ask for more faces")
    i0, j0 = ij.min(axis=0)
    ni, nj = ij.max(axis=0) - ij.min(axis=0) + 1
    key = (ij[:, 1] - j0) * ni + (ij[:, 0] - i0)
    order = np.argsort(key, kind="stable")
    key, xyz = key[order], xyz[order]
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    # several hits of one lattice point: consistent (shared triangle edge) or two sheets
    group = np.cumsum(np.r_[True, key[1:] != key[:-1]]) - 1
    spread = np.zeros(len(first))
    np.maximum.at(spread, group, np.linalg.norm(xyz - xyz[first][group], axis=1))
    good = spread < 0.25 * spacing3d
    point = np.full(ni * nj, -1, dtype=np.int64)
    point[key[first][good]] = np.arange(good.sum())
    P = xyz[first][good]
    grid = point.reshape(nj, ni)
    cells = (grid[:-1, :-1] >= 0) & (grid[:-1, 1:] >= 0) & (grid[1:, 1:] >= 0) & (grid[1:, :-1] >= 0)
    # long edges: a cell spanning a gap between sheets
    corners = [grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1]]
    for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
        d = np.linalg.norm(P[np.maximum(a, 0)] - P[np.maximum(b, 0)], axis=-1)
        cells &= d < 3.0 * spacing3d
    cells = _clean_cells(cells)
    if boundary == "rectangle":
        cells = largest_rectangle(cells)
    elif boundary != "lattice":
        raise DesignError(f"boundary must be 'lattice' or 'rectangle', got {boundary!r}")
    if cells.sum() < min_cells:
        raise DesignError(f"{source}: only {int(cells.sum())} quads could be extracted; ask for more faces")
    jj, ii = np.nonzero(cells)
    faces = np.column_stack([grid[jj, ii], grid[jj, ii + 1], grid[jj + 1, ii + 1], grid[jj + 1, ii]])
    used, inverse = np.unique(faces, return_inverse=True)
    return QuadMesh(P[used], inverse.reshape(-1, 4), name=name, source=source)


def _clean_cells(cells: np.ndarray) -> np.ndarray:

    cells = cells.copy()
    for _ in range(100):
        before = cells.sum()
        pad = np.pad(cells, 1)
        # cells with at most one edge neighbour are spikes
        nb = pad[:-2, 1:-1].astype(int) + pad[2:, 1:-1] + pad[1:-1, :-2] + pad[1:-1, 2:]
        cells &= nb >= 2
        # bow-ties: diagonal neighbours without a shared edge neighbour
        a, b, c, d = cells[:-1, :-1], cells[:-1, 1:], cells[1:, :-1], cells[1:, 1:]
        bow1 = a & d & ~b & ~c
        bow2 = b & c & ~a & ~d
        cells[1:, 1:] &= ~bow1
        cells[1:, :-1] &= ~bow2
        if cells.sum() == before:
            break
    labels, count = ndimage.label(cells)
    if count > 1:
        sizes = np.bincount(labels.ravel())[1:]
        cells = labels == 1 + int(np.argmax(sizes))
    return cells


def largest_rectangle(cells: np.ndarray) -> np.ndarray:
    """The largest axis-aligned rectangle of True cells (histogram method, one pass per row)."""
    rows, cols = cells.shape
    height = np.zeros(cols, dtype=np.int64)
    best = (0, 0, 0, 0, 0)     # area, row_end, col0, col1, h
    for r in range(rows):      # rows of the lattice, not faces
        height = np.where(cells[r], height + 1, 0)
        stack: list[int] = []
        for c in range(cols + 1):
            h = height[c] if c < cols else 0
            while stack and height[stack[-1]] >= h:
                top = stack.pop()
                left = stack[-1] + 1 if stack else 0
                area = height[top] * (c - left)
                if area > best[0]:
                    best = (int(area), r, left, c, int(height[top]))
            stack.append(c)
    out = np.zeros_like(cells)
    area, r, c0, c1, h = best
    if area:
        out[r - h + 1:r + 1, c0:c1] = True
    return out


# ---- seamless lattices: tracing across seams -------------------------------------------------------
def _barycentric(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(k, 3) barycentric coordinates of points p (k, 2) in triangles t (k, 3, 2)."""
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    det = np.where(np.abs(det) > 1e-300, det, 1e-300)
    l1 = ((p[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (p[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / det
    l2 = ((b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])) / det
    return np.column_stack([1 - l1 - l2, l1, l2])


def trace_quads(seamless, triangles: np.ndarray, points3d: np.ndarray, normals: np.ndarray, *, spacing3d: float,
                cone_points=(), name: str = "base", source: str = "<generated>", min_cells: int = 1) -> QuadMesh:
    """The quad mesh of the integer lattice of a seamless map (seamless.SeamlessMap).

    Lattice points are located per triangle and merged by 3D position (a point on a seam is
    found on both sides); from every point the four lattice neighbours are traced through the
    triangles, through the seams' transitions; the traced edges, ordered around each point in
    its tangent plane, give the faces, and the 4-cycles are the quads. Cones (irregular
    vertices) are reached from their neighbours. Triangles inverted by the map hold no points.
    """
    uv = np.asarray(seamless.uv, float)
    seams = seamless.seams
    off = np.asarray(seamless.offset, float)
    T = uv[triangles]
    det = (T[:, 1, 0] - T[:, 0, 0]) * (T[:, 2, 1] - T[:, 0, 1]) - (T[:, 1, 1] - T[:, 0, 1]) * (T[:, 2, 0] - T[:, 0, 0])
    good = det > 1e-12 * np.median(np.abs(det))
    # a cone sits on a lattice point up to the solve's precision: at a slit tip the
    # triangles cover less than a full turn, so a point a hair off the vertex would be lost
    ij, xyz, tri = locate_lattice(uv, triangles, points3d, tuple(off), tol=1e-6)
    keep = good[tri]
    ij, xyz, tri = ij[keep], xyz[keep], tri[keep]
    if len(ij) == 0:
        raise DesignError(f"{source}: the parametrisation covers no lattice point; ask for more faces")
    tol = 1e-3 * spacing3d
    # merge the hits of one point (triangle edges and vertices, both sides of a seam)

    pairs = cKDTree(xyz).query_pairs(tol, output_type="ndarray")
    k = len(xyz)
    _, label = connected_components(coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k)),
                                    directed=False)
    first = np.unique(label, return_index=True)[1]
    P = xyz[first]
    home_tri, home_uv = tri[first], ij[first] + off
    n_pts = len(P)
    tree = cKDTree(P)
    # cones (3D points): no four lattice directions there; reached from their neighbours
    cone = np.zeros(n_pts, bool)
    cone_points = np.asarray(cone_points, float).reshape(-1, 3)
    if len(cone_points):
        d, idx = tree.query(cone_points)
        cone[idx[d < tol]] = True
    # trace the 4 neighbours of every non-cone point
    start = np.repeat(np.flatnonzero(~cone), 4)
    direction = np.tile(np.array([[1, 0], [0, 1], [-1, 0], [0, -1]]), (int((~cone).sum()), 1))
    cur_tri = home_tri[start].copy()
    p = home_uv[start].astype(float)
    q = p + direction
    lam = np.zeros(len(start))
    result = np.full(len(start), -1, dtype=np.int64)
    active = np.ones(len(start), bool)
    Rs = ROTATIONS.astype(float)
    for _ in range(1000):
        act = np.flatnonzero(active)
        if len(act) == 0:
            break
        t = T[cur_tri[act]]
        bq = _barycentric(t, q[act])
        done = (bq >= -1e-6).all(axis=1)
        if done.any():
            ad = act[done]
            w = np.clip(bq[done], 0, None)
            w /= w.sum(axis=1, keepdims=True)
            X3 = np.einsum("kc,kcd->kd", w, points3d[triangles[cur_tri[ad]]])
            dist, idx = tree.query(X3)
            result[ad] = np.where(dist < 50 * tol, idx, -1)
            active[ad] = False
        act, t, bq = act[~done], t[~done], bq[~done]
        if len(act) == 0:
            break
        bp = _barycentric(t, p[act])
        dec = bq < bp - 1e-15
        with np.errstate(divide="ignore", invalid="ignore"):
            lk = np.where(dec, bp / (bp - bq), np.inf)
        lk = np.where(lk >= lam[act, None] - 1e-9, lk, np.inf)
        corner = np.argmin(lk, axis=1)
        lam_exit = lk[np.arange(len(act)), corner]
        ct = cur_tri[act]
        nxt = seams.across[ct, corner]
        stop = ~np.isfinite(lam_exit) | (nxt < 0)
        stop |= ~good[np.maximum(nxt, 0)]
        active[act[stop]] = False
        act, corner, lam_exit, ct, nxt = act[~stop], corner[~stop], lam_exit[~stop], ct[~stop], nxt[~stop]
        arc = seams.corner_arc[ct, corner]
        crossing = arc >= 0
        if crossing.any():
            a = act[crossing]
            arc_c = arc[crossing]
            fwd = seams.corner_forward[ct[crossing], corner[crossing]]
            s = seams.rotation[arc_c]
            tr = seamless.translation[arc_c].astype(float)
            R = Rs[np.where(fwd, s, np.mod(-s, 4))]
            # forward: x' = R x + t ; backward: x' = R^-1 (x - t) = R' x - R' t
            shift = np.where(fwd[:, None], tr, -np.einsum("kcd,kd->kc", R, tr))
            p[a] = np.einsum("kcd,kd->kc", R, p[a]) + shift
            q[a] = np.einsum("kcd,kd->kc", R, q[a]) + shift
        cur_tri[act] = nxt
        lam[act] = lam_exit
    end = result
    ok = (end >= 0) & (end != start)
    a, b = start[ok], end[ok]
    # an edge traced from both ends, or ending at a cone
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key, count = np.unique(lo * n_pts + hi, return_counts=True)
    lo, hi = key // n_pts, key % n_pts
    keep = (count >= 2) | cone[lo] | cone[hi]
    keep &= np.linalg.norm(P[lo] - P[hi], axis=1) < 3.0 * spacing3d
    lo, hi = lo[keep], hi[keep]
    faces = _faces_of_graph(P, normals[home_tri], lo, hi)
    faces = _clean_quads(faces, n_pts)
    if len(faces) < min_cells:
        raise DesignError(f"{source}: only {len(faces)} quads could be extracted; ask for more faces")
    used, inverse = np.unique(faces, return_inverse=True)
    return QuadMesh(P[used], inverse.reshape(-1, 4), name=name, source=source)


def _faces_of_graph(P: np.ndarray, normals: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(q, 4) the 4-cycles among the faces of an embedded graph (edges lo-hi), by the rotation system.

    Around every vertex its neighbours in counter-clockwise order about its normal.
    """
    src = np.r_[lo, hi]
    dst = np.r_[hi, lo]
    n = normals[src]
    e1 = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    e1 = e1 - (e1 * n).sum(1, keepdims=True) * n
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    d = P[dst] - P[src]
    angle = np.arctan2((d * e2).sum(1), (d * e1).sum(1))
    order = np.lexsort((angle, src))
    src, dst = src[order], dst[order]
    h = len(src)
    block_start = np.searchsorted(src, src, side="left")
    block_end = np.searchsorted(src, src, side="right")
    # twin of each half-edge
    npts = len(P)
    key = src * npts + dst
    sorter = np.argsort(key)
    twin = sorter[np.searchsorted(key, dst * npts + src, sorter=sorter)]
    # face to the left of a -> b continues b -> (neighbour of b just clockwise of a)
    pos = twin - 1
    pos = np.where(pos < block_start[twin], block_end[twin] - 1, pos)
    nxt = pos
    # cycles: label by the smallest half-edge id, by pointer doubling
    label = np.arange(h)
    jump = nxt.copy()
    for _ in range(int(np.ceil(np.log2(max(h, 2)))) + 1):
        label = np.minimum(label, label[jump])
        jump = jump[jump]
    length = np.bincount(label, minlength=h)
    roots = np.flatnonzero((label == np.arange(h)) & (length == 4))
    c1 = nxt[roots]
    c2 = nxt[c1]
    c3 = nxt[c2]
    return np.column_stack([src[roots], src[c1], src[c2], src[c3]])


def _clean_quads(faces: np.ndarray, n_points: int) -> np.ndarray:
    """Drop repeated-corner quads, spikes (at most one edge neighbour), faces at non-manifold vertices.

    Keep the largest edge-connected piece.
    """
    srt = np.sort(faces, axis=1)
    faces = faces[(srt[:, 1:] != srt[:, :-1]).all(axis=1)]
    for _ in range(100):
        m = len(faces)
        if m == 0:
            return faces
        he = np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2)
        lo, hi = he.min(1), he.max(1)
        key = lo * n_points + hi
        uniq, inv, count = np.unique(key, return_inverse=True, return_counts=True)
        face_of = np.repeat(np.arange(m), 4)
        shared = count[inv] == 2
        neighbours = np.bincount(face_of[shared], minlength=m)
        bad = neighbours <= 1
        bad |= np.bincount(face_of[count[inv] > 2], minlength=m) > 0
        # a manifold vertex has 0 (inside) or 2 (on the border) boundary edges
        border = uniq[count == 1]
        deg = np.bincount(np.r_[border // n_points, border % n_points], minlength=n_points)
        bad |= (deg[faces] > 2).any(axis=1)
        if not bad.any():
            break
        faces = faces[~bad]
    if len(faces) == 0:
        return faces
    he = np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2)
    key = he.min(1) * n_points + he.max(1)
    order = np.argsort(key, kind="stable")
    same = np.flatnonzero(key[order][1:] == key[order][:-1])
    fa, fb = order[same] // 4, order[same + 1] // 4
    m = len(faces)
    _, lab = connected_components(coo_matrix((np.ones(len(fa)), (fa, fb)), shape=(m, m)), directed=False)
    return faces[lab == np.argmax(np.bincount(lab))]
