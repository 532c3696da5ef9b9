"""Automatic cuts of distorted designs (solver.auto_cut, paper Fig. 12): cut where it helps, closed in M, open in M-bar."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from kirigami_fab import SolveOptions, parse_surface, solve
from kirigami_fab.kinds import get_kind, registry
from kirigami_fab.solver.auto_cut import choose_cuts, unfolding_expansion

#: Enneper's curvature-line net over [-0.8, 0.8]^2 at 14 x 14: its unfolding expands 1.76x
WIDE_ENNEPER = "enneper:n=14,u0=-0.8,u1=0.8,v0=-0.8,v1=0.8"


def _solve(spec, kind, **settings):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve(parse_surface(spec), kind, SolveOptions(**settings))


@pytest.fixture(scope="module")
def cut_result():
    return _solve(WIDE_ENNEPER, "CB")


def test_cuts_lower_the_expansion_along_mesh_lines_to_the_boundary():
    base = parse_surface(WIDE_ENNEPER).base_mesh()
    before = unfolding_expansion(base)
    chosen = choose_cuts(base, 1.6)
    assert chosen is not None and chosen.expansion_before == pytest.approx(before.expansion)
    assert chosen.expansion_after < 0.9 * before.expansion
    assert unfolding_expansion(base, chosen.cuts).expansion == pytest.approx(chosen.expansion_after)
    edges = {tuple(e) for e in np.sort(np.asarray(base.edges), axis=1).tolist()}
    boundary = np.asarray(base.boundary_vertices)
    for line in chosen.cuts:
        assert all(tuple(sorted((int(a), int(b)))) in edges for a, b in zip(line[:-1], line[1:], strict=True))
        assert boundary[line[0]] and not boundary[line[1:-1]].any()
    assert unfolding_expansion(base, chosen.cuts).overlaps == 0


def test_no_cut_below_the_limit():
    base = parse_surface("ellipsoid:n=6").base_mesh()
    assert unfolding_expansion(base).expansion < 1.6
    assert choose_cuts(base, 1.6) is None


def test_cb_converges_with_the_automatic_cut_and_says_where(cut_result):
    assert cut_result.converged, cut_result.summary()
    automatic = cut_result.parameters["auto_cuts"]
    assert automatic["expansion_before"] > get_kind("CB").auto_cut_expansion > automatic["expansion_after"]
    assert automatic["cuts"] and all(c in cut_result.parameters["cuts"] for c in automatic["cuts"])
    assert "\nautomatic cuts -- " + automatic["summary"] in cut_result.summary()
    assert "\n" not in automatic["summary"] and "--no-auto-cuts" in automatic["summary"]


def test_the_cut_closes_in_M_and_opens_in_Mbar(cut_result):
    origin = np.asarray(cut_result.parameters["cut_origin"])
    scale = cut_result.base.mean_edge_length
    copies = [np.flatnonzero(origin == v) for v in np.unique(origin)]
    split = [c for c in copies if len(c) > 1]
    assert split
    gap_M = max(float(np.linalg.norm(cut_result.B[c] - cut_result.B[c[0]], axis=1).max()) for c in split)
    gap_Mbar = [float(np.linalg.norm(cut_result.Bbar[c] - cut_result.Bbar[c[0]], axis=1).max()) for c in split]
    assert gap_M < 1e-6 * scale
    assert min(gap_Mbar) > 0.1 * scale


def test_switched_off_the_sheet_stays_whole():
    # (it converges uncut too since B-bar's orientation floor applies without a cut: docs/decisions.md,
    # B-bar orientation floor without a cut)
    result = _solve(WIDE_ENNEPER, "CB", auto_cuts=False)
    assert "auto_cuts" not in result.parameters and "cut_origin" not in result.parameters


def test_b_does_not_cut():
    assert get_kind("B").auto_cut_expansion is None
    result = _solve("enneper:n=8,u0=-1,u1=1,v0=-1,v1=1", "B")
    assert "auto_cuts" not in result.parameters


def test_cb_solves_the_whole_sheet_when_the_cut_one_does_not_converge():
    # a capsule's principal base mesh (kirigami-fab base --field principal --faces 200 --for CB, as the
    # corpus makes it) expands 1.88x: at planarity weight 1, cut open without CB's separation at the
    # cuts, the two sides of a cut overlap in M-bar (2 pairs) while the whole sheet converges
    # (docs/decisions.md, automatic cuts); with the separation the cut sheet converges itself
    from dataclasses import replace
    from pathlib import Path

    import trimesh

    from kirigami_fab.io.obj import read_quad_obj

    capsule = trimesh.creation.capsule(height=1.2, radius=0.5)
    V = np.asarray(capsule.vertices, dtype=float)
    V = (V - V.mean(axis=0)) * (200.0 / float(np.ptp(V, axis=0).max()))
    base = read_quad_obj(Path(__file__).parent.parent / "data" / "meshes" / "capsule_principal_CB.obj")
    options = SolveOptions(reference=(V, np.asarray(capsule.faces)), w_planarity=1.0)
    with warnings.catch_warnings(), pytest.MonkeyPatch.context() as patch:
        warnings.simplefilter("ignore")
        separated = solve(base, "CB", options)
        patch.setitem(registry._KINDS, "CB", replace(get_kind("CB"), extra_blocks=None))
        result = solve(base, "CB", options)
    assert separated.converged and "auto_cuts" in separated.parameters, separated.failed
    assert result.converged, result.failed
    assert "auto_cuts" not in result.parameters and "cut open it did not converge" in result.parameters[
        "auto_cuts_dropped"]
    assert "automatic cuts -- " in result.summary()
