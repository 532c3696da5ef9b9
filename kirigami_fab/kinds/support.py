"""support (support structure, Fig. 4 right): B boxes meeting at a base vertex share the edge over it.

The top corners over every base vertex coincide and the box tops form one seamless quad mesh.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..mesh.combinatorics import polyline_triples
from ..solver.blocks import LinearBlock
from ..solver.energies.fairness import _component_matrix, second_difference_operator
from ..topology.boxes import box_topology
from ..topology.closing import close_kind, copy_pairs, merge_top_corners
from .registry import BaseNeeds, KindSpec, SolverDefaults, register


def build(base, cb_parity, origin, hexagons):
    topology = box_topology(base, "B", np.ones(base.n_faces, dtype=bool))
    return close_kind(topology, "support", [copy_pairs(topology, origin), merge_top_corners(topology, base, origin)],
                      origin)


def top_classes(topology, classes, base) -> np.ndarray:
    """(n_base,) class in M of the merged top corner over each base vertex (-1: none)."""
    tops = np.flatnonzero(topology.top_face >= 0)
    top_class = np.full(base.n_vertices, -1, dtype=np.int64)
    top_class[topology.standing_vertex(base.faces)[tops]] = classes[tops]
    return top_class


def top_fairness_block(topology, unknowns, classes, base, scale: float, weight: float) -> LinearBlock:
    """E_fair of the seamless top mesh T.

    Second differences along the base polylines of the merged top corners, so that T -- whose
    edge lengths carry the Gauss curvature read off the unfolding (3.3.3) -- is as fair as B.
    """
    top_class = top_classes(topology, classes, base)
    triples = polyline_triples(base)
    triples = triples[(top_class[triples] >= 0).all(axis=1)]
    n_classes = int(classes.max()) + 1
    has = np.flatnonzero(top_class >= 0)
    select = sp.csr_matrix((np.ones(len(has)), (has, top_class[has])), shape=(base.n_vertices, n_classes))
    D = second_difference_operator(triples, base.n_vertices)
    A = _component_matrix(D @ select, unknowns, "M", 3) * (np.sqrt(weight) / scale)
    return LinearBlock("fairness_tops", sp.csr_matrix(A), np.zeros(A.shape[0]))


def extra_blocks(inputs):
    return [], [top_fairness_block(inputs.topology, inputs.unknowns, inputs.classes, inputs.base, inputs.scale,
                                   inputs.w_fair)]


SPEC = register(KindSpec(
    name="support", position=3, build=build, aliases=("support-structure",),
    description="support structure: B boxes at a base vertex share an edge, seamless box tops",
    defaults=SolverDefaults(sf=1.0),          # box tops as large as their base (Fig. 4)
    needs=BaseNeeds(principal=True), allows_pyramid=False, seamless_tops=True,
    # no boundary hold: it costs these kinds convergence (docs/decisions.md, boundary hold)
    boundary_proximity=False,
    extra_blocks=extra_blocks))
