"""gsupport (generalized support structure, Figs.

10 and 19): the two boxes at every base edge share their side face over it (a double-layer flap);
only the top corners close, the feet of the flaps stay free, so the holes close "in a different
manner" (the two hole edges at a foot pair up, not the two at a top corner). Each flap unfolds to a
strip folded in half along its foot edge, and the wedge angles of these strips around a vertex are
the gaps omega_i of Fig. 10. Free feet may swing into the next flap; the flap-gap energy keeps them
apart.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..solver.energies.flap_gaps import flap_corners, flap_gap_block
from ..solver.energies.proximity import proximity_block
from ..topology.boxes import box_topology
from ..topology.closing import close_kind, merge_top_corners
from .registry import BaseNeeds, KindSpec, SolverDefaults, register
from .support import top_fairness_block

#: distance (x the mean edge length) by which the free foot of a flap stays inside the box off the
#: plane of the other side at a box corner (solver.energies.flap_gaps)
FLAP_GAP = 0.02
#: weight of the free feet's tangent-plane proximity, relative to w_prox: the foot of a flap lies on
#: the line of its fold in M-bar, so held on the tangent plane too it has little room left to stay
#: out of the next flap (docs/decisions.md, gsupport)
FEET_PROXIMITY = 1e-2


def build(base, cb_parity, origin, hexagons):
    topology = box_topology(base, "B", np.ones(base.n_faces, dtype=bool))
    # the feet of the flaps stay free: no closing pairs among the copies of base vertices (the two
    # side faces over an inner edge already share their foot edge, a fold)
    return close_kind(topology, "gsupport", [merge_top_corners(topology, base, origin)], origin)


def extra_blocks(inputs):
    """Top fairness, box-corner feet kept apart, base vertices held near the reference.

    The two sides of a box corner keep their feet apart so that they meet only at the top corner,
    and every copy of a base vertex is held (weakly) near the reference.
    """
    topology, unknowns, classes, base, scale = inputs.topology, inputs.unknowns, inputs.classes, inputs.base, \
        inputs.scale
    rows, apex = flap_corners(topology, classes)
    nonlinear = [flap_gap_block(unknowns, rows, apex, scale, FLAP_GAP * scale)]
    rep = topology.base_vertex_class
    copies = np.flatnonzero(topology.base_vertex >= 0)
    copies = copies[classes[copies] != classes[rep[topology.base_vertex[copies]]]]
    bv = topology.base_vertex[copies]
    feet = replace(proximity_block(unknowns, classes[copies], np.asarray(base.vertices)[bv],
                                   np.asarray(base.vertex_normals)[bv], scale, FEET_PROXIMITY * inputs.w_prox),
                   name="proximity_feet")
    return nonlinear, [top_fairness_block(topology, unknowns, classes, base, scale, inputs.w_fair), feet]


SPEC = register(KindSpec(
    name="gsupport", position=4, build=build, aliases=("generalized-support",),
    description="generalized support structure: boxes at a base edge share a side face (flaps)",
    # the isometry alone lets the box tops bend: planarity weight 1 (docs/decisions.md, gsupport)
    defaults=SolverDefaults(sf=1.0, w_planarity=1.0),
    needs=BaseNeeds(principal=True), allows_pyramid=False, seamless_tops=True,
    boundary_proximity=False,                 # as support structures
    extra_blocks=extra_blocks))
