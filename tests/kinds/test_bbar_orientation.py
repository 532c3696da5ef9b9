"""CB and C fit B-bar again with its orientation floor where the unguarded start folds over, cut open or not."""
from __future__ import annotations

import warnings
from dataclasses import replace

import pytest

from kirigami_fab import SolveOptions, parse_surface, solve
from kirigami_fab.kinds import get_kind, registry
from kirigami_fab.pipeline import build_problem
from kirigami_fab.solver.auto_cut import CUT_ORIENTATION_SHARE, unfolding_expansion
from kirigami_fab.solver.energies.orientation import signed_areas
from kirigami_fab.solver.verify import flipped_faces

#: Enneper's curvature-line net off its centre (the corpus's enneper_offcentre): its unfolding expands
#: only 1.17x, so nothing is cut, yet (4)-(5) alone flip cells of B-bar along the side nearest the centre
OFF_CENTRE = "enneper:n=10,u0=0.2,u1=1.1,v0=-0.4,v1=0.5"


def _quiet(call, *args):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return call(*args)


@pytest.mark.parametrize("kind", ["CB", "C"])
def test_bbar_keeps_its_cells_without_a_cut(kind):
    design = parse_surface(OFF_CENTRE)
    assert unfolding_expansion(design.base_mesh()).expansion < get_kind(kind).auto_cut_expansion
    problem = _quiet(build_problem, design, kind)
    assert problem.distortion_cuts is None
    Bbar, faces = problem.correspondence.Bbar, problem.base.faces
    assert not flipped_faces(Bbar, faces, 0.0).any()
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(registry._KINDS, kind, replace(get_kind(kind), bbar_orientation=False))
        unguarded = _quiet(build_problem, design, kind).correspondence.Bbar
    assert flipped_faces(unguarded, faces, 0.0).sum() >= 1
    # the cells along that side keep a fair share of the mean cell (unguarded: below zero)
    areas = signed_areas(Bbar, faces)
    assert areas.min() > 0.25 * CUT_ORIENTATION_SHARE * areas.mean()


@pytest.mark.parametrize("kind", ["CB", "C"])
def test_the_off_centre_net_converges(kind):
    result = _quiet(solve, parse_surface(OFF_CENTRE), kind, SolveOptions())
    assert result.converged, result.failed
    assert "auto_cuts" not in result.parameters
