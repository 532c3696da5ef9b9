"""Closest points on a triangle mesh (mesh.proximity) are exact: equal to brute force over every
triangle, also on a reference whose triangles differ in size by an order of magnitude."""
import numpy as np
import pytest

from kirigami_fab.mesh.proximity import TriangleProximity, _closest_on_triangles
from kirigami_fab.mesh.surfaces import parse_surface


def _brute_force(V, T, q):
    p = V[T]
    feet = _closest_on_triangles(q[:, None, :], p[None, :, 0], p[None, :, 1], p[None, :, 2])
    d = np.linalg.norm(feet - q[:, None, :], axis=2)
    return d.min(axis=1)


@pytest.mark.parametrize("surface", ["ellipsoid:n=6", "torus:n=6"])
def test_closest_points_match_brute_force(surface):
    design = parse_surface(surface)
    V, T = design.reference_triangles()
    rng = np.random.default_rng(4)
    B = np.asarray(design.base_mesh().vertices)
    q = B + 0.1 * design.base_mesh().mean_edge_length * rng.standard_normal(B.shape)
    ref = TriangleProximity(V, T)
    feet, dist, tri = ref.closest(q)
    np.testing.assert_allclose(dist, _brute_force(np.asarray(V), np.asarray(T), q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(feet - q, axis=1), dist, atol=1e-12)
    if surface.startswith("ellipsoid"):
        assert len(ref._radius_groups) > 1          # triangles of very different sizes: grouped search


def test_mesh_reference_stays_on_the_exact_engine():
    """A triangulated reference (MeshReference) finds the brute-force closest points; its
    direction is the triangle normal where the foot is inside, (p - foot) / |p - foot| elsewhere."""
    from kirigami_fab.mesh.proximity import MeshReference

    base = parse_surface("enneper:n=6").base_mesh()
    V, T = np.asarray(base.vertices), base.triangles()
    rng = np.random.default_rng(9)
    q = V + base.mean_edge_length * rng.standard_normal(V.shape)
    ref = MeshReference(V, T)
    foot, direction = ref.closest(q)
    np.testing.assert_allclose(np.linalg.norm(q - foot, axis=1), _brute_force(V, T, q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.distance(q), _brute_force(V, T, q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(direction, axis=1), 1.0, atol=1e-12)
    signed = np.einsum("ij,ij->i", direction, q - foot)
    np.testing.assert_allclose(np.abs(signed), np.linalg.norm(q - foot, axis=1), atol=1e-9)


def test_a_repeated_query_answers_as_the_first_and_its_answer_cannot_be_changed_by_the_caller():
    design = parse_surface("torus:n=6")
    ref = TriangleProximity(*design.reference_triangles())
    q = np.asarray(design.base_mesh().vertices) * 1.01
    first = [a.copy() for a in ref.closest(q)]
    for a in ref.closest(q):
        a[...] = 0                                   # a caller scaling the answer in place
    again = ref.closest(q.copy())
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    moved = ref.closest(q * 1.01)[1]                 # other points: computed anew
    assert not np.array_equal(moved, first[1])
    np.testing.assert_allclose(moved, TriangleProximity(*design.reference_triangles()).closest(q * 1.01)[1], atol=0)


def test_centroids_and_radii_are_numpys_mean_and_norm_bit_for_bit():
    V, T = parse_surface("ellipsoid:n=6").reference_triangles()
    ref = TriangleProximity(V, T)
    p = np.asarray(V, dtype=np.float64)[np.asarray(T)]
    assert np.array_equal(ref._tree.data, p.mean(axis=1))
    assert np.array_equal(ref._radii, np.linalg.norm(p - p.mean(axis=1, keepdims=True), axis=2).max(axis=1))
