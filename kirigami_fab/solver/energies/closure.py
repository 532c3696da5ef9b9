"""E_close (paper 4.2.2): closing pairs G coincide in M, r = (v - w) / s.

Pairs whose vertices share one unknown (merged classes) are exact and give no rows.
"""
from __future__ import annotations

import numpy as np

from ..blocks import LinearBlock, linear_block
from ..unknowns import Unknowns


def closure_block(unknowns: Unknowns, pairs: np.ndarray, vertex_class: np.ndarray, scale: float,
                  weight: float = 1.0) -> LinearBlock:
    ci, cj = vertex_class[pairs[:, 0]], vertex_class[pairs[:, 1]]
    keep = ci != cj
    ci, cj = ci[keep], cj[keep]
    n = len(ci)
    rows = np.repeat(np.arange(3 * n).reshape(n, 3), 2, axis=1)
    cols = np.stack([unknowns.columns("M", ci), unknowns.columns("M", cj)], axis=2)   # (n, 3, 2)
    vals = np.broadcast_to(np.array([1.0, -1.0]) * weight / scale, (n, 3, 2))
    return linear_block("closure", rows.reshape(n, 3, 2), cols, vals, np.zeros(3 * n), 3 * n, unknowns.size,
                        decays=False)
