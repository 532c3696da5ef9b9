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
