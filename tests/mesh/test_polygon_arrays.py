"""Edges shared by QuadMesh, TriSurface and KirigamiTopology (mesh.polygon_arrays)."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh import samples
from kirigami_fab.mesh.polygon_arrays import (face_adjacency_graph, face_halfedges, halfedge_twins, kept_halfedges,
                                             unique_edges)
from kirigami_fab.mesh.trisurface import TriSurface
from kirigami_fab.mesh.samples import flat_grid


def test_twins_run_the_other_way_and_only_inside():
    mesh = flat_grid(3, 2)
    he = mesh.halfedges
    twins = mesh.halfedge_twins
    inner = twins >= 0
    np.testing.assert_array_equal(he[twins[inner]], he[inner][:, ::-1])
    np.testing.assert_array_equal(twins[twins[inner]], np.flatnonzero(inner))
    np.testing.assert_array_equal(~inner, mesh.boundary_edges[mesh.halfedge_edge])


def test_two_halfedges_in_one_direction_are_no_twins():
    he = np.array([[0, 1], [0, 1], [1, 2], [2, 1]])
    _, edge_of, _ = unique_edges(he)
    np.testing.assert_array_equal(halfedge_twins(he, edge_of), [-1, -1, 3, 2])


def test_collapsed_edges_are_no_halfedges():
    faces = np.array([[0, 1, 2, 2], [3, 4, 5, 6]])
    he, face = kept_halfedges(faces)
    assert (he[:, 0] != he[:, 1]).all() and len(he) == 7
    np.testing.assert_array_equal(face, [0, 0, 0, 1, 1, 1, 1])
    he, face = kept_halfedges(faces, np.array([1]))
    np.testing.assert_array_equal(he, [[3, 4], [4, 5], [5, 6], [6, 3]])


def test_valence_counts_the_edges_at_a_vertex_of_any_surface():
    grid = flat_grid(2, 2)
    np.testing.assert_array_equal(grid.valence.reshape(3, 3), [[2, 3, 2], [3, 4, 3], [2, 3, 2]])
    tri = TriSurface(grid.vertices, grid.triangles())
    assert tri.valence[4] == 6 and tri.valence.sum() == 2 * len(tri.edges)


@pytest.mark.parametrize("surface", [samples.noisy_scan(n=40), samples.icosphere(subdivisions=2),
                                     samples.closed_torus(n=12, m=6)], ids=["scan", "icosphere", "torus"])
def test_unique_edges_equal_numpy_unique_of_the_rows(surface):
    he = face_halfedges(np.asarray(surface.faces))
    edges, inverse, counts = unique_edges(he)
    ref_edges, ref_inverse, ref_counts = np.unique(np.sort(he, axis=1), axis=0, return_inverse=True, return_counts=True)
    assert np.array_equal(edges, ref_edges) and edges.dtype == ref_edges.dtype
    assert np.array_equal(inverse, ref_inverse.reshape(-1)) and np.array_equal(counts, ref_counts)


def test_face_graph_joins_faces_across_shared_edges_only():
    # three quads in a row, and a fourth that touches the last one at a vertex only
    faces = np.array([[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [7, 8, 9, 10]])
    graph = face_adjacency_graph(*kept_halfedges(faces), len(faces)).toarray()
    np.testing.assert_array_equal(graph + graph.T, [[0, 1, 0, 0], [1, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 0]])


def test_face_graph_ignores_collapsed_edges():
    # two triangles-as-quads whose collapsed edges sit at one apex vertex 4: no shared edge there
    faces = np.array([[0, 1, 4, 4], [2, 3, 4, 4]])
    graph = face_adjacency_graph(*kept_halfedges(faces), len(faces))
    assert graph.nnz == 0
