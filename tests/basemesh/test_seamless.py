"""Seamless base meshes: integer transitions across the cuts, watertight quads, cuts for the unfolding.

What each design gave when written: docs/decisions.md, "Closed surfaces and seamless base meshes
(tests/basemesh)".
"""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.testing import assert_converged
from kirigami_fab.errors import DesignError
from kirigami_fab.basemesh import fields
from kirigami_fab.mesh import samples
from kirigami_fab.mesh.checks import check_quad_mesh
from kirigami_fab.basemesh.cut import cut_to_disk, edge_polylines
from kirigami_fab.basemesh.remesh import generate_base_mesh
from kirigami_fab.basemesh.seamless import ROTATIONS, find_seams, seamless_parametrization
from kirigami_fab.mesh.trisurface import TriSurface
from kirigami_fab.mesh.quad_cuts import cut_base_mesh


def _cut_open(result):
    cut, _ = cut_base_mesh(result.mesh, result.cuts)
    return cut


def test_closed_torus_gives_a_closed_regular_quad_mesh():
    r = generate_base_mesh(samples.closed_torus(), field="principal", faces=250)
    m = check_quad_mesh(r.mesh)
    assert not m.boundary_edges.any()
    assert m.euler_characteristic == 0 and m.genus == 1
    assert (m.valence == 4).all()
    assert abs(m.n_faces - 250) <= 25
    assert r.seam_residual < 1e-6
    # the cuts open it to a disk for the unfolding, and M closes them again
    assert r.cuts
    assert _cut_open(r).is_disk


def test_icosphere_singularities_become_irregular_vertices():
    r = generate_base_mesh(samples.icosphere(), field="arap", faces=250, singularities="vertices")
    m = check_quad_mesh(r.mesh)
    assert not m.boundary_edges.any() and m.euler_characteristic == 2
    assert r.singularities == 8
    assert np.bincount(m.valence).tolist()[3] == 8 and set(np.unique(m.valence)) == {3, 4}
    assert _cut_open(r).is_disk


def test_slits_mode_keeps_every_vertex_regular_and_vertices_mode_does_not():
    s = samples.sphere_cap()
    slits = generate_base_mesh(s, field="arap", faces=200)
    assert slits.singularities == 4
    assert slits.quality.irregular_vertices == 0
    vertices = generate_base_mesh(s, field="arap", faces=200, singularities="vertices")
    inner = ~vertices.mesh.boundary_vertices
    assert np.count_nonzero(vertices.mesh.valence[inner] != 4) == 4
    assert vertices.mesh.is_disk and vertices.quality.angle_dev_max <= 0.5


def _seamless_setup(surface, field_fn):
    fld = field_fn(surface, alignment=0.1)
    sing, index = fld.singularities
    cut = cut_to_disk(surface, sing)
    disk = cut.surface
    cf = fields.CrossField(disk, fld.u, fld.kind)
    X, Y = cf.directions(fields.comb(disk, cf))
    flat = TriSurface(surface.vertices[cut.origin], disk.faces)
    n = flat.face_normals
    X = X - (X * n).sum(1, keepdims=True) * n
    X /= np.linalg.norm(X, axis=1, keepdims=True)
    Y = np.cross(n, X)
    cones = np.array([np.flatnonzero(cut.origin == v)[0] for v in sing], dtype=np.int64)
    return flat, X, Y, find_seams(surface, disk.faces, X, Y), cones, index


def test_seamless_map_has_integer_transitions_and_cones_on_the_lattice():
    s = samples.sphere_cap()
    flat, X, Y, seams, cones, _ = _seamless_setup(s, fields.arap_field)
    assert seams.n_arcs > 0 and len(cones) == 4
    # the arcs from a +1/4 cone turn the frame by a quarter turn
    assert (seams.rotation % 2 == 1).any()
    h = np.sqrt(s.area / 200)
    sm = seamless_parametrization(flat, X, Y, seams, 1.0 / h, cones=cones, offset=(0.5, 0.5))
    R = ROTATIONS[seams.rotation[seams.pair_arc]]
    res = sm.uv[seams.pair_to] - np.einsum("pcd,pd->pc", R, sm.uv[seams.pair_from]) - sm.translation[seams.pair_arc]
    assert np.abs(res).max() < 1e-6
    assert np.issubdtype(sm.translation.dtype, np.integer)
    assert np.abs(sm.uv[cones] - 0.5 - np.rint(sm.uv[cones] - 0.5)).max() < 1e-6
    # the map follows the field: grad u along X on (almost) every face
    from kirigami_fab.basemesh.param import alignment_error

    assert np.median(alignment_error(flat, sm.uv, X, Y)) < 5.0


def test_seams_reject_bad_options():
    s = samples.sphere_cap(n=20)
    with pytest.raises(DesignError, match="seams"):
        generate_base_mesh(s, seams="glued")
    with pytest.raises(DesignError, match="singularities"):
        generate_base_mesh(s, singularities="holes")
    with pytest.raises(DesignError, match="rectangle"):
        generate_base_mesh(s, seams="close", boundary="rectangle")
    with pytest.raises(DesignError, match="vertices"):
        generate_base_mesh(s, seams="open", singularities="vertices")


def test_edge_polylines_split_at_branch_points():
    edges = np.array([[0, 1], [1, 2], [2, 3], [2, 4], [4, 5], [6, 7], [7, 8], [6, 8]])
    lines = edge_polylines(edges, np.ones(len(edges), bool))
    as_sets = sorted(tuple(line.tolist()) for line in lines)
    assert as_sets == [(0, 1, 2), (2, 3), (2, 4, 5), (6, 7, 8, 6)]


@pytest.mark.slow
@pytest.mark.parametrize("kind, band, faces", [("B", {"R": 300.0, "r": 30.0, "half_angle_deg": 40.0}, 160),
                                               ("CB", {"R": 80.0, "r": 30.0, "half_angle_deg": 30.0}, 144),
                                               ("B", {"R": 80.0, "r": 30.0, "half_angle_deg": 30.0}, 144)])
def test_generator_cuts_are_closed_in_M_and_open_in_the_unfolding(kind, band, faces):
    from kirigami_fab import SolveOptions, solve

    s = samples.torus_band(**band)
    r = generate_base_mesh(s, field="principal", faces=faces)
    m = r.mesh
    assert m.n_boundary_loops == 2 and m.euler_characteristic == 0      # watertight around the ring
    assert len(r.cuts) == 1
    res = solve(m, kind, SolveOptions(reference=(np.asarray(s.vertices), np.asarray(s.faces)), cuts=list(r.cuts)))
    assert res.converged, res.failed
    # M closes the cut: all corners over the copies of a cut vertex meet in one point
    origin = np.asarray(res.topology.options["cut_origin"])
    base_vertex = np.asarray(res.topology.base_vertex)
    for v in np.unique(np.concatenate(r.cuts)):
        copies = np.flatnonzero(origin == v)
        assert len(copies) >= 1
        corners = np.flatnonzero(np.isin(base_vertex, copies))
        assert np.ptp(res.M[corners], axis=0).max() <= 1e-3 * m.mean_edge_length
    # M-bar is the ring cut open: one outline (an uncut ring would have two)
    assert len(res.topology.outlines) == 1


@pytest.mark.slow
@pytest.mark.parametrize("opening", [90.0, 110.0])
def test_B_converges_at_valence_3_vertices_of_a_hemisphere(opening):
    """Four valence-3 vertices on a (more than) hemisphere, no cuts: the least-squares fit of (4)-(5)
    shrinks the cells inside the cones, the refit with the expanding guard must not."""
    from kirigami_fab.solver.correspondence import base_correspondence
    from kirigami_fab.solver.energies.expanding import diagonal_lengths
    from kirigami_fab import SolveOptions, solve

    s = samples.sphere_cap(opening_deg=opening, n=36)
    m = generate_base_mesh(s, field="arap", faces=160, singularities="vertices").mesh
    inner = ~m.boundary_vertices
    assert np.count_nonzero(m.valence[inner] == 3) == 4 and np.all(m.valence[inner] >= 3)
    corr = base_correspondence(m, np.arange(m.n_faces), np.full(m.n_faces, 0.5))
    V, C = np.asarray(m.vertices), np.asarray(m.face_centroids)
    ratio = (diagonal_lengths(corr.Bbar, corr.Cbar, m.edges, m.edge_faces)
             / diagonal_lengths(V, C, m.edges, m.edge_faces))
    assert ratio.min() >= 1.0              # B -> B-bar expanding (paper 4.1.2)
    res = solve(m, "B", SolveOptions(reference=(np.asarray(s.vertices), np.asarray(s.faces))))
    assert_converged(res)
