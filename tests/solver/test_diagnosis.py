"""A non-converged solve names a cause, a remedy and the faces at fault (solver.diagnosis)."""
from __future__ import annotations

import warnings

import numpy as np

from kirigami_fab import SolveOptions, parse_surface, solve


def test_a_stopped_solve_says_what_to_change_and_where():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = solve(parse_surface("enneper:n=8,u0=-1,u1=1,v0=-1,v1=1"), "CB", SolveOptions.from_settings(iterations=2, reprojection_rounds=1))
    assert not result.converged
    diagnosis = result.parameters["diagnosis"]
    assert diagnosis["cause"] in ("distortion", "local defects", "collisions", "off the surface", "flat boxes",
                                  "stalled", "not a principal net")
    assert diagnosis["summary"].startswith(diagnosis["cause"] + ": ") and "\n" not in diagnosis["summary"]
    assert "what to change -- " + diagnosis["summary"] in result.summary()
    faces = np.asarray(diagnosis["base_faces"])
    assert len(faces) and faces.min() >= 0 and faces.max() < result.base.n_faces


def test_a_converged_solve_has_no_diagnosis():
    result = solve(parse_surface("enneper:n=4"), "B")
    assert result.converged and "diagnosis" not in result.parameters


def test_cut_to_boundary_runs_along_a_mesh_line_to_the_boundary():
    from kirigami_fab.solver.diagnosis import cut_to_boundary

    base = parse_surface("torus:n=6").base_mesh()
    centre = 2 * 6 + 2                                  # an inner face of the 6 x 6 grid
    line = cut_to_boundary(base, centre)
    assert base.boundary_vertices[line[0]] and not base.boundary_vertices[line[-1]]
    assert line[-1] in base.faces[centre]
    edges = {tuple(sorted(e)) for e in np.asarray(base.edges).tolist()}
    assert all(tuple(sorted((int(a), int(b)))) in edges for a, b in zip(line[:-1], line[1:], strict=True))


def test_a_stall_asks_for_more_iterations_only_when_the_lm_ran_out_of_them():
    from dataclasses import replace

    from kirigami_fab.solver.diagnosis import diagnose
    from kirigami_fab.tolerances import Tolerances

    result = solve(parse_surface("torus:n=6"), "B", SolveOptions.from_settings(iterations=1, reprojection_rounds=1))
    out_of_iterations = diagnose(result, tolerances=Tolerances())
    assert out_of_iterations.cause == "stalled" and "--iterations 2" in out_of_iterations.remedy
    stopped = replace(result, parameters={**result.parameters, "lm_message": "cost no longer decreasing"})
    stopped_improving = diagnose(stopped, tolerances=Tolerances())
    assert stopped_improving.cause == "stalled" and "--iterations" not in stopped_improving.remedy
    assert "cost no longer decreasing" in stopped_improving.remedy and "--height" in stopped_improving.remedy
