"""End-to-end properties of solve(): exactness, convergence on the built-in surfaces, kites,
invariance under rigid motions, and a verification that can fail."""
import inspect

import numpy as np
import pytest

from kirigami_fab import (DesignError, LMOptions, QuadMesh, SolveOptions, build_problem, parse_surface, read_quad_obj,
                          solve, write_obj)
from kirigami_fab.pipeline import optimise, polish, verified_result
from kirigami_fab import DEFAULT_TOLERANCES
from kirigami_fab.solver.verify import flipped_faces, overlapping_pairs, verify
from kirigami_fab.mesh.samples import flat_grid
from kirigami_fab.testing import assert_converged, flat_box_kirigami
from kirigami_fab.topology.model import TOP

from kirigami_fab.testing import random_rigid_motion


def assert_meets_issue_bounds(result):
    assert_converged(result)
    assert result.metrics.box_height_min > 0.01          # well above the verification's floor


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_flat_grid_is_solved_exactly(kind):
    result = solve(flat_grid(5, 4), kind)
    assert_meets_issue_bounds(result)
    assert result.metrics.l_err < 1e-12
    # M-bar lies in the plane and keeps M's faces congruent: every face pair of lengths agrees
    f = result.faces
    for a, b in [(0, 1), (1, 2), (0, 2), (1, 3)]:
        np.testing.assert_allclose(np.linalg.norm(result.M[f[:, a]] - result.M[f[:, b]], axis=1),
                                   np.linalg.norm(result.Mbar[f[:, a]] - result.Mbar[f[:, b]], axis=1), atol=1e-9)


@pytest.mark.parametrize("surface", ["heightfield", "enneper", "ellipsoid", "revolution", "torus"])
def test_b_converges_on_builtin_surfaces_16x16(surface):
    result = solve(parse_surface(f"{surface}:n=16"), "B")
    assert_meets_issue_bounds(result)
    assert result.topology.n_faces == 5 * 256


@pytest.mark.parametrize("surface", ["enneper", "ellipsoid", "revolution", "torus"])
def test_cb_converges_16x16_and_holes_are_kites(surface):
    result = solve(parse_surface(f"{surface}:n=16"), "CB")
    assert_meets_issue_bounds(result)
    t = result.topology
    assert t.n_faces == 3 * 256
    edge = np.linalg.norm(result.Mbar[t.edges[:, 1]] - result.Mbar[t.edges[:, 0]], axis=1).mean()
    for hole in t.holes:
        assert len(hole) == 4
        p = result.Mbar[hole]
        tops = np.flatnonzero(t.base_vertex[hole] < 0)
        assert len(tops) == 2
        for k in tops:  # eq. (1): the two hole edges at a box-top corner are equally long
            a = np.linalg.norm(p[k] - p[(k - 1) % 4])
            b = np.linalg.norm(p[k] - p[(k + 1) % 4])
            assert abs(a - b) <= 1e-3 * edge


def test_verification_is_invariant_under_rigid_motion(rng):
    result = solve(parse_surface("heightfield:n=6"), "B")
    R, t = random_rigid_motion(rng)
    angle = rng.uniform(0, 2 * np.pi)
    R2 = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    ref_v, ref_t = parse_surface("heightfield:n=6").reference_triangles()
    a, _, _ = verify(np.asarray(result.M), np.asarray(result.Mbar), result.topology, result.base.faces,
                     (ref_v, ref_t), DEFAULT_TOLERANCES)
    b, _, _ = verify(result.M @ R.T + t, result.Mbar @ R2.T + 7.0, result.topology, result.base.faces,
                     (ref_v @ R.T + t, ref_t), DEFAULT_TOLERANCES)
    for name, value in a.as_dict().items():          # closest points are exact (mesh.proximity): round-off only
        assert getattr(b, name) == pytest.approx(value, rel=1e-6, abs=1e-12), name


def test_solver_converges_on_a_moved_input(rng):
    """The input in another placement converges as well; the folded shape agrees closely."""
    base = parse_surface("heightfield:n=6").base_mesh()
    R, t = random_rigid_motion(rng)
    moved = QuadMesh(base.vertices @ R.T + t, base.faces)
    a = solve(base, "B")
    b = solve(moved, "B")
    assert_meets_issue_bounds(a)
    assert_meets_issue_bounds(b)
    for name in ("box_height_min", "box_height_max"):
        assert getattr(b.metrics, name) == pytest.approx(getattr(a.metrics, name), rel=0.02), name
    # the solver is equivariant only up to the path LM takes: found to agree to 0.3 % of the size
    np.testing.assert_allclose(a.M @ R.T + t, b.M, atol=5e-3 * base.bbox_diagonal)


def test_boxes_stand_on_the_normal_side():
    """Every box top of M lies above its base face along the design's own face normal."""
    result = solve(parse_surface("heightfield:n=6"), "B")
    t, base = result.topology, result.base
    tops = t.face_kind == TOP
    under = t.face_base[tops]
    rise = result.M[t.faces[tops]].mean(axis=1) - np.asarray(base.face_centroids)[under]
    height = np.einsum("ij,ij->i", rise, np.asarray(base.face_normals)[under]) / base.mean_edge_length
    assert len(height) == base.n_faces and height.min() > DEFAULT_TOLERANCES.min_box_height


def test_verification_catches_a_flipped_and_overlapping_unfolding():
    exact = flat_box_kirigami(2, 2, "B")
    Mbar = np.array(exact.Mbar)
    faces = exact.faces
    assert not flipped_faces(Mbar, faces, 1e-9).any()
    assert len(overlapping_pairs(Mbar, faces)) == 0
    top = np.flatnonzero(exact.topology.face_kind == TOP)[0]
    corner = faces[top, 0]
    Mbar[corner] = Mbar[faces[top, 2]] + (Mbar[faces[top, 2]] - Mbar[corner])  # fold the corner over
    assert flipped_faces(Mbar, faces, 1e-9).any()
    assert len(overlapping_pairs(Mbar, faces)) > 0


def test_non_convergence_is_reported():
    result = solve(parse_surface("enneper:n=8"), "B", SolveOptions(lm=LMOptions(iterations=1)))
    assert not result.converged
    assert result.failed and all(isinstance(reason, str) for reason in result.failed)
    assert "NOT converged" in result.summary()


@pytest.mark.parametrize("kwargs, fragment", [
    ({"sf": 1.5}, "sf of face 0 is 1.5"),
    ({"sf": np.ones(3)}, "one value per base face"),
    ({"w_fair": -1.0}, "w_fair must be a non-negative number"),
    ({"height": 0.0}, "height must be a positive fraction"),
    ({"iterations": -2}, "iterations must be a non-negative whole number"),
])
def test_bad_parameters(kwargs, fragment):
    with pytest.raises(DesignError, match=fragment):
        solve(flat_grid(2, 2), "B", SolveOptions.from_settings(**kwargs))


@pytest.mark.parametrize("kind", ["B", "CB"])
@pytest.mark.parametrize("sf", [0.0, 0.5, 1.0])
def test_initialisation_is_exact_on_a_flat_grid(kind, sf):
    """The regular unfolding of Fig. 13 fitted to a uniformly expanded B-bar: M and M-bar congruent
    face by face, boundary flaps included, also for pyramids (s_f = 0, collapsed tops)."""
    exact = flat_box_kirigami(4, 3, kind, sf=sf)
    f = exact.faces
    for a, b in [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)]:
        np.testing.assert_allclose(np.linalg.norm(exact.M[f[:, a]] - exact.M[f[:, b]], axis=1),
                                   np.linalg.norm(exact.Mbar[f[:, a]] - exact.Mbar[f[:, b]], axis=1), atol=1e-9)
    assert not flipped_faces(np.asarray(exact.Mbar), f, 1e-9).any()


def test_cb_on_the_heightfield_through_a_principal_base_mesh():
    """The plain height-field grid is not a conjugate net, so its CB (half the faces planar on the
    surface) does not converge; remeshed along principal directions it does."""
    from kirigami_fab.basemesh.remesh import generate_base_mesh
    from kirigami_fab.mesh.trisurface import TriSurface

    surface = parse_surface("heightfield:n=16")
    vertices, triangles = surface.reference_triangles(refine=4, margin=0.0)
    base = generate_base_mesh(TriSurface(vertices, triangles), field="principal", faces=256,
                              boundary="rectangle").mesh
    result = solve(base, "CB", SolveOptions(reference=(vertices, triangles)))
    assert_meets_issue_bounds(result)


def test_solve_takes_at_most_five_parameters():
    assert list(inspect.signature(solve).parameters) == ["design", "kind", "options", "progress"]


def test_paths_are_read_by_io_not_by_the_solver(tmp_path):
    path = tmp_path / "grid.obj"
    write_obj(path, flat_grid(2, 2).vertices, flat_grid(2, 2).faces)
    with pytest.raises(DesignError, match="read a file with kirigami_fab.io.obj.read_quad_obj"):
        solve(str(path), "B")
    assert solve(read_quad_obj(path), "B").converged


def test_the_stages_of_build_problem_give_the_result_of_solve():
    """build_problem -> optimise -> polish -> verified_result is solve(), bit for bit (C has a polish)."""
    design = parse_surface("torus:n=4")
    options = SolveOptions(lm=LMOptions(iterations=5))
    problem = build_problem(design, "C", options)
    staged = verified_result(problem, polish(problem, optimise(problem)), seconds=0.0)
    whole = solve(design, "C", options)
    assert np.array_equal(staged.M, whole.M) and np.array_equal(staged.Mbar, whole.Mbar)
    assert staged.iterations == whole.iterations and staged.failed == whole.failed


def test_options_are_frozen_and_checked_when_made():
    import dataclasses

    options = SolveOptions(w_fair=1e-3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.w_fair = 1.0
    with pytest.raises(DesignError, match="backend must be one of auto, cholmod, superlu"):
        LMOptions(backend="umfpack")
    with pytest.raises(TypeError, match="unknown solve setting 'w_fiar'"):
        SolveOptions.from_settings(w_fiar=1e-3)
    flat = SolveOptions.from_settings(w_fair=1e-3, iterations=7)
    assert (flat.w_fair, flat.lm.iterations) == (1e-3, 7)


def test_assert_converged_names_what_disagrees_with_the_tolerances():
    import dataclasses

    exact = flat_box_kirigami(2, 2)
    assert_converged(exact)
    off = dataclasses.replace(exact, metrics=dataclasses.replace(exact.metrics, l_err=2e-5, colliding_pairs=3))
    with pytest.raises(AssertionError, match=r"L-Err 2.00e-05 > 1e-05; 3 colliding pairs"):
        assert_converged(off)
    failed = dataclasses.replace(exact, converged=False, failed=("Pl-Err 2e-3 > 1e-3",))
    with pytest.raises(AssertionError, match="not converged: Pl-Err"):
        assert_converged(failed)


# ---- convergence classes of the corpus (benchmarks/corpus.py, issue 12) -------------------------------
def _graded(lo, hi, n, strength, kind):
    t = np.linspace(0.0, 1.0, n + 1)
    t = (np.exp(strength * t) - 1) / (np.exp(strength) - 1) if kind == "geometric" \
        else 0.5 * (np.tanh(strength * (2 * t - 1)) / np.tanh(strength) + 1)
    return lo + (hi - lo) * t


def _grid_mesh(points: np.ndarray) -> QuadMesh:
    nv, nu = points.shape[0] - 1, points.shape[1] - 1
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    k = (j * (nu + 1) + i).ravel()
    return QuadMesh(points.reshape(-1, 3), np.column_stack([k, k + 1, k + nu + 2, k + nu + 1]))


def _graded_torus_patch() -> QuadMesh:
    """The corpus's torus_graded: a (2, 1) torus patch, spacing growing geometrically along u, finer at both ends along v."""
    u, v = np.meshgrid(_graded(0, np.pi / 2, 10, 1.2, "geometric"), _graded(-np.pi / 2, np.pi / 2, 12, 1.5, "both"),
                       indexing="xy")
    return _grid_mesh(100.0 * np.stack([(2 + np.cos(v)) * np.cos(u), (2 + np.cos(v)) * np.sin(u), np.sin(v)], -1))


def _confocal_ellipsoid_patch(u_values, v_values) -> QuadMesh:
    """The (4, 2, 1) ellipsoid's curvature-line grid at confocal coordinates u (in (1, 2)) and v (in (2, 4)), 100x."""
    a, b, c = 4.0, 2.0, 1.0
    u, v = np.meshgrid(u_values, v_values, indexing="xy")
    x = np.sqrt(a * (a - u) * (a - v) / ((a - b) * (a - c)))
    y = np.sqrt(b * (b - u) * (b - v) / ((b - a) * (b - c)))
    z = np.sqrt(c * (c - u) * (c - v) / ((c - a) * (c - b)))
    return _grid_mesh(100.0 * np.stack([x, y, z], -1))


def _graded_ellipsoid_patch() -> QuadMesh:
    """The corpus's ellipsoid_graded: a curvature-line patch of the (4, 2, 1) ellipsoid on graded confocal coordinates."""
    return _confocal_ellipsoid_patch(_graded(1.1, 1.9, 12, 1.2, "geometric"), _graded(2.2, 3.8, 12, 1.5, "both"))


def test_c_stays_on_a_graded_torus_patch_and_converges():
    # before: without the boundary hold the boundary slid off (Pr-Err 1.6e-2) and L-Err stalled at
    # 1.6e-5 after 330 iterations; with the hold and fixed proximity terms the polish stalled at 6.5e-5
    result = solve(_graded_torus_patch(), "C")
    assert result.converged, result.failed
    assert result.metrics.surface_err_max < 0.5 * DEFAULT_TOLERANCES.surface_err_max


def test_cb_on_a_graded_ellipsoid_patch_converges():
    # before: the solve measured planarity relative to the base mesh's mean edge, so it stopped at
    # Pl-Err 1.14e-3 by the verification's measure (relative to M's mean edge)
    result = solve(_graded_ellipsoid_patch(), "CB")
    assert result.converged, result.failed


def test_the_tolerance_check_of_the_solve_measures_as_the_verification_does():
    problem = build_problem(parse_surface("ellipsoid:n=6"), "CB")
    state = polish(problem, optimise(problem))
    result = verified_result(problem, state, 0.0)
    l_err, planarity = problem.errors(state.x)
    assert l_err == pytest.approx(result.metrics.l_err, rel=1e-12)
    assert planarity == pytest.approx(result.metrics.planarity_max, rel=1e-12)


def _bulge_patch() -> QuadMesh:
    """The corpus's rev_bulge: meridians and parallels of a surface of revolution with a strong bulge, 12 x 12."""
    u, v = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 13), np.linspace(-1, 1, 13), indexing="xy")
    r = 1 + 0.6 * np.cos(np.pi * v)
    return _grid_mesh(100.0 * np.stack([r * np.cos(u), r * np.sin(u), 1.2 * v], -1))


def test_cb_keeps_every_face_of_the_unfolding_convex_on_a_strong_bulge():
    # before: in the large cells with low boxes a box-top edge collapsed and two corners of the top
    # and of a side face turned reflex while the faces kept their area: 4 flipped faces
    result = solve(_bulge_patch(), "CB")
    assert result.metrics.flipped_faces == 0 and result.metrics.overlapping_pairs == 0
    assert result.converged, result.failed


def test_b_solves_again_with_higher_boxes_where_the_default_height_stalls(monkey_saddle):
    """Boxes of the default height are too low at the middle of one edge of the monkey saddle: the LM
    stalls on Pl-Err. Without the retry the solve fails; with it the boxes are 1.5x as high and it converges."""
    from dataclasses import replace as replace_spec

    from kirigami_fab.kinds import get_kind, registry

    design = monkey_saddle
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(registry._KINDS, "B", replace_spec(get_kind("B"), retry_height=None))
        once = solve(design, "B")
    assert not once.converged and "height_retry" not in once.parameters
    assert any(f.startswith("Pl-Err") for f in once.failed) and once.metrics.colliding_pairs == 0
    result = solve(design, "B")
    assert_converged(result)
    assert result.parameters["height"] == pytest.approx(1.5 * once.parameters["height"])
    assert "--height 0.45" in result.parameters["height_retry"] and result.parameters["height_retry"] in result.summary()
    # a height the user gives is kept: no retry
    given = solve(design, "B", SolveOptions(height=0.3))
    assert not given.converged and "height_retry" not in given.parameters


def test_b_is_not_solved_again_where_every_box_stands_as_high_as_wished():
    """A failure with no box below the wished height is not one of low boxes (here the LM cut short)."""
    result = solve(parse_surface("ellipsoid:n=8"), "B", SolveOptions.from_settings(iterations=1))
    assert not result.converged and result.metrics.box_height_min > result.parameters["height"]
    assert "height_retry" not in result.parameters and result.parameters["height"] == 0.3


def _vase_patch() -> QuadMesh:
    """The corpus's rev_vase: meridians and parallels of a vase (a neck and a belly) over a quarter turn, 8 x 14."""
    u, v = np.meshgrid(np.linspace(0, np.pi / 2, 9), np.linspace(-0.5, 0.5, 15), indexing="xy")
    r = 1 + 0.4 * np.sin(2 * np.pi * v)
    return _grid_mesh(100.0 * np.stack([r * np.cos(u), r * np.sin(u), 2 * v], -1))


def test_cb_converges_on_a_vase_whose_unfolding_spreads_wider_than_boxes_absorb(tmp_path):
    # before: the flattening skipped its Tutte start because no cell was squeezed, kept the LSCM start's
    # 1.74x range (1.66x from the Tutte start) and CB, given the vase as an OBJ file with 9 digits,
    # stopped at Pl-Err 7.7e-3, Pr-Err 5.4e-3 (with the exact coordinates it converged by a hair)
    from kirigami_fab.io.obj import read_quad_obj

    vase = _vase_patch()
    path = tmp_path / "vase.obj"
    path.write_text("".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in vase.vertices)
                    + "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in vase.faces))
    result = solve(read_quad_obj(path), "CB")
    assert result.converged, result.failed


def _wide_ellipsoid_patch() -> QuadMesh:
    """The corpus's ellipsoid_wide: a curvature-line patch of the (4, 2, 1) ellipsoid nearly to its umbilics, 12 x 12."""
    return _confocal_ellipsoid_patch(np.linspace(1.03, 1.95, 13), np.linspace(2.05, 3.95, 13))


def test_cb_holds_its_flat_faces_planar_on_a_wide_patch():
    # before: at planarity weight 1e-2 the flat faces converged to planarity so slowly that CB stopped
    # after 350 iterations at Pl-Err 1.6e-3, with Pr-Err 6e-3 after the rerun without the boundary hold
    result = solve(_wide_ellipsoid_patch(), "CB")
    assert result.converged, result.failed


def test_cb_keeps_the_planarity_weight_where_the_first_round_meets_the_tolerance():
    # the heavier planarity term only from the second round on, and only where the first one left the
    # faces outside the tolerance: at weight 1 throughout, CB on the 50 x 50 ellipsoid took 75
    # iterations instead of 4 (docs/decisions.md, CB settings)
    problem = build_problem(parse_surface("ellipsoid:n=8"), "CB")
    weights = [b.evaluate(problem.x0).r for b in problem.least_squares.nonlinear if b.name == "planarity"]
    state = optimise(problem)
    after = [b.evaluate(problem.x0).r for b in problem.least_squares.nonlinear if b.name == "planarity"]
    assert problem.errors(state.x)[1] <= DEFAULT_TOLERANCES.planarity_max
    np.testing.assert_array_equal(weights[0], after[0])
    wide = build_problem(_wide_ellipsoid_patch(), "CB")
    first = wide.least_squares.nonlinear[[b.name for b in wide.least_squares.nonlinear].index("planarity")]
    optimise(wide)
    escalated = wide.least_squares.nonlinear[[b.name for b in wide.least_squares.nonlinear].index("planarity")]
    np.testing.assert_allclose(escalated.evaluate(wide.x0).r, 10.0 * first.evaluate(wide.x0).r)
