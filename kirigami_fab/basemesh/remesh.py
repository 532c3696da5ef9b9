"""Base meshes from any surface: a quad mesh along a chosen cross field, optimised to a net.

Pipeline (each step its own module):

1. direction field on a denoised copy (fields.py): principal curvature directions, the
   principal distortion directions of an ARAP map to the plane (Fig. 14), or a guide vector;
2. cut (cut.py) closed surfaces, handles and every singularity of the field to the boundary,
   so the field combs into two smooth vector fields on a disk; optionally more cuts where the
   map to the plane expands too much;
3. a parametrisation whose gradients follow the combed field, scaled so the unit lattice has
   about the requested number of cells, and the lattice's quads. Two ways (``seams``):
   - "close" (default): seamless across the cuts (seamless.py: integer transitions, cones on
     lattice points), the quads traced across the seams (extract.trace_quads): the base mesh
     is watertight -- a closed surface gives a closed mesh -- and the singularities become
     irregular vertices (valence 3, 5, ...);
   - "open": one chart (param.py), the lattice cut along the seams: every interior vertex is
     regular, the cuts stay open slits about one cell wide;
4. guided-projection optimisation (optimize_net.py) towards an orthogonal net (B) or a
   principal net (CB / C: orthogonal + planar) staying on the reference surface;
5. the cuts the unfolding needs (seams="close"), as polylines of base-mesh edges for
   ``SolveOptions(cuts=...)``: closed surfaces and handles opened to a disk, the low-distortion cuts of
   step 2 followed on the quad mesh, and -- for a principal target (CB / C need even valences)
   -- every odd-valence vertex joined to the boundary. In M they are closed again (closing
   pairs across the cut), in M-bar they open.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import DesignError
from ..mesh.quadmesh import QuadMesh
from ..mesh.trisurface import TriSurface, smooth_surface
from ..vectors import unit
from ..mesh import decimate
from ..mesh.denoise import is_faceted, scan_reference
from ..mesh.repair import split_long_edges
from . import extract, fields, param
from .cut import CutSurface, cut_to_disk
from .optimize_net import NetWeights, optimize_net
from .quality import NetQuality, Reference, net_quality
from scipy.sparse import coo_matrix, diags
from dataclasses import replace
from .seamless import LATTICE_OFFSETS, find_seams, seamless_parametrization
from .cut import _edge_ids, _prune
from scipy.spatial import cKDTree
from ..mesh.arap import arap, singular_values
from ..mesh.quad_cuts import cut_base_mesh
from .cut import edge_polylines
from .cut import _edge_graph, shortest_path_to
from .cut import cut_graph

TARGET_OF_FIELD = {"principal": "principal", "arap": "orthogonal", "guide": "orthogonal"}


@dataclass(frozen=True)
class BaseMeshOptions:
    field: str = "principal"            # principal | arap | guide
    faces: int = 400                    # target number of quads
    guide: tuple | None = None          # guide vector (field="guide"); default: the PCA axis
    target: str | None = None           # orthogonal | principal; default by field (see TARGET_OF_FIELD)
    iterations: int = 30                # optimisation iterations (0: no optimisation)
    denoise: float | str = "auto"       # smoothing length (mm) of the reference; auto: 2 quad edges if noisy, else 0
    field_smoothing: float | str = "auto"  # direction estimation scale in target edge lengths; auto: 1 (2 if noisy)
    field_weights: str = "cotan"        # smoothing used for the directions: cotan | uniform
    alignment: float = 0.1              # field alignment vs smoothness
    max_distortion: float | None = 2.5  # extra cuts while the ARAP expansion exceeds this (None: never)
    # seams="close", genus-0 surfaces the unfolding cuts open (closed, several boundaries): more
    # quad-mesh cuts while the cut-open quad mesh's ARAP expansion exceeds this (None: never).
    # Icosphere, 160-250 quads: B converges at 1.5 (expansion 3.0-3.6 -> 1.4-1.5), not at 2.0
    max_unfolding_expansion: float | None = 1.5
    boundary: str = "lattice"           # lattice (staircase along the surface edge) | rectangle (seams="open")
    seams: str | None = None            # close (seamless, watertight) | open (slits; every vertex regular);
                                        # default: close, open for boundary="rectangle" (a single grid)
    singularities: str = "slits"        # seams="close": slits (cut ends, every vertex regular) | vertices (irregular)
    checkerboard: bool = False          # seams="close": transitions keep the cells' checkerboard colours (CB, C)
    weights: NetWeights = NetWeights()


@dataclass(frozen=True, eq=False)
class BaseMeshResult:
    mesh: QuadMesh                       # the optimised base mesh
    initial: QuadMesh                    # the extracted lattice mesh before optimisation
    quality: NetQuality
    initial_quality: NetQuality
    options: BaseMeshOptions
    singularities: int                   # singular vertices of the field (each ends a cut)
    cut_edges: int                       # triangle edges cut open
    denoised: float                      # diffusion length used for the reference (0: none)
    expansion: tuple = (float("nan"), float("nan"))   # ARAP expansion of the disk before / after extra cuts
    seconds: dict = field(default_factory=dict)
    history: tuple = ()
    notes: tuple = ()
    cuts: tuple = ()                     # vertex polylines of ``mesh`` to open in M-bar (SolveOptions(cuts=...))
    seam_residual: float = 0.0           # seamless map: max transition error (lattice units)

    def report(self) -> dict:
        return {
            "field": self.options.field, "target": self.options.target or TARGET_OF_FIELD[self.options.field],
            "faces_requested": self.options.faces, "faces": self.mesh.n_faces, "vertices": self.mesh.n_vertices,
            "singularities": self.singularities, "cut_edges": self.cut_edges, "denoised_mm": self.denoised,
            "expansion_before_cuts": self.expansion[0], "expansion_after_cuts": self.expansion[1],
            "quality": self.quality.as_dict(), "initial_quality": self.initial_quality.as_dict(),
            "seams": self.options.seams, "seam_residual": self.seam_residual,
            "boundary_edges": int(np.count_nonzero(self.mesh.boundary_edges)),
            "irregular_vertices": {str(k): int(v) for k, v in zip(*np.unique(
                self.mesh.valence[~self.mesh.boundary_vertices], return_counts=True), strict=True) if k != 4},
            "cuts": [np.asarray(c).tolist() for c in self.cuts],
            "seconds": dict(self.seconds), "notes": list(self.notes),
        }


def noise_free_reference(surface: TriSurface, quad_edge: float) -> tuple[TriSurface, str | None]:
    """(reference, note or None): ``surface`` smoothed over 2 quad edges when it is noisy, as the generator does.

    For a solve of a base mesh made from ``surface`` (``solve B.obj --reference scan.stl``): the
    base vertices were put on this smoothed copy, and the tangent planes of raw noisy triangles
    let them slide off the scan.
    """
    rough = roughness(surface)
    if not (rough > 0.04 and not is_faceted(surface)):
        return surface, None
    length = 2.0 * quad_edge
    return (scan_reference(surface, length),
            f"reference roughness {rough:.3f} (noise); smoothed over {length:.3g} mm, as base does")


def roughness(surface: TriSurface) -> float:
    """High-frequency roughness (noise).

    The normal offset of each vertex from its 1-ring mean, minus the same averaged over the
    ring (removes the smooth part due to curvature), rms over the mean edge length. About 1e-3
    on smooth meshes, however coarse; > 0.05 on noisy scans.
    """
    e = surface.edges
    n = surface.n_vertices
    W = coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
    avg = diags(1.0 / np.maximum(np.asarray(W.sum(axis=1)).ravel(), 1)) @ W
    offset = ((surface.vertices - avg @ surface.vertices) * surface.vertex_normals).sum(1)
    high = offset - avg @ offset
    interior = ~surface.boundary_vertices
    interior &= (avg @ surface.boundary_vertices.astype(float)) == 0
    return float(np.sqrt(np.mean(high[interior] ** 2)) / surface.mean_edge_length) if interior.any() else 0.0


def generate_base_mesh(surface: TriSurface, options: BaseMeshOptions | None = None, **kwargs) -> BaseMeshResult:
    """A quad base mesh on ``surface`` (see the module docstring). Keyword arguments override options."""
    opt = replace(options or BaseMeshOptions(), **kwargs)
    if opt.field not in fields.FIELDS:
        raise DesignError(f"unknown field {opt.field!r}; expected one of {', '.join(fields.FIELDS)}")
    if not (isinstance(opt.faces, (int, np.integer)) and 4 <= opt.faces <= 200_000):
        raise DesignError(f"faces must be a whole number from 4 to 200000, got {opt.faces!r}")
    if opt.seams is None:
        opt = replace(opt, seams="open" if opt.boundary == "rectangle" else "close")
    if opt.seams not in ("close", "open"):
        raise DesignError(f"seams must be 'close' or 'open', got {opt.seams!r}")
    if opt.singularities not in ("slits", "vertices"):
        raise DesignError(f"singularities must be 'slits' or 'vertices', got {opt.singularities!r}")
    if opt.seams == "open" and opt.singularities == "vertices":
        raise DesignError("singularities='vertices' needs seams='close' (one chart cannot close around a singularity)")
    if opt.seams == "close" and opt.boundary != "lattice":
        raise DesignError("boundary='rectangle' needs seams='open' (a seamless lattice has no single grid)")
    target = opt.target or TARGET_OF_FIELD[opt.field]
    timings = {}
    notes = []
    t0 = time.perf_counter()
    rough, faceted = roughness(surface), is_faceted(surface)
    # a dense input (a scan) is worked on decimated; it stays what the result is measured against
    decimation = decimate.for_base_mesh(surface, opt.faces)
    if decimation.decimated:
        notes.append(decimation.note())
    surface = decimation.surface
    timings["decimate"] = time.perf_counter() - t0
    h = np.sqrt(surface.area / opt.faces)           # target edge length
    if surface.mean_edge_length > 0.7 * h:
        notes.append(f"the input triangles (mean edge {surface.mean_edge_length:.3g}) are coarse for "
                     f"{opt.faces} quads (edge {h:.3g}); the result follows the flat triangles")
    # reference: denoised when the input is rough (a scan)
    noisy = rough > 0.04 and not faceted
    refined = split_long_edges(surface, h)
    if refined.n_faces != surface.n_faces:
        notes.append(f"triangles longer than a quad edge ({h:.3g}) split: {surface.n_faces} -> {refined.n_faces}")
        surface = refined
    if opt.denoise == "auto":
        denoise = 2.0 * h if noisy else 0.0
        if denoise:
            notes.append(f"input roughness {rough:.3f} (noise); the reference is smoothed over {denoise:.3g} mm")
    else:
        denoise = float(opt.denoise)
        if not denoise >= 0:
            raise DesignError(f"denoise must be a length >= 0 (mm) or 'auto', got {opt.denoise!r}")
    ref_surface = scan_reference(surface, denoise) if denoise > 0 else surface
    field_smoothing = (2.0 if noisy else 1.0) if opt.field_smoothing == "auto" else float(opt.field_smoothing)
    dir_surface = smooth_surface(surface, field_smoothing * h, opt.field_weights) if field_smoothing > 0 else surface
    timings["prepare"] = time.perf_counter() - t0

    # 1. field (on a disk for ARAP: cut closed surfaces first)
    t = time.perf_counter()
    pre_cut: CutSurface | None = None
    work = dir_surface
    if not surface.is_disk:
        pre_cut = cut_to_disk(dir_surface)
        work = pre_cut.surface
        notes.append(f"the surface is not a disk (genus {surface.genus}, {surface.n_boundary_loops} boundary loops): "
                     f"cut along {pre_cut.n_cut_edges} edges")
    if opt.field == "principal":
        fld = fields.principal_field(work, alignment=opt.alignment)
    elif opt.field == "arap":
        fld = fields.arap_field(work, alignment=opt.alignment)
    else:
        fld = fields.guide_field(work, opt.guide)
    sing, _ = fld.singularities
    timings["field"] = time.perf_counter() - t

    # 2. cut through singularities (and for distortion)
    t = time.perf_counter()
    cut = cut_to_disk(work, sing, max_distortion=opt.max_distortion or None)
    notes.extend(cut.notes)
    disk = cut.surface
    origin = cut.origin if pre_cut is None else pre_cut.origin[cut.origin]
    u = fld.u                                  # faces are unchanged by cutting
    disk_field = fields.CrossField(disk, u, fld.kind)
    timings["cut"] = time.perf_counter() - t

    # 3. parametrisation (on the input's own geometry: the field moved to its tangent planes)
    t = time.perf_counter()
    phi = fields.comb(disk, disk_field)
    X, _ = disk_field.directions(phi)
    points = np.asarray(surface.vertices)[origin]
    flat = TriSurface(points, disk.faces, name=surface.name, source=surface.source)
    n = flat.face_normals
    X = X - (X * n).sum(1, keepdims=True) * n
    X = unit(X)
    Y = np.cross(n, X)
    seam_residual = 0.0
    if opt.seams == "close":
        quads, seam_residual = _seamless_quads(surface, flat, disk, X, Y, _first_copies(cut.origin, sing),
                                               _singularity_paths(surface, cut, sing, pre_cut), points, h, opt)
    else:
        quads = _single_chart_quads(surface, flat, disk, X, Y, points, h, opt)
    timings["parametrise"] = time.perf_counter() - t

    # 4. optimisation
    t = time.perf_counter()
    reference = Reference(ref_surface, curvature_surface=dir_surface)
    initial_quality = net_quality(quads, reference)
    history = ()
    mesh = quads
    if opt.iterations > 0:
        mesh, hist = optimize_net(quads, reference, target=target, iterations=opt.iterations, weights=opt.weights)
        history = tuple(hist)
    if decimation.decimated and not denoise:
        mesh = replace(mesh, vertices=decimate.onto_surface(mesh.vertices, decimation.input))
        notes.append("the vertices are projected back onto the input")
    timings["optimise"] = time.perf_counter() - t
    quality = net_quality(mesh, Reference(surface, curvature_surface=dir_surface))
    if decimation.decimated:      # Pr-Err against the input itself
        quality = replace(quality, **decimate.surface_errors(mesh.vertices, decimation.input))
    cuts = ()
    if opt.seams == "close":
        t = time.perf_counter()
        cuts = unfolding_cuts(mesh, _distortion_targets(surface, cut, sing, pre_cut, mesh),
                              odd_vertices=target == "principal", max_expansion=opt.max_unfolding_expansion,
                              notes=notes)
        if cuts:
            notes.append(f"{len(cuts)} cut polyline{'s' if len(cuts) != 1 else ''} ({sum(len(c) - 1 for c in cuts)} "
                         "edges) open the base mesh in the unfolding (closed again in M)")
        timings["cuts"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    return BaseMeshResult(mesh, quads, quality, initial_quality, replace(opt, target=target), int(len(sing)),
                          int(cut.n_cut_edges + (pre_cut.n_cut_edges if pre_cut is not None else 0)), float(denoise),
                          (cut.distortion_before, cut.distortion_after), timings, history, tuple(notes),
                          tuple(cuts), float(seam_residual))


def _first_copies(origin: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """One copy (the first) in the cut disk of every vertex in ``vertices``."""
    first = np.full(int(origin.max()) + 1, -1, dtype=np.int64)
    first[origin[::-1]] = np.arange(len(origin))[::-1]
    return first[np.asarray(vertices, dtype=np.int64)]


_OFFSETS_OPEN = ((0.5, 0.5), (0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.25, 0.25), (0.75, 0.75))


def _count_search(make, faces: int, h: float, offsets):
    """The lattice mesh closest to ``faces`` quads.

    The count is a step function of scale and lattice offset, so search the scale (5 secant
    steps), then the offsets at the best scale.
    """
    scale = best_scale = 1.0 / h
    best = None
    failure = None
    for attempt in range(5 + len(offsets)):
        offset = offsets[attempt - 5] if attempt >= 5 else offsets[0]
        try:
            trial = make(scale, offset)
        except DesignError as exc:           # too coarse a lattice at this scale: try a finer one
            failure = exc
            scale = scale * 1.5 if best is None else best_scale
            continue
        if best is None or abs(trial[0].n_faces - faces) < abs(best[0].n_faces - faces):
            best, best_scale = trial, scale
        if abs(best[0].n_faces - faces) <= 0.03 * faces:
            break
        scale = scale * np.sqrt(faces / max(trial[0].n_faces, 1)) if attempt < 5 else best_scale
    if best is None:
        raise failure
    return best


def _single_chart_quads(surface, flat, disk, X, Y, points, h, opt):
    uv = param.aligned_parametrization(flat, X, Y)

    def make(scale, offset):
        return (extract.extract_quads(uv * scale, disk.faces, points, spacing3d=1.0 / scale, offset=offset,
                                      boundary=opt.boundary, name=surface.name,
                                      source=f"base mesh of {surface.source}"),)

    return _count_search(make, opt.faces, h, _OFFSETS_OPEN)[0]


def _seamless_quads(surface, flat, disk, X, Y, cone_copies, cone_path_edges, points, h, opt):

    seams = find_seams(surface, disk.faces, X, Y)
    if opt.singularities == "slits":
        # the cut's branches that only serve singularities stay open: the singularities are slit
        # tips (every vertex regular); the other arcs (handles, closed surfaces, low-distortion
        # cuts) close
        on_cone_path = np.isin(seams.seam_edges, cone_path_edges)
        seams = seams.opened(np.isin(np.arange(seams.n_arcs), seams.edge_arc[on_cone_path]))
        cone_copies = cone_copies[:0]

    def make(scale, offset):
        sm = seamless_parametrization(flat, X, Y, seams, scale, cones=cone_copies, offset=offset,
                                      checkerboard=opt.checkerboard)
        q = extract.trace_quads(sm, disk.faces, points, flat.face_normals, spacing3d=1.0 / scale,
                                cone_points=points[cone_copies], name=surface.name,
                                source=f"base mesh of {surface.source}")
        return q, sm.seam_residual

    return _count_search(make, opt.faces, h, LATTICE_OFFSETS)


def _singularity_paths(surface, cut, sing, pre_cut) -> np.ndarray:
    """Edge ids (of ``surface``) of the cut's branches that lead to singularities only.

    That is what is left after pruning the cut back to the boundary, the handles and the
    low-distortion tips.
    """
    work = pre_cut.surface if pre_cut is not None else surface
    cut_mask = np.asarray(cut.cut_edges, bool)
    deg = np.bincount(work.edges[cut_mask].ravel(), minlength=work.n_vertices)
    tips = (deg == 1) & ~work.boundary_vertices
    tips[np.asarray(sing, dtype=np.int64)] = False
    pruned = cut_mask & ~_prune(work, cut_mask, keep=work.boundary_vertices | tips)
    to_input = pre_cut.origin if pre_cut is not None else np.arange(work.n_vertices)
    a, b = to_input[work.edges[pruned, 0]], to_input[work.edges[pruned, 1]]
    return _edge_ids(surface, a, b)


def _distortion_targets(surface, cut, sing, pre_cut, mesh) -> np.ndarray:
    """Quad-mesh vertices nearest the tips of the triangle cut that are not singularities.

    These are the low-distortion cuts of step 2; singular tips became irregular vertices.
    """
    work = pre_cut.surface if pre_cut is not None else surface
    e = work.edges[cut.cut_edges]
    if len(e) == 0:
        return np.zeros(0, dtype=np.int64)
    n_work = work.n_vertices
    deg = np.bincount(e.ravel(), minlength=n_work)
    tips = np.flatnonzero((deg == 1) & ~work.boundary_vertices)
    tips = np.setdiff1d(tips, np.asarray(sing, dtype=np.int64))
    if len(tips) == 0:
        return np.zeros(0, dtype=np.int64)
    to_input = pre_cut.origin if pre_cut is not None else np.arange(n_work)
    _, idx = cKDTree(np.asarray(mesh.vertices)).query(surface.vertices[to_input[tips]])
    return np.unique(idx)


#: how many of the most compressed vertices ``expansion_cuts`` tries as the tip of a new cut
TARGET_TRIES = 5


def quad_expansion(mesh: QuadMesh, mask: np.ndarray):
    """ARAP flattening of ``mesh`` cut open along the edge ``mask``.

    Both diagonal splits of every quad are used, as in the base correspondence. Returns (cut mesh,
    origin, triangles, per-triangle singular values, expansion p99(sigma1) / p1(sigma2), the ratio
    the boxes must absorb).
    """
    cut, origin = cut_base_mesh(mesh, edge_polylines(mesh.edges, mask))
    V = np.asarray(cut.vertices)
    T = np.concatenate([cut.triangles(), cut.faces[:, [0, 1, 3]], cut.faces[:, [1, 2, 3]]])
    s = singular_values(V, T, arap(V, T))
    return cut, origin, T, s, float(np.percentile(s[:, 0], 99) / max(np.percentile(s[:, 1], 1), 1e-12))


def expansion_cuts(mesh: QuadMesh, mask: np.ndarray, max_expansion: float, max_cuts: int = 4):
    """Add cuts to the edge ``mask`` while the ARAP expansion of the cut-open mesh is too large.

    ``mask`` opens ``mesh`` to a disk; cuts are added while the expansion exceeds ``max_expansion``:
    a shortest path from the cut-or-boundary to the most compressed vertex (where the Gauss
    curvature sits) at least two edges inside, kept when it lowers the expansion by 5 %. Returns
    (mask, expansion before, after, notes).

    On the triangle surface (cut.cut_to_disk) this is done before remeshing, but the quad mesh's
    own cut is what the unfolding sees (docs/decisions.md, cuts of a quad mesh against distortion).
    """
    mask = np.asarray(mask, bool).copy()
    cut, origin, T, s, before = quad_expansion(mesh, mask)
    after, notes = before, []
    graph = _edge_graph(mesh)
    hops = (graph > 0).astype(np.float64)
    for _ in range(max_cuts):
        if after <= max_expansion:
            break
        from scipy.sparse.csgraph import dijkstra

        log_area = np.log(np.maximum(s[:, 0] * s[:, 1], 1e-12))
        per_vertex = np.bincount(T.ravel(), np.repeat(log_area, 3), cut.n_vertices) / \
            np.maximum(np.bincount(T.ravel(), minlength=cut.n_vertices), 1)
        on_cut = np.zeros(mesh.n_vertices, bool)
        on_cut[origin[cut.boundary_vertices]] = True
        # a target next to the cut gives a one-edge cut that opens nothing
        depth = dijkstra(hops, directed=False, indices=np.flatnonzero(on_cut), min_only=True)[origin]
        candidates = np.where(depth >= 2, per_vertex, np.inf)
        found = None
        # the most compressed vertices first; a path that leaves a face hanging by one edge is
        # passed over (such a box unfolds with three free flaps, which overlapped on the icosphere)
        for k in np.argsort(candidates)[:TARGET_TRIES]:
            if not np.isfinite(candidates[k]):
                break
            target = int(origin[k])
            trial = mask.copy()
            trial[shortest_path_to(mesh, on_cut, target, graph)] = True
            trial_cut, trial_origin, trial_T, trial_s, e = quad_expansion(mesh, trial)
            free_sides = np.bincount(trial_cut.edge_faces[trial_cut.boundary_edges].max(axis=1),
                                     minlength=trial_cut.n_faces)
            if trial_cut.n_boundary_loops == 1 and trial_cut.euler_characteristic == 1 and free_sides.max() < 3:
                found = target
                break
        if found is None:
            notes.append("no further cut keeps every face joined by two edges; stopped")
            break
        if e > 0.95 * after:
            notes.append(f"a cut to vertex {target} did not lower the expansion ({after:.2f} -> {e:.2f}); stopped")
            break
        notes.append(f"cut to vertex {target}: expansion of the quad mesh {after:.2f} -> {e:.2f}")
        mask, cut, origin, T, s, after = trial, trial_cut, trial_origin, trial_T, trial_s, e
    return mask, before, after, tuple(notes)


def unfolding_cuts(mesh: QuadMesh, terminals=(), *, odd_vertices: bool = False,
                   max_expansion: float | None = None, max_cuts: int = 4,
                   notes: list | None = None) -> tuple[np.ndarray, ...]:
    """Vertex polylines of ``mesh`` whose cutting makes it a disk reaching every terminal.

    With ``odd_vertices`` the cut also reaches every interior vertex of odd valence: what the unfolding needs; with
    ``max_expansion`` (genus-0 surfaces that are not disks), more cuts while the unfolding
    expands more (:func:`expansion_cuts`; what they did is appended to ``notes``).
    """
    terminals = np.asarray(terminals, dtype=np.int64)
    if odd_vertices:
        odd = np.flatnonzero((mesh.valence % 2 == 1) & ~mesh.boundary_vertices)
        terminals = np.union1d(terminals, odd)
    closed_or_handles = mesh.n_boundary_loops != 1 or mesh.genus > 0
    if not closed_or_handles and len(terminals) == 0:
        return ()
    mask = cut_graph(mesh, terminals, shortest_handles=True)
    # disks keep the triangle stage's low-distortion cuts (caps converge with them). Only genus 0:
    # a sphere's expansion sits at a point that slits relieve (icosphere: B converges at 160-250
    # quads only with them); the torus cut along its shortest loops expands (R+r)/(R-r) = 2.2 evenly
    # along the band, slits relieve little, and B converged without them at 160 / 198 / 250 quads
    # (not 230), with them at 198 / 250 only
    if max_expansion is not None and closed_or_handles and mesh.genus == 0:
        mask, _, _, cut_notes = expansion_cuts(mesh, mask, max_expansion, max_cuts)
        if notes is not None:
            notes.extend(cut_notes)
    return edge_polylines(mesh.edges, mask)


def improve_quad_mesh(mesh: QuadMesh, reference: TriSurface | None = None, *, target: str = "orthogonal",
                      iterations: int = 30, weights: NetWeights = NetWeights()) -> BaseMeshResult:
    """Optimise a user's quad mesh towards an orthogonal or principal net on ``reference``.

    ``reference`` defaults to the mesh's own surface (see :func:`quad_reference`).
    """
    t0 = time.perf_counter()
    if reference is None:
        reference = quad_reference(mesh)
    ref = Reference(reference)
    before = net_quality(mesh, ref)
    out, hist = optimize_net(mesh, ref, target=target, iterations=iterations, weights=weights)
    after = net_quality(out, ref)
    opt = BaseMeshOptions(field="guide", faces=mesh.n_faces, target=target, iterations=iterations, weights=weights)
    return BaseMeshResult(out, mesh, after, before, opt, 0, 0, 0.0, seconds={"total": time.perf_counter() - t0},
                          history=tuple(hist), notes=("improved an existing quad mesh",))


def quad_reference(mesh: QuadMesh) -> TriSurface:
    """A triangle reference for a quad mesh.

    Every quad split into 4 triangles at its centroid (for non-planar quads this is closer to
    the intended surface than a diagonal split).
    """
    V = np.asarray(mesh.vertices)
    F = np.asarray(mesh.faces)
    c = V[F].mean(axis=1)
    n = len(V)
    centre = n + np.arange(len(F))
    tris = np.concatenate([np.column_stack([F[:, k], F[:, (k + 1) % 4], centre]) for k in range(4)])
    return TriSurface(np.concatenate([V, c]), tris, name=mesh.name, source=mesh.source)
