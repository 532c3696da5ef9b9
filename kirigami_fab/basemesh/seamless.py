"""Seamless parametrisation of a surface cut open to a disk (the idea of MIQ, Bommes et al. 2009).

The surface is cut through the singularities of the cross field (and its handles), so the
field combs to a frame (X, Y) per face. Across every seam of the cut the two charts differ by
a rotation by a multiple of 90 degrees, known from the combed frames, and a translation t that
is one unknown per seam *arc* (a maximal run of seam edges with one rotation):

    uv[to copy] = R^s uv[from copy] + t_arc        for every vertex pair across the arc.

With t integer and the singularities (cones) on lattice points, the integer lattice of one
chart continues into the next, so the lattice's quads close across the seams (extract.py
traces them): the quad mesh is watertight and the singularities become irregular vertices.
The energy is that of param.py (``aligned_energy``); the constraints are imposed by a stiff penalty (the system
stays SPD, one sparse Cholesky per solve); the integer variables are rounded greedily, the one
nearest an integer first, re-solving after each rounding (as MIQ does).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import frozen_array
from ..linalg import spd_factor
from ..mesh.trisurface import TriSurface
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.sparse import block_diag, diags
from .param import aligned_energy

# R^s: rotation by s quarter turns (counter-clockwise in the (u, v) plane)
ROTATIONS = np.array([[[1, 0], [0, 1]], [[0, -1], [1, 0]], [[-1, 0], [0, -1]], [[0, 1], [-1, 0]]], dtype=np.int64)
LATTICE_OFFSETS = ((0.5, 0.5), (0.0, 0.0))   # the only offsets under which every transition maps the lattice to itself


@dataclass(frozen=True, eq=False)
class Seams:
    """The seams of a disk cut from ``surface`` (the uncut surface, same faces).

    Arcs: ``rotation`` (A,) quarter turns. Vertex pairs across arcs: ``pair_from``, ``pair_to``
    (P,) disk vertices and ``pair_arc`` (P,). Per face corner k (the edge opposite corner k):
    ``across`` (m, 3) the face across it in the uncut surface (-1 on the boundary) and
    ``corner_arc`` (m, 3) the arc crossed (-1: none) and ``corner_forward`` whether the crossing
    goes from the arc's from side to its to side.
    """

    rotation: np.ndarray
    pair_from: np.ndarray
    pair_to: np.ndarray
    pair_arc: np.ndarray
    across: np.ndarray
    corner_arc: np.ndarray
    corner_forward: np.ndarray
    seam_edges: np.ndarray            # (k,) edge ids of the uncut surface that are seams
    edge_arc: np.ndarray              # (k,) the arc of each

    @property
    def n_arcs(self) -> int:
        return len(self.rotation)

    def opened(self, arcs: np.ndarray) -> Seams:
        """These seams with the arcs in the mask ``arcs`` (A,) left open.

        No transition across them (a slit, as a boundary); the other arcs keep their numbers.
        """
        arcs = np.asarray(arcs, bool)
        keep = ~arcs[self.pair_arc]
        hit = self.corner_arc >= 0
        cut = np.zeros_like(hit)
        cut[hit] = arcs[self.corner_arc[hit]]
        return Seams(self.rotation, frozen_array(self.pair_from[keep]), frozen_array(self.pair_to[keep]),
                     frozen_array(self.pair_arc[keep]), frozen_array(np.where(cut, -1, self.across)),
                     frozen_array(np.where(cut, -1, self.corner_arc)), self.corner_forward, self.seam_edges,
                     self.edge_arc)


def _corner_copies(surface: TriSurface, disk_faces: np.ndarray, faces: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Disk copy of uncut vertex ``vertices[i]`` in face ``faces[i]``."""
    k = np.argmax(surface.faces[faces] == vertices[:, None], axis=1)
    return disk_faces[faces, k]


def find_seams(surface: TriSurface, disk_faces: np.ndarray, X: np.ndarray, Y: np.ndarray) -> Seams:
    """The seams of the disk ``disk_faces`` and their rotations from the combed frames (X, Y) (m, 3).

    ``disk_faces`` are the faces of ``surface`` with vertices renumbered by the cut.
    """
    disk_faces = np.asarray(disk_faces)
    ef = surface.edge_faces
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    f, g = ef[inner, 0], ef[inner, 1]
    a, b = surface.edges[inner, 0], surface.edges[inner, 1]
    fa, ga = _corner_copies(surface, disk_faces, f, a), _corner_copies(surface, disk_faces, g, a)
    fb, gb = _corner_copies(surface, disk_faces, f, b), _corner_copies(surface, disk_faces, g, b)
    seam = (fa != ga) | (fb != gb)
    e, f, g, a, b, fa, ga, fb, gb = (x[seam] for x in (inner, f, g, a, b, fa, ga, fb, gb))
    k = len(e)
    # rotation: the edge vector in g's chart is R^s times the one in f's chart
    E = surface.vertices[b] - surface.vertices[a]
    ang_f = np.arctan2((E * Y[f]).sum(1), (E * X[f]).sum(1))
    ang_g = np.arctan2((E * Y[g]).sum(1), (E * X[g]).sum(1))
    s = np.mod(np.rint((ang_g - ang_f) / (0.5 * np.pi)).astype(np.int64), 4)
    # arcs: seam edges linked through the copy pairs they share, as a doubled graph whose node
    # 2i + o is edge i read forwards (o = 0: f -> g) or backwards; mirrored arcs come in pairs
    rec_edge = np.r_[np.arange(k), np.arange(k)]
    rec_x, rec_y = np.r_[fa, fb], np.r_[ga, gb]
    open_ = rec_x != rec_y                              # slit tips have a single copy
    rec_edge, rec_x, rec_y = rec_edge[open_], rec_x[open_], rec_y[open_]
    n_disk = int(disk_faces.max()) + 1
    key = np.minimum(rec_x, rec_y) * n_disk + np.maximum(rec_x, rec_y)
    order = np.argsort(key, kind="stable")
    key, rec_edge, rec_x = key[order], rec_edge[order], rec_x[order]
    twin = np.flatnonzero(key[1:] == key[:-1])
    i, j = rec_edge[twin], rec_edge[twin + 1]
    same = rec_x[twin] == rec_x[twin + 1]
    compatible = np.where(same, s[i] == s[j], s[i] == np.mod(-s[j], 4))
    i, j, same = i[compatible], j[compatible], same[compatible]
    oj = np.where(same, 0, 1)
    rows = np.r_[2 * i, 2 * i + 1]
    cols = np.r_[2 * j + oj, 2 * j + 1 - oj]
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * k, 2 * k))
    _, label = connected_components(graph, directed=False)
    canonical = np.minimum(label[0::2], label[1::2])
    backwards = label[0::2] != canonical
    _, arc = np.unique(canonical, return_inverse=True)
    frm_face = np.where(backwards, g, f)
    s_or = np.where(backwards, np.mod(-s, 4), s)
    rotation = np.zeros(arc.max() + 1 if k else 0, dtype=np.int64)
    rotation[arc] = s_or
    from_a, to_a = np.where(backwards, ga, fa), np.where(backwards, fa, ga)
    from_b, to_b = np.where(backwards, gb, fb), np.where(backwards, fb, gb)
    pairs = np.unique(np.column_stack([np.r_[arc, arc], np.r_[from_a, from_b], np.r_[to_a, to_b]]), axis=0)
    # per face corner: the face across and the arc crossed
    m = surface.n_faces
    across = np.full((m, 3), -1, dtype=np.int64)
    corner_arc = np.full((m, 3), -1, dtype=np.int64)
    corner_forward = np.zeros((m, 3), dtype=bool)
    he_edge = surface.halfedge_edge.reshape(m, 3)           # halfedge k runs corner k -> k+1
    opposite_edge = np.roll(he_edge, -1, axis=1)             # edge opposite corner k: corners k+1 -> k+2
    other = np.where(ef[opposite_edge, 0] == np.arange(m)[:, None], ef[opposite_edge, 1], ef[opposite_edge, 0])
    across[:] = other
    seam_of_edge = np.full(len(surface.edges), -1, dtype=np.int64)
    seam_of_edge[e] = np.arange(k)
    sk = seam_of_edge[opposite_edge]
    hit = sk >= 0
    corner_arc[hit] = arc[sk[hit]]
    corner_forward[hit] = frm_face[sk[hit]] == np.nonzero(hit)[0]
    return Seams(frozen_array(rotation), frozen_array(pairs[:, 1]), frozen_array(pairs[:, 2]),
                 frozen_array(pairs[:, 0]), frozen_array(across), frozen_array(corner_arc),
                 frozen_array(corner_forward), frozen_array(e), frozen_array(arc))


@dataclass(frozen=True, eq=False)
class SeamlessMap:
    uv: np.ndarray                # (n, 2) per disk vertex, lattice units
    translation: np.ndarray       # (A, 2) integer translation per arc
    seams: Seams
    offset: tuple                 # the lattice is Z^2 + offset
    seam_residual: float          # max |uv_to - R uv_from - t| (lattice units)
    cone_residual: float          # max distance of a cone from its lattice point


def checkerboard_parity(rotation: np.ndarray, offset) -> np.ndarray:
    """(A,) the parity t_u + t_v (mod 2) a translation needs to keep the cells' checkerboard colours.

    Cell centres are Z^2 + offset + (1/2, 1/2), coloured by the parity of their sum.
    A cell centre c goes to R c + t; with c = o + h + k (h = (1/2, 1/2), k integer) that is
    o + h + R k + m, m = R (o + h) + t - (o + h), and the colour changes by the parity of m's sum
    (R k keeps the parity of k's sum). So t_u + t_v must have the parity of the sum of
    (o + h) - R (o + h).
    """
    centre = np.asarray(offset, float) + 0.5
    moved = np.einsum("acd,d->ac", ROTATIONS[np.asarray(rotation, dtype=np.int64)], centre)
    return np.mod(np.rint((centre - moved).sum(axis=1)).astype(np.int64), 2)


def _nearest_with_parity(values: np.ndarray, parity: int) -> np.ndarray:
    """The integer pair nearest ``values`` (2,) whose sum has ``parity``."""
    r = np.rint(values)
    if int(r.sum() - parity) % 2:
        k = int(np.argmax(np.abs(values - r)))
        r[k] += 1.0 if values[k] >= r[k] else -1.0
    return r


def seamless_parametrization(disk: TriSurface, X: np.ndarray, Y: np.ndarray, seams: Seams, scale: float, *,
                             cones=(), offset=(0.5, 0.5), beta: float = 20.0, stiffness: float = 1e7,
                             checkerboard: bool = False) -> SeamlessMap:
    """(u, v) in lattice units (scale lattice cells per unit length) with grad u ~ X, grad v ~ Y.

    Seamless across ``seams`` with integer translations and the ``cones`` (disk vertices) on
    lattice points Z^2 + offset. ``checkerboard``: every translation keeps the checkerboard
    colours of the cells (:func:`checkerboard_parity`), so the quads can be 2-coloured across
    the seams (CB and C kirigami).
    """
    n = disk.n_vertices
    A = seams.n_arcs
    Mu, Mv, bu, bv = aligned_energy(disk, X, Y, beta)
    N = 2 * n + 2 * A
    H = block_diag([Mu, Mv, coo_matrix((2 * A, 2 * A))]).tocsr()
    rhs = np.r_[bu, bv, np.zeros(2 * A)] * scale
    w = stiffness * Mu.diagonal().mean()
    # seam rows: uv[to, c] - sum_d R[c, d] uv[from, d] - t[arc, c]
    P = len(seams.pair_arc)
    R = ROTATIONS[seams.rotation[seams.pair_arc]]            # (P, 2, 2)
    rows, cols, vals = [], [], []
    for c in range(2):
        r = 2 * np.arange(P) + c
        rows += [r, r, r, r]
        cols += [c * n + seams.pair_to, seams.pair_from, n + seams.pair_from, 2 * n + 2 * seams.pair_arc + c]
        vals += [np.ones(P), -R[:, c, 0], -R[:, c, 1], -np.ones(P)]
    C = coo_matrix((np.concatenate(vals).astype(float), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(2 * P, N)).tocsr()
    base = (H + w * (C.T @ C) + diags(np.full(N, 1e-9 * w / stiffness))).tocsr()
    fixed_index = []
    fixed_value = []
    off = np.asarray(offset, float)

    def solve():
        d = np.zeros(N)
        b = rhs.copy()
        if fixed_index:
            idx = np.concatenate(fixed_index)
            val = np.concatenate(fixed_value)
            np.add.at(d, idx, w)
            np.add.at(b, idx, w * val)
        return spd_factor((base + diags(d)).tocsc())(b)

    # integer variables: the cones (both coordinates of one copy, on Z^2 + offset), then the
    # translations; rounded one at a time, the nearest an integer first, re-solving after each
    # (so each rounding sees the ones before it: joint constraints such as the loop around a
    # branch of the cut stay feasible). Ones already integer are fixed together.
    cones = np.unique(np.asarray(cones, dtype=np.int64))
    arcs = np.unique(seams.pair_arc)                                                  # opened arcs: none
    groups = [np.array([c, n + c]) for c in cones]
    nearest = [lambda v: np.rint(v - off) + off for _ in cones]
    if checkerboard:
        # both coordinates of a translation at once, on the coset of the lattice that keeps the colours
        parity = checkerboard_parity(seams.rotation, offset)
        groups += [2 * n + 2 * a + np.arange(2) for a in arcs]
        nearest += [lambda v, p=int(parity[a]): _nearest_with_parity(v, p) for a in arcs]
    else:
        t_vars = 2 * n + (2 * arcs[:, None] + np.arange(2)).ravel()
        groups += [np.array([i]) for i in t_vars]
        nearest += [np.rint for _ in t_vars]
    free = list(range(len(groups)))
    x = solve()
    while free:
        # cones before translations: a translation rounded first could force a cone off the lattice
        stage = [g for g in free if g < len(cones)] or free
        dist = np.array([np.abs(x[groups[g]] - nearest[g](x[groups[g]])).max() for g in stage])
        settled = [g for g, d in zip(stage, dist, strict=True) if d < 1e-6]
        chosen = settled if settled else [stage[int(np.argmin(dist))]]
        for g in chosen:
            fixed_index.append(groups[g])
            fixed_value.append(nearest[g](x[groups[g]]))
        free = [g for g in free if g not in chosen]
        x = solve()
    uv = np.column_stack([x[:n], x[n:2 * n]])
    t = np.rint(x[2 * n:]).reshape(A, 2)
    res = uv[seams.pair_to] - np.einsum("pcd,pd->pc", R, uv[seams.pair_from]) - t[seams.pair_arc] if P else np.zeros((0, 2))
    seam_residual = float(np.abs(res).max()) if P else 0.0
    cone_residual = float(np.abs(uv[cones] - (np.rint(uv[cones] - off) + off)).max()) if len(cones) else 0.0
    return SeamlessMap(frozen_array(uv), frozen_array(t.astype(np.int64)), seams, tuple(offset),
                       seam_residual, cone_residual)
