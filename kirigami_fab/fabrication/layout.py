"""Splitting M-bar into parts that fit the bed, and nesting parts onto sheets.

Splitting follows M-bar's own edges: faces are assigned to slabs by their centroids, so every
split runs along fold (or cut) lines, never through a face. A part whose minimum rotated
rectangle does not fit the usable bed is cut into ``ceil(length / usable)`` slabs across its
long axis, recursively, and each slab falls apart into its fold-connected components.

Nesting: parts are packed as their minimum rotated rectangles (plus spacing) with ``rectpack``
(MaxRects/Skyline/Guillotine, several heuristics tried, the fewest sheets kept, ties broken by
the fullest last sheet). Box-kirigami parts are grid patches, so their rectangles are well
filled (see the fill figures in the manifest); irregular nesting (no-fit polygons, e.g. spyrrow)
packs a single strip only and would need its own multi-sheet search for a small gain here.
"""
from __future__ import annotations

import math

import numpy as np
import rectpack
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import ExportError


def face_components(topology, face_ids: np.ndarray) -> list[np.ndarray]:
    """Split a face set into components connected through fold edges."""
    face_ids = np.asarray(face_ids, dtype=np.int64)
    if len(face_ids) <= 1:
        return [face_ids]
    local = np.full(topology.n_faces, -1, dtype=np.int64)
    local[face_ids] = np.arange(len(face_ids))
    ef = topology.edge_faces[topology.fold_edges]
    a, b = local[ef[:, 0]], local[ef[:, 1]]
    ok = (a >= 0) & (b >= 0)
    n = len(face_ids)
    graph = coo_matrix((np.ones(ok.sum()), (a[ok], b[ok])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    return [face_ids[labels == k] for k in range(count)]


def rect_of(geom) -> tuple[float, float, float]:
    """(angle, w, h) of the minimum rotated rectangle: rotating by -angle makes it axis-aligned, w >= h."""
    mrr = shapely.minimum_rotated_rectangle(geom)
    c = np.asarray(mrr.exterior.coords)[:4]
    e1, e2 = c[1] - c[0], c[2] - c[1]
    l1, l2 = np.linalg.norm(e1), np.linalg.norm(e2)
    if l1 < l2:
        e1, l1, l2 = e2, l2, l1
    angle = math.atan2(e1[1], e1[0])
    angle = (angle + math.pi / 2) % math.pi - math.pi / 2   # in [-90, 90) deg
    return angle, float(l1), float(l2)


def fits(w: float, h: float, W: float, H: float) -> bool:
    return (w <= W and h <= H) or (w <= H and h <= W)


def split_to_fit(result, W: float, H: float, footprint, max_depth: int = 12) -> list[np.ndarray]:
    """Face sets (sorted face ids) whose footprints fit a W x H rectangle (in some rotation).

    ``footprint(face_ids) -> shapely geometry`` gives the region a part will occupy (kerf and
    tabs included). Raises ExportError if a single face does not fit.
    """
    topo = result.topology
    P = np.asarray(result.Mbar)
    centroids = P[topo.faces].mean(axis=1)
    out: list[np.ndarray] = []
    stack = [(c, 0) for c in face_components(topo, np.arange(topo.n_faces))]
    while stack:
        faces, depth = stack.pop()
        geom = footprint(faces)
        angle, w, h = rect_of(geom)
        if fits(w, h, W, H):
            out.append(np.sort(faces))
            continue
        if len(faces) == 1 or depth >= max_depth:
            f = int(faces[0])
            raise ExportError(f"face {f} ({w:.1f} x {h:.1f} mm with kerf and tabs) does not fit the usable bed "
                              f"{W:.1f} x {H:.1f} mm; use a larger bed or scale the design down")
        axis = np.array([math.cos(angle), math.sin(angle)])
        t = centroids[faces] @ axis
        usable = max(W, H) if h <= min(W, H) else min(W, H)
        n = max(2, math.ceil(w / (0.97 * usable)))
        edges = np.quantile(t, np.linspace(0, 1, n + 1)[1:-1])
        slab = np.searchsorted(edges, t, side="right")
        for k in range(n):
            members = faces[slab == k]
            if len(members):
                for comp in face_components(topo, members):
                    stack.append((comp, depth + 1))
    out.sort(key=lambda f: (float(centroids[f, 1].min()), float(centroids[f, 0].min())))
    return out


def nest(sizes: np.ndarray, W: float, H: float) -> list[tuple[int, float, float, bool]]:
    """Pack (n, 2) rectangles (w, h) into as few W x H bins as possible.

    Returns per rectangle (bin, x, y, rotated90). Deterministic.
    """
    scale = 100.0  # rectpack works best with integers: 0.01 mm units
    rects = [(int(math.ceil(w * scale)), int(math.ceil(h * scale))) for w, h in sizes]
    Wi, Hi = int(math.floor(W * scale)), int(math.floor(H * scale))
    for (w, h), i in zip(rects, range(len(rects)), strict=True):
        if not fits(w, h, Wi, Hi):
            raise ExportError(f"part {i + 1} ({w / scale:.1f} x {h / scale:.1f} mm) does not fit the bed {W:.1f} x {H:.1f} mm")
    best = None
    algorithms = (rectpack.MaxRectsBssf, rectpack.MaxRectsBaf, rectpack.MaxRectsBlsf, rectpack.SkylineMwf,
                  rectpack.SkylineBl, rectpack.GuillotineBssfSas)
    for sort_algo in (rectpack.SORT_AREA, rectpack.SORT_LSIDE):
        for algo in algorithms:
            packer = rectpack.newPacker(mode=rectpack.PackingMode.Offline, bin_algo=rectpack.PackingBin.BFF,
                                        pack_algo=algo, sort_algo=sort_algo, rotation=True)
            for i, (w, h) in enumerate(rects):
                packer.add_rect(w, h, rid=i)
            packer.add_bin(Wi, Hi, count=len(rects))
            packer.pack()
            placed = {}
            for b, x, y, w, h, rid in packer.rect_list():
                placed[rid] = (b, x / scale, y / scale, (w, h) != rects[rid] and w != h)
            if len(placed) != len(rects):
                continue
            n_bins = 1 + max(p[0] for p in placed.values())
            last_area = sum(rects[i][0] * rects[i][1] for i, p in placed.items() if p[0] == n_bins - 1)
            key = (n_bins, last_area)
            if best is None or key < best[0]:
                best = (key, placed)
    if best is None:
        raise ExportError("could not nest the parts onto sheets")
    return [best[1][i] for i in range(len(rects))]
