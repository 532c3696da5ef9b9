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
from ..topology.closing import close_kind, copy_pairs, merge_top_corners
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


def extra_blocks(inputs):
    return [], c_shape_blocks(inputs.topology, inputs.unknowns, inputs.classes, inputs.base, inputs.scale,
                              C_SHAPE_WEIGHT)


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
