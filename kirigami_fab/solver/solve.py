"""solve(): design -> topology -> base correspondence -> initial M, M-bar -> sparse LM -> verified result."""
from __future__ import annotations

import time
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import DesignError
from ..mesh.proximity import as_proximity
from ..mesh.quadmesh import QuadMesh
from ..mesh.surfaces import DesignSurface
from ..result import KirigamiResult
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from ..topology import build_topology
from ..mesh.combinatorics import polyline_triples
from .correspondence import base_correspondence
from .energies.closure import closure_block
from .energies.fairness import fairness_block, hole_centre_operator
from .energies.isometry import isometry_block, unfolding_fit_block
from .energies.orientation import orientation_block, signed_areas
from .energies.planarity import planarity_block
from .energies.proximity import boundary_edges_of, boundary_proximity_block, proximity_block
from .initialization import initial_kirigami
from .lm import LeastSquaresProblem, levenberg_marquardt
from .unknowns import Unknowns, kirigami_unknowns
from . import kinds as _kinds
from .verify import closest_points, edge_length_error, face_planarity, surface_distances, verify

ProgressCallback = Callable[[str, int, float], None]


def _as_base(design) -> tuple[QuadMesh, tuple]:
    """The base mesh and the reference surface (vertices, triangles) for Pr-Err."""
    if isinstance(design, DesignSurface):
        return design.base_mesh(), design.reference_triangles()
    if isinstance(design, (str, Path)):
        from ..io.obj import read_quad_obj
        design = read_quad_obj(design)
    if isinstance(design, QuadMesh):
        return design, (np.asarray(design.vertices), design.triangles())
    raise DesignError(f"cannot solve a {type(design).__name__}; give a QuadMesh, a DesignSurface or an OBJ path")


def _per_face(value, n_faces: int, name: str) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=np.float64), (n_faces,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=np.float64)
    if array.shape != (n_faces,):
        raise DesignError(f"{name} must be a number or one value per base face ({n_faces}), got shape {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array) | (array < 0) | (array > 1))
    if len(bad):
        raise DesignError(f"{name} of face {bad[0]} is {array[bad[0]]}; expected 0 <= {name} <= 1")
    return np.array(array)


def _prefit_unfolding(topology, M0, Mbar0, min_area, scale, iterations, backend, progress):
    """Fit M-bar to the initial M with M held: the fitted regular unfoldings of Fig. 13 disagree
    where B-bar is strongly distorted; a few LM steps on M-bar alone (isometry to the faces of M,
    orientation kept) give the joint optimisation a sheet whose faces already match M's."""
    unknowns = Unknowns((("Mbar", topology.n_vertices, 2),))
    blocks = [unfolding_fit_block(unknowns, topology.faces, M0, scale),
              orientation_block(unknowns, topology.faces, min_area, scale)]
    problem = LeastSquaresProblem(unknowns.size, blocks, [])
    lm = levenberg_marquardt(problem, unknowns.pack(Mbar=Mbar0), max_iterations=iterations, backend=backend,
                             progress=progress, relative_decrease_tol=1e-2)
    return unknowns.view(lm.x, "Mbar").copy()


def solve(design, kind: str = "B", *, sf=None, w_fair: float | None = None, w_prox: float = 1e-2,
          w_planarity: float | None = None, iterations: int | None = None, height: float | None = None, minimal_height: bool = False, cb_parity: int = 0, merge_closing: bool = True,
          penalty_decay: float = 0.3, penalty_floor: float = 1e-6, reprojection_rounds: int = 3,
          prefit_iterations: int | None = None, orientation_weight: float = 1.0, reference=None,
          lag_regularisers: bool | None = None,
          backend: str = "auto", tolerances: Tolerances = DEFAULT_TOLERANCES,
          progress: ProgressCallback | None = None, pyramid: bool = False, hexagons: bool = False, cuts=None,
          proximity: str = "plane", collisions: bool = True, umbilic_cuts: bool = True) -> KirigamiResult:
    """Compute a box kirigami M and its unfolding M-bar from a quad base mesh or a built-in surface.

    kind "B" or "CB"; ``sf`` top-size factor (number or one per base face); ``w_fair`` fairness
    weight (dimensionless: residuals are scaled by the mean edge length); ``w_prox`` weight of
    the base vertices' distance to the reference tangent planes; ``height`` the wished box height
    as a fraction of the mean edge length (``minimal_height``: as low as the surface allows). The result is verified a posteriori;
    ``reference`` (vertices, triangles): the surface the base vertices must stay near (with
    ``proximity="surface"`` their closest points on it) and Pr-Err is measured against (default:
    the analytic surface, or the base mesh's triangulation);
    ``result.converged`` is true only when every tolerance holds (``result.failed`` says which not).

    Further kinds (kirigami_fab.topology.kinds): "C", "support", "gsupport", "double", "pyramid";
    ``pyramid`` pyramid boxes for B/CB/double; ``hexagons`` planar hexagons of double-sided boxes;
    ``cuts`` base-vertex polylines to cut open (invisible in M, visible in M-bar); ``sf`` may also
    be a callable of the face centroids or a file; ``proximity`` "plane" (tangent planes) or
    "surface" (closest points on the original surface, re-projected at every evaluation);
    ``collisions`` checks that faces of the folded M do not intersect; ``umbilic_cuts`` (C only) cuts
    the unfolding open at inner vertices of valence >= 6, where it cannot be one sheet
    (solver.kinds.umbilic_cuts; the cuts are reported). Over an inner vertex of valence >= 6 the
    default height is 0.6 for C with those cuts and 0.3 for CB (solver.kinds.umbilic_height).
    """
    start = time.perf_counter()
    height_given = height
    # None: the kind's default (solver.kinds.KIND_DEFAULTS), else these B / CB values
    w_fair, w_planarity, iterations, prefit_iterations, height, lag_regularisers = _kinds.kind_defaults(
        kind, {"w_fair": 1e-4, "w_planarity": 1e-2, "iterations": 50, "prefit_iterations": 10, "height": 0.3,
               "lag_regularisers": True},
        pyramid=bool(pyramid) or kind.lower() == "pyramid",
        w_fair=w_fair, w_planarity=w_planarity, iterations=iterations, prefit_iterations=prefit_iterations,
        height=height, lag_regularisers=lag_regularisers)
    for name, value, low in (("w_fair", w_fair, 0.0), ("w_prox", w_prox, 0.0)):
        if not (np.isfinite(value) and value >= low):
            raise DesignError(f"{name} must be a non-negative number, got {value}")
    if not (np.isfinite(height) and height > 0.0):
        raise DesignError(f"height must be a positive fraction of the edge length, got {height}")
    if not (isinstance(iterations, (int, np.integer)) and iterations >= 0):
        raise DesignError(f"iterations must be a non-negative whole number, got {iterations}")
    base, default_reference = _as_base(design)
    explicit_reference = reference is not None
    if reference is None:
        reference = default_reference
    else:
        vertices, triangles = (np.asarray(a) for a in reference)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or triangles.ndim != 2 or triangles.shape[1] != 3 \
                or len(triangles) == 0 or triangles.min() < 0 or triangles.max() >= len(vertices):
            raise DesignError("reference must be (vertices (n, 3), triangles (t, 3)) with valid indices")
        reference = (vertices.astype(np.float64), triangles.astype(np.int64))
    if proximity not in ("plane", "surface"):
        raise DesignError(f"proximity must be 'plane' or 'surface', got {proximity!r}")
    original_base = base
    auto_cuts = _kinds.umbilic_cuts(base, cuts) if umbilic_cuts and kind.upper() == "C" else []
    if auto_cuts:
        ends = ", ".join(f"vertex {v} (valence {base.valence[v]})" for v in sorted({int(c[0]) for c in auto_cuts}))
        warnings.warn(f"{base.source}: a C kirigami does not unfold as one sheet at {ends}: "
                      f"its unfolding is cut along {len(auto_cuts)} mesh lines "
                      f"({sum(len(c) - 1 for c in auto_cuts)} edges), closed again in M "
                      "(umbilic_cuts=False, --no-umbilic-cuts, keeps one sheet)", _kinds.KindWarning, stacklevel=2)
        cuts = list(cuts or []) + auto_cuts
    star_height = _kinds.umbilic_height(kind, base, bool(auto_cuts)) if not pyramid else None
    if height_given is None and star_height is not None:
        height = star_height
    base, reference, origin = _kinds.cut_design(base, reference, cuts)
    pyramid = bool(pyramid) or kind.lower() == "pyramid"
    sf = _per_face(0.0 if pyramid else _kinds.resolve_sf(sf, base, kind), base.n_faces, "sf")
    topology = build_topology(base, kind, cb_parity=cb_parity, pyramid=pyramid, hexagons=hexagons, cut_origin=origin)
    principal = _kinds.check_principal(original_base, topology.kind)   # the cuts close in M

    def report(stage):
        return None if progress is None else (lambda k, cost, mu: progress(stage, k, cost))

    corr = base_correspondence(base, topology.box_faces, sf, height=height, minimal_height=minimal_height,
                               backend=backend,
                               progress=report("correspondence"))
    B = np.asarray(base.vertices)
    M0, Mbar0 = initial_kirigami(topology, base.faces, B, corr.Bbar, corr.eta2, sf)
    M0, Mbar0 = _kinds.adjust_initial(topology, base.faces, B, M0, Mbar0, corr.Bbar)

    classes = topology.closing_classes if merge_closing else np.arange(topology.n_vertices)
    n_classes = int(classes.max()) + 1
    counts = np.bincount(classes, minlength=n_classes)
    M_class0 = np.zeros((n_classes, 3))
    np.add.at(M_class0, classes, M0)
    M_class0 /= counts[:, None]

    unknowns = kirigami_unknowns(topology, classes)
    scale = base.mean_edge_length
    rep = topology.base_vertex_class
    nonlinear = [isometry_block(unknowns, topology.faces, classes, scale)]
    if w_planarity > 0:
        nonlinear.append(planarity_block(unknowns, topology.faces, classes, scale, w_planarity, M_initial=M_class0))
    # faces of M-bar may not flip: pushed back when they lose most of their initial area
    min_area = 0.25 * np.maximum(signed_areas(Mbar0, topology.faces), 0.0)
    nonlinear.append(orientation_block(unknowns, topology.faces, min_area, scale, orientation_weight))
    linear = [
        closure_block(unknowns, topology.closing_pairs, classes, scale),
        fairness_block(unknowns, polyline_triples(base), classes[rep], topology.base_vertex, base.n_vertices,
                       scale, w_fair),
        proximity_block(unknowns, classes[rep], B, np.asarray(base.vertex_normals), scale, w_prox),
    ]
    # boundary vertices that slid off the design are held across the boundary from the second round on
    boundary_hold = boundary_proximity_block(unknowns, classes[rep], B, np.asarray(base.vertex_normals),
                                             boundary_edges_of(base, original_base, origin, topology.kind), scale,
                                             w_prox)
    reference_object = None
    if proximity == "surface":
        from ..geometry.reference import MeshReference, reference_for

        # a given reference is the surface to stay on, not the design's own (analytic or base mesh)
        reference_object = MeshReference(*reference) if explicit_reference else reference_for(design, base, origin)
        reprojection_rounds = 1
    nonlinear, linear = _kinds.customise_blocks(topology, unknowns, classes, base, scale, nonlinear, linear,
                                                w_fair=w_fair, w_prox=w_prox, reference_object=reference_object,
                                                original_base=original_base)
    problem = LeastSquaresProblem(unknowns.size, nonlinear, linear, lag_regularisers=lag_regularisers)
    reference = as_proximity(reference)          # closest-point tree built once for the whole solve
    reference_diagonal = reference.bbox_diagonal
    if prefit_iterations > 0:
        Mbar0 = _prefit_unfolding(topology, M_class0[classes], Mbar0, min_area, scale, prefit_iterations, backend,
                                  report("unfolding"))
    x0 = unknowns.pack(M=M_class0, Mbar=Mbar0)
    edges = topology.edges

    def positions(x):
        return unknowns.view(x, "M")[classes], unknowns.view(x, "Mbar")

    def satisfied(x) -> bool:
        M, Mbar = positions(x)
        if edge_length_error(M, Mbar, edges) > 0.1 * tolerances.l_err:
            return False
        return float(face_planarity(M, topology.faces, scale).max()) <= 0.5 * tolerances.planarity_max

    # rounds: when base vertices have slid off the reference along the fixed tangent planes, the
    # proximity foot points are re-projected onto the reference and the optimisation goes on
    x, total, history, lm = x0, 0, [], None
    for round_index in range(max(1, reprojection_rounds)):
        if round_index:
            feet, normals = closest_points(unknowns.view(x, "M")[classes[rep]], reference)
            problem.replace_linear(proximity_block(unknowns, classes[rep], feet, normals, scale, w_prox))
            if boundary_hold.n_rows and all(b.name != boundary_hold.name for b in problem.linear):
                problem.set_linear(problem.linear + [boundary_hold])
        budget = iterations if round_index == 0 else max(1, iterations // 2)   # extra rounds: half budget
        lm = levenberg_marquardt(problem, x, max_iterations=budget, backend=backend,
                                 progress=report("optimisation"), stop=satisfied,
                                 penalty_decay=penalty_decay, penalty_floor=penalty_floor,
                                 stop_at_start=round_index == 0)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history if not history else lm.history[1:])
        off = float(surface_distances(unknowns.view(x, "M")[classes[rep]], reference).max()) / reference_diagonal
        if off <= 0.5 * tolerances.surface_err_max:
            break
    shape = [b for b in problem.linear if b.name in _kinds.SHAPE_BLOCKS]

    def polish(x, iterations):
        return levenberg_marquardt(problem, x, max_iterations=iterations, backend=backend, progress=report("polish"),
                                   stop=satisfied, penalty_decay=penalty_decay, penalty_floor=penalty_floor,
                                   stop_at_start=False)

    for _ in range(_kinds.POLISH_ROUNDS if shape else 0):
        if satisfied(x):
            break
        # polish (iterated Tikhonov): the kept shape terms of C kirigami hold the constraints at
        # ~1e-5. Dropping them lets Gauss-Newton land on the constraints along rough directions
        # (K of T off by 90 % after 5 steps, measured); re-centred on the current x they keep the
        # correction fair and only its size shrinks round by round
        for block in shape:
            problem.replace_linear(replace(block, b=block.A @ x))
        lm = polish(x, _kinds.POLISH_ITERATIONS)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history[1:])
    M_now, Mbar_now = positions(x)
    if shape and (edge_length_error(M_now, Mbar_now, edges) > tolerances.l_err
                  or float(face_planarity(M_now, topology.faces, scale).max()) > tolerances.planarity_max):
        # last resort, so that C converges where the re-centred rounds stall (torus 6x6: L-Err 5e-5):
        # the shape terms go and K read off M-bar is no longer to be trusted
        problem.set_linear([b for b in problem.linear if b.name not in _kinds.SHAPE_BLOCKS])
        lm = polish(x, 3 * _kinds.POLISH_ITERATIONS)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history[1:])
    lm.iterations, lm.history = total, history
    M, Mbar = positions(lm.x)
    M, Mbar = np.array(M), np.array(Mbar)
    metrics, failed, planarity = verify(M, Mbar, topology, base.faces, reference, tolerances)
    metrics, failed, kind_report = _kinds.post_verify(M, topology, base.faces, metrics, failed, tolerances,
                                                      collisions=collisions)
    Bbar = hole_centre_operator(topology.base_vertex, base.n_vertices) @ Mbar
    seconds = time.perf_counter() - start
    parameters = {"type": topology.kind, "sf": float(sf.mean()) if np.ptp(sf) == 0 else sf.tolist(),
                  "w_fair": w_fair, "w_prox": w_prox, "w_planarity": w_planarity, "height": height, "minimal_height": minimal_height, "cb_parity": cb_parity,
                  "iterations_max": iterations, "penalty_decay": penalty_decay, "penalty_floor": penalty_floor, "backend": lm.backend, "lm_message": lm.message,
                  "correspondence_iterations": corr.iterations, "correspondence_residual": corr.residual,
                  "timings": {k: round(v, 4) for k, v in lm.seconds.items()},
                  "residual_by_block": lm.residual_by_block}
    parameters.update(pyramid=pyramid, hexagons=bool(hexagons), proximity=proximity, **kind_report)
    if principal is not None:
        parameters["principal_net"] = principal
    if origin is not None:
        parameters["cuts"] = [np.asarray(c).tolist() for c in cuts]
        if auto_cuts:
            parameters["umbilic_cuts"] = [np.asarray(c).tolist() for c in auto_cuts]
        parameters["cut_origin"] = origin.tolist()
    result = KirigamiResult(topology=topology, base=base, M=M, Mbar=Mbar, B=M[rep], Bbar=Bbar, metrics=metrics,
                            converged=not failed, failed=failed, iterations=lm.iterations, seconds=seconds,
                            parameters=parameters, history=tuple(lm.history), face_planarity=planarity)
    if failed:
        from .diagnosis import attach_diagnosis
        attach_diagnosis(result, reference, tolerances, corr.eta2, principal)
    return result
