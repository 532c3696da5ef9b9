"""Thick plates: the recipe of every face's plate in its own frame, and the plates placed on M or M-bar.

A plate is a hexahedron with planar faces (:data:`HEX_FACES`, :data:`HEX_EDGES`): vertices 0..3
on the membrane surface (in the face's vertex order), 4..7 on the far side. An edge of zero length
(the apex of a pyramid, s_f = 0) makes a triangular prism (two vertices coincide); faces of zero
area (the pyramid's top) get no plate and are listed in ``skipped``. How the side planes are
chosen (square cuts, mitred folds, relief) is :mod:`kirigami_fab.fabrication.plate_joints`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._arrays import frozen_array
from ..errors import DesignError
from ..topology.model import KirigamiTopology

SIDES = ("outside", "inside")   # outside: along M's face normals (the +z side of M-bar, where boxes stand)
JOINTS = ("mitre", "square")

CUT, FOLD, COLLAPSED, SEAM = 0, 1, 2, 3  # kinds of a face edge in a recipe (SEAM: a cut that closes in M)

#: the faces of a plate's hexahedron as corner loops, outward (counter-clockwise) for sign +1, in the
#: row order of :attr:`Plates.normals`: membrane cap, far cap, then the sides of face edges 0..3
HEX_FACES = ((3, 2, 1, 0), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))
#: its 12 edges: the membrane cap's, the far cap's, then corner k to 4 + k
HEX_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7))


@dataclass(frozen=True, eq=False)
class PlateRecipe:
    """Shape of every plate in its face's frame (the same for the folded and the flat state).

    thickness  plate thickness (mm)
    sign       +1: material along the face normals (side "outside"), -1: against them
    edge_kind  (F, 4) int8  CUT, FOLD or COLLAPSED for edge k (corner k -> k+1) of each face
    tilt       (F, 4) angle (rad) of the side plane from the face normal, toward the face's outside
               direction u: its normal is cos(tilt) u + sin(tilt) n (0 = square)
    setback    (F, 4) distance (mm) of the side plane from the edge, on the membrane surface
    keep       (F,) bool  faces that get a plate (False: degenerate, see ``skipped``)
    skipped    {face: reason}
    """

    thickness: float
    sign: int
    joint: str
    edge_kind: np.ndarray
    tilt: np.ndarray
    setback: np.ndarray
    keep: np.ndarray
    skipped: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("edge_kind", "tilt", "setback", "keep"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))

    @property
    def side(self) -> str:
        return SIDES[0] if self.sign > 0 else SIDES[1]


@dataclass(frozen=True, eq=False)
class Plates:
    """Placed plates (one per kept face).

    vertices  (P, 8, 3) hexahedron corners: 0..3 membrane side in face order, 4..7 far side
    normals   (P, 6, 3), offsets (P, 6): the plate is {x : normals . x <= offsets}
              (rows: membrane cap, far cap, side planes of edges 0..3)
    face      (P,) index of the face of M each plate belongs to
    labels    (P,) names ("F<face>" unless given)
    collapsed (P, 4) bool: edge k has zero length (vertices k, k+1 and 4+k, 5+k coincide)
    unfit     faces whose plate turns inside out (too thick for the face); :func:`thicken` skips them
    """

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    face: np.ndarray
    labels: tuple
    collapsed: np.ndarray
    thickness: float
    sign: int
    unfit: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self):
        for name in ("vertices", "normals", "offsets", "face", "collapsed", "unfit"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))

    def __len__(self) -> int:
        return len(self.face)

    @cached_property
    def volumes(self) -> np.ndarray:
        """(P,) volume of each plate (divergence theorem over its planar faces, exact)."""
        return frozen_array(np.abs(_hexahedron_volumes(self.vertices)))

    @property
    def volume(self) -> float:
        return float(self.volumes.sum())

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) min and max corner over all plates."""
        if not len(self):
            return frozen_array(np.zeros((2, 3)))
        v = self.vertices.reshape(-1, 3)
        return frozen_array(np.stack([v.min(axis=0), v.max(axis=0)]))

    def polygons(self, i: int) -> tuple[np.ndarray, list[list[int]]]:
        """Distinct corners (k, 3) of plate ``i`` and its faces as outward (CCW) index lists."""
        points, loops, _ = self.faces_of(i)
        return points, loops

    def faces_of(self, i: int) -> tuple[np.ndarray, list[list[int]], list[int]]:
        """:meth:`polygons` plus, per face, its row in ``normals``/``offsets`` (its exact plane)."""
        collapsed = self.collapsed[i]
        keep = np.ones(8, dtype=bool)
        remap = np.arange(8)
        for k in np.flatnonzero(collapsed):       # corner k+1 merges into corner k
            j = (k + 1) % 4
            keep[j] = keep[4 + j] = False
            remap[j], remap[4 + j] = remap[k], remap[4 + k]
        index = np.cumsum(keep) - 1
        remap = index[remap]
        faces = [(HEX_FACES[row], row) for row in range(6) if row < 2 or not collapsed[row - 2]]
        loops, rows = [], []
        for f, row in faces:
            loop = [int(remap[j]) for j in (f if self.sign > 0 else f[::-1])]
            loop = [v for n, v in enumerate(loop) if v != loop[n - 1]]
            if len(loop) >= 3:
                loops.append(loop)
                rows.append(row)
        return self.vertices[i][keep], loops, rows


class FaceGeometry:
    """Per face: unit normal, plane offset, area; per face edge: unit direction, length, out, midpoint."""

    def __init__(self, points: np.ndarray, faces: np.ndarray):
        p = points[faces]                                          # (F, 4, 3)
        cross = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        norm = np.linalg.norm(cross, axis=1)
        self.area = 0.5 * norm
        self.normal = cross / np.where(norm > 0, norm, 1.0)[:, None]
        self.offset = np.einsum("ij,ij->i", self.normal, p.mean(axis=1))
        e = np.roll(p, -1, axis=1) - p
        self.length = np.linalg.norm(e, axis=2)
        self.direction = e / np.where(self.length > 0, self.length, 1.0)[..., None]
        out = np.cross(self.direction, self.normal[:, None, :])    # in-plane, away from the face
        self.out = out / np.maximum(np.linalg.norm(out, axis=2), 1e-300)[..., None]
        self.mid = 0.5 * (p + np.roll(p, -1, axis=1))


def place_plates(points: np.ndarray, topology: KirigamiTopology, recipe: PlateRecipe, *, labels=None) -> Plates:
    """The recipe's plates on any placement of the faces (M-bar for the flat sheet)."""
    geo = FaceGeometry(np.asarray(points, dtype=np.float64), topology.faces)
    normals, offsets = side_planes(geo, recipe)
    return build_plates(geo, topology, recipe, normals, offsets, labels)


def side_planes(geo: FaceGeometry, recipe: PlateRecipe):
    n = np.repeat(geo.normal[:, None, :], 4, axis=1)
    c, s = np.cos(recipe.tilt)[..., None], np.sin(recipe.tilt)[..., None]
    normals = c * geo.out + s * n
    anchor = geo.mid - recipe.setback[..., None] * geo.out
    offsets = np.einsum("fkj,fkj->fk", normals, anchor)
    return normals, offsets


def build_plates(geo: FaceGeometry, topology: KirigamiTopology, recipe: PlateRecipe, side_n, side_d, labels) -> Plates:
    keep = np.flatnonzero(recipe.keep)
    collapsed = recipe.edge_kind[keep] == COLLAPSED
    n = geo.normal[keep]
    d = geo.offset[keep]
    side_n, side_d = side_n[keep], side_d[keep]
    t = recipe.thickness * recipe.sign
    k = np.arange(4)
    prev_edge = np.where(collapsed[:, (k - 1) % 4], (k - 2) % 4, (k - 1) % 4)
    next_edge = np.where(collapsed, (k + 1) % 4, k)
    rows = np.arange(len(keep))[:, None]
    A = np.stack([np.repeat(n[:, None, :], 4, axis=1), side_n[rows, prev_edge], side_n[rows, next_edge]], axis=2)
    det = np.linalg.det(A)
    singular = np.abs(det) < 1e-9
    if singular.any():
        f = int(keep[np.nonzero(singular)[0][0]])
        raise DesignError(f"face {f}: two side planes of its plate are parallel; cannot build the plate")
    rhs = np.stack([np.repeat(d[:, None], 4, axis=1), side_d[rows, prev_edge], side_d[rows, next_edge]], axis=2)
    bottom = np.linalg.solve(A, rhs[..., None])[..., 0]
    rhs[..., 0] += t
    top = np.linalg.solve(A, rhs[..., None])[..., 0]
    vertices = np.concatenate([bottom, top], axis=1)
    unfit = keep[_unfit(vertices, geo.direction[keep], n, collapsed)]
    if labels is None:
        names = tuple(f"F{int(f)}" for f in keep)
    else:
        labels = list(labels)
        if len(labels) != len(topology.faces):
            raise DesignError(f"plate labels: expected one per face ({len(topology.faces)}), got {len(labels)}")
        names = tuple(str(labels[f]) for f in keep)
    s = recipe.sign
    caps_n = np.stack([-s * n, s * n], axis=1)
    caps_d = np.stack([-s * d, s * (d + t)], axis=1)
    return Plates(vertices=vertices, normals=np.concatenate([caps_n, side_n], axis=1),
                  offsets=np.concatenate([caps_d, side_d], axis=1), face=keep, labels=names,
                  collapsed=collapsed, thickness=recipe.thickness, sign=recipe.sign, unfit=unfit)


def _unfit(vertices, direction, normal, collapsed):
    """(P,) bool: plates whose caps turn inside out (the thickness is too large for the face)."""
    bad = np.zeros(len(vertices), dtype=bool)
    for cap in (vertices[:, :4], vertices[:, 4:]):
        e = np.roll(cap, -1, axis=1) - cap
        along = np.einsum("fkj,fkj->fk", e, direction)
        bad |= ((along <= 0) & ~collapsed).any(axis=1)
        turn = np.einsum("fkj,fj->fk", np.cross(e, np.roll(e, -1, axis=1)), normal)
        both = ~collapsed & ~np.roll(collapsed, -1, axis=1)
        ref = np.linalg.norm(e, axis=2)
        bad |= ((turn < -1e-9 * ref * np.roll(ref, -1, axis=1)) & both).any(axis=1)
    return bad


def _hexahedron_volumes(v: np.ndarray) -> np.ndarray:
    """Signed volumes of (P, 8, 3) hexahedra with planar faces (positive for the +n side)."""
    total = np.zeros(len(v))
    for face in HEX_FACES:
        a = v[:, face[0]]
        for j in (1, 2):
            b, c = v[:, face[j]], v[:, face[j + 1]]
            total += np.einsum("ij,ij->i", a, np.cross(b, c))
    return total / 6.0
