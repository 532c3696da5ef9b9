"""Repair of local defects (solver.repair): a flipped face the LM leaves alone is unfolded again."""
from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from kirigami_fab import SolveOptions, parse_surface
from kirigami_fab import pipeline
from kirigami_fab.solver.lm import levenberg_marquardt
from kirigami_fab.solver.repair import find_defects, grow_base_faces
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
