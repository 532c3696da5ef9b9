"""CB: boxes on one colour of a checkerboard colouring of the base faces, the others stay flat; each hole is a kite."""
from __future__ import annotations

import numpy as np

from ..solver.energies.sheet_separation import sheet_separation_block
from ..topology.boxes import box_topology, checkerboard_boxes
from ..topology.closing import close_kind, copy_pairs
from ..solver.auto_cut import AUTO_CUT_EXPANSION
from .c import SEPARATION_MARGIN, SETTLE_ESCALATION, boundary_neighbour_pairs
from .registry import BaseNeeds, KindSpec, SolverDefaults, register


def build(base, cb_parity, origin, hexagons):
    topology = box_topology(base, "CB", checkerboard_boxes(base, cb_parity, origin))
    return close_kind(topology, "CB", [copy_pairs(topology, origin)], origin)


def extra_blocks(inputs):
    """Faces of M-bar that meet at one point of M across a cut or a boundary bend are kept apart, as in C.

    CB's kite holes leave no corners to close there (C's corner closure does not apply), only the
    separation (docs/decisions.md, CB at cuts and boundary bends).
    """
    neighbours = boundary_neighbour_pairs(inputs.topology, inputs.base, np.zeros((0, 2), dtype=np.int64))
    if not len(neighbours):
        return [], []
    return [sheet_separation_block(inputs.unknowns, inputs.topology.faces, neighbours, inputs.scale,
                                   SEPARATION_MARGIN * inputs.scale)], []


SPEC = register(KindSpec(
    name="CB", position=1, build=build, aliases=("checkerboard-boxes",),
    description="boxes on a checkerboard, the other faces stay flat",
    # half the faces stay flat, so the boxes take all the distortion: taller boxes give them room;
    # the fairness term needs its exact Hessian (docs/decisions.md, CB settings)
    defaults=SolverDefaults(height=0.5, iterations=100, lag_regularisers=False),
    # isometry holds the flat faces planar only to second order: where the first round leaves them
    # outside the tolerance, the planarity term weighs 1 from then on (docs/decisions.md, CB settings)
    planarity_escalation=1.0,
    needs=BaseNeeds(two_colourable=True, even_valence=True, principal_advised=True), checkerboard=True,
    # flat faces sit between the boxes: a tenth of the wished expansion (docs/decisions.md, expansion floor)
    expansion_floor=0.1,
    user_top_size=True, hole_corners=1,
    # lower boxes over an inner vertex of valence >= 6 (docs/decisions.md, umbilics)
    umbilic_height=0.3,
    # the flat faces cannot take up distortion: cut where the unfolding expands more (solver.auto_cut;
    # docs/decisions.md, automatic cuts)
    auto_cut_expansion=AUTO_CUT_EXPANSION,
    # on closed and CAD meshes the cuts' sides can overlap in M-bar where the whole sheet converges
    # (docs/decisions.md, automatic cuts)
    retry_uncut=True,
    # (4)-(5) alone crush or flip cells of B-bar where the cells shrink towards one side, cut or not
    # (enneper_offcentre: 3 flipped; docs/decisions.md, B-bar orientation)
    bbar_orientation=True,
    # M-bar faces at cuts and boundary bends kept apart; colliding boxes of M pulled apart by the repair
    # (docs/decisions.md, CB at cuts and boundary bends)
    extra_blocks=extra_blocks, repair_collisions=True,
    # base vertices left off the design where all else holds are pulled back (docs/decisions.md, settling on
    # the reference)
    proximity_escalation=SETTLE_ESCALATION))
