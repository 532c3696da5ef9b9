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
from .quadmesh import QuadMesh


def locate_lattice(uv: np.ndarray, triangles: np.ndarray, points3d: np.ndarray, offset=(0.0, 0.0)):
    """(ij (k, 2) int, xyz (k, 3), tri (k,)) of the lattice points inside the (u, v) triangles."""
    t = uv[triangles]                                   # (m, 3, 2)
    lo = np.ceil(t.min(axis=1) - offset - 1e-9).astype(np.int64)
    hi = np.floor(t.max(axis=1) - offset + 1e-9).astype(np.int64)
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
    tol = -1e-9
    inside = ok & (l0 >= tol) & (l1 >= tol) & (l2 >= tol)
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
    for a, b in zip(corners, corners[1:] + corners[:1]):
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
    from scipy import ndimage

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
            start = c
            while stack and height[stack[-1]] >= h:
                top = stack.pop()
                left = stack[-1] + 1 if stack else 0
                area = height[top] * (c - left)
                if area > best[0]:
                    best = (int(area), r, left, c, int(height[top]))
                start = left
            stack.append(c)
    out = np.zeros_like(cells)
    area, r, c0, c1, h = best
    if area:
        out[r - h + 1:r + 1, c0:c1] = True
    return out
