"""Triangle-surface operators, cross fields, ARAP and the aligned parametrisation."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.basemesh import fields
from kirigami_fab.mesh import samples
from kirigami_fab.mesh.arap import disk_pins, lscm, singular_values, surface_arap
from kirigami_fab.basemesh.param import aligned_parametrization, alignment_error
from kirigami_fab.mesh.trisurface import TriSurface, smooth_surface


def cylinder_patch(radius=50.0, n=24, seed=1) -> TriSurface:
    """A developable patch: ARAP must flatten it isometrically."""
    s = samples.torus_patch(n=n, seed=seed)   # reuse the irregular triangulation
    rng = np.random.default_rng(seed)
    a = np.linspace(0, 1, n + 1)
    u, v = np.meshgrid(a, a, indexing="xy")
    u, v = u.ravel(), v.ravel()
    inner = (u > 0) & (u < 1) & (v > 0) & (v < 1)
    u = u + inner * 0.3 / n * (rng.random(len(u)) - 0.5)
    th = 1.2 * u
    P = np.column_stack([radius * np.cos(th), radius * np.sin(th), 80.0 * v])
    return TriSurface(P, s.faces, source="cylinder")


def test_gradient_operator_is_exact_on_linear_functions():
    s = samples.torus_patch(n=10)
    a = np.array([0.3, -1.2, 2.0])
    f = s.vertices @ a
    g = (s.gradient_operator @ f).reshape(-1, 3)
    n = s.face_normals
    tangential = a - (n @ a)[:, None] * n
    np.testing.assert_allclose(g, tangential, atol=1e-9)


def test_cotangent_laplacian_is_psd_and_kills_constants():
    s = samples.noisy_scan(n=12)
    L = s.cotangent_laplacian
    np.testing.assert_allclose(L @ np.ones(s.n_vertices), 0, atol=1e-9)
    x = np.random.default_rng(0).standard_normal(s.n_vertices)
    assert x @ (L @ x) > 0


def test_topology_of_the_samples():
    assert samples.sphere_cap(n=8).is_disk
    closed = samples.icosphere(subdivisions=2)
    assert closed.euler_characteristic == 2 and closed.genus == 0 and closed.n_boundary_loops == 0
    torus = samples.closed_torus(n=16, m=8)
    assert torus.genus == 1


def test_poincare_hopf_on_a_closed_sphere():
    """Any cross field on a sphere has indices summing to the Euler characteristic 2."""
    s = samples.icosphere(subdivisions=3)
    for field in (fields.guide_field(s, (1.0, 0.3, 0.2)), fields.principal_field(s)):
        idx = fields.vertex_indices(s, field.u)
        assert idx.sum() == 4 * 2
        assert len(field.singularities[0]) >= 1


def test_guide_field_on_a_plane_is_the_guide():
    s = samples.noisy_scan(noise=0.0, n=10)
    flat = TriSurface(np.column_stack([s.vertices[:, :2], np.zeros(s.n_vertices)]), s.faces)
    g = np.array([1.0, 2.0, 0.0]) / np.sqrt(5)
    f = fields.guide_field(flat, g)
    X, Y = f.directions(fields.comb(flat, f))
    best = np.maximum(np.abs(X @ g), np.abs(Y @ g))
    np.testing.assert_allclose(best, 1.0, atol=1e-9)
    assert len(f.singularities[0]) == 0


def test_principal_field_on_the_torus_follows_parallels_and_meridians():
    s = samples.torus_patch()
    f = fields.principal_field(s, alignment=1.0)
    X, _ = f.directions()
    c = s.face_centroids
    par = np.column_stack([-c[:, 1], c[:, 0], np.zeros(len(c))])
    par /= np.linalg.norm(par, axis=1, keepdims=True)
    a = np.degrees(np.arccos(np.clip(np.abs((X * par).sum(1)), 0, 1)))
    a = np.minimum(a, 90 - a)
    assert np.median(a) < 1.5 and np.percentile(a, 95) < 5.0
    assert len(f.singularities[0]) == 0


def test_comb_is_consistent_without_singularities():
    s = samples.torus_patch(n=20)
    f = fields.principal_field(s)
    phi = fields.comb(s, f)
    inner, a, b, af, ag = fields.edge_transport(s)
    jump = (phi[b] - phi[a] - (ag - af)) / (0.5 * np.pi)
    np.testing.assert_allclose(jump, np.rint(jump), atol=0.5)      # defined mod quarter turns
    assert (np.rint(jump) % 4 == 0).all()


def test_arap_is_isometric_on_a_developable_patch():
    s = cylinder_patch()
    for uv in (surface_arap(s), ):
        sig = singular_values(s.vertices, s.faces, uv)
        assert np.abs(sig - 1).max() < 1e-3
    sig = singular_values(s.vertices, s.faces, lscm(s.vertices, s.faces, disk_pins(s)))   # conformal: sigma1 = sigma2
    assert np.abs(sig[:, 0] / sig[:, 1] - 1).max() < 1e-6 + 1e-3


def test_aligned_parametrisation_follows_the_field():
    s = samples.torus_patch(n=24)
    f = fields.principal_field(s)
    X, Y = f.directions(fields.comb(s, f))
    uv = aligned_parametrization(s, X, Y)
    err = alignment_error(s, uv, X, Y)
    assert np.median(err) < 1.0 and np.percentile(err, 95) < 3.0
    # orientation preserved: (grad u, grad v, n) right-handed on every face
    G = s.gradient_operator
    gu, gv = (G @ uv[:, 0]).reshape(-1, 3), (G @ uv[:, 1]).reshape(-1, 3)
    assert ((np.cross(gu, gv) * s.face_normals).sum(1) > 0).all()


def test_smoothing_removes_noise_and_keeps_shape():
    noisy = samples.noisy_scan()
    clean = samples.noisy_scan(noise=0.0)
    h = 12.0
    # compare heights away from the boundary (the boundary curve itself is smoothed too)
    inside = (np.abs(clean.vertices[:, :2]) < 70).all(axis=1)

    def height_error(s):
        return np.abs(s.vertices[inside, 2] - clean.vertices[inside, 2]).mean()

    before = height_error(noisy)
    for s in (smooth_surface(noisy, h), smooth_surface(noisy, h, keep_shape=True)):
        assert height_error(s) < 0.5 * before
    assert height_error(smooth_surface(clean, h, keep_shape=True)) < 0.5 * height_error(smooth_surface(clean, h))
    with pytest.raises(ValueError):
        smooth_surface(clean, h, weights="bogus")
