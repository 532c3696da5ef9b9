"""E_fair of B-bar alone (paper 4.2.2, Fig. 12).

On a base mesh cut open, fairness of M runs across the cuts (polylines of the uncut mesh) and
fairness of M-bar only along the cut mesh's polylines, whose B-bar vertices are the centres of the
M-bar holes.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..blocks import LinearBlock
from ..unknowns import Unknowns
from .fairness import _component_matrix, hole_centre_operator, second_difference_operator


def bbar_fairness_block(unknowns: Unknowns, triples: np.ndarray, base_vertex: np.ndarray, n_base: int, scale: float,
                        weight: float) -> LinearBlock:
    w = np.sqrt(weight) / scale
    D = second_difference_operator(triples, n_base)
    A = sp.csr_matrix(_component_matrix(D @ hole_centre_operator(base_vertex, n_base), unknowns, "Mbar", 2)) * w
    return LinearBlock("fairness_bbar", A, np.zeros(A.shape[0]))
