"""Collision check of the folded kirigami M: faces that are not neighbours must not intersect.

The paper names collisions between boxes as a fail case of sharp concave designs (5.3) and says
absence of collisions can only be verified a posteriori. Every quad of M is split into two
triangles (collapsed pyramid corners dropped); a pair of triangles is checked unless their faces
share a vertex of M (the closing classes: faces meeting at a hinge, a closed hole or a shared box
edge touch by design). Narrow phase: the separating-axis test of two triangles (2 normals, 9 edge
cross products); the penetration depth is the smallest overlap over all axes, so triangles that
merely touch (depth 0) are not a collision.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import frozen_array
from ..topology.model import KirigamiTopology

_SPLIT = np.array([[0, 1, 2], [0, 2, 3]])


@dataclass(frozen=True, eq=False)
class Collisions:
    face_pairs: np.ndarray     # (k, 2) faces of M that intersect (i < j)
    depth: np.ndarray          # (k,) penetration depth of each pair / mean edge length
    box_pairs: np.ndarray      # (b, 2) base faces whose boxes (or flat faces) intersect

    @property
    def count(self) -> int:
        return len(self.face_pairs)

    @property
    def depth_max(self) -> float:
        return float(self.depth.max()) if len(self.depth) else 0.0


def _triangles(M: np.ndarray, topology: KirigamiTopology):
    tri = topology.faces[:, _SPLIT].reshape(-1, 3)
    face = np.repeat(np.arange(topology.n_faces), 2)
    ok = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri, face = tri[ok], face[ok]
    p = M[tri]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    ok = area2 > 0
    return tri[ok], face[ok]


def _candidate_pairs(p: np.ndarray) -> np.ndarray:
    from scipy.spatial import cKDTree

    centre = p.mean(axis=1)
    radius = np.linalg.norm(p - centre[:, None], axis=2).max(axis=1)
    tree = cKDTree(centre)
    pairs = tree.query_pairs(2.0 * float(radius.max()) * (1 + 1e-9), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    near = np.linalg.norm(centre[pairs[:, 0]] - centre[pairs[:, 1]], axis=1) <= radius[pairs[:, 0]] + radius[pairs[:, 1]]
    return pairs[near]


def sat_depth(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) smallest overlap of triangles a (k, 3, 3) and b (k, 3, 3) over the separating axes
    (<= 0: separated or touching)."""
    ea = np.roll(a, -1, axis=1) - a
    eb = np.roll(b, -1, axis=1) - b
    na = np.cross(ea[:, 0], ea[:, 1])
    nb = np.cross(eb[:, 0], eb[:, 1])
    axes = [na, nb] + [np.cross(ea[:, i], eb[:, j]) for i in range(3) for j in range(3)]
    axes = np.stack(axes, axis=1)                                # (k, 11, 3)
    length = np.linalg.norm(axes, axis=2)
    scale = np.maximum(np.linalg.norm(ea, axis=2).max(axis=1), np.linalg.norm(eb, axis=2).max(axis=1))
    usable = length > 1e-9 * scale[:, None] ** 2
    unit = axes / np.where(usable, length, 1.0)[..., None]
    pa = np.einsum("kaj,kvj->kav", unit, a)                      # (k, 11, 3)
    pb = np.einsum("kaj,kvj->kav", unit, b)
    overlap = np.minimum(pa.max(axis=2) - pb.min(axis=2), pb.max(axis=2) - pa.min(axis=2))
    overlap = np.where(usable, overlap, np.inf)
    return overlap.min(axis=1)


def find_collisions(M: np.ndarray, topology: KirigamiTopology, *, tolerance: float = 1e-6,
                    chunk: int = 50000) -> Collisions:
    """Faces of M that intersect by more than ``tolerance`` x the mean edge length."""
    M = np.asarray(M, dtype=np.float64)
    edges = topology.edges
    L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
    mean_edge = float(L[L > 0].mean()) if (L > 0).any() else 1.0
    tri, face = _triangles(M, topology)
    empty = Collisions(frozen_array(np.zeros((0, 2), dtype=np.int64)), frozen_array(np.zeros(0)),
                       frozen_array(np.zeros((0, 2), dtype=np.int64)))
    if len(tri) < 2:
        return empty
    face_cls = topology.closing_classes[topology.faces]           # (F, 4)
    p = M[tri]
    pairs = _candidate_pairs(p)
    i, j = pairs[:, 0], pairs[:, 1]
    shares = (face_cls[face[i]][:, :, None] == face_cls[face[j]][:, None, :]).any(axis=(1, 2))
    i, j = i[~shares], j[~shares]
    depth = np.empty(len(i))
    for start in range(0, len(i), chunk):
        s = slice(start, start + chunk)
        depth[s] = sat_depth(p[i[s]], p[j[s]])
    hit = depth > tolerance * mean_edge
    fa, fb = face[i[hit]], face[j[hit]]
    fp = np.unique(np.column_stack([np.minimum(fa, fb), np.maximum(fa, fb)]), axis=0) if hit.any() \
        else np.zeros((0, 2), dtype=np.int64)
    if len(fp):
        key = fp[:, 0] * topology.n_faces + fp[:, 1]
        all_key = np.minimum(fa, fb) * topology.n_faces + np.maximum(fa, fb)
        d = np.zeros(len(fp))
        np.maximum.at(d, np.searchsorted(key, all_key), depth[hit])
        base = topology.face_base[fp]
        bp = np.unique(np.sort(base, axis=1), axis=0)
        bp = bp[bp[:, 0] != bp[:, 1]]
    else:
        d = np.zeros(0)
        bp = np.zeros((0, 2), dtype=np.int64)
    return Collisions(frozen_array(fp), frozen_array(d / mean_edge), frozen_array(bp))
