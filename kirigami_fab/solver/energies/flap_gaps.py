"""Flaps of a generalized support structure stay apart at their free feet (paper Figs. 10, 19).

The two side faces of a box that meet at a top corner t hang from two edges of the box top; in
gsupport their feet over the base vertex are not closed, so the faces share only t. Two planar
quads through t meet (if at all) in the line where their planes cut, and each lies on one side of
that line unless its free foot swings across it. So the faces only touch at t when the foot f of
each lies inside the box relative to the other's plane. With n the unit normal of that other
side (diagonal cross product, pointing out of the box by the orientation of the faces),

    r = sqrt(w) min(0, -n . (f - t) - margin) / s            (one-sided)

two rows per box corner, zero once the feet stand apart by ``margin``. At a closed corner (B,
support) f lies in the other face and -n . (f - t) = 0, so corners whose feet are one class of M
are left out.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns
from ...topology.model import SIDE, TOP


def flap_corners(topology, classes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the flap-gap energy over classes of M.

    (k, 5) (foot, quad of the other side) and (k,) the corner of that quad that is the shared
    top corner t.
    """
    tops = np.flatnonzero(topology.face_kind == TOP)
    sides = tops[:, None] + 1 + np.arange(4)                 # the box's side faces follow its top
    if not (topology.face_kind[sides] == SIDE).all():
        raise ValueError("side faces do not follow their box top")
    quads = classes[topology.faces[sides]]                   # (boxes, 4, 4): side k = (s_a, s_b, top k+1, top k)
    here = quads                                             # side k: foot over corner k is s_a (0), t at 3
    before = np.roll(quads, 1, axis=1)                       # side k-1: foot over corner k is s_b (1), t at 2
    free = (here[:, :, 0] != before[:, :, 1]).ravel()
    here, before = here.reshape(-1, 4)[free], before.reshape(-1, 4)[free]
    rows = np.concatenate([np.column_stack([before[:, 1], here]), np.column_stack([here[:, 0], before])])
    apex = np.concatenate([np.full(len(here), 3), np.full(len(here), 2)])
    return rows.astype(np.int64), apex.astype(np.int64)


def flap_gap_block(unknowns: Unknowns, rows: np.ndarray, apex: np.ndarray, scale: float, margin: float,
                   weight: float = 1.0) -> NonlinearBlock:
    """``rows`` (k, 5) and ``apex`` (k,) from :func:`flap_corners`; ``margin`` a length."""
    k = len(rows)
    w = np.sqrt(weight) / scale
    cols = unknowns.columns("M", rows).reshape(k, 15)
    jac_rows = np.repeat(np.arange(k), 15)
    index = np.arange(k)

    def evaluate(x: np.ndarray) -> Jacobian:
        P = unknowns.view(x, "M")
        f, q = P[rows[:, 0]], P[rows[:, 1:]]                  # (k, 3), (k, 4, 3)
        t = q[index, apex]
        a, b = q[:, 2] - q[:, 0], q[:, 3] - q[:, 1]
        n = np.cross(a, b)
        length = np.maximum(np.linalg.norm(n, axis=1), 1e-300)
        unit = n / length[:, None]
        c = t - f
        g = np.einsum("ij,ij->i", unit, c)                   # -n . (f - t)
        active = g < margin
        # d g / d n = (c - (unit . c) unit) / |n|; through n = a x b: d/da = b x u, d/db = u x a
        u = (c - g[:, None] * unit) / length[:, None]
        da, db = np.cross(b, u), np.cross(u, a)
        vals = np.zeros((k, 5, 3))
        vals[:, 0] = -unit
        vals[:, 1] -= da
        vals[:, 3] += da
        vals[:, 2] -= db
        vals[:, 4] += db
        vals[index, 1 + apex] += unit
        vals *= (w * active)[:, None, None]
        return Jacobian(w * np.where(active, g - margin, 0.0), jac_rows, cols.ravel(), vals.reshape(-1))

    return NonlinearBlock("flap_gaps", k, evaluate)
