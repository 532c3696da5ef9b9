"""A-posteriori verification (paper Fig. 17 error measures, closure, a cuttable unfolding)."""
from __future__ import annotations

import numpy as np

from ..mesh.proximity import as_proximity
from .energies.orientation import signed_areas
from ..result import Metrics
from ..tolerances import Tolerances
from ..topology.model import TOP, KirigamiTopology
from ..vectors import quad_normals


def edge_length_error(M: np.ndarray, Mbar: np.ndarray, edges: np.ndarray) -> float:
    """Relative L2 error of edge lengths ||L_bar - L|| / ||L|| (Fig. 17)."""
    L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
    Lbar = np.linalg.norm(Mbar[edges[:, 1]] - Mbar[edges[:, 0]], axis=1)
    return float(np.linalg.norm(Lbar - L) / max(np.linalg.norm(L), 1e-300))


def face_planarity(M: np.ndarray, faces: np.ndarray, mean_edge: float) -> np.ndarray:
    """(F,) distance between the two diagonals of each face / mean edge length (Fig. 17).

    Parallel diagonals (a collapsed face) measure the distance of a point to the other line.
    """
    p = M[faces]
    d1 = p[:, 2] - p[:, 0]
    d2 = p[:, 3] - p[:, 1]
    n = np.cross(d1, d2)
    norm = np.linalg.norm(n, axis=1)
    w = p[:, 1] - p[:, 0]
    skew = np.abs(np.einsum("ij,ij->i", w, n)) / np.maximum(norm, 1e-300)
    d1n = np.linalg.norm(d1, axis=1)
    line = np.linalg.norm(np.cross(w, d1), axis=1) / np.maximum(d1n, 1e-300)
    parallel = norm <= 1e-9 * np.maximum(d1n * np.linalg.norm(d2, axis=1), 1e-300)
    return np.where(parallel, np.where(d1n > 0, line, 0.0), skew) / mean_edge


def flipped_faces(Mbar: np.ndarray, faces: np.ndarray, zero: float) -> np.ndarray:
    """(F,) bool: face of M-bar clockwise or self-intersecting (two reflex corners: a bow-tie).

    Collapsed faces (zero area with coincident corners, as pyramid tops) are not flips.
    """
    p = Mbar[faces]
    a = np.roll(p, -1, axis=1) - p
    b = np.roll(p, 1, axis=1) - p
    corner = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]      # > 0 at a convex corner of a CCW face
    area = signed_areas(Mbar, faces)
    # a face shrunk to a point or a segment (pyramid top, by shared indices or by coinciding corners)
    extent = np.abs(a).max(axis=(1, 2))
    collapsed = (((np.roll(faces, -1, axis=1) == faces).any(axis=1) | (extent**2 <= zero))
                 & (np.abs(area) <= zero))
    return ~collapsed & ((area <= zero) | ((corner < -zero).sum(axis=1) >= 2))


def overlapping_pairs(Mbar: np.ndarray, faces: np.ndarray, relative: float = 1e-6) -> np.ndarray:
    """(k, 2) pairs of M-bar faces whose interiors overlap by more than ``relative`` of the smaller."""
    import shapely

    polys = shapely.make_valid(shapely.polygons(Mbar[faces]))
    areas = shapely.area(polys)
    valid = areas > 0
    index = np.flatnonzero(valid)
    tree = shapely.STRtree(polys[index])
    a, b = tree.query(polys[index])          # boxes that meet; the exact tests below decide (relate implies intersects)
    a, b = index[a], index[b]
    keep = a < b
    a, b = a[keep], b[keep]
    # neighbours touch along edges: only pairs whose interiors meet can share area (no overlay for the
    # rest); most are told apart by an edge line first, the others by the (slower) exact relate
    apart = _separated_by_an_edge_line(Mbar[faces[a]], Mbar[faces[b]])
    a, b = a[~apart], b[~apart]
    inner = shapely.relate_pattern(polys[a], polys[b], "T********")
    a, b = a[inner], b[inner]
    if len(a) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    shared = shapely.area(shapely.intersection(polys[a], polys[b], grid_size=None))
    bad = shared > relative * np.minimum(areas[a], areas[b])
    return np.column_stack([a[bad], b[bad]])


def _separated_by_an_edge_line(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(k,) bool: the line through an edge of polygon A[i] (or of B[i]) has the one wholly on one closed side, the other on the other.

    Then their interiors are disjoint (each lies in the convex hull of its corners, so in its
    half-plane; make_valid keeps that). A corner off the line by a rounding error can only make
    them share an area of that order, far below the overlap tolerance.
    """
    apart = np.zeros(len(A), dtype=bool)
    for X, Y in ((A, B), (B, A)):
        for e in range(X.shape[1]):
            p, d = X[:, e], X[:, (e + 1) % X.shape[1]] - X[:, e]
            sx = d[:, None, 0] * (X[..., 1] - p[:, None, 1]) - d[:, None, 1] * (X[..., 0] - p[:, None, 0])
            sy = d[:, None, 0] * (Y[..., 1] - p[:, None, 1]) - d[:, None, 1] * (Y[..., 0] - p[:, None, 0])
            line = (d != 0).any(axis=1)
            apart |= line & ((((sx >= 0).all(axis=1)) & (sy <= 0).all(axis=1)) |
                             ((sx <= 0).all(axis=1) & (sy >= 0).all(axis=1)))
    return apart


def box_heights(M: np.ndarray, topology: KirigamiTopology, base_faces: np.ndarray) -> np.ndarray:
    """(boxes,) height of the box-top centroid over the plane of its base face (signed)."""
    tops = topology.faces[topology.face_kind == TOP]
    fb = topology.face_base[topology.face_kind == TOP]
    rep = topology.base_vertex_class
    base = M[rep[base_faces[fb]]]
    n = quad_normals(base)
    return np.einsum("ij,ij->i", M[tops].mean(axis=1) - base.mean(axis=1), n)


def closest_points(points: np.ndarray, reference) -> tuple[np.ndarray, np.ndarray]:
    """Closest points on the reference triangle mesh and the unit normals of their triangles."""
    ref = as_proximity(reference)
    feet, _, triangle = ref.closest(points)
    return feet, ref.triangle_normals[triangle]


def surface_distances(points: np.ndarray, reference) -> np.ndarray:
    """Distance of points to the reference triangle mesh (a TriangleProximity or (vertices, triangles))."""
    return as_proximity(reference).closest(points)[1]


def mean_edge_length(M: np.ndarray, edges: np.ndarray) -> float:
    """Mean length of the edges of M that do not collapse: the length Pl-Err and closure are relative to."""
    L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
    return float(L[L > 0].mean())


def verify(M, Mbar, topology: KirigamiTopology, base_faces: np.ndarray, reference, tolerances: Tolerances):
    """Return (Metrics, failed tuple of names, per-face planarity)."""
    edges = topology.edges
    mean_edge = mean_edge_length(M, edges)
    planarity = face_planarity(M, topology.faces, mean_edge)
    B = M[topology.base_vertex_class]
    reference = as_proximity(reference)
    surface = surface_distances(B, reference) / reference.bbox_diagonal
    pairs = topology.closing_pairs
    closure = np.linalg.norm(M[pairs[:, 0]] - M[pairs[:, 1]], axis=1) / mean_edge if len(pairs) else np.zeros(1)
    zero = tolerances.zero_area * mean_edge**2
    flips = int(flipped_faces(Mbar, topology.faces, zero).sum())
    overlaps = len(overlapping_pairs(Mbar, topology.faces))
    heights = box_heights(M, topology, base_faces) / mean_edge
    metrics = Metrics(
        l_err=edge_length_error(M, Mbar, edges), planarity_max=float(planarity.max()),
        planarity_avg=float(planarity.mean()), surface_err_max=float(surface.max()),
        surface_err_avg=float(surface.mean()), closure_max=float(closure.max()), flipped_faces=flips,
        overlapping_pairs=overlaps, box_height_min=float(heights.min()) if len(heights) else 0.0,
        box_height_max=float(heights.max()) if len(heights) else 0.0)
    failed = []
    if not metrics.l_err <= tolerances.l_err:
        failed.append(f"L-Err {metrics.l_err:.2e} > {tolerances.l_err:.0e}")
    if not metrics.planarity_max <= tolerances.planarity_max:
        failed.append(f"Pl-Err {metrics.planarity_max:.2e} > {tolerances.planarity_max:.0e}")
    if not metrics.closure_max <= tolerances.closure:
        failed.append(f"closure {metrics.closure_max:.2e} > {tolerances.closure:.0e}")
    if not metrics.surface_err_max <= tolerances.surface_err_max:
        failed.append(f"Pr-Err {metrics.surface_err_max:.2e} > {tolerances.surface_err_max:.0e}")
    if flips:
        failed.append(f"{flips} flipped faces in the unfolding")
    if overlaps:
        failed.append(f"{overlaps} overlapping face pairs in the unfolding")
    if len(heights) and not metrics.box_height_min > tolerances.min_box_height:
        failed.append(f"box height {metrics.box_height_min:.2e} <= {tolerances.min_box_height:.0e} of the edge length")
    return metrics, tuple(failed), planarity
