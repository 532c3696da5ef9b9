"""Shapes of the M-bar holes (paper 3.1, 3.2, 3.3.2): a CB hole is a kite (eq.

1: the two sides at each box corner are equally long), a C hole a rhombus (all four sides
equal).
"""
from __future__ import annotations

import numpy as np

from ..topology.model import TOP


def hole_sides(Mbar: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """(k,) side lengths of a hole loop, side i from loop[i] to loop[i + 1]."""
    p = np.asarray(Mbar)[loop]
    return np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)


def quad_holes(result) -> list[tuple[np.ndarray, int]]:
    """The 4-sided holes of a CB / C result, each rotated so that loop[0] is a box-top corner.

    With the base vertex it closes into.
    """
    t = result.topology
    out = []
    for loop, v in zip(t.holes, t.hole_base_vertex, strict=True):
        if len(loop) != 4:
            continue
        is_top = t.top_face[loop] >= 0
        start = int(np.argmax(is_top))
        out.append((np.roll(loop, -start), int(v)))
    return out


def kite_errors(result) -> np.ndarray:
    """(h,) per 4-sided hole: max | |t p| - |t p'| | over its two box corners t (p, p' the neighbours).

    Relative to the hole's mean side. Zero for a kite of eq. (1).
    """
    errors = []
    for loop, _ in quad_holes(result):
        s = hole_sides(result.Mbar, loop)       # t0-p0, p0-t1, t1-p1, p1-t0
        errors.append(max(abs(s[0] - s[3]), abs(s[1] - s[2])) / s.mean())
    return np.array(errors)


def rhombus_errors(result) -> np.ndarray:
    """(h,) per 4-sided hole: (max side - min side) / mean side. Zero for a rhombus."""
    errors = []
    for loop, _ in quad_holes(result):
        s = hole_sides(result.Mbar, loop)
        errors.append((s.max() - s.min()) / s.mean())
    return np.array(errors)


def box_top_corners(result) -> np.ndarray:
    """(boxes, 4) M vertices of every box top (corner k over base corner k)."""
    t = result.topology
    return t.faces[t.face_kind == TOP]


def total_hole_area(result) -> float:
    """Total area of the holes of M-bar (shoelace over every hole loop).

    The material the boxes take out of the sheet (smaller is better, Fig. 14).
    """
    total = 0.0
    for loop in result.topology.holes:          # loops, not faces: a few hundred
        p = np.asarray(result.Mbar)[loop]
        x, y = p[:, 0], p[:, 1]
        total += 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    return total
