"""Where plates meet: square cut ends, mitred folds and seams, hinge-gap setbacks, and the corner relief.

* Cut edges end **square**: the side plane is perpendicular to the face through the edge.
* Fold edges use the ``joint``:
  - ``"mitre"`` -- the bisector plane of the dihedral between the two faces' planes (through
    their common line), shared exactly by both plates, so neighbours meet without overlap or
    gap at the folded angle.
  - ``"square"`` -- perpendicular to the face, set back from the hinge line by half the hinge
    gap of that edge.
* Cut edges that close up in M (the box corners) end square, or are mitred with ``seams="mitre"``.
* Where two plates that share only a corner in M still collide, the square cut end at that corner
  is bevelled about its edge (:func:`relieve_corners`).

The recipe (:func:`plate_recipe`) holds per face edge a tilt and a setback; the folded mitres are
rebuilt from the shared bisector planes (:func:`folded_plates`), which keeps them
interference-free even where the solver left the faces slightly non-planar.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import DesignError
from ..topology.model import KirigamiTopology
from .plate_interference import overlapping_pairs
from .plates import (COLLAPSED, CUT, FOLD, JOINTS, SEAM, SIDES, FaceGeometry, PlateRecipe, Plates, build_plates,
                     side_planes)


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

    geo = FaceGeometry(M, faces)
    geo_flat = FaceGeometry(Mbar3, faces)
    scale = _scale(geo, geo_flat)
    collapsed = (geo.length < min_size * scale) | (geo_flat.length < min_size * scale)
    degenerate = ((geo.area < min_size * scale**2) | (geo_flat.area < min_size * scale**2)
                  | (collapsed.sum(axis=1) > 1))
    skipped = {int(f): "zero area (degenerate face)" for f in np.flatnonzero(degenerate)}

    he_edge, he_other = halfedge_edges(topology)                      # (F, 4) edge id, face across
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
    geo = FaceGeometry(M, topology.faces)
    normals, offsets = side_planes(geo, recipe)
    joined = (recipe.edge_kind == FOLD) if recipe.joint == "mitre" else np.zeros(recipe.edge_kind.shape, bool)
    joined |= recipe.edge_kind == SEAM
    if joined.any():
        he_edge, _ = halfedge_edges(topology)
        keys = _joint_keys(topology, he_edge, recipe.edge_kind)
        m, delta, ok = _mitre_planes(geo, topology, keys, joined, recipe.setback)
        use = joined & ok
        normals[use], offsets[use] = m[use], delta[use]
    return build_plates(geo, topology, recipe, normals, offsets, labels)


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
    he_edge, _ = halfedge_edges(topology)
    gaps = np.zeros(len(topology.edges))
    cut = np.zeros(len(topology.edges))
    fold = recipe.edge_kind == FOLD
    np.maximum.at(gaps, he_edge[fold], 2.0 * need[fold])
    seam = recipe.edge_kind == SEAM
    np.maximum.at(cut, he_edge[seam], need[seam])
    return gaps, cut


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


def halfedge_edges(topology: KirigamiTopology):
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


def _mitre_planes(geo: FaceGeometry, topology: KirigamiTopology, he_edge, fold, setback):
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
    geo = FaceGeometry(M, faces)
    tilt = np.array(recipe.tilt)
    bevelled = np.zeros(tilt.shape, dtype=bool)
    for _ in range(rounds):
        current = replace(recipe, tilt=tilt)
        plates = folded_plates(M, topology, current)
        hits, _, tol = overlapping_pairs(plates)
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
    return replace(recipe, tilt=tilt), int(bevelled.sum())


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
