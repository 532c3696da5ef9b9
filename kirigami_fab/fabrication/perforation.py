"""Perforated folds: a cut/bridge pattern fitted exactly to each fold edge.

For a fold of length ``L`` with preset cut ``c``, bridge ``b`` and end bridge ``e`` (at both
ends, next to the vertices), the number of cuts is ``n = round((L - 2e + b) / (c + b))``
(at least 1) and every length is scaled by ``F = L / (n c + (n - 1) b + 2 e)`` so that the
pattern ``e, c, b, c, ..., c, e`` fills the edge exactly and ends on bridges (FreeCAD
SheetMetal's perforation fit). A fold too short for one cut of ``min_feature`` between its
end bridges gets no cut. The cuts are real line segments (laser software ignores dash styles);
with geometric kerf compensation each is shortened by kerf/2 at both ends so the slit burnt
has the fitted length.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import frozen_array


@dataclass(frozen=True, eq=False)
class Perforation:
    """segments (k, 2, 2) cut segments as drawn (kerf already applied); fold (k,) the fold each belongs to.

    Cut, bridge, end (m,) fitted lengths per fold (0 where the fold got no cut).
    """

    segments: np.ndarray
    fold: np.ndarray
    n_cuts: np.ndarray
    cut: np.ndarray
    bridge: np.ndarray
    end: np.ndarray

    def __post_init__(self):
        for name in ("segments", "fold", "n_cuts", "cut", "bridge", "end"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))


def fit_pattern(lengths, cut: float, bridge: float, end_bridge: float, min_feature: float = 0.0):
    """(n_cuts, F) per fold: cuts and the scale making ``e c b c ... c e`` fill each length."""
    L = np.asarray(lengths, dtype=np.float64)
    n = np.rint((L - 2 * end_bridge + bridge) / (cut + bridge)).astype(np.int64)
    n = np.maximum(n, 1)
    F = L / (n * cut + (n - 1) * bridge + 2 * end_bridge)
    too_short = (L - 2 * end_bridge) < max(min_feature, 1e-9)
    n = np.where(too_short, 0, n)
    F = np.where(too_short, 0.0, F)
    return n, F


def perforate(segments: np.ndarray, cut: float, bridge: float, end_bridge: float, kerf: float = 0.0,
              min_feature: float = 0.0) -> Perforation:
    """Cut segments along every fold segment (m, 2, 2)."""
    segments = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    d = segments[:, 1] - segments[:, 0]
    L = np.linalg.norm(d, axis=1)
    n, F = fit_pattern(L, cut, bridge, end_bridge, min_feature)
    fold = np.repeat(np.arange(len(L)), n)
    k = np.arange(len(fold)) - np.repeat(np.cumsum(n) - n, n)        # cut number within its fold
    c, b, e = (cut * F)[fold], (bridge * F)[fold], (end_bridge * F)[fold]
    start = e + k * (c + b) + kerf / 2.0
    stop = e + k * (c + b) + c - kerf / 2.0
    ok = stop - start > 1e-6
    u = d[fold] / np.maximum(L[fold], 1e-300)[:, None]
    p0 = segments[fold, 0]
    segs = np.stack([p0 + start[:, None] * u, p0 + stop[:, None] * u], axis=1)[ok]
    return Perforation(segments=segs, fold=fold[ok], n_cuts=n, cut=cut * F, bridge=bridge * F, end=end_bridge * F)
