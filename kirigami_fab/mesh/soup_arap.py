"""As-rigid-as-possible flattening of a triangle soup (Liu et al. 2008), started from a
least-squares conformal map (Levy et al. 2002): the initial guess of B-bar (paper 4.1.3).

The maps themselves are those of :mod:`kirigami_fab.mesh.arap`; here only what the soup needs: the
two pinned vertices lie far apart along the principal axis (a soup has no boundary loop to pick
them from), and the LSCM scale is matched to the surface area before ARAP.
"""
from __future__ import annotations

import numpy as np

from .arap import arap_arrays, array_singular_values, lscm_arrays


def lscm(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(n, 2) least-squares conformal map with two far-apart vertices pinned."""
    centred = V - V.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    proj = centred @ axis
    return lscm_arrays(V, T, (int(np.argmin(proj)), int(np.argmax(proj))))


def _areas(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    p = P[T]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    if P.shape[1] == 2:
        return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    return 0.5 * np.linalg.norm(np.cross(a, b), axis=1)


def arap(V: np.ndarray, T: np.ndarray, iterations: int = 20, initial: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) ARAP parametrisation (local/global iterations from LSCM)."""
    u = lscm(V, T) if initial is None else np.array(initial, float)
    # the LSCM scale is arbitrary: match total area first
    u = u * np.sqrt(_areas(V, T).sum() / _areas(u, T).sum())
    return arap_arrays(V, T, u, iterations)


def singular_values(V: np.ndarray, T: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(t, 2) singular values (max, min) of the map's Jacobian per triangle (stretch factors)."""
    return array_singular_values(V, T, u)
