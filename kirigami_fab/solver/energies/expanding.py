"""Base-mesh correspondence: B -> B-bar must be expanding (paper 4.1.2, principal distortions >= 1).

Constraints (4)-(5) are more rows than unknowns (about m - 1.5 b_e more for m quads and b_e
boundary edges), so they only hold in the least-squares sense. On strongly curved surfaces with
irregular vertices (a hemisphere with four valence-3 vertices) the fit shrinks the cells inside
the cones (docs/decisions.md, expanding guard) and the eta^2 there run into their floor; no box
unfolding fits a cell smaller than its base face. This one-sided guard asks every diagonal of
C-bar -- the edges of B-bar and the face-centre diagonals across them -- to grow at least by a
given amount, independently of the eta^2 unknowns:

    r = sqrt(w) max(0, |d| + g - |d-bar|) / s

``g`` per row is the growth of the two faces next to it at a minimal expansion (edges first, then
the centre diagonals of inner edges, in the order of :func:`expansion_block`).
Unknowns: ``Bbar`` (n, 2), ``Cbar`` (m, 2).
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def minimal_growth(edge_faces: np.ndarray, eta2: np.ndarray, all_boxes: bool) -> np.ndarray:
    """(e + inner,) growth eta_j^2 + eta_l^2 of every row for an expansion eta2 (m,) per face (0 for flat faces).

    A boundary edge of a box counts it twice when every face is a box.
    """
    inner = (edge_faces >= 0).all(axis=1)
    j = np.where(edge_faces[:, 0] >= 0, edge_faces[:, 0], edge_faces[:, 1])
    l = np.maximum(edge_faces[:, 1], 0)
    grow = np.where(inner, eta2[j] + eta2[l], (2.0 if all_boxes else 1.0) * eta2[j])
    return np.concatenate([grow, grow[inner]])


def diagonal_lengths(points: np.ndarray, centres: np.ndarray, edges: np.ndarray, edge_faces: np.ndarray) -> np.ndarray:
    """(e + inner,) lengths of the diagonals of C (or C-bar).

    The edges, then the centre diagonals across the inner edges.
    """
    inner = (edge_faces >= 0).all(axis=1)
    return np.concatenate([np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1),
                           np.linalg.norm(centres[edge_faces[inner, 1]] - centres[edge_faces[inner, 0]], axis=1)])


def expanding_block(unknowns: Unknowns, B: np.ndarray, centroids: np.ndarray, edges: np.ndarray,
                    edge_faces: np.ndarray, growth: np.ndarray, scale: float, weight: float = 100.0) -> NonlinearBlock:
    """One-sided guard: B-bar edges and C-bar centre diagonals at least ``growth`` longer than in B."""
    inner = (edge_faces >= 0).all(axis=1)
    ji, li = edge_faces[inner, 0], edge_faces[inner, 1]
    rest = diagonal_lengths(B, centroids, edges, edge_faces) + np.asarray(growth)
    n_e, n_c = len(edges), len(ji)
    cols = np.concatenate([
        np.concatenate([unknowns.columns("Bbar", edges[:, 0]), unknowns.columns("Bbar", edges[:, 1])], axis=1),
        np.concatenate([unknowns.columns("Cbar", ji), unknowns.columns("Cbar", li)], axis=1)]).ravel()
    rows = np.repeat(np.arange(n_e + n_c), 4)
    w = np.sqrt(weight) / scale

    def evaluate(x: np.ndarray) -> Jacobian:
        Bbar = unknowns.view(x, "Bbar")
        Cbar = unknowns.view(x, "Cbar")
        d = np.concatenate([Bbar[edges[:, 1]] - Bbar[edges[:, 0]], Cbar[li] - Cbar[ji]])
        length = np.linalg.norm(d, axis=1)
        u = d / np.maximum(length, 1e-300)[:, None]
        short = rest - length
        active = (short > 0).astype(np.float64)
        vals = np.concatenate([u, -u], axis=1) * (w * active)[:, None]   # d|d|/d(start) = -u
        return Jacobian(w * np.maximum(short, 0.0), rows, cols, vals.ravel())

    return NonlinearBlock("expanding", n_e + n_c, evaluate)
