"""The G-code tool path and its time estimate (trapezoidal moves, GRBL junction deviation)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from kirigami_fab.errors import MaterialError
from kirigami_fab.fabrication.materials import load_material
from kirigami_fab.fabrication.operations import Operation
from kirigami_fab.fabrication.toolpath import (ToolPath, _junction_speeds, constant_speed_time, motion_time,
                                               polyline_time)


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
    v, _ = _junction_speeds(np.array([[0.0, 0.0], [50.0, 0.0], [50.0, 50.0]]), feed, a, dev)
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
    v, _ = _junction_speeds(back, 25.0, 1000.0, 0.01)
    assert v[1] == pytest.approx(0.0, abs=1e-9)


def test_presets_carry_machine_acceleration_and_bad_values_are_rejected():
    m = load_material("plywood1.5")
    assert m.acceleration > 0 and 0 < m.junction_deviation <= 1
    data = m.as_dict()
    data["laser"]["acceleration"] = 0.0
    from kirigami_fab.fabrication.materials import material_from_dict
    with pytest.raises(MaterialError, match="laser.acceleration"):
        material_from_dict(data, "x.toml")
    assert material_from_dict(m.as_dict(), "x.toml").acceleration == m.acceleration
