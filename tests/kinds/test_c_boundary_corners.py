"""C at a boundary vertex between two boxes: the box sides on its boundary edges meet in M-bar, not cross.

Around a boundary vertex with box, flat, box the flat face that would join both sides at the
rhombic hole is missing; the sides meet where its corner would be (kinds.c.corner_closure_block).
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from kirigami_fab import SolveOptions, pipeline
from kirigami_fab.kinds import build_topology
from kirigami_fab.kinds.c import boundary_corner_pairs, corner_closure_block
from kirigami_fab.solver.unknowns import kirigami_unknowns
from kirigami_fab.testing import check_jacobian
from kirigami_fab.solver.verify import overlapping_pairs
from kirigami_fab.topology.model import SIDE


@pytest.fixture(scope="module")
def notched(named_design):
    return named_design("ellipsoid6_notched")


def test_the_sides_at_the_concave_corner_are_found(notched):
    faces_at = np.bincount(notched.faces.ravel(), minlength=notched.n_vertices)
    concave = np.flatnonzero((faces_at == 3) & notched.boundary_vertices)
    assert len(concave) == 1
    concave = int(concave[0])
    t = build_topology(notched, "C", cb_parity=1)
    pairs = boundary_corner_pairs(t)
    assert pairs.shape == (1, 2)
    assert (t.base_vertex[pairs[0]] == concave).all()
    # each corner is on a side of a different box, standing on a boundary edge
    sides = [np.flatnonzero((t.faces == v).any(axis=1) & (t.face_kind == SIDE)) for v in pairs[0]]
    on_boundary = [s[t.base_boundary_edge[t.face_base_edge[s]]] for s in sides]
    assert all(len(s) == 1 for s in on_boundary)
    assert t.face_base[on_boundary[0][0]] != t.face_base[on_boundary[1][0]]
    # with the other colour the corner is flat, box, flat: no two boxes meet there
    assert len(boundary_corner_pairs(build_topology(notched, "C", cb_parity=0))) == 0


def test_the_corner_closure_block_is_zero_where_the_corners_meet(notched, rng):
    t = build_topology(notched, "C", cb_parity=1)
    pairs = boundary_corner_pairs(t)
    unknowns = kirigami_unknowns(t, t.closing_classes)
    x = rng.normal(scale=10.0, size=unknowns.size)
    block = corner_closure_block(unknowns, pairs, notched.mean_edge_length)
    check_jacobian(block, x, rtol=1e-7)
    assert np.abs(block.residual(x)).max() > 0
    Mbar = unknowns.view(x, "Mbar")
    Mbar[pairs[:, 1]] = Mbar[pairs[:, 0]]
    np.testing.assert_allclose(block.residual(x), 0.0, atol=1e-12)


def test_c_on_the_notched_patch_converges_without_overlap(notched):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = pipeline.solve(notched, "C", SolveOptions(cb_parity=1, repair_defects=False))
    assert result.converged, result.summary()
    assert len(overlapping_pairs(result.Mbar, result.topology.faces)) == 0
    assert "corner_closure" in result.parameters["residual_by_block"]
    corners = boundary_corner_pairs(result.topology)[0]
    gap = np.linalg.norm(result.Mbar[corners[0]] - result.Mbar[corners[1]])
    assert gap < 1e-4 * result.base.mean_edge_length


def test_faces_that_meet_across_a_cut_are_kept_apart():
    from kirigami_fab.kinds.c import boundary_neighbour_pairs
    from kirigami_fab.mesh.surfaces import parse_surface
    from kirigami_fab.solver.extras import cut_design

    full = parse_surface("ellipsoid:n=6").base_mesh()
    slit = [3, 10, 17, 24]                            # grid vertices (0..3, 3): from the boundary inwards
    base, origin = cut_design(full, [slit])
    t = build_topology(base, "C", cut_origin=origin)
    pairs = boundary_neighbour_pairs(t, base, boundary_corner_pairs(t))
    assert len(pairs)
    faces = t.faces
    # no pair shares a vertex of M-bar, every pair has copies of one original vertex
    assert not (faces[pairs[:, 0]][:, :, None] == faces[pairs[:, 1]][:, None, :]).any()
    original = np.asarray(origin)[np.maximum(t.base_vertex[faces], 0)]
    original = np.where(t.base_vertex[faces] >= 0, original, -1)
    assert all(set(original[a][original[a] >= 0]) & set(original[b][original[b] >= 0]) for a, b in pairs)
    # the two sides of the cut: some pair joins faces of two base faces that share a cut edge in the uncut mesh
    cut_vertices = set(slit[1:])
    across = [a for a, b in pairs
              if t.face_base[a] != t.face_base[b]
              and len(set(full.faces[t.face_base[a]]) & set(full.faces[t.face_base[b]]) & cut_vertices) >= 1]
    assert across
