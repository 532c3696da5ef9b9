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


def _candidate_pairs(p: np.ndarray, face: np.ndarray) -> np.ndarray:
    """(k, 2) triangle pairs of different faces whose bounding boxes overlap."""
    from scipy.spatial import cKDTree

    lo, hi = p.min(axis=1), p.max(axis=1)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    radius = np.linalg.norm(half, axis=1)
    # query radius: twice the largest bounding-sphere radius finds every pair of touching spheres
    tree = cKDTree(centre)
    pairs = tree.query_pairs(2.0 * float(radius.max()) * (1 + 1e-9), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    slack = 1e-9 * (radius[i] + radius[j])[:, None]
    boxes = (np.abs(centre[i] - centre[j]) <= half[i] + half[j] + slack).all(axis=1)
    return pairs[boxes & (face[i] != face[j])]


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
    return depth, coplanar


def find_collisions(M: np.ndarray, topology: KirigamiTopology, *, tolerance: float = 1e-6,
                    chunk: int = 50000) -> Collisions:
    """Faces of M that intersect by more than ``tolerance`` x the mean edge length.

    The same tolerance decides coplanarity: a triangle pair whose corners all lie within it of the
    other's plane is tested in the plane.
    """
    with phase("collisions"):
        return _find_collisions(M, topology, tolerance, chunk)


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
    pairs = _candidate_pairs(p, face)
    # the two layers of a flap lie on each other by design (a fold closed to 0 degrees)
    layer = _double_layers(topology)[face]
    pairs = pairs[layer[pairs[:, 0]] != layer[pairs[:, 1]]]
    i, j = pairs[:, 0], pairs[:, 1]
    depth = np.empty(len(i))
    for start in range(0, len(i), chunk):
        s = slice(start, start + chunk)
        ci, cj = cls[i[s]], cls[j[s]]
        shared = (ci[:, :, None] == cj[:, None, :]).any(axis=2).sum(axis=1)
        depth[s] = triangle_pair_depth(p[i[s]], p[j[s]], shared, tolerance * mean_edge)[0]
    hit = depth > tolerance * mean_edge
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
