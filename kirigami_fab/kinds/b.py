"""B: a box (top and four sides) on every base face; a valence-n inner vertex opens to a 2n-gon hole."""
from __future__ import annotations

import numpy as np

from ..topology.boxes import box_topology
from ..topology.closing import close_kind, copy_pairs
from .registry import KindSpec, register


def boxes_on_every_face(base, kind: str, origin):
    """Return B's boxes on every base face, closed and named ``kind`` (B or pyramid)."""
    topology = box_topology(base, "B", np.ones(base.n_faces, dtype=bool))
    return close_kind(topology, kind, [copy_pairs(topology, origin)], origin)


def build(base, cb_parity, origin, hexagons):
    """Build B's topology: a box on every face."""
    return boxes_on_every_face(base, "B", origin)


SPEC = register(KindSpec(
    name="B", position=0, build=build, aliases=("boxes",),
    description="a box on every face",
    user_top_size=True, hole_corners=2,
    # every face is a box: a pair that collides (a concave fold, a narrow gap) is pulled apart by the repair
    # (docs/decisions.md, collision repair)
    repair_collisions=True,
    # boxes too low for the design somewhere stall the LM: once more, 1.5x as high (docs/decisions.md, height retry)
    retry_height=1.5))
