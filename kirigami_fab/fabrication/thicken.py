"""Thick plates from the faces of a kirigami: mitred along folds, square along cuts (pure numpy).

Every face of M becomes a *plate*: the slab between the face's plane (the membrane surface, where
the hinge is) and that plane offset by the thickness ``t`` to the chosen side, bounded by one
side plane per edge.

* Cut edges end **square**: the side plane is perpendicular to the face through the edge.
* Fold edges use the ``joint``:
  - ``"mitre"`` -- the bisector plane of the dihedral between the two faces' planes (through
    their common line), shared exactly by both plates, so neighbours meet without overlap or
    gap at the folded angle. Unfolded, the mitres are V-grooves whose opening on the far side is
    ``2 t tan(rho/2)`` for a fold of angle ``rho`` closing toward the plates, which is the
    rigid-pivot hinge gap of a fold in sheet of thickness ``t``.
  - ``"square"`` -- the plates as a laser cuts them: perpendicular to the face, set back from the
    hinge line by half the hinge gap of that edge (``gaps``). Whether those gaps suffice is what
    :func:`interference` checks.
  A hinge gap ``g`` given with ``"mitre"`` sets each mitre back by ``g/2`` (measured on the
  membrane surface), i.e. a clearance.

Cut edges that close up in M (the box corners) end square too, or are mitred with
``seams="mitre"``. Where two plates that share only a corner in M still collide (the sides of two
boxes at a flat face's corner in CB, the two sides at an inside box corner), the square cut end
at that corner is bevelled about its edge until the plate stays on its side of the two faces'
bisector plane (:func:`relieve_corners`, on by default with mitres). Plates too thick for their
face (the far side would turn inside out) are skipped and reported, like degenerate faces.
:func:`interference` measures what overlap is left: total volume and the worst pairs.

Each plate is described once in its face's own frame by a :class:`PlateRecipe` (per edge a tilt
and a setback) and placed twice: on M (folded) and on M-bar (flat, the sheet as cut), so both
models hold the same solids. The folded mitres are built from the shared bisector planes, which
keeps them interference-free even where the solver left the faces slightly non-planar.

A plate is a hexahedron with planar faces: vertices 0..3 on the membrane surface (in the face's
vertex order), 4..7 on the far side. An edge of zero length (the apex of a pyramid, s_f = 0)
makes a triangular prism (two vertices coincide); faces of zero area (the pyramid's top) get no
plate and are listed in ``skipped``.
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

_SIDE_ORDER = np.array([[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
_BOTTOM = np.array([3, 2, 1, 0])
_TOP = np.array([4, 5, 6, 7])


# ------------------------------------------------------------------------------------------------
# recipe: the plates in their faces' own frames
# ------------------------------------------------------------------------------------------------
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
        faces = [(_BOTTOM, 0), (_TOP, 1)] + [(_SIDE_ORDER[k], 2 + k) for k in range(4) if not collapsed[k]]
        loops, rows = [], []
        for f, row in faces:
            loop = [int(remap[j]) for j in (f if self.sign > 0 else f[::-1])]
            loop = [v for n, v in enumerate(loop) if v != loop[n - 1]]
            if len(loop) >= 3:
                loops.append(loop)
                rows.append(row)
        return self.vertices[i][keep], loops, rows


@dataclass(frozen=True, eq=False)
class ThickModel:
    """The folded and the flat plates of one kirigami, made from one recipe."""

    recipe: PlateRecipe
    folded: Plates
    flat: Plates

    @property
    def skipped(self) -> dict:
        return self.recipe.skipped


# ------------------------------------------------------------------------------------------------
# public entry points
# ------------------------------------------------------------------------------------------------
def thicken(result, thickness: float, *, side: str = "outside", joint: str = "mitre", seams: str = "square",
            gaps=None, cut_setbacks=None, labels=None, relief: bool | None = None,
            min_size: float = 1e-6) -> ThickModel:
    """Plates of ``thickness`` for every face of ``result`` (a KirigamiResult), folded and flat.

    gaps      None, a number, or (E,) per edge of ``result.topology.edges``: hinge gap (mm) of each
              fold (cuts ignore it); each plate is set back by half of it.
    cut_setbacks  None or (E,): how far (mm) the square end of each cut edge is set back
              (a corner relief cut into the sheet; see :func:`square_setbacks`).
    seams     "square" (cuts end square, also where two cut edges close up in M; where such
              plates collide the relief bevels them) or "mitre": the cut edges that meet in M
              (the box corners, closing pairs) are mitred like folds (leaves corner contacts of
              other plates at those vertices unresolved on curved designs).
    labels    None (``"F<face>"``) or one name per face of M.
    relief    bevel cut ends where plates sharing only a corner overlap (:func:`relieve_corners`);
              default: on for ``joint="mitre"`` (a bevel is not a laser cut, so off for "square")
    min_size  faces smaller than this (relative to the mean edge length, in length and area)
              count as degenerate and are skipped.
    """
    topology = result.topology
    recipe = plate_recipe(result.M, result.Mbar3, topology, thickness, side=side, joint=joint, seams=seams,
                          gaps=gaps, cut_setbacks=cut_setbacks, min_size=min_size)
    if relief is None:
        relief = joint == "mitre"
    recipe = _drop_unfit(result, recipe)
    if relief:
        recipe, _ = relieve_corners(result.M, topology, recipe)
        recipe = _drop_unfit(result, recipe)
    folded = folded_plates(result.M, topology, recipe, labels=labels)
    flat = place_plates(result.Mbar3, topology, recipe, labels=labels)
    return ThickModel(recipe=recipe, folded=folded, flat=flat)


def _drop_unfit(result, recipe: PlateRecipe) -> PlateRecipe:
    """The recipe without the faces whose plate does not fit in the folded or the flat state."""
    unfit = np.union1d(folded_plates(result.M, result.topology, recipe).unfit,
                       place_plates(result.Mbar3, result.topology, recipe).unfit)
    if not len(unfit):
        return recipe
    keep = np.array(recipe.keep)
    keep[unfit] = False
    skipped = dict(recipe.skipped)
    for f in unfit:
        skipped[int(f)] = f"a plate {recipe.thickness:g} mm thick does not fit (its far side turns inside out)"
    return PlateRecipe(thickness=recipe.thickness, sign=recipe.sign, joint=recipe.joint, edge_kind=recipe.edge_kind,
                       tilt=recipe.tilt, setback=recipe.setback, keep=keep, skipped=dict(sorted(skipped.items())))


def square_setbacks(result, thickness: float, *, side: str = "outside") -> tuple[np.ndarray, np.ndarray]:
    """What square-cut plates need so that they clear each other at the folded angles (rigid pivot).

    Returns (gaps, cut_setbacks), both (E,) per edge of ``result.topology.edges``:

    * gaps: at a fold closing toward the plates, ``2 t tan(rho/2)`` (the V-groove opening, the
      pivot hinge gap), 0 at folds opening away from them;
    * cut_setbacks: at a cut edge that closes up in M against another one (a box corner), how
      far its square end must be set back, ``t tan(phi)`` with ``phi`` the mitre's tilt there,
      when the two plates close toward each other; 0 elsewhere.

    Pass them to :func:`thicken` with ``joint="square"``; a fabrication layer cuts the same.
    """
    topology = result.topology
    recipe = plate_recipe(result.M, result.Mbar3, topology, thickness, side=side, joint="mitre", seams="mitre")
    need = np.maximum(0.0, recipe.sign * recipe.thickness * np.tan(recipe.tilt))      # (F, 4)
    he_edge, _ = _halfedge_edges(topology)
    gaps = np.zeros(len(topology.edges))
    cut = np.zeros(len(topology.edges))
    fold = recipe.edge_kind == FOLD
    np.maximum.at(gaps, he_edge[fold], 2.0 * need[fold])
    seam = recipe.edge_kind == SEAM
    np.maximum.at(cut, he_edge[seam], need[seam])
    return gaps, cut


def plate_recipe(M: np.ndarray, Mbar3: np.ndarray, topology: KirigamiTopology, thickness: float, *,
                 side: str = "outside", joint: str = "mitre", seams: str = "square", gaps=None,
                 cut_setbacks=None, min_size: float = 1e-6) -> PlateRecipe:
    """The plates' shape in their faces' frames, from the folded state M (see module docstring)."""
    thickness = _check_thickness(thickness)
    if side not in SIDES:
        raise DesignError(f"unknown plate side {side!r}; expected one of {', '.join(SIDES)}")
    if joint not in JOINTS:
        raise DesignError(f"unknown joint {joint!r}; expected one of {', '.join(JOINTS)}")
    if seams not in JOINTS:
        raise DesignError(f"unknown seam joint {seams!r}; expected one of {', '.join(JOINTS)}")
    sign = 1 if side == "outside" else -1
    M = np.asarray(M, dtype=np.float64)
    Mbar3 = np.asarray(Mbar3, dtype=np.float64)
    faces = topology.faces
    n_faces = len(faces)
    edge_gap = _edge_gaps(gaps, topology)
    cut_back = _edge_gaps(cut_setbacks, topology, what="cut setback")

    geo = _FaceGeometry(M, faces)
    geo_flat = _FaceGeometry(Mbar3, faces)
    scale = _scale(geo, geo_flat)
    collapsed = (geo.length < min_size * scale) | (geo_flat.length < min_size * scale)
    degenerate = ((geo.area < min_size * scale**2) | (geo_flat.area < min_size * scale**2)
                  | (collapsed.sum(axis=1) > 1))
    skipped = {int(f): "zero area (degenerate face)" for f in np.flatnonzero(degenerate)}

    he_edge, he_other = _halfedge_edges(topology)                      # (F, 4) edge id, face across
    other_ok = he_other >= 0
    other_ok[other_ok] = ~degenerate[he_other[other_ok]]
    other_ok &= ~degenerate[:, None]
    is_fold = topology.fold_edges[he_edge] & other_ok & ~collapsed
    kind = np.where(collapsed, COLLAPSED, np.where(is_fold, FOLD, CUT)).astype(np.int8)
    if seams == "mitre":
        kind[_seam_halfedges(topology, he_edge, kind, degenerate)] = SEAM
    setback = np.where(is_fold, 0.5 * edge_gap[he_edge], np.where(kind == CUT, cut_back[he_edge], 0.0))

    tilt = np.zeros((n_faces, 4))
    joined = (kind == FOLD) if joint == "mitre" else np.zeros_like(is_fold)
    joined |= kind == SEAM
    if joined.any():
        m, _, ok = _mitre_planes(geo, topology, _joint_keys(topology, he_edge, kind), joined, np.zeros((n_faces, 4)))
        mitred = joined & ok
        tilt[mitred] = np.arctan2(np.einsum("ij,ij->i", m[mitred], np.repeat(geo.normal[:, None], 4, axis=1)[mitred]),
                                  np.einsum("ij,ij->i", m[mitred], geo.out[mitred]))
        closed = np.flatnonzero((joined & ~ok).any(axis=1))
        if len(closed):
            raise DesignError(f"face {int(closed[0])}: a fold is closed flat (180 degrees); "
                              f"no mitre exists ({len(closed)} faces)")
    keep = ~degenerate
    return PlateRecipe(thickness=thickness, sign=sign, joint=joint, edge_kind=kind, tilt=tilt, setback=setback,
                       keep=keep, skipped=skipped)


def folded_plates(M: np.ndarray, topology: KirigamiTopology, recipe: PlateRecipe, *, labels=None) -> Plates:
    """The recipe's plates on the folded M; mitres on the exactly shared bisector planes."""
    M = np.asarray(M, dtype=np.float64)
    geo = _FaceGeometry(M, topology.faces)
    normals, offsets = _side_planes_from_recipe(geo, recipe)
    joined = (recipe.edge_kind == FOLD) if recipe.joint == "mitre" else np.zeros(recipe.edge_kind.shape, bool)
    joined |= recipe.edge_kind == SEAM
    if joined.any():
        he_edge, _ = _halfedge_edges(topology)
        keys = _joint_keys(topology, he_edge, recipe.edge_kind)
        m, delta, ok = _mitre_planes(geo, topology, keys, joined, recipe.setback)
        use = joined & ok
        normals[use], offsets[use] = m[use], delta[use]
    return _build(geo, topology, recipe, normals, offsets, labels)


def place_plates(points: np.ndarray, topology: KirigamiTopology, recipe: PlateRecipe, *, labels=None) -> Plates:
    """The recipe's plates on any placement of the faces (M-bar for the flat sheet)."""
    geo = _FaceGeometry(np.asarray(points, dtype=np.float64), topology.faces)
    normals, offsets = _side_planes_from_recipe(geo, recipe)
    return _build(geo, topology, recipe, normals, offsets, labels)


# ------------------------------------------------------------------------------------------------
# interference between plates
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Interference:
    """Overlap between the plates of one placement (the thick-sheet collision check)."""

    total_volume: float        # sum of the pairwise intersection volumes (mm^3)
    plate_volume: float        # sum of the plates' volumes
    pairs_checked: int         # candidate pairs whose bounding boxes meet
    worst: tuple               # ((label_a, label_b, volume), ...) largest first

    @property
    def relative(self) -> float:
        return self.total_volume / self.plate_volume if self.plate_volume > 0 else 0.0

    def as_dict(self) -> dict:
        return {"overlap_volume": self.total_volume, "plate_volume": self.plate_volume,
                "overlap_relative": self.relative, "pairs_checked": self.pairs_checked,
                "worst_pairs": [{"a": a, "b": b, "volume": v} for a, b, v in self.worst]}


def interference(plates: Plates, *, worst: int = 10, chunk: int = 20000) -> Interference:
    """Total intersection volume of all pairs of plates, and the ``worst`` pairs.

    Candidates come from bounding boxes; a separating-axis test (face normals and edge cross
    products) drops pairs that at most touch; the rest get their exact intersection volume as
    the convex hull of the intersection's vertices.
    """
    n = len(plates)
    if n < 2:
        return Interference(0.0, plates.volume, 0, ())
    hits, checked, tol = _overlapping_pairs(plates, chunk)
    volumes = np.array([_intersection_volume(plates, int(a), int(b), tol) for a, b in hits])
    order = np.argsort(-volumes, kind="stable") if len(volumes) else np.zeros(0, dtype=np.int64)
    keep = [k for k in order[:worst] if volumes[k] > 0]
    top = tuple((plates.labels[hits[k, 0]], plates.labels[hits[k, 1]], float(volumes[k])) for k in keep)
    return Interference(float(volumes.sum()) if len(volumes) else 0.0, plates.volume, checked, top)


def _overlapping_pairs(plates: Plates, chunk: int = 20000):
    """(K, 2) plate pairs that overlap by more than touching, the number of candidates, the tolerance."""
    hits = [np.zeros((0, 2), dtype=np.int64)]
    if len(plates) < 2:
        return hits[0], 0, 0.0
    v = plates.vertices
    lo, hi = v.min(axis=1), v.max(axis=1)
    scale = float(np.median(np.linalg.norm(hi - lo, axis=1)))
    tol = 1e-9 * max(scale, 1e-300)
    pairs = _box_pairs(lo, hi, tol)
    for start in range(0, len(pairs), chunk):
        p = pairs[start:start + chunk]
        p = p[_sat_depth(plates, p[:, 0], p[:, 1], edges=False) > 1e-7 * scale]   # face normals first (cheap)
        depth = _sat_depth(plates, p[:, 0], p[:, 1])
        hits.append(p[depth > 1e-7 * scale])
    return np.concatenate(hits), len(pairs), tol


# ------------------------------------------------------------------------------------------------
# corner relief
# ------------------------------------------------------------------------------------------------
def relieve_corners(M: np.ndarray, topology: KirigamiTopology, recipe: PlateRecipe, *, rounds: int = 4,
                    max_tilt: float = np.radians(75)):
    """Bevel square cut ends where two plates that share only a corner in M overlap there.

    Such plates (e.g. the sides of two boxes meeting at a flat face's corner in CB) cannot both
    be mitred against each other; the cut edge at the shared corner of each is tilted about its
    own line (the face itself is unchanged) until the plate's far corner reaches the bisector
    plane of the two faces. Returns (new recipe, number of edges bevelled).
    """
    M = np.asarray(M, dtype=np.float64)
    faces = topology.faces
    geo = _FaceGeometry(M, faces)
    tilt = np.array(recipe.tilt)
    bevelled = np.zeros(tilt.shape, dtype=bool)
    for _ in range(rounds):
        current = _replace_tilt(recipe, tilt)
        plates = folded_plates(M, topology, current)
        hits, _, tol = _overlapping_pairs(plates)
        if not len(hits):
            break
        a, b = hits[:, 0], hits[:, 1]
        fa, fb = plates.face[a], plates.face[b]
        pa, pb = M[faces[fa]], M[faces[fb]]                                   # (K, 4, 3)
        gap = np.linalg.norm(pa[:, :, None] - pb[:, None], axis=3)            # (K, 4, 4)
        size = np.linalg.norm(pa.max(axis=1) - pa.min(axis=1), axis=1)
        bn, bd, ok = _separating_bisectors(geo, pa, pb, fa, fb, size)
        close = (gap < 1e-7 * size[:, None, None]) & ok[:, None, None]
        pair, ca, cb = np.nonzero(close)                                      # every corner in contact
        if not len(pair):
            break
        plate = np.concatenate([a[pair], b[pair]])
        face = np.concatenate([fa[pair], fb[pair]])
        corner = np.concatenate([ca, cb])
        normal = np.concatenate([bn[pair], -bn[pair]])
        offset = np.concatenate([bd[pair], -bd[pair]])
        k, value, found = _corner_tilts(geo, current, plates, plate, face, corner, normal, offset, tol, max_tilt)
        if not found.any():
            break
        k, value, face = k[found], value[found], face[found]
        order = np.argsort(np.abs(value), kind="stable")                     # the largest bevel wins
        tilt[face[order], k[order]] = value[order]
        bevelled[face, k] = True
    return _replace_tilt(recipe, tilt), int(bevelled.sum())


def _replace_tilt(recipe: PlateRecipe, tilt: np.ndarray) -> PlateRecipe:
    return PlateRecipe(thickness=recipe.thickness, sign=recipe.sign, joint=recipe.joint, edge_kind=recipe.edge_kind,
                       tilt=tilt, setback=recipe.setback, keep=recipe.keep, skipped=recipe.skipped)


def _separating_bisectors(geo, pa, pb, fa, fb, size):
    """(K, 3) normal, (K,) offset of a bisector plane of the planes of fa.

    Fb with fa on its negative side and fb on its positive side, and (K,) ok where one
    exists.
    """
    na, nb = geo.normal[fa], geo.normal[fb]
    da, db = geo.offset[fa], geo.offset[fb]
    tol = 1e-3 * size[:, None]           # the faces' own non-planarity (Pl-Err) is far above round-off
    normal = np.zeros_like(na)
    offset = np.zeros(len(na))
    ok = np.zeros(len(na), dtype=bool)
    for m, off in ((na - nb, da - db), (na + nb, da + db)):
        length = np.linalg.norm(m, axis=1)
        good = length > 1e-9
        m = m / np.where(good, length, 1.0)[:, None]
        off = off / np.where(good, length, 1.0)
        sa = np.einsum("kvj,kj->kv", pa, m) - off[:, None]
        sb = np.einsum("kvj,kj->kv", pb, m) - off[:, None]
        for sign in (1.0, -1.0):
            fits = good & ~ok & (sign * sa <= tol).all(axis=1) & (sign * sb >= -tol).all(axis=1)
            normal[fits], offset[fits] = sign * m[fits], sign * off[fits]
            ok |= fits
    return normal, offset, ok


def _corner_tilts(geo, recipe, plates, plate, face, corner, bn, bd, tol, max_tilt):
    """Per contact: the cut edge at ``corner`` to bevel and its tilt putting the far corner on the plane bn . x = bd.

    Returns (edge, tilt, found) arrays.
    """
    count = len(plate)
    far = plates.vertices[plate, 4 + corner]
    beyond = np.einsum("kj,kj->k", far, bn) > bd + tol
    n_far, d_far = plates.normals[plate, 1], plates.offsets[plate, 1]
    best_k = np.zeros(count, dtype=np.int64)
    best = np.full(count, np.inf)
    kinds = recipe.edge_kind[face]
    for free, fixed in (((corner - 1) % 4, corner), (corner, (corner - 1) % 4)):
        is_cut = kinds[np.arange(count), free] == CUT
        m_fix, d_fix = plates.normals[plate, 2 + fixed], plates.offsets[plate, 2 + fixed]
        w = np.cross(n_far, m_fix)
        wb = np.einsum("kj,kj->k", w, bn)
        good = is_cut & beyond & (np.linalg.norm(w, axis=1) > 1e-12) & (np.abs(wb) > 1e-12)
        A = np.stack([n_far, m_fix, np.where(good[:, None], w, [[1.0, 1.0, 1.0]])], axis=1)
        A = np.where(good[:, None, None], A, np.eye(3))
        rhs = np.stack([d_far, d_fix, np.einsum("kj,kj->k", w, far)], axis=1)
        x0 = np.linalg.solve(A, rhs[..., None])[..., 0]
        step = (bd - np.einsum("kj,kj->k", bn, x0)) / np.where(good, wb, 1.0)
        x = x0 + step[:, None] * w                                   # far corner moved onto the plane
        r = x - geo.mid[face, free]
        value = np.arctan2(-np.einsum("kj,kj->k", geo.out[face, free], r), np.einsum("kj,kj->k", geo.normal[face], r))
        value = np.where(value > np.pi / 2, value - np.pi, np.where(value < -np.pi / 2, value + np.pi, value))
        m_free, d_free = plates.normals[plate, 2 + free], plates.offsets[plate, 2 + free]
        inward = np.einsum("kj,kj->k", m_free, x) <= d_free + tol           # a bevel only removes material
        better = good & inward & (np.abs(value) <= max_tilt) & (np.abs(value) < np.abs(best))
        best = np.where(better, value, best)
        best_k = np.where(better, free, best_k)
    found = np.isfinite(best)
    return best_k, np.where(found, best, 0.0), found


# ------------------------------------------------------------------------------------------------
# internals
# ------------------------------------------------------------------------------------------------
class _FaceGeometry:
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


def _check_thickness(thickness) -> float:
    try:
        t = float(thickness)
    except (TypeError, ValueError):
        raise DesignError(f"plate thickness must be a number, got {thickness!r}") from None
    if not np.isfinite(t) or t <= 0:
        raise DesignError(f"plate thickness must be positive and finite, got {thickness!r}")
    return t


def _edge_gaps(gaps, topology: KirigamiTopology, what: str = "hinge gap") -> np.ndarray:
    n_edges = len(topology.edges)
    if gaps is None:
        return np.zeros(n_edges)
    g = np.asarray(gaps, dtype=np.float64)
    if g.ndim == 0:
        g = np.full(n_edges, float(g))
    if g.shape != (n_edges,):
        raise DesignError(f"{what}s: expected one value per edge ({n_edges}), got shape {g.shape}")
    if not np.isfinite(g).all() or (g < 0).any():
        bad = int(np.flatnonzero(~np.isfinite(g) | (g < 0))[0])
        raise DesignError(f"{what} of edge {bad} is {g[bad]!r}; expected a finite value >= 0")
    return g


def _scale(*geos) -> float:
    lengths = np.concatenate([g.length.ravel() for g in geos])
    lengths = lengths[lengths > 0]
    return float(lengths.mean()) if len(lengths) else 1.0


def _halfedge_edges(topology: KirigamiTopology):
    """(F, 4) edge id of face edge k (corner k -> k+1) and the face on its other side (-1: none)."""
    faces = topology.faces
    n = topology.n_vertices
    a, b = faces, np.roll(faces, -1, axis=1)
    key = np.minimum(a, b) * n + np.maximum(a, b)
    edges = topology.edges
    keys = edges[:, 0] * n + edges[:, 1]
    idx = np.clip(np.searchsorted(keys, key), 0, len(keys) - 1)
    valid = keys[idx] == key                                      # False on index-collapsed edges
    ef = topology.edge_faces[idx]
    me = np.arange(len(faces))[:, None]
    other = np.where(ef[..., 0] == me, ef[..., 1], ef[..., 0])
    other = np.where(valid, other, -1)
    return np.where(valid, idx, 0), other


def _class_keys(topology: KirigamiTopology, he_edge):
    """(F, 4) key of each face edge by the closing classes of its ends (equal for edges that meet in M)."""
    cls = topology.closing_classes
    a, b = cls[topology.edges[he_edge, 0]], cls[topology.edges[he_edge, 1]]
    n = int(cls.max()) + 1
    return np.minimum(a, b) * n + np.maximum(a, b)


def _seam_halfedges(topology: KirigamiTopology, he_edge, kind, degenerate):
    """(F, 4) bool: cut face edges that meet exactly one other cut face edge in M (a closing seam)."""
    key = np.where((kind == CUT) & ~degenerate[:, None], _class_keys(topology, he_edge), -1)
    flat = key.ravel()
    values, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    seam = (counts[inverse.reshape(-1)] == 2) & (flat >= 0)
    return seam.reshape(key.shape)


def _joint_keys(topology: KirigamiTopology, he_edge, kind):
    """(F, 4) key pairing the two face edges of every joint: the edge id for folds, class key for seams."""
    n_edges = len(topology.edges)
    return np.where(kind == SEAM, n_edges + _class_keys(topology, he_edge), he_edge)


def _mitre_planes(geo: _FaceGeometry, topology: KirigamiTopology, he_edge, fold, setback):
    """Bisector planes at fold face-edges: (F,4,3) normals, (F,4) offsets, (F,4) ok.

    Computed once per fold edge and handed to its two faces with opposite signs, so the two
    plates share the plane exactly.
    """
    n_faces = len(geo.normal)
    normals = np.zeros((n_faces, 4, 3))
    offsets = np.zeros((n_faces, 4))
    ok = np.zeros((n_faces, 4), dtype=bool)
    f_idx, k_idx = np.nonzero(fold)
    if not len(f_idx):
        return normals, offsets, ok
    e = he_edge[f_idx, k_idx]
    order = np.argsort(e, kind="stable").reshape(-1, 2)            # every fold edge has two face-edges
    if not (e[order[:, 0]] == e[order[:, 1]]).all():
        raise DesignError("joints are not shared by exactly two faces; the topology is inconsistent")
    lf, lk = f_idx[order[:, 0]], k_idx[order[:, 0]]
    pf, pk = f_idx[order[:, 1]], k_idx[order[:, 1]]
    u_f, u_g = geo.out[lf, lk], geo.out[pf, pk]
    n_f, n_g = geo.normal[lf], geo.normal[pf]
    d_f, d_g = geo.offset[lf], geo.offset[pf]
    m = u_f - u_g
    m_len = np.linalg.norm(m, axis=1)
    good = m_len > 1e-6
    m = m / np.where(good, m_len, 1.0)[:, None]
    # a point on the common line of the two planes, nearest the edge midpoint
    q = geo.mid[lf, lk]
    G = np.stack([np.stack([np.ones(len(q)), np.einsum("ij,ij->i", n_f, n_g)], axis=1),
                  np.stack([np.einsum("ij,ij->i", n_f, n_g), np.ones(len(q))], axis=1)], axis=1)
    G = G + 1e-12 * np.eye(2)
    r = np.stack([d_f - np.einsum("ij,ij->i", n_f, q), d_g - np.einsum("ij,ij->i", n_g, q)], axis=1)
    ab = np.linalg.solve(G, r[..., None])[..., 0]
    p = q + ab[:, :1] * n_f + ab[:, 1:] * n_g
    delta = np.einsum("ij,ij->i", m, p)
    cos_f = np.einsum("ij,ij->i", m, u_f)                         # = -m . u_g (symmetric)
    normals[lf, lk], offsets[lf, lk] = m, delta - setback[lf, lk] * cos_f
    normals[pf, pk], offsets[pf, pk] = -m, -delta - setback[pf, pk] * cos_f
    ok[lf, lk] = ok[pf, pk] = good
    return normals, offsets, ok


def _side_planes_from_recipe(geo: _FaceGeometry, recipe: PlateRecipe):
    n = np.repeat(geo.normal[:, None, :], 4, axis=1)
    c, s = np.cos(recipe.tilt)[..., None], np.sin(recipe.tilt)[..., None]
    normals = c * geo.out + s * n
    anchor = geo.mid - recipe.setback[..., None] * geo.out
    offsets = np.einsum("fkj,fkj->fk", normals, anchor)
    return normals, offsets


def _build(geo: _FaceGeometry, topology: KirigamiTopology, recipe: PlateRecipe, side_n, side_d, labels) -> Plates:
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
    for face in [_BOTTOM, _TOP, *_SIDE_ORDER]:
        a = v[:, face[0]]
        for j in (1, 2):
            b, c = v[:, face[j]], v[:, face[j + 1]]
            total += np.einsum("ij,ij->i", a, np.cross(b, c))
    return total / 6.0


def _box_pairs(lo: np.ndarray, hi: np.ndarray, tol: float) -> np.ndarray:
    """(K, 2) index pairs i < j whose bounding boxes overlap (sweep along the longest axis)."""
    from scipy.spatial import cKDTree

    centre = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    radius = float(np.linalg.norm(half, axis=1).max())
    tree = cKDTree(centre)
    pairs = tree.query_pairs(2 * radius + tol, output_type="ndarray")
    if not len(pairs):
        return np.zeros((0, 2), dtype=np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    meet = ((lo[i] <= hi[j] + tol) & (lo[j] <= hi[i] + tol)).all(axis=1)
    return pairs[meet].astype(np.int64)


def _edge_dirs(plates: Plates, idx: np.ndarray) -> np.ndarray:
    """(K, 8, 3) edge directions: cap edges (n x m_k) and lateral edges (m_{k-1} x m_k)."""
    n = plates.normals[idx, 1]
    m = plates.normals[idx, 2:]
    cap = np.cross(n[:, None, :], m)
    lateral = np.cross(np.roll(m, 1, axis=1), m)
    return np.concatenate([cap, lateral], axis=1)


def _sat_depth(plates: Plates, a: np.ndarray, b: np.ndarray, edges: bool = True) -> np.ndarray:
    """Smallest overlap of the projections over the separating-axis candidates (<= 0: apart).

    ``edges=False`` tries the plates' face normals only (an upper bound of the full test).
    """
    axes = [plates.normals[a], plates.normals[b]]
    if edges:
        ea, eb = _edge_dirs(plates, a), _edge_dirs(plates, b)
        axes.append(np.cross(ea[:, :, None, :], eb[:, None, :, :]).reshape(len(a), 64, 3))
    axes = np.concatenate(axes, axis=1)
    length = np.linalg.norm(axes, axis=2, keepdims=True)
    usable = length[..., 0] > 1e-9
    axes = axes / np.where(length > 1e-9, length, 1.0)
    pa = np.einsum("kaj,kvj->kav", axes, plates.vertices[a])
    pb = np.einsum("kaj,kvj->kav", axes, plates.vertices[b])
    overlap = np.minimum(pa.max(axis=2), pb.max(axis=2)) - np.maximum(pa.min(axis=2), pb.min(axis=2))
    overlap = np.where(usable, overlap, np.inf)
    return overlap.min(axis=1)


_HEX_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
                       [0, 4], [1, 5], [2, 6], [3, 7]])


def _intersection_volume(plates: Plates, a: int, b: int, tol: float) -> float:
    """Exact volume of the intersection of two convex plates."""
    from scipy.spatial import ConvexHull, QhullError

    points = []
    for p, q in ((a, b), (b, a)):
        v = plates.vertices[p]
        n, d = plates.normals[q], plates.offsets[q]
        points.append(v)
        s, e = v[_HEX_EDGES[:, 0]], v[_HEX_EDGES[:, 1]]
        num = d[None, :] - s @ n.T                                  # (12, 6)
        den = (e - s) @ n.T
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = num / den
        ok = np.isfinite(lam) & (lam >= 0) & (lam <= 1)
        lam = np.where(ok, lam, 0.0)
        hits = s[:, None, :] + lam[..., None] * (e - s)[:, None, :]
        points.append(hits[ok])
    pts = np.concatenate(points)
    inside = ((pts @ plates.normals[a].T <= plates.offsets[a] + tol).all(axis=1)
              & (pts @ plates.normals[b].T <= plates.offsets[b] + tol).all(axis=1))
    pts = pts[inside]
    if len(pts) < 4:
        return 0.0
    try:
        return float(ConvexHull(pts).volume)
    except QhullError:
        return 0.0                                                 # flat: touching, no volume
