"""Row-wise vector helpers shared by every layer (numpy only)."""
from __future__ import annotations

import numpy as np


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` with every vector along the last axis scaled to length 1; zero vectors stay zero."""
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def diagonal_cross(corners: np.ndarray) -> np.ndarray:
    """(..., 3) cross product of the diagonals of quads with corners (..., 4, 3).

    Twice the quad's vector area (exact for planar quads), along its normal.
    """
    return np.cross(corners[..., 2, :] - corners[..., 0, :], corners[..., 3, :] - corners[..., 1, :])


def quad_normals(corners: np.ndarray) -> np.ndarray:
    """(..., 3) unit normals of quads with corners (..., 4, 3): along the cross product of the diagonals.

    Robust for near-planar and non-planar quads alike; a quad whose diagonals are parallel gets 0.
    """
    return unit(diagonal_cross(corners))
