"""Hinge-width compensation against the thick-plate model (kirigami_fab.fabrication.hinges)."""
import numpy as np
import pytest
import shapely

from kirigami_fab.fabrication.hinges import folded_panels, hinge_gap
from kirigami_fab.fabrication.sheets import hinge_plan
from kirigami_fab.fabrication.folds import fold_lines

T, TM = 1.5, 1.0


@pytest.mark.parametrize("model", ["arc", "pivot"])
@pytest.mark.parametrize("deg", [15.0, 53.13, 90.0, 106.26, 150.0])
def test_computed_gap_closes_without_collision_half_gap_collides(model, deg):
    rho = np.radians(deg)
    g = float(hinge_gap(rho, T, TM, False, model))
    left, right = folded_panels(g, T, TM, rho, toward_membrane=False, model=model)
    assert left.intersection(right).area < 1e-9          # panels at the folded angle do not intersect
    assert left.distance(right) < 1e-6                   # ... and just touch: the gap is not oversized
    left, right = folded_panels(g / 2, T, TM, rho, toward_membrane=False, model=model)
    assert left.intersection(right).area > 1e-3 * T * T  # with half the gap they do


def test_formulas():
    rho = np.radians(90)
    assert hinge_gap(rho, 1.5, 1.0, False, "arc") == pytest.approx(2.0 * np.pi / 2)
    assert hinge_gap(rho, 1.5, 1.0, False, "pivot") == pytest.approx(2 * 2.0 * np.tan(np.pi / 4))
    assert hinge_gap(rho, 1.5, 1.0, True, "arc") == 0.0


@pytest.mark.parametrize("deg", [30.0, 90.0, 150.0])
def test_folds_toward_the_membrane_need_no_gap(deg):
    left, right = folded_panels(0.0, T, TM, np.radians(deg), toward_membrane=True)
    assert left.intersection(right).area < 1e-12


def test_plan_puts_gaps_only_on_folds_closing_toward_the_plywood(box3, plywood):
    plan = hinge_plan(box3, plywood)
    folds = fold_lines(box3)
    g = plan["gap"][folds.edge]
    toward = folds.closes_toward == plan["side"]
    assert np.all(g[toward] == 0) and np.all(g[~toward] > 0)
    expected = (plywood.thickness + plywood.fold.membrane_thickness / 2) * folds.rho[~toward]
    assert np.allclose(g[~toward], expected)


def test_slot_width_in_written_geometry(box3, plywood):
    """The cut material leaves exactly the computed gap across every wide hinge fold."""
    from kirigami_fab.fabrication.sheets import build_layout
    mat = plywood.with_options(kerf_compensation="software")    # kerf 0: the paths are the material
    layout = build_layout(box3, mat)
    part = layout.parts[0]
    from kirigami_fab.fabrication.operations import Operation
    rings = [shapely.Polygon(p) for op, p, closed in part.paths if op is Operation.CUT_OUTER]
    holes = [shapely.Polygon(p) for op, p, closed in part.paths if op is Operation.CUT_INNER]
    material = shapely.union_all(rings).difference(shapely.union_all(holes))
    plan = hinge_plan(box3, mat)
    folds = fold_lines(box3)
    g = plan["gap"][folds.edge]
    wide = g > mat.kerf
    assert wide.sum() > 0
    seg = folds.segments[wide]
    mid = seg.mean(axis=1)
    d = seg[:, 1] - seg[:, 0]
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1, keepdims=True)
    for sign in (1, -1):
        inside = shapely.points(mid + sign * n * (g[wide] / 2 + 1e-3)[:, None])
        outside = shapely.points(mid + sign * n * (g[wide] / 2 - 1e-3)[:, None])
        assert shapely.covers(material, inside).all()
        assert not shapely.covers(material, outside).any()
