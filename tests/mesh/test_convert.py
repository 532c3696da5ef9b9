"""Quad meshes from grids, loose quads and split-quad triangle meshes; planar quads."""
import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.mesh.convert import (planar_quads, quad_mesh_from_corners, quad_mesh_from_grid,
                                       quad_mesh_from_triangles)
from kirigami_fab.mesh.surfaces import parse_surface


@pytest.fixture
def base():
    return parse_surface("enneper:n=4").base_mesh()


def test_grid_matches_the_surface_grid(base):
    rows, cols = base.grid_shape
    mesh = quad_mesh_from_grid(np.asarray(base.vertices).reshape(rows, cols, 3))
    np.testing.assert_array_equal(mesh.faces, base.faces)
    np.testing.assert_array_equal(mesh.vertices, base.vertices)


def test_grid_too_small_is_refused():
    with pytest.raises(DesignError, match="rows >= 2"):
        quad_mesh_from_grid(np.zeros((1, 5, 3)))


def test_corners_merge_back_into_the_mesh(base):
    rng = np.random.default_rng(0)
    corners = np.asarray(base.vertices)[base.faces] + rng.normal(scale=1e-9, size=(base.n_faces, 4, 3))
    mesh = quad_mesh_from_corners(corners)
    assert mesh.n_vertices == base.n_vertices and mesh.n_faces == base.n_faces
    np.testing.assert_allclose(mesh.vertices[mesh.faces], np.asarray(base.vertices)[base.faces], atol=1e-8)
    np.testing.assert_array_equal(mesh.edges.shape, base.edges.shape)


def test_corners_oriented_consistently_and_by_normals(base):
    corners = np.asarray(base.vertices)[base.faces].copy()
    corners[::3] = corners[::3, ::-1]        # CAD wires can run either way
    mesh = quad_mesh_from_corners(corners)   # consistent, up side of face 0
    np.testing.assert_allclose(mesh.face_normals, -np.asarray(base.face_normals), atol=1e-12)
    mesh = quad_mesh_from_corners(corners, normals=base.face_normals)
    np.testing.assert_allclose(mesh.face_normals, base.face_normals, atol=1e-12)
    # a majority vote: a few wrong normals do not turn the sheet over
    normals = np.asarray(base.face_normals).copy()
    normals[:3] *= -1
    mesh = quad_mesh_from_corners(corners, normals=normals)
    np.testing.assert_allclose(mesh.face_normals, base.face_normals, atol=1e-12)


def test_a_moebius_strip_is_refused():
    n = 12
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    def point(t, s):
        return np.stack([(1 + s * np.cos(t / 2)) * np.cos(t), (1 + s * np.cos(t / 2)) * np.sin(t), s * np.sin(t / 2)], -1)
    t1 = np.roll(t, -1)
    t1[-1] = 2 * np.pi
    corners = np.stack([point(t, -0.3), point(t1, -0.3), point(t1, 0.3), point(t, 0.3)], axis=1)
    with pytest.raises(DesignError, match="non-orientable"):
        quad_mesh_from_corners(corners)


def test_corners_bad_shape_is_refused():
    with pytest.raises(DesignError, match=r"\(m > 0, 4, 3\)"):
        quad_mesh_from_corners(np.zeros((2, 3, 3)))


def split(faces, order):
    a, b, c, d = faces.T
    if order == "consecutive":          # FreeCAD's OBJ reader
        tris = np.stack([np.column_stack([a, b, c]), np.column_stack([c, d, a])], axis=1).reshape(-1, 3)
    else:                               # all first halves, then all second halves
        tris = np.concatenate([np.column_stack([a, b, c]), np.column_stack([c, d, a])])
    return tris


@pytest.mark.parametrize("order", ["consecutive", "blocks"])
def test_triangles_rejoin_into_the_quads(base, order):
    mesh = quad_mesh_from_triangles(base.vertices, split(np.asarray(base.faces), order))
    assert mesh.n_faces == base.n_faces
    same = {tuple(np.roll(f, -np.argmin(f))) for f in base.faces.tolist()}
    assert {tuple(np.roll(f, -np.argmin(f))) for f in mesh.faces.tolist()} == same


def test_a_real_triangle_mesh_is_refused():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.3], [2, 0, 0]], float)
    t = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3]])
    with pytest.raises(DesignError, match="even number"):
        quad_mesh_from_triangles(v, t)
    t = np.array([[0, 1, 2], [1, 4, 3]])
    with pytest.raises(DesignError, match="triangle"):
        quad_mesh_from_triangles(v, t)


def test_planar_quads_are_planar_and_close():
    rng = np.random.default_rng(3)
    base = parse_surface("enneper:n=3").base_mesh()
    corners, centre, normal = planar_quads(base.vertices, base.faces)
    offset = np.einsum("fkj,fj->fk", corners - centre[:, None], normal)
    np.testing.assert_allclose(offset, 0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1)
    assert (np.einsum("ij,ij->i", normal, base.face_normals) > 0).all()
    move = np.linalg.norm(corners - np.asarray(base.vertices)[base.faces], axis=2).max()
    assert 0 < move < 0.05 * base.mean_edge_length
    # an already planar quad does not move
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float) @ np.linalg.qr(rng.normal(size=(3, 3)))[0]
    c, _, _ = planar_quads(square, np.array([[0, 1, 2, 3]]))
    np.testing.assert_allclose(c[0], square, atol=1e-12)
