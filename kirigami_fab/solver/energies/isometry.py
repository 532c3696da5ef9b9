"""E_iso (paper 4.2.2): for every face and every pair of its vertices (4 edges, 2 diagonals).

The residual is r = (|v - w|^2 - |vbar - wbar|^2) / s^2, which also forces the faces of M to be planar.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns

FACE_PAIRS = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]])


def isometry_pairs(faces: np.ndarray) -> np.ndarray:
    """(p, 2) vertex pairs of all faces (edges and diagonals), collapsed pairs dropped."""
    pairs = faces[:, FACE_PAIRS].reshape(-1, 2)
    return pairs[pairs[:, 0] != pairs[:, 1]]


def isometry_block(unknowns: Unknowns, faces: np.ndarray, vertex_class: np.ndarray, scale: float,
                   weight: float = 1.0) -> NonlinearBlock:
    """Unknowns: ``M`` (classes, 3) indexed by ``vertex_class``, ``Mbar`` (V, 2)."""
    pairs = isometry_pairs(faces)
    i, j = pairs[:, 0], pairs[:, 1]
    ci, cj = vertex_class[i], vertex_class[j]
    n = len(pairs)
    cols = np.concatenate([unknowns.columns("M", ci), unknowns.columns("M", cj),
                           unknowns.columns("Mbar", i), unknowns.columns("Mbar", j)], axis=1)   # (n, 10)
    rows = np.repeat(np.arange(n), 10)
    k = weight / scale**2

    def evaluate(x: np.ndarray) -> Jacobian:
        M = unknowns.view(x, "M")
        Mbar = unknowns.view(x, "Mbar")
        d3 = M[ci] - M[cj]
        d2 = Mbar[i] - Mbar[j]
        r = k * (np.einsum("ij,ij->i", d3, d3) - np.einsum("ij,ij->i", d2, d2))
        vals = np.concatenate([2 * k * d3, -2 * k * d3, -2 * k * d2, 2 * k * d2], axis=1)
        return Jacobian(r, rows, cols.ravel(), vals.ravel())

    return NonlinearBlock("isometry", n, evaluate)


def unfolding_fit_block(unknowns: Unknowns, faces: np.ndarray, M: np.ndarray, scale: float) -> NonlinearBlock:
    """E_iso with M held fixed: only ``Mbar`` (V, 2) is unknown (fits a sheet to given faces)."""
    pairs = isometry_pairs(faces)
    i, j = pairs[:, 0], pairs[:, 1]
    target = np.einsum("ij,ij->i", M[i] - M[j], M[i] - M[j])
    n = len(pairs)
    cols = np.concatenate([unknowns.columns("Mbar", i), unknowns.columns("Mbar", j)], axis=1)   # (n, 4)
    rows = np.repeat(np.arange(n), 4)
    k = 1.0 / scale**2

    def evaluate(x: np.ndarray) -> Jacobian:
        Mbar = unknowns.view(x, "Mbar")
        d2 = Mbar[i] - Mbar[j]
        r = k * (target - np.einsum("ij,ij->i", d2, d2))
        vals = np.concatenate([-2 * k * d2, 2 * k * d2], axis=1)
        return Jacobian(r, rows, cols.ravel(), vals.ravel())

    return NonlinearBlock("unfolding_fit", n, evaluate)
