"""Solver hooks of the further kirigami kinds (topology.kinds): per-face box shapes, cuts, the
double-sided initial guess and hexagon energy, the re-projected reference proximity, the
principal-net check of C kirigami, and the checks after verification (signed heights of
double-sided boxes, collisions of the folded M)."""
from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import DesignError
from ..mesh.quadmesh import QuadMesh
from ..topology.model import SIDE, TOP, KirigamiTopology

#: a C kirigami needs a principal net; beyond these the base mesh is reported as far from one
PRINCIPAL_ANGLE_DEG = 5.0       # orthogonality: deviation of the midline angle from 90 degrees
PRINCIPAL_PLANARITY = 2e-2      # conjugacy: diagonal distance / mean edge length


#: solver settings of the kinds where they differ from B / CB (None in solve() takes these). C kirigami
#: are far more constrained (paper 3.2.2): isometry alone enforces planarity only to second
#: order, so the planarity energy carries a large weight, fairness a larger one (Fig. 9, 15 used
#: 1e-2) and the solve gets more iterations.
KIND_DEFAULTS = {"C": {"w_fair": 1e-3, "w_planarity": 10.0, "iterations": 300, "lag_regularisers": False},
                 # half the faces stay flat, so the boxes take all the distortion: taller boxes give them
                 # room (measured at 16x16: height 0.3 converges on 2 of 5 built-in surfaces, 0.5 on 4)
                 # CB needs the exact Hessian of the fairness term (solver.lm.LeastSquaresProblem)
                 "CB": {"height": 0.5, "iterations": 100, "lag_regularisers": False},
                 # the prefit of M-bar to M turns the apex-hinged triangles of pyramids into each other
                 "PYRAMID": {"prefit_iterations": 0},
                 # the flap gaps hold the free feet apart and the isometry alone lets the box tops bend
                 # (Pl-Err 1.3e-3 on ellipsoid 12x12, 2.6e-3 on torus 12x12 at 1e-2; <= 4e-5 at 1)
                 "GSUPPORT": {"w_planarity": 1.0}}


def kind_defaults(kind: str, base_defaults: dict, *, pyramid: bool = False, **given) -> tuple:
    """The values of ``given`` (in order), None replaced by the kind's default, else ``base_defaults``."""
    table = KIND_DEFAULTS.get("PYRAMID" if pyramid else str(kind).upper(), {})
    return tuple(value if value is not None else table.get(name, base_defaults[name]) for name, value in given.items())


class KindWarning(UserWarning):
    """A design is poorly suited to the kirigami kind asked for (the solve still runs)."""


# ---- box shapes ------------------------------------------------------------------------------------
def read_sf_file(path) -> np.ndarray:
    """One s_f per base face from a text file (numbers separated by white space, commas or lines;
    ``#`` starts a comment) or a ``.npy`` array."""
    path = Path(path)
    try:
        if path.suffix == ".npy":
            return np.asarray(np.load(path, allow_pickle=False), dtype=np.float64).ravel()
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DesignError(f"{path}: s_f map not found") from None
    except (OSError, ValueError) as exc:
        raise DesignError(f"{path}: cannot read the s_f map ({exc})") from None
    values = []
    for number, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].replace(",", " ")
        for item in line.split():
            try:
                values.append(float(item))
            except ValueError:
                raise DesignError(f"{path}: line {number}: {item!r} is not a number") from None
    return np.array(values)


#: s_f when none is given: box tops as large as their base where neighbouring boxes share edges
#: (C, support structures: Fig. 4 has s_f = 1), half of it elsewhere
DEFAULT_SF = {"C": 1.0, "SUPPORT": 1.0, "GSUPPORT": 1.0}


def resolve_sf(sf, base: QuadMesh, kind: str = "B"):
    """A number, one value per face, a callable ``f(centroids (m, 3)) -> (m,)`` or a file path;
    None: the kind's default (:data:`DEFAULT_SF`, else 0.5)."""
    if sf is None:
        return DEFAULT_SF.get(str(kind).upper(), 0.5)
    if callable(sf):
        try:
            values = sf(np.asarray(base.face_centroids))
        except Exception as exc:   # the user's function: report what went wrong, where
            raise DesignError(f"the s_f function failed on the face centroids: {type(exc).__name__}: {exc}") from None
        return np.asarray(values, dtype=np.float64)
    if isinstance(sf, (str, Path)):
        return read_sf_file(sf)
    return sf


# ---- design ------------------------------------------------------------------------------------------
def cut_design(base: QuadMesh, reference, cuts):
    """Cut the base mesh open along ``cuts`` (vertex polylines): (cut mesh, reference, origin)."""
    from ..topology.kinds import cut_base_mesh

    if not cuts:
        return base, reference, None
    cut, origin = cut_base_mesh(base, cuts)
    return cut, reference, origin


#: C kirigami at a star umbilic (inner vertex of valence >= 6), measured on
#: geometry.meshes.principal_star_mesh (valence 6, k = 3..7, benchmarks/umbilic_bench.py): as one
#: sheet the solve stalls at L-Err 3e-3..8e-3 (it brings the umbilic's hole angle excess to -1.5 deg
#: but leaves 1..9 deg at other vertices, where one sheet needs 0); cut once there it overlaps
#: itself (68 face pairs); cut along 2 opposite mesh lines it converges for k = 3..6 (2.3e-5 at
#: k = 7), along every other line (3) for k = 3..7, with an excess of +17..+52 deg at the umbilic
#: (more angle than the plane has: the vertex must be split in M-bar) and 16..22 deg along the cuts.
#: Boxes need height >= 0.45 there (0.3 stalls at 1.1e-3).
UMBILIC_CUT_HEIGHT = 0.6
#: CB over a base mesh with an inner vertex of valence >= 6: its default height 0.5 stalls on the
#: principal star at k = 5, 7 (L-Err 3e-3) and on the generator's monkey-saddle net (3.7e-4); 0.3
#: converges on all seven measured (dome stars k = 2..4, principal stars k = 3, 5, 7, the monkey saddle)
UMBILIC_CB_HEIGHT = 0.3


def umbilic_vertices(base: QuadMesh) -> np.ndarray:
    """Inner vertices of valence >= 6 (star umbilics of a principal net)."""
    return np.flatnonzero(~np.asarray(base.boundary_vertices) & (np.asarray(base.valence) >= 6))


def umbilic_height(kind: str, base: QuadMesh, cut: bool) -> float | None:
    """The default box height for ``kind`` over ``base`` when an inner vertex has valence >= 6
    (``cut``: C with its umbilic cuts), else None (the kind's default stands)."""
    key = kind.upper()
    if key == "C" and cut:
        return UMBILIC_CUT_HEIGHT
    if key == "CB" and len(umbilic_vertices(base)):
        return UMBILIC_CB_HEIGHT
    return None


def umbilic_cuts(base: QuadMesh, cuts=None) -> list[np.ndarray]:
    """Cuts that let a C kirigami unfold at its star umbilics: from every inner vertex of valence
    >= 6 that no given cut touches, every other straight mesh line (3 at valence 6; of the two
    such sets, the one that reaches the boundary or a cut in fewer edges). A line may end on
    another umbilic, which gets its own lines. Vertex indices are those of ``base``.
    """
    from ..mesh.combinatorics import straight_line, vertex_ring

    valence = np.asarray(base.valence)
    given = set(int(v) for line in (cuts or []) for v in line)
    on_cut = set(given)
    out: list[np.ndarray] = []
    for v in umbilic_vertices(base):
        if int(v) in given:
            continue
        ring = vertex_ring(base, int(v))
        best = None
        for first in (0, 1):
            lines = [straight_line(base, int(v), int(w), on_cut - {int(v)}) for w in ring[first::2]]
            if all(end in ("boundary", "stop", "irregular") for _, end in lines):
                length = sum(len(line) for line, _ in lines)
                if best is None or length < best[0]:
                    best = (length, [line for line, _ in lines])
        if best is None:
            raise DesignError(f"{base.source}: vertex {int(v)}: a C kirigami does not unfold as one sheet at a "
                              f"valence-{int(valence[v])} vertex, and neither set of every other mesh line from it "
                              "reaches the boundary; give cuts from it to the boundary (--cut)")
        out.extend(best[1])
        on_cut.update(int(u) for line in best[1] for u in line)
    return out


def principal_net_measure(base: QuadMesh) -> dict:
    """How far the base mesh is from a principal net: orthogonality (deg) and conjugacy (planarity).

    The orthogonality criterion leaves out the faces at inner vertices of valence n != 4: a
    principal net has corner angles of about 2 pi / n there, so the midlines of those faces are
    off 90 degrees by a fixed amount however fine the net (13.1 deg at valence 6, measured on
    geometry.meshes.principal_star_mesh). ``angle_dev_max_deg`` still reports every face,
    ``angle_dev_regular_max_deg`` the faces the criterion uses.
    """
    from ..mesh.quality import angle_deviation, planarity

    V, F = np.asarray(base.vertices), np.asarray(base.faces)
    angle = angle_deviation(V, F)
    plan = planarity(V, F) / base.mean_edge_length
    irregular = (np.asarray(base.valence) != 4) & ~np.asarray(base.boundary_vertices)
    regular = ~irregular[F].any(axis=1)
    angle_regular = float(angle[regular].max()) if regular.any() else float(angle.max())
    return {"angle_dev_max_deg": float(angle.max()), "angle_dev_mean_deg": float(angle.mean()),
            "angle_dev_regular_max_deg": angle_regular,
            "planarity_max": float(plan.max()), "planarity_avg": float(plan.mean()),
            "principal": bool(angle_regular <= PRINCIPAL_ANGLE_DEG and plan.max() <= PRINCIPAL_PLANARITY)}


def check_principal(base: QuadMesh, kind: str) -> dict | None:
    if kind not in ("CB", "C", "support", "gsupport"):
        return None
    measure = principal_net_measure(base)
    if not measure["principal"]:
        warnings.warn(f"{base.source}: {kind} kirigami needs a principal curvature net, and this base mesh is far "
                      f"from one (orthogonality off by up to {measure['angle_dev_regular_max_deg']:.1f} deg, planarity up to "
                      f"{measure['planarity_max']:.1e} of the edge length); expect a poor or no convergence -- remesh it "
                      "with `kirigami-fab base INPUT --field principal --out B.obj`",
                      KindWarning, stacklevel=3)
    return measure


# ---- initial guess ---------------------------------------------------------------------------------
def adjust_initial(topology: KirigamiTopology, base_faces: np.ndarray, B: np.ndarray, M0: np.ndarray,
                   Mbar0: np.ndarray | None = None, Bbar: np.ndarray | None = None):
    """Kind-specific corrections of the initial guess (paper 4.2.1).

    Double-sided boxes: the tops of the boxes on side -1 are reflected through their base face's
    plane. Pyramids: a flap over a boundary edge is a triangle; it is laid out in M-bar congruent
    to M, apex at the cell centre and foot edge parallel to the cell's B-bar edge.
    Returns M0, or (M0, Mbar0) when Mbar0 is given.
    """
    M0 = np.array(M0)
    side = topology.options.get("box_side")
    if side is not None:
        tops = np.flatnonzero(topology.top_face >= 0)
        box_index = np.searchsorted(topology.box_faces, topology.top_face[tops])
        tops = tops[side[box_index] < 0]
        fb = topology.top_face[tops]
        p = B[base_faces[fb]]
        centre = p.mean(axis=1)
        normal = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        height = np.einsum("ij,ij->i", M0[tops] - centre, normal)
        M0[tops] -= 2 * height[:, None] * normal
    if Mbar0 is None:
        return M0
    Mbar0 = np.array(Mbar0)
    if topology.options.get("pyramid") and Bbar is not None:
        from .initialization import _side_index

        sides = np.flatnonzero((topology.face_kind == SIDE)
                               & topology.base_boundary_edge[np.maximum(topology.face_base_edge, 0)])
        if len(sides):
            quad = topology.faces[sides]                       # (s_a, s_b, apex, apex)
            k = _side_index(topology, sides)
            fb = topology.face_base[sides]
            w0, w1 = Bbar[base_faces[fb, k]], Bbar[base_faces[fb, (k + 1) % 4]]
            u = w1 - w0
            u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-300)
            out = np.column_stack([u[:, 1], -u[:, 0]])
            apex, fa, fbt = M0[quad[:, 2]], M0[quad[:, 0]], M0[quad[:, 1]]
            e = fbt - fa
            e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-300)
            xa = np.einsum("ij,ij->i", fa - apex, e)
            xb = np.einsum("ij,ij->i", fbt - apex, e)
            y = np.linalg.norm(fa - apex - xa[:, None] * e, axis=1)
            A = Mbar0[quad[:, 2]]
            Mbar0[quad[:, 0]] = A + xa[:, None] * u + y[:, None] * out
            Mbar0[quad[:, 1]] = A + xb[:, None] * u + y[:, None] * out
    return M0, Mbar0


# ---- energies --------------------------------------------------------------------------------------
def customise_blocks(topology: KirigamiTopology, unknowns, classes, base: QuadMesh, scale: float, nonlinear: list,
                     linear: list, *, w_fair: float, w_prox: float, reference_object=None, original_base=None,
                     w_hexagon: float = 1.0):
    """Replace / add blocks for the kind: hexagons, cuts' fairness, re-projected proximity."""
    from ..mesh.combinatorics import polyline_triples
    from .energies.cut_fairness import bbar_fairness_block
    from .energies.fairness import fairness_block
    from .energies.hexagon import hexagon_block, hexagon_quads
    from .energies.surface_proximity import surface_proximity_block

    nonlinear, linear = list(nonlinear), list(linear)
    rep = topology.base_vertex_class
    if topology.options.get("pyramid"):
        from .energies.pyramid_gaps import apex_gaps, pyramid_gap_block

        nonlinear.append(pyramid_gap_block(unknowns, apex_gaps(topology), margin=1e-3))
    if len(topology.box_faces):
        # inactive while boxes stand upright; catches a box passing through its base
        nonlinear.append(height_floor(topology, unknowns, classes, base, scale))
    if topology.options.get("hexagons"):
        nonlinear.append(hexagon_block(unknowns, hexagon_quads(topology), classes, scale, w_hexagon))
    origin = topology.options.get("cut_origin")
    if origin is not None:
        from .energies.cut_sides import cut_flap_pairs, cut_sides_block

        pairs = cut_flap_pairs(topology, base)
        if len(pairs):
            nonlinear.append(cut_sides_block(unknowns, pairs, scale))
    if origin is not None and original_base is not None:
        # fairness of B (in M) runs across the cuts: polylines of the uncut mesh, any copy of a vertex
        first_copy = np.full(original_base.n_vertices, -1, dtype=np.int64)
        first_copy[origin[::-1]] = np.arange(len(origin))[::-1]
        triples = first_copy[polyline_triples(original_base)]
        linear = [b for b in linear if b.name != "fairness"]
        linear.append(fairness_block(unknowns, triples, classes[rep], topology.base_vertex, base.n_vertices, scale,
                                     w_fair, include_bbar=False))
        linear.append(bbar_fairness_block(unknowns, polyline_triples(base), topology.base_vertex, base.n_vertices,
                                          scale, w_fair))
    if reference_object is not None:
        linear = [b for b in linear if b.name != "proximity"]
        nonlinear.append(surface_proximity_block(unknowns, classes[rep], reference_object, scale, w_prox))
    if topology.kind == "C":
        linear.extend(c_shape_blocks(topology, unknowns, classes, base, scale, C_SHAPE_WEIGHT))
    elif topology.kind in ("support", "gsupport"):
        linear.append(top_fairness_block(topology, unknowns, classes, base, scale, w_fair))
    if topology.kind == "gsupport":
        # the flaps' feet are not closed: the two sides of a box corner keep their feet apart so
        # that they meet only at the top corner, and every copy of a base vertex is held (weakly,
        # FEET_PROXIMITY) near the reference
        from .energies.flap_gaps import flap_corners, flap_gap_block
        from .energies.proximity import proximity_block

        rows, apex = flap_corners(topology, classes)
        nonlinear.append(flap_gap_block(unknowns, rows, apex, scale, FLAP_GAP * scale))

        copies = np.flatnonzero(topology.base_vertex >= 0)
        copies = copies[classes[copies] != classes[rep[topology.base_vertex[copies]]]]
        bv = topology.base_vertex[copies]
        linear.append(replace(proximity_block(unknowns, classes[copies], np.asarray(base.vertices)[bv],
                                              np.asarray(base.vertex_normals)[bv], scale, FEET_PROXIMITY * w_prox),
                              name="proximity_feet"))
    return nonlinear, linear


def height_floor(topology: KirigamiTopology, unknowns, classes, base: QuadMesh, scale: float,
                 fraction: float = 0.02):
    """One-sided floor on the box heights (energies.box_height), boxes on their own side."""
    from .energies.box_height import box_height_block

    is_top = topology.face_kind == TOP
    fb = topology.face_base[is_top]
    tops = classes[topology.faces[is_top]]
    bases = classes[topology.base_vertex_class[base.faces[fb]]]
    p = np.asarray(base.vertices)[base.faces[fb]]
    normal = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    side = topology.options.get("box_side")
    if side is not None:
        normal = normal * np.asarray(side)[np.searchsorted(topology.box_faces, fb)][:, None]
    return box_height_block(unknowns, tops, bases, normal, fraction * scale, scale)


#: gsupport: distance (x the mean edge length) by which the free foot of a flap stays inside the
#: box off the plane of the other side at a box corner (energies.flap_gaps)
FLAP_GAP = 0.02
#: gsupport: weight of the free feet's tangent-plane proximity, relative to w_prox. The foot of a flap
#: lies on the line of its fold in M-bar, and that line is fixed by how the box tops fit together in
#: M-bar; held on the tangent plane too, the foot has little room left to stay out of the next flap.
#: Measured with w_planarity 1e-2: at 1 the feet sit <= 0.5 % of the edge length off the planes and
#: ellipsoid 6x6 stalls at L-Err 3.8e-5, Pl-Err 2.5e-3 after 50 iterations; at 0.01 they sit up to
#: 1 % (ellipsoid) and 2 % (torus) off and both converge; at 0 up to 4 %
FEET_PROXIMITY = 1e-2


#: weight of the shape terms of C kirigami (kept through the solve, dropped for the polish steps).
#: Measured on Enneper 16x16 / ellipsoid 12x12: 1e-3 leaves L-Err at 1e-4 (they fight the
#: constraints), 1e-5 lets the net slide again (K of T off by a median 13 %); 1e-4 gives 2-3 %.
C_SHAPE_WEIGHT = 1e-4
#: the shape terms that the polish re-centres (names of their blocks), its rounds and iterations per round
SHAPE_BLOCKS = ("fairness_displacement", "fairness_vertical")
POLISH_ROUNDS, POLISH_ITERATIONS = 10, 10


def top_classes(topology: KirigamiTopology, classes, base: QuadMesh) -> np.ndarray:
    """(n_base,) class in M of the merged top corner over each base vertex (-1: none)."""
    tops = np.flatnonzero(topology.top_face >= 0)
    top_class = np.full(base.n_vertices, -1, dtype=np.int64)
    top_class[topology.standing_vertex(base.faces)[tops]] = classes[tops]
    return top_class


def c_shape_blocks(topology: KirigamiTopology, unknowns, classes, base: QuadMesh, scale: float, weight: float):
    """C kirigami: B keeps the initial principal net's spacing (fair displacement) and the box tops
    follow their base faces (fair vertical edges), so that K can be read off M-bar (3.3.3)."""
    from ..mesh.combinatorics import polyline_triples
    from .energies.displacement_fairness import displacement_fairness_block
    from .energies.vertical_fairness import vertical_fairness_block

    rep = classes[topology.base_vertex_class]
    triples = polyline_triples(base)
    return [replace(displacement_fairness_block(unknowns, triples, rep, np.asarray(base.vertices), scale, weight),
                    decays=False),
            replace(vertical_fairness_block(unknowns, triples, top_classes(topology, classes, base), rep, scale,
                                            weight), decays=False)]


def top_fairness_block(topology: KirigamiTopology, unknowns, classes, base: QuadMesh, scale: float, weight: float):
    """E_fair of the seamless top mesh T (C, support structures): second differences along the
    base polylines of the merged top corners, so that T -- whose edge lengths carry the Gauss
    curvature read off the unfolding (3.3.3) -- is as fair as B."""
    import scipy.sparse as sp

    from ..mesh.combinatorics import polyline_triples
    from .blocks import LinearBlock
    from .energies.fairness import _component_matrix, second_difference_operator

    top_class = top_classes(topology, classes, base)
    triples = polyline_triples(base)
    triples = triples[(top_class[triples] >= 0).all(axis=1)]
    n_classes = int(classes.max()) + 1
    has = np.flatnonzero(top_class >= 0)
    select = sp.csr_matrix((np.ones(len(has)), (has, top_class[has])), shape=(base.n_vertices, n_classes))
    D = second_difference_operator(triples, base.n_vertices)
    A = _component_matrix(D @ select, unknowns, "M", 3) * (np.sqrt(weight) / scale)
    return LinearBlock("fairness_tops", sp.csr_matrix(A), np.zeros(A.shape[0]))


# ---- after verification ----------------------------------------------------------------------------
def post_verify(M: np.ndarray, topology: KirigamiTopology, base_faces: np.ndarray, metrics, failed, tolerances,
                *, collisions: bool = True):
    """Signed heights of double-sided boxes and the collision check of M: (metrics, failed, extra)."""
    from .collision import find_collisions
    from .verify import box_heights

    failed = list(failed)
    extra: dict = {}
    side = topology.options.get("box_side")
    if side is not None and len(topology.box_faces):
        heights = box_heights(M, topology, base_faces) * side
        edges = topology.edges
        L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
        heights = heights / float(L[L > 0].mean())
        metrics = replace(metrics, box_height_min=float(heights.min()), box_height_max=float(heights.max()))
        failed = [f for f in failed if not f.startswith("box height")]
        if not metrics.box_height_min > tolerances.min_box_height:
            failed.append(f"box height {metrics.box_height_min:.2e} <= {tolerances.min_box_height:.0e} of the edge "
                          "length (on its own side)")
    if collisions:
        found = find_collisions(M, topology)
        metrics = replace(metrics, colliding_pairs=found.count, collision_depth_max=found.depth_max)
        if found.count:
            failed.append(f"{found.count} intersecting face pairs in the folded kirigami (boxes of "
                          f"{len(found.box_pairs)} base-face pairs collide, depth up to {found.depth_max:.1e} of the "
                          "edge length)")
        extra["colliding_base_faces"] = found.box_pairs.tolist()[:50]
    return metrics, tuple(failed), extra


def top_heights_sign(topology: KirigamiTopology) -> np.ndarray:
    """(boxes,) the side each box stands on (+1 everywhere but for double-sided boxes)."""
    side = topology.options.get("box_side")
    return np.ones(int((topology.face_kind == TOP).sum()), dtype=np.int64) if side is None else np.asarray(side)
