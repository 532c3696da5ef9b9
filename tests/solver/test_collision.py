"""Collision check of the folded M (issue 3): hand-built configurations with exact answers,
neighbours that share a vertex or an edge, coplanar faces, and solved designs."""
import numpy as np
import pytest

from kirigami_fab import parse_surface, solve
from kirigami_fab.solver.collision import find_collisions, triangle_pair_depth
from kirigami_fab.testing import flat_box_kirigami, random_rigid_motion
from kirigami_fab.topology.model import SIDE, KirigamiTopology

SQUARE = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])


def quads(*corners, closing=()):
    """(M, topology) of loose quads given as (4, 3) corner arrays; ``closing`` joins vertices."""
    M = np.concatenate(corners)
    n = len(corners)
    none = np.full(len(M), -1)
    topology = KirigamiTopology(
        kind="B", n_base_vertices=0, n_base_faces=n, faces=np.arange(4 * n).reshape(n, 4),
        face_kind=np.full(n, SIDE, dtype=np.int8), face_base=np.arange(n), face_base_edge=np.full(n, -1),
        base_vertex=none, top_face=none, top_corner=none,
        closing_pairs=np.array(closing, dtype=np.int64).reshape(-1, 2), box_faces=np.zeros(0, dtype=np.int64),
        base_boundary_edge=np.zeros(0, dtype=bool))
    return M, topology


def parallelogram(origin, u, w):
    origin, u, w = (np.asarray(v, dtype=float) for v in (origin, u, w))
    return np.array([origin, origin + u, origin + u + w, origin + w])


def at_vertex(u, w):
    """The unit square and a parallelogram spanned by u, w at its corner 0 (one shared vertex)."""
    return quads(SQUARE, parallelogram([0, 0, 0], u, w), closing=[(0, 4)])


def hinge(psi):
    """The unit square and a square hinged to it along its edge y = 0, at angle psi from it
    (0: folded onto it, pi: flat)."""
    free = np.array([0.0, np.cos(psi), np.sin(psi)])
    other = np.array([[1.0, 0, 0], [0, 0, 0], free, free + [1, 0, 0]])
    return quads(SQUARE, other, closing=[(0, 5), (1, 4)])


CASES = {
    # one shared vertex
    "vertex, coplanar, touching": (at_vertex([-1, 0, 0], [0, -1, 0]), 0),
    "vertex, coplanar, overlapping": (at_vertex([1, 0.5, 0], [0.5, 1, 0]), 1),
    "vertex, wedges apart": (at_vertex([-1, 0.5, -0.5], [0.5, -1, 0.5]), 0),
    "vertex, resting on it": (at_vertex([1, 0.2, 0.6], [0.2, 1, 0.6]), 0),
    "vertex, crossing along both diagonals": (at_vertex([1, 0.5, -0.5], [0.5, 1, 0.5]), 1),
    "vertex, crossing off the diagonals": (at_vertex([1, 0.3, -0.2], [0.3, 1, 0.6]), 1),
    # one shared edge: only faces lying on each other overlap
    "edge, flat": (hinge(np.pi), 0),
    "edge, folded to 90": (hinge(np.pi / 2), 0),
    "edge, nearly closed": (hinge(0.05), 0),
    "edge, folded onto it": (hinge(0.0), 1),
    "edge, folded onto it within the tolerance": (hinge(1e-8), 1),
    # nothing shared
    "coplanar, edge to edge": (quads(SQUARE, SQUARE + [1, 0, 0]), 0),
    "coplanar, corner to corner": (quads(SQUARE, SQUARE + [1, 1, 0]), 0),
    "coplanar, overlapping": (quads(SQUARE, SQUARE + [0.5, 0.5, 0]), 1),
    "coplanar, lying on each other": (quads(SQUARE, SQUARE.copy()), 1),
    "stacked apart": (quads(SQUARE, SQUARE + [0, 0, 0.1]), 0),
    "piercing": (quads(SQUARE, parallelogram([0.5, -0.5, -0.5], [0, 2, 0], [0, 0, 1])), 1),
}


@pytest.mark.parametrize("name", CASES)
def test_hand_built_pairs(name):
    (M, topology), expected = CASES[name]
    found = find_collisions(M, topology)
    assert found.count == expected
    if expected:
        assert found.face_pairs.tolist() == [[0, 1]] and found.depth_max > 0
    # the same answer after any rigid motion
    rng = np.random.default_rng(len(name))
    for _ in range(3):
        R, t = random_rigid_motion(rng)
        moved = find_collisions(M @ R.T + t, topology)
        assert moved.count == expected
        assert moved.depth_max == pytest.approx(found.depth_max, rel=1e-6, abs=1e-9)


def test_faces_collapsed_onto_one_line_get_a_finite_depth():
    # no normal and no edge cross product is usable there; the depth was inf (a report with "depth up to inf")
    segment = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    a = np.stack([segment, segment])
    b = np.stack([segment + [1.5, 0, 0], segment + [2.5, 0, 0]])
    depth, _ = triangle_pair_depth(a, b, np.zeros(2, int), 1e-9)
    assert np.isfinite(depth).all()
    assert depth[0] == pytest.approx(0.5) and depth[1] <= 0


def test_depth_grows_with_the_crossing():
    # the parallelogram at the shared vertex tilts through the square by more and more
    depths = [find_collisions(*at_vertex([1, 0.5, -s], [0.5, 1, s])).depth_max for s in (0.1, 0.3, 0.6)]
    assert 0 < depths[0] < depths[1] < depths[2]


def test_a_flat_box_kirigami_has_no_collisions_and_is_invariant():
    r = flat_box_kirigami(3, 3, "B")
    assert find_collisions(r.M, r.topology).count == 0
    R, t = random_rigid_motion(np.random.default_rng(3))
    assert find_collisions(r.M @ R.T + t, r.topology).count == 0


def test_a_leaning_box_crosses_the_sides_that_share_its_feet():
    r = flat_box_kirigami(3, 3, "B")
    t = r.topology
    M = np.array(r.M)
    box = t.faces[t.face_base == 4].ravel()
    M[np.unique(box[t.top_face[box] >= 0])] += [12.0, 0.0, 0.0]   # the centre box leans into box 5
    found = find_collisions(M, t)
    cls = t.closing_classes[t.faces]
    shared = np.array([len(set(cls[a]) & set(cls[b])) for a, b in found.face_pairs])
    kinds = t.face_kind[found.face_pairs]
    # sides of boxes 4 and 5 meeting at one foot vertex cross (the check used to skip them)
    one = found.face_pairs[(shared == 1) & (kinds == SIDE).all(axis=1)]
    assert len(one) and {4, 5} <= set(t.face_base[one].ravel().tolist())
    R, tr = random_rigid_motion(np.random.default_rng(5))
    assert find_collisions(M @ R.T + tr, t).face_pairs.tolist() == found.face_pairs.tolist()


def test_a_solved_design_has_no_collisions_and_is_invariant():
    r = solve(parse_surface("ellipsoid:n=6"), "B")
    assert r.converged and r.metrics.colliding_pairs == 0
    R, t = random_rigid_motion(np.random.default_rng(7))
    assert find_collisions(r.M @ R.T + t, r.topology).count == 0


def test_flap_layers_are_one_face_but_crossing_flaps_are_reported():
    from kirigami_fab.solver.collision import class_points
    from kirigami_fab.solver.energies.flap_gaps import flap_corners

    r = solve(parse_surface("ellipsoid:n=4"), "gsupport")
    t = r.topology
    cls = np.sort(t.closing_classes[t.faces], axis=1)
    flaps = np.unique(cls, axis=0, return_counts=True)[1]
    assert (flaps == 2).sum() > 0                       # the two layers of a flap lie on each other
    assert r.converged and find_collisions(r.M, t).count == 0
    # swing both free feet of one box corner along their fold lines past the corner, 0.1 of the
    # edge length into the neighbouring flap (each flap stays planar): the flaps cross
    P = class_points(r.M, t)
    rows, apex = flap_corners(t, t.closing_classes)
    half = len(rows) // 2                               # row c and row c + half: the two feet of corner c
    foot_vertex = np.zeros(len(P), dtype=np.int64)
    foot_vertex[t.closing_classes] = np.arange(t.n_vertices)
    over = t.base_vertex[foot_vertex[rows[:half, 0]]]
    corner = int(np.flatnonzero(~r.base.boundary_vertices[over])[0])   # a corner over an inner vertex
    s = r.base.mean_edge_length
    moved = P.copy()
    for k in (corner, corner + half):
        foot, quad = rows[k, 0], rows[k, 1:]
        q = P[quad]
        n = np.cross(q[2] - q[0], q[3] - q[1])
        n /= np.linalg.norm(n)
        gap = n @ (q[apex[k]] - P[foot])
        # the foot's own flap is the side whose corners include it; slide along its fold edge
        own = t.closing_classes[t.faces[(t.closing_classes[t.faces] == foot).any(axis=1)][0]]
        other_end = own[1] if own[0] == foot else own[0]
        e = P[foot] - P[other_end]
        e /= np.linalg.norm(e)
        assert n @ e > 0.1                              # pointing out of the box
        moved[foot] = P[foot] + (gap + 0.1 * s) / (n @ e) * e
    M = moved[t.closing_classes]
    found = find_collisions(M, t)
    pairs = found.face_pairs
    assert not (cls[pairs[:, 0]] == cls[pairs[:, 1]]).all(axis=1).any()
    # what is reported is real: an edge of one face pierces the other away from their corners
    assert found.count > 0 and found.depth_max > 0.01
    for a, b in pairs[:10]:
        assert _edge_pierces(M[t.faces[a]], M[t.faces[b]]) or _edge_pierces(M[t.faces[b]], M[t.faces[a]])


def _edge_pierces(A, B, margin=1e-6):
    """Whether an edge of quad A passes through the interior of a triangle of quad B (Moller-Trumbore)."""
    for k in range(4):
        p, d = A[k], A[(k + 1) % 4] - A[k]
        for tri in ((0, 1, 2), (0, 2, 3)):
            a, b, c = B[list(tri)]
            e1, e2 = b - a, c - a
            h = np.cross(d, e2)
            det = e1 @ h
            if abs(det) < 1e-12:
                continue
            s = p - a
            u = (s @ h) / det
            q = np.cross(s, e1)
            v, tt = (d @ q) / det, (e2 @ q) / det
            if margin < tt < 1 - margin and u > margin and v > margin and u + v < 1 - margin:
                return True
    return False


def _reference_collisions(M, topology, tolerance=1e-6):
    """The check as it was before the grid broad phase and the normal-axis pre-test (kept as the
    reference): candidate pairs from a k-d tree over triangle centres, every pair through
    triangle_pair_depth. Returns (face pairs, depth) sorted like find_collisions."""
    from scipy.spatial import cKDTree

    from kirigami_fab.solver import collision

    M = np.asarray(M, dtype=np.float64)
    L = np.linalg.norm(M[topology.edges[:, 1]] - M[topology.edges[:, 0]], axis=1)
    mean_edge = float(L[L > 0].mean())
    cls, face, p = collision._triangles(collision.class_points(M, topology), topology)
    lo, hi = p.min(axis=1), p.max(axis=1)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    radius = np.linalg.norm(half, axis=1)
    pairs = cKDTree(centre).query_pairs(2.0 * float(radius.max()) * (1 + 1e-9), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    slack = 1e-9 * (radius[i] + radius[j])[:, None]
    pairs = pairs[(np.abs(centre[i] - centre[j]) <= half[i] + half[j] + slack).all(axis=1) & (face[i] != face[j])]
    layer = collision._double_layers(topology)[face]
    pairs = pairs[layer[pairs[:, 0]] != layer[pairs[:, 1]]]
    i, j = pairs[:, 0], pairs[:, 1]
    shared = (cls[i][:, :, None] == cls[j][:, None, :]).any(axis=2).sum(axis=1)
    depth = collision.triangle_pair_depth(p[i], p[j], shared, tolerance * mean_edge)[0]
    hit = depth > tolerance * mean_edge
    fa, fb = face[i[hit]], face[j[hit]]
    key, where = np.unique(np.minimum(fa, fb) * topology.n_faces + np.maximum(fa, fb), return_inverse=True)
    d = np.zeros(len(key))
    np.maximum.at(d, where.reshape(-1), depth[hit])
    return np.column_stack([key // topology.n_faces, key % topology.n_faces]), d / mean_edge


def _wrap(M, radius):
    """Bend the xy-plane around a cylinder of axis y (radius < 0: boxes inward, into each other)."""
    x, y, z = M.T
    r = abs(radius) + np.sign(radius) * z
    a = (x - x.mean()) / abs(radius)
    return np.column_stack([r * np.sin(a), y, r * np.cos(a)])


def _colliding_designs():
    flat = flat_box_kirigami(6, 5, "B")
    yield "flat", flat.M, flat.topology
    yield "wrapped inward", _wrap(flat.M, -0.7 * 20.0), flat.topology
    yield "wrapped inward, wider", _wrap(flat.M, -2.0 * 20.0), flat.topology
    cb = flat_box_kirigami(6, 6, "CB")
    yield "CB wrapped inward", _wrap(cb.M, -0.4 * 20.0), cb.topology
    solved = solve(parse_surface("torus:n=8"), "B")
    rng = np.random.default_rng(11)
    s = solved.base.mean_edge_length
    for _k, noise in enumerate((0.05, 0.2, 0.5)):
        yield f"solved torus, noise {noise}", solved.M + noise * s * rng.standard_normal(solved.M.shape), solved.topology


def test_the_same_pairs_and_depths_as_the_reference_check():
    seen_hits = 0
    for name, M, topology in _colliding_designs():
        pairs, depth = _reference_collisions(M, topology)
        found = find_collisions(M, topology)
        assert found.face_pairs.tolist() == pairs.tolist(), name
        np.testing.assert_allclose(found.depth, depth, rtol=1e-12, atol=0, err_msg=name)
        seen_hits += len(pairs)
    assert seen_hits > 500           # the cross-check ran on designs that do collide


def test_the_numpy_path_finds_the_same_pairs(monkeypatch):
    from kirigami_fab.solver import collision_kernel

    designs = list(_colliding_designs())
    compiled = [find_collisions(M, t) for _, M, t in designs]
    monkeypatch.setattr(collision_kernel, "survivors", None)
    for (name, M, t), expected in zip(designs, compiled, strict=False):
        found = find_collisions(M, t)
        assert found.face_pairs.tolist() == expected.face_pairs.tolist(), name
        np.testing.assert_array_equal(found.depth, expected.depth, err_msg=name)
