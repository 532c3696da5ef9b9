"""Separation of two boxes of M that collide: each keeps its corners on its own side of a plane.

Two point sets split by a plane have disjoint convex hulls, so two boxes whose corners stay on
either side of a plane cannot intersect. This one-sided term, r = min(0, u . p - c - margin) / s
on every corner p of M it is given (u the plane's unit normal towards the corner's box, c its
offset), is zero once they are apart and pushes back only corners that cross. The planes are
fixed for one LM run (solver.repair chooses them from the colliding boxes).
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def separation_block(unknowns: Unknowns, corners: np.ndarray, normals: np.ndarray, offsets: np.ndarray,
                     margin: float, scale: float, weight: float = 1.0,
                     name: str = "separation") -> NonlinearBlock:
    """``corners`` (k,) unknowns of M (closing classes) kept at ``u . p >= c + margin``.

    ``normals`` (k, 3) unit normals u, ``offsets`` (k,) c, both in M's units like ``margin``.
    """
    corners = np.asarray(corners, dtype=np.int64)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    floor = np.asarray(offsets, dtype=np.float64) + margin
    n = len(corners)
    cols = unknowns.columns("M", corners)                       # (n, 3)
    rows = np.repeat(np.arange(n), 3)
    k = np.sqrt(weight) / scale

    def evaluate(x: np.ndarray) -> Jacobian:
        p = unknowns.view(x, "M")[corners]
        height = (normals * p).sum(axis=1)
        active = (height < floor).astype(float)
        vals = normals * (k * active)[:, None]
        return Jacobian(k * active * (height - floor), rows, cols.ravel(), vals.ravel())

    return NonlinearBlock(name, n, evaluate)
