"""CB on a closed mesh: M-bar faces meeting at a cut or boundary bend kept apart, colliding boxes pulled apart.

The base mesh that ``kirigami-fab base`` writes for the corpus design closed_sphere: without either
remedy the LM meets every other tolerance and leaves one pair of M-bar faces overlapping and one
pair of boxes colliding in M.
"""
from __future__ import annotations

from pathlib import Path

from kirigami_fab import SolveOptions
from kirigami_fab.io.load import load_design_with_cuts
from kirigami_fab.testing import assert_converged, solve_with_kind_changes

SPHERE = Path(__file__).resolve().parents[1] / "data" / "collisions" / "sphere_base_CB.obj"


def _solve_cb(**spec_changes):
    loaded = load_design_with_cuts(SPHERE)
    return solve_with_kind_changes(loaded.mesh, "CB", SolveOptions(cuts=tuple(loaded.cuts)), **spec_changes)


def test_without_separation_and_collision_repair_a_pair_overlaps_and_boxes_collide():
    before = _solve_cb(extra_blocks=None, repair_collisions=False)
    assert not before.converged
    assert before.metrics.overlapping_pairs > 0 and before.metrics.colliding_pairs > 0
    assert all("overlapping" in f or "intersecting" in f for f in before.failed), before.failed


def test_the_separation_alone_removes_the_overlap_and_leaves_the_collision():
    separated = _solve_cb(repair_collisions=False)
    assert not separated.converged and separated.metrics.overlapping_pairs == 0
    assert all("intersecting" in f for f in separated.failed), separated.failed


def test_cb_keeps_the_faces_at_the_cuts_apart_and_repairs_the_collision():
    after = _solve_cb()
    assert after.converged, after.summary()
    assert after.metrics.overlapping_pairs == 0 and after.metrics.colliding_pairs == 0
    assert_converged(after)
