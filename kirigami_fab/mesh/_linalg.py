"""Sparse symmetric positive-definite solves for the mesh tools.

Real systems go through the backends of :mod:`kirigami_fab.linalg` (CHOLMOD via cvxopt when
installed, the ``fast`` extra); otherwise, and for complex Hermitian systems, SuperLU with a
symmetric ordering and no pivoting search, several times faster than SciPy's default on these
Laplacian-like systems.
"""
from __future__ import annotations

import numpy as np


def spd_factor(A):
    """A ``solve(b)`` callable for the sparse SPD matrix A (real, or complex Hermitian)."""
    from scipy.sparse import bmat, csc_matrix
    from scipy.sparse.linalg import splu

    A = csc_matrix(A)
    if np.iscomplexobj(A.data):
        n = A.shape[0]
        R = bmat([[A.real, -A.imag], [A.imag, A.real]]).tocsc()
        lu = splu(R, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})

        def solve_complex(b):
            b = np.asarray(b, complex)
            x = lu.solve(np.concatenate([b.real, b.imag]))
            return x[:n] + 1j * x[n:]

        return solve_complex
    try:
        import cvxopt.cholmod  # noqa: F401
    except ImportError:
        lu = splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        return lu.solve
    from scipy.sparse import tril

    from ..linalg import make_solver

    lower = tril(A, format="csc")
    lower.sort_indices()
    solver = make_solver(lower, "cholmod")
    solver.factor(lower.data)
    return solver.solve


def spd_solve(A, b):
    return spd_factor(A)(b)
