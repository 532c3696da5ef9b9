"""Cross fields (4-direction fields) on a triangle surface: principal, ARAP-distortion, guide.

A cross field is stored per face as the complex number ``u = exp(4 i theta)`` in the face's
tangent frame (:attr:`TriSurface.face_frames`), so the four directions theta + k pi/2 are one
value. Fields are made by the globally smoothest-field method of Knoeppel et al. 2013 with a
soft alignment term: minimise

    sum_edges w_e |u_f - r_fg u_g|^2  +  lam sum_faces a_f |u_f - c_f|^2

(one sparse Hermitian solve), where r_fg is the discrete Levi-Civita transport across the
edge and c_f, a_f the target and its confidence (curvature anisotropy |k1 - k2|, ARAP
anisotropy sigma1/sigma2 - 1, or a constant for a guide). Where the target is weak (umbilics,
isometric regions) the field is as smooth as possible, nudged to a fallback guide direction.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._arrays import frozen_array
from ..errors import DesignError
from ..linalg import spd_factor
from ..mesh.arap import face_jacobians, surface_arap
from ..mesh.trisurface import TriSurface
from scipy.sparse import coo_matrix
from scipy.sparse import diags
from scipy.sparse.csgraph import breadth_first_order, connected_components

FIELDS = ("principal", "arap", "guide")
#: ARAP iterations of the map whose distortion directions make the "arap" field
FIELD_ARAP_ITERATIONS = 30


# ---- curvature ---------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class CurvatureTensor:
    """Per-face shape operator in the face frame: S = [[a, b], [b, c]] (1/length)."""

    surface: TriSurface
    abc: np.ndarray   # (m, 3)

    @cached_property
    def principal(self):
        """(k1 (m,), k2 (m,), d1 (m,3)): k1 >= k2 and d1 the unit 3D direction of k1."""
        a, b, c = self.abc.T
        mean = 0.5 * (a + c)
        rad = np.sqrt((0.5 * (a - c)) ** 2 + b**2)
        k1, k2 = mean + rad, mean - rad
        phi = 0.5 * np.arctan2(2 * b, a - c)
        frames = self.surface.face_frames
        d1 = np.cos(phi)[:, None] * frames[:, 0] + np.sin(phi)[:, None] * frames[:, 1]
        return frozen_array(k1), frozen_array(k2), frozen_array(d1)

    def second_form(self, x: np.ndarray, y: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """II(x, y) at the given faces for 3D tangent vectors x, y (k, 3)."""
        fr = self.surface.face_frames[faces]
        x1, x2 = (x * fr[:, 0]).sum(1), (x * fr[:, 1]).sum(1)
        y1, y2 = (y * fr[:, 0]).sum(1), (y * fr[:, 1]).sum(1)
        a, b, c = self.abc[faces].T
        return a * x1 * y1 + b * (x1 * y2 + x2 * y1) + c * x2 * y2


def curvature_tensor(surface: TriSurface, smoothing: int = 2) -> CurvatureTensor:
    """Per-face shape operator (Rusinkiewicz 2004 fit of normal differences).

    Then ``smoothing`` rounds of area-weighted averaging over vertex-neighbouring faces (in 3D
    tensor form, so frames do not matter). Noisy scans want more smoothing.
    """
    V, F = surface.vertices, surface.faces
    N = surface.vertex_normals
    fr = surface.face_frames
    rows = []
    rhs = []
    for k in range(3):
        i, j = F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        e = V[j] - V[i]
        dn = N[j] - N[i]
        eu, ev = (e * fr[:, 0]).sum(1), (e * fr[:, 1]).sum(1)
        du, dv = (dn * fr[:, 0]).sum(1), (dn * fr[:, 1]).sum(1)
        # S [eu, ev] = [du, dv]: [eu ev 0; 0 eu ev] [a b c]^T
        rows += [np.stack([eu, ev, np.zeros_like(eu)], 1), np.stack([np.zeros_like(eu), eu, ev], 1)]
        rhs += [du, dv]
    A = np.stack(rows, axis=1)            # (m, 6, 3)
    r = np.stack(rhs, axis=1)             # (m, 6)
    AtA = np.einsum("mki,mkj->mij", A, A) + 1e-12 * np.eye(3)
    abc = np.linalg.solve(AtA, np.einsum("mki,mk->mi", A, r)[..., None])[..., 0]
    if smoothing > 0:
        # tensor in 3D: T = a e1e1 + b (e1e2 + e2e1) + c e2e2
        e1, e2 = fr[:, 0], fr[:, 1]
        T = (abc[:, 0, None, None] * e1[:, :, None] * e1[:, None, :]
             + abc[:, 1, None, None] * (e1[:, :, None] * e2[:, None, :] + e2[:, :, None] * e1[:, None, :])
             + abc[:, 2, None, None] * e2[:, :, None] * e2[:, None, :]).reshape(-1, 9)
        m = surface.n_faces
        inc = coo_matrix((np.ones(3 * m), (np.repeat(np.arange(m), 3), F.ravel())), shape=(m, surface.n_vertices)).tocsr()
        W = (inc @ inc.T).tocsr()
        W = W.multiply(surface.face_areas[None, :]).tocsr()
        norm = np.asarray(W.sum(axis=1)).ravel()
        for _ in range(smoothing):
            T = (W @ T) / norm[:, None]
        T = T.reshape(-1, 3, 3)
        abc = np.stack([np.einsum("mi,mij,mj->m", e1, T, e1), np.einsum("mi,mij,mj->m", e1, T, e2),
                        np.einsum("mi,mij,mj->m", e2, T, e2)], axis=1)
    return CurvatureTensor(surface, frozen_array(abc))


# ---- cross field -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class CrossField:
    """A cross field: per face u = exp(4 i theta) in the face frame (|u| = 1)."""

    surface: TriSurface
    u: np.ndarray              # (m,) complex
    kind: str = "guide"

    @cached_property
    def theta(self) -> np.ndarray:
        return frozen_array(np.angle(self.u) / 4.0)

    def directions(self, theta: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(X, Y) (m, 3): the unit direction at angle theta and its 90-degree rotation n x X.

        theta defaults to the representative.
        """
        t = self.theta if theta is None else theta
        fr = self.surface.face_frames
        X = np.cos(t)[:, None] * fr[:, 0] + np.sin(t)[:, None] * fr[:, 1]
        Y = np.cross(self.surface.face_normals, X)
        return X, Y

    @cached_property
    def singularities(self) -> tuple[np.ndarray, np.ndarray]:
        """(vertices (s,), indices (s,) in quarter turns) of the interior singular vertices."""
        idx = vertex_indices(self.surface, self.u)
        s = np.flatnonzero(idx != 0)
        return frozen_array(s), frozen_array(idx[s])


def edge_transport(surface: TriSurface):
    """(inner (k,) edge ids, f (k,), g (k,), alpha_f, alpha_g).

    The angles of each interior edge's direction in the frames of its two faces (f runs the
    edge forwards).
    """
    ef = surface.edge_faces
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    f, g = ef[inner, 0], ef[inner, 1]
    e = surface.vertices[surface.edges[inner, 1]] - surface.vertices[surface.edges[inner, 0]]
    fr = surface.face_frames
    alpha_f = np.arctan2((e * fr[f, 1]).sum(1), (e * fr[f, 0]).sum(1))
    alpha_g = np.arctan2((e * fr[g, 1]).sum(1), (e * fr[g, 0]).sum(1))
    return inner, f, g, alpha_f, alpha_g


def smoothest_field(surface: TriSurface, target: np.ndarray, confidence: np.ndarray, *,
                    alignment: float = 1.0, fallback: np.ndarray | None = None,
                    fallback_weight: float = 1e-3, blocked_edges: np.ndarray | None = None) -> np.ndarray:
    """Solve for u (m,) complex, |u| = 1 after normalisation (see the module docstring).

    target (m,) complex 4th-power directions, confidence (m,) >= 0 (dimensionless, ~1 where sure).
    ``blocked_edges``: interior edge mask (over surface.edges) across which no smoothness acts.
    """
    m = surface.n_faces
    inner, f, g, af, ag = edge_transport(surface)
    if blocked_edges is not None:
        keep = ~np.asarray(blocked_edges)[inner]
        inner, f, g, af, ag = inner[keep], f[keep], g[keep], af[keep], ag[keep]
    r = np.exp(4j * (af - ag))         # u_f ~ r u_g
    areas = surface.face_areas
    w = surface.edge_lengths[inner] ** 2 / (areas[f] + areas[g])
    L = coo_matrix((np.concatenate([w, w, -w * r, -w * np.conj(r)]),
                    (np.concatenate([f, g, f, g]), np.concatenate([f, g, g, f]))), shape=(m, m)).tocsc()
    rel_area = areas / areas.mean()
    a = alignment * rel_area * np.asarray(confidence, float)
    c = np.asarray(target, complex)
    if fallback is not None:
        a_fb = fallback_weight * rel_area
        c = (a * c + a_fb * fallback) / np.maximum(a + a_fb, 1e-300)
        a = a + a_fb
    u = spd_factor(L + diags(a + 1e-12))(a * c)
    mag = np.abs(u)
    if not np.isfinite(u).all() or (mag <= 1e-300).any():
        raise DesignError(f"{surface.source}: the cross field is undefined (no direction information)")
    return u / mag


def tangent_power4(surface: TriSurface, directions: np.ndarray) -> np.ndarray:
    """exp(4 i theta) of 3D directions (m, 3) projected to the face frames."""
    fr = surface.face_frames
    x, y = (directions * fr[:, 0]).sum(1), (directions * fr[:, 1]).sum(1)
    return np.exp(4j * np.arctan2(y, x))


def default_guide(surface: TriSurface) -> np.ndarray:
    """The surface's largest principal axis (PCA of the vertices), a fallback guide vector."""
    x = surface.vertices - surface.vertices.mean(axis=0)
    _, _, vt = np.linalg.svd(x, full_matrices=False)
    return vt[0]


def guide_field(surface: TriSurface, guide=None) -> CrossField:
    """The cross field containing the projection of a 3D guide vector (default: PCA axis).

    Smoothed where the projection degenerates (guide parallel to the normal).
    """
    g = default_guide(surface) if guide is None else np.asarray(guide, float)
    if g.shape != (3,) or not np.isfinite(g).all() or np.linalg.norm(g) == 0:
        raise DesignError(f"guide vector must be 3 finite numbers, not all zero; got {guide!r}")
    g = g / np.linalg.norm(g)
    n = surface.face_normals
    tangential = g[None, :] - (n @ g)[:, None] * n
    conf = np.linalg.norm(tangential, axis=1) ** 2
    u = smoothest_field(surface, tangent_power4(surface, tangential), conf, alignment=10.0)
    return CrossField(surface, frozen_array(u), "guide")


def principal_field(surface: TriSurface, *, smoothing: int = 2, alignment: float = 1.0) -> CrossField:
    """Cross field along the principal curvature directions; smooth through umbilic regions."""
    k1, k2, d1 = curvature_tensor(surface, smoothing).principal
    # dimensionless anisotropy: ~0 at umbilics (sphere) and on flat parts, ~1 on cylinders
    kappa = np.maximum(np.abs(k1), np.abs(k2))
    conf = np.clip((k1 - k2) / (kappa + 1.0 / surface.bbox_diagonal), 0.0, 1.0) ** 2
    fallback = _projected_guide(surface, default_guide(surface))
    u = smoothest_field(surface, tangent_power4(surface, d1), conf, alignment=alignment, fallback=fallback)
    return CrossField(surface, frozen_array(u), "principal")


def arap_field(surface: TriSurface, *, uv: np.ndarray | None = None, alignment: float = 1.0) -> CrossField:
    """Cross field along the principal distortion directions of an ARAP map to the plane (Fig. 14)."""
    if uv is None:
        uv = surface_arap(surface, FIELD_ARAP_ITERATIONS)
    J = face_jacobians(surface.vertices, surface.faces, uv)
    U, S, Vt = np.linalg.svd(J)
    v1 = Vt[:, 0, :]                                   # right singular vector of sigma1, face frame
    fr = surface.face_frames
    d1 = v1[:, 0, None] * fr[:, 0] + v1[:, 1, None] * fr[:, 1]
    # dimensionless anisotropy of the distortion, ~1 where sigma1/sigma2 >= 1.5
    conf = np.clip((S[:, 0] / np.maximum(S[:, 1], 1e-12) - 1.0) / 0.5, 0.0, 1.0) ** 2
    fallback = _projected_guide(surface, default_guide(surface))
    u = smoothest_field(surface, tangent_power4(surface, d1), conf, alignment=alignment, fallback=fallback)
    return CrossField(surface, frozen_array(u), "arap")


def _projected_guide(surface, g):
    n = surface.face_normals
    t = g[None, :] - (n @ g)[:, None] * n
    bad = np.linalg.norm(t, axis=1) < 1e-6
    t[bad] = surface.face_frames[bad, 0]
    return tangent_power4(surface, t)


def make_field(surface: TriSurface, kind: str, *, guide=None, smoothing: int = 2) -> CrossField:
    kind = kind.lower()
    if kind == "principal":
        return principal_field(surface, smoothing=smoothing)
    if kind == "arap":
        return arap_field(surface)
    if kind == "guide":
        return guide_field(surface, guide)
    raise DesignError(f"unknown field {kind!r}; expected one of {', '.join(FIELDS)}")


# ---- singularities and combing -------------------------------------------------------------------
def vertex_indices(surface: TriSurface, u: np.ndarray) -> np.ndarray:
    """(n,) index of the cross field at every vertex in quarter turns (0 at boundary vertices)."""
    inner, f, g, af, ag = edge_transport(surface)
    # jump of the field from f to g relative to transport (4th-power angles)
    d = np.angle(u[g] * np.conj(u[f]) * np.exp(-4j * (ag - af)))
    total = np.zeros(surface.n_vertices)
    e = surface.edges[inner]
    np.add.at(total, e[:, 0], -d)
    np.add.at(total, e[:, 1], d)
    idx = np.rint((total + 4 * surface.angle_defect) / (2 * np.pi)).astype(np.int64)
    idx[surface.boundary_vertices] = 0
    return idx


def comb(surface: TriSurface, field: CrossField, blocked_edges: np.ndarray | None = None) -> np.ndarray:
    """(m,) combed angles phi_f = theta_f + k_f pi/2.

    Consistent across every edge of a BFS spanning tree of the faces that does not cross
    ``blocked_edges``. On a disk free of singularities (after cutting through them) every
    interior edge is then consistent.
    """
    m = surface.n_faces
    inner, f, g, af, ag = edge_transport(surface)
    if blocked_edges is not None:
        keep = ~np.asarray(blocked_edges)[inner]
        inner, f, g, af, ag = inner[keep], f[keep], g[keep], af[keep], ag[keep]
    theta = field.theta
    # d: quarter turns to add when going f -> g: phi_g ~ phi_f + (ag - af)
    d_fg = np.rint((theta[f] - theta[g] + ag - af) / (0.5 * np.pi)).astype(np.int64)
    adj = coo_matrix((np.arange(1, len(f) + 1), (f, g)), shape=(m, m)).tocsr()
    sym = (adj + adj.T).tocsr()
    k = np.zeros(m, dtype=np.int64)
    ncomp, labels = connected_components(sym, directed=False)
    for comp in range(ncomp):
        root = int(np.flatnonzero(labels == comp)[0])
        order, pred = breadth_first_order(sym, root, directed=False, return_predecessors=True)
        child = order[1:]
        parent = pred[child]
        fwd = np.asarray(adj[parent, child]).ravel()       # 1-based edge id when parent runs as f
        bwd = np.asarray(adj[child, parent]).ravel()
        step = np.where(fwd > 0, d_fg[np.maximum(fwd - 1, 0)], -d_fg[np.maximum(bwd - 1, 0)])
        up = np.arange(m)
        up[child] = parent
        value = np.zeros(m, dtype=np.int64)
        value[child] = step
        k[order] = _tree_prefix_sum(up, value, root)[order]
    return theta + 0.5 * np.pi * k


def _tree_prefix_sum(up: np.ndarray, value: np.ndarray, root: int) -> np.ndarray:
    """Sum of ``value`` along the path from each node to ``root`` (up[root] == root, value[root] == 0).

    By pointer jumping: O(log depth) vectorised passes.
    """
    up = up.copy()
    acc = value.copy()
    while not (up[up] == up).all():
        acc = acc + acc[up] * (up != np.arange(len(up)))
        up = up[up]
    return acc
