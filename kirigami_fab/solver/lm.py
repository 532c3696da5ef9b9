"""Sparse Levenberg-Marquardt (Madsen, Nielsen, Tingleff 2004, section 3.2).

Normal equations (J^T J + mu I) h = -J^T r on a pattern fixed once per problem (see assembly.py);
the constant part A^T A of the linear blocks is computed once per penalty factor.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import scipy.sparse as sp

from .blocks import LinearBlock, NonlinearBlock
from .assembly import FixedPatternAssembly
from .unknowns import Unknowns
from ..linalg import make_solver

#: LMResult.message of a run that used every iteration it was given
OUT_OF_ITERATIONS = "maximum number of iterations reached"


@dataclass
class LMResult:
    x: np.ndarray
    cost: float
    iterations: int
    converged: bool
    message: str
    history: list = field(default_factory=list)
    residual_by_block: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)
    backend: str = ""


class LeastSquaresProblem:
    """Sum of squares of nonlinear and linear residual blocks over one unknown vector."""

    def __init__(self, unknowns: Unknowns | int, nonlinear: Sequence[NonlinearBlock], linear: Sequence[LinearBlock],
                 lag_regularisers: bool = False):
        """Set up the sum; ``lag_regularisers`` approximates the decaying blocks in the normal matrix.

        Given the :class:`Unknowns` (not only their number), the fill-reducing ordering works on
        their points instead of single coordinates (:func:`..linalg.nested_dissection`).

        With ``lag_regularisers`` the decaying linear blocks (fairness) enter residual and gradient
        exactly but the normal matrix only by their diagonal. Their couplings (a B-bar vertex is the
        mean of all its copies) triple the Cholesky factor's fill for a term whose weight goes to 0
        (docs/decisions.md, lagged regularisers). The approximate Hessian costs CB on Enneper's
        surface its convergence, so CB keeps the exact one.
        """
        self.points = unknowns.points if isinstance(unknowns, Unknowns) else None
        self.n = unknowns.size if isinstance(unknowns, Unknowns) else int(unknowns)
        self.lag_regularisers = lag_regularisers
        self.nonlinear = list(nonlinear)
        self.n_nonlinear_rows = sum(b.n_rows for b in self.nonlinear)
        self.linear_factor = 1.0   # scales the decaying linear blocks (penalty continuation)
        self.linear_version = 0    # counts set_linear calls (the assembly caches A^T A per version)
        self._factor_cache = None  # (Jacobian columns, A^T A structure, backend, assembly, solver)
        self.set_linear(linear)

    def replace_linear(self, block: LinearBlock) -> None:
        """Swap the linear block of the same name (e.g. re-projected foot points)."""
        self.set_linear([block if b.name == block.name else b for b in self.linear])

    def set_linear(self, linear: Sequence[LinearBlock]) -> None:
        self.linear_version += 1
        self.linear = [b for b in linear if b.n_rows]
        if self.linear:
            self.A = sp.vstack([b.A for b in self.linear]).tocsr()
            self.b = np.concatenate([b.b for b in self.linear])
            self._decays = np.concatenate([np.full(b.n_rows, b.decays) for b in self.linear])
        else:
            self.A = sp.csr_matrix((0, self.n))
            self.b = np.zeros(0)
            self._decays = np.zeros(0, dtype=bool)
        self._A_fixed = sp.diags((~self._decays).astype(float)) @ self.A
        self._A_decay = sp.diags(self._decays.astype(float)) @ self.A
        self._AtA_fixed = (self._A_fixed.T @ self._A_fixed).tocsc()
        self._AtA_decay = (self._A_decay.T @ self._A_decay).tocsc()
        if self.lag_regularisers:
            self._AtA_decay = sp.diags(self._AtA_decay.diagonal(), format="csc")
        self.AtA = (self._AtA_fixed + self._AtA_decay).tocsc()
        self._A_eff = None                  # (linear_factor, A_eff) of the last factor asked for

    @property
    def linear_normal_parts(self) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """(A^T A of the kept linear rows, of the decaying ones): ``AtA_eff`` is fixed + factor^2 * decaying."""
        return self._AtA_fixed, self._AtA_decay

    @property
    def _row_factor(self):
        return np.where(self._decays, self.linear_factor, 1.0)

    @property
    def A_eff(self):
        # cached per factor: the gradient asks for it at every iteration, and the factor changes only on accepted steps
        if self._A_eff is None or self._A_eff[0] != self.linear_factor:
            self._A_eff = (self.linear_factor, self._A_fixed + self._A_decay * self.linear_factor)
        return self._A_eff[1]

    @property
    def AtA_eff(self):
        return self._AtA_fixed + self._AtA_decay * self.linear_factor**2

    def linear_residual(self, x):
        return self._row_factor * (self.A @ x - self.b)

    def evaluate(self, x: np.ndarray):
        """Residuals (nonlinear, linear) and the nonlinear Jacobian (csr)."""
        rs, rows, cols, vals = [], [], [], []
        offset = 0
        for block in self.nonlinear:
            jac = block.evaluate(x)
            rs.append(jac.r)
            rows.append(jac.rows + offset)
            cols.append(jac.cols)
            vals.append(jac.vals)
            offset += block.n_rows
        if rs:
            J = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                              shape=(offset, self.n))
            r = np.concatenate(rs)
        else:
            J, r = sp.csr_matrix((0, self.n)), np.zeros(0)
        return r, self.linear_residual(x), J

    def assembly_and_solver(self, jacobians, backend: str):
        """The fixed-pattern assembly and the analysed sparse solver for these Jacobians.

        Reused while the pattern stays the same (re-projection rounds of one solve: one symbolic
        analysis). Returns (assembly, solver, seconds of the assembly's set-up, seconds of the
        analysis).
        """
        cols = [j.cols for j in jacobians]
        structure = (self.AtA.indptr, self.AtA.indices)
        cached = self._factor_cache
        if (cached is not None and cached[2] == backend and len(cached[0]) == len(cols)
                and all(np.array_equal(a, b) for a, b in zip(cached[0], cols, strict=False))
                and all(np.array_equal(a, b) for a, b in zip(cached[1], structure, strict=False))):
            return cached[3], cached[4], 0.0, 0.0
        t0 = time.perf_counter()
        assembly = FixedPatternAssembly(self, jacobians)
        t1 = time.perf_counter()
        solver = make_solver(assembly.pattern, backend, self.points)
        self._factor_cache = ([c.copy() for c in cols], tuple(a.copy() for a in structure), backend, assembly, solver)
        return assembly, solver, t1 - t0, time.perf_counter() - t1

    def evaluate_blocks(self, x: np.ndarray):
        """Jacobians (one per nonlinear block), all nonlinear residuals and the linear residuals."""
        jacobians = [block.evaluate(x) for block in self.nonlinear]
        r = np.concatenate([j.r for j in jacobians]) if jacobians else np.zeros(0)
        return jacobians, r, self.linear_residual(x)

    def cost(self, x: np.ndarray) -> float:
        r_nl, r_lin, _ = self.evaluate(x)
        return 0.5 * (r_nl @ r_nl + r_lin @ r_lin)

    def residual_by_block(self, x: np.ndarray) -> dict:
        out = {}
        for block in self.nonlinear:
            r = block.evaluate(x).r
            out[block.name] = float(np.sqrt(r @ r))
        for block in self.linear:
            r = (self.linear_factor if block.decays else 1.0) * block.residual(x)
            out[block.name] = float(np.sqrt(r @ r))
        return out


def levenberg_marquardt(problem: LeastSquaresProblem, x0: np.ndarray, *, max_iterations: int = 30,
                        tau: float = 1e-6, gradient_tol: float = 1e-14, step_tol: float = 1e-13,
                        cost_tol: float = 0.0, backend: str = "auto",
                        progress: Callable[[int, float, float], None] | None = None,
                        stop: Callable[[np.ndarray], bool] | None = None,
                        penalty_decay: float = 1.0, penalty_floor: float = 1.0, mu_floor: float = 1e-15,
                        marquardt: bool = False, stop_at_start: bool = True,
                        relative_decrease_tol: float = 0.0) -> LMResult:
    """Minimise 1/2 |r(x)|^2. ``stop(x)`` ends the iteration early when the caller is satisfied.

    ``relative_decrease_tol`` ends the iteration when an accepted step lowers the cost by less than
    that fraction (for least-squares problems without an exact solution, e.g. the correspondence).
    With ``penalty_decay`` < 1 the linear blocks (soft regularisers) are scaled down by that factor
    after every accepted step, to at least ``penalty_floor``: the regularisers shape the first steps
    and the last ones satisfy the nonlinear constraints (isometry) to solver precision.
    """
    timings = {"setup": 0.0, "analyse": 0.0, "assemble": 0.0, "factor": 0.0, "solve": 0.0}
    x = np.array(x0, dtype=np.float64)
    t0 = time.perf_counter()
    jacobians, r_nl, r_lin = problem.evaluate_blocks(x)
    t1 = time.perf_counter()
    assembly, solver, timings["setup"], timings["analyse"] = problem.assembly_and_solver(jacobians, backend)
    diagonal_index = assembly.diagonal
    t3 = time.perf_counter()
    timings["assemble"] += t1 - t0

    cost = 0.5 * (r_nl @ r_nl + r_lin @ r_lin)
    N = assembly.normal_matrix(jacobians)
    g = assembly.gradient(jacobians, [j.r for j in jacobians], r_lin)
    timings["assemble"] += time.perf_counter() - t3
    diag_max = float(N[diagonal_index].max())
    mu = tau * diag_max
    mu_floor = mu_floor * diag_max
    nu = 2.0
    history = [cost]
    message = OUT_OF_ITERATIONS
    converged = False
    iterations = 0
    if stop_at_start and stop is not None and stop(x):
        converged, message = True, "initial guess satisfies the tolerances"
        max_iterations = 0
    while iterations < max_iterations:
        if np.abs(g).max() <= gradient_tol:
            converged, message = True, "gradient below tolerance"
            break
        data = N.copy()
        if marquardt:
            data[diagonal_index] += mu * np.maximum(N[diagonal_index], 1e-6 * diag_max) / diag_max
        else:
            data[diagonal_index] += mu
        t = time.perf_counter()
        try:
            solver.factor(data)
        except np.linalg.LinAlgError:
            mu *= nu
            nu *= 2
            timings["factor"] += time.perf_counter() - t
            continue
        t_solve = time.perf_counter()
        timings["factor"] += t_solve - t
        h = solver.solve(-g)
        timings["solve"] += time.perf_counter() - t_solve
        if np.linalg.norm(h) <= step_tol * (np.linalg.norm(x) + step_tol):
            converged, message = True, "step below tolerance"
            break
        x_new = x + h
        t = time.perf_counter()
        jac_new, r_nl_new, r_lin_new = problem.evaluate_blocks(x_new)
        cost_new = 0.5 * (r_nl_new @ r_nl_new + r_lin_new @ r_lin_new)
        predicted = 0.5 * h @ (mu * h - g)
        rho = (cost - cost_new) / predicted if predicted > 0 else -1.0
        iterations += 1
        if rho > 0 and np.isfinite(cost_new):
            stalled = cost - cost_new <= relative_decrease_tol * cost
            x, cost, r_nl, r_lin, jacobians = x_new, cost_new, r_nl_new, r_lin_new, jac_new
            if penalty_decay < 1.0 and problem.linear_factor > penalty_floor:
                problem.linear_factor = max(problem.linear_factor * penalty_decay, penalty_floor)
                r_lin = problem.linear_residual(x)
                cost = 0.5 * (r_nl @ r_nl + r_lin @ r_lin)
            N = assembly.normal_matrix(jacobians)
            g = assembly.gradient(jacobians, [j.r for j in jacobians], r_lin)
            mu = max(mu * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), mu_floor)
            nu = 2.0
            accepted = True
        else:
            mu *= nu
            nu *= 2.0
            accepted = False
        timings["assemble"] += time.perf_counter() - t
        history.append(cost)
        if progress is not None:
            progress(iterations, cost, mu)
        if accepted and cost <= cost_tol:
            converged, message = True, "cost below tolerance"
            break
        if accepted and stalled:
            converged, message = True, "cost no longer decreasing"
            break
        if accepted and stop is not None and stop(x):
            converged, message = True, "tolerances met"
            break
    timings["total"] = time.perf_counter() - t0
    return LMResult(x=x, cost=cost, iterations=iterations, converged=converged, message=message,
                    history=history, residual_by_block=problem.residual_by_block(x), seconds=timings,
                    backend=solver.name)
