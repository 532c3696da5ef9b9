"""Base-mesh correspondence, constraint (5) of the paper (4.1.3).

The diagonals of the auxiliary mesh C-bar are orthogonal, (wbar_i - wbar_k) . (cbar_j - cbar_l)
= 0, r scaled by 1 / s^2.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def orthogonality_block(unknowns: Unknowns, edges: np.ndarray, edge_faces: np.ndarray, scale: float) -> NonlinearBlock:
    inner = (edge_faces >= 0).all(axis=1)
    e = edges[inner]
    j, l = edge_faces[inner, 0], edge_faces[inner, 1]
    n = len(e)
    cols = np.concatenate([unknowns.columns("Bbar", e[:, 0]), unknowns.columns("Bbar", e[:, 1]),
                           unknowns.columns("Cbar", j), unknowns.columns("Cbar", l)], axis=1).ravel()
    rows = np.repeat(np.arange(n), 8)
    k = 1.0 / scale**2

    def evaluate(x: np.ndarray) -> Jacobian:
        Bbar = unknowns.view(x, "Bbar")
        Cbar = unknowns.view(x, "Cbar")
        dw = Bbar[e[:, 0]] - Bbar[e[:, 1]]
        dc = Cbar[j] - Cbar[l]
        r = k * np.einsum("ij,ij->i", dw, dc)
        vals = k * np.concatenate([dc, -dc, dw, -dw], axis=1)
        return Jacobian(r, rows, cols, vals.ravel())

    return NonlinearBlock("orthogonality", n, evaluate)
