"""Cutting triangle surfaces to disks: closed surfaces, handles, singularities, distortion."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.mesh import samples
from kirigami_fab.basemesh.cut import cut_to_disk, expansion, split_along_edges
from kirigami_fab.mesh.trisurface import TriSurface


def test_split_along_a_path_opens_a_slit():
    s = samples.torus_patch(n=12)
    # the interior edges of one parameter line, from the boundary inwards
    cut = np.zeros(len(s.edges), bool)
    inner = ~s.boundary_edges
    e = np.flatnonzero(inner)[:1]
    cut[e] = True
    out, origin = split_along_edges(s, cut)
    np.testing.assert_array_equal(out.vertices, s.vertices[origin])
    assert out.n_faces == s.n_faces and out.area == pytest.approx(s.area)
    # an interior edge cut alone only opens if it touches the boundary; otherwise nothing splits
    a, b = s.edges[e[0]]
    expected = int(s.boundary_vertices[a]) + int(s.boundary_vertices[b])
    assert out.n_vertices == s.n_vertices + expected


@pytest.mark.parametrize("make,genus", [(lambda: samples.icosphere(subdivisions=3), 0),
                                        (lambda: samples.closed_torus(), 1)])
def test_closed_surfaces_become_disks(make, genus):
    s = make()
    assert s.genus == genus and s.n_boundary_loops == 0
    c = cut_to_disk(s)
    assert c.surface.is_disk
    assert c.n_cut_edges > 0
    np.testing.assert_allclose(c.surface.vertices, s.vertices[c.origin])
    assert c.surface.area == pytest.approx(s.area)


def test_annulus_is_joined_to_a_disk():
    s = samples.closed_torus(n=32, m=12)
    # drop a ring of faces: a torus minus a band is an annulus (two boundary loops, genus 0)
    v = np.arctan2(s.vertices[:, 2], np.hypot(s.vertices[:, 0], s.vertices[:, 1]) - 80.0)
    keep = ~(np.abs(v[s.faces]).max(axis=1) < 0.6)
    used, faces = np.unique(s.faces[keep], return_inverse=True)
    annulus = TriSurface(s.vertices[used], faces.reshape(-1, 3))
    assert annulus.n_boundary_loops == 2 and annulus.genus == 0
    c = cut_to_disk(annulus)
    assert c.surface.is_disk


def test_cuts_reach_the_terminals():
    s = samples.sphere_cap()
    interior = np.flatnonzero(~s.boundary_vertices)
    terminals = interior[[10, len(interior) // 2]]
    c = cut_to_disk(s, terminals)
    assert c.surface.is_disk
    cut_vertices = np.unique(s.edges[c.cut_edges])
    assert set(terminals.tolist()) <= set(cut_vertices.tolist())
    # a terminal at the tip of a slit stays one vertex, every other cut vertex is doubled
    counts = np.bincount(c.origin, minlength=s.n_vertices)
    assert (counts[terminals] == 1).all()


def test_distortion_cuts_lower_the_expansion():
    s = samples.icosphere(subdivisions=3)
    plain = cut_to_disk(s)
    better = cut_to_disk(s, max_distortion=2.0, max_cuts=3)
    assert better.distortion_after < better.distortion_before
    assert better.n_cut_edges > plain.n_cut_edges
    assert better.notes
    from kirigami_fab.mesh.arap import surface_arap

    assert expansion(better.surface, surface_arap(better.surface)) == pytest.approx(better.distortion_after, rel=0.05)


def test_two_pieces_are_refused():
    a = samples.icosphere(subdivisions=1)
    two = TriSurface(np.concatenate([a.vertices, a.vertices + 500.0]), np.concatenate([a.faces, a.faces + a.n_vertices]),
                     source="two spheres")
    with pytest.raises(DesignError, match="2 separate pieces"):
        cut_to_disk(two)
