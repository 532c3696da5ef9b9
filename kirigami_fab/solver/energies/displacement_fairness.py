"""Fairness of the displacement of B from its initial position.

Second differences, along the base polylines, of (B - B0) in M, r = sqrt(w) D (B - B0) / s.

Plain E_fair (D B) pulls every polyline straight, i.e. flattens the surface; this term leaves the
initial principal net's own bending alone and penalises only rough sliding of B. C kirigami need
it: without it the solve slides B tangentially in a rough pattern that keeps every constraint but
destroys the metric the Gauss curvature is read from (3.3.3; docs/decisions.md, displacement fairness).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..blocks import LinearBlock
from ..unknowns import Unknowns
from .fairness import _component_matrix, second_difference_operator


def displacement_fairness_block(unknowns: Unknowns, triples: np.ndarray, base_vertex_class: np.ndarray,
                                B0: np.ndarray, scale: float, weight: float) -> LinearBlock:
    """``triples`` (t, 3) base vertices of the polylines, ``base_vertex_class`` (n_base,) their class in M.

    ``B0`` (n_base, 3) the initial base vertices.
    """
    n_base = len(base_vertex_class)
    D = second_difference_operator(triples, n_base)
    select = sp.csr_matrix((np.ones(n_base), (np.arange(n_base), base_vertex_class)),
                           shape=(n_base, int(base_vertex_class.max()) + 1))
    w = np.sqrt(weight) / scale
    A = _component_matrix(D @ select, unknowns, "M", 3) * w
    b = w * (D @ np.asarray(B0, dtype=np.float64)).ravel()
    return LinearBlock("fairness_displacement", sp.csr_matrix(A), b)
