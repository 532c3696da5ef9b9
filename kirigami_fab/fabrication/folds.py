"""Fold lines of M-bar: its interior edges, with the fold angle and side taken from M.

Sign convention (kirigami_fab.result.fold_angles): a positive angle is a mountain fold seen
from the +z side of M-bar (the side the boxes stand out of); it closes toward -z ("bottom").
A negative angle is a valley fold and closes toward +z ("top"). Mountain and valley folds go
on separate layers so each can get its own pattern, or be scored from the opposite side.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import frozen_array

#: folds flatter than this (radians) are not folded at all (Export Paper Model uses pi/360)
FLAT_FOLD = np.pi / 360


@dataclass(frozen=True, eq=False)
class FoldLines:
    """Fold edges of (a part of) M-bar.

    edge      (m,) int    index into topology.edges
    segments  (m, 2, 2)   endpoints in M-bar coordinates, running edges[:,0] -> edges[:,1]
    angle     (m,) float  signed fold angle (radians)
    faces     (m, 2) int  face on the left (0) and right (1) of the segment
    """

    edge: np.ndarray
    segments: np.ndarray
    angle: np.ndarray
    faces: np.ndarray

    def __post_init__(self):
        for name in ("edge", "segments", "angle", "faces"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))

    @property
    def mountain(self) -> np.ndarray:
        return self.angle > 0

    @property
    def rho(self) -> np.ndarray:
        """(m,) unsigned fold angle (pi minus the dihedral angle)."""
        return np.abs(self.angle)

    @property
    def lengths(self) -> np.ndarray:
        return np.linalg.norm(self.segments[:, 1] - self.segments[:, 0], axis=1)

    @property
    def closes_toward(self) -> np.ndarray:
        """(m,) str array 'bottom' (mountain) or 'top' (valley)."""
        return np.where(self.mountain, "bottom", "top")

    def __len__(self):
        return len(self.edge)


def fold_lines(result, face_mask: np.ndarray | None = None, flat: float = FLAT_FOLD) -> FoldLines:
    """Fold edges whose two faces are both in ``face_mask`` (all faces by default), flatter ones dropped."""
    topo = result.topology
    ef = topo.edge_faces
    keep = topo.fold_edges.copy()
    if face_mask is not None:
        keep &= face_mask[np.maximum(ef[:, 0], 0)] & face_mask[np.maximum(ef[:, 1], 0)]
    angles = np.asarray(result.fold_angles)
    keep &= np.abs(angles) >= flat
    idx = np.flatnonzero(keep)
    seg = np.asarray(result.Mbar)[topo.edges[idx]]
    return FoldLines(edge=idx, segments=seg, angle=angles[idx], faces=ef[idx])


def joint_edges(result, part_of_face: np.ndarray) -> np.ndarray:
    """Indices of fold edges of M-bar whose two faces lie in different parts (split lines)."""
    topo = result.topology
    ef = topo.edge_faces
    fold = np.flatnonzero(topo.fold_edges)
    return fold[part_of_face[ef[fold, 0]] != part_of_face[ef[fold, 1]]]
