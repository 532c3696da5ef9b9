"""Row-wise vector helpers (kirigami_fab.vectors)."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.vectors import quad_normals, unit


def test_unit_scales_rows_to_length_one_and_keeps_zero_rows():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0], [1e-100, 0.0, 0.0]])
    u = unit(v)
    np.testing.assert_allclose(np.linalg.norm(u[[0, 2]], axis=1), 1.0, rtol=1e-15)
    np.testing.assert_array_equal(u[1], 0.0)
    np.testing.assert_allclose(u[0], [0.6, 0.8, 0.0], rtol=1e-15)
    np.testing.assert_allclose(unit(v[None])[0], u, rtol=0)               # along the last axis


def test_quad_normals_are_perpendicular_to_both_diagonals():
    mesh = parse_surface("enneper:n=5").base_mesh()                         # skew quads
    p = np.asarray(mesh.vertices)[mesh.faces]
    n = quad_normals(p)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-14)
    for d in (p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]):
        assert np.abs(np.einsum("ij,ij->i", n, d)).max() <= 1e-12 * np.linalg.norm(d, axis=1).max()
    np.testing.assert_array_equal(mesh.face_normals, n)
    square = np.array([[[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]])
    np.testing.assert_array_equal(quad_normals(square), [[0.0, 0.0, 1.0]])   # counter-clockwise: +z


def test_half_the_diagonal_cross_is_the_area_of_a_planar_quad():
    from kirigami_fab.vectors import diagonal_cross

    trapezoid = np.array([[0.0, 0, 0], [4, 0, 0], [3, 2, 0], [1, 2, 0]])       # area (4 + 2) / 2 * 2 = 6
    tilted = trapezoid @ np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0].T
    assert 0.5 * np.linalg.norm(diagonal_cross(tilted)) == pytest.approx(6.0, rel=1e-14)
