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

def _csc_position_py(indptr, indices, r, c):
    """Position of (r, c) in a canonical CSC structure (binary search in column c), -1 where absent."""
    lo, end = indptr[c], indptr[c + 1]
    hi = end
    while lo < hi:
        mid = (lo + hi) // 2
        if indices[mid] < r:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < end and indices[lo] == r else -1


_csc_position = _csc_position_py   # rebound to its compiled form before the kernels below are compiled


def _column_search_py(indptr, indices, rows, cols):
    """Position of each (row, col) in a canonical CSC structure, -1 where absent."""
    out = np.empty(len(rows), dtype=np.int64)
    for q in range(len(rows)):
        out[q] = _csc_position(indptr, indices, rows[q], cols[q])
    return out


def _pair_slots_py(indptr, indices, cols, first, second, slots, doubled):
    """Slots of the pairs (first[p], second[p]) of every Jacobian row and where they count twice, in place.

    Row i of ``cols`` holds one residual's k unknowns; its pair p lands at (max, min) of
    (cols[i, first[p]], cols[i, second[p]]) in the lower triangle, at i * len(first) + p of the
    outputs (slot -1 where absent). An off-diagonal pair that lands on the diagonal stands for both
    orders (``doubled``, factor 2). One pass, without the (rows x pairs) temporaries of the numpy form.
    """
    n_rows, n_pairs = cols.shape[0], len(first)
    for i in range(n_rows):
        last_row, last_col, last = -1, -1, -1
        for p in range(n_pairs):
            ca, cb = cols[i, first[p]], cols[i, second[p]]
            row, col = max(ca, cb), min(ca, cb)
            q = i * n_pairs + p
            # the next coordinate of a point in the same column is mostly the next entry: no search
            if (col == last_col and row == last_row + 1 and last >= 0 and last + 1 < indptr[col + 1]
                    and indices[last + 1] == row):
                last += 1
            else:
                last = _csc_position(indptr, indices, row, col)
            slots[q] = last
            last_row, last_col = row, col
            doubled[q] = first[p] < second[p] and ca == cb


def _add_pair_products_py(vals, k, first, second, slots, q, doubled, d, out):
    """Adds the pair products of one block's rows (k values each) to ``out`` at their slots.

    Product q (row i, pair p, numbered from the block's first) is vals[i, first[p]] *
    vals[i, second[p]], doubled where q is the next of the sorted ``doubled``; added in the order
    of q, as ``np.bincount`` adds them, so the sums are the same bit for bit. Returns the next
    positions in ``slots`` and ``doubled``.
    """
    n_pairs = len(first)
    for i in range(len(vals) // k):
        base = i * k
        for p in range(n_pairs):
            value = vals[base + first[p]] * vals[base + second[p]]
            if d < len(doubled) and doubled[d] == q:
                value *= 2.0
                d += 1
            out[slots[q]] += value
            q += 1
    return q, d


_UNSET = object()
_column_search = _UNSET      # compiled on first use (numba's import is not paid by ``import kirigami_fab``)
_pair_slots = None
_add_pair_products = None


def _compiled_column_search():
    global _column_search, _pair_slots, _csc_position, _add_pair_products
    if _column_search is _UNSET:
        try:
            import numba
        except ImportError:
            _column_search = None
        else:
            _csc_position = numba.njit(cache=True, nogil=True)(_csc_position_py)
            _column_search = numba.njit(cache=True, nogil=True)(_column_search_py)
            _pair_slots = numba.njit(cache=True, nogil=True)(_pair_slots_py)
            _add_pair_products = numba.njit(cache=True, nogil=True)(_add_pair_products_py)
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
        pattern.sort_indices()
        # the lower triangle by a mask on the canonical CSC (sp.tril goes through COO and back)
        col_of = np.repeat(np.arange(n, dtype=np.int64), np.diff(pattern.indptr))
        below = pattern.indices >= col_of
        col_of = col_of[below]
        indptr = np.zeros(n + 1, dtype=pattern.indptr.dtype)
        np.cumsum(np.bincount(col_of, minlength=n), out=indptr[1:])
        lower = sp.csc_matrix((np.zeros(len(col_of)), pattern.indices[below], indptr), shape=(n, n))
        lower.has_canonical_format = True
        self.pattern = lower                                    # lower triangle, canonical CSC
        self._keys = col_of * n + lower.indices.astype(np.int64)
        self.diagonal = self._lookup(np.arange(n), np.arange(n))
        self._pairs = []
        for k, block in zip(self.k, problem.nonlinear, strict=True):
            self._pairs.append((np.arange(k), np.arange(k)) if block.lagged else np.triu_indices(k))
        if _compiled_column_search() is not None:
            self._slots, doubled = self._compiled_slots(cols)
        else:
            self._slots, doubled = self._numpy_slots(cols)
        # the few products that count twice, by position (a factor per product would be 8 bytes each)
        self._doubled = np.flatnonzero(doubled)
        self._cols = cols
        self._linear_key = None
        self._linear_data = None
        self._linear_parts = None       # (linear_version, kept part, decaying part) in the pattern

    def _compiled_slots(self, cols):
        """Slots and the doubled-pair mask of all blocks' pairs, filled block by block into one array each."""
        sizes = [len(c) * len(a) for c, (a, _) in zip(cols, self._pairs, strict=True)]
        slots, doubled = np.empty(sum(sizes), dtype=np.int64), np.empty(sum(sizes), dtype=np.bool_)
        start = 0
        for c, (a, b), size in zip(cols, self._pairs, sizes, strict=True):
            if size:
                _pair_slots(self.pattern.indptr, self.pattern.indices, np.ascontiguousarray(c, dtype=np.int64),
                            a.astype(np.int64), b.astype(np.int64), slots[start:start + size],
                            doubled[start:start + size])
            start += size
        if (slots < 0).any():
            raise RuntimeError("normal-matrix entry outside the fixed pattern")
        return slots, doubled

    def _numpy_slots(self, cols):
        slots, doubled = [], []
        for c, (a, b) in zip(cols, self._pairs, strict=True):
            ca, cb = c[:, a], c[:, b]
            slots.append(self._lookup(np.maximum(ca, cb), np.minimum(ca, cb)).ravel())
            # an off-diagonal pair of one row that lands on the diagonal stands for both (a, b) and (b, a)
            doubled.append(((a < b)[None, :] & (ca == cb)).ravel())
        return (np.concatenate(slots) if slots else np.zeros(0, np.int64),
                np.concatenate(doubled) if doubled else np.zeros(0, dtype=bool))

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
        """Lower-triangle values of A^T A (for the current penalty factor), cached per factor.

        The kept and the decaying part are placed in the pattern once per set of linear blocks; per
        factor f only fixed + f^2 * decaying is summed, as the sparse sum of ``AtA_eff`` sums them.
        """
        version, factor = self.problem.linear_version, self.problem.linear_factor
        if (version, factor) != self._linear_key:
            if self._linear_parts is None or self._linear_parts[0] != version:
                self._linear_parts = (version, *(self._lower_values(part) for part in self.problem.linear_normal_parts))
            _, fixed, decaying = self._linear_parts
            self._linear_key, self._linear_data = (version, factor), fixed + decaying * factor**2
        return self._linear_data

    def _lower_values(self, matrix) -> np.ndarray:
        """The lower triangle of a symmetric sparse ``matrix`` as values of the pattern."""
        lower = sp.tril(matrix, format="coo")
        data = np.zeros(len(self._keys))
        if lower.nnz:
            np.add.at(data, self._lookup(lower.row, lower.col), lower.data)
        return data

    def normal_matrix(self, jacobians) -> np.ndarray:
        """Values (lower CSC data) of J^T J + A^T A."""
        if _compiled_column_search() is not None:
            # compiled: each product straight into its slot, without the products' temporaries
            out = np.zeros(len(self._keys))
            q, d = 0, 0
            for jac, k, (a, b) in zip(jacobians, self.k, self._pairs, strict=True):
                if k:
                    q, d = _add_pair_products(np.ascontiguousarray(jac.vals, dtype=np.float64), k,
                                              a.astype(np.int64), b.astype(np.int64), self._slots, q,
                                              self._doubled, d, out)
            return out + self._linear_part()
        # outer products per row, then the upper-triangle pairs: einsum + take is ~3x faster than
        # gathering both factors (docs/decisions.md, normal matrix)
        products = [np.take(np.einsum("ni,nj->nij", v, v).reshape(len(v), k * k), a * k + b, axis=1)
                    for v, k, (a, b) in ((jac.vals.reshape(-1, k), k, ab)
                                         for jac, k, ab in zip(jacobians, self.k, self._pairs, strict=True) if k)]
        values = np.concatenate([p.ravel() for p in products]) if products else np.zeros(0)
        values[self._doubled] *= 2.0            # exact, as the factor 1.0 elsewhere was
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
