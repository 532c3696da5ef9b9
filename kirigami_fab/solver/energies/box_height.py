"""Boxes keep standing on their side of the base mesh.

A one-sided floor on every box's height (the top's centroid over the plane of its base face,
along the initial face normal n0 times the side the box stands on), r = sqrt(w) min(0, side n0
. (top centre - base centre) - h_min) / s.

An isometric box can also stand inverted; a solve that passes a box through its base (seen with
pyramids, whose top is a single apex) lands there. The floor is inactive for upright boxes.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def box_height_block(unknowns: Unknowns, tops: np.ndarray, bases: np.ndarray, normals: np.ndarray,
                     h_min: float, scale: float, weight: float = 1.0) -> NonlinearBlock:
    """``tops`` (b, 4) and ``bases`` (b, 4) class indices of M, ``normals`` (b, 3) signed unit normals."""
    b = len(tops)
    w = np.sqrt(weight) / scale
    pts = np.concatenate([tops, bases], axis=1)                       # (b, 8)
    cols = unknowns.columns("M", pts).reshape(b, 24)
    rows = np.repeat(np.arange(b), 24)
    coef = np.concatenate([np.full(4, 0.25), np.full(4, -0.25)])      # d h / d point = coef * n
    grad = (coef[None, :, None] * normals[:, None, :]).reshape(b, 24)

    def evaluate(x: np.ndarray) -> Jacobian:
        M = unknowns.view(x, "M")
        h = np.einsum("ij,ij->i", M[tops].mean(axis=1) - M[bases].mean(axis=1), normals)
        active = h < h_min
        return Jacobian(w * np.where(active, h - h_min, 0.0), rows, cols.ravel(),
                        (grad * (w * active)[:, None]).ravel())

    # lagged: inactive on upright boxes, and its top-to-base couplings would add fill to the factor
    return NonlinearBlock("box_height", b, evaluate, lagged=True)
