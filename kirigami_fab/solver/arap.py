"""As-rigid-as-possible flattening of a triangulated surface (Liu et al. 2008), started from a
least-squares conformal map (Levy et al. 2002). Initial guess of B-bar (paper 4.1.3)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def _local_frames(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(t, 3, 2) isometric planar coordinates of each triangle."""
    p = V[T]
    e1 = p[:, 1] - p[:, 0]
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    rel = p - p[:, :1]
    return np.stack([np.einsum("tkd,td->tk", rel, e1), np.einsum("tkd,td->tk", rel, e2)], axis=2)


def lscm(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(n, 2) least-squares conformal map with two far-apart vertices pinned."""
    n = len(V)
    q = _local_frames(V, T)
    area = 0.5 * np.abs(q[:, 1, 0] * q[:, 2, 1] - q[:, 2, 0] * q[:, 1, 1])
    scale = 1.0 / np.sqrt(2 * np.maximum(area, 1e-300))
    # W_j = (x_{j+2} - x_{j+1}) + i (y_{j+2} - y_{j+1})
    a = (np.roll(q[:, :, 0], -2, axis=1) - np.roll(q[:, :, 0], -1, axis=1)) * scale[:, None]
    b = (np.roll(q[:, :, 1], -2, axis=1) - np.roll(q[:, :, 1], -1, axis=1)) * scale[:, None]
    t = len(T)
    rows = np.concatenate([np.repeat(np.arange(t), 3)] * 2 + [np.repeat(np.arange(t, 2 * t), 3)] * 2)
    cols = np.concatenate([T.ravel(), T.ravel() + n, T.ravel(), T.ravel() + n])
    vals = np.concatenate([a.ravel(), -b.ravel(), b.ravel(), a.ravel()])
    A = sp.csr_matrix((vals, (rows, cols)), shape=(2 * t, 2 * n))
    # pin the two vertices farthest apart along the principal axis of the surface
    centred = V - V.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    proj = centred @ axis
    i0, i1 = int(np.argmin(proj)), int(np.argmax(proj))
    d = float(np.linalg.norm(V[i1] - V[i0]))
    fixed = np.array([i0, i1, i0 + n, i1 + n])
    values = np.array([0.0, d, 0.0, 0.0])
    free = np.setdiff1d(np.arange(2 * n), fixed)
    rhs = -A[:, fixed] @ values
    Af = A[:, free].tocsc()
    sol = spla.spsolve((Af.T @ Af).tocsc(), Af.T @ rhs)
    x = np.zeros(2 * n)
    x[fixed] = values
    x[free] = sol
    return np.column_stack([x[:n], x[n:]])


def _cot_weights(q: np.ndarray) -> np.ndarray:
    """(t, 3) cotangent of the angle opposite edge (j+1, j+2), clamped positive."""
    e_a = np.roll(q, -1, axis=1) - q     # from vertex j to j+1
    e_b = np.roll(q, -2, axis=1) - q     # from vertex j to j+2
    cross = e_a[..., 0] * e_b[..., 1] - e_a[..., 1] * e_b[..., 0]
    dot = np.einsum("tkd,tkd->tk", e_a, e_b)
    return np.maximum(dot / np.maximum(np.abs(cross), 1e-300), 1e-3)


def arap(V: np.ndarray, T: np.ndarray, iterations: int = 20, initial: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) ARAP parametrisation (local/global iterations from LSCM)."""
    n = len(V)
    q = _local_frames(V, T)
    u = lscm(V, T) if initial is None else np.array(initial, float)
    # the LSCM scale is arbitrary: match total area first
    area3 = 0.5 * np.abs(q[:, 1, 0] * q[:, 2, 1] - q[:, 2, 0] * q[:, 1, 1]).sum()
    pu = u[T]
    area2 = 0.5 * np.abs((pu[:, 1, 0] - pu[:, 0, 0]) * (pu[:, 2, 1] - pu[:, 0, 1])
                         - (pu[:, 2, 0] - pu[:, 0, 0]) * (pu[:, 1, 1] - pu[:, 0, 1])).sum()
    u = u * np.sqrt(area3 / area2)
    cot = _cot_weights(q)                               # weight of edge (j+1, j+2)
    i_idx = np.roll(T, -1, axis=1)
    j_idx = np.roll(T, -2, axis=1)
    w = cot.ravel()
    L = sp.csr_matrix((np.concatenate([w, w, -w, -w]),
                       (np.concatenate([i_idx.ravel(), j_idx.ravel(), i_idx.ravel(), j_idx.ravel()]),
                        np.concatenate([i_idx.ravel(), j_idx.ravel(), j_idx.ravel(), i_idx.ravel()]))),
                      shape=(n, n)).tocsc()
    free = np.arange(1, n)
    solve = spla.factorized(L[free][:, free].tocsc())
    dq = np.roll(q, -1, axis=1) - np.roll(q, -2, axis=1)   # x_{j+1} - x_{j+2}, (t, 3, 2)
    for _ in range(iterations):
        du = u[i_idx] - u[j_idx]
        S = np.einsum("tk,tka,tkb->tab", cot, du, dq)
        U, _, Wt = np.linalg.svd(S)
        R = U @ Wt
        flip = np.linalg.det(R) < 0
        U[flip, :, 1] *= -1
        R = U @ Wt
        rot = np.einsum("tab,tkb->tka", R, dq) * cot[..., None]     # (t, 3, 2)
        rhs = np.zeros((n, 2))
        np.add.at(rhs, i_idx.ravel(), rot.reshape(-1, 2))
        np.add.at(rhs, j_idx.ravel(), -rot.reshape(-1, 2))
        rhs_free = rhs[free] - L[free][:, [0]] @ u[[0]]
        u[free] = np.column_stack([solve(rhs_free[:, 0]), solve(rhs_free[:, 1])])
    return u


def singular_values(V: np.ndarray, T: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(t, 2) singular values (max, min) of the map's Jacobian per triangle (stretch factors)."""
    q = _local_frames(V, T)
    X = np.stack([q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]], axis=2)      # (t, 2, 2) columns
    pu = u[T]
    Y = np.stack([pu[:, 1] - pu[:, 0], pu[:, 2] - pu[:, 0]], axis=2)
    Jm = Y @ np.linalg.inv(X)
    return np.linalg.svd(Jm, compute_uv=False)
