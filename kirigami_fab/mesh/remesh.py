"""Base meshes from any surface: a quad mesh along a chosen cross field, optimised to a net.

Pipeline (each step its own module):

1. direction field on a denoised copy (fields.py): principal curvature directions, the
   principal distortion directions of an ARAP map to the plane (Fig. 14), or a guide vector;
2. cut (cut.py) closed surfaces, handles and every singularity of the field to the boundary,
   so the field combs into two smooth vector fields on a disk -- singularities become the ends
   of cut slits, and every interior vertex of the quad mesh is regular (valence 4, so B and CB
   both accept it); optionally more cuts where the map to the plane expands too much;
3. a parametrisation whose gradients follow the combed field (param.py), scaled so the unit
   lattice has about the requested number of cells, and the lattice's quads (extract.py);
4. guided-projection optimisation (optimize_net.py) towards an orthogonal net (B) or a
   principal net (CB / C: orthogonal + planar) staying on the reference surface.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import DesignError
from . import extract, fields, param
from .cut import CutSurface, cut_to_disk
from .optimize_net import NetWeights, optimize_net
from .quadmesh import QuadMesh
from .quality import NetQuality, Reference, net_quality
from .trisurface import TriSurface, smooth_surface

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
    boundary: str = "lattice"           # lattice (staircase along the surface edge) | rectangle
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

    def report(self) -> dict:
        return {
            "field": self.options.field, "target": self.options.target or TARGET_OF_FIELD[self.options.field],
            "faces_requested": self.options.faces, "faces": self.mesh.n_faces, "vertices": self.mesh.n_vertices,
            "singularities": self.singularities, "cut_edges": self.cut_edges, "denoised_mm": self.denoised,
            "expansion_before_cuts": self.expansion[0], "expansion_after_cuts": self.expansion[1],
            "quality": self.quality.as_dict(), "initial_quality": self.initial_quality.as_dict(),
            "seconds": dict(self.seconds), "notes": list(self.notes),
        }


def roughness(surface: TriSurface) -> float:
    """High-frequency roughness (noise): the normal offset of each vertex from its 1-ring mean,
    minus the same averaged over the ring (removes the smooth part due to curvature), rms over
    the mean edge length. About 1e-3 on smooth meshes, however coarse; > 0.05 on noisy scans."""
    from scipy.sparse import coo_matrix, diags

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
    from dataclasses import replace

    opt = replace(options or BaseMeshOptions(), **kwargs)
    if opt.field not in fields.FIELDS:
        raise DesignError(f"unknown field {opt.field!r}; expected one of {', '.join(fields.FIELDS)}")
    if not (isinstance(opt.faces, (int, np.integer)) and 4 <= opt.faces <= 200_000):
        raise DesignError(f"faces must be a whole number from 4 to 200000, got {opt.faces!r}")
    target = opt.target or TARGET_OF_FIELD[opt.field]
    timings = {}
    notes = []
    t0 = time.perf_counter()
    h = np.sqrt(surface.area / opt.faces)           # target edge length
    if surface.mean_edge_length > 0.7 * h:
        notes.append(f"the input triangles (mean edge {surface.mean_edge_length:.3g}) are coarse for "
                     f"{opt.faces} quads (edge {h:.3g}); the result follows the flat triangles")
    # reference: denoised when the input is rough (a scan)
    rough = roughness(surface)
    noisy = rough > 0.04
    if opt.denoise == "auto":
        denoise = 2.0 * h if noisy else 0.0
        if denoise:
            notes.append(f"input roughness {rough:.3f} (noise); the reference is smoothed over {denoise:.3g} mm")
    else:
        denoise = float(opt.denoise)
        if not denoise >= 0:
            raise DesignError(f"denoise must be a length >= 0 (mm) or 'auto', got {opt.denoise!r}")
    ref_surface = smooth_surface(surface, denoise, keep_shape=True) if denoise > 0 else surface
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
    X /= np.maximum(np.linalg.norm(X, axis=1, keepdims=True), 1e-300)
    Y = np.cross(n, X)
    uv = param.aligned_parametrization(flat, X, Y)
    scale = 1.0 / h
    quads = None
    # the count is a step function of scale and lattice offset: search both, keep the closest
    offsets = ((0.5, 0.5), (0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.25, 0.25), (0.75, 0.75))
    for attempt in range(5 + len(offsets)):
        offset = offsets[max(0, attempt - 5)] if attempt >= 5 else (0.5, 0.5)
        trial = extract.extract_quads(uv * scale, disk.faces, points, spacing3d=1.0 / scale, offset=offset,
                                      boundary=opt.boundary, name=surface.name, source=f"base mesh of {surface.source}")
        if quads is None or abs(trial.n_faces - opt.faces) < abs(quads.n_faces - opt.faces):
            quads, best_scale = trial, scale
        if abs(quads.n_faces - opt.faces) <= 0.03 * opt.faces:
            break
        scale = scale * np.sqrt(opt.faces / trial.n_faces) if attempt < 5 else best_scale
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
    timings["optimise"] = time.perf_counter() - t
    quality = net_quality(mesh, Reference(surface, curvature_surface=dir_surface))
    timings["total"] = time.perf_counter() - t0
    return BaseMeshResult(mesh, quads, quality, initial_quality, replace(opt, target=target), int(len(sing)),
                          int(cut.n_cut_edges + (pre_cut.n_cut_edges if pre_cut is not None else 0)), float(denoise),
                          (cut.distortion_before, cut.distortion_after), timings, history, tuple(notes))


def improve_quad_mesh(mesh: QuadMesh, reference: TriSurface | None = None, *, target: str = "orthogonal",
                      iterations: int = 30, weights: NetWeights = NetWeights()) -> BaseMeshResult:
    """Optimise a user's quad mesh towards an orthogonal or principal net on ``reference``
    (default: the mesh's own surface, see :func:`quad_reference`)."""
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
    """A triangle reference for a quad mesh: every quad split into 4 triangles at its centroid
    (for non-planar quads this is closer to the intended surface than a diagonal split)."""
    V = np.asarray(mesh.vertices)
    F = np.asarray(mesh.faces)
    c = V[F].mean(axis=1)
    n = len(V)
    centre = n + np.arange(len(F))
    tris = np.concatenate([np.column_stack([F[:, k], F[:, (k + 1) % 4], centre]) for k in range(4)])
    return TriSurface(np.concatenate([V, c]), tris, name=mesh.name, source=mesh.source)
