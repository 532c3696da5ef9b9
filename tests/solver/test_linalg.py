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


@pytest.fixture(scope="module")
def assembled():
    base = parse_surface("torus:n=10").base_mesh()
    topology = build_topology(base, "B")
    classes = topology.closing_classes
    unknowns = kirigami_unknowns(topology, classes)
    problem = LeastSquaresProblem(unknowns.size, [isometry_block(unknowns, topology.faces, classes, 10.0)], [])
    x = np.random.default_rng(1).normal(size=unknowns.size)
    jacobians, _, _ = problem.evaluate_blocks(x)
    assembly = FixedPatternAssembly(problem, jacobians)
    data = assembly.normal_matrix(jacobians)
    data[assembly.diagonal] += 1e-3 * data[assembly.diagonal].max()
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
