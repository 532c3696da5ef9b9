"""Base-mesh correspondence, constraint (4) of the paper (4.1.3).

Every face grows by eta^2 on all four sides, so across the edge w_i w_k = f_j n f_l both
diagonals of the auxiliary mesh C expand by eta_j^2 + eta_l^2:

    |c_j - c_l| + eta_j^2 + eta_l^2 - |cbar_j - cbar_l| = 0      (face centres)
    |w_i - w_k| + eta_j^2 + eta_l^2 - |wbar_i - wbar_k| = 0      (the edge)

A boundary edge of a box grows by 2 eta_j^2 in B (the missing neighbour is a box like it) and by
eta_j^2 in CB (the missing neighbour would be flat); a flat face's boundary edge gives no row.
Flat faces have eta = 0.
Unknowns: ``Bbar`` (n, 2), ``Cbar`` (m, 2), ``eta2`` (boxes, 1): the expansion eta^2 itself, so
the equations are linear in it and a face whose expansion reaches 0 can grow again (with eta as
the unknown, d(eta^2)/d(eta) = 0 there traps it); :func:`eta_floor_block` keeps it positive.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, LinearBlock, NonlinearBlock, linear_block
from ..unknowns import Unknowns


def _unit_and_length(d):
    length = np.linalg.norm(d, axis=1)
    return d / np.maximum(length, 1e-300)[:, None], length


def expansion_block(unknowns: Unknowns, B: np.ndarray, centroids: np.ndarray, edges: np.ndarray,
                    edge_faces: np.ndarray, face_eta: np.ndarray, scale: float) -> NonlinearBlock:
    """``face_eta`` (m,) index into the ``eta`` block, -1 for flat faces."""
    inner = (edge_faces >= 0).all(axis=1)
    j = np.where(edge_faces[:, 0] >= 0, edge_faces[:, 0], edge_faces[:, 1])
    l = np.where(inner, edge_faces[:, 1], -1)
    eta_j = face_eta[j]
    eta_l = np.where(inner, face_eta[np.maximum(l, 0)], -1)
    # multiplicities: a boundary edge counts its face twice
    all_boxes = bool((face_eta >= 0).all())
    mult_j = np.where(eta_j >= 0, np.where(inner, 1.0, 2.0 if all_boxes else 1.0), 0.0)
    mult_l = np.where(eta_l >= 0, 1.0, 0.0)
    row_weight = np.where(~inner & (eta_j < 0), 0.0, 1.0)  # flat face on the boundary: unconstrained
    row_weight = np.concatenate([row_weight, np.ones(int(inner.sum()))])
    eta_cols_j = unknowns.columns("eta2", np.maximum(eta_j, 0))[:, 0]
    eta_cols_l = unknowns.columns("eta2", np.maximum(eta_l, 0))[:, 0]

    rest_edge = np.linalg.norm(B[edges[:, 1]] - B[edges[:, 0]], axis=1)
    ji, li = j[inner], l[inner]
    rest_centre = np.linalg.norm(centroids[ji] - centroids[li], axis=1)
    n_e, n_c = len(edges), int(inner.sum())
    w_i = unknowns.columns("Bbar", edges[:, 0])
    w_k = unknowns.columns("Bbar", edges[:, 1])
    c_j = unknowns.columns("Cbar", ji)
    c_l = unknowns.columns("Cbar", li)
    # rows: edges first, then face-centre diagonals of inner edges; 6 entries each
    cols_edges = np.concatenate([w_i, w_k, eta_cols_j[:, None], eta_cols_l[:, None]], axis=1)
    cols_centres = np.concatenate([c_j, c_l, eta_cols_j[inner, None], eta_cols_l[inner, None]], axis=1)
    cols = np.concatenate([cols_edges, cols_centres]).ravel()
    rows = np.repeat(np.arange(n_e + n_c), 6)

    def evaluate(x: np.ndarray) -> Jacobian:
        Bbar = unknowns.view(x, "Bbar")
        Cbar = unknowns.view(x, "Cbar")
        eta2 = unknowns.view(x, "eta2")[:, 0]
        ej = np.where(eta_j >= 0, eta2[np.maximum(eta_j, 0)], 0.0)
        el = np.where(eta_l >= 0, eta2[np.maximum(eta_l, 0)], 0.0)
        grow = mult_j * ej + mult_l * el
        u_e, len_e = _unit_and_length(Bbar[edges[:, 1]] - Bbar[edges[:, 0]])
        u_c, len_c = _unit_and_length(Cbar[li] - Cbar[ji])
        r = np.concatenate([rest_edge + grow - len_e, rest_centre + grow[inner] - len_c]) * row_weight / scale
        d_eta = np.column_stack([mult_j, mult_l])
        vals_e = np.concatenate([u_e, -u_e, d_eta], axis=1)             # d/dw_i = +u (length grows with -w_i)
        vals_c = np.concatenate([u_c, -u_c, d_eta[inner]], axis=1)
        vals = np.concatenate([vals_e, vals_c]) * (row_weight / scale)[:, None]
        return Jacobian(r, rows, cols, vals.ravel())

    return NonlinearBlock("expansion", n_e + n_c, evaluate)


def eta_target_block(unknowns: Unknowns, target_eta2: np.ndarray, scale: float, weight: float) -> LinearBlock:
    """Low-weight pull of every eta^2 towards a target, r = sqrt(w) (eta^2 - target) / s.

    Constraints (4)-(5) leave the overall expansion free (any larger B-bar fits too); this term
    fixes it at the box size the user asked for. A target of 0 is the paper's minimal-height
    term sum eta_l^2 (5.1, Fig. 15).
    """
    w = np.sqrt(weight) / scale
    n_eta = len(target_eta2)
    cols = unknowns.columns("eta2", np.arange(n_eta))[:, 0]
    return linear_block("eta_target", np.arange(n_eta), cols, np.full(n_eta, w), w * np.asarray(target_eta2),
                        n_eta, unknowns.size, decays=False)


def eta_floor_block(unknowns: Unknowns, floor: np.ndarray, scale: float, weight: float = 1.0) -> NonlinearBlock:
    """One-sided r = sqrt(w) min(0, eta^2 - floor) / s: boxes keep a positive expansion."""
    w = np.sqrt(weight) / scale
    n_eta = len(floor)
    cols = unknowns.columns("eta2", np.arange(n_eta))[:, 0]
    rows = np.arange(n_eta)

    def evaluate(x: np.ndarray) -> Jacobian:
        e = unknowns.view(x, "eta2")[:, 0] - floor
        active = e < 0
        return Jacobian(w * np.where(active, e, 0.0), rows, cols, w * active.astype(float))

    return NonlinearBlock("eta_floor", n_eta, evaluate)


def face_centre_block(unknowns: Unknowns, faces: np.ndarray, scale: float, weight: float) -> LinearBlock:
    """Residual r = sqrt(w) (cbar_l - mean of its face's B-bar corners) / s.

    The face vertex of C-bar stays at its cell's centre, as in C.

    Constraints (4)-(5) alone leave C-bar free of B-bar: a grid of B-bar cells sheared into rhombi,
    with face vertices moved off their cells so that the centre diagonals stay orthogonal to the
    sheared edges, fits them as well, and the least-squares fit can drift there (on the generator's
    monkey-saddle net it did, and no box unfolding fits such a cell).
    """
    w = np.sqrt(weight) / scale
    m = len(faces)
    rows = np.arange(2 * m).reshape(m, 2)
    centre_cols = unknowns.columns("Cbar", np.arange(m))                  # (m, 2)
    corner_cols = unknowns.columns("Bbar", faces)                         # (m, 4, 2)
    rows_all = np.concatenate([rows[:, None, :], np.repeat(rows[:, None, :], 4, axis=1)], axis=1)
    cols_all = np.concatenate([centre_cols[:, None, :], corner_cols], axis=1)
    vals = np.concatenate([np.full((m, 1, 2), w), np.full((m, 4, 2), -0.25 * w)], axis=1)
    return linear_block("face_centre", rows_all, cols_all, vals, np.zeros(2 * m), 2 * m, unknowns.size,
                        decays=False)
