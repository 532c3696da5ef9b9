"""Separation of M-bar faces that must not overlap (solver.energies.separation: boxes of M).

E_iso and the orientation terms see one face at a time: nothing keeps two faces of the sheet apart
that share no vertex. Where a boundary or a cut leaves faces that meet at one point of M
unconnected in M-bar (a box side and the flat face it hinged on before a cut), the unfolding may
lay them onto each other and the sheet cannot be cut. For every pair the separating line is the
edge of either face along which the two overlap least, or are farthest apart (the separating-axis
test of convex polygons); the one-sided term r = min(0, d - margin) / s on the signed distance d
of each corner of the other face from that edge's line (> 0 outside) pushes it back across.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def sheet_separation_block(unknowns: Unknowns, faces: np.ndarray, pairs: np.ndarray, scale: float,
                           margin: float, weight: float = 1.0,
                           name: str = "sheet_separation") -> NonlinearBlock:
    """One-sided separation of the face pairs (k, 2) with the separating line chosen again at every x.

    The line is chosen again at every ``x`` (the faces move far during the solve): the signed
    distance of the chosen line is continuous in x, its gradient jumps where the choice changes. Every
    row carries the columns of both faces (a pattern fixed once, as the assembly wants). The faces
    are counter-clockwise, as the topology orients M-bar (a flipped face is the orientation term's);
    the two faces of a pair share no vertex.
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    k, c = len(pairs), faces.shape[1]
    owners = np.concatenate([pairs, pairs[:, ::-1]])                     # (2k, 2): owner, other
    own, other = faces[owners[:, 0]], faces[owners[:, 1]]
    side = np.ones(2 * k)
    shared = (other[:, :, None] == own[:, None, :]).any(axis=2)          # (2k, c): none for the pairs meant
    both = np.concatenate([faces[pairs[:, 0]], faces[pairs[:, 1]]], axis=1)   # (k, 2c): the row's vertices
    cols = np.broadcast_to(unknowns.columns("Mbar", both).reshape(k, 1, 4 * c), (k, c, 4 * c)).reshape(-1)
    rows = np.repeat(np.arange(k * c), 4 * c)
    kk = np.sqrt(weight) / scale
    pair_range = np.arange(k)

    def evaluate(x: np.ndarray) -> Jacobian:
        Mbar = unknowns.view(x, "Mbar")
        starts, ends, points = Mbar[own], Mbar[np.roll(own, -1, axis=1)], Mbar[other]   # (2k, c, 2)
        q0, q1, p = starts[:, :, None], ends[:, :, None], points[:, None]              # edge x corner
        e, w = q1 - q0, p - q0
        length = np.linalg.norm(e, axis=-1)
        cross = e[..., 0] * w[..., 1] - e[..., 1] * w[..., 0]
        d = -side[:, None, None] * cross / length                                      # (2k, edges, corners)
        worst = np.where(shared[:, None], np.inf, d).min(axis=2)                        # (2k, edges)
        flat = np.concatenate([worst[:k], worst[k:]], axis=1)                           # (k, 2c)
        pick = flat.argmax(axis=1)
        by_other, edge = pick >= c, pick % c
        o = np.where(by_other, pair_range + k, pair_range)                              # owner row of 2k
        dist = d[o, edge]                                                               # (k, corners)
        active = (dist < margin) & ~shared[o]
        # gradients of d by the corner p, the edge start q0 and end q1 (cross and length as in separation_block)
        e_, w_ = e[o, edge, 0], w[o, edge]                                              # (k, 2), (k, corners, 2)
        cr, ln = cross[o, edge], length[o, edge]                                       # (k, corners), (k, 1)
        s_ = side[o][:, None, None]
        d_p = -s_ * np.stack([-np.broadcast_to(e_[:, None, 1], cr.shape), np.broadcast_to(e_[:, None, 0], cr.shape)],
                             axis=-1) / ln[..., None]
        d_q1 = (-s_ * np.stack([w_[..., 1], -w_[..., 0]], axis=-1) / ln[..., None]
                + s_ * (cr / ln**2)[..., None] * (e_ / ln)[:, None, :])
        d_q0 = -d_p - d_q1
        # scatter into the 2c vertices of the row: [face of pairs[:, 0] | face of pairs[:, 1]]
        grad = np.zeros((k, c, 2 * c, 2))
        own_offset = np.where(by_other, c, 0)[:, None]
        other_offset = np.where(by_other, 0, c)[:, None]
        corners_at = other_offset + np.arange(c)[None]                                  # (k, c)
        grad[pair_range[:, None], np.arange(c)[None], corners_at] += d_p
        start_at = (own_offset[:, 0] + edge)
        end_at = (own_offset[:, 0] + (edge + 1) % c)
        grad[pair_range, :, start_at] += d_q0
        grad[pair_range, :, end_at] += d_q1
        scale_rows = (kk * active)[..., None, None]
        r = kk * active * (dist - margin)
        return Jacobian(r.ravel(), rows, cols, (grad * scale_rows).reshape(-1))

    return NonlinearBlock(name, k * c, evaluate)
