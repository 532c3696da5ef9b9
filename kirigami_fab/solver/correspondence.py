"""Base-mesh correspondence B -> B-bar (paper 4.1.3).

Auxiliary meshes C, C-bar with face centres, an expansion eta_l^2 per box face, constraints (4)
and (5), solved by the same LM from an ARAP initial guess uniformly expanded so that the boxes
start with a non-zero height. When every face carries a box, a weak term keeps every face vertex
of C-bar at its cell's centre (as in C), which (4)-(5) alone do not.

(4)-(5) hold only in the least-squares sense; where that fit shrinks cells of B-bar well below
their base faces (hemispheres with valence-3 vertices: the cells inside the cones), the fit is redone
from there with the one-sided guard of :mod:`.energies.expanding`: every diagonal of C-bar grows
at least as much as boxes of the wished height need.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh.quadmesh import QuadMesh
from ..mesh.arap import expanding_flattening, singular_values
from .energies.expanding import diagonal_lengths, expanding_block, minimal_growth
from .energies.expansion import eta_floor_block, eta_target_block, expansion_block, face_centre_block
from .energies.orientation import orientation_block, signed_areas
from .energies.orthogonality import orthogonality_block
from .initialization import expansion_for_height
from .lm import LeastSquaresProblem, levenberg_marquardt
from .timings import phase
from .unknowns import Unknowns
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.sparse import csr_matrix

# how much the least-squares fit may shrink a diagonal of C before it is redone with the expanding
# guard (docs/decisions.md, shrink guard)
SHRINK_ALLOWED = 0.05

# weight of C-bar's face vertices at their B-bar cells' centres. Without it the fit on the generator's
# monkey-saddle net (150 quads) sheared the cells to 27..153 deg corners in 30 LM steps, its face
# vertices 2.9 edge lengths (median) off their cells; 1e-5 already holds them (4 steps). Weak, as it
# only removes that freedom: at 1e-2 the slit of a cut torus 8x8 (B) closes into one overlapping pair
CENTRE_WEIGHT = 1e-4


#: share of the expansion that boxes of the wished height need on their own cell which every box keeps
#: at least, unless the kind says otherwise (KindSpec.expansion_floor; docs/decisions.md, expansion floor)
FLOOR_SHARE = 0.1
#: where every face carries a box, a box whose fitted expansion falls below DIP_SHARE of the mean of the
#: boxes around it (sharing a vertex) is refitted with a floor at NEIGHBOUR_FLOOR_SHARE of that mean: a
#: flat box amid tall ones overlaps them in M-bar, while a region whose expansion is low all over unfolds
#: as it is
DIP_SHARE, NEIGHBOUR_FLOOR_SHARE = 0.5, 0.7


@dataclass(frozen=True)
class Correspondence:
    Bbar: np.ndarray       # (n, 2)
    Cbar: np.ndarray       # (m, 2)
    eta2: np.ndarray       # (m,) expansion of every face (0 for flat faces)
    iterations: int
    residual: float        # max |constraint| / mean edge length
    seconds: float


def vertex_pieces(faces: np.ndarray, n: int) -> np.ndarray:
    """(n,) label of the connected piece (faces joined at vertices) every vertex belongs to."""
    ring = np.roll(faces, -1, axis=1)
    graph = coo_matrix((np.ones(faces.size), (faces.ravel(), ring.ravel())), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def neighbour_mean(faces: np.ndarray, n_vertices: int, has_box: np.ndarray, value: np.ndarray) -> np.ndarray:
    """(m,) mean of ``value`` (m,) over the boxes that share a vertex with each face (0 where none do)."""
    m = len(faces)
    incidence = csr_matrix((np.ones(faces.size), (np.repeat(np.arange(m), faces.shape[1]), faces.ravel())),
                           shape=(m, n_vertices))
    adjacent = (incidence @ incidence.T).tocsr()
    adjacent.setdiag(0)
    adjacent.eliminate_zeros()
    adjacent.data[:] = 1.0
    boxes = has_box.astype(np.float64)
    count = adjacent @ boxes
    return (adjacent @ (boxes * value)) / np.maximum(count, 1.0)


def _flatten(V: np.ndarray, triangles: np.ndarray, faces: np.ndarray, scale: float) -> np.ndarray:
    """ARAP map of every piece (cuts may split the base mesh into several sheets), counter-clockwise.

    The pieces side by side along x with a gap of a few edge lengths (boxes grow into it).
    ``triangles`` starts with one triangulation of the faces (2 per quad), then the other splits.
    """
    piece = vertex_pieces(faces, len(V))
    disk = triangles[:2 * len(faces)]
    if piece.max() == 0:
        P = expanding_flattening(V, triangles, disk)
        if signed_areas(P, faces).sum() < 0:
            P[:, 0] *= -1                          # M-bar faces must run counter-clockwise
        return P
    out = np.zeros((len(V), 2))
    x_next = 0.0
    for k in range(int(piece.max()) + 1):
        verts = np.flatnonzero(piece == k)
        local = np.full(len(V), -1, dtype=np.int64)
        local[verts] = np.arange(len(verts))
        T = local[triangles[piece[triangles[:, 0]] == k]]
        P = expanding_flattening(V[verts], T, local[disk[piece[disk[:, 0]] == k]])
        if signed_areas(P, local[faces[piece[faces[:, 0]] == k]]).sum() < 0:
            P[:, 0] *= -1                          # M-bar faces must run counter-clockwise
        P = P - [P[:, 0].min() - x_next, P[:, 1].mean()]
        out[verts] = P
        x_next = P[:, 0].max() + 4.0 * scale
    return out


def base_correspondence(base: QuadMesh, box_faces: np.ndarray, sf: np.ndarray, *, height: float = 0.3,
                        target_weight: float = 1e-2, minimal_height: bool = False, iterations: int = 30,
                        floor_share: float = FLOOR_SHARE, orientation_share: float = 0.0, backend: str = "auto",
                        progress=None) -> Correspondence:
    """Compute B-bar and eta^2 for a base mesh whose faces ``box_faces`` carry boxes.

    ``height`` is the wished box height as a fraction of the mean edge length: it sets the target
    expansion eta^2 of every box (Fig. 13) that the low-weight target term keeps the solution near.
    With ``minimal_height`` the target is 0 (paper 5.1): boxes only as high as the surface needs.
    Every box keeps at least ``floor_share`` (0.02 with ``minimal_height``) of the expansion that a
    box of the wished height needs on its own cell, and a box far below the boxes around it a share
    of theirs (DIP_SHARE, NEIGHBOUR_FLOOR_SHARE: the fit is redone from there).
    With ``orientation_share`` > 0 a cell of B-bar is pushed back when it shrinks below that share of
    its area in the (expanded) flattening (solver.auto_cut: along cuts, (4)-(5) alone flip cells).
    """
    V = np.asarray(base.vertices)
    faces = base.faces
    scale = base.mean_edge_length
    # both diagonal splits of every quad: the flattening does not prefer one diagonal
    triangles = np.concatenate([base.triangles(), faces[:, [0, 1, 3]], faces[:, [1, 2, 3]]])
    with phase("flatten"):
        flat_map = _flatten(V, triangles, faces, scale)
    has_box = np.zeros(base.n_faces, dtype=bool)
    has_box[box_faces] = True
    share = 2.0 if has_box.all() else 1.0           # B edges grow by eta_j^2 + eta_l^2
    # the wished height is a fraction of the mean edge length, not of each cell's (docs/decisions.md,
    # per-cell targets)
    target_eta2 = expansion_for_height(scale, height * scale, sf[box_faces])
    # where ARAP compresses (stretch < 1) the boxes must make up for it: expand the whole map so
    # that 95 % of the triangles grow at least by the target expansion
    stretch_low = float(np.clip(np.percentile(singular_values(V, triangles, flat_map)[:, 1], 5), 0.33, 1.0))
    expansion = (1.0 + share * float(target_eta2.mean()) / scale) / stretch_low
    centre = flat_map.mean(axis=0)
    Bbar0 = centre + expansion * (flat_map - centre)
    Cbar0 = Bbar0[faces].mean(axis=1)

    face_eta = np.full(base.n_faces, -1, dtype=np.int64)
    face_eta[box_faces] = np.arange(len(box_faces))
    growth = (np.linalg.norm(Bbar0[np.roll(faces, -1, 1)] - Bbar0[faces], axis=2)
              - np.linalg.norm(V[np.roll(faces, -1, 1)] - V[faces], axis=2)).mean(axis=1) / share
    eta2_0 = np.maximum(growth[box_faces], 0.05 * target_eta2)

    unknowns = Unknowns((("Bbar", base.n_vertices, 2), ("Cbar", base.n_faces, 2), ("eta2", len(box_faces), 1)))
    blocks = [expansion_block(unknowns, V, np.asarray(base.face_centroids), base.edges, base.edge_faces,
                              face_eta, scale),
              orthogonality_block(unknowns, base.edges, base.edge_faces, scale)]
    # boxes keep at least a share of the expansion a box of the wished height needs on its own cell
    # (a box of zero height is no box)
    cell_edge = base.edge_lengths[base.halfedge_edge].reshape(faces.shape).mean(axis=1)[box_faces]
    cell_eta2 = expansion_for_height(cell_edge, height * cell_edge, sf[box_faces])
    floor = (0.02 if minimal_height else floor_share) * cell_eta2
    floor_index = len(blocks)
    blocks.append(eta_floor_block(unknowns, floor, scale))
    linear = [eta_target_block(unknowns, 0.0 * target_eta2 if minimal_height else target_eta2, scale, target_weight)]
    # C-bar's face vertices stay at their cells' centres (else the fit shears B-bar, see face_centre_block).
    # Only where every face carries a box, like the guard below (docs/decisions.md, face centres of C-bar)
    if has_box.all():
        linear.append(face_centre_block(unknowns, faces, scale, CENTRE_WEIGHT))
    if orientation_share > 0:
        blocks.append(orientation_block(unknowns, faces, orientation_share * np.maximum(signed_areas(Bbar0, faces), 0.0),
                                        scale, unknown="Bbar", name="bbar_orientation"))
    problem = LeastSquaresProblem(unknowns, blocks, linear)
    x0 = unknowns.pack(Bbar=Bbar0, Cbar=Cbar0, eta2=eta2_0)
    lm_options = dict(max_iterations=iterations, backend=backend, progress=progress,
                      cost_tol=0.5 * (1e-10) ** 2 * problem.n_nonlinear_rows, relative_decrease_tol=1e-3)
    result = levenberg_marquardt(problem, x0, **lm_options)
    n_iterations, seconds = result.iterations, result.seconds["total"]
    centroids = np.asarray(base.face_centroids)
    # cells shrunk by the fit (a diagonal of C-bar much shorter than in C): no unfolded box fits.
    # Redo the fit from there with every diagonal growing at least as boxes of the wished height
    # need (the floor alone does not suffice on a hemisphere; docs/decisions.md, shrink guard)
    ratio = diagonal_lengths(unknowns.view(result.x, "Bbar"), unknowns.view(result.x, "Cbar"), base.edges,
                             base.edge_faces) / diagonal_lengths(V, centroids, base.edges, base.edge_faces)
    # only where every face carries a box (B and its variants): on CB the refit does not help and can
    # hurt (docs/decisions.md, shrink guard)
    shrunk = (ratio < 1.0 - SHRINK_ALLOWED).any() and has_box.all()
    # boxes far flatter than the boxes around them get a floor at a share of theirs
    fitted = np.zeros(base.n_faces)
    fitted[box_faces] = unknowns.view(result.x, "eta2")[:, 0]
    around = neighbour_mean(faces, base.n_vertices, has_box, fitted)[box_faces]
    # only where every face carries a box, like the guard: on CB it costs iterations and mends
    # nothing (docs/decisions.md, expansion floor)
    dips = (fitted[box_faces] < DIP_SHARE * around) & has_box.all()
    refit = list(blocks)
    if dips.any():
        floor = np.where(dips, np.maximum(floor, NEIGHBOUR_FLOOR_SHARE * around), floor)
        refit[floor_index] = eta_floor_block(unknowns, floor, scale)
    if shrunk:
        eta_face = np.zeros(base.n_faces)
        eta_face[box_faces] = floor if minimal_height else target_eta2
        growth = minimal_growth(base.edge_faces, eta_face, share == 2.0)
        refit.append(expanding_block(unknowns, V, centroids, base.edges, base.edge_faces, growth, scale))
    if shrunk or dips.any():
        problem = LeastSquaresProblem(unknowns, refit, linear)
        result = levenberg_marquardt(problem, result.x, **lm_options)
        n_iterations, seconds = n_iterations + result.iterations, seconds + result.seconds["total"]
    Bbar = unknowns.view(result.x, "Bbar").copy()
    eta2 = np.zeros(base.n_faces)
    # the floor is a penalty; a box must not start with zero height (it may pass through its base)
    eta2[box_faces] = np.maximum(unknowns.view(result.x, "eta2")[:, 0], floor)
    r = blocks[0].evaluate(result.x).r
    return Correspondence(Bbar=Bbar, Cbar=unknowns.view(result.x, "Cbar").copy(), eta2=eta2,
                          iterations=n_iterations, residual=float(np.abs(r).max()),
                          seconds=seconds)

