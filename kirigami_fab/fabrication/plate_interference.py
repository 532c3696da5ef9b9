"""Overlap between thick plates: the pairs that intersect and their exact intersection volumes."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from .plates import HEX_EDGES, Plates

_EDGE_ENDS = np.array(HEX_EDGES)


@dataclass(frozen=True)
class Interference:
    """Overlap between the plates of one placement (the thick-sheet collision check)."""

    total_volume: float        # sum of the pairwise intersection volumes (mm^3)
    plate_volume: float        # sum of the plates' volumes
    pairs_checked: int         # candidate pairs whose bounding boxes meet
    worst: tuple               # ((label_a, label_b, volume), ...) largest first

    @property
    def relative(self) -> float:
        return self.total_volume / self.plate_volume if self.plate_volume > 0 else 0.0

    def as_dict(self) -> dict:
        return {"overlap_volume": self.total_volume, "plate_volume": self.plate_volume,
                "overlap_relative": self.relative, "pairs_checked": self.pairs_checked,
                "worst_pairs": [{"a": a, "b": b, "volume": v} for a, b, v in self.worst]}


def interference(plates: Plates, *, worst: int = 10, chunk: int = 20000) -> Interference:
    """Total intersection volume of all pairs of plates, and the ``worst`` pairs.

    Candidates come from bounding boxes; a separating-axis test (face normals and edge cross
    products) drops pairs that at most touch; the rest get their exact intersection volume as
    the convex hull of the intersection's vertices.
    """
    n = len(plates)
    if n < 2:
        return Interference(0.0, plates.volume, 0, ())
    hits, checked, tol = overlapping_pairs(plates, chunk)
    volumes = np.array([_intersection_volume(plates, int(a), int(b), tol) for a, b in hits])
    order = np.argsort(-volumes, kind="stable") if len(volumes) else np.zeros(0, dtype=np.int64)
    keep = [k for k in order[:worst] if volumes[k] > 0]
    top = tuple((plates.labels[hits[k, 0]], plates.labels[hits[k, 1]], float(volumes[k])) for k in keep)
    return Interference(float(volumes.sum()) if len(volumes) else 0.0, plates.volume, checked, top)


def overlapping_pairs(plates: Plates, chunk: int = 20000):
    """(K, 2) plate pairs that overlap by more than touching, the number of candidates, the tolerance."""
    hits = [np.zeros((0, 2), dtype=np.int64)]
    if len(plates) < 2:
        return hits[0], 0, 0.0
    v = plates.vertices
    lo, hi = v.min(axis=1), v.max(axis=1)
    scale = float(np.median(np.linalg.norm(hi - lo, axis=1)))
    tol = 1e-9 * max(scale, 1e-300)
    pairs = _box_pairs(lo, hi, tol)
    for start in range(0, len(pairs), chunk):
        p = pairs[start:start + chunk]
        p = p[_sat_depth(plates, p[:, 0], p[:, 1], edges=False) > 1e-7 * scale]   # face normals first (cheap)
        depth = _sat_depth(plates, p[:, 0], p[:, 1])
        hits.append(p[depth > 1e-7 * scale])
    return np.concatenate(hits), len(pairs), tol


def _box_pairs(lo: np.ndarray, hi: np.ndarray, tol: float) -> np.ndarray:
    """(K, 2) index pairs i < j whose bounding boxes overlap (sweep along the longest axis)."""
    centre = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    radius = float(np.linalg.norm(half, axis=1).max())
    tree = cKDTree(centre)
    pairs = tree.query_pairs(2 * radius + tol, output_type="ndarray")
    if not len(pairs):
        return np.zeros((0, 2), dtype=np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    meet = ((lo[i] <= hi[j] + tol) & (lo[j] <= hi[i] + tol)).all(axis=1)
    return pairs[meet].astype(np.int64)


def _edge_dirs(plates: Plates, idx: np.ndarray) -> np.ndarray:
    """(K, 8, 3) edge directions: cap edges (n x m_k) and lateral edges (m_{k-1} x m_k)."""
    n = plates.normals[idx, 1]
    m = plates.normals[idx, 2:]
    cap = np.cross(n[:, None, :], m)
    lateral = np.cross(np.roll(m, 1, axis=1), m)
    return np.concatenate([cap, lateral], axis=1)


def _sat_depth(plates: Plates, a: np.ndarray, b: np.ndarray, edges: bool = True) -> np.ndarray:
    """Smallest overlap of the projections over the separating-axis candidates (<= 0: apart).

    ``edges=False`` tries the plates' face normals only (an upper bound of the full test).
    """
    axes = [plates.normals[a], plates.normals[b]]
    if edges:
        ea, eb = _edge_dirs(plates, a), _edge_dirs(plates, b)
        axes.append(np.cross(ea[:, :, None, :], eb[:, None, :, :]).reshape(len(a), 64, 3))
    axes = np.concatenate(axes, axis=1)
    length = np.linalg.norm(axes, axis=2, keepdims=True)
    usable = length[..., 0] > 1e-9
    axes = axes / np.where(length > 1e-9, length, 1.0)
    pa = np.einsum("kaj,kvj->kav", axes, plates.vertices[a])
    pb = np.einsum("kaj,kvj->kav", axes, plates.vertices[b])
    overlap = np.minimum(pa.max(axis=2), pb.max(axis=2)) - np.maximum(pa.min(axis=2), pb.min(axis=2))
    overlap = np.where(usable, overlap, np.inf)
    return overlap.min(axis=1)


def _intersection_volume(plates: Plates, a: int, b: int, tol: float) -> float:
    """Exact volume of the intersection of two convex plates."""
    points = []
    for p, q in ((a, b), (b, a)):
        v = plates.vertices[p]
        n, d = plates.normals[q], plates.offsets[q]
        points.append(v)
        s, e = v[_EDGE_ENDS[:, 0]], v[_EDGE_ENDS[:, 1]]
        num = d[None, :] - s @ n.T                                  # (12, 6)
        den = (e - s) @ n.T
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = num / den
        ok = np.isfinite(lam) & (lam >= 0) & (lam <= 1)
        lam = np.where(ok, lam, 0.0)
        hits = s[:, None, :] + lam[..., None] * (e - s)[:, None, :]
        points.append(hits[ok])
    pts = np.concatenate(points)
    inside = ((pts @ plates.normals[a].T <= plates.offsets[a] + tol).all(axis=1)
              & (pts @ plates.normals[b].T <= plates.offsets[b] + tol).all(axis=1))
    pts = pts[inside]
    if len(pts) < 4:
        return 0.0
    try:
        return float(ConvexHull(pts).volume)
    except QhullError:
        return 0.0                                                 # flat: touching, no volume
