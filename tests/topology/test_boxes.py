import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.mesh.samples import fan_mesh, flat_grid
from kirigami_fab.kinds import build_topology
from kirigami_fab.topology.model import FLAT, SIDE, TOP


def test_counts_per_type(design):
    b = build_topology(design, "B")
    assert b.n_faces == 5 * design.n_faces
    # vertices: two copies per base edge (one per endpoint) and four box-top corners per face
    assert b.n_vertices == 2 * len(design.edges) + 4 * design.n_faces
    if not (design.valence[~design.boundary_vertices] % 2).any():
        cb = build_topology(design, "CB")
        n_box = len(cb.box_faces)
        assert cb.n_faces == 5 * n_box + (design.n_faces - n_box)
        assert np.count_nonzero(cb.face_kind == FLAT) == design.n_faces - n_box


def test_cb_has_three_faces_per_base_face_on_even_grid():
    grid = flat_grid(4, 4)
    assert build_topology(grid, "CB").n_faces == 3 * grid.n_faces


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_b_hole_is_a_2n_gon(n):
    mesh = fan_mesh(n)
    topology = build_topology(mesh, "B")
    assert len(topology.holes) == 1
    hole = topology.holes[0]
    assert len(hole) == 2 * n
    # every second hole vertex copies the centre, the others are box-top corners
    base = topology.base_vertex[hole]
    assert (base >= 0).sum() == n and set(base[base >= 0]) == {0}


def test_cb_holes_are_quads_with_two_copies():
    topology = build_topology(flat_grid(4, 4), "CB")
    assert len(topology.holes) == 9
    for hole in topology.holes:
        assert len(hole) == 4
        assert (topology.base_vertex[hole] >= 0).sum() == 2


def test_every_edge_is_either_fold_or_cut_once():
    topology = build_topology(flat_grid(3, 2), "B")
    assert np.all(topology.fold_edges ^ topology.cut_edges)
    # a fold edge has one face on each side
    assert np.all((topology.edge_faces[topology.fold_edges] >= 0).all(axis=1))
    # boundary loops use exactly the cut edges
    loop_edges = {tuple(sorted((int(a), int(b)))) for loop in topology.boundary_loops
                  for a, b in zip(loop, np.roll(loop, -1), strict=True)}
    assert loop_edges == {tuple(e) for e in topology.edges[topology.cut_edges].tolist()}


def test_closing_pairs_join_all_copies_of_a_base_vertex():
    mesh = flat_grid(3, 3)
    topology = build_topology(mesh, "B")
    classes = topology.closing_classes
    copies = topology.base_vertex >= 0
    # one class per base vertex, and tops are alone
    assert len(np.unique(classes[copies])) == mesh.n_vertices
    for v in range(mesh.n_vertices):
        assert len(np.unique(classes[topology.base_vertex == v])) == 1
    assert len(np.unique(classes[~copies])) == np.count_nonzero(~copies)


def test_face_kinds_and_base_edges():
    topology = build_topology(flat_grid(2, 2), "B")
    assert np.count_nonzero(topology.face_kind == TOP) == 4
    sides = topology.face_kind == SIDE
    assert np.all(topology.face_base_edge[sides] >= 0)
    assert np.all(topology.face_base_edge[~sides] == -1)


def test_cb_refuses_odd_valence():
    with pytest.raises(DesignError, match="vertex 0 has odd valence 5"):
        build_topology(fan_mesh(5), "CB")


def test_cb_refuses_a_mesh_that_is_not_two_colourable():
    # a Moebius-like strip closed with a twist cannot be coloured; here: a ring of 3 quads
    angles = np.arange(3) * 2 * np.pi / 3
    inner = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(3)])
    outer = 2 * inner
    vertices = np.concatenate([inner, outer])
    faces = np.array([[k, (k + 1) % 3, 3 + (k + 1) % 3, 3 + k] for k in range(3)])
    mesh = QuadMesh(vertices, faces, source="ring3")
    with pytest.raises(DesignError, match="cannot be coloured as a checkerboard"):
        build_topology(mesh, "CB")


def test_unknown_type():
    with pytest.raises(DesignError, match="unknown kirigami type 'X'"):
        build_topology(flat_grid(2, 2), "X")


@pytest.mark.parametrize("kind, sides", [("B", 8), ("pyramid", 8), ("CB", 4)])
def test_holes_stay_apart_where_they_touch(kind, sides):
    """Pyramid apexes are pinch points of M-bar where four holes meet: each hole is still its own loop."""
    topology = build_topology(flat_grid(4, 4), kind)
    assert len(topology.holes) == 9 and len(topology.outlines) == 1
    assert all(len(h) == sides for h in topology.holes)
    for hole, v in zip(topology.holes, topology.hole_base_vertex, strict=True):
        copies = topology.base_vertex[hole]
        assert set(copies[copies >= 0]) == {v}
