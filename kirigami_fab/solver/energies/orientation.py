"""Orientation of the unfolding.

E_iso cannot tell a face of M-bar from its mirror image, so a face may flip over during the
optimisation and leave an uncuttable sheet. This one-sided term, r = min(0, A(f) - A_min(f)) / s^2
on the signed area A of each M-bar face, is zero on every valid unfolding and pushes back only
faces that shrink towards a flip.
"""
from __future__ import annotations

import numpy as np

from ..blocks import Jacobian, NonlinearBlock
from ..unknowns import Unknowns


def signed_areas(Mbar: np.ndarray, faces: np.ndarray) -> np.ndarray:
    p = Mbar[faces]
    x, y = p[..., 0], p[..., 1]
    return 0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)


def orientation_block(unknowns: Unknowns, faces: np.ndarray, min_area: np.ndarray, scale: float,
                      weight: float = 1.0, unknown: str = "Mbar", name: str = "orientation") -> NonlinearBlock:
    """``min_area`` (F,) the area below which a face is pushed back (0 disables a face).

    ``unknown`` the 2-D points the faces index (M-bar; B-bar in the correspondence).
    """
    active_faces = np.flatnonzero(min_area > 0)
    f = faces[active_faces]
    floor = min_area[active_faces]
    n = len(f)
    cols = unknowns.columns(unknown, f).reshape(n, 8)            # x0 y0 x1 y1 ...
    rows = np.repeat(np.arange(n), 8)
    k = np.sqrt(weight) / scale**2

    def evaluate(x: np.ndarray) -> Jacobian:
        p = unknowns.view(x, unknown)[f]                         # (n, 4, 2)
        xs, ys = p[..., 0], p[..., 1]
        area = 0.5 * (xs * np.roll(ys, -1, axis=1) - np.roll(xs, -1, axis=1) * ys).sum(axis=1)
        active = (area < floor).astype(float)
        d_x = 0.5 * (np.roll(ys, -1, axis=1) - np.roll(ys, 1, axis=1))
        d_y = 0.5 * (np.roll(xs, 1, axis=1) - np.roll(xs, -1, axis=1))
        vals = np.stack([d_x, d_y], axis=2).reshape(n, 8) * (k * active)[:, None]
        return Jacobian(k * active * (area - floor), rows, cols.ravel(), vals.ravel())

    return NonlinearBlock(name, n, evaluate)


def corner_areas(Mbar: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, corners) signed area of the triangle at every corner (previous, corner, next): > 0 where convex."""
    p = Mbar[faces]
    a = np.roll(p, -1, axis=1) - p
    b = np.roll(p, 1, axis=1) - p
    return 0.5 * (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


def corner_orientation_block(unknowns: Unknowns, faces: np.ndarray, min_corner: np.ndarray, scale: float,
                             weight: float = 1.0) -> NonlinearBlock:
    """One-sided r = min(0, A_k(f) - A_min) / s^2 on the corner triangles of every M-bar face.

    The area term alone lets a quad keep its area while two neighbouring corners turn reflex (a top
    edge collapses, and the face becomes a bow-tie the cutter cannot follow). ``min_corner`` (F, corners):
    the corner area below which it is pushed back (0 disables a corner).
    """
    face_index, corner_index = np.nonzero(min_corner > 0)
    n_corners = faces.shape[1]
    here = faces[face_index, corner_index]
    after = faces[face_index, (corner_index + 1) % n_corners]
    before = faces[face_index, (corner_index - 1) % n_corners]
    floor = min_corner[face_index, corner_index]
    n = len(here)
    cols = np.concatenate([unknowns.columns("Mbar", here), unknowns.columns("Mbar", after),
                           unknowns.columns("Mbar", before)], axis=1)
    rows = np.repeat(np.arange(n), 6)
    k = np.sqrt(weight) / scale**2

    def evaluate(x: np.ndarray) -> Jacobian:
        Mbar = unknowns.view(x, "Mbar")
        p, q, o = Mbar[here], Mbar[after], Mbar[before]
        a, b = q - p, o - p
        area = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        active = (area < floor).astype(float)
        d_here = 0.5 * np.column_stack([q[:, 1] - o[:, 1], o[:, 0] - q[:, 0]])
        d_after = 0.5 * np.column_stack([b[:, 1], -b[:, 0]])
        d_before = 0.5 * np.column_stack([-a[:, 1], a[:, 0]])
        vals = np.concatenate([d_here, d_after, d_before], axis=1) * (k * active)[:, None]
        return Jacobian(k * active * (area - floor), rows, cols.ravel(), vals.ravel())

    return NonlinearBlock("corner_orientation", n, evaluate)
