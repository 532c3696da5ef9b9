"""Collision check of the folded kirigami M: no two faces may intersect beyond what they share.

The paper names collisions between boxes as a fail case of sharp concave designs (5.3) and says
absence of collisions can only be verified a posteriori. Every quad of M is covered by the four
triangles of its two triangulations (collapsed pyramid corners dropped) over the closing classes,
so vertices that coincide in M by design are one point (with one triangulation, a face crossing
another along, or within the tolerance of, a diagonal would only touch it triangle by triangle).
Every pair of triangles of different faces is tested, neighbours included; what they share is
excluded by the geometry of the test itself:

- not coplanar: separating-axis test (2 normals, 9 edge cross products), depth = the smallest
  overlap over all axes, which is the exact penetration depth of two triangles. Triangles that
  touch only at a shared vertex or along a shared edge have a separating plane through it, so
  depth 0; a face folded through a neighbour that shares one vertex with it has none, so depth > 0.
  Two triangles sharing an edge and not coplanar meet exactly in that edge (depth 0).
- coplanar (every vertex within the tolerance of the other's plane): the same test in the plane
  (6 in-plane edge normals), depth = width of the 2D overlap. It is positive exactly when the
  overlap has area (two faces lying on each other, a fold closed flat onto itself), and 0 for
  faces that only touch along an edge or at a point (a flat sheet). Faces over the same corners
  of M are one double layer by design (the flaps of a generalised support structure) and skipped.

Static geometry cannot tell a hinge folded past 0 from the same hinge folded the other way: such a
fold is found through the faces it then crosses (its shared-vertex neighbours).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import frozen_array
from ..topology.model import KirigamiTopology
from .timings import phase

# both triangulations of a quad: a crossing along one diagonal runs through the other's triangles
_SPLIT = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]])


@dataclass(frozen=True, eq=False)
class Collisions:
    face_pairs: np.ndarray     # (k, 2) faces of M that intersect (i < j)
    depth: np.ndarray          # (k,) penetration depth (coplanar: overlap width) / mean edge length
    box_pairs: np.ndarray      # (b, 2) base faces whose boxes (or flat faces) intersect

    @property
    def count(self) -> int:
        return len(self.face_pairs)

    @property
    def depth_max(self) -> float:
        return float(self.depth.max()) if len(self.depth) else 0.0


def class_points(M: np.ndarray, topology: KirigamiTopology) -> np.ndarray:
    """(classes, 3) one point per closing class: the mean of its copies (equal to the closure tolerance)."""
    classes = topology.closing_classes
    counts = np.bincount(classes)
    P = np.zeros((len(counts), 3))
    np.add.at(P, classes, M)
    return P / counts[:, None]


def _triangles(P: np.ndarray, topology: KirigamiTopology):
    """Triangles over closing classes ((t, 3) class ids), their faces and their corners (t, 3, 3)."""
    cls = topology.closing_classes[topology.faces[:, _SPLIT].reshape(-1, 3)]
    face = np.repeat(np.arange(topology.n_faces), len(_SPLIT))
    ok = (cls[:, 0] != cls[:, 1]) & (cls[:, 1] != cls[:, 2]) & (cls[:, 0] != cls[:, 2])
    cls, face = cls[ok], face[ok]
    p = P[cls]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    ok = area2 > 0
    return cls[ok], face[ok], p[ok]


def _boxes(p: np.ndarray):
    """Bounding boxes of the triangles: centre, half extent, radius (of the exact overlap test)."""
    lo, hi = p.min(axis=1), p.max(axis=1)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    return centre, half, np.linalg.norm(half, axis=1)


def _grid(p: np.ndarray, radius: np.ndarray):
    """Uniform grid over the triangles' boxes (cell = the median box extent).

    Every box entered in the cells it overlaps: (cell of each entry, sorted; its triangle; the
    boxes' lower corners; origin; cell size; grid dimensions). The boxes are widened by the slack
    of the exact overlap test, so pairs found through shared cells are a superset of the pairs
    that test keeps.
    """
    lo, hi = p.min(axis=1), p.max(axis=1)
    pad = (2e-9 * radius + 1e-12 * (np.abs(lo).max() + np.abs(hi).max() + radius.max()))[:, None]
    glo, ghi = lo - pad, hi + pad
    cell = float(np.median((ghi - glo).max(axis=1)))
    if not cell > 0:
        cell = float((ghi - glo).max()) or 1.0
    origin = glo.min(axis=0)
    first = np.floor((glo - origin) / cell).astype(np.int64)
    last = np.floor((ghi - origin) / cell).astype(np.int64)
    span = last - first + 1
    dims = last.max(axis=0) + 1
    count = span.prod(axis=1)
    owner = np.repeat(np.arange(len(p)), count)
    local = np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)
    sy, sz = span[owner, 1], span[owner, 2]
    ijk = first[owner] + np.column_stack([local // (sy * sz), (local // sz) % sy, local % sz])
    key = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    order = np.argsort(key, kind="stable")
    return key[order], owner[order], glo, origin, cell, dims


def _candidate_pairs(p: np.ndarray, face: np.ndarray) -> np.ndarray:
    """(k, 2) triangle pairs (i < j) of different faces whose bounding boxes overlap.

    Broad phase over :func:`_grid`: a pair is taken in the one cell holding the lower corner of the
    two boxes' intersection, so each appears once.
    """
    centre, half, radius = _boxes(p)
    key, owner, glo, origin, cell, dims = _grid(p, radius)
    # all pairs within each cell: entry k with the entries after it up to its cell's end
    bounds = np.flatnonzero(np.diff(key)) + 1
    group_end = np.repeat(np.append(bounds, len(key)), np.diff(np.concatenate([[0], bounds, [len(key)]])))
    after = group_end - np.arange(len(key)) - 1
    a = np.repeat(np.arange(len(key)), after)
    b = a + 1 + np.arange(len(a)) - np.repeat(np.cumsum(after) - after, after)
    i, j = owner[a], owner[b]
    cell_key = key[a]
    keep = face[i] != face[j]
    i, j, cell_key = i[keep], j[keep], cell_key[keep]
    corner = np.floor((np.maximum(glo[i], glo[j]) - origin) / cell).astype(np.int64)
    keep = (corner[:, 0] * dims[1] + corner[:, 1]) * dims[2] + corner[:, 2] == cell_key
    i, j = i[keep], j[keep]
    slack = 1e-9 * (radius[i] + radius[j])[:, None]
    keep = (np.abs(centre[i] - centre[j]) <= half[i] + half[j] + slack).all(axis=1)
    i, j = i[keep], j[keep]
    return np.column_stack([np.minimum(i, j), np.maximum(i, j)])


def _double_layers(topology: KirigamiTopology) -> np.ndarray:
    """(F,) id per face, equal for faces over the same corners in M (generalised support flaps)."""
    corners = np.sort(topology.closing_classes[topology.faces], axis=1)
    return np.unique(corners, axis=0, return_inverse=True)[1].reshape(-1)


def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2]


def _unit(v: np.ndarray, scale2: np.ndarray):
    """Unit vectors of v (k, m, 3) and whether each is usable (not a degenerate cross product)."""
    length = np.sqrt(_dot(v, v))
    usable = length > 1e-9 * scale2[:, None]
    return v / np.where(usable, length, 1.0)[..., None], usable


def _overlap(unit: np.ndarray, usable: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) smallest overlap of the projections of a and b over the usable axes (inf if none)."""
    # elementwise over the 3 corners: einsum and reductions over axes of length 3 are slow
    pa = [_dot(unit, a[:, None, v]) for v in range(3)]
    pb = [_dot(unit, b[:, None, v]) for v in range(3)]
    amax, amin = np.maximum(np.maximum(pa[0], pa[1]), pa[2]), np.minimum(np.minimum(pa[0], pa[1]), pa[2])
    bmax, bmin = np.maximum(np.maximum(pb[0], pb[1]), pb[2]), np.minimum(np.minimum(pb[0], pb[1]), pb[2])
    overlap = np.minimum(amax - bmin, bmax - amin)
    return np.where(usable, overlap, np.inf).min(axis=1)


def triangle_pair_depth(a: np.ndarray, b: np.ndarray, shared: np.ndarray, coplanar_tol: np.ndarray | float):
    """Depth of intersection of triangles a (k, 3, 3) and b (k, 3, 3) and whether they are coplanar.

    ``shared`` (k,) is how many corners the two triangles share (the same points, exactly).
    ``coplanar_tol`` is the distance to the other's plane below which a pair counts as coplanar.
    Returns (depth (k,), coplanar (k,) bool); depth <= 0 means separated or touching.
    """
    ea = np.roll(a, -1, axis=1) - a
    eb = np.roll(b, -1, axis=1) - b
    ea2, eb2 = _dot(ea, ea), _dot(eb, eb)
    scale2 = np.maximum(np.maximum(np.maximum(ea2[:, 0], ea2[:, 1]), np.maximum(ea2[:, 2], eb2[:, 0])),
                        np.maximum(eb2[:, 1], eb2[:, 2]))
    normals, _ = _unit(np.stack([np.cross(ea[:, 0], ea[:, 1]), np.cross(eb[:, 0], eb[:, 1])], axis=1), scale2)
    height_b = np.einsum("kj,kvj->kv", normals[:, 0], b - a[:, :1])    # b's corners over a's plane
    height_a = np.einsum("kj,kvj->kv", normals[:, 1], a - b[:, :1])
    coplanar = (np.abs(height_b).max(axis=1) <= coplanar_tol) & (np.abs(height_a).max(axis=1) <= coplanar_tol)
    crosses = np.stack([np.cross(ea[:, i], eb[:, j]) for i in range(3) for j in range(3)], axis=1)
    unit, usable = _unit(np.concatenate([normals, crosses], axis=1), scale2)
    depth = _overlap(unit, usable, a, b)
    # sharing an edge, not coplanar: the two planes meet in that edge's line, so do the triangles
    depth = np.where(shared >= 2, np.minimum(depth, 0.0), depth)
    if coplanar.any():
        c = np.flatnonzero(coplanar)
        n = normals[c, :1]
        inplane = np.cross(n, np.concatenate([ea[c], eb[c]], axis=1))     # (c, 6, 3) edge normals in a's plane
        unit2, usable2 = _unit(inplane, scale2[c])
        depth[c] = _overlap(unit2, usable2, a[c], b[c])
    # both triangles collapsed to segments or points on one line: no axis above is usable. Their
    # bounding boxes measure the depth: apart along some axis (< 0) or the overlap along the line
    degenerate = np.flatnonzero(np.isinf(depth))
    if len(degenerate):
        ad, bd = a[degenerate], b[degenerate]
        per_axis = np.minimum(ad.max(axis=1) - bd.min(axis=1), bd.max(axis=1) - ad.min(axis=1))
        depth[degenerate] = np.where(per_axis.min(axis=1) < 0, per_axis.min(axis=1), per_axis.max(axis=1))
    return depth, coplanar


def find_collisions(M: np.ndarray, topology: KirigamiTopology, *, tolerance: float = 1e-6,
                    chunk: int = 50000) -> Collisions:
    """Faces of M that intersect by more than ``tolerance`` x the mean edge length.

    The same tolerance decides coplanarity: a triangle pair whose corners all lie within it of the
    other's plane is tested in the plane.
    """
    with phase("collisions"):
        return _find_collisions(M, topology, tolerance, chunk)


def _normal_data(p: np.ndarray):
    """Per triangle: unit normal, length of the raw normal, longest squared edge, corner projections.

    The corners' projections on the normal are (t, 3), as the pre-test needs them.
    """
    e = np.roll(p, -1, axis=1) - p
    edge2 = _dot(e, e).max(axis=1)
    raw = np.cross(e[:, 0], e[:, 1])
    length = np.sqrt(_dot(raw, raw))
    n = raw / np.where(length > 0, length, 1.0)[:, None]
    own = np.stack([_dot(n, p[:, v]) for v in range(3)], axis=1)
    return n, length, edge2, own


def _pretest_margin(p: np.ndarray, tol: float) -> float:
    """Borderline pairs (within 1e-3 tol, or the coordinates' rounding) go through the full test."""
    return 1e-3 * tol + 64 * np.finfo(float).eps * float(np.abs(p).max())


def _may_intersect(p: np.ndarray, i: np.ndarray, j: np.ndarray, shared: np.ndarray, tol: float) -> np.ndarray:
    """(k,) False for triangle pairs (p[i], p[j]) that cannot be deeper than ``tol``.

    These are the pairs :func:`triangle_pair_depth` is sure to find not deeper than ``tol``: not
    coplanar and sharing an edge, or separated (to within tol) along one of the two face normals,
    the first two of its axes. The rest go through the full test. (collision_kernel.survivors
    applies the same rules, compiled.)
    """
    n, length, edge2, own = _normal_data(p)
    own_max, own_min = own.max(axis=1), own.min(axis=1)
    margin = _pretest_margin(p, tol)
    scale2 = np.maximum(edge2[i], edge2[j])
    keep = shared < 2
    coplanar = np.ones(len(i), dtype=bool)          # possibly coplanar for the full test
    surely_coplanar = np.ones(len(i), dtype=bool)
    for a, b in ((i, j), (j, i)):
        # as triangle_pair_depth: a normal is an axis when not degenerate, before and after normalising
        degenerate = ~(length[a] > 1e-9 * scale2)
        usable = ~degenerate & (1.0 > 1e-9 * scale2)
        proj = np.stack([_dot(n[a], p[b, v]) for v in range(3)], axis=1)
        pmax, pmin = proj.max(axis=1), proj.min(axis=1)
        overlap = np.minimum(own_max[a] - pmin, pmax - own_min[a])
        keep &= ~(usable & (overlap < tol - margin))
        height = np.abs(proj - own[a, :1]).max(axis=1)
        coplanar &= (height <= tol + margin) | degenerate       # degenerate normal: keep for the full test
        surely_coplanar &= (height <= tol - margin) & ~degenerate
    # coplanar pairs: separated along one of the 6 in-plane edge normals (in i's plane)
    c = np.flatnonzero(coplanar & (length[i] > 1e-9 * scale2))
    if len(c):
        a, b = p[i[c]], p[j[c]]
        edges = np.concatenate([np.roll(a, -1, axis=1) - a, np.roll(b, -1, axis=1) - b], axis=1)
        unit, usable = _unit(np.cross(n[i[c], None], edges), scale2[c])
        coplanar[c] = ~(_overlap(unit, usable, a, b) < tol - margin)
    return coplanar | (keep & ~surely_coplanar)


def _pairs_to_test(p, cls, face, layer, tol):
    """Triangle pairs (i, j, shared corners) with overlapping boxes that the pre-test keeps."""
    from . import collision_kernel

    if collision_kernel.survivors is None:
        pairs = _candidate_pairs(p, face)
        pairs = pairs[layer[pairs[:, 0]] != layer[pairs[:, 1]]]
        ci, cj = cls[pairs[:, 0]], cls[pairs[:, 1]]
        shared = (ci[:, :, None] == cj[:, None, :]).any(axis=2).sum(axis=1)
        maybe = _may_intersect(p, pairs[:, 0], pairs[:, 1], shared, tol)
        return pairs[maybe, 0], pairs[maybe, 1], shared[maybe]
    centre, half, radius = _boxes(p)
    key, owner, glo, origin, cell, dims = _grid(p, radius)
    n, length, edge2, own = _normal_data(p)
    margin = _pretest_margin(p, tol)
    size = 4 * len(p) + 1024
    while True:
        out = np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64)
        count = collision_kernel.survivors(key, owner, glo, origin, cell, dims, centre, half, radius, face,
                                           layer, np.ascontiguousarray(cls), p, n, length, edge2, own, tol,
                                           margin, *out)
        if count >= 0:
            return tuple(a[:count] for a in out)
        size *= 4


def _find_collisions(M, topology, tolerance, chunk) -> Collisions:
    M = np.asarray(M, dtype=np.float64)
    edges = topology.edges
    L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
    mean_edge = float(L[L > 0].mean()) if (L > 0).any() else 1.0
    empty = Collisions(frozen_array(np.zeros((0, 2), dtype=np.int64)), frozen_array(np.zeros(0)),
                       frozen_array(np.zeros((0, 2), dtype=np.int64)))
    cls, face, p = _triangles(class_points(M, topology), topology)
    if len(cls) < 2:
        return empty
    # the two layers of a flap lie on each other by design (a fold closed to 0 degrees)
    layer = _double_layers(topology)[face]
    tol = tolerance * mean_edge
    i, j, shared = _pairs_to_test(p, cls, face, layer, tol)
    depth = np.empty(len(i))
    for start in range(0, len(i), chunk):
        s = slice(start, start + chunk)
        depth[s] = triangle_pair_depth(p[i[s]], p[j[s]], shared[s], tol)[0]
    hit = depth > tol
    if not hit.any():
        return empty
    fa, fb = face[i[hit]], face[j[hit]]
    all_key = np.minimum(fa, fb) * topology.n_faces + np.maximum(fa, fb)
    key, where = np.unique(all_key, return_inverse=True)
    d = np.zeros(len(key))
    np.maximum.at(d, where.reshape(-1), depth[hit])
    fp = np.column_stack([key // topology.n_faces, key % topology.n_faces])
    base = topology.face_base[fp]
    bp = np.unique(np.sort(base, axis=1), axis=0)
    bp = bp[bp[:, 0] != bp[:, 1]]
    return Collisions(frozen_array(fp), frozen_array(d / mean_edge), frozen_array(bp))
