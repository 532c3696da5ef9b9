"""Face planarity of M, r = ((v2 - v0) x (v3 - v1)) . (v1 - v0) / s^3.

r is a volume: twice the face area times the distance of the diagonals.

E_iso alone implies planarity, but only to second order: moving a vertex of a planar face out of
its plane by d changes the lengths by O(d^2), so the Gauss-Newton steps see no planarity error and
converge slowly where faces must bend back into a plane (flat faces of CB). This term is first
order in d and vanishes on every isometric solution, so it changes the solution set by nothing.
"""
from __future__ import annotations

import numpy as np

from ...vectors import diagonal_cross
from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def planarity_block(unknowns: Unknowns, faces: np.ndarray, vertex_class: np.ndarray, scale: float,
                    weight: float = 1.0, M_initial: np.ndarray | None = None) -> NonlinearBlock:
    """``M_initial`` (classes, 3).

    When given, each face's row is divided by its initial |d1 x d2| / s^2 (clipped to [0.01,
    1]), so that the residual measures the distance of the diagonals for small faces too
    (small box tops otherwise stay the least planar).
    """
    c = vertex_class[faces]                                         # (F, 4) classes of M
    srt = np.sort(c, axis=1)
    keep = (srt[:, 1:] != srt[:, :-1]).all(axis=1)       # collapsed faces (pyramid tops) have no plane
    c = c[keep]
    n = len(c)
    cols = np.concatenate([unknowns.columns("M", c[:, k]) for k in range(4)], axis=1).ravel()   # (n, 12)
    rows = np.repeat(np.arange(n), 12)
    k = np.sqrt(weight) / scale**3
    if M_initial is not None:
        size = np.linalg.norm(diagonal_cross(M_initial[c]), axis=1) / scale**2
        k = k / np.clip(size, 0.01, 1.0)

    def evaluate(x: np.ndarray) -> Jacobian:
        M = unknowns.view(x, "M")
        v0, v1, v2, v3 = (M[c[:, i]] for i in range(4))
        a, b, d = v2 - v0, v3 - v1, v1 - v0
        axb, bxd, dxa = np.cross(a, b), np.cross(b, d), np.cross(d, a)
        r = k * np.einsum("ij,ij->i", axb, d)
        vals = np.concatenate([-bxd - axb, -dxa + axb, bxd, dxa], axis=1) * np.reshape(k, (-1, 1))
        return Jacobian(r, rows, cols, vals.ravel())

    return NonlinearBlock("planarity", n, evaluate)
