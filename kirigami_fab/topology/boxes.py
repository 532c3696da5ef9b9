"""Box kirigami topologies over a quad base mesh: B (a box on every face) and CB (checkerboard).

Vertices of M are built from *slots*: one slot per (base edge, endpoint) -- the copy of the
base vertex at the foot of the side face over that edge -- plus four box-top corners per box.
For CB, the two slots of a flat face's corner are one vertex (the flat face's corner).

The kinds built on these (:mod:`kirigami_fab.kinds`) choose the boxed faces and add closing
pairs (:mod:`.closing`); :func:`kirigami_fab.kinds.build_topology` builds any kind by name.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import DesignError
from ..mesh.combinatorics import face_two_colouring
from ..mesh.quadmesh import QuadMesh
from .model import FLAT, SIDE, TOP, KirigamiTopology


def uncut_mesh(base: QuadMesh, cut_origin: np.ndarray | None) -> QuadMesh:
    """The base mesh with the copies of every cut vertex joined again (the mesh M is closed over)."""
    if cut_origin is None:
        return base
    vertices = np.zeros((int(cut_origin.max()) + 1, 3))
    vertices[cut_origin] = np.asarray(base.vertices)
    return QuadMesh(vertices, cut_origin[np.asarray(base.faces)], name=base.name, source=base.source)


def checkerboard_boxes(base: QuadMesh, cb_parity: int = 0, cut_origin: np.ndarray | None = None) -> np.ndarray:
    """(m,) bool: the faces of colour ``cb_parity`` carry boxes (CB and its kinds).

    A base mesh cut open (``cut_origin``: original vertex of every vertex) is coloured and
    checked as the uncut mesh: the cuts are closed in M, so the colours must agree across them
    (coloured piece by piece, two pieces could meet box to box over a cut).
    """
    mesh = uncut_mesh(base, cut_origin)
    odd = np.flatnonzero(~mesh.boundary_vertices & (mesh.valence % 2 == 1))
    if len(odd):
        v = int(odd[0])
        raise DesignError(f"{base.source}: vertex {v} has odd valence {int(mesh.valence[v])}; "
                          "CB kirigami needs even valences at interior vertices")
    try:
        colour = face_two_colouring(mesh)
    except ValueError as exc:
        raise DesignError(f"{base.source}: face {exc.args[0]}: the faces cannot be coloured as a checkerboard "
                          "(CB kirigami needs a 2-colourable base mesh)") from None
    if cb_parity not in (0, 1):
        raise DesignError(f"cb_parity must be 0 or 1, got {cb_parity}")
    return colour == cb_parity


def box_topology(base: QuadMesh, kind: str, has_box: np.ndarray) -> KirigamiTopology:
    """Boxes (a top and 4 sides) on the faces ``has_box`` (m,) bool, the other faces flat.

    All faces boxed: a valence-n interior vertex opens to a 2n-gon hole (B). Boxes on one colour
    of a checkerboard (:func:`checkerboard_boxes`): each hole is a kite (CB).
    """
    faces = base.faces
    m = base.n_faces
    corner_edge = base.halfedge_edge.reshape(m, 4)           # edge k runs corner k -> k+1
    edges = base.edges
    # slot of (edge e, endpoint) : 2e + (0 if the endpoint is edges[e,0] else 1)
    start_slot = 2 * corner_edge + (faces != edges[corner_edge, 0])      # slot of corner k on edge k
    end_v = np.roll(faces, -1, axis=1)
    end_slot = 2 * corner_edge + (end_v != edges[corner_edge, 0])        # slot of corner k+1 on edge k
    prev_edge_slot = np.roll(end_slot, 1, axis=1)                        # slot of corner k on edge k-1

    # union slots at the corners of flat faces (CB): the flat face's corner is one vertex
    n_slots = 2 * len(edges)
    parent = np.arange(n_slots)
    flat = ~has_box
    if flat.any():
        a = start_slot[flat].ravel()
        b = prev_edge_slot[flat].ravel()
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n_slots, n_slots))
        _, parent = connected_components(graph, directed=False)
    # only slots that some face uses become vertices
    used_slots = np.concatenate([start_slot[has_box].ravel(), end_slot[has_box].ravel(), start_slot[flat].ravel()])
    used_classes = np.unique(parent[used_slots])
    slot_vertex = np.full(n_slots, -1, dtype=np.int64)
    class_index = np.full(parent.max() + 1, -1, dtype=np.int64)
    class_index[used_classes] = np.arange(len(used_classes))
    slot_vertex = class_index[parent]
    n_slot_vertices = len(used_classes)
    slot_base_vertex = np.empty(n_slots, dtype=np.int64)
    slot_base_vertex[0::2] = edges[:, 0]
    slot_base_vertex[1::2] = edges[:, 1]
    base_vertex_of_slotv = np.full(n_slot_vertices, -1, dtype=np.int64)
    base_vertex_of_slotv[slot_vertex[used_slots]] = slot_base_vertex[used_slots]

    box = np.flatnonzero(has_box)
    nb = len(box)
    top = n_slot_vertices + np.arange(4 * nb).reshape(nb, 4)             # box-top corners

    # faces: per box, top then sides over edges 0..3; flat faces after
    top_faces = top
    s_a = slot_vertex[start_slot[box]]
    s_b = slot_vertex[end_slot[box]]
    side_faces = np.stack([s_a, s_b, np.roll(top, -1, axis=1), top], axis=2)  # (nb, 4 edges, 4)
    box_block = np.concatenate([top_faces[:, None, :], side_faces], axis=1).reshape(-1, 4)
    flat_faces = slot_vertex[start_slot[flat]]
    all_faces = np.concatenate([box_block, flat_faces])
    kinds = np.concatenate([np.tile([TOP, SIDE, SIDE, SIDE, SIDE], nb), np.full(flat.sum(), FLAT)]).astype(np.int8)
    face_base = np.concatenate([np.repeat(box, 5), np.flatnonzero(flat)])
    side_edge = np.concatenate([np.full((nb, 1), -1), corner_edge[box]], axis=1).reshape(-1)
    face_base_edge = np.concatenate([side_edge, np.full(flat.sum(), -1)])

    base_vertex = np.concatenate([base_vertex_of_slotv, np.full(4 * nb, -1)])
    top_face = np.concatenate([np.full(n_slot_vertices, -1), np.repeat(box, 4)])
    top_corner = np.concatenate([np.full(n_slot_vertices, -1), np.tile(np.arange(4), nb)])

    closing = _chain_copies(base, base_vertex, all_faces)
    return KirigamiTopology(
        kind=kind, n_base_vertices=base.n_vertices, n_base_faces=m, faces=all_faces, face_kind=kinds,
        face_base=face_base, face_base_edge=face_base_edge, base_vertex=base_vertex, top_face=top_face,
        top_corner=top_corner, closing_pairs=closing, box_faces=box,
        base_boundary_edge=base.boundary_edges,
    )


def _chain_copies(base: QuadMesh, base_vertex: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Chain the copies of every base vertex into pairs (c0,c1), (c1,c2), ... (the list G)."""
    copies = np.flatnonzero(base_vertex >= 0)
    order = copies[np.argsort(base_vertex[copies], kind="stable")]
    same = base_vertex[order[1:]] == base_vertex[order[:-1]]
    return np.column_stack([order[:-1][same], order[1:][same]]).astype(np.int64)
