"""Repairs of a triangle surface that ``kirigami-fab base`` makes, each said in a note.

What people bring (scans, CAD tessellations, models from the web) often has a few defects that
have one obvious repair:

- collapsed triangles (a corner used twice, as a tessellator leaves them on a sharp CAD edge)
  are dropped: they cover no area;
- a non-manifold vertex (faces meeting there in a single vertex only) is split into one copy
  per fan of faces, so the surface is a manifold that opens up at that point;
- small separate pieces (scan debris, under :data:`DEBRIS_SHARE` of the area) are dropped.

Anything else (non-manifold edges, flipped faces, zero-area triangles with three corners,
pieces of comparable size) is left to :func:`~kirigami_fab.mesh.trisurface.check_tri_surface`,
which refuses it naming the face.
"""
from __future__ import annotations

import numpy as np

from .trisurface import TriSurface
from .validate import corner_fans
from scipy.sparse.csgraph import connected_components
from .trisurface import check_tri_surface
from .polygon_arrays import check_edges

#: separate pieces smaller than this share of the total area are debris
DEBRIS_SHARE = 0.05


def drop_collapsed_triangles(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(faces without those using a vertex twice, indices of the dropped faces)."""
    faces = np.asarray(faces, dtype=np.int64)
    s = np.sort(faces, axis=1)
    collapsed = (s[:, 1:] == s[:, :-1]).any(axis=1)
    return faces[~collapsed], np.flatnonzero(collapsed)


def split_nonmanifold_vertices(surface: TriSurface) -> tuple[TriSurface, np.ndarray]:
    """(``surface`` with every non-manifold vertex split into one vertex per fan, the split vertices).

    The first fan keeps the vertex; each further fan gets a new vertex at the same position
    (appended). Needs manifold edges.
    """
    faces = np.asarray(surface.faces)
    labels = corner_fans(surface).ravel()
    corner_v = faces.ravel()
    pairs, first = np.unique(np.column_stack([corner_v, labels]), axis=0, return_index=True)
    fan_count = np.bincount(pairs[:, 0], minlength=surface.n_vertices)
    split = np.flatnonzero(fan_count > 1)
    if len(split) == 0:
        return surface, split
    # the fan met first (lowest corner index) keeps the vertex; the others become new vertices
    order = np.lexsort((first, pairs[:, 0]))
    pairs, first = pairs[order], first[order]
    rank = np.arange(len(pairs)) - np.searchsorted(pairs[:, 0], pairs[:, 0])
    extra = np.flatnonzero(rank > 0)
    new_index = np.full(len(pairs), -1, dtype=np.int64)
    new_index[extra] = surface.n_vertices + np.arange(len(extra))
    pair_of_corner = np.searchsorted(pairs[:, 0] * (labels.max() + 1) + pairs[:, 1],
                                     corner_v * (labels.max() + 1) + labels)
    new_corner = np.where(new_index[pair_of_corner] >= 0, new_index[pair_of_corner], corner_v)
    vertices = np.concatenate([surface.vertices, np.asarray(surface.vertices)[pairs[extra, 0]]])
    return TriSurface(vertices, new_corner.reshape(faces.shape), name=surface.name, source=surface.source), split


def drop_debris(surface: TriSurface) -> tuple[TriSurface, np.ndarray, int, float]:
    """(the surface without pieces under DEBRIS_SHARE of the area, kept face ids, pieces dropped, their area share).

    Unchanged when it is one piece, or when two or more pieces are not debris (the caller then
    refuses the surface, naming the pieces).
    """
    count, label = connected_components(surface.face_adjacency_matrix, directed=False)
    every = np.arange(surface.n_faces)
    if count == 1:
        return surface, every, 0, 0.0
    area = np.bincount(label, surface.face_areas, minlength=count)
    share = area / area.sum()
    keep = share >= DEBRIS_SHARE
    if keep.sum() != 1:
        return surface, every, 0, 0.0
    faces = np.asarray(surface.faces)[keep[label]]
    used = np.unique(faces)
    remap = np.full(surface.n_vertices, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    kept = TriSurface(np.asarray(surface.vertices)[used], remap[faces], name=surface.name, source=surface.source)
    return kept, every[keep[label]], int(count - 1), float(share[~keep].sum())


def _without_unused(vertices, faces, name, source) -> TriSurface:
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return TriSurface(np.asarray(vertices)[used], remap[faces], name=name, source=source)


def repair_triangles(vertices, faces, *, name: str = "surface", source: str = "<memory>", face_name=None):
    """(repaired, checked TriSurface, notes): the repairs of the module docstring, then the full check.

    ``face_name(f)`` names input triangle f in messages and notes (e.g. "face 3 (line 12)").
    """
    notes = []
    name_of = face_name or (lambda f: f"face {f}")
    faces, dropped = drop_collapsed_triangles(faces)
    kept_faces = np.delete(np.arange(len(faces) + len(dropped)), dropped)
    if len(dropped):
        notes.append(f"dropped {len(dropped)} collapsed triangle{'s' if len(dropped) != 1 else ''} (a corner used "
                     f"twice, first {name_of(int(dropped[0]))})")
    surface = _without_unused(vertices, faces, name, source)
    # the manifold-edge and orientation checks first: splitting needs manifold edges

    def at(f: int) -> str:
        return f"{source}: {name_of(int(kept_faces[f]))}"

    check_edges(surface.halfedges, surface.halfedge_edge, surface.edges, 3, at)
    surface, split = split_nonmanifold_vertices(surface)
    if len(split):
        notes.append(f"split {len(split)} non-manifold vertex{'es' if len(split) != 1 else ''} (faces meeting in a "
                     f"single vertex, first at {np.round(surface.vertices[split[0]], 3).tolist()}) into one vertex "
                     "per fan of faces")
    surface, kept, pieces, share = drop_debris(surface)
    kept_faces = kept_faces[kept]
    if pieces:
        notes.append(f"dropped {pieces} small separate piece{'s' if pieces != 1 else ''} ({100 * share:.1f} % of the "
                     "area)")
    checked = check_tri_surface(surface, face_name=lambda f: name_of(int(kept_faces[f])))
    return checked, tuple(notes)


def split_long_edges(surface: TriSurface, max_length: float) -> TriSurface:
    """``surface`` with its triangles split (each into four, repeatedly) until no edge exceeds ``max_length``.

    The geometry is unchanged (new vertices are edge midpoints). Slivers longer than a lattice
    cell (a capsule's cylinder tessellated as triangles the full height of the part) leave the
    seamless lattice no triangle to trace its quads through.
    """
    import trimesh

    e = np.asarray(surface.edges)
    V = np.asarray(surface.vertices)
    if len(e) == 0 or np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1).max() <= max_length:
        return surface
    vertices, faces = trimesh.remesh.subdivide_to_size(V, np.asarray(surface.faces), max_length)
    return TriSurface(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), name=surface.name,
                      source=surface.source)
