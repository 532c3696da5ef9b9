"""Residual blocks.

A nonlinear block returns residuals and its sparse Jacobian in COO form for all its rows at
once; a linear block is a constant matrix A and vector b (r = A x - b).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True, eq=False)
class Jacobian:
    """COO triplets of one block: ``rows`` local to the block."""

    r: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    vals: np.ndarray


@dataclass(frozen=True, eq=False)
class NonlinearBlock:
    name: str
    n_rows: int
    evaluate: Callable[[np.ndarray], Jacobian]   # x -> residuals and Jacobian triplets
    # lagged: the block enters residual and gradient exactly but the normal matrix by its diagonal
    # only -- for one-sided guards that are inactive at the solution and would add fill to the factor
    lagged: bool = False


@dataclass(frozen=True, eq=False)
class LinearBlock:
    name: str
    A: sp.csr_matrix
    b: np.ndarray
    decays: bool = True   # scaled down by the LM's penalty continuation (regularisers); False: kept

    @property
    def n_rows(self) -> int:
        return self.A.shape[0]

    def residual(self, x: np.ndarray) -> np.ndarray:
        return self.A @ x - self.b


def linear_block(name: str, rows, cols, vals, b, n_rows: int, n_cols: int, decays: bool = True) -> LinearBlock:
    A = sp.csr_matrix((np.asarray(vals, float).ravel(), (np.asarray(rows).ravel(), np.asarray(cols).ravel())),
                      shape=(n_rows, n_cols))
    return LinearBlock(name, A, np.asarray(b, float).ravel(), decays)
