"""C (checkerboard, Fig. 3 right): CB boxes that meet at a base vertex share the edge standing on it.

Their top corners over the vertex coincide -- and the kite holes of CB become rhombi. The box
tops form a mesh T whose edge lengths carry the Gauss curvature (3.3.3), so the solve keeps B and
T fair (shape terms) and polishes with them re-centred.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..mesh.combinatorics import polyline_triples
from ..solver.energies.displacement_fairness import displacement_fairness_block
from ..solver.energies.sheet_separation import sheet_separation_block
from ..solver.energies.vertical_fairness import vertical_fairness_block
from ..topology.boxes import box_topology, checkerboard_boxes
from ..solver.blocks import linear_block
from ..topology.closing import close_kind, copy_pairs, merge_top_corners
from ..topology.model import SIDE
from ..solver.auto_cut import AUTO_CUT_EXPANSION
from .registry import BaseNeeds, KindSpec, SolverDefaults, register
from .support import top_classes

#: weight of the shape terms (kept through the solve, re-centred by the polish; docs/decisions.md)
C_SHAPE_WEIGHT = 1e-4
#: faces of M-bar that meet at a point of M across a boundary or a cut stay this share of the edge apart
SEPARATION_MARGIN = 0.002
#: the shape terms that the polish re-centres (names of their blocks)
SHAPE_BLOCKS = ("fairness_displacement", "fairness_vertical")
#: growth per round of the proximity weight of base vertices still off the reference (CB and C; pipeline.settle)
SETTLE_ESCALATION = 10.0


def build(base, cb_parity, origin, hexagons):
    topology = box_topology(base, "CB", checkerboard_boxes(base, cb_parity, origin))
    return close_kind(topology, "C", [copy_pairs(topology, origin), merge_top_corners(topology, base, origin)],
                      origin)


def c_shape_blocks(topology, unknowns, classes, base, scale: float, weight: float) -> list:
    """Fairness blocks that let K be read off M-bar (3.3.3).

    B keeps the initial principal net's spacing (fair displacement) and the box tops follow their
    base faces (fair vertical edges).
    """
    rep = classes[topology.base_vertex_class]
    triples = polyline_triples(base)
    return [replace(displacement_fairness_block(unknowns, triples, rep, np.asarray(base.vertices), scale, weight),
                    decays=False),
            replace(vertical_fairness_block(unknowns, triples, top_classes(topology, classes, base), rep, scale,
                                            weight), decays=False)]


def boundary_corner_pairs(topology) -> np.ndarray:
    """(k, 2) M-bar vertices: at one base vertex, the base corners of the box sides on its two boundary edges.

    Where a boundary (or a cut) leaves a base vertex with a box on either boundary edge (box, flat,
    box around it), the flat face that would join the two sides at the rhombic hole of C is missing:
    the two sides meet at its corner, and nothing else holds them there. Only pairs of two boxes.
    """
    sides = np.flatnonzero((topology.face_kind == SIDE) & (topology.face_base_edge >= 0))
    sides = sides[topology.base_boundary_edge[topology.face_base_edge[sides]]]
    corners = topology.faces[sides]
    copies = topology.base_vertex[corners] >= 0
    vertex = corners[copies]
    box = np.repeat(topology.face_base[sides], copies.sum(axis=1))
    at = topology.base_vertex[vertex]
    order = np.lexsort((box, at))
    vertex, box, at = vertex[order], box[order], at[order]
    two_boxes = (at[1:] == at[:-1]) & (box[1:] != box[:-1])
    return np.column_stack([vertex[:-1][two_boxes], vertex[1:][two_boxes]]).astype(np.int64)


def boundary_neighbour_pairs(topology, base, corners: np.ndarray) -> np.ndarray:
    """(k, 2) faces of M-bar at one cut vertex or boundary bend of the base mesh that share no vertex of M-bar.

    Faces with a copy of the same original base vertex (every copy, across a cut) meet at one point
    of M; where a cut or a bend of the boundary leaves them unconnected in M-bar, nothing else keeps
    them from overlapping. Left out: the pairs of sides whose base ``corners`` (boundary_corner_pairs)
    are closed.
    """
    origin = topology.options.get("cut_origin")
    original = np.arange(base.n_vertices) if origin is None else np.asarray(origin)
    n_original = int(original.max()) + 1
    # where a face is missing round the vertex: a cut through it, or a boundary bend (3 or more faces);
    # a straight boundary (2 faces) or a corner (1) leaves nothing unconnected that met
    faces_at = np.bincount(np.asarray(base.faces).ravel(), minlength=base.n_vertices)
    cut = np.bincount(original, minlength=n_original) > 1
    bend = np.zeros(n_original, dtype=bool)
    bend[original[np.flatnonzero(base.boundary_vertices & (faces_at >= 3))]] = True
    on_boundary = cut | bend
    faces = topology.faces
    copies = topology.base_vertex[faces]                                   # (F, 4), -1 at top corners
    face, corner = np.nonzero(copies >= 0)
    vertex = original[copies[face, corner]]
    keep = on_boundary[vertex]
    incidence = np.unique(np.column_stack([vertex[keep], face[keep]]), axis=0)    # sorted by vertex
    starts = np.flatnonzero(np.r_[True, incidence[1:, 0] != incidence[:-1, 0]])
    sizes = np.diff(np.r_[starts, len(incidence)])
    pairs = [np.array(np.triu_indices(n, 1)).T + start for start, n in zip(starts, sizes, strict=True) if n > 1]
    if not pairs:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = np.unique(np.sort(incidence[np.concatenate(pairs), 1], axis=1), axis=0)
    sharing = (faces[pairs[:, 0]][:, :, None] == faces[pairs[:, 1]][:, None, :]).any(axis=(1, 2))
    closed = np.zeros(len(pairs), dtype=bool)
    for p, q in corners:
        has_p, has_q = (faces[pairs] == p).any(axis=2), (faces[pairs] == q).any(axis=2)
        closed |= (has_p[:, 0] & has_q[:, 1]) | (has_q[:, 0] & has_p[:, 1])
    return pairs[~sharing & ~closed]


def corner_closure_block(unknowns, pairs: np.ndarray, scale: float, weight: float = 1.0):
    """The two corners of every pair meet in M-bar, as they do in M: r = (p - q) / s.

    The rhombic hole of C closes at a boundary vertex as inside the mesh; left open, the two box
    sides cross there (docs/decisions.md, C at a boundary vertex between two boxes).
    """
    n = len(pairs)
    rows = np.repeat(np.arange(2 * n).reshape(n, 2), 2, axis=1)
    cols = np.stack([unknowns.columns("Mbar", pairs[:, 0]), unknowns.columns("Mbar", pairs[:, 1])], axis=2)
    vals = np.broadcast_to(np.array([1.0, -1.0]) * weight / scale, (n, 2, 2))
    return linear_block("corner_closure", rows, cols, vals, np.zeros(2 * n), 2 * n, unknowns.size, decays=False)


def extra_blocks(inputs):
    linear = c_shape_blocks(inputs.topology, inputs.unknowns, inputs.classes, inputs.base, inputs.scale,
                            C_SHAPE_WEIGHT)
    corners = boundary_corner_pairs(inputs.topology)
    if len(corners):
        linear.append(corner_closure_block(inputs.unknowns, corners, inputs.scale))
    neighbours = boundary_neighbour_pairs(inputs.topology, inputs.base, corners)
    nonlinear = [sheet_separation_block(inputs.unknowns, inputs.topology.faces, neighbours, inputs.scale,
                                        SEPARATION_MARGIN * inputs.scale)] if len(neighbours) else []
    return nonlinear, linear


SPEC = register(KindSpec(
    name="C", position=2, build=build, aliases=("checkerboard",),
    description="checkerboard: CB with adjacent boxes sharing an edge, rhombic holes (needs a principal net)",
    # far more constrained than CB (3.2.2): isometry alone enforces planarity only to second order,
    # so planarity carries a large weight, fairness a larger one, the solve more iterations; boxes
    # on half the faces take all the distortion, so they are as tall as CB's (docs/decisions.md, C)
    defaults=SolverDefaults(sf=1.0, w_fair=1e-3, w_planarity=10.0, iterations=300, height=0.5,
                            lag_regularisers=False),
    needs=BaseNeeds(principal=True, two_colourable=True, even_valence=True), checkerboard=True,
    allows_pyramid=False, seamless_tops=True, hole_corners=1,
    # flat faces between the boxes, as CB (docs/decisions.md, expansion floor)
    expansion_floor=0.1,
    # one sheet does not unfold at a star umbilic: cut there, with taller boxes (docs/decisions.md, umbilics)
    umbilic_cuts=True, umbilic_height=0.6,
    shape_blocks=SHAPE_BLOCKS, extra_blocks=extra_blocks,
    # the flat faces cannot take up distortion: cut where the unfolding expands more (solver.auto_cut;
    # docs/decisions.md, automatic cuts)
    auto_cut_expansion=AUTO_CUT_EXPANSION,
    # colliding boxes pulled apart by the repair, the base then pulled back onto the design and the L-Err
    # polished away (docs/decisions.md, settling on the reference)
    repair_collisions=True, proximity_escalation=SETTLE_ESCALATION,
    # (4)-(5) alone crush or flip cells of B-bar where the cells shrink towards one side, cut or not
    # (enneper_offcentre: 3 flipped; docs/decisions.md, B-bar orientation)
    bbar_orientation=True))
