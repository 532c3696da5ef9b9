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
#: the shape terms that the polish re-centres (names of their blocks)
SHAPE_BLOCKS = ("fairness_displacement", "fairness_vertical")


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
    return [], linear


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
    auto_cut_expansion=AUTO_CUT_EXPANSION))
