"""Thick plates (fabrication.thicken and its plates, plate_joints, plate_interference): geometry, mitres, gaps, overlap."""
from __future__ import annotations

import dataclasses
import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.fabrication.plate_interference import interference
from kirigami_fab.fabrication.plate_joints import halfedge_edges, square_setbacks
from kirigami_fab.fabrication.plates import FOLD, JOINTS, SIDES, Plates, place_plates
from kirigami_fab.fabrication import thicken as th
from kirigami_fab.fabrication.hinges import hinge_gap
from kirigami_fab.testing import flat_box_kirigami

T = 1.5


@pytest.fixture(scope="module")
def designs():
    return {"B": flat_box_kirigami(4, 4, kind="B"), "CB": flat_box_kirigami(4, 4, kind="CB")}


def _areas(points, faces):
    p = points[faces]
    return 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1)


@pytest.mark.parametrize("kind", ["B", "CB"])
@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize("joint", JOINTS)
def test_membrane_side_of_every_plate_is_its_face(designs, kind, side, joint):
    r = designs[kind]
    model = th.thicken(r, T, side=side, joint=joint)
    assert len(model.folded) == len(model.flat) == r.topology.n_faces
    faces = r.faces[model.folded.face]
    np.testing.assert_allclose(model.folded.vertices[:, :4], r.M[faces], atol=1e-9)
    np.testing.assert_allclose(model.flat.vertices[:, :4], r.Mbar3[faces], atol=1e-9)
    # the far side is at the thickness, on the chosen side of the face
    sign = 1 if side == "outside" else -1
    n = model.folded.normals[:, 1]            # far cap's outward normal
    depth = np.einsum("pkj,pj->pk", model.folded.vertices[:, 4:] - model.folded.vertices[:, :4], n)
    np.testing.assert_allclose(depth, T, rtol=1e-12)
    np.testing.assert_allclose(model.flat.normals[:, 1, 2], sign, atol=1e-12)


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_square_plates_have_volume_area_times_thickness(designs, kind):
    r = designs[kind]
    model = th.thicken(r, T, joint="square")
    np.testing.assert_allclose(model.flat.volumes, _areas(r.Mbar3, r.faces) * T, rtol=1e-12)
    np.testing.assert_allclose(model.folded.volumes, _areas(r.M, r.faces) * T, rtol=1e-12)


@pytest.mark.parametrize("kind", ["B", "CB"])
@pytest.mark.parametrize("side", SIDES)
def test_flat_and_folded_plates_are_the_same_solids(designs, kind, side):
    model = th.thicken(designs[kind], T, side=side)          # mitres and corner bevels included
    def distances(v):
        return np.linalg.norm(v[:, :, None] - v[:, None, :], axis=3)
    np.testing.assert_allclose(distances(model.flat.vertices), distances(model.folded.vertices), atol=1e-9)
    np.testing.assert_allclose(model.flat.volumes, model.folded.volumes, rtol=1e-9)


@pytest.mark.parametrize("kind, side", [("B", "outside"), ("B", "inside"), ("CB", "outside")])
def test_mitred_plates_do_not_overlap(designs, kind, side):
    model = th.thicken(designs[kind], T, side=side)
    check = interference(model.folded)
    assert check.pairs_checked > len(model.folded)           # neighbours were really examined
    assert check.relative < 1e-6, check.worst


_SOLVED = {}


def _solved(spec, kind):
    from kirigami_fab import parse_surface, solve

    if (spec, kind) not in _SOLVED:
        _SOLVED[spec, kind] = solve(parse_surface(spec), kind)
    result = _SOLVED[spec, kind]
    if not result.converged:
        pytest.skip(f"the solver did not converge on {spec} {kind} ({', '.join(result.failed)})")
    return result


@pytest.mark.parametrize("spec, kind, side", [("enneper:n=8", "B", "outside"), ("enneper:n=8", "B", "inside"),
                                              ("ellipsoid:n=8", "CB", "outside")])
def test_solved_curved_design_has_no_interference(spec, kind, side):
    """On solved (slightly non-planar) kirigami the mitres and bevels leave < 1e-6 overlap."""
    result = _solved(spec, kind)
    model = th.thicken(result, 1.0, side=side)      # 1 mm on ~14 mm edges, folds up to 151 degrees
    assert not model.skipped
    check = interference(model.folded)
    assert check.relative < 1e-6, check.worst
    # the membrane side stays on the faces within their planarity error
    err = np.abs(model.folded.vertices[:, :4] - result.M[result.faces[model.folded.face]]).max()
    assert err < 1e-3 * np.linalg.norm(np.ptp(result.M, axis=0))


def test_neighbours_share_the_mitre_plane_exactly(designs):
    r = designs["B"]
    model = th.thicken(r, T)
    topo = r.topology
    he_edge, other = halfedge_edges(topo)
    plates = model.folded
    row = {int(f): i for i, f in enumerate(plates.face)}
    fold = model.recipe.edge_kind == FOLD
    checked = 0
    for f, k in zip(*np.nonzero(fold), strict=True):
        g = int(other[f, k])
        kg = int(np.flatnonzero(he_edge[g] == he_edge[f, k])[0])
        a, b = row[int(f)], row[g]
        np.testing.assert_array_equal(plates.normals[a, 2 + k], -plates.normals[b, 2 + kg])
        np.testing.assert_array_equal(plates.offsets[a, 2 + k], -plates.offsets[b, 2 + kg])
        checked += 1
    assert checked == 2 * int(topo.fold_edges.sum())


def test_wrong_mitre_overlaps(designs):
    r = designs["B"]
    model = th.thicken(r, T)
    fold = model.recipe.edge_kind == FOLD
    wrong = dataclasses.replace(model.recipe, tilt=np.where(fold, 0.5 * model.recipe.tilt, model.recipe.tilt))
    check = interference(place_plates(r.M, r.topology, wrong))
    assert check.relative > 1e-3
    assert check.worst and check.worst[0][2] > 0
    # square ends without hinge gaps collide at the folds that close toward the plates
    assert interference(th.thicken(r, T, joint="square").folded).relative > 1e-3


def test_cb_inside_reports_the_flat_faces_corner_contacts(designs):
    """Flat faces of CB meet at a corner with folds on both sides: no bevel exists, so it is reported."""
    model = th.thicken(designs["CB"], T, side="inside")
    check = interference(model.folded)
    assert check.relative > 1e-5
    faces = {int(name[1:]) for a, b, _ in check.worst for name in (a, b)}
    assert all(designs["CB"].topology.face_kind_names[f] == "flat" for f in faces)


@pytest.mark.parametrize("model_name", ["pivot", "arc"])
def test_square_plates_with_hinge_gaps(designs, model_name):
    """Laser-cut (square) plates set back by the hinge gap: pivot gaps never collide, half of them do."""
    r = designs["B"]
    rho = np.abs(r.fold_angles)
    toward_plates = r.fold_angles < 0            # valleys close toward +z, where "outside" plates are
    gaps = np.where(r.topology.fold_edges, hinge_gap(rho, T, 0.0, ~toward_plates, model_name), 0.0)
    check = interference(th.thicken(r, T, joint="square", gaps=gaps).folded)
    half = interference(th.thicken(r, T, joint="square", gaps=0.5 * gaps).folded)
    if model_name == "pivot":
        assert check.relative < 1e-6, check.worst
    else:
        assert check.relative > 0                # the arc hinge also slides the panels; a rigid pivot needs more
    assert half.relative > check.relative + 1e-4


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_square_setbacks_clear_folds_and_box_corners(designs, kind):
    """Laser-cut plates inside the boxes collide at the box corners unless those ends are set back."""
    r = designs[kind]
    gaps, setbacks = square_setbacks(r, T, side="inside")
    # at the folds: the pivot hinge gap of the fabrication layer (no membrane), where the fold closes
    # toward the plates (mountains, seen from +z, for plates below the sheet)
    fold = r.topology.fold_edges
    expected = hinge_gap(np.abs(r.fold_angles), T, 0.0, r.fold_angles < 0, "pivot")
    np.testing.assert_allclose(gaps[fold], expected[fold], atol=1e-9)
    assert (setbacks[fold] == 0).all() and setbacks.max() > 0.5
    folds_only = th.thicken(r, T, side="inside", joint="square", gaps=gaps)
    both = th.thicken(r, T, side="inside", joint="square", gaps=gaps, cut_setbacks=setbacks)
    corners = interference(folds_only.folded)
    assert corners.relative > 1e-2
    assert all(r.topology.face_base[int(a[1:])] == r.topology.face_base[int(b[1:])] for a, b, _ in corners.worst)
    assert interference(both.folded).relative < 1e-6
    assert both.flat.volume < folds_only.flat.volume             # the relief is material cut away


def test_flat_mitres_are_v_grooves_of_the_pivot_gap(designs):
    """Unfolded, a mitre toward the plates opens 2 t tan(rho/2) on the far side (the pivot hinge gap)."""
    r = designs["B"]
    model = th.thicken(r, T, relief=False)
    topo = r.topology
    he_edge, _ = halfedge_edges(topo)
    plates = model.flat
    rho = np.abs(r.fold_angles)
    fold = model.recipe.edge_kind == FOLD
    for f, k in zip(*np.nonzero(fold), strict=True):
        e = he_edge[f, k]
        a, b = r.Mbar3[r.faces[f, k]], r.Mbar3[r.faces[f, (k + 1) % 4]]
        u = np.cross(b - a, [0, 0, 1.0])
        u /= np.linalg.norm(u)
        far = plates.vertices[f, 4 + k]
        setback = -(far - a) @ u                  # how far the far edge sits inside the face
        expected = T * np.tan(rho[e] / 2) * (1 if r.fold_angles[e] < 0 else -1)
        assert setback == pytest.approx(expected, abs=1e-9)


def test_gaps_set_plates_back_on_the_sheet(designs):
    r = designs["CB"]
    g = 0.8
    model = th.thicken(r, T, joint="square", gaps=g)
    fold_len = np.linalg.norm(np.diff(r.Mbar[r.topology.edges], axis=1)[:, 0], axis=1)[r.topology.fold_edges].sum()
    # each fold removes a strip of width g (half from each side); corners overlap by (g/2)^2 terms
    removed = (_areas(r.Mbar3, r.faces).sum() * T - model.flat.volume) / T
    assert removed == pytest.approx(g * fold_len, rel=0.05)
    assert removed < g * fold_len


def test_pyramid_tops_are_skipped_and_sides_become_triangular_prisms():
    r = flat_box_kirigami(3, 3, kind="B", sf=0.0)
    model = th.thicken(r, T)
    tops = np.flatnonzero(r.topology.face_kind == 0)
    assert set(tops) <= set(model.skipped)
    assert all("zero area" in model.skipped[int(f)] for f in tops)
    assert len(model.folded) == r.topology.n_faces - len(model.skipped)
    assert model.folded.collapsed.any(axis=1).all()          # every kept side face has its apex edge collapsed
    assert (model.folded.volumes > 0).all()
    np.testing.assert_allclose(model.flat.volumes, model.folded.volumes, rtol=1e-9)
    _, loops = model.folded.polygons(0)
    assert sorted(len(loop) for loop in loops) == [3, 3, 4, 4, 4]


def test_plates_too_thick_for_their_face_are_skipped_not_inverted():
    r = flat_box_kirigami(3, 3, kind="B", sf=0.2)             # 4 mm tops, 40 degree folds to the sides
    fits = th.thicken(r, 5.5, side="inside", seams="mitre")   # top's far side: 4 - 2 * 5.5 tan(20 deg) > 0
    assert not fits.skipped and (fits.folded.volumes > 0).all()
    model = th.thicken(r, 6.0, side="inside", seams="mitre")  # ... < 0: the tops (and here the sides) do not fit
    tops = set(np.flatnonzero(r.topology.face_kind == 0).tolist())
    assert tops <= set(model.skipped) and all("does not fit" in why for why in model.skipped.values())
    assert len(model.folded) + len(model.skipped) == r.topology.n_faces
    assert not len(model.folded.unfit) and (model.folded.volumes > 0).all()
    assert interference(model.folded).total_volume == 0.0


def test_intersection_volume_is_exact():
    r = flat_box_kirigami(2, 2, kind="CB")
    plates = th.thicken(r, T, joint="square").flat
    flat = np.flatnonzero(r.topology.face_kind[plates.face] == 2)[0]
    pick = np.array([flat, flat])
    shift = np.zeros((2, 8, 3))
    shift[1, :, 2] = T / 3                                   # the copy slides up by a third of the thickness
    sh = shift[:, 0]
    twins = Plates(vertices=plates.vertices[pick] + shift, normals=plates.normals[pick],
               offsets=plates.offsets[pick] + np.einsum("pkj,pj->pk", plates.normals[pick], sh),
               face=plates.face[pick], labels=("a", "b"), collapsed=plates.collapsed[pick],
               thickness=T, sign=1)
    check = interference(twins)
    assert check.total_volume == pytest.approx(plates.volumes[flat] * 2 / 3, rel=1e-9)
    assert check.worst[0][:2] == ("a", "b")


@pytest.mark.parametrize("thickness", [0, -1, float("nan"), float("inf"), "thick"])
def test_bad_thickness(designs, thickness):
    with pytest.raises(DesignError, match="thickness"):
        th.thicken(designs["B"], thickness)


def test_bad_options(designs):
    r = designs["B"]
    with pytest.raises(DesignError, match="side"):
        th.thicken(r, T, side="left")
    with pytest.raises(DesignError, match="joint"):
        th.thicken(r, T, joint="dovetail")
    with pytest.raises(DesignError, match="one value per edge"):
        th.thicken(r, T, gaps=np.zeros(3))
    with pytest.raises(DesignError, match="edge 0"):
        th.thicken(r, T, gaps=np.full(len(r.topology.edges), -1.0))
    with pytest.raises(DesignError, match="labels"):
        th.thicken(r, T, labels=["x"])


def test_labels_follow_faces(designs):
    r = designs["B"]
    names = [f"face-{i}" for i in range(r.topology.n_faces)]
    model = th.thicken(r, T, labels=names)
    assert model.folded.labels == tuple(names[f] for f in model.folded.face)
    assert th.thicken(r, T).flat.labels[:2] == ("F0", "F1")
