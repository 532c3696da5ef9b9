"""The net optimisation's corner floor (basemesh.optimize_net): active where corners crush, its Jacobian by finite differences."""
from __future__ import annotations

import numpy as np

from kirigami_fab.basemesh.optimize_net import NetWeights, _Problem
from kirigami_fab.basemesh.quality import Reference
from kirigami_fab.mesh.samples import flat_grid
from kirigami_fab.mesh.trisurface import TriSurface


def _problem(target: str) -> tuple[_Problem, np.ndarray]:
    grid = flat_grid(3, 3)
    V = np.asarray(grid.vertices)
    reference = Reference(TriSurface(V, grid.triangles()))
    problem = _Problem(grid, reference, target, NetWeights(corner_floor=1.0))
    # a bent, uneven grid with the inner vertices pushed towards a corner: corners crushed below the floor
    X = V + np.random.default_rng(7).normal(scale=2.0, size=V.shape)
    inner = ~np.asarray(grid.boundary_vertices)
    X[inner] = X[inner] + 0.8 * (X[0] - X[inner])
    return problem, X


def _finite_differences(problem: _Problem, X: np.ndarray, step: float = 1e-6) -> np.ndarray:
    columns = []
    for k in range(X.size):
        plus, minus = X.ravel().copy(), X.ravel().copy()
        plus[k] += step
        minus[k] -= step
        r_plus = problem.evaluate(plus.reshape(X.shape), 0.1, jacobian=False)[0]
        r_minus = problem.evaluate(minus.reshape(X.shape), 0.1, jacobian=False)[0]
        columns.append((r_plus - r_minus) / (2 * step))
    return np.column_stack(columns)


def test_corner_floor_is_active_and_matches_finite_differences():
    # (the closeness rows hold the closest point fixed, a Gauss-Newton model: not compared)
    problem, X = _problem("principal")
    r, J, names = problem.evaluate(X, 0.1)
    start, stop = next((s, t) for name, s, t in names if name == "corner_floor")
    assert (r[start:stop] > 0).sum() >= 4          # the floor acts on the crushed corners
    numeric = _finite_differences(problem, X)[start:stop]
    np.testing.assert_allclose(J.toarray()[start:stop], numeric, atol=1e-6 * np.abs(numeric).max())


def test_orthogonal_nets_have_no_corner_floor():
    problem, X = _problem("orthogonal")
    assert "corner_floor" not in [name for name, _, _ in problem.evaluate(X, 0.1)[2]]
