"""Fairness of the vertical edges of a seamless top mesh T (C kirigami, support structures).

Second differences, along the base polylines, of d_v = t_v - b_v, the edge from base vertex v to
the merged top corner over it, r = sqrt(w) D (T - B) / s.

Box tops then follow the size of their base faces (T is close to an offset of B), which is what
lets the Gauss curvature be read off the unfolding (3.3.3: "assuming fairness, the quads on top of
boxes are of the same size as the quads in the base mesh"). Plain fairness of T (D T) instead
straightens T's polylines, and without any term the tops alternate big / small in a checkerboard.
On an offset of a principal net D d is of second order in the step, so the term barely biases K.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..blocks import LinearBlock
from ..unknowns import Unknowns
from .fairness import _component_matrix, second_difference_operator


def vertical_fairness_block(unknowns: Unknowns, triples: np.ndarray, top_class: np.ndarray,
                            base_vertex_class: np.ndarray, scale: float, weight: float) -> LinearBlock:
    """Vertical fairness over ``triples`` of base vertices.

    ``top_class`` (n_base,) is the class in M of the top corner over each base vertex (-1: none;
    triples through such a vertex are dropped), ``base_vertex_class`` (n_base,) the class of the
    vertex itself.
    """
    n_base = len(top_class)
    triples = np.asarray(triples, dtype=np.int64)
    triples = triples[(top_class[triples] >= 0).all(axis=1)]
    has = np.flatnonzero(top_class >= 0)
    width = int(max(top_class.max(), base_vertex_class.max())) + 1
    edge = sp.csr_matrix((np.concatenate([np.ones(len(has)), -np.ones(len(has))]),
                          (np.concatenate([has, has]), np.concatenate([top_class[has], base_vertex_class[has]]))),
                         shape=(n_base, width))
    D = second_difference_operator(triples, n_base)
    A = _component_matrix(D @ edge, unknowns, "M", 3) * (np.sqrt(weight) / scale)
    return LinearBlock("fairness_vertical", sp.csr_matrix(A), np.zeros(A.shape[0]))
