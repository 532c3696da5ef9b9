"""Cuts that let closed surfaces unfold: B / CB with the generator's cuts (paper Figs. 12, 22).

The figures these designs gave when written: docs/decisions.md, "Closed surfaces and seamless base
meshes (tests/basemesh)".
"""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh import samples
from kirigami_fab.basemesh.cut import edge_polylines
from kirigami_fab.basemesh.remesh import generate_base_mesh, quad_expansion
from kirigami_fab import SolveOptions, solve
from kirigami_fab.mesh.quad_cuts import cut_edges_from_polylines


def _reference(surface):
    return np.asarray(surface.vertices), np.asarray(surface.faces)


def _expansion(result):
    return quad_expansion(result.mesh, cut_edges_from_polylines(result.mesh, result.cuts))


@pytest.mark.slow
def test_icosphere_extra_cuts_lower_the_expansion():
    s = samples.icosphere()
    plain = generate_base_mesh(s, field="arap", faces=160, max_unfolding_expansion=None)
    r = generate_base_mesh(s, field="arap", faces=160)
    before, after = _expansion(plain), _expansion(r)
    # the generator stops once a cut lowers the expansion by less than 5 %, which can leave it a little
    # above its 1.5 target; which cuts those are depends on the CPU's round-off (3.13 -> 1.54 on one)
    assert before[4] > 2.5 and after[4] <= 1.6
    assert any("expansion of the quad mesh" in note for note in r.notes)     # the user is told why
    cut = after[0]
    assert cut.n_boundary_loops == 1 and cut.euler_characteristic == 1      # still one disk
    # no face hangs by a single edge (its three free flaps overlap)
    free = np.bincount(cut.edge_faces[cut.boundary_edges].max(axis=1), minlength=cut.n_faces)
    assert free.max() <= 2


@pytest.mark.slow
def test_B_converges_on_the_icosphere_with_the_generators_cuts():
    # which cuts the generator finds depends on the CPU's round-off (docs/decisions.md, closed surfaces)
    s = samples.icosphere()
    r = generate_base_mesh(s, field="arap", faces=150)
    assert _expansion(r)[4] <= 1.5
    res = solve(r.mesh, "B", SolveOptions(reference=_reference(s), cuts=list(r.cuts)))
    assert res.converged, res.failed
    assert res.metrics.overlapping_pairs == 0 and res.metrics.flipped_faces == 0


@pytest.mark.slow
def test_torus_handles_are_cut_along_a_meridian_and_the_inner_equator():
    R, r_tube = 80.0, 30.0
    s = samples.closed_torus(R=R, r=r_tube)
    res = generate_base_mesh(s, field="principal", faces=250, max_unfolding_expansion=None)
    V = np.asarray(res.mesh.vertices)
    on_cut = np.unique(np.concatenate(res.cuts))
    rho = np.hypot(V[on_cut, 0], V[on_cut, 1])
    inner = np.abs(rho - (R - r_tube)) < 0.1 * r_tube
    # the rest lies in one meridian plane (angle u constant)
    u = np.arctan2(V[on_cut[~inner], 1], V[on_cut[~inner], 0])
    spread = np.angle(np.exp(1j * (u - u[0])))
    assert inner.sum() >= 10 and np.abs(spread).max() < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("faces", [160, 250])
def test_torus_B_converges_with_the_generator_cuts(faces):
    s = samples.closed_torus()
    r = generate_base_mesh(s, field="principal", faces=faces)
    res = solve(r.mesh, "B", SolveOptions(reference=_reference(s), cuts=list(r.cuts)))
    assert res.converged, res.failed
    assert res.metrics.overlapping_pairs == 0


def _mesh_loops(mesh, along):
    """Edge masks of the closed vertex loops formed by the edges ``along`` (mask)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e, n = mesh.edges, mesh.n_vertices
    _, label = connected_components(coo_matrix((np.ones(along.sum()), tuple(e[along].T)), shape=(n, n)),
                                    directed=False)
    loops = []
    for k in np.unique(label[e[along, 0]]):
        mask = along & (label[e[:, 0]] == k)
        if (np.bincount(e[mask].ravel())[np.unique(e[mask])] == 2).all():
            loops.append(mask)
    return loops


def _torus_lines(mesh, R):
    """(parallel loops, their mean angle v, meridian loops) of a principal torus mesh."""
    V = np.asarray(mesh.vertices)
    u = np.arctan2(V[:, 1], V[:, 0])
    v = np.arctan2(V[:, 2], np.hypot(V[:, 0], V[:, 1]) - R)
    e = mesh.edges
    du = np.abs(np.angle(np.exp(1j * (u[e[:, 1]] - u[e[:, 0]]))))
    dv = np.abs(np.angle(np.exp(1j * (v[e[:, 1]] - v[e[:, 0]]))))
    parallels = _mesh_loops(mesh, dv < 0.3 * du)
    mean_v = [np.angle(np.exp(1j * v[e[p]]).mean()) for p in parallels]
    return parallels, np.asarray(mean_v), _mesh_loops(mesh, du < 0.3 * dv)


@pytest.mark.slow
def test_torus_in_two_sheets_CB_converges():
    R = 80.0
    s = samples.closed_torus(R=R)
    r = generate_base_mesh(s, field="principal", faces=160, max_unfolding_expansion=None)
    m = r.mesh
    parallels, v, meridians = _torus_lines(m, R)
    outer, inner = parallels[np.argmin(np.abs(v))], parallels[np.argmin(np.abs(np.abs(v) - np.pi))]
    e = m.edges
    mask = outer | inner | meridians[0]
    cuts = edge_polylines(e, mask)
    res = solve(m, "CB", SolveOptions(reference=_reference(s), cuts=list(cuts)))
    assert res.converged, res.failed
    # two sheets in M-bar (the outer and the inner half), apart: no face pair overlaps
    from kirigami_fab.solver.correspondence import vertex_pieces

    assert np.unique(vertex_pieces(res.topology.faces, len(res.Mbar))).size == 2
    assert res.metrics.overlapping_pairs == 0
