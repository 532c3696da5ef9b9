"""solve(): design -> :func:`build_problem` -> :func:`optimise` -> :func:`polish` -> :func:`verified_result`.

A result with flipped or overlapping faces of M-bar (or, for the kinds that ask, colliding boxes of M)
goes through :func:`repair` and is verified again. For kinds with ``KindSpec.retry_height``, a result
that still fails without collisions, with boxes below the wished height, is solved once more with boxes
that much higher (unless the height was given).

build_problem makes the topology, correspondence, initial M and M-bar and energy blocks.

The kind (:mod:`kirigami_fab.kinds`) gives the defaults, the topology and its own blocks, initial
fix-ups, checks and polish; the options any kind takes add theirs (:mod:`.solver.extras`).
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .errors import DesignError
from .kinds import BlockInputs, KindSpec, KindWarning, build_topology, get_kind
from .kinds.needs import check_principal, faces_off_principal, umbilic_cuts, umbilic_vertices
from .mesh.combinatorics import polyline_triples
from .mesh.proximity import MeshReference, as_proximity, reference_for
from .mesh.quadmesh import QuadMesh
from .mesh.surfaces import DesignSurface
from .result import KirigamiResult
from .solver import extras
from .solver import timings as _timings
from .solver.auto_cut import CUT_ORIENTATION_SHARE, AutoCuts, distortion_cuts
from .solver.repair import repair_defects, unfold_flipped_starts
from .solver.correspondence import Correspondence, base_correspondence
from .solver.energies.closure import closure_block
from .solver.energies.fairness import fairness_block, hole_centre_operator
from .solver.energies.isometry import isometry_block, unfolding_fit_block
from .solver.energies.orientation import corner_areas, corner_orientation_block, orientation_block, signed_areas
from .solver.energies.planarity import planarity_block
from .solver.energies.proximity import boundary_edges_of, boundary_proximity_block, proximity_block
from .solver.initialization import initial_kirigami
from .solver.blocks import Jacobian, LinearBlock
from .solver.lm import LeastSquaresProblem, levenberg_marquardt
from .solver.options import LMOptions, SolveOptions
from .solver.unknowns import Unknowns, kirigami_unknowns
from .solver.verify import (closest_points, edge_length_error, face_planarity, flipped_faces, mean_edge_length,
                            overlapping_pairs, surface_distances, verify)
from .topology.model import KirigamiTopology

ProgressCallback = Callable[[str, int, float], None]
#: the polish of kinds with shape terms (KindSpec.shape_blocks): its rounds and iterations per round
POLISH_ROUNDS, POLISH_ITERATIONS = 10, 10
#: past POLISH_ROUNDS the polish of C goes on, up to this many rounds, while a round still cuts the L-Err
#: to this share or less (a steady descent cut short, not a stall; docs/decisions.md, the polish of C)
POLISH_CONTINUATION_ROUNDS, POLISH_CONTINUATION_SHARE = 40, 0.95
#: the weight of the terms the polish re-centres drops by this factor per round
POLISH_WEIGHT_DECAY = 0.3
#: besides the kind's shape terms, the polish re-centres these (they then keep the correction tangential)
POLISH_RECENTRED = ("proximity", "boundary_proximity")
#: the polish of C pulls the base to the reference (foot points re-projected each round) at no less than this
#: weight, so the decaying rounds do not let it drift off (docs/decisions.md, the polish of C)
POLISH_PROXIMITY_FLOOR = 5e-3
#: a corner of an M-bar face is pushed back when its triangle loses more than this share of its initial area
CORNER_SHARE = 0.1
#: rounds of the hold on base vertices left off the reference (KindSpec.proximity_escalation), and the share of
#: the Pr-Err tolerance a vertex may stay off without its weight growing (docs/decisions.md, settling on the reference)
SETTLE_ROUNDS, SETTLE_TARGET_SHARE = 8, 0.5

__all__ = ["LMOptions", "Problem", "SolveOptions", "build_problem", "optimise", "polish", "settle", "solve",
           "verified_result"]


@dataclass(frozen=True, eq=False)
class Problem:
    """A design made ready to optimise.

    The kind, the resolved options (no None left), the base mesh (cut open along ``cuts``), the
    topology, the unknowns and the least-squares problem at ``x0``.
    """

    spec: KindSpec
    options: SolveOptions
    design: object
    original_base: QuadMesh
    base: QuadMesh
    topology: KirigamiTopology
    sf: np.ndarray                       # (m,) per base face
    cuts: tuple                          # all cuts (given and automatic), vertex indices of original_base
    auto_cuts: tuple                     # the automatic ones (umbilics)
    origin: np.ndarray | None            # original vertex of every vertex of the cut base mesh
    principal: dict | None               # how far the base mesh is from a principal net, if the kind asks
    correspondence: Correspondence
    classes: np.ndarray                  # (V,) unknown of M of every vertex (closing classes)
    unknowns: Unknowns
    scale: float                         # mean edge length of the base mesh
    least_squares: LeastSquaresProblem   # its linear blocks are replaced by the later stages
    reference: object                    # closest points on the reference surface (mesh.proximity)
    x0: np.ndarray
    boundary_hold: LinearBlock | None = None   # added from the second proximity round (KindSpec.boundary_proximity)
    distortion_cuts: AutoCuts | None = None    # the cuts against distortion (solver.auto_cut), among ``cuts``

    def positions(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M (V, 3), M-bar (V, 2)) of the unknowns ``x``."""
        return self.unknowns.view(x, "M")[self.classes], self.unknowns.view(x, "Mbar")

    def errors(self, x: np.ndarray) -> tuple[float, float]:
        """(L-Err, Pl-Err max) at ``x``, measured as the verification measures them."""
        M, Mbar = self.positions(x)
        edges = self.topology.edges
        planarity = face_planarity(M, self.topology.faces, mean_edge_length(M, edges))
        return edge_length_error(M, Mbar, edges), float(planarity.max())

    def satisfied(self, x: np.ndarray) -> bool:
        """The LM may stop: well inside the tolerances of L-Err and planarity.

        Planarity relative to the base mesh's mean edge, with a margin that covers M's shorter one.
        """
        M, Mbar = self.positions(x)
        tolerances = self.options.tolerances
        if edge_length_error(M, Mbar, self.topology.edges) > 0.1 * tolerances.l_err:
            return False
        return float(face_planarity(M, self.topology.faces, self.scale).max()) <= 0.5 * tolerances.planarity_max

    def outside_tolerances(self, x: np.ndarray) -> bool:
        """L-Err or planarity beyond its tolerance."""
        l_err, planarity = self.errors(x)
        tolerances = self.options.tolerances
        return l_err > tolerances.l_err or planarity > tolerances.planarity_max


@dataclass(frozen=True, eq=False)
class Iterate:
    """Where the optimisation stands.

    The unknowns, the LM iterations so far, the cost history and the last LM run's result.
    """

    x: np.ndarray
    iterations: int
    history: tuple
    lm: object
    repair: str | None = None      # what the local repair did (solver.repair), if it ran


@_timings.recorded
def solve(design, kind: str = "B", options: SolveOptions | None = None, *,
          progress: ProgressCallback | None = None) -> KirigamiResult:
    """Compute a box kirigami M and its unfolding M-bar from a quad base mesh or a built-in surface.

    ``design`` a :class:`QuadMesh` or a :class:`DesignSurface` (files are read by
    :mod:`kirigami_fab.io`); ``kind`` a registered kind (:func:`kirigami_fab.kinds.kind_names`,
    any case); ``options`` :class:`SolveOptions` (None: every setting the kind's);
    ``progress(stage, iteration, cost)`` is called as the stages run. The result is verified a
    posteriori: ``result.converged`` is true only when every tolerance holds (``result.failed``
    says which not).
    """
    start = time.perf_counter()
    result = _solve_once(design, kind, options, progress, start)
    spec = get_kind(kind)
    given = SolveOptions() if options is None else options
    # boxes too low for the design somewhere (the LM stalls or the sheet folds): all of them taller once.
    # Not where every box stands at least as high as wished (a slow LM, not low boxes) or boxes collide
    if (result.converged or spec.retry_height is None or given.height is not None
            or result.metrics.colliding_pairs or not result.metrics.box_height_min < result.parameters["height"]):
        return result
    height = spec.retry_height * float(result.parameters["height"])
    retried = _solve_once(design, kind, replace(given, height=height), progress, start)
    first = "; ".join(result.failed)
    if retried.converged:
        retried.parameters["height_retry"] = (f"solved again with boxes {spec.retry_height:g}x as high "
                                              f"(--height {height:.2g}): at height {result.parameters['height']:g} "
                                              f"it did not converge ({first})")
        return replace(retried, iterations=result.iterations + retried.iterations)
    result.parameters["height_retry"] = (f"tried again with --height {height:.2g}: not converged either "
                                         f"({'; '.join(retried.failed)})")
    return replace(result, seconds=time.perf_counter() - start)


def _solve_once(design, kind, options, progress, start) -> KirigamiResult:
    """One solve at the given options, redone as one sheet where the kind asks and its automatic cuts fail."""
    problem, result = _solved(design, kind, options, start, progress)
    if result.converged or problem.distortion_cuts is None or not problem.spec.retry_uncut:
        return result
    # the automatic cuts did not lead to a solution: the whole sheet may (KindSpec.retry_uncut)
    _, uncut = _solved(design, kind, replace(options or SolveOptions(), auto_cuts=False), start, progress)
    if not uncut.converged:
        return result
    uncut.parameters["auto_cuts_dropped"] = (
        f"{problem.distortion_cuts.line.split(';')[0]}, but cut open it did not converge "
        f"({'; '.join(result.failed)}); solved as one sheet instead")
    return uncut


def _solved(design, kind, options, start: float, progress) -> tuple[Problem, KirigamiResult]:
    """The problem and its verified result (repaired where a few faces of M-bar flipped or overlap, or boxes collide)."""
    problem = build_problem(design, kind, options, progress=progress)
    state = optimise(problem, progress=progress)
    state = polish(problem, state, progress=progress)
    state = settle(problem, state, progress=progress)
    result = verified_result(problem, state, time.perf_counter() - start)
    collisions = problem.spec.repair_collisions and result.metrics.colliding_pairs
    if result.converged or not (result.metrics.flipped_faces or result.metrics.overlapping_pairs or collisions):
        return problem, result
    repaired = repair(problem, state, progress=progress)
    if repaired.x is state.x:                       # nothing to repair, or the repair not kept
        if repaired.repair is not None:
            result.parameters["repair"] = repaired.repair
        return problem, result
    return problem, verified_result(problem, repaired, time.perf_counter() - start)


# ---- the problem -----------------------------------------------------------------------------------
def _as_base(design) -> tuple[QuadMesh, tuple]:
    """The base mesh and the reference surface (vertices, triangles) for Pr-Err."""
    if isinstance(design, DesignSurface):
        return design.base_mesh(), design.reference_triangles()
    if isinstance(design, QuadMesh):
        return design, (np.asarray(design.vertices), design.triangles())
    raise DesignError(f"cannot solve a {type(design).__name__}; give a QuadMesh or a DesignSurface "
                      "(read a file with kirigami_fab.io.obj.read_quad_obj)")


def _per_face(value, n_faces: int, name: str) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=np.float64), (n_faces,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=np.float64)
    if array.shape != (n_faces,):
        raise DesignError(f"{name} must be a number or one value per base face ({n_faces}), got shape {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array) | (array < 0) | (array > 1))
    if len(bad):
        raise DesignError(f"{name} of face {bad[0]} is {array[bad[0]]}; expected 0 <= {name} <= 1")
    return np.array(array)


def resolve_options(spec: KindSpec, options: SolveOptions, base: QuadMesh, at_umbilic: bool) -> SolveOptions:
    """``options`` with every None replaced by the kind's setting (with pyramid boxes, pyramids' over the kind's).

    The height by the kind's umbilic height over a star umbilic.
    """
    defaults = spec.solver_defaults(pyramid=options.pyramid)
    height = options.height
    if height is None:
        umbilic = spec.umbilic_height is not None and at_umbilic and not options.pyramid
        height = spec.umbilic_height if umbilic else defaults.height
    lm = options.lm
    lm = replace(lm, iterations=defaults.iterations if lm.iterations is None else lm.iterations,
                 lag_regularisers=defaults.lag_regularisers if lm.lag_regularisers is None else lm.lag_regularisers)
    return replace(options, height=height, lm=lm, pyramid=options.pyramid or spec.pyramid,
                   w_fair=defaults.w_fair if options.w_fair is None else options.w_fair,
                   w_planarity=defaults.w_planarity if options.w_planarity is None else options.w_planarity,
                   prefit_iterations=defaults.prefit_iterations if options.prefit_iterations is None
                   else options.prefit_iterations,
                   reprojection_rounds=1 if options.proximity == "surface" else options.reprojection_rounds)


def _stage_progress(progress: ProgressCallback | None, stage: str):
    return None if progress is None else (lambda k, cost, mu: progress(stage, k, cost))


def build_problem(design, kind: str = "B", options: SolveOptions | None = None, *,
                  progress: ProgressCallback | None = None, bbar_floor: bool = False) -> Problem:
    """The kind's topology over the design's base mesh (cut open where asked or needed), the base correspondence.

    The initial M and M-bar (prefitted) and the energy blocks, at ``x0``. ``bbar_floor``: B-bar's cells
    kept from flipping as on a cut sheet (see ``KindSpec.bbar_orientation``).
    """
    spec = get_kind(kind)
    given = options
    options = SolveOptions() if options is None else options
    if not isinstance(options, SolveOptions):
        raise DesignError(f"options must be SolveOptions, got {type(options).__name__}")
    original_base, default_reference = _as_base(design)
    reference = default_reference if options.reference is None else options.reference
    given_cuts = tuple(options.cuts or ())
    auto_cuts = tuple(umbilic_cuts(original_base, given_cuts)) if options.umbilic_cuts and spec.umbilic_cuts else ()
    if auto_cuts:
        ends = ", ".join(f"vertex {v} (valence {original_base.valence[v]})"
                         for v in sorted({int(c[0]) for c in auto_cuts}))
        warnings.warn(f"{original_base.source}: a {spec.name} kirigami does not unfold as one sheet at {ends}: "
                      f"its unfolding is cut along {len(auto_cuts)} mesh lines "
                      f"({sum(len(c) - 1 for c in auto_cuts)} edges), closed again in M "
                      "(umbilic_cuts=False, --no-umbilic-cuts, keeps one sheet)", KindWarning, stacklevel=3)
    distortion = distortion_cuts(original_base, spec.auto_cut_expansion if options.auto_cuts else None,
                                 given_cuts + auto_cuts)
    _timings.lap("auto_cuts")
    cuts = given_cuts + auto_cuts + (distortion.cuts if distortion is not None else ())
    at_umbilic = bool(auto_cuts) if spec.umbilic_cuts else len(umbilic_vertices(original_base)) > 0
    options = resolve_options(spec, options, original_base, at_umbilic)
    base, origin = extras.cut_design(original_base, list(cuts))
    defaults = spec.solver_defaults(pyramid=options.pyramid)
    sf = _per_face(0.0 if options.pyramid else extras.resolve_sf(options.sf, base, defaults.sf), base.n_faces, "sf")
    topology = build_topology(base, spec, cb_parity=options.cb_parity, pyramid=options.pyramid,
                              hexagons=options.hexagons, cut_origin=origin)
    # the principal net is that of the uncut mesh: the cuts close in M
    principal = check_principal(original_base, topology.kind) \
        if spec.needs.principal or spec.needs.principal_advised else None
    _timings.lap("topology")

    lm = options.lm
    corr = base_correspondence(base, topology.box_faces, sf, height=options.height,
                               minimal_height=options.minimal_height, floor_share=spec.expansion_floor,
                               orientation_share=CUT_ORIENTATION_SHARE if distortion is not None or bbar_floor else 0.0,
                               backend=lm.backend,
                               progress=_stage_progress(progress, "correspondence"))
    _timings.lap("correspondence")
    B = np.asarray(base.vertices)
    M0, Mbar0 = initial_kirigami(topology, base.faces, B, corr.Bbar, corr.eta2, sf)
    if spec.adjust_initial is not None:
        M0 = spec.adjust_initial(topology, base.faces, B, M0)
    Mbar0 = extras.pyramid_flaps(topology, base.faces, M0, Mbar0, corr.Bbar)

    classes = topology.closing_classes if options.merge_closing else np.arange(topology.n_vertices)
    M_class0 = _class_means(M0, classes)
    _timings.lap("init")
    unknowns = kirigami_unknowns(topology, classes)
    scale = base.mean_edge_length
    # faces of M-bar may not flip: pushed back when they lose most of their initial area
    min_area = 0.25 * np.maximum(signed_areas(Mbar0, topology.faces), 0.0)
    if options.repair_defects:
        min_area = unfold_flipped_starts(min_area, M0, Mbar0, topology.faces)
    # nor turn a corner reflex while keeping their area (a collapsing box-top edge: a bow-tie)
    min_corner = CORNER_SHARE * np.maximum(corner_areas(Mbar0, topology.faces), 0.0) if CORNER_SHARE > 0 else None
    inputs = BlockInputs(topology, unknowns, classes, base, scale, options.w_fair, options.w_prox)
    nonlinear, linear = common_blocks(inputs, options, M_class0, min_area, min_corner)
    reference_object = None
    if options.proximity == "surface":
        # a given reference is the surface to stay on, not the design's own (analytic or base mesh)
        reference_object = MeshReference(*reference) if options.reference is not None \
            else reference_for(design, base, origin)
    nonlinear, linear = extras.option_blocks(inputs, nonlinear, linear, reference_object=reference_object,
                                             original_base=original_base)
    if spec.extra_blocks is not None:
        more_nonlinear, more_linear = spec.extra_blocks(inputs)
        nonlinear, linear = nonlinear + list(more_nonlinear), linear + list(more_linear)
    least_squares = LeastSquaresProblem(unknowns, nonlinear, linear, lag_regularisers=lm.lag_regularisers)
    boundary_hold = None
    if spec.boundary_proximity:
        rep = topology.base_vertex_class
        boundary_hold = boundary_proximity_block(unknowns, classes[rep], B, np.asarray(base.vertex_normals),
                                                 boundary_edges_of(base, original_base, origin), scale,
                                                 options.w_prox)
    reference = as_proximity(reference)          # closest-point tree built once for the whole solve
    _timings.lap("blocks")
    if options.prefit_iterations > 0:
        Mbar0 = prefit_unfolding(topology, M_class0[classes], Mbar0, min_area, scale, options.prefit_iterations,
                                 lm.backend, _stage_progress(progress, "unfolding"))
        _timings.lap("prefit")
    problem = Problem(spec=spec, options=options, design=design, original_base=original_base, base=base,
                      topology=topology, sf=sf, cuts=cuts, auto_cuts=auto_cuts, origin=origin, principal=principal,
                      correspondence=corr, classes=classes, unknowns=unknowns, scale=scale,
                      least_squares=least_squares, reference=reference, x0=unknowns.pack(M=M_class0, Mbar=Mbar0),
                      boundary_hold=boundary_hold, distortion_cuts=distortion)
    # (4)-(5) flipped cells of B-bar and the prefitted M-bar folds over: built again with the floor the
    # automatic cuts use, kept when that start has fewer such faces (KindSpec.bbar_orientation)
    if bbar_floor or distortion is not None or not spec.bbar_orientation \
            or not flipped_faces(corr.Bbar, base.faces, 0.0).any():
        return problem
    defects = _start_defects(problem)
    if not defects:
        return problem
    floored = build_problem(design, kind, given, progress=progress, bbar_floor=True)
    return floored if _start_defects(floored) < defects else problem


def _start_defects(problem: Problem) -> int:
    """Flipped faces and overlapping face pairs of the problem's initial M-bar."""
    _, Mbar = problem.positions(problem.x0)
    faces = problem.topology.faces
    return int(flipped_faces(Mbar, faces, 0.0).sum()) + len(overlapping_pairs(Mbar, faces))


def _class_means(M0: np.ndarray, classes: np.ndarray) -> np.ndarray:
    """(classes, 3) the mean position of every closing class."""
    n_classes = int(classes.max()) + 1
    counts = np.bincount(classes, minlength=n_classes)
    M_class0 = np.zeros((n_classes, 3))
    np.add.at(M_class0, classes, M0)
    M_class0 /= counts[:, None]
    return M_class0


def common_blocks(inputs: BlockInputs, options: SolveOptions, M_class0: np.ndarray,
                  min_area: np.ndarray, min_corner: np.ndarray | None = None) -> tuple[list, list]:
    """The energies of every kind: isometry, planarity, orientation of faces and corners (nonlinear).

    Closure, fairness and tangent-plane proximity (linear).
    """
    topology, unknowns, classes, base, scale = inputs.topology, inputs.unknowns, inputs.classes, inputs.base, \
        inputs.scale
    rep = topology.base_vertex_class
    nonlinear = [isometry_block(unknowns, topology.faces, classes, scale)]
    if options.w_planarity > 0:
        nonlinear.append(planarity_block(unknowns, topology.faces, classes, scale, options.w_planarity,
                                         M_initial=M_class0))
    nonlinear.append(orientation_block(unknowns, topology.faces, min_area, scale, options.orientation_weight))
    if min_corner is not None:
        nonlinear.append(corner_orientation_block(unknowns, topology.faces, min_corner, scale,
                                                  options.orientation_weight))
    linear = [
        closure_block(unknowns, topology.closing_pairs, classes, scale),
        fairness_block(unknowns, polyline_triples(base), classes[rep], topology.base_vertex, base.n_vertices,
                       scale, options.w_fair),
        proximity_block(unknowns, classes[rep], np.asarray(base.vertices), np.asarray(base.vertex_normals), scale,
                        options.w_prox),
    ]
    return nonlinear, linear


def prefit_unfolding(topology, M0, Mbar0, min_area, scale, iterations, backend, progress):
    """Fit M-bar to the initial M with M held.

    The fitted regular unfoldings of Fig. 13 disagree where B-bar is strongly distorted; a few LM
    steps on M-bar alone (isometry to the faces of M, orientation kept) give the joint
    optimisation a sheet whose faces already match M's.
    """
    unknowns = Unknowns((("Mbar", topology.n_vertices, 2),))
    blocks = [unfolding_fit_block(unknowns, topology.faces, M0, scale),
              orientation_block(unknowns, topology.faces, min_area, scale)]
    problem = LeastSquaresProblem(unknowns, blocks, [])
    lm = levenberg_marquardt(problem, unknowns.pack(Mbar=Mbar0), max_iterations=iterations, backend=backend,
                             progress=progress, relative_decrease_tol=1e-2)
    return unknowns.view(lm.x, "Mbar").copy()


# ---- the stages ------------------------------------------------------------------------------------
def _run_lm(problem: Problem, x, iterations: int, stage: str, progress, *, stop_at_start: bool, stop=None):
    lm = problem.options.lm
    result = levenberg_marquardt(problem.least_squares, x, max_iterations=iterations, backend=lm.backend,
                                 progress=_stage_progress(progress, stage), stop=stop or problem.satisfied,
                                 penalty_decay=lm.penalty_decay, penalty_floor=lm.penalty_floor,
                                 stop_at_start=stop_at_start)
    _timings.add_lm(result.seconds)
    return result


def optimise(problem: Problem, *, progress: ProgressCallback | None = None) -> Iterate:
    """The joint optimisation in rounds.

    When base vertices have slid off the reference along the fixed tangent planes, the proximity
    foot points are re-projected onto it, boundary vertices are held across the boundary
    (``Problem.boundary_hold``) and the LM goes on. A round the hold leaves outside the L-Err or
    planarity tolerance gets re-centred rounds of the soft terms (:func:`_recentred_rounds`), and where
    they do not reach the tolerances either, it is run again without the hold (on a 110 degree sphere
    cap it cost B its planarity, Pl-Err 1.6e-2). A kind with ``planarity_escalation`` weighs planarity
    that much from the second round on where the first one left it outside its tolerance.
    """
    options, unknowns, classes = problem.options, problem.unknowns, problem.classes
    rep = problem.topology.base_vertex_class
    x, total, history, lm = problem.x0, 0, [], None
    escalate = problem.spec.planarity_escalation is not None
    for round_index in range(max(1, options.reprojection_rounds)):
        if round_index and escalate and problem.errors(x)[1] > options.tolerances.planarity_max:
            _weigh_planarity(problem.least_squares, problem.spec.planarity_escalation / max(options.w_planarity, 1e-300))
            escalate = False
        if round_index:
            feet, normals = closest_points(unknowns.view(x, "M")[classes[rep]], problem.reference)
            problem.least_squares.replace_linear(proximity_block(unknowns, classes[rep], feet, normals, problem.scale,
                                                                 options.w_prox))
            hold = problem.boundary_hold
            if hold is not None and hold.n_rows and all(b.name != hold.name for b in problem.least_squares.linear):
                problem.least_squares.set_linear(problem.least_squares.linear + [hold])
        budget = options.lm.iterations if round_index == 0 else max(1, options.lm.iterations // 2)
        lm = _run_lm(problem, x, budget, "optimisation", progress, stop_at_start=round_index == 0)
        hold = problem.boundary_hold
        if (round_index and hold is not None and any(b.name == hold.name for b in problem.least_squares.linear)
                and not problem.spec.shape_blocks and problem.outside_tolerances(lm.x)):
            # first the soft terms re-centred (they then only shape the correction), else without the hold
            hold_round, kept = lm, list(problem.least_squares.linear)
            recentred = _recentred_rounds(problem, hold_round.x, POLISH_RECENTRED, progress)
            problem.least_squares.set_linear(kept)
            total += hold_round.iterations + recentred.iterations
            if not problem.outside_tolerances(recentred.x):
                history.extend(hold_round.history[1:])
                history.extend(recentred.history)
                x, lm = recentred.x, recentred.lm or hold_round
                break
            problem.least_squares.set_linear([b for b in problem.least_squares.linear if b.name != hold.name])
            problem = replace(problem, boundary_hold=None)
            lm = _run_lm(problem, x, budget, "optimisation", progress, stop_at_start=False)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history if not history else lm.history[1:])
        off = float(surface_distances(unknowns.view(x, "M")[classes[rep]], problem.reference).max())
        if off / problem.reference.bbox_diagonal <= 0.5 * options.tolerances.surface_err_max \
                and not (escalate and problem.errors(x)[1] > options.tolerances.planarity_max):
            break
    _timings.lap("lm")
    return Iterate(x=x, iterations=total, history=tuple(history), lm=lm)


def _weigh_planarity(least_squares: LeastSquaresProblem, factor: float) -> None:
    """The planarity block's weight times ``factor`` (>= 1) from now on (KindSpec.planarity_escalation)."""
    root = np.sqrt(max(factor, 1.0))
    for index, block in enumerate(least_squares.nonlinear):
        if block.name == "planarity":
            def evaluate(x, _evaluate=block.evaluate):
                j = _evaluate(x)
                return Jacobian(root * j.r, j.rows, j.cols, root * j.vals)
            least_squares.nonlinear[index] = replace(block, evaluate=evaluate)


def _recentred_rounds(problem: Problem, x: np.ndarray, names, progress, *, continuation: bool = False,
                      anchored: bool = False) -> Iterate:
    """Iterated Tikhonov on the linear blocks named ``names``.

    Re-centred on the current x they only shape the correction, which shrinks round by round, faster
    as their weight drops (POLISH_WEIGHT_DECAY per round). Returns the last x, the iterations, the
    cost history and the last LM result (None when x was satisfied already); the blocks stay as the
    last round left them. With ``continuation`` the rounds go on past POLISH_ROUNDS while the L-Err
    still falls fast (POLISH_CONTINUATION_ROUNDS, POLISH_CONTINUATION_SHARE).
    """
    least_squares = problem.least_squares
    blocks = [b for b in least_squares.linear if b.name in names]
    total, history, lm, falling = 0, [], None, False
    for round_index in range(POLISH_CONTINUATION_ROUNDS if continuation else POLISH_ROUNDS):
        if problem.satisfied(x) or (round_index >= POLISH_ROUNDS and not falling):
            break
        l_err = problem.errors(x)[0]
        weight = POLISH_WEIGHT_DECAY ** (0.5 * round_index)
        for block in blocks:
            if anchored and block.name == "proximity":
                block, held = _reprojected_proximity(problem, x), max(weight, POLISH_PROXIMITY_FLOOR)
                least_squares.replace_linear(replace(block, A=held * block.A, b=held * block.b))
                continue
            least_squares.replace_linear(replace(block, A=weight * block.A, b=weight * (block.A @ x)))
        lm = _run_lm(problem, x, POLISH_ITERATIONS, "polish", progress, stop_at_start=False)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history[1:])
        falling = problem.errors(x)[0] <= POLISH_CONTINUATION_SHARE * l_err
    return Iterate(x=x, iterations=total, history=tuple(history), lm=lm)


def _reprojected_proximity(problem: Problem, x: np.ndarray, weight=None) -> LinearBlock:
    """The proximity block with its foot points re-projected onto the reference from ``x`` (at ``weight``: w_prox)."""
    rep = problem.classes[problem.topology.base_vertex_class]
    feet, normals = closest_points(problem.unknowns.view(x, "M")[rep], problem.reference)
    return proximity_block(problem.unknowns, rep, feet, normals, problem.scale,
                           problem.options.w_prox if weight is None else weight)


def _base_off(problem: Problem, x: np.ndarray) -> np.ndarray:
    """(n_base,) distance of every base vertex of M to the reference, relative to its bounding-box diagonal."""
    rep = problem.classes[problem.topology.base_vertex_class]
    return surface_distances(problem.unknowns.view(x, "M")[rep], problem.reference) / problem.reference.bbox_diagonal


def settle(problem: Problem, state: Iterate, *, progress: ProgressCallback | None = None) -> Iterate:
    """Base vertices left off the reference (Pr-Err) pulled back, where L-Err and planarity hold.

    Kinds with ``KindSpec.proximity_escalation`` (:func:`_settle_rounds`). Kept only where it ends with a
    lower Pr-Err inside the L-Err and planarity tolerances (docs/decisions.md, settling on the reference).
    """
    if not _settles(problem, state.x):
        return state
    kept = list(problem.least_squares.linear)
    x, iterations, history, lm = _settle_rounds(problem, state.x, problem.satisfied, progress, "settle")
    _timings.lap("lm")
    if _base_off(problem, x).max() >= _base_off(problem, state.x).max() or problem.outside_tolerances(x):
        problem.least_squares.set_linear(kept)
        return state
    return Iterate(x=x, iterations=state.iterations + iterations, history=state.history + tuple(history), lm=lm)


def _settles(problem: Problem, x: np.ndarray) -> bool:
    """The kind settles (KindSpec.proximity_escalation) and ``x`` is off the reference inside L-Err and planarity."""
    if problem.spec.proximity_escalation is None or problem.options.proximity != "plane":
        return False
    tolerance = problem.options.tolerances.surface_err_max
    return _base_off(problem, x).max() > tolerance and not problem.outside_tolerances(x)


def _settle_rounds(problem: Problem, x: np.ndarray, satisfied, progress, stage: str):
    """Up to SETTLE_ROUNDS rounds: foot points re-projected, the proximity weight of the vertices still off grown.

    Every vertex more than SETTLE_TARGET_SHARE of the tolerance off the reference has its weight grow by
    ``KindSpec.proximity_escalation`` each round; the others keep w_prox. The first pull costs L-Err and
    planarity, the later rounds give them back at the weights reached. Ends when ``satisfied`` and every
    vertex is within the share. Returns (x, iterations, cost history, last LM result); the proximity
    block stays as the last round left it.
    """
    factor = problem.spec.proximity_escalation
    target = SETTLE_TARGET_SHARE * problem.options.tolerances.surface_err_max
    off = _base_off(problem, x)
    boost = np.ones(len(off))
    total, history, lm = 0, [], None

    def near(y):
        return satisfied(y) and _base_off(problem, y).max() <= target

    for _ in range(SETTLE_ROUNDS):
        boost[off > target] *= factor
        problem.least_squares.replace_linear(_reprojected_proximity(problem, x, problem.options.w_prox * boost))
        lm = _run_lm(problem, x, POLISH_ITERATIONS, stage, progress, stop_at_start=False, stop=near)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history[1:])
        off = _base_off(problem, x)
        if near(x):
            break
    return x, total, history, lm


def polish(problem: Problem, state: Iterate, *, progress: ProgressCallback | None = None) -> Iterate:
    """Kinds with shape terms (``KindSpec.shape_blocks``, C): iterated Tikhonov.

    The kept shape terms and the proximity terms hold the constraints at ~1e-5; re-centred on the
    current x (:func:`_recentred_rounds`) they keep the correction fair and tangential. Where that
    stalls, the last resort drops the shape terms (and K read off M-bar is no longer to be trusted).
    See docs/decisions.md, the polish of C.
    """
    least_squares, shape_names = problem.least_squares, problem.spec.shape_blocks
    if not any(b.name in shape_names for b in least_squares.linear):
        return state
    rounds = _recentred_rounds(problem, state.x, shape_names + POLISH_RECENTRED, progress, continuation=True,
                               anchored=True)
    x, total = rounds.x, state.iterations + rounds.iterations
    history, lm = list(state.history) + list(rounds.history), rounds.lm or state.lm
    if problem.outside_tolerances(x):
        least_squares.set_linear([b for b in least_squares.linear if b.name not in shape_names])
        lm = _run_lm(problem, x, 3 * POLISH_ITERATIONS, "polish", progress, stop_at_start=False)
        x, total = lm.x, total + lm.iterations
        history.extend(lm.history[1:])
    _timings.lap("lm")
    return Iterate(x=x, iterations=total, history=tuple(history), lm=lm)


def repair(problem: Problem, state: Iterate, *, progress: ProgressCallback | None = None) -> Iterate:
    """A few flipped or overlapping faces of M-bar re-seeded and optimised again (:mod:`.solver.repair`)."""
    if not problem.options.repair_defects:
        return state

    def run_lm(x, iterations, stop):
        lm = problem.options.lm
        result = levenberg_marquardt(problem.least_squares, x, max_iterations=iterations, backend=lm.backend,
                                     progress=_stage_progress(progress, "repair"), stop=stop,
                                     penalty_decay=lm.penalty_decay, penalty_floor=lm.penalty_floor,
                                     stop_at_start=False)
        if not _settles(problem, result.x):
            return result
        # pulling boxes apart may lift the base off the reference: settled with the repair's terms on
        y, iterations_more, _, settled = _settle_rounds(problem, result.x, stop, progress, "repair")
        if problem.spec.shape_blocks and problem.outside_tolerances(y):
            # the stiff kind (C) gives the L-Err back only as the polish does: its terms re-centred, decaying
            kept = list(problem.least_squares.linear)
            rounds = _recentred_rounds(problem, y, problem.spec.shape_blocks + POLISH_RECENTRED, progress)
            problem.least_squares.set_linear(kept)
            y, iterations_more = rounds.x, iterations_more + rounds.iterations
        return replace(settled, x=y, iterations=result.iterations + iterations_more)

    x, iterations, note = repair_defects(problem, state.x, run_lm,
                                         collisions=problem.spec.repair_collisions and problem.options.collisions)
    _timings.lap("repair")
    if note is None:
        return state
    return Iterate(x=x, iterations=state.iterations + iterations, history=state.history, lm=state.lm,
                   repair=note)


def verified_result(problem: Problem, state: Iterate, seconds: float) -> KirigamiResult:
    """Verify M and M-bar a posteriori (verify, the kind's checks, collisions) and report."""
    options, topology, base, spec = problem.options, problem.topology, problem.base, problem.spec
    M, Mbar = (np.array(a) for a in problem.positions(state.x))
    metrics, failed, planarity = verify(M, Mbar, topology, base.faces, problem.reference, options.tolerances)
    if spec.post_check is not None:
        metrics, failed = spec.post_check(M, topology, base.faces, metrics, failed, options.tolerances)
    failed, kind_report = tuple(failed), {}
    if options.collisions:
        metrics, failed, kind_report = extras.collision_check(M, topology, metrics, failed)
    Bbar = hole_centre_operator(topology.base_vertex, base.n_vertices) @ Mbar
    _timings.lap("verify")
    lm, corr, sf = state.lm, problem.correspondence, problem.sf
    parameters = {"type": topology.kind, "sf": float(sf.mean()) if np.ptp(sf) == 0 else sf.tolist(),
                  "w_fair": options.w_fair, "w_prox": options.w_prox, "w_planarity": options.w_planarity,
                  "height": options.height, "minimal_height": options.minimal_height, "cb_parity": options.cb_parity,
                  "iterations_max": options.lm.iterations, "penalty_decay": options.lm.penalty_decay,
                  "penalty_floor": options.lm.penalty_floor, "backend": lm.backend, "lm_message": lm.message,
                  "correspondence_iterations": corr.iterations, "correspondence_residual": corr.residual,
                  "residual_by_block": lm.residual_by_block}
    parameters.update(pyramid=options.pyramid, hexagons=bool(options.hexagons), proximity=options.proximity,
                      **kind_report)
    if problem.principal is not None:
        parameters["principal_net"] = problem.principal
    if state.repair is not None:
        parameters["repair"] = state.repair
    if problem.origin is not None:
        parameters["cuts"] = [np.asarray(c).tolist() for c in problem.cuts]
        if problem.auto_cuts:
            parameters["umbilic_cuts"] = [np.asarray(c).tolist() for c in problem.auto_cuts]
        if problem.distortion_cuts is not None:
            parameters["auto_cuts"] = problem.distortion_cuts.as_dict()
        parameters["cut_origin"] = problem.origin.tolist()
    rep = topology.base_vertex_class
    result = KirigamiResult(topology=topology, base=base, M=M, Mbar=Mbar, B=M[rep], Bbar=Bbar, metrics=metrics,
                            converged=not failed, failed=failed, iterations=state.iterations, seconds=seconds,
                            parameters=parameters, history=tuple(state.history), face_planarity=planarity)
    if failed:
        from .solver.diagnosis import attach_diagnosis

        principal = problem.principal
        off = faces_off_principal(problem.original_base) if principal and not principal["principal"] else ()
        attach_diagnosis(result, problem.reference, options.tolerances, corr.eta2, principal, off)
    return result
