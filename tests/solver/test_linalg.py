"""Sparse solvers: the METIS ordering is a real fill-reducing permutation of the pattern."""
import numpy as np
import pytest
import scipy.sparse as sp

from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.solver.assembly import FixedPatternAssembly
from kirigami_fab.solver.energies.isometry import isometry_block
from kirigami_fab.linalg import available_backends, make_solver, nested_dissection
from kirigami_fab.solver.lm import LeastSquaresProblem
from kirigami_fab.solver.unknowns import kirigami_unknowns
from kirigami_fab.kinds import build_topology


def _torus_isometry_problem(by_name: bool):
    """The isometry of B on a 10 x 10 torus, its unknowns given by count or by name, assembled at a random x."""
    base = parse_surface("torus:n=10").base_mesh()
    topology = build_topology(base, "B")
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    problem = LeastSquaresProblem(unknowns if by_name else unknowns.size,
                                  [isometry_block(unknowns, topology.faces, classes, 10.0)], [])
    x = np.random.default_rng(1).normal(size=unknowns.size)
    jacobians, _, _ = problem.evaluate_blocks(x)
    assembly = FixedPatternAssembly(problem, jacobians)
    data = assembly.normal_matrix(jacobians)
    data[assembly.diagonal] += 1e-3 * data[assembly.diagonal].max()
    return unknowns, problem, assembly, data


@pytest.fixture(scope="module")
def assembled():
    _, _, assembly, data = _torus_isometry_problem(by_name=False)
    return assembly, data


def _fill(lower: sp.csc_matrix, data: np.ndarray, order) -> int:
    """nnz of the dense Cholesky factor of the (permuted) matrix (small sizes only)."""
    A = lower.copy()
    A.data = data
    full = (A + A.T - sp.diags(A.diagonal())).toarray()
    if order is not None:
        full = full[np.ix_(order, order)]
    L = np.linalg.cholesky(full)
    return int(np.count_nonzero(np.abs(L) > 1e-14 * np.abs(L).max()))


def test_metis_order_is_a_permutation_that_reduces_fill(assembled):
    pytest.importorskip("pymetis")
    assembly, data = assembled
    order = nested_dissection(assembly.pattern)       # the pattern's own values are all 0
    n = assembly.pattern.shape[0]
    assert sorted(order.tolist()) == list(range(n))
    assert not np.array_equal(order, np.arange(n))
    assert _fill(assembly.pattern, data, order) < 0.7 * _fill(assembly.pattern, data, None)


@pytest.mark.parametrize("backend", ["cholmod", "superlu"])
def test_solvers_agree(assembled, backend):
    if backend not in available_backends():
        pytest.skip(f"{backend} not installed")
    assembly, data = assembled
    solver = make_solver(assembly.pattern, backend)
    solver.factor(data)
    A = assembly.pattern.copy()
    A.data = data
    full = (A + A.T - sp.diags(A.diagonal())).tocsr()
    b = np.random.default_rng(2).normal(size=full.shape[0])
    x = solver.solve(b)
    assert np.linalg.norm(full @ x - b) <= 1e-9 * np.linalg.norm(b)


def test_the_scipy_fallback_says_once_that_it_is_slower(assembled, monkeypatch):
    import warnings

    from kirigami_fab import linalg

    assembly, data = assembled
    monkeypatch.setattr(linalg, "available_backends", lambda: ["superlu"])
    monkeypatch.setattr(linalg, "_warned", set())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = make_solver(assembly.pattern)
        make_solver(assembly.pattern)
    slow = [w for w in caught if issubclass(w.category, linalg.SlowSolverWarning)]
    assert first.name == "superlu" and len(slow) == 1
    assert "slower" in str(slow[0].message) and "\n" not in str(slow[0].message)
    first.factor(data)
    b = np.ones(assembly.pattern.shape[0])
    A = assembly.pattern.copy()
    A.data = data
    full = A + A.T - sp.diags(A.diagonal())
    assert np.linalg.norm(full @ first.solve(b) - b) <= 1e-8 * np.linalg.norm(b)


def test_the_compiled_slot_lookup_finds_what_searchsorted_finds(assembled):
    from kirigami_fab.solver import assembly as assembly_module

    assembly, _ = assembled
    lower = assembly.pattern
    cols = np.repeat(np.arange(lower.shape[0]), np.diff(lower.indptr))
    rows = lower.indices.astype(np.int64)
    order = np.random.default_rng(3).permutation(len(rows))
    search = assembly_module._compiled_column_search() or assembly_module._column_search_py
    pos = search(lower.indptr.astype(np.int64), rows, rows[order], cols[order])
    assert np.array_equal(pos, order)                      # every entry at its own place
    absent = search(lower.indptr.astype(np.int64), rows, np.array([lower.shape[0] - 1]), np.array([0]))
    keys = cols * lower.shape[0] + rows
    assert (absent[0] == -1) == (lower.shape[0] - 1 not in rows[cols == 0])
    assert np.all(np.diff(keys) > 0)


def test_the_assembly_without_numba_has_the_same_slots(monkeypatch):
    from kirigami_fab.solver import assembly as assembly_module

    base = parse_surface("torus:n=6").base_mesh()
    topology = build_topology(base, "B")
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    problem = LeastSquaresProblem(unknowns.size, [isometry_block(unknowns, topology.faces, classes, 10.0)], [])
    jacobians, _, _ = problem.evaluate_blocks(np.random.default_rng(2).normal(size=unknowns.size))
    compiled = FixedPatternAssembly(problem, jacobians)
    monkeypatch.setattr(assembly_module, "_column_search", None)
    plain = FixedPatternAssembly(problem, jacobians)
    assert np.array_equal(compiled._slots, plain._slots) and np.array_equal(compiled.diagonal, plain.diagonal)
    assert np.array_equal(compiled.normal_matrix(jacobians), plain.normal_matrix(jacobians))


def _laplacian_like(n: int, rng) -> sp.csc_matrix:
    W = sp.random(n, n, density=0.2, random_state=rng)
    W = W + W.T
    return (sp.diags(np.asarray(W.sum(axis=1)).ravel() + 1.0) - W).tocsc()


def test_spd_factor_solves_real_and_complex_hermitian_systems():
    from kirigami_fab.linalg import spd_factor, spd_solve

    rng = np.random.default_rng(7)
    A = _laplacian_like(40, rng)
    b = rng.normal(size=40)
    assert np.linalg.norm(A @ spd_factor(A)(b) - b) <= 1e-10 * np.linalg.norm(b)
    np.testing.assert_array_equal(spd_solve(A, b), spd_factor(A)(b))
    H = (A + 1j * sp.triu(A, 1) - 1j * sp.tril(A, -1)).tocsc()         # Hermitian, SPD
    z = rng.normal(size=40) + 1j * rng.normal(size=40)
    assert np.abs(H @ spd_factor(H)(z) - z).max() <= 1e-10 * np.abs(z).max()


def test_spd_factor_without_cholmod_says_once_that_it_is_slower(monkeypatch):
    import warnings

    from kirigami_fab import linalg

    monkeypatch.setattr(linalg, "available_backends", lambda: ["superlu"])
    monkeypatch.setattr(linalg, "_warned", set())
    A = _laplacian_like(30, np.random.default_rng(3))
    b = np.ones(30)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        x = linalg.spd_factor(A)(b)
        linalg.spd_factor(A)
    slow = [w for w in caught if issubclass(w.category, linalg.SlowSolverWarning)]
    assert len(slow) == 1 and "slower" in str(slow[0].message)
    assert np.linalg.norm(A @ x - b) <= 1e-10 * np.linalg.norm(b)


def _with_a_factor_per_product(assembly, jacobians) -> np.ndarray:
    """The normal matrix as it was built with a dense factor (1 or 2) per product."""
    factors = np.ones(len(assembly._slots))
    factors[assembly._doubled] = 2.0
    products = np.concatenate([np.take(np.einsum("ni,nj->nij", v, v).reshape(len(v), k * k), a * k + b, axis=1).ravel()
                               for v, k, (a, b) in ((j.vals.reshape(-1, k), k, ab) for j, k, ab
                                                    in zip(jacobians, assembly.k, assembly._pairs, strict=True) if k)])
    return np.bincount(assembly._slots, weights=products * factors, minlength=len(assembly._keys)) \
        + assembly._linear_part()


def test_the_compiled_pair_slots_equal_the_numpy_ones_on_every_cb_block(monkeypatch):
    # CB has blocks of several widths, a lagged block, and rows naming one merged unknown twice
    from kirigami_fab import build_problem
    from kirigami_fab.solver import assembly as assembly_module

    problem = build_problem(parse_surface("torus:n=8"), "CB").least_squares
    jacobians, _, _ = problem.evaluate_blocks(np.random.default_rng(4).normal(size=problem.n))
    assert any(block.lagged for block in problem.nonlinear) and len(set(
        len(j.vals) // block.n_rows for j, block in zip(jacobians, problem.nonlinear, strict=True))) > 2
    compiled = FixedPatternAssembly(problem, jacobians)
    summed = compiled.normal_matrix(jacobians)                  # the compiled kernel's sums
    monkeypatch.setattr(assembly_module, "_column_search", None)
    plain = FixedPatternAssembly(problem, jacobians)
    for name in ("_slots", "_doubled", "diagonal"):
        assert np.array_equal(getattr(compiled, name), getattr(plain, name))
    assert np.array_equal(summed, plain.normal_matrix(jacobians))
    assert np.array_equal(summed, _with_a_factor_per_product(compiled, jacobians))


def test_a_row_naming_one_unknown_twice_gets_the_same_factor_2_compiled_and_plain(monkeypatch):
    from types import SimpleNamespace

    from kirigami_fab.solver import assembly as assembly_module

    cols = np.array([[0, 3, 3], [2, 1, 2], [4, 4, 4]])          # repeated unknowns, as merged classes give
    problem = SimpleNamespace(n=5, AtA=sp.csc_matrix((5, 5)), linear_normal_parts=(sp.csc_matrix((5, 5)),) * 2,
                              linear_version=0, linear_factor=1.0, nonlinear=[SimpleNamespace(name="toy", n_rows=3, lagged=False)])
    jacobians = [SimpleNamespace(rows=np.repeat(np.arange(3), 3), cols=cols.ravel(), vals=np.ones(9))]
    jacobians[0].vals = np.random.default_rng(6).normal(size=9)
    compiled = FixedPatternAssembly(problem, jacobians)
    summed = compiled.normal_matrix(jacobians)                  # the compiled kernel's sums
    monkeypatch.setattr(assembly_module, "_column_search", None)
    plain = FixedPatternAssembly(problem, jacobians)
    assert len(plain._doubled) == 1 + 1 + 3    # (3,3), (2,2), and (4,4) thrice
    assert np.array_equal(compiled._slots, plain._slots) and np.array_equal(compiled._doubled, plain._doubled)
    # the doubled positions give what a dense factor per product gave, bit for bit, in both paths
    assert np.array_equal(summed, _with_a_factor_per_product(compiled, jacobians))
    assert np.array_equal(summed, plain.normal_matrix(jacobians))


def test_the_metis_graph_of_a_lower_pattern_equals_that_of_the_full_matrix():
    A = _laplacian_like(60, np.random.default_rng(5))
    lower = sp.tril(A, format="csc")
    order = nested_dissection(lower)
    if order is None:
        pytest.skip("pymetis is not installed")
    assert np.array_equal(order, nested_dissection(A.tocsc())) and np.array_equal(np.sort(order), np.arange(60))


@pytest.fixture(scope="module")
def assembled_with_points():
    """A B problem whose unknowns are given by name: M (3 per point) and M-bar (2 per point)."""
    return _torus_isometry_problem(by_name=True)


def test_the_unknowns_name_the_point_of_every_coordinate():
    from kirigami_fab.solver.unknowns import Unknowns

    unknowns = Unknowns((("M", 2, 3), ("Mbar", 3, 2), ("eta2", 2, 1)))
    assert unknowns.points.tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 3, 3, 4, 4, 5, 6]
    assert unknowns.points[unknowns.columns("Mbar", [1])].tolist() == [[3, 3]]
    assert not unknowns.points.flags.writeable


def test_the_order_of_the_points_keeps_coordinates_together_and_reduces_fill(assembled_with_points):
    pytest.importorskip("pymetis")
    unknowns, problem, assembly, data = assembled_with_points
    assert problem.points is unknowns.points
    order = nested_dissection(assembly.pattern, unknowns.points)
    n = unknowns.size
    assert np.array_equal(np.sort(order), np.arange(n))
    # a point's coordinates are eliminated one after the other, in their own order
    points = unknowns.points[order]
    starts = np.flatnonzero(np.r_[True, points[1:] != points[:-1]])
    assert len(starts) == points.max() + 1
    assert np.all(np.diff(order)[points[1:] == points[:-1]] == 1)
    by_points = _fill(assembly.pattern, data, order)
    assert by_points < 0.7 * _fill(assembly.pattern, data, None)
    assert by_points < 1.15 * _fill(assembly.pattern, data, nested_dissection(assembly.pattern))


def test_the_solver_ordered_by_points_solves_the_system(assembled_with_points):
    if "cholmod" not in available_backends():
        pytest.skip("cholmod not installed")
    unknowns, _, assembly, data = assembled_with_points
    solver = make_solver(assembly.pattern, "cholmod", unknowns.points)
    solver.factor(data)
    A = assembly.pattern.copy()
    A.data = data
    full = (A + A.T - sp.diags(A.diagonal())).tocsr()
    b = np.random.default_rng(3).normal(size=full.shape[0])
    assert np.linalg.norm(full @ solver.solve(b) - b) <= 1e-9 * np.linalg.norm(b)


def test_the_linear_part_per_penalty_factor_equals_the_lower_triangle_of_AtA_eff_bit_for_bit():
    """Placed once per set of linear blocks and summed per factor, as the sparse sum of AtA_eff sums."""
    from kirigami_fab.pipeline import build_problem

    problem = build_problem(parse_surface("torus:n=8"), "B").least_squares
    assert problem._AtA_decay.nnz and problem._AtA_fixed.nnz    # both parts present (closure kept, fairness decays)
    jacobians, _, r_lin = problem.evaluate_blocks(np.random.default_rng(3).normal(size=problem.n))
    assembly = FixedPatternAssembly(problem, jacobians)
    for factor in (1.0, 0.3, 0.3**7, 1e-3):
        problem.linear_factor = factor
        lower = sp.tril(problem.AtA_eff, format="coo")
        expected = np.zeros(assembly.pattern.nnz)
        np.add.at(expected, assembly._lookup(lower.row, lower.col), lower.data)
        assert np.array_equal(assembly._linear_part(), expected)
        # the cached A_eff is the factor's
        A_eff = problem._A_fixed + problem._A_decay * factor
        assert problem.A_eff is problem.A_eff and (problem.A_eff != A_eff).nnz == 0
    problem.set_linear(problem.linear[:1])                       # another set of blocks: placed anew
    lower = sp.tril(problem.AtA_eff, format="coo")
    expected = np.zeros(assembly.pattern.nnz)
    np.add.at(expected, assembly._lookup(lower.row, lower.col), lower.data)
    assert np.array_equal(assembly._linear_part(), expected)
