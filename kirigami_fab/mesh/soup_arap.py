"""As-rigid-as-possible flattening of a triangle soup (Liu et al. 2008).

Started from a least-squares conformal map (Levy et al. 2002): the initial guess of B-bar
(paper 4.1.3).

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


def boundary_loop(T: np.ndarray) -> np.ndarray | None:
    """The vertices of the one boundary loop of a disk-like triangulation T, in order.

    None when T is not a disk (no boundary, several loops, or Euler characteristic != 1).
    """
    E = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    _, inverse, counts = np.unique(np.sort(E, axis=1), axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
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
    from scipy.sparse import coo_matrix, diags

    n = len(V)
    seg = np.linalg.norm(V[np.roll(loop, -1)] - V[loop], axis=1)
    t = 2 * np.pi * np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum()
    uv = np.zeros((n, 2))
    uv[loop] = seg.sum() / (2 * np.pi) * np.column_stack([np.cos(t), np.sin(t)])
    E = np.unique(np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1), axis=0)
    W = coo_matrix((np.ones(2 * len(E)), (E.ravel(), E[:, ::-1].ravel())), shape=(n, n)).tocsr()
    L = (diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()
    inner = np.setdiff1d(np.arange(n), loop)
    if len(inner):
        from ._linalg import spd_factor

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


#: least stretch of a triangle under the LSCM-started ARAP above which the Tutte start is not tried
SQUEEZE_LIMIT = 0.5


def expanding_flattening(V: np.ndarray, T: np.ndarray, disk: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) ARAP map for the base correspondence.

    Started from LSCM and, when ``disk`` (a proper triangulation of the same vertices) is a disk,
    also from its Tutte embedding; the one with the smaller :func:`scale_range` is kept. A two-pin
    LSCM may have a near-critical point inside (on Enneper's net over [-1, 1]^2 it squeezes cells
    to 1/60 near the centre) that ARAP keeps (1/18, measured), and no expansion of the cells can
    undo that.
    """
    best = arap(V, T)
    if singular_values(V, T, best)[:, 1].min() >= SQUEEZE_LIMIT:
        return best                       # no cell squeezed: the second start is not needed
    loop = boundary_loop(disk) if disk is not None else None
    if loop is not None:
        other = arap(V, T, initial=tutte(V, disk, loop))
        if scale_range(V, T, other) < scale_range(V, T, best):
            best = other
    return best
