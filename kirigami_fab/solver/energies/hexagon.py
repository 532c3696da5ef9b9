"""Planar hexagons of double-sided boxes (paper 3.1, Fig. 7b).

At every inner base edge a-b the side face of the box on one side (tops p_a, p_b) and the side
face of the box on the other side (tops q_a, q_b) lie in one plane. With the first side face
planar (E_iso), two triple products

    r1 = [b - a, p_a - a, q_a - a] / s^3,     r2 = [b - a, p_b - a, q_b - a] / s^3

vanish exactly when q_a and q_b lie in its plane.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns
from ..._arrays import frozen_array
from ...topology.model import SIDE


def hexagon_quads(topology) -> np.ndarray:
    """(k, 6) M-vertex indices (a, b, p_a, p_b, q_a, q_b) of every inner base edge with two side faces."""
    side = np.flatnonzero(topology.face_kind == SIDE)
    edge = topology.face_base_edge[side]
    order = np.argsort(edge, kind="stable")
    side, edge = side[order], edge[order]
    pair = np.flatnonzero(edge[1:] == edge[:-1])
    f, g = topology.faces[side[pair]], topology.faces[side[pair + 1]]
    # side face (s_a, s_b, t_b, t_a); the other one runs the edge the other way (s_b, s_a, u_a, u_b)
    return frozen_array(np.column_stack([f[:, 0], f[:, 1], f[:, 3], f[:, 2], g[:, 2], g[:, 3]]))


def _triple(u, v, w):
    return np.einsum("ij,ij->i", u, np.cross(v, w))


def hexagon_block(unknowns: Unknowns, quads: np.ndarray, vertex_class: np.ndarray, scale: float,
                  weight: float = 1.0) -> NonlinearBlock:
    c = vertex_class[quads]                     # (k, 6)
    k = len(c)
    w = np.sqrt(weight) / scale**3
    # row 2i: points (a, b, p_a, q_a); row 2i+1: (a, b, p_b, q_b)
    pts = np.stack([c[:, [0, 1, 2, 4]], c[:, [0, 1, 3, 5]]], axis=1).reshape(2 * k, 4)
    cols = unknowns.columns("M", pts).reshape(2 * k, 12)
    rows = np.repeat(np.arange(2 * k), 12)

    def evaluate(x: np.ndarray) -> Jacobian:
        M = unknowns.view(x, "M")
        a, b, p, q = (M[pts[:, i]] for i in range(4))
        u, v, t = b - a, p - a, q - a
        r = w * _triple(u, v, t)
        du, dv, dt = np.cross(v, t), np.cross(t, u), np.cross(u, v)
        vals = np.concatenate([-(du + dv + dt), du, dv, dt], axis=1) * w
        return Jacobian(r, rows, cols.ravel(), vals.ravel())

    return NonlinearBlock("hexagon", 2 * k, evaluate)
