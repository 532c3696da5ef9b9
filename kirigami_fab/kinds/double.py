"""double (Fig. 7b): B boxes on alternating sides of the base mesh (checkerboard colouring).

With ``hexagons`` the two side faces at each inner base edge are made coplanar (a planar
hexagon).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..solver.verify import box_heights
from ..topology.boxes import box_topology
from ..topology.closing import box_sides, close_kind, copy_pairs
from ..vectors import quad_normals
from .registry import BaseNeeds, KindSpec, register


def build(base, cb_parity, origin, hexagons):
    topology = box_topology(base, "B", np.ones(base.n_faces, dtype=bool))
    return close_kind(topology, "double", [copy_pairs(topology, origin)], origin,
                      box_side=box_sides(base, topology, origin), hexagons=bool(hexagons))


def reflect_tops(topology, base_faces, B, M0):
    """The tops of the boxes on side -1 are reflected through their base face's plane (4.2.1)."""
    M0 = np.array(M0)
    side = topology.options["box_side"]
    tops = np.flatnonzero(topology.top_face >= 0)
    box_index = np.searchsorted(topology.box_faces, topology.top_face[tops])
    tops = tops[side[box_index] < 0]
    fb = topology.top_face[tops]
    p = B[base_faces[fb]]
    centre = p.mean(axis=1)
    normal = quad_normals(p)
    height = np.einsum("ij,ij->i", M0[tops] - centre, normal)
    M0[tops] -= 2 * height[:, None] * normal
    return M0


def signed_heights(M, topology, base_faces, metrics, failed, tolerances):
    """Box heights measured on each box's own side: (metrics, failed)."""
    failed = list(failed)
    if not len(topology.box_faces):
        return metrics, tuple(failed)
    heights = box_heights(M, topology, base_faces) * topology.options["box_side"]
    edges = topology.edges
    L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
    heights = heights / float(L[L > 0].mean())
    metrics = replace(metrics, box_height_min=float(heights.min()), box_height_max=float(heights.max()))
    failed = [f for f in failed if not f.startswith("box height")]
    if not metrics.box_height_min > tolerances.min_box_height:
        failed.append(f"box height {metrics.box_height_min:.2e} <= {tolerances.min_box_height:.0e} of the edge "
                      "length (on its own side)")
    return metrics, tuple(failed)


SPEC = register(KindSpec(
    name="double", position=5, build=build, aliases=("double-sided",),
    description="double-sided boxes on alternating sides of the base mesh",
    needs=BaseNeeds(two_colourable=True), allows_hexagons=True, user_top_size=True,
    adjust_initial=reflect_tops, post_check=signed_heights))
