"""Normal equations J^T J + A^T A on a pattern fixed once per problem.

Every nonlinear block has k Jacobian entries per row (rows = repeat(arange(n), k)), so J^T J is a
sum of k x k outer products per row. Their places in the lower triangle of the (CSC) pattern are
looked up once; each iteration fills the values with one ``np.bincount``. No sparse matrix
product runs inside the LM loop, and entries that cancel to 0 keep their place (SciPy's J.T @ J
would drop them and change the pattern between iterations).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

def _column_search_py(indptr, indices, rows, cols):
    """Position of each (row, col) in a canonical CSC structure, -1 where absent."""
    out = np.empty(len(rows), dtype=np.int64)
    for q in range(len(rows)):
        lo, hi = indptr[cols[q]], indptr[cols[q] + 1]
        r = rows[q]
        while lo < hi:
            mid = (lo + hi) // 2
            if indices[mid] < r:
                lo = mid + 1
            else:
                hi = mid
        out[q] = lo if lo < indptr[cols[q] + 1] and indices[lo] == r else -1
    return out


_UNSET = object()
_column_search = _UNSET      # compiled on first use (numba's import is not paid by ``import kirigami_fab``)


def _compiled_column_search():
    global _column_search
    if _column_search is _UNSET:
        try:
            import numba
        except ImportError:
            _column_search = None
        else:
            _column_search = numba.njit(cache=True, nogil=True)(_column_search_py)
    return _column_search


class FixedPatternAssembly:
    def __init__(self, problem, jacobians):
        n = problem.n
        self.n = n
        self.problem = problem
        cols, structure_cols, structure_rows, offset = [], [], [], 0
        self.k = []
        for block, jac in zip(problem.nonlinear, jacobians, strict=True):
            k = len(jac.vals) // block.n_rows if block.n_rows else 0
            if block.n_rows and not np.array_equal(jac.rows, np.repeat(np.arange(block.n_rows), k)):
                raise RuntimeError(f"block {block.name!r}: rows must be repeat(arange(n), k)")
            self.k.append(k)
            cols.append(jac.cols.reshape(block.n_rows, k) if block.n_rows else np.zeros((0, 0), np.int64))
            if not block.lagged:             # lagged blocks add only diagonal entries (always present)
                structure_cols.append(jac.cols)
                structure_rows.append(jac.rows + offset)
                offset += block.n_rows
        flat_cols = np.concatenate(structure_cols) if structure_cols else np.zeros(0, np.int64)
        flat_rows = np.concatenate(structure_rows) if structure_rows else np.zeros(0, np.int64)
        S = sp.csr_matrix((np.ones(len(flat_cols)), (flat_rows, flat_cols)), shape=(offset, n))
        pattern = (S.T @ S).tocsc() + abs(problem.AtA) + sp.identity(n, format="csc")
        lower = sp.tril(pattern, format="csc")
        lower.sort_indices()
        lower.data[:] = 0.0
        self.pattern = lower                                    # lower triangle, canonical CSC
        col_of = np.repeat(np.arange(n, dtype=np.int64), np.diff(lower.indptr))
        self._keys = col_of * n + lower.indices.astype(np.int64)
        self.diagonal = self._lookup(np.arange(n), np.arange(n))
        slots, factors, self._pairs = [], [], []
        for c, k, block in zip(cols, self.k, problem.nonlinear, strict=True):
            a, b = np.triu_indices(k)
            if block.lagged:
                a, b = np.arange(k), np.arange(k)
            self._pairs.append((a, b))
            ca, cb = c[:, a], c[:, b]
            slots.append(self._lookup(np.maximum(ca, cb), np.minimum(ca, cb)).ravel())
            # an off-diagonal pair of one row that lands on the diagonal stands for both (a, b) and (b, a)
            factors.append(np.where((a < b)[None, :] & (ca == cb), 2.0, 1.0).ravel())
        self._slots = np.concatenate(slots) if slots else np.zeros(0, np.int64)
        self._factors = np.concatenate(factors) if factors else np.zeros(0)
        self._cols = cols
        self._linear_key = None
        self._linear_data = None

    def _lookup(self, rows, cols) -> np.ndarray:
        rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
        search = _compiled_column_search()
        if search is not None:
            # binary search within each column's few entries (cache-local), not over all keys
            pos = search(self.pattern.indptr.astype(np.int64), self.pattern.indices.astype(np.int64),
                                 rows.ravel(), cols.ravel()).reshape(rows.shape)
            if (pos < 0).any():
                raise RuntimeError("normal-matrix entry outside the fixed pattern")
            return pos
        key = cols * self.n + rows
        pos = np.searchsorted(self._keys, key)
        pos_c = np.minimum(pos, len(self._keys) - 1)
        if not np.all(self._keys[pos_c] == key):
            raise RuntimeError("normal-matrix entry outside the fixed pattern")
        return pos_c

    def _linear_part(self) -> np.ndarray:
        """Lower-triangle values of A^T A (for the current penalty factor), cached per factor."""
        key = (self.problem.linear_version, self.problem.linear_factor)
        if key != self._linear_key:
            lower = sp.tril(self.problem.AtA_eff, format="coo")
            data = np.zeros(len(self._keys))
            if lower.nnz:
                np.add.at(data, self._lookup(lower.row, lower.col), lower.data)
            self._linear_key, self._linear_data = key, data
        return self._linear_data

    def normal_matrix(self, jacobians) -> np.ndarray:
        """Values (lower CSC data) of J^T J + A^T A."""
        # outer products per row, then the upper-triangle pairs: einsum + take is ~3x faster than
        # gathering both factors (docs/decisions.md, normal matrix)
        products = [np.take(np.einsum("ni,nj->nij", v, v).reshape(len(v), k * k), a * k + b, axis=1)
                    for v, k, (a, b) in ((jac.vals.reshape(-1, k), k, ab)
                                         for jac, k, ab in zip(jacobians, self.k, self._pairs, strict=True) if k)]
        values = np.concatenate([p.ravel() for p in products]) * self._factors if products else np.zeros(0)
        return np.bincount(self._slots, weights=values, minlength=len(self._keys)) + self._linear_part()

    def gradient(self, jacobians, residuals, r_lin) -> np.ndarray:
        """J^T r + A^T r_lin."""
        g = np.zeros(self.n)
        for jac, r, k in zip(jacobians, residuals, self.k, strict=True):
            if k:
                g += np.bincount(jac.cols, weights=jac.vals * np.repeat(r, k), minlength=self.n)
        if len(r_lin):
            g += self.problem.A_eff.T @ r_lin
        return g
