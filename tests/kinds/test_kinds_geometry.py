"""The geometry the kirigami must reproduce, against exact references (paper 3.2-3.4)."""
import numpy as np
import pytest

from kirigami_fab.geometry import combescure as cs
from kirigami_fab.geometry.curvature import (exact_face_curvature, face_field_on_M, liouville_curvature,
                                             mesh_curvature, unfolding_curvature)
from kirigami_fab.preview import save_curvature_preview
from kirigami_fab.geometry.gauss_bonnet import class_defects, mesh_defects, top_gap_angles, top_mesh
from kirigami_fab.geometry.node import cb_node, is_box, node_closing_error
from kirigami_fab.mesh.proximity import AnalyticReference, MeshReference
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.solver.energies.hexagon import hexagon_block, hexagon_quads
from kirigami_fab.solver.energies.pyramid_gaps import apex_gaps, pyramid_gap_block
from kirigami_fab.solver.energies.surface_proximity import surface_proximity_block
from kirigami_fab.solver.unknowns import Unknowns, kirigami_unknowns
from kirigami_fab.kinds import build_topology
from kirigami_fab.testing import check_jacobian

from kinds_helpers import solved


# ---- curvature -----------------------------------------------------------------------------------
def sphere_lengths(R, nu, nv, lat=(-0.6, 0.6), lon=(0.0, 1.0)):
    """Per-face mean u-/v-edge lengths of a latitude-longitude grid on a sphere of radius R."""
    u = np.linspace(*lon, nu + 1)
    v = np.linspace(*lat, nv + 1)
    U, V = np.meshgrid(u, v, indexing="xy")
    P = R * np.stack([np.cos(V) * np.cos(U), np.cos(V) * np.sin(U), np.sin(V)], axis=-1)
    l1 = 0.5 * (np.linalg.norm(P[:-1, 1:] - P[:-1, :-1], axis=-1) + np.linalg.norm(P[1:, 1:] - P[1:, :-1], axis=-1))
    l2 = 0.5 * (np.linalg.norm(P[1:, :-1] - P[:-1, :-1], axis=-1) + np.linalg.norm(P[1:, 1:] - P[:-1, 1:], axis=-1))
    return l1, l2


def test_liouville_sign_on_a_sphere():
    R = 50.0
    K = liouville_curvature(*sphere_lengths(R, 12, 12))
    inner = K[1:-1, 1:-1]
    assert np.isnan(K[0]).all() and np.isnan(K[:, -1]).all()
    assert np.allclose(inner, 1 / R**2, rtol=2e-2)       # positive: the minus sign of the formula


@pytest.mark.parametrize("name", ["enneper", "torus"])
def test_curvature_from_edge_lengths_converges_to_the_exact_K(name):
    errors = []
    for n in (8, 16):
        design = parse_surface(f"{name}:n={n}")
        base = design.base_mesh()
        K = mesh_curvature(base.vertices, base)
        exact = exact_face_curvature(design)
        ok = np.isfinite(K)
        errors.append(np.abs(K[ok] - exact[ok]).max() / np.abs(exact).max())
    assert errors[0] < 0.05
    assert errors[1] < errors[0] / 3                       # second order in the step


def test_c_kirigami_curvature_reads_off_the_unfolding(tmp_path):
    r = solved("ellipsoid:n=6", "C")
    K_bar = unfolding_curvature(r)
    K_M = unfolding_curvature(r, from_M=True)
    ok = np.isfinite(K_bar)
    assert ok.sum() == 4                                   # 6x6 faces less the two outer rings
    # the unfolding alone carries the Gauss curvature of the top mesh, to solver precision
    assert np.abs(K_bar[ok] - K_M[ok]).max() <= 1e-3 * np.abs(K_M[ok]).max()
    field = save_curvature_preview(r, tmp_path / "K.png")
    assert (tmp_path / "K.png").stat().st_size > 10_000
    assert field.shape == (r.topology.n_faces,)
    assert np.array_equal(field, face_field_on_M(r, np.nan_to_num(K_bar)))


@pytest.mark.parametrize("surface,median_max,max_max", [("enneper:n=16", 0.10, 0.5), ("torus:n=12", 0.2, 0.3)])
def test_c_kirigami_curvature_read_off_the_unfolding_matches_the_exact_K(surface, median_max, max_max):
    # the torus bound is loose on purpose: T is an offset of B by the box height, and the offset
    # surface's K differs from K by ~11 % there (Enneper: 0.05 %, H = 0)
    r = solved(surface, "C")
    assert r.converged, r.failed
    K = unfolding_curvature(r)
    exact = exact_face_curvature(parse_surface(surface))
    ok = np.isfinite(K)
    assert ok.sum() >= 64
    rel = np.abs(K[ok] - exact[ok]) / np.abs(exact[ok])
    assert np.median(rel) < median_max and rel.max() < max_max
    assert np.mean(np.sign(K[ok]) == np.sign(exact[ok])) > 0.95


@pytest.mark.parametrize("surface", ["enneper:n=16", "ellipsoid:n=12"])
def test_c_kirigami_curvature_per_face_is_read_to_a_milliradian(surface):
    """The absolute measure: K times the face area (the face's share of the angle defect, in
    radians) read off M-bar is within ~1e-3 rad of the exact one on both surfaces. On the
    ellipsoid patch a face carries only ~3e-3 rad (Enneper 1.8e-2), so the same absolute accuracy
    is a median relative error of ~33 % there (5 % on Enneper): what is left to read is small."""
    design = parse_surface(surface)
    r = solved(surface, "C")
    assert r.converged, r.failed
    K = unfolding_curvature(r)
    exact = exact_face_curvature(design)
    area = design.base_mesh().face_areas
    ok = np.isfinite(K)
    error = np.abs(K[ok] - exact[ok]) * area[ok]
    assert np.median(error) < 1.5e-3 and error.max() < 5e-3
    assert np.mean(np.sign(K[ok]) == np.sign(exact[ok])) > 0.95


def test_b_kirigami_cannot_read_curvature_off_the_unfolding():
    with pytest.raises(ValueError, match="box-top edge"):
        unfolding_curvature(solved("ellipsoid:n=6", "double"))


# ---- Gauss-Bonnet --------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["C", "support", "double"])
def test_gaps_in_Mbar_equal_defects_in_M(kind):
    r = solved("ellipsoid:n=6", kind)
    keep, defect, gap = class_defects(r)
    assert len(keep) > 20
    assert np.abs(defect - gap).max() < 1e-4
    assert np.abs(defect).max() > 1e-2                    # not trivially zero


@pytest.mark.parametrize("surface,sign", [("torus:n=6", 1), ("enneper:n=6", -1)])
def test_support_gap_angles_are_the_curvature_of_the_tops(surface, sign):
    r = solved(surface, "support")
    assert r.converged, r.failed
    vertices, omega = top_gap_angles(r)
    T, faces = top_mesh(r)
    defect = mesh_defects(T, faces, r.base.boundary_vertices)
    assert np.abs(omega - defect[vertices]).max() < 1e-4
    # the outer torus has K > 0 (gaps open away from the vertex), Enneper's surface K < 0
    assert (sign * omega > 0).all()
    # discrete Gauss-Bonnet on T (a disk): all defects sum to 2 pi
    assert abs(defect.sum() - 2 * np.pi) < 1e-4


# ---- Combescure ----------------------------------------------------------------------------------
def test_combescure_transform_of_c_keeps_the_unfolding():
    r = solved("ellipsoid:n=4", "C")
    assert r.converged
    direction = cs.combescure_directions(r, 1)[0]
    M2 = cs.combescure_transform(r, direction, max_stretch=0.1)
    P, E = cs.class_positions(r)
    stretch = np.linalg.norm(M2[r.topology.edges[:, 1]] - M2[r.topology.edges[:, 0]], axis=1) / \
        np.maximum(np.linalg.norm(r.M[r.topology.edges[:, 1]] - r.M[r.topology.edges[:, 0]], axis=1), 1e-300)
    assert np.abs(stretch - 1).max() > 0.05               # a real change of shape, not a similarity
    assert cs.parallelism_error(r, M2) < 1e-5
    _, err = cs.unfold(M2, r.faces, r.Mbar)
    assert err < 1e-5
    # the same amount of generic change has no unfolding
    rng = np.random.default_rng(7)
    noise = rng.normal(size=P.shape)
    noise *= np.sqrt(((M2 - r.M) ** 2).mean() / (noise**2).mean())
    _, err_random = cs.unfold((P + noise)[r.topology.closing_classes], r.faces, r.Mbar)
    assert err_random > 100 * err


def test_combescure_transform_of_cb_loses_the_unfolding():
    from kirigami_fab import solve

    r = solve(parse_surface("ellipsoid:n=4"), "CB")
    assert r.converged
    direction = cs.combescure_directions(r, 1)[0]
    M2 = cs.combescure_transform(r, direction, max_stretch=0.1)
    assert cs.parallelism_error(r, M2) < 1e-5
    _, err = cs.unfold(M2, r.faces, r.Mbar)
    assert err > 1e-4                                     # kites are a length condition, not an angle one


def test_parallel_system_rows():
    P = np.array([[0.0, 0, 0], [1, 2, 3], [4, 1, 0]])
    E = np.array([[0, 1], [1, 2]])
    A = cs.parallel_system(P, E)
    x = np.concatenate([(2 * P + 5).ravel(), [2.0, 2.0]])  # a similarity: lambda = 2
    assert np.abs(A @ x).max() < 1e-12


# ---- the CB node ---------------------------------------------------------------------------------
def test_cb_node_is_a_one_dof_spherical_four_bar():
    from kirigami_fab import solve

    r = solve(parse_surface("ellipsoid:n=4"), "CB")
    assert r.converged
    node = cb_node(r, 12)
    assert [is_box(r, f) for f in node.base_faces] in ([True, False, True, False], [False, True, False, True])
    assert np.abs(node.configuration(0.0) - r.M).max() < 1e-9          # phi = 0: the folded kirigami
    lo, hi = node.reach()
    assert lo < -0.5 or hi > 0.5
    for phi in np.linspace(lo, hi, 9):
        P = node.configuration(phi)
        assert node_closing_error(node, P, r) < 1e-9                   # the hole stays closed
        for body in node.bodies:                                       # every body rigid
            d0 = np.linalg.norm(r.M[body][:, None] - r.M[body][None], axis=2)
            d1 = np.linalg.norm(P[body][:, None] - P[body][None], axis=2)
            assert np.abs(d1 - d0).max() < 1e-9
    moved = node.configuration(0.5 * (lo if abs(lo) > abs(hi) else hi))
    assert np.abs(moved - r.M).max() > 1.0                              # it really moves
    # at the ends of its range the two branches of the linkage meet (dead points)
    assert node.slack(lo) < 1e-2 and node.slack(hi) < 1e-2 and node.slack(0.5 * (lo + hi)) > 0.1
    # one degree of freedom: the closure condition has a one-dimensional kernel in (phi, psi)
    h = 1e-6
    grad = []
    for dphi, dpsi in ((h, 0), (0, h)):
        E0, E1, E2, E3 = node.axes
        from kirigami_fab.geometry.node import rotation

        e1 = rotation(E0, dphi) @ E1
        e2 = rotation(E3, dpsi) @ E2
        grad.append((np.dot(e1, e2) - np.dot(E1, E2)) / h)
    assert np.linalg.matrix_rank(np.array([grad]), tol=1e-6) == 1


# ---- closest points and Jacobians of the new energies ------------------------------------------
def test_analytic_closest_point_is_exact():
    design = parse_surface("enneper:n=6")
    u, v = design.parameters()
    ref = AnalyticReference(design, np.column_stack([u, v]) + 0.01)
    interior = (np.abs(u) < 0.5) & (np.abs(v) < 0.5)
    f0 = design.points(u[interior], v[interior])
    h = 1e-6
    fu = (design.points(u[interior] + h, v[interior]) - design.points(u[interior] - h, v[interior])) / (2 * h)
    fv = (design.points(u[interior], v[interior] + h) - design.points(u[interior], v[interior] - h)) / (2 * h)
    n = np.cross(fu, fv)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    ref.uv = ref.uv[interior]
    foot, direction = ref.closest(f0 + 0.7 * n)
    assert np.abs(foot - f0).max() < 1e-6
    assert np.abs(np.abs(np.einsum("ij,ij->i", direction, n)) - 1).max() < 1e-9


def test_mesh_closest_point_signed_distance():
    base = parse_surface("ellipsoid:n=4").base_mesh()
    ref = MeshReference(base.vertices, base.triangles())
    p = np.asarray(base.face_centroids) + 0.5 * np.asarray(base.face_normals)
    foot, direction = ref.closest(p)
    assert np.allclose(np.einsum("ij,ij->i", direction, p - foot), np.linalg.norm(p - foot, axis=1))


def test_hexagon_jacobian():
    base = parse_surface("ellipsoid:n=3,size=60").base_mesh()
    t = build_topology(base, "double", hexagons=True)
    classes = t.closing_classes
    unknowns = kirigami_unknowns(t, classes)
    x = np.random.default_rng(3).normal(scale=20.0, size=unknowns.size)
    check_jacobian(hexagon_block(unknowns, hexagon_quads(t), classes, base.mean_edge_length), x, rtol=1e-5)


def test_pyramid_gap_jacobian():
    base = parse_surface("ellipsoid:n=2,size=60").base_mesh()
    t = build_topology(base, "pyramid")
    unknowns = Unknowns((("M", 2, 3), ("Mbar", t.n_vertices, 2)))
    x = np.random.default_rng(4).normal(scale=20.0, size=unknowns.size)
    block = pyramid_gap_block(unknowns, apex_gaps(t), margin=2.0)    # every gap active
    check_jacobian(block, x, rtol=1e-5)


def test_surface_proximity_jacobian_is_the_distance_gradient():
    design = parse_surface("torus:n=3,size=60")
    base = design.base_mesh()
    u, v = design.parameters()
    interior = ~base.boundary_vertices
    ref = AnalyticReference(design, np.column_stack([u, v])[interior])
    unknowns = Unknowns((("M", int(interior.sum()), 3),))
    block = surface_proximity_block(unknowns, np.arange(int(interior.sum())), ref, base.mean_edge_length, 1.0)
    x = (np.asarray(base.vertices)[interior] + 0.3).ravel()
    check_jacobian(block, x, rtol=1e-4)


def test_cut_sides_jacobian():
    from kirigami_fab.solver.energies.cut_sides import cut_flap_pairs, cut_sides_block
    from kirigami_fab.mesh.quad_cuts import cut_base_mesh

    base = parse_surface("ellipsoid:n=4,size=60").base_mesh()
    cut, origin = cut_base_mesh(base, [[2, 7, 12]])
    t = build_topology(cut, "B", cut_origin=origin)
    pairs = cut_flap_pairs(t, cut)
    assert len(pairs) == 2
    unknowns = Unknowns((("M", 1, 3), ("Mbar", t.n_vertices, 2)))
    x = np.random.default_rng(5).normal(scale=20.0, size=unknowns.size)
    block = cut_sides_block(unknowns, pairs, 15.0)
    r = block.evaluate(x).r
    assert (r > 0).any() and (r == 0).any()              # a random sheet crosses some of the lines
    check_jacobian(block, x, rtol=1e-5)


def test_box_height_floor_jacobian():
    from kirigami_fab.solver.energies.box_height import box_height_block

    rng = np.random.default_rng(6)
    unknowns = Unknowns((("M", 12, 3),))
    tops, bases = np.array([[0, 1, 2, 3], [4, 5, 6, 7]]), np.array([[8, 9, 10, 11], [8, 9, 10, 11]])
    normals = rng.normal(size=(2, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    block = box_height_block(unknowns, tops, bases, normals, h_min=50.0, scale=10.0)
    x = rng.normal(scale=5.0, size=unknowns.size)
    assert (block.evaluate(x).r < 0).all()                # all below the floor: active
    check_jacobian(block, x, rtol=1e-5)
    assert (box_height_block(unknowns, tops, bases, normals, h_min=-1e3, scale=10.0).evaluate(x).r == 0).all()


def test_cut_sides_only_test_feet_near_the_other_flap():
    from kirigami_fab.solver.energies.cut_sides import REACH, cut_sides_block

    # flap f's foot runs 0 -> 1 along x (its flap on the left, +y); the other flap's foot 2 -> 3
    unknowns = Unknowns((("Mbar", 4, 2),))
    block = cut_sides_block(unknowns, np.array([[0, 1, 2, 3]]), 1.0)

    def rows_of_f(offset_x):
        P = np.array([[0.0, 0.0], [1.0, 0.0], [0.8 + offset_x, 0.5], [0.2 + offset_x, 0.5]])
        return block.evaluate(unknowns.pack(Mbar=P)).r[[0, 1]]   # line of f against the feet of g

    assert (rows_of_f(0.0) > 0).all()                 # feet of g inside f's flap: crossing
    # the same side of the line, far along the cut (the other end of a sheet): no crossing
    assert (rows_of_f(REACH + 2.0) == 0).all()
