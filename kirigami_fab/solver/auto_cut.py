"""Automatic cuts of distorted designs (paper 4.1.2, Fig. 12).

The boxes take up the expansion of the unfolding: scaled so that no cell shrinks, the flattening
of the base mesh expands its most stretched cells by ``expansion`` (:func:`unfolding_expansion`,
p99 of the largest stretch over p1 of the least). Beyond what boxes of sane height absorb
(``KindSpec.auto_cut_expansion``), the base mesh is cut open along mesh polylines: the cuts close
in M (closing pairs) and open in M-bar, as ``--cut`` does.

Which lines: the straight mesh lines through the inner vertices of the most extreme area
distortion (the most expanded and the most compressed; that is where the Gauss curvature
sits), either from the vertex to the boundary (a slit) or across the whole patch (boundary to
boundary, crossing no cut). Every candidate
is flattened again and the one with the least expansion whose flattening stays one-to-one is kept,
if it lowers the expansion by a tenth at least; then the next, up to ``max_cuts``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh.combinatorics import straight_line, vertex_ring
from ..mesh.quad_cuts import cut_base_mesh
from ..mesh.quadmesh import QuadMesh
from ..mesh.arap import singular_values
from .correspondence import _flatten
from .verify import flipped_faces, overlapping_pairs

#: the expansion beyond which the checkerboard kinds cut (KindSpec.auto_cut_expansion; docs/decisions.md)
AUTO_CUT_EXPANSION = 1.6
#: with automatic cuts the correspondence pushes back cells of B-bar shrinking below this share of
#: their flattened area: along such a cut (4)-(5) alone flip cells (docs/decisions.md, automatic cuts)
CUT_ORIENTATION_SHARE = 0.5
#: once cutting, cut on while the expansion is above this share of the limit (and a cut lowers it)
TARGET_SHARE = 0.85
#: a cut is kept when it lowers the expansion to this share or less
KEEP_RATIO = 0.9
#: inner vertices of the most extreme area distortion tried per round (each way)
SEEDS = 2


@dataclass(frozen=True)
class Flattening:
    """The flattening of a (cut) base mesh and how much the boxes must expand."""

    expansion: float                  # p99(sigma_max) / p1(sigma_min) over the triangles
    log_area: np.ndarray              # (n,) log area factor at every vertex of the cut mesh
    origin: np.ndarray                # (n,) original vertex of every vertex of the cut mesh
    overlaps: int                     # faces of the flattening flipped, and pairs that overlap
    flat: np.ndarray | None = None    # (n, 2) the map
    faces: np.ndarray | None = None   # (m, 4) the faces of the cut mesh


@dataclass(frozen=True)
class AutoCuts:
    """The automatic cuts (vertex polylines of the base mesh) and what they did."""

    cuts: tuple                       # polylines of base vertices
    expansion_before: float
    expansion_after: float
    through: tuple                    # the vertex every cut was chosen for
    limit: float

    @property
    def line(self) -> str:
        """One line: where it cut and why."""
        where = "; ".join(f"{len(c) - 1} edges {int(c[0])}..{int(c[-1])} through vertex {v}"
                          for c, v in zip(self.cuts, self.through, strict=True))
        return (f"the unfolding expands cells {self.expansion_before:.2f}x over the least expanded (boxes absorb "
                f"{self.limit:.2f}x); cut open along {len(self.cuts)} mesh line{'s' if len(self.cuts) != 1 else ''} "
                f"({where}): {self.expansion_after:.2f}x; closed in M, open in M-bar (auto_cuts=False, "
                "--no-auto-cuts, keeps the sheet whole)")

    def as_dict(self) -> dict:
        return {"cuts": [np.asarray(c).tolist() for c in self.cuts], "through": list(self.through),
                "expansion_before": self.expansion_before, "expansion_after": self.expansion_after,
                "limit": self.limit, "summary": self.line}


def _triangles(faces: np.ndarray) -> np.ndarray:
    """Both diagonal splits of every quad (the first split first), as the correspondence flattens."""
    return np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]], faces[:, [0, 1, 3]], faces[:, [1, 2, 3]]])


def _expansion(stretch: np.ndarray) -> float:
    return float(np.percentile(stretch[:, 0], 99) / max(np.percentile(stretch[:, 1], 1), 1e-12))


def unfolding_expansion(base: QuadMesh, cuts=(), *, check_overlaps: bool = True) -> Flattening:
    """The flattening of ``base`` cut along ``cuts`` (the correspondence's ARAP start) and its expansion."""
    if cuts:
        mesh, origin = cut_base_mesh(base, list(cuts))
    else:
        mesh, origin = base, np.arange(base.n_vertices)
    V, faces = np.asarray(mesh.vertices), mesh.faces
    triangles = _triangles(faces)
    flat = _flatten(V, triangles, faces, mesh.mean_edge_length)
    s = singular_values(V, triangles, flat)
    expansion = _expansion(s)
    log_area = np.log(np.maximum(s[:, 0] * s[:, 1], 1e-12))
    per_vertex = np.bincount(triangles.ravel(), np.repeat(log_area, 3), minlength=len(V))
    per_vertex /= np.maximum(np.bincount(triangles.ravel(), minlength=len(V)), 1)
    overlaps = (int(flipped_faces(flat, faces, 0.0).sum()) + len(overlapping_pairs(flat, faces, relative=1e-3))
                if check_overlaps else 0)
    return Flattening(expansion, per_vertex, origin, overlaps, flat, faces)


def candidate_lines(base: QuadMesh, vertex: int, on_cut: set) -> list[np.ndarray]:
    """The straight mesh lines from inner ``vertex``: each half-line that reaches the boundary (a slit).

    And every whole line through it (two opposite halves joined).
    """
    ring = vertex_ring(base, vertex)
    halves = {}
    for w in ring.tolist():
        line, end = straight_line(base, vertex, int(w), on_cut - {vertex})
        # not to another cut: such lines flattened well and solved worse (docs/decisions.md, automatic cuts)
        if end == "boundary":
            halves[int(w)] = line
    out = [h[::-1].copy() for h in halves.values()]     # from the boundary in, as the diagnosis gives them
    if len(ring) == 4:
        for k in (0, 1):
            a, b = int(ring[k]), int(ring[k + 2])
            if a in halves and b in halves:
                out.append(np.concatenate([halves[a][::-1], halves[b][1:]]))
    return out


def _seeds(base: QuadMesh, flattening: Flattening, on_cut: set) -> list[int]:
    """The SEEDS inner vertices (not on a cut) of the largest and the SEEDS of the least area factor."""
    inner = ~np.asarray(base.boundary_vertices)
    values = np.full(base.n_vertices, np.nan)
    # a vertex's log area factor: the mean over its copies in the cut mesh
    sums = np.bincount(flattening.origin, flattening.log_area, minlength=base.n_vertices)
    counts = np.bincount(flattening.origin, minlength=base.n_vertices)
    values[counts > 0] = sums[counts > 0] / counts[counts > 0]
    allowed = inner & np.isfinite(values)
    allowed[list(on_cut)] = False
    seeds: list[int] = []
    for sign in (1.0, -1.0):
        order = np.argsort(-sign * np.where(allowed, values, -sign * np.inf))
        taken = 0
        for v in order[:max(1, 4 * SEEDS)].tolist():
            if not allowed[v] or v in seeds:
                continue
            seeds.append(int(v))
            taken += 1
            if taken == SEEDS:
                break
    return seeds


def distortion_cuts(base: QuadMesh, limit: float | None, existing=()) -> AutoCuts | None:
    """The automatic cuts of a solve (None: the kind does not cut, ``limit`` None, or no cut needed or found)."""
    if limit is None:
        return None
    return choose_cuts(base, limit, existing)


def choose_cuts(base: QuadMesh, limit: float, given_cuts=(), *, max_cuts: int = 3) -> AutoCuts | None:
    """Cuts that bring the unfolding's expansion well under ``limit`` (TARGET_SHARE), or as far down as cuts do.

    None when the expansion is within ``limit`` already or no line lowers it.
    """
    given = [np.asarray(c) for c in given_cuts]
    current = unfolding_expansion(base, given)
    before = current.expansion
    if before <= limit:
        return None
    chosen, through = [], []
    for _ in range(max_cuts):
        on_cut = set(int(v) for line in given + chosen for v in line)
        trials = []
        for seed in _seeds(base, current, on_cut):
            for line in candidate_lines(base, seed, on_cut):
                trial = unfolding_expansion(base, given + chosen + [line], check_overlaps=False)
                if trial.expansion <= KEEP_RATIO * current.expansion:
                    trials.append((trial.expansion, len(trials), line, seed))
        best = None
        # the flattening must stay one-to-one (a slit into a saddle overlaps its own sides)
        for _, _, line, seed in sorted(trials, key=lambda t: t[:2]):
            trial = unfolding_expansion(base, given + chosen + [line])
            if trial.overlaps <= current.overlaps:
                best = (trial, line, seed)
                break
        if best is None:
            break
        current = best[0]
        chosen.append(best[1])
        through.append(best[2])
        if current.expansion <= TARGET_SHARE * limit:
            break
    if not chosen:
        return None
    return AutoCuts(tuple(chosen), before, current.expansion, tuple(through), limit)
