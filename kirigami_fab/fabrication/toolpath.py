"""The laser's tool path for one sheet, and how long a GRBL machine takes to run it.

:func:`toolpaths` is what the G-code writer emits and what the time estimate measures: every
output path in cutting order, closed loops repeated back to their start. With
``kerf_compensation = "software"`` the files meant for laser software (DXF, SVG, .lbrn2) keep the
drawn geometry and the .lbrn2 asks LightBurn to offset it, but G-code is run as it is, so here
the closed cut loops are offset by kerf/2 (outlines outward, holes inward: the same offsets the
geometry mode draws; :mod:`kirigami_fab.fabrication.kerf`).

:func:`motion_time` plans the moves as GRBL does: straight segments at the feed, trapezoidal
speed profiles with the machine's acceleration, corner speeds from GRBL's junction-deviation
rule, at rest where a cut run starts or ends (each G0 travel starts and ends at rest too).
:func:`constant_speed_time` ignores acceleration: a lower bound.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .kerf import QUAD_SEGS
from .operations import OUTPUT_ORDER, Operation


@dataclass(frozen=True, eq=False)
class ToolPath:
    op: Operation
    points: np.ndarray       # (k, 2) mm, closed loops end on their first point
    passes: int
    feed: float              # mm/s
    compensated: bool        # offset by kerf/2 here (software kerf mode)


def _offset_loop(points: np.ndarray, op: Operation, kerf: float) -> np.ndarray | None:
    poly = shapely.Polygon(points)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    distance = kerf / 2 if op is Operation.CUT_OUTER else -kerf / 2
    grown = shapely.buffer(poly, distance, quad_segs=QUAD_SEGS, join_style="round")
    if grown.is_empty or grown.geom_type != "Polygon":
        return None           # a hole narrower than the kerf, or a loop split by the offset: cut as drawn
    ring = np.asarray(grown.exterior.coords)
    # start where the drawn loop starts (the closest vertex), so the run order stays the same
    start = int(np.argmin(np.linalg.norm(ring[:-1] - points[0], axis=1)))
    return np.vstack([ring[start:-1], ring[:start + 1]])


def toolpaths(sheet) -> list[ToolPath]:
    m = sheet.material
    software = m.kerf_compensation == "software" and m.kerf > 0
    out = []
    for op in OUTPUT_ORDER:
        s = m.setting(op.style.laser_key)
        for item in sheet.by_op(op):
            pts = np.asarray(item.points, dtype=float)
            compensated = False
            if software and item.closed and op.style.kerf_offset and len(pts) >= 3:
                off = _offset_loop(pts, op, m.kerf)
                if off is not None:
                    pts, compensated = off, True
            if item.closed and not compensated:
                pts = np.vstack([pts, pts[:1]])
            out.append(ToolPath(op, pts, s.passes, s.speed, compensated))
    return out


def _junction_speeds(points: np.ndarray, feed: float, accel: float, deviation: float) -> np.ndarray:
    """Speed allowed at each vertex of a polyline (0 at both ends), GRBL's junction deviation."""
    d = np.diff(points, axis=0)
    length = np.linalg.norm(d, axis=1)
    keep = length > 1e-9
    d, length = d[keep], length[keep]
    n = len(length)
    v = np.zeros(n + 1)
    if n == 0:
        return v, length
    u = d / length[:, None]
    cos_theta = np.clip(-(u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)   # 1: reversal, -1: straight on
    sin_half = np.sqrt(np.maximum(0.5 * (1.0 - cos_theta), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        vj = np.sqrt(accel * deviation * sin_half / (1.0 - sin_half))
    vj = np.where(sin_half > 1 - 1e-9, feed, vj)                 # straight on: no limit
    v[1:-1] = np.minimum(np.nan_to_num(vj, nan=0.0), feed)
    # forward (accelerate) and backward (decelerate) passes
    for i in range(n):
        v[i + 1] = min(v[i + 1], np.sqrt(v[i] ** 2 + 2 * accel * length[i]))
    for i in range(n - 1, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * accel * length[i]))
    return v, length


def _trapezoid_time(length: np.ndarray, v0: np.ndarray, v1: np.ndarray, vmax: float, accel: float) -> float:
    peak = np.sqrt((2 * accel * length + v0 ** 2 + v1 ** 2) / 2)
    cruise = peak > vmax
    t_tri = (2 * peak - v0 - v1) / accel
    d_acc, d_dec = (vmax ** 2 - v0 ** 2) / (2 * accel), (vmax ** 2 - v1 ** 2) / (2 * accel)
    t_trap = (2 * vmax - v0 - v1) / accel + (length - d_acc - d_dec) / vmax
    return float(np.where(cruise, t_trap, t_tri).sum())


def polyline_time(points: np.ndarray, feed: float, accel: float, deviation: float) -> float:
    """Seconds to run one polyline from rest to rest (trapezoidal moves, junction deviation)."""
    v, length = _junction_speeds(points, feed, accel, deviation)
    return _trapezoid_time(length, v[:-1], v[1:], feed, accel) if len(length) else 0.0


def _travel_moves(paths: list[ToolPath]) -> list[float]:
    """Lengths of the G0 moves: origin -> each path start (each pass), ... -> back to the origin."""
    pos, moves = np.zeros(2), []
    for p in paths:
        for _ in range(p.passes):
            moves.append(float(np.linalg.norm(p.points[0] - pos)))
            pos = p.points[-1]
    moves.append(float(np.linalg.norm(pos)))
    return moves


def motion_time(paths: list[ToolPath], travel_speed: float, accel: float, deviation: float) -> float:
    cut = sum(p.passes * polyline_time(p.points, p.feed, accel, deviation) for p in paths)
    travel = _trapezoid_time(np.array(_travel_moves(paths)), 0.0, 0.0, travel_speed, accel)
    return cut + travel


def constant_speed_time(paths: list[ToolPath], travel_speed: float) -> float:
    """Every move at full speed from its first millimetre: a lower bound of the real time."""
    cut = sum(p.passes * float(np.linalg.norm(np.diff(p.points, axis=0), axis=1).sum()) / p.feed for p in paths)
    return cut + sum(_travel_moves(paths)) / travel_speed


def path_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
