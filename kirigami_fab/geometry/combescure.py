"""Combescure transforms of a kirigami (paper 3.3.2, Fig. 8) and the unfolding of a given M.

A Combescure transform M' of M keeps the combinatorics and every edge parallel:
M'_i - M'_j = lambda_e (M_i - M_j) for every edge e = (i, j) of M (vertices of M are the closing
classes). For C kirigami the existence of an unfolding is a condition on angles only (eq. 2) and
the rhombus sides are copies of one edge, so an edgewise parallel M' keeps an unfolding.

:func:`combescure_directions` returns the (near-)null space of the linear parallel-edge system
beyond the trivial transforms (translations, scaling), smallest residual first;
:func:`combescure_transform` moves M along one of them; :func:`unfold` computes the unfolding of
a fixed M (E_iso over M-bar alone, Levenberg-Marquardt from a start M-bar) so one can check
that it exists.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..mesh.polygon_arrays import kept_halfedges, unique_edges
from ..solver.blocks import Jacobian, NonlinearBlock, linear_block
from ..solver.energies.isometry import isometry_pairs
from ..solver.lm import LeastSquaresProblem, levenberg_marquardt
from ..solver.unknowns import Unknowns
from ..solver.verify import edge_length_error


@dataclass(frozen=True)
class CombescureDirection:
    displacement: np.ndarray     # (classes, 3) per unit step
    stretch: np.ndarray          # (edges,) d lambda per unit step
    residual: float              # singular value / largest one: 0 for an exact transform


def class_positions(result) -> tuple[np.ndarray, np.ndarray]:
    """(classes, 3) positions of the vertices of M (closing classes) and the class edges (k, 2)."""
    t = result.topology
    cls = t.closing_classes
    P = np.zeros((int(cls.max()) + 1, 3))
    P[cls] = result.M
    E, _, _ = unique_edges(cls[t.edges])
    return P, E[E[:, 0] != E[:, 1]]


def parallel_system(P: np.ndarray, E: np.ndarray) -> sp.csr_matrix:
    """(3 e, 3 n + e): rows P'_i - P'_j - lambda_e (P_i - P_j), unknowns (P', lambda)."""
    n, ne = len(P), len(E)
    d = P[E[:, 0]] - P[E[:, 1]]
    rows = np.repeat(np.arange(3 * ne).reshape(ne, 3), 3, axis=1)                 # (ne, 9)
    comp = np.arange(3)
    cols = np.concatenate([3 * E[:, [0]] + comp, 3 * E[:, [1]] + comp,
                           np.repeat((3 * n + np.arange(ne))[:, None], 3, axis=1)], axis=1)
    vals = np.concatenate([np.ones((ne, 3)), -np.ones((ne, 3)), -d], axis=1)
    order = np.array([0, 3, 6, 1, 4, 7, 2, 5, 8])
    return sp.csr_matrix((vals[:, order].ravel(), (rows.ravel(), cols[:, order].ravel())), shape=(3 * ne, 3 * n + ne))


def combescure_directions(result, count: int = 3) -> list[CombescureDirection]:
    """The ``count`` non-trivial directions of smallest parallel-edge residual (dense SVD: small M)."""
    P, E = class_positions(result)
    A = parallel_system(P, E).toarray()
    n = len(P)
    # remove the trivial transforms: translations (P' = e_c, lambda = 0) and scaling (P' = P, lambda = 1)
    trivial = np.zeros((A.shape[1], 4))
    for c in range(3):
        trivial[c:3 * n:3, c] = 1.0
    trivial[:3 * n, 3] = P.ravel()
    trivial[3 * n:, 3] = 1.0
    Q, _ = np.linalg.qr(trivial)
    A_free = A - (A @ Q) @ Q.T
    A_free = np.vstack([A_free, Q.T])                 # penalise the trivial part
    _, s, Vt = np.linalg.svd(A_free, full_matrices=False)
    top = float(s.max())
    out = []
    for k in np.argsort(s)[:count]:
        v = Vt[k]
        out.append(CombescureDirection(v[:3 * n].reshape(n, 3), v[3 * n:], float(s[k] / top)))
    return out


def combescure_transform(result, direction: CombescureDirection, max_stretch: float = 0.1) -> np.ndarray:
    """(V, 3) M' = M moved along ``direction`` until some edge changes its length by ``max_stretch``."""
    P, _ = class_positions(result)
    step = max_stretch / max(float(np.abs(direction.stretch).max()), 1e-300)
    return (P + step * direction.displacement)[result.topology.closing_classes]


def parallelism_error(result, M_new: np.ndarray) -> float:
    """Largest angle (radians) between an edge of M and the same edge of M_new."""
    t = result.topology
    a = result.M[t.edges[:, 1]] - result.M[t.edges[:, 0]]
    b = np.asarray(M_new)[t.edges[:, 1]] - np.asarray(M_new)[t.edges[:, 0]]
    la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    ok = (la > 0) & (lb > 0)
    cos = np.einsum("ij,ij->i", a[ok], b[ok]) / (la[ok] * lb[ok])
    sin = np.linalg.norm(np.cross(a[ok], b[ok]), axis=1) / (la[ok] * lb[ok])
    return float(np.arctan2(sin, cos).max())


def unfold(M: np.ndarray, faces: np.ndarray, Mbar0: np.ndarray, *, iterations: int = 50) -> tuple[np.ndarray, float]:
    """The unfolding of a fixed M: M-bar minimising E_iso from ``Mbar0``; returns (M-bar, L-Err)."""
    M = np.asarray(M, dtype=np.float64)
    V = len(M)
    unknowns = Unknowns((("Mbar", V, 2),))
    pairs = isometry_pairs(np.asarray(faces))
    i, j = pairs[:, 0], pairs[:, 1]
    L = np.linalg.norm(M[i] - M[j], axis=1)
    scale = float(L[L > 0].mean())
    target = np.einsum("ij,ij->i", M[i] - M[j], M[i] - M[j]) / scale**2
    cols = np.concatenate([unknowns.columns("Mbar", i), unknowns.columns("Mbar", j)], axis=1).ravel()
    rows = np.repeat(np.arange(len(pairs)), 4)

    def evaluate(x):
        Mbar = unknowns.view(x, "Mbar")
        d = (Mbar[i] - Mbar[j]) / scale
        r = target - np.einsum("ij,ij->i", d, d)
        vals = np.concatenate([-2 * d, 2 * d], axis=1) / scale
        return Jacobian(r, rows, cols, vals.ravel())

    # one zero row: LeastSquaresProblem needs a linear part (nothing pulls M-bar anywhere)
    gauge = linear_block("none", [0], [0], [0.0], [0.0], 1, unknowns.size)
    problem = LeastSquaresProblem(unknowns, [NonlinearBlock("isometry", len(pairs), evaluate)], [gauge])
    lm = levenberg_marquardt(problem, np.asarray(Mbar0, dtype=np.float64).ravel(), max_iterations=iterations)
    Mbar = unknowns.view(lm.x, "Mbar").copy()
    edges, _, _ = unique_edges(kept_halfedges(np.asarray(faces))[0])
    return Mbar, edge_length_error(M, Mbar, edges)
