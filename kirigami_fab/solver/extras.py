"""Energies, initial-guess fix-ups and checks of the options any kind can take, read off the topology's options.

Cuts (``cut_origin``), pyramid boxes, planar hexagons, double-sided boxes (``box_side``), the
re-projected surface proximity, the box-height floor and the collision check. What belongs to
one kind only is declared with that kind (:mod:`kirigami_fab.kinds`).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import DesignError
from ..mesh.combinatorics import polyline_triples
from ..mesh.quad_cuts import cut_base_mesh
from ..mesh.quadmesh import QuadMesh
from ..topology.model import SIDE, TOP, KirigamiTopology
from ..vectors import quad_normals, unit
from .collision import find_collisions
from .energies.box_height import box_height_block
from .energies.cut_fairness import bbar_fairness_block
from .energies.cut_sides import cut_flap_pairs, cut_sides_block
from .energies.fairness import fairness_block
from .energies.hexagon import hexagon_block, hexagon_quads
from .energies.pyramid_gaps import apex_gaps, pyramid_gap_block
from .energies.surface_proximity import surface_proximity_block
from .initialization import _side_index


# ---- box shapes ------------------------------------------------------------------------------------
def resolve_sf(sf, base: QuadMesh, default: float):
    """A number, one value per face or a callable ``f(centroids (m, 3)) -> (m,)``; None: ``default``."""
    if sf is None:
        return default
    if callable(sf):
        try:
            values = sf(np.asarray(base.face_centroids))
        except Exception as exc:   # the user's function: report what went wrong, where
            raise DesignError(f"the s_f function failed on the face centroids: {type(exc).__name__}: {exc}") from None
        return np.asarray(values, dtype=np.float64)
    if isinstance(sf, str):
        raise DesignError(f"sf {sf!r}: give a number, one value per base face or a function (read an s_f file "
                          "with kirigami_fab.io.sf_map.read_sf_file)")
    return sf


# ---- design ------------------------------------------------------------------------------------------
def cut_design(base: QuadMesh, cuts):
    """Cut the base mesh open along ``cuts`` (vertex polylines): (cut mesh, origin or None)."""
    if not cuts:
        return base, None
    return cut_base_mesh(base, cuts)


# ---- initial guess ---------------------------------------------------------------------------------
def pyramid_flaps(topology: KirigamiTopology, base_faces: np.ndarray, M0: np.ndarray, Mbar0: np.ndarray,
                  Bbar: np.ndarray) -> np.ndarray:
    """Pyramids: a flap over a boundary edge is a triangle.

    It is laid out in M-bar congruent to M, apex at the cell centre and foot edge parallel to the
    cell's B-bar edge (paper 4.2.1).
    """
    Mbar0 = np.array(Mbar0)
    if not topology.options.get("pyramid"):
        return Mbar0
    sides = np.flatnonzero((topology.face_kind == SIDE)
                           & topology.base_boundary_edge[np.maximum(topology.face_base_edge, 0)])
    if len(sides):
        quad = topology.faces[sides]                       # (s_a, s_b, apex, apex)
        k = _side_index(topology, sides)
        fb = topology.face_base[sides]
        w0, w1 = Bbar[base_faces[fb, k]], Bbar[base_faces[fb, (k + 1) % 4]]
        u = unit(w1 - w0)
        out = np.column_stack([u[:, 1], -u[:, 0]])
        apex, fa, fbt = M0[quad[:, 2]], M0[quad[:, 0]], M0[quad[:, 1]]
        e = unit(fbt - fa)
        xa = np.einsum("ij,ij->i", fa - apex, e)
        xb = np.einsum("ij,ij->i", fbt - apex, e)
        y = np.linalg.norm(fa - apex - xa[:, None] * e, axis=1)
        A = Mbar0[quad[:, 2]]
        Mbar0[quad[:, 0]] = A + xa[:, None] * u + y[:, None] * out
        Mbar0[quad[:, 1]] = A + xb[:, None] * u + y[:, None] * out
    return Mbar0


# ---- energies --------------------------------------------------------------------------------------
def option_blocks(inputs, nonlinear: list, linear: list, *, reference_object=None, original_base=None,
                  w_hexagon: float = 1.0) -> tuple[list, list]:
    """The common blocks with those of the topology's options added or replaced.

    Pyramid gaps, the box-height floor, hexagons, cuts (their sides, the fairness of B across them
    and of B-bar), the re-projected surface proximity. ``inputs``:
    :class:`kirigami_fab.kinds.BlockInputs`.
    """
    topology, unknowns, classes, base, scale = inputs.topology, inputs.unknowns, inputs.classes, inputs.base, \
        inputs.scale
    nonlinear, linear = list(nonlinear), list(linear)
    rep = topology.base_vertex_class
    if topology.options.get("pyramid"):
        nonlinear.append(pyramid_gap_block(unknowns, apex_gaps(topology), margin=1e-3))
    if len(topology.box_faces):
        # inactive while boxes stand upright; catches a box passing through its base
        nonlinear.append(height_floor(topology, unknowns, classes, base, scale))
    if topology.options.get("hexagons"):
        nonlinear.append(hexagon_block(unknowns, hexagon_quads(topology), classes, scale, w_hexagon))
    origin = topology.options.get("cut_origin")
    if origin is not None:
        pairs = cut_flap_pairs(topology, base)
        if len(pairs):
            nonlinear.append(cut_sides_block(unknowns, pairs, scale))
    if origin is not None and original_base is not None:
        # fairness of B (in M) runs across the cuts: polylines of the uncut mesh, any copy of a vertex
        first_copy = np.full(original_base.n_vertices, -1, dtype=np.int64)
        first_copy[origin[::-1]] = np.arange(len(origin))[::-1]
        triples = first_copy[polyline_triples(original_base)]
        linear = [b for b in linear if b.name != "fairness"]
        linear.append(fairness_block(unknowns, triples, classes[rep], topology.base_vertex, base.n_vertices, scale,
                                     inputs.w_fair, include_bbar=False))
        linear.append(bbar_fairness_block(unknowns, polyline_triples(base), topology.base_vertex, base.n_vertices,
                                          scale, inputs.w_fair))
    if reference_object is not None:
        linear = [b for b in linear if b.name != "proximity"]
        nonlinear.append(surface_proximity_block(unknowns, classes[rep], reference_object, scale, inputs.w_prox))
    return nonlinear, linear


def height_floor(topology: KirigamiTopology, unknowns, classes, base: QuadMesh, scale: float,
                 fraction: float = 0.02):
    """One-sided floor on the box heights (energies.box_height), boxes on their own side."""
    is_top = topology.face_kind == TOP
    fb = topology.face_base[is_top]
    tops = classes[topology.faces[is_top]]
    bases = classes[topology.base_vertex_class[base.faces[fb]]]
    p = np.asarray(base.vertices)[base.faces[fb]]
    normal = quad_normals(p)
    side = topology.options.get("box_side")
    if side is not None:
        normal = normal * np.asarray(side)[np.searchsorted(topology.box_faces, fb)][:, None]
    return box_height_block(unknowns, tops, bases, normal, fraction * scale, scale)


# ---- after verification ----------------------------------------------------------------------------
def collision_check(M: np.ndarray, topology: KirigamiTopology, metrics, failed):
    """The collision check of the folded M: (metrics, failed, report entries)."""
    found = find_collisions(M, topology)
    metrics = replace(metrics, colliding_pairs=found.count, collision_depth_max=found.depth_max)
    failed = list(failed)
    if found.count:
        failed.append(f"{found.count} intersecting face pairs in the folded kirigami (boxes of "
                      f"{len(found.box_pairs)} base-face pairs collide, depth up to {found.depth_max:.1e} of the "
                      "edge length)")
    return metrics, tuple(failed), {"colliding_base_faces": found.box_pairs.tolist()[:50]}

