"""Closing pairs and face changes that turn a B / CB box topology into the further kinds of the paper (3.1, 5.1, 5.2).

Which kind uses which is declared in :mod:`kirigami_fab.kinds`.

The solver merges every closing class into one unknown of M, so shared edges and faces are exact
by construction:

- :func:`merge_top_corners`: the top corners over every base vertex coincide (C: adjacent CB
  boxes share the edge standing on that vertex, the kite holes become rhombi; support: B boxes
  share the edge over it and the box tops form one seamless quad mesh; gsupport: the same with
  the feet of the flaps left free, see :func:`copy_pairs`);
- :func:`box_sides`: boxes on alternating sides of the base mesh (double-sided boxes, Fig. 7b);
- :func:`collapse_tops`: pyramid boxes (Fig. 20), the top shrunk to one apex vertex. The top
  face is kept as a fully collapsed quad and the sides are quads with two equal corners, so face
  counts and face order stay those of B / CB;
- a base mesh cut open (:func:`kirigami_fab.mesh.quad_cuts.cut_base_mesh`): copies of one
  original vertex are joined by closing pairs (:func:`copy_pairs`), so the cut is invisible in
  M and visible in M-bar (Fig. 12).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import DesignError
from ..mesh.combinatorics import face_two_colouring
from ..mesh.quadmesh import QuadMesh
from .boxes import uncut_mesh
from .model import KirigamiTopology


def merge_top_corners(topology: KirigamiTopology, base: QuadMesh, origin: np.ndarray | None = None) -> np.ndarray:
    """Closing pairs that make the top corners over each base vertex coincide (chained)."""
    tops = np.flatnonzero(topology.top_face >= 0)
    over = topology.standing_vertex(base.faces)[tops]
    if origin is not None:
        over = origin[over]
    return chain(tops, over)


def close_kind(topology: KirigamiTopology, kind: str, pairs: list, origin: np.ndarray | None = None,
               **options) -> KirigamiTopology:
    """``topology`` named ``kind``.

    With the closing pairs ``pairs`` (a list of (p, 2) arrays) and ``options`` (and ``cut_origin``
    when the base mesh was cut open).
    """
    if origin is not None:
        options = {"cut_origin": origin, **options}
    closing = np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)
    return replace(topology, kind=kind, closing_pairs=closing, options={**topology.options, **options})


def copy_pairs(topology: KirigamiTopology, origin: np.ndarray | None = None) -> np.ndarray:
    """Closing pairs of the copies of every base vertex.

    When the base mesh was cut open, of every original vertex instead (``origin``: the original
    vertex of every base vertex).
    """
    if origin is None:
        return topology.closing_pairs
    copies = np.flatnonzero(topology.base_vertex >= 0)
    return chain(copies, origin[topology.base_vertex[copies]])


def chain(items: np.ndarray, key: np.ndarray) -> np.ndarray:
    """Pairs (i0, i1), (i1, i2), ... of the items that share a key."""
    order = np.argsort(key, kind="stable")
    items, key = items[order], key[order]
    same = key[1:] == key[:-1]
    return np.column_stack([items[:-1][same], items[1:][same]]).astype(np.int64)


def box_sides(base: QuadMesh, topology: KirigamiTopology, cut_origin: np.ndarray | None = None) -> np.ndarray:
    """(boxes,) +1 / -1: the side of the base mesh each box stands on.

    Alternating by colour (of the uncut mesh: the sides must alternate across a cut too).
    """
    try:
        colour = face_two_colouring(uncut_mesh(base, cut_origin))
    except ValueError as exc:
        raise DesignError(f"{base.source}: face {exc.args[0]}: double-sided boxes alternate by a checkerboard "
                          "colouring, and this base mesh has none") from None
    return np.where(colour[topology.box_faces] == 0, 1, -1).astype(np.int64)


def collapse_tops(topology: KirigamiTopology) -> KirigamiTopology:
    """Pyramid boxes: the four top corners of every box become one apex vertex."""
    if topology.options.get("pyramid"):
        return topology
    V = topology.n_vertices
    is_top = topology.top_face >= 0
    keep = ~is_top | (topology.top_corner == 0)
    # every top corner maps to corner 0 of its box (top corners are stored 4 per box, in order)
    target = np.arange(V)
    tops = np.flatnonzero(is_top)
    target[tops] = tops - topology.top_corner[tops]
    new_index = np.cumsum(keep) - 1
    remap = new_index[target]
    faces = remap[topology.faces]
    pairs = remap[topology.closing_pairs]
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    if len(pairs):
        pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    top_corner = np.where(topology.top_corner[keep] >= 0, 0, -1)
    return replace(topology, faces=faces, base_vertex=topology.base_vertex[keep], top_face=topology.top_face[keep],
                   top_corner=top_corner, closing_pairs=pairs, options={**topology.options, "pyramid": True})
