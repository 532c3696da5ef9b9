"""Maps of triangles to the plane: LSCM (Levy et al. 2002) and ARAP (local/global, Liu et al. 2008).

One implementation for TriSurfaces (base meshes from scans: mesh.cut, mesh.fields) and for plain
(V, T) arrays (the solver's initial B-bar, paper 4.1.3, flattens a soup of both diagonal splits of
every quad). Both are written with the per-face gradient operator in the face frames (e1 along
edge 0 -> 1, e2 = n x e1), so the ARAP global step is the cotangent Laplacian, factored once, and
the local step is the polar decomposition of each face's Jacobian.
"""
from __future__ import annotations

import numpy as np

from ..errors import DesignError
from ._linalg import spd_factor
from .trisurface import TriSurface


def array_frame_gradients(V: np.ndarray, T: np.ndarray):
    """(G1, G2, areas): per-triangle gradient operators and areas of (V (n, 3), T (t, 3)).

    G1, G2 are the (t, n) csr gradient components of a P1 function along e1 and e2 of each
    triangle; areas (t,) the triangle areas.
    """
    from scipy.sparse import csr_matrix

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


def lscm_arrays(V: np.ndarray, T: np.ndarray, pins: tuple[int, int]) -> np.ndarray:
    """(n, 2) least-squares conformal map of (V, T) with two pinned vertices.

    Vertex pins[0] goes to (0, 0) and pins[1] to (|V[pins[1]] - V[pins[0]]|, 0).
    """
    from scipy.sparse import bmat, diags

    G1, G2, areas = array_frame_gradients(V, T)
    sa = diags(np.sqrt(areas))
    # conformal: grad v = rot90 grad u -> (G1 v + G2 u) = 0, (G2 v - G1 u) = 0
    A = bmat([[sa @ G2, sa @ G1], [-sa @ G1, sa @ G2]]).tocsr()
    i, j = (int(k) for k in pins)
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


def arap_arrays(V: np.ndarray, T: np.ndarray, uv0: np.ndarray, iterations: int) -> np.ndarray:
    """(n, 2) ARAP map of (V, T) from the start ``uv0`` (n, 2); vertex 0 stays where uv0 has it."""
    from scipy.sparse import diags

    uv = np.array(uv0, dtype=float)
    G1, G2, areas = array_frame_gradients(V, T)
    A = diags(areas)
    L = (G1.T @ A @ G1 + G2.T @ A @ G2).tocsr()
    pin, free = 0, np.arange(1, len(V))
    solve = spd_factor(L[free][:, free].tocsc())
    for _ in range(iterations):
        U, _, Vt = np.linalg.svd(_jacobians(G1, G2, uv))
        flip = np.linalg.det(U @ Vt) < 0
        U[flip, :, 1] *= -1
        R = U @ Vt
        for c in range(2):
            rhs = G1.T @ (areas * R[:, c, 0]) + G2.T @ (areas * R[:, c, 1])
            uv[free, c] = solve(rhs[free] - L[free][:, [pin]] @ uv[[pin], c])
    return uv


def array_singular_values(V: np.ndarray, T: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(t, 2) singular values sigma1 >= sigma2 of the map's Jacobian per triangle (stretch factors)."""
    G1, G2, _ = array_frame_gradients(V, T)
    return np.linalg.svd(_jacobians(G1, G2, uv), compute_uv=False)


# ---- TriSurface ----------------------------------------------------------------------------------
def frame_gradients(surface: TriSurface):
    """(G1, G2) (m, n) csr: the gradient components of a P1 function along e1 and e2 of each face."""
    return array_frame_gradients(surface.vertices, surface.faces)[:2]


def face_jacobians(surface: TriSurface, uv: np.ndarray) -> np.ndarray:
    """(m, 2, 2) Jacobian of the map (face frame -> plane); rows are grad u and grad v."""
    return _jacobians(*frame_gradients(surface), uv)


def _require_disk(surface: TriSurface):
    if not surface.is_disk:
        raise DesignError(f"{surface.source}: a map to the plane needs a disk (one boundary loop, no handles); "
                          f"this surface has {surface.n_boundary_loops} boundary loops and Euler characteristic "
                          f"{surface.euler_characteristic} -- cut it first (kirigami_fab.basemesh.cut)")


def lscm(surface: TriSurface) -> np.ndarray:
    """(n, 2) least-squares conformal map, two far-apart boundary vertices pinned."""
    _require_disk(surface)
    b = np.flatnonzero(surface.boundary_vertices)
    p = surface.vertices[b]
    i = b[np.argmax(np.linalg.norm(p - p[0], axis=1))]
    j = b[np.argmax(np.linalg.norm(p - surface.vertices[i], axis=1))]
    return lscm_arrays(surface.vertices, surface.faces, (i, j))


def arap_parametrization(surface: TriSurface, iterations: int = 30, uv0: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) as-rigid-as-possible map to the plane, initialised by LSCM."""
    uv = lscm(surface) if uv0 is None else uv0
    return arap_arrays(surface.vertices, surface.faces, uv, iterations)


def distortion(surface: TriSurface, uv: np.ndarray) -> np.ndarray:
    """(m, 2) singular values sigma1 >= sigma2 of the map's Jacobian per face."""
    return np.linalg.svd(face_jacobians(surface, uv), compute_uv=False)
