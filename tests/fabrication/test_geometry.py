"""Geometric invariants of the fabrication geometry, measured on what the writers get."""
import functools

import numpy as np
import pytest
import shapely

from kirigami_fab.fabrication.folds import fold_lines
from kirigami_fab.fabrication.loops import boundary_loops, signed_area
from kirigami_fab.fabrication.operations import Operation
from kirigami_fab.fabrication.perforation import fit_pattern, perforate
from kirigami_fab.fabrication.sheets import build_layout

from fab_helpers import THROUGH, cut_lines, part_paths, to_local


def _edge_set(points, tol=1e-7):
    return {tuple(sorted((tuple(np.round(a / tol).astype(np.int64)), tuple(np.round(b / tol).astype(np.int64)))))
            for a, b in points}


@pytest.mark.parametrize("which", ["box3", "cb3"])
def test_combinatorial_loops_cover_every_cut_edge_once(request, which):
    r = request.getfixturevalue(which)
    topo = r.topology
    loops = boundary_loops(topo.faces, r.Mbar)
    segs = [(a, b) for loop in loops for a, b in zip(loop, np.roll(loop, -1), strict=True)]
    assert len(segs) == int(topo.cut_edges.sum()) == len({tuple(sorted(s)) for s in segs})
    assert {tuple(sorted(s)) for s in segs} == {tuple(e) for e in topo.edges[topo.cut_edges]}
    areas = sorted(signed_area(np.asarray(r.Mbar)[loop]) for loop in loops)
    assert areas[-1] > 0 and all(a < 0 for a in areas[:-1])   # one CCW outline, CW holes


@pytest.mark.parametrize("which", ["box3", "cb3"])
def test_cut_paths_closed_and_each_cut_edge_cut_exactly_once(request, which, paper):
    r = request.getfixturevalue(which)
    layout = build_layout(r, paper.with_options(kerf_compensation="software"))
    part = layout.parts[0]
    cuts = part_paths(part, Operation.CUT_OUTER, Operation.CUT_INNER)
    assert cuts and all(closed and len(p) >= 3 and not np.allclose(p[0], p[-1]) for _, p, closed in cuts)
    rings = shapely.union_all(cut_lines(cuts))
    topo = r.topology
    P = np.asarray(r.Mbar)
    cut_seg = P[topo.edges[topo.cut_edges]]
    fold_seg = P[topo.edges[topo.fold_edges]]
    # the written rings run along every cut edge, along no fold edge, and have no extra length
    assert shapely.distance(shapely.points(cut_seg.mean(axis=1)), rings).max() < 1e-9
    assert shapely.distance(shapely.points(fold_seg.mean(axis=1)), rings).min() > 1e-3
    total = sum(shapely.LinearRing(p).length for _, p, _ in cuts)
    assert total == pytest.approx(np.linalg.norm(cut_seg[:, 1] - cut_seg[:, 0], axis=1).sum(), rel=1e-12)


@pytest.mark.parametrize("material", ["paper300gsm", "plywood1.5", "steel0.5"])
def test_no_segment_cut_twice(box3, material):
    layout = build_layout(box3, material)
    for sheet in layout.sheets:
        lines = [shapely.LinearRing(it.points) if it.closed else shapely.LineString(it.points)
                 for it in sheet.items if it.op in THROUGH + (Operation.FOLD_MOUNTAIN, Operation.FOLD_VALLEY)]
        total = sum(line.length for line in lines)
        assert shapely.union_all(lines).length == pytest.approx(total, rel=1e-9)


@pytest.mark.parametrize("material", ["paper300gsm", "plywood1.5"])
def test_kerf_offset_is_half_the_kerf(box3, material):
    """Measured on the written paths: every vertex is kerf/2 from the drawn boundary (kerf 0 export)."""
    from kirigami_fab.fabrication import load_material
    from kirigami_fab.fabrication.kerf import QUAD_SEGS
    mat = load_material(material)
    k = mat.kerf
    layout = build_layout(box3, mat)
    drawn = build_layout(box3, mat.with_options(kerf_compensation="software"))
    pl, pl0 = layout.placements[0], drawn.placements[0]
    ops = (Operation.CUT_OUTER, Operation.CUT_INNER)
    kerfed = [(it.op, to_local(it.points, pl.transform)) for it in layout.sheets[0].items if it.op in ops]
    plain = [(it.op, to_local(it.points, pl0.transform)) for it in drawn.sheets[0].items if it.op in ops]
    ref = shapely.union_all([shapely.LinearRing(p) for _, p in plain])
    # round corners are chords of QUAD_SEGS per quarter circle, so points between arc vertices (and
    # where two offset arcs cross, at pinch points) sit at most the chord sag inside kerf/2
    sag = np.cos(1.1 * np.pi / (4 * QUAD_SEGS))
    exact = 0
    for _op, p in kerfed:
        d = shapely.distance(shapely.points(p), ref)
        assert d.min() >= k / 2 * sag and d.max() <= k / 2 + 1e-9
        exact += int(np.sum(np.abs(d - k / 2) < 1e-9))
        dense = shapely.get_coordinates(shapely.segmentize(shapely.LinearRing(p), k / 10))
        d = shapely.distance(shapely.points(dense), ref)
        assert d.min() >= k / 2 * sag and d.max() <= k / 2 + 1e-9
    assert exact >= 0.7 * sum(len(p) for _, p in kerfed)       # most vertices exactly at kerf/2

    def material_of(rings):   # even-odd fill of the nested, non-crossing rings
        return functools.reduce(shapely.symmetric_difference, [shapely.Polygon(p) for _, p in rings])
    m_k, m_0 = material_of(kerfed), material_of(plain)
    assert m_k.covers(m_0.buffer(-1e-7))                       # outlines moved outward, holes inward
    assert m_k.area - m_0.area == pytest.approx(k / 2 * m_0.boundary.length, rel=0.05)


@pytest.mark.parametrize("which", ["box3", "cb3"])
def test_no_extra_single_line_cuts_without_membrane(request, which, paper):
    # every cut of a perforated sheet is on a closed loop (slits narrower than the kerf: none here)
    part = build_layout(request.getfixturevalue(which), paper).parts[0]
    assert not part_paths(part, Operation.HINGE_SLOT)


def test_slit_narrower_than_kerf_is_cut_as_a_line():
    from kirigami_fab.fabrication.kerf import dilate, swallowed_edges
    a = shapely.box(0, 0, 10, 10)
    b = shapely.box(10.05, 0, 20, 10)          # 0.05 mm slit, kerf 0.15: the dilation closes it
    seg = np.array([[[10, 0], [10, 10]], [[0, 0], [10, 0]]], dtype=float)
    assert swallowed_edges(seg, dilate(shapely.union(a, b), 0.15), 0.15).tolist() == [True, False]


def test_fit_pattern_fills_edges_exactly():
    L = np.array([3.0, 7.3, 10.0, 20.0, 55.5])
    n, F = fit_pattern(L, 1.5, 1.0, 1.0, 0.4)
    assert np.allclose(F * (n * 1.5 + (n - 1) * 1.0 + 2 * 1.0), L)
    assert np.all(n >= 1) and np.all((F > 0.5) & (F < 2.0))
    n, F = fit_pattern(np.array([2.2]), 1.5, 1.0, 1.0, 0.4)   # too short for one cut between end bridges
    assert n[0] == 0


@pytest.mark.parametrize("kerf", [0.0, 0.08])
def test_perforations_end_on_bridges(box3, paper, kerf):
    folds = fold_lines(box3)
    fs = paper.fold
    perf = perforate(folds.segments, fs.cut, fs.bridge, fs.end_bridge, kerf, paper.min_feature)
    L = folds.lengths
    n, F = fit_pattern(L, fs.cut, fs.bridge, fs.end_bridge, paper.min_feature)
    assert np.array_equal(np.bincount(perf.fold, minlength=len(L)), n)
    p0, d = folds.segments[:, 0], folds.segments[:, 1] - folds.segments[:, 0]
    u = d / L[:, None]
    for f in range(len(L)):
        segs = perf.segments[perf.fold == f]
        t = np.sort(np.einsum("skj,j->sk", segs - p0[f], u[f]), axis=1)
        t = t[np.argsort(t[:, 0])]
        # on the fold line
        q = segs.reshape(-1, 2) - p0[f]
        off = np.abs(q[:, 0] * u[f, 1] - q[:, 1] * u[f, 0])
        assert off.max() < 1e-9
        # end bridges (next to the vertices), cuts, bridges: the fitted lengths (kerf taken off the cuts)
        assert t[0, 0] == pytest.approx(fs.end_bridge * F[f] + kerf / 2)
        assert L[f] - t[-1, 1] == pytest.approx(fs.end_bridge * F[f] + kerf / 2)
        assert np.allclose(t[:, 1] - t[:, 0], fs.cut * F[f] - kerf)
        assert np.allclose(t[1:, 0] - t[:-1, 1], fs.bridge * F[f] + kerf)
        assert t[0, 0] >= fs.end_bridge * 0.5


def test_mountain_and_valley_layers_follow_the_fold_sign(box3, paper):
    layout = build_layout(box3, paper)
    part = layout.parts[0]
    folds = fold_lines(box3)
    lines = shapely.linestrings(folds.segments)
    for op, want in ((Operation.FOLD_MOUNTAIN, True), (Operation.FOLD_VALLEY, False)):
        for _, p, _ in part_paths(part, op):
            mid = shapely.Point(p.mean(axis=0))
            nearest = int(np.argmin(shapely.distance(mid, lines)))
            assert bool(folds.mountain[nearest]) is want
    assert part_paths(part, Operation.FOLD_MOUNTAIN) and part_paths(part, Operation.FOLD_VALLEY)


@pytest.mark.parametrize("material", ["paper300gsm", "plywood1.5", "steel0.5"])
@pytest.mark.parametrize("which", ["box3", "cb3"])
def test_labels_inside_faces_and_never_crossing_a_cut(request, which, material):
    r = request.getfixturevalue(which)
    layout = build_layout(r, material)
    mat = layout.material
    P = np.asarray(r.Mbar)
    labelled = set()
    for part in layout.parts:
        cuts = shapely.buffer(shapely.union_all(cut_lines(part_paths(part, *THROUGH))), mat.geometric_kerf / 2 + 1e-6)
        for label in part.labels:
            face = shapely.Polygon(P[r.topology.faces[label.face]])
            strokes = shapely.MultiLineString([s for s in label.strokes(mat.labels.font)])
            assert face.buffer(-0.99 * (mat.labels.clearance + mat.geometric_kerf / 2)).covers(strokes)
            assert not strokes.intersects(cuts)
            assert mat.labels.height_min <= label.height <= mat.labels.height_max
            labelled.add(label.face)
    unl = {f for p in layout.parts for f in p.unlabelled}
    assert labelled | unl == set(range(r.topology.n_faces)) and len(unl) <= r.topology.n_faces // 10
    # every box, face and hole has its label in the map
    kinds = [v["kind"] for v in layout.label_map.values()]
    assert kinds.count("hole") == len(r.topology.holes)
    assert kinds.count("top") == len(r.topology.box_faces) - sum(1 for f in unl if r.topology.face_kind[f] == 0)


def test_split_parts_fit_the_bed_with_matching_joint_labels_and_tabs():
    from kirigami_fab.fabrication import load_material
    from kirigami_fab.testing import flat_box_kirigami
    r = flat_box_kirigami(6, 5, kind="B")
    mat = load_material("paper300gsm").with_options(layout={"bed_width": 120.0, "bed_height": 110.0, "glue_tabs": True})
    layout = build_layout(r, mat)
    assert len(layout.parts) >= 2
    faces = np.concatenate([p.faces for p in layout.parts])
    assert np.array_equal(np.sort(faces), np.arange(r.topology.n_faces))   # every face in exactly one part
    for sheet in layout.sheets:
        pts = np.concatenate([it.points for it in sheet.items])
        assert pts.min() >= 0 and pts[:, 0].max() <= sheet.width and pts[:, 1].max() <= sheet.height
        boxes = [shapely.box(*shapely.MultiPoint(np.concatenate([it.points for it in sheet.items if it.part == name])).bounds)
                 for name in sheet.part_names]
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                assert boxes[i].intersection(boxes[j]).area < 1e-6     # nested parts do not overlap
    joints = {k: v for k, v in layout.label_map.items() if v["kind"] == "joint"}
    assert joints and layout.info["joints"] >= len(joints)
    for v in joints.values():
        assert len(v["faces"]) == 2 and len(set(v["parts"])) == 2   # the same J<k> on both sides of a split
    # glue tabs: the owning part's cut outline encloses more than its faces
    P = np.asarray(r.Mbar)
    grown = 0
    for part in layout.parts:
        faces_area = shapely.union_all(shapely.polygons(P[r.topology.faces[part.faces]])).area
        outer = sum(shapely.Polygon(p).area for op, p, c in part.paths if op is Operation.CUT_OUTER)
        inner = sum(shapely.Polygon(p).area for op, p, c in part.paths if op is Operation.CUT_INNER)
        grown += (outer - inner) > faces_area + 5.0
    assert grown >= 1


def test_union_of_faces_is_the_overlay_union(box3, cb3):
    from kirigami_fab.fabrication.loops import face_polygons, union_of_faces

    for result in (box3, cb3):
        polys = face_polygons(np.asarray(result.Mbar), result.topology.faces)
        fast, overlay = union_of_faces(polys), shapely.union_all(polys)
        assert shapely.equals_exact(shapely.normalize(fast), shapely.normalize(overlay), 0.0)


def test_union_of_overlapping_faces_falls_back_to_the_overlay():
    from kirigami_fab.fabrication.loops import union_of_faces

    squares = shapely.polygons(np.array([[[0, 0], [2, 0], [2, 2], [0, 2]], [[1, 1], [3, 1], [3, 3], [1, 3]]], float))
    union = union_of_faces(squares)
    assert union.is_valid and union.area == pytest.approx(7.0)


@pytest.mark.parametrize("material", ["paper", "plywood"])
def test_the_footprint_is_the_hull_of_every_buffered_open_path(box3, material, request):
    """Leaving out the open paths deep inside the cut region's hull changes no coordinate of the hull."""
    import shapely

    from kirigami_fab.fabrication.sheets import _footprint, build_layout

    layout = build_layout(box3, request.getfixturevalue(material))
    for part in layout.parts:
        open_paths = [p for _, p, closed in part.paths if not closed]
        cut = shapely.polygons([p for op, p, closed in part.paths if closed and op == Operation.CUT_OUTER][0])
        radius = 0.05
        everything = shapely.convex_hull(shapely.geometrycollections(
            [cut, *shapely.buffer(np.array([shapely.linestrings(p) for p in open_paths], dtype=object), radius)]))
        fast = _footprint(cut, open_paths, radius)
        assert np.array_equal(shapely.get_coordinates(fast), shapely.get_coordinates(everything))
        # a fold line poking out of the region counts
        poking = [np.array([[-5.0, -5.0], [1.0, 1.0]])]
        assert _footprint(cut, open_paths + poking, radius).contains(shapely.Point(-5.0, -5.0))
