"""ARAP and LSCM (mesh.arap): one implementation for triangle soups and disk TriSurfaces."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.mesh.arap import arap, disk_pins, lscm, singular_values, surface_arap
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.mesh.trisurface import TriSurface
from kirigami_fab.mesh.samples import flat_grid


def _soup(mesh):
    """Both diagonal splits of every quad, as the base correspondence flattens them."""
    F = mesh.faces
    return np.asarray(mesh.vertices), np.concatenate([mesh.triangles(), F[:, [0, 1, 3]], F[:, [1, 2, 3]]])


def test_a_bent_developable_soup_flattens_isometrically():
    flat = flat_grid(5, 4)
    V = np.asarray(flat.vertices, dtype=float)
    radius = np.ptp(V[:, 0])                                # roll the grid one radian around a cylinder
    angle = V[:, 0] / radius
    bent = np.column_stack([radius * np.sin(angle), V[:, 1], radius * (1.0 - np.cos(angle))])
    _, T = _soup(flat)
    s = singular_values(bent, T, arap(bent, T))
    np.testing.assert_allclose(s, 1.0, atol=1e-6)


def test_the_default_start_has_the_area_of_the_surface():
    V, T = _soup(parse_surface("enneper:n=6").base_mesh())
    uv = arap(V, T, iterations=0)
    s = singular_values(V, T, uv)
    areas_3d = 0.5 * np.linalg.norm(np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]), axis=1)
    assert (s[:, 0] * s[:, 1] * areas_3d).sum() == pytest.approx(areas_3d.sum(), rel=1e-9)
    np.testing.assert_array_equal(uv, arap(V, T, initial=uv, iterations=0))   # a given start is kept


def test_lscm_of_a_disk_is_conformal_and_pinned():
    flat = flat_grid(4, 4)
    V = np.column_stack([np.asarray(flat.vertices)[:, :2] * [2.0, 1.0], np.zeros(flat.n_vertices)])
    s = TriSurface(V, flat.triangles())
    i, j = disk_pins(s)
    uv = lscm(s.vertices, s.faces, (i, j))
    np.testing.assert_allclose(uv[i], 0.0, atol=1e-12)
    assert uv[j] == pytest.approx([np.linalg.norm(V[j] - V[i]), 0.0])
    sig = singular_values(s.vertices, s.faces, uv)
    np.testing.assert_allclose(sig[:, 0], sig[:, 1], rtol=1e-9)


def test_a_surface_that_is_no_disk_is_refused_by_name():
    grid = flat_grid(3, 3)
    tube_faces = grid.triangles()
    V = np.asarray(grid.vertices, dtype=float)
    two = TriSurface(np.concatenate([V, V + [100.0, 0.0, 0.0]]),
                     np.concatenate([tube_faces, tube_faces + grid.n_vertices]), source="two-sheets")
    with pytest.raises(DesignError, match="two-sheets: a map to the plane needs a disk"):
        surface_arap(two)


def vase_net(nu: int = 8, nv: int = 14):
    """Meridians and parallels of a vase (radius 1 + 0.4 sin 2 pi v, a neck and a belly) over a quarter turn."""
    from kirigami_fab.mesh.quadmesh import QuadMesh

    u, v = np.meshgrid(np.linspace(0, np.pi / 2, nu + 1), np.linspace(-0.5, 0.5, nv + 1), indexing="xy")
    r = 1 + 0.4 * np.sin(2 * np.pi * v)
    V = 100.0 * np.stack([r * np.cos(u), r * np.sin(u), 2 * v], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    k = (j * (nu + 1) + i).ravel()
    return QuadMesh(V, np.column_stack([k, k + 1, k + nu + 2, k + nu + 1]), grid_shape=(nv + 1, nu + 1))


def test_the_second_start_is_tried_where_the_range_is_wider_than_boxes_absorb():
    # the vase's LSCM-started ARAP squeezes no cell (least stretch 0.70) but spreads the stretches
    # 1.74x; from the Tutte start 1.66x, and CB converges only on that one (docs/decisions.md, Tutte start)
    from kirigami_fab.mesh.arap import RANGE_LIMIT, boundary_loop, expanding_flattening, scale_range, \
        scaled_to_area, tutte

    V, T = _soup(vase_net())
    disk = T[:len(T) // 2]                                  # one split of every quad
    lscm_started = arap(V, T)
    tutte_started = arap(V, T, initial=scaled_to_area(V, T, tutte(V, disk, boundary_loop(disk))))
    assert singular_values(V, T, lscm_started)[:, 1].min() > 0.5 and scale_range(V, T, lscm_started) > RANGE_LIMIT
    assert scale_range(V, T, tutte_started) < scale_range(V, T, lscm_started) - 0.05
    chosen = expanding_flattening(V, T, disk)
    assert scale_range(V, T, chosen) == pytest.approx(scale_range(V, T, tutte_started), rel=1e-9)


def test_the_nearest_rotations_are_those_of_the_polar_decomposition():
    from kirigami_fab.mesh.arap import nearest_rotations

    rng = np.random.default_rng(7)
    J = rng.normal(size=(500, 2, 2))
    J[:100] = J[:100] @ np.diag([1.0, -1.0])            # reflections among them: det R must stay +1
    U, _, Vt = np.linalg.svd(J)
    U[np.linalg.det(U @ Vt) < 0, :, 1] *= -1
    R = nearest_rotations(J)
    np.testing.assert_allclose(R, U @ Vt, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # no rotation of a sample of angles is nearer (tr(R^T J) is the largest)
    angles = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
    trial = np.cos(angles)[None] * (J[:, 0, 0] + J[:, 1, 1])[:, None] + \
        np.sin(angles)[None] * (J[:, 1, 0] - J[:, 0, 1])[:, None]
    assert (np.einsum("tij,tij->t", R, J)[:, None] >= trial - 1e-12).all()
    assert np.array_equal(nearest_rotations(np.zeros((1, 2, 2)))[0], np.eye(2))
