"""Cut loops of M-bar (or of a part of it): outline and holes, every shared edge cut once.

Two views of the same boundary:

* :func:`boundary_loops` is combinatorial: the half-edges of a face subset without a twin in
  the subset, chained into closed vertex loops (outline counter-clockwise, holes clockwise,
  since M-bar's faces are counter-clockwise). An edge shared by two faces of the subset is
  interior, so it is never on a loop; an edge on the boundary belongs to exactly one face, so
  it is on exactly one loop.
* :func:`material_polygon` is the same region as a shapely (Multi)Polygon, the union of the
  faces (shared edges have bit-identical coordinates, so the union is exact). Kerf offsets,
  slots and tabs are applied to this polygon; :func:`polygon_rings` turns it back into closed
  rings, exteriors counter-clockwise (outer cuts) and interiors clockwise (inner cuts).
"""
from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..mesh.polygon_arrays import kept_halfedges


def boundary_loops(faces: np.ndarray, points: np.ndarray, subset: np.ndarray | None = None) -> list[np.ndarray]:
    """Closed vertex loops of the boundary of the faces in ``subset``.

    Returns a list of (k,) int arrays in half-edge order (the face lies to the left). Where a
    vertex is on the boundary twice (a pinch), the loop turns onto the outgoing half-edge that
    makes the sharpest left turn, so loops never cross.
    """
    he, _ = kept_halfedges(faces, subset)
    n = int(faces.max()) + 1 if len(faces) else 0
    keys = he[:, 0] * n + he[:, 1]
    boundary = he[~np.isin(keys, he[:, 1] * n + he[:, 0])]
    if len(boundary) == 0:
        return []
    order = np.argsort(boundary[:, 0], kind="stable")
    boundary = boundary[order]
    starts = np.searchsorted(boundary[:, 0], np.arange(n + 1))
    used = np.zeros(len(boundary), dtype=bool)
    loops = []
    for first in range(len(boundary)):
        if used[first]:
            continue
        loop, e = [], first
        while not used[e]:
            used[e] = True
            a, b = boundary[e]
            loop.append(int(a))
            lo, hi = starts[b], starts[b + 1]
            candidates = [c for c in range(lo, hi) if not used[c]]
            if not candidates:
                break
            if len(candidates) > 1:  # pinch vertex: take the sharpest left turn
                d_in = points[b] - points[a]
                angles = []
                for c in candidates:
                    d_out = points[boundary[c, 1]] - points[b]
                    angles.append(np.arctan2(d_in[0] * d_out[1] - d_in[1] * d_out[0], d_in @ d_out))
                e = candidates[int(np.argmax(angles))]
            else:
                e = candidates[0]
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def face_polygons(points: np.ndarray, faces: np.ndarray, subset=None) -> np.ndarray:
    """(m,) shapely polygons of the faces (collapsed corners allowed)."""
    idx = np.arange(len(faces)) if subset is None else np.asarray(subset)
    return shapely.polygons(points[faces[idx]])


def material_polygon(points: np.ndarray, faces: np.ndarray, subset=None, extra=()) -> MultiPolygon:
    """The sheet region covered by the faces in ``subset`` (plus ``extra`` polygons, e.g. glue tabs).

    Normalised (:func:`shapely.normalize`), so the rings' start points and order do not depend on
    how the union was computed.
    """
    union = union_of_faces(face_polygons(points, faces, subset))
    if len(extra):
        union = shapely.union_all([union, *extra])
    return as_multipolygon(shapely.normalize(union))


def union_of_faces(polygons: np.ndarray):
    """Union of face polygons that tile a region (shared edges bit-identical, no overlaps).

    A coverage union only drops the shared edges, several times cheaper than an overlay. It is
    exact for a valid coverage; where the result shows faces overlapping (invalid, or area not
    the sum of the faces'), the full overlay (``union_all``) decides.
    """
    polygons = np.asarray(polygons)
    if len(polygons) < 2:
        return shapely.union_all(polygons)
    try:
        union = shapely.coverage_union_all(polygons)
    except shapely.errors.GEOSException:
        return shapely.union_all(polygons)
    total = float(shapely.area(polygons).sum())
    if not shapely.is_valid(union) or abs(float(shapely.area(union)) - total) > 1e-9 * max(total, 1e-300):
        return shapely.union_all(polygons)
    return union


def as_multipolygon(geom) -> MultiPolygon:
    if geom.is_empty:
        return MultiPolygon()
    if isinstance(geom, Polygon):
        return MultiPolygon([geom])
    if isinstance(geom, MultiPolygon):
        return geom
    polys = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]
    for g in getattr(geom, "geoms", []):
        if isinstance(g, MultiPolygon):
            polys.extend(g.geoms)
    return MultiPolygon(polys)


def polygon_rings(geom) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(outer rings CCW, inner rings CW) of a (Multi)Polygon, each (k, 2) without the repeated point."""
    outer, inner = [], []
    for poly in as_multipolygon(geom).geoms:
        ring = np.asarray(poly.exterior.coords)[:-1]
        outer.append(ring if signed_area(ring) > 0 else ring[::-1])
        for hole in poly.interiors:
            ring = np.asarray(hole.coords)[:-1]
            inner.append(ring if signed_area(ring) < 0 else ring[::-1])
    return outer, inner


