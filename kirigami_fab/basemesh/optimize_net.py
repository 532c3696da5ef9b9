"""Optimise a quad mesh towards an orthogonal or a principal net on a reference surface.

Guided projection in the manner of geometrylab / DOS (Tang et al. 2014, Rabinovich et al.
2018): Gauss-Newton on the vertex positions with named residual blocks, each built for all
faces / vertices at once in one ``coo_matrix`` call:

  orthogonality  per face  (|d1|^2 - |d2|^2) / (|d1|^2 + |d2|^2)   (equal diagonals)
  planarity      per face  det(p1 - p0, p2 - p0, p3 - p0) / l_f^3   (principal mode only)
  closeness      per vertex  n . (x - c) / l  at the closest reference point c, n the face
                 normal there (optionally the interpolated vertex normal: a smooth tangent plane);
                 the full vector x - c where c lies on the reference's boundary
  fairness       per polyline triple  tangential part of (x_a - 2 x_v + x_b) / l, decaying
  edge floor     per edge  min(0, |e| - s |e_0|) / l, one-sided: no edge shrinks below a share s of
                 its extracted length (planarity and equal diagonals are met by a quad that
                 collapses an edge; docs/decisions.md, edge floor of the net optimisation)
  corner floor   per face corner  (s A0 - A) / A0 where A = |(p_prev - p) x (p_next - p)| fell below
                 the share s of its start A0, else 0 (principal mode only): equal diagonals and
                 planarity both hold for a quad crushed to a triangle (an edge of length 0 or a
                 corner of 180 degrees)

Each step solves (J^T W J + eps^2 I) dx = -J^T W r (SPD, sparse).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, identity

from ..errors import DesignError
from ..linalg import spd_solve
from ..mesh.combinatorics import polyline_triples
from ..mesh.quadmesh import QuadMesh
from .quality import Reference

TARGETS = ("orthogonal", "principal")


@dataclass(frozen=True)
class NetWeights:
    orthogonality: float = 1.0
    planarity: float = 1.0
    closeness: float = 3.0
    fairness: float = 0.1          # initial; multiplied by ``fairness_decay`` every iteration
    fairness_decay: float = 0.7
    fairness_min: float = 0.003
    damping: float = 1e-3
    edge_floor: float = 1.0            # weight of the edge floor (0: off)
    edge_floor_share: float = 0.25     # share of its extracted length below which an edge is pushed back
    corner_floor: float = 0.0          # weight of the corner floor (0: off; docs/decisions.md, corner floor)
    corner_floor_share: float = 0.2    # share of its start area a corner keeps at least


def _orthogonality_block(X, F):
    p = X[F]
    d1, d2 = p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]
    D1, D2 = (d1 * d1).sum(1), (d2 * d2).sum(1)
    S = D1 + D2
    r = (D1 - D2) / S
    g1 = (2 * D2 / S**2)[:, None] * 2 * d1     # dr/dp2 = g1, dr/dp0 = -g1
    g2 = (-2 * D1 / S**2)[:, None] * 2 * d2    # dr/dp3 = g2, dr/dp1 = -g2
    grads = np.stack([-g1, -g2, g1, g2], axis=1)       # (m, 4, 3)
    return r, grads


def _planarity_block(X, F):
    p = X[F]
    a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    scale = (0.25 * (np.linalg.norm(a, axis=1) + np.linalg.norm(p[:, 2] - p[:, 1], axis=1)
                     + np.linalg.norm(p[:, 3] - p[:, 2], axis=1) + np.linalg.norm(c, axis=1))) ** 3
    r = (np.cross(a, b) * c).sum(1) / scale
    g1 = np.cross(b, c) / scale[:, None]
    g2 = np.cross(c, a) / scale[:, None]
    g3 = np.cross(a, b) / scale[:, None]
    grads = np.stack([-(g1 + g2 + g3), g1, g2, g3], axis=1)
    return r, grads


def _corner_cross(X, F):
    """(c, u, v), each (m, 4, 3): at corner k of every face u = p[k-1] - p[k], v = p[k+1] - p[k], c = u x v."""
    p = X[F]
    u, v = np.roll(p, 1, axis=1) - p, np.roll(p, -1, axis=1) - p
    return np.cross(u, v), u, v


def _corner_floor_block(X, F, start, share, weight):
    """One-sided residual per corner (m*4,) and its gradients (m*4, 3 vertices, 3) on (prev, corner, next)."""
    c, u, v = _corner_cross(X, F)
    area = np.linalg.norm(c, axis=2)
    floor = np.maximum(start, 1e-300)
    low = area < share * floor
    r = np.where(low, weight * (share * floor - area) / floor, 0.0)
    chat = c / np.maximum(area, 1e-300)[..., None]
    scale = np.where(low, -weight / floor, 0.0)[..., None]
    d_prev, d_next = scale * np.cross(v, chat), scale * np.cross(chat, u)
    grads = np.stack([d_prev, -(d_prev + d_next), d_next], axis=2)      # (m, 4, 3, 3)
    return r.reshape(-1), grads.reshape(-1, 3, 3)


def _face_rows(r, grads, F, weight, row0):
    m = len(F)
    rows = np.broadcast_to((row0 + np.arange(m))[:, None, None], grads.shape)
    cols = 3 * F[:, :, None] + np.arange(3)[None, None, :]
    weight = np.asarray(weight, dtype=float).reshape(-1) if np.ndim(weight) else float(weight)
    scale = weight[:, None, None] if np.ndim(weight) else weight
    return rows.ravel(), cols.ravel(), (scale * grads).ravel(), weight * r


class _Problem:
    def __init__(self, mesh: QuadMesh, reference: Reference, target: str, weights: NetWeights,
                 smooth_normals: bool = False):
        self.mesh, self.reference, self.target, self.weights = mesh, reference, target, weights
        self.smooth_normals = smooth_normals
        self.F = np.asarray(mesh.faces)
        self.n = mesh.n_vertices
        self.ell = mesh.mean_edge_length
        self.triples = polyline_triples(mesh)
        # principal: a face at an inner vertex of valence n != 4 has a corner of about 2 pi / n there
        # in an exact principal net, its midlines off 90 degrees by a fixed amount (13 deg at n = 6,
        # kinds.needs.principal_net_measure); made to have equal diagonals too, the faces at a
        # valence-6 vertex folded (corners down to 1.7 deg), so they are left out
        irregular = (np.asarray(mesh.valence) != 4) & ~np.asarray(mesh.boundary_vertices)
        self.regular_face = np.where((target == "principal") & irregular[self.F].any(axis=1), 0.0, 1.0)
        ref_bv = np.asarray(reference.surface.boundary_vertices)
        self.tri_has_boundary = ref_bv[reference.surface.faces].any(axis=1)
        self.edges = np.asarray(mesh.edges)
        X0 = np.asarray(mesh.vertices, dtype=float)
        self.edge_min = weights.edge_floor_share * np.linalg.norm(X0[self.edges[:, 1]] - X0[self.edges[:, 0]], axis=1)
        self.corner_start = np.linalg.norm(_corner_cross(np.asarray(mesh.vertices, dtype=float), self.F)[0], axis=2)

    def evaluate(self, X, w_fair, jacobian=True):
        """(r, J or None, names): the stacked weighted residual and its Jacobian."""
        F, n, ell, w = self.F, self.n, self.ell, self.weights
        rows, cols, vals, res, names = [], [], [], [], []
        row = 0
        r, g = _orthogonality_block(X, F)
        blocks = [("orthogonality", r, g, w.orthogonality * self.regular_face)]
        if self.target == "principal":
            r, g = _planarity_block(X, F)
            blocks.append(("planarity", r, g, w.planarity))
        for name, r, g, wt in blocks:
            a, b, c, d = _face_rows(r, g, F, wt, row)
            rows.append(a); cols.append(b); vals.append(c); res.append(d); names.append((name, row, row + len(r)))
            row += len(r)
        # closeness: tangent-plane distance; the full vector where the closest point is on the
        # reference's boundary (keeps the mesh from sliding off the edge)
        c, _, tri = self.reference.closest(X)
        nrm = self.reference.smooth_normals(c, tri) if self.smooth_normals else self.reference.surface.face_normals[tri]
        diff = (X - c) / ell
        along = (diff * nrm).sum(1)
        tangential = diff - along[:, None] * nrm
        edge_case = self.tri_has_boundary[tri] & (np.linalg.norm(tangential, axis=1) > 1e-6)
        wc = w.closeness
        idx = np.arange(n)
        rows.append(row + idx.repeat(3)); cols.append((3 * idx[:, None] + np.arange(3)).ravel())
        vals.append((wc * nrm / ell).ravel()); res.append(wc * along)
        names.append(("closeness", row, row + n)); row += n
        e = np.flatnonzero(edge_case)
        if len(e):
            k = np.arange(3 * len(e))
            rows.append(row + k); cols.append((3 * e[:, None] + np.arange(3)).ravel())
            vals.append(np.full(3 * len(e), wc / ell)); res.append(wc * tangential[e].ravel())
            names.append(("boundary", row, row + 3 * len(e))); row += 3 * len(e)
        if len(self.triples) and w_fair > 0:
            a, v, b = self.triples.T
            vn = self.mesh.with_vertices(X).vertex_normals[v]
            helper = np.where(np.abs(vn[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
            t1 = np.cross(vn, helper)
            t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
            t2 = np.cross(vn, t1)
            second = (X[a] - 2 * X[v] + X[b]) / ell
            k = len(self.triples)
            for t, off in ((t1, 0), (t2, k)):
                rr = row + off + np.arange(k)
                for vert, coef in ((a, 1.0), (v, -2.0), (b, 1.0)):
                    rows.append(np.repeat(rr, 3)); cols.append((3 * vert[:, None] + np.arange(3)).ravel())
                    vals.append((w_fair * coef * t / ell).ravel())
                res.append(w_fair * (second * t).sum(1))
            names.append(("fairness", row, row + 2 * k)); row += 2 * k
        if w.edge_floor > 0:
            d = X[self.edges[:, 1]] - X[self.edges[:, 0]]
            length = np.linalg.norm(d, axis=1)
            active = length < self.edge_min
            e = np.flatnonzero(active)
            k = len(self.edges)
            u = d[e] / np.maximum(length[e], 1e-300)[:, None]
            for vert, sign in ((self.edges[e, 0], -1.0), (self.edges[e, 1], 1.0)):
                rows.append(np.repeat(row + e, 3)); cols.append((3 * vert[:, None] + np.arange(3)).ravel())
                vals.append((w.edge_floor * sign * u / ell).ravel())
            res.append(w.edge_floor * np.where(active, length - self.edge_min, 0.0) / ell)
            names.append(("edge_floor", row, row + k)); row += k
        # principal nets only: there planarity too holds for a crushed quad (orthogonal nets: as before)
        if w.corner_floor > 0 and self.target == "principal":
            r, g = _corner_floor_block(X, F, self.corner_start, w.corner_floor_share, w.corner_floor)
            corners = np.stack([np.roll(F, 1, axis=1), F, np.roll(F, -1, axis=1)], axis=2).reshape(-1, 3)
            rr = np.broadcast_to((row + np.arange(len(r)))[:, None, None], g.shape)
            rows.append(rr.ravel()); cols.append((3 * corners[:, :, None] + np.arange(3)).ravel())
            vals.append(g.ravel()); res.append(r)
            names.append(("corner_floor", row, row + len(r))); row += len(r)
        r = np.concatenate(res)
        J = None
        if jacobian:
            J = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(row, 3 * n)).tocsr()
        return r, J, names


def optimize_net(mesh: QuadMesh, reference: Reference, *, target: str = "orthogonal", iterations: int = 30,
                 weights: NetWeights = NetWeights(), fixed: np.ndarray | None = None, tol: float = 1e-8,
                 rel_tol: float = 1e-3, progress=None) -> tuple[QuadMesh, list[dict]]:
    """Return (optimised mesh, history: rms residual per block and iteration).

    Levenberg-Marquardt on the stacked residuals (a step is kept only when it lowers the
    energy at the current fairness weight). ``fixed``: optional (n,) bool of pinned vertices.
    """
    if target not in TARGETS:
        raise DesignError(f"unknown net target {target!r}; expected one of {', '.join(TARGETS)}")
    problem = _Problem(mesh, reference, target, weights)
    X = np.array(mesh.vertices, dtype=float)
    n = len(X)
    free = None if fixed is None else np.flatnonzero(~np.repeat(np.asarray(fixed, bool), 3))
    w_fair = weights.fairness
    mu = weights.damping ** 2
    history = []
    for it in range(iterations):
        r, J, names = problem.evaluate(X, w_fair)
        energy = float(r @ r)
        entry = {name: float(np.sqrt(np.mean(r[s:t] ** 2))) if t > s else 0.0 for name, s, t in names}
        entry.update(iteration=it, energy=energy, damping=mu)
        history.append(entry)
        if progress is not None:
            progress(entry)
        JtJ = (J.T @ J).tocsc()
        g = J.T @ r
        diag = JtJ.diagonal()
        step = None
        for _ in range(12):
            H = JtJ + identity(3 * n, format="csc").multiply(mu * np.maximum(diag, 1e-12 * diag.max()))
            if free is None:
                s = spd_solve(H.tocsc(), -g)
            else:
                s = np.zeros(3 * n)
                s[free] = spd_solve(H.tocsc()[free][:, free], -g[free])
            trial = X + s.reshape(-1, 3)
            r_trial, _, _ = problem.evaluate(trial, w_fair, jacobian=False)
            if float(r_trial @ r_trial) < energy:
                step = s
                mu = max(mu / 3.0, 1e-12)
                break
            mu *= 4.0
        if step is None:
            break
        X = X + step.reshape(-1, 3)
        at_floor = w_fair <= weights.fairness_min
        w_fair = max(w_fair * weights.fairness_decay, weights.fairness_min)
        if np.abs(step).max() < tol * problem.ell:
            break
        # with the fairness weight at its floor the objective is fixed: stop when it stalls
        if at_floor and len(history) >= 2 and history[-2]["energy"] - energy < rel_tol * history[-2]["energy"]:
            break
    return mesh.with_vertices(X), history
