"""Every kind converges on two analytic surfaces; the kinds' own properties hold after solving."""
import json

import numpy as np
import pytest

from kirigami_fab import DEFAULT_TOLERANCES, LMOptions, SolveOptions, solve
from kirigami_fab.io.sf_map import read_sf_file
from kirigami_fab.errors import DesignError
from kirigami_fab.geometry.holes import kite_errors, rhombus_errors
from kirigami_fab.mesh.samples import star_mesh, star_reference
from kirigami_fab.io.solved import read_solved, write_solved
from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.solver.collision import find_collisions
from kirigami_fab.solver.energies.hexagon import hexagon_quads
from kirigami_fab.kinds import KindWarning
from kirigami_fab.mesh.samples import flat_grid
from kirigami_fab.testing import assert_converged, flat_box_kirigami
from kirigami_fab.topology.model import SIDE, TOP

from kinds_helpers import solved, top_rigidity_error

CASES = [
    ("C", {}, "ellipsoid:n=6"), ("C", {}, "torus:n=6"),
    ("support", {}, "ellipsoid:n=6"), ("support", {}, "torus:n=6"),
    ("gsupport", {}, "ellipsoid:n=6"),
    ("gsupport", {}, "torus:n=6"),
    ("double", {}, "ellipsoid:n=6"), ("double", {}, "torus:n=6"),
    ("double", {"hexagons": True}, "ellipsoid:n=8"), ("double", {"hexagons": True}, "torus:n=8"),
    ("pyramid", {}, "ellipsoid:n=8"), ("pyramid", {}, "torus:n=8"),
    ("CB", {"pyramid": True}, "ellipsoid:n=8"), ("CB", {"pyramid": True}, "torus:n=8"),
]


def _case_id(case):
    k, o, s = case.values if hasattr(case, "values") else case
    return f"{k}{'+' + '+'.join(o) if o else ''}-{s}"


@pytest.mark.parametrize("kind,options,surface", CASES, ids=[_case_id(c) for c in CASES])
def test_kind_converges(kind, options, surface):
    r = solved(surface, kind, **options)
    assert_converged(r)


def test_c_holes_are_rhombi_and_cb_holes_kites():
    c = solved("ellipsoid:n=6", "C")
    assert len(rhombus_errors(c)) == 25 and rhombus_errors(c).max() < 1e-3
    cb = solved("ellipsoid:n=8", "CB", pyramid=True)
    assert kite_errors(cb).max() < 1e-3
    # a kite is not a rhombus in general: the CB holes are not
    plain_cb = solve(parse_surface("ellipsoid:n=6"), "CB")
    assert plain_cb.converged and kite_errors(plain_cb).max() < 1e-3 and rhombus_errors(plain_cb).max() > 1e-2


def test_c_tops_meet_in_M_and_part_round_a_hole_in_M_bar():
    """Over each base vertex the box tops share one corner of M (one closing class), lie apart in
    the unfolding (its rhombic holes), and each top folds as a rigid copy of its unfolding."""
    r = solved("torus:n=6", "C")
    t = r.topology
    s = r.base.mean_edge_length
    tops = np.flatnonzero(t.top_face >= 0)
    over = r.base.faces[t.top_face[tops], t.top_corner[tops]]
    shared = [tops[over == v] for v in np.unique(over) if np.count_nonzero(over == v) > 1]
    assert shared
    for corners in shared:
        assert len(set(t.closing_classes[corners].tolist())) == 1
        assert np.ptp(r.Mbar[corners], axis=0).max() > 1e-2 * s
    assert top_rigidity_error(r) <= DEFAULT_TOLERANCES.l_err


def test_support_tops_form_one_quad_mesh():
    r = solved("ellipsoid:n=6", "support")
    t = r.topology
    tops = t.faces[t.face_kind == TOP]
    # consecutive tops across an inner base edge share the two corners over it (one closing class)
    corners = {}
    for f, q in zip(t.face_base[t.face_kind == TOP], tops, strict=False):
        for k in range(4):
            corners.setdefault(int(r.base.faces[f, k]), []).append(int(q[k]))
    assert max(len(c) for c in corners.values()) > 1
    for shared in corners.values():
        assert len(set(t.closing_classes[shared].tolist())) == 1
    # and the top mesh folds from rigid copies of the unfolded tops
    assert top_rigidity_error(r) <= DEFAULT_TOLERANCES.l_err


@pytest.mark.parametrize("surface", ["ellipsoid:n=6", "torus:n=6"])
def test_gsupport_flaps_meet_only_at_their_top_corner(surface):
    from kirigami_fab.kinds.gsupport import FLAP_GAP

    r = solved(surface, "gsupport")
    t = r.topology
    s = r.base.mean_edge_length
    sides = np.flatnonzero(t.face_kind == SIDE)
    # every box corner: the free foot of each side lies inside the box, off the other side's plane
    for box in np.flatnonzero(t.face_kind == TOP)[:, None] + 1 + np.arange(4):
        for k in range(4):
            before, here = r.M[t.faces[box[k - 1]]], r.M[t.faces[box[k]]]
            top = here[3]
            assert t.closing_classes[t.faces[box[k - 1]][2]] == t.closing_classes[t.faces[box[k]][3]]   # shared
            for foot, other in ((before[1], here), (here[0], before)):
                n = np.cross(other[2] - other[0], other[3] - other[1])
                assert n @ (top - foot) / np.linalg.norm(n) > 0.9 * FLAP_GAP * s
    # the two layers of a flap stay one face in M, so the unfolding folds each flap in half
    layers = np.sort(t.closing_classes[t.faces[sides]], axis=1)
    assert np.unique(layers, axis=0, return_counts=True)[1].max() == 2


def test_double_sided_boxes_stand_on_alternate_sides_and_hexagons_are_planar():
    r = solved("ellipsoid:n=8", "double", hexagons=True)
    t = r.topology
    side = t.options["box_side"]
    tops = t.faces[t.face_kind == TOP]
    fb = t.face_base[t.face_kind == TOP]
    base = r.M[t.base_vertex_class[r.base.faces[fb]]]
    normal = np.cross(base[:, 2] - base[:, 0], base[:, 3] - base[:, 1])
    height = np.einsum("ij,ij->i", r.M[tops].mean(axis=1) - base.mean(axis=1), normal)
    assert (np.sign(height) == side).all()
    q = r.M[hexagon_quads(t)]
    a, b, pa, pb, qa, qb = (q[:, i] for i in range(6))
    n = np.cross(b - a, pa - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    off = np.abs(np.einsum("ij,ij->i", np.concatenate([qa, qb]) - np.concatenate([a, a]), np.concatenate([n, n])))
    assert off.max() / r.base.mean_edge_length < 1e-3
    plain = solved("ellipsoid:n=6", "double")
    q = plain.M[hexagon_quads(plain.topology)]
    n = np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    assert np.abs(np.einsum("ij,ij->i", q[:, 4] - q[:, 0], n)).max() / plain.base.mean_edge_length > 0.05


def test_pyramids_survive_writers_and_read_back(tmp_path):
    r = solved("ellipsoid:n=4", "pyramid")
    assert r.converged, r.failed
    write_solved(r, tmp_path / "out")
    back = read_solved(tmp_path / "out")
    assert back.topology.options["pyramid"] and np.array_equal(back.faces, r.faces)
    assert np.allclose(back.M, r.M, atol=1e-6)
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["metrics"]["colliding_pairs"] == 0 and report["parameters"]["pyramid"] is True
    from kirigami_fab.io.export import export_sheets

    manifest = export_sheets(r, "paper300gsm", tmp_path / "sheets", formats=("svg",), reproducible=True,
                             preview=False)
    for path in (tmp_path / "sheets").glob("sheet-*.svg"):
        assert "nan" not in path.read_text().lower()
    assert manifest


def test_sf_map_from_function_and_file(tmp_path):
    design = parse_surface("ellipsoid:n=6")

    def sf(centroids):
        return np.where(centroids[:, 0] > np.median(centroids[:, 0]), 0.8, 0.3)

    r = solve(design, "B", SolveOptions(sf=sf))
    assert r.converged, r.failed
    t = r.topology
    tops = t.faces[t.face_kind == TOP]
    fb = t.face_base[t.face_kind == TOP]
    top_size = np.linalg.norm(r.M[tops[:, 1]] - r.M[tops[:, 0]], axis=1)
    base_size = np.linalg.norm(r.B[r.base.faces[fb, 1]] - r.B[r.base.faces[fb, 0]], axis=1)
    ratio = top_size / base_size
    want = sf(np.asarray(r.base.face_centroids))[fb]
    assert ratio[want == 0.8].min() > ratio[want == 0.3].max()
    path = tmp_path / "sf.txt"
    path.write_text("# one s_f per face\n" + "\n".join(f"{v:.3f}" for v in sf(np.asarray(r.base.face_centroids))))
    r2 = solve(design, "B", SolveOptions(sf=read_sf_file(path)))
    assert r2.parameters["sf"] == r.parameters["sf"]
    with pytest.raises(DesignError, match="read an s_f file with kirigami_fab.io.sf_map.read_sf_file"):
        SolveOptions(sf=str(path))                      # paths are read by io (and the CLI), not the solver
    path.write_text("0.5\nhalf\n")
    with pytest.raises(DesignError, match="line 2"):
        read_sf_file(path)
    path.write_text("0.5 0.5\n")
    with pytest.raises(DesignError, match="one value per base face"):
        solve(design, "B", SolveOptions(sf=read_sf_file(path)))


def test_minimal_height_gives_lower_boxes():
    design = parse_surface("ellipsoid:n=6")
    normal = solve(design, "B")
    low = solve(design, "B", SolveOptions(minimal_height=True))
    assert normal.converged and low.converged, (normal.failed, low.failed)
    assert low.metrics.box_height_max < 0.7 * normal.metrics.box_height_min
    # the unfolding of low boxes is smaller (Fig. 15: less material)
    area = lambda r: np.ptp(r.Mbar[:, 0]) * np.ptp(r.Mbar[:, 1])
    assert area(low) < area(normal)


def test_cut_is_closed_in_M_and_open_in_Mbar():
    design = parse_surface("torus:n=8")
    # vertex grid 9 x 9: from the middle of the lower boundary (4) up to the centre (40)
    cut = [4, 13, 22, 31, 40]
    r = solve(design, "B", SolveOptions(cuts=[cut]))
    assert r.converged, r.failed
    origin = np.asarray(r.parameters["cut_origin"])
    assert r.parameters["cuts"] == [cut]
    t = r.topology
    for v in cut[:-1]:
        copies = np.flatnonzero((t.base_vertex >= 0) & (origin[np.maximum(t.base_vertex, 0)] == v))
        assert np.ptp(r.M[copies], axis=0).max() < 1e-9            # invisible in M
        cut_copies = np.unique(t.base_vertex[copies])
        assert len(cut_copies) == 2                                # v is split in the cut base mesh
        assert np.linalg.norm(r.Bbar[cut_copies[0]] - r.Bbar[cut_copies[1]]) > 0.01 * r.base.mean_edge_length
    uncut = solve(design, "B")
    assert sum(len(o) for o in t.outlines) > sum(len(o) for o in uncut.topology.outlines)
    # fairness of B runs across the cut: B's second differences across it are as small as elsewhere
    from kirigami_fab.mesh.combinatorics import polyline_triples

    triples = polyline_triples(design.base_mesh())
    B = r.M[t.base_vertex_class[np.searchsorted(origin, np.arange(len(design.base_mesh().vertices)))]]
    second = np.linalg.norm(B[triples[:, 0]] - 2 * B[triples[:, 1]] + B[triples[:, 2]], axis=1)
    across = np.isin(triples[:, 1], cut[:-1]) & ~np.isin(triples[:, 0], cut) & ~np.isin(triples[:, 2], cut)
    assert across.any() and second[across].max() < 3 * np.percentile(second, 90)


def test_cut_sides_stay_apart_in_Mbar():
    from kirigami_fab.solver.energies.cut_sides import cut_flap_pairs

    r = solve(parse_surface("revolution:n=8"), "B", SolveOptions(cuts=[[4, 13, 22, 31, 40]]))
    assert r.converged, r.failed
    pairs = cut_flap_pairs(r.topology, r.base)
    assert len(pairs) == 4
    a, b, c, d = (r.Mbar[pairs[:, i]] for i in range(4))
    u = b - a
    cross = lambda p: (u[:, 0] * (p[:, 1] - a[:, 1]) - u[:, 1] * (p[:, 0] - a[:, 0])) / np.linalg.norm(u, axis=1)
    # the one-sided penalty holds to the solver's precision: a flap corner may touch the line
    slack = 1e-6 * r.base.mean_edge_length
    assert (cross(c) <= slack).all() and (cross(d) <= slack).all()


def test_reference_proximity_on_the_original_surface():
    r = solve(parse_surface("ellipsoid:n=6"), "B", SolveOptions(proximity="surface"))
    assert r.converged, r.failed
    assert r.parameters["proximity"] == "surface" and r.metrics.surface_err_max < 2e-3


def test_star_reference_is_the_smooth_dome_past_the_patch():
    from kirigami_fab.solver.verify import surface_distances

    mesh = star_mesh(5, 3)
    reference = star_reference(5, 3)
    V = np.asarray(mesh.vertices)
    assert surface_distances(V, reference).max() < 1e-3 * np.ptp(V[:, 0])
    # 5 % further out, radially, and back on the dome: still on the reference, not past its edge
    out = V.copy()
    out[:, :2] *= 1.05
    out[:, 2] = 0.002 * (out[:, 0] ** 2 + out[:, 1] ** 2)
    assert surface_distances(out, reference).max() < 1e-3 * np.ptp(V[:, 0])
    # the star's own triangulation ends at the patch: those points are far off it
    assert surface_distances(out, (V, mesh.triangles())).max() > 1e-2 * np.ptp(V[:, 0])


STARS = [("B", 3), ("B", 5), ("CB", 6)]


@pytest.mark.parametrize("proximity", ["plane", "surface"])
@pytest.mark.parametrize("kind,n", STARS, ids=[f"{k}{n}" for k, n in STARS])
def test_extraordinary_vertices_meet_the_bounds_against_the_smooth_surface(kind, n, proximity):
    r = solve(star_mesh(n, 3), kind, SolveOptions(proximity=proximity, reference=star_reference(n, 3)))
    assert_converged(r)


@pytest.mark.parametrize("n", [3, 5])
def test_b_at_extraordinary_vertices(n):
    r = solve(star_mesh(n, 3), "B", SolveOptions(reference=star_reference(n, 3)))
    assert r.converged, r.failed
    (loop,) = [h for h, v in zip(r.topology.holes, r.topology.hole_base_vertex, strict=True) if v == 0]
    assert len(loop) == 2 * n
    # the 2n-gon closes: its copies of the centre coincide in M, the sides pair up in length
    copies = loop[r.topology.base_vertex[loop] == 0]
    assert len(copies) == n and np.ptp(r.M[copies], axis=0).max() < 1e-9


def test_cb_at_a_valence_6_vertex_has_a_hexagonal_kite_like_hole():
    r = solve(star_mesh(6, 3), "CB", SolveOptions(reference=star_reference(6, 3)))
    assert r.converged, r.failed
    (loop,) = [h for h, v in zip(r.topology.holes, r.topology.hole_base_vertex, strict=True) if v == 0]
    assert len(loop) == 6
    p = r.Mbar[loop]
    side = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    start = int(np.argmax(r.topology.top_face[loop] >= 0))
    side = np.roll(side, -start)            # sides at box corner k: (2k - 1, 2k)
    pairs = np.abs(side[0::2] - np.roll(side[1::2], 1))
    assert pairs.max() / side.mean() < 1e-3


def test_c_warns_on_a_net_far_from_principal():
    with pytest.warns(KindWarning, match="principal"):
        r = solve(parse_surface("heightfield:n=6"), "C", SolveOptions(lm=LMOptions(iterations=2)))
    assert r.parameters["principal_net"]["principal"] is False
    assert solved("ellipsoid:n=6", "C").parameters["principal_net"]["principal"] is True


def test_collisions_of_a_sharp_valley_are_reported():
    g = flat_grid(8, 4, 20.0)
    V = np.array(g.vertices)
    V[:, 2] = 1.5 * np.abs(V[:, 0] - 80.0)
    valley = QuadMesh(V, g.faces, grid_shape=g.grid_shape, name="valley", source="valley")
    r = solve(valley, "B", SolveOptions(height=0.5))
    assert r.metrics.colliding_pairs > 0 and not r.converged
    assert any("intersecting" in f for f in r.failed)
    gentle = V.copy()
    gentle[:, 2] = 0.3 * np.abs(V[:, 0] - 80.0)
    r = solve(QuadMesh(gentle, g.faces, grid_shape=g.grid_shape), "B", SolveOptions(height=0.5))
    assert r.converged and r.metrics.colliding_pairs == 0


def test_collision_check_finds_a_box_pushed_into_its_neighbour():
    r = flat_box_kirigami(3, 3, "B")
    assert find_collisions(r.M, r.topology).count == 0
    M = np.array(r.M)
    t = r.topology
    box = t.faces[t.face_base == 4].ravel()
    tops = np.unique(box[t.top_face[box] >= 0])
    M[tops] += np.array([14.0, 0.0, -2.0])           # the top of the centre box slides into box 5's side
    found = find_collisions(M, t)
    assert found.count > 0 and [4, 5] in found.box_pairs.tolist()


def test_c_at_a_valence_6_vertex_is_reported_as_far_from_a_principal_net():
    # reference behaviour: the star mesh's spokes meet at 60 deg and its sector grids are skew, so it
    # is no principal net; C needs one (3.3.1) and the solve warns instead of claiming convergence
    with pytest.warns(KindWarning, match="principal"):
        r = solve(star_mesh(6, 3), "C",
                  SolveOptions(proximity="surface", umbilic_cuts=False, lm=LMOptions(iterations=2)))
    net = r.parameters["principal_net"]
    assert net["principal"] is False and net["angle_dev_max_deg"] > 20.0
    (loop,) = [h for h, v in zip(r.topology.holes, r.topology.hole_base_vertex, strict=True) if v == 0]
    assert len(loop) == 6                                  # the centre opens to a hexagon, 3 boxes around it
