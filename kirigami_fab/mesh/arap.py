"""Maps of a disk-like triangle surface to the plane: LSCM and ARAP (local/global, Liu et al. 2008).

Both are written with the per-face gradient operator in the face frames, so the ARAP global
step is the cotangent Laplacian, factored once.
"""
from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .trisurface import TriSurface


def frame_gradients(surface: TriSurface):
    """(G1, G2) (m, n) csr: the gradient components of a P1 function along e1 and e2 of each face."""
    from scipy.sparse import diags

    G = surface.gradient_operator
    fr = surface.face_frames
    G1 = sum(diags(fr[:, 0, c]) @ G[c::3] for c in range(3))
    G2 = sum(diags(fr[:, 1, c]) @ G[c::3] for c in range(3))
    return G1.tocsr(), G2.tocsr()


def face_jacobians(surface: TriSurface, uv: np.ndarray) -> np.ndarray:
    """(m, 2, 2) Jacobian of the map (face frame -> plane); rows are grad u and grad v."""
    G1, G2 = frame_gradients(surface)
    return np.stack([np.stack([G1 @ uv[:, 0], G2 @ uv[:, 0]], 1), np.stack([G1 @ uv[:, 1], G2 @ uv[:, 1]], 1)], 1)


def _require_disk(surface: TriSurface):
    if not surface.is_disk:
        raise DesignError(f"{surface.source}: a map to the plane needs a disk (one boundary loop, no handles); "
                          f"this surface has {surface.n_boundary_loops} boundary loops and Euler characteristic "
                          f"{surface.euler_characteristic} -- cut it first (kirigami_fab.mesh.cut)")


def lscm(surface: TriSurface) -> np.ndarray:
    """(n, 2) least-squares conformal map, two far-apart boundary vertices pinned."""
    from scipy.sparse import bmat, diags
    from scipy.sparse.linalg import splu

    _require_disk(surface)
    G1, G2 = frame_gradients(surface)
    sa = diags(np.sqrt(surface.face_areas))
    # conformal: grad v = rot90 grad u -> (G1 v + G2 u) = 0, (G2 v - G1 u) = 0
    A = bmat([[sa @ G2, sa @ G1], [-sa @ G1, sa @ G2]]).tocsr()
    b = np.flatnonzero(surface.boundary_vertices)
    p = surface.vertices[b]
    i = b[np.argmax(np.linalg.norm(p - p[0], axis=1))]
    j = b[np.argmax(np.linalg.norm(p - surface.vertices[i], axis=1))]
    n = surface.n_vertices
    d = np.linalg.norm(surface.vertices[j] - surface.vertices[i])
    fixed = np.array([i, j, n + i, n + j])
    values = np.array([0.0, d, 0.0, 0.0])
    free = np.setdiff1d(np.arange(2 * n), fixed)
    Af, Ax = A[:, free], A[:, fixed]
    M = (Af.T @ Af).tocsc()
    x = np.zeros(2 * n)
    x[fixed] = values
    x[free] = splu(M, permc_spec="MMD_AT_PLUS_A").solve(-(Af.T @ (Ax @ values)))
    return np.column_stack([x[:n], x[n:]])


def arap_parametrization(surface: TriSurface, iterations: int = 30, uv0: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) as-rigid-as-possible map to the plane, initialised by LSCM."""
    from scipy.sparse import diags
    from scipy.sparse.linalg import splu

    uv = lscm(surface) if uv0 is None else np.array(uv0, dtype=float)
    G1, G2 = frame_gradients(surface)
    A = diags(surface.face_areas)
    L = (G1.T @ A @ G1 + G2.T @ A @ G2).tocsr()
    n = surface.n_vertices
    pin = 0
    free = np.arange(1, n)
    solver = splu(L[free][:, free].tocsc(), permc_spec="MMD_AT_PLUS_A")
    for _ in range(iterations):
        J = np.stack([np.stack([G1 @ uv[:, 0], G2 @ uv[:, 0]], 1), np.stack([G1 @ uv[:, 1], G2 @ uv[:, 1]], 1)], 1)
        U, _, Vt = np.linalg.svd(J)
        flip = np.linalg.det(U @ Vt) < 0
        U[flip, :, 1] *= -1
        R = U @ Vt
        for c in range(2):
            rhs = G1.T @ (surface.face_areas * R[:, c, 0]) + G2.T @ (surface.face_areas * R[:, c, 1])
            uv[free, c] = solver.solve(rhs[free] - L[free][:, [pin]] @ uv[[pin], c])
    return uv


def distortion(surface: TriSurface, uv: np.ndarray) -> np.ndarray:
    """(m, 2) singular values sigma1 >= sigma2 of the map's Jacobian per face."""
    return np.linalg.svd(face_jacobians(surface, uv), compute_uv=False)
