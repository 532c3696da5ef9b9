"""Repair of local defects (solver.repair): a flipped face the LM leaves alone is unfolded again, colliding boxes pulled apart."""
from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from kirigami_fab import SolveOptions, parse_surface
from kirigami_fab import pipeline
from kirigami_fab.solver.lm import levenberg_marquardt
from kirigami_fab.io.load import load_design_with_cuts
from kirigami_fab.kinds import get_kind, registry
from kirigami_fab.solver.collision import find_collisions
from kirigami_fab.solver.repair import find_defects, grow_base_faces, separating_planes
from kirigami_fab.testing import assert_converged
from kirigami_fab.topology.model import FLAT


def _reflect(a, b, q):
    """q mirrored across the line through a and b (in the plane of a, b, q)."""
    d = (b - a) / np.linalg.norm(b - a)
    foot = a + ((q - a) @ d) * d
    return 2 * foot - q


@pytest.fixture(scope="module")
def folded_corner():
    """A converged CB solve whose flat corner face is folded over its diagonal in M and M-bar alike.

    The defect of the 50 x 50 and 100 x 100 ellipsoid patches (CB, a flat face at a corner of valence 2),
    made by hand on a small net: M and M-bar still agree edge for edge. Built without the corner
    orientation term, which unfolds this fold by itself: the repair must mend what the LM leaves.
    """
    with warnings.catch_warnings(), pytest.MonkeyPatch.context() as patch:
        warnings.simplefilter("ignore")
        patch.setattr(pipeline, "CORNER_SHARE", 0.0)
        problem = pipeline.build_problem(parse_surface("ellipsoid:n=8"), "CB", SolveOptions())
        state = pipeline.polish(problem, pipeline.optimise(problem))
    topology, base = problem.topology, problem.base
    for corner in np.flatnonzero(np.asarray(base.valence) == 2):
        face = int(np.flatnonzero((base.faces == corner).any(axis=1))[0])
        flat = np.flatnonzero((topology.face_base == face) & (topology.face_kind == FLAT))
        if len(flat):
            break
    quad = topology.faces[flat[0]]
    k = int(np.flatnonzero(topology.base_vertex[quad] == corner)[0])
    v, n1, n2 = quad[k], quad[(k + 1) % 4], quad[(k + 3) % 4]
    x = state.x.copy()
    M, Mbar, c = problem.unknowns.view(x, "M"), problem.unknowns.view(x, "Mbar"), problem.classes
    M[c[v]] = _reflect(M[c[n1]], M[c[n2]], M[c[v]])
    Mbar[v] = _reflect(Mbar[n1], Mbar[n2], Mbar[v])
    return problem, replace(state, x=x), int(flat[0])


def test_the_lm_alone_leaves_the_folded_face(folded_corner):
    problem, state, face = folded_corner
    assert face in find_defects(problem, state.x).flipped
    options = problem.options.lm
    lm = levenberg_marquardt(problem.least_squares, state.x, max_iterations=30, backend=options.backend,
                             penalty_decay=options.penalty_decay, penalty_floor=options.penalty_floor)
    assert problem.satisfied(lm.x) and face in find_defects(problem, lm.x).flipped


def test_the_repair_unfolds_it_and_the_result_verifies(folded_corner):
    problem, state, face = folded_corner
    repaired = pipeline.repair(problem, state)
    assert repaired.repair is not None and "-> 0" in repaired.repair
    result = pipeline.verified_result(problem, repaired, 0.0)
    assert result.converged, result.summary()
    assert result.parameters["repair"] == repaired.repair and repaired.repair in result.summary()
    # the start was not: the folded face is a flip of the unfolding
    before = pipeline.verified_result(problem, state, 0.0)
    assert not before.converged and any("flipped" in f for f in before.failed)


def test_switched_off_nothing_is_repaired(folded_corner):
    problem, state, _ = folded_corner
    off = replace(problem, options=replace(problem.options, repair_defects=False))
    assert pipeline.repair(off, state) is state


def test_the_region_grows_by_rings_of_faces_sharing_a_vertex():
    base = parse_surface("ellipsoid:n=6").base_mesh()
    centre = 2 * 6 + 2
    one, two = grow_base_faces(base, np.array([centre]), 1), grow_base_faces(base, np.array([centre]), 2)
    assert one.sum() == 9 and two.sum() == 25 and (two >= one).all() and one[centre]


# ---- colliding boxes (B) --------------------------------------------------------------------------
DATA = Path(__file__).resolve().parents[1] / "data" / "collisions"


def _solve_without(name, **spec_changes):
    """B on a base mesh of the corpus (cut along its own lines), the kind's spec changed as given."""
    loaded = load_design_with_cuts(DATA / name)
    with warnings.catch_warnings(), pytest.MonkeyPatch.context() as patch:
        warnings.simplefilter("ignore")
        if spec_changes:
            patch.setitem(registry._KINDS, "B", replace(get_kind("B"), **spec_changes))
        return pipeline.solve(loaded.mesh, "B", SolveOptions(cuts=tuple(loaded.cuts)))


@pytest.mark.parametrize("name", ["sweep_base.obj", "capsule_base.obj"])
def test_colliding_boxes_are_pulled_apart_and_the_result_verifies(name):
    """A concave fold of a swept tube (two neighbouring boxes) and the narrow neck of a closed capsule's
    base mesh (two boxes across it): the LM meets every tolerance and leaves one pair of boxes colliding."""
    before = _solve_without(name, repair_collisions=False)
    assert not before.converged and before.metrics.colliding_pairs > 0
    assert all("intersecting" in f for f in before.failed), before.failed
    after = _solve_without(name)
    assert after.converged, after.summary()
    assert after.metrics.colliding_pairs == 0 and "colliding boxes" in after.parameters["repair"]
    assert_converged(after)


def test_separating_planes_split_two_boxes_that_collide():
    loaded = load_design_with_cuts(DATA / "sweep_base.obj")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem = pipeline.build_problem(loaded.mesh, "B", SolveOptions(cuts=tuple(loaded.cuts)))
        x = pipeline.optimise(problem).x
    topology = problem.topology
    pairs = find_collisions(problem.positions(x)[0], topology).box_pairs
    assert len(pairs) == 1
    corners, normals, offsets = separating_planes(problem, x, pairs)
    side = (normals * problem.unknowns.view(x, "M")[corners]).sum(axis=1) - offsets
    # the boxes cross their plane, and most of each box's corners are on its own side
    assert (side < 0).any() and np.mean(side > 0) > 0.5
    a, b = pairs[0]
    box_a, box_b = (np.unique(problem.classes[topology.faces[topology.face_base == f]]) for f in (a, b))
    shared = np.intersect1d(box_a, box_b)
    assert len(shared) == 2                      # neighbours: the plane runs through their common edge
    assert not np.isin(shared, corners).any() and len(corners) == len(box_a) + len(box_b) - 4
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
