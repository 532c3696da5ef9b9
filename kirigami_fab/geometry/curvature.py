"""Gauss curvature from edge lengths: the theorema egregium in orthogonal coordinates (paper 3.3.3).

Sign convention (used everywhere here): K > 0 on a sphere. For ds^2 = l1^2 du^2 + l2^2 dv^2 the
Liouville / Brioschi formula reads

    K l1 l2 = -[ d/du( (d l2/du) / l1 ) + d/dv( (d l1/dv) / l2 ) ],

with the minus sign (sphere: l1 = R cos v, l2 = R gives K = 1 / R^2 only with it; the paper's
eq. (3) prints it without, i.e. with the opposite sign of K). Discretely, with l1, l2 the mean
lengths of the u- and v-edges of each face of a grid quad mesh (the sampling steps cancel):

    K_ij = -[ D1( D1 l2 / l1 ) + D2( D2 l1 / l2 ) ]_ij / (l1 l2)_ij,

D1, D2 central differences over neighbouring faces, l1 / l2 between two faces their mean.

For a checkerboard (C) kirigami the box tops form a mesh T whose every edge belongs to exactly
one box top, and box tops are rigid: the edge lengths of T, and so K, can be read off the
unfolding M-bar alone (Fig. 9). :func:`unfolding_curvature` does that.
"""
from __future__ import annotations

import numpy as np

from ..kinds import get_kind
from ..topology.model import TOP


def liouville_curvature(l1: np.ndarray, l2: np.ndarray) -> np.ndarray:
    """(nv, nu) per-face K from per-face lengths l1 (u-edges) and l2 (v-edges); NaN on the border ring."""
    l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
    K = np.full(l1.shape, np.nan)
    # D1 along axis 1 (u), D2 along axis 0 (v)
    a = (l2[:, 1:] - l2[:, :-1]) / (0.5 * (l1[:, 1:] + l1[:, :-1]))        # (nv, nu-1) at u half steps
    b = (l1[1:, :] - l1[:-1, :]) / (0.5 * (l2[1:, :] + l2[:-1, :]))        # (nv-1, nu) at v half steps
    d1 = a[:, 1:] - a[:, :-1]                                             # (nv, nu-2)
    d2 = b[1:, :] - b[:-1, :]                                             # (nv-2, nu)
    K[1:-1, 1:-1] = -(d1[1:-1, :] + d2[:, 1:-1]) / (l1 * l2)[1:-1, 1:-1]
    return K


def _grid_shape(base) -> tuple[int, int]:
    if base.grid_shape is None:
        raise ValueError(f"{base.source}: curvature from edge lengths needs a structured grid base mesh")
    rows, cols = base.grid_shape
    return rows - 1, cols - 1


def face_lengths(points: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m,), (m,) mean length of the u-edges (0, 2) and of the v-edges (1, 3) of every face."""
    p = np.asarray(points)[faces]
    e = np.linalg.norm(np.roll(p, -1, axis=1) - p, axis=2)
    return 0.5 * (e[:, 0] + e[:, 2]), 0.5 * (e[:, 1] + e[:, 3])


def mesh_curvature(points: np.ndarray, base) -> np.ndarray:
    """(m,) per-face K of a grid quad mesh with vertices ``points`` (NaN on the border ring)."""
    nv, nu = _grid_shape(base)
    l1, l2 = face_lengths(points, base.faces)
    return liouville_curvature(l1.reshape(nv, nu), l2.reshape(nv, nu)).ravel()


def top_edge_lengths(points: np.ndarray, result) -> np.ndarray:
    """(e,) length of the box-top edge over every base edge, measured in ``points`` (M or M-bar).

    NaN for base edges that no box top runs along.
    """
    t = result.topology
    base = result.base
    tops = t.faces[t.face_kind == TOP]
    fb = t.face_base[t.face_kind == TOP]
    p = np.asarray(points)[tops]
    length = np.linalg.norm(np.roll(p, -1, axis=1) - p, axis=-1)          # (boxes, 4): edge k of the top
    edge_of = base.halfedge_edge.reshape(base.n_faces, 4)[fb]
    out = np.full(len(base.edges), np.nan)
    out[edge_of.ravel()] = length.ravel()
    return out


def unfolding_curvature(result, *, from_M: bool = False) -> np.ndarray:
    """(m,) per base face K of the top mesh T, from edge lengths of the box tops in M-bar (``from_M``: in M).

    Every edge of T must be a top edge (C kirigami, support structures).
    """
    base = result.base
    nv, nu = _grid_shape(base)
    t = result.topology
    tops = np.flatnonzero(t.top_face >= 0)
    over = base.faces[t.top_face[tops], t.top_corner[tops]]
    shared = len(np.unique(over)) == len(np.unique(t.closing_classes[tops]))
    if not shared:
        raise ValueError(f"{result.kind} kirigami: the box tops do not form one mesh (no shared box-top edge); "
                         "curvature from the unfolding needs C kirigami or a support structure")
    L = top_edge_lengths(result.M if from_M else result.Mbar, result)
    interior = ~base.boundary_edges
    if np.isnan(L[interior]).any():
        raise ValueError(f"{result.kind} kirigami: not every inner base edge carries a box-top edge; "
                         "curvature from the unfolding needs C kirigami or a support structure")
    e = L[base.halfedge_edge.reshape(base.n_faces, 4)]
    # a flat face on the boundary misses its outer edge: its opposite edge stands in for it
    l1 = np.where(np.isnan(e[:, 0]), e[:, 2], np.where(np.isnan(e[:, 2]), e[:, 0], 0.5 * (e[:, 0] + e[:, 2])))
    l2 = np.where(np.isnan(e[:, 1]), e[:, 3], np.where(np.isnan(e[:, 3]), e[:, 1], 0.5 * (e[:, 1] + e[:, 3])))
    K = liouville_curvature(l1.reshape(nv, nu), l2.reshape(nv, nu))
    # the ring next to the border ring reads lengths at T's border, where the top corners close
    # no hole (one box, or two across a flat face, fix them), so K is off by O(1) there
    # (docs/decisions.md, curvature read off the unfolding)
    K[1, :] = K[-2, :] = K[:, 1] = K[:, -2] = np.nan
    return K.ravel()


def exact_face_curvature(surface) -> np.ndarray:
    """(m,) exact K of a built-in surface at the parameter centre of every base face (1/mm^2)."""
    u0, u1, v0, v1 = surface.parameter_domain
    du, dv = (u1 - u0) / surface.nu, (v1 - v0) / surface.nv
    uc, vc = np.meshgrid(u0 + du * (np.arange(surface.nu) + 0.5), v0 + dv * (np.arange(surface.nv) + 0.5),
                         indexing="xy")
    return surface.gauss_curvature(uc, vc).ravel()


def face_field_on_M(result, per_base_face: np.ndarray) -> np.ndarray:
    """(F,) a per-base-face field carried to every face of M (for previews)."""
    return np.asarray(per_base_face)[result.topology.face_base]


def curvature_report(result) -> dict | None:
    """Per-base-face K read off the unfolding.

    For the report (None where it cannot be read: kinds without a seamless top mesh, base
    meshes that are not grids).
    """
    if not get_kind(result.kind).seamless_tops or result.base.grid_shape is None:
        return None
    try:
        K = unfolding_curvature(result)
    except ValueError:
        return None
    return {"convention": "K > 0 on a sphere; K l1 l2 = -[D1(D1 l2 / l1) + D2(D2 l1 / l2)] over the box-top "
                          "edge lengths of M-bar (paper eq. 3 with the sign of the smooth Liouville formula)",
            "unit": "1/mm^2", "per_base_face": [None if not np.isfinite(k) else float(k) for k in K]}
