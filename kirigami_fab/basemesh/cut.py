"""Cutting a triangle surface open to a disk (paper Figs. 12 and 22).

A cut is a set of edges; :func:`split_along_edges` duplicates the vertices along it. The cut
graph is built from

- the handles (genus > 0): tree-cotree generators (Eppstein 2003), pruned of dangling edges;
- extra boundary loops (annuli, ...): shortest paths joining them to the first loop;
- closed genus-0 surfaces: a seed vertex (the most curved point) the other cuts grow from;
- terminals (cross-field singularities): shortest paths to the boundary-or-cut so far;
- low distortion (optional): while the ARAP map to the plane of the disk expands more than
  ``max_distortion`` (p99 of sigma1 over p1 of sigma2, i.e. the expansion the boxes must take
  up after scaling the sheet so nothing shrinks), cut from the boundary to the most
  compressed point -- where the Gauss curvature sits -- and keep the cut when it helps.

Paths are shortest paths on the edge graph (Dijkstra), so cuts are short, which keeps the
seam short in the kirigami.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import DesignError
from ..mesh.arap import ARAP_ITERATIONS, singular_values, surface_arap
from ..mesh.trisurface import TriSurface
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.sparse.csgraph import dijkstra
from scipy.sparse.csgraph import breadth_first_tree, minimum_spanning_tree


@dataclass(frozen=True, eq=False)
class CutSurface:
    """A surface cut open: ``surface`` (a disk) and ``origin`` (n',) its vertices' indices in the input."""

    surface: TriSurface
    origin: np.ndarray
    cut_edges: np.ndarray              # (e,) bool over the input's edges
    distortion_before: float = float("nan")
    distortion_after: float = float("nan")
    notes: tuple[str, ...] = field(default=())

    @property
    def n_cut_edges(self) -> int:
        return int(np.count_nonzero(self.cut_edges))


def split_along_edges(surface: TriSurface, cut: np.ndarray):
    """(TriSurface, origin): duplicate vertices so that ``cut`` (edge mask) edges become boundary."""
    cut = np.asarray(cut, bool)
    F = surface.faces
    m = surface.n_faces
    ef = surface.edge_faces
    join = np.flatnonzero((ef >= 0).all(axis=1) & ~cut)
    rows, cols = [], []
    for end in (0, 1):
        v = surface.edges[join, end]
        for side, out in ((0, rows), (1, cols)):
            f = ef[join, side]
            k = np.argmax(F[f] == v[:, None], axis=1)
            out.append(3 * f + k)
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    g = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * m, 3 * m))
    _, labels = connected_components(g, directed=False)
    # one new vertex per (original vertex, corner class); keep ordering stable
    corner_v = F.ravel()
    pairs, new_index = np.unique(np.column_stack([corner_v, labels]), axis=0, return_inverse=True)
    origin = pairs[:, 0]
    faces = new_index.reshape(-1, 3)
    out = TriSurface(surface.vertices[origin], faces, name=surface.name, source=surface.source)
    return out, origin


def _edge_graph(surface: TriSurface):

    e = surface.edges
    w = surface.edge_lengths
    n = surface.n_vertices
    return coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()


def _edge_ids(surface: TriSurface, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    e = surface.edges
    n = surface.n_vertices
    keys = e[:, 0] * n + e[:, 1]
    q = np.minimum(a, b) * n + np.maximum(a, b)
    return np.searchsorted(keys, q)


def shortest_path_to(surface: TriSurface, sources: np.ndarray, target, graph=None) -> np.ndarray:
    """Edge ids of a shortest path from ``target`` to the nearest vertex of ``sources`` (mask).

    ``target`` is a vertex, or several: the path starts at the nearest of them.
    """
    graph = _edge_graph(surface) if graph is None else graph
    targets = np.atleast_1d(np.asarray(target, dtype=np.int64))
    src = np.flatnonzero(sources)
    if len(src) == 0 or sources[targets].any():
        return np.zeros(0, dtype=np.int64)
    dist, pred, _ = dijkstra(graph, directed=False, indices=targets, return_predecessors=True, min_only=True)
    reach = np.isfinite(dist[src])
    if not reach.any():
        raise DesignError(f"{surface.source}: vertex {int(targets[0])} cannot be connected to the cut (separate component)")
    end = int(src[reach][np.argmin(dist[src][reach])])
    path = [end]
    while pred[path[-1]] >= 0:   # walk back along the predecessor tree (path length, not faces)
        path.append(int(pred[path[-1]]))
    path = np.asarray(path)
    return _edge_ids(surface, path[:-1], path[1:])


def _tree_cotree_generators(surface: TriSurface) -> np.ndarray:
    """Edge mask of the pruned complement of a dual spanning tree (the handle loops)."""
    m = surface.n_faces
    e = surface.edges
    # primal BFS tree T
    g = _edge_graph(surface)
    T = breadth_first_tree(g, 0, directed=False).tocoo()
    in_T = np.zeros(len(e), bool)
    in_T[_edge_ids(surface, T.row, T.col)] = True
    # dual spanning tree over the faces, across edges not in T
    ef = surface.edge_faces
    ok = (ef >= 0).all(axis=1) & ~in_T
    idx = np.flatnonzero(ok)
    D = coo_matrix((idx + 1.0, (ef[idx, 0], ef[idx, 1])), shape=(m, m))
    C = minimum_spanning_tree(D + D.T).tocoo()
    crossed = np.zeros(len(e), bool)
    crossed[(C.data - 1).astype(np.int64)] = True
    cut = ~crossed & ~surface.boundary_edges
    return _prune(surface, cut)


def _shortest_handle_loops(surface, max_roots: int = 400) -> np.ndarray:
    """Edge mask of 2g loops through one vertex cutting the handles.

    As short as the greedy homotopy basis makes them (Erickson & Whittlesey 2005): a
    shortest-path tree from the root, a dual spanning tree keeping the longest loops, the 2g
    edges left over close the shortest ones; the root with the shortest total. Closed surfaces
    only.

    Why: the unfolding of the cut-open surface. An arbitrary tree-cotree basis of the closed torus
    (R 80, r 30, 160 quads) ran one loop round a parallel at v = -37 deg and the other zig-zag; cut
    open, the ARAP map overlaps itself (47 face pairs) and B stalls. The shortest basis is a meridian
    and the inner equator (the geodesic of most negative curvature): B gets to Pl-Err 1.3e-3.
    """
    n, m = surface.n_vertices, surface.n_faces
    e = surface.edges
    w = surface.edge_lengths
    ef = surface.edge_faces
    graph = _edge_graph(surface)
    roots = np.arange(n) if n <= max_roots else np.linspace(0, n - 1, max_roots).astype(np.int64)
    dist, pred = dijkstra(graph, directed=False, indices=roots, return_predecessors=True)
    best = None
    for k, _root in enumerate(roots):
        d, p = dist[k], pred[k]
        in_tree = np.zeros(len(e), bool)
        child = np.flatnonzero(p >= 0)
        in_tree[_edge_ids(surface, child, p[child])] = True
        loop = d[e[:, 0]] + w + d[e[:, 1]]
        idx = np.flatnonzero(~in_tree)
        # maximum spanning tree of the dual across non-tree edges (weights must stay positive)
        weight = loop[idx].max() + 1.0 - loop[idx]
        D = coo_matrix((weight, (ef[idx, 0], ef[idx, 1])), shape=(m, m)).tocsr()
        C = minimum_spanning_tree(D + D.T).tocoo()
        # the edge each dual tree link crosses (two quads share at most one edge here)
        ids = coo_matrix((idx + 1.0, (ef[idx, 0], ef[idx, 1])), shape=(m, m)).tocsr()
        ids = ids + ids.T
        crossed = np.zeros(len(e), bool)
        crossed[(np.asarray(ids[C.row, C.col]).ravel() - 1).astype(np.int64)] = True
        left = np.flatnonzero(~in_tree & ~crossed)
        total = float(loop[left].sum())
        if best is None or total < best[0]:
            best = (total, left, p)
    _, left, p = best
    cut = np.zeros(len(e), bool)
    for j in left:
        cut[j] = True
        for v in e[j]:
            while p[v] >= 0:
                cut[_edge_ids(surface, np.array([v]), np.array([p[v]]))[0]] = True
                v = p[v]
    return cut


def _prune(surface: TriSurface, cut: np.ndarray, keep: np.ndarray | None = None) -> np.ndarray:
    """Remove dangling edges (ending in a degree-1 vertex that is not in ``keep``) repeatedly."""
    cut = cut.copy()
    e = surface.edges
    keep = np.zeros(surface.n_vertices, bool) if keep is None else keep
    while True:
        deg = np.bincount(e[cut].ravel(), minlength=surface.n_vertices)
        leaf = (deg == 1) & ~keep
        dangling = cut & (leaf[e[:, 0]] | leaf[e[:, 1]])
        if not dangling.any():
            return cut
        cut &= ~dangling


def cut_graph(surface: TriSurface, terminals=(), *, shortest_handles: bool = False) -> np.ndarray:
    """Edge mask of a cut that makes ``surface`` a disk and reaches every terminal vertex.

    With ``shortest_handles``, closed surfaces' handles are cut along :func:`_shortest_handle_loops`.
    """
    if surface.n_components != 1:
        count, label = connected_components(surface.face_adjacency_matrix, directed=False)
        areas = np.bincount(label, getattr(surface, "face_areas", np.ones(surface.n_faces)), minlength=count)
        shares = ", ".join(f"{100 * a:.0f} %" for a in sorted(areas / areas.sum(), reverse=True)[:4])
        raise DesignError(f"{surface.source}: the surface has {surface.n_components} separate pieces ({shares} of the "
                          "area); give one connected surface (one kirigami sheet per piece: export each on its own)")
    graph = _edge_graph(surface)
    e = surface.edges
    cut = np.zeros(len(e), bool)
    if surface.genus > 0:
        shortest = shortest_handles and not surface.boundary_edges.any()
        cut |= _shortest_handle_loops(surface) if shortest else _tree_cotree_generators(surface)
    # boundary loops: join every loop to the first
    b_edges = e[surface.boundary_edges]
    on_cut = np.zeros(surface.n_vertices, bool)
    if len(b_edges):
        verts, inv = np.unique(b_edges, return_inverse=True)
        from scipy.sparse import coo_matrix

        inv = inv.reshape(-1, 2)
        _, loop = connected_components(coo_matrix((np.ones(len(inv)), (inv[:, 0], inv[:, 1])),
                                                  shape=(len(verts), len(verts))), directed=False)
        on_cut[verts[loop == 0]] = True
        on_cut[e[cut].ravel()] = True
        for k in range(1, loop.max() + 1):
            # from the nearest vertex of the loop: a path from a fixed one could run along the loop
            path = shortest_path_to(surface, on_cut, verts[loop == k], graph)
            cut[path] = True
            on_cut[e[path].ravel()] = True
            on_cut[verts[loop == k]] = True
    else:
        on_cut[e[cut].ravel()] = True
    terminals = [int(t) for t in np.atleast_1d(np.asarray(terminals, dtype=np.int64))]
    if not on_cut.any():
        # closed genus 0: seed at the first terminal or the most curved vertex
        seed = terminals[0] if terminals else int(np.argmax(np.abs(surface.angle_defect)))
        on_cut[seed] = True
        if not terminals:
            # a single slit from the seed to the farthest vertex (the least that opens a sphere)
            from scipy.sparse.csgraph import dijkstra

            d = dijkstra(graph, directed=False, indices=[seed])[0]
            terminals = [int(np.argmax(np.where(np.isfinite(d), d, -1)))]
    # connect the terminals one by one to the boundary-or-cut so far
    for t in terminals:
        path = shortest_path_to(surface, on_cut, t, graph)
        cut[path] = True
        on_cut[e[path].ravel()] = True
        on_cut[t] = True
    return cut


def expansion(surface: TriSurface, uv: np.ndarray) -> float:
    """p99(sigma1) / p1(sigma2) of the map: the expansion the boxes must absorb."""
    s = singular_values(surface.vertices, surface.faces, uv)
    return float(np.percentile(s[:, 0], 99) / max(np.percentile(s[:, 1], 1), 1e-12))


def cut_to_disk(surface: TriSurface, terminals=(), *, max_distortion: float | None = None, max_cuts: int = 4,
                arap_iterations: int = ARAP_ITERATIONS) -> CutSurface:
    """Cut ``surface`` to a disk through ``terminals``; then add low-distortion cuts (module docstring)."""
    cut = cut_graph(surface, terminals) if (not surface.is_disk or len(np.atleast_1d(terminals))) else \
        np.zeros(len(surface.edges), bool)
    cut_surface, origin = split_along_edges(surface, cut)
    if not cut_surface.is_disk:
        raise DesignError(f"{surface.source}: could not cut the surface to a disk (Euler characteristic "
                          f"{cut_surface.euler_characteristic}, {cut_surface.n_boundary_loops} boundary loops after cutting)")
    notes = []
    before = after = float("nan")
    if max_distortion is not None:
        uv = surface_arap(cut_surface, arap_iterations)
        before = after = expansion(cut_surface, uv)
        graph = _edge_graph(surface)
        for _ in range(max_cuts):
            if after <= max_distortion:
                break
            s = singular_values(cut_surface.vertices, cut_surface.faces, uv)
            log_area = np.log(np.maximum(s[:, 0] * s[:, 1], 1e-12))
            per_vertex = np.zeros(cut_surface.n_vertices)
            count = np.zeros(cut_surface.n_vertices)
            for k in range(3):
                np.add.at(per_vertex, cut_surface.faces[:, k], log_area)
                np.add.at(count, cut_surface.faces[:, k], 1)
            per_vertex /= np.maximum(count, 1)
            on_cut = np.zeros(surface.n_vertices, bool)
            on_cut[origin[cut_surface.boundary_vertices]] = True
            candidates = np.where(cut_surface.boundary_vertices, np.inf, per_vertex)
            target = int(origin[np.argmin(candidates)])
            path = shortest_path_to(surface, on_cut, target, graph)
            trial_cut = cut.copy()
            trial_cut[path] = True
            trial_surface, trial_origin = split_along_edges(surface, trial_cut)
            if not trial_surface.is_disk:
                break
            trial_uv = surface_arap(trial_surface, arap_iterations)
            d = expansion(trial_surface, trial_uv)
            if d > 0.95 * after:
                notes.append(f"a cut to vertex {target} did not lower the expansion ({after:.2f} -> {d:.2f}); stopped")
                break
            notes.append(f"cut {len(path)} edges to vertex {target}: expansion {after:.2f} -> {d:.2f}")
            cut, cut_surface, origin, uv, after = trial_cut, trial_surface, trial_origin, trial_uv, d
    return CutSurface(cut_surface, origin, cut, before, after, tuple(notes))


def edge_polylines(edges: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, ...]:
    """The edge set ``edges[mask]`` as vertex polylines.

    Maximal chains between vertices of degree other than 2 (a closed loop without such
    vertex starts at its smallest vertex).
    """
    e = np.asarray(edges)[np.asarray(mask, bool)]
    if len(e) == 0:
        return ()
    n = int(e.max()) + 1
    deg = np.bincount(e.ravel(), minlength=n)
    # adjacency lists of the cut graph (its edges, not faces: small)
    nbrs: dict[int, list[int]] = {}
    for a, b in e.tolist():
        nbrs.setdefault(a, []).append(b)
        nbrs.setdefault(b, []).append(a)
    used = set()
    lines = []

    def walk(start, nxt):
        line = [start]
        prev, cur = start, nxt
        while True:
            used.add((min(prev, cur), max(prev, cur)))
            line.append(cur)
            if deg[cur] != 2 or cur == start:
                return line
            a, b = nbrs[cur]
            prev, cur = cur, (b if a == prev else a)

    for v in sorted(nbrs):
        if deg[v] != 2:
            for w in nbrs[v]:
                if (min(v, w), max(v, w)) not in used:
                    lines.append(walk(v, w))
    for v in sorted(nbrs):                     # loops through degree-2 vertices only
        for w in nbrs[v]:
            if (min(v, w), max(v, w)) not in used:
                lines.append(walk(v, w))
    return tuple(np.asarray(line, dtype=np.int64) for line in lines)
