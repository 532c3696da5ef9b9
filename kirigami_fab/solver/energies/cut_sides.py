"""Cut open base edges stay apart in M-bar (paper Fig. 12: cuts are visible in the unfolding).

Over a cut base edge the two boxes keep their side faces, no longer joined at the foot: box f's
side (s_a, s_b, t_b, t_a) runs counter-clockwise with its interior left of s_a -> s_b, the other
box's side over the same edge runs the other way. The two must not cross: the feet of each flap
lie on the right of (or on) the other flap's foot line,

    r = sqrt(w) max(0, (u x (p - a)) / |u|) / s,   u = b - a,   p a foot of the other flap.

The half-plane test only means "crossing" where the two flaps are near each other (the sides of a
slit near its tip). Where they lie far apart in M-bar (a cut that joins two boundaries or runs
round a handle: its sides end up on opposite ends of the sheet, or on different sheets) it is an
arbitrary constraint pulling one side of the sheet onto a line through the other, which stalls the
solve (docs/decisions.md, reach of the cut-side guard). So a foot counts only within ``REACH``
foot-edge lengths of the line's foot edge.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns
from ...topology.model import SIDE

#: how far (in lengths of the foot edge, from its midpoint) a foot of the other flap is tested
REACH = 2.0


def cut_flap_pairs(topology, base) -> np.ndarray:
    """(k, 4) M-bar vertices (a_f, b_f, a_g, b_g) of the feet of the two flaps over every cut edge."""
    origin = topology.options.get("cut_origin")
    if origin is None:
        return np.zeros((0, 4), dtype=np.int64)
    origin = np.asarray(origin)
    boundary = np.flatnonzero(base.boundary_edges)
    key = np.sort(origin[base.edges[boundary]], axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, boundary = key[order], boundary[order]
    twin = np.flatnonzero((key[1:] == key[:-1]).all(axis=1))
    side = np.flatnonzero(topology.face_kind == SIDE)
    face_of_edge = np.full(len(base.edges), -1, dtype=np.int64)
    face_of_edge[topology.face_base_edge[side]] = side
    f, g = face_of_edge[boundary[twin]], face_of_edge[boundary[twin + 1]]
    ok = (f >= 0) & (g >= 0)
    F, G = topology.faces[f[ok]], topology.faces[g[ok]]
    return np.column_stack([F[:, 0], F[:, 1], G[:, 0], G[:, 1]])


def _signed(a, b, p):
    u = b - a
    n = np.maximum(np.linalg.norm(u, axis=1), 1e-300)
    c = u[:, 0] * (p[:, 1] - a[:, 1]) - u[:, 1] * (p[:, 0] - a[:, 0])
    d = c / n
    dp = np.column_stack([-u[:, 1], u[:, 0]]) / n[:, None]
    du = np.column_stack([p[:, 1] - a[:, 1], -(p[:, 0] - a[:, 0])]) / n[:, None] - (d / n**2)[:, None] * u
    return d, -dp - du, du, dp          # d, d/da, d/db, d/dp


def cut_sides_block(unknowns: Unknowns, pairs: np.ndarray, scale: float, weight: float = 1.0) -> NonlinearBlock:
    # rows: (line of f, foot a_g), (line of f, foot b_g), (line of g, foot a_f), (line of g, foot b_f)
    k = len(pairs)
    lines = np.concatenate([pairs[:, [0, 1]], pairs[:, [0, 1]], pairs[:, [2, 3]], pairs[:, [2, 3]]])
    points = np.concatenate([pairs[:, 2], pairs[:, 3], pairs[:, 0], pairs[:, 1]])
    trip = np.column_stack([lines, points])                   # (4k, 3)
    cols = unknowns.columns("Mbar", trip).reshape(4 * k, 6)
    rows = np.repeat(np.arange(4 * k), 6)
    w = np.sqrt(weight) / scale

    def evaluate(x: np.ndarray) -> Jacobian:
        P = unknowns.view(x, "Mbar")
        a, b, p = P[trip[:, 0]], P[trip[:, 1]], P[trip[:, 2]]
        d, da, db, dp = _signed(a, b, p)
        near = np.linalg.norm(p - 0.5 * (a + b), axis=1) <= REACH * np.linalg.norm(b - a, axis=1)
        active = (d > 0) & near
        vals = np.concatenate([da, db, dp], axis=1) * (w * active)[:, None]
        return Jacobian(w * np.where(active, d, 0.0), rows, cols.ravel(), vals.ravel())

    return NonlinearBlock("cut_sides", 4 * k, evaluate)
