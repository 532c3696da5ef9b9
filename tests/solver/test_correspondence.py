"""Base correspondence B -> B-bar and the initial guess on it (solver.correspondence, solver.initialization)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from kirigami_fab import SolveOptions, solve
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.mesh.samples import principal_star_reference
from kirigami_fab.solver.correspondence import base_correspondence
from kirigami_fab.solver.initialization import initial_kirigami
from kirigami_fab.kinds import build_topology
from kirigami_fab.topology.model import SIDE


@pytest.fixture(scope="module")
def monkey_net():
    """The generator's principal net of the monkey saddle: 150 quads, one valence-6 vertex."""
    from kirigami_fab.basemesh.remesh import generate_base_mesh
    from kirigami_fab.mesh.trisurface import TriSurface

    surface = principal_star_reference(3, refine=10, margin=0.0)
    base = generate_base_mesh(TriSurface(*surface), field="principal", faces=150, singularities="vertices").mesh
    return base, surface


def _corner_angles(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    p = points[faces]
    a, b = np.roll(p, -1, axis=1) - p, np.roll(p, 1, axis=1) - p
    cos = np.einsum("fki,fki->fk", a, b) / (np.linalg.norm(a, axis=2) * np.linalg.norm(b, axis=2))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def test_b_bar_cells_keep_the_shape_of_their_base_faces(monkey_net):
    # C-bar's face vertices are tied to their cells, or the fit shears them (docs/decisions.md)
    base, _ = monkey_net
    topology = build_topology(base, "B")
    corr = base_correspondence(base, topology.box_faces, np.full(base.n_faces, 0.5))
    change = np.abs(_corner_angles(corr.Bbar, base.faces) - _corner_angles(np.asarray(base.vertices), base.faces))
    assert np.median(change) < 3.0 and change.max() < 15.0
    assert corr.iterations <= 10
    offset = np.linalg.norm(corr.Cbar - corr.Bbar[base.faces].mean(axis=1), axis=1)
    assert offset.max() < 0.1 * base.mean_edge_length


def test_initial_side_faces_agree_in_m_and_m_bar(monkey_net):
    # the vertical edges of the side faces (docs/decisions.md, the correspondence on the monkey saddle)
    base, _ = monkey_net
    topology = build_topology(base, "B")
    sf = np.full(base.n_faces, 0.5)
    corr = base_correspondence(base, topology.box_faces, sf)
    M0, Mbar0 = initial_kirigami(topology, base.faces, np.asarray(base.vertices), corr.Bbar, corr.eta2, sf)
    sides = topology.faces[topology.face_kind == SIDE]
    ends = np.roll(sides, -1, axis=1)
    mismatch = np.abs(np.linalg.norm(M0[ends] - M0[sides], axis=2) - np.linalg.norm(Mbar0[ends] - Mbar0[sides], axis=2))
    assert np.median(mismatch[:, [1, 3]]) < 0.03 * base.mean_edge_length


def test_b_converges_on_the_generators_monkey_saddle_net_at_the_defaults(monkey_net):
    # a regression test: it failed before the cells were tied (docs/decisions.md)
    base, surface = monkey_net
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = solve(base, "B", SolveOptions(reference=surface))
    assert r.converged, r.failed
    assert r.metrics.flipped_faces == 0 and r.metrics.overlapping_pairs == 0 and r.metrics.colliding_pairs == 0


# ---- cells of very different size (issue 12) ---------------------------------------------------------
WIDE_ENNEPER = "enneper:n=10,u0=-1,u1=1,v0=-1,v1=1"     # cells differ ~9x in area


def test_flattening_squeezes_no_cell_of_a_graded_net():
    # a two-pin LSCM start left ARAP with a cell squeezed to 1/18 near the centre (min stretch 0.056
    # on the 16 x 16 net); from the Tutte start the least stretch is 0.56
    from kirigami_fab.mesh.arap import expanding_flattening, singular_values

    base = parse_surface(WIDE_ENNEPER).base_mesh()
    V, F = np.asarray(base.vertices), base.faces
    T = np.concatenate([base.triangles(), F[:, [0, 1, 3]], F[:, [1, 2, 3]]])
    stretch = singular_values(V, T, expanding_flattening(V, T, base.triangles()))
    assert stretch[:, 1].min() > 0.4
    assert stretch[:, 0].max() / stretch[:, 1].min() < 3.0


def _cell_expansion(base, height: float, sf: np.ndarray) -> np.ndarray:
    """(m,) expansion of a box of the wished height on each face's own cell."""
    from kirigami_fab.solver.initialization import expansion_for_height

    edge = base.edge_lengths[base.halfedge_edge].reshape(base.faces.shape).mean(axis=1)
    return expansion_for_height(edge, height * edge, sf)


def test_every_box_keeps_a_share_of_its_own_cells_expansion_and_of_its_neighbours():
    # with a floor of a tenth of the expansion on the mean edge, the least expanded cells of the graded
    # net (16 x 16) got 0.009 of their edge and the side faces of their boxes overlapped in M-bar
    # (52 pairs); at 10 x 10 a box then had 0.11 of the mean expansion of the boxes around it, and
    # 0.29 with the floor at 0.3 (measured); now 0.40
    from kirigami_fab.solver.correspondence import FLOOR_SHARE, neighbour_mean
    from kirigami_fab.solver.energies.orientation import signed_areas

    base = parse_surface(WIDE_ENNEPER).base_mesh()
    sf = np.full(base.n_faces, 0.5)
    corr = base_correspondence(base, np.arange(base.n_faces), sf, height=0.3)
    assert (corr.eta2 >= FLOOR_SHARE * _cell_expansion(base, 0.3, sf) * (1 - 1e-9)).all()
    around = neighbour_mean(base.faces, base.n_vertices, np.ones(base.n_faces, dtype=bool), corr.eta2)
    assert (corr.eta2 >= around / 3.0).all()
    assert (signed_areas(corr.Bbar, base.faces) > 0).all()


def test_no_floor_is_lifted_over_a_region_whose_expansion_is_low_all_over():
    # the crest of the revolution surface's bulge wants little expansion. A floor at 0.3 of the wished
    # expansion everywhere held 261 of its 6241 boxes at 50k (79 x 79) and B then needed 103 LM
    # iterations instead of 13 (benchmarks/solve_bench.py); at 24 x 24 it held every box at >= 0.3
    base = parse_surface("revolution:n=24").base_mesh()
    sf = np.full(base.n_faces, 0.5)
    corr = base_correspondence(base, np.arange(base.n_faces), sf, height=0.3)
    share = corr.eta2 / _cell_expansion(base, 0.3, sf)
    assert (share < 0.2).sum() >= 10
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = solve(parse_surface("revolution:n=24"), "B", SolveOptions(collisions=False))
    assert result.converged, result.failed


def test_b_converges_on_a_net_whose_cells_differ_ninefold():
    # before: 50 iterations, L-Err 2.3e-4, 13 flipped faces, 1102 overlapping pairs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = solve(parse_surface(WIDE_ENNEPER), "B")
    assert result.converged, result.failed
