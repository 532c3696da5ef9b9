"""A parametrisation (u, v) of a disk whose iso-lines follow a combed cross field.

For u we minimise  sum_f A_f [ |grad u - X_f|^2 + beta (grad u . Y_f)^2 ]  and for v the same
with X and Y swapped: the strong term makes the level lines of u run along Y (so the u-lines
follow X), the weak one fixes the scale near one unit per unit length while letting it vary
where the unit field is not integrable (e.g. the parallels of a surface of revolution). Each
coordinate is one sparse SPD solve; the result is linear in the target scale, so the grid
spacing is chosen afterwards by scaling (u, v).
"""
from __future__ import annotations

import numpy as np

from ..linalg import spd_factor
from ..mesh.trisurface import TriSurface
from scipy.sparse import diags


def aligned_energy(surface: TriSurface, X: np.ndarray, Y: np.ndarray, beta: float = 20.0):
    """(Mu, Mv, bu, bv): the energy of u is u.Mu.u - 2 bu.u + const, that of v likewise."""
    G = surface.gradient_operator
    A = surface.face_areas / surface.face_areas.mean()
    GX = sum(diags(X[:, c]) @ G[c::3] for c in range(3)).tocsr()
    GY = sum(diags(Y[:, c]) @ G[c::3] for c in range(3)).tocsr()
    Wa = diags(A)
    # |grad u - X|^2 = (grad u . X - 1)^2 + (grad u . Y)^2 on a face
    Mu = GX.T @ Wa @ GX + (1.0 + beta) * (GY.T @ Wa @ GY)
    Mv = GY.T @ Wa @ GY + (1.0 + beta) * (GX.T @ Wa @ GX)
    return Mu, Mv, GX.T @ A, GY.T @ A


def aligned_parametrization(surface: TriSurface, X: np.ndarray, Y: np.ndarray, *, beta: float = 20.0) -> np.ndarray:
    """(n, 2) (u, v) in length units with grad u ~ X and grad v ~ Y (X, Y (m, 3) unit, combed)."""
    Mu, Mv, bu, bv = aligned_energy(surface, X, Y, beta)
    n = surface.n_vertices
    eps = 1e-9 * Mu.diagonal().mean()
    reg = diags(np.full(n, eps))
    u = spd_factor((Mu + reg).tocsc())(bu)
    v = spd_factor((Mv + reg).tocsc())(bv)
    uv = np.column_stack([u, v])
    return uv - uv.mean(axis=0)


def alignment_error(surface: TriSurface, uv: np.ndarray, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """(m,) angle in degrees between grad u and X per face (0 = perfectly aligned)."""
    G = surface.gradient_operator
    gu = (G @ uv[:, 0]).reshape(-1, 3)
    c = np.abs((gu * X).sum(1)) / np.maximum(np.linalg.norm(gu, axis=1), 1e-300)
    return np.degrees(np.arccos(np.clip(c, 0, 1)))
