"""Reference-surface proximity of base vertices: distance to the tangent plane of the reference,
r = n . (p - p0) / s, linear in the unknowns (tangential sliding is free)."""
from __future__ import annotations

import numpy as np

from ..blocks import LinearBlock, linear_block
from ..unknowns import Unknowns


def proximity_block(unknowns: Unknowns, base_vertex_class: np.ndarray, foot_points: np.ndarray,
                    normals: np.ndarray, scale: float, weight: float) -> LinearBlock:
    n = len(base_vertex_class)
    w = np.sqrt(weight) / scale
    cols = unknowns.columns("M", base_vertex_class)               # (n, 3)
    rows = np.repeat(np.arange(n)[:, None], 3, axis=1)
    b = w * np.einsum("ij,ij->i", normals, foot_points)
    return linear_block("proximity", rows, cols, w * normals, b, n, unknowns.size, decays=False)
