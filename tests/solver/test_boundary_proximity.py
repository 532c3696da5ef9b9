"""Base vertices on the design's boundary stay on the design (solver.energies.proximity)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from kirigami_fab import solve
from kirigami_fab.mesh.convert import quad_mesh_from_grid


@pytest.fixture(scope="module")
def cone_quarter():
    """A quarter of a cone as a plain quad OBJ would give it: its reference is its own triangulation."""
    u, v = np.meshgrid(np.linspace(0, np.pi / 2, 9), np.linspace(0, 2, 9), indexing="xy")
    return quad_mesh_from_grid(100 * np.stack([(1 + v) * np.cos(u), (1 + v) * np.sin(u), v], -1))


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_boundary_vertices_do_not_slide_off_the_design(cone_quarter, kind):
    # with the tangent-plane term alone they slid off it: Pr-Err 8.0e-3 (B), 1.7e-2 (CB)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = solve(cone_quarter, kind)
    assert result.converged, result.failed
    assert result.metrics.surface_err_max < 1e-3


def test_boundary_rows_leave_the_slits_of_cuts_out():
    from kirigami_fab.mesh.surfaces import parse_surface
    from kirigami_fab.solver.energies.proximity import boundary_edges_of
    from kirigami_fab.mesh.quad_cuts import cut_base_mesh

    base = parse_surface("torus:n=4").base_mesh()
    cut, origin = cut_base_mesh(base, [[2, 7, 12]])
    outer = boundary_edges_of(base)
    kept = boundary_edges_of(cut, base, origin)
    assert len(outer) == 16
    assert len(kept) == len(outer)                   # the slit's 4 new boundary edges are not held
    assert len(boundary_edges_of(cut)) == len(outer) + 4
