"""Reference-surface proximity re-projected during the solve.

For every base vertex p of B the closest point c(p) on the original surface is recomputed at every
evaluation (exactly for analytic surfaces, on the triangles for meshes), r = sqrt(w) d(p) . (p -
c(p)) / s with d the unit gradient of the distance function (the normal at an interior foot), so r
is the signed distance / s and its Jacobian sqrt(w) d / s is exact.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def surface_proximity_block(unknowns: Unknowns, base_vertex_class: np.ndarray, reference, scale: float,
                            weight: float) -> NonlinearBlock:
    """``reference`` has ``closest(points) -> (foot, direction)`` (kirigami_fab.mesh.proximity)."""
    n = len(base_vertex_class)
    w = np.sqrt(weight) / scale
    cols = unknowns.columns("M", base_vertex_class).ravel()
    rows = np.repeat(np.arange(n), 3)

    def evaluate(x: np.ndarray) -> Jacobian:
        p = unknowns.view(x, "M")[base_vertex_class]
        foot, direction = reference.closest(p)
        r = w * np.einsum("ij,ij->i", direction, p - foot)
        return Jacobian(r, rows, cols, (w * direction).ravel())

    return NonlinearBlock("surface_proximity", n, evaluate)
