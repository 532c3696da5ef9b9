"""Settling CB on the reference (pipeline.settle): base vertices left off it are pulled back where all else holds."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kirigami_fab import SolveOptions
from kirigami_fab.io.load import load_design_with_cuts
from kirigami_fab.mesh.convert import quad_mesh_from_grid
from kirigami_fab.solver.energies.proximity import proximity_block
from kirigami_fab.solver.unknowns import Unknowns
from kirigami_fab.testing import solve_with_kind_changes
from kirigami_fab.tolerances import DEFAULT_TOLERANCES


def _pseudosphere(size: float = 200.0):
    """The corpus' pseudosphere: meridians and parallels of r = sech t, z = t - tanh t, half a turn, t in 0.3..2."""
    u, v = np.meshgrid(np.linspace(0, np.pi, 13), np.linspace(0.3, 2.0, 11), indexing="xy")
    r = 1 / np.cosh(v)
    grid = np.stack([r * np.cos(u), r * np.sin(u), v - np.tanh(v)], -1)
    grid *= size / np.ptp(grid.reshape(-1, 3), axis=0).max()
    return quad_mesh_from_grid(grid, name="pseudosphere")


def test_proximity_weights_per_vertex_scale_their_rows():
    unknowns = Unknowns((("M", 3, 3),))
    feet = np.array([[0.0, 0, 1], [1, 0, 2], [0, 1, 3]])
    normals = np.array([[0.0, 0, 1], [0, 1, 0], [1, 0, 0]])
    weights = np.array([1e-2, 1e-1, 4.0])
    one = proximity_block(unknowns, np.arange(3), feet, normals, 2.0, 1e-2)
    each = proximity_block(unknowns, np.arange(3), feet, normals, 2.0, weights)
    root = np.sqrt(weights / 1e-2)
    np.testing.assert_allclose(each.A.toarray(), root[:, None] * one.A.toarray())
    np.testing.assert_allclose(each.b, root * one.b)
    # one weight for all is the same block as that weight given per vertex
    np.testing.assert_array_equal(proximity_block(unknowns, np.arange(3), feet, normals, 2.0, np.full(3, 1e-2)).A.toarray(),
                                  one.A.toarray())


@pytest.mark.slow
def test_cb_pseudosphere_settles_on_its_surface():
    # without settling: L-Err 8.7e-7 and Pl-Err 4.6e-5, but one vertex of the narrow boundary 7.1e-3 off
    unsettled = solve_with_kind_changes(_pseudosphere(), "CB", proximity_escalation=None)
    assert len(unsettled.failed) == 1 and unsettled.failed[0].startswith("Pr-Err"), unsettled.failed
    assert unsettled.metrics.surface_err_max > DEFAULT_TOLERANCES.surface_err_max
    settled = solve_with_kind_changes(_pseudosphere(), "CB")
    assert settled.metrics.surface_err_max <= 0.5 * DEFAULT_TOLERANCES.surface_err_max
    assert settled.metrics.l_err <= DEFAULT_TOLERANCES.l_err
    assert settled.converged, settled.failed


SPHERE_C = Path(__file__).resolve().parents[1] / "data" / "collisions" / "sphere_base_C.obj"


def _sphere_reference(size: float = 200.0):
    """The corpus' closed_sphere input: trimesh's icosphere(3), centred, 200 mm across."""
    import trimesh

    sphere = trimesh.creation.icosphere(3)
    vertices = np.asarray(sphere.vertices)
    vertices = (vertices - vertices.mean(axis=0)) * (size / np.ptp(vertices, axis=0).max())
    return vertices, np.asarray(sphere.faces)


def _solve_c_sphere(**spec_changes):
    loaded = load_design_with_cuts(SPHERE_C)
    options = SolveOptions(cuts=tuple(loaded.cuts) or None, reference=_sphere_reference())
    return solve_with_kind_changes(loaded.mesh, "C", options, **spec_changes)


@pytest.mark.slow
def test_c_sphere_collision_repair_settles_and_polishes():
    # main's C: no collision repair; the LM leaves two pairs of boxes colliding, all else in tolerance
    before = _solve_c_sphere(repair_collisions=False, proximity_escalation=None)
    assert before.metrics.colliding_pairs > 0
    assert all("intersecting" in f for f in before.failed), before.failed
    # the repair alone pulls them apart but lifts the base off the sphere (Pr-Err 1.5e-2): not kept
    unsettled = _solve_c_sphere(proximity_escalation=None)
    assert unsettled.metrics.colliding_pairs > 0 and "not kept" in unsettled.parameters["repair"]
    after = _solve_c_sphere()
    assert after.metrics.colliding_pairs == 0
    assert after.metrics.surface_err_max <= DEFAULT_TOLERANCES.surface_err_max
    assert after.converged, after.failed


SWEEP_C = Path(__file__).resolve().parents[1] / "data" / "collisions" / "sweep_base_C.obj"
SWEEP_INPUT = Path(__file__).resolve().parents[1] / "data" / "collisions" / "sweep_input.obj"


def _triangles(path: Path):
    lines = path.read_text().splitlines()
    vertices = np.array([[float(t) for t in s.split()[1:4]] for s in lines if s.startswith("v ")])
    return vertices, np.array([[int(t) - 1 for t in s.split()[1:4]] for s in lines if s.startswith("f ")])


def _error_classes(result) -> set:
    return {f.split()[0] for f in result.failed} & {"L-Err", "Pl-Err", "Pr-Err"}


@pytest.mark.slow
def test_c_repair_keeps_no_error_the_solve_had_not():
    # the swept tube of the corpus: the LM leaves collisions and Pr-Err 6.3e-3; the repair pulls the boxes apart
    # at L-Err 4e-4 and Pl-Err 2.8e-3, which is no better a result
    loaded = load_design_with_cuts(SWEEP_C)
    options = SolveOptions(cuts=tuple(loaded.cuts) or None, reference=_triangles(SWEEP_INPUT))
    unrepaired = solve_with_kind_changes(loaded.mesh, "C", options, repair_collisions=False)
    assert not unrepaired.converged and unrepaired.metrics.colliding_pairs > 0
    repaired = solve_with_kind_changes(loaded.mesh, "C", options)
    assert _error_classes(repaired) <= _error_classes(unrepaired), (repaired.failed, unrepaired.failed)
