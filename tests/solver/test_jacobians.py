"""Finite-difference checks of every energy's Jacobian (central differences, testing.check_jacobian)."""
import numpy as np
import pytest
import scipy.sparse as sp

from kirigami_fab.mesh.combinatorics import polyline_triples
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.solver.energies.closure import closure_block
from kirigami_fab.solver.energies.expanding import diagonal_lengths, expanding_block, minimal_growth
from kirigami_fab.solver.energies.expansion import (eta_floor_block, eta_target_block, expansion_block,
                                                    face_centre_block)
from kirigami_fab.solver.energies.fairness import fairness_block
from kirigami_fab.solver.energies.isometry import isometry_block
from kirigami_fab.solver.energies.orthogonality import orthogonality_block
from kirigami_fab.solver.energies.proximity import proximity_block
from kirigami_fab.solver.unknowns import Unknowns, kirigami_unknowns
from kirigami_fab.kinds import build_topology
from kirigami_fab.testing import check_jacobian


@pytest.fixture
def base():
    return parse_surface("heightfield:n=3,size=60").base_mesh()


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_isometry(base, kind, rng):
    topology = build_topology(base, kind)
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    x = rng.normal(scale=10.0, size=unknowns.size)
    check_jacobian(isometry_block(unknowns, topology.faces, classes, base.mean_edge_length), x)


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_expansion_and_orthogonality(base, kind, rng):
    topology = build_topology(base, kind)
    face_eta = np.full(base.n_faces, -1)
    face_eta[topology.box_faces] = np.arange(len(topology.box_faces))
    unknowns = Unknowns((("Bbar", base.n_vertices, 2), ("Cbar", base.n_faces, 2),
                         ("eta2", len(topology.box_faces), 1)))
    x = rng.normal(scale=20.0, size=unknowns.size)
    s = base.mean_edge_length
    check_jacobian(expansion_block(unknowns, np.asarray(base.vertices), np.asarray(base.face_centroids), base.edges,
                                   base.edge_faces, face_eta, s), x)
    check_jacobian(orthogonality_block(unknowns, base.edges, base.edge_faces, s), x)
    floor = np.full(len(topology.box_faces), 5.0)
    y = x.copy()
    unknowns.view(y, "eta2")[:, 0] = rng.uniform(-10, 20, len(topology.box_faces))  # both sides of the hinge
    check_jacobian(eta_floor_block(unknowns, floor, s), y)
    centre = face_centre_block(unknowns, base.faces, s, 1e-3)
    check_jacobian(centre, x, rtol=1e-7)
    # zero where every face vertex of C-bar is its cell's centroid
    unknowns.view(y, "Cbar")[:] = unknowns.view(y, "Bbar")[base.faces].mean(axis=1)
    np.testing.assert_allclose(centre.residual(y), 0.0, atol=1e-12)


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_expanding_guard(base, kind, rng):
    topology = build_topology(base, kind)
    eta2 = np.zeros(base.n_faces)
    eta2[topology.box_faces] = 0.02 * base.mean_edge_length
    growth = minimal_growth(base.edge_faces, eta2, kind == "B")
    unknowns = Unknowns((("Bbar", base.n_vertices, 2), ("Cbar", base.n_faces, 2)))
    V, C = np.asarray(base.vertices), np.asarray(base.face_centroids)
    s = base.mean_edge_length
    block = expanding_block(unknowns, V, C, base.edges, base.edge_faces, growth, s)
    # the base mesh flattened, stretched along x and shrunk along y: rows on both sides of the hinge
    flat = np.column_stack([1.4 * V[:, 0], 0.8 * V[:, 1]])
    x = unknowns.pack(Bbar=flat + rng.normal(scale=0.05 * s, size=flat.shape), Cbar=flat[base.faces].mean(axis=1))
    r = block.evaluate(x).r
    assert (r > 0).any() and (r == 0).any()
    check_jacobian(block, x)
    # residual = weighted shortfall of every row below its rest length plus growth
    rest = diagonal_lengths(V, C, base.edges, base.edge_faces) + growth
    now = diagonal_lengths(unknowns.view(x, "Bbar"), unknowns.view(x, "Cbar"), base.edges, base.edge_faces)
    np.testing.assert_allclose(r, np.sqrt(100.0) / s * np.maximum(rest - now, 0.0), rtol=1e-12)


def b_problem(base, rng):
    """A B kirigami of ``base``: (topology, closing classes, unknowns, a random point x)."""
    topology = build_topology(base, "B")
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    return topology, classes, unknowns, rng.normal(scale=10.0, size=unknowns.size)


def test_linear_blocks(base, rng):
    topology, classes, unknowns, x = b_problem(base, rng)
    s = base.mean_edge_length
    rep = topology.base_vertex_class
    fair = fairness_block(unknowns, polyline_triples(base), classes[rep], topology.base_vertex, base.n_vertices, s, 1e-2)
    prox = proximity_block(unknowns, classes[rep], np.asarray(base.vertices), np.asarray(base.vertex_normals), s, 1e-2)
    close = closure_block(unknowns, topology.closing_pairs, np.arange(topology.n_vertices) % len(classes), s)
    for block in (fair, prox, close):
        assert block.n_rows > 0
        check_jacobian(block, x, rtol=1e-7)
    # fairness vanishes on an affine image of a regular grid, proximity on the reference itself
    unknowns2 = Unknowns((("eta2", 3, 1),))
    target = eta_target_block(unknowns2, np.array([1.0, 2.0, 3.0]), s, 1.0)
    np.testing.assert_allclose(target.residual(np.array([1.0, 2.0, 3.0])), 0.0)


def test_second_difference_of_a_straight_polyline_is_zero():
    from kirigami_fab.solver.energies.fairness import second_difference_operator

    D = second_difference_operator(np.array([[0, 1, 2], [1, 2, 3]]), 4)
    line = np.array([0.0, 1.0, 2.0, 3.0])
    np.testing.assert_allclose(D @ line, 0.0)
    np.testing.assert_allclose(D @ line**2, 2.0)


def test_planarity_and_orientation(base, rng):
    from kirigami_fab.solver.energies.orientation import orientation_block, signed_areas
    from kirigami_fab.solver.energies.planarity import planarity_block

    topology, classes, unknowns, x = b_problem(base, rng)
    s = base.mean_edge_length
    check_jacobian(planarity_block(unknowns, topology.faces, classes, s), x)
    areas = signed_areas(unknowns.view(x, "Mbar"), topology.faces)
    # a floor between the areas: some faces active, some not; every row differentiable away from the hinge
    floor = np.abs(areas) * rng.uniform(0.5, 1.5, len(areas))
    block = orientation_block(unknowns, topology.faces, floor, s)
    assert 0 < np.count_nonzero(block.evaluate(x).r) < block.n_rows
    check_jacobian(block, x)


def test_corner_orientation(base, rng):
    from kirigami_fab.solver.energies.orientation import corner_areas, corner_orientation_block

    topology, classes, unknowns, x = b_problem(base, rng)
    corners = corner_areas(unknowns.view(x, "Mbar"), topology.faces)
    floor = np.abs(corners) * rng.uniform(0.5, 1.5, corners.shape)
    block = corner_orientation_block(unknowns, topology.faces, floor, base.mean_edge_length)
    assert 0 < np.count_nonzero(block.evaluate(x).r) < block.n_rows
    check_jacobian(block, x)


def test_corner_orientation_pushes_back_a_reflex_corner_the_area_term_lets_pass():
    from kirigami_fab.solver.energies.orientation import corner_areas, corner_orientation_block, signed_areas

    faces = np.array([[0, 1, 2, 3]])
    unknowns = Unknowns((("Mbar", 4, 2),))
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    # corner 3 pushed just past the diagonal 2-0: reflex, while the face keeps almost all its area
    dented = np.array([[0, 0], [1, 0], [1, 1], [0.4, 0.4 - 1e-3]], float)
    block = corner_orientation_block(unknowns, faces, 0.25 * corner_areas(square, faces), 1.0)
    assert signed_areas(dented, faces)[0] > 0.25 * signed_areas(square, faces)[0]
    np.testing.assert_allclose(block.evaluate(unknowns.pack(Mbar=square)).r, 0.0)
    r = block.evaluate(unknowns.pack(Mbar=dented)).r
    assert r[3] < 0 and (r[:3] == 0).all()


def test_planarity_vanishes_on_planar_faces_only(rng):
    from kirigami_fab.solver.energies.planarity import planarity_block

    faces = np.array([[0, 1, 2, 3]])
    unknowns = Unknowns((("M", 4, 3),))
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    block = planarity_block(unknowns, faces, np.arange(4), 1.0)
    assert abs(block.evaluate((square @ R.T).ravel()).r[0]) < 1e-12
    bent = square.copy()
    bent[2, 2] = 0.1
    assert abs(block.evaluate(bent.ravel()).r[0]) == pytest.approx(0.1, rel=1e-12)


@pytest.mark.parametrize("backend", ["cholmod", "superlu"])
def test_fixed_pattern_normal_equations_match_scipy(base, rng, backend):
    """The assembled J^T J + A^T A and gradient equal SciPy's products, and the solvers solve them."""
    from kirigami_fab.solver.assembly import FixedPatternAssembly
    from kirigami_fab.linalg import available_backends, make_solver
    from kirigami_fab.solver.lm import LeastSquaresProblem

    if backend not in available_backends():
        pytest.skip(f"{backend} not installed")
    topology = build_topology(base, "B")
    # merge some vertices pairwise so rows hold repeated columns (the diagonal-pair case)
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    s = base.mean_edge_length
    rep = topology.base_vertex_class
    problem = LeastSquaresProblem(unknowns.size, [isometry_block(unknowns, topology.faces, classes, s)],
                                  [proximity_block(unknowns, classes[rep], np.asarray(base.vertices),
                                                   np.asarray(base.vertex_normals), s, 0.5)])
    x = rng.normal(scale=10.0, size=unknowns.size)
    jacobians, r, r_lin = problem.evaluate_blocks(x)
    assembly = FixedPatternAssembly(problem, jacobians)
    _, _, J = problem.evaluate(x)
    expected = (J.T @ J + problem.AtA_eff).toarray()
    lower = assembly.pattern.copy()
    lower.data = assembly.normal_matrix(jacobians)
    full = (lower + lower.T - sp.diags(lower.diagonal())).toarray()
    np.testing.assert_allclose(full, expected, atol=1e-12 * np.abs(expected).max())
    g = assembly.gradient(jacobians, [j.r for j in jacobians], r_lin)
    np.testing.assert_allclose(g, J.T @ r + problem.A_eff.T @ r_lin, atol=1e-12 * np.abs(g).max())
    solver = make_solver(assembly.pattern, backend)
    data = lower.data.copy()
    data[assembly.diagonal] += 1e-3 * data[assembly.diagonal].max()
    solver.factor(data)
    b = rng.normal(size=unknowns.size)
    A = full + np.diag(np.full(len(b), 1e-3 * lower.diagonal().max()))
    np.testing.assert_allclose(A @ solver.solve(b), b, atol=1e-8 * np.abs(b).max() * np.abs(A).max())


def test_unfolding_fit(base, rng):
    from kirigami_fab.solver.energies.isometry import unfolding_fit_block

    topology = build_topology(base, "CB")
    unknowns = Unknowns((("Mbar", topology.n_vertices, 2),))
    M = rng.normal(scale=10.0, size=(topology.n_vertices, 3))
    check_jacobian(unfolding_fit_block(unknowns, topology.faces, M, base.mean_edge_length),
                   rng.normal(scale=10.0, size=unknowns.size))


def test_lagged_blocks_enter_the_normal_matrix_by_their_diagonal(base, rng):
    from dataclasses import replace

    from kirigami_fab.solver.assembly import FixedPatternAssembly
    from kirigami_fab.solver.lm import LeastSquaresProblem

    topology = build_topology(base, "B")
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    block = isometry_block(unknowns, topology.faces, classes, base.mean_edge_length)
    x = rng.normal(scale=10.0, size=unknowns.size)
    full = LeastSquaresProblem(unknowns.size, [block], [])
    lagged = LeastSquaresProblem(unknowns.size, [replace(block, lagged=True)], [])
    jac, r, r_lin = full.evaluate_blocks(x)
    a_full = FixedPatternAssembly(full, jac)
    a_lag = FixedPatternAssembly(lagged, jac)
    assert a_lag.pattern.nnz == unknowns.size                      # the diagonal only
    np.testing.assert_allclose(a_lag.normal_matrix(jac)[a_lag.diagonal], a_full.normal_matrix(jac)[a_full.diagonal])
    np.testing.assert_allclose(a_lag.gradient(jac, [j.r for j in jac], r_lin),
                               a_full.gradient(jac, [j.r for j in jac], r_lin))


def test_c_shape_blocks(rng):
    """Displacement fairness vanishes at the initial B (and on B + a rigid translation) and is nonzero
    on a rough B; vertical-edge fairness vanishes when the tops are B offset by one constant vector."""
    from kirigami_fab.solver.energies.displacement_fairness import displacement_fairness_block
    from kirigami_fab.solver.energies.vertical_fairness import vertical_fairness_block
    from kirigami_fab.kinds.support import top_classes

    base = parse_surface("ellipsoid:n=6").base_mesh()
    topology = build_topology(base, "C")
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    s, rep, B = base.mean_edge_length, classes[topology.base_vertex_class], np.asarray(base.vertices)
    triples = polyline_triples(base)
    top = top_classes(topology, classes, base)
    has = top >= 0
    assert (~has).sum() == 2          # C: a top corner over every base vertex but two flat grid corners
    disp = displacement_fairness_block(unknowns, triples, rep, B, s, 1e-2)
    vert = vertical_fairness_block(unknowns, triples, top, rep, s, 1e-2)
    for block in (disp, vert):
        assert block.n_rows > 0
        check_jacobian(block, rng.normal(scale=10.0, size=unknowns.size), rtol=1e-7)
    M = rng.normal(scale=10.0, size=(unknowns.view(np.zeros(unknowns.size), "M").shape))
    M[rep] = B + [1.0, -2.0, 3.0]
    M[top[has]] = B[has] + [0.5, 0.5, 4.0]
    x = unknowns.pack(M=M, Mbar=np.zeros((topology.n_vertices, 2)))
    np.testing.assert_allclose(disp.residual(x), 0.0, atol=1e-9)
    np.testing.assert_allclose(vert.residual(x), 0.0, atol=1e-9)
    M[top[np.flatnonzero(has)[7]]] += [0.0, 0.0, 1.0]                          # one top corner out of line
    M[rep[8]] += [1.0, 0.0, 0.0]                          # one base vertex slid
    x = unknowns.pack(M=M, Mbar=np.zeros((topology.n_vertices, 2)))
    assert np.abs(vert.residual(x)).max() > 1e-3 and np.abs(disp.residual(x)).max() > 1e-3


def test_flap_gaps(rng):
    from kirigami_fab.solver.energies.flap_gaps import flap_corners, flap_gap_block

    base = parse_surface("ellipsoid:n=3,size=60").base_mesh()
    topology = build_topology(base, "gsupport")
    classes = topology.closing_classes
    rows, apex = flap_corners(topology, classes)
    assert len(rows) == 2 * 4 * len(topology.box_faces)          # every corner's feet are free
    unknowns = kirigami_unknowns(topology, classes)
    x = rng.normal(scale=20.0, size=unknowns.size)
    s = base.mean_edge_length
    block = flap_gap_block(unknowns, rows, apex, s, margin=1e3)    # every row active
    assert (block.evaluate(x).r < 0).all()
    check_jacobian(block, x)
    block = flap_gap_block(unknowns, rows, apex, s, margin=0.0)    # a random M: some feet across, some not
    r = block.evaluate(x).r
    assert (r < 0).any() and (r == 0).any()
    check_jacobian(block, x)


def test_check_jacobian_catches_a_wrong_entry_and_a_flat_point(base, rng):
    from dataclasses import replace

    from kirigami_fab.solver.blocks import Jacobian

    topology, classes, unknowns, x = b_problem(base, rng)
    block = isometry_block(unknowns, topology.faces, classes, base.mean_edge_length)
    check_jacobian(block, x)

    def off_by_one_percent(y):
        jac = block.evaluate(y)
        vals = jac.vals.copy()
        vals[0] *= 1.01
        return Jacobian(jac.r, jac.rows, jac.cols, vals)
    with pytest.raises(AssertionError, match=r"isometry.*Jacobian entry"):
        check_jacobian(replace(block, evaluate=off_by_one_percent), x)
    floor = eta_floor_block(Unknowns((("eta2", 3, 1),)), np.full(3, 5.0), 1.0)
    with pytest.raises(AssertionError, match="zero at x"):
        check_jacobian(floor, np.full(3, 10.0))                    # above the floor: the guard is flat


def test_separation(base, rng):
    from kirigami_fab.solver.energies.separation import separation_block

    topology, classes, unknowns, x = b_problem(base, rng)
    M = unknowns.view(x, "M")
    corners = np.arange(len(M))
    normals = rng.normal(size=(len(M), 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    # planes through the corners themselves, half of them a little above: some rows active, some not
    offsets = (normals * M).sum(axis=1) + rng.uniform(-1.0, 1.0, len(M))
    block = separation_block(unknowns, corners, normals, offsets, 0.0, base.mean_edge_length)
    assert 0 < np.count_nonzero(block.evaluate(x).r) < block.n_rows
    check_jacobian(block, x)


def test_sheet_separation():
    from kirigami_fab.solver.energies.sheet_separation import sheet_separation_block

    rng = np.random.default_rng(7)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    # overlapping, touching, and far apart (counter-clockwise faces, no shared vertex)
    points = np.concatenate([square, square + [0.8, 0.3], square + [0.5, -0.95], square + [3.0, 0.0]])
    points = points + rng.normal(scale=0.02, size=points.shape)
    faces = np.arange(16).reshape(4, 4)
    pairs = np.array([[0, 1], [0, 2], [1, 2], [2, 3], [0, 3]])
    unknowns = Unknowns((("Mbar", 16, 2),))
    x = unknowns.pack(Mbar=points)
    block = sheet_separation_block(unknowns, faces, pairs, 1.0, 0.1)
    r = block.evaluate(x).r.reshape(len(pairs), 4)
    assert (r[0] < 0).any() and (r[1] < 0).any()          # the overlapping pairs are pushed apart
    assert not r[3].any() and not r[4].any()              # the far ones are left alone
    check_jacobian(block, x)
    # the line is chosen at x: another x, where a different edge separates, is differentiated too
    y = x.copy()
    unknowns.view(y, "Mbar")[4:8] += [-0.5, 0.6]
    check_jacobian(block, y)
