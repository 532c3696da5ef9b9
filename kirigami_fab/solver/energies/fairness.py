"""E_fair (paper 4.2.2): second differences along the polylines of B and of B-bar.

B's vertices are the (merged) copies of base vertices in M; a vertex of B-bar is the centre
of its hole, the mean of its copies in M-bar -- both linear in the unknowns.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..blocks import LinearBlock
from ..unknowns import Unknowns


def second_difference_operator(triples: np.ndarray, n_points: int) -> sp.csr_matrix:
    """(t, n_points) rows p_a - 2 p_v + p_b."""
    t = len(triples)
    rows = np.repeat(np.arange(t), 3)
    vals = np.tile([1.0, -2.0, 1.0], t)
    return sp.csr_matrix((vals, (rows, triples.ravel())), shape=(t, n_points))


def hole_centre_operator(base_vertex: np.ndarray, n_base: int) -> sp.csr_matrix:
    """(n_base, V): mean of the M-bar copies of each base vertex."""
    copies = np.flatnonzero(base_vertex >= 0)
    counts = np.bincount(base_vertex[copies], minlength=n_base)
    return sp.csr_matrix((1.0 / counts[base_vertex[copies]], (base_vertex[copies], copies)),
                         shape=(n_base, len(base_vertex)))


def _component_matrix(op: sp.csr_matrix, unknowns: Unknowns, name: str, dim: int) -> sp.csr_matrix:
    """Apply op (rows x items) to each of the dim components of block ``name`` -> (rows*dim, size)."""
    coo = op.tocoo()
    cols = unknowns.columns(name, coo.col)                       # (n, dim)
    rows = coo.row[:, None] * dim + np.arange(dim)
    return sp.csr_matrix((np.repeat(coo.data, dim), (rows.ravel(), cols.ravel())),
                         shape=(op.shape[0] * dim, unknowns.size))


def fairness_block(unknowns: Unknowns, triples: np.ndarray, base_vertex_class: np.ndarray,
                   base_vertex: np.ndarray, n_base: int, scale: float, weight: float,
                   include_bbar: bool = True) -> LinearBlock:
    """Fairness of B (in M) and B-bar (in M-bar). ``triples`` index base vertices."""
    w = np.sqrt(weight) / scale
    D = second_difference_operator(triples, n_base)
    # B: base vertex -> its class in M
    select = sp.csr_matrix((np.ones(n_base), (np.arange(n_base), base_vertex_class)),
                           shape=(n_base, int(base_vertex_class.max()) + 1))
    parts = [_component_matrix(D @ select, unknowns, "M", 3)]
    if include_bbar:
        parts.append(_component_matrix(D @ hole_centre_operator(base_vertex, n_base), unknowns, "Mbar", 2))
    A = sp.vstack(parts).tocsr() * w
    return LinearBlock("fairness", A, np.zeros(A.shape[0]))
