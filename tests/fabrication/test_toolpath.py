"""The G-code tool path and its time estimate (trapezoidal moves, GRBL junction deviation)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from kirigami_fab.errors import MaterialError
from kirigami_fab.fabrication.materials import load_material
from kirigami_fab.fabrication.operations import Operation
from kirigami_fab.fabrication.toolpath import (PLANNER_BLOCKS, ToolPath, _plan, constant_speed_time, motion_time,
                                               plan_time, polyline_time)


def test_long_straight_move_accelerates_cruises_and_decelerates():
    L, v, a = 100.0, 20.0, 500.0          # ramps of v^2/2a = 0.4 mm at each end
    assert polyline_time(np.array([[0.0, 0.0], [L, 0.0]]), v, a, 0.01) == pytest.approx(L / v + v / a)


def test_short_move_never_reaches_the_feed():
    L, v, a = 0.1, 50.0, 100.0            # peak sqrt(a L) = 3.2 mm/s < 50 mm/s
    assert polyline_time(np.array([[0.0, 0.0], [L, 0.0]]), v, a, 0.01) == pytest.approx(2 * math.sqrt(L / a))


def test_collinear_points_do_not_slow_the_move():
    pts = np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 0.0], [100.0, 0.0]])
    assert polyline_time(pts, 20.0, 500.0, 0.01) == pytest.approx(100 / 20.0 + 20.0 / 500.0)


def test_right_angle_corner_speed_is_grbls_junction_deviation_rule():
    a, dev, feed = 1000.0, 0.01, 100.0
    v, _, _ = _plan(np.array([[0.0, 0.0], [50.0, 0.0], [50.0, 50.0]]), np.full(2, feed), a, dev)
    s = math.sin(math.pi / 4)
    assert v[0] == 0 and v[-1] == 0 and v[1] == pytest.approx(math.sqrt(a * dev * s / (1 - s)))


def test_reversal_stops_and_estimate_is_bounded_below_by_constant_speed():
    square = np.array([[0, 0], [40, 0], [40, 40], [0, 40], [0, 0]], dtype=float)
    paths = [ToolPath(Operation.CUT_OUTER, square, 2, 25.0, False)]
    low = constant_speed_time(paths, 150.0)
    slow = motion_time(paths, 150.0, 200.0, 0.005)
    fast = motion_time(paths, 150.0, 5000.0, 0.05)
    limit = motion_time(paths, 150.0, 1e9, 1e6)
    assert slow > fast > low and limit == pytest.approx(low, rel=1e-6)
    back = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]])
    v, _, _ = _plan(back, np.full(2, 25.0), 1000.0, 0.01)
    assert v[1] == pytest.approx(0.0, abs=1e-9)


def test_perforation_on_a_line_runs_through_cuts_and_gaps_without_stopping():
    # slit, gap, slit ... along x: G1 at 50 mm/s, G0 at 150 mm/s; GRBL's planner does not stop
    slits = [ToolPath(Operation.FOLD_VALLEY, np.array([[x, 10.0], [x + 1.5, 10.0]]), 1, 50.0, False)
             for x in np.arange(0.0, 100.0, 2.5)]
    chained = motion_time(slits, 150.0, 1000.0, 0.01)
    rest_to_rest = sum(polyline_time(p.points, p.feed, 1000.0, 0.01) for p in slits)
    assert chained < rest_to_rest
    # every junction between a slit and its gap is straight on: entered at the slit's feed
    points = np.vstack([p.points for p in slits])
    v, length, nominal = _plan(points, np.tile([50.0, 150.0], len(slits))[:-1], 1000.0, 0.01)
    assert v[5:-5].min() == pytest.approx(50.0)


def test_look_ahead_limits_speed_on_many_tiny_moves():
    a, step = 1000.0, 0.01
    pts = np.column_stack([np.arange(0, 1001) * step, np.zeros(1001)])
    v, _, _ = _plan(pts, np.full(1000, 100.0), a, 0.01)
    bound = np.sqrt(2 * a * PLANNER_BLOCKS * step)         # stop within the planned blocks
    assert v.max() == pytest.approx(bound, rel=1e-9)
    assert plan_time(pts, np.full(1000, 100.0), a, 0.01) > 10.0 / bound


def test_presets_carry_machine_acceleration_and_bad_values_are_rejected():
    m = load_material("plywood1.5")
    assert m.acceleration > 0 and 0 < m.junction_deviation <= 1
    data = m.as_dict()
    data["laser"]["acceleration"] = 0.0
    from kirigami_fab.fabrication.materials import material_from_dict
    with pytest.raises(MaterialError, match="laser.acceleration"):
        material_from_dict(data, "x.toml")
    assert material_from_dict(m.as_dict(), "x.toml").acceleration == m.acceleration


def test_polyline_lengths_are_those_of_each_polyline_alone_bit_for_bit():
    from kirigami_fab.fabrication.sheets import SheetItem
    from kirigami_fab.fabrication.toolpath import path_length, polyline_lengths

    rng = np.random.default_rng(11)
    polylines = [rng.normal(scale=50.0, size=(k, 2)) for k in (0, 2, 3, 9, 1, 17, 130, 2, 0, 300, 1)]
    closed = [False, False, True, True, True, False, True, False, True, True, False]
    lengths = polyline_lengths(polylines, closed)
    items = [SheetItem("P01", Operation.CUT_OUTER, p, c) for p, c in zip(polylines, closed, strict=True)]
    assert lengths == [it.length for it in items]
    assert polyline_lengths(polylines) == [path_length(p) for p in polylines]
    assert polyline_lengths([]) == []
