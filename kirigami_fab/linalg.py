"""Sparse symmetric positive-definite solves, for the solver and the mesh tools.

- :func:`make_solver`: analyse(pattern) once, then factor(values) and solve(b) every LM trial;
- :func:`spd_factor`: one matrix factored once, a ``solve(b)`` callable (real or complex
  Hermitian; Laplacian-like systems of the mesh tools).

CHOLMOD through cvxopt's wheel is the portable fast choice; SciPy's SuperLU with a symmetric
ordering and no pivoting search is the zero-dependency fallback, and says once that it is slower.
"""
from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import SolverError


def nested_dissection(lower: sp.csc_matrix, points: np.ndarray | None = None) -> np.ndarray | None:
    """METIS nested-dissection fill-reducing ordering of a symmetric pattern (None without pymetis).

    Cheaper factors than AMD's on our normal matrices (docs/decisions.md, fill-reducing ordering).
    ``points[i]`` names the point unknown i is a coordinate of: METIS then orders the graph of the
    points (each weighted by its coordinates) and the coordinates of a point follow each other. That
    graph is 2-3x smaller and METIS cannot find it alone where a coordinate's couplings differ from
    its point's (fairness couples x with x only), so the ordering costs 3-4x less
    (docs/decisions.md, ordering of the points).
    """
    try:
        import pymetis
    except ImportError:
        _warn_once("metis", "pymetis is not installed: CHOLMOD orders with AMD, its factorisations "
                            "2-4x slower at |V_M| >= 10k (pip install pymetis)")
        return None
    lower = sp.csc_matrix(lower)                       # shares a CSC input's arrays: no in-place edits
    n = lower.shape[1]
    col_of = np.repeat(np.arange(n), np.diff(lower.indptr))
    # adjacency without the diagonal: the strict lower part read as CSR is the upper triangle, plus
    # its transpose (the pattern's values may all be 0, so structure only)
    if points is None:
        weights, n_nodes = None, n
        strict = lower.indices != col_of
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(col_of[strict], minlength=n), out=indptr[1:])
        upper = sp.csr_matrix((np.ones(int(strict.sum())), lower.indices[strict], indptr), shape=(n, n))
    else:
        points = np.asarray(points, dtype=np.int64)
        weights = np.bincount(points)
        n_nodes = len(weights)
        rows, cols = points[lower.indices], points[col_of]
        strict = rows != cols
        upper = sp.csr_matrix((np.ones(int(strict.sum())), (cols[strict], rows[strict])), shape=(n_nodes, n_nodes))
    graph = (upper + upper.T.tocsr()).tocsr()
    graph.sort_indices()
    order = _metis_order(pymetis, graph, weights)
    if order is None or points is None:
        return order
    rank = np.empty(n_nodes, dtype=np.int64)
    rank[order] = np.arange(n_nodes)
    return np.argsort(rank[points], kind="stable")


def _metis_order(pymetis, graph: sp.csr_matrix, weights: np.ndarray | None) -> np.ndarray | None:
    """METIS_NodeND of a graph (canonical CSR, no diagonal), ``weights`` per node or None."""
    # METIS dies of SIGFPE on a graph without edges (an unused mesh vertex gives one in LSCM):
    # isolated rows are eliminated first and METIS orders the rest (AMD when nothing is left)
    isolated = np.diff(graph.indptr) == 0
    connected = np.flatnonzero(~isolated)
    if len(connected) == 0:
        return None
    if isolated.any():
        graph = graph[connected][:, connected].tocsr()
        graph.sort_indices()
    adjacency = pymetis.CSRAdjacency(adj_starts=graph.indptr.astype(np.int64), adjacent=graph.indices.astype(np.int64))
    extra = {} if weights is None else {"vweights": np.asarray(weights)[connected].tolist()}
    perm, _ = pymetis.nested_dissection(adjacency=adjacency, **extra)   # perm[k]: the node eliminated k-th
    return np.concatenate([np.flatnonzero(isolated), connected[np.asarray(perm, dtype=np.int64)]])


class CholmodSolver:
    """CHOLMOD (cvxopt) on the lower triangle of a fixed pattern; symbolic analysis reused.

    ``pattern`` is the lower triangle in canonical CSC; ``factor(data)`` takes its values.
    """

    name = "cholmod"

    def __init__(self, pattern: sp.csc_matrix, points: np.ndarray | None = None):
        import cvxopt
        import cvxopt.cholmod

        self._cvxopt = cvxopt
        self._cholmod = cvxopt.cholmod
        self.n = pattern.shape[0]
        rows = cvxopt.matrix(pattern.indices.astype(np.int64))
        cols = cvxopt.matrix(np.repeat(np.arange(self.n, dtype=np.int64), np.diff(pattern.indptr)))
        self._A = cvxopt.spmatrix(cvxopt.matrix(np.ones(pattern.nnz)), rows, cols, (self.n, self.n))
        if self._A.V.size[0] != pattern.nnz:
            raise RuntimeError("cvxopt merged entries of the pattern")
        cvxopt.cholmod.options["supernodal"] = 2
        order = nested_dissection(pattern, points)
        if order is None:   # cvxopt's CHOLMOD has AMD only
            cvxopt.cholmod.options.pop("nmethods", None)
            self._factor = cvxopt.cholmod.symbolic(self._A, uplo="L")
        else:
            # the given order only: CHOLMOD's default would also run AMD to keep the sparser of the two,
            # which METIS's is on our matrices (docs/decisions.md, ordering of the points)
            cvxopt.cholmod.options["nmethods"] = 1
            self._factor = cvxopt.cholmod.symbolic(self._A, p=cvxopt.matrix(order.tolist()), uplo="L")
        self.ordering = "metis" if order is not None else "amd"

    def factor(self, data: np.ndarray) -> None:
        # same pattern, column-major order as the CSC data: assigning V changes only the values
        self._A.V = self._cvxopt.matrix(np.ascontiguousarray(data, dtype=np.float64))
        try:
            self._cholmod.numeric(self._A, self._factor)
        except ArithmeticError as exc:
            raise np.linalg.LinAlgError(f"CHOLMOD: matrix not positive definite ({exc})") from None

    def solve(self, b: np.ndarray) -> np.ndarray:
        rhs = self._cvxopt.matrix(np.ascontiguousarray(b, dtype=np.float64))
        self._cholmod.solve(self._factor, rhs)
        return np.asarray(rhs).ravel()


def _symmetric_superlu(A: sp.csc_matrix):
    """SuperLU of the full symmetric A with MMD on A^T+A and symmetric mode (never the default COLAMD)."""
    return spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})


class SuperLUSolver:
    """SciPy SuperLU with MMD on A^T+A and symmetric mode (never the default COLAMD).

    ``pattern`` is the lower triangle in canonical CSC; the full matrix is L + L^T - diag(L).
    """

    name = "superlu"

    def __init__(self, pattern: sp.csc_matrix, points: np.ndarray | None = None):
        self.pattern = pattern.copy()            # SuperLU orders by MMD itself: ``points`` is not needed

    def factor(self, data: np.ndarray) -> None:
        self.pattern.data = np.asarray(data, dtype=np.float64)
        full = (self.pattern + self.pattern.T - sp.diags(self.pattern.diagonal())).tocsc()
        try:
            self._lu = _symmetric_superlu(full)
        except RuntimeError as exc:
            raise np.linalg.LinAlgError(f"SuperLU: {exc}") from None

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._lu.solve(b)


BACKENDS = {"cholmod": CholmodSolver, "superlu": SuperLUSolver}


def available_backends() -> list[str]:
    out = []
    try:
        import cvxopt.cholmod  # noqa: F401
        out.append("cholmod")
    except ImportError:
        pass
    out.append("superlu")
    return out


class SlowSolverWarning(UserWarning):
    """The sparse Cholesky (or its ordering) is missing and a slower path is taken."""


_warned: set[str] = set()


def _warn_once(what: str, message: str) -> None:
    if what not in _warned:
        _warned.add(what)
        warnings.warn(message, SlowSolverWarning, stacklevel=3)


def _warn_no_cholmod() -> None:
    _warn_once("cholmod", "cvxopt (CHOLMOD) is not installed: solving with SciPy's SuperLU, "
                          "2-5x slower (pip install cvxopt pymetis)")


def make_solver(pattern: sp.csc_matrix, backend: str = "auto", points: np.ndarray | None = None):
    """The analysed solver of a lower-triangle pattern; ``points`` as in :func:`nested_dissection`."""
    if backend == "auto":
        backend = available_backends()[0]
        if backend == "superlu":
            _warn_no_cholmod()
    if backend not in BACKENDS:
        raise SolverError(f"unknown linear solver {backend!r}; available: {', '.join(available_backends())}")
    if backend not in available_backends():
        raise SolverError(f"linear solver {backend!r} is not installed (pip install cvxopt)")
    return BACKENDS[backend](pattern, points)


def spd_factor(A):
    """A ``solve(b)`` callable for the sparse SPD matrix A (real, or complex Hermitian), factored once.

    Real: CHOLMOD on the lower triangle when cvxopt is installed, else SuperLU on A (with the
    warning of :func:`make_solver`). Complex Hermitian: SuperLU on the real form [[Re, -Im], [Im, Re]].
    """
    A = sp.csc_matrix(A)
    if np.iscomplexobj(A.data):
        n = A.shape[0]
        lu = _symmetric_superlu(sp.bmat([[A.real, -A.imag], [A.imag, A.real]]).tocsc())

        def solve_complex(b):
            b = np.asarray(b, complex)
            x = lu.solve(np.concatenate([b.real, b.imag]))
            return x[:n] + 1j * x[n:]

        return solve_complex
    if "cholmod" not in available_backends():
        _warn_no_cholmod()
        return _symmetric_superlu(A).solve
    lower = sp.tril(A, format="csc")
    lower.sort_indices()
    solver = CholmodSolver(lower)
    solver.factor(lower.data)
    return solver.solve


def spd_solve(A, b):
    """The solution of the sparse SPD system A x = b (see :func:`spd_factor`)."""
    return spd_factor(A)(b)
