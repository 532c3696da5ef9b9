"""The further kinds of box kirigami of the paper (3.1, 5.1, 5.2), built on the B / CB topologies.

Each kind is a B or CB topology with extra closing pairs (the solver merges every closing class
into one unknown of M, so shared edges and faces are exact by construction) or a changed face
list:

- ``C`` (checkerboard, Fig. 3 right): CB boxes that are adjacent (they meet at a base vertex)
  share the edge standing on that vertex -- their top corners over the vertex coincide, and the
  kite holes of CB become rhombi;
- ``support`` (Fig. 4 right): B boxes meeting at a base vertex share the edge over it: the top
  corners over every base vertex coincide and the box tops form one seamless quad mesh;
- ``gsupport`` (generalized support structure, Figs. 10 and 19): the two boxes at every base
  edge share their side face over it (a double-layer flap); only the top corners close, the
  feet of the flaps stay free, so the holes close "in a different manner" (the two hole edges
  at a foot pair up, not the two at a top corner). Each flap unfolds to a strip folded in half
  along its foot edge, and the wedge angles of these strips around a vertex are the gaps
  omega_i of Fig. 10 (their sum is the curvature of the tops there). With closed feet all the
  flaps at a vertex would share one edge: the support structure. Free feet may swing into the
  next flap; the solver keeps them apart (solver.energies.flap_gaps);
- ``double`` (Fig. 7b): B boxes on alternating sides of the base mesh (checkerboard colouring);
  with ``hexagons`` the two side faces at each inner base edge are made coplanar (a planar
  hexagon, an extra energy in the solver);
- ``pyramid`` (Fig. 20): B boxes whose top is shrunk to one apex vertex; ``pyramid=True`` does
  the same for CB and double-sided boxes. The top face is kept as a fully collapsed quad and the
  sides are quads with two equal corners, so face counts and face order stay those of B / CB;
- ``cut_origin``: the base mesh was cut open along polylines (:func:`cut_base_mesh`); copies of
  one original vertex are joined by closing pairs, so the cut is invisible in M and visible in
  M-bar (Fig. 12).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import DesignError
from ..mesh.combinatorics import face_two_colouring
from ..mesh.quadmesh import QuadMesh
from .model import KirigamiTopology

#: kind -> (underlying topology, short description)
EXTRA_KINDS = {
    "C": ("CB", "checkerboard: adjacent CB boxes share an edge, rhombic holes (needs a principal net)"),
    "SUPPORT": ("B", "support structure: B boxes at a base vertex share an edge, seamless box tops"),
    "GSUPPORT": ("B", "generalized support structure: boxes at a base edge share a side face (flaps)"),
    "DOUBLE": ("B", "double-sided boxes on alternating sides of the base mesh"),
    "PYRAMID": ("B", "pyramid boxes: the top shrunk to a point (s_f = 0)"),
}
CANONICAL = {"C": "C", "SUPPORT": "support", "GSUPPORT": "gsupport", "DOUBLE": "double", "PYRAMID": "pyramid"}


def merge_top_corners(topology: KirigamiTopology, base: QuadMesh, origin: np.ndarray | None = None) -> np.ndarray:
    """Closing pairs that make the top corners over each base vertex coincide (chained)."""
    tops = np.flatnonzero(topology.top_face >= 0)
    over = topology.standing_vertex(base.faces)[tops]
    if origin is not None:
        over = origin[over]
    return _chain(tops, over)


def _chain(items: np.ndarray, key: np.ndarray) -> np.ndarray:
    order = np.argsort(key, kind="stable")
    items, key = items[order], key[order]
    same = key[1:] == key[:-1]
    return np.column_stack([items[:-1][same], items[1:][same]]).astype(np.int64)


def box_sides(base: QuadMesh, topology: KirigamiTopology, cut_origin: np.ndarray | None = None) -> np.ndarray:
    """(boxes,) +1 / -1: the side of the base mesh each box stands on, alternating by colour
    (of the uncut mesh: the sides must alternate across a cut too)."""
    from .boxes import uncut_mesh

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


def build_kind(base: QuadMesh, kind: str, *, cb_parity: int = 0, pyramid: bool = False, hexagons: bool = False,
               cut_origin=None) -> KirigamiTopology:
    """Topology of any kind (B, CB and the kinds of :data:`EXTRA_KINDS`), see the module docstring."""
    from .boxes import _box_topology, build_topology, checkerboard_boxes

    key = kind.upper()
    if key in ("B", "CB"):
        underlying, name = key, key
    elif key in EXTRA_KINDS:
        underlying, name = EXTRA_KINDS[key][0], CANONICAL[key]
    else:
        from .boxes import KINDS

        raise DesignError(f"unknown kirigami type {kind!r}; expected one of {', '.join(KINDS)}")
    if key == "PYRAMID":
        pyramid = True
    if pyramid and key in ("C", "SUPPORT", "GSUPPORT"):
        raise DesignError(f"pyramid boxes are not possible in {name} kirigami (their box tops share corners)")
    if hexagons and key != "DOUBLE":
        raise DesignError("the planar-hexagon condition belongs to double-sided boxes (--type double)")
    origin = None
    if cut_origin is not None:
        origin = np.asarray(cut_origin, dtype=np.int64)
        if origin.shape != (base.n_vertices,):
            raise DesignError(f"cut_origin must give one original vertex per base vertex ({base.n_vertices}), "
                              f"got shape {origin.shape}")
    if underlying == "CB":
        topology = _box_topology(base, "CB", checkerboard_boxes(base, cb_parity, origin))
    else:
        topology = build_topology(base, underlying, _kind_dispatch=False)
    options: dict = {}
    pairs = [topology.closing_pairs]
    if origin is not None:
        copies = np.flatnonzero(topology.base_vertex >= 0)
        pairs = [_chain(copies, origin[topology.base_vertex[copies]])]
        options["cut_origin"] = origin
    if key in ("C", "SUPPORT", "GSUPPORT"):
        pairs.append(merge_top_corners(topology, base, origin))
    if key == "GSUPPORT":
        # the feet of the flaps stay free: no closing pairs among the copies of base vertices
        # (the two side faces over an inner edge already share their foot edge, a fold)
        pairs = pairs[1:]
    if key == "DOUBLE":
        options["box_side"] = box_sides(base, topology, origin)
        options["hexagons"] = bool(hexagons)
    closing = np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)
    topology = replace(topology, kind=name, closing_pairs=closing, options={**topology.options, **options})
    if pyramid:
        topology = collapse_tops(topology)
    return topology


# ---- cuts ------------------------------------------------------------------------------------------
def cut_edges_from_polylines(base: QuadMesh, polylines) -> np.ndarray:
    """(e,) bool mask of base edges on the given vertex polylines (each a sequence of indices)."""
    n = base.n_vertices
    edges = base.edges
    keys = edges[:, 0] * n + edges[:, 1]
    order = np.argsort(keys)
    mask = np.zeros(len(edges), dtype=bool)
    for number, line in enumerate(polylines):
        line = np.asarray(line)
        if line.ndim != 1 or len(line) < 2 or not np.issubdtype(line.dtype, np.integer):
            raise DesignError(f"cut {number}: expected at least two vertex indices, got {line.tolist()}")
        bad = np.flatnonzero((line < 0) | (line >= n))
        if len(bad):
            raise DesignError(f"cut {number}: vertex {int(line[bad[0]])} is out of range 0..{n - 1}")
        a, b = np.minimum(line[:-1], line[1:]), np.maximum(line[:-1], line[1:])
        q = a * n + b
        pos = np.minimum(np.searchsorted(keys[order], q), len(keys) - 1)
        found = keys[order][pos] == q
        if not found.all():
            k = int(np.flatnonzero(~found)[0])
            raise DesignError(f"cut {number}: vertices {int(line[k])} and {int(line[k + 1])} are not joined by a "
                              "base-mesh edge")
        e = order[pos]
        boundary = base.boundary_edges[e]
        if boundary.any():
            k = int(np.flatnonzero(boundary)[0])
            raise DesignError(f"cut {number}: edge {int(line[k])}-{int(line[k + 1])} is on the boundary already")
        mask[e] = True
    return mask


def cut_base_mesh(base: QuadMesh, polylines) -> tuple[QuadMesh, np.ndarray]:
    """Cut ``base`` open along vertex polylines: returns (cut mesh, origin (n_cut,) original vertex).

    Face corners at a vertex stay one vertex when they are joined across an edge that is not cut;
    a vertex on a cut (except the tip of a slit) is split into one copy per wedge.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    cut = cut_edges_from_polylines(base, polylines)
    faces = base.faces
    m = base.n_faces
    ef = base.edge_faces
    joined = ~cut & (ef >= 0).all(axis=1)
    e = np.flatnonzero(joined)
    f, g = ef[e, 0], ef[e, 1]
    corner = np.arange(4 * m).reshape(m, 4)
    rows, cols = [], []
    for end in (0, 1):
        v = base.edges[e, end]
        cf = corner[f, np.argmax(faces[f] == v[:, None], axis=1)]
        cg = corner[g, np.argmax(faces[g] == v[:, None], axis=1)]
        rows.append(cf)
        cols.append(cg)
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(4 * m, 4 * m))
    _, label = connected_components(graph, directed=False)
    classes, first, new_faces = np.unique(label, return_index=True, return_inverse=True)
    origin = faces.ravel()[first]
    # number the copies in the order of their original vertex (the first copy first)
    order = np.lexsort((first, origin))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    new_faces = rank[new_faces.reshape(m, 4)]
    origin = origin[order]
    vertices = np.asarray(base.vertices)[origin]
    mesh = QuadMesh(vertices, new_faces, name=base.name + "-cut", source=base.source)
    return mesh, origin
