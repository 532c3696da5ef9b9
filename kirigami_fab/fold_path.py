"""A folding path from the unfolding M-bar (t = 0) to the folded kirigami M (t = 1).

Box kirigami is in general not rigidly foldable, so there is no exact rigid motion of the
sheet between the two states; this module gives the motion a viewer or an animation needs.

Every face moves rigidly. Its motion from M-bar to M is fitted (Kabsch); the faces are joined
in a spanning tree across fold edges, rooted at the face nearest the middle of the sheet, and
each face's motion *relative to its parent* is interpolated along its screw axis (ScLERP). A
relative motion across a fold is a rotation about the fold line, so faces joined in the tree
stay joined along their fold at every t and the fold angle grows linearly with t; only the
folds that close loops of the tree may part between the end states.

* :meth:`FoldPath.face_points` -- (F, 4, 3) corners of every face moved rigidly.
* :meth:`FoldPath.vertices` -- (V, 3) a connected sheet: every vertex the mean of the rigidly
  moved copies of it in its faces, corrected so t = 0 gives M-bar and t = 1 gives M exactly.

Both are exact at the end states (``face_points`` up to the fit residual of a face's rigid
motion, bounded by the solver's isometry and planarity errors: :attr:`FoldPath.fit_residual`).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial.transform import Rotation

from ._arrays import frozen_array
from .errors import DesignError
from .mesh.polygon_arrays import face_adjacency_graph, kept_halfedges


def kabsch(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best rigid motions of point sets, batched.

    source, target  (..., k, 3) corresponding points
    returns         rotations (..., 3, 3) proper (det +1), source centroids (..., 3),
                    target centroids (..., 3), with target ~ (source - c0) @ R.T + c1
    """
    c0 = source.mean(axis=-2)
    c1 = target.mean(axis=-2)
    h = np.einsum("...ki,...kj->...ij", source - c0[..., None, :], target - c1[..., None, :])
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(np.einsum("...ij,...jk->...ik", u, vt)))
    d = np.where(d == 0, 1.0, d)
    fix = np.ones(h.shape[:-2] + (3,))
    fix[..., 2] = d
    rot = np.einsum("...ji,...j,...kj->...ik", vt, fix, u)
    return rot, c0, c1


def rotation_log(rot: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vectors (axis * angle, angle in [0, pi]) of rotations (..., 3, 3)."""
    flat = rot.reshape(-1, 3, 3)
    return Rotation.from_matrix(flat).as_rotvec().reshape(rot.shape[:-2] + (3,))


def rotation_exp(rotvec: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations of rotation vectors (..., 3) (Rodrigues' formula)."""
    theta = np.linalg.norm(rotvec, axis=-1)
    safe = np.where(theta > 0, theta, 1.0)
    k = rotvec / safe[..., None]
    kx = np.zeros(rotvec.shape[:-1] + (3, 3))
    kx[..., 0, 1], kx[..., 0, 2] = -k[..., 2], k[..., 1]
    kx[..., 1, 0], kx[..., 1, 2] = k[..., 2], -k[..., 0]
    kx[..., 2, 0], kx[..., 2, 1] = -k[..., 1], k[..., 0]
    s = np.sin(theta)[..., None, None]
    c = (1 - np.cos(theta))[..., None, None]
    return np.eye(3) + s * kx + c * np.einsum("...ij,...jk->...ik", kx, kx)


@dataclass(frozen=True, eq=False)
class FoldPath:
    """Rigid per-face motion from ``flat`` (t = 0) to ``folded`` (t = 1).

    flat    (V, 3) or (V, 2) positions of the unfolding (M-bar; 2D gets z = 0)
    folded  (V, 3) positions of the folded kirigami (M)
    faces   (F, 4) vertex indices shared by both (a repeated corner is allowed)
    """

    flat: np.ndarray
    folded: np.ndarray
    faces: np.ndarray

    def __post_init__(self):
        flat = np.asarray(self.flat, dtype=np.float64)
        folded = np.asarray(self.folded, dtype=np.float64)
        faces = np.asarray(self.faces)
        if flat.ndim == 2 and flat.shape[1] == 2:
            flat = np.column_stack([flat, np.zeros(len(flat))])
        if flat.ndim != 2 or flat.shape[1] != 3:
            raise DesignError(f"fold path: flat positions must have shape (V, 2) or (V, 3), got {flat.shape}")
        if folded.shape != flat.shape:
            raise DesignError(f"fold path: folded positions have shape {folded.shape}, flat ones {flat.shape}")
        if faces.ndim != 2 or faces.shape[1] != 4 or len(faces) == 0:
            raise DesignError(f"fold path: faces must have shape (F, 4) with F > 0, got {faces.shape}")
        if not np.issubdtype(faces.dtype, np.integer) or faces.min() < 0 or faces.max() >= len(flat):
            raise DesignError(f"fold path: face indices must be integers in 0..{len(flat) - 1}")
        if not (np.isfinite(flat).all() and np.isfinite(folded).all()):
            raise DesignError("fold path: positions must be finite")
        object.__setattr__(self, "flat", frozen_array(flat))
        object.__setattr__(self, "folded", frozen_array(folded))
        object.__setattr__(self, "faces", frozen_array(faces, dtype=np.int64))

    @classmethod
    def from_result(cls, result) -> "FoldPath":
        """The path of a :class:`~kirigami_fab.result.KirigamiResult` (M-bar -> M)."""
        return cls(result.Mbar, result.M, result.faces)

    # ---- rigid motions: each face's, and the spanning tree ------------------------------------
    @cached_property
    def _face_motion(self):
        """(F, 3, 3), (F, 3): x -> R x + d takes a face of flat onto the same face of folded."""
        rot, c0, c1 = kabsch(self.flat[self.faces], self.folded[self.faces])
        return rot, c1 - np.einsum("fij,fj->fi", rot, c0)

    @cached_property
    def _tree(self):
        """(parent (F,), levels: list of face index arrays, root first)."""
        f = self.faces
        n_f = len(f)
        graph = face_adjacency_graph(*kept_halfedges(f), n_f)
        n_comp, label = connected_components(graph, directed=False)
        centroid = self.flat[f].mean(axis=1)
        parent = np.full(n_f, -1, dtype=np.int64)
        depth = np.zeros(n_f, dtype=np.int64)
        for comp in range(n_comp):   # one tree per connected piece of the sheet (usually one)
            members = np.flatnonzero(label == comp)
            middle = centroid[members].mean(axis=0)
            root = members[np.argmin(np.linalg.norm(centroid[members] - middle, axis=1))]
            visit, pred = breadth_first_order(graph, root, directed=False, return_predecessors=True)
            parent[visit[1:]] = pred[visit[1:]]
            for face in visit[1:]:   # BFS order: a parent's depth is known before its child's
                depth[face] = depth[parent[face]] + 1
        levels = [np.flatnonzero(depth == d) for d in range(depth.max() + 1)]
        return parent, levels

    @cached_property
    def _relative_motion(self):
        """Each face's motion relative to its tree parent (the root's: relative to rest)."""
        rot, d = self._face_motion
        parent, _ = self._tree
        has = parent >= 0
        rel_rot, rel_d = rot.copy(), d.copy()
        p_rot, p_d = rot[parent[has]], d[parent[has]]
        # T_p^-1 T_f: x -> R_p^T (R_f x + d_f - d_p)
        rel_rot[has] = np.einsum("fji,fjk->fik", p_rot, rot[has])
        rel_d[has] = np.einsum("fji,fj->fi", p_rot, d[has] - p_d)
        return rel_rot, rel_d

    def _motion_at(self, t: float):
        rel_rot, rel_d = self._relative_motion
        step_rot, step_d = screw_fraction(rel_rot, rel_d, t)
        parent, levels = self._tree
        rot, d = step_rot.copy(), step_d.copy()
        for level in levels[1:]:
            p = parent[level]
            # T_f(t) = T_p(t) o S_f(t)
            rot[level] = np.einsum("fij,fjk->fik", rot[p], step_rot[level])
            d[level] = np.einsum("fij,fj->fi", rot[p], step_d[level]) + d[p]
        return rot, d

    @property
    def spanning_tree(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """(parent (F,) int, -1 at a root; levels: face index arrays by depth, roots first)."""
        return self._tree

    @cached_property
    def screws(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each face's motion relative to its tree parent as screw parameters (rotvec, centre, advance).

        Each (F, 3) (:func:`screw_axes`); composing them root first gives the path.
        """
        rel_rot, rel_d = self._relative_motion
        return tuple(frozen_array(a) for a in screw_axes(rel_rot, rel_d))

    @cached_property
    def fit_residual(self) -> np.ndarray:
        """(F,) RMS distance of a face's corners from its rigidly moved flat corners at t = 1."""
        moved = self.face_points(1.0)
        return frozen_array(np.sqrt(((moved - self.folded[self.faces]) ** 2).sum(axis=2).mean(axis=1)))

    @staticmethod
    def _check_t(t) -> float:
        t = float(t)
        if not 0.0 <= t <= 1.0:
            raise DesignError(f"fold path: t = {t} is outside 0..1 (0 flat, 1 folded)")
        return t

    def face_points(self, t: float) -> np.ndarray:
        """(F, 4, 3) the corners of every face, each face moved rigidly, at fold parameter t."""
        rot, d = self._motion_at(self._check_t(t))
        return np.einsum("fij,fkj->fki", rot, self.flat[self.faces]) + d[:, None, :]

    def vertices(self, t: float) -> np.ndarray:
        """(V, 3) the connected sheet at fold parameter t (exact: M-bar at 0, M at 1)."""
        t = self._check_t(t)
        mean = self._vertex_mean(self.face_points(t))
        return mean + t * (self.folded - self._vertex_mean_at_one)

    @cached_property
    def _vertex_mean_at_one(self) -> np.ndarray:
        return frozen_array(self._vertex_mean(self.face_points(1.0)))

    def _vertex_mean(self, corners: np.ndarray) -> np.ndarray:
        n = len(self.flat)
        index = self.faces.ravel()
        count = np.bincount(index, minlength=n).astype(np.float64)
        out = np.stack([np.bincount(index, weights=corners[..., k].ravel(), minlength=n) for k in range(3)], axis=1)
        used = count > 0
        out[used] /= count[used, None]
        out[~used] = self.flat[~used]   # vertices in no face stay where they are (not expected)
        return out


def fold_path(result) -> FoldPath:
    """The folding path of a solved kirigami; see :class:`FoldPath`."""
    return FoldPath.from_result(result)


def screw_fraction(rot: np.ndarray, shift: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The fraction t of rigid motions x -> R x + d along their screw axes, batched.

    rot (n, 3, 3), shift (n, 3) -> (rot_t (n, 3, 3), shift_t (n, 3)). Screw linear
    interpolation: a rotation by t * angle about the screw axis plus t times the slide along
    it, so a pure rotation about a line (a fold) keeps that line fixed for every t; t = 1
    gives the motion itself.
    """
    rotvec, centre, advance = screw_axes(rot, shift)
    partial = rotation_exp(t * rotvec)
    # x -> R_t (x - c) + c + t * advance
    moved = centre - np.einsum("nij,nj->ni", partial, centre) + advance * t
    if t == 1.0:             # exactly the motion itself at the end (no round-off of log/exp)
        return np.array(rot, dtype=np.float64), np.array(shift, dtype=np.float64)
    return partial, moved


def screw_axes(rot: np.ndarray, shift: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Screw parameters of rigid motions x -> R x + d, batched: (rotvec, centre, advance), each (n, 3).

    The fraction t of a motion (:func:`screw_fraction`) is x -> R(t rotvec) (x - centre) + centre
    + t advance: ``centre`` is a point on the screw axis and ``advance`` the slide along it (for a
    motion with (almost) no rotation: centre 0 and advance the whole shift).
    """
    rotvec = rotation_log(rot)
    theta = np.linalg.norm(rotvec, axis=-1)
    turning = theta > 1e-6
    axis = np.where(turning[:, None], rotvec / np.where(turning, theta, 1.0)[:, None], 0.0)
    slide = np.einsum("ni,ni->n", axis, shift)[:, None] * axis
    perp = shift - slide
    # a point on the screw axis: (I - R) p = perp, p = (perp + cot(theta/2) axis x perp) / 2
    cot = np.where(turning, 1.0 / np.tan(np.where(turning, theta, 1.0) / 2), 0.0)
    centre = 0.5 * (perp + cot[:, None] * np.cross(axis, perp))
    centre[~turning] = 0.0   # (almost) no rotation: turn about the origin, then translate
    advance = np.where(turning[:, None], slide, shift)
    return rotvec, centre, advance
