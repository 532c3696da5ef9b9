"""Maps of triangles to the plane: LSCM (Levy et al. 2002) and ARAP (local/global, Liu et al. 2008).

One implementation over (V (n, 3), T (t, 3)) arrays, for every caller: the base-mesh pipeline's
maps of a disk TriSurface (basemesh.cut, basemesh.fields: :func:`surface_arap`) and the solver's
initial B-bar (paper 4.1.3), which flattens a soup of both diagonal splits of every quad
(:func:`expanding_flattening`). Everything is written with the per-face gradient operator in the
face frames (e1 along edge 0 -> 1, e2 = n x e1), so the ARAP global step is the cotangent
Laplacian, factored once, and the local step is the polar decomposition of each face's Jacobian.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import bmat, coo_matrix, csr_matrix, diags

from ..errors import DesignError
from ..linalg import spd_factor
from .polygon_arrays import unique_edges
from .trisurface import TriSurface

#: local/global iterations of :func:`arap` unless a caller asks for more
ARAP_ITERATIONS = 20


def frame_gradients(V: np.ndarray, T: np.ndarray):
    """(G1, G2, areas): per-triangle gradient operators and areas of (V (n, 3), T (t, 3)).

    G1, G2 are the (t, n) csr gradient components of a P1 function along e1 and e2 of each
    triangle; areas (t,) the triangle areas.
    """
    p = V[T]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    n = cross / np.where(twice_area > 0, twice_area, 1.0)[:, None]
    e1 = p[:, 1] - p[:, 0]
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    # gradient of the hat function of corner k: n x (opposite edge) / 2A
    g = np.cross(n[:, None], np.roll(p, -2, axis=1) - np.roll(p, -1, axis=1)) / np.maximum(twice_area, 1e-300)[:, None, None]
    rows = np.repeat(np.arange(len(T)), 3)
    shape = (len(T), len(V))
    G1 = csr_matrix((np.einsum("tkd,td->tk", g, e1).ravel(), (rows, T.ravel())), shape=shape)
    G2 = csr_matrix((np.einsum("tkd,td->tk", g, e2).ravel(), (rows, T.ravel())), shape=shape)
    return G1, G2, 0.5 * twice_area


def _jacobians(G1, G2, uv: np.ndarray) -> np.ndarray:
    return np.stack([np.stack([G1 @ uv[:, 0], G2 @ uv[:, 0]], 1), np.stack([G1 @ uv[:, 1], G2 @ uv[:, 1]], 1)], 1)


def nearest_rotations(J: np.ndarray) -> np.ndarray:
    """(t, 2, 2) the rotation nearest each 2x2 ``J`` (the rotation of its polar decomposition, det +1).

    In closed form: R(theta) maximises tr(R^T J) = cos(theta) (a + d) + sin(theta) (c - b), the
    same R as U V^T of the SVD with the sign flip, at a tenth of the batched SVD's cost.
    Where a + d = c - b = 0 every rotation is as near; the identity is taken.
    """
    cos, sin = J[:, 0, 0] + J[:, 1, 1], J[:, 1, 0] - J[:, 0, 1]
    length = np.hypot(cos, sin)
    degenerate = length == 0
    cos = np.where(degenerate, 1.0, cos / np.where(degenerate, 1.0, length))
    sin = np.where(degenerate, 0.0, sin / np.where(degenerate, 1.0, length))
    return np.stack([np.stack([cos, -sin], axis=1), np.stack([sin, cos], axis=1)], axis=1)


def face_jacobians(V: np.ndarray, T: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(t, 2, 2) Jacobian of the map uv (n, 2) per triangle (face frame -> plane); rows are grad u and grad v."""
    return _jacobians(*frame_gradients(V, T)[:2], uv)


def singular_values(V: np.ndarray, T: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(t, 2) singular values sigma1 >= sigma2 of the map's Jacobian per triangle (stretch factors)."""
    return np.linalg.svd(face_jacobians(V, T, uv), compute_uv=False)


def axis_pins(V: np.ndarray) -> tuple[int, int]:
    """The two vertices farthest apart along the principal axis of V (pins of an LSCM)."""
    centred = V - V.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    proj = centred @ axis
    return int(np.argmin(proj)), int(np.argmax(proj))


def disk_pins(surface: TriSurface) -> tuple[int, int]:
    """Two far-apart boundary vertices of a disk ``surface`` (pins of an LSCM); DesignError if it is no disk."""
    if not surface.is_disk:
        raise DesignError(f"{surface.source}: a map to the plane needs a disk (one boundary loop, no handles); "
                          f"this surface has {surface.n_boundary_loops} boundary loops and Euler characteristic "
                          f"{surface.euler_characteristic} -- cut it first (kirigami_fab.basemesh.cut)")
    b = np.flatnonzero(surface.boundary_vertices)
    p = surface.vertices[b]
    i = b[np.argmax(np.linalg.norm(p - p[0], axis=1))]
    j = b[np.argmax(np.linalg.norm(p - surface.vertices[i], axis=1))]
    return i, j


def lscm(V: np.ndarray, T: np.ndarray, pins: tuple[int, int] | None = None) -> np.ndarray:
    """(n, 2) least-squares conformal map of (V, T) with two pinned vertices.

    Vertex pins[0] goes to (0, 0) and pins[1] to (|V[pins[1]] - V[pins[0]]|, 0); by default the
    pins are :func:`axis_pins` (a triangle soup has no boundary loop to pick them from).
    """
    G1, G2, areas = frame_gradients(V, T)
    sa = diags(np.sqrt(areas))
    # conformal: grad v = rot90 grad u -> (G1 v + G2 u) = 0, (G2 v - G1 u) = 0
    A = bmat([[sa @ G2, sa @ G1], [-sa @ G1, sa @ G2]]).tocsr()
    i, j = (int(k) for k in (axis_pins(V) if pins is None else pins))
    n = len(V)
    d = float(np.linalg.norm(V[j] - V[i]))
    fixed = np.array([i, j, n + i, n + j])
    values = np.array([0.0, d, 0.0, 0.0])
    free = np.setdiff1d(np.arange(2 * n), fixed)
    Af, Ax = A[:, free], A[:, fixed]
    x = np.zeros(2 * n)
    x[fixed] = values
    # SPD normal equations: Cholesky (SuperLU with pivoting took 220 s at 18k vertices, CHOLMOD < 1 s)
    x[free] = spd_factor((Af.T @ Af).tocsc())(-(Af.T @ (Ax @ values)))
    return np.column_stack([x[:n], x[n:]])


def _areas(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    p = P[T]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    if P.shape[1] == 2:
        return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    return 0.5 * np.linalg.norm(np.cross(a, b), axis=1)


def scaled_to_area(V: np.ndarray, T: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """The map uv (n, 2) scaled so that its triangles have the total area of (V, T)."""
    return uv * np.sqrt(_areas(V, T).sum() / _areas(uv, T).sum())


def arap(V: np.ndarray, T: np.ndarray, initial: np.ndarray | None = None,
         iterations: int = ARAP_ITERATIONS) -> np.ndarray:
    """(n, 2) as-rigid-as-possible map of (V, T) to the plane: local/global iterations.

    Started from ``initial`` (n, 2) as given, or by default from :func:`lscm` scaled to the area
    of (V, T) (the LSCM's scale is set only by its two pins). Vertex 0 stays where the start has it.
    """
    uv = scaled_to_area(V, T, lscm(V, T)) if initial is None else np.array(initial, dtype=float)
    G1, G2, areas = frame_gradients(V, T)
    A = diags(areas)
    L = (G1.T @ A @ G1 + G2.T @ A @ G2).tocsr()
    pin, free = 0, np.arange(1, len(V))
    L_free = L[free]
    solve = spd_factor(L_free[:, free].tocsc())
    pinned = L_free[:, [pin]]                  # the pinned vertex's column, sliced once (not per iteration)
    for _ in range(iterations):
        R = nearest_rotations(_jacobians(G1, G2, uv))
        for c in range(2):
            rhs = G1.T @ (areas * R[:, c, 0]) + G2.T @ (areas * R[:, c, 1])
            uv[free, c] = solve(rhs[free] - pinned @ uv[[pin], c])
    return uv


def surface_arap(surface: TriSurface, iterations: int = ARAP_ITERATIONS) -> np.ndarray:
    """(n, 2) :func:`arap` map of a disk ``surface``, started from its LSCM pinned at :func:`disk_pins`."""
    V, T = surface.vertices, surface.faces
    return arap(V, T, lscm(V, T, disk_pins(surface)), iterations)


# ---- the solver's initial B-bar (paper 4.1.3) -----------------------------------------------------
def boundary_loop(T: np.ndarray) -> np.ndarray | None:
    """The vertices of the one boundary loop of a disk-like triangulation T, in order.

    None when T is not a disk (no boundary, several loops, or Euler characteristic != 1).
    """
    E = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    _, inverse, counts = unique_edges(E)
    boundary = E[counts[inverse] == 1]
    n_vertices = len(np.unique(T))
    if len(boundary) == 0 or n_vertices - len(counts) + len(T) != 1:
        return None
    following = dict(zip(boundary[:, 0].tolist(), boundary[:, 1].tolist(), strict=True))
    if len(following) != len(boundary):
        return None                            # a vertex on the boundary twice (pinched)
    loop = [int(boundary[0, 0])]
    while (nxt := following[loop[-1]]) != loop[0]:
        loop.append(nxt)
        if len(loop) > len(boundary):
            return None
    return np.array(loop) if len(loop) == len(boundary) else None


def tutte(V: np.ndarray, T: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """(n, 2) Tutte embedding of the disk (V, T).

    The boundary ``loop`` on a circle by arc length (same perimeter), every inner vertex the mean
    of its neighbours. Injective (Tutte 1963), so an ARAP started from it cannot inherit the
    near-critical points of a two-pin LSCM.
    """
    n = len(V)
    seg = np.linalg.norm(V[np.roll(loop, -1)] - V[loop], axis=1)
    t = 2 * np.pi * np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum()
    uv = np.zeros((n, 2))
    uv[loop] = seg.sum() / (2 * np.pi) * np.column_stack([np.cos(t), np.sin(t)])
    E = unique_edges(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]))[0]
    W = coo_matrix((np.ones(2 * len(E)), (E.ravel(), E[:, ::-1].ravel())), shape=(n, n)).tocsr()
    L = (diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()
    inner = np.setdiff1d(np.arange(n), loop)
    if len(inner):
        solve = spd_factor(L[inner][:, inner].tocsc())
        rhs = -(L[inner][:, loop] @ uv[loop])
        uv[inner] = np.column_stack([solve(rhs[:, k]) for k in range(2)])
    return uv


def scale_range(V: np.ndarray, T: np.ndarray, uv: np.ndarray) -> float:
    """Ratio max stretch / min stretch over the triangles.

    The expansion range boxes must absorb when the map is scaled to expand everywhere.
    """
    s = singular_values(V, T, uv)
    return float(s[:, 0].max() / max(s[:, 1].min(), 1e-300))


#: the Tutte start is tried when the LSCM-started ARAP squeezes a triangle below this stretch ...
SQUEEZE_LIMIT = 0.5
#: ... or spreads the stretches wider than this (as much as CB's and C's boxes absorb: beyond it,
#: every bit of the range matters; docs/decisions.md, Tutte start)
RANGE_LIMIT = 1.6


def expanding_flattening(V: np.ndarray, T: np.ndarray, disk: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) ARAP map for the base correspondence.

    Started from LSCM and, when ``disk`` (a proper triangulation of the same vertices) is a disk,
    also from its Tutte embedding; the one with the smaller :func:`scale_range` is kept. A two-pin
    LSCM may have a near-critical point inside that squeezes cells and that ARAP keeps, and no
    expansion of the cells can undo that (docs/decisions.md, Tutte start).
    """
    best = arap(V, T)
    if singular_values(V, T, best)[:, 1].min() >= SQUEEZE_LIMIT and scale_range(V, T, best) <= RANGE_LIMIT:
        return best                       # no cell squeezed, a range boxes absorb: the second start is not needed
    loop = boundary_loop(disk) if disk is not None else None
    if loop is not None:
        other = arap(V, T, initial=scaled_to_area(V, T, tutte(V, disk, loop)))
        if scale_range(V, T, other) < scale_range(V, T, best):
            best = other
    return best
