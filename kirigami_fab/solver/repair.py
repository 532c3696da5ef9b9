"""Repair of local defects: a few faces of M-bar flipped or overlapping after the joint optimisation.

The LM stops once L-Err and planarity are within tolerance; a face that flipped on the way (the
orientation term only pushes back faces shrinking towards a flip, it does not pull a flipped one
through) stays flipped, and a large solve then fails on a handful of faces. Faces that start
flipped get a floor from their area in the initial M (:func:`unfold_flipped_starts`). After the
solve, the repair takes the base faces at fault and ``RING`` rings of base faces around them and
runs the LM again with a stronger orientation floor on the region's faces
(:func:`repair_orientation_block`) until the region is free of defects and the tolerances hold
(optionally from the initial unfolding there, :func:`reseed_region`; off by default). For the kinds
that ask (``KindSpec.repair_collisions``), boxes that collide in M are defects too: each colliding
pair gets a plane between the two boxes that both must keep to (:func:`separating_planes`). The result
is kept only when it has fewer defects and no error beyond its tolerance that the solve had not
(docs/decisions.md, local defect repair).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.sparse import coo_matrix

from .collision import find_collisions
from .energies.orientation import orientation_block, signed_areas
from .energies.separation import separation_block
from .verify import flipped_faces, overlapping_pairs, surface_distances

#: rings of base faces (sharing a vertex) around the faces at fault that are re-optimised
RING = 2
#: at most this many base faces at fault (and this share of all) count as local
MAX_FAULT_FACES, MAX_FAULT_SHARE = 40, 0.1
#: the region's faces are pushed back below this share of their initial area ...
REPAIR_AREA_SHARE = 0.5
#: ... with this weight (the solve's orientation term has 1)
REPAIR_WEIGHT = 100.0
#: LM iterations of a round (the floor stays on: docs/decisions.md, local defect repair)
REPAIR_ITERATIONS = 40
#: rounds of repair at most (each on the defects the last one left)
ROUNDS = 3
#: colliding boxes are pushed this share of the mean base edge apart, each to its side of their plane
SEPARATION_MARGIN = 0.02
#: with this weight (the isometry term has 1)
SEPARATION_WEIGHT = 100.0


@dataclass(frozen=True)
class Defects:
    """Faces of M-bar at fault: flipped ones and overlapping pairs (topology face indices)."""

    flipped: np.ndarray
    overlapping: np.ndarray          # (k, 2)
    # (c, 2) base faces whose boxes collide in M (only when the repair is asked to look at collisions)
    colliding: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))

    @property
    def faces(self) -> np.ndarray:
        return np.unique(np.concatenate([self.flipped, self.overlapping.ravel()])).astype(np.int64)

    def base_faces(self, topology) -> np.ndarray:
        """The base faces at fault."""
        return np.unique(np.concatenate([topology.face_base[self.faces], self.colliding.ravel()])).astype(np.int64)

    @property
    def count(self) -> int:
        return len(self.flipped) + len(self.overlapping) + len(self.colliding)


def find_defects(problem, x: np.ndarray, collisions: bool = False) -> Defects:
    """The flipped faces and overlapping face pairs of M-bar at ``x``, as the verification counts them.

    With ``collisions``, also the base faces whose boxes collide in M (the verification's check).
    """
    M, Mbar = problem.positions(x)
    faces = problem.topology.faces
    zero = problem.options.tolerances.zero_area * problem.scale**2
    colliding = np.asarray(find_collisions(M, problem.topology).box_pairs, dtype=np.int64).reshape(-1, 2) \
        if collisions else np.zeros((0, 2), dtype=np.int64)
    return Defects(np.flatnonzero(flipped_faces(Mbar, faces, zero)), overlapping_pairs(Mbar, faces), colliding)


def separating_planes(problem, x: np.ndarray, box_pairs: np.ndarray):
    """(corners, normals, offsets) keeping every pair of boxes (base faces) on the two sides of a plane.

    The plane of boxes a and b runs through the corners of M they share (their common base edge or
    vertex), else midway between them along the line from b's centre to a's; its normal is that
    line, square to the common edge. Each box's other corners are to stay on its side
    (:func:`kirigami_fab.solver.energies.separation.separation_block`).
    """
    topology = problem.topology
    P = problem.unknowns.view(x, "M")
    corners, normals, offsets = [], [], []
    for a, b in np.asarray(box_pairs, dtype=np.int64).reshape(-1, 2):
        ca = np.unique(problem.classes[topology.faces[topology.face_base == a]])
        cb = np.unique(problem.classes[topology.faces[topology.face_base == b]])
        shared = np.intersect1d(ca, cb)
        own_a, own_b = np.setdiff1d(ca, shared), np.setdiff1d(cb, shared)
        u = P[own_a].mean(axis=0) - P[own_b].mean(axis=0)
        if len(shared) >= 2:
            along = P[shared] - P[shared].mean(axis=0)
            edge = np.linalg.svd(along, full_matrices=False)[2][0]
            u = u - (u @ edge) * edge
        length = np.linalg.norm(u)
        if not length > 0:
            continue
        u = u / length
        if len(shared):
            c = float(u @ P[shared].mean(axis=0))
        else:
            c = 0.5 * float((P[own_a] @ u).min() + (P[own_b] @ u).max())
        corners += [own_a, own_b]
        normals += [np.broadcast_to(u, (len(own_a), 3)), np.broadcast_to(-u, (len(own_b), 3))]
        offsets += [np.full(len(own_a), c), np.full(len(own_b), -c)]
    if not corners:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0)
    return np.concatenate(corners), np.concatenate(normals), np.concatenate(offsets)


def grow_base_faces(base, seeds: np.ndarray, rings: int) -> np.ndarray:
    """(m,) bool: base faces within ``rings`` rings (sharing a vertex) of the ``seeds``."""
    m, n = base.n_faces, base.n_vertices
    incidence = coo_matrix((np.ones(base.faces.size), (np.repeat(np.arange(m), 4), base.faces.ravel())),
                           shape=(m, n)).tocsr()
    inside = np.zeros(m, dtype=bool)
    inside[seeds] = True
    for _ in range(rings):
        inside = (incidence @ (incidence.T @ inside.astype(float)) > 0) | inside
    return inside


def _similarity(source: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(s, R, t) with target ~ s R source + t, least squares (Umeyama, no reflection)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    a, b = source - mu_s, target - mu_t
    u, sigma, vt = np.linalg.svd(b.T @ a)
    d = np.sign(np.linalg.det(u @ vt))
    D = np.diag([1.0, d])
    R = u @ D @ vt
    s = float((sigma * np.diag(D)).sum() / max((a * a).sum(), 1e-300))
    return s, R, mu_t - s * (R @ mu_s)


def reseed_region(problem, x: np.ndarray, region_faces: np.ndarray) -> np.ndarray:
    """``x`` with the M-bar vertices inside the region taken from the initial unfolding ``problem.x0``.

    Fitted by a similarity to the region's rim (its vertices that faces outside the region share),
    which stay where they are.
    """
    topology, unknowns = problem.topology, problem.unknowns
    inside = np.zeros(topology.n_vertices, dtype=bool)
    inside[topology.faces[region_faces].ravel()] = True
    outside_faces = np.setdiff1d(np.arange(len(topology.faces)), region_faces)
    rim = np.zeros(topology.n_vertices, dtype=bool)
    rim[topology.faces[outside_faces].ravel()] = True
    rim &= inside
    moved = inside & ~rim
    if rim.sum() < 2 or not moved.any():
        return x
    start, now = unknowns.view(problem.x0, "Mbar"), unknowns.view(x, "Mbar")
    s, R, t = _similarity(start[rim], now[rim])
    out = np.array(x)
    unknowns.view(out, "Mbar")[moved] = s * start[moved] @ R.T + t
    return out


def face_areas_3d(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F,) area of every quad (half the cross product of its diagonals)."""
    p = points[faces]
    return 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1)


def unfold_flipped_starts(min_area: np.ndarray, M0: np.ndarray, Mbar0: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The orientation floor of the solve, with faces the initial unfolding starts flipped pushed out too.

    Their floor is a quarter of their area in the initial M (the others keep theirs, a quarter of
    their initial area in M-bar). Without it a face that starts flipped is left out of the
    orientation term and ends flipped (the corner face of the 50 x 50 ellipsoid patch, CB).
    """
    flipped = signed_areas(Mbar0, faces) <= 0
    out = np.array(min_area)
    out[flipped] = 0.25 * face_areas_3d(M0, faces[flipped])
    return out


def repair_orientation_block(problem, region_faces: np.ndarray):
    """A one-sided orientation floor on the region's faces: REPAIR_AREA_SHARE of their area in the initial M.

    M's, not M-bar's: the initial unfolding may start a face flipped already (a flat corner face
    next to a box at a corner of valence 2), and M-bar is to be isometric to M.
    """
    topology = problem.topology
    M0, _ = problem.positions(problem.x0)
    floor = np.zeros(len(topology.faces))
    floor[region_faces] = REPAIR_AREA_SHARE * face_areas_3d(M0, topology.faces[region_faces])
    return replace(orientation_block(problem.unknowns, topology.faces, floor, problem.scale, REPAIR_WEIGHT),
                   name="orientation_repair")


def repair_defects(problem, x: np.ndarray, run_lm, *, reseed: bool = False, rounds: int = ROUNDS,
                   collisions: bool = False):
    """Repair a few flipped or overlapping faces of M-bar at ``x``: (x, iterations, note or None).

    ``run_lm(x, iterations, stop)`` runs the solve's LM on ``problem.least_squares``. Nothing is done
    (note None) when there are no defects, or too many to be local. Up to ``rounds`` rounds, each
    on the defects the last one left; the best round is kept when it beats ``x``. With
    ``collisions``, boxes colliding in M are defects as well, kept apart by planes
    (:func:`separating_planes`) that accumulate over the rounds.
    """
    defects = find_defects(problem, x, collisions)
    if not defects.count:
        return x, 0, None
    topology, base = problem.topology, problem.base
    limit = min(MAX_FAULT_FACES, max(4, MAX_FAULT_SHARE * base.n_faces))
    start_outside = _outside(problem, x, collisions)
    best, best_count, total, current, current_defects = x, defects.count, 0, x, defects
    best_outside = start_outside
    first_faults, regions, last_count = None, 0, defects.count
    planes = []
    for _ in range(rounds):
        at_fault = current_defects.base_faces(topology)
        if len(at_fault) > limit:
            break
        first_faults = at_fault if first_faults is None else first_faults
        region_base = grow_base_faces(base, at_fault, RING)
        regions = max(regions, int(region_base.sum()))
        if len(current_defects.colliding):
            planes.append(separating_planes(problem, current, current_defects.colliding))
        trial, iterations = _repair_round(problem, current, np.flatnonzero(region_base[topology.face_base]), run_lm,
                                          reseed, planes)
        total += iterations
        progress = find_defects(problem, trial, collisions)
        last_count = progress.count
        if progress.count >= current_defects.count and progress.count:
            break                         # the round did not help: another one would not either
        current, current_defects = trial, progress
        outside = _outside(problem, x=trial, surface=collisions)
        # kept with no error beyond its tolerance that the solve had not, and fewer defects or as few with fewer
        # errors (C's cad_sweep of the corpus: a round without collisions but with L-Err and planarity lost, where
        # only Pr-Err had been, was kept and then barred the converged round after it)
        fewer = current_defects.count < best_count or (current_defects.count == best_count and outside < best_outside)
        if fewer and outside <= start_outside:
            best, best_count, best_outside = trial, current_defects.count, outside
        if not current_defects.count and not outside:
            break                         # else the next round goes on from there, the planes kept
    if first_faults is None:
        return x, 0, None
    kept = best is not x
    what = "flipped or overlapping faces of M-bar" + (" or colliding boxes of M" if collisions else "")
    note = (f"local repair of {len(first_faults)} base faces at fault (up to {regions} re-optimised): "
            f"{defects.count} {what} -> {best_count if kept else last_count}"
            + ("" if kept else " (not kept)"))
    return best, total, note


def _outside(problem, x: np.ndarray, surface: bool) -> frozenset:
    """The errors of L-Err, planarity and, with ``surface``, Pr-Err beyond their tolerance.

    Pr-Err with ``surface``: pulling boxes apart may lift the base.
    """
    tolerances = problem.options.tolerances
    l_err, planarity = problem.errors(x)
    errors = {"L-Err"} if not l_err <= tolerances.l_err else set()
    if not planarity <= tolerances.planarity_max:
        errors.add("Pl-Err")
    if surface:
        M, _ = problem.positions(x)
        B = M[problem.topology.base_vertex_class]
        if not surface_distances(B, problem.reference).max() / problem.reference.bbox_diagonal \
                <= tolerances.surface_err_max:
            errors.add("Pr-Err")
    return frozenset(errors)


def _repair_round(problem, x, region, run_lm, reseed, planes=()):
    """One round: the region re-seeded (or not), then the LM with its orientation floor: (x, iterations).

    ``planes``: (corners, normals, offsets) of colliding boxes (:func:`separating_planes`), kept to as well.
    """
    topology = problem.topology
    least_squares = problem.least_squares
    nonlinear = list(least_squares.nonlinear)
    trial = reseed_region(problem, x, region) if reseed else np.array(x)
    zero = problem.options.tolerances.zero_area * problem.scale**2
    faces = topology.faces[region]
    extra = [repair_orientation_block(problem, region)]
    if len(planes):
        corners, normals, offsets = (np.concatenate(parts) for parts in zip(*planes, strict=True))
        extra.append(separation_block(problem.unknowns, corners, normals, offsets, SEPARATION_MARGIN * problem.scale,
                                      problem.scale, SEPARATION_WEIGHT))

    def done(y):
        if not problem.satisfied(y):
            return False
        _, Mbar = problem.positions(y)
        if len(planes) and np.any(extra[-1].evaluate(y).r < 0):
            return False
        return not flipped_faces(Mbar, faces, zero).any() and not len(overlapping_pairs(Mbar, faces))

    # the floor stays on to the end (one-sided: zero once the faces are large enough)
    least_squares.nonlinear = nonlinear + extra
    least_squares.n_nonlinear_rows = sum(b.n_rows for b in least_squares.nonlinear)
    try:
        lm = run_lm(trial, REPAIR_ITERATIONS, done)
    finally:
        least_squares.nonlinear = nonlinear
        least_squares.n_nonlinear_rows = sum(b.n_rows for b in nonlinear)
    return lm.x, lm.iterations
