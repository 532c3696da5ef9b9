"""Open gaps at pyramid apexes (paper Fig. 20: "in the unfolding, holes touch each other").

With the box top collapsed, the four side triangles of a pyramid meet in M-bar only at the apex,
so the sheet can turn them about it into each other without any isometry error. Around the apex
the triangle of side k spans counter-clockwise from (apex -> s_a) to (apex -> s_b); the gap to
side k + 1 runs from d1 = s_b(k) - apex to d2 = s_a(k + 1) - apex and must stay open:

    r = sqrt(w) min(0, (d1 x d2) / (|d1| |d2|) - margin)      (one-sided)
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns
from ...topology.model import SIDE, TOP


def apex_gaps(topology) -> np.ndarray:
    """(k, 3) M-bar vertices (apex, s_b of side k, s_a of side k + 1) of every apex gap."""
    tops = np.flatnonzero(topology.face_kind == TOP)
    sides = tops[:, None] + 1 + np.arange(4)                 # the box's side faces follow its top
    if not (topology.face_kind[sides] == SIDE).all():
        raise ValueError("side faces do not follow their box top")
    quads = topology.faces[sides]                             # (boxes, 4, 4): (s_a, s_b, apex, apex)
    apex = quads[:, :, 2]
    sb = quads[:, :, 1]
    sa_next = np.roll(quads[:, :, 0], -1, axis=1)
    return np.stack([apex, sb, sa_next], axis=2).reshape(-1, 3)


def pyramid_gap_block(unknowns: Unknowns, gaps: np.ndarray, weight: float = 1.0, margin: float = 0.0) -> NonlinearBlock:
    k = len(gaps)
    w = np.sqrt(weight)
    cols = unknowns.columns("Mbar", gaps).reshape(k, 6)
    rows = np.repeat(np.arange(k), 6)

    def evaluate(x: np.ndarray) -> Jacobian:
        P = unknowns.view(x, "Mbar")
        a, b, c = P[gaps[:, 0]], P[gaps[:, 1]], P[gaps[:, 2]]
        d1, d2 = b - a, c - a
        n1 = np.maximum(np.linalg.norm(d1, axis=1), 1e-300)
        n2 = np.maximum(np.linalg.norm(d2, axis=1), 1e-300)
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        s = cross / (n1 * n2)
        active = s < margin
        # ds/dd1 = (J d2 ... ) : d cross/d d1 = (d2_y, -d2_x), d cross/d d2 = (-d1_y, d1_x)
        g1 = np.column_stack([d2[:, 1], -d2[:, 0]]) / (n1 * n2)[:, None] - s[:, None] * d1 / (n1**2)[:, None]
        g2 = np.column_stack([-d1[:, 1], d1[:, 0]]) / (n1 * n2)[:, None] - s[:, None] * d2 / (n2**2)[:, None]
        vals = np.concatenate([-(g1 + g2), g1, g2], axis=1) * (w * active)[:, None]
        return Jacobian(w * np.where(active, s - margin, 0.0), rows, cols.ravel(), vals.ravel())

    return NonlinearBlock("pyramid_gaps", k, evaluate)
