"""Decimation of dense inputs before the base-mesh pipeline."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh import samples
from kirigami_fab.mesh.decimate import for_base_mesh, onto_surface, surface_errors, working_triangles
from kirigami_fab.mesh.proximity import TriangleProximity


@pytest.fixture(scope="module")
def dense():
    return samples.noisy_scan(n=120, noise=0.0)        # 28,322 triangles


def _same_topology(a, b):
    return (a.euler_characteristic, a.n_boundary_loops, a.n_components) == \
        (b.euler_characteristic, b.n_boundary_loops, b.n_components)


def test_dense_input_is_decimated_to_the_working_size_keeping_boundary_and_shape(dense):
    d = for_base_mesh(dense, 100)
    assert d.decimated and d.input is dense
    assert abs(d.surface.n_faces - working_triangles(100)) <= 0.01 * working_triangles(100)
    assert _same_topology(d.surface, dense)
    # the boundary is kept vertex for vertex
    boundary_in = {tuple(p) for p in np.asarray(dense.vertices)[dense.boundary_vertices]}
    assert boundary_in <= {tuple(p) for p in np.asarray(d.surface.vertices)}
    # and the working surface stays on the input
    _, dist, _ = TriangleProximity(dense.vertices, dense.faces).closest(d.surface.vertices)
    assert dist.max() < 2e-3 * dense.bbox_diagonal


def test_noisy_input_is_decimated_without_folds():
    noisy = samples.noisy_scan(n=120, noise=0.006)
    d = for_base_mesh(noisy, 100)
    assert d.decimated and _same_topology(d.surface, noisy)
    assert abs(d.surface.n_faces - working_triangles(100)) <= 0.01 * working_triangles(100)


def test_small_input_is_worked_on_as_it_is():
    small = samples.noisy_scan(n=50)
    d = for_base_mesh(small, 400)
    assert not d.decimated and d.surface is small


def test_projection_onto_the_input(dense):
    rng = np.random.default_rng(1)
    points = np.asarray(dense.vertices)[rng.choice(dense.n_vertices, 50, replace=False)]
    lifted = points + 0.5 * np.asarray(dense.vertex_normals)[:1]
    feet = onto_surface(lifted, dense)
    assert surface_errors(feet, dense)["surface_err_max"] < 1e-12
    assert surface_errors(lifted, dense)["surface_err_max"] > 0


def test_base_mesh_of_a_dense_input_has_the_asked_count_and_lies_on_the_input(dense):
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    r = generate_base_mesh(dense, faces=100)
    assert abs(r.mesh.n_faces - 100) <= 10
    assert any("decimated" in note for note in r.notes)
    _, dist, _ = TriangleProximity(dense.vertices, dense.faces).closest(r.mesh.vertices)
    assert dist.max() < 1e-9 * dense.bbox_diagonal
    assert r.quality.surface_err_max < 1e-9
