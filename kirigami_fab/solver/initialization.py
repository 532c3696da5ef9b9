"""Initial M and M-bar from a base-mesh pair (B, B-bar) and the expansions eta^2 (paper 4.2.1, Fig. 13).

A symmetric box over a face with mean edge length a, top-size factor s_f and expansion eta^2:
the side faces have inset d = a (1 - s_f) / 2 and slant height l = eta^2 + d, so the height is
h = sqrt(l^2 - d^2). In M-bar the regular unfolding of that box is fitted to the face's cell
of B-bar by its bilinear map.
"""
from __future__ import annotations

import numpy as np

from ..topology.model import FLAT, SIDE, TOP, KirigamiTopology
from ..vectors import quad_normals, unit

_CORNER_PARAMS = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def box_height(edge: np.ndarray, eta2: np.ndarray, sf: np.ndarray) -> np.ndarray:
    """Height of the symmetric box (Fig. 13): h = sqrt((eta^2 + d)^2 - d^2), d = a (1 - s_f) / 2."""
    d = 0.5 * edge * (1.0 - sf)
    slant = np.maximum(eta2, 0.0) + d
    return np.sqrt(np.maximum(slant**2 - d**2, 0.0))


def expansion_for_height(edge, height, sf):
    """eta^2 of a symmetric box of the given height (inverse of :func:`box_height`)."""
    d = 0.5 * np.asarray(edge) * (1.0 - np.asarray(sf))
    return np.hypot(height, d) - d


def _bilinear(cell: np.ndarray, st: np.ndarray) -> np.ndarray:
    """Bilinear interpolation: cell (m, 4, d) corners, st (m, k, 2) parameters -> (m, k, d)."""
    s, t = st[..., 0:1], st[..., 1:2]
    return ((1 - s) * (1 - t) * cell[:, None, 0] + s * (1 - t) * cell[:, None, 1]
            + s * t * cell[:, None, 2] + (1 - s) * t * cell[:, None, 3])


def _direction_lengths(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 2) mean length of edges (0, 2) and of edges (1, 3) of each face."""
    p = points[faces]
    e = np.linalg.norm(np.roll(p, -1, axis=1) - p, axis=2)
    return np.column_stack([(e[:, 0] + e[:, 2]) / 2, (e[:, 1] + e[:, 3]) / 2])


def initial_kirigami(topology: KirigamiTopology, base_faces: np.ndarray, B: np.ndarray, Bbar: np.ndarray,
                     eta2: np.ndarray, sf: np.ndarray):
    """Return (M (V, 3), Mbar (V, 2)) fitted to the base pair.

    eta2 (m,) expansion per base face (ignored for flat faces), sf (m,) top-size factor.
    """
    V = topology.n_vertices
    faces = topology.faces
    kind = topology.face_kind
    face_base = topology.face_base
    M = np.zeros((V, 3))
    Mbar = np.zeros((V, 2))

    a_dir = _direction_lengths(B, base_faces)        # (m, 2) sizes in B
    L_dir = _direction_lengths(Bbar, base_faces)     # (m, 2) cell sizes in B-bar
    cells = Bbar[base_faces]                          # (m, 4, 2)

    # copies of base vertices sit on the base vertex in M
    copies = topology.base_vertex >= 0
    M[copies] = B[topology.base_vertex[copies]]

    # edge slots: on the B-bar edge, keeping the base edge's length (tau from each end)
    side = np.flatnonzero(kind == SIDE)
    f_base = face_base[side]
    k = _side_index(topology, side)
    w0 = Bbar[base_faces[f_base, k]]
    w1 = Bbar[base_faces[f_base, (k + 1) % 4]]
    a_e = np.linalg.norm(B[base_faces[f_base, (k + 1) % 4]] - B[base_faces[f_base, k]], axis=1)
    L_e = np.linalg.norm(w1 - w0, axis=1)
    tau = (0.5 * (1.0 - a_e / np.maximum(L_e, 1e-300)))[:, None]
    Mbar[faces[side, 0]] = w0 + tau * (w1 - w0)
    Mbar[faces[side, 1]] = w1 - tau * (w1 - w0)

    # flat faces keep their size, centred in their cell (their corners are the flaps' feet)
    flat = np.flatnonzero(kind == FLAT)
    if len(flat):
        fb = face_base[flat]
        ratio = a_dir[fb] / np.maximum(L_dir[fb], 1e-300)
        st = 0.5 + (_CORNER_PARAMS[None] - 0.5) * ratio[:, None, :]
        Mbar[faces[flat].ravel()] = _bilinear(cells[fb], st).reshape(-1, 2)

    # box tops: s_f times the face in the cell's centre; in M lifted by the box height
    top = np.flatnonzero(kind == TOP)
    fb = face_base[top]
    ratio = sf[fb, None] * a_dir[fb] / np.maximum(L_dir[fb], 1e-300)
    st = 0.5 + (_CORNER_PARAMS[None] - 0.5) * ratio[:, None, :]
    Mbar[faces[top].ravel()] = _bilinear(cells[fb], st).reshape(-1, 2)

    p = B[base_faces[fb]]
    centre = p.mean(axis=1)
    normal = quad_normals(p)
    edge = a_dir[fb].mean(axis=1)
    h = box_height(edge, eta2[fb], sf[fb])
    tops = centre[:, None] + sf[fb, None, None] * (p - centre[:, None]) + (h[:, None] * normal)[:, None]
    M[faces[top].ravel()] = tops.reshape(-1, 3)

    # a flap over a boundary edge has no neighbour to agree with: develop it from M about its top edge
    on_boundary = np.flatnonzero(topology.base_boundary_edge[topology.face_base_edge[side]])
    if len(on_boundary):
        quad = faces[side[on_boundary]]                    # (s_a, s_b, t_{k+1}, t_k)
        t0, t1 = quad[:, 3], quad[:, 2]
        d3, d2 = M[t1] - M[t0], Mbar[t1] - Mbar[t0]
        # a collapsed top edge (pyramid apex, s_f = 0) has no direction: take the base edge's
        collapsed = np.linalg.norm(d3, axis=1) <= 1e-9 * np.linalg.norm(M[quad[:, 1]] - M[quad[:, 0]], axis=1)
        d3[collapsed] = M[quad[collapsed, 1]] - M[quad[collapsed, 0]]
        d2[collapsed] = Mbar[quad[collapsed, 1]] - Mbar[quad[collapsed, 0]]
        u3, u2 = unit(d3), unit(d2)
        out2 = np.column_stack([u2[:, 1], -u2[:, 0]])      # right of t_k -> t_{k+1}: away from the top
        for foot in (quad[:, 0], quad[:, 1]):
            rel = M[foot] - M[t0]
            along = np.einsum("ij,ij->i", rel, u3)
            across = np.linalg.norm(rel - along[:, None] * u3, axis=1)
            Mbar[foot] = Mbar[t0] + along[:, None] * u2 + across[:, None] * out2
    return M, Mbar


def _side_index(topology: KirigamiTopology, side_faces: np.ndarray) -> np.ndarray:
    """Which edge (0..3) of its base face each side face stands on."""
    # side faces follow their box's top face in order 1..4 (see topology.boxes)
    top_index = np.flatnonzero(topology.face_kind == TOP)
    box_of = np.searchsorted(top_index, side_faces, side="right") - 1
    return side_faces - top_index[box_of] - 1
