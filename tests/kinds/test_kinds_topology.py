"""Topologies of the further kinds: counts, closing classes, collapsed pyramids, cuts, errors."""
import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.mesh.samples import star_mesh
from kirigami_fab.mesh.combinatorics import straight_line, vertex_ring
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.kinds import build_topology, kind_names
from kirigami_fab.mesh.quad_cuts import cut_base_mesh
from kirigami_fab.topology.model import SIDE, TOP


@pytest.fixture(scope="module")
def base():
    return parse_surface("ellipsoid:n=4").base_mesh()


def top_classes_over(t, base):
    """base vertex -> set of closing classes of the top corners standing over it."""
    tops = np.flatnonzero(t.top_face >= 0)
    over = base.faces[t.top_face[tops], t.top_corner[tops]]
    out = {}
    for v, c in zip(over, t.closing_classes[tops], strict=False):
        out.setdefault(int(v), set()).add(int(c))
    return out


def test_every_kind_is_listed_and_builds(base):
    assert set(kind_names()) == {"B", "CB", "C", "support", "gsupport", "double", "pyramid"}
    for kind in kind_names():
        t = build_topology(base, kind)
        assert t.kind == kind
        per_box = 5 if kind not in ("CB", "C") else 3
        assert t.n_faces == per_box * base.n_faces


def test_unknown_kind_names_all_kinds(base):
    with pytest.raises(DesignError, match="gsupport"):
        build_topology(base, "hexagonal")


def test_c_top_corners_over_a_vertex_are_one_vertex_and_holes_are_two_points(base):
    t = build_topology(base, "C")
    cb = build_topology(base, "CB")
    assert np.array_equal(t.faces, cb.faces)
    for v, classes in top_classes_over(t, base).items():
        assert len(classes) == 1, v
    for loop in t.holes:
        assert len(loop) == 4 and len(np.unique(t.closing_classes[loop])) == 2   # v and the shared top corner
    for loop in cb.holes:
        assert len(np.unique(cb.closing_classes[loop])) == 3                     # v and two top corners


def test_support_closes_tops_and_feet_gsupport_only_tops(base):
    s = build_topology(base, "support")
    g = build_topology(base, "gsupport")
    for t in (s, g):
        assert all(len(c) == 1 for c in top_classes_over(t, base).values())
    interior = np.flatnonzero(~base.boundary_vertices)
    for v in interior:
        copies = np.flatnonzero(s.base_vertex == v)
        assert len(np.unique(s.closing_classes[copies])) == 1
        copies = np.flatnonzero(g.base_vertex == v)
        assert len(np.unique(g.closing_classes[copies])) == len(copies) == 4    # the flaps' feet stay free
    # the two side faces over an inner edge of a support structure coincide in M: same 4 classes
    side = np.flatnonzero(s.face_kind == SIDE)
    edge = s.face_base_edge[side]
    for e in np.flatnonzero(~base.boundary_edges)[:5]:
        pair = side[edge == e]
        assert len(pair) == 2
        a, b = (set(s.closing_classes[s.faces[f]]) for f in pair)
        assert a == b


def test_double_sided_boxes_alternate(base):
    t = build_topology(base, "double", hexagons=True)
    side = t.options["box_side"]
    assert set(np.unique(side)) == {-1, 1} and t.options["hexagons"]
    of_face = np.empty(base.n_faces, dtype=int)
    of_face[t.box_faces] = side
    ef = base.edge_faces[~base.boundary_edges]
    assert (of_face[ef[:, 0]] == -of_face[ef[:, 1]]).all()


def test_double_sided_needs_a_checkerboard():
    with pytest.raises(DesignError, match="checkerboard"):
        build_topology(star_mesh(3, 2), "double")


def test_pyramid_tops_collapse_to_one_apex(base):
    b = build_topology(base, "B")
    p = build_topology(base, "pyramid")
    assert p.n_vertices == b.n_vertices - 3 * base.n_faces
    tops = p.faces[p.face_kind == TOP]
    assert (tops == tops[:, :1]).all()
    sides = p.faces[p.face_kind == SIDE]
    assert (sides[:, 2] == sides[:, 3]).all() and (sides[:, 0] != sides[:, 1]).all()
    # collapsed edges are no edges; every edge has two distinct ends
    assert (p.edges[:, 0] != p.edges[:, 1]).all()
    cbp = build_topology(base, "CB", pyramid=True)
    assert cbp.options["pyramid"] and cbp.n_faces == 3 * base.n_faces


@pytest.mark.parametrize("kind,options,message", [
    ("C", {"pyramid": True}, "pyramid"),
    ("support", {"pyramid": True}, "pyramid"),
    ("B", {"hexagons": True}, "hexagon"),
])
def test_refused_combinations(base, kind, options, message):
    with pytest.raises(DesignError, match=message):
        build_topology(base, kind, **options)


def test_cut_splits_vertices_along_a_slit(base):
    # vertex grid 5 x 5: cut from the boundary vertex 2 to the centre 12 through 7
    cut, origin = cut_base_mesh(base, [[2, 7, 12]])
    assert cut.n_vertices == base.n_vertices + 2            # 2 and 7 split, the tip 12 does not
    assert np.array_equal(np.asarray(cut.vertices), np.asarray(base.vertices)[origin])
    assert np.array_equal(origin[cut.faces], base.faces)
    assert cut.boundary_edges.sum() == base.boundary_edges.sum() + 4


def test_cut_is_invisible_in_M_and_visible_in_Mbar(base):
    cut, origin = cut_base_mesh(base, [[2, 7, 12]])
    uncut = build_topology(base, "B")
    t = build_topology(cut, "B", cut_origin=origin)
    assert t.closing_classes.max() == uncut.closing_classes.max()      # the same vertices of M
    assert len(t.edges) > len(uncut.edges)                             # the sheet is cut open in M-bar
    assert sum(len(o) for o in t.outlines) > sum(len(o) for o in uncut.outlines)


@pytest.mark.parametrize("kind", ["CB", "C", "double"])
def test_a_cut_into_two_pieces_keeps_the_checkerboard_of_the_uncut_mesh(base, kind):
    # the vertex column 1, 6, ..., 21 cuts the 4 x 4 faces into 1 + 3 columns; coloured piece by piece
    # the second piece would start with a box next to the first piece's box column (box against box in M)
    cut, origin = cut_base_mesh(base, [[1, 6, 11, 16, 21]])
    uncut, t = build_topology(base, kind), build_topology(cut, kind, cut_origin=origin)
    assert np.array_equal(t.box_faces, uncut.box_faces)
    if kind == "double":
        assert np.array_equal(t.options["box_side"], uncut.options["box_side"])


def test_an_odd_valence_vertex_on_a_cut_is_refused_for_cb():
    # a cut through the valence-3 centre makes it a boundary vertex of the cut mesh; M closes it again
    mesh = star_mesh(3, 2)
    centre = int(np.flatnonzero(mesh.valence == 3)[0])
    line, end = straight_line(mesh, centre, int(vertex_ring(mesh, centre)[0]))
    assert end == "boundary"
    cut, origin = cut_base_mesh(mesh, [line])
    with pytest.raises(DesignError, match="odd valence 3"):
        build_topology(cut, "CB", cut_origin=origin)


@pytest.mark.parametrize("cuts,message", [
    ([[0, 12]], "not joined"),
    ([[0, 1]], "boundary"),
    ([[2, 99]], "out of range"),
    ([[3]], "at least two"),
])
def test_bad_cuts_are_refused(base, cuts, message):
    with pytest.raises(DesignError, match=message):
        cut_base_mesh(base, cuts)


@pytest.mark.parametrize("n", [3, 5])
def test_b_hole_at_valence_n_is_a_2n_gon(n):
    mesh = star_mesh(n, 2)
    t = build_topology(mesh, "B")
    centre = int(np.flatnonzero(mesh.valence == n)[0])
    (loop,) = [h for h, v in zip(t.holes, t.hole_base_vertex, strict=True) if v == centre]
    assert len(loop) == 2 * n


def test_cb_and_c_hole_at_valence_6_is_a_hexagon():
    mesh = star_mesh(6, 2)
    for kind in ("CB", "C"):
        t = build_topology(mesh, kind)
        (loop,) = [h for h, v in zip(t.holes, t.hole_base_vertex, strict=True) if v == 0]
        assert len(loop) == 6
    c = build_topology(mesh, "C")
    (loop,) = [h for h, v in zip(c.holes, c.hole_base_vertex, strict=True) if v == 0]
    assert len(np.unique(c.closing_classes[loop])) == 2      # three top corners closed into one
